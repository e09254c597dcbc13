//! A scene's override of a model's material (`scene::Piece::material`), field by field.

use serde::{Deserialize, Serialize};

/// What replaces the asset's own material, field by field.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialOverride {
    /// Linear RGBA albedo.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_colour: Option<[f32; 4]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roughness: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f0: Option<f32>,
}

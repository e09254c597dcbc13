//! `lights.ron`: the fitted lights and the ambient term as the user's files hold them (written by
//! `vispi fit-lights`, read by the scene, the editor and the renderer).

use std::path::Path;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::LightingError;
use crate::model::{Ambient, Lighting, SgLight};

/// The on-disk form of `lights.ron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LightsFile {
    /// Radius `r₀` of every light (metres), part of the model's equations.
    pub light_radius_m: f64,
    pub lights: Vec<LightRecord>,
    pub ambient: Ambient,
}

/// One light in `lights.ron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LightRecord {
    pub colour: [f64; 3],
    pub position_m: [f64; 3],
    pub axis: [f64; 3],
    pub sharpness: f64,
    pub decay: f64,
    /// A light switched off by the user is kept, but lights nothing; written only when off.
    #[serde(default = "switched_on", skip_serializing_if = "is_on")]
    pub enabled: bool,
}

fn switched_on() -> bool {
    true
}

fn is_on(enabled: &bool) -> bool {
    *enabled
}

impl LightRecord {
    /// The model of this light (whether or not it is on).
    pub fn model(&self) -> SgLight {
        SgLight {
            colour: DVec3::from_array(self.colour),
            position_m: DVec3::from_array(self.position_m),
            axis: DVec3::from_array(self.axis),
            sharpness: self.sharpness,
            decay: self.decay,
        }
    }

    pub fn of(light: &SgLight) -> LightRecord {
        LightRecord {
            colour: light.colour.to_array(),
            position_m: light.position_m.to_array(),
            axis: light.axis.to_array(),
            sharpness: light.sharpness,
            decay: light.decay,
            enabled: true,
        }
    }
}

impl LightsFile {
    pub fn of(lighting: &Lighting) -> LightsFile {
        LightsFile {
            light_radius_m: crate::model::LIGHT_RADIUS_M,
            lights: lighting.lights.iter().map(LightRecord::of).collect(),
            ambient: lighting.ambient.clone(),
        }
    }

    /// The lighting these records make: the lights that are on, and the ambient term.
    pub fn lighting(&self) -> Lighting {
        Lighting {
            lights: self
                .lights
                .iter()
                .filter(|l| l.enabled)
                .map(LightRecord::model)
                .collect(),
            ambient: self.ambient.clone(),
        }
    }

    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .unwrap_or_else(|e| format!("// cannot encode lights: {e}\n"))
    }

    pub fn from_ron(path: &Path, text: &str) -> Result<LightsFile, LightingError> {
        ron::from_str(text).map_err(|source| LightingError::BadLightsFile {
            path: path.to_owned(),
            source: Box::new(source),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lights_file_round_trips() {
        let lighting = Lighting {
            lights: vec![SgLight {
                colour: DVec3::new(1.0, 0.5, 0.25),
                position_m: DVec3::new(0.1, 1.0, -2.0),
                axis: DVec3::NEG_Y,
                sharpness: 3.0,
                decay: 2.0,
            }],
            ambient: Ambient::Constant([0.1, 0.2, 0.3]),
        };
        let file = LightsFile::of(&lighting);
        let back = LightsFile::from_ron(Path::new("x"), &file.to_ron()).unwrap();
        assert_eq!(back.lighting(), lighting);
        assert!(!file.to_ron().contains("enabled"), "on is the default");
        assert!(LightsFile::from_ron(Path::new("bad.ron"), "(nonsense").is_err());
    }

    #[test]
    fn a_light_switched_off_is_kept_but_lights_nothing() {
        let mut file = LightsFile::of(&Lighting {
            lights: vec![SgLight {
                colour: DVec3::ONE,
                position_m: DVec3::Y,
                axis: DVec3::ZERO,
                sharpness: 0.0,
                decay: 2.0,
            }],
            ambient: Ambient::Constant([0.1; 3]),
        });
        file.lights[0].enabled = false;
        let text = file.to_ron();
        assert!(text.contains("enabled: false"), "{text}");
        let back = LightsFile::from_ron(Path::new("x"), &text).unwrap();
        assert_eq!(back, file);
        assert!(back.lighting().lights.is_empty());
    }
}

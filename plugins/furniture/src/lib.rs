//! # furniture: what gets placed in a room
//!
//! A piece of furniture is a glTF 2.0 file (`.gltf` with its buffers and images, or `.glb`).
//! [`Model::load`] reads one into plain data the engine and the collision queries both use: the
//! triangles of every primitive of the default scene with its node transforms applied
//! ([`Part`]), the materials reduced to what the SG material draws ([`Surface`]: linear base
//! colour, its texture, roughness, metalness) and the bounds. Engine-free; the Bevy side turns a
//! [`Model`] into meshes and `SgMaterial`s.
//!
//! Conventions, as glTF's: metres, +Y up, the front of a piece facing +Z. The project's own
//! pieces ([`catalogue`], written to `assets/furniture/` by `examples/make_furniture.rs`) also
//! stand with their origin at the centre of their footprint on the floor, so that a piece placed
//! at a floor point stands on it.
//!
//! What is read from a material: `baseColorFactor` and `baseColorTexture` (texture coordinate
//! set 0, with its `KHR_texture_transform` applied to the UVs), `roughnessFactor` and
//! `metallicFactor`, scaled by the mean of a metallic-roughness texture (the SG material takes
//! one value of each a surface). Normal, occlusion and emissive maps, punctual lights, skins and
//! morph targets are not read: the lights are the photo's, and the SG model has no use for the
//! rest. Primitives
//! other than triangle lists are skipped and counted in [`Model::skipped`].

mod catalogue;
mod material;
mod model;

pub use catalogue::{Builder, catalogue};
pub use material::MaterialOverride;
pub use model::{FurnitureError, Model, Part, Surface, Texture};

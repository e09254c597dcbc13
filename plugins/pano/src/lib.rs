//! # pano: equirectangular panoramas and the signal bundle
//!
//! Everything VISPI knows about a panorama before any engine is involved. A 360° photo is an
//! equirectangular image: each column is a longitude, each row a latitude, and each pixel a ray from
//! the centre of projection. This crate fixes, once, how pixels map to rays in the world frame
//! (metres, right-handed, +Y up, the image's horizontal centre looking along −Z), how depth turns a
//! ray into a world point, how much of the sphere each pixel covers, and how to draw samples that
//! are uniform on the sphere rather than over pixels (which would crowd the poles).
//!
//! It also owns the *signal bundle*, the folder of same-sized images that every stage reads and
//! writes (`rgb.png`, `empty.png`, `depth.exr`, `normal.exr`, `albedo.png`, `shading.exr`,
//! `semantic.png`, `mask.png`, `lights.ron`), with the checks that turn bad files into errors a user
//! can act on, and the import of Structured3D's panorama renderings into that format.
//!
//! The crate is engine-free on purpose: it builds and tests in seconds, and the Bevy crates use its
//! types (its `glam` is the one Bevy 0.19 re-exports).
//!
//! | module | what |
//! |---|---|
//! | [`equirect`] | pixel ↔ direction ↔ world point, bilinear sampling, solid angle |
//! | [`sample`] | stratified, seedable, equal-solid-angle sampling of the sphere |
//! | [`image_io`] | single image files: decoding with checks, atomic PNG/EXR/text writers |
//! | [`plane`] | [`Plane`], the row-major image container every signal uses |
//! | [`bundle`] | reading, checking and atomically writing signal bundles |
//! | [`colour`] | the sRGB transfer function |
//! | [`report`] | what a bundle holds: sizes, unknown pixels, depth range, label histogram |
//! | [`preview`] | small pictures of the signals a person can read |
//! | [`nyu40`] | the NYU40 semantic label set |
//! | [`s3d`] | Structured3D panorama import |
//! | [`atomic`] | the one atomic file writer (temporary file, sync, rename) every save goes through |
//! | [`glb`] | glTF binaries through the `gltf` crate's JSON types (the room, the catalogue) |
//! | [`Blame`] | whether an error is the input's fault (exit code 2) |

pub mod atomic;
pub mod bundle;
pub mod colour;
pub mod cube;
pub mod equirect;
mod error;
#[cfg(any(test, feature = "fixtures"))]
pub mod fixtures;
pub mod glb;
pub mod image_io;
pub mod nyu40;
pub mod ods;
pub mod plane;
pub mod preview;
pub mod report;
pub mod s3d;
pub mod sample;

pub use bundle::{Bundle, BundleDir, Signal};
pub use equirect::Equirect;
pub use error::{Blame, PanoError};
pub use glam;
pub use plane::Plane;

//! Removal of furniture from a panorama: what goes, and the room synthesised behind it.
//!
//! Engine-free (no Bevy). The user says what goes — a mask image, or strokes in the editor —
//! and the network's clutter mask is the suggestion their mask adds to or replaces
//! ([`mask`]). The room behind is synthesised on its planes ([`planes`]): each plane of the
//! layout rectified into a metric texture, its masked part filled there by exemplar-based
//! synthesis ([`fill`]: PatchMatch, coarse to fine, deterministic by seed), blended in the
//! gradient domain ([`blend`]) and projected back into the panorama at the photo's full
//! resolution; the shadows the removed objects cast around them are lifted where the empty
//! room's shading has none ([`shadow`]). [`bundle`] redoes a bundle's removal from its folder.
//! `vispi empty` and `vispi infer --mask` are its command line, a scene's `mask:` its use in the
//! editor; the measurements against OpenCV's inpainting are in this crate's README.

pub mod blend;
pub mod bundle;
pub mod canvas;
pub mod cut;
pub mod draft;
pub mod error;
pub mod fill;
pub mod mask;
pub mod planes;
pub mod select;
pub mod shadow;

pub use error::RemovalError;
pub use mask::MaskMode;
pub use planes::{CanvasPictures, EmptyRoom, Removal, RemovalOptions, RemovalReport, remove};

#[cfg(test)]
mod tests;

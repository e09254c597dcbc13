//! Real photographs under the Manhattan assumption (issue 9): straight line segments on the
//! sphere ([`lines`]), the room's three vanishing directions ([`frame`]), the photo turned upright
//! with its walls on the axes ([`align()`]), a room layout from the lines alone, scaled by the
//! camera's height ([`layout`]), which of it and the network's fit a room gets ([`choose`]), and
//! the measures layouts are compared by ([`metrics`]). The
//! depth, normals and semantics a layout implies are `room::planar`'s.
//!
//! A network trained on synthetic rooms is unsure on a real photo; the lines of a real room are
//! not. Everything here is geometry: no model, no training data.

pub mod align;
pub mod choose;
pub mod combine;
pub mod frame;
pub mod layout;
pub mod lines;
pub mod metrics;
pub mod pipeline;

#[cfg(test)]
mod tests;

pub use align::{AlignReport, Aligned, Padded, align, as_is, pad};
pub use frame::ManhattanFrame;
pub use layout::{GeometricLayout, GeometricOptions, LayoutEvidence, estimate_layout};
pub use lines::Segment;

/// What can go wrong aligning a photo or estimating its layout. Each message says what was
/// expected and what was found.
#[derive(Clone, Debug, thiserror::Error)]
pub enum ManhattanError {
    #[error(
        "the panorama is {width}×{height}; expected an equirectangular image 360° wide: 2:1, or \
         wider than 2:1 for a sweep that misses the poles (the missing rows are padded)"
    )]
    NotPanorama { width: u32, height: u32 },
    #[error("alignment: {reason}")]
    NoFrame { reason: String },
    #[error("layout: {reason}")]
    NoLayout { reason: String },
    #[error("--camera-height {value}: expected a height in metres between 0.1 and 10")]
    BadCameraHeight { value: f64 },
}

impl pano::Blame for ManhattanError {
    /// Every failure here is the input's: a photo that is not a panorama or shows no room.
    fn is_bad_input(&self) -> bool {
        true
    }
}

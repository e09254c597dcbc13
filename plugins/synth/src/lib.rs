//! # synth: procedural rooms with exact ground truth
//!
//! No public indoor data set can be shipped with VISPI, so it makes its own: Structured3D-like
//! furnished and emptied 360° panoramas of procedural rooms, each with every signal of the
//! bundle (`pano::bundle`) exact by construction. They train the network, test the light fitter and
//! the room reconstruction, and make the demo.
//!
//! A seed becomes a [`Room`] ([`generate()`]): a Manhattan floor plan (rectangle, L, T, U, Z or plus)
//! 2.5–9 m across and 2.3–3.5 m high, a camera 1.2–1.8 m up anywhere inside, doors and windows,
//! ceiling, wall and floor lamps, and parametric furniture (beds, sofas, tables, chairs, shelves
//! with books, cabinets, plants, rugs) that never intersects anything, all with procedural albedo
//! textures. The [`render()`] path tracer then draws the full and the emptied room from the camera
//! as 2:1 equirectangular panoramas: exact depth, normals, labels and albedo from each pixel's
//! centre ray, and physically lit colour (inverse-square point and spot lights, windows as sky
//! area lights, sunlight through the glass, ray-cast shadows, indirect bounces, several jittered
//! samples per pixel), exposed and tone-mapped like a camera. [`mod@dataset`] writes bundles,
//! `truth.ron` (the true lights and layout) and a train/val/test split; `vispi synth` drives it.
//!
//! Everything is deterministic: a seed gives the same bytes on any number of threads.
//!
//! | module | what |
//! |---|---|
//! | [`mod@generate`] | seed → furnished, lit room |
//! | [`room`] | the room model and its ray queries |
//! | [`shape`] | boxes, spheres, cylinders and their intersections |
//! | [`texture`] | procedural albedo (paint, planks, tiles, fabric, wood, leaves) |
//! | [`mod@render`] | the path tracer, exposure and tone mapping, the bundle |
//! | [`truth`] | `truth.ron` |
//! | [`dataset`] | sizes, samples, data sets and splits |

pub mod dataset;
mod error;
pub mod generate;
pub mod render;
pub mod room;
pub mod shape;
pub mod texture;
pub mod truth;

pub use dataset::{Options, Sample, Size, Split, synthesize, write_dataset, write_single};
pub use error::SynthError;
pub use generate::{Generated, generate};
pub use render::{RenderConfig, Rendering, Signals, render};
pub use room::Room;
pub use truth::Truth;

#[cfg(test)]
mod tests;

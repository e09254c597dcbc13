//! `truth.ron`: what a synthetic bundle really contains, for the tests of the stages that try to
//! recover it (light fitting, room reconstruction).
//!
//! Lights are written in the world frame (camera at the origin, +Y up), with their colour as a
//! unit-peak RGB triple and their strength in the renderer's linear units: `intensity` in W/sr
//! per unit of colour for point and spot lights, `radiance` for windows, `irradiance` for the sun.
//! `power` is the radiant flux the light emits: `4π·I` for a point light, `2π·I·(1 − cos θ)` for a
//! spot with its cone's mid angle θ (between inner and outer edge), `π·L·A` for a window (a
//! Lambertian emitter of area `A` into a hemisphere); the sun has no finite power.

use std::f32::consts::PI;
use std::path::Path;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::error::SynthError;
use crate::generate::Generated;
use crate::room::{FloorPlan, Light, ObjectKind, OpeningKind};
use crate::shape::Aabb;

/// One true light.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum TruthLight {
    Point {
        position: Vec3,
        colour: Vec3,
        intensity: f32,
        power: f32,
    },
    Spot {
        position: Vec3,
        direction: Vec3,
        colour: Vec3,
        intensity: f32,
        power: f32,
        /// Half-angles of the cone, radians: full intensity inside `inner`, none beyond `outer`.
        cone_inner_rad: f32,
        cone_outer_rad: f32,
    },
    /// A window's glass as an area light (its frame and mullion do not emit).
    Window {
        centre: Vec3,
        /// Into the room.
        normal: Vec3,
        width_m: f32,
        height_m: f32,
        colour: Vec3,
        radiance: f32,
        power: f32,
    },
    Sun {
        direction_to_sun: Vec3,
        colour: Vec3,
        irradiance: f32,
    },
}

/// A door or window rectangle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TruthOpening {
    pub kind: OpeningKind,
    /// The rectangle's corner with the smallest coordinates and the opposite one (it lies in its
    /// wall's plane, so one coordinate is equal).
    pub min: Vec3,
    pub max: Vec3,
}

/// A piece of furniture or a lamp fixture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TruthObject {
    pub kind: ObjectKind,
    /// Present in the full room only.
    pub clutter: bool,
    pub bounds: Aabb,
}

/// The ground truth of one bundle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    pub seed: u64,
    pub width: u32,
    pub height: u32,
    pub samples_per_pixel: u32,
    pub bounces: u32,
    /// Linear scale from radiance to the 8-bit images (before tone mapping).
    pub exposure: f32,
    pub room_type: String,
    pub camera_height_m: f32,
    pub room_height_m: f32,
    /// Floor plan in the world frame (camera at the origin).
    pub plan: FloorPlan,
    pub floor_y: f32,
    pub ceiling_y: f32,
    pub openings: Vec<TruthOpening>,
    pub lights: Vec<TruthLight>,
    pub objects: Vec<TruthObject>,
}

/// Unit-peak colour and peak value of a linear RGB triple.
fn split_colour(c: Vec3) -> (Vec3, f32) {
    let peak = c.max_element();
    if peak > 0.0 {
        (c / peak, peak)
    } else {
        (Vec3::ZERO, 0.0)
    }
}

impl Truth {
    pub fn new(
        seed: u64,
        generated: &Generated,
        width: u32,
        height: u32,
        samples_per_pixel: u32,
        bounces: u32,
        exposure: f32,
    ) -> Self {
        let room = &generated.room;
        let mut lights: Vec<TruthLight> = room
            .lights
            .iter()
            .map(|light| match *light {
                Light::Point {
                    position,
                    intensity,
                } => {
                    let (colour, i) = split_colour(intensity);
                    TruthLight::Point {
                        position,
                        colour,
                        intensity: i,
                        power: 4.0 * PI * i,
                    }
                }
                Light::Spot {
                    position,
                    direction,
                    intensity,
                    cos_inner,
                    cos_outer,
                } => {
                    let (colour, i) = split_colour(intensity);
                    let (inner, outer) = (
                        cos_inner.clamp(-1.0, 1.0).acos(),
                        cos_outer.clamp(-1.0, 1.0).acos(),
                    );
                    let mid = 0.5 * (inner + outer);
                    TruthLight::Spot {
                        position,
                        direction,
                        colour,
                        intensity: i,
                        power: 2.0 * PI * i * (1.0 - mid.cos()),
                        cone_inner_rad: inner,
                        cone_outer_rad: outer,
                    }
                }
            })
            .collect();
        for window in room.windows() {
            let wall = &room.walls[window.wall];
            let (colour, l) = split_colour(window.radiance);
            let centre = wall.point(
                0.5 * (window.lo + window.hi),
                0.5 * (window.bottom_y + window.top_y),
            );
            lights.push(TruthLight::Window {
                centre,
                normal: wall.normal(),
                width_m: window.hi - window.lo,
                height_m: window.top_y - window.bottom_y,
                colour,
                radiance: l,
                power: PI * l * window.area_m2(),
            });
        }
        if let Some(sun) = &room.sun {
            let (colour, e) = split_colour(sun.irradiance);
            lights.push(TruthLight::Sun {
                direction_to_sun: sun.dir_to_sun,
                colour,
                irradiance: e,
            });
        }
        let openings = room
            .openings
            .iter()
            .map(|o| {
                let wall = &room.walls[o.wall];
                let (a, b) = (wall.point(o.lo, o.bottom_y), wall.point(o.hi, o.top_y));
                TruthOpening {
                    kind: o.kind,
                    min: a.min(b),
                    max: a.max(b),
                }
            })
            .collect();
        let objects = room
            .objects
            .iter()
            .map(|o| TruthObject {
                kind: o.kind,
                clutter: o.kind.is_clutter(),
                bounds: o.bounds,
            })
            .collect();
        Truth {
            seed,
            width,
            height,
            samples_per_pixel,
            bounces,
            exposure,
            room_type: generated.room_type.to_owned(),
            camera_height_m: generated.camera_height_m,
            room_height_m: generated.room_height_m,
            plan: room.plan.clone(),
            floor_y: room.floor_y,
            ceiling_y: room.ceiling_y,
            openings,
            lights,
            objects,
        }
    }

    /// The RON text of the truth.
    pub fn to_ron(&self) -> Result<String, SynthError> {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default()).map_err(|e| {
            SynthError::Encode {
                what: "truth.ron",
                reason: e.to_string(),
            }
        })
    }

    /// Reads a `truth.ron`.
    pub fn load(path: &Path) -> Result<Truth, SynthError> {
        let text = std::fs::read_to_string(path).map_err(|e| SynthError::io(path, e))?;
        ron::from_str(&text).map_err(|source| SynthError::BadTruth {
            path: path.to_owned(),
            source: Box::new(source),
        })
    }
}

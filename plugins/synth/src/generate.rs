//! Procedural rooms: a seed in, a furnished, lit [`Room`] out.
//!
//! The recipe, in order, each step drawing from one SplitMix64 stream so a seed fixes the room:
//!
//! 1. **Plan.** Height 2.3–3.5 m; a footprint 2.5–9 m on each side, either a rectangle or a 3 × 3
//!    grid of cells with some cells removed (L, T, U, Z and plus shapes), every arm ≥ 1 m wide.
//! 2. **Camera.** At 1.2–1.8 m, anywhere inside at least [`CAMERA_MARGIN_M`] from every wall.
//!    The room is then shifted so the camera is the origin of the world frame.
//! 3. **Openings.** One or two doors, one to three windows, on walls long enough, apart from
//!    each other and from the corners. Day rooms have a bright sky and often a sun aimed through
//!    one window; evening rooms have a dim sky and rely on lamps.
//! 4. **Lamps.** Ceiling lamps (wide or narrow down-pointing spots), wall sconces (up-pointing spots), a
//!    floor lamp. Lamps are fixtures: the emptied room keeps them.
//! 5. **Clutter.** A room type (bedroom, living, dining, study) picks a list of furniture; each
//!    piece is a parametric model of boxes, spheres and cylinders, placed against a wall (back to
//!    it) or free on the floor at a right-angle orientation, and kept only if its bounding box is
//!    inside the plan, clear of every other object, of the camera, of the space in front of doors
//!    and of windows above their sills. Objects on a rug are lifted onto it. So no two objects and
//!    no object and wall intersect, by construction.

use std::f32::consts::{PI, TAU};

use glam::Vec3;
use pano::sample::SplitMix64;

use crate::render::mix64;
use crate::room::{
    Axis, FloorPlan, Light, Object, ObjectKind, Opening, OpeningKind, Part, Room, Sun, Wall,
};
use crate::shape::{Aabb, Shape};
use crate::texture::{Material, Pattern};

/// Closest the camera comes to a wall, metres.
pub const CAMERA_MARGIN_M: f32 = 0.5;
/// Half the side of the square around the camera that no furniture enters, metres.
const CAMERA_KEEP_OUT_M: f32 = 0.45;
/// Gap kept between objects and between objects and walls, metres.
const GAP_M: f32 = 0.01;

/// A uniform-random helper over SplitMix64.
struct Rng(SplitMix64);

impl Rng {
    fn f(&mut self) -> f32 {
        self.0.next_f64() as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f()
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.0.next_f64() * n as f64) as usize).min(n.saturating_sub(1))
    }
    fn chance(&mut self, p: f32) -> bool {
        self.f() < p
    }
    fn seed32(&mut self) -> u32 {
        (self.0.next_u64() >> 32) as u32
    }
}

/// Linear RGB from hue (turns), saturation and value, all in [0, 1].
fn hsv(h: f32, s: f32, v: f32) -> Vec3 {
    let k = |n: f32| {
        let k = (n + h * 6.0) % 6.0;
        v - v * s * k.min(4.0 - k).clamp(0.0, 1.0)
    };
    // HSV here describes sRGB-ish perceptual colour; square to get roughly linear reflectance.
    let c = Vec3::new(k(5.0), k(3.0), k(1.0));
    c * c
}

fn paint(rng: &mut Rng) -> Material {
    let base = match rng.below(4) {
        0 => Vec3::new(0.86, 0.85, 0.82),
        1 => Vec3::new(0.80, 0.74, 0.64),
        2 => Vec3::new(0.72, 0.74, 0.74),
        _ => {
            let c = hsv(rng.f(), rng.range(0.12, 0.3), rng.range(0.75, 0.92));
            c.max(Vec3::splat(0.3))
        }
    };
    Material {
        base,
        pattern: Pattern::Paint,
        seed: rng.seed32(),
    }
}

fn wood(rng: &mut Rng) -> Vec3 {
    match rng.below(4) {
        0 => Vec3::new(0.42, 0.26, 0.14),
        1 => Vec3::new(0.58, 0.42, 0.26),
        2 => Vec3::new(0.26, 0.16, 0.09),
        _ => Vec3::new(0.70, 0.58, 0.42),
    }
}

fn wood_material(rng: &mut Rng) -> Material {
    Material {
        base: wood(rng),
        pattern: Pattern::Wood,
        seed: rng.seed32(),
    }
}

fn fabric(rng: &mut Rng) -> Material {
    Material {
        base: hsv(rng.f(), rng.range(0.15, 0.6), rng.range(0.35, 0.85)),
        pattern: Pattern::Fabric,
        seed: rng.seed32(),
    }
}

fn painted_panel(rng: &mut Rng) -> Material {
    let base = if rng.chance(0.5) {
        Vec3::splat(rng.range(0.55, 0.85))
    } else {
        hsv(rng.f(), rng.range(0.1, 0.4), rng.range(0.4, 0.8))
    };
    Material {
        base,
        pattern: Pattern::Paint,
        seed: rng.seed32(),
    }
}

/// A generated room and the facts about it that the ground truth records.
#[derive(Clone, Debug)]
pub struct Generated {
    pub room: Room,
    pub camera_height_m: f32,
    pub room_height_m: f32,
    /// The camera's position in the room before the shift to the origin (room corner at 0, 0).
    pub camera_in_plan: (f32, f32),
    pub room_type: &'static str,
}

/// The room of `seed`.
pub fn generate(seed: u64) -> Generated {
    let mut rng = Rng(SplitMix64::new(mix64(seed ^ 0x7A3C_0FFE_E15E_ED00)));
    let height = rng.range(2.3, 3.5);
    let cam_h = rng.range(1.2, 1.8f32.min(height - 0.4));
    // A plan whose arms are too narrow for the camera's margin is drawn again; a rectangle
    // always has room (2.5 m across leaves 1.3 m for the camera).
    let (plan, (cx, cz)) = (0..20)
        .find_map(|_| {
            let plan = make_plan(&mut rng);
            place_camera(&mut rng, &plan).map(|c| (plan, c))
        })
        .unwrap_or_else(|| {
            let (w, d) = (rng.range(2.5, 9.0), rng.range(2.5, 9.0));
            (FloorPlan::rect(0.0, w, 0.0, d), (w / 2.0, d / 2.0))
        });
    let plan = FloorPlan {
        xs: plan.xs.iter().map(|x| x - cx).collect(),
        zs: plan.zs.iter().map(|z| z - cz).collect(),
        inside: plan.inside,
    };
    let floor_material = if rng.chance(0.6) {
        Material {
            base: wood(&mut rng),
            pattern: Pattern::Planks {
                width_m: rng.range(0.12, 0.22),
                along_x: rng.chance(0.5),
            },
            seed: rng.seed32(),
        }
    } else {
        let base = if rng.chance(0.5) {
            Vec3::splat(rng.range(0.35, 0.75))
        } else {
            hsv(
                rng.range(0.02, 0.12),
                rng.range(0.15, 0.4),
                rng.range(0.45, 0.8),
            )
        };
        Material {
            base,
            pattern: Pattern::Tiles {
                size_m: rng.range(0.3, 0.6),
            },
            seed: rng.seed32(),
        }
    };
    let wall_material = paint(&mut rng);
    let ceiling_material = Material {
        base: Vec3::splat(rng.range(0.8, 0.9)),
        pattern: Pattern::Paint,
        seed: rng.seed32(),
    };
    let mut room = Room::new(
        plan,
        -cam_h,
        height - cam_h,
        wall_material,
        floor_material,
        ceiling_material,
    );
    let mut builder = Builder {
        rng,
        reserved: Vec::new(),
        rugs: Vec::new(),
    };
    builder.reserved.push(Aabb::new(
        Vec3::new(-CAMERA_KEEP_OUT_M, room.floor_y, -CAMERA_KEEP_OUT_M),
        Vec3::new(CAMERA_KEEP_OUT_M, room.ceiling_y, CAMERA_KEEP_OUT_M),
    ));
    let daytime = builder.rng.chance(0.7);
    builder.openings(&mut room, daytime);
    builder.lamps(&mut room, daytime);
    let room_type = builder.furniture(&mut room);
    Generated {
        room,
        camera_height_m: cam_h,
        room_height_m: height,
        camera_in_plan: (cx, cz),
        room_type,
    }
}

/// A footprint with its corner at (0, 0).
fn make_plan(rng: &mut Rng) -> FloorPlan {
    let w = rng.range(2.5, 9.0);
    let d = rng.range(2.5, 9.0);
    if w < 4.0 || d < 4.0 || rng.chance(0.45) {
        return FloorPlan::rect(0.0, w, 0.0, d);
    }
    let xs = vec![0.0, w * rng.range(0.25, 0.4), w * rng.range(0.6, 0.75), w];
    let zs = vec![0.0, d * rng.range(0.25, 0.4), d * rng.range(0.6, 0.75), d];
    // Cells to remove, on the 3 × 3 grid (i, j), before mirroring.
    let removed: &[(usize, usize)] = match rng.below(8) {
        0 => &[(2, 2)],
        1 => &[(1, 2), (2, 2)],
        2 => &[(2, 1), (2, 2)],
        3 => &[(1, 1), (1, 2), (2, 1), (2, 2)],
        4 => &[(0, 2), (2, 2)],
        5 => &[(1, 2)],
        6 => &[(0, 0), (2, 2)],
        _ => &[(0, 0), (2, 0), (0, 2), (2, 2)],
    };
    let (flip_i, flip_j) = (rng.chance(0.5), rng.chance(0.5));
    let mut inside = vec![true; 9];
    for &(i, j) in removed {
        let i = if flip_i { 2 - i } else { i };
        let j = if flip_j { 2 - j } else { j };
        inside[j * 3 + i] = false;
    }
    FloorPlan { xs, zs, inside }
}

/// Distance in the floor plane from `(x, z)` to a wall segment.
fn wall_distance(wall: &Wall, x: f32, z: f32) -> f32 {
    let (along, across) = match wall.axis {
        Axis::X => (z, x),
        Axis::Z => (x, z),
    };
    let da = if along < wall.lo {
        wall.lo - along
    } else if along > wall.hi {
        along - wall.hi
    } else {
        0.0
    };
    da.hypot(across - wall.pos)
}

/// A camera position at least [`CAMERA_MARGIN_M`] from every wall, `None` when 500 draws find
/// none (the plan's arms are too narrow).
fn place_camera(rng: &mut Rng, plan: &FloorPlan) -> Option<(f32, f32)> {
    let walls = plan.walls();
    let (x_max, z_max) = (plan.xs[plan.xs.len() - 1], plan.zs[plan.zs.len() - 1]);
    (0..500).find_map(|_| {
        let (x, z) = (rng.range(0.0, x_max), rng.range(0.0, z_max));
        let inside = plan.contains_rect(x - 1e-3, x + 1e-3, z - 1e-3, z + 1e-3);
        (inside
            && walls
                .iter()
                .all(|w| wall_distance(w, x, z) >= CAMERA_MARGIN_M))
        .then_some((x, z))
    })
}

/// An object under construction, in a local frame: floor at y = 0, footprint centred on the
/// origin, front towards +Z.
struct Model {
    kind: ObjectKind,
    parts: Vec<Part>,
}

impl Model {
    fn new(kind: ObjectKind) -> Self {
        Model {
            kind,
            parts: Vec::new(),
        }
    }

    fn cuboid(&mut self, min: [f32; 3], max: [f32; 3], material: Material, label: u8) {
        self.parts.push(Part {
            shape: Shape::Cuboid(Aabb::new(Vec3::from(min), Vec3::from(max))),
            material,
            label,
            emission: Vec3::ZERO,
            casts_shadow: true,
        });
    }

    /// A vertical cylinder at `(x, z)` from `y.0` to `y.1`.
    fn cylinder(
        &mut self,
        (x, z): (f32, f32),
        r: f32,
        y: (f32, f32),
        material: Material,
        label: u8,
    ) {
        let (y0, y1) = y;
        self.parts.push(Part {
            shape: Shape::Cylinder {
                centre_x: x,
                centre_z: z,
                radius: r,
                bottom_y: y0,
                top_y: y1,
            },
            material,
            label,
            emission: Vec3::ZERO,
            casts_shadow: true,
        });
    }

    fn sphere(&mut self, c: [f32; 3], r: f32, material: Material, label: u8) {
        self.parts.push(Part {
            shape: Shape::Sphere {
                centre: Vec3::from(c),
                radius: r,
            },
            material,
            label,
            emission: Vec3::ZERO,
            casts_shadow: true,
        });
    }

    /// The model turned by `quarter_turns` × 90° about +Y (front +Z → +X → −Z → −X) and moved
    /// to `at` (the footprint centre on the floor).
    fn placed(&self, quarter_turns: u32, at: Vec3) -> Vec<Part> {
        let turn = |p: Vec3| -> Vec3 {
            let (x, z) = match quarter_turns % 4 {
                0 => (p.x, p.z),
                1 => (p.z, -p.x),
                2 => (-p.x, -p.z),
                _ => (-p.z, p.x),
            };
            Vec3::new(x, p.y, z) + at
        };
        self.parts
            .iter()
            .map(|part| {
                let shape = match part.shape {
                    Shape::Cuboid(b) => Shape::Cuboid(Aabb::new(turn(b.min), turn(b.max))),
                    Shape::Sphere { centre, radius } => Shape::Sphere {
                        centre: turn(centre),
                        radius,
                    },
                    Shape::Cylinder {
                        centre_x,
                        centre_z,
                        radius,
                        bottom_y,
                        top_y,
                    } => {
                        let c = turn(Vec3::new(centre_x, bottom_y, centre_z));
                        Shape::Cylinder {
                            centre_x: c.x,
                            centre_z: c.z,
                            radius,
                            bottom_y: c.y,
                            top_y: top_y + at.y,
                        }
                    }
                };
                Part { shape, ..*part }
            })
            .collect()
    }

    /// Half-extents of the footprint (x, z) in the local frame.
    fn half_footprint(&self) -> (f32, f32) {
        let b = self
            .parts
            .iter()
            .map(|p| p.shape.bounds())
            .reduce(|a, b| a.union(&b));
        b.map_or((0.0, 0.0), |b| {
            (
                b.min.x.abs().max(b.max.x.abs()),
                b.min.z.abs().max(b.max.z.abs()),
            )
        })
    }
}

// NYU40 ids of furniture (pano::nyu40::NAMES).
const CABINET: u8 = 3;
const BED: u8 = 4;
const CHAIR: u8 = 5;
const SOFA: u8 = 6;
const TABLE: u8 = 7;
const BOOKSHELF: u8 = 10;
const PILLOW: u8 = 18;
const FLOOR_MAT: u8 = 20;
const BOOKS: u8 = 23;
const OTHERPROP: u8 = 40;

struct Builder {
    rng: Rng,
    /// Boxes no object may enter (camera, door swings, window fronts, sconces).
    reserved: Vec<Aabb>,
    rugs: Vec<Aabb>,
}

/// Where a piece of furniture goes.
#[derive(Clone, Copy, PartialEq)]
enum Placement {
    AgainstWall,
    Free,
}

impl Builder {
    /// Free intervals on a wall for an item of `width` (metres along the wall).
    fn free_spot(
        &mut self,
        room: &Room,
        wall: usize,
        width: f32,
        taken: &[(usize, f32, f32)],
    ) -> Option<f32> {
        let w = &room.walls[wall];
        let (lo, hi) = (w.lo + 0.15 + width / 2.0, w.hi - 0.15 - width / 2.0);
        if hi <= lo {
            return None;
        }
        for _ in 0..20 {
            let s = self.rng.range(lo, hi);
            let clear = taken.iter().all(|&(k, a, b)| {
                k != wall || s + width / 2.0 + 0.25 < a || s - width / 2.0 - 0.25 > b
            });
            if clear {
                return Some(s);
            }
        }
        None
    }

    fn openings(&mut self, room: &mut Room, daytime: bool) {
        let mut taken: Vec<(usize, f32, f32)> = Vec::new();
        let height = room.ceiling_y - room.floor_y;
        let n_doors = if self.rng.chance(0.7) { 1 } else { 2 };
        let n_windows = 1 + self.rng.below(3);
        let sky_level = if daytime {
            self.rng.range(3.0, 9.0)
        } else {
            self.rng.range(0.15, 0.6)
        };
        let sky_colour = if daytime {
            Vec3::new(0.85, 0.95, 1.1) + Vec3::splat(self.rng.range(-0.1, 0.1))
        } else {
            Vec3::new(0.5, 0.6, 1.0)
        };
        let door_leaf = if self.rng.chance(0.5) {
            wood_material(&mut self.rng)
        } else {
            painted_panel(&mut self.rng)
        };
        let frame = Material {
            base: Vec3::splat(self.rng.range(0.7, 0.88)),
            pattern: Pattern::Paint,
            seed: self.rng.seed32(),
        };
        for k in 0..n_doors + n_windows {
            let kind = if k < n_doors {
                OpeningKind::Door
            } else {
                OpeningKind::Window
            };
            let (width, bottom, top) = match kind {
                OpeningKind::Door => {
                    let top = self.rng.range(2.0, 2.2).min(height - 0.15);
                    (self.rng.range(0.8, 1.0), 0.0, top)
                }
                OpeningKind::Window => {
                    let bottom = self.rng.range(0.4, 1.0);
                    let top = (bottom + self.rng.range(1.0, 1.8)).min(height - 0.2);
                    (self.rng.range(0.8, 2.4), bottom, top)
                }
            };
            for _ in 0..10 {
                let wall = self.rng.below(room.walls.len());
                let Some(s) = self.free_spot(room, wall, width, &taken) else {
                    continue;
                };
                let (lo, hi) = (s - width / 2.0, s + width / 2.0);
                taken.push((wall, lo, hi));
                let opening = Opening {
                    kind,
                    wall,
                    lo,
                    hi,
                    bottom_y: room.floor_y + bottom,
                    top_y: room.floor_y + top,
                    material: if kind == OpeningKind::Door {
                        door_leaf
                    } else {
                        frame
                    },
                    radiance: if kind == OpeningKind::Window {
                        sky_colour * sky_level
                    } else {
                        Vec3::ZERO
                    },
                };
                let w = room.walls[wall];
                let depth = if kind == OpeningKind::Door { 1.0 } else { 0.5 };
                self.reserved.push(Aabb::new(
                    w.point(lo - 0.1, opening.bottom_y),
                    w.point(hi + 0.1, opening.top_y) + w.normal() * depth,
                ));
                room.openings.push(opening);
                break;
            }
        }
        // A sun through one window on most days: 20–55° up, within ±50° of the window's normal.
        let windows: Vec<Opening> = room.windows().copied().collect();
        if daytime && !windows.is_empty() && self.rng.chance(0.65) {
            let window = windows[self.rng.below(windows.len())];
            let outward = -room.walls[window.wall].normal();
            let azimuth = self.rng.range(-0.9, 0.9);
            let elevation = self.rng.range(0.35, 0.95);
            let (s, c) = azimuth.sin_cos();
            let horizontal = Vec3::new(
                outward.x * c - outward.z * s,
                0.0,
                outward.x * s + outward.z * c,
            );
            let dir = horizontal * elevation.cos() + Vec3::Y * elevation.sin();
            room.sun = Some(Sun {
                dir_to_sun: dir.normalize_or_zero(),
                irradiance: Vec3::new(1.0, 0.93, 0.82)
                    * (PI * sky_level * self.rng.range(2.5, 5.0)),
            });
        }
    }

    #[expect(
        clippy::too_many_lines,
        reason = "one lamp kind after the other, each a few lines of its own constants"
    )]
    fn lamps(&mut self, room: &mut Room, daytime: bool) {
        let warm = Vec3::new(1.0, 0.82, 0.6);
        let neutral = Vec3::new(1.0, 0.95, 0.88);
        let on = |rng: &mut Rng| !daytime || rng.chance(0.5);
        let shade = Material::flat(Vec3::new(0.9, 0.88, 0.82));
        let (x_lo, x_hi) = (room.plan.xs[0], room.plan.xs[room.plan.xs.len() - 1]);
        let (z_lo, z_hi) = (room.plan.zs[0], room.plan.zs[room.plan.zs.len() - 1]);
        let n_ceiling = if self.rng.chance(0.85) {
            1 + self.rng.below(2)
        } else {
            0
        };
        for _ in 0..n_ceiling {
            let r = self.rng.range(0.12, 0.25);
            for _ in 0..30 {
                let (x, z) = (self.rng.range(x_lo, x_hi), self.rng.range(z_lo, z_hi));
                if !room
                    .plan
                    .contains_rect(x - r - 0.5, x + r + 0.5, z - r - 0.5, z + r + 0.5)
                {
                    continue;
                }
                if x.abs() < r + 0.1 && z.abs() < r + 0.1 {
                    continue;
                }
                let bounds = Aabb::new(
                    Vec3::new(x - r, room.ceiling_y - 0.06, z - r),
                    Vec3::new(x + r, room.ceiling_y, z + r),
                );
                if room.objects.iter().any(|o| o.bounds.overlaps(&bounds, 0.3)) {
                    continue;
                }
                let colour = if self.rng.chance(0.6) { warm } else { neutral };
                let intensity = colour * self.rng.range(2.0, 7.0);
                let lit = on(&mut self.rng);
                // Ceiling fixtures light the room below them, not the ceiling: a flush mount
                // spreads over the lower hemisphere, a recessed downlight into a narrower cone.
                let position = Vec3::new(x, room.ceiling_y - 0.08, z);
                if lit {
                    let (cos_inner, cos_outer, boost) = if self.rng.chance(0.6) {
                        (self.rng.range(0.3, 0.6), self.rng.range(-0.1, 0.05), 1.0)
                    } else {
                        (self.rng.range(0.75, 0.9), self.rng.range(0.35, 0.55), 1.8)
                    };
                    room.lights.push(Light::Spot {
                        position,
                        direction: Vec3::NEG_Y,
                        intensity: intensity * boost,
                        cos_inner,
                        cos_outer,
                    });
                }
                let emission = if lit {
                    intensity / (PI * r * r)
                } else {
                    Vec3::ZERO
                };
                let disk = Part {
                    shape: Shape::Cylinder {
                        centre_x: x,
                        centre_z: z,
                        radius: r,
                        bottom_y: room.ceiling_y - 0.06,
                        top_y: room.ceiling_y,
                    },
                    material: shade,
                    label: pano::nyu40::LAMP,
                    emission,
                    casts_shadow: false,
                };
                room.objects
                    .extend(Object::new(ObjectKind::CeilingLamp, vec![disk]));
                break;
            }
        }
        // Sconces: up-lights on walls, 0.3 m below the ceiling.
        let n_sconces = if self.rng.chance(0.4) {
            1 + self.rng.below(2)
        } else {
            0
        };
        for _ in 0..n_sconces {
            let wall_index = self.rng.below(room.walls.len());
            let wall = room.walls[wall_index];
            if wall.length() < 1.0 {
                continue;
            }
            let s = self.rng.range(wall.lo + 0.4, wall.hi - 0.4);
            let y = (room.ceiling_y - 0.45).min(room.floor_y + 2.1);
            let n = wall.normal();
            let min = wall.point(s - 0.1, y) + n * GAP_M;
            let max = wall.point(s + 0.1, y + 0.22) + n * 0.13;
            let bounds = Aabb::new(min, max);
            let blocked = room
                .openings
                .iter()
                .any(|o| o.wall == wall_index && s + 0.3 > o.lo && s - 0.3 < o.hi)
                || self.reserved.iter().any(|r| r.overlaps(&bounds, 0.05));
            if blocked {
                continue;
            }
            let colour = if self.rng.chance(0.7) { warm } else { neutral };
            let intensity = colour * self.rng.range(1.5, 4.0);
            let lit = on(&mut self.rng);
            if lit {
                room.lights.push(Light::Spot {
                    position: wall.point(s, y + 0.2) + n * 0.08,
                    direction: Vec3::Y,
                    intensity,
                    cos_inner: 0.8,
                    cos_outer: 0.45,
                });
            }
            let part = Part {
                shape: Shape::Cuboid(bounds),
                material: shade,
                label: pano::nyu40::LAMP,
                emission: if lit {
                    intensity / (0.2 * 0.22) * 0.3
                } else {
                    Vec3::ZERO
                },
                casts_shadow: false,
            };
            self.reserved.push(Aabb::new(
                bounds.min - 0.1,
                bounds.max + Vec3::new(0.1, 0.3, 0.1),
            ));
            room.objects
                .extend(Object::new(ObjectKind::WallLamp, vec![part]));
        }
        // A floor lamp, placed with the furniture rules (its light follows it).
        if self.rng.chance(0.45) {
            let mut model = Model::new(ObjectKind::FloorLamp);
            let h = self.rng.range(1.4, 1.7);
            let metal = Material::flat(Vec3::splat(self.rng.range(0.05, 0.3)));
            model.cylinder((0.0, 0.0), 0.16, (0.0, 0.03), metal, pano::nyu40::LAMP);
            model.cylinder((0.0, 0.0), 0.015, (0.03, h - 0.3), metal, pano::nyu40::LAMP);
            let colour = if self.rng.chance(0.7) { warm } else { neutral };
            let intensity = colour * self.rng.range(1.5, 4.0);
            let lit = on(&mut self.rng);
            let r = 0.2;
            model.parts.push(Part {
                shape: Shape::Cylinder {
                    centre_x: 0.0,
                    centre_z: 0.0,
                    radius: r,
                    bottom_y: h - 0.3,
                    top_y: h,
                },
                material: shade,
                label: pano::nyu40::LAMP,
                emission: if lit {
                    intensity / (2.0 * r * 0.3)
                } else {
                    Vec3::ZERO
                },
                casts_shadow: false,
            });
            if let Some(object) = self.place(room, &model, Placement::Free) {
                let b = object.bounds;
                if lit {
                    room.lights.push(Light::Point {
                        position: Vec3::new(
                            0.5 * (b.min.x + b.max.x),
                            b.max.y - 0.15,
                            0.5 * (b.min.z + b.max.z),
                        ),
                        intensity,
                    });
                }
                room.objects.push(object);
            }
        }
    }

    /// Tries to place `model`; the placed object, or `None` when no spot was found.
    fn place(&mut self, room: &Room, model: &Model, placement: Placement) -> Option<Object> {
        let (hx, hz) = model.half_footprint();
        for _ in 0..40 {
            let (turns, at) = match placement {
                Placement::AgainstWall => {
                    let wall = room.walls[self.rng.below(room.walls.len())];
                    if wall.length() < 2.0 * hx + 0.1 {
                        continue;
                    }
                    let s = self.rng.range(wall.lo + hx + 0.02, wall.hi - hx - 0.02);
                    let n = wall.normal();
                    // Front (+Z local) along the inward normal.
                    let turns = match (wall.axis, wall.inward > 0.0) {
                        (Axis::Z, true) => 0,
                        (Axis::X, true) => 1,
                        (Axis::Z, false) => 2,
                        (Axis::X, false) => 3,
                    };
                    let at = wall.point(s, room.floor_y) + n * (hz + GAP_M);
                    (turns, at)
                }
                Placement::Free => {
                    let p = &room.plan;
                    let x = self.rng.range(p.xs[0], p.xs[p.xs.len() - 1]);
                    let z = self.rng.range(p.zs[0], p.zs[p.zs.len() - 1]);
                    (self.rng.below(4) as u32, Vec3::new(x, room.floor_y, z))
                }
            };
            if let Some(object) = self.try_at(room, model, turns, at) {
                return Some(object);
            }
        }
        None
    }

    /// The object at a pose when it fits: inside the plan, under the ceiling, clear of the
    /// reserved boxes and every other object; lifted onto a rug it stands on.
    fn try_at(&self, room: &Room, model: &Model, turns: u32, at: Vec3) -> Option<Object> {
        let object = Object::new(model.kind, model.placed(turns, at))?;
        let b = object.bounds;
        if !room.plan.contains_rect(
            b.min.x - GAP_M,
            b.max.x + GAP_M,
            b.min.z - GAP_M,
            b.max.z + GAP_M,
        ) || b.max.y > room.ceiling_y - 0.3
        {
            return None;
        }
        if self.reserved.iter().any(|r| r.overlaps(&b, 0.0)) {
            return None;
        }
        let on_rug = model.kind != ObjectKind::Rug && self.rugs.iter().any(|r| r.overlaps(&b, 0.0));
        let lift = if on_rug {
            self.rugs
                .iter()
                .filter(|r| r.overlaps(&b, 0.0))
                .map(|r| r.max.y - room.floor_y)
                .fold(0.0f32, f32::max)
        } else {
            0.0
        };
        let object = if lift > 0.0 {
            Object::new(
                model.kind,
                model.placed(turns, at + Vec3::Y * (lift + 1e-3)),
            )?
        } else {
            object
        };
        let b = object.bounds;
        let clear = room.objects.iter().all(|o| {
            let rug_below = o.kind == ObjectKind::Rug && on_rug;
            rug_below || !o.bounds.overlaps(&b, GAP_M)
        });
        clear.then_some(object)
    }

    fn furniture(&mut self, room: &mut Room) -> &'static str {
        use ObjectKind::*;
        let p = &room.plan;
        let area: f32 = (0..p.inside.len())
            .filter(|&k| p.inside[k])
            .map(|k| {
                let cols = p.xs.len() - 1;
                let (i, j) = (k % cols, k / cols);
                (p.xs[i + 1] - p.xs[i]) * (p.zs[j + 1] - p.zs[j])
            })
            .sum();
        let (name, list): (&'static str, &[ObjectKind]) = match self.rng.below(4) {
            0 => (
                "bedroom",
                &[Rug, Bed, Cabinet, Cabinet, Shelves, Plant, Chair, Table],
            ),
            1 => (
                "living",
                &[
                    Rug, Sofa, Table, Shelves, Cabinet, Plant, Chair, Plant, Sofa,
                ],
            ),
            2 => (
                "dining",
                &[Rug, Table, Chair, Chair, Cabinet, Shelves, Plant, Chair],
            ),
            _ => (
                "study",
                &[Table, Chair, Shelves, Shelves, Cabinet, Plant, Sofa, Rug],
            ),
        };
        let count = ((area / 3.0).round() as usize).clamp(3, list.len());
        for &kind in &list[..count] {
            let (model, placement) = self.model(kind, room.ceiling_y - room.floor_y);
            if let Some(object) = self.place(room, &model, placement) {
                if kind == Rug {
                    self.rugs.push(object.bounds);
                }
                let table = (kind == Table).then_some(object.bounds);
                room.objects.push(object);
                if let Some(table) = table {
                    self.chairs_around(room, table);
                }
            }
        }
        name
    }

    /// Chairs facing a table from its sides.
    fn chairs_around(&mut self, room: &mut Room, table: Aabb) {
        let n = 1 + self.rng.below(4);
        let c = 0.5 * (table.min + table.max);
        // Side, quarter turns that face the table, position.
        let sides = [
            (0u32, Vec3::new(c.x, 0.0, table.min.z - 0.2)),
            (2, Vec3::new(c.x, 0.0, table.max.z + 0.2)),
            (1, Vec3::new(table.min.x - 0.2, 0.0, c.z)),
            (3, Vec3::new(table.max.x + 0.2, 0.0, c.z)),
        ];
        let start = self.rng.below(4);
        for k in 0..n {
            let (turns, at) = sides[(start + k) % 4];
            let model = self.model(ObjectKind::Chair, 3.0).0;
            let at = Vec3::new(at.x, room.floor_y, at.z);
            if let Some(object) = self.try_at(room, &model, turns, at) {
                room.objects.push(object);
            }
        }
    }

    /// A parametric model of `kind` and where it goes.
    #[expect(
        clippy::too_many_lines,
        reason = "one arm per furniture kind, each its own dimensions; split, they would be thirteen one-call functions"
    )]
    fn model(&mut self, kind: ObjectKind, room_height: f32) -> (Model, Placement) {
        use ObjectKind::*;
        let rng = &mut self.rng;
        let mut m = Model::new(kind);
        let placement = match kind {
            Bed => {
                let (w, l) = (rng.range(1.0, 1.8), rng.range(1.9, 2.1));
                let (hw, hl) = (w / 2.0, l / 2.0);
                let frame = wood_material(rng);
                let sheet = Material {
                    base: Vec3::splat(rng.range(0.7, 0.88)),
                    pattern: Pattern::Fabric,
                    seed: rng.seed32(),
                };
                let blanket = fabric(rng);
                m.cuboid([-hw, 0.0, -hl], [hw, 0.3, hl], frame, BED);
                m.cuboid(
                    [-hw, 0.0, -hl],
                    [hw, rng.range(0.8, 1.2), -hl + 0.06],
                    frame,
                    BED,
                );
                m.cuboid(
                    [-hw + 0.03, 0.3, -hl + 0.06],
                    [hw - 0.03, 0.52, hl - 0.03],
                    sheet,
                    BED,
                );
                m.cuboid(
                    [-hw + 0.01, 0.3, -hl + 0.75],
                    [hw - 0.01, 0.55, hl - 0.01],
                    blanket,
                    BED,
                );
                let pillows = if w > 1.3 { 2 } else { 1 };
                let pw = (w - 0.2) / pillows as f32;
                for k in 0..pillows {
                    let x0 = -hw + 0.1 + k as f32 * pw;
                    m.cuboid(
                        [x0 + 0.03, 0.52, -hl + 0.1],
                        [x0 + pw - 0.03, 0.64, -hl + 0.48],
                        sheet,
                        PILLOW,
                    );
                }
                Placement::AgainstWall
            }
            Sofa => {
                let (w, d) = (rng.range(1.5, 2.4), rng.range(0.8, 0.95));
                let (hw, hd) = (w / 2.0, d / 2.0);
                let cover = fabric(rng);
                let leg = Material::flat(Vec3::splat(0.05));
                for (x, z) in [
                    (-hw + 0.05, -hd + 0.05),
                    (hw - 0.05, -hd + 0.05),
                    (-hw + 0.05, hd - 0.05),
                    (hw - 0.05, hd - 0.05),
                ] {
                    m.cuboid(
                        [x - 0.025, 0.0, z - 0.025],
                        [x + 0.025, 0.08, z + 0.025],
                        leg,
                        SOFA,
                    );
                }
                m.cuboid([-hw, 0.08, -hd], [hw, 0.42, hd], cover, SOFA);
                m.cuboid([-hw, 0.08, -hd], [hw, 0.85, -hd + 0.2], cover, SOFA);
                m.cuboid([-hw, 0.08, -hd], [-hw + 0.18, 0.62, hd], cover, SOFA);
                m.cuboid([hw - 0.18, 0.08, -hd], [hw, 0.62, hd], cover, SOFA);
                let seats = if w > 2.0 { 3 } else { 2 };
                let sw = (w - 0.36) / seats as f32;
                for k in 0..seats {
                    let x0 = -hw + 0.18 + k as f32 * sw;
                    m.cuboid(
                        [x0 + 0.01, 0.42, -hd + 0.2],
                        [x0 + sw - 0.01, 0.52, hd - 0.02],
                        cover,
                        SOFA,
                    );
                }
                Placement::AgainstWall
            }
            Table => {
                let coffee = rng.chance(0.3);
                let (w, d) = if coffee {
                    (rng.range(0.8, 1.2), rng.range(0.5, 0.7))
                } else {
                    (rng.range(0.9, 1.8), rng.range(0.7, 1.0))
                };
                let h = if coffee {
                    rng.range(0.4, 0.48)
                } else {
                    rng.range(0.72, 0.76)
                };
                let (hw, hd) = (w / 2.0, d / 2.0);
                let top = wood_material(rng);
                m.cuboid([-hw, h - 0.04, -hd], [hw, h, hd], top, TABLE);
                for (x, z) in [
                    (-hw + 0.06, -hd + 0.06),
                    (hw - 0.06, -hd + 0.06),
                    (-hw + 0.06, hd - 0.06),
                    (hw - 0.06, hd - 0.06),
                ] {
                    m.cuboid(
                        [x - 0.025, 0.0, z - 0.025],
                        [x + 0.025, h - 0.04, z + 0.025],
                        top,
                        TABLE,
                    );
                }
                Placement::Free
            }
            Chair => {
                let wood = wood_material(rng);
                let seat = if rng.chance(0.5) { fabric(rng) } else { wood };
                m.cuboid([-0.22, 0.43, -0.24], [0.22, 0.47, 0.24], seat, CHAIR);
                for (x, z) in [(-0.2, -0.22), (0.2, -0.22), (-0.2, 0.22), (0.2, 0.22)] {
                    m.cuboid(
                        [x - 0.018, 0.0, z - 0.018],
                        [x + 0.018, 0.43, z + 0.018],
                        wood,
                        CHAIR,
                    );
                }
                m.cuboid(
                    [-0.22, 0.47, -0.24],
                    [0.22, rng.range(0.8, 0.95), -0.21],
                    wood,
                    CHAIR,
                );
                Placement::Free
            }
            Shelves => {
                let (w, d) = (rng.range(0.6, 1.2), rng.range(0.28, 0.4));
                let h = rng.range(1.0, 2.0f32.min(room_height - 0.4));
                let (hw, hd) = (w / 2.0, d / 2.0);
                let body = if rng.chance(0.6) {
                    wood_material(rng)
                } else {
                    painted_panel(rng)
                };
                let t = 0.02;
                m.cuboid([-hw, 0.0, -hd], [-hw + t, h, hd], body, BOOKSHELF);
                m.cuboid([hw - t, 0.0, -hd], [hw, h, hd], body, BOOKSHELF);
                m.cuboid(
                    [-hw + t, 0.0, -hd],
                    [hw - t, h, -hd + 0.01],
                    body,
                    BOOKSHELF,
                );
                let boards = ((h - 0.05) / 0.36).floor().max(1.0) as u32;
                let pitch = (h - t) / boards as f32;
                for k in 0..=boards {
                    let y = k as f32 * pitch;
                    m.cuboid(
                        [-hw + t, y, -hd + 0.01],
                        [hw - t, y + t, hd],
                        body,
                        BOOKSHELF,
                    );
                    if k == boards {
                        break;
                    }
                    // Books on the board, leaning nowhere: upright boxes of random width.
                    let mut x = -hw + t + 0.005;
                    while x < hw - t - 0.06 {
                        let bw = rng.range(0.02, 0.05);
                        if rng.chance(0.15) {
                            x += bw + 0.03;
                            continue;
                        }
                        let bh = rng.range(0.15, (pitch - t - 0.03).min(0.3));
                        let colour = Material {
                            base: hsv(rng.f(), rng.range(0.3, 0.8), rng.range(0.25, 0.8)),
                            pattern: Pattern::Paint,
                            seed: rng.seed32(),
                        };
                        let back = -hd + 0.02;
                        let front = back + rng.range(0.15, (d - 0.04).max(0.16));
                        m.cuboid(
                            [x, y + t, back],
                            [x + bw, y + t + bh, front.min(hd - 0.005)],
                            colour,
                            BOOKS,
                        );
                        x += bw + 0.002;
                    }
                }
                Placement::AgainstWall
            }
            Cabinet => {
                let (w, d, h) = (
                    rng.range(0.5, 1.4),
                    rng.range(0.4, 0.6),
                    rng.range(0.5, 1.1),
                );
                let (hw, hd) = (w / 2.0, d / 2.0);
                let body = if rng.chance(0.5) {
                    wood_material(rng)
                } else {
                    painted_panel(rng)
                };
                let handle = Material::flat(Vec3::splat(rng.range(0.05, 0.5)));
                m.cuboid([-hw, 0.05, -hd], [hw, h, hd - 0.02], body, CABINET);
                m.cuboid(
                    [-hw + 0.03, 0.0, -hd],
                    [hw - 0.03, 0.05, hd - 0.05],
                    handle,
                    CABINET,
                );
                let doors = if w > 0.8 { 2 } else { 1 };
                let dw = w / doors as f32;
                for k in 0..doors {
                    let x0 = -hw + k as f32 * dw;
                    m.cuboid(
                        [x0 + 0.005, 0.06, hd - 0.02],
                        [x0 + dw - 0.005, h - 0.01, hd],
                        body,
                        CABINET,
                    );
                    let hx = if k == 0 && doors == 2 {
                        x0 + dw - 0.06
                    } else {
                        x0 + 0.04
                    };
                    m.cuboid(
                        [hx, h - 0.2, hd],
                        [hx + 0.02, h - 0.08, hd + 0.02],
                        handle,
                        CABINET,
                    );
                }
                Placement::AgainstWall
            }
            Plant => {
                let (r, h) = (rng.range(0.1, 0.18), rng.range(0.25, 0.45));
                let pot = painted_panel(rng);
                m.cylinder((0.0, 0.0), r, (0.0, h), pot, OTHERPROP);
                let leaves = Material {
                    base: hsv(
                        rng.range(0.22, 0.36),
                        rng.range(0.5, 0.8),
                        rng.range(0.3, 0.55),
                    ),
                    pattern: Pattern::Leaves,
                    seed: rng.seed32(),
                };
                let n = 3 + rng.below(3);
                let spread = r + 0.05;
                for k in 0..n {
                    let a = TAU * k as f32 / n as f32 + rng.range(0.0, 1.0);
                    let rr = rng.range(0.14, 0.24);
                    let (s, c) = a.sin_cos();
                    let y = h + rr * 0.7 + rng.range(0.0, 0.4);
                    m.sphere(
                        [c * spread * 0.6, y, s * spread * 0.6],
                        rr,
                        leaves,
                        OTHERPROP,
                    );
                }
                if rng.chance(0.5) {
                    Placement::AgainstWall
                } else {
                    Placement::Free
                }
            }
            Rug => {
                let (w, d) = (rng.range(1.2, 2.6), rng.range(0.8, 1.8));
                let mut mat = fabric(rng);
                mat.base = mat.base.max(Vec3::splat(0.08));
                m.cuboid(
                    [-w / 2.0, 0.0, -d / 2.0],
                    [w / 2.0, 0.012, d / 2.0],
                    mat,
                    FLOOR_MAT,
                );
                Placement::Free
            }
            CeilingLamp | WallLamp | FloorLamp => Placement::Free,
        };
        (m, placement)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rooms_respect_the_ranges_and_objects_never_intersect() {
        for seed in 0..60u64 {
            let g = generate(seed);
            let room = &g.room;
            assert!((2.3..=3.5).contains(&g.room_height_m), "{seed}");
            assert!((1.2..=1.8).contains(&g.camera_height_m), "{seed}");
            let (x0, x1) = (room.plan.xs[0], room.plan.xs[room.plan.xs.len() - 1]);
            let (z0, z1) = (room.plan.zs[0], room.plan.zs[room.plan.zs.len() - 1]);
            assert!((2.5..=9.0).contains(&(x1 - x0)) && (2.5..=9.0).contains(&(z1 - z0)));
            for w in &room.walls {
                assert!(
                    wall_distance(w, 0.0, 0.0) >= CAMERA_MARGIN_M - 1e-4,
                    "{seed}: {w:?}"
                );
            }
            assert!(room.windows().count() >= 1, "seed {seed} has no window");
            for (i, a) in room.objects.iter().enumerate() {
                let b = a.bounds;
                assert!(
                    room.plan.contains_rect(b.min.x, b.max.x, b.min.z, b.max.z),
                    "seed {seed}: {:?} leaves the room",
                    a.kind
                );
                assert!(b.min.y >= room.floor_y - 1e-5 && b.max.y <= room.ceiling_y + 1e-5);
                for other in &room.objects[i + 1..] {
                    let rug_pair = a.kind == ObjectKind::Rug || other.kind == ObjectKind::Rug;
                    if rug_pair {
                        // Things stand on rugs, never in them.
                        let (rug, thing) = if a.kind == ObjectKind::Rug {
                            (a, other)
                        } else {
                            (other, a)
                        };
                        if rug.bounds.overlaps(&thing.bounds, 0.0) {
                            assert!(thing.bounds.min.y >= rug.bounds.max.y, "seed {seed}");
                        }
                    } else {
                        assert!(
                            !a.bounds.overlaps(&other.bounds, 0.0),
                            "seed {seed}: {:?} {:?}",
                            a.kind,
                            other.kind
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn same_seed_same_room() {
        assert_eq!(generate(5).room, generate(5).room);
        assert_ne!(generate(5).room, generate(6).room);
    }
}

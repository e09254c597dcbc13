//! A room as the tracer sees it: a Manhattan floor plan extruded between floor and ceiling,
//! openings (doors, windows) on its walls, objects (furniture and lamp fixtures) made of
//! primitives, and the lights.
//!
//! Everything is in VISPI's world frame (`pano::equirect`), camera at the origin: the floor is the plane
//! `y = floor_y < 0`, the ceiling `y = ceiling_y > 0`. The floor plan is a grid of cells, each
//! inside the room or not; walls are the maximal straight runs of boundary between an inside and
//! an outside cell, facing inward. Because the camera is inside and the walls close the room,
//! the floor and ceiling can be intersected as infinite planes: a ray that would meet either
//! outside the plan meets a wall first.
//!
//! Doors and windows lie *in* their wall's plane, so depth at a door is the wall's depth and the
//! labels are decided by where on the wall a ray lands. A window's glass is an area light with
//! the sky's radiance, and sunlight enters only through glass: a sun shadow ray whose first
//! structural hit is glass has left the room.

use glam::{Vec3, Vec3A};
use pano::nyu40;
use serde::{Deserialize, Serialize};

use crate::shape::{Aabb, Ray, Shape};
use crate::texture::Material;

/// Offset of a secondary ray's origin along the surface normal, metres: far above the f32
/// rounding of coordinates within 10 m (~1e-6 m), far below any modelled detail (5 mm).
pub const RAY_OFFSET_M: f32 = 2e-4;

/// The room's footprint: cell `(i, j)` spans `xs[i]..xs[i+1]` × `zs[j]..zs[j+1]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FloorPlan {
    pub xs: Vec<f32>,
    pub zs: Vec<f32>,
    /// Row-major over `(i, j)`: `inside[j * (xs.len() - 1) + i]`.
    pub inside: Vec<bool>,
}

impl FloorPlan {
    pub fn rect(min_x: f32, max_x: f32, min_z: f32, max_z: f32) -> Self {
        FloorPlan {
            xs: vec![min_x, max_x],
            zs: vec![min_z, max_z],
            inside: vec![true],
        }
    }

    fn cols(&self) -> usize {
        self.xs.len() - 1
    }

    fn rows(&self) -> usize {
        self.zs.len() - 1
    }

    pub fn cell_inside(&self, i: isize, j: isize) -> bool {
        i >= 0
            && j >= 0
            && (i as usize) < self.cols()
            && (j as usize) < self.rows()
            && self.inside[j as usize * self.cols() + i as usize]
    }

    /// Whether the open rectangle `[x0, x1] × [z0, z1]` lies inside the room.
    pub fn contains_rect(&self, x0: f32, x1: f32, z0: f32, z1: f32) -> bool {
        if x0 < self.xs[0] || z0 < self.zs[0] || x1 > self.xs[self.cols()] {
            return false;
        }
        if z1 > self.zs[self.rows()] {
            return false;
        }
        for j in 0..self.rows() {
            for i in 0..self.cols() {
                let overlaps = x0 < self.xs[i + 1]
                    && self.xs[i] < x1
                    && z0 < self.zs[j + 1]
                    && self.zs[j] < z1;
                if overlaps && !self.inside[j * self.cols() + i] {
                    return false;
                }
            }
        }
        true
    }

    /// The walls: maximal runs of cell boundary with the inside on one side only. Walls of
    /// constant x (normal ±X) lie on column boundaries, walls of constant z on row boundaries.
    pub fn walls(&self) -> Vec<Wall> {
        let mut walls = Vec::new();
        for axis in [Axis::X, Axis::Z] {
            let (lines, along) = match axis {
                Axis::X => (&self.xs, &self.zs),
                Axis::Z => (&self.zs, &self.xs),
            };
            // Whether the cell at position `k` along boundary `line`, on its larger-coordinate
            // side (`after`) or its smaller one, is inside.
            let cell = |line: usize, k: usize, after: bool| {
                let l = line as isize - isize::from(!after);
                match axis {
                    Axis::X => self.cell_inside(l, k as isize),
                    Axis::Z => self.cell_inside(k as isize, l),
                }
            };
            for (line, &at) in lines.iter().enumerate() {
                for inward in [1.0f32, -1.0] {
                    let mut run: Option<(f32, f32)> = None;
                    for k in 0..along.len() {
                        // Inward +1: the inside is the cell on the larger-coordinate side.
                        let is_wall = k + 1 < along.len() && {
                            let (before, after) = (cell(line, k, false), cell(line, k, true));
                            if inward > 0.0 {
                                after && !before
                            } else {
                                before && !after
                            }
                        };
                        run = match (run, is_wall) {
                            (None, true) => Some((along[k], along[k + 1])),
                            (Some((lo, _)), true) => Some((lo, along[k + 1])),
                            (Some((lo, hi)), false) => {
                                walls.push(Wall::new(axis, at, lo, hi, inward));
                                None
                            }
                            (None, false) => None,
                        };
                    }
                }
            }
        }
        walls
    }
}

/// A horizontal world axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axis {
    X,
    Z,
}

/// A vertical wall: the plane `{axis} = pos`, spanning `lo..hi` along the other horizontal axis
/// and floor to ceiling, facing `inward` (±1) along `axis`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub axis: Axis,
    pub pos: f32,
    pub lo: f32,
    pub hi: f32,
    pub inward: f32,
}

impl Wall {
    fn new(axis: Axis, pos: f32, lo: f32, hi: f32, inward: f32) -> Self {
        Wall {
            axis,
            pos,
            lo,
            hi,
            inward,
        }
    }

    pub fn length(&self) -> f32 {
        self.hi - self.lo
    }

    /// The unit normal facing into the room.
    pub fn normal(&self) -> Vec3 {
        match self.axis {
            Axis::X => Vec3::new(self.inward, 0.0, 0.0),
            Axis::Z => Vec3::new(0.0, 0.0, self.inward),
        }
    }

    /// The world point at `s` along the wall (its own coordinate) and height `y`.
    pub fn point(&self, s: f32, y: f32) -> Vec3 {
        match self.axis {
            Axis::X => Vec3::new(self.pos, y, s),
            Axis::Z => Vec3::new(s, y, self.pos),
        }
    }

    /// The coordinate along the wall of a point.
    pub fn along(&self, p: Vec3A) -> f32 {
        match self.axis {
            Axis::X => p.z,
            Axis::Z => p.x,
        }
    }

    fn axis_index(&self) -> usize {
        match self.axis {
            Axis::X => 0,
            Axis::Z => 2,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum OpeningKind {
    Door,
    Window,
}

/// A door or window on wall `wall`: `lo..hi` along the wall, `bottom_y..top_y` in height.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Opening {
    pub kind: OpeningKind,
    pub wall: usize,
    pub lo: f32,
    pub hi: f32,
    pub bottom_y: f32,
    pub top_y: f32,
    /// The door leaf, or the window frame.
    pub material: Material,
    /// Linear radiance of a window's glass (the sky seen through it); zero for doors.
    pub radiance: Vec3,
}

/// Width of a window's frame and of its central mullion, metres.
pub const WINDOW_FRAME_M: f32 = 0.05;

impl Opening {
    /// The emitting (glass) area.
    pub fn area_m2(&self) -> f32 {
        self.panes()
            .iter()
            .map(|(lo, hi, b, t)| (hi - lo).max(0.0) * (t - b).max(0.0))
            .sum()
    }

    /// Whether a point on the window (`s` along the wall, height `y`) is glass rather than frame:
    /// a frame around the edge and one vertical mullion in the middle.
    pub fn is_glass(&self, s: f32, y: f32) -> bool {
        let f = WINDOW_FRAME_M;
        let mid = 0.5 * (self.lo + self.hi);
        s > self.lo + f
            && s < self.hi - f
            && y > self.bottom_y + f
            && y < self.top_y - f
            && (s - mid).abs() > 0.5 * f
    }

    /// The window's two panes of glass, each as `(lo, hi, bottom_y, top_y)` in wall coordinates
    /// (the same region [`Opening::is_glass`] accepts).
    pub fn panes(&self) -> [(f32, f32, f32, f32); 2] {
        let f = WINDOW_FRAME_M;
        let mid = 0.5 * (self.lo + self.hi);
        let (b, t) = (self.bottom_y + f, self.top_y - f);
        [
            (self.lo + f, mid - 0.5 * f, b, t),
            (mid + 0.5 * f, self.hi - f, b, t),
        ]
    }
}

/// One solid piece of an object.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Part {
    pub shape: Shape,
    pub material: Material,
    /// NYU40 id.
    pub label: u8,
    /// Linear radiance the camera sees (lamp shades); bounce rays ignore it, because the lamp's
    /// light is already carried by its point or spot light.
    pub emission: Vec3,
    /// Whether the part blocks light (a lamp's shade does not block its own bulb).
    pub casts_shadow: bool,
}

/// What an object is, for the ground truth and for placement rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObjectKind {
    Bed,
    Sofa,
    Table,
    Chair,
    Shelves,
    Cabinet,
    Plant,
    Rug,
    CeilingLamp,
    WallLamp,
    FloorLamp,
}

impl ObjectKind {
    /// Furniture that the emptied room lacks. Lamps are fixtures and stay (the bundle's convention, `pano::bundle`: the empty
    /// room's semantics include lamps).
    pub fn is_clutter(self) -> bool {
        !matches!(
            self,
            ObjectKind::CeilingLamp | ObjectKind::WallLamp | ObjectKind::FloorLamp
        )
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Object {
    pub kind: ObjectKind,
    pub parts: Vec<Part>,
    pub bounds: Aabb,
}

impl Object {
    /// An object from its parts; `None` when it has none.
    pub fn new(kind: ObjectKind, parts: Vec<Part>) -> Option<Self> {
        let bounds = parts
            .iter()
            .map(|p| p.shape.bounds())
            .reduce(|a, b| a.union(&b))?;
        Some(Object {
            kind,
            parts,
            bounds,
        })
    }
}

/// A light with a position. Intensities are linear radiometric W/sr per colour channel (any
/// consistent unit: exposure maps them to the image).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Light {
    Point {
        position: Vec3,
        intensity: Vec3,
    },
    /// Full intensity within `cos_inner` of `direction`, none beyond `cos_outer`, smooth between.
    Spot {
        position: Vec3,
        direction: Vec3,
        intensity: Vec3,
        cos_inner: f32,
        cos_outer: f32,
    },
}

/// Sunlight: a distant source in `dir_to_sun` with `irradiance` (W/m² per channel) on a surface
/// facing it. It reaches the room only through window glass.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sun {
    pub dir_to_sun: Vec3,
    pub irradiance: Vec3,
}

/// Everything the renderer needs. `walls` is derived from `plan` ([`Room::new`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Room {
    pub plan: FloorPlan,
    pub floor_y: f32,
    pub ceiling_y: f32,
    pub walls: Vec<Wall>,
    pub openings: Vec<Opening>,
    pub objects: Vec<Object>,
    pub lights: Vec<Light>,
    pub sun: Option<Sun>,
    pub wall_material: Material,
    pub floor_material: Material,
    pub ceiling_material: Material,
}

/// What a surface is, for shading and signals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface {
    Wall { wall: u16, opening: Option<u16> },
    Floor,
    Ceiling,
    Part { object: u16, part: u16 },
}

/// The nearest surface along a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub point: Vec3A,
    /// Unit normal facing the ray's origin side.
    pub normal: Vec3A,
    pub surface: Surface,
    pub label: u8,
    pub clutter: bool,
}

/// The optical properties of a hit point.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceOptics {
    /// Diffuse reflectance used for lighting (zero for glass, which only emits).
    pub reflectance: Vec3A,
    /// Albedo reported in the albedo signal.
    pub albedo: Vec3A,
    /// Radiance a camera ray sees emitted.
    pub emission: Vec3A,
    pub is_glass: bool,
}

/// Albedo reported for window glass (a pale sky tint; it reflects nothing in the lighting).
const GLASS_ALBEDO: Vec3A = Vec3A::new(0.8, 0.85, 0.9);

impl Room {
    /// A room over `plan` with no openings, objects or lights.
    pub fn new(
        plan: FloorPlan,
        floor_y: f32,
        ceiling_y: f32,
        wall_material: Material,
        floor_material: Material,
        ceiling_material: Material,
    ) -> Self {
        let walls = plan.walls();
        Room {
            plan,
            floor_y,
            ceiling_y,
            walls,
            openings: Vec::new(),
            objects: Vec::new(),
            lights: Vec::new(),
            sun: None,
            wall_material,
            floor_material,
            ceiling_material,
        }
    }

    pub fn windows(&self) -> impl Iterator<Item = &Opening> {
        self.openings
            .iter()
            .filter(|o| o.kind == OpeningKind::Window)
    }

    /// The nearest structural hit (walls, floor, ceiling) with `t < t_max`.
    fn trace_structure(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_best = t_max;
        for (i, wall) in self.walls.iter().enumerate() {
            let a = wall.axis_index();
            let d = ray.dir[a];
            // Only the inner face: the ray must travel against the inward normal.
            if d * wall.inward >= 0.0 {
                continue;
            }
            let t = (wall.pos - ray.origin[a]) * ray.inv_dir[a];
            if t <= 0.0 || t >= t_best {
                continue;
            }
            let p = ray.at(t);
            let s = wall.along(p);
            if s < wall.lo || s > wall.hi || p.y < self.floor_y || p.y > self.ceiling_y {
                continue;
            }
            t_best = t;
            best = Some(Hit {
                t,
                point: p,
                normal: Vec3A::from(wall.normal()),
                surface: Surface::Wall {
                    wall: i as u16,
                    opening: None,
                },
                label: nyu40::WALL,
                clutter: false,
            });
        }
        for (plane_y, normal, surface, label) in [
            (self.floor_y, Vec3A::Y, Surface::Floor, nyu40::FLOOR),
            (
                self.ceiling_y,
                Vec3A::NEG_Y,
                Surface::Ceiling,
                nyu40::CEILING,
            ),
        ] {
            if ray.dir.y * normal.y >= 0.0 {
                continue;
            }
            let t = (plane_y - ray.origin.y) * ray.inv_dir.y;
            if t > 0.0 && t < t_best {
                t_best = t;
                let mut point = ray.at(t);
                point.y = plane_y;
                best = Some(Hit {
                    t,
                    point,
                    normal,
                    surface,
                    label,
                    clutter: false,
                });
            }
        }
        // Openings only change what a wall hit is, never where it is.
        if let Some(hit) = &mut best
            && let Surface::Wall { wall, opening } = &mut hit.surface
        {
            {
                let s = self.walls[*wall as usize].along(hit.point);
                for (k, o) in self.openings.iter().enumerate() {
                    if o.wall == *wall as usize
                        && s >= o.lo
                        && s <= o.hi
                        && hit.point.y >= o.bottom_y
                        && hit.point.y <= o.top_y
                    {
                        *opening = Some(k as u16);
                        hit.label = match o.kind {
                            OpeningKind::Door => nyu40::DOOR,
                            OpeningKind::Window => nyu40::WINDOW,
                        };
                        break;
                    }
                }
            }
        }
        best
    }

    /// The nearest hit along `ray` before `t_max`; with `clutter` false the room is emptied.
    pub fn trace(&self, ray: &Ray, t_max: f32, clutter: bool) -> Option<Hit> {
        let mut best = self.trace_structure(ray, t_max);
        let mut t_best = best.map_or(t_max, |h| h.t);
        for (oi, object) in self.objects.iter().enumerate() {
            let is_clutter = object.kind.is_clutter();
            if (is_clutter && !clutter) || !object.bounds.hit_by(ray, t_best) {
                continue;
            }
            for (pi, part) in object.parts.iter().enumerate() {
                if let Some((t, n)) = part.shape.intersect(ray, t_best) {
                    t_best = t;
                    let normal = if n.dot(ray.dir) > 0.0 { -n } else { n };
                    best = Some(Hit {
                        t,
                        point: ray.at(t),
                        normal,
                        surface: Surface::Part {
                            object: oi as u16,
                            part: pi as u16,
                        },
                        label: part.label,
                        clutter: is_clutter,
                    });
                }
            }
        }
        best
    }

    /// Whether any light-blocking object part lies on the ray before `t_max`. Structure is not
    /// tested: shadow rays run between two points that see each other through the room's
    /// interior unless a wall of a non-convex plan is in the way, which `walls_block` checks.
    fn objects_block(&self, ray: &Ray, t_max: f32, clutter: bool) -> bool {
        self.objects_of_kind_block(ray, t_max, |is_clutter| clutter || !is_clutter)
    }

    /// [`Room::objects_block`] over the objects whose clutter flag passes `include`.
    fn objects_of_kind_block(&self, ray: &Ray, t_max: f32, include: impl Fn(bool) -> bool) -> bool {
        self.objects.iter().any(|object| {
            include(object.kind.is_clutter())
                && object.bounds.hit_by(ray, t_max)
                && object
                    .parts
                    .iter()
                    .any(|p| p.casts_shadow && p.shape.intersect(ray, t_max).is_some())
        })
    }

    /// Whether a wall cuts the segment (only possible in a non-convex plan).
    fn walls_block(&self, ray: &Ray, t_max: f32) -> bool {
        self.walls.iter().any(|wall| {
            let a = wall.axis_index();
            if ray.dir[a] * wall.inward >= 0.0 {
                return false;
            }
            let t = (wall.pos - ray.origin[a]) * ray.inv_dir[a];
            if t <= 0.0 || t >= t_max {
                return false;
            }
            let p = ray.at(t);
            let s = wall.along(p);
            s >= wall.lo && s <= wall.hi && p.y >= self.floor_y && p.y <= self.ceiling_y
        })
    }

    /// Whether the segment from `ray.origin` to `ray.at(t_max)` is blocked.
    pub fn occluded(&self, ray: &Ray, t_max: f32, clutter: bool) -> bool {
        (self.plan.inside.iter().any(|inside| !inside) && self.walls_block(ray, t_max))
            || self.objects_block(ray, t_max, clutter)
    }

    /// [`Room::occluded`] for the full and the empty room at once: `(full, empty)`. The empty
    /// room's blockers are tested first; clutter only when they leave the way open.
    pub fn occluded_both(&self, ray: &Ray, t_max: f32) -> (bool, bool) {
        let empty = (self.plan.inside.iter().any(|inside| !inside) && self.walls_block(ray, t_max))
            || self.objects_of_kind_block(ray, t_max, |is_clutter| !is_clutter);
        let full = empty || self.objects_of_kind_block(ray, t_max, |is_clutter| is_clutter);
        (full, empty)
    }

    /// [`Room::sun_reaches`] for the full and the empty room at once: `(full, empty)`.
    pub fn sun_reaches_both(&self, ray: &Ray) -> (bool, bool) {
        let Some(t) = self.sun_exit(ray) else {
            return (false, false);
        };
        let empty = !self.objects_of_kind_block(ray, t, |is_clutter| !is_clutter);
        let full = empty && !self.objects_of_kind_block(ray, t, |is_clutter| is_clutter);
        (full, empty)
    }

    /// The distance at which `ray` leaves the room through window glass, `None` when its first
    /// structural hit is not glass.
    fn sun_exit(&self, ray: &Ray) -> Option<f32> {
        let hit = self.trace_structure(ray, f32::INFINITY)?;
        let Surface::Wall {
            wall,
            opening: Some(k),
        } = hit.surface
        else {
            return None;
        };
        let o = &self.openings[k as usize];
        (o.kind == OpeningKind::Window
            && o.is_glass(self.walls[wall as usize].along(hit.point), hit.point.y))
        .then_some(hit.t)
    }

    /// Whether sunlight reaches along `ray` (towards the sun): its first structural hit is
    /// window glass and no object blocks the way there.
    pub fn sun_reaches(&self, ray: &Ray, clutter: bool) -> bool {
        self.sun_exit(ray)
            .is_some_and(|t| !self.objects_block(ray, t, clutter))
    }

    /// What a hit shows: window glass, or a material with its own emission (lamp parts glow).
    fn seen(&self, hit: &Hit) -> Seen<'_> {
        let matte = |material| Seen::Matte {
            material,
            emission: Vec3A::ZERO,
        };
        match hit.surface {
            Surface::Floor => matte(&self.floor_material),
            Surface::Ceiling => matte(&self.ceiling_material),
            Surface::Wall { opening: None, .. } => matte(&self.wall_material),
            Surface::Wall {
                wall,
                opening: Some(k),
            } => {
                let o = &self.openings[k as usize];
                let s = self.walls[wall as usize].along(hit.point);
                if o.kind == OpeningKind::Window && o.is_glass(s, hit.point.y) {
                    Seen::Glass(o)
                } else {
                    matte(&o.material)
                }
            }
            Surface::Part { object, part } => {
                let p = &self.objects[object as usize].parts[part as usize];
                Seen::Matte {
                    material: &p.material,
                    emission: Vec3A::from(p.emission),
                }
            }
        }
    }

    /// The mean diffuse reflectance of the material at a hit (see [`Material::mean_albedo`]);
    /// `None` for window glass, which reflects nothing.
    pub fn mean_reflectance(&self, hit: &Hit) -> Option<Vec3A> {
        match self.seen(hit) {
            Seen::Glass(_) => None,
            Seen::Matte { material, .. } => Some(Vec3A::from(material.mean_albedo())),
        }
    }

    /// The optics at a hit.
    pub fn optics(&self, hit: &Hit) -> SurfaceOptics {
        match self.seen(hit) {
            Seen::Glass(o) => SurfaceOptics {
                reflectance: Vec3A::ZERO,
                albedo: GLASS_ALBEDO,
                emission: Vec3A::from(o.radiance),
                is_glass: true,
            },
            Seen::Matte { material, emission } => {
                let a = material.albedo(hit.point, hit.normal);
                SurfaceOptics {
                    reflectance: a,
                    albedo: a,
                    emission,
                    is_glass: false,
                }
            }
        }
    }
}

/// See [`Room::seen`].
enum Seen<'a> {
    Glass(&'a Opening),
    Matte {
        material: &'a Material,
        emission: Vec3A,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l_plan() -> FloorPlan {
        // 2 × 2 cells with the (+x, +z) cell cut away.
        FloorPlan {
            xs: vec![-2.0, 1.0, 3.0],
            zs: vec![-3.0, 1.0, 2.0],
            inside: vec![true, true, true, false],
        }
    }

    #[test]
    fn walls_of_an_l_room_close_it() {
        let walls = l_plan().walls();
        // An L has six sides.
        assert_eq!(walls.len(), 6, "{walls:?}");
        let perimeter: f32 = walls.iter().map(Wall::length).sum();
        assert!((perimeter - 2.0 * (5.0 + 5.0)).abs() < 1e-5);
        // Every wall faces the inside: a point just inside its middle is in the plan.
        let plan = l_plan();
        for w in &walls {
            let mid = w.point(0.5 * (w.lo + w.hi), 0.0) + w.normal() * 0.01;
            assert!(
                plan.contains_rect(mid.x - 1e-3, mid.x + 1e-3, mid.z - 1e-3, mid.z + 1e-3),
                "{w:?}"
            );
        }
    }

    #[test]
    fn contains_rect_respects_the_notch() {
        let plan = l_plan();
        assert!(plan.contains_rect(-1.0, 0.5, -2.0, 1.5));
        assert!(!plan.contains_rect(0.5, 1.5, 1.2, 1.8));
        assert!(!plan.contains_rect(-2.5, 0.0, 0.0, 0.5));
    }
}

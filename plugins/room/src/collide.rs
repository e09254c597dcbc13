//! Collision queries against the layout and between pieces of furniture.
//!
//! The editor's drag runs these every frame: a box pair takes well under a microsecond, a pair of
//! 32-vertex hulls some microseconds, a resolution against a furnished room some tens (see
//! `examples/collide_bench.rs`); none allocates beyond a small buffer or two.
//!
//! **Shapes.** A piece of furniture is a [`Collider`]: an oriented box ([`Obb`]) or a convex hull
//! ([`PosedHull`], a [`ConvexHull`] built once from a mesh's vertices in the mesh's own frame and
//! posed into the world by a translation, rotation and scale, the three fields of Bevy's
//! `Transform`). Both are convex, so two pieces overlap exactly when no *separating axis* exists:
//! a direction along which their projections are disjoint (the separating axis theorem). For two
//! convex polytopes it suffices to try the face normals of each and the cross products of one edge
//! of each. The same axes give the *minimum translation vector* (MTV): the shortest move of `A`
//! that ends the overlap is along the axis where the projections overlap least, by that overlap.
//! For two boxes the 15 axes (3 + 3 face normals, 3 × 3 edge crosses) are tested directly; for
//! hulls, edge pairs are first pruned on the Gauss map: only pairs whose arcs cross form a face of
//! the Minkowski difference, and only those can carry the answer (D. Gregorius, "The Separating
//! Axis Test between Convex Polyhedra", GDC 2013). Both are exact: the MTV is the penetration
//! depth, the distance from the origin to the boundary of `A − B` (for hulls, up to the
//! flattening of faces that are coplanar within 0.08°).
//!
//! **The room.** Floor and ceiling are half-spaces: a piece is pushed vertically. The walls form a
//! polygon that may be non-convex (L, T, U rooms), so a wall is not an infinite half-plane: the
//! half-plane behind the inner wall of an L cuts through the other arm. Instead each wall is a
//! *slab*, the rectangle swept outward from the wall segment as far as the free space behind it
//! reaches (up to the next wall met behind it, or without limit). Slabs lie outside the room, and
//! together they cover the outside everywhere near the walls, except the wedges outside convex
//! corners, which a piece that overlaps the room cannot reach without crossing a slab (a piece
//! dragged wholly out there is first brought to the nearest wall). A piece's
//! horizontal footprint (the 2D convex hull of its vertices projected on `xz`) is tested against
//! each slab and pushed out along that wall's inward normal only: pushing along a slab's end
//! faces would slide a piece sideways through the neighbouring wall. The walls are resolved one at
//! a time, the smallest push first (at a reflex corner a piece overlaps both walls' slabs, and the
//! smaller push is the one out of the wall it actually went into), for a few passes, until nothing
//! penetrates.
//!
//! **Resolution** against the room and other pieces together alternates pushes out of other
//! pieces (their MTVs, which may point up: a piece dropped onto a table is lifted) with a room
//! pass last, so the room always wins. Once the room has pushed back from a wall (or the floor),
//! a push out of a piece that points into that wall is replaced by the shortest exit that does
//! not (along the wall, or away from it), so a chair squeezed between a wall and a cabinet slides
//! out sideways. When no placement is found (a piece larger than the room, or wedged between
//! pieces), it returns the best placement it saw, with `resolved == false`.
//!
//! **Snapping.** [`RoomCollider::snap_to_floor`] puts the lowest point on the floor.
//! [`RoomCollider::snap_to_wall`] is Sweet Home 3D's magnetism: the nearest wall turns the piece
//! about +Y so that its front (local +Z, glTF's convention: "the front of a glTF asset faces +Z")
//! faces into the room and its back touches the wall.
//!
//! **Conventions.** World frame as everywhere in VISPI: metres, right-handed, +Y up. Footprints
//! and walls live in the plane `(x, z)`, written as `Vec2::new(x, z)`. A [`Penetration`] is
//! always the move of the *first* argument out of the second. Two shapes within
//! [`CONTACT_TOLERANCE_M`] of each other count as touching, not penetrating.
//!
//! **From Bevy.** `Obb::from_local_aabb(t.translation, t.rotation, t.scale, aabb_min, aabb_max)`
//! and `PosedHull::new(&hull, t.translation, t.rotation, t.scale)` take a `Transform`'s fields
//! (glam is the version Bevy re-exports); [`WallSnap::apply`] maps a snap back onto them.
//!
//! **Invalid input.** Constructors ([`Obb::new`], [`ConvexHull::from_points`], [`PosedHull::new`],
//! [`RoomCollider::new`]) and the room queries return [`CollideError`] for non-finite numbers,
//! negative extents or too few corners. The pairwise queries ([`Collider::penetration`],
//! [`obb_penetration`]) return `None` when an input is not finite. Nothing here panics on input.

mod footprint;
mod hull;
mod obb;
mod room;
mod sat;

pub use footprint::Footprint;
pub use hull::{ConvexHull, MAX_HULL_VERTICES, PosedHull};
pub use obb::{Obb, obb_penetration};
pub use room::{Resolution, RoomCollider, WallSnap};

use glam::Vec3;

/// Below this depth two shapes count as touching, not penetrating, m. Room coordinates reach
/// ~10 m, where an f32 ulp is ~1e-6 m; ten ulps absorb the rounding of a push just applied, so
/// that a piece moved exactly out of a wall is not found inside it again on the next pass.
pub const CONTACT_TOLERANCE_M: f32 = 1e-5;

/// What is wrong with the input of a collision query. Each variant names the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CollideError {
    /// A coordinate, extent, rotation or distance is NaN or infinite.
    #[error("{what}: expected finite numbers, found {value}")]
    NonFinite { what: &'static str, value: String },
    /// A box half extent is negative.
    #[error("box half extents {half_extents_m:?} m: expected every component ≥ 0")]
    NegativeExtent { half_extents_m: Vec3 },
    /// A rotation quaternion has (near) zero length and gives no rotation.
    #[error("rotation {rotation:?}: expected a unit quaternion, found length {length}")]
    BadRotation { rotation: [f32; 4], length: f32 },
    /// A scale component is (near) zero: the shape would be flat and its normals undefined.
    #[error("scale {scale:?}: expected every component non-zero (|s| ≥ {min})")]
    DegenerateScale { scale: Vec3, min: f32 },
    /// No points to build a hull from.
    #[error("convex hull: no points given")]
    NoPoints,
    /// The layout has fewer than three usable corners.
    #[error("layout: {found} distinct wall corners, at least 3 are needed for a room")]
    TooFewCorners { found: usize },
    /// The corners are clockwise (or the polygon has no area): the layout convention is violated.
    #[error(
        "layout: wall polygon has signed area {signed_area_m2} m²; expected > 0 (corners \
         counter-clockwise in (x, z), see layout.rs)"
    )]
    NotCounterClockwise { signed_area_m2: f32 },
    /// The floor is not below the ceiling.
    #[error("layout: floor_y {floor_y} m must be below ceiling_y {ceiling_y} m")]
    FloorAboveCeiling { floor_y: f32, ceiling_y: f32 },
    /// A distance argument is negative.
    #[error("{what} = {value} m: expected a distance ≥ 0")]
    NegativeDistance { what: &'static str, value: f32 },
}

/// How to move the first shape of a query out of the second: along the unit `normal` by
/// `depth_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Penetration {
    /// Unit direction in the world frame in which the first shape must move.
    pub normal: Vec3,
    /// How far, m (≥ 0).
    pub depth_m: f32,
}

impl Penetration {
    /// The minimum translation vector, `normal * depth_m`, in the world frame.
    pub fn translation(&self) -> Vec3 {
        self.normal * self.depth_m
    }

    /// The same contact seen from the second shape.
    pub fn reversed(&self) -> Penetration {
        Penetration {
            normal: -self.normal,
            depth_m: self.depth_m,
        }
    }

    /// `Some(self)` when every number is finite; the pairwise queries answer `None` for NaN input.
    fn finite(self) -> Option<Penetration> {
        (self.normal.is_finite() && self.depth_m.is_finite()).then_some(self)
    }
}

/// A piece of furniture in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Collider {
    Box(Obb),
    Hull(PosedHull),
}

impl Collider {
    /// The point of the shape farthest along `dir_in_world` (any length; zero gives some point
    /// of the shape).
    pub fn support(&self, dir_in_world: Vec3) -> Vec3 {
        match self {
            Collider::Box(b) => b.support(dir_in_world),
            Collider::Hull(h) => h.support(dir_in_world),
        }
    }

    /// The world-frame axis-aligned bounding box `(min, max)`, m.
    pub fn aabb(&self) -> (Vec3, Vec3) {
        match self {
            Collider::Box(b) => b.aabb(),
            Collider::Hull(h) => h.aabb(),
        }
    }

    /// Moves the shape by `by_m` (world frame).
    pub fn translate(&mut self, by_m: Vec3) {
        match self {
            Collider::Box(b) => b.centre += by_m,
            Collider::Hull(h) => h.translate(by_m),
        }
    }

    /// A copy moved by `by_m`.
    pub fn translated(&self, by_m: Vec3) -> Collider {
        let mut c = self.clone();
        c.translate(by_m);
        c
    }

    /// The point the shape turns about in [`RoomCollider::snap_to_wall`]: the box centre, or the
    /// hull's pose translation (the Bevy `Transform::translation` it was posed with).
    pub fn pivot(&self) -> Vec3 {
        match self {
            Collider::Box(b) => b.centre,
            Collider::Hull(h) => h.pivot(),
        }
    }

    /// The shape's rotation (world from local).
    pub fn rotation(&self) -> glam::Quat {
        match self {
            Collider::Box(b) => b.rotation,
            Collider::Hull(h) => h.rotation(),
        }
    }

    /// The horizontal footprint: the convex hull of the shape projected on `(x, z)`.
    pub fn footprint(&self) -> Footprint {
        match self {
            Collider::Box(b) => Footprint::from_points(b.corners().iter().copied()),
            Collider::Hull(h) => Footprint::from_points(h.vertices().iter().copied()),
        }
    }

    /// Checks that every number is finite and the box extents are non-negative.
    pub fn validate(&self) -> Result<(), CollideError> {
        match self {
            Collider::Box(b) => b.validate(),
            Collider::Hull(h) => h.validate(),
        }
    }

    /// How to move `self` out of `other`, or `None` when they are separated or merely touching
    /// (or an input is not finite). Exact for every pair of shapes: box–box by the 15 box axes,
    /// anything with a hull by face normals and Gauss-map-pruned edge pairs.
    pub fn penetration(&self, other: &Collider) -> Option<Penetration> {
        match (self, other) {
            (Collider::Box(a), Collider::Box(b)) => obb_penetration(a, b),
            (Collider::Box(a), Collider::Hull(b)) => {
                sat::penetration(&sat::BoxPolytope::new(a).view(), &b.view())
            }
            (Collider::Hull(a), Collider::Box(b)) => {
                sat::penetration(&a.view(), &sat::BoxPolytope::new(b).view())
            }
            (Collider::Hull(a), Collider::Hull(b)) => sat::penetration(&a.view(), &b.view()),
        }
    }

    /// How far `self` must move along `dir_in_world` (normalised here) to leave `other`: the
    /// exact exit of the ray from the Minkowski difference, over the same axes as
    /// [`Collider::penetration`]. `None` when separated, touching, `dir_in_world` is zero, or an
    /// input is not finite.
    pub fn penetration_along(&self, other: &Collider, dir_in_world: Vec3) -> Option<f32> {
        let dir = dir_in_world.try_normalize()?;
        match (self, other) {
            (Collider::Box(a), Collider::Box(b)) => obb::obb_penetration_along(a, b, dir),
            (Collider::Box(a), Collider::Hull(b)) => {
                sat::penetration_along(&sat::BoxPolytope::new(a).view(), &b.view(), dir)
            }
            (Collider::Hull(a), Collider::Box(b)) => {
                sat::penetration_along(&a.view(), &sat::BoxPolytope::new(b).view(), dir)
            }
            (Collider::Hull(a), Collider::Hull(b)) => {
                sat::penetration_along(&a.view(), &b.view(), dir)
            }
        }
    }
}

impl From<Obb> for Collider {
    fn from(b: Obb) -> Self {
        Collider::Box(b)
    }
}

impl From<PosedHull> for Collider {
    fn from(h: PosedHull) -> Self {
        Collider::Hull(h)
    }
}

/// `Err(NonFinite)` naming `what` unless every component is finite.
fn check_finite(what: &'static str, values: &[f32]) -> Result<(), CollideError> {
    match values.iter().find(|v| !v.is_finite()) {
        None => Ok(()),
        Some(v) => Err(CollideError::NonFinite {
            what,
            value: format!("{v}"),
        }),
    }
}

#[cfg(test)]
mod tests;

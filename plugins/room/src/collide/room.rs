//! Furniture against the room: floor, ceiling and wall slabs; resolution and snapping.
//!
//! See the parent module for why walls are slabs and why the smallest push goes first. The slab
//! of a wall reaches outward until the nearest other wall behind it (ignoring the walls that
//! merely start at its ends), or without limit when nothing is behind it, so that a piece dragged
//! far out through a wall is still pulled back through it. A piece whose footprint centre lies
//! outside the polygon altogether (out past a convex corner, where no slab reaches) is first
//! moved so that centre lies on the nearest wall; the slabs do the rest.
//!
//! Limits: the polygon must be simple (not checked). A wall meeting its neighbour at a reflex
//! corner sharper than a right angle (an interior angle above 270°, a spike into the room) has
//! that neighbour behind it near the corner, so its slab is cut to the gap at the corner, next
//! to nothing: such a wall barely holds furniture back. Openings are ignored: doors and windows
//! are wall as far as furniture is concerned.

use glam::{Quat, Vec2, Vec3};

use super::footprint::closest_on_segment;
use super::{CONTACT_TOLERANCE_M, CollideError, Collider, Footprint, Penetration, check_finite};
use crate::layout::Layout;

/// Walls shorter than this join duplicate corners and are dropped, m.
const MIN_WALL_LENGTH_M: f32 = 1e-4;

/// Other walls within this distance of a wall's ends, measured along it, do not bound its slab:
/// at a reflex corner the next wall starts at the end and runs straight out behind it, m.
const SLAB_END_INSET_M: f32 = 1e-4;

/// Wall pushes per room pass. A piece in a corner needs two; more means walls fight (a piece
/// wider than a corridor), and the best placement seen is returned.
const MAX_WALL_PASSES: usize = 8;

/// Rounds of (push out of furniture, push out of the room) in [`RoomCollider::resolve`].
const MAX_RESOLVE_PASSES: usize = 8;

/// Walls whose distances to a piece differ by less than this tie in
/// [`RoomCollider::snap_to_wall`]; the one the piece's back already faces wins, m.
const SNAP_TIE_M: f32 = 1e-3;

/// A wall segment with its slab.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Wall {
    /// Index in `Layout::walls` (wall `i` runs from corner `i` to `i + 1`).
    index: usize,
    start: Vec2,
    dir: Vec2,
    inward: Vec2,
    length_m: f32,
    /// How far the slab reaches behind the wall, m (infinite: nothing behind).
    depth_m: f32,
}

impl Wall {
    fn end(&self) -> Vec2 {
        self.start + self.dir * self.length_m
    }

    /// How far `fp` must move along the inward normal to leave this wall's slab (0: not in it).
    fn push(&self, fp: &Footprint) -> f32 {
        let inset = CONTACT_TOLERANCE_M;
        let Some((s_min, s_max)) = fp.band_range(
            self.start,
            self.dir,
            self.inward,
            inset,
            self.length_m - inset,
        ) else {
            return 0.0;
        };
        // Within tolerance of the slab's back is the room beyond it (a piece touching the far
        // side of a notch).
        if s_min >= -CONTACT_TOLERANCE_M || s_max <= CONTACT_TOLERANCE_M - self.depth_m {
            0.0
        } else {
            -s_min
        }
    }
}

/// The result of a resolution: move the piece by `translation`. `resolved` is false when no
/// placement free of penetrations was found (the piece is larger than the room, taller than it,
/// or wedged); `translation` is then the best placement seen (least remaining penetration), and
/// `residual_depth_m` that penetration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolution {
    pub translation: Vec3,
    pub resolved: bool,
    pub residual_depth_m: f32,
}

/// A back-to-wall snap: turn the piece about the vertical through `pivot` by `delta_rotation`
/// (so that its rotation becomes `rotation`), then move it by `translation`. For a Bevy
/// `Transform`: `t.rotate_around(snap.pivot, snap.delta_rotation); t.translation +=
/// snap.translation;`, or [`WallSnap::apply`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallSnap {
    /// The layout wall snapped to (`Layout::wall(wall)`).
    pub wall: usize,
    pub pivot: Vec3,
    pub delta_rotation: Quat,
    /// The piece's new rotation, world from local: local +Z (its front) along the wall's
    /// inward normal.
    pub rotation: Quat,
    /// The move of the pivot after turning, horizontal, m.
    pub translation: Vec3,
    /// Whether the piece fits along the wall and was kept within its ends.
    pub fits_along_wall: bool,
    /// The footprint's distance to the wall before snapping, m.
    pub distance_m: f32,
}

impl WallSnap {
    /// The new `(translation, rotation)` of a pose `(translation, rotation)` that carries the
    /// snapped piece, e.g. a Bevy `Transform` whose mesh made the collider.
    pub fn apply(&self, translation: Vec3, rotation: Quat) -> (Vec3, Quat) {
        (
            self.pivot + self.delta_rotation * (translation - self.pivot) + self.translation,
            (self.delta_rotation * rotation).normalize(),
        )
    }
}

/// The room as collision geometry: floor and ceiling heights and the wall slabs, precomputed
/// from a [`Layout`].
#[derive(Debug, Clone, PartialEq)]
pub struct RoomCollider {
    floor_y: f32,
    ceiling_y: f32,
    corners: Vec<Vec2>,
    walls: Vec<Wall>,
}

impl RoomCollider {
    /// Fails on non-finite numbers, a floor not below the ceiling, fewer than 3 distinct corners
    /// or a clockwise polygon. Zero-length walls (repeated corners) are dropped. The polygon is
    /// assumed simple (not self-intersecting); that is not checked.
    pub fn new(layout: &Layout) -> Result<RoomCollider, CollideError> {
        check_finite(
            "layout floor_y/ceiling_y",
            &[layout.floor_y, layout.ceiling_y],
        )?;
        if layout.floor_y >= layout.ceiling_y {
            return Err(CollideError::FloorAboveCeiling {
                floor_y: layout.floor_y,
                ceiling_y: layout.ceiling_y,
            });
        }
        for c in &layout.walls {
            check_finite("layout wall corner", &c.to_array())?;
        }
        let n = layout.walls.len();
        let mut walls: Vec<Wall> = (0..n)
            .filter_map(|i| {
                let (start, end) = (layout.walls[i], layout.walls[(i + 1) % n]);
                let length_m = start.distance(end);
                (length_m >= MIN_WALL_LENGTH_M).then(|| {
                    let dir = (end - start) / length_m;
                    Wall {
                        index: i,
                        start,
                        dir,
                        inward: dir.perp(),
                        length_m,
                        depth_m: f32::INFINITY,
                    }
                })
            })
            .collect();
        if walls.len() < 3 {
            return Err(CollideError::TooFewCorners { found: walls.len() });
        }
        let signed_area_m2 = Layout::signed_area(&layout.walls);
        if signed_area_m2 <= 0.0 || signed_area_m2.is_nan() {
            return Err(CollideError::NotCounterClockwise { signed_area_m2 });
        }
        let depths: Vec<f32> = walls.iter().map(|w| slab_depth(w, &walls)).collect();
        for (w, depth_m) in walls.iter_mut().zip(depths) {
            w.depth_m = depth_m;
        }
        Ok(RoomCollider {
            floor_y: layout.floor_y,
            ceiling_y: layout.ceiling_y,
            corners: layout.walls.clone(),
            walls,
        })
    }

    pub fn floor_y(&self) -> f32 {
        self.floor_y
    }

    pub fn ceiling_y(&self) -> f32 {
        self.ceiling_y
    }

    /// Whether the point `(x, z)` is inside the wall polygon (crossing number; a point exactly
    /// on a wall may go either way).
    pub fn contains_point(&self, p_xz: Vec2) -> bool {
        let n = self.corners.len();
        let mut inside = false;
        for i in 0..n {
            let (a, b) = (self.corners[i], self.corners[(i + 1) % n]);
            if (a.y > p_xz.y) != (b.y > p_xz.y) {
                let x = a.x + (p_xz.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if p_xz.x < x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// The point of the walls nearest `p_xz`.
    fn nearest_wall_point(&self, p_xz: Vec2) -> Vec2 {
        self.walls
            .iter()
            .map(|w| closest_on_segment(p_xz, w.start, w.end()))
            .min_by(|a, b| a.distance(p_xz).total_cmp(&b.distance(p_xz)))
            .unwrap_or(p_xz)
    }

    /// The horizontal move that takes `fp` out of every wall slab, and the penetration left
    /// (0 when resolved). Inward normals of the walls pushed against go into `constraints`.
    fn push_out_of_walls(&self, fp: &Footprint, constraints: &mut Vec<Vec3>) -> (Vec2, f32) {
        let mut fp = fp.clone();
        let mut offset = Vec2::ZERO;
        let c = fp.centroid();
        if !self.contains_point(c) {
            let to_wall = self.nearest_wall_point(c) - c;
            offset += to_wall;
            fp.translate(to_wall);
        }
        let mut best = (f32::INFINITY, offset);
        for pass in 0..=MAX_WALL_PASSES {
            let mut deepest = 0.0f32;
            let mut pick: Option<(&Wall, f32)> = None;
            for w in &self.walls {
                let d = w.push(&fp);
                if d > CONTACT_TOLERANCE_M {
                    deepest = deepest.max(d);
                    if pick.is_none_or(|(_, smallest)| d < smallest) {
                        pick = Some((w, d));
                    }
                }
            }
            if deepest < best.0 {
                best = (deepest, offset);
            }
            match pick {
                Some((w, d)) if pass < MAX_WALL_PASSES => {
                    offset += w.inward * d;
                    fp.translate(w.inward * d);
                    let normal = Vec3::new(w.inward.x, 0.0, w.inward.y);
                    if !constraints.contains(&normal) {
                        constraints.push(normal);
                    }
                }
                _ => break,
            }
        }
        (best.1, best.0)
    }

    /// The vertical move that takes `[y_min, y_max]` between floor and ceiling (the floor wins
    /// for a piece taller than the room), and the penetration left.
    fn push_vertical(&self, y_min: f32, y_max: f32, constraints: &mut Vec<Vec3>) -> (f32, f32) {
        let mut constrain = |n: Vec3| {
            if !constraints.contains(&n) {
                constraints.push(n);
            }
        };
        let too_tall = (y_max - y_min) - (self.ceiling_y - self.floor_y);
        if too_tall > CONTACT_TOLERANCE_M {
            constrain(Vec3::Y);
            (self.floor_y - y_min, too_tall)
        } else if y_min < self.floor_y - CONTACT_TOLERANCE_M {
            constrain(Vec3::Y);
            (self.floor_y - y_min, 0.0)
        } else if y_max > self.ceiling_y + CONTACT_TOLERANCE_M {
            constrain(Vec3::NEG_Y);
            (self.ceiling_y - y_max, 0.0)
        } else {
            (0.0, 0.0)
        }
    }

    /// Room push for a piece whose footprint and height range at rest are `fp`, `[lo, hi]`,
    /// currently moved by `offset`.
    fn room_push(
        &self,
        fp: &Footprint,
        y_range: (f32, f32),
        offset: Vec3,
        constraints: &mut Vec<Vec3>,
    ) -> (Vec3, f32) {
        let mut moved = fp.clone();
        moved.translate(Vec2::new(offset.x, offset.z));
        let (xz, wall_residual) = self.push_out_of_walls(&moved, constraints);
        let (dy, y_residual) =
            self.push_vertical(y_range.0 + offset.y, y_range.1 + offset.y, constraints);
        (Vec3::new(xz.x, dy, xz.y), wall_residual.max(y_residual))
    }

    /// The translation that takes `piece` out of the floor, ceiling and walls. Fails only on a
    /// non-finite piece.
    pub fn resolve_room(&self, piece: &Collider) -> Result<Resolution, CollideError> {
        self.resolve(piece, &[])
    }

    /// The translation that takes `piece` out of the room's floor, ceiling and walls and out of
    /// every collider in `others` together. Each round pushes the piece out of the others one by
    /// one (by their minimum translation; once the room has pushed back, along the wall or floor
    /// instead of into it), then out of the room, so the room always wins. Up to 8 rounds; if
    /// penetration remains, the best placement seen comes back with `resolved: false`. `others`
    /// that are not finite are skipped; a non-finite `piece` is an error.
    pub fn resolve(
        &self,
        piece: &Collider,
        others: &[Collider],
    ) -> Result<Resolution, CollideError> {
        piece.validate()?;
        let fp = piece.footprint();
        let (lo, hi) = piece.aabb();
        let y_range = (lo.y, hi.y);
        let mut moved = piece.clone();
        let mut total = Vec3::ZERO;
        let mut constraints: Vec<Vec3> = Vec::new();
        let mut best = Resolution {
            translation: Vec3::ZERO,
            resolved: false,
            residual_depth_m: f32::INFINITY,
        };
        // Bounding boxes of the others once; non-finite ones never overlap.
        let other_boxes: Vec<(Vec3, Vec3)> = others.iter().map(Collider::aabb).collect();
        let overlapping = |k: usize, total: Vec3| {
            other_boxes.get(k).is_some_and(|(olo, ohi)| {
                olo.is_finite()
                    && ohi.is_finite()
                    && (lo + total).cmplt(*ohi).all()
                    && olo.cmplt(hi + total).all()
            })
        };
        for _ in 0..MAX_RESOLVE_PASSES {
            let mut moved_any = false;
            for (k, o) in others.iter().enumerate() {
                if !overlapping(k, total) {
                    continue;
                }
                let Some(p) = moved.penetration(o) else {
                    continue;
                };
                if p.depth_m <= CONTACT_TOLERANCE_M {
                    continue;
                }
                let push = slide(&moved, o, p, &constraints);
                moved.translate(push);
                total += push;
                moved_any = true;
            }
            let (push, room_residual) = self.room_push(&fp, y_range, total, &mut constraints);
            if push != Vec3::ZERO {
                moved.translate(push);
                total += push;
                moved_any = true;
            }
            if !moved_any {
                // Nothing left to push: clear of the others, and as far into the room as it goes.
                return Ok(Resolution {
                    translation: total,
                    resolved: room_residual <= CONTACT_TOLERANCE_M,
                    residual_depth_m: room_residual,
                });
            }
            // Measure where this round left the piece.
            let furniture_residual = others
                .iter()
                .enumerate()
                .filter(|(k, _)| overlapping(*k, total))
                .filter_map(|(_, o)| moved.penetration(o))
                .map(|p| p.depth_m)
                .fold(0.0f32, f32::max);
            let residual = room_residual.max(furniture_residual);
            if residual <= CONTACT_TOLERANCE_M {
                return Ok(Resolution {
                    translation: total,
                    resolved: true,
                    residual_depth_m: residual,
                });
            }
            if residual < best.residual_depth_m {
                best = Resolution {
                    translation: total,
                    resolved: false,
                    residual_depth_m: residual,
                };
            }
        }
        Ok(best)
    }

    /// The vertical translation that puts the piece's lowest point on the floor.
    pub fn snap_to_floor(&self, piece: &Collider) -> Result<Vec3, CollideError> {
        piece.validate()?;
        Ok(Vec3::Y * (self.floor_y - piece.aabb().0.y))
    }

    /// Back-to-wall magnetism: the wall nearest the piece's footprint, if within
    /// `max_distance_m`, turns the piece about +Y (through [`Collider::pivot`]) so that its front
    /// (local +Z) faces into the room along the wall's inward normal, and moves it perpendicular
    /// to the wall until its back touches it. Its position along the wall is kept, clamped so it
    /// stays within the wall's ends if it fits. A piece lying with its front straight up or down
    /// has no heading; it turns as if it faced +Z. At a corner sharper than 90° the piece may
    /// still overlap the neighbouring wall; [`RoomCollider::resolve`] afterwards fixes that.
    /// `Ok(None)`: no wall within reach. Fails on a non-finite piece or distance.
    pub fn snap_to_wall(
        &self,
        piece: &Collider,
        max_distance_m: f32,
    ) -> Result<Option<WallSnap>, CollideError> {
        piece.validate()?;
        check_finite("snap max_distance_m", &[max_distance_m])?;
        if max_distance_m < 0.0 {
            return Err(CollideError::NegativeDistance {
                what: "snap max_distance_m",
                value: max_distance_m,
            });
        }
        let fp = piece.footprint();
        let front = piece.rotation() * Vec3::Z;
        let front_xz = Vec2::new(front.x, front.z);
        let heading = front_xz
            .try_normalize()
            .filter(|_| front_xz.length() > 1e-3);

        let mut best: Option<(&Wall, f32, f32)> = None;
        for w in &self.walls {
            let distance = fp.distance_to_segment(w.start, w.end());
            if distance > max_distance_m {
                continue;
            }
            let facing = heading.map_or(0.0, |h| h.dot(w.inward));
            let better = match best {
                None => true,
                Some((_, d, f)) => {
                    distance < d - SNAP_TIE_M || (distance <= d + SNAP_TIE_M && facing > f)
                }
            };
            if better {
                best = Some((w, distance, facing));
            }
        }
        let Some((w, distance_m, _)) = best else {
            return Ok(None);
        };

        // R_y(θ)·Z = (sin θ, 0, cos θ): the yaw of a horizontal direction (x, z) is atan2(x, z).
        let yaw = |d: Vec2| d.x.atan2(d.y);
        let current = heading.map_or(0.0, yaw);
        let delta_rotation = Quat::from_rotation_y(yaw(w.inward) - current);
        let rotation = (delta_rotation * piece.rotation()).normalize();
        let pivot = piece.pivot();
        let turned = Footprint::from_points(fp.points().iter().map(|p| {
            let r = delta_rotation * Vec3::new(p.x - pivot.x, 0.0, p.y - pivot.z);
            Vec3::new(r.x + pivot.x, 0.0, r.z + pivot.z)
        }));

        let (t_lo, t_hi) = turned.range_along(w.dir);
        let (t_lo, t_hi) = (t_lo - w.dir.dot(w.start), t_hi - w.dir.dot(w.start));
        let fits_along_wall = t_hi - t_lo <= w.length_m + CONTACT_TOLERANCE_M;
        let along = if !fits_along_wall {
            0.0
        } else if t_lo < 0.0 {
            -t_lo
        } else if t_hi > w.length_m {
            w.length_m - t_hi
        } else {
            0.0
        };
        let (s_lo, _) = turned.range_along(w.inward);
        let across = w.inward.dot(w.start) - s_lo;
        let xz = w.dir * along + w.inward * across;
        Ok(Some(WallSnap {
            wall: w.index,
            pivot,
            delta_rotation,
            rotation,
            translation: Vec3::new(xz.x, 0.0, xz.y),
            fits_along_wall,
            distance_m,
        }))
    }
}

/// The push out of `other` for `piece`, given the room's pushes so far (`constraints`, inward
/// normals): the minimum translation, unless it points into a wall, floor or ceiling the room
/// has pushed back from. Then the shortest way out among the directions that do not: the MTV
/// with its component into the surfaces removed, along each wall both ways, away from each
/// surface, and (on the floor or under the ceiling) eight horizontal headings; each is an exact
/// directional depth. With no such way out, the MTV (the room then pushes back, and the piece
/// ends unresolved).
fn slide(piece: &Collider, other: &Collider, p: Penetration, constraints: &[Vec3]) -> Vec3 {
    let allowed = |u: Vec3| constraints.iter().all(|c| u.dot(*c) >= -1e-4);
    if allowed(p.normal) {
        return p.translation();
    }
    let mut candidates: Vec<Vec3> = Vec::with_capacity(16);
    let mut projected = p.normal;
    // Twice over: removing the component into one surface may re-enter another (a corner).
    for _ in 0..2 {
        for c in constraints {
            projected -= *c * projected.dot(*c).min(0.0);
        }
    }
    if projected.length() > 1e-3 {
        candidates.extend(projected.try_normalize());
    }
    for c in constraints {
        candidates.push(*c);
        if c.y == 0.0 {
            let along = c.cross(Vec3::Y).normalize_or_zero();
            candidates.extend([along, -along]);
        } else {
            candidates.extend((0..8).map(|k| {
                let heading = k as f32 * std::f32::consts::FRAC_PI_4;
                Vec3::new(heading.cos(), 0.0, heading.sin())
            }));
        }
    }
    candidates
        .into_iter()
        .filter(|u| *u != Vec3::ZERO && allowed(*u))
        .filter_map(|u| piece.penetration_along(other, u).map(|t| u * t))
        .min_by(|a, b| a.length().total_cmp(&b.length()))
        .unwrap_or(p.translation())
}

/// How far the free space behind `w` reaches: the nearest part of another wall behind it, within
/// its extent along it but away from its ends.
fn slab_depth(w: &Wall, walls: &[Wall]) -> f32 {
    let (lo, hi) = (SLAB_END_INSET_M, w.length_m - SLAB_END_INSET_M);
    if hi <= lo {
        return 0.0;
    }
    let local = |p: Vec2| (w.dir.dot(p - w.start), -w.inward.dot(p - w.start));
    let mut depth = f32::INFINITY;
    for o in walls {
        if o.index == w.index {
            continue;
        }
        let ((t0, u0), (t1, u1)) = (local(o.start), local(o.end()));
        // The part of the other wall with lo ≤ t ≤ hi, as parameters λ ∈ [0, 1] along it.
        let (l0, l1) = if t0 == t1 {
            if !(lo..=hi).contains(&t0) {
                continue;
            }
            (0.0, 1.0)
        } else {
            let (a, b) = ((lo - t0) / (t1 - t0), (hi - t0) / (t1 - t0));
            (a.min(b).max(0.0), a.max(b).min(1.0))
        };
        if l0 > l1 {
            continue;
        }
        let (ua, ub) = (u0 + l0 * (u1 - u0), u0 + l1 * (u1 - u0));
        if ua <= 0.0 && ub <= 0.0 {
            // In front of the wall: the room side.
            continue;
        }
        depth = depth.min(ua.min(ub).max(0.0));
    }
    depth
}

#[cfg(test)]
mod tests;

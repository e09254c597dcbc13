//! Oriented boxes and the exact box–box separating axis test.
//!
//! Two boxes are disjoint exactly when one of 15 axes separates their projections: the three
//! face normals of each, and the nine cross products of one edge direction of each (Gottschalk,
//! Lin & Manocha, "OBBTree", SIGGRAPH 1996). Every face of the Minkowski difference of two boxes
//! is normal to one of these axes, so the axis with the least projection overlap also gives the
//! exact penetration depth, and moving the first box along it (away from the second) by that
//! overlap is the minimum translation vector.

use glam::{Mat3, Quat, Vec3};

use super::{CollideError, Penetration, check_finite};

/// Cross products of edge directions shorter than this (the sine of the angle between them) are
/// parallel edges: their axis is undefined and the face axes already cover it.
const PARALLEL_SIN: f32 = 1e-6;

/// An oriented box in the world frame: `centre`, `rotation` (world from box), and half its side
/// lengths along the box's local x, y, z, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obb {
    pub centre: Vec3,
    pub rotation: Quat,
    pub half_extents_m: Vec3,
}

impl Obb {
    /// A box, with `rotation` normalised. Fails on non-finite numbers, a zero quaternion or
    /// negative extents.
    pub fn new(centre: Vec3, rotation: Quat, half_extents_m: Vec3) -> Result<Obb, CollideError> {
        let b = Obb {
            centre,
            rotation,
            half_extents_m,
        };
        b.validate()?;
        Ok(Obb {
            rotation: unit_rotation(rotation),
            ..b
        })
    }

    /// The box that a pose puts around a local axis-aligned box `[local_min, local_max]`: what a
    /// Bevy entity with `Transform { translation, rotation, scale }` and a mesh with that local
    /// AABB occupies. A negative scale mirrors, which a box does not notice.
    pub fn from_local_aabb(
        translation: Vec3,
        rotation: Quat,
        scale: Vec3,
        local_min: Vec3,
        local_max: Vec3,
    ) -> Result<Obb, CollideError> {
        check_finite("pose scale", &scale.to_array())?;
        check_finite("local box min", &local_min.to_array())?;
        check_finite("local box max", &local_max.to_array())?;
        let lo = local_min.min(local_max);
        let hi = local_min.max(local_max);
        let rotation_unit = unit_rotation(rotation);
        Obb::new(
            translation + rotation_unit * (scale * (lo + hi) * 0.5),
            rotation,
            (scale * (hi - lo) * 0.5).abs(),
        )
    }

    /// Checks that every number is finite, the rotation has non-zero length and the extents are
    /// non-negative.
    pub fn validate(&self) -> Result<(), CollideError> {
        check_finite("box centre", &self.centre.to_array())?;
        check_finite("box rotation", &self.rotation.to_array())?;
        check_finite("box half extents", &self.half_extents_m.to_array())?;
        let length = self.rotation.length();
        if length < MIN_QUAT_LENGTH {
            return Err(CollideError::BadRotation {
                rotation: self.rotation.to_array(),
                length,
            });
        }
        if self.half_extents_m.min_element() < 0.0 {
            return Err(CollideError::NegativeExtent {
                half_extents_m: self.half_extents_m,
            });
        }
        Ok(())
    }

    /// The box's local x, y, z axes in the world frame (unit vectors).
    pub fn axes(&self) -> [Vec3; 3] {
        let m = Mat3::from_quat(unit_rotation(self.rotation));
        [m.x_axis, m.y_axis, m.z_axis]
    }

    /// The eight corners, world frame; corner `k` has local signs `(±x, ±y, ±z)` from the bits of
    /// `k` (bit 0 set: +x).
    pub fn corners(&self) -> [Vec3; 8] {
        let [ax, ay, az] = self.axes();
        let h = self.half_extents_m;
        std::array::from_fn(|k| {
            let sign = |bit: usize| if k & bit != 0 { 1.0 } else { -1.0 };
            self.centre + ax * (sign(1) * h.x) + ay * (sign(2) * h.y) + az * (sign(4) * h.z)
        })
    }

    /// Half the length of the box's projection on `dir` (scaled by `|dir|`).
    pub fn radius_along(&self, dir: Vec3) -> f32 {
        let [ax, ay, az] = self.axes();
        radius(&[ax, ay, az], self.half_extents_m, dir)
    }

    /// The corner farthest along `dir_in_world`.
    pub fn support(&self, dir_in_world: Vec3) -> Vec3 {
        let axes = self.axes();
        let h = self.half_extents_m;
        let mut p = self.centre;
        for (axis, half) in axes.iter().zip(h.to_array()) {
            p += *axis * half.copysign(axis.dot(dir_in_world));
        }
        p
    }

    /// World-frame axis-aligned bounding box `(min, max)`.
    pub fn aabb(&self) -> (Vec3, Vec3) {
        let m = Mat3::from_quat(unit_rotation(self.rotation));
        // Row i of |R| h is the box's reach along world axis i.
        let reach =
            Mat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs()) * self.half_extents_m;
        (self.centre - reach, self.centre + reach)
    }
}

/// Quaternions shorter than this are rejected: normalising them amplifies rounding noise into an
/// arbitrary rotation. Unit quaternions that drifted (Bevy composes rotations every frame) are
/// far above it.
const MIN_QUAT_LENGTH: f32 = 1e-3;

/// `q` scaled to unit length (identity when it has none; inputs are validated before this).
fn unit_rotation(q: Quat) -> Quat {
    let length = q.length();
    if length > 0.0 && length.is_finite() {
        q * length.recip()
    } else {
        Quat::IDENTITY
    }
}

/// Half the projection of a box with `axes` and half extents `h` on `dir`.
fn radius(axes: &[Vec3; 3], h: Vec3, dir: Vec3) -> f32 {
    h.x * axes[0].dot(dir).abs() + h.y * axes[1].dot(dir).abs() + h.z * axes[2].dot(dir).abs()
}

/// The 15 axes of the box–box test: 3 face normals of `a`, 3 of `b`, then the 9 edge crosses
/// (zero where edges are parallel; callers skip those).
pub(crate) fn sat_axes(a: &Obb, b: &Obb) -> [Vec3; 15] {
    let aa = a.axes();
    let ba = b.axes();
    let mut axes = [Vec3::ZERO; 15];
    axes[..3].copy_from_slice(&aa);
    axes[3..6].copy_from_slice(&ba);
    for i in 0..3 {
        for j in 0..3 {
            let c = aa[i].cross(ba[j]);
            axes[6 + 3 * i + j] = if c.length() > PARALLEL_SIN {
                c.normalize_or_zero()
            } else {
                Vec3::ZERO
            };
        }
    }
    axes
}

/// How to move `a` out of `b`: the minimum translation vector over the 15 box axes, exact. `None`
/// when the boxes are separated or touch (some axis has overlap ≤ 0), or an input is not finite.
/// Where several axes tie, the first in the order face(a), face(b), edges wins; where the centres
/// coincide on the chosen axis, `a` moves towards −axis.
pub fn obb_penetration(a: &Obb, b: &Obb) -> Option<Penetration> {
    let aa = a.axes();
    let ba = b.axes();
    let d = b.centre - a.centre;
    let mut best = Penetration {
        normal: Vec3::ZERO,
        depth_m: f32::INFINITY,
    };
    for axis in sat_axes(a, b) {
        if axis == Vec3::ZERO {
            continue;
        }
        let dist = axis.dot(d);
        let overlap =
            radius(&aa, a.half_extents_m, axis) + radius(&ba, b.half_extents_m, axis) - dist.abs();
        // NaN: no answer for non-finite input.
        if overlap <= 0.0 || overlap.is_nan() {
            return None;
        }
        if overlap < best.depth_m {
            best = Penetration {
                normal: if dist >= 0.0 { -axis } else { axis },
                depth_m: overlap,
            };
        }
    }
    best.finite()
}

/// How far `a` must move along the unit `dir` to leave `b`, exact over the 15 axes (the exit of
/// the ray `t·dir` from the Minkowski difference `b − a`). `None` when separated, touching, not
/// finite, or when no finite move along `dir` separates them (never happens for a non-zero
/// `dir`: some axis always has a component along it).
pub(crate) fn obb_penetration_along(a: &Obb, b: &Obb, dir: Vec3) -> Option<f32> {
    let aa = a.axes();
    let ba = b.axes();
    let d = b.centre - a.centre;
    let mut best = f32::INFINITY;
    for axis in sat_axes(a, b) {
        if axis == Vec3::ZERO {
            continue;
        }
        let reach = radius(&aa, a.half_extents_m, axis) + radius(&ba, b.half_extents_m, axis);
        let dist = axis.dot(d);
        // a's projection must leave (dist − reach, dist + reach) on this axis.
        let (lo, hi) = (dist - reach, dist + reach);
        if lo >= 0.0 || hi <= 0.0 || lo.is_nan() || hi.is_nan() {
            return None;
        }
        let rate = axis.dot(dir);
        let t = if rate > 0.0 {
            hi / rate
        } else if rate < 0.0 {
            lo / rate
        } else {
            continue;
        };
        best = best.min(t);
    }
    best.is_finite().then_some(best)
}

/// Random boxes near the origin, for the property tests of this module and of `sat`.
#[cfg(test)]
#[allow(clippy::unwrap_used, reason = "a test fails by panicking")]
pub(crate) fn arb_obb() -> impl proptest::strategy::Strategy<Value = Obb> {
    use proptest::prelude::*;
    (
        prop::array::uniform3(-1.0f32..1.0),
        prop::array::uniform4(-1.0f32..1.0),
        prop::array::uniform3(0.05f32..1.0),
    )
        .prop_filter_map("rotation needs a length", |(c, q, h)| {
            let q = Quat::from_array(q);
            (q.length() > 0.1)
                .then(|| Obb::new(Vec3::from_array(c), q.normalize(), Vec3::from_array(h)).unwrap())
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn unit_box(centre: Vec3) -> Obb {
        Obb::new(centre, Quat::IDENTITY, Vec3::splat(0.5)).unwrap()
    }

    /// Overlap of the two boxes' projections on `axis` (≤ 0: separated there).
    fn overlap_on(a: &Obb, b: &Obb, axis: Vec3) -> f32 {
        a.radius_along(axis) + b.radius_along(axis) - axis.dot(b.centre - a.centre).abs()
    }

    #[test]
    fn overlapping_aligned_boxes_move_apart_along_the_shallow_axis() {
        let a = unit_box(Vec3::ZERO);
        let b = unit_box(Vec3::new(0.8, 0.1, 0.0));
        let p = obb_penetration(&a, &b).unwrap();
        assert!((p.depth_m - 0.2).abs() < 1e-6, "{p:?}");
        assert!(p.normal.abs_diff_eq(Vec3::NEG_X, 1e-6), "{p:?}");
    }

    #[test]
    fn separated_and_touching_boxes_have_no_penetration() {
        let a = unit_box(Vec3::ZERO);
        assert_eq!(
            obb_penetration(&a, &unit_box(Vec3::new(1.5, 0.0, 0.0))),
            None
        );
        assert_eq!(
            obb_penetration(&a, &unit_box(Vec3::new(1.0, 0.0, 0.0))),
            None
        );
        // Separated only along an edge–edge axis: `s` turned 45° about y has a vertical edge
        // at x = √½; `r` turned 45° about z has an edge along z at x = x0. Their face axes all
        // overlap; only x = y × z, an edge cross, can separate them.
        let s = Obb::new(
            Vec3::ZERO,
            Quat::from_rotation_y(std::f32::consts::FRAC_PI_4),
            Vec3::splat(0.5),
        )
        .unwrap();
        let r_at = |x0: f32| {
            Obb::new(
                Vec3::new(x0 + std::f32::consts::FRAC_1_SQRT_2, 0.0, 0.0),
                Quat::from_rotation_z(std::f32::consts::FRAC_PI_4),
                Vec3::splat(0.5),
            )
            .unwrap()
        };
        for x0 in [0.75, 0.65] {
            for axis in &sat_axes(&s, &r_at(x0))[..6] {
                assert!(overlap_on(&s, &r_at(x0), *axis) > 0.0);
            }
        }
        assert_eq!(obb_penetration(&s, &r_at(0.75)), None);
        let p = obb_penetration(&s, &r_at(0.65)).unwrap();
        let depth = std::f32::consts::FRAC_1_SQRT_2 - 0.65;
        assert!(
            (p.depth_m - depth).abs() < 1e-5 && p.normal.abs_diff_eq(Vec3::NEG_X, 1e-5),
            "{p:?}"
        );
    }

    #[test]
    fn identical_boxes_move_by_the_smallest_extent() {
        let a = Obb::new(
            Vec3::new(1.0, 2.0, 3.0),
            Quat::from_rotation_y(0.3),
            Vec3::new(0.4, 0.2, 0.7),
        )
        .unwrap();
        let p = obb_penetration(&a, &a).unwrap();
        assert!((p.depth_m - 0.4).abs() < 1e-5, "{p:?}");
        assert!(p.normal.cross(a.axes()[1]).length() < 1e-5, "{p:?}");
        let moved = Obb {
            centre: a.centre + p.translation(),
            ..a
        };
        assert!(obb_penetration(&moved, &a).is_none_or(|q| q.depth_m < 1e-5));
    }

    #[test]
    fn non_finite_boxes_give_none_or_errors() {
        let nan = Vec3::new(f32::NAN, 0.0, 0.0);
        let bad = Obb {
            centre: nan,
            rotation: Quat::IDENTITY,
            half_extents_m: Vec3::ONE,
        };
        assert_eq!(obb_penetration(&bad, &unit_box(Vec3::ZERO)), None);
        assert_eq!(obb_penetration(&unit_box(Vec3::ZERO), &bad), None);
        let inf = Obb {
            half_extents_m: Vec3::splat(f32::INFINITY),
            ..unit_box(Vec3::ZERO)
        };
        assert_eq!(obb_penetration(&inf, &unit_box(Vec3::ZERO)), None);
        assert!(matches!(
            bad.validate(),
            Err(CollideError::NonFinite { .. })
        ));
        assert!(matches!(
            Obb::new(Vec3::ZERO, Quat::IDENTITY, Vec3::new(1.0, -1.0, 1.0)),
            Err(CollideError::NegativeExtent { .. })
        ));
        assert!(matches!(
            Obb::new(Vec3::ZERO, Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), Vec3::ONE),
            Err(CollideError::BadRotation { .. })
        ));
        let zero_quat = Obb {
            rotation: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
            ..unit_box(Vec3::ZERO)
        };
        // An unvalidated zero quaternion reads as the identity rather than panicking.
        assert!(obb_penetration(&zero_quat, &unit_box(Vec3::ZERO)).is_some());
    }

    #[test]
    fn from_local_aabb_matches_the_transformed_corners() {
        let rotation = Quat::from_rotation_y(0.7) * Quat::from_rotation_x(0.2);
        let (t, s) = (Vec3::new(1.0, 0.5, -2.0), Vec3::new(2.0, -1.0, 0.5));
        let (lo, hi) = (Vec3::new(-0.2, 0.0, -0.4), Vec3::new(0.6, 1.0, 0.4));
        let b = Obb::from_local_aabb(t, rotation, s, lo, hi).unwrap();
        for k in 0..8 {
            let local = Vec3::new(
                if k & 1 != 0 { hi.x } else { lo.x },
                if k & 2 != 0 { hi.y } else { lo.y },
                if k & 4 != 0 { hi.z } else { lo.z },
            );
            let world = t + rotation * (s * local);
            let nearest = b
                .corners()
                .iter()
                .map(|c| c.distance(world))
                .fold(f32::INFINITY, f32::min);
            assert!(nearest < 1e-5, "corner {k}: {world} not a box corner");
        }
    }

    #[test]
    fn aabb_and_support_bound_the_corners() {
        let b = Obb::new(
            Vec3::new(0.3, 0.1, 0.0),
            Quat::from_rotation_z(0.5) * Quat::from_rotation_y(1.1),
            Vec3::new(0.5, 0.2, 0.9),
        )
        .unwrap();
        let (lo, hi) = b.aabb();
        let corners = b.corners();
        for axis in 0..3 {
            let min = corners
                .iter()
                .map(|c| c[axis])
                .fold(f32::INFINITY, f32::min);
            let max = corners
                .iter()
                .map(|c| c[axis])
                .fold(f32::NEG_INFINITY, f32::max);
            assert!((lo[axis] - min).abs() < 1e-5 && (hi[axis] - max).abs() < 1e-5);
        }
        let dir = Vec3::new(0.3, -0.8, 0.2);
        let best = corners
            .iter()
            .map(|c| c.dot(dir))
            .fold(f32::NEG_INFINITY, f32::max);
        assert!((b.support(dir).dot(dir) - best).abs() < 1e-5);
    }

    #[test]
    fn directional_depth_slides_a_box_out_sideways() {
        // b overlaps a by 0.2 along x; leaving along +z instead needs a full box length.
        let a = unit_box(Vec3::ZERO);
        let b = unit_box(Vec3::new(0.8, 0.0, 0.3));
        let t = obb_penetration_along(&a, &b, Vec3::NEG_Z).unwrap();
        assert!((t - 0.7).abs() < 1e-5, "{t}");
        assert_eq!(
            obb_penetration_along(&a, &unit_box(Vec3::X * 2.0), Vec3::Z),
            None
        );
    }

    proptest! {
        #[test]
        fn mtv_separates_and_is_minimal_over_the_15_axes(a in arb_obb(), b in arb_obb()) {
            let Some(p) = obb_penetration(&a, &b) else {
                // Separated: some axis must show it.
                let axes = sat_axes(&a, &b);
                prop_assert!(axes.iter().any(|l| *l != Vec3::ZERO && overlap_on(&a, &b, *l) <= 1e-5));
                return Ok(());
            };
            prop_assert!(p.depth_m > 0.0 && (p.normal.length() - 1.0).abs() < 1e-5);
            let moved = Obb { centre: a.centre + p.translation(), ..a };
            // Separated or touching within 1e-4 afterwards.
            prop_assert!(obb_penetration(&moved, &b).is_none_or(|q| q.depth_m < 1e-4),
                "{:?} after {:?}", obb_penetration(&moved, &b), p);
            // Minimal: no SAT axis separates with a shorter move.
            for axis in sat_axes(&a, &b) {
                if axis == Vec3::ZERO { continue; }
                prop_assert!(p.depth_m <= overlap_on(&a, &b, axis) + 1e-5);
            }
            // Symmetric: b moves out of a by the reverse.
            let q = obb_penetration(&b, &a).unwrap();
            prop_assert!((q.depth_m - p.depth_m).abs() < 1e-5);
            // Where the least-overlap axis is unique (by a margin), the direction reverses too.
            let mut overlaps: Vec<f32> = sat_axes(&a, &b).iter().filter(|l| **l != Vec3::ZERO)
                .map(|l| overlap_on(&a, &b, *l)).collect();
            overlaps.sort_by(f32::total_cmp);
            if overlaps[1] > overlaps[0] + 1e-3 && p.normal.dot(b.centre - a.centre).abs() > 1e-3 {
                prop_assert!(q.normal.abs_diff_eq(-p.normal, 1e-4), "{p:?} vs {q:?}");
            }
        }

        #[test]
        fn directional_depth_along_the_mtv_is_the_mtv(a in arb_obb(), b in arb_obb()) {
            if let Some(p) = obb_penetration(&a, &b) {
                let t = obb_penetration_along(&a, &b, p.normal).unwrap();
                prop_assert!((t - p.depth_m).abs() < 1e-4, "{t} vs {p:?}");
                // Any direction: moving that far separates.
                let dir = Vec3::new(0.6, 0.0, 0.8);
                let t = obb_penetration_along(&a, &b, dir).unwrap();
                prop_assert!(t >= p.depth_m - 1e-5);
                let moved = Obb { centre: a.centre + dir * t, ..a };
                prop_assert!(obb_penetration(&moved, &b).is_none_or(|q| q.depth_m < 1e-4));
            }
        }
    }
}

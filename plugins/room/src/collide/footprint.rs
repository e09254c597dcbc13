//! A piece's horizontal footprint: the convex polygon its shape covers seen from above.
//!
//! Walls are vertical, so whether a piece goes through one depends only on the projection of the
//! piece on the floor plane `(x, z)`. The projection of a convex shape is the 2D convex hull of
//! its projected vertices (Andrew's monotone chain, O(n log n), n ≤ 64 here). Points are
//! `Vec2::new(x, z)`, world frame, in counter-clockwise order in `(x, z)` (the layout's polygon
//! convention), without repeated or collinear points.

use glam::{Vec2, Vec3};

/// Points closer than this count as one when building a footprint, m: far below any furniture
/// feature, above f32 rounding at room scale.
const SAME_POINT_M: f32 = 1e-6;

/// A convex polygon in `(x, z)`, counter-clockwise; 1 or 2 points for a shape seen edge-on.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Footprint {
    points: Vec<Vec2>,
}

impl Footprint {
    /// The footprint of 3D points (their `x` and `z`). Non-finite points are skipped.
    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Footprint {
        Footprint::from_points_2d(points.into_iter().map(|p| Vec2::new(p.x, p.z)).collect())
    }

    /// The convex hull of 2D `(x, z)` points. Non-finite points are skipped.
    pub fn from_points_2d(mut points: Vec<Vec2>) -> Footprint {
        points.retain(|p| p.is_finite());
        points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        points.dedup_by(|a, b| a.distance(*b) < SAME_POINT_M);
        if points.len() < 3 {
            return Footprint { points };
        }
        // Monotone chain: lower hull left to right, then upper hull right to left.
        let mut hull: Vec<Vec2> = Vec::with_capacity(points.len() + 1);
        chain(&mut hull, points.iter());
        chain(&mut hull, points.iter().rev());
        if hull.is_empty() {
            // All points collinear and the chains cancelled: keep the two extremes.
            if let (Some(first), Some(last)) = (points.first(), points.last()) {
                hull = vec![*first, *last];
            }
        }
        Footprint { points: hull }
    }

    /// The corners, counter-clockwise in `(x, z)`.
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    pub(crate) fn translate(&mut self, by: Vec2) {
        for p in &mut self.points {
            *p += by;
        }
    }

    /// The mean of the corners: inside the polygon (it is convex).
    pub fn centroid(&self) -> Vec2 {
        if self.points.is_empty() {
            return Vec2::ZERO;
        }
        self.points.iter().copied().sum::<Vec2>() / self.points.len() as f32
    }

    /// The interval `(min, max)` of `axis · p` over the polygon.
    pub(crate) fn range_along(&self, axis: Vec2) -> (f32, f32) {
        self.points
            .iter()
            .map(|p| axis.dot(*p))
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// Over the part of the polygon with `t = t_axis · (p − origin)` in `[t_lo, t_hi]`, the
    /// interval of `s = s_axis · (p − origin)`; `None` when that part is empty. The part is
    /// convex, so its extremes are at corners inside the band or where edges cross its sides.
    pub(crate) fn band_range(
        &self,
        origin: Vec2,
        t_axis: Vec2,
        s_axis: Vec2,
        t_lo: f32,
        t_hi: f32,
    ) -> Option<(f32, f32)> {
        let n = self.points.len();
        let mut lo = f32::INFINITY;
        let mut hi = f32::NEG_INFINITY;
        let ts = |p: Vec2| (t_axis.dot(p - origin), s_axis.dot(p - origin));
        for i in 0..n {
            let (t0, s0) = ts(self.points[i]);
            if (t_lo..=t_hi).contains(&t0) {
                lo = lo.min(s0);
                hi = hi.max(s0);
            }
            if n < 2 {
                continue;
            }
            let (t1, s1) = ts(self.points[(i + 1) % n]);
            for bound in [t_lo, t_hi] {
                if (t0 - bound) * (t1 - bound) < 0.0 {
                    let s = s0 + (bound - t0) / (t1 - t0) * (s1 - s0);
                    lo = lo.min(s);
                    hi = hi.max(s);
                }
            }
        }
        (lo <= hi).then_some((lo, hi))
    }

    /// Whether `p` is inside or on the polygon (within `tolerance_m`). A polygon of fewer than 3
    /// corners contains the points within `tolerance_m` of it.
    pub fn contains(&self, p: Vec2, tolerance_m: f32) -> bool {
        match self.points.len() {
            0 => false,
            1 | 2 => self.distance_to_point(p) <= tolerance_m,
            n => (0..n).all(|i| {
                let (a, b) = (self.points[i], self.points[(i + 1) % n]);
                let edge = b - a;
                let length = edge.length();
                length == 0.0 || edge.perp_dot(p - a) / length >= -tolerance_m
            }),
        }
    }

    fn distance_to_point(&self, p: Vec2) -> f32 {
        let n = self.points.len();
        (0..n)
            .map(|i| point_segment_distance(p, self.points[i], self.points[(i + 1) % n]))
            .fold(f32::INFINITY, f32::min)
    }

    /// The distance from the polygon to the segment `a`–`b`, m; 0 when they meet.
    pub fn distance_to_segment(&self, a: Vec2, b: Vec2) -> f32 {
        let n = self.points.len();
        if n == 0 {
            return f32::INFINITY;
        }
        if n >= 3 && (self.contains(a, 0.0) || self.contains(b, 0.0)) {
            return 0.0;
        }
        let mut best = f32::INFINITY;
        for i in 0..n {
            let (p, q) = (self.points[i], self.points[(i + 1) % n]);
            if segments_meet(p, q, a, b) {
                return 0.0;
            }
            best = best
                .min(point_segment_distance(p, a, b))
                .min(point_segment_distance(a, p, q))
                .min(point_segment_distance(b, p, q));
        }
        best
    }
}

/// Appends one monotone chain to `hull`: a point is kept only where the chain turns left
/// (counter-clockwise). The chain's last point is dropped, being the other chain's first.
fn chain<'a>(hull: &mut Vec<Vec2>, points: impl Iterator<Item = &'a Vec2>) {
    let start = hull.len();
    for &p in points {
        while hull.len() >= start + 2 {
            let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            if (b - a).perp_dot(p - a) > 0.0 {
                break;
            }
            hull.pop();
        }
        hull.push(p);
    }
    hull.pop();
}

/// Distance from `p` to the segment `a`–`b` (a point when `a == b`).
pub(crate) fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    p.distance(closest_on_segment(p, a, b))
}

/// The point of segment `a`–`b` nearest `p`.
pub(crate) fn closest_on_segment(p: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    let ab = b - a;
    let length_sq = ab.length_squared();
    if length_sq == 0.0 {
        return a;
    }
    a + ab * ((p - a).dot(ab) / length_sq).clamp(0.0, 1.0)
}

/// Whether segments `p`–`q` and `a`–`b` properly cross or touch.
fn segments_meet(p: Vec2, q: Vec2, a: Vec2, b: Vec2) -> bool {
    let d1 = (q - p).perp_dot(a - p);
    let d2 = (q - p).perp_dot(b - p);
    let d3 = (b - a).perp_dot(p - a);
    let d4 = (b - a).perp_dot(q - a);
    d1 * d2 <= 0.0 && d3 * d4 <= 0.0 && (d1 != 0.0 || d2 != 0.0 || d3 != 0.0 || d4 != 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn signed_area(p: &[Vec2]) -> f32 {
        (0..p.len())
            .map(|i| p[i].perp_dot(p[(i + 1) % p.len()]))
            .sum::<f32>()
            * 0.5
    }

    #[test]
    fn square_with_interior_and_duplicate_points() {
        let pts = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(0.5, 0.5),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.5, 0.0),
        ];
        let f = Footprint::from_points_2d(pts);
        assert_eq!(f.points().len(), 4, "{f:?}");
        assert!((signed_area(f.points()) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn degenerate_inputs_give_short_footprints() {
        assert!(Footprint::from_points_2d(vec![]).points().is_empty());
        let one = Footprint::from_points_2d(vec![Vec2::ONE, Vec2::ONE, Vec2::NAN]);
        assert_eq!(one.points(), &[Vec2::ONE]);
        let line = Footprint::from_points_2d((0..5).map(|i| Vec2::splat(i as f32)).collect());
        assert_eq!(line.points().len(), 2, "{line:?}");
        assert!(line.contains(Vec2::splat(2.0), 1e-6));
        assert!(!line.contains(Vec2::new(2.0, 3.0), 1e-6));
        assert!(
            (line.distance_to_segment(Vec2::new(0.0, 2.0), Vec2::new(-1.0, 2.0)) - 2f32.sqrt())
                .abs()
                < 1e-5
        );
    }

    #[test]
    fn band_range_clips_at_the_band_sides() {
        // Unit square, band 0.25 ≤ x ≤ 0.5 along a diagonal-free axis: s = z spans [0, 1].
        let f = Footprint::from_points_2d(vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 1.0),
        ]);
        // Triangle: at x in [0.25, 0.5], z ranges over [0, 0.75].
        let (lo, hi) = f
            .band_range(Vec2::ZERO, Vec2::X, Vec2::Y, 0.25, 0.5)
            .unwrap();
        assert!(lo.abs() < 1e-6 && (hi - 0.75).abs() < 1e-6, "{lo} {hi}");
        assert_eq!(f.band_range(Vec2::ZERO, Vec2::X, Vec2::Y, 1.5, 2.0), None);
    }

    #[test]
    fn segment_distance() {
        let f = Footprint::from_points_2d(vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ]);
        assert!(
            (f.distance_to_segment(Vec2::new(3.0, -5.0), Vec2::new(3.0, 5.0)) - 2.0).abs() < 1e-6
        );
        assert_eq!(
            f.distance_to_segment(Vec2::new(0.5, -5.0), Vec2::new(0.5, 5.0)),
            0.0
        );
        assert_eq!(
            f.distance_to_segment(Vec2::new(0.2, 0.2), Vec2::new(0.3, 0.3)),
            0.0
        );
    }

    proptest! {
        #[test]
        fn hull_is_convex_ccw_and_contains_all_points(
            pts in prop::collection::vec(prop::array::uniform2(-5.0f32..5.0), 3..40)
        ) {
            let pts: Vec<Vec2> = pts.into_iter().map(Vec2::from_array).collect();
            let f = Footprint::from_points_2d(pts.clone());
            for p in &pts {
                prop_assert!(f.contains(*p, 1e-4), "{p} outside {f:?}");
            }
            let h = f.points();
            if h.len() >= 3 {
                for i in 0..h.len() {
                    let (a, b, c) = (h[i], h[(i + 1) % h.len()], h[(i + 2) % h.len()]);
                    prop_assert!((b - a).perp_dot(c - b) > 0.0, "not strictly convex at {b}");
                }
            }
        }
    }
}

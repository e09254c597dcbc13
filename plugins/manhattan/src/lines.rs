//! Straight line segments of a panorama, as arcs of great circles on the sphere.
//!
//! A straight 3D line projects onto an equirectangular image as a curve, but onto a perspective
//! view as a straight segment, and onto the sphere as an arc of the great circle whose plane
//! holds the line and the centre of projection. So the panorama is cut into overlapping
//! perspective views (90° wide: eight around the horizon, four looking up and four looking down),
//! each is searched for segments, and each segment goes back to the sphere as its two endpoint
//! directions and the normal of its great circle. Everything downstream (vanishing directions,
//! the layout) works with those normals: a line with direction `t` in the world lies on a great
//! circle whose normal is perpendicular to `t`.
//!
//! The detector is a region grower in the manner of LSD (von Gioi et al., "LSD: a Line Segment
//! Detector", IPOL 2012): pixels whose gradient is strong enough seed regions, a region grows
//! over neighbours whose level-line angle (the direction of the edge, perpendicular to the
//! gradient) stays within [`ANGLE_TOLERANCE_RAD`] of the region's, and a region becomes a segment
//! when it is long and its bounding rectangle is densely filled. LSD's a-contrario validation is
//! replaced by a minimum length and density, which are enough for the long structural lines a
//! layout needs.
//!
//! Pixels outside the photographed area (the rows a phone's sweep misses, padded in
//! [`crate::align()`]) take no part: a gradient is only computed where all four pixels are known,
//! so the border of the padding is not mistaken for a line.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use glam::DVec3;
use pano::Plane;
use pano::equirect::sample_dir;
use rayon::prelude::*;

/// A straight segment as an arc on the unit sphere, in the panorama's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The endpoints' directions, unit length.
    pub a: DVec3,
    pub b: DVec3,
    /// The unit normal of the great circle through `a` and `b` (`a × b`, normalised).
    pub normal: DVec3,
    /// The arc's angle, radians.
    pub length_rad: f64,
}

impl Segment {
    /// The segment from `a` to `b` (any lengths); `None` when they are (anti)parallel or not
    /// finite.
    pub fn new(a: DVec3, b: DVec3) -> Option<Segment> {
        let (a, b) = (a.try_normalize()?, b.try_normalize()?);
        let normal = a.cross(b).try_normalize()?;
        Some(Segment {
            a,
            b,
            normal,
            length_rad: a.angle_between(b),
        })
    }

    /// The segment seen from a rotated frame: `rotation` maps this frame's directions to the new
    /// frame's.
    pub fn rotated(&self, rotation: glam::DMat3) -> Segment {
        Segment {
            a: rotation * self.a,
            b: rotation * self.b,
            normal: (rotation * self.normal).normalize_or_zero(),
            length_rad: self.length_rad,
        }
    }

    /// The arc's middle direction.
    pub fn midpoint(&self) -> DVec3 {
        (self.a + self.b).normalize_or_zero()
    }
}

/// The level-line angle tolerance of region growing: LSD's 22.5°.
pub const ANGLE_TOLERANCE_RAD: f64 = PI / 8.0;

/// LSD's gradient threshold for 8-bit grey levels: a quantisation error of 2 grey levels must
/// not move the level-line angle by more than the tolerance, `ρ = 2 / sin τ`.
const GRADIENT_THRESHOLD: f32 = 5.226;

/// The smallest share of a segment's rectangle its region must fill. LSD asks 0.7 of the
/// rectangle it refines; the unrefined rectangle here spans the region's outliers, and a sharp
/// oblique edge's 2×2 gradients fill 0.6 of it.
const MIN_DENSITY: f64 = 0.5;

/// Views narrower than this many pixels find too little; wider ones cost time and find nothing a
/// layout needs. A 1024-wide panorama has 256 pixels per 90°.
const MIN_VIEW_PX: u32 = 64;
const MAX_VIEW_PX: u32 = 320;

/// How to look for segments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineOptions {
    /// The side of each 90° perspective view, pixels; `None` matches the panorama's resolution at
    /// the equator (a quarter of its width), within 64..=320.
    pub view_px: Option<u32>,
    /// The shortest segment kept, as a share of the view's side.
    pub min_length: f64,
}

impl Default for LineOptions {
    fn default() -> Self {
        LineOptions {
            view_px: None,
            // 1/20 of 90°: 4.5° of arc.
            min_length: 0.05,
        }
    }
}

/// A grey panorama (sRGB grey levels, 0..=255) and which pixels were photographed.
#[derive(Clone, Debug)]
pub struct GreyPano {
    pub grey: Plane<f32>,
    /// 1 where the pixel is known, 0 in padding; bilinear samples below 1 touch padding.
    pub known: Plane<f32>,
}

impl GreyPano {
    /// The grey levels of an sRGB image (Rec. 601 luma, as LSD's reference code takes), with
    /// which pixels are known.
    pub fn new(rgb: &Plane<[u8; 3]>, known: Plane<f32>) -> GreyPano {
        GreyPano {
            grey: rgb.map(|&[r, g, b]| {
                0.299 * f32::from(r) + 0.587 * f32::from(g) + 0.114 * f32::from(b)
            }),
            known,
        }
    }
}

/// Whether a bilinear sample of [`GreyPano::known`] touched only photographed pixels (one of
/// padding pulls it below 1).
pub fn is_known(sample: f32) -> bool {
    sample > 0.999
}

/// One perspective view: its camera axes in the panorama's frame.
#[derive(Clone, Copy, Debug)]
struct View {
    forward: DVec3,
    right: DVec3,
    up: DVec3,
}

impl View {
    fn new(yaw: f64, pitch: f64) -> View {
        let (sy, cy) = yaw.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        // Yaw turns right from −Z like longitude; pitch lifts towards +Y.
        let forward = DVec3::new(sy * cp, sp, -cy * cp);
        let right = DVec3::new(cy, 0.0, sy);
        let up = right.cross(forward);
        View { forward, right, up }
    }

    /// The ray through continuous view coordinates `(px, py)` of a `size`-pixel 90° view (pixel
    /// centres at integers + ½, y down).
    fn ray(&self, size: u32, px: f64, py: f64) -> DVec3 {
        let half = f64::from(size) / 2.0;
        self.forward + self.right * ((px - half) / half) - self.up * ((py - half) / half)
    }
}

/// The sixteen views: eight around the horizon every 45°, four 60° up and four 60° down every
/// 90°. Each 90° view at 60° of pitch reaches past the pole, so every direction is inside at least
/// one view, and every line short enough to matter is whole in the view it is nearest the middle
/// of.
fn views() -> Vec<View> {
    let mut views: Vec<View> = (0..8)
        .map(|k| View::new(f64::from(k) * FRAC_PI_4, 0.0))
        .collect();
    for pitch in [PI / 3.0, -PI / 3.0] {
        views.extend((0..4).map(|k| View::new(f64::from(k) * FRAC_PI_2, pitch)));
    }
    views
}

/// The segments of a panorama. Each view keeps the segments whose middle is nearer its own centre
/// than any other view's, so a segment is found once even where views overlap.
pub fn detect(pano: &GreyPano, options: &LineOptions) -> Vec<Segment> {
    let size = options
        .view_px
        .unwrap_or(pano.grey.width() / 4)
        .clamp(MIN_VIEW_PX, MAX_VIEW_PX);
    let min_length_px = (options.min_length * f64::from(size)).max(4.0);
    let views = views();
    views
        .par_iter()
        .flat_map_iter(|view| {
            let (grey, known) = render_view(pano, view, size);
            let grey = blur(&grey, size as usize);
            regions(&grey, &known, size, min_length_px)
                .into_iter()
                .filter_map(|(p, q)| {
                    let seg = Segment::new(view.ray(size, p.0, p.1), view.ray(size, q.0, q.1))?;
                    let mid = seg.midpoint();
                    let own = mid.dot(view.forward);
                    views
                        .iter()
                        .all(|other| other.forward.dot(mid) <= own)
                        .then_some(seg)
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

/// A view's grey levels and known-ness, bilinear from the panorama.
fn render_view(pano: &GreyPano, view: &View, size: u32) -> (Vec<f32>, Vec<bool>) {
    let n = (size * size) as usize;
    let (mut grey, mut known) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for y in 0..size {
        for x in 0..size {
            let dir = view.ray(size, f64::from(x) + 0.5, f64::from(y) + 0.5);
            grey.push(sample_dir(&pano.grey, dir));
            known.push(is_known(sample_dir(&pano.known, dir)));
        }
    }
    (grey, known)
}

/// A separable binomial blur `[1 4 6 4 1] / 16` (σ = 1 pixel), clamped at the borders: sensor
/// and render noise would otherwise break long edges into short regions, and LSD likewise
/// smooths before it looks (its Gaussian sub-sampling).
fn blur(grey: &[f32], s: usize) -> Vec<f32> {
    const TAPS: [f32; 5] = [1.0 / 16.0, 4.0 / 16.0, 6.0 / 16.0, 4.0 / 16.0, 1.0 / 16.0];
    let at = |i: isize| i.clamp(0, s as isize - 1) as usize;
    let mut rows = vec![0f32; s * s];
    for y in 0..s {
        for x in 0..s {
            rows[y * s + x] = TAPS
                .iter()
                .enumerate()
                .map(|(k, w)| w * grey[y * s + at(x as isize + k as isize - 2)])
                .sum();
        }
    }
    let mut out = vec![0f32; s * s];
    for y in 0..s {
        for x in 0..s {
            out[y * s + x] = TAPS
                .iter()
                .enumerate()
                .map(|(k, w)| w * rows[at(y as isize + k as isize - 2) * s + x])
                .sum();
        }
    }
    out
}

type Point = (f64, f64);

/// Line segments of one square grey image, as endpoint pairs in continuous pixel coordinates.
fn regions(grey: &[f32], known: &[bool], size: u32, min_length_px: f64) -> Vec<(Point, Point)> {
    let s = size as usize;
    // LSD's 2×2 gradient, at the centre of each 2×2 block; the last row and column have none.
    let mut magnitude = vec![0f32; s * s];
    let mut angle = vec![0f32; s * s];
    for y in 0..s - 1 {
        for x in 0..s - 1 {
            let i = y * s + x;
            if !(known[i] && known[i + 1] && known[i + s] && known[i + s + 1]) {
                continue;
            }
            let (a, b, c, d) = (grey[i], grey[i + 1], grey[i + s], grey[i + s + 1]);
            let gx = (b + d - a - c) * 0.5;
            let gy = (c + d - a - b) * 0.5;
            let m = gx.hypot(gy);
            if m > GRADIENT_THRESHOLD {
                magnitude[i] = m;
                // The level-line angle: the edge's direction, with the brighter side on its left.
                angle[i] = gx.atan2(-gy);
            }
        }
    }
    // Strongest pixels seed first (LSD's pseudo-ordering by bins of gradient magnitude).
    let max = magnitude.iter().copied().fold(0f32, f32::max);
    if max <= 0.0 {
        return Vec::new();
    }
    const BINS: usize = 1024;
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); BINS];
    for (i, &m) in magnitude.iter().enumerate() {
        if m > 0.0 {
            let b = ((m / max) * (BINS - 1) as f32) as usize;
            bins[BINS - 1 - b.min(BINS - 1)].push(i as u32);
        }
    }
    let mut used = vec![false; s * s];
    let mut segments = Vec::new();
    let mut region: Vec<u32> = Vec::new();
    let tolerance = ANGLE_TOLERANCE_RAD as f32;
    for &seed in bins.iter().flatten() {
        if used[seed as usize] {
            continue;
        }
        region.clear();
        region.push(seed);
        used[seed as usize] = true;
        let (mut sum_cos, mut sum_sin) = (
            f64::from(angle[seed as usize].cos()),
            f64::from(angle[seed as usize].sin()),
        );
        let mut region_angle = angle[seed as usize];
        let mut next = 0;
        while next < region.len() {
            let i = region[next] as usize;
            next += 1;
            let (x, y) = ((i % s) as isize, (i / s) as isize);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= s as isize || ny >= s as isize {
                        continue;
                    }
                    let j = ny as usize * s + nx as usize;
                    if used[j] || magnitude[j] <= 0.0 {
                        continue;
                    }
                    let mut diff = (angle[j] - region_angle).abs();
                    if diff > std::f32::consts::PI {
                        diff = std::f32::consts::TAU - diff;
                    }
                    if diff < tolerance {
                        used[j] = true;
                        region.push(j as u32);
                        sum_cos += f64::from(angle[j].cos());
                        sum_sin += f64::from(angle[j].sin());
                        region_angle = sum_sin.atan2(sum_cos) as f32;
                    }
                }
            }
        }
        if let Some(segment) = rectangle(&region, &magnitude, s, min_length_px) {
            segments.push(segment);
        }
    }
    segments
}

/// The segment of a region: its magnitude-weighted principal axis, cut to the region's extent;
/// `None` when it is short or its rectangle is sparsely filled.
fn rectangle(
    region: &[u32],
    magnitude: &[f32],
    s: usize,
    min_length_px: f64,
) -> Option<(Point, Point)> {
    if (region.len() as f64) < min_length_px {
        return None;
    }
    let (mut sw, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for &i in region {
        let w = f64::from(magnitude[i as usize]);
        // The gradient lives at the centre of its 2×2 block.
        let (x, y) = ((i as usize % s) as f64 + 1.0, (i as usize / s) as f64 + 1.0);
        sw += w;
        cx += w * x;
        cy += w * y;
    }
    let (cx, cy) = (cx / sw, cy / sw);
    let (mut ixx, mut iyy, mut ixy) = (0.0, 0.0, 0.0);
    for &i in region {
        let w = f64::from(magnitude[i as usize]);
        let (x, y) = (
            (i as usize % s) as f64 + 1.0 - cx,
            (i as usize / s) as f64 + 1.0 - cy,
        );
        ixx += w * x * x;
        iyy += w * y * y;
        ixy += w * x * y;
    }
    // The major axis of the second moments.
    let theta = 0.5 * (2.0 * ixy).atan2(ixx - iyy);
    let (dy, dx) = theta.sin_cos();
    let (mut lo, mut hi, mut wlo, mut whi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &i in region {
        let (x, y) = (
            (i as usize % s) as f64 + 1.0 - cx,
            (i as usize / s) as f64 + 1.0 - cy,
        );
        let along = x * dx + y * dy;
        let across = -x * dy + y * dx;
        lo = lo.min(along);
        hi = hi.max(along);
        wlo = wlo.min(across);
        whi = whi.max(across);
    }
    let length = hi - lo + 1.0;
    let width = whi - wlo + 1.0;
    if length < min_length_px || (region.len() as f64) < MIN_DENSITY * length * width {
        return None;
    }
    // Half a pixel in from the region's ends, where the edge really is.
    let (lo, hi) = (lo + 0.5, hi - 0.5);
    Some(((cx + lo * dx, cy + lo * dy), (cx + hi * dx, cy + hi * dy)))
}

/// The longitude of a direction, radians in (−π, π], as the panorama's columns count it.
pub fn longitude(dir: DVec3) -> f64 {
    dir.x.atan2(-dir.z)
}

pub use room::layout::path::angle_diff;

#[cfg(test)]
mod tests {
    use super::*;

    /// A panorama of a box room, dark walls against a bright floor and ceiling: its twelve edges
    /// are found, and every segment lies on one of them.
    #[test]
    fn box_room_edges_are_segments() {
        let pano = crate::tests::box_room_pano(1024, [-2.0, 3.0, -1.5, 2.5], -1.5, 1.2);
        let segments = detect(&pano, &LineOptions::default());
        assert!(segments.len() >= 12, "{} segments", segments.len());
        // Each segment's great circle holds a room edge: its normal is perpendicular to one of the
        // three axes.
        for s in &segments {
            let off = [DVec3::X, DVec3::Y, DVec3::Z]
                .iter()
                .map(|axis| s.normal.dot(*axis).abs())
                .fold(f64::MAX, f64::min);
            assert!(off < 0.03, "segment {s:?} is on no axis ({off})");
        }
        let total: f64 = segments.iter().map(|s| s.length_rad).sum();
        assert!(total > 8.0, "only {total} rad of segments");
    }

    #[test]
    fn flat_and_padded_images_have_no_segments() {
        let flat = GreyPano {
            grey: Plane::filled(512, 256, 128.0),
            known: Plane::filled(512, 256, 1.0),
        };
        assert!(detect(&flat, &LineOptions::default()).is_empty());
        // A bright band between unknown rows: its borders are the padding's, not lines.
        let padded = GreyPano {
            grey: Plane::from_fn(
                512,
                256,
                |_, y| if (64..192).contains(&y) { 200.0 } else { 0.0 },
            ),
            known: Plane::from_fn(
                512,
                256,
                |_, y| if (64..192).contains(&y) { 1.0 } else { 0.0 },
            ),
        };
        assert!(detect(&padded, &LineOptions::default()).is_empty());
    }

    #[test]
    fn segment_of_parallel_directions_is_none() {
        assert!(Segment::new(DVec3::X, DVec3::X * 2.0).is_none());
        assert!(Segment::new(DVec3::X, -DVec3::X).is_none());
        assert!(Segment::new(DVec3::X, DVec3::new(f64::NAN, 0.0, 1.0)).is_none());
        let s = Segment::new(DVec3::X, DVec3::Y).unwrap();
        assert!((s.normal - DVec3::Z).length() < 1e-12);
        assert!((s.length_rad - FRAC_PI_2).abs() < 1e-12);
    }
}

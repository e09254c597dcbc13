//! The renderer: a small CPU path tracer for diffuse rooms, run twice from the same camera
//! (with and without clutter), writing every signal of the bundle.
//!
//! **Signals from the pixel centre.** Depth, normal, label, albedo and the clutter flag come from
//! the one ray through the pixel's centre (`pano::equirect`'s mapping), so they are exact rather than
//! averaged across edges: depth is the Euclidean distance along that ray.
//!
//! **Light transport.** Surfaces are Lambertian. Radiance leaving a point is
//! `L = Le + ρ·S`, with the *shading* `S = E/π` (`E` the irradiance). At a camera ray's hit the
//! direct irradiance is estimated by next-event estimation of every source: each point and spot
//! light with a shadow ray (`E = I·cos θ / r²`, the inverse-square law; spots fade smoothly between
//! their inner and outer cones); each window pane with Lambert's exact polygon irradiance
//! ([`polygon_form_factor`]) times the visibility of one random point of the pane, which gives soft
//! window shadows; the sun through the glass. Indirect light follows `bounces` cosine-weighted
//! bounces (the cosine and 1/π of the estimator cancel, so a bounce multiplies the throughput by
//! the reflectance, here the material's mean albedo); each bounce vertex takes one source picked
//! in proportion to its unshadowed contribution, with the inverse-square law floored at
//! [`BOUNCE_MIN_DIST_M`]. Sunlight's first bounce is estimated explicitly from the sun patches
//! (`sun_bounce`). Emission met by bounce rays is ignored because it is counted by the direct
//! estimate already (window glass) or carried by a point light (lamp shades), so nothing is
//! counted twice. One bounce sample's contribution is capped at [`INDIRECT_CLAMP_EXPOSED`] of the
//! white point (firefly clamp, a small bias towards darker indirect light).
//!
//! **Full and empty together.** A camera ray that meets the same surface in both rooms (anything
//! but clutter) is shaded once for both: the texture is looked up once and each shadow ray asks
//! the empty room's blockers first and clutter only when they leave the way open
//! ([`Room::occluded_both`]). The paths part at the first bounce.
//!
//! **Sampling.** Each pixel takes `samples_per_pixel` samples, jittered within its footprint
//! (anti-aliasing). Random numbers are a rank-1 lattice (the R2 sequence of M. Roberts, "The
//! unreasonable effectiveness of quasirandom sequences", 2018) over the pixel's samples, with a
//! per-pixel, per-dimension random shift and sample shuffle hashed from `(seed, pixel,
//! dimension)`. Nothing depends on which thread renders a pixel, so output is byte-identical
//! across runs and thread counts. The full and the emptied room use the *same* numbers, so where
//! their light paths coincide the two agree exactly, and they differ only where clutter changes
//! what light does (its shadows, its bounce).
//!
//! **Camera.** Exposure is set once per room from the full render (the solid-angle-weighted
//! log-average luminance mapped to [`EXPOSURE_KEY`], as a camera's auto-exposure does) and used for
//! both versions. Tone mapping is linear up to [`SHOULDER_START`] and rolls off smoothly to 1
//! above it, then the sRGB transfer function encodes 8 bits.

use std::f32::consts::{FRAC_1_PI, PI, TAU};

use glam::{Vec3, Vec3A};
use pano::{Bundle, Equirect, Plane};
use rayon::prelude::*;

use crate::room::{Hit, Light, RAY_OFFSET_M, Room, SurfaceOptics};
use crate::shape::Ray;

/// Mid-grey key of the auto-exposure (Reinhard et al., "Photographic tone reproduction", 2002,
/// use 0.18 for a normal-key scene; interiors with bright windows read better slightly higher).
pub const EXPOSURE_KEY: f32 = 0.22;
/// Where the tone curve leaves the identity.
pub const SHOULDER_START: f32 = 0.8;

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderConfig {
    pub width: u32,
    pub height: u32,
    pub samples_per_pixel: u32,
    /// Indirect bounces after the first hit (0 = direct light only).
    pub bounces: u32,
    /// Seeds the per-pixel random numbers.
    pub seed: u64,
    /// Linear scale from radiance to the [0, 1] image; `None` sets it from the full render.
    pub exposure: Option<f32>,
    /// Largest luminance of the shading one bounce may add to one sample; `None` uses
    /// [`INDIRECT_CLAMP_EXPOSED`] over the exposure of a preview render, `Some(f32::INFINITY)`
    /// disables clamping (unbiased, noisier).
    pub indirect_clamp: Option<f32>,
}

impl RenderConfig {
    /// The defaults `vispi synth` uses at a given size: 4 samples per pixel, one bounce.
    pub fn new(width: u32, height: u32, seed: u64) -> Self {
        RenderConfig {
            width,
            height,
            samples_per_pixel: 4,
            bounces: 1,
            seed,
            exposure: None,
            indirect_clamp: None,
        }
    }
}

/// Every signal of one version (full or empty) of a room, in physical units (before exposure).
#[derive(Clone, Debug, PartialEq)]
pub struct Signals {
    /// Euclidean distance of the centre ray's hit; 0 where the ray meets nothing.
    pub depth_m: Plane<f32>,
    /// World-frame unit normals facing the camera.
    pub normal: Plane<Vec3>,
    pub semantic: Plane<u8>,
    /// Linear albedo at the centre hit.
    pub albedo: Plane<Vec3>,
    /// Whether the centre ray meets clutter.
    pub clutter: Plane<bool>,
    /// Mean linear radiance over the pixel's samples.
    pub radiance: Plane<Vec3>,
    /// Mean shading `S` (radiance = emission + albedo × S), see the module docs.
    pub shading: Plane<Vec3>,
}

/// Both versions of a room and the exposure that maps them to images.
#[derive(Clone, Debug, PartialEq)]
pub struct Rendering {
    pub full: Signals,
    pub empty: Signals,
    pub exposure: f32,
}

#[derive(Clone, Copy, Default)]
struct PixelOut {
    depth_m: f32,
    normal: Vec3,
    label: u8,
    albedo: Vec3,
    clutter: bool,
    radiance: Vec3,
    shading: Vec3,
}

/// The R2 lattice generators: 1/φ₂ and 1/φ₂², φ₂ the plastic number (Roberts 2018).
const R2: (f64, f64) = (0.754_877_666_246_692_7, 0.569_840_290_998_053_3);

/// SplitMix64's finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mix.
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The random numbers of one sample of one pixel.
struct Sampler {
    pixel_key: u64,
    sample: u32,
    count: u32,
}

impl Sampler {
    /// A 2-D point for dimension pair `dim`: lattice point `π(sample)` shifted by a random
    /// offset, where `π` is a random permutation of the pixel's sample indices; both hashed from
    /// the pixel and `dim`. Each pair on its own is stratified over the pixel's samples; the
    /// independent permutations decorrelate the pairs (without them, two pairs would lie on one
    /// line of the unit square and their joint integral would not converge), as PBRT's
    /// stratified sampler does by shuffling each dimension.
    fn get2(&self, dim: u32) -> (f32, f32) {
        let h = mix64(self.pixel_key ^ u64::from(dim).wrapping_mul(0xD1B5_4A32_D192_ED03));
        let i = f64::from(permute(self.sample, self.count, (h >> 40) as u32));
        let (ox, oy) = (
            (h & 0xFFFFF) as f64 / 1_048_576.0,
            ((h >> 20) & 0xFFFFF) as f64 / 1_048_576.0,
        );
        let x = (ox + i * R2.0).fract();
        let y = (oy + i * R2.1).fract();
        // Below 1 in f32 (the cast could round 0.99999999 up to 1.0).
        ((x as f32).min(0.999_999_94), (y as f32).min(0.999_999_94))
    }
}

/// A pseudo-random permutation of `0..count` keyed by `key`, evaluated at `i < count`:
/// a bijection of the smallest power-of-two range holding `count` (xor, odd multiply and
/// xor-shift rounds, each invertible modulo 2^w), walked until it lands below `count` (cycle
/// walking keeps it a bijection of `0..count`).
fn permute(i: u32, count: u32, key: u32) -> u32 {
    if count <= 1 {
        return 0;
    }
    let bits = 32 - (count - 1).leading_zeros();
    let mask = if bits >= 32 {
        u32::MAX
    } else {
        (1 << bits) - 1
    };
    let shift = (bits / 2).max(1);
    let mut x = i;
    loop {
        x ^= key & mask;
        x = x.wrapping_mul(0x9E37_79B1 | 1) & mask;
        x ^= x >> shift;
        x = (x ^ (key >> 16)).wrapping_mul(0x85EB_CA6B | 1) & mask;
        x ^= x >> shift;
        if x < count {
            return x;
        }
    }
}

/// Dimension pairs: 0 pixel jitter; then per path vertex 16 pairs (bounce direction + lights).
const DIMS_PER_VERTEX: u32 = 16;

/// A cosine-weighted direction about the unit `n` (Malley's method on a concentric-free disk).
fn cosine_direction(n: Vec3A, (u1, u2): (f32, f32)) -> Vec3A {
    let r = u1.sqrt();
    let phi = TAU * u2;
    let (s, c) = phi.sin_cos();
    let z = (1.0 - u1).max(0.0).sqrt();
    // Orthonormal basis (Duff et al., "Building an orthonormal basis, revisited", JCGT 2017).
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t = Vec3A::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let bt = Vec3A::new(b, sign + n.y * n.y * a, -n.y);
    (t * (r * c) + bt * (r * s) + n * z).normalize_or_zero()
}

/// Closest a point or spot light is taken to be when lighting a bounce vertex, metres.
pub const BOUNCE_MIN_DIST_M: f32 = 0.5;

/// Most light candidates one point considers (lights plus two panes per window).
const MAX_CANDIDATES: usize = 24;

/// One source's unshadowed irradiance at a point and the shadow ray that decides it. A window
/// pane met at a bounce vertex carries only a cheap `weight` and its corners: its exact
/// irradiance is computed only if it is the one picked.
#[derive(Clone, Copy)]
struct Candidate {
    irradiance: Vec3A,
    weight: f32,
    pane: Option<[Vec3A; 4]>,
    radiance: Vec3A,
    dir: Vec3A,
    dist: f32,
}

/// Which lights a direct estimate takes, at which path vertex.
#[derive(Clone, Copy)]
struct Direct {
    /// 0 for the camera ray's hit, k for the k-th bounce (selects sampler dimensions).
    vertex: u32,
    /// A shadow ray per light and pane, or one for a light picked at random.
    all: bool,
    with_sun: bool,
}

/// Direct irradiance `E` at `p` with unit normal `n` (facing the side the light must come
/// from), from the lights, windows and the sun, with shadows. With `all` every light and pane
/// gets a shadow ray; otherwise one is picked with probability proportional to its unshadowed
/// luminance and its contribution divided by that probability (unbiased, one ray instead of
/// many; used at bounce vertices, whose noise the camera sees only through a reflection). The
/// sun always gets its own ray. `vertex` selects the sampler dimensions.
#[expect(
    clippy::too_many_lines,
    reason = "the inner loop of the path tracer's direct term: one pass over the lights, kept whole so its branches read together"
)]
fn direct_irradiance(
    room: &Room,
    p: Vec3A,
    n: Vec3A,
    versions: Versions,
    sampler: &Sampler,
    mode: Direct,
) -> (Vec3A, Vec3A) {
    let Direct {
        vertex,
        all,
        with_sun,
    } = mode;
    let origin = p + n * RAY_OFFSET_M;
    let mut candidates = [Candidate {
        irradiance: Vec3A::ZERO,
        weight: 0.0,
        pane: None,
        radiance: Vec3A::ZERO,
        dir: Vec3A::ZERO,
        dist: 0.0,
    }; MAX_CANDIDATES];
    let mut count = 0;
    let mut push = |c: Candidate| {
        if count < MAX_CANDIDATES {
            candidates[count] = c;
            count += 1;
        }
    };
    for light in &room.lights {
        let (position, intensity, spot) = match *light {
            Light::Point {
                position,
                intensity,
            } => (position, intensity, None),
            Light::Spot {
                position,
                direction,
                intensity,
                cos_inner,
                cos_outer,
            } => (position, intensity, Some((direction, cos_inner, cos_outer))),
        };
        // Geometry from the surface point itself; only the shadow ray starts off the surface.
        let to_light = Vec3A::from(position) - p;
        let dist2 = to_light.length_squared();
        if dist2 <= 1e-12 {
            continue;
        }
        let dist = dist2.sqrt();
        let dir = to_light / dist;
        let cos = n.dot(dir);
        if cos <= 0.0 {
            continue;
        }
        let cone = match spot {
            None => 1.0,
            Some((axis, cos_inner, cos_outer)) => {
                spot_falloff(-dir.dot(Vec3A::from(axis)), cos_inner, cos_outer)
            }
        };
        if cone > 0.0 {
            // At bounce vertices the inverse-square law is floored at BOUNCE_MIN_DIST_M:
            // a wall 5 cm from a sconce is a legitimate hot spot to the camera, but as the
            // source of indirect light it would be a firefly in every pixel that reaches it.
            let falloff = if all {
                dist2
            } else {
                dist2.max(BOUNCE_MIN_DIST_M * BOUNCE_MIN_DIST_M)
            };
            let irradiance = Vec3A::from(intensity) * (cone * cos / falloff);
            push(Candidate {
                irradiance,
                weight: luminance(Vec3::from(irradiance)),
                pane: None,
                radiance: Vec3A::ZERO,
                dir,
                dist: (Vec3A::from(position) - origin).dot(dir),
            });
        }
    }
    let mut dim = 1 + vertex * DIMS_PER_VERTEX + 2;
    for window in room.windows() {
        let wall = &room.walls[window.wall];
        for (lo, hi, bottom, top) in window.panes() {
            let (u, v) = sampler.get2(dim);
            dim += 1;
            let corners = [
                wall.point(lo, bottom),
                wall.point(hi, bottom),
                wall.point(hi, top),
                wall.point(lo, top),
            ]
            .map(Vec3A::from);
            // Visibility towards one random point of the pane (the ratio estimator of Heitz,
            // Hill & McGuire 2018 with one sample): exact where the pane is wholly visible or
            // hidden, and a soft penumbra between.
            let q = Vec3A::from(wall.point(lo + u * (hi - lo), bottom + v * (top - bottom)));
            let to_q = q - origin;
            let dist = to_q.length();
            if dist <= 0.0 || corners.iter().all(|&c| n.dot(c - p) <= 0.0) {
                continue;
            }
            let radiance = Vec3A::from(window.radiance);
            let (irradiance, weight, pane) = if all {
                let unoccluded = polygon_form_factor(p, n, &corners);
                if unoccluded <= 0.0 {
                    continue;
                }
                (radiance * (PI * unoccluded), 0.0, None)
            } else {
                // The pane's irradiance as if it were small and seen from its centre, floored
                // so that no pane that can light the point has zero probability.
                let centre = 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]);
                let to_c = centre - p;
                let d2 = to_c.length_squared().max(1e-4);
                let dir_c = to_c / d2.sqrt();
                let cos_p = n.dot(dir_c).max(0.0) + 0.05;
                let cos_w = (-dir_c.dot(Vec3A::from(wall.normal()))).max(0.05);
                let area = (hi - lo) * (top - bottom);
                let weight = luminance(Vec3::from(radiance)) * area * cos_p * cos_w / d2;
                (Vec3A::ZERO, weight, Some(corners))
            };
            push(Candidate {
                irradiance,
                weight,
                pane,
                radiance,
                dir: to_q / dist,
                // Stop just short of the glass so the window's own wall is not a blocker.
                dist: dist * (1.0 - 1e-4),
            });
        }
    }
    let candidates = &candidates[..count];
    // Visibility for (full, empty); a version not asked for counts as unlit.
    let visible = |ray: &Ray, t_max: f32| -> (bool, bool) {
        match versions {
            Versions::Both => {
                let (full, empty) = room.occluded_both(ray, t_max);
                (!full, !empty)
            }
            Versions::Full => (!room.occluded(ray, t_max, true), false),
            Versions::Empty => (false, !room.occluded(ray, t_max, false)),
        }
    };
    let (mut e_full, mut e_empty) = (Vec3A::ZERO, Vec3A::ZERO);
    let mut add = |(full, empty): (bool, bool), e: Vec3A| {
        if full {
            e_full += e;
        }
        if empty {
            e_empty += e;
        }
    };
    if all {
        for c in candidates {
            add(visible(&Ray::new(origin, c.dir), c.dist), c.irradiance);
        }
    } else if !candidates.is_empty() {
        let weight = |c: &Candidate| c.weight.max(1e-12);
        let total: f32 = candidates.iter().map(weight).sum();
        let (u, _) = sampler.get2(1 + vertex * DIMS_PER_VERTEX + 1);
        let mut target = u * total;
        let mut chosen = candidates[candidates.len() - 1];
        for c in candidates {
            target -= weight(c);
            if target < 0.0 {
                chosen = *c;
                break;
            }
        }
        let irradiance = match chosen.pane {
            Some(corners) => chosen.radiance * (PI * polygon_form_factor(p, n, &corners)),
            None => chosen.irradiance,
        };
        if irradiance.max_element() > 0.0 {
            add(
                visible(&Ray::new(origin, chosen.dir), chosen.dist),
                irradiance * (total / weight(&chosen)),
            );
        }
    }
    if let Some(sun) = room.sun.as_ref().filter(|_| with_sun) {
        let dir = Vec3A::from(sun.dir_to_sun);
        let cos = n.dot(dir);
        if cos > 0.0 {
            let ray = Ray::new(origin, dir);
            let reaches = match versions {
                Versions::Both => room.sun_reaches_both(&ray),
                Versions::Full => (room.sun_reaches(&ray, true), false),
                Versions::Empty => (false, room.sun_reaches(&ray, false)),
            };
            add(reaches, Vec3A::from(sun.irradiance) * cos);
        }
    }
    (e_full, e_empty)
}

/// Which versions of the room a direct estimate is for.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Versions {
    Full,
    Empty,
    /// Both at once, sharing every ray that clutter cannot change.
    Both,
}

impl Versions {
    fn of(clutter: bool) -> Self {
        if clutter {
            Versions::Full
        } else {
            Versions::Empty
        }
    }

    /// The estimate of the one version asked for.
    fn pick(self, (full, empty): (Vec3A, Vec3A)) -> Vec3A {
        if self == Versions::Empty { empty } else { full }
    }
}

/// Irradiance at `p` from sunlight after one diffuse reflection: next-event estimation towards
/// the sun patches. Sunlight crossing a pane of glass (area `A`, at angle `θ_g` to the sun) lands
/// on the first surface behind it; a point `g` drawn uniformly on the pane and traced along the
/// sun's direction gives a landing point `y` whose area density is `cos θ_g / (A · cos θ_y)`,
/// and the irradiance it reflects to `p` is `ρ_y E_sun cos θ_y · cos θ_p cos θ'_y / (π d²)`, so
/// one sample contributes `ρ_y E_sun A cos θ_g cos θ_p cos θ'_y / (π d²)`. Bounce rays then skip
/// the sun at their first hit, which this term already counts. Without it, a bright sun patch
/// reached only by chance through cosine bounces shows as fireflies at a few samples per pixel.
fn sun_bounce(
    room: &Room,
    p: Vec3A,
    n: Vec3A,
    clutter: bool,
    sampler: &Sampler,
    clamp: f32,
) -> Vec3A {
    let Some(sun) = &room.sun else {
        return Vec3A::ZERO;
    };
    let to_sun = Vec3A::from(sun.dir_to_sun);
    let origin = p + n * RAY_OFFSET_M;
    let mut e = Vec3A::ZERO;
    let mut dim = 1 + 9;
    for window in room.windows() {
        let wall = &room.walls[window.wall];
        let inward = Vec3A::from(wall.normal());
        let cos_g = -to_sun.dot(inward);
        if cos_g <= 0.0 {
            continue;
        }
        for (lo, hi, bottom, top) in window.panes() {
            let (u, v) = sampler.get2(dim);
            dim += 1;
            let area = (hi - lo).max(0.0) * (top - bottom).max(0.0);
            let g = Vec3A::from(wall.point(lo + u * (hi - lo), bottom + v * (top - bottom)));
            let Some(landing) = room.trace(
                &Ray::new(g + inward * RAY_OFFSET_M, -to_sun),
                f32::INFINITY,
                clutter,
            ) else {
                continue;
            };
            let Some(rho) = room.mean_reflectance(&landing) else {
                continue;
            };
            let y = landing.point + landing.normal * RAY_OFFSET_M;
            let to_y = y - origin;
            // A floor on the landing's distance keeps a point right beside a patch finite.
            let dist2 = to_y.length_squared().max(0.01);
            let dist = to_y.length();
            if dist <= 0.0 {
                continue;
            }
            let dir = to_y / dist;
            let (cos_p, cos_y) = (n.dot(dir), -landing.normal.dot(dir));
            if cos_p <= 0.0 || cos_y <= 0.0 || rho.max_element() <= 0.0 {
                continue;
            }
            if room.occluded(&Ray::new(origin, dir), dist * (1.0 - 1e-4), clutter) {
                continue;
            }
            let sample =
                rho * Vec3A::from(sun.irradiance) * (area * cos_g * cos_p * cos_y / (PI * dist2));
            e += clamp_luminance(sample * FRAC_1_PI, clamp) * PI;
        }
    }
    e
}

/// `c` scaled down so that its luminance is at most `max`.
fn clamp_luminance(c: Vec3A, max: f32) -> Vec3A {
    let lum = luminance(Vec3::from(c));
    if lum > max { c * (max / lum) } else { c }
}

/// The form factor from a point with unit normal `n` to a planar polygon (`corners` in order):
/// the irradiance the polygon gives when it emits unit radiance, divided by π. Lambert's formula
/// `F = (1/2π) Σ θ_k (n · û_k)`, `θ_k` the angle between the directions to consecutive corners and
/// `û_k` their normalised cross product, after clipping the polygon to the half-space in front
/// of the point (Sutherland–Hodgman), so polygons that cross the point's horizon are handled.
/// Exact for any polygon; returns 0 for one wholly behind the point.
pub fn polygon_form_factor(p: Vec3A, n: Vec3A, corners: &[Vec3A; 4]) -> f32 {
    // Clip against the plane n·(q − p) = 0; a quad clipped by a plane has at most 5 corners.
    let mut clipped = [Vec3A::ZERO; 8];
    let mut count = 0;
    for k in 0..4 {
        let (a, b) = (corners[k] - p, corners[(k + 1) % 4] - p);
        let (da, db) = (n.dot(a), n.dot(b));
        if da >= 0.0 {
            clipped[count] = a;
            count += 1;
        }
        if (da >= 0.0) != (db >= 0.0) {
            let t = da / (da - db);
            clipped[count] = a + (b - a) * t;
            count += 1;
        }
    }
    if count < 3 {
        return 0.0;
    }
    let mut sum = 0.0f32;
    for k in 0..count {
        let (a, b) = (
            clipped[k].normalize_or_zero(),
            clipped[(k + 1) % count].normalize_or_zero(),
        );
        let cross = a.cross(b);
        let len = cross.length();
        if len <= 1e-9 {
            continue;
        }
        let theta = fast_acos(a.dot(b));
        sum += theta * n.dot(cross / len);
    }
    // The winding decides the sign; the polygon is in front, so the magnitude is the answer.
    sum.abs() / (2.0 * PI)
}

/// `acos(x)` for `x` in [−1, 1] (clamped), absolute error ≤ 2e-7 rad: Abramowitz & Stegun
/// 4.4.46, `acos x = √(1 − x) · Σ aₖ xᵏ` on [0, 1], with `acos(−x) = π − acos x`. Several times
/// faster than libm's, and the form factor calls it for every corner of every pane.
fn fast_acos(x: f32) -> f32 {
    const A: [f32; 8] = [
        // A&S give 1.5707963050, which is π/2 to f32 precision.
        std::f32::consts::FRAC_PI_2,
        -0.214_598_8,
        0.088_978_99,
        -0.050_174_3,
        0.030_891_88,
        -0.017_088_126,
        0.006_670_09,
        -0.001_262_491,
    ];
    let ax = x.abs().min(1.0);
    let mut poly = A[7];
    for k in (0..7).rev() {
        poly = poly * ax + A[k];
    }
    let r = (1.0 - ax).sqrt() * poly;
    if x < 0.0 { PI - r } else { r }
}

/// Smooth spot-light cone: 1 inside `cos_inner`, 0 outside `cos_outer`, smoothstep between.
fn spot_falloff(cos_angle: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    if cos_inner <= cos_outer {
        return if cos_angle >= cos_outer { 1.0 } else { 0.0 };
    }
    let t = ((cos_angle - cos_outer) / (cos_inner - cos_outer)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The direct irradiance at a point, with the sampler of pixel 0, sample 0 (for tests of the
/// lighting maths: point and spot lights need no random numbers).
pub fn irradiance_at(room: &Room, point: Vec3, normal: Vec3, clutter: bool) -> Vec3 {
    let sampler = Sampler {
        pixel_key: 0,
        sample: 0,
        count: 1,
    };
    let versions = Versions::of(clutter);
    Vec3::from(versions.pick(direct_irradiance(
        room,
        Vec3A::from(point),
        Vec3A::from(normal),
        versions,
        &sampler,
        Direct {
            vertex: 0,
            all: true,
            with_sun: true,
        },
    )))
}

/// Radiance and shading of a path whose first hit is `hit` and whose direct irradiance there is
/// `direct`: the sun's first bounce and `bounces` indirect bounces are added here.
#[allow(
    clippy::too_many_arguments,
    reason = "one path's full state; a struct would only rename it"
)]
fn finish_path(
    room: &Room,
    hit: &Hit,
    optics: &SurfaceOptics,
    direct: Vec3A,
    clutter: bool,
    bounces: u32,
    clamp: f32,
    sampler: &Sampler,
) -> (Vec3A, Vec3A) {
    let mut shading = direct * FRAC_1_PI;
    if bounces > 0 {
        shading += sun_bounce(room, hit.point, hit.normal, clutter, sampler, clamp) * FRAC_1_PI;
    }
    let mut throughput = Vec3A::ONE;
    let (mut p, mut n) = (hit.point, hit.normal);
    for bounce in 1..=bounces {
        let dir = cosine_direction(n, sampler.get2(1 + bounce * DIMS_PER_VERTEX));
        let next_ray = Ray::new(p + n * RAY_OFFSET_M, dir);
        let Some(next) = room.trace(&next_ray, f32::INFINITY, clutter) else {
            break;
        };
        // Bounce vertices reflect with their material's mean albedo: its texture would cost a
        // noise evaluation per bounce and only add noise to the indirect light.
        let Some(reflectance) = room.mean_reflectance(&next) else {
            break;
        };
        throughput *= reflectance;
        if throughput.max_element() <= 0.0 {
            break;
        }
        let versions = Versions::of(clutter);
        let e = versions.pick(direct_irradiance(
            room,
            next.point,
            next.normal,
            versions,
            sampler,
            Direct {
                vertex: bounce,
                all: false,
                with_sun: bounce > 1,
            },
        ));
        // Firefly clamp: a bounce that lands right next to a bulb carries far more than its
        // share; capping its luminance trades a little energy (bias) for much less noise at a
        // few samples per pixel.
        shading += clamp_luminance(throughput * e * FRAC_1_PI, clamp);
        (p, n) = (next.point, next.normal);
    }
    (optics.emission + optics.reflectance * shading, shading)
}

/// Radiance and shading seen by a camera ray that first meets `hit`, for `versions` (one, or
/// both when `hit` is the same in the full and the empty room): `[full, empty]`.
fn camera_path(
    room: &Room,
    hit: &Hit,
    versions: Versions,
    bounces: u32,
    clamp: f32,
    sampler: &Sampler,
) -> [(Vec3A, Vec3A); 2] {
    let optics = room.optics(hit);
    if optics.is_glass {
        // Glass only emits; its shading is defined so that albedo × shading = radiance.
        let shading = optics.emission / optics.albedo.max(Vec3A::splat(1e-3));
        return [(optics.emission, shading); 2];
    }
    let direct = direct_irradiance(
        room,
        hit.point,
        hit.normal,
        versions,
        sampler,
        Direct {
            vertex: 0,
            all: true,
            with_sun: true,
        },
    );
    let mut out = [(Vec3A::ZERO, Vec3A::ZERO); 2];
    for (k, clutter) in [(0, true), (1, false)] {
        if versions == Versions::Both || versions == Versions::of(clutter) {
            let e = if clutter { direct.0 } else { direct.1 };
            out[k] = finish_path(room, hit, &optics, e, clutter, bounces, clamp, sampler);
        }
    }
    out
}

/// Renders both versions of `room`.
pub fn render(room: &Room, config: &RenderConfig) -> Rendering {
    let config = &RenderConfig {
        indirect_clamp: Some(
            config
                .indirect_clamp
                .unwrap_or_else(|| INDIRECT_CLAMP_EXPOSED / preview_exposure(room, config)),
        ),
        ..*config
    };
    let eq = Equirect {
        width: config.width,
        height: config.height,
    };
    let spp = config.samples_per_pixel.max(1);
    let width = config.width as usize;
    let pixels: Vec<(PixelOut, PixelOut)> = (0..eq.pixel_count())
        .into_par_iter()
        .with_min_len(64)
        .map(|index| {
            let (x, y) = ((index % width) as u32, (index / width) as u32);
            render_pixel(room, &eq, config, spp, x, y, index as u64)
        })
        .collect();
    let plane =
        |f: &dyn Fn(&(PixelOut, PixelOut)) -> PixelOut| pixels.iter().map(f).collect::<Vec<_>>();
    let signals = |outs: Vec<PixelOut>| {
        let make = |g: &dyn Fn(&PixelOut) -> Vec3| {
            Plane::from_vec(eq.width, eq.height, outs.iter().map(g).collect())
        };
        let build = || -> Option<Signals> {
            Some(Signals {
                depth_m: Plane::from_vec(
                    eq.width,
                    eq.height,
                    outs.iter().map(|o| o.depth_m).collect(),
                )?,
                normal: make(&|o| o.normal)?,
                semantic: Plane::from_vec(
                    eq.width,
                    eq.height,
                    outs.iter().map(|o| o.label).collect(),
                )?,
                albedo: make(&|o| o.albedo)?,
                clutter: Plane::from_vec(
                    eq.width,
                    eq.height,
                    outs.iter().map(|o| o.clutter).collect(),
                )?,
                radiance: make(&|o| o.radiance)?,
                shading: make(&|o| o.shading)?,
            })
        };
        #[allow(
            clippy::expect_used,
            reason = "the vectors have one entry per pixel by construction"
        )]
        build().expect("one value per pixel")
    };
    let full = signals(plane(&|p| p.0));
    let empty = signals(plane(&|p| p.1));
    let exposure = config
        .exposure
        .unwrap_or_else(|| auto_exposure(&eq, &full.radiance));
    Rendering {
        full,
        empty,
        exposure,
    }
}

fn render_pixel(
    room: &Room,
    eq: &Equirect,
    config: &RenderConfig,
    spp: u32,
    x: u32,
    y: u32,
    index: u64,
) -> (PixelOut, PixelOut) {
    let pixel_key = mix64(config.seed ^ mix64(index.wrapping_add(0x5851_F42D_4C95_7F2D)));
    let mut outs = [PixelOut::default(); 2];
    let centre = Ray::new(Vec3A::ZERO, eq.dir_from_pixel_f64(x, y).as_vec3a());
    // The centre ray's hit in the full room, then in the empty room (the same one unless it
    // is clutter, so the texture is evaluated once).
    let hit_full = room.trace(&centre, f32::INFINITY, true);
    let hit_empty = match hit_full {
        Some(hit) if !hit.clutter => Some(hit),
        _ => room.trace(&centre, f32::INFINITY, false),
    };
    let mut shared_albedo = None;
    for (out, hit) in outs.iter_mut().zip([hit_full, hit_empty]) {
        if let Some(hit) = hit {
            out.depth_m = hit.t;
            out.normal = Vec3::from(hit.normal);
            out.label = hit.label;
            out.clutter = hit.clutter;
            out.albedo = match shared_albedo {
                Some((h, a)) if h == hit => a,
                _ => {
                    let a = Vec3::from(room.optics(&hit).albedo);
                    shared_albedo = Some((hit, a));
                    a
                }
            };
        }
    }
    let clamp = config.indirect_clamp.unwrap_or(f32::INFINITY);
    let mut sums = [(Vec3A::ZERO, Vec3A::ZERO); 2];
    for sample in 0..spp {
        let sampler = Sampler {
            pixel_key,
            sample,
            count: spp,
        };
        let ray = if spp == 1 {
            centre
        } else {
            let (jx, jy) = sampler.get2(0);
            let dir = eq.dir_from_continuous(
                f64::from(x) + f64::from(jx) - 0.5,
                f64::from(y) + f64::from(jy) - 0.5,
            );
            Ray::new(Vec3A::ZERO, dir.as_vec3a())
        };
        // One camera ray serves both rooms unless clutter is what it meets first.
        let paths = match room.trace(&ray, f32::INFINITY, true) {
            None => [(Vec3A::ZERO, Vec3A::ZERO); 2],
            Some(hit) if !hit.clutter => {
                camera_path(room, &hit, Versions::Both, config.bounces, clamp, &sampler)
            }
            Some(hit_full) => {
                let full = camera_path(
                    room,
                    &hit_full,
                    Versions::Full,
                    config.bounces,
                    clamp,
                    &sampler,
                )[0];
                let empty = room.trace(&ray, f32::INFINITY, false).map_or(
                    (Vec3A::ZERO, Vec3A::ZERO),
                    |hit| {
                        camera_path(room, &hit, Versions::Empty, config.bounces, clamp, &sampler)[1]
                    },
                );
                [full, empty]
            }
        };
        for (sum, (l, s)) in sums.iter_mut().zip(paths) {
            sum.0 += l;
            sum.1 += s;
        }
    }
    let inv = 1.0 / spp as f32;
    for (out, sum) in outs.iter_mut().zip(sums) {
        out.radiance = Vec3::from(sum.0 * inv);
        out.shading = Vec3::from(sum.1 * inv);
    }
    (outs[0], outs[1])
}

/// Largest shading one bounce sample may add, in exposed units (1 = the white point): a single
/// sample then brightens its pixel by at most `ρ / samples_per_pixel` of full scale.
pub const INDIRECT_CLAMP_EXPOSED: f32 = 0.5;

/// The auto-exposure of a quick direct-light render at a quarter of the size, one sample per
/// pixel: close enough to the final exposure to scale the firefly clamp, at ~1 % of the cost.
fn preview_exposure(room: &Room, config: &RenderConfig) -> f32 {
    let height = (config.height / 4).max(4);
    let eq = Equirect {
        width: 2 * height,
        height,
    };
    let preview = RenderConfig {
        width: eq.width,
        height: eq.height,
        samples_per_pixel: 1,
        bounces: 0,
        exposure: Some(1.0),
        indirect_clamp: Some(f32::INFINITY),
        ..*config
    };
    let width = eq.width as usize;
    let radiance: Vec<Vec3> = (0..eq.pixel_count())
        .into_par_iter()
        .map(|index| {
            let (x, y) = ((index % width) as u32, (index / width) as u32);
            render_pixel(room, &eq, &preview, 1, x, y, index as u64)
                .0
                .radiance
        })
        .collect();
    match Plane::from_vec(eq.width, eq.height, radiance) {
        // The preview's own auto-exposure even when the caller fixes the final exposure, so
        // that the clamp (and so the image) does not depend on how it is exposed.
        Some(plane) => auto_exposure(&eq, &plane),
        None => 1.0,
    }
}

/// Rec. 709 luminance of linear RGB.
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The exposure that maps the solid-angle-weighted log-average luminance to [`EXPOSURE_KEY`].
fn auto_exposure(eq: &Equirect, radiance: &Plane<Vec3>) -> f32 {
    // δ keeps black pixels from sending the log-average to zero (Reinhard 2002, eq. 1).
    const DELTA: f64 = 1e-4;
    let (mut sum, mut weight) = (0.0f64, 0.0f64);
    for y in 0..eq.height {
        let w = eq.pixel_solid_angle(y);
        for x in 0..eq.width {
            sum += w * (DELTA + f64::from(luminance(radiance.get(x, y)))).ln();
            weight += w;
        }
    }
    let log_avg = (sum / weight).exp();
    if log_avg > DELTA * 1.5 {
        (f64::from(EXPOSURE_KEY) / log_avg) as f32
    } else {
        1.0
    }
}

/// The camera's tone curve on one exposed linear channel: identity up to [`SHOULDER_START`],
/// then an exponential shoulder with matching slope that approaches 1.
pub fn tone_map(c: f32) -> f32 {
    let k = SHOULDER_START;
    if c <= k {
        c.max(0.0)
    } else {
        k + (1.0 - k) * (1.0 - (-(c - k) / (1.0 - k)).exp())
    }
}

/// Linear [0, 1] → 8-bit sRGB, clamped (pano's transfer function).
pub fn srgb8(linear: Vec3) -> [u8; 3] {
    pano::colour::srgb8_from_linear_rgb(linear.as_dvec3())
}

impl Rendering {
    /// The tone-mapped 8-bit image of `radiance`.
    pub fn image(&self, radiance: &Plane<Vec3>) -> Plane<[u8; 3]> {
        radiance.map(|&l| {
            let c = l * self.exposure;
            srgb8(Vec3::new(tone_map(c.x), tone_map(c.y), tone_map(c.z)))
        })
    }

    /// 255 where the full room's geometry differs from the empty room's (the centre ray meets
    /// clutter), else 0.
    pub fn mask(&self) -> Plane<u8> {
        self.full.clutter.map(|&c| if c { 255 } else { 0 })
    }

    /// The signal bundle: `rgb` of the full room, every other signal of the empty room
    /// (`pano::bundle`), shading scaled by the exposure so that `albedo × shading` is the exposed
    /// linear image before tone mapping.
    pub fn bundle(&self) -> Bundle {
        let e = &self.empty;
        Bundle {
            rgb: Some(self.image(&self.full.radiance)),
            empty: Some(self.image(&e.radiance)),
            depth_m: Some(e.depth_m.clone()),
            normal: Some(e.normal.clone()),
            albedo: Some(e.albedo.map(|&a| srgb8(a))),
            shading: Some(e.shading.map(|&s| s * self.exposure)),
            semantic: Some(e.semantic.clone()),
            mask: Some(self.mask()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_curve_is_monotone_continuous_and_bounded() {
        let mut last = -1.0;
        for i in 0..10_000 {
            let c = i as f32 * 0.002;
            let t = tone_map(c);
            assert!(t >= last && t < 1.0 + 1e-6, "{c}: {t}");
            last = t;
        }
        assert_eq!(tone_map(0.5), 0.5);
        let k = SHOULDER_START;
        assert!((tone_map(k + 1e-4) - (k + 1e-4)).abs() < 1e-5);
    }

    #[test]
    fn cosine_directions_are_unit_and_in_the_hemisphere() {
        let n = Vec3A::new(0.3, -0.8, 0.52).normalize_or_zero();
        let mut mean_cos = 0.0;
        let count = 4096;
        for i in 0..count {
            let s = Sampler {
                pixel_key: 17,
                sample: i,
                count,
            };
            let d = cosine_direction(n, s.get2(3));
            assert!((d.length() - 1.0).abs() < 1e-4);
            assert!(d.dot(n) >= -1e-6);
            mean_cos += d.dot(n);
        }
        // E[cos θ] under a cosine-weighted distribution is 2/3.
        mean_cos /= count as f32;
        assert!((mean_cos - 2.0 / 3.0).abs() < 0.01, "{mean_cos}");
    }

    #[test]
    fn fast_acos_matches_libm() {
        for i in 0..=20_000 {
            let x = -1.0 + i as f32 * 1e-4;
            let (fast, exact) = (fast_acos(x), f64::from(x).acos());
            // f32 rounding of the polynomial dominates the series' own 2e-8.
            assert!(
                (f64::from(fast) - exact).abs() < 1e-6,
                "{x}: {fast} vs {exact}"
            );
        }
        assert_eq!(fast_acos(1.5), fast_acos(1.0));
    }

    #[test]
    fn permutations_are_bijections() {
        for count in [1u32, 2, 3, 4, 7, 8, 16, 33, 64, 100] {
            for key in [0u32, 1, 0xDEAD_BEEF, 12345] {
                let mut seen = vec![false; count as usize];
                for i in 0..count {
                    let p = permute(i, count, key);
                    assert!(p < count && !seen[p as usize], "{count} {key}: {i} -> {p}");
                    seen[p as usize] = true;
                }
            }
        }
        // Different keys, different orders.
        let order = |key| (0..16).map(|i| permute(i, 16, key)).collect::<Vec<_>>();
        assert_ne!(order(1), order(2));
    }

    #[test]
    fn spot_falloff_edges() {
        assert_eq!(spot_falloff(1.0, 0.9, 0.7), 1.0);
        assert_eq!(spot_falloff(0.6, 0.9, 0.7), 0.0);
        let mid = spot_falloff(0.8, 0.9, 0.7);
        assert!((mid - 0.5).abs() < 1e-5);
    }
}

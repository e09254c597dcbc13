//! The equirectangular mapping, the one convention every part of VISPI shares.
//!
//! A pixel `(x, y)` of a `W × H` image (`W = 2H`) has normalised coordinates
//! `u = (x + ½)/W`, `v = (y + ½)/H`; its longitude is `φ = 2π(u − ½)` and its latitude
//! `θ = π(½ − v)`, and its ray in the world frame is
//!
//! ```text
//! d = (sin φ cos θ, sin θ, −cos φ cos θ)
//! ```
//!
//! so column `W/2` looks along −Z (Bevy's forward), column `3W/4` along +X, column `W/4` along −X,
//! column 0 along +Z (the seam behind the viewer), row 0 at the zenith (+Y) and row `H−1` at the
//! nadir. Longitude grows to the viewer's right, as when one turns clockwise seen from above.
//! The inverse is `φ = atan2(d.x, −d.z)`, `θ = asin(d.y)`.
//!
//! Continuous pixel coordinates put pixel centres at integers: `px = uW − ½`, `py = vH − ½`.
//! Sampling wraps in longitude (column −1 is column W−1) and clamps in latitude (no pixel lies
//! beyond a pole).
//!
//! **py360convert**, compared by eye on its labelled demo panorama (`assets/demo_equirec.png`, the
//! cube faces marked around the horizon): its column 0 reads −Z, column W/4 −X, column W/2 +Z,
//! column 3W/4 +X, and its top row is the up face. Its x and y are ours; its z is our −z (its
//! frame is left-handed, +Z forward). A py360convert direction `(x, y, z)` is VISPI's `(x, y, −z)`;
//! pixels are the same, since both put longitude 0 at the centre column and turn right with x.

use std::f64::consts::{PI, TAU};

use glam::{DVec3, Vec3};

use crate::plane::Plane;

/// The size of an equirectangular image and the mapping between its pixels and rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Equirect {
    pub width: u32,
    pub height: u32,
}

/// The ray of normalised image coordinates `(u, v)` ∈ [0, 1]²; unit length.
pub fn dir_from_uv(u: f64, v: f64) -> DVec3 {
    let lon = TAU * (u - 0.5);
    let lat = PI * (0.5 - v);
    let (sin_lon, cos_lon) = lon.sin_cos();
    let (sin_lat, cos_lat) = lat.sin_cos();
    DVec3::new(sin_lon * cos_lat, sin_lat, -cos_lon * cos_lat)
}

/// Normalised image coordinates `(u, v)` of a direction, `u` ∈ [0, 1), `v` ∈ [0, 1]. The
/// direction need not be unit length. The zero vector maps to the image centre `(½, ½)` (−Z);
/// a non-finite component gives NaN.
pub fn uv_from_dir(dir: DVec3) -> (f64, f64) {
    let len = dir.length();
    if len == 0.0 {
        return (0.5, 0.5);
    }
    let lat = (dir.y / len).clamp(-1.0, 1.0).asin();
    let lon = dir.x.atan2(-dir.z);
    let u = lon / TAU + 0.5;
    // atan2 returns π for (0, −0)-like inputs; fold u = 1 onto the seam at 0.
    let u = if u >= 1.0 { u - 1.0 } else { u };
    (u, 0.5 - lat / PI)
}

impl Equirect {
    /// `None` unless `width == 2 × height` and both are positive.
    pub fn new(width: u32, height: u32) -> Option<Self> {
        (height > 0 && u64::from(width) == 2 * u64::from(height))
            .then_some(Equirect { width, height })
    }

    /// The mapping for the size of a plane, `None` when it is not 2:1.
    pub fn of<T: Copy>(plane: &Plane<T>) -> Option<Self> {
        Equirect::new(plane.width(), plane.height())
    }

    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The unit ray through the centre of pixel `(x, y)`, in f64.
    pub fn dir_from_pixel_f64(&self, x: u32, y: u32) -> DVec3 {
        self.dir_from_continuous(f64::from(x), f64::from(y))
    }

    /// The unit ray through the centre of pixel `(x, y)`.
    pub fn dir_from_pixel(&self, x: u32, y: u32) -> Vec3 {
        self.dir_from_pixel_f64(x, y).as_vec3()
    }

    /// The unit ray through continuous pixel coordinates (pixel centres at integers).
    pub fn dir_from_continuous(&self, px: f64, py: f64) -> DVec3 {
        dir_from_uv(
            (px + 0.5) / f64::from(self.width),
            (py + 0.5) / f64::from(self.height),
        )
    }

    /// Continuous pixel coordinates of a direction: `px` ∈ [−½, W − ½), `py` ∈ [−½, H − ½].
    pub fn continuous_from_dir(&self, dir: DVec3) -> (f64, f64) {
        let (u, v) = uv_from_dir(dir);
        (
            u * f64::from(self.width) - 0.5,
            v * f64::from(self.height) - 0.5,
        )
    }

    /// The pixel whose area contains the direction (longitude wraps, latitude clamps).
    pub fn pixel_from_dir(&self, dir: DVec3) -> (u32, u32) {
        let (u, v) = uv_from_dir(dir);
        let x = ((u * f64::from(self.width)).floor() as i64).rem_euclid(i64::from(self.width));
        let y = ((v * f64::from(self.height)).floor() as i64).clamp(0, i64::from(self.height) - 1);
        (x as u32, y as u32)
    }

    /// The world point seen at pixel `(x, y)` at Euclidean distance `depth_m` from the centre.
    pub fn world_from_pixel(&self, x: u32, y: u32, depth_m: f32) -> Vec3 {
        self.dir_from_pixel(x, y) * depth_m
    }

    /// The pixel and the Euclidean depth at which the camera at the origin sees `point_in_world`.
    /// `None` for the origin itself, whose direction is undefined.
    pub fn pixel_and_depth_from_world(&self, point_in_world: Vec3) -> Option<((u32, u32), f32)> {
        let depth_m = point_in_world.length();
        (depth_m > 0.0).then(|| (self.pixel_from_dir(point_in_world.as_dvec3()), depth_m))
    }

    /// The solid angle (steradians) covered by one pixel of row `y`:
    /// `(2π/W)(sin θ_top − sin θ_bottom)`. The rows sum to 4π.
    pub fn pixel_solid_angle(&self, y: u32) -> f64 {
        let h = f64::from(self.height);
        let top = PI * (0.5 - f64::from(y) / h);
        let bottom = PI * (0.5 - f64::from(y + 1) / h);
        TAU / f64::from(self.width) * (top.sin() - bottom.sin())
    }
}

/// Values that can be blended linearly, for bilinear sampling.
pub trait Blend: Copy {
    fn blend(a: Self, b: Self, t: f32) -> Self;
}

impl Blend for f32 {
    fn blend(a: Self, b: Self, t: f32) -> Self {
        a + (b - a) * t
    }
}

impl Blend for Vec3 {
    fn blend(a: Self, b: Self, t: f32) -> Self {
        a.lerp(b, t)
    }
}

/// Bilinear sample of an equirectangular plane at continuous pixel coordinates `(px, py)` (pixel
/// centres at integers), wrapping in longitude and clamping at the poles. Any `px` is accepted
/// (it wraps); NaN coordinates sample pixel (0, 0). Unknown values (NaN depth) propagate into the
/// samples that touch them: mask them before sampling when that matters.
pub fn sample_bilinear<T: Blend>(plane: &Plane<T>, px: f64, py: f64) -> T {
    let (w, h) = (i64::from(plane.width()), i64::from(plane.height()));
    let px = if px.is_finite() { px } else { 0.0 };
    let py = if py.is_finite() { py } else { 0.0 };
    let py = py.clamp(0.0, (h - 1) as f64);
    let (x0, y0) = (px.floor(), py.floor());
    let (tx, ty) = ((px - x0) as f32, (py - y0) as f32);
    let wrap = |x: i64| x.rem_euclid(w) as u32;
    let (xa, xb) = (wrap(x0 as i64), wrap(x0 as i64 + 1));
    let ya = y0 as u32;
    let yb = (y0 as i64 + 1).min(h - 1) as u32;
    let top = T::blend(plane.get(xa, ya), plane.get(xb, ya), tx);
    let bottom = T::blend(plane.get(xa, yb), plane.get(xb, yb), tx);
    T::blend(top, bottom, ty)
}

/// Bilinear sample in the direction `dir` (see [`sample_bilinear`]).
pub fn sample_dir<T: Blend>(plane: &Plane<T>, dir: DVec3) -> T {
    let (u, v) = uv_from_dir(dir);
    let px = u * f64::from(plane.width()) - 0.5;
    let py = v * f64::from(plane.height()) - 0.5;
    sample_bilinear(plane, px, py)
}

#[cfg(test)]
mod tests;

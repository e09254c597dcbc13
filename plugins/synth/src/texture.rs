//! Procedural albedo: materials whose reflectance varies over the surface, so that an albedo
//! network cannot learn "one colour per segment".
//!
//! Every texture is a pure function of the world-space hit point and the surface's normal axis,
//! built from integer hashing (no tables, no state), so it is the same on every thread and every
//! run. Coordinates on a surface are the two world axes perpendicular to its normal, which is
//! exact for the axis-aligned faces that rooms and furniture are made of and good enough on the
//! few curved parts (plant foliage, pots), where the dominant axis of the normal is used.
//!
//! Every albedo is clamped to [`MAX_ALBEDO`] per channel: real paints and woods reflect at most
//! ~0.9 of the light, and the energy-conservation test relies on the bound.

use glam::{Vec3, Vec3A};
use serde::{Deserialize, Serialize};

/// The largest reflectance any material has (fresh white paint is ~0.85–0.9).
pub const MAX_ALBEDO: f32 = 0.92;

/// How a material's albedo varies over its surface.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Pattern {
    /// One colour, no variation (used by tests that need exact albedo).
    Flat,
    /// Paint: low-frequency mottling of a few percent, as from rollers and uneven light walls.
    Paint,
    /// Wood planks running along world X (`along_x`) or Z, `width_m` wide, with per-plank tone,
    /// grain and dark seams.
    Planks { width_m: f32, along_x: bool },
    /// Square tiles of `size_m` with grout lines and per-tile tone.
    Tiles { size_m: f32 },
    /// Woven fabric: a fine crossing pattern on top of soft noise.
    Fabric,
    /// Wood grain without planks (furniture panels).
    Wood,
    /// Leaves: strong blotchy variation (plant foliage).
    Leaves,
}

/// A diffuse material: a base colour (linear RGB) and a pattern that modulates it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    pub base: Vec3,
    pub pattern: Pattern,
    /// Seed that decorrelates two surfaces with the same pattern.
    pub seed: u32,
}

impl Material {
    pub fn flat(base: Vec3) -> Self {
        Material {
            base,
            pattern: Pattern::Flat,
            seed: 0,
        }
    }

    /// The albedo averaged over the surface: the base colour times the mean of the pattern's
    /// modulation (means of the formulas below: a noise averages ½, |sin·sin| averages 4/π²),
    /// clamped like the albedo itself.
    pub fn mean_albedo(&self) -> Vec3 {
        let factor = match self.pattern {
            Pattern::Flat | Pattern::Paint | Pattern::Tiles { .. } => Vec3::ONE,
            // tone 0.82 + 0.3·½, grain 0.93 on average, ~3 % seams at 0.55.
            Pattern::Planks { .. } => Vec3::splat(0.97 * 0.93 * 0.985),
            Pattern::Fabric => Vec3::splat(0.86 + 0.12 * 4.0 / (std::f32::consts::PI.powi(2))),
            Pattern::Wood => Vec3::splat(0.9),
            Pattern::Leaves => Vec3::new(0.95, 0.95, 0.9),
        };
        (self.base * factor).clamp(Vec3::ZERO, Vec3::splat(MAX_ALBEDO))
    }

    /// Linear albedo at `point` (world, metres) of a surface whose normal is `normal`.
    /// Always within [0, MAX_ALBEDO] per channel.
    pub fn albedo(&self, point: Vec3A, normal: Vec3A) -> Vec3A {
        let (u, v) = surface_coords(point, normal);
        let s = self.seed;
        let factor: Vec3A = match self.pattern {
            Pattern::Flat => Vec3A::ONE,
            Pattern::Paint => {
                let n = fbm(point * 2.5, s, 3);
                Vec3A::splat(1.0 + 0.10 * (n - 0.5))
            }
            Pattern::Planks { width_m, along_x } => {
                // Plank coordinates: `a` along the plank, `b` across it.
                let (a, b) = if along_x {
                    (point.x, point.z)
                } else {
                    (point.z, point.x)
                };
                let row = (b / width_m).floor();
                let across = b / width_m - row;
                // Planks of ~1.2 m, staggered by row.
                let offset = hash01(row as i32, 7, 0, s) * 1.2;
                let col = ((a + offset) / 1.2).floor();
                let along = (a + offset) / 1.2 - col;
                let tone = 0.82 + 0.3 * hash01(row as i32, col as i32, 1, s);
                let grain_phase = b * 90.0 + 4.0 * fbm(Vec3A::new(a * 1.5, b * 9.0, row), s, 2);
                let grain = 0.93 + 0.07 * grain_phase.sin();
                let seam = if across < 0.03 || along < 0.005 {
                    0.55
                } else {
                    1.0
                };
                Vec3A::splat(tone * grain * seam)
            }
            Pattern::Tiles { size_m } => {
                let (tu, tv) = (u / size_m, v / size_m);
                let (iu, iv) = (tu.floor(), tv.floor());
                let (fu, fv) = (tu - iu, tv - iv);
                let grout = 0.012 / size_m;
                if fu < grout || fv < grout {
                    // Grout is lighter and greyer than most tiles.
                    return (Vec3A::splat(0.62) * 0.9 + Vec3A::from(self.base) * 0.1)
                        .clamp(Vec3A::ZERO, Vec3A::splat(MAX_ALBEDO));
                }
                let tone = 0.9 + 0.2 * hash01(iu as i32, iv as i32, 2, s);
                let speck = 0.96 + 0.08 * value_noise(point * 40.0, s);
                Vec3A::splat(tone * speck)
            }
            Pattern::Fabric => {
                // A 2.9 cm weave: coarser than a real one, but finer detail would only alias at the
                // pixel sizes rendered here (~1.2 cm at 2 m for 1024 columns).
                let weave = ((u * 220.0).sin() * (v * 220.0).sin()).abs();
                let soft = fbm(point * 6.0, s, 2);
                Vec3A::splat(0.86 + 0.12 * weave + 0.14 * (soft - 0.5))
            }
            Pattern::Wood => {
                let n = fbm(Vec3A::new(u * 2.0, v * 30.0, 0.0), s, 2);
                let grain = 0.9 + 0.1 * (v * 60.0 + 6.0 * n).sin();
                Vec3A::splat(grain)
            }
            Pattern::Leaves => {
                let n = value_noise(point * 25.0, s);
                Vec3A::new(0.7 + 0.5 * n, 0.65 + 0.6 * n, 0.7 + 0.4 * n)
            }
        };
        (Vec3A::from(self.base) * factor).clamp(Vec3A::ZERO, Vec3A::splat(MAX_ALBEDO))
    }
}

/// The two world coordinates perpendicular to the dominant axis of `normal`.
fn surface_coords(point: Vec3A, normal: Vec3A) -> (f32, f32) {
    let a = normal.abs();
    if a.y >= a.x && a.y >= a.z {
        (point.x, point.z)
    } else if a.x >= a.z {
        (point.z, point.y)
    } else {
        (point.x, point.y)
    }
}

/// A 32-bit integer hash of a lattice point (the "lowbias32" finaliser by C. Wellons, applied to
/// a combination of the coordinates).
pub(crate) fn hash3(x: i32, y: i32, z: i32, seed: u32) -> u32 {
    let mut h = (x as u32).wrapping_mul(0x8da6_b343)
        ^ (y as u32).wrapping_mul(0xd816_3841)
        ^ (z as u32).wrapping_mul(0xcb1a_b31f)
        ^ seed.wrapping_mul(0x9e37_79b9);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    h
}

/// Uniform in [0, 1) from a lattice point.
fn hash01(x: i32, y: i32, z: i32, seed: u32) -> f32 {
    (hash3(x, y, z, seed) >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Trilinear value noise in [0, 1] with smoothstep interpolation.
fn value_noise(p: Vec3A, seed: u32) -> f32 {
    let f = p.floor();
    let t = p - f;
    let t = t * t * (Vec3A::splat(3.0) - 2.0 * t);
    let (x, y, z) = (f.x as i32, f.y as i32, f.z as i32);
    let c = |dx, dy, dz| hash01(x + dx, y + dy, z + dz, seed);
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let x00 = lerp(c(0, 0, 0), c(1, 0, 0), t.x);
    let x10 = lerp(c(0, 1, 0), c(1, 1, 0), t.x);
    let x01 = lerp(c(0, 0, 1), c(1, 0, 1), t.x);
    let x11 = lerp(c(0, 1, 1), c(1, 1, 1), t.x);
    lerp(lerp(x00, x10, t.y), lerp(x01, x11, t.y), t.z)
}

/// Fractal sum of `octaves` value-noise layers, normalised to [0, 1].
fn fbm(p: Vec3A, seed: u32, octaves: u32) -> f32 {
    let (mut sum, mut amp, mut norm, mut q) = (0.0, 1.0, 0.0, p);
    for o in 0..octaves {
        sum += amp * value_noise(q, seed.wrapping_add(o));
        norm += amp;
        amp *= 0.5;
        q *= 2.03;
    }
    sum / norm
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn albedo_is_bounded_and_varies() {
        let patterns = [
            Pattern::Paint,
            Pattern::Planks {
                width_m: 0.18,
                along_x: true,
            },
            Pattern::Tiles { size_m: 0.4 },
            Pattern::Fabric,
            Pattern::Wood,
            Pattern::Leaves,
        ];
        for pattern in patterns {
            let m = Material {
                base: Vec3::new(0.7, 0.6, 0.5),
                pattern,
                seed: 3,
            };
            let mut lo = f32::INFINITY;
            let mut hi = 0.0f32;
            let mut sum = Vec3A::ZERO;
            let n = 20_000;
            for i in 0..n {
                let p = Vec3A::new(
                    i as f32 * 0.0131,
                    0.3 + i as f32 * 0.0071,
                    i as f32 * 0.0113,
                );
                let a = m.albedo(p, Vec3A::Y);
                assert!(
                    a.min_element() >= 0.0 && a.max_element() <= MAX_ALBEDO,
                    "{a}"
                );
                lo = lo.min(a.y);
                hi = hi.max(a.y);
                sum += a;
            }
            // The mean the bounce vertices use is the surface's average, within 4 %.
            let mean = Vec3::from(sum / n as f32);
            let claimed = m.mean_albedo();
            assert!(
                ((mean - claimed).abs() / claimed).max_element() < 0.04,
                "{pattern:?}: measured {mean}, claimed {claimed}"
            );
            // Not piecewise constant: the green channel spreads by at least 3 %.
            assert!(hi - lo > 0.03, "{pattern:?}: {lo}..{hi}");
        }
    }

    #[test]
    fn flat_is_exact_and_noise_in_range() {
        let m = Material::flat(Vec3::new(0.5, 0.25, 0.125));
        assert_eq!(
            m.albedo(Vec3A::new(1.0, 2.0, 3.0), Vec3A::X),
            Vec3A::new(0.5, 0.25, 0.125)
        );
        for i in 0..500 {
            let n = value_noise(Vec3A::splat(i as f32 * 0.37 - 50.0), 9);
            assert!((0.0..=1.0).contains(&n));
        }
    }
}

//! The model over pixels, in f32: what `approx.png`, `approx.exr` and the quality measures are
//! made of.
//!
//! The fit needs the model at a thousand samples with derivatives, in f64 ([`crate::model`]); the
//! outputs need it at every pixel of the panorama, four million of them at 4096×2048, and only
//! the value. This module is that second evaluation: the same equations (crate docs) in f32, the
//! precision the later WGSL shader will have, on chunks of [`CHUNK`] pixels stored as structures
//! of arrays, written without branches or library calls so that the compiler turns every loop
//! into SIMD (four lanes on the x86-64 baseline). What differs from the f64 path, and why it may:
//!
//! * `exp` and `log` are [`exp2`] and [`log2`] below: the exponent by bit manipulation, the rest
//!   by a polynomial (Taylor, degree 6, and the `atanh` series, degree 7), relative error below
//!   3e-7 over the range used. `erfc` is `e^(−x²)·erfcx(x)` with an f32 fit of `erfcx` (degree 8,
//!   relative error 4.3e-7, `reference/erfcx_fit.py`).
//! * Where the lobe is sharp (`λ ≥ 42`, a light more than 46 cm away, so `t ≥ 4.5`) `e^(−λ)`,
//!   `erfc(t)` and `e^(−t²)` are below 2.5e-10 of what they are added to and drop out; if the
//!   surface is also clearly above or below the light's horizon (`μ²λ > 42`, so `t|μ| > 4.5`)
//!   `D = max(μ, 0)·(1 − 1/λ)` to f32 precision, else one exponential and one `erfcx` remain.
//!   Only a light within 46 cm needs the whole formula. Each chunk gathers the lanes of each kind
//!   into a compact list, so the cost follows the number of lanes that need the longer form.
//! * Outside `1 < λ ≤ 1e6` (a light within 7 cm of the surface, or 70 m away) the lane is
//!   recomputed by the f64 model ([`crate::model::light_value`]): rare, and where the series and
//!   large powers of λ would need care in f32.
//!
//! Against the f64 model the light factor `g = e·a·D` agrees to `(2e-6 + 4e-7·|ln e·a|)·e·a +
//! 1e-6·g` (tests below, across distances from 1 mm to 100 m, every direction, emission and
//! decay; the `ln` term is f32's rounding of the exponent itself), and values below 1e-37, under
//! f32's normal range, are not resolved. The 8-bit codes are exact for the f32 radiance
//! ([`Srgb8Table`]).

#![allow(
    clippy::needless_range_loop,
    reason = "the kernels index their lanes: `for i in 0..CHUNK` over several arrays at once is the form that reads as the equations and that the compiler vectorises"
)]

use glam::{DVec3, Vec3};

use crate::model::{Ambient, LIGHT_RADIUS_M, Lighting, light_value};

/// Pixels per chunk: the SIMD loops run over this many lanes.
pub const CHUNK: usize = 64;

const LOG2_E: f32 = std::f32::consts::LOG2_E;
const INV_SQRT_PI: f32 = 0.564_189_6;
/// Tokuyoshi et al. 2024, supplementary listing 7 (as in [`crate::diffuse`]).
const T_A: f32 = 2.736_083_2;
const T_B: f32 = 17.021_297;
const T_C: f32 = 4.010_082_7;
const T_D: f32 = 15.219_156;
const T_E: f32 = 76.087_9;
/// The f32 kernel's range of `λ`; other lanes are recomputed in f64.
const LAMBDA_FAST_MIN: f32 = 1.0;
const LAMBDA_FAST_MAX: f32 = 1e6;
/// From this `λ` on the lobe is sharp; with `μ²λ` above it too, `D = max(μ, 0)·(1 − 1/λ)`
/// (module docs): there
/// `t² ≥ 0.4855·λ` (`λp/q > 0.971` for `λ ≥ 40`), so `t` and `t|μ|` exceed 4.5.
const LAMBDA_SHARP: f32 = 42.0;

/// `2^x` for `x` in [−126, 126] (clamped there; NaN stays NaN): round to the nearest integer `n`
/// with the 1.5·2²³ trick, `2^f` for `f = x − n` in [−½, ½] by its Taylor series to degree 6
/// (remainder below `(½ ln 2)⁷/7!/√½ = 1.7e-7`), and `2^n` built in the exponent bits.
#[inline(always)]
pub fn exp2(x: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0;
    let x = x.clamp(-126.0, 126.0);
    let shifted = x + MAGIC;
    let n = shifted - MAGIC;
    let f = x - n;
    let bits_n = shifted.to_bits().wrapping_sub(MAGIC.to_bits());
    // ln 2^k / k!
    let p = 1.0
        + f * (std::f32::consts::LN_2
            + f * (0.240_226_5
                + f * (0.055_504_11
                    + f * (0.009_618_129 + f * (0.001_333_355_8 + f * 0.000_154_035_3)))));
    p * f32::from_bits(bits_n.wrapping_add(127) << 23)
}

/// `log₂ x` for positive normal `x`: exponent from the bits, the mantissa `m` moved into
/// [√½, √2], and `ln m = 2·atanh((m − 1)/(m + 1))` by its series to degree 7 (`|s| ≤ 0.172`,
/// remainder below `2s⁹/9·1.1 = 3e-8`).
#[inline(always)]
pub fn log2(x: f32) -> f32 {
    let bits = x.to_bits();
    let m = f32::from_bits((bits & 0x007F_FFFF) | 0x3F80_0000);
    let big = m > std::f32::consts::SQRT_2;
    let m = if big { 0.5 * m } else { m };
    let e = (bits >> 23) as i32 - 127 + i32::from(big);
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let ln_m = 2.0 * s * (1.0 + s2 * (1.0 / 3.0 + s2 * (0.2 + s2 * (1.0 / 7.0))));
    ln_m * LOG2_E + e as f32
}

/// `erfcx(x) = e^(x²)·erfc(x)` for `x ≥ 0`, f32: `u = 1/(1 + x/2.5)`, a degree-8 polynomial in
/// `2u − 1` (`reference/erfcx_fit.py`, relative error 4.3e-7 evaluated in f32).
#[inline(always)]
fn erfcx(x: f32) -> f32 {
    let u = 1.0 / (1.0 + 0.4 * x);
    let v = 2.0 * u - 1.0;
    let p = 0.421_612_7
        + v * (0.321_861_1
            + v * (0.181_568
                + v * (0.068_495_08
                    + v * (0.011_323_783
                        + v * (-0.003_335_731
                            + v * (-0.001_862_481_8
                                + v * (0.000_141_670_36 + v * 0.000_196_044_1)))))));
    u * p
}

/// The full `D(μ, λ)` for `1 < λ < 42`, `μ` in [−1, 1] (the f32 form of
/// [`crate::diffuse::clamped_cosine_value`] above the series range): a light within 46 cm.
#[inline(always)]
fn diffuse_near(mu: f32, lambda: f32) -> f32 {
    let inv_l = 1.0 / lambda;
    let emx = exp2(-lambda * LOG2_E);
    let e1 = (1.0 - emx) * inv_l;
    let u = (1.0 - e1) * inv_l;
    let l = emx * (e1 - emx) * inv_l;
    let den = (1.0 - emx * emx) * inv_l;
    let t = steepness(lambda);
    let x = t * mu;
    let gauss = exp2(-x * x * LOG2_E);
    let tail = gauss * erfcx(x.abs());
    let erfc_neg = if x <= 0.0 { tail } else { 2.0 - tail };
    let e_t2 = exp2(-t * t * LOG2_E);
    let erfc_t = e_t2 * erfcx(t);
    // (e^(−t²μ²) − e^(−t²))/(2√π t): the third term of s (crate::diffuse).
    let third = 0.5 * INV_SQRT_PI * (gauss - e_t2) / t;
    let s = (0.5 * (mu * erfc_neg + erfc_t) + third).clamp(0.0, 1.0);
    (l + s * (u - l)) / den
}

/// `D(μ, λ)` for `λ ≥ 42` (so `t ≥ 4.5`) near the horizon (`μ²λ ≤ 42`): there `e^(−λ)`,
/// `erfc(t)` and `e^(−t²)` are below 2.5e-10 relative to what they are added to, so
/// `D = (1 − 1/λ)·s` with `s = ½μ·erfc(−tμ) + e^(−t²μ²)/(2√π·t)`: one exponential.
#[inline(always)]
fn diffuse_band(mu: f32, lambda: f32) -> f32 {
    let t = steepness(lambda);
    let x = t * mu;
    let gauss = exp2(-x * x * LOG2_E);
    let tail = gauss * erfcx(x.abs());
    let erfc_neg = if x <= 0.0 { tail } else { 2.0 - tail };
    let s = (0.5 * mu * erfc_neg + 0.5 * INV_SQRT_PI * gauss / t).clamp(0.0, 1.0);
    s * (1.0 - 1.0 / lambda)
}

/// Tokuyoshi's `t(λ)` (crate::diffuse).
#[inline(always)]
fn steepness(lambda: f32) -> f32 {
    let p = (lambda + T_A) * lambda + T_B;
    let q = ((lambda + T_C) * lambda + T_D) * lambda + T_E;
    lambda * (0.5 * p / q).sqrt()
}

/// A chunk of surface points, structure of arrays. Lanes past `len` are padding (any finite
/// values); their results are ignored.
#[derive(Clone, Debug)]
pub struct Surfaces {
    pub len: usize,
    pub point: [[f32; CHUNK]; 3],
    /// Unit normals (or zero).
    pub normal: [[f32; CHUNK]; 3],
}

impl Default for Surfaces {
    fn default() -> Self {
        Surfaces {
            len: 0,
            point: [[0.0; CHUNK]; 3],
            normal: [[0.0; CHUNK]; 3],
        }
    }
}

/// One light, prepared for the f32 kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderLight {
    position_m: Vec3,
    /// The unit emission axis `ξ` (zero for an isotropic light) and `|k| = σ`.
    axis: Vec3,
    emission_norm: f32,
    decay: f32,
    /// The f64 originals, for the lanes the f32 kernel does not cover.
    exact: (DVec3, DVec3, f64),
}

/// Scratch space of [`RenderLight::chunk`].
#[derive(Clone, Debug)]
struct Lanes {
    mu: [f32; CHUNK],
    lambda: [f32; CHUNK],
}

impl RenderLight {
    /// A light at `position_m` with emission vector `emission` (`σ·ξ`) and decay `γ`.
    pub fn new(position_m: DVec3, emission: DVec3, decay: f64) -> RenderLight {
        RenderLight {
            position_m: position_m.as_vec3(),
            axis: emission.normalize_or_zero().as_vec3(),
            emission_norm: emission.length() as f32,
            decay: decay as f32,
            exact: (position_m, emission, decay),
        }
    }

    /// `g` (crate docs) at each lane of a chunk. Every lane gets the sharp form first; the lanes
    /// near the horizon or near the light are then gathered into a compact list and get their
    /// `D` there, so the cost follows how many need it, not how many chunks contain one.
    #[inline(always)]
    fn chunk(&self, s: &Surfaces, out: &mut [f32; CHUNK], lanes: &mut Lanes) {
        const R2: f32 = (LIGHT_RADIUS_M * LIGHT_RADIUS_M) as f32;
        const TWO_OVER_R2: f32 = (2.0 / (LIGHT_RADIUS_M * LIGHT_RADIUS_M)) as f32;
        let (p, xi) = (self.position_m, self.axis);
        let mut outside = 0u32;
        let mut blunt = 0u32;
        for i in 0..CHUNK {
            let lx = p.x - s.point[0][i];
            let ly = p.y - s.point[1][i];
            let lz = p.z - s.point[2][i];
            let q = (lx * lx + ly * ly + lz * lz).max(1e-30);
            let inv_d = 1.0 / q.sqrt();
            let mu = ((s.normal[0][i] * lx + s.normal[1][i] * ly + s.normal[2][i] * lz) * inv_d)
                .clamp(-1.0, 1.0);
            // |k| + k·ω = ½|k|·|ω + ξ|², which does not cancel where the light faces the point.
            let (ox, oy, oz) = (lx * inv_d + xi.x, ly * inv_d + xi.y, lz * inv_d + xi.z);
            let facing = 0.5 * self.emission_norm * (ox * ox + oy * oy + oz * oz);
            let qr = q + R2;
            let near = q / qr;
            let ea = exp2(-near * facing * LOG2_E - 0.5 * self.decay * log2(qr));
            let lambda = q * TWO_OVER_R2;
            let inv_lambda = (0.5 * R2) * inv_d * inv_d;
            // `&`, not `&&`: no branch, so the loop vectorises.
            let fast = (lambda > LAMBDA_FAST_MIN) & (lambda <= LAMBDA_FAST_MAX);
            outside |= u32::from(!fast);
            lanes.mu[i] = mu;
            lanes.lambda[i] = lambda;
            // Sharp lanes are done; the others keep e·a until their D is known.
            let sharp = (lambda >= LAMBDA_SHARP) & (mu * mu * lambda > LAMBDA_SHARP);
            blunt |= u32::from(!sharp);
            out[i] = if sharp {
                ea * mu.max(0.0) * (1.0 - inv_lambda)
            } else {
                ea
            };
        }
        if blunt == 0 && outside == 0 {
            return;
        }
        // Compact lists of the band lanes and the near lanes (branch-free appends).
        let (mut band, mut near) = ([0u8; CHUNK], [0u8; CHUNK]);
        let (mut nb, mut nn) = (0usize, 0usize);
        for i in 0..CHUNK {
            let (mu, lambda) = (lanes.mu[i], lanes.lambda[i]);
            let is_band = (lambda >= LAMBDA_SHARP) & (mu * mu * lambda <= LAMBDA_SHARP);
            let is_near = lambda < LAMBDA_SHARP;
            band[nb] = i as u8;
            nb += usize::from(is_band);
            near[nn] = i as u8;
            nn += usize::from(is_near);
        }
        let mut mu = [0.0f32; CHUNK];
        let mut lambda = [0.0f32; CHUNK];
        let mut d = [0.0f32; CHUNK];
        if nb > 0 {
            for j in 0..nb {
                mu[j] = lanes.mu[usize::from(band[j])];
                lambda[j] = lanes.lambda[usize::from(band[j])];
            }
            for j in 0..nb {
                d[j] = diffuse_band(mu[j], lambda[j]);
            }
            for j in 0..nb {
                out[usize::from(band[j])] *= d[j];
            }
        }
        if nn > 0 {
            for j in 0..nn {
                mu[j] = lanes.mu[usize::from(near[j])];
                // Below the kernel's range the f64 fallback replaces the lane.
                lambda[j] = lanes.lambda[usize::from(near[j])].max(LAMBDA_FAST_MIN);
            }
            for j in 0..nn {
                d[j] = diffuse_near(mu[j], lambda[j]);
            }
            for j in 0..nn {
                out[usize::from(near[j])] *= d[j];
            }
        }
        if outside != 0 {
            let (pos, emission, decay) = self.exact;
            for i in 0..s.len {
                let lambda = lanes.lambda[i];
                if !(lambda > LAMBDA_FAST_MIN && lambda <= LAMBDA_FAST_MAX) {
                    let point = DVec3::new(
                        f64::from(s.point[0][i]),
                        f64::from(s.point[1][i]),
                        f64::from(s.point[2][i]),
                    );
                    let normal = DVec3::new(
                        f64::from(s.normal[0][i]),
                        f64::from(s.normal[1][i]),
                        f64::from(s.normal[2][i]),
                    );
                    out[i] = light_value(pos, emission, decay, point, normal) as f32;
                }
            }
        }
    }

    /// `g` at each of `points` with unit `normals` (slices of equal length; `out` too): the
    /// kernel over slices, for tests and benchmarks, compiled like the pass (AVX2 where the CPU
    /// has it).
    pub fn values(&self, points: &[[f32; 3]], normals: &[[f32; 3]], out: &mut [f32]) {
        light_values(self, points, normals, out);
    }
}

#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn light_values(light: &RenderLight, points: &[[f32; 3]], normals: &[[f32; 3]], out: &mut [f32]) {
    let mut s = Surfaces::default();
    let mut lanes = Lanes {
        mu: [0.0; CHUNK],
        lambda: [0.0; CHUNK],
    };
    let mut g = [0.0; CHUNK];
    for ((pc, nc), oc) in points
        .chunks(CHUNK)
        .zip(normals.chunks(CHUNK))
        .zip(out.chunks_mut(CHUNK))
    {
        s.len = pc.len().min(nc.len()).min(oc.len());
        for i in 0..s.len {
            for a in 0..3 {
                s.point[a][i] = pc[i][a];
                s.normal[a][i] = nc[i][a];
            }
        }
        light.chunk(&s, &mut g, &mut lanes);
        oc[..s.len].copy_from_slice(&g[..s.len]);
    }
}

/// A [`Lighting`] prepared for the f32 kernel: lights with their colours, and the ambient as
/// nine SH coefficients per channel (a constant ambient is its first coefficient).
#[derive(Clone, Debug)]
pub struct RenderLighting {
    lights: Vec<(RenderLight, [f32; 3])>,
    ambient: [[f32; 9]; 3],
    constant: Option<[f32; 3]>,
}

/// Scratch space of [`RenderLighting::irradiance`].
#[derive(Clone, Debug)]
pub struct Scratch {
    g: [f32; CHUNK],
    lanes: Lanes,
}

impl Default for Scratch {
    fn default() -> Self {
        Scratch {
            g: [0.0; CHUNK],
            lanes: Lanes {
                mu: [0.0; CHUNK],
                lambda: [0.0; CHUNK],
            },
        }
    }
}

impl RenderLighting {
    pub fn new(lighting: &Lighting) -> RenderLighting {
        let lights = lighting
            .lights
            .iter()
            .map(|l| {
                (
                    RenderLight::new(l.position_m, l.emission(), l.decay),
                    l.colour.as_vec3().to_array(),
                )
            })
            .collect();
        let mut ambient = [[0.0f32; 9]; 3];
        let mut constant = None;
        match &lighting.ambient {
            Ambient::Constant(c) => constant = Some(c.map(|v| v as f32)),
            Ambient::Sh2(coef) => {
                for (b, per_channel) in coef.iter().enumerate() {
                    for (j, v) in per_channel.iter().enumerate() {
                        ambient[j][b] = *v as f32;
                    }
                }
            }
        }
        RenderLighting {
            lights,
            ambient,
            constant,
        }
    }

    /// Irradiance `Σᵢ cᵢ·gᵢ + A(n)` per channel at each lane of a chunk. Inlined, so that it
    /// compiles for the instruction set of the function it is called from
    /// (`output::render_row` is multiversioned).
    #[inline(always)]
    pub fn irradiance(&self, s: &Surfaces, out: &mut [[f32; CHUNK]; 3], scratch: &mut Scratch) {
        match self.constant {
            Some(c) => {
                for (o, v) in out.iter_mut().zip(c) {
                    o.fill(v);
                }
            }
            None => {
                const C: [f32; 5] = [
                    0.282_094_8, // 1/(2√π)
                    0.488_602_5, // √3/(2√π)
                    1.092_548_4, // √15/(2√π)
                    0.315_391_6, // √5/(4√π)
                    0.546_274_2, // √15/(4√π)
                ];
                let a = &self.ambient;
                for i in 0..CHUNK {
                    let (x, y, z) = (s.normal[0][i], s.normal[1][i], s.normal[2][i]);
                    let basis = [
                        C[0],
                        C[1] * y,
                        C[1] * z,
                        C[1] * x,
                        C[2] * x * y,
                        C[2] * y * z,
                        C[3] * (3.0 * z * z - 1.0),
                        C[2] * x * z,
                        C[4] * (x * x - y * y),
                    ];
                    for j in 0..3 {
                        let mut e = 0.0;
                        for b in 0..9 {
                            e += a[j][b] * basis[b];
                        }
                        out[j][i] = e;
                    }
                }
            }
        }
        for (light, colour) in &self.lights {
            light.chunk(s, &mut scratch.g, &mut scratch.lanes);
            for j in 0..3 {
                for i in 0..CHUNK {
                    out[j][i] += colour[j] * scratch.g[i];
                }
            }
        }
    }
}

/// The sRGB transfer function (IEC 61966-2-1) of a linear value in [0, 1], f32: the power law by
/// [`log2`] and [`exp2`] (relative error below 1e-6, tested against
/// [`crate::model::srgb_encode`]).
#[inline(always)]
pub fn srgb_encode(linear: f32) -> f32 {
    const LINEAR_BELOW: f32 = 0.003_130_8;
    let power = 1.055 * exp2(log2(linear.max(LINEAR_BELOW)) * (1.0 / 2.4)) - 0.055;
    if linear <= LINEAR_BELOW {
        12.92 * linear
    } else {
        power
    }
}

/// Linear → 8-bit sRGB code by table, exactly [`pano::colour::srgb8_from_linear`] (the number of
/// codes whose lower edge `linear((c − ½)/255)` is at or below the value): the value's top bits
/// (exponent and seven mantissa bits) pick a bucket, whose first code is stored, and one
/// comparison with that code's upper edge finishes it. A bucket is 2⁻⁷ = 0.78 % wide, less than
/// the relative gap between two edges anywhere (≥ 0.89 %, at the top), so it holds at most one
/// edge (checked when the table is built). Below 2⁻¹³ every value is code 0 (the first edge is
/// 1.5e-4); at 1 and above, 255; NaN, 0.
#[derive(Debug)]
pub struct Srgb8Table {
    first: Vec<u8>,
    /// `edge[c]`: the lowest linear value of code `c + 1`.
    edge: [f32; 256],
}

/// Exponents covered by [`Srgb8Table`]: [2⁻¹³, 1).
const SRGB8_MIN_BITS: u32 = (127 - 13) << 23;
const SRGB8_ONE_BITS: u32 = 127 << 23;
const SRGB8_BUCKET_SHIFT: u32 = 16;

impl Srgb8Table {
    /// The table, built on first use.
    pub fn get() -> &'static Srgb8Table {
        static TABLE: std::sync::OnceLock<Srgb8Table> = std::sync::OnceLock::new();
        TABLE.get_or_init(|| {
            // Edges as f32, rounded up so that `x ≥ edge` agrees with the f64 comparison of
            // pano's `srgb8_from_linear` on every f32 `x`.
            let edge: [f32; 256] = std::array::from_fn(|c| {
                if c >= 255 {
                    return f32::INFINITY;
                }
                let e = pano::colour::linear_from_srgb((c as f64 + 0.5) / 255.0);
                let mut f = e as f32;
                if f64::from(f) < e {
                    f = f32::from_bits(f.to_bits() + 1);
                }
                f
            });
            let buckets = ((SRGB8_ONE_BITS - SRGB8_MIN_BITS) >> SRGB8_BUCKET_SHIFT) as usize;
            let first = (0..buckets)
                .map(|b| {
                    let lo = f32::from_bits(SRGB8_MIN_BITS + ((b as u32) << SRGB8_BUCKET_SHIFT));
                    edge.partition_point(|&e| e <= lo) as u8
                })
                .collect();
            Srgb8Table { first, edge }
        })
    }

    /// The code of a linear value (see the type).
    #[inline(always)]
    pub fn code(&self, linear: f32) -> u8 {
        // NaN, negative and below 2⁻¹³: 0.
        if linear.is_nan() || linear < f32::from_bits(SRGB8_MIN_BITS) {
            return 0;
        }
        if linear >= 1.0 {
            return 255;
        }
        let bucket = (linear.to_bits() - SRGB8_MIN_BITS) >> SRGB8_BUCKET_SHIFT;
        let first = self.first[bucket as usize];
        first + u8::from(linear >= self.edge[usize::from(first)])
    }
}

/// The IEEE binary16 bits of `x`, rounded to nearest even, overflow to infinity, NaN to a quiet
/// NaN (Giesen, "float->half variants", 2016, `float_to_half_fast3_rtne`), written without
/// branches so that it vectorises. Equal to `half::f16::from_f32` (tested).
#[inline(always)]
pub fn half_bits(x: f32) -> u16 {
    const F32_INFINITY: u32 = 255 << 23;
    const F16_MAX: u32 = (127 + 16) << 23;
    const DENORM_MAGIC: u32 = ((127 - 15) + (23 - 10) + 1) << 23;
    let bits = x.to_bits();
    let sign = bits & 0x8000_0000;
    let abs = bits ^ sign;
    let special = if abs > F32_INFINITY { 0x7E00 } else { 0x7C00 };
    // Subnormal or zero half: align the ten mantissa bits at the bottom of a float by adding a
    // magic number; the addition rounds to nearest even.
    let sub = (f32::from_bits(abs) + f32::from_bits(DENORM_MAGIC))
        .to_bits()
        .wrapping_sub(DENORM_MAGIC);
    let odd = (abs >> 13) & 1;
    let normal = abs
        .wrapping_add(((15u32.wrapping_sub(127)) << 23).wrapping_add(0xFFF))
        .wrapping_add(odd)
        >> 13;
    let magnitude = if abs >= F16_MAX {
        special
    } else if abs < 113 << 23 {
        sub
    } else {
        normal
    };
    (magnitude | (sign >> 16)) as u16
}

#[cfg(test)]
mod tests;

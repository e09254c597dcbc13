//! Fitting SG lights to a panorama: samples, the least-squares problem, and the staged search
//! that adds lights one at a time.
//!
//! **Samples.** `n` pixels uniform on the sphere ([`pano::sample::stratified_pixels`]), keeping
//! those with known depth and normal that are neither emitters (NYU40 window or lamp) nor clipped
//! (any channel of `empty.png` at [`SATURATED`] or above: a clipped pixel says nothing about its
//! true value). Each sample is a world point, its normal, its linear albedo and its sRGB target.
//!
//! **Residuals** are in sRGB, the space the RMSE is reported in:
//! `rⱼ = srgb(ρⱼ·(Σᵢ cᵢⱼgᵢ + Aⱼ(n))) − tⱼ`, three per sample, with exact Jacobians from
//! [`crate::model::light_term`].
//!
//! **Parameters**, per light `[c_r, c_g, c_b, p_x, p_y, p_z, k_x, k_y, k_z, γ]` (colour, position,
//! emission vector `k = σξ`, decay), then the ambient coefficients, channel-major. Bounds: colour in
//! [0, [`COLOUR_MAX`]], position in the bounding box of the samples grown by [`ROOM_MARGIN_M`],
//! each `k` component in ±[`EMISSION_MAX`], `γ` in [0, [`DECAY_MAX`]].
//!
//! **Stages.** Stage 0 fits the ambient alone. Stage `L` adds one light to the accepted `L − 1`:
//! every candidate (window and lamp pixels; the ceiling when none is labelled; the upper half of
//! the view when nothing is) is scored by how much the best non-negative colour for a light there
//! would lower the cost, linearised (the light factor of a start at every sample does not depend
//! on the stage, so it is computed once per fit); the [`FitOptions::starts`] best that are at least
//! [`START_SEPARATION_M`] apart each get [`START_ITERATIONS`] iterations on the new light, the
//! colours and the ambient; the best of them is then refined with every parameter free. A stage is
//! accepted only when its cost is below the previous stage's and its RMSE over the samples is
//! lower by at least [`FitOptions::min_gain`] (relative); the first light is always kept (it cannot
//! be worse than ambient alone, whose cost it starts from). Everything is a pure function of the
//! data and the seed: parallel work is reduced in a fixed order.

use std::time::Instant;

use glam::DVec3;
use pano::colour::{linear_from_srgb, linear_rgb_from_srgb8};
use pano::{Bundle, Equirect, nyu40};
use rayon::prelude::*;

use crate::LightingError;
use crate::model::{
    Ambient, LightTerm, Lighting, SgLight, light_term, light_value, sh2_basis, srgb_encode,
};
use crate::solver::{self, LeastSquares, Settings};

/// An 8-bit channel at or above this is taken as clipped.
pub const SATURATED: u8 = 250;
pub const COLOUR_MAX: f64 = 1e4;
pub const ROOM_MARGIN_M: f64 = 1.0;
/// Bound on each component of the emission vector: sharpness up to √3·200.
pub const EMISSION_MAX: f64 = 200.0;
pub const DECAY_MAX: f64 = 4.0;
pub const DECAY_START: f64 = 2.0;
/// A new light starts this far in front of its candidate surface, emitting along its normal with
/// this sharpness.
pub const START_OFFSET_M: f64 = 0.1;
pub const START_SHARPNESS: f64 = 1.0;
pub const START_SEPARATION_M: f64 = 0.5;
pub const START_ITERATIONS: usize = 4;
pub const REFINE_ITERATIONS: usize = 100;
/// A stage stops when an accepted step lowers the cost by less than this fraction: SciPy's
/// `ftol` default, the reference's rule. At 1e-6 the sample RMSE stopped up to 1.5e-5 above the
/// reference's on the benchmark rooms; at 1e-8 it equals it to six digits, for about 15 % more
/// evaluations.
pub const COST_TOLERANCE: f64 = 1e-8;
/// Candidate pixels drawn (stratified) to find emitters, and the most kept.
const CANDIDATE_DRAWS: usize = 8192;
const CANDIDATES_MAX: usize = 256;
/// Samples per parallel chunk; chunks are reduced in order, so results do not depend on threads.
const CHUNK: usize = 128;

/// One pixel used by the fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub point: DVec3,
    pub normal: DVec3,
    /// Linear RGB reflectance.
    pub albedo: DVec3,
    /// The observed colour, sRGB in [0, 1].
    pub target: DVec3,
}

/// Where a light may start: a point on an emitter (or ceiling) and its normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    pub point: DVec3,
    pub normal: DVec3,
}

/// Which ambient term the model has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AmbientModel {
    Constant,
    Sh2,
}

impl AmbientModel {
    fn basis_len(self) -> usize {
        match self {
            AmbientModel::Constant => 1,
            AmbientModel::Sh2 => 9,
        }
    }
}

/// The fit's inputs, extracted from a bundle once.
#[derive(Clone, Debug)]
pub struct FitData {
    pub samples: Vec<Sample>,
    pub candidates: Vec<Candidate>,
    /// Where the candidates came from: "window/lamp", "ceiling" or "upper view".
    pub candidate_source: &'static str,
    /// The sampled pixels left out of `samples`, by reason.
    pub skipped: Skipped,
    pub bounds_min: DVec3,
    pub bounds_max: DVec3,
}

/// How many sampled pixels the fit could not use, and why.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Skipped {
    /// Unknown depth or normal.
    pub no_geometry: usize,
    /// Windows and lamps: they emit, and the model only reflects.
    pub emitters: usize,
    /// A channel at 255 in `empty.png`: clipped, so its true value is unknown.
    pub clipped: usize,
}

impl Skipped {
    pub fn total(&self) -> usize {
        self.no_geometry + self.emitters + self.clipped
    }

    /// When more were skipped than the `usable` ones, a line to show the user saying so (the fit
    /// then describes the few pixels it saw; the panorama's RMSE counts the others).
    pub fn warning(&self, usable: usize) -> Option<String> {
        (self.total() > usable).then(|| {
            format!(
                "only {usable} of {} samples usable ({} clipped, {} windows or lamps, {} without \
                 geometry)",
                usable + self.total(),
                self.clipped,
                self.emitters,
                self.no_geometry
            )
        })
    }
}

/// Options of [`fit`].
#[derive(Clone, Copy, Debug)]
pub struct FitOptions {
    pub max_lights: usize,
    pub starts: usize,
    /// Stop when another light lowers the sample RMSE by less than this fraction.
    pub min_gain: f64,
    pub ambient: AmbientModel,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            max_lights: 4,
            starts: 4,
            min_gain: 0.03,
            ambient: AmbientModel::Sh2,
        }
    }
}

/// One stage of the fit.
#[derive(Clone, Debug)]
pub struct Stage {
    pub lights: usize,
    pub seconds: f64,
    /// sRGB RMSE over the samples.
    pub sample_rmse: f64,
    pub evaluations: usize,
    pub accepted: bool,
    pub params: Vec<f64>,
    pub lighting: Lighting,
}

/// The fit's result: every stage run, and which was chosen.
#[derive(Clone, Debug)]
pub struct FitResult {
    pub stages: Vec<Stage>,
    /// Index into `stages` of the chosen one.
    pub chosen: usize,
    pub ambient_only_rmse: f64,
    /// The samples the fit used, and those it could not ([`FitData`]).
    pub usable: usize,
    pub skipped: Skipped,
}

impl FitResult {
    pub fn chosen_lighting(&self) -> &Lighting {
        &self.stages[self.chosen].lighting
    }
}

/// A panorama pixel's signals, when it has usable geometry.
fn pixel_geometry(bundle: &Bundle, eq: &Equirect, x: u32, y: u32) -> Option<(DVec3, DVec3)> {
    let depth = bundle.depth_m.as_ref()?.get(x, y);
    let normal = bundle.normal.as_ref()?.get(x, y);
    if !pano::bundle::depth_is_known(depth) || !pano::bundle::normal_is_known(normal) {
        return None;
    }
    let normal = normal.as_dvec3().try_normalize()?;
    Some((eq.dir_from_pixel_f64(x, y) * f64::from(depth), normal))
}

fn is_emitter(label: u8) -> bool {
    label == nyu40::WINDOW || label == nyu40::LAMP
}

impl FitData {
    /// Samples and candidates of a bundle that holds `empty`, `depth_m`, `normal` and `albedo`
    /// (`semantic` is used when present).
    pub fn from_bundle(
        bundle: &Bundle,
        samples: usize,
        seed: u64,
    ) -> Result<FitData, LightingError> {
        let missing = |signal: pano::Signal| LightingError::MissingSignal {
            file: signal.file_name(),
            what: signal.describe(),
        };
        let empty = bundle.empty.as_ref().ok_or(missing(pano::Signal::Empty))?;
        bundle
            .depth_m
            .as_ref()
            .ok_or(missing(pano::Signal::Depth))?;
        bundle
            .normal
            .as_ref()
            .ok_or(missing(pano::Signal::Normal))?;
        let albedo = bundle
            .albedo
            .as_ref()
            .ok_or(missing(pano::Signal::Albedo))?;
        let (w, h) = empty.size();
        let eq = Equirect::new(w, h).ok_or_else(|| LightingError::NoUsableSamples {
            reason: format!("the bundle is {w}×{h}, not 2:1"),
        })?;
        let label = |x, y| bundle.semantic.as_ref().map_or(0, |s| s.get(x, y));

        let mut kept = Vec::with_capacity(samples);
        let mut skipped = Skipped::default();
        for (x, y) in pano::sample::stratified_pixels(&eq, samples, seed) {
            let Some((point, normal)) = pixel_geometry(bundle, &eq, x, y) else {
                skipped.no_geometry += 1;
                continue;
            };
            let target = empty.get(x, y);
            if is_emitter(label(x, y)) {
                skipped.emitters += 1;
                continue;
            }
            if target.iter().any(|&c| c >= SATURATED) {
                skipped.clipped += 1;
                continue;
            }
            kept.push(Sample {
                point,
                normal,
                albedo: linear_rgb_from_srgb8(albedo.get(x, y)),
                target: DVec3::new(
                    f64::from(target[0]),
                    f64::from(target[1]),
                    f64::from(target[2]),
                ) / 255.0,
            });
        }
        if kept.is_empty() {
            let reason = if samples == 0 {
                "no samples were asked for".to_owned()
            } else if skipped.no_geometry == samples {
                format!("none of {samples} sampled pixels has known depth and normal")
            } else {
                format!(
                    "all {} sampled pixels with known geometry are windows, lamps or clipped",
                    samples - skipped.no_geometry
                )
            };
            return Err(LightingError::NoUsableSamples { reason });
        }
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for s in &kept {
            lo = lo.min(s.point);
            hi = hi.max(s.point);
        }

        // Candidates: stratified pixels by label preference.
        let draws: Vec<(u32, u32, DVec3, DVec3)> =
            pano::sample::stratified_pixels(&eq, CANDIDATE_DRAWS, seed ^ 0xC0FF_EE00)
                .into_iter()
                .filter_map(|(x, y)| pixel_geometry(bundle, &eq, x, y).map(|(p, n)| (x, y, p, n)))
                .collect();
        let pick = |f: &dyn Fn(u32, u32, DVec3) -> bool| -> Vec<Candidate> {
            let mut out: Vec<Candidate> = draws
                .iter()
                .filter(|(x, y, p, _)| f(*x, *y, *p))
                .map(|&(_, _, point, normal)| Candidate { point, normal })
                .collect();
            out.dedup();
            if out.len() > CANDIDATES_MAX {
                let step = out.len().div_ceil(CANDIDATES_MAX);
                out = out.into_iter().step_by(step).collect();
            }
            out
        };
        let mut source = "window/lamp";
        let mut candidates = pick(&|x, y, _| is_emitter(label(x, y)));
        if candidates.is_empty() {
            source = "ceiling";
            candidates = pick(&|x, y, _| label(x, y) == nyu40::CEILING);
        }
        if candidates.is_empty() {
            source = "upper view";
            candidates = pick(&|_, _, p| p.normalize_or_zero().y > 0.5);
        }
        if candidates.is_empty() {
            source = "samples";
            candidates = kept
                .iter()
                .step_by(kept.len().div_ceil(CANDIDATES_MAX).max(1))
                .map(|s| Candidate {
                    point: s.point,
                    normal: s.normal,
                })
                .collect();
        }
        for c in &candidates {
            lo = lo.min(c.point);
            hi = hi.max(c.point);
        }
        Ok(FitData {
            samples: kept,
            candidates,
            candidate_source: source,
            skipped,
            bounds_min: lo - DVec3::splat(ROOM_MARGIN_M),
            bounds_max: hi + DVec3::splat(ROOM_MARGIN_M),
        })
    }

    /// The samples, candidates, bounds and constants as JSON, for the SciPy reference
    /// (`reference/fit_reference.py`), so both fit identical data.
    pub fn to_json(&self, options: &FitOptions) -> serde_json::Value {
        let v = |d: DVec3| [d.x, d.y, d.z];
        serde_json::json!({
            "samples": self.samples.iter().map(|s| {
                [v(s.point), v(s.normal), v(s.albedo), v(s.target)].concat()
            }).collect::<Vec<_>>(),
            "candidates": self.candidates.iter().map(|c| [v(c.point), v(c.normal)].concat())
                .collect::<Vec<_>>(),
            "bounds_min": v(self.bounds_min),
            "bounds_max": v(self.bounds_max),
            "light_radius_m": crate::model::LIGHT_RADIUS_M,
            "colour_max": COLOUR_MAX,
            "emission_max": EMISSION_MAX,
            "decay_max": DECAY_MAX,
            "decay_start": DECAY_START,
            "start_offset_m": START_OFFSET_M,
            "start_sharpness": START_SHARPNESS,
            "start_separation_m": START_SEPARATION_M,
            "start_iterations": START_ITERATIONS,
            "refine_iterations": REFINE_ITERATIONS,
            "starts": options.starts,
            "max_lights": options.max_lights,
            "min_gain": options.min_gain,
            "ambient": match options.ambient { AmbientModel::Constant => "constant", AmbientModel::Sh2 => "sh2" },
        })
    }
}

/// Parameters per light.
pub const LIGHT_PARAMS: usize = 10;

/// Side of the register tiles of [`syrk_upper`].
const TILE: usize = 4;

/// `h += JᵀJ` on and above the diagonal, by tiles of [`TILE`]×[`TILE`] (the diagonal tiles are
/// formed whole; entries below the diagonal are not to be read). `jac` holds `rows` rows of
/// `m` entries, `m` a multiple of `TILE`; `h` is `m × m`. Each tile's sixteen sums stay in
/// registers over all rows and add the rows in order, so the result is that of summing the
/// outer products sample by sample (blocking the rows for L1 measured slower). Compiled for AVX2 too (`multiversion`), without fused
/// multiply–adds, so both versions give the same bits.
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn syrk_upper(jac: &[f64], rows: usize, m: usize, h: &mut [f64]) {
    for a0 in (0..m).step_by(TILE) {
        for b0 in (a0..m).step_by(TILE) {
            let mut acc = [[0.0f64; TILE]; TILE];
            for row in jac.chunks_exact(m).take(rows) {
                let av: [f64; TILE] = std::array::from_fn(|i| row[a0 + i]);
                let bv: [f64; TILE] = std::array::from_fn(|k| row[b0 + k]);
                for i in 0..TILE {
                    for k in 0..TILE {
                        acc[i][k] += av[i] * bv[k];
                    }
                }
            }
            for i in 0..TILE {
                for k in 0..TILE {
                    h[(a0 + i) * m + b0 + k] += acc[i][k];
                }
            }
        }
    }
}

/// The least-squares problem over a set of samples for a given light count.
#[derive(Debug)]
pub struct Problem<'a> {
    pub samples: &'a [Sample],
    pub lights: usize,
    pub ambient: AmbientModel,
}

impl Problem<'_> {
    fn ambient_offset(&self) -> usize {
        self.lights * LIGHT_PARAMS
    }

    fn basis(&self, n: DVec3) -> [f64; 9] {
        match self.ambient {
            AmbientModel::Constant => [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            AmbientModel::Sh2 => sh2_basis(n),
        }
    }

    /// Adds one chunk's contribution. With `grads = None` only the cost is accumulated.
    ///
    /// The active entries of a Jacobian row have the same pattern for every sample of a channel,
    /// so each channel's rows are stored densely over that pattern, their `JᵀJ` formed by
    /// register tiles ([`syrk_upper`]) and scattered into `h` once per chunk; only its upper
    /// triangle is used.
    fn accumulate(
        &self,
        x: &[f64],
        samples: &[Sample],
        active: &[bool],
        mut grads: Option<(&mut [f64], &mut [f64])>,
    ) -> f64 {
        let n = self.parameter_count();
        let nb = self.ambient.basis_len();
        let off = self.ambient_offset();
        let mut cost = 0.0;
        let mut terms = Vec::with_capacity(self.lights);
        // Which lights need their gradient: those with a free position, emission or decay.
        let moving: Vec<bool> = (0..self.lights)
            .map(|i| {
                grads.is_some()
                    && (3..LIGHT_PARAMS).any(|p| active.get(i * LIGHT_PARAMS + p) == Some(&true))
            })
            .collect();
        let row_indices = |j: usize| -> Vec<usize> {
            let mut idx = Vec::new();
            for i in 0..self.lights {
                let b = i * LIGHT_PARAMS;
                for k in [b + j, b + 3, b + 4, b + 5, b + 6, b + 7, b + 8, b + 9] {
                    if active.get(k) == Some(&true) {
                        idx.push(k);
                    }
                }
            }
            for bi in 0..nb {
                let k = off + j * nb + bi;
                if active.get(k) == Some(&true) {
                    idx.push(k);
                }
            }
            idx
        };
        let patterns: [Vec<usize>; 3] = std::array::from_fn(row_indices);
        // Each channel's Jacobian rows over its pattern, padded to whole tiles of `syrk_upper`.
        let widths: [usize; 3] = std::array::from_fn(|j| patterns[j].len().next_multiple_of(TILE));
        let rows = if grads.is_some() { samples.len() } else { 0 };
        let mut jac: [Vec<f64>; 3] = std::array::from_fn(|j| vec![0.0; rows * widths[j]]);
        let mut gc: [Vec<f64>; 3] = std::array::from_fn(|j| vec![0.0; patterns[j].len()]);
        for (row, s) in samples.iter().enumerate() {
            terms.clear();
            for (i, &grad) in moving.iter().enumerate() {
                let b = i * LIGHT_PARAMS;
                let p = DVec3::new(x[b + 3], x[b + 4], x[b + 5]);
                let k = DVec3::new(x[b + 6], x[b + 7], x[b + 8]);
                terms.push(if grad {
                    light_term(p, k, x[b + 9], s.point, s.normal)
                } else {
                    LightTerm {
                        value: light_value(p, k, x[b + 9], s.point, s.normal),
                        d_position: DVec3::ZERO,
                        d_emission: DVec3::ZERO,
                        d_decay: 0.0,
                    }
                });
            }
            let basis = self.basis(s.normal);
            for j in 0..3 {
                let rho = s.albedo[j];
                let mut irr = 0.0;
                for (i, t) in terms.iter().enumerate() {
                    irr += x[i * LIGHT_PARAMS + j] * t.value;
                }
                for (bi, y) in basis.iter().take(nb).enumerate() {
                    irr += x[off + j * nb + bi] * y;
                }
                let (enc, denc) = srgb_encode(rho * irr);
                let r = enc - s.target[j];
                cost += 0.5 * r * r;
                if grads.is_none() {
                    continue;
                }
                let w = denc * rho;
                let out = &mut jac[j][row * widths[j]..(row + 1) * widths[j]];
                let mut m = 0;
                for (i, t) in terms.iter().enumerate() {
                    let b = i * LIGHT_PARAMS;
                    let c = x[b + j];
                    let entries = [
                        (b + j, t.value),
                        (b + 3, c * t.d_position.x),
                        (b + 4, c * t.d_position.y),
                        (b + 5, c * t.d_position.z),
                        (b + 6, c * t.d_emission.x),
                        (b + 7, c * t.d_emission.y),
                        (b + 8, c * t.d_emission.z),
                        (b + 9, c * t.d_decay),
                    ];
                    for (k, v) in entries {
                        if active[k] {
                            out[m] = w * v;
                            m += 1;
                        }
                    }
                }
                for (bi, y) in basis.iter().take(nb).enumerate() {
                    if active[off + j * nb + bi] {
                        out[m] = w * y;
                        m += 1;
                    }
                }
                for (gv, &v) in gc[j].iter_mut().zip(&out[..m]) {
                    *gv += v * r;
                }
            }
        }
        if let Some((h, g)) = grads.as_mut() {
            for j in 0..3 {
                let idx = &patterns[j];
                let (m, wj) = (idx.len(), widths[j]);
                let mut hc = vec![0.0; wj * wj];
                syrk_upper(&jac[j], rows, wj, &mut hc);
                for a in 0..m {
                    g[idx[a]] += gc[j][a];
                    for b in a..m {
                        h[idx[a] * n + idx[b]] += hc[a * wj + b];
                    }
                }
            }
        }
        cost
    }
}

impl LeastSquares for Problem<'_> {
    fn parameter_count(&self) -> usize {
        self.lights * LIGHT_PARAMS + 3 * self.ambient.basis_len()
    }

    fn cost(&self, x: &[f64]) -> f64 {
        let parts: Vec<f64> = self
            .samples
            .par_chunks(CHUNK)
            .map(|chunk| self.accumulate(x, chunk, &[], None))
            .collect();
        parts.iter().sum()
    }

    fn normal_equations(&self, x: &[f64], active: &[bool]) -> (f64, Vec<f64>, Vec<f64>) {
        let n = self.parameter_count();
        let parts: Vec<(f64, Vec<f64>, Vec<f64>)> = self
            .samples
            .par_chunks(CHUNK)
            .map(|chunk| {
                let mut h = vec![0.0; n * n];
                let mut g = vec![0.0; n];
                let c = self.accumulate(x, chunk, active, Some((&mut h, &mut g)));
                (c, h, g)
            })
            .collect();
        let mut cost = 0.0;
        let mut h = vec![0.0; n * n];
        let mut g = vec![0.0; n];
        for (c, ph, pg) in parts {
            cost += c;
            h.iter_mut().zip(ph).for_each(|(a, b)| *a += b);
            g.iter_mut().zip(pg).for_each(|(a, b)| *a += b);
        }
        for i in 0..n {
            for j in 0..i {
                h[i * n + j] = h[j * n + i];
            }
        }
        (cost, h, g)
    }
}

/// The lighting that a parameter vector of `lights` lights describes.
pub fn lighting_from_params(x: &[f64], lights: usize, ambient: AmbientModel) -> Lighting {
    let sg = (0..lights)
        .map(|i| {
            let b = i * LIGHT_PARAMS;
            let k = DVec3::new(x[b + 6], x[b + 7], x[b + 8]);
            SgLight {
                colour: DVec3::new(x[b], x[b + 1], x[b + 2]),
                position_m: DVec3::new(x[b + 3], x[b + 4], x[b + 5]),
                axis: k.normalize_or_zero(),
                sharpness: k.length(),
                decay: x[b + 9],
            }
        })
        .collect();
    let off = lights * LIGHT_PARAMS;
    let ambient = match ambient {
        AmbientModel::Constant => Ambient::Constant([x[off], x[off + 1], x[off + 2]]),
        AmbientModel::Sh2 => {
            let mut c = [[0.0; 3]; 9];
            for (b, coef) in c.iter_mut().enumerate() {
                for (j, v) in coef.iter_mut().enumerate() {
                    *v = x[off + j * 9 + b];
                }
            }
            Ambient::Sh2(c)
        }
    };
    Lighting {
        lights: sg,
        ambient,
    }
}

/// Bounds of the parameter vector for `lights` lights.
pub fn bounds(data: &FitData, lights: usize, ambient: AmbientModel) -> (Vec<f64>, Vec<f64>) {
    let (mut lo, mut hi) = (Vec::new(), Vec::new());
    for _ in 0..lights {
        lo.extend([0.0; 3]);
        hi.extend([COLOUR_MAX; 3]);
        lo.extend(data.bounds_min.to_array());
        hi.extend(data.bounds_max.to_array());
        lo.extend([-EMISSION_MAX; 3]);
        hi.extend([EMISSION_MAX; 3]);
        lo.push(0.0);
        hi.push(DECAY_MAX);
    }
    let nb = ambient.basis_len();
    for _ in 0..3 {
        for b in 0..nb {
            // The mean (first) coefficient is the average irradiance: never negative.
            lo.push(if b == 0 { 0.0 } else { -COLOUR_MAX });
            hi.push(COLOUR_MAX);
        }
    }
    (lo, hi)
}

fn sample_rmse(cost: f64, samples: usize) -> f64 {
    (2.0 * cost / (3 * samples).max(1) as f64).sqrt()
}

/// Parameters of a new light at a candidate, before its colour is known.
fn start_light(c: &Candidate, data: &FitData) -> [f64; LIGHT_PARAMS] {
    let p = (c.point + c.normal * START_OFFSET_M).clamp(data.bounds_min, data.bounds_max);
    let k = c.normal * START_SHARPNESS;
    [0.0, 0.0, 0.0, p.x, p.y, p.z, k.x, k.y, k.z, DECAY_START]
}

/// `g` of a light at each candidate's start ([`start_light`], before its colour) at every sample,
/// candidate-major: the same at every stage, so computed once per fit.
fn candidate_values(data: &FitData) -> Vec<Vec<f64>> {
    data.candidates
        .par_iter()
        .map(|c| {
            let light = start_light(c, data);
            let p = DVec3::new(light[3], light[4], light[5]);
            let k = DVec3::new(light[6], light[7], light[8]);
            data.samples
                .iter()
                .map(|s| light_value(p, k, light[9], s.point, s.normal))
                .collect()
        })
        .collect()
}

/// The `starts` best candidates for a new light given the current parameters, each with its
/// linearised best colour; `values` is [`candidate_values`].
fn choose_starts(
    problem: &Problem<'_>,
    x: &[f64],
    data: &FitData,
    values: &[Vec<f64>],
    starts: usize,
) -> Vec<[f64; LIGHT_PARAMS]> {
    // Current residuals and their sensitivities to irradiance, per sample and channel.
    let lighting = lighting_from_params(x, problem.lights, problem.ambient);
    let current: Vec<[(f64, f64); 3]> = problem
        .samples
        .iter()
        .map(|s| {
            let irr = lighting.irradiance(s.point, s.normal);
            std::array::from_fn(|j| {
                let (enc, denc) = srgb_encode(s.albedo[j] * irr[j]);
                (enc - s.target[j], denc * s.albedo[j])
            })
        })
        .collect();
    let mut scored: Vec<(f64, usize, [f64; LIGHT_PARAMS])> = data
        .candidates
        .par_iter()
        .enumerate()
        .map(|(ci, c)| {
            let mut light = start_light(c, data);
            let (mut num, mut den) = ([0.0; 3], [0.0; 3]);
            for (&g, cur) in values[ci].iter().zip(&current) {
                for j in 0..3 {
                    let (r, w) = cur[j];
                    num[j] += r * w * g;
                    den[j] += (w * g) * (w * g);
                }
            }
            let mut gain = 0.0;
            for j in 0..3 {
                if den[j] > 0.0 && num[j] < 0.0 {
                    light[j] = (-num[j] / den[j]).min(COLOUR_MAX);
                    gain += num[j] * num[j] / den[j];
                }
            }
            (gain, ci, light)
        })
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut chosen: Vec<[f64; LIGHT_PARAMS]> = Vec::new();
    for (_, _, light) in scored {
        let p = DVec3::new(light[3], light[4], light[5]);
        let far = chosen
            .iter()
            .all(|o| DVec3::new(o[3], o[4], o[5]).distance(p) >= START_SEPARATION_M);
        if far {
            chosen.push(light);
            if chosen.len() == starts {
                break;
            }
        }
    }
    chosen
}

/// Fits lights to `data` (module docs).
pub fn fit(data: &FitData, options: &FitOptions) -> FitResult {
    let ambient = options.ambient;
    let nb = ambient.basis_len();
    let n_samples = data.samples.len();
    let settings = |max_iterations| Settings {
        max_iterations,
        cost_tolerance: COST_TOLERANCE,
    };

    // Stage 0: ambient only, from the mean irradiance the samples imply.
    let base = Problem {
        samples: &data.samples,
        lights: 0,
        ambient,
    };
    let mut x0 = vec![0.0; base.parameter_count()];
    let mean: DVec3 = data
        .samples
        .iter()
        .map(|s| {
            let lin = DVec3::new(
                linear_from_srgb(s.target.x),
                linear_from_srgb(s.target.y),
                linear_from_srgb(s.target.z),
            );
            lin / s.albedo.max(DVec3::splat(0.02))
        })
        .sum::<DVec3>()
        / n_samples.max(1) as f64;
    let dc = match ambient {
        AmbientModel::Constant => 1.0,
        AmbientModel::Sh2 => sh2_basis(DVec3::Y)[0],
    };
    for j in 0..3 {
        x0[j * nb] = mean[j] / dc;
    }
    let (lo, hi) = bounds(data, 0, ambient);
    let ambient_only = solver::minimise(
        &base,
        &x0,
        &lo,
        &hi,
        &vec![true; base.parameter_count()],
        settings(50),
    );
    let mut prev_x = ambient_only.x;
    let mut prev_cost = ambient_only.cost;
    let ambient_only_rmse = sample_rmse(prev_cost, n_samples);
    let mut prev_rmse = ambient_only_rmse;

    let mut stages: Vec<Stage> = Vec::new();
    let mut chosen: Option<usize> = None;
    let mut candidate_g: Option<Vec<Vec<f64>>> = None;
    for lights in 1..=options.max_lights {
        let started = Instant::now();
        let problem = Problem {
            samples: &data.samples,
            lights,
            ambient,
        };
        let n = problem.parameter_count();
        let prev_problem = Problem {
            samples: &data.samples,
            lights: lights - 1,
            ambient,
        };
        let values = candidate_g.get_or_insert_with(|| candidate_values(data));
        let starts = choose_starts(&prev_problem, &prev_x, data, values, options.starts.max(1));
        if starts.is_empty() {
            break;
        }
        let (lo, hi) = bounds(data, lights, ambient);
        let prev_lights_len = (lights - 1) * LIGHT_PARAMS;
        let assemble = |light: &[f64; LIGHT_PARAMS]| -> Vec<f64> {
            let mut x = Vec::with_capacity(n);
            x.extend_from_slice(&prev_x[..prev_lights_len]);
            x.extend_from_slice(light);
            x.extend_from_slice(&prev_x[prev_lights_len..]);
            x
        };
        // Start phase: the new light, every colour and the ambient move.
        let mut active = vec![false; n];
        for (i, a) in active.iter_mut().enumerate() {
            let in_new = (prev_lights_len..prev_lights_len + LIGHT_PARAMS).contains(&i);
            let colour = i < lights * LIGHT_PARAMS && i % LIGHT_PARAMS < 3;
            *a = in_new || colour || i >= lights * LIGHT_PARAMS;
        }
        let tries: Vec<solver::Solution> = starts
            .par_iter()
            .map(|light| {
                solver::minimise(
                    &problem,
                    &assemble(light),
                    &lo,
                    &hi,
                    &active,
                    settings(START_ITERATIONS),
                )
            })
            .collect();
        let mut evaluations: usize = tries.iter().map(|t| t.evaluations).sum();
        let best = tries
            .into_iter()
            .min_by(|a, b| a.cost.total_cmp(&b.cost))
            .map(|s| s.x)
            .unwrap_or_else(|| assemble(&starts[0]));
        let refined = solver::minimise(
            &problem,
            &best,
            &lo,
            &hi,
            &vec![true; n],
            settings(REFINE_ITERATIONS),
        );
        evaluations += refined.evaluations;
        let rmse = sample_rmse(refined.cost, n_samples);
        let better = refined.cost < prev_cost || lights == 1 && refined.cost <= prev_cost;
        let gain = (prev_rmse - rmse) / prev_rmse.max(1e-300);
        let accepted = better && (lights == 1 || gain >= options.min_gain);
        stages.push(Stage {
            lights,
            seconds: started.elapsed().as_secs_f64(),
            sample_rmse: rmse,
            evaluations,
            accepted,
            lighting: lighting_from_params(&refined.x, lights, ambient),
            params: refined.x.clone(),
        });
        if !accepted {
            break;
        }
        chosen = Some(stages.len() - 1);
        prev_x = refined.x;
        prev_cost = refined.cost;
        prev_rmse = rmse;
    }
    if chosen.is_none() {
        // No light could be placed (or max_lights = 0): report the ambient-only model.
        stages.push(Stage {
            lights: 0,
            seconds: 0.0,
            sample_rmse: ambient_only_rmse,
            evaluations: ambient_only.evaluations,
            accepted: true,
            lighting: lighting_from_params(&prev_x, 0, ambient),
            params: prev_x,
        });
        chosen = Some(stages.len() - 1);
    }
    FitResult {
        stages,
        chosen: chosen.unwrap_or(0),
        ambient_only_rmse,
        usable: data.samples.len(),
        skipped: data.skipped,
    }
}

#[cfg(test)]
mod tests;

//! Rendering the fitted model over a panorama, the quality measures, and the files `fit-lights`
//! writes: `lights.ron`, `approx.png`, `approx.exr`, `fit-report.json`.
//!
//! **One pass.** [`render_and_measure`] walks the panorama once, row by row in parallel, in chunks
//! of [`render::CHUNK`] pixels: it builds each pixel's point, normal and albedo, evaluates the
//! chosen lighting with the f32 kernel of [`crate::render`] and writes the pixel straight into the
//! bytes of `approx.png` (8-bit sRGB) and of `approx.exr` (linear half floats), and on the metric
//! grid it evaluates every stage's lighting and accumulates the measures. The two files are then
//! encoded and written at the same time. No full-size float image is ever formed.
//!
//! **The measures** are taken on the *metric grid*: every `f`-th pixel of every `f`-th row,
//! `f = ⌈W / METRIC_WIDTH⌉`, so every pixel of a panorama up to 1024×512 (the paper's size and the
//! fit's), and the panorama point-sampled at 1024×512 above that, so that their cost does not grow
//! with the image. **RMSE** is over the grid's *reflecting* pixels (known depth and normal, not a
//! window or lamp), in sRGB [0, 1], the model clamped to [0, 1] like the 8-bit image it becomes.
//! **SSIM** (Wang et al. 2004, C₁ = (0.01)², C₂ = (0.03)², 7×7 box windows fully inside the
//! image, their mean) is of the Rec. 709 luma of the sRGB images over the whole grid, emitters and
//! pixels without geometry included (the model renders those black).
//!
//! **approx.exr** holds half floats (linear R, G, B, scan lines RLE-compressed, a block a row),
//! written here directly in the OpenEXR file layout rather than through the `exr` crate, whose
//! writer took 0.3 s for a 4096×2048 image: half precision (11 significant bits, relative error
//! ≤ 4.9e-4) is OpenEXR's native pixel type and finer than the 8-bit preview by a factor of eight
//! at mid grey; the fitted model itself is no better than about 5 % (its RMSE). Each row is
//! compressed by the thread that renders it ([`exr_rle_block`]). RLE is OpenEXR's cheapest
//! lossless compression: the model is smooth, so a 4096×2048 file shrinks to about a third
//! (18 MB, not 50 MB), and the time it takes is won back in writing (crate README).

// The per-chunk loops index their lanes across several arrays, the form the compiler vectorises.
#![allow(clippy::needless_range_loop)]

use std::io::Write as _;
use std::path::Path;

use glam::DVec3;
use pano::image_io;
use pano::{Bundle, Equirect, nyu40};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::LightingError;
use crate::model::{Ambient, Lighting, SgLight};
use crate::render::{self, CHUNK, RenderLighting, Scratch, Surfaces};
use pano::colour::{linear_from_srgb8, linear_rgb_from_srgb8, srgb8_from_linear};

/// The widest metric grid (module docs).
pub const METRIC_WIDTH: u32 = 1024;
const SSIM_RADIUS: usize = 3;
const SSIM_C1: f64 = 0.01 * 0.01;
const SSIM_C2: f64 = 0.03 * 0.03;

/// Quality of a model against the bundle's `empty.png`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Metrics {
    pub rmse: f64,
    pub ssim: f64,
}

impl Metrics {
    const NAN: Metrics = Metrics {
        rmse: f64::NAN,
        ssim: f64::NAN,
    };
}

/// What each pixel of the bundle shows, for rendering: point, normal, linear albedo.
fn surface(bundle: &Bundle, eq: &Equirect, x: u32, y: u32) -> Option<(DVec3, DVec3, DVec3)> {
    let depth = bundle.depth_m.as_ref()?.get(x, y);
    let normal = bundle.normal.as_ref()?.get(x, y);
    if !pano::bundle::depth_is_known(depth) || !pano::bundle::normal_is_known(normal) {
        return None;
    }
    let albedo = linear_rgb_from_srgb8(bundle.albedo.as_ref()?.get(x, y));
    Some((
        eq.dir_from_pixel_f64(x, y) * f64::from(depth),
        normal.as_dvec3().normalize_or_zero(),
        albedo,
    ))
}

/// Linear radiance of the model at every pixel (row-major RGB), 0 where geometry is unknown, by
/// the f64 model: the reference the f32 pass is tested against, and the way tests shade bundles.
/// Slow (about 20 times [`render_and_measure`]); `fit-lights` does not use it.
pub fn render_linear(bundle: &Bundle, lighting: &Lighting) -> (u32, u32, Vec<[f32; 3]>) {
    let (w, h) = bundle.size().unwrap_or((0, 0));
    let Some(eq) = Equirect::new(w, h) else {
        return (w, h, Vec::new());
    };
    let data = (0..h)
        .into_par_iter()
        .flat_map_iter(|y| {
            (0..w).map(move |x| match surface(bundle, &eq, x, y) {
                Some((p, n, albedo)) => lighting.radiance(p, n, albedo).as_vec3().to_array(),
                None => [0.0; 3],
            })
        })
        .collect();
    (w, h, data)
}

/// Linear → 8-bit sRGB, clamped; NaN becomes 0.
pub fn srgb8(linear: f64) -> u8 {
    srgb8_from_linear(linear)
}

/// SSIM of two equally sized luma images with 7×7 box windows (windows fully inside), their
/// mean. See [`ssim_many`].
pub fn ssim(a: &[f64], b: &[f64], w: usize, h: usize) -> f64 {
    let to32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
    if a.len() != w * h || b.len() != w * h {
        return ssim_window(a.iter().copied().zip(b.iter().copied()));
    }
    ssim_many(&[&to32(a)], &to32(b), w, h)
        .first()
        .copied()
        .unwrap_or(f64::NAN)
}

/// SSIM of each of `models` against `target` (f32 luma, `w × h`, row-major), as [`ssim`]. The
/// target's moments are shared; parallel over bands of output rows, the bands' totals summed in
/// order (so the result does not depend on the threads).
pub fn ssim_many(models: &[&[f32]], target: &[f32], w: usize, h: usize) -> Vec<f64> {
    let side = 2 * SSIM_RADIUS + 1;
    let sizes_ok = target.len() == w * h && models.iter().all(|m| m.len() == w * h);
    if w < side || h < side || !sizes_ok {
        // Too small for one window (or inconsistent): compare the whole images as one window.
        return models
            .iter()
            .map(|m| {
                ssim_window(
                    m.iter()
                        .zip(target)
                        .map(|(&p, &q)| (f64::from(p), f64::from(q))),
                )
            })
            .collect();
    }
    let out_rows = h - side + 1;
    let per_band: Vec<Vec<f64>> = (0..out_rows.div_ceil(SSIM_BAND))
        .into_par_iter()
        .map(|band| {
            let first = band * SSIM_BAND;
            ssim_band(models, target, w, first, (first + SSIM_BAND).min(out_rows))
        })
        .collect();
    let windows = (out_rows * (w - side + 1)) as f64;
    (0..models.len())
        .map(|k| per_band.iter().map(|r| r[k]).sum::<f64>() / windows)
        .collect()
}

/// Output rows per parallel SSIM band.
const SSIM_BAND: usize = 32;

/// Adds `sign·f(a, b)` of image row `y` to the column sums `col`.
#[inline(always)]
fn add_row(
    col: &mut [f64],
    a: &[f32],
    b: &[f32],
    y: usize,
    sign: f64,
    f: impl Fn(f64, f64) -> f64,
) {
    let w = col.len();
    let (ra, rb) = (&a[y * w..y * w + w], &b[y * w..y * w + w]);
    for x in 0..w {
        col[x] += sign * f(f64::from(ra[x]), f64::from(rb[x]));
    }
}

/// Window means along a row from column sums: the seven-term sums written out (independent per
/// window, so they vectorise; a prefix sum would be one long dependency chain).
#[inline(always)]
fn window_means(col: &[f64], out: &mut [f64]) {
    let side = 2 * SSIM_RADIUS + 1;
    let inv = 1.0 / (side * side) as f64;
    for (x, o) in out.iter_mut().enumerate() {
        let c = &col[x..x + side];
        *o = (c[0] + c[1] + c[2] + c[3] + c[4] + c[5] + c[6]) * inv;
    }
}

/// The SSIM totals, one per model, of the windows whose top rows are `first..last`: column sums
/// over the window's seven rows, slid down the band (one row added, one taken away, in f64).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn ssim_band(models: &[&[f32]], target: &[f32], w: usize, first: usize, last: usize) -> Vec<f64> {
    let side = 2 * SSIM_RADIUS + 1;
    let n = w - side + 1;
    let col = || vec![0.0f64; w];
    let (mut cb, mut cbb) = (col(), col());
    let mut per_model: Vec<[Vec<f64>; 3]> = models.iter().map(|_| [col(), col(), col()]).collect();
    let mut mean: [Vec<f64>; 5] = std::array::from_fn(|_| vec![0.0f64; n]);
    let mut totals = vec![0.0f64; models.len()];
    for y in first..last {
        let rows: Vec<(usize, f64)> = if y == first {
            (y..y + side).map(|r| (r, 1.0)).collect()
        } else {
            vec![(y + side - 1, 1.0), (y - 1, -1.0)]
        };
        for &(r, sign) in &rows {
            add_row(&mut cb, target, target, r, sign, |_, q| q);
            add_row(&mut cbb, target, target, r, sign, |_, q| q * q);
            for (m, [ca, caa, cab]) in models.iter().zip(per_model.iter_mut()) {
                add_row(ca, m, target, r, sign, |p, _| p);
                add_row(caa, m, target, r, sign, |p, _| p * p);
                add_row(cab, m, target, r, sign, |p, q| p * q);
            }
        }
        let [ma, mb, maa, mbb, mab] = &mut mean;
        window_means(&cb, mb);
        window_means(&cbb, mbb);
        for (total, [ca, caa, cab]) in totals.iter_mut().zip(&per_model) {
            window_means(ca, ma);
            window_means(caa, maa);
            window_means(cab, mab);
            let mut sum = 0.0;
            for x in 0..n {
                sum += ssim_of_moments([ma[x], mb[x], maa[x], mbb[x], mab[x]]);
            }
            *total += sum;
        }
    }
    totals
}

#[inline(always)]
fn ssim_of_moments(m: [f64; 5]) -> f64 {
    let (ma, mb) = (m[0], m[1]);
    let va = (m[2] - ma * ma).max(0.0);
    let vb = (m[3] - mb * mb).max(0.0);
    let cov = m[4] - ma * mb;
    ((2.0 * ma * mb + SSIM_C1) * (2.0 * cov + SSIM_C2))
        / ((ma * ma + mb * mb + SSIM_C1) * (va + vb + SSIM_C2))
}

fn ssim_window(pairs: impl Iterator<Item = (f64, f64)>) -> f64 {
    let mut m = [0.0; 5];
    let mut n = 0.0;
    for (p, q) in pairs {
        for (r, v) in m.iter_mut().zip([p, q, p * p, q * q, p * q]) {
            *r += v;
        }
        n += 1.0;
    }
    if n == 0.0 {
        return 1.0;
    }
    ssim_of_moments(m.map(|v| v / n))
}

/// Rec. 709 luma.
fn luma(c: [f32; 3]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// The bundle's planes and per-row and per-column tables, for the pass.
struct Scene<'a> {
    width: usize,
    height: usize,
    depth: &'a [f32],
    normal: &'a [glam::Vec3],
    albedo: &'a [[u8; 3]],
    empty: &'a [[u8; 3]],
    labels: Option<&'a [u8]>,
    /// `sin` and `cos` of each column's longitude and each row's latitude.
    lon: Vec<(f32, f32)>,
    lat: Vec<(f32, f32)>,
    albedo_lut: [f32; 256],
    target_lut: [f32; 256],
}

/// One chunk of pixels: geometry for the kernel, linear albedo (0 where there is no geometry),
/// and what the measures need.
struct Chunk {
    surfaces: Surfaces,
    albedo: [[f32; CHUNK]; 3],
    /// 1 where the pixel reflects (known geometry, not an emitter), else 0.
    reflecting: [f32; CHUNK],
    target: [[f32; CHUNK]; 3],
}

impl Default for Chunk {
    fn default() -> Self {
        Chunk {
            surfaces: Surfaces::default(),
            albedo: [[0.0; CHUNK]; 3],
            reflecting: [0.0; CHUNK],
            target: [[0.0; CHUNK]; 3],
        }
    }
}

impl<'a> Scene<'a> {
    fn new(bundle: &'a Bundle) -> Option<Scene<'a>> {
        let (w, h) = bundle.size()?;
        let eq = Equirect::new(w, h)?;
        let (depth, normal) = (bundle.depth_m.as_ref()?, bundle.normal.as_ref()?);
        let (albedo, empty) = (bundle.albedo.as_ref()?, bundle.empty.as_ref()?);
        let same = |s: (u32, u32)| s == (w, h);
        if !(same(depth.size()) && same(normal.size()) && same(albedo.size())) {
            return None;
        }
        let labels = bundle
            .semantic
            .as_ref()
            .filter(|s| same(s.size()))
            .map(|s| s.data());
        // dir_from_pixel = (sin lon·cos lat, sin lat, −cos lon·cos lat), separable.
        let lon = (0..w)
            .map(|x| {
                let d = eq.dir_from_pixel_f64(x, h / 2);
                let (s, c) = (d.x, -d.z);
                let n = (s * s + c * c).sqrt().max(1e-300);
                ((s / n) as f32, (c / n) as f32)
            })
            .collect();
        let lat = (0..h)
            .map(|y| {
                let d = eq.dir_from_pixel_f64(0, y);
                (d.y as f32, (1.0 - d.y * d.y).max(0.0).sqrt() as f32)
            })
            .collect();
        Some(Scene {
            width: w as usize,
            height: h as usize,
            depth: depth.data(),
            normal: normal.data(),
            albedo: albedo.data(),
            empty: empty.data(),
            labels,
            lon,
            lat,
            albedo_lut: std::array::from_fn(|i| linear_from_srgb8(i as u8) as f32),
            target_lut: std::array::from_fn(|i| i as f32 / 255.0),
        })
    }

    /// Fills `c` with the pixels `(x, y)` for the columns `xs` (at most [`CHUNK`]); the target
    /// and the labels only when `measures` (the image pass needs neither off the metric grid).
    /// A gather loop, then the arithmetic over the chunk's lanes.
    #[inline(always)]
    fn fill(&self, y: usize, xs: &[usize], measures: bool, c: &mut Chunk) {
        let n = xs.len().min(CHUNK);
        let row = y * self.width;
        let mut depth = [0.0f32; CHUNK];
        let mut normal = [[0.0f32; CHUNK]; 3];
        let mut trig = [[0.0f32; CHUNK]; 2];
        for (j, &x) in xs[..n].iter().enumerate() {
            depth[j] = self.depth[row + x];
            let nv = self.normal[row + x];
            normal[0][j] = nv.x;
            normal[1][j] = nv.y;
            normal[2][j] = nv.z;
            (trig[0][j], trig[1][j]) = self.lon[x];
            let albedo = self.albedo[row + x];
            for a in 0..3 {
                c.albedo[a][j] = self.albedo_lut[usize::from(albedo[a])];
            }
        }
        if measures {
            for (j, &x) in xs[..n].iter().enumerate() {
                let target = self.empty[row + x];
                for a in 0..3 {
                    c.target[a][j] = self.target_lut[usize::from(target[a])];
                }
                let label = self.labels.map_or(0, |l| l[row + x]);
                c.reflecting[j] =
                    f32::from(u8::from((label != nyu40::WINDOW) & (label != nyu40::LAMP)));
            }
        }
        c.surfaces.len = n;
        let (sin_lat, cos_lat) = self.lat[y];
        let s = &mut c.surfaces;
        for i in 0..CHUNK {
            let (nx, ny, nz) = (normal[0][i], normal[1][i], normal[2][i]);
            let len2 = nx * nx + ny * ny + nz * nz;
            // pano::bundle::depth_is_known and normal_is_known, lane by lane; `&`, not `&&`:
            // no branch, so the loop vectorises.
            let known = depth[i].is_finite() & (depth[i] > 0.0) & len2.is_finite() & (len2 > 0.0);
            let inv = if known { 1.0 / len2.sqrt() } else { 0.0 };
            let d = if known { depth[i] } else { 0.0 };
            s.point[0][i] = trig[0][i] * cos_lat * d;
            s.point[1][i] = sin_lat * d;
            s.point[2][i] = -trig[1][i] * cos_lat * d;
            s.normal[0][i] = nx * inv;
            s.normal[1][i] = ny * inv;
            s.normal[2][i] = nz * inv;
            let k = if known { 1.0 } else { 0.0 };
            for a in 0..3 {
                c.albedo[a][i] *= k;
            }
            c.reflecting[i] *= k;
        }
    }
}

/// What one stage's measures accumulate over a row of the metric grid.
#[derive(Clone, Debug, Default)]
struct RowMeasure {
    squared_error: f64,
    reflecting: usize,
    luma: Vec<f32>,
}

/// The metric grid of one row: per stage, and the target's luma.
#[derive(Clone, Debug, Default)]
struct RowMetrics {
    stages: Vec<RowMeasure>,
    target_luma: Vec<f32>,
}

/// Adds a chunk's lanes to a stage's row measures: the sRGB model clamped to [0, 1] (NaN → 0),
/// its squared error where the pixel reflects, its luma everywhere.
#[inline(always)]
fn measure_chunk(chunk: &Chunk, radiance: &[[f32; CHUNK]; 3], m: &mut RowMeasure) {
    let mut enc = [[0.0f32; CHUNK]; 3];
    for (e, r) in enc.iter_mut().zip(radiance) {
        for i in 0..CHUNK {
            // max/min, not clamp: NaN becomes 0.
            #[allow(clippy::manual_clamp)]
            let c = r[i].max(0.0).min(1.0);
            e[i] = render::srgb_encode(c);
        }
    }
    let mut error = [0.0f32; CHUNK];
    let mut lum = [0.0f32; CHUNK];
    for i in 0..CHUNK {
        let d0 = enc[0][i] - chunk.target[0][i];
        let d1 = enc[1][i] - chunk.target[1][i];
        let d2 = enc[2][i] - chunk.target[2][i];
        error[i] = chunk.reflecting[i] * (d0 * d0 + d1 * d1 + d2 * d2);
        lum[i] = 0.2126 * enc[0][i] + 0.7152 * enc[1][i] + 0.0722 * enc[2][i];
    }
    let n = chunk.surfaces.len;
    m.squared_error += error[..n].iter().map(|&e| f64::from(e)).sum::<f64>();
    m.reflecting += chunk.reflecting[..n].iter().filter(|&&r| r > 0.0).count();
    m.luma.extend_from_slice(&lum[..n]);
}

#[inline(always)]
fn target_luma(chunk: &Chunk, out: &mut Vec<f32>) {
    for i in 0..chunk.surfaces.len {
        out.push(luma([
            chunk.target[0][i],
            chunk.target[1][i],
            chunk.target[2][i],
        ]));
    }
}

/// Radiance `ρ ⊙ E` of a chunk under one lighting.
#[inline(always)]
fn shade(
    lighting: &RenderLighting,
    chunk: &Chunk,
    radiance: &mut [[f32; CHUNK]; 3],
    scratch: &mut Scratch,
) {
    lighting.irradiance(&chunk.surfaces, radiance, scratch);
    for (r, a) in radiance.iter_mut().zip(&chunk.albedo) {
        for i in 0..CHUNK {
            r[i] *= a[i];
        }
    }
}

thread_local! {
    /// Each thread's buffer for a row's byte-split halves ([`render_row`]), kept between rows.
    static SPLIT_ROW: std::cell::Cell<Vec<u8>> = const { std::cell::Cell::new(Vec::new()) };
}

/// What every row of the pass shares.
struct Pass<'a> {
    scene: &'a Scene<'a>,
    prepared: &'a [RenderLighting],
    /// The lighting rendered into the images, if any.
    chosen: Option<usize>,
    /// The metric grid's step.
    step: usize,
}

/// One row of the pass: the chosen lighting into `png_row` (3 bytes a pixel) and `exr_block` (the
/// row's OpenEXR block: y, byte count, then the row's B, G, R halves, RLE-compressed, see
/// [`exr_rle_block`]), when `png_row` is given (non-empty), and on a metric row every lighting's
/// measures. Compiled for AVX2 as well as the baseline, chosen at run time (the `multiversion`
/// crate): the kernels below are inlined here, so they get eight lanes where the CPU has them.
/// The two versions compute the same numbers (no fused multiply–add is written, and the compiler
/// does not contract).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn render_row<'a>(
    pass: &Pass<'a>,
    y: usize,
    png_row: &mut [u8],
    exr_block: &mut Vec<u8>,
) -> RowMetrics {
    let (scene, prepared, step) = (pass.scene, pass.prepared, pass.step);
    let srgb8 = render::Srgb8Table::get();
    let wu = scene.width;
    let mut chunk = Chunk::default();
    let mut scratch = Scratch::default();
    let mut radiance = [[0.0f32; CHUNK]; 3];
    let metric_row = y.is_multiple_of(step);
    let mut metrics = RowMetrics::default();
    if metric_row {
        metrics.stages = vec![RowMeasure::default(); prepared.len()];
    }
    let image = pass.chosen.filter(|_| png_row.len() >= 3 * wu);
    // With a grid step of 1 the image pass measures too; otherwise the grid has its own.
    let measure_in_image = metric_row && step == 1 && image.is_some();
    if let Some(c) = image {
        // The row's halves byte-split as OpenEXR's RLE wants them: every low byte (B, G, R
        // planes in that order), then every high byte.
        let mut split = SPLIT_ROW.take();
        split.resize(6 * wu, 0);
        let (low, high) = split.split_at_mut(3 * wu);
        let columns: Vec<usize> = (0..wu).collect();
        for (x0, xs) in (0..wu).step_by(CHUNK).zip(columns.chunks(CHUNK)) {
            scene.fill(y, xs, measure_in_image, &mut chunk);
            let n = chunk.surfaces.len;
            if measure_in_image {
                target_luma(&chunk, &mut metrics.target_luma);
                for (k, lighting) in prepared.iter().enumerate() {
                    if k != c {
                        shade(lighting, &chunk, &mut radiance, &mut scratch);
                        measure_chunk(&chunk, &radiance, &mut metrics.stages[k]);
                    }
                }
            }
            shade(&prepared[c], &chunk, &mut radiance, &mut scratch);
            if measure_in_image {
                measure_chunk(&chunk, &radiance, &mut metrics.stages[c]);
            }
            let mut half = [[0u16; CHUNK]; 3];
            for a in 0..3 {
                for i in 0..CHUNK {
                    half[a][i] = render::half_bits(radiance[a][i]);
                }
            }
            for (i, px) in png_row[3 * x0..3 * (x0 + n)]
                .chunks_exact_mut(3)
                .enumerate()
            {
                for a in 0..3 {
                    px[a] = srgb8.code(radiance[a][i]);
                }
            }
            for (plane, a) in [(2, 0), (1, 1), (0, 2)] {
                let at = plane * wu + x0;
                let lanes = low[at..at + n].iter_mut().zip(&mut high[at..at + n]);
                for ((lo, hi), h) in lanes.zip(&half[a]) {
                    [*lo, *hi] = h.to_le_bytes();
                }
            }
        }
        exr_rle_block(y, &mut split, exr_block);
        SPLIT_ROW.set(split);
    }
    if metric_row && !measure_in_image {
        let columns: Vec<usize> = (0..wu).step_by(step).collect();
        for xs in columns.chunks(CHUNK) {
            scene.fill(y, xs, true, &mut chunk);
            target_luma(&chunk, &mut metrics.target_luma);
            for (k, lighting) in prepared.iter().enumerate() {
                shade(lighting, &chunk, &mut radiance, &mut scratch);
                measure_chunk(&chunk, &radiance, &mut metrics.stages[k]);
            }
        }
    }
    metrics
}

/// The model rendered for `approx.png` and `approx.exr`, and the measures of every lighting
/// given.
#[derive(Clone, Debug)]
pub struct Rendered {
    pub width: u32,
    pub height: u32,
    /// The complete bytes of `approx.png` (8-bit sRGB, fast deflate, the Sub filter), or why it
    /// could not be encoded; empty when no image was asked for.
    pub png: Result<Vec<u8>, String>,
    /// The bytes of `approx.exr` in pieces, to be written in order: the header and the offset
    /// table, then one block a row ([`exr_file`]); empty when no image was asked for.
    pub exr: Vec<Vec<u8>>,
    /// Per lighting given, in order.
    pub metrics: Vec<Metrics>,
}

/// Renders `stages[chosen]` over every pixel (when `chosen` is given) and measures every stage on
/// the metric grid (module docs), in one parallel pass. A bundle without the signals, or not
/// 2:1, gives empty images and NaN measures.
pub fn render_and_measure(
    bundle: &Bundle,
    stages: &[&Lighting],
    chosen: Option<usize>,
) -> Rendered {
    let (w, h) = bundle.size().unwrap_or((0, 0));
    let Some(scene) = Scene::new(bundle) else {
        return Rendered {
            width: w,
            height: h,
            png: Ok(Vec::new()),
            exr: Vec::new(),
            metrics: vec![Metrics::NAN; stages.len()],
        };
    };
    let (wu, hu) = (scene.width, scene.height);
    let prepared: Vec<RenderLighting> = stages.iter().map(|l| RenderLighting::new(l)).collect();
    let step = w.div_ceil(METRIC_WIDTH).max(1) as usize;
    let (gw, gh) = (wu.div_ceil(step), hu.div_ceil(step));
    let chosen = chosen.filter(|&c| c < stages.len());
    let image = chosen.is_some();
    let mut srgb8 = if image {
        vec![0u8; 3 * wu * hu]
    } else {
        Vec::new()
    };
    let pass = Pass {
        scene: &scene,
        prepared: &prepared,
        chosen,
        step,
    };
    let mut png: Result<Vec<u8>, String> = Ok(Vec::new());
    let mut exr_blocks: Vec<Vec<u8>> = Vec::new();
    let rows: Vec<RowMetrics> = if image {
        // Bands of rows in order, each rendered in parallel; a thread of its own encodes the PNG
        // from the finished bands meanwhile, so the (serial) deflate overlaps the rendering.
        let band_rows = PNG_BAND_ROWS.min(hu.max(1));
        std::thread::scope(|scope| {
            let (send, receive) = std::sync::mpsc::channel::<&[u8]>();
            let encoder = scope.spawn(move || encode_png(w, h, receive));
            let mut rows = Vec::with_capacity(hu);
            exr_blocks.reserve(hu);
            for (b, png_band) in srgb8.chunks_mut(band_rows * 3 * wu).enumerate() {
                let (band_metrics, band_blocks): (Vec<RowMetrics>, Vec<Vec<u8>>) = png_band
                    .par_chunks_mut(3 * wu)
                    .enumerate()
                    .map(|(i, p)| {
                        let mut block = Vec::new();
                        let metrics = render_row(&pass, b * band_rows + i, p, &mut block);
                        (metrics, block)
                    })
                    .unzip();
                rows.extend(band_metrics);
                exr_blocks.extend(band_blocks);
                // The receiver only ends early on an encoding error, reported below.
                let _ = send.send(png_band);
            }
            drop(send);
            png = encoder
                .join()
                .unwrap_or_else(|_| Err("the PNG encoder panicked".into()));
            rows
        })
    } else {
        (0..hu)
            .into_par_iter()
            .filter(|y| y.is_multiple_of(step))
            .map(|y| render_row(&pass, y, &mut [], &mut Vec::new()))
            .collect()
    };
    let exr = if image {
        exr_file(w, h, exr_blocks)
    } else {
        Vec::new()
    };
    let grid: Vec<&RowMetrics> = rows.iter().filter(|r| !r.target_luma.is_empty()).collect();
    debug_assert_eq!(grid.len(), gh);
    let target: Vec<f32> = grid
        .iter()
        .flat_map(|r| r.target_luma.iter().copied())
        .collect();
    let models: Vec<Vec<f32>> = (0..stages.len())
        .map(|k| {
            grid.iter()
                .flat_map(|r| r.stages[k].luma.iter().copied())
                .collect()
        })
        .collect();
    let model_refs: Vec<&[f32]> = models.iter().map(|m| m.as_slice()).collect();
    let ssims = ssim_many(&model_refs, &target, gw, grid.len());
    let metrics = (0..stages.len())
        .map(|k| {
            let (sum, count) = grid.iter().fold((0.0, 0usize), |(s, n), r| {
                (s + r.stages[k].squared_error, n + r.stages[k].reflecting)
            });
            Metrics {
                rmse: if count > 0 {
                    (sum / (3 * count) as f64).sqrt()
                } else {
                    f64::NAN
                },
                ssim: ssims[k],
            }
        })
        .collect();
    drop(srgb8);
    Rendered {
        width: w,
        height: h,
        png,
        exr,
        metrics,
    }
}

/// RMSE and SSIM of `lighting` against the bundle's `empty` (module docs); NaN when the bundle
/// lacks a signal.
pub fn evaluate(bundle: &Bundle, lighting: &Lighting) -> Metrics {
    render_and_measure(bundle, &[lighting], None)
        .metrics
        .first()
        .copied()
        .unwrap_or(Metrics::NAN)
}

/// A single-part scan-line OpenEXR file of `B, G, R` half channels, `w × h`, RLE-compressed
/// (compression 1), one block a row, in pieces: the header with the offset table, then the rows'
/// blocks (each from [`exr_rle_block`]) in order, as they are (not copied into one buffer).
fn exr_file(w: u32, h: u32, blocks: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
    let mut head = exr_header(w, h);
    let mut offset = head.len() + 8 * blocks.len();
    for block in &blocks {
        head.extend_from_slice(&(offset as u64).to_le_bytes());
        offset += block.len();
    }
    std::iter::once(head).chain(blocks).collect()
}

/// Row `y`'s OpenEXR block into `out` (cleared first): `y`, the byte count, the data. `split` is
/// the row's B, G, R half planes byte-split (every low byte, then every high byte), the
/// reordering of OpenEXR's RLE compression, and is used as scratch. The data is that compression:
/// the split bytes as differences of neighbours plus 128, in runs (a count `n − 1` in 2..=127,
/// then the byte repeated `n` times) and literal groups (`−n`, then the `n` bytes); or, where that
/// would not be smaller, the halves as they are (little-endian planes), which is how OpenEXR
/// readers tell the two apart. The fitted model is smooth, so the high bytes barely change along
/// a row: a 4096×2048 file is about a third of its uncompressed size.
fn exr_rle_block(y: usize, split: &mut [u8], out: &mut Vec<u8>) {
    let n = split.len();
    // Differences in place (each byte less the one before it, as it was).
    let mut before = split.first().copied().unwrap_or(0);
    for v in split.iter_mut().skip(1) {
        let now = *v;
        *v = now.wrapping_sub(before).wrapping_add(128);
        before = now;
    }
    out.clear();
    out.reserve(8 + n + n / 127 + 1);
    out.extend_from_slice(&(y as i32).to_le_bytes());
    out.extend_from_slice(&[0; 4]);
    rle_tokens(split, out);
    if out.len() - 8 >= n {
        // Not smaller: the bytes back from their differences, stored as they are.
        let mut sum = split.first().copied().unwrap_or(0);
        for v in split.iter_mut().skip(1) {
            sum = sum.wrapping_add(*v).wrapping_sub(128);
            *v = sum;
        }
        out.truncate(8);
        let (low, high) = split.split_at(n / 2);
        for (&lo, &hi) in low.iter().zip(high) {
            out.extend_from_slice(&[lo, hi]);
        }
    }
    let size = (out.len() - 8) as i32;
    out[4..8].copy_from_slice(&size.to_le_bytes());
}

/// OpenEXR's RLE tokens of `bytes` appended to `out` ([`exr_rle_block`]): every run of three or
/// more equal bytes (up to 128 a token), the bytes between as literal groups of up to 127. The
/// scans go eight bytes at a time.
fn rle_tokens(bytes: &[u8], out: &mut Vec<u8>) {
    fn literals(group: &[u8], out: &mut Vec<u8>) {
        for part in group.chunks(127) {
            out.push((part.len() as i8).wrapping_neg() as u8);
            out.extend_from_slice(part);
        }
    }
    let n = bytes.len();
    let mut pending = 0;
    let mut start = next_triple(bytes, 0);
    while start < n {
        let value = bytes[start];
        let end = run_end(bytes, start + 3, value);
        literals(&bytes[pending..start], out);
        let mut k = start;
        while end - k >= 3 {
            let len = (end - k).min(128);
            out.extend_from_slice(&[(len - 1) as u8, value]);
            k += len;
        }
        // One or two bytes of a run over 128 are left to the next literal group.
        pending = k;
        start = next_triple(bytes, end);
    }
    literals(&bytes[pending..], out);
}

fn word(bytes: &[u8], at: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&bytes[at..at + 8]);
    u64::from_le_bytes(w)
}

const ONES: u64 = 0x0101_0101_0101_0101;
const HIGHS: u64 = 0x8080_8080_8080_8080;

/// The first `k ≥ from` where `bytes[k..k + 3]` are equal, or `bytes.len()`. Eight starts at a
/// time: byte `b` of `(x₀ ⊕ x₁) | (x₁ ⊕ x₂)` (the words at `k`, `k + 1`, `k + 2`) is zero where a
/// triple starts at `k + b`, and the lowest zero byte of a word `v` is the lowest set high bit of
/// `(v − 0x01…01) & ¬v & 0x80…80`.
fn next_triple(bytes: &[u8], from: usize) -> usize {
    let n = bytes.len();
    let mut k = from;
    while k + 10 <= n {
        let (x0, x1, x2) = (word(bytes, k), word(bytes, k + 1), word(bytes, k + 2));
        let v = (x0 ^ x1) | (x1 ^ x2);
        let zero = v.wrapping_sub(ONES) & !v & HIGHS;
        if zero != 0 {
            return k + (zero.trailing_zeros() / 8) as usize;
        }
        k += 8;
    }
    while k + 3 <= n {
        if bytes[k] == bytes[k + 1] && bytes[k + 1] == bytes[k + 2] {
            return k;
        }
        k += 1;
    }
    n
}

/// The first `k ≥ from` where `bytes[k] ≠ value`, or `bytes.len()`; eight at a time.
fn run_end(bytes: &[u8], from: usize, value: u8) -> usize {
    let n = bytes.len();
    let splat = ONES * u64::from(value);
    let mut k = from;
    while k + 8 <= n {
        let x = word(bytes, k) ^ splat;
        if x != 0 {
            return k + (x.trailing_zeros() / 8) as usize;
        }
        k += 8;
    }
    while k < n && bytes[k] == value {
        k += 1;
    }
    k
}

/// The header of [`exr_file`] (OpenEXR file layout: magic, version 2, the required attributes,
/// a zero byte).
fn exr_header(w: u32, h: u32) -> Vec<u8> {
    let mut out: Vec<u8> = Vec::new();
    out.extend(20_000_630i32.to_le_bytes());
    out.extend(2i32.to_le_bytes());
    let mut attribute = |name: &str, kind: &str, value: &[u8]| {
        out.extend(name.as_bytes());
        out.push(0);
        out.extend(kind.as_bytes());
        out.push(0);
        out.extend((value.len() as i32).to_le_bytes());
        out.extend(value);
    };
    let mut channels = Vec::new();
    for name in ["B", "G", "R"] {
        channels.extend(name.as_bytes());
        channels.push(0);
        channels.extend(1i32.to_le_bytes()); // HALF
        channels.extend([0u8; 4]); // pLinear, reserved
        channels.extend(1i32.to_le_bytes()); // x sampling
        channels.extend(1i32.to_le_bytes()); // y sampling
    }
    channels.push(0);
    attribute("channels", "chlist", &channels);
    attribute("compression", "compression", &[1]); // RLE
    let window: Vec<u8> = [0i32, 0, w as i32 - 1, h as i32 - 1]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    attribute("dataWindow", "box2i", &window);
    attribute("displayWindow", "box2i", &window);
    attribute("lineOrder", "lineOrder", &[0]);
    attribute("pixelAspectRatio", "float", &1.0f32.to_le_bytes());
    attribute("screenWindowCenter", "v2f", &[0u8; 8]);
    attribute("screenWindowWidth", "float", &1.0f32.to_le_bytes());
    out.push(0);
    out
}

/// The on-disk form of `lights.ron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LightsFile {
    /// Radius `r₀` of every light (metres), part of the model's equations.
    pub light_radius_m: f64,
    pub lights: Vec<LightRecord>,
    pub ambient: Ambient,
}

/// One light in `lights.ron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LightRecord {
    pub colour: [f64; 3],
    pub position_m: [f64; 3],
    pub axis: [f64; 3],
    pub sharpness: f64,
    pub decay: f64,
    /// A light switched off by the user is kept, but lights nothing; written only when off.
    #[serde(default = "switched_on", skip_serializing_if = "is_on")]
    pub enabled: bool,
}

fn switched_on() -> bool {
    true
}

fn is_on(enabled: &bool) -> bool {
    *enabled
}

impl LightRecord {
    /// The model of this light (whether or not it is on).
    pub fn model(&self) -> SgLight {
        SgLight {
            colour: DVec3::from_array(self.colour),
            position_m: DVec3::from_array(self.position_m),
            axis: DVec3::from_array(self.axis),
            sharpness: self.sharpness,
            decay: self.decay,
        }
    }

    pub fn of(light: &SgLight) -> LightRecord {
        LightRecord {
            colour: light.colour.to_array(),
            position_m: light.position_m.to_array(),
            axis: light.axis.to_array(),
            sharpness: light.sharpness,
            decay: light.decay,
            enabled: true,
        }
    }
}

impl LightsFile {
    pub fn of(lighting: &Lighting) -> LightsFile {
        LightsFile {
            light_radius_m: crate::model::LIGHT_RADIUS_M,
            lights: lighting.lights.iter().map(LightRecord::of).collect(),
            ambient: lighting.ambient.clone(),
        }
    }

    /// The lighting these records make: the lights that are on, and the ambient term.
    pub fn lighting(&self) -> Lighting {
        Lighting {
            lights: self
                .lights
                .iter()
                .filter(|l| l.enabled)
                .map(LightRecord::model)
                .collect(),
            ambient: self.ambient.clone(),
        }
    }

    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .unwrap_or_else(|e| format!("// cannot encode lights: {e}\n"))
    }

    pub fn from_ron(path: &Path, text: &str) -> Result<LightsFile, LightingError> {
        ron::from_str(text).map_err(|e| LightingError::BadLightsFile {
            path: path.to_owned(),
            reason: e.to_string(),
        })
    }
}

pub fn write_text(path: &Path, text: &str) -> Result<(), LightingError> {
    Ok(image_io::write_text(path, text)?)
}

/// Bands of this many rows go to the PNG encoder as they are finished.
const PNG_BAND_ROWS: usize = 32;

/// A PNG of 8-bit RGB rows, `w × h`, encoded as the bands arrive (in order): fast deflate and
/// the Sub filter (a preview rewritten on every fit), into memory.
fn encode_png(w: u32, h: u32, bands: std::sync::mpsc::Receiver<&[u8]>) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::Filter::Sub);
    let fail = |e: png::EncodingError| e.to_string();
    let mut writer = encoder.write_header().map_err(fail)?;
    {
        let mut stream = writer.stream_writer_with_size(1 << 20).map_err(fail)?;
        for band in bands {
            stream.write_all(band).map_err(|e| e.to_string())?;
        }
        stream.finish().map_err(fail)?;
    }
    writer.finish().map_err(fail)?;
    Ok(out)
}

/// Writes `approx.png` and `approx.exr` as [`render_and_measure`] encoded them, at the same
/// time, each atomically. An image that was not rendered (or not encoded) is an error naming the
/// file.
pub fn write_images(png: &Path, exr: &Path, rendered: &Rendered) -> Result<(), LightingError> {
    let png_bytes = match &rendered.png {
        Ok(bytes) if !bytes.is_empty() => bytes,
        Ok(_) => return Err(size_mismatch(png)),
        Err(reason) => {
            return Err(LightingError::Write {
                path: png.to_owned(),
                reason: reason.clone(),
            });
        }
    };
    if rendered.exr.is_empty() {
        return Err(size_mismatch(exr));
    }
    let write = |path: &Path, pieces: &[&[u8]]| {
        image_io::write_atomically(path, |tmp| {
            let mut file = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
            let mut out = std::io::BufWriter::with_capacity(1 << 20, &mut file);
            for piece in pieces {
                out.write_all(piece).map_err(|e| e.to_string())?;
            }
            out.flush().map_err(|e| e.to_string())
        })
    };
    let exr_pieces: Vec<&[u8]> = rendered.exr.iter().map(Vec::as_slice).collect();
    let (a, b) = rayon::join(|| write(png, &[png_bytes]), || write(exr, &exr_pieces));
    a?;
    b?;
    Ok(())
}

fn size_mismatch(path: &Path) -> LightingError {
    LightingError::Write {
        path: path.to_owned(),
        reason: "image size and pixel count differ".into(),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)] // a test fails by panicking
mod tests {
    use super::*;
    use pano::Plane;

    #[test]
    fn ssim_of_identical_images_is_one_and_of_different_less() {
        let w = 32;
        let h = 16;
        let a: Vec<f64> = (0..w * h)
            .map(|i| ((i * 7919) % 97) as f64 / 97.0)
            .collect();
        assert!((ssim(&a, &a, w, h) - 1.0).abs() < 1e-12);
        let b: Vec<f64> = a.iter().map(|v| 1.0 - v).collect();
        assert!(ssim(&a, &b, w, h) < 0.5);
        assert!(ssim(&a[..4], &a[..4], 2, 2).is_finite());
    }

    fn lighting() -> Lighting {
        let mut sh = [[0.0; 3]; 9];
        for (b, c) in sh.iter_mut().enumerate() {
            *c = [0.4 - 0.04 * b as f64, 0.3, 0.2 + 0.01 * b as f64];
        }
        Lighting {
            lights: vec![
                SgLight {
                    colour: DVec3::new(2.0, 1.8, 1.5),
                    position_m: DVec3::new(0.5, 1.2, -0.8),
                    axis: DVec3::NEG_Y,
                    sharpness: 2.0,
                    decay: 2.0,
                },
                SgLight {
                    colour: DVec3::new(0.3, 0.4, 0.6),
                    position_m: DVec3::new(-1.0, 0.2, 0.9),
                    axis: DVec3::X,
                    sharpness: 0.0,
                    decay: 1.5,
                },
            ],
            ambient: Ambient::Sh2(sh),
        }
    }

    /// The one pass against the f64 model: the PNG it encodes is the 8-bit f64 rendering (a code
    /// off at most, and rarely), the EXR it lays out reads back with the `exr` crate as the
    /// half-float f64 rendering, and its RMSE and SSIM are those of the f64 rendering.
    #[test]
    fn the_pass_matches_the_f64_model_and_its_files_read_back() {
        let bundle = pano::fixtures::BoxRoom::default().render(128);
        let lighting = lighting();
        let rendered = render_and_measure(&bundle, &[&lighting], Some(0));
        let (w, h, exact) = render_linear(&bundle, &lighting);
        assert_eq!((rendered.width, rendered.height), (w, h));

        let png = image::load_from_memory(rendered.png.as_ref().unwrap())
            .unwrap()
            .to_rgb8();
        assert_eq!(png.dimensions(), (w, h));
        let mut off = 0;
        for (p, e) in png.pixels().zip(&exact) {
            for a in 0..3 {
                let code = srgb8(f64::from(e[a]));
                assert!(p[a].abs_diff(code) <= 1, "{} vs {code}", p[a]);
                off += usize::from(p[a] != code);
            }
        }
        assert!(off * 1000 < exact.len() * 3, "{off} codes off by one");

        let channels = read_halves(rendered.exr.concat());
        let names: Vec<&str> = channels.iter().map(|(name, _)| name.as_str()).collect();
        assert_eq!(names, ["B", "G", "R"]);
        for ((_, values), a) in channels.iter().zip([2, 1, 0]) {
            for (v, e) in values.iter().zip(&exact) {
                let (v, e) = (v.to_f32(), e[a]);
                assert!((v - e).abs() <= 1e-3 * e.abs() + 1e-6, "{v} vs {e}");
            }
        }

        // The measures from the f64 rendering, every pixel (128 wide: the grid is every pixel).
        let empty = bundle.empty.as_ref().unwrap();
        let labels = bundle.semantic.as_ref().unwrap();
        let eq = Equirect::new(w, h).unwrap();
        let (mut sum, mut count) = (0.0, 0usize);
        let (mut model, mut target) = (Vec::new(), Vec::new());
        for y in 0..h {
            for x in 0..w {
                let t = empty.get(x, y).map(|c| f64::from(c) / 255.0);
                let e = exact[(y * w + x) as usize]
                    .map(|c| crate::model::srgb_encode(f64::from(c).clamp(0.0, 1.0)).0);
                let label = labels.get(x, y);
                if surface(&bundle, &eq, x, y).is_some()
                    && label != nyu40::WINDOW
                    && label != nyu40::LAMP
                {
                    sum += (0..3).map(|a| (e[a] - t[a]).powi(2)).sum::<f64>();
                    count += 1;
                }
                let luma = |c: [f64; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
                model.push(luma(e));
                target.push(luma(t));
            }
        }
        let rmse = (sum / (3 * count) as f64).sqrt();
        let m = rendered.metrics[0];
        assert!(
            (m.rmse - rmse).abs() < 1e-5 * rmse.max(1e-3),
            "{} vs {rmse}",
            m.rmse
        );
        let ssim = ssim(&model, &target, w as usize, h as usize);
        assert!((m.ssim - ssim).abs() < 1e-4, "{} vs {ssim}", m.ssim);
        // Measuring without rendering the images gives the same numbers.
        assert_eq!(evaluate(&bundle, &lighting), m);
    }

    /// The channels of an OpenEXR file read by the `exr` crate: name and half samples each.
    fn read_halves(file: Vec<u8>) -> Vec<(String, Vec<exr::prelude::f16>)> {
        use exr::prelude::{ReadChannels as _, ReadLayers as _};
        let image = exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_buffered(std::io::Cursor::new(file))
            .unwrap();
        let channels = image.layer_data.channel_data.list;
        channels
            .into_iter()
            .map(|c| match c.sample_data {
                exr::prelude::FlatSamples::F16(values) => (c.name.to_string(), values),
                _ => panic!("{} is not half", c.name),
            })
            .collect()
    }

    /// OpenEXR's RLE tokens decoded (a count `c ≥ 0`: the next byte `c + 1` times; `c < 0`: the
    /// next `−c` bytes), with the limits every reader keeps checked.
    fn unpack_rle(tokens: &[u8]) -> Vec<u8> {
        let (mut out, mut at) = (Vec::new(), 0);
        while at < tokens.len() {
            let count = tokens[at] as i8;
            if count < 0 {
                let n = usize::from(count.unsigned_abs());
                assert!(n <= 127, "a literal group of {n}");
                out.extend_from_slice(&tokens[at + 1..at + 1 + n]);
                at += 1 + n;
            } else {
                assert!(count >= 2, "a run of {} bytes", count + 1);
                out.extend(std::iter::repeat_n(tokens[at + 1], count as usize + 1));
                at += 2;
            }
        }
        out
    }

    #[test]
    fn rle_tokens_round_trip_at_every_boundary() {
        let mut cases: Vec<Vec<u8>> = vec![vec![], vec![7], vec![7, 7], vec![7, 7, 7]];
        for n in [127, 128, 129, 130, 131, 255, 256, 257, 1000] {
            cases.push(vec![9; n]);
            cases.push((0..n).map(|i| (i * 37 % 251) as u8).collect());
            // Pairs never make a run; a third equal byte every so often does.
            cases.push((0..n).map(|i| (i / 2) as u8).collect());
            cases.push((0..n).map(|i| (i / 3) as u8).collect());
            let mut mixed = vec![1u8; n];
            mixed.extend((0..n).map(|i| i as u8));
            mixed.extend(vec![2u8; n + 1]);
            cases.push(mixed);
        }
        for bytes in &cases {
            let mut tokens = Vec::new();
            rle_tokens(bytes, &mut tokens);
            assert_eq!(&unpack_rle(&tokens), bytes, "{bytes:?}");
        }
        // A constant kilobyte is eight run tokens; distinct bytes cost one count per 127.
        let mut tokens = Vec::new();
        rle_tokens(&[5; 1024], &mut tokens);
        assert_eq!(tokens.len(), 16);
        tokens.clear();
        rle_tokens(&cases[5], &mut tokens);
        assert_eq!(tokens.len(), 127 + 1);
    }

    /// The blocks of [`exr_file`] read back with the `exr` crate, bit for bit, whatever a row
    /// holds: one value (runs past 128), noise (stored as it is, RLE being no smaller), a ramp, and
    /// stretches of noise between runs.
    #[test]
    fn rle_exr_files_read_back_bit_for_bit() {
        let (w, h) = (300usize, 4usize);
        let mut state = 0x2545_f491_u32;
        let mut noise = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            (state % 0x7BFF) as u16
        };
        // planes[y][plane][x]: B, G, R halves.
        let planes: Vec<[Vec<u16>; 3]> = (0..h)
            .map(|y| {
                std::array::from_fn(|plane| {
                    (0..w)
                        .map(|x| match y {
                            0 => 0x3C00 + plane as u16,
                            1 => noise(),
                            2 => 0x3000 + x as u16,
                            _ if (x / 150) % 2 == plane % 2 => 0x3555,
                            _ => noise(),
                        })
                        .collect()
                })
            })
            .collect();
        let blocks: Vec<Vec<u8>> = planes
            .iter()
            .enumerate()
            .map(|(y, row)| {
                let mut split = vec![0u8; 6 * w];
                let (low, high) = split.split_at_mut(3 * w);
                for (plane, values) in row.iter().enumerate() {
                    for (x, v) in values.iter().enumerate() {
                        [low[plane * w + x], high[plane * w + x]] = v.to_le_bytes();
                    }
                }
                let mut block = Vec::new();
                exr_rle_block(y, &mut split, &mut block);
                block
            })
            .collect();
        let data = |y: usize| blocks[y].len() - 8;
        assert!(data(0) < 64, "a constant row takes {} bytes", data(0));
        assert_eq!(data(1), 6 * w, "noise is stored as it is");
        assert!(data(2) < 100, "a ramp takes {} bytes", data(2));
        assert!(data(3) < 6 * w);

        let channels = read_halves(exr_file(w as u32, h as u32, blocks).concat());
        for (plane, (name, values)) in channels.iter().enumerate() {
            for (i, v) in values.iter().enumerate() {
                let (y, x) = (i / w, i % w);
                assert_eq!(v.to_bits(), planes[y][plane][x], "{name} at ({x}, {y})");
            }
        }
    }

    /// A bundle wider than the metric grid is measured on every `f`-th pixel of every `f`-th row.
    #[test]
    fn wide_bundles_are_measured_on_the_grid() {
        let big = pano::fixtures::BoxRoom::default().render(2 * METRIC_WIDTH);
        let lighting = lighting();
        let on_grid = evaluate(&big, &lighting);
        // The same pixels as a bundle of their own.
        fn every_other<T: Copy>(p: &Option<Plane<T>>) -> Option<Plane<T>> {
            p.as_ref()
                .map(|p| Plane::from_fn(p.width() / 2, p.height() / 2, |x, y| p.get(2 * x, 2 * y)))
        }
        let small = Bundle {
            empty: every_other(&big.empty),
            albedo: every_other(&big.albedo),
            depth_m: every_other(&big.depth_m),
            normal: every_other(&big.normal),
            semantic: every_other(&big.semantic),
            ..Bundle::default()
        };
        // Pixel (2x, 2y) of the big image and pixel (x, y) of the small one look along slightly
        // different rays (pixel centres), so the two agree closely but not exactly.
        let direct = evaluate(&small, &lighting);
        assert!(
            (on_grid.rmse - direct.rmse).abs() < 0.02 * direct.rmse,
            "{on_grid:?} {direct:?}"
        );
        assert!(
            (on_grid.ssim - direct.ssim).abs() < 0.02,
            "{on_grid:?} {direct:?}"
        );
    }

    #[test]
    fn lights_file_round_trips() {
        let lighting = Lighting {
            lights: vec![SgLight {
                colour: DVec3::new(1.0, 0.5, 0.25),
                position_m: DVec3::new(0.1, 1.0, -2.0),
                axis: DVec3::NEG_Y,
                sharpness: 3.0,
                decay: 2.0,
            }],
            ambient: Ambient::Constant([0.1, 0.2, 0.3]),
        };
        let file = LightsFile::of(&lighting);
        let back = LightsFile::from_ron(Path::new("x"), &file.to_ron()).unwrap();
        assert_eq!(back.lighting(), lighting);
        assert!(!file.to_ron().contains("enabled"), "on is the default");
        assert!(LightsFile::from_ron(Path::new("bad.ron"), "(nonsense").is_err());
    }

    #[test]
    fn a_light_switched_off_is_kept_but_lights_nothing() {
        let mut file = LightsFile::of(&Lighting {
            lights: vec![SgLight {
                colour: DVec3::ONE,
                position_m: DVec3::Y,
                axis: DVec3::ZERO,
                sharpness: 0.0,
                decay: 2.0,
            }],
            ambient: Ambient::Constant([0.1; 3]),
        });
        file.lights[0].enabled = false;
        let text = file.to_ron();
        assert!(text.contains("enabled: false"), "{text}");
        let back = LightsFile::from_ron(Path::new("x"), &text).unwrap();
        assert_eq!(back, file);
        assert!(back.lighting().lights.is_empty());
    }
}

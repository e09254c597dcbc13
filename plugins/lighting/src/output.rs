//! Rendering the fitted model over a panorama, the quality measures, and the images `fit-lights`
//! writes: `approx.png` and `approx.exr` (its OpenEXR writer in `openexr`, the SSIM in `ssim`;
//! `lights.ron` is [`crate::LightsFile`]).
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

#![allow(
    clippy::needless_range_loop,
    reason = "the per-chunk loops index their lanes across several arrays, the form the compiler vectorises"
)]

use std::io::Write as _;
use std::path::Path;

use glam::DVec3;
use pano::image_io;
use pano::{Bundle, Equirect, nyu40};
use rayon::prelude::*;
use serde::Serialize;

use crate::LightingError;
use crate::model::Lighting;
use crate::render::{self, CHUNK, RenderLighting, Scratch, Surfaces};
use pano::colour::{linear_from_srgb8, linear_rgb_from_srgb8, srgb8_from_linear};

mod openexr;
mod ssim;

use openexr::{exr_file, exr_rle_block};
pub use ssim::{ssim, ssim_many};

/// The widest metric grid (module docs).
pub const METRIC_WIDTH: u32 = 1024;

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
            #[allow(clippy::manual_clamp, reason = "max/min, not clamp: NaN becomes 0")]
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
    /// table, then one block a row (`exr_file`); empty when no image was asked for.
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
mod tests {
    use super::*;
    use crate::model::{Ambient, SgLight};
    use openexr::tests::read_halves;
    use pano::Plane;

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

    /// The hand-written RLE writer against the `exr` crate's, on the model rendered at 4096×2048
    /// (the box room fixture, this module's lighting): the same half planes written to a file by
    /// each, median of 5 runs, with the file's size. A measurement, not a check; with the exr
    /// crate's parallel compression (its `rayon` feature, off in the workspace):
    ///
    /// ```sh
    /// cargo test --release -p lighting --features exr/rayon --lib exr_writers -- --ignored --nocapture
    /// ```
    #[test]
    #[ignore = "a measurement: run with --ignored --nocapture"]
    fn exr_writers_at_4096x2048() {
        use exr::prelude::*;
        use std::io::Write as _;
        use std::time::Instant;
        let (w, h) = (4096usize, 2048usize);
        let bundle = pano::fixtures::BoxRoom::default().render(w as u32);
        let rendered = render_and_measure(&bundle, &[&lighting()], Some(0));
        let channels = read_halves(rendered.exr.concat());
        let planes: Vec<Vec<f16>> = channels.into_iter().map(|(_, v)| v).collect();
        let dir = std::env::temp_dir().join(format!("vispi-exr-bench-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("approx.exr");
        let median = |run: &dyn Fn()| {
            let mut times: Vec<f64> = (0..5)
                .map(|_| {
                    let start = Instant::now();
                    run();
                    start.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            times.sort_by(f64::total_cmp);
            (times[2], std::fs::metadata(&path).unwrap().len())
        };
        let hand = || {
            let blocks: Vec<Vec<u8>> = (0..h)
                .into_par_iter()
                .map(|y| {
                    let mut split = vec![0u8; 6 * w];
                    let (low, high) = split.split_at_mut(3 * w);
                    for (p, plane) in planes.iter().enumerate() {
                        for x in 0..w {
                            [low[p * w + x], high[p * w + x]] = plane[y * w + x].to_le_bytes();
                        }
                    }
                    let mut block = Vec::new();
                    exr_rle_block(y, &mut split, &mut block);
                    block
                })
                .collect();
            let mut out = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
            for piece in exr_file(w as u32, h as u32, blocks) {
                out.write_all(&piece).unwrap();
            }
            out.flush().unwrap();
        };
        let image = |compression| {
            let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = ["B", "G", "R"]
                .iter()
                .zip(&planes)
                .map(|(name, plane)| AnyChannel::new(*name, FlatSamples::F16(plane.clone())))
                .collect();
            let encoding = Encoding {
                compression,
                blocks: Blocks::ScanLines,
                line_order: LineOrder::Increasing,
            };
            Image::from_layer(Layer::new(
                (w, h),
                LayerAttributes::default(),
                encoding,
                AnyChannels::sort(list),
            ))
        };
        println!("| writer | median ms | file MB |");
        println!("|---|---|---|");
        let row = |label: &str, (ms, bytes): (f64, u64)| {
            println!("| {label} | {ms:.0} | {:.1} |", bytes as f64 / 1e6);
        };
        row("VISPI's RLE writer (rows in parallel)", median(&hand));
        let rle = image(Compression::RLE);
        row(
            "exr crate, RLE, write()",
            median(&|| rle.write().to_file(&path).unwrap()),
        );
        row(
            "exr crate, RLE, write().non_parallel()",
            median(&|| rle.write().non_parallel().to_file(&path).unwrap()),
        );
        let zip = image(Compression::ZIP16);
        row(
            "exr crate, ZIP16, write()",
            median(&|| zip.write().to_file(&path).unwrap()),
        );
        // Both files hold the same halves.
        rle.write().to_file(&path).unwrap();
        let back = read_halves(std::fs::read(&path).unwrap());
        assert!(back.iter().zip(&planes).all(|((_, a), b)| a == b));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

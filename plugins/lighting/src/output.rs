//! Rendering the fitted model over a panorama, the quality measures, and the files `fit-lights`
//! writes: `lights.ron`, `approx.png`, `approx.exr`, `fit-report.json`.
//!
//! **RMSE** is over the *reflecting* pixels (known depth and normal, not a window or lamp), in
//! sRGB [0, 1], model clamped to [0, 1] like the 8-bit image it becomes. **SSIM** (Wang et al.
//! 2004, C₁ = (0.01)², C₂ = (0.03)², 7×7 box windows) is of the Rec. 709 luma of the sRGB
//! images, over the whole panorama; pixels without geometry render black. Both are measured on
//! the pixel grid with stride `⌈W / METRIC_WIDTH⌉`, so their cost does not grow with the image.

use std::path::Path;

use glam::DVec3;
use pano::image_io::{self, Compression};
use pano::{Bundle, Equirect, Plane, nyu40};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::LightingError;
use crate::model::{Ambient, Lighting, SgLight, srgb_encode};
use pano::colour::{linear_rgb_from_srgb8, srgb8_from_linear};

/// The widest grid the metrics are measured on.
pub const METRIC_WIDTH: u32 = 256;
const SSIM_RADIUS: usize = 3;
const SSIM_C1: f64 = 0.01 * 0.01;
const SSIM_C2: f64 = 0.03 * 0.03;

/// Quality of a model against the bundle's `empty.png`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Metrics {
    pub rmse: f64,
    pub ssim: f64,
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

/// Linear radiance of the model at every pixel (row-major RGB), 0 where geometry is unknown.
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

/// SSIM of two equally sized luma images with 7×7 box windows (windows fully inside).
pub fn ssim(a: &[f64], b: &[f64], w: usize, h: usize) -> f64 {
    let side = 2 * SSIM_RADIUS + 1;
    if w < side || h < side || a.len() != w * h || b.len() != w * h {
        // Too small for one window: compare the whole images as one window.
        return ssim_window(a.iter().copied().zip(b.iter().copied()));
    }
    // Summed-area tables of a, b, a², b², ab.
    let stride = w + 1;
    let mut sat = vec![[0.0f64; 5]; stride * (h + 1)];
    for y in 0..h {
        let mut row = [0.0f64; 5];
        for x in 0..w {
            let (p, q) = (a[y * w + x], b[y * w + x]);
            for (r, v) in row.iter_mut().zip([p, q, p * p, q * q, p * q]) {
                *r += v;
            }
            let above = sat[y * stride + x + 1];
            sat[(y + 1) * stride + x + 1] = std::array::from_fn(|i| above[i] + row[i]);
        }
    }
    let count = (side * side) as f64;
    let mut total = 0.0;
    let mut windows = 0usize;
    for y in 0..=h - side {
        for x in 0..=w - side {
            let at = |yy: usize, xx: usize| sat[yy * stride + xx];
            let (s11, s12, s21, s22) = (
                at(y, x),
                at(y, x + side),
                at(y + side, x),
                at(y + side, x + side),
            );
            let m: [f64; 5] = std::array::from_fn(|i| (s22[i] - s12[i] - s21[i] + s11[i]) / count);
            total += ssim_of_moments(m);
            windows += 1;
        }
    }
    total / windows as f64
}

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

fn luma(c: DVec3) -> f64 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// RMSE and SSIM of `lighting` against the bundle's `empty` (module docs).
pub fn evaluate(bundle: &Bundle, lighting: &Lighting) -> Metrics {
    let (Some(empty), Some((w, h))) = (bundle.empty.as_ref(), bundle.size()) else {
        return Metrics {
            rmse: f64::NAN,
            ssim: f64::NAN,
        };
    };
    let Some(eq) = Equirect::new(w, h) else {
        return Metrics {
            rmse: f64::NAN,
            ssim: f64::NAN,
        };
    };
    let step = w.div_ceil(METRIC_WIDTH).max(1);
    let (gw, gh) = (w.div_ceil(step), h.div_ceil(step));
    let rows: Vec<Vec<(f64, f64, Option<f64>)>> = (0..gh)
        .into_par_iter()
        .map(|gy| {
            (0..gw)
                .map(|gx| {
                    let (x, y) = (gx * step, gy * step);
                    let t = empty.get(x, y);
                    let target =
                        DVec3::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2])) / 255.0;
                    let (model, err) = match surface(bundle, &eq, x, y) {
                        Some((p, n, albedo)) => {
                            let rad = lighting.radiance(p, n, albedo);
                            let enc = DVec3::from_array(rad.to_array().map(|c| {
                                srgb_encode(if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) }).0
                            }));
                            let label = bundle.semantic.as_ref().map_or(0, |s| s.get(x, y));
                            let reflecting = label != nyu40::WINDOW && label != nyu40::LAMP;
                            (enc, reflecting.then(|| (enc - target).length_squared()))
                        }
                        None => (DVec3::ZERO, None),
                    };
                    (luma(model), luma(target), err)
                })
                .collect()
        })
        .collect();
    let cells: Vec<&(f64, f64, Option<f64>)> = rows.iter().flatten().collect();
    let (sum, count) = cells
        .iter()
        .filter_map(|c| c.2)
        .fold((0.0, 0usize), |(s, n), e| (s + e, n + 1));
    let model: Vec<f64> = cells.iter().map(|c| c.0).collect();
    let target: Vec<f64> = cells.iter().map(|c| c.1).collect();
    Metrics {
        rmse: if count > 0 {
            (sum / (3 * count) as f64).sqrt()
        } else {
            f64::NAN
        },
        ssim: ssim(&model, &target, gw as usize, gh as usize),
    }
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
}

impl LightsFile {
    pub fn of(lighting: &Lighting) -> LightsFile {
        LightsFile {
            light_radius_m: crate::model::LIGHT_RADIUS_M,
            lights: lighting
                .lights
                .iter()
                .map(|l| LightRecord {
                    colour: l.colour.to_array(),
                    position_m: l.position_m.to_array(),
                    axis: l.axis.to_array(),
                    sharpness: l.sharpness,
                    decay: l.decay,
                })
                .collect(),
            ambient: lighting.ambient.clone(),
        }
    }

    pub fn lighting(&self) -> Lighting {
        Lighting {
            lights: self
                .lights
                .iter()
                .map(|l| SgLight {
                    colour: DVec3::from_array(l.colour),
                    position_m: DVec3::from_array(l.position_m),
                    axis: DVec3::from_array(l.axis),
                    sharpness: l.sharpness,
                    decay: l.decay,
                })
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

/// 8-bit sRGB PNG of linear RGB pixels, fast compression (a preview rewritten on every fit).
pub fn write_png(path: &Path, w: u32, h: u32, linear: &[[f32; 3]]) -> Result<(), LightingError> {
    let encoded: Vec<[u8; 3]> = linear
        .par_iter()
        .map(|p| p.map(|c| srgb8(f64::from(c))))
        .collect();
    let plane = Plane::from_vec(w, h, encoded).ok_or_else(|| size_mismatch(path))?;
    Ok(image_io::write_rgb8_png(path, &plane, Compression::Fast)?)
}

/// Linear float32 `R,G,B` OpenEXR, fast compression.
pub fn write_exr(path: &Path, w: u32, h: u32, linear: &[[f32; 3]]) -> Result<(), LightingError> {
    let channel = |i: usize| {
        Plane::from_vec(w, h, linear.iter().map(|p| p[i]).collect())
            .ok_or_else(|| size_mismatch(path))
    };
    let (r, g, b) = (channel(0)?, channel(1)?, channel(2)?);
    Ok(image_io::write_exr(
        path,
        &[("R", &r), ("G", &g), ("B", &b)],
        Compression::Fast,
    )?)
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
        assert!(LightsFile::from_ron(Path::new("bad.ron"), "(nonsense").is_err());
    }
}

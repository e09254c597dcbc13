//! What a bundle holds, for `vispi bundle check`: its size, which files are there, how many pixels
//! of each signal are unknown, the depth range and the label histogram. Fractions "of the sphere"
//! weight each pixel by its solid angle, so the over-sampled poles do not dominate them.

use std::fmt;
use std::path::PathBuf;

use serde::Serialize;

use crate::bundle::{Bundle, BundleDir, LIGHTS_FILE, Signal, depth_is_known, normal_is_known};
use crate::equirect::Equirect;
use crate::error::PanoError;
use crate::nyu40;
use crate::plane::Plane;

#[derive(Clone, Debug, Serialize)]
pub struct BundleReport {
    pub path: PathBuf,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub files: Vec<FileEntry>,
    pub missing: Vec<&'static str>,
    pub has_lights: bool,
    pub depth: Option<DepthStats>,
    pub normal: Option<NormalStats>,
    pub colour: Vec<ColourStats>,
    pub shading: Option<ShadingStats>,
    pub labels: Vec<LabelCount>,
    pub clutter_sphere_fraction: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct FileEntry {
    pub name: String,
    pub bytes: u64,
}

/// Unknown depth, by kind, and the range of the known values (metres).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct DepthStats {
    pub known: u64,
    pub nan: u64,
    pub infinite: u64,
    pub zero: u64,
    pub negative: u64,
    pub min_m: Option<f32>,
    pub median_m: Option<f32>,
    pub max_m: Option<f32>,
}

impl DepthStats {
    pub fn unknown(&self) -> u64 {
        self.nan + self.infinite + self.zero + self.negative
    }
}

#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct NormalStats {
    pub unknown: u64,
    /// Known normals whose length is off 1 by more than 1 %.
    pub not_unit: u64,
}

#[derive(Clone, Debug, Serialize)]
pub struct ColourStats {
    pub file: String,
    /// Mean of the 8-bit sRGB values, per channel.
    pub mean_srgb: [f64; 3],
    /// Pixels with any channel at 255.
    pub saturated: u64,
    /// Pixels with all channels at 0.
    pub black: u64,
}

#[derive(Clone, Debug, Serialize)]
pub struct ShadingStats {
    pub non_finite: u64,
    pub min: f32,
    pub max: f32,
}

#[derive(Clone, Debug, Serialize)]
pub struct LabelCount {
    pub id: u8,
    pub name: &'static str,
    pub pixels: u64,
    pub sphere_fraction: f64,
}

impl BundleReport {
    /// Reads every signal of the bundle at `dir` and summarises it. Fails on the first file that
    /// cannot be read, when files disagree in size, and when the folder holds no signal file at all.
    pub fn of(dir: &BundleDir) -> Result<BundleReport, PanoError> {
        if Signal::ALL.iter().all(|&s| dir.find(s).is_none()) {
            let names: Vec<&str> = Signal::ALL.iter().map(|s| s.file_name()).collect();
            return Err(PanoError::EmptyBundle {
                path: dir.root().to_path_buf(),
                expected: names.join(", "),
            });
        }
        let bundle = Bundle::load_all(dir)?;
        let mut files = Vec::new();
        let mut missing = Vec::new();
        for signal in Signal::ALL {
            match dir.find(signal) {
                Some(path) => files.push(FileEntry {
                    name: path
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    bytes: std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0),
                }),
                None => missing.push(signal.file_name()),
            }
        }
        let size = bundle.size();
        let equirect = size.and_then(|(w, h)| Equirect::new(w, h));
        let mut colour = Vec::new();
        for (signal, plane) in [
            (Signal::Rgb, &bundle.rgb),
            (Signal::Empty, &bundle.empty),
            (Signal::Albedo, &bundle.albedo),
        ] {
            if let (Some(plane), Some(path)) = (plane, dir.find(signal)) {
                colour.push(colour_stats(file_name(&path), plane));
            }
        }
        let (labels, clutter) = match equirect {
            Some(eq) => (
                bundle
                    .semantic
                    .as_ref()
                    .map(|s| label_histogram(&eq, s))
                    .unwrap_or_default(),
                bundle.mask.as_ref().map(|m| clutter_fraction(&eq, m)),
            ),
            None => (Vec::new(), None),
        };
        Ok(BundleReport {
            path: dir.root().to_owned(),
            width: size.map(|s| s.0),
            height: size.map(|s| s.1),
            files,
            missing,
            has_lights: dir.root().join(LIGHTS_FILE).is_file(),
            depth: bundle.depth_m.as_ref().map(depth_stats),
            normal: bundle.normal.as_ref().map(normal_stats),
            colour,
            shading: bundle.shading.as_ref().map(shading_stats),
            labels,
            clutter_sphere_fraction: clutter,
        })
    }
}

fn file_name(path: &std::path::Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

pub fn depth_stats(depth_m: &Plane<f32>) -> DepthStats {
    let mut stats = DepthStats::default();
    let mut known = Vec::new();
    for &d in depth_m.data() {
        if depth_is_known(d) {
            known.push(d);
        } else if d.is_nan() {
            stats.nan += 1;
        } else if d.is_infinite() {
            stats.infinite += 1;
        } else if d == 0.0 {
            stats.zero += 1;
        } else {
            stats.negative += 1;
        }
    }
    stats.known = known.len() as u64;
    if !known.is_empty() {
        let mid = known.len() / 2;
        let (_, median, _) = known.select_nth_unstable_by(mid, f32::total_cmp);
        stats.median_m = Some(*median);
        stats.min_m = known.iter().copied().min_by(f32::total_cmp);
        stats.max_m = known.iter().copied().max_by(f32::total_cmp);
    }
    stats
}

pub fn normal_stats(normal: &Plane<glam::Vec3>) -> NormalStats {
    let mut stats = NormalStats::default();
    for &n in normal.data() {
        if !normal_is_known(n) {
            stats.unknown += 1;
        } else if (n.length() - 1.0).abs() > 0.01 {
            stats.not_unit += 1;
        }
    }
    stats
}

fn colour_stats(file: String, plane: &Plane<[u8; 3]>) -> ColourStats {
    let mut sum = [0u64; 3];
    let (mut saturated, mut black) = (0, 0);
    for p in plane.data() {
        for c in 0..3 {
            sum[c] += u64::from(p[c]);
        }
        saturated += u64::from(p.contains(&255));
        black += u64::from(*p == [0, 0, 0]);
    }
    let n = plane.data().len().max(1) as f64;
    ColourStats {
        file,
        mean_srgb: sum.map(|s| s as f64 / n),
        saturated,
        black,
    }
}

fn shading_stats(plane: &Plane<glam::Vec3>) -> ShadingStats {
    let mut stats = ShadingStats {
        non_finite: 0,
        min: f32::INFINITY,
        max: f32::NEG_INFINITY,
    };
    for v in plane.data() {
        if v.is_finite() {
            stats.min = stats.min.min(v.min_element());
            stats.max = stats.max.max(v.max_element());
        } else {
            stats.non_finite += 1;
        }
    }
    stats
}

/// Pixel counts and sphere fractions of each label present, most frequent first.
pub fn label_histogram(equirect: &Equirect, labels: &Plane<u8>) -> Vec<LabelCount> {
    let mut pixels = [0u64; 256];
    let mut area = [0f64; 256];
    for y in 0..labels.height() {
        let omega = equirect.pixel_solid_angle(y);
        for x in 0..labels.width() {
            let id = usize::from(labels.get(x, y));
            pixels[id] += 1;
            area[id] += omega;
        }
    }
    let mut counts: Vec<LabelCount> = (0..=255u8)
        .filter(|&id| pixels[usize::from(id)] > 0)
        .map(|id| LabelCount {
            id,
            name: nyu40::name(id).unwrap_or("not an NYU40 id"),
            pixels: pixels[usize::from(id)],
            sphere_fraction: area[usize::from(id)] / (4.0 * std::f64::consts::PI),
        })
        .collect();
    counts.sort_by(|a, b| b.pixels.cmp(&a.pixels).then(a.id.cmp(&b.id)));
    counts
}

/// The fraction of the sphere whose clutter probability is at least ½ (mask ≥ 128).
pub fn clutter_fraction(equirect: &Equirect, mask: &Plane<u8>) -> f64 {
    let mut area = 0.0;
    for y in 0..mask.height() {
        let omega = equirect.pixel_solid_angle(y);
        let row = (0..mask.width()).filter(|&x| mask.get(x, y) >= 128).count();
        area += omega * row as f64;
    }
    area / (4.0 * std::f64::consts::PI)
}

impl fmt::Display for BundleReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "bundle {}", self.path.display())?;
        match (self.width, self.height) {
            (Some(w), Some(h)) => writeln!(f, "size    {w}×{h} (2:1 equirectangular)")?,
            _ => writeln!(f, "size    - (no image files)")?,
        }
        writeln!(f, "files")?;
        for file in &self.files {
            writeln!(f, "  {:<14} {:>12} bytes", file.name, file.bytes)?;
        }
        if self.has_lights {
            writeln!(f, "  {LIGHTS_FILE}")?;
        }
        if !self.missing.is_empty() {
            writeln!(f, "absent  {}", self.missing.join(", "))?;
        }
        if let Some(d) = &self.depth {
            writeln!(
                f,
                "depth   {} known, {} unknown (NaN {}, inf {}, zero {}, negative {})",
                d.known,
                d.unknown(),
                d.nan,
                d.infinite,
                d.zero,
                d.negative
            )?;
            if let (Some(min), Some(median), Some(max)) = (d.min_m, d.median_m, d.max_m) {
                writeln!(f, "        range {min:.3}–{max:.3} m, median {median:.3} m")?;
            }
        }
        if let Some(n) = &self.normal {
            writeln!(
                f,
                "normal  {} unknown, {} not unit length",
                n.unknown, n.not_unit
            )?;
        }
        for c in &self.colour {
            writeln!(
                f,
                "{:<14} mean sRGB ({:.1}, {:.1}, {:.1}), {} saturated, {} black",
                c.file, c.mean_srgb[0], c.mean_srgb[1], c.mean_srgb[2], c.saturated, c.black
            )?;
        }
        if let Some(s) = &self.shading {
            writeln!(
                f,
                "shading range {:.4}–{:.4}, {} non-finite",
                s.min, s.max, s.non_finite
            )?;
        }
        if !self.labels.is_empty() {
            writeln!(f, "labels  id  name            pixels     sphere")?;
            for l in &self.labels {
                writeln!(
                    f,
                    "        {:>2}  {:<14} {:>9}  {:>6.2} %",
                    l.id,
                    l.name,
                    l.pixels,
                    100.0 * l.sphere_fraction
                )?;
            }
        }
        if let Some(c) = self.clutter_sphere_fraction {
            writeln!(f, "clutter {:.2} % of the sphere (mask ≥ 128)", 100.0 * c)?;
        }
        Ok(())
    }
}

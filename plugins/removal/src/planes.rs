//! Removal on the room's planes: every masked pixel of the panorama belongs to the floor, the
//! ceiling or a wall of the layout, so the room behind an object is synthesised where its
//! texture is regular, on the plane itself.
//!
//! Each plane's visible part is rectified into a metric texture: the floor and the ceiling seen
//! from straight above or below, the walls face-on and side by side in one strip (row = height
//! above the floor, column = metres along the wall, left to right as seen from inside), so a
//! texture has the same scale and direction wherever the camera saw it. A texel is *known* where
//! its ray from the camera meets this plane first and no masked pixel takes part in its
//! bilinear sample, a *hole* where a masked pixel does, and *void* elsewhere (hidden behind a
//! corner, outside the plane, or an opening). The texel size is the photo's own resolution over
//! the masked part (the square root of the mean area a masked pixel covers on the plane), so the
//! fill has about one texel per masked pixel; the canvas covers the holes with a margin of
//! sources around them. Holes are filled ([`crate::fill`]; on the walls' strip, sources stay
//! near the target's height, so the skirting line continues) and every masked pixel samples its
//! plane's filled texture back, at the photo's full resolution.
//!
//! Masked pixels whose ray leaves the layout's planes (through a door or a window, or every
//! pixel when there is no plausible layout) are filled afterwards in the panorama itself, with
//! the same exemplar fill, the plane-filled pixels then counting as known.

use std::time::Instant;

use glam::{DVec2, DVec3};
use pano::{Equirect, Plane, nyu40};
use rayon::prelude::*;
use room::Layout;
use room::planar::{Hit, Surface, hit};
use serde::Serialize;

use crate::canvas::{Canvas, Texel, add_scaled};
use crate::fill::{self, FillOptions, FillStats};
use crate::shadow::{self, ShadowStats};

/// The empty room's reflectance and shading (a bundle's `albedo.png` and `shading.exr`): with
/// them, the shadows removed objects cast around them are lifted ([`crate::shadow`]).
#[derive(Clone, Copy, Debug)]
pub struct EmptyRoom<'a> {
    pub albedo: &'a Plane<[u8; 3]>,
    pub shading: &'a Plane<glam::Vec3>,
}

/// How a removal runs.
#[derive(Clone, Debug)]
pub struct RemovalOptions {
    /// The fill's options; its seed makes the whole removal deterministic.
    pub fill: FillOptions,
    /// Lift the shadows of what goes, around the mask (needs [`EmptyRoom`]).
    pub lift_shadows: bool,
    /// Also keep each rectified canvas before and after its fill ([`Removal::canvases`]), to
    /// look at.
    pub keep_canvases: bool,
}

/// The emptied panorama and what it cost.
#[derive(Clone, Debug)]
pub struct Removal {
    pub empty: Plane<[u8; 3]>,
    pub report: RemovalReport,
    /// With [`RemovalOptions::keep_canvases`]: each rectified canvas.
    pub canvases: Vec<CanvasPictures>,
}

impl Default for RemovalOptions {
    fn default() -> Self {
        RemovalOptions {
            fill: FillOptions::default(),
            lift_shadows: true,
            keep_canvases: false,
        }
    }
}

/// What a removal did: how much went, and each canvas it filled.
#[derive(Clone, Debug, Serialize)]
pub struct RemovalReport {
    pub size: [u32; 2],
    pub masked_pixels: usize,
    pub masked_share: f64,
    pub seed: u64,
    /// Whether the layout's planes were used (`false`: every pixel filled in the panorama).
    pub planar: bool,
    pub canvases: Vec<CanvasReport>,
    pub seconds: f64,
}

/// A rectified canvas to look at: its surface, its texels before the fill (holes green, void
/// magenta) and after it.
#[derive(Clone, Debug)]
pub struct CanvasPictures {
    pub surface: &'static str,
    pub before: Plane<[u8; 3]>,
    pub after: Plane<[u8; 3]>,
}

/// One filled canvas: a plane (floor, ceiling, walls) or the panorama.
#[derive(Clone, Debug, Serialize)]
pub struct CanvasReport {
    pub surface: &'static str,
    /// Masked pixels filled from it.
    pub pixels: usize,
    /// Size of a texel, millimetres (0 for the panorama).
    pub texel_mm: f64,
    pub size: [usize; 2],
    pub fill: FillStats,
    /// The shadows lifted around the mask, when the empty room's signals were given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shadows: Option<ShadowStats>,
    /// Pixels outside the mask brightened by the shadow lift.
    pub lifted_pixels: usize,
    /// Rectifying it and sampling it back, seconds.
    pub rectify_seconds: f64,
}

/// The largest side of a rectified canvas, texels: the texel grows past the photo's
/// resolution rather than the canvas past this (a 9 m floor at 2.2 mm).
pub const MAX_CANVAS_SIDE: usize = 4096;

/// Sources are sought this far around the holes (or as far again as the holes reach, if more),
/// metres: near enough to share the holes' light, far enough to hold every texture the room has.
pub const SOURCE_MARGIN_M: f64 = 1.0;

/// On the walls' strip a source lies at most this far above or below its target, metres.
pub const WALL_ROW_SHIFT_M: f64 = 1.0;

/// What a source's height off its target's costs on the walls' strip, as a difference of each
/// compared value (0–255) per metre ([`crate::canvas::Canvas::row_cost`]): 10 cm off is a
/// level, under a photo's noise, so a skirting board or a dado rail continues at its height
/// wherever it shows at that height; a metre off is ten, so plain paint comes from higher up
/// where nothing at its height is wall (a wall hidden along its whole foot, or whose foot the
/// layout puts a little off and so shows floor or a curtain's hem).
pub const WALL_ROW_COST_PER_M: f64 = 10.0;

/// Across a plane, what changes over more than this is light (a lamp's pool, a window's
/// fall-off, the shade of a corner), metres; below it, texture (planks, tiles, wallpaper,
/// skirting). Copied patches keep their texture and take the light of where they land.
pub const LIGHT_SCALE_M: f64 = 0.5;

/// A known texel is a source only where the photo's pixel there is at most this many texels
/// across: the far floor, seen at a grazing angle, is a blur of its planks that copied near the
/// camera would smear them (unless too few sharp sources are left, [`fill::MIN_SOURCES`]).
pub const SHARP_SOURCE: f64 = 2.0;

/// Grazing rays are counted as meeting their plane at this cosine at least, so that one pixel
/// at the horizon does not set the texel size of a whole floor.
const MIN_COSINE: f64 = 0.05;

/// Removes what `mask` marks from `photo`: on `layout`'s planes when one is given, else in the
/// panorama (see the module docs). Pixels outside the mask keep their value, but for the
/// shadows lifted around it with `empty_room` ([`crate::shadow`], counted in the report). A mask
/// of another size than the photo is taken at the nearest pixel. Where `labels` (the photo's
/// NYU40 labels, any size of its aspect) show a door, a window or a lamp, the planes' canvases
/// leave the photo out (`NOT_THE_SURFACE`).
pub fn remove(
    photo: &Plane<[u8; 3]>,
    mask: &Plane<bool>,
    labels: Option<&Plane<u8>>,
    layout: Option<&Layout>,
    empty_room: Option<EmptyRoom>,
    options: &RemovalOptions,
) -> Removal {
    let started = Instant::now();
    let (w, h) = photo.size();
    let eq = Equirect {
        width: w,
        height: h,
    };
    let resized;
    let mask = if mask.size() == (w, h) {
        mask
    } else {
        resized = Plane::from_fn(w, h, |x, y| mask.get_scaled(x, y, (w, h)));
        &resized
    };
    let masked: Vec<u32> = (0..w * h).filter(|&i| mask.data()[i as usize]).collect();
    let mut out: Vec<[f32; 3]> = photo.data().iter().map(|p| p.map(f32::from)).collect();
    let mut report = RemovalReport {
        size: [w, h],
        masked_pixels: masked.len(),
        masked_share: masked.len() as f64 / f64::from(w * h).max(1.0),
        seed: options.fill.seed,
        planar: layout.is_some(),
        canvases: Vec::new(),
        seconds: 0.0,
    };
    // Which plane each masked pixel shows.
    let hits: Vec<(u32, Option<Hit>)> = masked
        .par_iter()
        .map(|&i| {
            let hit = layout.and_then(|l| {
                hit(l, eq.dir_from_pixel_f64(i % w, i / w))
                    .filter(|h| matches!(h.label, nyu40::FLOOR | nyu40::CEILING | nyu40::WALL))
            });
            (i, hit)
        })
        .collect();
    let keep = options.keep_canvases;
    let luminances = empty_room
        .filter(|_| options.lift_shadows && layout.is_some())
        .map(|room| {
            let lut: Vec<f32> = (0..=255u8)
                .map(|c| pano::colour::linear_from_srgb8(c) as f32)
                .collect();
            (
                room.albedo.map(|p| {
                    luminance([lut[p[0] as usize], lut[p[1] as usize], lut[p[2] as usize]])
                }),
                room.shading.map(|s| luminance(s.to_array())),
            )
        });
    let mut kept = Vec::new();
    let mut rest: Vec<u32> = hits
        .iter()
        .filter(|(_, h)| h.is_none())
        .map(|&(i, _)| i)
        .collect();
    if let Some(layout) = layout {
        for (n, kind) in [Kind::Floor, Kind::Ceiling, Kind::Walls]
            .into_iter()
            .enumerate()
        {
            let pixels: Vec<(u32, Hit)> = hits
                .iter()
                .filter_map(|&(i, h)| h.filter(|h| kind.holds(h.surface)).map(|h| (i, h)))
                .collect();
            if pixels.is_empty() {
                continue;
            }
            let salt = (n as u64 + 1).wrapping_mul(0x632B_E59B_D9B4_E019);
            let fill_options = FillOptions {
                seed: options.fill.seed ^ salt,
                ..options.fill.clone()
            };
            let plane = PlaneInput {
                photo,
                mask,
                labels,
                layout,
                kind,
                empty_room: luminances.as_ref(),
            };
            match fill_plane(&plane, &pixels, &fill_options, keep, &mut out) {
                Some((r, pictures)) => {
                    report.canvases.push(r);
                    kept.extend(pictures);
                }
                // No canvas could be made (a degenerate layout): the panorama takes them.
                None => rest.extend(pixels.iter().map(|&(i, _)| i)),
            }
        }
    }
    if !rest.is_empty() {
        rest.sort_unstable();
        let options = FillOptions {
            seed: options.fill.seed ^ 0x1405_7B7E_F767_814F,
            ..options.fill.clone()
        };
        report
            .canvases
            .push(fill_panorama(&eq, &rest, &options, &mut out));
    }
    let empty = Plane::from_vec(
        w,
        h,
        out.iter()
            .map(|p| p.map(|v| v.round().clamp(0.0, 255.0) as u8))
            .collect(),
    )
    .unwrap_or_else(|| photo.clone());
    report.seconds = started.elapsed().as_secs_f64();
    Removal {
        empty,
        report,
        canvases: kept,
    }
}

/// What one plane's fill reads: the photo, the mask, the layout and which plane.
struct PlaneInput<'a> {
    photo: &'a Plane<[u8; 3]>,
    mask: &'a Plane<bool>,
    /// The photo's NYU40 labels (the network's), any size of its aspect.
    labels: Option<&'a Plane<u8>>,
    layout: &'a Layout,
    kind: Kind,
    /// The empty room's albedo and shading luminance over the panorama (for the shadows).
    empty_room: Option<&'a (Plane<f32>, Plane<f32>)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Floor,
    Ceiling,
    Walls,
}

impl Kind {
    fn holds(self, s: Surface) -> bool {
        matches!(
            (self, s),
            (Kind::Floor, Surface::Floor)
                | (Kind::Ceiling, Surface::Ceiling)
                | (Kind::Walls, Surface::Wall(_))
        )
    }

    fn name(self) -> &'static str {
        match self {
            Kind::Floor => "floor",
            Kind::Ceiling => "ceiling",
            Kind::Walls => "walls",
        }
    }
}

/// Where the texels of a rectified canvas lie.
#[derive(Clone, Debug)]
enum Frame {
    /// Floor or ceiling at height `y`: texel (i, j) is at x = x0 + (i + ½)·s, z = z0 + (j + ½)·s.
    Flat { y: f64, x0: f64, z0: f64 },
    /// The walls' strip: row j at height `top_y − (j + ½)·s`; each piece is (wall, first metre
    /// along it, metres, first column).
    Strip {
        top_y: f64,
        pieces: Vec<(usize, f64, f64, usize)>,
    },
}

struct Rectified {
    frame: Frame,
    texel_m: f64,
    width: usize,
    height: usize,
}

impl Rectified {
    /// The world point of texel `(i, j)` and the surface it must be seen on.
    fn point(&self, layout: &Layout, i: usize, j: usize) -> Option<(DVec3, Surface)> {
        self.point_at(layout, i as f64, j as f64)
    }

    /// [`Rectified::point`] at continuous texel coordinates (centres at integers).
    fn point_at(&self, layout: &Layout, x: f64, y: f64) -> Option<(DVec3, Surface)> {
        let s = self.texel_m;
        let (i, j) = (x + 0.5, y + 0.5);
        match &self.frame {
            Frame::Flat { y, x0, z0 } => {
                let p = DVec3::new(x0 + i * s, *y, z0 + j * s);
                let surface = if *y < 0.0 {
                    Surface::Floor
                } else {
                    Surface::Ceiling
                };
                Some((p, surface))
            }
            Frame::Strip { top_y, pieces } => {
                let &(wall, start, length, column) = pieces.iter().find(|&&(_, _, len, col)| {
                    i >= col as f64 && (i.floor() - col as f64) * s < len
                })?;
                let along = start + (i - column as f64) * s;
                if along > start + length {
                    return None;
                }
                let (a, b) = layout.wall(wall);
                let (a, b) = (a.as_dvec2(), b.as_dvec2());
                let q = a + (b - a) * (along / (b - a).length().max(1e-9));
                // The last row may reach past the floor: it samples the wall just above it.
                let y = (top_y - j * s).max(f64::from(layout.floor_y) + 1e-4);
                Some((DVec3::new(q.x, y, q.y), Surface::Wall(wall)))
            }
        }
    }

    /// Continuous texel coordinates (centres at integers) of a ray's hit on this canvas.
    fn coords(&self, hit: &Hit, dir: DVec3) -> Option<(f64, f64)> {
        let s = self.texel_m;
        let p = dir * hit.t;
        match &self.frame {
            Frame::Flat { x0, z0, .. } => Some(((p.x - x0) / s - 0.5, (p.z - z0) / s - 0.5)),
            Frame::Strip { top_y, pieces } => {
                let Surface::Wall(k) = hit.surface else {
                    return None;
                };
                let &(_, start, _, column) = pieces.iter().find(|&&(wall, start, len, _)| {
                    wall == k && hit.along_m >= start && hit.along_m <= start + len
                })?;
                Some((
                    column as f64 + (hit.along_m - start) / s - 0.5,
                    (top_y - p.y) / s - 0.5,
                ))
            }
        }
    }
}

/// The mean area a pixel of `pixels` covers on its plane, m² (its solid angle times the
/// squared distance over the cosine of incidence).
fn mean_footprint_m2(eq: &Equirect, w: u32, pixels: &[(u32, Hit)]) -> f64 {
    let sum: f64 = pixels
        .iter()
        .map(|&(i, h)| {
            let dir = eq.dir_from_pixel_f64(i % w, i / w);
            let cos = h.normal.dot(dir).abs().max(MIN_COSINE);
            eq.pixel_solid_angle(i / w) * h.t * h.t / cos
        })
        .sum();
    sum / pixels.len().max(1) as f64
}

/// Rectifies the plane `kind` around `pixels`, fills its holes and writes the masked pixels
/// back into `out`; with `keep`, also the canvas before and after as pictures. `None` when the
/// layout gives no canvas (no wall long enough).
fn fill_plane(
    plane: &PlaneInput,
    pixels: &[(u32, Hit)],
    options: &FillOptions,
    keep: bool,
    out: &mut [[f32; 3]],
) -> Option<(CanvasReport, Option<CanvasPictures>)> {
    let &PlaneInput {
        photo,
        mask,
        labels,
        layout,
        kind,
        empty_room,
    } = plane;
    let started = Instant::now();
    let (w, h) = photo.size();
    let eq = Equirect {
        width: w,
        height: h,
    };
    let r = options.patch_radius.max(1) as f64;
    let mut texel_m = mean_footprint_m2(&eq, w, pixels).sqrt().max(1e-4);
    let points: Vec<DVec3> = pixels
        .iter()
        .map(|&(i, h)| eq.dir_from_pixel_f64(i % w, i / w) * h.t)
        .collect();
    let rect = loop {
        let rect = match kind {
            Kind::Floor | Kind::Ceiling => flat_canvas(layout, kind, &points, texel_m, r),
            Kind::Walls => strip_canvas(layout, pixels, texel_m, r),
        }?;
        if rect.width.max(rect.height) <= MAX_CANVAS_SIDE {
            break rect;
        }
        texel_m *= rect.width.max(rect.height) as f64 / MAX_CANVAS_SIDE as f64 * 1.01;
    };
    let mut canvas = rectify(photo, mask, labels, layout, &rect);
    // The canvas as the photo gave it, before shadows are lifted: what the grain is measured
    // against.
    let plain = canvas.clone();
    if kind == Kind::Walls {
        canvas.max_row_shift = Some(((WALL_ROW_SHIFT_M / rect.texel_m).round() as usize).max(1));
        canvas.row_cost = Some((WALL_ROW_COST_PER_M * rect.texel_m) as f32);
    }
    canvas.light_scale = Some((LIGHT_SCALE_M / rect.texel_m) as f32);
    // Shadows of what goes: lifted on the canvas before the fill, so the fill meets a lifted
    // border.
    let lift = empty_room.map(|room| {
        let signals = rectify_signals(room, layout, &rect, &canvas);
        let (factor, stats) = shadow::lift(
            &canvas,
            &signals,
            (shadow::SHADOW_BAND_M / rect.texel_m) as f32,
            (shadow::LOCAL_SCALE_M / rect.texel_m) as f32,
            (shadow::FAR_SCALE_M / rect.texel_m) as f32,
        );
        for ((p, &f), &t) in canvas.rgb.iter_mut().zip(&factor).zip(&canvas.texel) {
            if t == Texel::Known && f > 1.0 {
                *p = shadow::brighten(*p, f);
            }
        }
        (factor, stats)
    });
    let rectified = started.elapsed().as_secs_f64();
    let before = keep.then(|| picture(&canvas, true));
    let (stats, field) = fill::fill_traced(&mut canvas, options);
    let back = Instant::now();
    let source = field.map(|field| Source {
        photo,
        eq: &eq,
        layout,
        rect: &rect,
        plain: &plain,
        field,
    });
    let values: Vec<Option<[f32; 3]>> = pixels
        .par_iter()
        .map(|&(i, hit)| {
            let dir = eq.dir_from_pixel_f64(i % w, i / w);
            let (cx, cy) = rect.coords(&hit, dir)?;
            let mut v = sample(&canvas, cx, cy)?;
            if let Some(grain) = source.as_ref().and_then(|s| s.grain(cx, cy, v)) {
                add_scaled(&mut v, grain, 1.0);
            }
            Some(v)
        })
        .collect();
    for (&(i, _), v) in pixels.iter().zip(values) {
        if let Some(v) = v {
            out[i as usize] = v;
        }
    }
    let lifted_pixels = match &lift {
        Some((factor, _)) => lift_pixels(plane, &rect, factor, pixels, out),
        None => 0,
    };
    let report = CanvasReport {
        surface: kind.name(),
        pixels: pixels.len(),
        texel_mm: rect.texel_m * 1e3,
        size: [rect.width, rect.height],
        fill: stats,
        shadows: lift.map(|(_, stats)| stats),
        lifted_pixels,
        rectify_seconds: rectified + back.elapsed().as_secs_f64(),
    };
    let pictures = before.map(|before| CanvasPictures {
        surface: kind.name(),
        before,
        after: picture(&canvas, false),
    });
    Some((report, pictures))
}

/// Where a plane's filled texels came from, to give the masked pixels the photo's own grain.
///
/// A texel is about a masked pixel across, so the fill's two resamplings (photo to plane,
/// bilinear; plane back to photo, Catmull–Rom) smooth away the finest grain of the photo: the
/// grain of a floorboard, a render's noise. Each masked pixel takes it back from the photo
/// itself, at the place the hole texel nearest to it copied its colour from: the photo there
/// less the plain canvas there, scaled to the light where it lands.
struct Source<'a> {
    photo: &'a Plane<[u8; 3]>,
    eq: &'a Equirect,
    layout: &'a Layout,
    rect: &'a Rectified,
    /// The canvas as rectified, before the fill and the shadow lift.
    plain: &'a Canvas,
    /// The fill's source texel per texel ([`fill::fill_traced`]).
    field: Vec<u32>,
}

impl Source<'_> {
    /// The grain to add to `base`, the filled canvas sampled at `(x, y)`; `None` where no
    /// copied texel is nearest.
    fn grain(&self, x: f64, y: f64, base: [f32; 3]) -> Option<[f32; 3]> {
        let c = self.plain;
        let (tx, ty) = (x.round(), y.round());
        if tx < 0.0 || ty < 0.0 || tx >= c.width as f64 || ty >= c.height as f64 {
            return None;
        }
        let t = ty as usize * c.width + tx as usize;
        if c.texel[t] != Texel::Hole {
            return None;
        }
        let s = self.field[t] as usize;
        let (sx, sy) = (x + (s % c.width) as f64 - tx, y + (s / c.width) as f64 - ty);
        let (p, _) = self.rect.point_at(self.layout, sx, sy)?;
        let dir = p.try_normalize()?;
        let fine = bilinear(self.photo, &taps(self.eq, dir));
        let smooth = sample(c, sx, sy)?;
        let scale = (luminance(base) / luminance(smooth).max(1.0)).clamp(0.25, 4.0);
        Some(std::array::from_fn(|k| (fine[k] - smooth[k]) * scale))
    }
}

/// The four photo pixels around direction `dir` and their bilinear weights (wrapping in
/// longitude, clamped at the poles).
fn taps(eq: &Equirect, dir: DVec3) -> [(u32, u32, f32); 4] {
    let (px, py) = eq.continuous_from_dir(dir);
    let py = py.clamp(0.0, f64::from(eq.height - 1));
    let (x0, y0) = (px.floor() as i64, py.floor() as u32);
    let y1 = (y0 + 1).min(eq.height - 1);
    let wrap = |x: i64| x.rem_euclid(i64::from(eq.width)) as u32;
    let (xa, xb) = (wrap(x0), wrap(x0 + 1));
    let (tx, ty) = ((px - x0 as f64) as f32, (py - f64::from(y0)) as f32);
    [
        (xa, y0, (1.0 - tx) * (1.0 - ty)),
        (xb, y0, tx * (1.0 - ty)),
        (xa, y1, (1.0 - tx) * ty),
        (xb, y1, tx * ty),
    ]
}

/// The photo's colour at its bilinear `taps`.
fn bilinear(photo: &Plane<[u8; 3]>, taps: &[(u32, u32, f32); 4]) -> [f32; 3] {
    let mut v = [0.0f32; 3];
    for &(x, y, wt) in taps {
        add_scaled(&mut v, photo.get(x, y).map(f32::from), wt);
    }
    v
}

/// Rec. 709 luminance of linear RGB.
fn luminance(c: [f32; 3]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// The empty room's albedo and shading luminance at each known texel of `canvas` (bilinear
/// in the panorama; 0 elsewhere).
fn rectify_signals(
    (albedo, shading): &(Plane<f32>, Plane<f32>),
    layout: &Layout,
    rect: &Rectified,
    canvas: &Canvas,
) -> shadow::Signals {
    let values: Vec<(f32, f32)> = (0..rect.width * rect.height)
        .into_par_iter()
        .map(|i| {
            if canvas.texel[i] != Texel::Known {
                return (0.0, 0.0);
            }
            rect.point(layout, i % rect.width, i / rect.width)
                .and_then(|(p, _)| p.try_normalize())
                .map_or((0.0, 0.0), |dir| {
                    (
                        pano::equirect::sample_dir(albedo, dir),
                        pano::equirect::sample_dir(shading, dir),
                    )
                })
        })
        .collect();
    shadow::Signals {
        albedo: values.iter().map(|v| v.0).collect(),
        shading: values.iter().map(|v| v.1).collect(),
    }
}

/// Brightens the photo's pixels outside the mask that show this plane where the shadow lift's
/// `factor` (over the canvas of `rect`) says; returns how many.
fn lift_pixels(
    plane: &PlaneInput,
    rect: &Rectified,
    factor: &[f32],
    pixels: &[(u32, Hit)],
    out: &mut [[f32; 3]],
) -> usize {
    let (w, h) = plane.photo.size();
    let eq = Equirect {
        width: w,
        height: h,
    };
    // The masked pixels' box, grown by the band (in pixels at the plane's resolution, twice).
    let margin = (2.0 * shadow::SHADOW_BAND_M / rect.texel_m).ceil() as i64;
    let (mut x0, mut y0, mut x1, mut y1) = (i64::MAX, i64::MAX, i64::MIN, i64::MIN);
    for &(i, _) in pixels {
        let (x, y) = (i64::from(i % w), i64::from(i / w));
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
    }
    let (x0, x1) = ((x0 - margin).max(0), (x1 + margin).min(i64::from(w) - 1));
    let (y0, y1) = ((y0 - margin).max(0), (y1 + margin).min(i64::from(h) - 1));
    let lifted: Vec<(usize, f32)> = (y0..=y1)
        .into_par_iter()
        .flat_map_iter(|y| {
            (x0..=x1).filter_map(move |x| {
                let i = (y * i64::from(w) + x) as usize;
                if plane.mask.data()[i] {
                    return None;
                }
                let dir = eq.dir_from_pixel_f64(x as u32, y as u32);
                let hit = hit(plane.layout, dir)?;
                if !plane.kind.holds(hit.surface) || hit.label != label_of(hit.surface) {
                    return None;
                }
                let (cx, cy) = rect.coords(&hit, dir)?;
                let f = sample_factor(factor, rect, cx, cy);
                (f > 1.001).then_some((i, f))
            })
        })
        .collect();
    for &(i, f) in &lifted {
        out[i] = shadow::brighten(out[i], f);
    }
    lifted.len()
}

/// Bilinear sample of a per-texel factor (1 beyond the canvas).
fn sample_factor(factor: &[f32], rect: &Rectified, x: f64, y: f64) -> f32 {
    if x < 0.0 || y < 0.0 || x > (rect.width - 1) as f64 || y > (rect.height - 1) as f64 {
        return 1.0;
    }
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(rect.width - 1), (y0 + 1).min(rect.height - 1));
    let (tx, ty) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
    let at = |xx: usize, yy: usize| factor[yy * rect.width + xx];
    let top = at(x0, y0) * (1.0 - tx) + at(x1, y0) * tx;
    let bottom = at(x0, y1) * (1.0 - tx) + at(x1, y1) * tx;
    top * (1.0 - ty) + bottom * ty
}

/// A canvas as an image: void texels magenta, and before the fill its holes green.
fn picture(c: &Canvas, holes: bool) -> Plane<[u8; 3]> {
    Plane::from_fn(c.width as u32, c.height as u32, |x, y| {
        let i = y as usize * c.width + x as usize;
        match c.texel[i] {
            Texel::Void => [255, 0, 255],
            Texel::Hole if holes => [0, 255, 0],
            _ => c.rgb[i].map(|v| v.round().clamp(0.0, 255.0) as u8),
        }
    })
}

/// The floor's or the ceiling's canvas: the box around the holes' `points`, grown by the
/// source margin, within the room's box.
fn flat_canvas(
    layout: &Layout,
    kind: Kind,
    points: &[DVec3],
    texel_m: f64,
    r: f64,
) -> Option<Rectified> {
    let y = f64::from(if kind == Kind::Floor {
        layout.floor_y
    } else {
        layout.ceiling_y
    });
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in points {
        lo = lo.min(DVec2::new(p.x, p.z));
        hi = hi.max(DVec2::new(p.x, p.z));
    }
    let (mut room_lo, mut room_hi) = (lo, hi);
    for c in &layout.walls {
        room_lo = room_lo.min(c.as_dvec2());
        room_hi = room_hi.max(c.as_dvec2());
    }
    let margin = (hi - lo).max(DVec2::splat(SOURCE_MARGIN_M));
    let pad = DVec2::splat((r + 1.0) * texel_m);
    let lo = (lo - margin).max(room_lo) - pad;
    let hi = (hi + margin).min(room_hi) + pad;
    let size = (hi - lo) / texel_m;
    if !(size.x.is_finite() && size.y.is_finite()) || size.x < 1.0 || size.y < 1.0 {
        return None;
    }
    Some(Rectified {
        frame: Frame::Flat {
            y,
            x0: lo.x,
            z0: lo.y,
        },
        texel_m,
        width: size.x.ceil() as usize,
        height: size.y.ceil() as usize,
    })
}

/// The walls' strip: for each wall with holes, the stretch along it that the holes cover grown
/// by the source margin, the stretches side by side with a void gap between them.
fn strip_canvas(layout: &Layout, pixels: &[(u32, Hit)], texel_m: f64, r: f64) -> Option<Rectified> {
    let n = layout.walls.len();
    let mut ranges = vec![(f64::INFINITY, f64::NEG_INFINITY); n];
    for (_, h) in pixels {
        if let Surface::Wall(k) = h.surface {
            ranges[k].0 = ranges[k].0.min(h.along_m);
            ranges[k].1 = ranges[k].1.max(h.along_m);
        }
    }
    let gap = (2.0 * r + 2.0) as usize;
    let mut pieces = Vec::new();
    let mut column = 0;
    for (k, &(a, b)) in ranges.iter().enumerate() {
        if a > b {
            continue;
        }
        let (c0, c1) = layout.wall(k);
        let length = f64::from((c1 - c0).length());
        let margin = (b - a).max(SOURCE_MARGIN_M);
        let start = (a - margin).max(0.0);
        let end = (b + margin).min(length);
        let columns = ((end - start) / texel_m).ceil() as usize;
        if columns == 0 {
            continue;
        }
        pieces.push((k, start, end - start, column));
        column += columns + gap;
    }
    let height_m = f64::from(layout.ceiling_y - layout.floor_y);
    let rows = (height_m / texel_m).ceil() as usize;
    if pieces.is_empty() || rows == 0 {
        return None;
    }
    Some(Rectified {
        frame: Frame::Strip {
            top_y: f64::from(layout.ceiling_y),
            pieces,
        },
        texel_m,
        width: column - gap,
        height: rows,
    })
}

/// The canvas of `rect`: each texel's photo colour, known, hole or void (see the module docs).
fn rectify(
    photo: &Plane<[u8; 3]>,
    mask: &Plane<bool>,
    labels: Option<&Plane<u8>>,
    layout: &Layout,
    rect: &Rectified,
) -> Canvas {
    let (pw, ph) = photo.size();
    // Whether the photo's pixel (x, y) shows, by its label, something on or in the surface
    // rather than the surface ([`NOT_THE_SURFACE`]).
    let not_the_surface = |x: u32, y: u32| {
        labels.is_some_and(|l| NOT_THE_SURFACE.contains(&l.get_scaled(x, y, (pw, ph))))
    };
    let eq = Equirect {
        width: pw,
        height: ph,
    };
    let void = ([0.0; 3], Texel::Void, false);
    let rows: Vec<Vec<([f32; 3], Texel, bool)>> = (0..rect.height)
        .into_par_iter()
        .map(|j| {
            (0..rect.width)
                .map(|i| {
                    let Some((p, surface)) = rect.point(layout, i, j) else {
                        return void;
                    };
                    let Some(dir) = p.try_normalize() else {
                        return void;
                    };
                    let h = match hit(layout, dir) {
                        Some(h) if h.surface == surface && h.label == label_of(surface) => h,
                        _ => return void,
                    };
                    let taps = taps(&eq, dir);
                    if taps.iter().any(|&(x, y, _)| mask.get(x, y)) {
                        return ([0.0; 3], Texel::Hole, false);
                    }
                    let nearest = taps
                        .iter()
                        .fold(taps[0], |a, &t| if t.2 > a.2 { t } else { a });
                    if not_the_surface(nearest.0, nearest.1) {
                        return void;
                    }
                    // The side of the photo's pixel on the plane, against the texel's.
                    let row = taps[0].1;
                    let cos = h.normal.dot(dir).abs().max(MIN_COSINE);
                    let side_m = h.t * (eq.pixel_solid_angle(row) / cos).sqrt();
                    let sharp = side_m <= SHARP_SOURCE * rect.texel_m;
                    (bilinear(photo, &taps), Texel::Known, sharp)
                })
                .collect()
        })
        .collect();
    let mut canvas = Canvas::void(rect.width, rect.height);
    let mut sharp = vec![false; rect.width * rect.height];
    for (j, row) in rows.into_iter().enumerate() {
        for (i, (v, t, s)) in row.into_iter().enumerate() {
            canvas.rgb[j * rect.width + i] = v;
            canvas.texel[j * rect.width + i] = t;
            sharp[j * rect.width + i] = s;
        }
    }
    canvas.sharp = Some(sharp);
    canvas
}

/// Labels whose known pixels are left out of a plane's canvas, as the layout's own openings
/// are: doors, windows and lamps are in or on a wall, a floor or a ceiling, not the surface.
/// Copied, they would put a piece of a door where a wardrobe stood; compared and blended, their
/// colour would bleed into the fill beside them (tested). The network's labels mark the
/// openings a layout from lines does not have, and curtains (which the network calls doors).
const NOT_THE_SURFACE: [u8; 3] = [nyu40::DOOR, nyu40::WINDOW, nyu40::LAMP];

fn label_of(surface: Surface) -> u8 {
    match surface {
        Surface::Floor => nyu40::FLOOR,
        Surface::Ceiling => nyu40::CEILING,
        Surface::Wall(_) => nyu40::WALL,
    }
}

/// Catmull–Rom weights of the four samples around a point `t` ∈ [0, 1) past the second: a
/// cubic that passes through the samples, so resampling twice (photo to plane, plane to photo)
/// keeps more of the photo's fine grain than bilinear does.
fn cubic_weights(t: f32) -> [f32; 4] {
    let (t2, t3) = (t * t, t * t * t);
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

/// Catmull–Rom sample of a filled canvas at continuous texel coordinates (centres at
/// integers), over its non-void texels only (renormalised; bilinear-like when most of the
/// kernel is void); `None` when the four nearest are all void.
fn sample(c: &Canvas, x: f64, y: f64) -> Option<[f32; 3]> {
    let x = x.clamp(0.0, (c.width - 1) as f64);
    let y = y.clamp(0.0, (c.height - 1) as f64);
    let (x0, y0) = (x.floor() as i64, y.floor() as i64);
    let (wx, wy) = (
        cubic_weights((x - x0 as f64) as f32),
        cubic_weights((y - y0 as f64) as f32),
    );
    let (mut v, mut total, mut near) = ([0.0f32; 3], 0.0f32, false);
    for (j, wyj) in wy.iter().enumerate() {
        let yy = (y0 + j as i64 - 1).clamp(0, c.height as i64 - 1) as usize;
        for (i, wxi) in wx.iter().enumerate() {
            let xx = (x0 + i as i64 - 1).clamp(0, c.width as i64 - 1) as usize;
            let k = yy * c.width + xx;
            if c.texel[k] == Texel::Void {
                continue;
            }
            near |= (1..=2).contains(&i) && (1..=2).contains(&j);
            let wt = wxi * wyj;
            add_scaled(&mut v, c.rgb[k], wt);
            total += wt;
        }
    }
    (near && total > 0.25).then(|| v.map(|s| s / total))
}

/// Fills `pixels` in the panorama itself: a crop around them (an eighth of the height beyond
/// their box), every other pixel known except the rest of the mask not yet filled.
fn fill_panorama(
    eq: &Equirect,
    pixels: &[u32],
    options: &FillOptions,
    out: &mut [[f32; 3]],
) -> CanvasReport {
    let started = Instant::now();
    let (w, h) = (eq.width as usize, eq.height as usize);
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for &i in pixels {
        let (x, y) = (i as usize % w, i as usize / w);
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
    }
    let margin = (h / 8).max(16);
    let (x0, y0) = (x0.saturating_sub(margin), y0.saturating_sub(margin));
    let (x1, y1) = ((x1 + margin + 1).min(w), (y1 + margin + 1).min(h));
    let (cw, ch) = (x1 - x0, y1 - y0);
    let mut canvas = Canvas::void(cw, ch);
    let mut is_rest = vec![false; w * h];
    for &i in pixels {
        is_rest[i as usize] = true;
    }
    for y in 0..ch {
        for x in 0..cw {
            let i = (y + y0) * w + x + x0;
            let c = y * cw + x;
            canvas.rgb[c] = out[i];
            canvas.texel[c] = if is_rest[i] {
                Texel::Hole
            } else {
                Texel::Known
            };
        }
    }
    let rectified = started.elapsed().as_secs_f64();
    let stats = fill::fill(&mut canvas, options);
    for &i in pixels {
        let (x, y) = (i as usize % w - x0, i as usize / w - y0);
        out[i as usize] = canvas.rgb[y * cw + x];
    }
    CanvasReport {
        surface: "panorama",
        pixels: pixels.len(),
        texel_mm: 0.0,
        size: [cw, ch],
        fill: stats,
        shadows: None,
        lifted_pixels: 0,
        rectify_seconds: rectified,
    }
}

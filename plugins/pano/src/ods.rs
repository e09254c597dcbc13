//! Omnidirectional stereo (ODS): a 360° panorama for each eye, in which every column is seen
//! from its own point on a viewing circle.
//!
//! A mono panorama sees every ray from one centre, so its two eyes would be the same picture.
//! ODS (Peleg, Ben-Ezra and Pritch, "Omnistereo: panoramic stereo imaging", PAMI 2001; the format
//! of Google's Jump and of the 360° stereo photos and videos headset players show) sees the ray of longitude `lon` from a
//! point on a circle of radius `r` (half the interpupillary distance) around the centre, to the
//! left of the view direction for the left eye and to the right for the right eye:
//!
//! ```text
//! origin = centre ∓ r·g(lat)·right(lon),   right(lon) = (cos lon, 0, sin lon)
//! dir    = d(lon, lat)                       (crate::equirect's ray)
//! ```
//!
//! Wherever a viewer turns, the two eyes are then apart by the full `2r` across the view
//! direction, and a point at horizontal distance `ρ` from the centre appears `2·asin(r/ρ)` further
//! right in longitude to the left eye than to the right eye ([`disparity`]). Near the poles every
//! direction would see the ceiling and the floor from a ring of points, so the eyes' separation
//! fades to zero there, as Blender's spherical stereo does with its pole merge: `g = 1` up to
//! [`MERGE_FROM`], `0` from [`MERGE_TO`], a cosine in between ([`Ods::fade`]).
//!
//! A rasteriser has one centre per camera, so [`Ods::tiles`] cuts each eye's panorama into
//! narrow tiles, each seen by a perspective camera at its own point of the circle: rows of
//! constant separation (one row in each pole cap, seen from the centre by both eyes at once;
//! [`FADE_ROWS`] rows through each fade band; rows at most [`MAX_ROW_DEG`] tall in between), each
//! row cut into strips of longitude. Within a strip a column is seen from the strip's middle
//! instead of its own point, off by at most `r·g·Δlon/2`; [`Tiling::assemble`] resamples the tiles'
//! images into the two panoramas, left eye on top.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use glam::DVec3;

use crate::Plane;
use crate::equirect::{Blend, Equirect, sample_bilinear};

/// Latitude at which the eyes' separation starts to fade: Blender's default for its spherical
/// stereo's pole merge (`pole_merge_angle_from`, 60°).
pub const MERGE_FROM: f64 = PI / 3.0;
/// Latitude from which the eyes see from the centre: Blender's `pole_merge_angle_to`, 75°.
pub const MERGE_TO: f64 = 5.0 * PI / 12.0;
/// Rows of constant separation through each fade band: the separation steps by an eighth of
/// the full one between rows (4 mm at 64 mm apart).
pub const FADE_ROWS: usize = 8;
/// The tallest row between the fade bands, degrees: a 60° perspective tile draws 10 % more rows
/// than the panorama holds (the tangent's stretch), and the 120° between the bands take two.
pub const MAX_ROW_DEG: f64 = 60.0;
/// Strips through the fade bands, against their share of the separation: half, so they are twice
/// as wide as it alone would ask. The steps between their rows already misplace a point by up to
/// half a pixel (2048 across), and these rows are most of the cameras: half of them leave the
/// worst error at 0.71 pixel with 40 % fewer views (`examples/ods_seams.rs`, README).
pub const FADE_STRIP_SHARE: f64 = 0.5;
/// Pixels of margin around each tile, so bilinear sampling at its edge reads rendered pixels.
const MARGIN_PX: f64 = 1.0;

/// Why an ODS panorama cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OdsError {
    #[error(
        "an omnidirectional stereo image is two 2:1 panoramas stacked (left eye on top), so its \
         height equals its width, at least 16 pixels and even; found {width}×{height}"
    )]
    Size { width: u32, height: u32 },
    #[error("the distance between the eyes must be from 0 to 1000 mm; found {0} mm")]
    Ipd(f64),
    #[error("strips must be at least 1 pixel wide; found {0}")]
    Strip(f64),
    #[error("{found} tile images for {expected} tiles, or one of another size")]
    Images { expected: usize, found: usize },
}

/// One eye.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Eye {
    Left,
    Right,
}

impl Eye {
    /// −1 for the left eye (it sits to the left of the view direction), +1 for the right.
    pub fn side(self) -> f64 {
        match self {
            Eye::Left => -1.0,
            Eye::Right => 1.0,
        }
    }
}

/// The ODS projection of an image `width`×`width` (each eye `width`×`width/2`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ods {
    pub width: u32,
    /// Half the interpupillary distance: the viewing circle's radius, metres.
    pub radius_m: f64,
    /// Latitude at which the separation starts to fade, radians.
    pub merge_from: f64,
    /// Latitude from which both eyes see from the centre, radians.
    pub merge_to: f64,
}

/// The horizontal view direction of longitude `lon` and the direction to its right.
fn forward_right(lon: f64) -> (DVec3, DVec3) {
    let (s, c) = lon.sin_cos();
    (DVec3::new(s, 0.0, -c), DVec3::new(c, 0.0, s))
}

/// How much further right (in longitude, radians) the left eye sees a point at horizontal
/// distance `rho_m` from the centre than the right eye does, for eyes `radius_m` off the centre:
/// `2·asin(r/ρ)`. A point inside the viewing circle has no ODS ray; it gives NaN.
pub fn disparity(radius_m: f64, rho_m: f64) -> f64 {
    2.0 * (radius_m / rho_m).asin()
}

impl Ods {
    /// The projection of a `width`×`height` image with the eyes `ipd_mm` apart.
    pub fn new(width: u32, height: u32, ipd_mm: f64) -> Result<Self, OdsError> {
        if width != height || width < 16 || !width.is_multiple_of(2) || width > 16384 {
            return Err(OdsError::Size { width, height });
        }
        if !(0.0..=1000.0).contains(&ipd_mm) {
            return Err(OdsError::Ipd(ipd_mm));
        }
        Ok(Ods {
            width,
            radius_m: ipd_mm / 2000.0,
            merge_from: MERGE_FROM,
            merge_to: MERGE_TO,
        })
    }

    /// One eye's panorama.
    pub fn eye(&self) -> Equirect {
        Equirect {
            width: self.width,
            height: self.width / 2,
        }
    }

    /// The share of the full separation the eyes keep at latitude `lat`: 1 up to `merge_from`,
    /// 0 from `merge_to`, a cosine between (continuous, with a continuous slope).
    pub fn fade(&self, lat: f64) -> f64 {
        let a = lat.abs();
        if a <= self.merge_from {
            1.0
        } else if a >= self.merge_to {
            0.0
        } else {
            let s = (a - self.merge_from) / (self.merge_to - self.merge_from);
            0.5 * (1.0 + (PI * s).cos())
        }
    }

    /// The exact ODS ray of `eye` at longitude `lon`, latitude `lat`: its origin relative to the
    /// centre, and its unit direction.
    pub fn ray(&self, eye: Eye, lon: f64, lat: f64) -> (DVec3, DVec3) {
        let (_, right) = forward_right(lon);
        let origin = right * (eye.side() * self.radius_m * self.fade(lat));
        let dir = crate::equirect::dir_from_uv(lon / TAU + 0.5, 0.5 - lat / PI);
        (origin, dir)
    }

    /// The rows of constant separation, from the zenith down: each `(top, bottom, fade)`,
    /// latitudes in radians.
    fn rows(&self) -> Vec<(f64, f64, f64)> {
        // Latitudes where the fade passes 1 − k/FADE_ROWS, from `merge_from` up to `merge_to`.
        let span = self.merge_to - self.merge_from;
        let fade_edges: Vec<f64> = (0..=FADE_ROWS)
            .map(|k| {
                let g = 1.0 - k as f64 / FADE_ROWS as f64;
                self.merge_from + span * (2.0 * g - 1.0).clamp(-1.0, 1.0).acos() / PI
            })
            .collect();
        let mono = self.radius_m == 0.0;
        let top_of_middle = if mono { self.merge_to } else { self.merge_from };
        let mut rows = vec![(FRAC_PI_2, self.merge_to, 0.0)];
        let fade_g = |k: usize| 1.0 - (k as f64 + 0.5) / FADE_ROWS as f64;
        if !mono {
            rows.extend(
                (0..FADE_ROWS)
                    .rev()
                    .map(|k| (fade_edges[k + 1], fade_edges[k], fade_g(k))),
            );
        }
        let n = (2.0 * top_of_middle / MAX_ROW_DEG.to_radians())
            .ceil()
            .max(1.0) as usize;
        let h = 2.0 * top_of_middle / n as f64;
        rows.extend((0..n).map(|i| {
            let top = top_of_middle - i as f64 * h;
            (top, top - h, 1.0)
        }));
        if !mono {
            rows.extend((0..FADE_ROWS).map(|k| (-fade_edges[k], -fade_edges[k + 1], fade_g(k))));
        }
        rows.push((-self.merge_to, -FRAC_PI_2, 0.0));
        rows
    }

    /// The tiles that make both eyes' panoramas, strips about `strip_px` pixels wide where the
    /// eyes are fully apart and proportionally wider where they come together. Tiles seen from
    /// the centre serve both eyes; with no separation every tile does, and the two halves are
    /// the same picture.
    pub fn tiles(&self, strip_px: f64) -> Result<Tiling, OdsError> {
        if strip_px.is_nan() || strip_px < 1.0 {
            return Err(OdsError::Strip(strip_px));
        }
        let eq = self.eye();
        let pixel = TAU / f64::from(self.width);
        let full_strips = (f64::from(self.width) / strip_px).ceil();
        let mut tiles = Vec::new();
        let mut rows = Vec::new();
        for (top, bottom, g) in self.rows() {
            let cap = top >= FRAC_PI_2 || bottom <= -FRAC_PI_2;
            let strips = if cap {
                1
            } else {
                // At least four, so no tile is wider than 90°.
                let share = if g < 1.0 { FADE_STRIP_SHARE } else { 1.0 };
                (full_strips * g * share).ceil().max(4.0) as usize
            };
            let eyes: &[Option<Eye>] = if g == 0.0 || self.radius_m == 0.0 {
                &[None]
            } else {
                &[Some(Eye::Left), Some(Eye::Right)]
            };
            let first = tiles.len();
            for &eye in eyes {
                for s in 0..strips {
                    let width = TAU / strips as f64;
                    let (lon0, lon1) = (-PI + s as f64 * width, -PI + (s + 1) as f64 * width);
                    tiles.push(Tile::covering(
                        eye,
                        self.radius_m * g * eye.map_or(0.0, Eye::side),
                        (lon0, lon1),
                        (top, bottom),
                        cap,
                        pixel,
                    ));
                }
            }
            rows.push(Row {
                top,
                bottom,
                strips,
                first,
                shared: eyes.len() == 1,
            });
        }
        Ok(Tiling {
            eye: eq,
            tiles,
            rows,
        })
    }
}

/// One perspective camera of an ODS tiling.
#[derive(Clone, Debug, PartialEq)]
pub struct Tile {
    /// The eye it serves, `None` for both.
    pub eye: Option<Eye>,
    /// The camera's position relative to the panorama's centre, metres.
    pub origin: DVec3,
    /// Where the camera looks, and its up (unit, orthogonal).
    pub forward: DVec3,
    pub up: DVec3,
    /// The tangents of the half field of view across and up: the image spans `±tan_x`, `±tan_y`
    /// on the plane one metre ahead; `tan_x / tan_y = width / height` (square pixels).
    pub tan_x: f64,
    pub tan_y: f64,
    /// The image's size, pixels.
    pub width: u32,
    pub height: u32,
}

impl Tile {
    /// The camera that sees the region `lon` × `lat` (a polar cap when `cap`) from `offset_m`
    /// along the right of the region's middle longitude, at least as finely as the panorama's
    /// `pixel` (radians), with a margin.
    fn covering(
        eye: Option<Eye>,
        offset_m: f64,
        lon: (f64, f64),
        lat: (f64, f64),
        cap: bool,
        pixel: f64,
    ) -> Tile {
        let mid_lon = 0.5 * (lon.0 + lon.1);
        let (ahead, right) = forward_right(mid_lon);
        let origin = right * offset_m;
        let (forward, up) = if cap {
            let pole = if lat.0 > 0.0 { DVec3::Y } else { DVec3::NEG_Y };
            (pole, DVec3::NEG_Z)
        } else {
            // Below the caps the view is never vertical: its right is the horizontal one.
            let mid_lat = 0.5 * (lat.0 + lat.1);
            let forward = ahead * mid_lat.cos() + DVec3::Y * mid_lat.sin();
            (forward, right.cross(forward))
        };
        let right = forward.cross(up);
        // The region's outline, finely enough that its bulge between samples is below a pixel.
        let (mut tan_x, mut tan_y) = (0.0f64, 0.0f64);
        let steps = 32;
        for i in 0..=steps {
            for j in 0..=steps {
                let on_edge = i == 0 || i == steps || j == 0 || j == steps;
                if !on_edge {
                    continue;
                }
                let u = lon.0 + (lon.1 - lon.0) * f64::from(i) / f64::from(steps);
                let v = lat.0 + (lat.1 - lat.0) * f64::from(j) / f64::from(steps);
                let d = crate::equirect::dir_from_uv(u / TAU + 0.5, 0.5 - v / PI);
                let z = d.dot(forward).max(1e-6);
                tan_x = tan_x.max((d.dot(right) / z).abs());
                tan_y = tan_y.max((d.dot(up) / z).abs());
            }
        }
        // Across, the panorama's pixels are narrower by the cosine of the latitude nearest the
        // equator; a cap's rim needs the full density.
        let nearest_equator = if lat.0 * lat.1 <= 0.0 {
            0.0
        } else {
            lat.0.abs().min(lat.1.abs())
        };
        let across = if cap {
            pixel
        } else {
            pixel * nearest_equator.cos().max(0.05)
        };
        let height = (2.0 * tan_y / pixel + 2.0 * MARGIN_PX).ceil().max(2.0);
        let tan_y = tan_y * height / (height - 2.0 * MARGIN_PX);
        let width = (2.0 * tan_x / across + 2.0 * MARGIN_PX).ceil().max(2.0);
        let width = width.max((height * tan_x / tan_y).ceil());
        Tile {
            eye,
            origin,
            forward,
            up,
            tan_x: tan_y * width / height,
            tan_y,
            width: width as u32,
            height: height as u32,
        }
    }

    /// Continuous pixel coordinates (centres at integers) of where the camera sees `dir`;
    /// `None` behind it.
    pub fn pixel_of(&self, dir: DVec3) -> Option<(f64, f64)> {
        let z = dir.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let s = dir.dot(self.forward.cross(self.up)) / z;
        let t = dir.dot(self.up) / z;
        Some((
            (s / self.tan_x + 1.0) * 0.5 * f64::from(self.width) - 0.5,
            (1.0 - t / self.tan_y) * 0.5 * f64::from(self.height) - 0.5,
        ))
    }

    /// The unit direction of the centre of pixel `(x, y)`.
    pub fn dir_of(&self, x: u32, y: u32) -> DVec3 {
        let s = ((f64::from(x) + 0.5) / f64::from(self.width) * 2.0 - 1.0) * self.tan_x;
        let t = (1.0 - (f64::from(y) + 0.5) / f64::from(self.height) * 2.0) * self.tan_y;
        (self.forward + self.forward.cross(self.up) * s + self.up * t).normalize_or_zero()
    }
}

/// A row of tiles of one separation.
#[derive(Clone, Debug, PartialEq)]
struct Row {
    top: f64,
    bottom: f64,
    strips: usize,
    /// The index of its first tile (the left eye's, or the shared one's).
    first: usize,
    /// One set of tiles for both eyes.
    shared: bool,
}

/// The tiles of [`Ods::tiles`] and where each pixel of the two panoramas finds its tile.
#[derive(Clone, Debug, PartialEq)]
pub struct Tiling {
    eye: Equirect,
    pub tiles: Vec<Tile>,
    rows: Vec<Row>,
}

impl Tiling {
    /// The tile that holds `eye`'s pixel `(x, y)`.
    fn tile_of(&self, eye: Eye, x: u32, y: u32) -> usize {
        let lat = PI * (0.5 - (f64::from(y) + 0.5) / f64::from(self.eye.height));
        let lon = TAU * ((f64::from(x) + 0.5) / f64::from(self.eye.width) - 0.5);
        let row = self
            .rows
            .iter()
            .find(|r| lat >= r.bottom)
            .or(self.rows.last())
            .unwrap_or_else(|| unreachable!("a tiling has rows"));
        let strip = (((lon + PI) / TAU * row.strips as f64) as usize).min(row.strips - 1);
        let eye_offset = if row.shared || eye == Eye::Left {
            0
        } else {
            row.strips
        };
        row.first + eye_offset + strip
    }

    /// The tile that holds `eye`'s pixel `(x, y)` of its panorama.
    pub fn tile_for(&self, eye: Eye, x: u32, y: u32) -> &Tile {
        &self.tiles[self.tile_of(eye, x, y)]
    }

    /// The pixels rendered in all, against the two panoramas' own.
    pub fn pixel_ratio(&self) -> f64 {
        let rendered: f64 = self
            .tiles
            .iter()
            .map(|t| f64::from(t.width) * f64::from(t.height))
            .sum();
        rendered / (2.0 * self.eye.pixel_count() as f64)
    }

    /// Both eyes' panoramas, left on top, from the tiles' images (in [`Tiling::tiles`]' order,
    /// each its tile's size, rows top to bottom, x along the camera's right).
    pub fn assemble<T: Blend>(&self, images: &[Plane<T>]) -> Result<Plane<T>, OdsError> {
        let sizes_match = images.len() == self.tiles.len()
            && images
                .iter()
                .zip(&self.tiles)
                .all(|(i, t)| i.size() == (t.width, t.height));
        if !sizes_match {
            return Err(OdsError::Images {
                expected: self.tiles.len(),
                found: images.len(),
            });
        }
        let (w, h) = (self.eye.width, self.eye.height);
        Ok(Plane::from_fn(w, 2 * h, |x, y| {
            let (eye, y) = if y < h {
                (Eye::Left, y)
            } else {
                (Eye::Right, y - h)
            };
            let i = self.tile_of(eye, x, y);
            let tile = &self.tiles[i];
            let (px, py) = tile
                .pixel_of(self.eye.dir_from_pixel_f64(x, y))
                .unwrap_or((0.0, 0.0));
            let image = &images[i];
            // Clamped inside: sample_bilinear wraps in x.
            let px = px.clamp(0.0, f64::from(image.width() - 1));
            sample_bilinear(image, px, py)
        }))
    }
}

#[cfg(test)]
mod tests;

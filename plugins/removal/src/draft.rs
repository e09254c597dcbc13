//! The mask a user draws: brush strokes round on the sphere, boxes, and regions a click or a
//! box selected ([`crate::select`]), each marking what goes or what stays; a step back through
//! them; and the file it is saved as.
//!
//! The draft is an equirectangular mask at most [`DRAFT_WIDTH`] wide (the mask is resampled to
//! the photo when it is used, [`crate::mask::read_user_mask`]). A brush of angular radius `r` marks
//! the pixels whose direction lies within `r` of the brush's centre: a disc in the room, which
//! the panorama stretches in longitude towards the poles. It remembers the rectangle it changed
//! since it was last asked ([`MaskDraft::take_changed`]), so a view of it updates only that.

use std::path::Path;

use pano::Plane;

use crate::RemovalError;

/// The widest draft, pixels (0.18° a pixel: finer than the eye places a brush).
pub const DRAFT_WIDTH: u32 = 2048;
/// Steps back kept.
pub const HISTORY: usize = 24;

/// What a mark says about the pixels it covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// They go (white in the mask).
    Remove,
    /// They stay.
    Keep,
}

impl Mark {
    fn value(self) -> bool {
        self == Mark::Remove
    }
}

/// A rectangle of pixels, `[x0, y0, x1, y1)`.
pub type Rect = [u32; 4];

/// A mask being drawn.
#[derive(Clone, Debug)]
pub struct MaskDraft {
    mask: Plane<bool>,
    changed: Option<Rect>,
    history: Vec<Plane<bool>>,
}

impl MaskDraft {
    /// The size of a draft for a photo `width × height`: the photo's, or [`DRAFT_WIDTH`] wide
    /// at its aspect.
    pub fn size_for(width: u32, height: u32) -> (u32, u32) {
        if width <= DRAFT_WIDTH {
            return (width.max(1), height.max(1));
        }
        let h = (f64::from(height) * f64::from(DRAFT_WIDTH) / f64::from(width)).round();
        (DRAFT_WIDTH, (h as u32).max(1))
    }

    /// A draft of `width × height` starting from `start` (any size; a pixel goes where half
    /// or more of what it covers goes), or empty.
    pub fn new(width: u32, height: u32, start: Option<&Plane<f32>>) -> MaskDraft {
        let mask = match start {
            Some(s) => crate::mask::resample(s, width, height).map(|&v| v >= 0.5),
            None => Plane::filled(width, height, false),
        };
        MaskDraft {
            mask,
            changed: Some([0, 0, width, height]),
            history: Vec::new(),
        }
    }

    pub fn mask(&self) -> &Plane<bool> {
        &self.mask
    }

    /// The share of pixels that go.
    pub fn share(&self) -> f64 {
        crate::mask::share(&self.mask)
    }

    /// Keeps the draft as it is for [`MaskDraft::back`]; call once before each stroke, box or
    /// region.
    pub fn checkpoint(&mut self) {
        if self.history.len() == HISTORY {
            self.history.remove(0);
        }
        self.history.push(self.mask.clone());
    }

    /// Returns to the last checkpoint; `false` when there is none.
    pub fn back(&mut self) -> bool {
        let Some(previous) = self.history.pop() else {
            return false;
        };
        self.mask = previous;
        self.touch([0, 0, self.mask.width(), self.mask.height()]);
        true
    }

    pub fn can_go_back(&self) -> bool {
        !self.history.is_empty()
    }

    /// The rectangle changed since the last call, if any.
    pub fn take_changed(&mut self) -> Option<Rect> {
        self.changed.take()
    }

    fn touch(&mut self, r: Rect) {
        self.changed = Some(match self.changed {
            Some(c) => [
                c[0].min(r[0]),
                c[1].min(r[1]),
                c[2].max(r[2]),
                c[3].max(r[3]),
            ],
            None => r,
        });
    }

    /// Marks the disc of angular radius `radius` (radians) around pixel position `(x, y)`
    /// (pixel units, `x` wrapping in longitude).
    pub fn brush(&mut self, x: f32, y: f32, radius: f32, mark: Mark) {
        use std::f32::consts::PI;
        let (w, h) = self.mask.size();
        if !(x.is_finite() && y.is_finite() && radius.is_finite() && radius > 0.0) {
            return;
        }
        let latitude = |py: f32| (0.5 - py / h as f32) * PI;
        let (lat_c, cos_r) = (latitude(y), radius.min(PI).cos());
        let per_row = h as f32 / PI;
        let y0 = ((y - radius * per_row).floor().max(0.0)) as u32;
        let y1 = ((y + radius * per_row).ceil().max(0.0) as u32).min(h);
        let (mut xmin, mut xmax) = (u32::MAX, 0);
        for row in y0..y1 {
            let lat = latitude(row as f32 + 0.5);
            // cos d = sin φ₁ sin φ₂ + cos φ₁ cos φ₂ cos Δλ ≥ cos r, for the row's Δλ.
            let denominator = lat_c.cos() * lat.cos();
            let bound = (cos_r - lat_c.sin() * lat.sin()) / denominator.max(1e-9);
            let span = if bound <= -1.0 {
                PI
            } else if bound > 1.0 {
                continue;
            } else {
                bound.acos()
            };
            let half_px = span / (2.0 * PI) * w as f32;
            let (a, b) = ((x - half_px).round() as i64, (x + half_px).round() as i64);
            let columns = if b - a + 1 >= i64::from(w) {
                0..i64::from(w)
            } else {
                a..b + 1
            };
            for column in columns {
                let c = column.rem_euclid(i64::from(w)) as u32;
                self.mask.set(c, row, mark.value());
                xmin = xmin.min(c);
                xmax = xmax.max(c + 1);
            }
        }
        if xmax > xmin {
            self.touch([xmin, y0, xmax, y1]);
        }
    }

    /// Brushes from `from` to `to` (pixel positions), the short way round in longitude, in
    /// steps of a quarter of the brush's height so the stroke has no gaps.
    pub fn stroke(&mut self, from: [f32; 2], to: [f32; 2], radius: f32, mark: Mark) {
        let (w, h) = self.mask.size();
        let mut dx = to[0] - from[0];
        if dx.abs() > w as f32 / 2.0 {
            dx -= dx.signum() * w as f32;
        }
        let dy = to[1] - from[1];
        let step = (radius * h as f32 / std::f32::consts::PI / 4.0).max(0.5);
        let steps = ((dx.hypot(dy) / step).ceil() as usize).clamp(1, 100_000);
        for k in 0..=steps {
            let t = k as f32 / steps as f32;
            let x = (from[0] + t * dx).rem_euclid(w as f32);
            self.brush(x, from[1] + t * dy, radius, mark);
        }
    }

    /// Marks the box between corners `a` and `b` (pixel positions).
    pub fn rect(&mut self, a: [f32; 2], b: [f32; 2], mark: Mark) {
        let (w, h) = self.mask.size();
        let clamp = |v: f32, n: u32| {
            if v.is_finite() {
                v.clamp(0.0, n as f32) as u32
            } else {
                0
            }
        };
        let (x0, x1) = (clamp(a[0].min(b[0]), w), clamp(a[0].max(b[0]).ceil(), w));
        let (y0, y1) = (clamp(a[1].min(b[1]), h), clamp(a[1].max(b[1]).ceil(), h));
        for y in y0..y1 {
            for x in x0..x1 {
                self.mask.set(x, y, mark.value());
            }
        }
        if x1 > x0 && y1 > y0 {
            self.touch([x0, y0, x1, y1]);
        }
    }

    /// Marks what `region` (any size of the draft's aspect) holds, taken at the nearest pixel.
    pub fn region(&mut self, region: &Plane<bool>, mark: Mark) {
        let (w, h) = self.mask.size();
        let (mut lo, mut hi) = ([u32::MAX; 2], [0u32; 2]);
        for y in 0..h {
            for x in 0..w {
                if region.get_scaled(x, y, (w, h)) {
                    self.mask.set(x, y, mark.value());
                    lo = [lo[0].min(x), lo[1].min(y)];
                    hi = [hi[0].max(x + 1), hi[1].max(y + 1)];
                }
            }
        }
        if hi[0] > lo[0] {
            self.touch([lo[0], lo[1], hi[0], hi[1]]);
        }
    }

    /// Marks nothing to go.
    pub fn clear(&mut self) {
        let (w, h) = self.mask.size();
        self.mask = Plane::filled(w, h, false);
        self.touch([0, 0, w, h]);
    }

    /// The file name the draft is saved as beside a scene named `stem`: the same mask, the
    /// same name, so an edit that names it stays true when the user draws on (a new mask is a
    /// new file, and undoing returns to the old one, which is still there).
    pub fn file_name(&self, stem: &str) -> String {
        // FNV-1a over the size and the pixels.
        let mut hash = 0xcbf2_9ce4_8422_2325_u64;
        let (w, h) = self.mask.size();
        let bytes = w
            .to_le_bytes()
            .into_iter()
            .chain(h.to_le_bytes())
            .chain(self.mask.data().iter().map(|&m| u8::from(m)));
        for byte in bytes {
            hash ^= u64::from(byte);
            hash = hash.wrapping_mul(0x0100_0000_01b3);
        }
        format!("{stem}.mask-{:08x}.png", hash >> 32)
    }

    /// Writes the draft as a mask file (grey PNG, 255 = remove), atomically. Refuses a draft
    /// that marks nothing or everything: as a mask it would be refused when read.
    pub fn save(&self, path: &Path) -> Result<(), RemovalError> {
        let count = self.mask.data().iter().filter(|&&m| m).count();
        if count == 0 {
            return Err(RemovalError::MaskEmpty {
                path: path.to_owned(),
            });
        }
        if count == self.mask.data().len() {
            return Err(RemovalError::MaskFull {
                path: path.to_owned(),
            });
        }
        pano::image_io::write_gray8_png(path, &self.mask.map(|&m| if m { 255 } else { 0 }))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn direction(x: f32, y: f32, w: u32, h: u32) -> [f32; 3] {
        use std::f32::consts::PI;
        let lon = x / w as f32 * 2.0 * PI;
        let lat = (0.5 - y / h as f32) * PI;
        [lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin()]
    }

    /// The brush marks exactly the pixels within its angle, at the equator, near a pole and
    /// across the seam.
    #[test]
    fn a_brush_is_a_disc_on_the_sphere() {
        let (w, h) = (512, 256);
        let radius = 0.2;
        for (x, y) in [(256.0, 128.0), (100.0, 20.0), (3.0, 170.0), (300.0, 1.0)] {
            let mut draft = MaskDraft::new(w, h, None);
            draft.brush(x, y, radius, Mark::Remove);
            let centre = direction(x, y, w, h);
            let mut wrong = 0;
            let mut marked = 0;
            for py in 0..h {
                for px in 0..w {
                    let d = direction(px as f32 + 0.5, py as f32 + 0.5, w, h);
                    let cos = centre[0] * d[0] + centre[1] * d[1] + centre[2] * d[2];
                    let inside = cos.clamp(-1.0, 1.0).acos();
                    let got = draft.mask().get(px, py);
                    marked += usize::from(got);
                    // Pixels well inside or well outside must agree; the rim may round.
                    let margin = 1.5 * std::f32::consts::PI / h as f32;
                    if (inside < radius - margin && !got) || (inside > radius + margin && got) {
                        wrong += 1;
                    }
                }
            }
            assert_eq!(wrong, 0, "brush at ({x}, {y})");
            assert!(marked > 100, "brush at ({x}, {y}) marked {marked}");
        }
    }

    /// A brush over the pole marks whole rows; a bad position or radius marks nothing.
    #[test]
    fn brushes_at_the_pole_and_bad_brushes() {
        let mut draft = MaskDraft::new(512, 256, None);
        draft.take_changed();
        draft.brush(10.0, 0.0, 0.1, Mark::Remove);
        assert!((0..512).all(|x| draft.mask().get(x, 0)));
        draft.clear();
        draft.take_changed();
        for (x, y, r) in [
            (f32::NAN, 10.0, 0.1),
            (10.0, f32::INFINITY, 0.1),
            (10.0, 10.0, 0.0),
            (10.0, 10.0, -1.0),
            (10.0, -500.0, 0.1),
        ] {
            draft.brush(x, y, r, Mark::Remove);
        }
        assert_eq!(draft.share(), 0.0);
        assert_eq!(draft.take_changed(), None);
    }

    /// A stroke leaves no gaps; keep takes back what remove marked; a step back undoes one
    /// stroke; the changed rectangle covers the stroke.
    #[test]
    fn strokes_keep_and_steps_back() {
        let mut draft = MaskDraft::new(1024, 512, None);
        draft.take_changed();
        draft.checkpoint();
        draft.stroke([100.0, 256.0], [900.0, 256.0], 0.02, Mark::Remove);
        // The short way round: from 100 leftwards across the seam to 900.
        assert!(draft.mask().get(50, 256) && draft.mask().get(1000, 256));
        assert!(!draft.mask().get(500, 256));
        let changed = draft.take_changed().unwrap();
        assert_eq!((changed[0], changed[2]), (0, 1024));
        draft.checkpoint();
        draft.brush(50.0, 256.0, 0.05, Mark::Keep);
        assert!(!draft.mask().get(50, 256));
        assert!(draft.back());
        assert!(draft.mask().get(50, 256));
        assert!(draft.back());
        assert_eq!(draft.share(), 0.0);
        assert!(!draft.back());
    }

    #[test]
    fn boxes_regions_and_starts() {
        let mut draft = MaskDraft::new(200, 100, None);
        draft.rect([150.0, 90.0], [50.0, 10.0], Mark::Remove);
        assert!(
            (draft.share() - 0.8 * 0.5).abs() < 1e-9,
            "{}",
            draft.share()
        );
        draft.rect([10.0, f32::NAN], [20.0, 50.0], Mark::Keep);
        assert!(
            (draft.share() - 0.4).abs() < 1e-9,
            "a box with a NaN corner marks nothing"
        );
        draft.rect([-50.0, -50.0], [1e9, 1e9], Mark::Keep);
        assert_eq!(
            draft.share(),
            0.0,
            "a box past the edges is clamped to them"
        );
        let region = Plane::from_fn(100, 50, |x, _| x < 50);
        draft.region(&region, Mark::Remove);
        assert!((draft.share() - 0.5).abs() < 1e-9);
        // A start of another size.
        let start = Plane::from_fn(400, 200, |x, _| if x < 100 { 1.0 } else { 0.0 });
        let started = MaskDraft::new(200, 100, Some(&start));
        assert!((started.share() - 0.25).abs() < 1e-9);
        assert_eq!(
            MaskDraft::size_for(8192, 4096),
            (DRAFT_WIDTH, DRAFT_WIDTH / 2)
        );
        assert_eq!(MaskDraft::size_for(1000, 500), (1000, 500));
    }

    /// The name follows the pixels; the file reads back as the same mask; an empty or a full
    /// draft is refused and writes nothing.
    #[test]
    fn saving_names_by_content_and_refuses_empty_and_full() {
        let dir = std::env::temp_dir().join(format!("vispi-draft-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut draft = MaskDraft::new(64, 32, None);
        let empty_name = draft.file_name("room");
        assert!(matches!(
            draft.save(&dir.join(&empty_name)),
            Err(RemovalError::MaskEmpty { .. })
        ));
        draft.rect([0.0, 0.0], [64.0, 32.0], Mark::Remove);
        assert!(matches!(
            draft.save(&dir.join("full.png")),
            Err(RemovalError::MaskFull { .. })
        ));
        draft.rect([0.0, 0.0], [32.0, 32.0], Mark::Keep);
        let name = draft.file_name("room");
        assert!(
            name.starts_with("room.mask-") && name.ends_with(".png"),
            "{name}"
        );
        assert_ne!(name, empty_name);
        let path = dir.join(&name);
        draft.save(&path).unwrap();
        let read = crate::mask::read_user_mask(&path, 64, 32).unwrap();
        assert!(
            read.data()
                .iter()
                .zip(draft.mask().data())
                .all(|(&r, &m)| (r >= 0.5) == m)
        );
        assert!(!dir.join("full.png").exists() && !dir.join(&empty_name).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! From seeds to folders: one synthetic sample (a room, both renders, the bundle, the truth), and
//! a data set of many with a train/val/test split.
//!
//! A data set of seed `S` names its rooms `room_00000, room_00001, …`; room `i` is generated and
//! rendered from [`room_seed`]`(S, i)` alone, so the first ten rooms of a 2,000-room set are the
//! ten rooms of a 10-room set, and the split of room `i` (80 % train, 10 % val, 10 % test, by a
//! hash of its seed) does not depend on the count either.

use std::path::Path;

use glam::Vec3;
use pano::{Bundle, BundleDir, Plane};

use crate::error::SynthError;
use crate::generate::{Generated, generate};
use crate::render::{RenderConfig, Rendering, mix64, render};
use crate::truth::Truth;

/// Largest panorama height accepted (16K × 8K is beyond any training set this feeds).
pub const MAX_HEIGHT: u32 = 8192;
/// Smallest height: below 8 rows a panorama holds no room.
pub const MIN_HEIGHT: u32 = 8;

/// Image size of a data set, parsed from `HEIGHTxWIDTH`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size {
    pub width: u32,
    pub height: u32,
}

impl Size {
    /// Parses `"256x512"` (height 256, width 512). Width must be twice the height.
    pub fn parse(text: &str) -> Result<Size, SynthError> {
        let bad = |reason: &str| SynthError::BadSize {
            text: text.to_owned(),
            reason: reason.to_owned(),
        };
        let (h, w) = text
            .trim()
            .split_once(['x', 'X', '×'])
            .ok_or_else(|| bad("no 'x' between height and width"))?;
        let parse = |s: &str, what: &str| {
            s.trim()
                .parse::<u32>()
                .map_err(|_| bad(&format!("{what} {s:?} is not a whole number")))
        };
        let (height, width) = (parse(h, "height")?, parse(w, "width")?);
        if u64::from(width) != 2 * u64::from(height) {
            return Err(bad(&format!(
                "width {width} is not twice the height {height}"
            )));
        }
        if !(MIN_HEIGHT..=MAX_HEIGHT).contains(&height) {
            return Err(bad(&format!(
                "height {height} is outside {MIN_HEIGHT}..={MAX_HEIGHT}"
            )));
        }
        Ok(Size { width, height })
    }
}

impl std::fmt::Display for Size {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.height, self.width)
    }
}

/// How each sample of a data set is rendered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    pub size: Size,
    pub samples_per_pixel: u32,
    pub bounces: u32,
    /// Also write `rgb.exr` and `empty.exr` (linear, exposed, not tone-mapped).
    pub hdr: bool,
}

impl Options {
    pub fn new(size: Size) -> Self {
        let defaults = RenderConfig::new(size.width, size.height, 0);
        Options {
            size,
            samples_per_pixel: defaults.samples_per_pixel,
            bounces: defaults.bounces,
            hdr: false,
        }
    }
}

/// One rendered room.
#[derive(Clone, Debug)]
pub struct Sample {
    pub seed: u64,
    pub generated: Generated,
    pub rendering: Rendering,
    pub truth: Truth,
}

/// Generates and renders the room of `seed`.
pub fn synthesize(seed: u64, options: &Options) -> Sample {
    let generated = generate(seed);
    let config = RenderConfig {
        samples_per_pixel: options.samples_per_pixel,
        bounces: options.bounces,
        ..RenderConfig::new(options.size.width, options.size.height, seed)
    };
    let rendering = render(&generated.room, &config);
    let truth = Truth::new(
        seed,
        &generated,
        config.width,
        config.height,
        config.samples_per_pixel.max(1),
        config.bounces,
        rendering.exposure,
    );
    Sample {
        seed,
        generated,
        rendering,
        truth,
    }
}

impl Sample {
    pub fn bundle(&self) -> Bundle {
        self.rendering.bundle()
    }

    /// Writes the bundle, `truth.ron` and, with `hdr`, `rgb.exr` and `empty.exr` into `dir`
    /// (created when missing). Every file is written atomically.
    pub fn save(&self, dir: &Path, hdr: bool) -> Result<(), SynthError> {
        let bundle_dir = BundleDir::create(dir)?;
        self.bundle().save(&bundle_dir)?;
        write_atomic(&dir.join("truth.ron"), self.truth.to_ron()?.as_bytes())?;
        if hdr {
            let e = self.rendering.exposure;
            write_hdr(&dir.join("rgb.exr"), &self.rendering.full.radiance, e)?;
            write_hdr(&dir.join("empty.exr"), &self.rendering.empty.radiance, e)?;
        }
        Ok(())
    }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SynthError> {
    pano::atomic::write(path, bytes).map_err(|e| SynthError::io(path, e))
}

/// Linear exposed radiance as a float32 RGB EXR.
fn write_hdr(path: &Path, radiance: &Plane<Vec3>, exposure: f32) -> Result<(), SynthError> {
    let (w, h) = radiance.size();
    pano::atomic::write_with(path, |tmp| {
        exr::prelude::write_rgb_file(tmp, w as usize, h as usize, |x, y| {
            let c = radiance.get(x as u32, y as u32) * exposure;
            (c.x, c.y, c.z)
        })
    })
    .map_err(|e| match e {
        exr::error::Error::Io(e) => SynthError::io(path, e),
        e => SynthError::Encode {
            what: "an HDR EXR",
            reason: e.to_string(),
        },
    })
}

/// The seed of room `index` of the data set of `seed`.
pub fn room_seed(seed: u64, index: u64) -> u64 {
    mix64(seed ^ mix64(index.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15)))
}

/// The folder name of room `index`.
pub fn room_name(index: u64) -> String {
    format!("room_{index:05}")
}

/// Which split a room belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Split {
    Train,
    Val,
    Test,
}

impl Split {
    /// 80 / 10 / 10 by a hash of the room's seed.
    pub fn of(room_seed: u64) -> Split {
        match mix64(room_seed ^ 0x5EED_5EED_5EED_5EED) % 10 {
            0 => Split::Val,
            1 => Split::Test,
            _ => Split::Train,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Test => "test",
        }
    }
}

/// The file, in the data set's folder, listing each room and its split.
pub const SPLIT_FILE: &str = "split.txt";

/// Writes room 0 of data set `seed` as one bundle straight into `out` (no room folder, no split
/// file): the same bytes as `out/room_00000` of [`write_dataset`] with that seed.
pub fn write_single(out: &Path, seed: u64, options: &Options) -> Result<(), SynthError> {
    refuse_file(out)?;
    synthesize(room_seed(seed, 0), options).save(out, options.hdr)
}

fn refuse_file(out: &Path) -> Result<(), SynthError> {
    if out.exists() && !out.is_dir() {
        return Err(SynthError::BadArgument {
            what: "the output",
            expected: "a folder (missing folders are created)",
            found: format!("{}, which is a file", out.display()),
        });
    }
    Ok(())
}

/// The rooms of `0..count` in data set `seed` that belong to `only` (all of them when `None`).
pub fn rooms_of(count: u64, seed: u64, only: Option<Split>) -> Vec<u64> {
    (0..count)
        .filter(|&i| only.is_none_or(|split| Split::of(room_seed(seed, i)) == split))
        .collect()
}

/// Writes rooms `0..count` of data set `seed` under `out` (one folder per room) and
/// [`SPLIT_FILE`]; with `only`, just the rooms of that split (the same folders and bytes as in
/// the whole set: a test split at more samples per pixel without rendering the training rooms).
/// `on_room` is called after each room is written (for progress).
pub fn write_dataset(
    out: &Path,
    count: u64,
    seed: u64,
    only: Option<Split>,
    options: &Options,
    mut on_room: impl FnMut(u64),
) -> Result<(), SynthError> {
    if count == 0 {
        return Err(SynthError::BadArgument {
            what: "--count",
            expected: "at least 1",
            found: "0".into(),
        });
    }
    // Refuses an output path that exists as a file before any rendering.
    refuse_file(out)?;
    BundleDir::create(out)?;
    let mut split = String::from("# room split (train 80 %, val 10 %, test 10 %)\n");
    for index in rooms_of(count, seed, only) {
        let s = room_seed(seed, index);
        let name = room_name(index);
        synthesize(s, options).save(&out.join(&name), options.hdr)?;
        split.push_str(&format!("{name} {}\n", Split::of(s).name()));
        on_room(index);
    }
    write_atomic(&out.join(SPLIT_FILE), split.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use pano::Blame as _;

    #[test]
    fn sizes_parse_as_height_by_width() {
        assert_eq!(
            Size::parse("256x512").unwrap(),
            Size {
                width: 512,
                height: 256
            }
        );
        assert_eq!(Size::parse(" 8X16 ").unwrap().width, 16);
        for bad in [
            "512x256",
            "256",
            "x512",
            "256x",
            "-8x-16",
            "axb",
            "4x8",
            "9000x18000",
            "",
        ] {
            let err = Size::parse(bad).unwrap_err();
            assert!(err.is_bad_input(), "{bad}: {err}");
            assert!(err.to_string().contains("HEIGHTxWIDTH"), "{err}");
        }
    }

    #[test]
    fn splits_are_stable_and_roughly_80_10_10() {
        let mut counts = [0usize; 3];
        for i in 0..2000 {
            counts[Split::of(room_seed(1, i)) as usize] += 1;
        }
        assert!((1500..1700).contains(&counts[0]), "{counts:?}");
        assert!(
            (150..260).contains(&counts[1]) && (150..260).contains(&counts[2]),
            "{counts:?}"
        );
        assert_eq!(room_seed(3, 7), room_seed(3, 7));
        assert_ne!(room_seed(3, 7), room_seed(4, 7));
    }
}

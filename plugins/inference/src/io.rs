//! Reading the photograph and writing the inferred bundle.

use std::path::Path;

use pano::{Bundle, BundleDir, Plane, Signal, image_io};

use crate::InferenceError;

/// An equirectangular panorama (PNG or JPEG, width = 2 × height) as sRGB.
pub fn read_panorama(path: &Path) -> Result<Plane<[u8; 3]>, InferenceError> {
    let rgb = image_io::read_rgb8(path)?;
    pano::bundle::check_equirect(path, rgb.width(), rgb.height())?;
    Ok(rgb)
}

/// Writes the signals of `bundle` into `out` (created when missing; each file atomically) with
/// the photograph as `rgb.png`: when `panorama` names the file `rgb` was read from unchanged and
/// it is an 8-bit RGB PNG, it is copied byte for byte; otherwise `rgb` is encoded. `bundle` is
/// left as it was.
pub fn write_bundle(
    out: &Path,
    panorama: Option<&Path>,
    rgb: &Plane<[u8; 3]>,
    bundle: &mut Bundle,
) -> Result<BundleDir, InferenceError> {
    let dir = BundleDir::create(out)?;
    // The photograph is written below, not by `save`: take it out rather than copy every signal.
    let photo = bundle.rgb.take();
    let saved = bundle.save(&dir);
    bundle.rgb = photo;
    saved?;
    let dst = dir.path(Signal::Rgb);
    match panorama.filter(|p| is_rgb8_png(p)) {
        Some(panorama) => {
            let bytes = std::fs::read(panorama).map_err(|e| pano::PanoError::io(panorama, e))?;
            image_io::write_atomically(&dst, |tmp| {
                std::fs::write(tmp, &bytes).map_err(|e| e.to_string())
            })?;
        }
        None => image_io::write_rgb8_png(&dst, rgb, image_io::Compression::Small)?,
    }
    Ok(dir)
}

/// Whether `path` is an 8-bit RGB PNG, so that a byte copy reads back as the same image.
fn is_rgb8_png(path: &Path) -> bool {
    let Ok(file) = std::fs::File::open(path) else {
        return false;
    };
    png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .is_ok_and(|r| {
            let info = r.info();
            info.color_type == png::ColorType::Rgb && info.bit_depth == png::BitDepth::Eight
        })
}

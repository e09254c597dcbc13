//! Decoding and encoding single image files into [`Plane`]s, with errors that name the file.
//! Writes are atomic: a file is written beside its destination under a temporary name and renamed
//! over it, so a failed or interrupted write never leaves a half-written signal behind. The
//! writers are public so that every crate saves its outputs the same way.

use std::fs;
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;

use exr::prelude::{self as exrs, ReadChannels, ReadLayers, WritableImage};
use image::{ImageReader, Limits};

use crate::error::PanoError;
use crate::plane::Plane;

/// The largest panorama read, 32768×16384 (536 M pixels, 1.6 GB as 8-bit RGB). Real 360° cameras
/// top out near 16384×8192 (11K–16K models), which decodes in about 0.4 GB.
pub const MAX_WIDTH: u32 = 32768;
pub const MAX_HEIGHT: u32 = 16384;

/// The container format of a file, from its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Format {
    Png,
    Jpeg,
    Exr,
}

impl Format {
    pub(crate) fn of(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(Format::Png),
            "jpg" | "jpeg" => Some(Format::Jpeg),
            "exr" => Some(Format::Exr),
            _ => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Format::Png => "PNG",
            Format::Jpeg => "JPEG",
            Format::Exr => "OpenEXR",
        }
    }
}

fn format_of(path: &Path) -> Result<Format, PanoError> {
    Format::of(path).ok_or_else(|| PanoError::Invalid {
        path: path.to_owned(),
        reason: "unknown image type; expected .png, .jpg/.jpeg or .exr".into(),
    })
}

fn decode_error(path: &Path, format: Format, reason: impl ToString) -> PanoError {
    PanoError::Decode {
        path: path.to_owned(),
        format: format.name(),
        reason: reason.to_string(),
    }
}

fn check_limits(path: &Path, width: u32, height: u32) -> Result<(), PanoError> {
    if width > MAX_WIDTH || height > MAX_HEIGHT {
        return Err(PanoError::TooLarge {
            path: path.to_owned(),
            width,
            height,
            max_width: MAX_WIDTH,
            max_height: MAX_HEIGHT,
        });
    }
    Ok(())
}

/// A reader for a PNG or JPEG file; `decoding` sets the memory limits a full decode needs (a
/// header-only read needs none, and must not be refused for the size it is about to report).
fn open_reader(path: &Path, decoding: bool) -> Result<ImageReader<BufReader<fs::File>>, PanoError> {
    let format = format_of(path)?;
    let file = fs::File::open(path).map_err(|e| PanoError::io(path, e))?;
    let mut reader = ImageReader::new(BufReader::new(file));
    reader.set_format(match format {
        Format::Png => image::ImageFormat::Png,
        Format::Jpeg => image::ImageFormat::Jpeg,
        Format::Exr => {
            return Err(PanoError::Invalid {
                path: path.to_owned(),
                reason: "expected an 8-bit PNG or JPEG image, found an OpenEXR file".into(),
            });
        }
    });
    if !decoding {
        reader.no_limits();
        return Ok(reader);
    }
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_WIDTH);
    limits.max_image_height = Some(MAX_HEIGHT);
    // RGBA16 at the largest size, plus headroom for the decoder.
    limits.max_alloc = Some(u64::from(MAX_WIDTH) * u64::from(MAX_HEIGHT) * 8 + (64 << 20));
    reader.limits(limits);
    Ok(reader)
}

/// Width and height of a PNG, JPEG or EXR file, read from its header only.
pub(crate) fn dimensions(path: &Path) -> Result<(u32, u32), PanoError> {
    let format = format_of(path)?;
    let (width, height) = if format == Format::Exr {
        let meta =
            exr::meta::MetaData::read_from_file(path, false).map_err(|e| exr_error(path, e))?;
        let header = meta
            .headers
            .first()
            .ok_or_else(|| decode_error(path, format, "no image layer"))?;
        let size = header.layer_size;
        (
            u32::try_from(size.width()).unwrap_or(u32::MAX),
            u32::try_from(size.height()).unwrap_or(u32::MAX),
        )
    } else {
        open_reader(path, false)?
            .into_dimensions()
            .map_err(|e| image_error(path, format, e))?
    };
    check_limits(path, width, height)?;
    Ok((width, height))
}

fn image_error(path: &Path, format: Format, e: image::ImageError) -> PanoError {
    match e {
        image::ImageError::IoError(io) if io.kind() != std::io::ErrorKind::UnexpectedEof => {
            PanoError::io(path, io)
        }
        other => decode_error(path, format, other),
    }
}

fn exr_error(path: &Path, e: exr::error::Error) -> PanoError {
    match e {
        exr::error::Error::Io(io) if io.kind() == std::io::ErrorKind::NotFound => {
            PanoError::io(path, io)
        }
        other => decode_error(path, Format::Exr, other),
    }
}

/// Refuses a header that claims more pixels than the file could hold, before anything is
/// allocated for them (a file cut short, or forged). The bounds are the formats' own: deflate
/// (PNG, EXR's ZIP) expands at most 1032:1, so a PNG holds at most 1100 bytes of raw rows a byte
/// of file; a JPEG's DC scan takes at least one bit an 8×8 block of luma, so at most 512 pixels a
/// byte; of EXR's codecs (those the `exr` crate reads) ZIP packs at most 516 half-float samples
/// into a byte and PIZ's run codes about 200, so 1024 pixels a byte is generous. (4096, the
/// first bound, let a 163 KB file claim 30000×15000 and the reader allocate 1.8 GB: found by
/// fuzzing.)
fn check_plausible(path: &Path, format: Format, width: u32, height: u32) -> Result<(), PanoError> {
    let len = fs::metadata(path)
        .map_err(|e| PanoError::io(path, e))?
        .len();
    let pixels = u64::from(width) * u64::from(height);
    let possible = match format {
        Format::Png => {
            // IHDR: bit depth and colour type at bytes 24 and 25.
            let mut head = [0u8; 26];
            let bits_per_pixel = fs::File::open(path)
                .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
                .ok()
                .map(|()| {
                    let channels = match head[25] {
                        2 => 3,
                        4 => 2,
                        6 => 4,
                        _ => 1,
                    };
                    u64::from(head[24]).max(1) * channels
                });
            let Some(bpp) = bits_per_pixel else {
                return Ok(()); // Too short for a header: the decoder says why.
            };
            let raw = (u64::from(width) * bpp).div_ceil(8).saturating_add(1) * u64::from(height);
            len.saturating_mul(1100) >= raw
        }
        Format::Jpeg => len.saturating_mul(512) >= pixels,
        Format::Exr => len.saturating_mul(1024) >= pixels,
    };
    if possible {
        return Ok(());
    }
    Err(PanoError::Invalid {
        path: path.to_owned(),
        reason: format!(
            "the header claims {width}×{height} pixels, more than a {len}-byte {} file can \
             hold: it is cut short or damaged",
            format.name()
        ),
    })
}

fn decode(path: &Path) -> Result<image::DynamicImage, PanoError> {
    let format = format_of(path)?;
    let (width, height) = dimensions(path)?;
    check_plausible(path, format, width, height)?;
    open_reader(path, true)?
        .decode()
        .map_err(|e| image_error(path, format, e))
}

/// An 8-bit colour image (PNG or JPEG) as sRGB-encoded RGB; grey is expanded and alpha dropped.
/// 16-bit images are reduced to 8 bits.
pub fn read_rgb8(path: &Path) -> Result<Plane<[u8; 3]>, PanoError> {
    let rgb = decode(path)?.into_rgb8();
    let (w, h) = rgb.dimensions();
    let data = rgb
        .into_raw()
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    Plane::from_vec(w, h, data).ok_or_else(|| decode_error(path, Format::Png, "short pixel buffer"))
}

/// An 8-bit single-channel image (labels, masks). Anything else is refused: converting colour to
/// grey would silently turn a colour-coded label image into wrong ids.
pub fn read_gray8(path: &Path, what: &str) -> Result<Plane<u8>, PanoError> {
    let img = decode(path)?;
    let color = img.color();
    let image::DynamicImage::ImageLuma8(gray) = img else {
        return Err(PanoError::Invalid {
            path: path.to_owned(),
            reason: format!(
                "expected an 8-bit single-channel (grey) image of {what}, found {color:?}"
            ),
        });
    };
    let (w, h) = gray.dimensions();
    Plane::from_vec(w, h, gray.into_raw())
        .ok_or_else(|| decode_error(path, Format::Png, "short pixel buffer"))
}

/// The channels `names` of the first layer of an EXR file, converted to f32, in the order asked.
/// `alternatives` lists other accepted channel sets: the first set fully present is returned.
pub(crate) fn read_exr_channels(
    path: &Path,
    alternatives: &[&[&str]],
) -> Result<Vec<Plane<f32>>, PanoError> {
    let (width, height) = dimensions(path)?;
    check_plausible(path, Format::Exr, width, height)?;
    let image = exrs::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| exr_error(path, e))?;
    let layer = &image.layer_data;
    let (w, h) = (layer.size.width(), layer.size.height());
    let (w32, h32) = (
        u32::try_from(w).unwrap_or(u32::MAX),
        u32::try_from(h).unwrap_or(u32::MAX),
    );
    check_limits(path, w32, h32)?;
    let channels = &layer.channel_data.list;
    let find = |name: &str| channels.iter().find(|c| c.name.to_string() == name);
    for names in alternatives {
        if names.iter().all(|n| find(n).is_some()) {
            return names
                .iter()
                .map(|n| {
                    let samples: Vec<f32> = find(n)
                        .map(|c| c.sample_data.values_as_f32().collect())
                        .unwrap_or_default();
                    Plane::from_vec(w32, h32, samples)
                        .ok_or_else(|| decode_error(path, Format::Exr, "short channel"))
                })
                .collect();
        }
    }
    Err(PanoError::MissingChannels {
        path: path.to_owned(),
        expected: alternatives
            .iter()
            .map(|names| names.join(","))
            .collect::<Vec<_>>()
            .join(" or "),
        found: channels
            .iter()
            .map(|c| c.name.to_string())
            .collect::<Vec<_>>()
            .join(","),
    })
}

/// How hard the writers compress. Bundles use `Small` (their bytes are part of what `synth`
/// promises); previews written on every run use `Fast`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// PNG default deflate; EXR ZIP over 16 scan lines.
    Small,
    /// PNG fast deflate with the Sub filter; EXR run-length tiles.
    Fast,
}

/// Writes through [`crate::atomic`]: `write` makes the file at the temporary path it is given.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), PanoError> {
    crate::atomic::write_with(path, |tmp| write(tmp).map_err(std::io::Error::other)).map_err(|e| {
        PanoError::Encode {
            path: path.to_owned(),
            reason: e.to_string(),
        }
    })
}

/// Writes `text` atomically.
pub fn write_text(path: &Path, text: &str) -> Result<(), PanoError> {
    write_atomically(path, |tmp| fs::write(tmp, text).map_err(|e| e.to_string()))
}

fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    bytes: &[u8],
    color: image::ExtendedColorType,
    compression: Compression,
) -> Result<(), PanoError> {
    write_atomically(path, |tmp| {
        let file = fs::File::create(tmp).map_err(|e| e.to_string())?;
        let mut out = BufWriter::new(file);
        encode_png_into(&mut out, width, height, bytes, color, compression)
            .map_err(|e| e.to_string())?;
        out.flush().map_err(|e| e.to_string())
    })
}

/// An 8-bit sRGB colour PNG in memory (a texture to embed in a glTF binary, say).
pub fn encode_rgb8_png(
    plane: &Plane<[u8; 3]>,
    compression: Compression,
) -> Result<Vec<u8>, image::ImageError> {
    let bytes: Vec<u8> = plane.data().iter().flatten().copied().collect();
    let (w, h) = plane.size();
    let mut png = Vec::new();
    encode_png_into(
        &mut png,
        w,
        h,
        &bytes,
        image::ExtendedColorType::Rgb8,
        compression,
    )?;
    Ok(png)
}

/// The one PNG encoder every writer goes through.
fn encode_png_into(
    out: &mut impl Write,
    width: u32,
    height: u32,
    bytes: &[u8],
    color: image::ExtendedColorType,
    compression: Compression,
) -> Result<(), image::ImageError> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let encoder = match compression {
        Compression::Small => PngEncoder::new(out),
        Compression::Fast => {
            PngEncoder::new_with_quality(out, CompressionType::Fast, FilterType::Sub)
        }
    };
    image::ImageEncoder::write_image(encoder, bytes, width, height, color)
}

/// An 8-bit sRGB colour PNG.
pub fn write_rgb8_png(
    path: &Path,
    plane: &Plane<[u8; 3]>,
    compression: Compression,
) -> Result<(), PanoError> {
    let bytes: Vec<u8> = plane.data().iter().flatten().copied().collect();
    let (w, h) = plane.size();
    write_png(
        path,
        w,
        h,
        &bytes,
        image::ExtendedColorType::Rgb8,
        compression,
    )
}

/// An 8-bit sRGB colour PNG with straight alpha (0 = no data there).
pub fn write_rgba8_png(path: &Path, plane: &Plane<[u8; 4]>) -> Result<(), PanoError> {
    let bytes: Vec<u8> = plane.data().iter().flatten().copied().collect();
    let (w, h) = plane.size();
    write_png(
        path,
        w,
        h,
        &bytes,
        image::ExtendedColorType::Rgba8,
        Compression::Small,
    )
}

/// An 8-bit grey PNG (labels, masks).
pub fn write_gray8_png(path: &Path, plane: &Plane<u8>) -> Result<(), PanoError> {
    let (w, h) = plane.size();
    write_png(
        path,
        w,
        h,
        plane.data(),
        image::ExtendedColorType::L8,
        Compression::Small,
    )
}

/// Writes float32 channels of one size, each with its name, losslessly compressed.
pub fn write_exr(
    path: &Path,
    channels: &[(&str, &Plane<f32>)],
    compression: Compression,
) -> Result<(), PanoError> {
    let Some((_, first)) = channels.first() else {
        return Err(PanoError::Encode {
            path: path.to_owned(),
            reason: "no channels to write".into(),
        });
    };
    if let Some((name, _)) = channels.iter().find(|(_, p)| p.size() != first.size()) {
        return Err(PanoError::Encode {
            path: path.to_owned(),
            reason: format!("channel {name} differs in size from the first"),
        });
    }
    let size = (first.width() as usize, first.height() as usize);
    let list: exrs::SmallVec<[exrs::AnyChannel<exrs::FlatSamples>; 4]> = channels
        .iter()
        .map(|(name, plane)| {
            exrs::AnyChannel::new(*name, exrs::FlatSamples::F32(plane.data().to_vec()))
        })
        .collect();
    let layer = exrs::Layer::new(
        size,
        exrs::LayerAttributes::default(),
        match compression {
            Compression::Small => exrs::Encoding::SMALL_LOSSLESS,
            Compression::Fast => exrs::Encoding::FAST_LOSSLESS,
        },
        exrs::AnyChannels::sort(list),
    );
    let image = exrs::Image::from_layer(layer);
    write_atomically(path, |tmp| {
        image.write().to_file(tmp).map_err(|e| e.to_string())
    })
}

/// A 16-bit single-channel PNG (Structured3D's depth in millimetres).
pub(crate) fn read_gray16(path: &Path, what: &str) -> Result<Plane<u16>, PanoError> {
    let img = decode(path)?;
    let color = img.color();
    let image::DynamicImage::ImageLuma16(gray) = img else {
        return Err(PanoError::Invalid {
            path: path.to_owned(),
            reason: format!(
                "expected a 16-bit single-channel (grey) image of {what}, found {color:?}"
            ),
        });
    };
    let (w, h) = gray.dimensions();
    Plane::from_vec(w, h, gray.into_raw())
        .ok_or_else(|| decode_error(path, Format::Png, "short pixel buffer"))
}

/// An 8-bit PNG as stored indices: the palette indices of an indexed PNG, or the values of a grey
/// one. Colour PNGs are returned as `Err(rgb)` so the caller can map colours back to ids.
pub(crate) fn read_indices(path: &Path) -> Result<Result<Plane<u8>, Plane<[u8; 3]>>, PanoError> {
    let file = fs::File::open(path).map_err(|e| PanoError::io(path, e))?;
    let mut decoder = png::Decoder::new(BufReader::new(file));
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder
        .read_info()
        .map_err(|e| decode_error(path, Format::Png, e))?;
    let (color, depth) = reader.output_color_type();
    let (w, h) = (reader.info().width, reader.info().height);
    check_limits(path, w, h)?;
    if depth == png::BitDepth::Eight
        && matches!(color, png::ColorType::Indexed | png::ColorType::Grayscale)
    {
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| decode_error(path, Format::Png, "image too large"))?;
        let mut buf = vec![0; size];
        let info = reader
            .next_frame(&mut buf)
            .map_err(|e| decode_error(path, Format::Png, e))?;
        let mut data = Vec::with_capacity(w as usize * h as usize);
        for row in buf.chunks_exact(info.line_size).take(h as usize) {
            data.extend_from_slice(&row[..w as usize]);
        }
        return Plane::from_vec(w, h, data)
            .map(Ok)
            .ok_or_else(|| decode_error(path, Format::Png, "short pixel buffer"));
    }
    if matches!(color, png::ColorType::Rgb | png::ColorType::Rgba) {
        return read_rgb8(path).map(Err);
    }
    Err(PanoError::Invalid {
        path: path.to_owned(),
        reason: format!(
            "expected an 8-bit indexed, grey or RGB PNG of label ids, found {color:?} at {depth:?}"
        ),
    })
}

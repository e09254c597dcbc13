//! The loaders fuzzed, each with its seeds: the project's own files where it ships some, and
//! small ones made here (small inputs run fast, so more of them run).

use std::path::{Path, PathBuf};

use glam::Vec2;
use pano::{Bundle, BundleDir, Plane};

/// One loader under fuzzing.
#[derive(Debug)]
pub struct Target {
    pub name: &'static str,
    /// What it reads, for the report.
    pub what: &'static str,
    /// Whether its inputs are text (token-level mutations too).
    pub text: bool,
    pub seeds: fn() -> Vec<Vec<u8>>,
    /// Reads one input (a file in `scratch` where the loader takes a path); `Err` is a clean
    /// refusal, a panic a finding.
    pub run: fn(&[u8], &Path) -> Result<(), String>,
    /// Repairs what a mutation breaks that the format checks first (PNG's chunk checksums,
    /// GLB's length), so that mutations reach deeper.
    pub fixup: Option<fn(&mut [u8])>,
}

/// Every target, in the order the CI run takes them.
pub fn all() -> Vec<Target> {
    vec![
        Target {
            name: "scene",
            what: "scene files (RON)",
            text: true,
            seeds: scene_seeds,
            run: run_scene,
            fixup: None,
        },
        Target {
            name: "group",
            what: "furniture group files (RON)",
            text: true,
            seeds: group_seeds,
            run: run_group,
            fixup: None,
        },
        Target {
            name: "layout",
            what: "layout.ron, and the room built from it",
            text: true,
            seeds: layout_seeds,
            run: run_layout,
            fixup: None,
        },
        Target {
            name: "lights",
            what: "lights.ron",
            text: true,
            seeds: lights_seeds,
            run: run_lights,
            fixup: None,
        },
        Target {
            name: "recovery",
            what: "the editor's recovery files",
            text: true,
            seeds: recovery_seeds,
            run: run_recovery,
            fixup: None,
        },
        Target {
            name: "png",
            what: "PNG signals (rgb, semantic, mask) in a bundle",
            text: false,
            seeds: png_seeds,
            run: run_png,
            fixup: Some(fix_png_checksums),
        },
        Target {
            name: "jpeg",
            what: "JPEG panoramas",
            text: false,
            seeds: jpeg_seeds,
            run: run_jpeg,
            fixup: None,
        },
        Target {
            name: "exr",
            what: "OpenEXR signals (depth, normals) in a bundle",
            text: false,
            seeds: exr_seeds,
            run: run_exr,
            fixup: None,
        },
        Target {
            name: "glb",
            what: "glTF/GLB furniture",
            text: false,
            seeds: glb_seeds,
            run: run_glb,
            fixup: Some(fix_glb_length),
        },
        Target {
            name: "onnx",
            what: "the ONNX model contract check",
            text: false,
            seeds: onnx_seeds,
            run: run_onnx,
            fixup: None,
        },
    ]
}

/// The inputs that found a bug once (`regressions/TARGET-*.bin`): each run starts with them.
pub fn regressions(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let mut found: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(repo("plugins/fuzz/regressions"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(&format!("{target}-")))
        })
        .filter_map(|p| std::fs::read(&p).ok().map(|bytes| (p, bytes)))
        .collect();
    found.sort();
    found
}

/// Files whose header claims a huge picture (within VISPI's limits) with almost nothing behind
/// it: each must be refused before the picture is allocated (over [`crate::ALLOC_CAP`] here).
pub fn forged(target: &str) -> Vec<Vec<u8>> {
    let (w, h) = (30_000u32, 15_000u32);
    let mut out = Vec::new();
    match target {
        "png" => {
            for seed in png_seeds().into_iter().take(2) {
                let mut png = seed;
                png[16..20].copy_from_slice(&w.to_be_bytes());
                png[20..24].copy_from_slice(&h.to_be_bytes());
                fix_png_checksums(&mut png);
                out.push(png);
            }
        }
        "jpeg" => {
            for mut jpeg in jpeg_seeds() {
                // SOF0/SOF2: FF C0|C2, length, precision, height, width.
                if let Some(at) = jpeg
                    .windows(2)
                    .position(|m| m[0] == 0xff && (m[1] == 0xc0 || m[1] == 0xc2))
                    .filter(|&at| at + 9 <= jpeg.len())
                {
                    jpeg[at + 5..at + 7].copy_from_slice(&(h as u16).to_be_bytes());
                    jpeg[at + 7..at + 9].copy_from_slice(&(w as u16).to_be_bytes());
                    out.push(jpeg);
                }
            }
        }
        "exr" => {
            for mut exr in exr_seeds().into_iter().take(2) {
                // dataWindow and displayWindow: box2i of xMin, yMin, xMax, yMax.
                for name in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
                    if let Some(at) = exr.windows(name.len()).position(|n| n == name) {
                        let at = at + name.len() + 4;
                        if at + 16 <= exr.len() {
                            exr[at + 8..at + 12].copy_from_slice(&(w as i32 - 1).to_le_bytes());
                            exr[at + 12..at + 16].copy_from_slice(&(h as i32 - 1).to_le_bytes());
                        }
                    }
                }
                out.push(exr);
            }
        }
        _ => {}
    }
    out
}

/// The target called `name`.
pub fn by_name(name: &str) -> Option<Target> {
    all().into_iter().find(|t| t.name == name)
}

fn repo(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(relative)
}

/// The files of `folder` in the repository ending in `ext`.
fn files(folder: &str, ext: &str) -> Vec<Vec<u8>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(repo(folder))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    paths.sort();
    paths.iter().filter_map(|p| std::fs::read(p).ok()).collect()
}

fn text(input: &[u8]) -> Result<&str, String> {
    std::str::from_utf8(input).map_err(|e| e.to_string())
}

/// Writes `input` to `scratch/name` for a loader that takes a path.
fn staged(input: &[u8], scratch: &Path, name: &str) -> Result<PathBuf, String> {
    let path = scratch.join(name);
    std::fs::write(&path, input).map_err(|e| format!("cannot stage the input: {e}"))?;
    Ok(path)
}

/// What was read is written back to text that reads as the same text again.
fn round_trips<T>(
    value: &T,
    write: impl Fn(&T) -> String,
    read: impl Fn(&str) -> Result<T, String>,
) {
    let once = write(value);
    let again =
        read(&once).unwrap_or_else(|e| panic!("written text does not read back: {e}\n{once}"));
    assert_eq!(write(&again), once, "written text reads as something else");
}

fn piece(asset: &str, x: f32) -> scene::Piece {
    scene::Piece {
        asset: asset.into(),
        name: Some("a piece".into()),
        translation_m: [x, 0.0, -1.2],
        rotation_deg: [0.0, 30.0, 0.0],
        scale: [1.0, 1.2, 1.0],
        material: Some(scene::MaterialOverride {
            base_colour: Some([0.5, 0.4, 0.3, 1.0]),
            roughness: Some(0.6),
            f0: None,
        }),
    }
}

fn a_layout() -> room::Layout {
    let mut layout = room::Layout::rect(Vec2::new(-2.0, -1.5), Vec2::new(2.5, 1.8), -1.6, 1.1);
    layout.walls.insert(2, Vec2::new(2.5, 0.5));
    layout.walls.insert(3, Vec2::new(1.5, 0.5));
    layout
}

fn a_lights_file() -> lighting::LightsFile {
    let text = "(light_radius_m: 0.1, lights: [(colour: (3.0, 2.8, 2.5), position_m: (0.2, 1.0, \
                -0.5), axis: (0.0, -1.0, 0.0), sharpness: 2.0, decay: 1.5), (colour: (0.5, 0.5, \
                0.6), position_m: (-1.0, 0.5, 1.0), axis: (1.0, 0.0, 0.0), sharpness: 0.01, \
                decay: 0.0, enabled: false)], ambient: Constant((0.1, 0.1, 0.1)))";
    match lighting::LightsFile::from_ron(Path::new("seed"), text) {
        Ok(file) => file,
        Err(e) => panic!("the lights seed does not read: {e}"),
    }
}

fn a_scene() -> scene::SceneFile {
    let mut file = scene::SceneFile::new("../assets/bundles/demo");
    file.lights = Some(a_lights_file());
    file.camera_height_m = Some(1.6);
    file.layout = Some(a_layout());
    file.mask = Some("demo.mask-0123abcd.png".into());
    file.mask_replaces = true;
    file.furniture = vec![
        piece("../assets/furniture/chair.glb", 0.8),
        piece("../assets/furniture/sofa.glb", -1.0),
    ];
    file.cameras.push(scene::CameraBookmark {
        name: "door".into(),
        position_m: [0.0, 0.0, 1.0],
        yaw_deg: 45.0,
        pitch_deg: -10.0,
        fov_deg: 70.0,
    });
    file
}

fn scene_seeds() -> Vec<Vec<u8>> {
    let mut seeds = files("scenes", "ron");
    seeds.push(a_scene().to_ron().into_bytes());
    seeds
}

fn run_scene(input: &[u8], scratch: &Path) -> Result<(), String> {
    let path = scratch.join("scene.ron");
    let file = scene::SceneFile::from_ron(&path, text(input)?).map_err(|e| e.to_string())?;
    round_trips(&file, scene::SceneFile::to_ron, |t| {
        scene::SceneFile::from_ron(&path, t).map_err(|e| e.to_string())
    });
    // What opening does next: every path looked up.
    let opened = scene::Scene::at(&path, file);
    let _ = opened.missing.len();
    Ok(())
}

fn group_seeds() -> Vec<Vec<u8>> {
    let group = scene::group::GroupFile::new(vec![
        piece("../assets/furniture/bed.glb", 0.0),
        piece("../assets/furniture/side-table.glb", 1.3),
    ]);
    vec![group.to_ron().into_bytes()]
}

fn run_group(input: &[u8], scratch: &Path) -> Result<(), String> {
    let path = scratch.join("group.ron");
    let read = |t: &str| scene::group::GroupFile::from_ron(&path, t).map_err(|e| e.to_string());
    let group = read(text(input)?)?;
    round_trips(&group, scene::group::GroupFile::to_ron, read);
    Ok(())
}

fn layout_seeds() -> Vec<Vec<u8>> {
    let mut with_opening = a_layout();
    with_opening.manhattan = false;
    [a_layout(), with_opening]
        .iter()
        .filter_map(|l| room::build::layout_ron(l).ok())
        .map(String::into_bytes)
        .collect()
}

fn run_layout(input: &[u8], scratch: &Path) -> Result<(), String> {
    let path = staged(input, scratch, "layout.ron")?;
    let layout = room::build::read_layout(&path).map_err(|e| e.to_string())?;
    // What `vispi room` and the editor do with a layout they read.
    let _ = room::build::choose_geometry(room::Geometry::Auto, &layout);
    if layout.check().is_ok() {
        let mesh = room::shell::planar_mesh(&layout, None).map_err(|e| e.to_string())?;
        let _ = room::planar::planar_signals(&layout, 64);
        let _ = mesh;
    }
    Ok(())
}

fn lights_seeds() -> Vec<Vec<u8>> {
    vec![a_lights_file().to_ron().into_bytes()]
}

fn run_lights(input: &[u8], scratch: &Path) -> Result<(), String> {
    let path = scratch.join("lights.ron");
    let read = |t: &str| lighting::LightsFile::from_ron(&path, t).map_err(|e| e.to_string());
    let file = read(text(input)?)?;
    round_trips(&file, lighting::LightsFile::to_ron, read);
    let _ = file.lighting();
    Ok(())
}

fn recovery_seeds() -> Vec<Vec<u8>> {
    let file = editor::recovery::RecoveryFile {
        version: editor::recovery::RECOVERY_VERSION,
        scene: "/rooms/bedroom.ron".into(),
        file: a_scene(),
    };
    vec![file.to_ron().into_bytes()]
}

fn run_recovery(input: &[u8], _: &Path) -> Result<(), String> {
    let read = editor::recovery::RecoveryFile::from_ron;
    let file = read(text(input)?)?;
    round_trips(&file, editor::recovery::RecoveryFile::to_ron, read);
    Ok(())
}

/// A small equirectangular test picture, `w` × `w/2`.
fn picture(w: u32) -> Plane<[u8; 3]> {
    let h = w / 2;
    Plane::from_fn(w, h, |x, y| {
        [
            (x * 255 / w) as u8,
            (y * 255 / h) as u8,
            ((x ^ y) & 0xff) as u8,
        ]
    })
}

/// Files written here by the project's own writers, read back as seeds.
fn written(scratch_name: &str, write: impl Fn(&Path)) -> Vec<u8> {
    let dir = std::env::temp_dir().join(format!("vispi-fuzz-seed-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(scratch_name);
    write(&path);
    let bytes = std::fs::read(&path).unwrap_or_default();
    let _ = std::fs::remove_file(&path);
    bytes
}

fn png_seeds() -> Vec<Vec<u8>> {
    let mut seeds = vec![
        written("rgb.png", |p| {
            let _ =
                pano::image_io::write_rgb8_png(p, &picture(32), pano::image_io::Compression::Fast);
        }),
        written("mask.png", |p| {
            let mask = Plane::from_vec(32, 16, (0..512).map(|i| (i % 7 * 40) as u8).collect());
            if let Some(mask) = mask {
                let _ = pano::image_io::write_gray8_png(p, &mask);
            }
        }),
    ];
    let demo = repo("assets/bundles/demo");
    for name in ["mask.png", "semantic.png"] {
        seeds.extend(std::fs::read(demo.join(name)));
    }
    seeds.retain(|s| !s.is_empty());
    seeds
}

fn run_png(input: &[u8], scratch: &Path) -> Result<(), String> {
    let path = staged(input, scratch, "rgb.png")?;
    let colour = pano::image_io::read_rgb8(&path).map_err(|e| e.to_string());
    let grey = pano::image_io::read_gray8(&path, "a mask").map_err(|e| e.to_string());
    let bundle = BundleDir::open(scratch).and_then(|dir| Bundle::load_all(&dir));
    let _ = std::fs::remove_file(&path);
    if let Ok(plane) = &colour {
        assert!(
            plane.width() <= pano::image_io::MAX_WIDTH
                && plane.height() <= pano::image_io::MAX_HEIGHT
        );
    }
    colour.map(|_| ()).or(grey.map(|_| ()))?;
    bundle.map(|_| ()).map_err(|e| e.to_string())
}

fn jpeg_seeds() -> Vec<Vec<u8>> {
    let mut seeds: Vec<Vec<u8>> = files("assets/bundles/demo", "jpg");
    seeds.push(written("rgb.jpg", |p| {
        let pic = picture(64);
        let bytes: Vec<u8> = pic.data().iter().flatten().copied().collect();
        let _ = image_jpeg(p, &bytes, pic.width(), pic.height());
    }));
    seeds.retain(|s| !s.is_empty());
    seeds
}

/// VISPI writes no JPEG; cameras do. `image`'s encoder makes one as a camera would.
fn image_jpeg(path: &Path, rgb: &[u8], w: u32, h: u32) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut out = std::io::BufWriter::new(file);
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 90)
        .encode(rgb, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| e.to_string())
}

fn run_jpeg(input: &[u8], scratch: &Path) -> Result<(), String> {
    let path = staged(input, scratch, "rgb.jpg")?;
    let read = pano::image_io::read_rgb8(&path)
        .map(|_| ())
        .map_err(|e| e.to_string());
    let _ = std::fs::remove_file(&path);
    read
}

fn exr_seeds() -> Vec<Vec<u8>> {
    let depth = Plane::from_vec(
        32,
        16,
        (0..512).map(|i| 1.0 + (i % 32) as f32 * 0.1).collect(),
    );
    let mut seeds = Vec::new();
    for compression in [
        pano::image_io::Compression::Small,
        pano::image_io::Compression::Fast,
    ] {
        if let Some(depth) = &depth {
            seeds.push(written("depth.exr", |p| {
                let _ = pano::image_io::write_exr(p, &[("Y", depth)], compression);
            }));
        }
    }
    seeds.extend(std::fs::read(repo("assets/bundles/demo/normal.exr")));
    seeds.extend(std::fs::read(repo("assets/bundles/demo/depth.exr")));
    seeds.retain(|s| !s.is_empty());
    seeds
}

fn run_exr(input: &[u8], scratch: &Path) -> Result<(), String> {
    // Read as depth and as normals: one of them is what the seed was.
    let mut result = Err(String::new());
    for name in ["depth.exr", "normal.exr"] {
        let path = staged(input, scratch, name)?;
        let read = BundleDir::open(scratch).and_then(|dir| Bundle::load_all(&dir));
        let _ = std::fs::remove_file(&path);
        result = result.or(read.map(|_| ()).map_err(|e| e.to_string()));
    }
    result
}

fn glb_seeds() -> Vec<Vec<u8>> {
    let mut seeds = files("assets/furniture", "glb");
    // The smallest first: mutations of small files run fastest.
    seeds.sort_by_key(Vec::len);
    seeds.truncate(6);
    seeds
}

fn run_glb(input: &[u8], scratch: &Path) -> Result<(), String> {
    let path = staged(input, scratch, "piece.glb")?;
    let model = furniture::Model::load(&path).map_err(|e| e.to_string());
    let _ = std::fs::remove_file(&path);
    let model = model?;
    let (min, max) = model.bounds();
    let _ = (min, max, model.triangle_count());
    Ok(())
}

fn onnx_seeds() -> Vec<Vec<u8>> {
    vec![Vec::new(), vec![0; 16], (0..64).collect()]
}

/// A model description made from the input's bytes: the shipped model's, then changed as the
/// bytes say (names, element types, dimensions, metadata), as a broken export would be.
fn run_onnx(input: &[u8], _: &Path) -> Result<(), String> {
    use inference::contract::{CLASSES_KEY, Description, RESOLUTION_KEY, TensorInfo, check};
    let tensor = |name: &str, c: i64| TensorInfo {
        name: name.into(),
        element: "f32".into(),
        shape: vec![1, c, 128, 256],
    };
    let mut desc = Description {
        inputs: vec![tensor("rgb", 3)],
        outputs: vec![
            tensor("depth", 1),
            tensor("normal", 3),
            tensor("semantic", 3),
            tensor("albedo", 3),
            tensor("shading", 3),
            tensor("empty", 3),
            tensor("mask", 1),
        ],
        metadata: [
            (RESOLUTION_KEY.to_owned(), "128x256".to_owned()),
            (CLASSES_KEY.to_owned(), "1,2,22".to_owned()),
        ]
        .into(),
    };
    let words = [
        "rgb",
        "depth",
        "depht",
        "",
        "f16",
        "f32",
        "i64",
        "0x0",
        "128x256",
        "1x2",
        "-1x-2",
        "99999999999x1",
        "128x",
        "x",
        "1,1",
        "41",
        "0,40",
        "255",
        "1,,2",
        "é",
    ];
    let dims = [-1i64, 0, 1, 2, 3, 128, 256, i64::MAX, i64::MIN, -2];
    for op in input.chunks(3) {
        let [kind, a, b] = [op[0], *op.get(1).unwrap_or(&0), *op.get(2).unwrap_or(&0)];
        let word = words[b as usize % words.len()].to_owned();
        let n = desc.outputs.len();
        match kind % 8 {
            0 if n > 0 => desc.outputs[a as usize % n].name = word,
            1 if n > 0 => desc.outputs[a as usize % n].element = word,
            2 if n > 0 => {
                let shape = &mut desc.outputs[a as usize % n].shape;
                if !shape.is_empty() {
                    let i = b as usize % shape.len();
                    shape[i] = dims[a as usize % dims.len()];
                }
            }
            3 if n > 0 => {
                let t = desc.outputs.remove(a as usize % n);
                if b % 2 == 0 {
                    desc.outputs.push(t.clone());
                    desc.outputs.push(t);
                }
            }
            4 => {
                let key = if a % 2 == 0 {
                    RESOLUTION_KEY
                } else {
                    CLASSES_KEY
                };
                desc.metadata.insert(key.into(), word);
            }
            5 => {
                let shape = &mut desc.inputs[0].shape;
                match a % 3 {
                    0 => shape.push(dims[b as usize % dims.len()]),
                    1 => {
                        shape.pop();
                    }
                    _ if !shape.is_empty() => {
                        let i = b as usize % shape.len();
                        shape[i] = dims[a as usize % dims.len()];
                    }
                    _ => {}
                }
            }
            6 => desc.inputs[0].name = word,
            _ => {
                let classes = (0..b % 64).map(|i| (i as u32 * a as u32 % 50).to_string());
                desc.metadata
                    .insert(CLASSES_KEY.into(), classes.collect::<Vec<_>>().join(","));
            }
        }
    }
    check(&desc).map(|_| ()).map_err(|e| e.to_string())
}

/// Recomputes every PNG chunk's CRC, so that a mutation is read past the checksum.
pub fn fix_png_checksums(bytes: &mut [u8]) {
    let mut at = 8;
    while at + 12 <= bytes.len() {
        let len =
            u32::from_be_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]) as usize;
        let Some(end) = (at + 8).checked_add(len).filter(|&e| e + 4 <= bytes.len()) else {
            return;
        };
        let crc = crc32(&bytes[at + 4..end]);
        bytes[end..end + 4].copy_from_slice(&crc.to_be_bytes());
        at = end + 4;
    }
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xffff_ffff_u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Sets a GLB header's total length to the file's.
pub fn fix_glb_length(bytes: &mut [u8]) {
    if bytes.len() >= 12 && &bytes[..4] == b"glTF" {
        let len = (bytes.len() as u32).to_le_bytes();
        bytes[8..12].copy_from_slice(&len);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_target_has_seeds_and_takes_them() {
        let scratch = std::env::temp_dir().join(format!("vispi-fuzz-test-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&scratch);
        for target in all() {
            let seeds = (target.seeds)();
            assert!(!seeds.is_empty(), "{}", target.name);
            // The seeds are good files: each is taken (the ONNX target's bytes are edits, and
            // some are breaches).
            if target.name != "onnx" {
                for (i, seed) in seeds.iter().enumerate() {
                    assert_eq!(
                        (target.run)(seed, &scratch),
                        Ok(()),
                        "{} seed {i}",
                        target.name
                    );
                }
            }
        }
        let _ = std::fs::remove_dir_all(&scratch);
    }

    /// Each input that once made a loader panic is now refused cleanly.
    #[test]
    fn past_findings_are_refused() {
        let scratch = std::env::temp_dir().join(format!("vispi-fuzz-past-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&scratch);
        let mut seen = 0;
        for target in all() {
            for (path, input) in regressions(target.name) {
                let result = std::panic::catch_unwind(|| (target.run)(&input, &scratch));
                assert!(
                    matches!(result, Ok(Err(_))),
                    "{}: {result:?}",
                    path.display()
                );
                seen += 1;
            }
        }
        assert!(seen >= 2, "the regression inputs are missing");
        let _ = std::fs::remove_dir_all(&scratch);
    }

    #[test]
    fn forged_headers_are_refused_before_allocating() {
        let scratch =
            std::env::temp_dir().join(format!("vispi-fuzz-forged-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&scratch);
        for target in all() {
            for (i, input) in forged(target.name).iter().enumerate() {
                let result = (target.run)(input, &scratch);
                assert!(
                    result
                        .as_ref()
                        .is_err_and(|e| e.contains("claims 30000×15000")),
                    "{} forged {i}: {result:?}",
                    target.name
                );
            }
        }
        assert_eq!(forged("png").len() + forged("exr").len(), 4);
        assert!(!forged("jpeg").is_empty());
        let _ = std::fs::remove_dir_all(&scratch);
    }

    #[test]
    fn png_checksums_are_mended() {
        let mut png = png_seeds().remove(0);
        let good = png.clone();
        png[20] ^= 1;
        fix_png_checksums(&mut png);
        assert_ne!(png, good);
        png[20] ^= 1;
        fix_png_checksums(&mut png);
        assert_eq!(png, good);
        assert_eq!(crc32(b"IEND"), 0xae42_6082);
    }
}

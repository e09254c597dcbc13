//! End-to-end runs of the `vispi` binary: what users type, on files the tests make, checking exit
//! codes and the messages users read. Bad input must give exit code 2 and a message that names the
//! file and says what was expected and what was found — never a panic.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

mod common;

use std::path::Path;

use common::{Scratch, assert_bad_input, vispi, vispi_env};

use pano::fixtures::{BoxRoom, write_s3d};
use pano::{Bundle, BundleDir, Plane};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn save_rgb(dir: &Path, name: &str, w: u32, h: u32) {
    image::RgbImage::from_pixel(w, h, image::Rgb([120, 130, 140]))
        .save(dir.join(name))
        .unwrap();
}

#[test]
fn help_lists_exactly_the_working_subcommands() {
    let run = vispi(&["--help"]);
    assert_eq!(run.code, 0);
    let listed: Vec<&str> = run
        .stdout
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(
        listed,
        [
            "synth",
            "import-s3d",
            "bundle",
            "align",
            "infer",
            "empty",
            "fit-lights",
            "room",
            "render",
            "edit",
            "doctor",
            "help"
        ]
    );
}

#[test]
fn a_panorama_that_is_not_two_to_one_is_refused_with_its_size() {
    let dir = Scratch::new("ratio");
    save_rgb(&dir, "rgb.png", 100, 60);
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_bad_input(&run, &["rgb.png", "100×60", "expected a 2:1", "120×60"]);
}

#[test]
fn files_of_different_sizes_are_refused() {
    let dir = Scratch::new("sizes");
    save_rgb(&dir, "rgb.png", 64, 32);
    image::GrayImage::new(32, 16)
        .save(dir.join("mask.png"))
        .unwrap();
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_bad_input(
        &run,
        &["mask.png is 32×16", "rgb.png is 64×32", "same size"],
    );
}

#[test]
fn truncated_and_corrupt_images_are_refused() {
    let dir = Scratch::new("corrupt");
    save_rgb(&dir, "rgb.png", 64, 32);
    let png = std::fs::read(dir.join("rgb.png")).unwrap();
    std::fs::write(dir.join("rgb.png"), &png[..png.len() / 2]).unwrap();
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_bad_input(
        &run,
        &["rgb.png", "cannot decode PNG", "truncated or corrupt"],
    );

    std::fs::remove_file(dir.join("rgb.png")).unwrap();
    save_rgb(&dir, "rgb.jpg", 64, 32);
    let mut jpeg = std::fs::read(dir.join("rgb.jpg")).unwrap();
    jpeg.truncate(200);
    std::fs::write(dir.join("rgb.jpg"), &jpeg).unwrap();
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_bad_input(&run, &["rgb.jpg", "cannot decode JPEG"]);
    std::fs::write(dir.join("rgb.jpg"), b"not a jpeg at all").unwrap();
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_bad_input(&run, &["rgb.jpg", "JPEG"]);
    std::fs::remove_file(dir.join("rgb.jpg")).unwrap();

    let bundle = Bundle {
        depth_m: Some(Plane::filled(64, 32, 2.0)),
        ..Bundle::default()
    };
    bundle.save(&BundleDir::open(&*dir).unwrap()).unwrap();
    let exr = std::fs::read(dir.join("depth.exr")).unwrap();
    std::fs::write(dir.join("depth.exr"), &exr[..exr.len() - 40]).unwrap();
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_bad_input(&run, &["depth.exr", "cannot decode OpenEXR"]);
    std::fs::write(dir.join("depth.exr"), b"v/1\x01garbage").unwrap();
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_bad_input(&run, &["depth.exr", "OpenEXR"]);
}

#[test]
fn an_exr_without_the_expected_channels_is_refused() {
    let dir = Scratch::new("channels");
    // normal.exr holds R,G,B; as depth.exr it lacks the Y channel.
    let bundle = Bundle {
        normal: Some(Plane::filled(64, 32, pano::glam::Vec3::Y)),
        ..Bundle::default()
    };
    bundle.save(&BundleDir::open(&*dir).unwrap()).unwrap();
    std::fs::rename(dir.join("normal.exr"), dir.join("depth.exr")).unwrap();
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_bad_input(&run, &["depth.exr", "channels [B,G,R]", "expected Y"]);
}

#[test]
fn unknown_depth_is_counted_not_fatal() {
    let dir = Scratch::new("unknown");
    let mut depth = Plane::filled(64, 32, 2.5f32);
    for (i, v) in [
        f32::NAN,
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        0.0,
        -3.0,
        -0.5,
    ]
    .into_iter()
    .enumerate()
    {
        depth.set(i as u32, 0, v);
    }
    depth.set(10, 10, 0.75);
    depth.set(11, 10, 9.0);
    Bundle {
        depth_m: Some(depth),
        ..Bundle::default()
    }
    .save(&BundleDir::open(&*dir).unwrap())
    .unwrap();
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stdout
            .contains("2041 known, 7 unknown (NaN 2, inf 2, zero 1, negative 2)"),
        "{}",
        run.stdout
    );
    assert!(
        run.stdout.contains("range 0.750–9.000 m, median 2.500 m"),
        "{}",
        run.stdout
    );
    let json = vispi(&["bundle", "check", s(&dir), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json.stdout).unwrap();
    assert_eq!(v["depth"]["nan"], 2);
    assert_eq!(v["depth"]["negative"], 2);
    assert_eq!(v["width"], 64);
}

#[test]
fn a_missing_bundle_or_a_file_instead_of_a_folder_is_refused() {
    let dir = Scratch::new("notdir");
    let run = vispi(&["bundle", "check", s(&dir.join("nope"))]);
    assert_bad_input(&run, &["nope", "No such file"]);
    assert_eq!(
        run.stderr.matches("No such file").count(),
        1,
        "said once: {}",
        run.stderr
    );
    save_rgb(&dir, "rgb.png", 8, 4);
    let run = vispi(&["bundle", "check", s(&dir.join("rgb.png"))]);
    assert_bad_input(&run, &["rgb.png is not a directory"]);
}

/// A 16384×8192 panorama, the largest real 360° cameras make, is read at full size.
#[test]
fn a_16k_panorama_is_read() {
    let dir = Scratch::new("16k");
    let (w, h) = (16384u32, 8192u32);
    // Written row by row so the test itself stays small in memory.
    let file = std::fs::File::create(dir.join("rgb.png")).unwrap();
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_compression(png::Compression::Fastest);
    let mut writer = encoder
        .write_header()
        .unwrap()
        .into_stream_writer()
        .unwrap();
    let row: Vec<u8> = (0..w).flat_map(|x| [(x % 251) as u8, 90, 200]).collect();
    for _ in 0..h {
        std::io::Write::write_all(&mut writer, &row).unwrap();
    }
    writer.finish().unwrap();
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(run.stdout.contains("16384×8192"), "{}", run.stdout);
    assert!(
        run.stdout.contains("rgb.png        mean sRGB (124."),
        "{}",
        run.stdout
    );
}

#[test]
fn a_larger_than_32k_panorama_is_refused_from_its_header() {
    let dir = Scratch::new("huge");
    // Only the header matters: the size check happens before any pixel is decoded.
    let file = std::fs::File::create(dir.join("rgb.png")).unwrap();
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), 65536, 32768);
    encoder.set_color(png::ColorType::Rgb);
    let mut writer = encoder
        .write_header()
        .unwrap()
        .into_stream_writer()
        .unwrap();
    std::io::Write::write_all(&mut writer, &vec![0u8; 3 * 65536 * 4]).unwrap();
    std::io::Write::flush(&mut writer).unwrap();
    drop(writer);
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_bad_input(
        &run,
        &["rgb.png is 65536×32768", "32768×16384", "downsample"],
    );
}

#[test]
fn a_missing_onnx_runtime_is_explained() {
    let run = vispi_env(
        &["doctor"],
        &[("ORT_DYLIB_PATH", "/nonexistent/libonnxruntime.so")],
    );
    assert_bad_input(
        &run,
        &[
            "ONNX Runtime 1.31.1 was not found",
            "/nonexistent",
            ".ci/setup",
        ],
    );
    let dir = Scratch::new("ort");
    std::fs::write(dir.join("libonnxruntime.so"), b"not a library").unwrap();
    let fake = dir.join("libonnxruntime.so");
    let run = vispi_env(&["doctor"], &[("ORT_DYLIB_PATH", s(&fake))]);
    assert_bad_input(&run, &["cannot load ONNX Runtime", "dlopen failed"]);
}

#[test]
fn structured3d_import_end_to_end() {
    let dir = Scratch::new("s3d");
    let panorama = dir.join("scene_00000/2D_rendering/1/panorama");
    let room = BoxRoom::default();
    write_s3d(&room, &panorama, 128, pano::s3d::NormalFrame::DOCUMENTED).unwrap();
    let out = dir.join("bundle");
    let run = vispi(&["import-s3d", s(&panorama), "-o", s(&out)]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stdout.contains("(x, y, z) = (−B, G, −R)"),
        "{}",
        run.stdout
    );
    let check = vispi(&["bundle", "check", s(&out), "--json"]);
    assert_eq!(check.code, 0, "{}", check.stderr);
    let v: serde_json::Value = serde_json::from_str(&check.stdout).unwrap();
    assert_eq!(v["width"], 128);
    assert_eq!(v["missing"].as_array().unwrap().len(), 0, "{v}");
    assert_eq!(v["depth"]["known"], 128 * 64);
    assert_eq!(v["normal"]["not_unit"], 0);
    let labels: Vec<u64> = v["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["id"].as_u64().unwrap())
        .collect();
    for id in [1, 2, 8, 9, 22] {
        assert!(labels.contains(&id), "label {id} missing from {labels:?}");
    }
    // The depth written is the fixture's, to the millimetre of Structured3D's encoding.
    let bundle = Bundle::load_all(&BundleDir::open(&out).unwrap()).unwrap();
    let truth = room.render(128);
    let err = bundle
        .depth_m
        .unwrap()
        .data()
        .iter()
        .zip(truth.depth_m.unwrap().data())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(err <= 0.0005 + 1e-6, "{err}");
    // A room folder without its empty rendering's depth names the file.
    std::fs::remove_file(panorama.join("empty/depth.png")).unwrap();
    let run = vispi(&["import-s3d", s(&panorama), "-o", s(&out)]);
    assert_bad_input(&run, &["empty/depth.png is missing", "import-s3d"]);
}

/// A folder with no signal file at all is not a bundle: exit 2, naming the folder and the files
/// expected (issue 25, item 5).
#[test]
fn a_folder_without_signals_is_refused() {
    let dir = Scratch::new("no-signals");
    std::fs::write(dir.join("notes.txt"), "not a signal").unwrap();
    let run = vispi(&["bundle", "check", s(&dir)]);
    assert_bad_input(
        &run,
        &["no-signals", "holds no signal file", "rgb.png", "depth.exr"],
    );
}

#[cfg(not(feature = "xr"))]
#[test]
fn the_headset_walkthrough_says_how_to_get_it_when_it_is_not_built_in() {
    let run = vispi(&["edit", "--xr", "scenes/demo.ron"]);
    assert_bad_input(&run, &["without the headset walkthrough", "--features xr"]);
}

#[cfg(feature = "xr")]
#[test]
fn the_headset_walkthrough_without_a_runtime_names_where_it_looked() {
    let dir = Scratch::new("xr-no-runtime");
    let absent = dir.path("active_runtime.json");
    let run = vispi_env(
        &["edit", "--xr", "scenes/demo.ron"],
        &[("XR_RUNTIME_JSON", &absent)],
    );
    assert_bad_input(&run, &["no OpenXR runtime", &absent]);
    // A scene that does not read is said first.
    let run = vispi(&["edit", "--xr", &dir.path("absent.ron")]);
    assert_bad_input(&run, &["absent.ron"]);
}

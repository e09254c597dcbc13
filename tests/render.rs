//! End-to-end runs of `vispi render` on software Vulkan: the restaged panorama of a scene with
//! no furniture is the photograph again (which checks the six faces' orientation and the
//! cube-to-equirect step), furniture and its shadows change the picture, and bad input is
//! answered with exit code 2 and the file at fault.

#![allow(clippy::unwrap_used, clippy::expect_used)] // a test fails by panicking

mod common;

use std::path::{Path, PathBuf};

use common::{Scratch, assert_bad_input, vispi};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A scene of the demo bundle in `dir` with `furniture` (RON list entries).
fn demo_scene(dir: &Path, furniture: &str) -> String {
    let text = format!(
        "(version: 1, source: {:?}, furniture: [{furniture}])",
        repo("assets/bundles/demo")
    );
    let path = dir.join("scene.ron");
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

fn read_rgb(path: &str) -> image::RgbImage {
    image::open(path).unwrap().to_rgb8()
}

#[test]
fn an_empty_scene_renders_back_to_its_photograph_as_a_panorama() {
    let dir = Scratch::new("render-pano");
    let scene = demo_scene(&dir, "");
    let out = dir.path("pano.png");
    let run = vispi(&[
        "render", &scene, "--view", "pano", "--size", "512x256", "-o", &out,
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    let got = read_rgb(&out);
    assert_eq!(got.dimensions(), (512, 256));
    let photo = read_rgb(repo("assets/bundles/demo/empty.png").to_str().unwrap());
    assert_eq!(photo.dimensions(), (512, 256));
    // Rows near the poles resample the cube's corners most; the body of the panorama must be
    // the photograph within resampling.
    let (mut sum, mut n, mut far) = (0u64, 0u64, 0u64);
    for y in 16..240 {
        for x in 0..512 {
            for k in 0..3 {
                let d = (i32::from(got.get_pixel(x, y)[k]) - i32::from(photo.get_pixel(x, y)[k]))
                    .unsigned_abs();
                sum += u64::from(d);
                n += 1;
                far += u64::from(d > 24);
            }
        }
    }
    let mean = sum as f64 / n as f64;
    let far = far as f64 / n as f64;
    eprintln!(
        "mean |Δ| {mean:.2} codes, {:.2} % past 24 codes",
        far * 100.0
    );
    assert!(mean < 4.0, "mean difference {mean:.2} codes");
    assert!(
        far < 0.02,
        "{:.2} % of channels differ by more than 24 codes",
        far * 100.0
    );
}

#[test]
fn furniture_and_its_shadow_change_the_view_and_every_view_renders() {
    let dir = Scratch::new("render-views");
    let empty = demo_scene(&dir, "");
    let plain = dir.path("plain.png");
    let run = vispi(&["render", &empty, "--size", "320x180", "-o", &plain]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    let table = format!(
        "(asset: {:?}, translation_m: (0.0, -1.68, -0.6))",
        repo("assets/furniture/dining-table.glb")
    );
    let staged = demo_scene(&dir, &table);
    let with = dir.path("with.png");
    let run = vispi(&["render", &staged, "--size", "320x180", "-o", &with]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    let (a, b) = (read_rgb(&plain), read_rgb(&with));
    let changed = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    eprintln!("{changed} of {} pixels changed", a.len() / 3);
    assert!(changed > 2000, "the table shows: {changed} pixels changed");
    for view in ["top", "front", "side"] {
        let out = dir.path(&format!("{view}.png"));
        let run = vispi(&[
            "render", &staged, "--view", view, "--size", "160x90", "-o", &out,
        ]);
        assert_eq!(run.code, 0, "{view}: {}{}", run.stdout, run.stderr);
        assert_eq!(read_rgb(&out).dimensions(), (160, 90));
    }
}

#[test]
fn bad_input_is_answered_with_the_file_at_fault() {
    let dir = Scratch::new("render-bad");
    let missing = dir.path("no-such-scene.ron");
    assert_bad_input(&vispi(&["render", &missing]), &["no-such-scene.ron"]);
    let broken = dir.path("broken.ron");
    std::fs::write(&broken, "(version: 1, source: \"x\", furnture: [])").unwrap();
    assert_bad_input(&vispi(&["render", &broken]), &["broken.ron", "1:"]);
    let no_source = dir.path("no-source.ron");
    std::fs::write(&no_source, "(version: 1, source: \"gone\")").unwrap();
    assert_bad_input(&vispi(&["render", &no_source]), &["gone"]);
    let scene = demo_scene(&dir, "");
    assert_bad_input(
        &vispi(&["render", &scene, "-o", &dir.path("out.jpg")]),
        &["out.jpg", ".png or .exr"],
    );
    let run = vispi(&["render", &scene, "--size", "1280"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("WIDTHxHEIGHT"), "{}", run.stderr);
    assert_bad_input(
        &vispi(&["render", &scene, "--size", "1x1", "-o", &dir.path("o.png")]),
        &["1×1"],
    );
}

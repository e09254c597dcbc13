//! End-to-end runs of `vispi align` and `vispi infer --geometric` on the bundled demo photo:
//! a known tilt undone, a partial sweep padded, bad input refused, and a bundle from lines
//! alone that `vispi room` turns into a room.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

mod common;

use std::path::Path;

use common::{Scratch, assert_bad_input, vispi};
use pano::Plane;
use pano::glam::{self, DMat3};

const DEMO: &str = "assets/bundles/demo/rgb.png";

fn demo() -> Plane<[u8; 3]> {
    pano::image_io::read_rgb8(Path::new(DEMO)).unwrap()
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `photo` written to `input`, then `vispi align input -o out`: its output and its JSON.
fn align(input: &Path, photo: &Plane<[u8; 3]>, out: &Path) -> (String, serde_json::Value) {
    pano::image_io::write_rgb8_png(input, photo, pano::image_io::Compression::Fast).unwrap();
    let run = vispi(&[
        "align",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    (run.stdout, read_json(&out.with_extension("json")))
}

/// The demo photo turned 12° off upright and 20° in yaw: `vispi align` finds the rotation back
/// to within half a degree.
#[test]
fn undoes_a_known_tilt() {
    let dir = Scratch::new("align-tilt");
    let rgb = demo();
    // tilted(d) = demo(M d), so the tilted photo's room frame is Mᵀ.
    let m = DMat3::from_rotation_y(20f64.to_radians()) * DMat3::from_rotation_x(12f64.to_radians());
    let ones = Plane::filled(rgb.width(), rgb.height(), 1.0);
    let (tilted, _) = manhattan::align::rotate(&rgb, &ones, m);
    let out = dir.join("out/aligned.png");
    let (stdout, json) = align(&dir.join("tilted.png"), &tilted, &out);
    assert!(stdout.contains("tilt 12."), "{stdout}");
    let rows = &json["alignment"]["pano_from_room"];
    let found = DMat3::from_cols_array_2d(
        &[0, 1, 2].map(|r| [0, 1, 2].map(|c| rows[r][c].as_f64().unwrap())),
    )
    .transpose();
    // found ≈ Mᵀ: found·M is the identity.
    let residual = glam::DQuat::from_mat3(&(found * m))
        .to_axis_angle()
        .1
        .to_degrees();
    assert!(residual < 0.5, "residual rotation {residual}° ({json})");
    let aligned = pano::image_io::read_rgb8(&out).unwrap();
    assert_eq!(aligned.size(), rgb.size());
}

/// A sweep that misses the poles (rows cut off above and below) is padded, and the padding is
/// transparent in the aligned PNG.
#[test]
fn pads_a_partial_sweep() {
    let dir = Scratch::new("align-partial");
    let rgb = demo();
    let (w, h) = rgb.size();
    let cut = h / 8;
    let partial = Plane::from_fn(w, h - 2 * cut, |x, y| rgb.get(x, y + cut));
    let out = dir.join("aligned.png");
    let (stdout, json) = align(&dir.join("sweep.png"), &partial, &out);
    assert!(stdout.contains("padded"), "{stdout}");
    assert_eq!(
        json["alignment"]["padded_rows"],
        serde_json::json!([cut, cut])
    );
    let img = image::open(&out).unwrap().into_rgba8();
    assert_eq!(img.dimensions(), (w, h));
    assert_eq!(
        img.get_pixel(w / 2, 0)[3],
        0,
        "the zenith was not photographed"
    );
    assert_eq!(img.get_pixel(w / 2, h / 2)[3], 255, "the horizon was");
}

#[test]
fn refuses_what_is_not_a_panorama() {
    let dir = Scratch::new("align-bad");
    let square = dir.join("square.png");
    pano::image_io::write_rgb8_png(
        &square,
        &Plane::filled(64, 64, [10, 20, 30]),
        pano::image_io::Compression::Fast,
    )
    .unwrap();
    let run = vispi(&["align", square.to_str().unwrap(), "-o", &dir.path("o.png")]);
    assert_bad_input(&run, &["64×64", "360° wide"]);
    // A 2:1 image of nothing: no lines, no room.
    let flat = dir.join("flat.png");
    pano::image_io::write_rgb8_png(
        &flat,
        &Plane::filled(256, 128, [128, 128, 128]),
        pano::image_io::Compression::Fast,
    )
    .unwrap();
    let run = vispi(&["align", flat.to_str().unwrap(), "-o", &dir.path("o.png")]);
    assert_bad_input(&run, &["alignment", "line segments"]);
    assert!(!dir.join("o.png").exists());
}

/// `vispi infer --geometric`: no model, the room's planes from its lines; the bundle checks,
/// and `vispi room` builds its room (textured with the photo).
#[test]
fn geometric_bundle_makes_a_room() {
    let dir = Scratch::new("infer-geometric");
    let out = dir.join("bundle");
    let run = vispi(&["infer", DEMO, "--geometric", "-o", out.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    for file in [
        "rgb.png",
        "depth.exr",
        "normal.exr",
        "semantic.png",
        "geometric-layout.ron",
    ] {
        assert!(out.join(file).exists(), "{file}: {}", run.stdout);
    }
    assert!(!out.join("empty.png").exists());
    let report = read_json(&out.join("infer-report.json"));
    assert_eq!(report["method"], "geometric");
    assert!(
        report["geometric_layout"]["walls"].as_u64().unwrap() >= 4,
        "{report}"
    );
    let run = vispi(&["bundle", "check", out.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    let run = vispi(&["room", out.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    assert!(
        run.stdout.contains("textured with the photo"),
        "{}",
        run.stdout
    );
    assert!(out.join("room.glb").exists());
    // A photo with no lines has no layout: bad input, whether or not it was to be aligned.
    let flat = dir.join("flat.png");
    pano::image_io::write_rgb8_png(
        &flat,
        &Plane::filled(256, 128, [128, 128, 128]),
        pano::image_io::Compression::Fast,
    )
    .unwrap();
    for extra in [None, Some("--no-align")] {
        let mut args = vec!["infer", flat.to_str().unwrap(), "--geometric", "-o"];
        let target = dir.path("none");
        args.push(&target);
        args.extend(extra);
        assert_bad_input(&vispi(&args), &["flat.png"]);
    }
    // The camera height sets the scale.
    let run = vispi(&[
        "infer",
        DEMO,
        "--geometric",
        "--camera-height",
        "0",
        "-o",
        &dir.path("x"),
    ]);
    assert_bad_input(&run, &["--camera-height 0"]);
}

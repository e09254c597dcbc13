//! End-to-end runs of `vispi empty` (and `vispi infer --mask`'s checks): the files it rewrites,
//! that nothing outside the mask changes, and the exit code and message for bad masks.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

mod common;

use std::path::Path;

use common::{Scratch, assert_bad_input, vispi};
use pano::fixtures::BoxRoom;
use pano::{BundleDir, Plane};

fn box_bundle(dir: &Path, width: u32) {
    BoxRoom::default()
        .render(width)
        .save(&BundleDir::open(dir).unwrap())
        .unwrap();
}

fn write_mask(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> bool) {
    let plane = Plane::from_fn(w, h, |x, y| if f(x, y) { 255 } else { 0 });
    pano::image_io::write_gray8_png(path, &plane).unwrap();
}

fn read_rgb(path: &Path) -> Plane<[u8; 3]> {
    pano::image_io::read_rgb8(path).unwrap()
}

#[test]
fn a_users_mask_empties_the_room_on_its_planes() {
    let dir = Scratch::new("empty-box");
    box_bundle(&dir, 256);
    // Half the bundle's size: a patch of floor ahead and below (rows 46–54 of 64).
    let mask = dir.join("user-mask.png");
    write_mask(&mask, 128, 64, |x, y| {
        (56..72).contains(&x) && (46..54).contains(&y)
    });
    let out = dir.join("out");
    let run = vispi(&[
        "empty",
        &dir.path(""),
        "--mask",
        mask.to_str().unwrap(),
        "--mask-mode",
        "replace",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    assert!(
        run.stdout.contains("on the room's planes"),
        "{}",
        run.stdout
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("removal-report.json")).unwrap())
            .unwrap();
    assert_eq!(report["planar"], true, "{report}");
    assert_eq!(report["canvases"][0]["surface"], "floor", "{report}");
    let masked = report["masked_pixels"].as_u64().unwrap();
    // 16 × 8 marked pixels at half size: 32 × 16 at full size, grown by a pixel.
    assert!((512..=34 * 18).contains(&masked), "{masked} pixels removed");

    let used = pano::image_io::read_gray8(&out.join("mask.png"), "mask").unwrap();
    assert!(used.get(128, 100) == 255 && used.get(20, 100) == 0);
    let (photo, empty) = (
        read_rgb(&dir.join("rgb.png")),
        read_rgb(&out.join("empty.png")),
    );
    let mut changed = 0;
    for ((a, b), &m) in photo.data().iter().zip(empty.data()).zip(used.data()) {
        if m == 0 {
            assert_eq!(a, b, "a pixel outside the mask changed");
        } else {
            changed += usize::from(a != b);
        }
    }
    // The cabinet stands there in the photo: the fill replaces it with floor.
    assert!(changed > 0);
    // The other signals were copied; the network's mask was kept beside the used one.
    for file in ["depth.exr", "semantic.png", "network-mask.png"] {
        assert!(out.join(file).exists(), "{file}");
    }
}

#[test]
fn bad_masks_are_refused_naming_the_file() {
    let dir = Scratch::new("empty-bad");
    box_bundle(&dir, 128);
    let bundle = dir.path("");
    for (name, w, h, f, expected) in [
        (
            "square.png",
            64,
            64,
            (|x, _| x < 8) as fn(u32, u32) -> bool,
            "aspect",
        ),
        ("black.png", 64, 32, |_, _| false, "marks nothing"),
        ("white.png", 64, 32, |_, _| true, "whole photo"),
    ] {
        let path = dir.join(name);
        write_mask(&path, w, h, f);
        let run = vispi(&["empty", &bundle, "--mask", path.to_str().unwrap()]);
        assert_bad_input(&run, &[name, expected]);
    }
    let run = vispi(&["empty", &bundle, "--mask", &dir.path("nowhere.png")]);
    assert_bad_input(&run, &["nowhere.png"]);
    // A photo alone, with no mask of the network's and none given: nothing says what goes.
    let bare = Scratch::new("empty-bare");
    std::fs::copy(dir.join("rgb.png"), bare.join("rgb.png")).unwrap();
    let run = vispi(&["empty", &bare.path("")]);
    assert_bad_input(&run, &["mask.png", "--mask"]);
    // `vispi infer --mask` checks the mask before any model runs.
    let run = vispi(&[
        "infer",
        &dir.path("rgb.png"),
        "--mask",
        &dir.path("square.png"),
        "-o",
        &dir.path("inferred"),
    ]);
    assert_bad_input(&run, &["square.png", "aspect"]);
}

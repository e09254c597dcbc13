//! End-to-end runs of `vispi fit-lights`: the files it writes, the report's schema, and the exit
//! code and message when a bundle lacks what the fit needs.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

mod common;

use std::path::Path;

use common::{Scratch, assert_bad_input, vispi};
use pano::fixtures::BoxRoom;
use pano::{BundleDir, Signal};

fn box_bundle(dir: &Path, width: u32) {
    let bundle = BoxRoom::default().render(width);
    bundle.save(&BundleDir::open(dir).unwrap()).unwrap();
}

#[test]
fn fits_a_box_room_and_writes_every_file() {
    let dir = Scratch::new("fit-box");
    box_bundle(&dir, 128);
    let out = dir.join("out");
    let run = vispi(&[
        "fit-lights",
        &dir.path(""),
        "-o",
        out.to_str().unwrap(),
        "--max-lights",
        "3",
        "--samples",
        "512",
        "--seed",
        "5",
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    assert!(run.stdout.contains("| lights |"), "{}", run.stdout);
    for name in ["lights.ron", "approx.png", "approx.exr", "fit-report.json"] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit-report.json")).unwrap())
            .unwrap();
    let stages = report["stages"].as_array().unwrap();
    assert!(!stages.is_empty() && stages.len() <= 3);
    for (i, stage) in stages.iter().enumerate() {
        assert_eq!(stage["lights"].as_u64(), Some(i as u64 + 1));
        for key in ["seconds", "rmse", "ssim"] {
            let v = stage[key].as_f64().unwrap();
            assert!(v.is_finite() && v >= 0.0, "{key} = {v}");
        }
        assert!(stage["evaluations"].as_u64().unwrap() > 0);
        let keys: Vec<&String> = stage.as_object().unwrap().keys().collect();
        assert_eq!(keys.len(), 5, "{keys:?}");
    }
    let samples = &report["samples"];
    assert_eq!(samples["drawn"].as_u64(), Some(512), "{report}");
    let count = |key: &str| samples[key].as_u64().unwrap();
    assert_eq!(
        count("usable") + count("no_geometry") + count("emitters") + count("clipped"),
        512,
        "{report}"
    );
    assert!(
        count("usable") > 256 && !run.stdout.contains("warning"),
        "{}",
        run.stdout
    );
    // One point light lights the box room: the fit keeps one.
    assert_eq!(report["chosen"].as_u64(), Some(1), "{report}");
    let chosen = &stages[0];
    assert!(chosen["rmse"].as_f64().unwrap() < 0.05, "{chosen}");
    let ron = std::fs::read_to_string(out.join("lights.ron")).unwrap();
    assert!(
        ron.contains("position_m") && ron.contains("sharpness"),
        "{ron}"
    );
    let img = image::open(out.join("approx.png")).unwrap();
    assert_eq!((img.width(), img.height()), (128, 64));
}

/// An overexposed photograph: most pixels clipped. The fit runs on what is left, and says so.
#[test]
fn a_mostly_clipped_bundle_is_fitted_with_a_warning_and_counted_in_the_report() {
    let dir = Scratch::new("fit-clipped");
    let mut bundle = BoxRoom::default().render(128);
    let empty = bundle.empty.as_mut().unwrap();
    let (w, h) = empty.size();
    for y in 0..h {
        for x in 0..w {
            if (x + y) % 4 != 0 {
                let mut c = empty.get(x, y);
                c[1] = 255;
                empty.set(x, y, c);
            }
        }
    }
    bundle.save(&BundleDir::open(&*dir).unwrap()).unwrap();
    let run = vispi(&[
        "fit-lights",
        &dir.path(""),
        "--samples",
        "512",
        "--max-lights",
        "1",
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    assert!(
        run.stdout.contains(" of 512 samples usable ("),
        "{}",
        run.stdout
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fit-report.json")).unwrap())
            .unwrap();
    let clipped = report["samples"]["clipped"].as_u64().unwrap();
    assert!((300..=420).contains(&clipped), "{report}");
    let rmse = report["stages"][0]["rmse"].as_f64().unwrap();
    assert!(rmse.is_finite(), "{report}");
}

#[test]
fn default_output_is_the_bundle() {
    let dir = Scratch::new("fit-default-out");
    box_bundle(&dir, 64);
    let run = vispi(&[
        "fit-lights",
        &dir.path(""),
        "--samples",
        "256",
        "--max-lights",
        "1",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(dir.join("lights.ron").is_file());
    assert!(dir.join("fit-report.json").is_file());
}

#[test]
fn missing_albedo_or_normals_is_an_input_error_naming_the_file() {
    for signal in [Signal::Albedo, Signal::Normal] {
        let dir = Scratch::new(&format!("fit-missing-{}", signal.file_name()));
        box_bundle(&dir, 64);
        std::fs::remove_file(dir.join(signal.file_name())).unwrap();
        let run = vispi(&["fit-lights", &dir.path("")]);
        assert_bad_input(&run, &[signal.file_name(), "fit-lights"]);
        assert!(!dir.join("lights.ron").exists());
    }
}

#[test]
fn a_bundle_with_no_known_depth_is_an_input_error() {
    let dir = Scratch::new("fit-no-depth");
    let mut bundle = BoxRoom::default().render(64);
    bundle.depth_m = Some(pano::Plane::filled(64, 32, 0.0));
    bundle.save(&BundleDir::open(&*dir).unwrap()).unwrap();
    let run = vispi(&["fit-lights", &dir.path("")]);
    assert_bad_input(&run, &["known depth"]);
}

//! End-to-end runs of `vispi infer`: the shipped model (contract, parity with PyTorch, what it
//! infers on a synthetic room it never saw), the bundle it writes and that `fit-lights` and `room`
//! accept, and bad input. Needs ONNX Runtime (README's setup).

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

mod common;

use std::path::{Path, PathBuf};

use common::{Scratch, assert_bad_input, vispi, vispi_env};
use inference::{Model, ModelOptions};
use pano::{Bundle, BundleDir, Signal};

fn shipped() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models/vispi-net.onnx")
}

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("plugins/inference/tests/fixtures")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

#[test]
fn the_shipped_model_meets_the_contract_and_matches_pytorch() {
    let runtime = inference::runtime::shared().unwrap_or_else(|e| panic!("{e}"));
    let options = ModelOptions {
        threads: Some(2),
        cpu_only: true,
    };
    let mut model = Model::load(runtime, &shipped(), &options).unwrap();
    assert_eq!(
        model.contract.heads.len(),
        7,
        "every output of the contract"
    );
    assert_eq!(model.contract.classes, vec![1, 2, 8, 9, 22, 35]);
    assert!(model.file_bytes < 30_000_000, "{} bytes", model.file_bytes);
    let reference = inference::parity::read(&shipped().with_extension("parity.bin")).unwrap();
    for (name, err) in inference::parity::check(&mut model, &reference).unwrap() {
        assert!(err <= 1e-4, "{name}: |onnxruntime - torch| = {err}");
    }
}

/// A synthetic room the model never saw (seed 9001 is not in the training set's seeds), at the
/// size of the real panoramas.
fn unseen_room(dir: &Path) -> PathBuf {
    let room = dir.join("truth");
    let run = vispi(&[
        "synth",
        "-o",
        room.to_str().unwrap(),
        "--bundle",
        "--seed",
        "9001",
        "--size",
        "256x512",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    room
}

#[test]
fn infers_a_room_into_a_bundle_that_fit_lights_and_room_accept() {
    let dir = Scratch::new("infer-synth");
    let truth_dir = unseen_room(&dir);
    let out = dir.join("inferred");
    let photo = truth_dir.join("rgb.png");
    let run = vispi(&[
        "infer",
        photo.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    for stage in [
        "preprocess",
        "network",
        "postprocess",
        "write bundle",
        "total",
    ] {
        assert!(run.stdout.contains(stage), "{}", run.stdout);
    }
    let bundle = Bundle::load_all(&BundleDir::open(&out).unwrap()).unwrap();
    assert_eq!(bundle.signals(), Signal::ALL.to_vec());
    assert_eq!(bundle.size(), Some((512, 256)));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("infer-report.json")).unwrap())
            .unwrap();
    // The synthetic camera is upright: alignment turns it by well under a degree, and rgb.png
    // is the aligned photo.
    let alignment = &report["alignment"];
    assert!(alignment["tilt_deg"].as_f64().unwrap() < 1.0, "{alignment}");
    assert!(
        alignment["yaw_deg"].as_f64().unwrap().abs() < 1.0,
        "{alignment}"
    );
    // Taken as it is, the photo is copied byte for byte.
    let as_is = dir.join("as-is");
    let run = vispi(&[
        "infer",
        photo.to_str().unwrap(),
        "--no-align",
        "-o",
        as_is.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    assert_eq!(
        std::fs::read(as_is.join("rgb.png")).unwrap(),
        std::fs::read(&photo).unwrap()
    );
    assert_eq!(report["provider"], "CPU");
    assert!(report["total_seconds"].as_f64().unwrap() > 0.0);

    // What it infers is close to the truth: not a test of quality (the model card measures
    // that), a test that the pipeline puts each signal where it belongs, in the right units.
    let truth = Bundle::load_all(&BundleDir::open(&truth_dir).unwrap()).unwrap();
    let (d, t) = (bundle.depth_m.unwrap(), truth.depth_m.unwrap());
    let rel: f64 = d
        .data()
        .iter()
        .zip(t.data())
        .map(|(&d, &t)| f64::from((d - t).abs() / t))
        .sum::<f64>()
        / t.data().len() as f64;
    assert!(rel < 0.25, "depth: mean relative error {rel:.3}");
    let (s, st) = (bundle.semantic.unwrap(), truth.semantic.unwrap());
    let agree = s
        .data()
        .iter()
        .zip(st.data())
        .filter(|(a, b)| a == b)
        .count();
    let share = agree as f64 / st.data().len() as f64;
    assert!(share > 0.8, "semantics agree on {share:.3} of the pixels");
    // Normals of the floor, the ceiling and the walls. Walls turn with longitude, which the
    // network gets right only since it predicts in each pixel's own frame (models/README.md): on
    // this room the shipped model's mean cosine is 0.82 on walls (the world-frame model before
    // it: 0.00, every wall off by 90°) and 0.98 on floor and ceiling.
    let (n, nt) = (bundle.normal.unwrap(), truth.normal.unwrap());
    for (class, name, least) in [
        (pano::nyu40::FLOOR, "floor", 0.9),
        (pano::nyu40::CEILING, "ceiling", 0.9),
        (pano::nyu40::WALL, "wall", 0.7),
    ] {
        let cosines: Vec<f64> = n
            .data()
            .iter()
            .zip(nt.data())
            .zip(st.data())
            .filter(|(_, id)| **id == class)
            .map(|((a, b), _)| f64::from(a.dot(*b)))
            .collect();
        let cos = cosines.iter().sum::<f64>() / cosines.len() as f64;
        assert!(cos > least, "{name} normals: mean cosine {cos:.3}");
    }

    // Outside what was removed the empty room is the photograph at full resolution, but for
    // the shadows the removal lifted there (brighter, and counted in its report).
    let (empty, mask) = (bundle.empty.unwrap(), bundle.mask.unwrap());
    let photo_px = truth.rgb.unwrap();
    let clear: Vec<usize> = (0..mask.data().len())
        .filter(|&i| mask.data()[i] == 0)
        .collect();
    assert!(
        clear.len() > mask.data().len() / 2,
        "{} clutter-free pixels",
        clear.len()
    );
    let removal: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("removal-report.json")).unwrap())
            .unwrap();
    let lifted: u64 = removal["canvases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["lifted_pixels"].as_u64().unwrap())
        .sum();
    let changed: Vec<usize> = clear
        .iter()
        .copied()
        .filter(|&i| empty.data()[i] != photo_px.data()[i])
        .collect();
    assert!(
        changed.len() as u64 <= lifted,
        "{} changed, {lifted} lifted",
        changed.len()
    );
    for &i in &changed {
        let (e, p) = (empty.data()[i], photo_px.data()[i]);
        assert!((0..3).all(|c| e[c] >= p[c]), "{e:?} is not a lifted {p:?}");
    }

    let lit = dir.join("lights");
    let run = vispi(&[
        "fit-lights",
        out.to_str().unwrap(),
        "-o",
        lit.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    assert!(lit.join("lights.ron").is_file());
    let run = vispi(&["room", out.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    assert!(out.join("room.glb").is_file() && out.join("layout.ron").is_file());
}

/// Writes a `w`×`h` PNG made by `colour` into `dir`.
fn write_photo(
    dir: &Path,
    name: &str,
    w: u32,
    h: u32,
    colour: impl FnMut(u32, u32) -> [u8; 3],
) -> PathBuf {
    let path = dir.join(name);
    let rgb = pano::Plane::from_fn(w, h, colour);
    pano::image_io::write_rgb8_png(&path, &rgb, pano::image_io::Compression::Fast).unwrap();
    path
}

#[test]
fn a_model_with_fewer_outputs_writes_fewer_signals() {
    let dir = Scratch::new("infer-subset");
    let photo = write_photo(&dir, "photo.png", 128, 64, |x, y| [x as u8, y as u8, 90]);
    let out = dir.join("b");
    let run = vispi(&[
        "infer",
        photo.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--model",
        &fixture("depth-and-semantic.onnx"),
        "--threads",
        "1",
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        ["depth.exr", "infer-report.json", "rgb.png", "semantic.png"]
    );
    // a step that needs what the model did not give says which file is missing
    let run = vispi(&["fit-lights", out.to_str().unwrap()]);
    assert_bad_input(&run, &["empty.png"]);
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let dir = Scratch::new("infer-bad");
    let square = write_photo(&dir, "square.png", 64, 64, |_, _| [0, 0, 0]);
    let photo = write_photo(&dir, "photo.png", 128, 64, |_, _| [255, 255, 255]);
    let black = write_photo(&dir, "black.png", 128, 64, |_, _| [0, 0, 0]);
    let out = dir.path("out");
    let (square, photo) = (square.to_str().unwrap(), photo.to_str().unwrap());

    let run = vispi(&["infer", square, "-o", &out]);
    assert_bad_input(&run, &["square.png", "2:1"]);
    let run = vispi(&["infer", &dir.path("missing.png"), "-o", &out]);
    assert_bad_input(&run, &["missing.png"]);
    let run = vispi(&[
        "infer",
        photo,
        "-o",
        &out,
        "--model",
        &fixture("unknown-output.onnx"),
    ]);
    assert_bad_input(&run, &["unknown-output.onnx", "contract", "'features'"]);
    let run = vispi(&[
        "infer",
        photo,
        "-o",
        &out,
        "--model",
        &dir.path("none.onnx"),
    ]);
    assert_bad_input(&run, &["none.onnx"]);
    let run = vispi(&["infer", photo, "-o", &out, "--threads", "0"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    let run = vispi_env(
        &["infer", photo, "-o", &out],
        &[("ORT_DYLIB_PATH", &dir.path("libonnxruntime.so"))],
    );
    assert_bad_input(&run, &["ONNX Runtime", "setup"]);
    let run = vispi_env(
        &["infer", photo, "-o", &out],
        &[("VISPI_MODEL", &dir.path("x.onnx"))],
    );
    assert_bad_input(&run, &["x.onnx", "--model"]);
    // nothing was written by any failed run
    assert!(!Path::new(&out).exists());

    // a saturated and a black photograph are answered, not refused
    for p in [photo, black.to_str().unwrap()] {
        let run = vispi(&["infer", p, "-o", &out, "--model", &fixture("tiny.onnx")]);
        assert_eq!(run.code, 0, "{}", run.stderr);
    }
}

//! The runtime on the tiny models `models/vispi_net/export.py --fixtures` writes: parity with
//! PyTorch, the contract's refusals, outputs a model lacks, pre- and post-processing.
//! These tests need ONNX Runtime (README's setup installs it) and fail, saying so, without it.

use pano::Blame as _;
use std::path::{Path, PathBuf};

use inference::contract::Head;
use inference::{InferenceError, Model, ModelOptions};
use pano::{Plane, Signal};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn load(name: &str) -> Result<Model, InferenceError> {
    let runtime = inference::runtime::shared().unwrap_or_else(|e| panic!("{e}"));
    let options = ModelOptions {
        threads: Some(1),
        cpu_only: true,
    };
    Model::load(runtime, &fixture(name), &options)
}

#[test]
fn onnx_runtime_matches_pytorch_within_1e_4() {
    let mut model = load("tiny.onnx").unwrap();
    let reference = inference::parity::read(&fixture("tiny.parity.bin")).unwrap();
    assert_eq!(reference.stride, 1);
    let worst = inference::parity::check(&mut model, &reference).unwrap();
    assert_eq!(worst.len(), 7);
    for (name, err) in worst {
        assert!(err <= 1e-4, "{name}: |onnxruntime - torch| = {err}");
    }
}

#[test]
fn the_contract_is_read_from_the_model() {
    let model = load("tiny.onnx").unwrap();
    let c = &model.contract;
    assert_eq!((c.height, c.width), (32, 64));
    assert_eq!(c.classes, vec![1, 2, 8, 9, 22, 35]);
    assert_eq!(c.heads, Head::ALL.to_vec());
    assert_eq!(model.provider, "CPU");
}

#[test]
fn models_that_break_the_contract_are_refused_saying_what_and_why() {
    let cases = [
        (
            "input-named-image.onnx",
            "one input named 'rgb'",
            "[\"image\"]",
        ),
        ("no-resolution.onnx", "HxW", "no such key"),
        ("five-classes.onnx", "[N, 5, 32, 64]", "[1, 6, 32, 64]"),
        ("unknown-output.onnx", "one of depth", "'features'"),
        (
            "normal-two-channels.onnx",
            "[N, 3, 32, 64]",
            "[1, 2, 32, 64]",
        ),
    ];
    for (file, expected, found) in cases {
        let err = load(file).unwrap_err();
        let text = err.to_string();
        match &err {
            InferenceError::Contract { path, breach } => {
                assert!(path.ends_with(file), "{text}");
                assert!(breach.expected.contains(expected), "{file}: {text}");
                assert_eq!(breach.found, found, "{file}: {text}");
            }
            other => panic!("{file}: expected a contract breach, got {other}"),
        }
        assert!(err.is_bad_input());
        assert!(text.contains(file) && text.contains("contract"), "{text}");
    }
}

#[test]
fn a_missing_or_corrupt_model_is_a_clear_error() {
    let err = load("no-such-model.onnx").unwrap_err();
    assert!(
        matches!(err, InferenceError::ModelUnreadable { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("no-such-model.onnx"));
    let err = load("tiny.parity.bin").unwrap_err();
    assert!(
        matches!(err, InferenceError::ModelUnreadable { .. }),
        "{err}"
    );
}

fn panorama(w: u32, h: u32) -> Plane<[u8; 3]> {
    Plane::from_fn(w, h, |x, y| {
        [
            (x * 255 / w) as u8,
            (y * 255 / h) as u8,
            ((x + y) % 256) as u8,
        ]
    })
}

#[test]
fn inference_returns_every_output_at_the_panorama_size() {
    let mut model = load("tiny.onnx").unwrap();
    // 100 x 200 is no integer multiple of 32 x 64
    let pano = panorama(200, 100);
    let mut stages = Vec::new();
    let out = model.infer(&pano, |s| stages.push(s)).unwrap();
    assert_eq!(stages.len(), 3);
    assert_eq!(out.timings.len(), 3);
    let b = &out.bundle;
    assert_eq!(b.signals(), Signal::ALL.to_vec());
    assert_eq!(b.size(), Some((200, 100)));
    assert_eq!(b.rgb.as_ref().unwrap(), &pano);
    let depth = b.depth_m.as_ref().unwrap();
    assert!(depth.data().iter().all(|d| d.is_finite() && *d > 0.0));
    let normal = b.normal.as_ref().unwrap();
    assert!(
        normal
            .data()
            .iter()
            .all(|n| (n.length() - 1.0).abs() < 1e-4)
    );
    let classes = &model.contract.classes;
    assert!(
        b.semantic
            .as_ref()
            .unwrap()
            .data()
            .iter()
            .all(|id| classes.contains(id))
    );
    let shading = b.shading.as_ref().unwrap();
    assert!(
        shading
            .data()
            .iter()
            .all(|s| s.x >= 0.0 && s.x == s.y && s.y == s.z)
    );
}

#[test]
fn outputs_a_model_lacks_are_not_produced() {
    let mut model = load("depth-and-semantic.onnx").unwrap();
    assert_eq!(model.contract.heads, vec![Head::Depth, Head::Semantic]);
    let out = model.infer(&panorama(128, 64), |_| {}).unwrap();
    assert_eq!(
        out.bundle.signals(),
        vec![Signal::Rgb, Signal::Depth, Signal::Semantic]
    );
}

#[test]
fn a_wrong_input_size_is_an_error_not_a_crash() {
    let mut model = load("tiny.onnx").unwrap();
    let err = model.run(vec![0.5; 10]).unwrap_err();
    assert!(err.to_string().contains("expected 3 × 32 × 64"), "{err}");
    // NaN and inf inputs run and give an answer of the right shape
    let mut bad = vec![0.5; 3 * 32 * 64];
    bad[7] = f32::NAN;
    bad[8] = f32::INFINITY;
    assert_eq!(model.run(bad).unwrap().len(), 7);
}

#[test]
fn the_empty_room_is_the_photograph_where_there_is_no_clutter() {
    let mut model = load("tiny.onnx").unwrap();
    let pano = panorama(256, 128);
    let out = model.infer(&pano, |_| {}).unwrap();
    let (empty, mask) = (out.bundle.empty.unwrap(), out.bundle.mask.unwrap());
    for ((e, &m), p) in empty.data().iter().zip(mask.data()).zip(pano.data()) {
        let t = f32::from(m) / 255.0;
        for c in 0..3 {
            // within the blend of the photo and the network's guess, and the photo where p = 0
            let (pc, ec) = (f32::from(p[c]), f32::from(e[c]));
            assert!(
                (ec - pc).abs() <= t * 255.0 + 1.0,
                "{ec} vs photo {pc} at p = {t}"
            );
        }
    }
}

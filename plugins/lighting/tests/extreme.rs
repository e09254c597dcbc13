//! Stiff and extreme rooms: each fit must finish without a panic, with finite lights and a finite
//! reported error (or, where nothing can be fitted, an input error that says why).

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

use lighting::fit::{FitData, FitOptions, FitResult, fit};
use lighting::model::{Ambient, Lighting, SgLight};
use lighting::output;
use pano::Blame as _;
use pano::fixtures::BoxRoom;
use pano::glam::DVec3;
use pano::{Bundle, Plane, nyu40};

/// Fits and checks everything the fit reports is finite; returns the result.
fn fit_checked(bundle: &Bundle) -> FitResult {
    let data = FitData::from_bundle(bundle, 1024, 3).expect("usable samples");
    let result = fit(&data, &FitOptions::default());
    assert!(!result.stages.is_empty());
    for stage in &result.stages {
        assert!(
            stage.params.iter().all(|v| v.is_finite()),
            "{:?}",
            stage.params
        );
        assert!(stage.sample_rmse.is_finite());
        let m = output::evaluate(bundle, &stage.lighting);
        assert!(m.rmse.is_finite() && m.ssim.is_finite(), "{m:?}");
        assert!((0.0..=1.0).contains(&m.rmse));
    }
    let (_, _, image) = output::render_linear(bundle, result.chosen_lighting());
    assert!(image.iter().flatten().all(|c| c.is_finite()));
    result
}

/// The box room's geometry, shaded by `lighting` instead of its own light.
fn shaded_by(lighting: &Lighting, width: u32) -> Bundle {
    let mut bundle = BoxRoom::default().render(width);
    let (w, h, linear) = output::render_linear(&bundle, lighting);
    let empty: Vec<[u8; 3]> = linear
        .iter()
        .map(|p| p.map(|c| output::srgb8(f64::from(c))))
        .collect();
    bundle.empty = Plane::from_vec(w, h, empty);
    bundle
}

fn ambient(level: f64) -> Ambient {
    Ambient::Constant([level; 3])
}

#[test]
fn very_sharp_spot_light() {
    let lighting = Lighting {
        lights: vec![SgLight {
            colour: DVec3::splat(8.0),
            position_m: DVec3::new(0.5, 1.1, -1.0),
            axis: DVec3::NEG_Y,
            sharpness: 300.0,
            decay: 2.0,
        }],
        ambient: ambient(0.05),
    };
    let result = fit_checked(&shaded_by(&lighting, 256));
    assert!(result.stages[result.chosen].sample_rmse < result.ambient_only_rmse);
}

#[test]
fn lamp_one_centimetre_from_a_wall() {
    let room = BoxRoom::default();
    let lighting = Lighting {
        lights: vec![SgLight {
            colour: DVec3::splat(0.3),
            position_m: DVec3::new(room.min.x + 0.01, 0.0, 0.5),
            axis: DVec3::X,
            sharpness: 2.0,
            decay: 2.0,
        }],
        ambient: ambient(0.1),
    };
    let mut bundle = shaded_by(&lighting, 256);
    // The wall right behind the lamp is what a segmenter would call the lamp.
    let eq = pano::Equirect::new(256, 128).unwrap();
    let lamp = lighting.lights[0].position_m;
    let depth = bundle.depth_m.clone().unwrap();
    let semantic = bundle.semantic.as_mut().unwrap();
    for y in 0..128 {
        for x in 0..256 {
            let p = eq.dir_from_pixel_f64(x, y) * f64::from(depth.get(x, y));
            if p.distance(lamp) < 0.15 {
                semantic.set(x, y, nyu40::LAMP);
            }
        }
    }
    let result = fit_checked(&bundle);
    let rmse = result.stages[result.chosen].sample_rmse;
    assert!(
        rmse < 0.7 * result.ambient_only_rmse,
        "{rmse} vs {}",
        result.ambient_only_rmse
    );
}

#[test]
fn image_a_hundred_times_too_dark() {
    let room = BoxRoom {
        light_intensity: BoxRoom::default().light_intensity / 100.0,
        ambient: BoxRoom::default().ambient / 100.0,
        ..BoxRoom::default()
    };
    fit_checked(&room.render(256));
}

#[test]
fn overexposed_with_many_clipped_pixels() {
    let room = BoxRoom {
        light_intensity: 12.0,
        ambient: 0.5,
        ..BoxRoom::default()
    };
    let bundle = room.render(256);
    let empty = bundle.empty.as_ref().unwrap();
    let clipped = empty
        .data()
        .iter()
        .filter(|c| c.iter().any(|&v| v >= 250))
        .count();
    assert!(clipped * 3 > empty.data().len(), "only {clipped} clipped");
    fit_checked(&bundle);

    // Everything clipped: nothing to fit, and the error says why.
    let blown = BoxRoom {
        light_intensity: 1e4,
        ambient: 50.0,
        ..BoxRoom::default()
    };
    let err = FitData::from_bundle(&blown.render(64), 1024, 3).unwrap_err();
    assert!(
        err.is_bad_input() && err.to_string().contains("clipped"),
        "{err}"
    );
}

#[test]
fn flat_ambient_light_with_no_dominant_source() {
    let room = BoxRoom {
        light_intensity: 0.0,
        ambient: 0.4,
        ..BoxRoom::default()
    };
    let result = fit_checked(&room.render(256));
    // Ambient alone explains it to 8-bit rounding; a light adds nothing worth keeping.
    assert!(
        result.ambient_only_rmse < 0.01,
        "{}",
        result.ambient_only_rmse
    );
    assert_eq!(result.stages[result.chosen].lights, 1);
}

#[test]
fn black_floor() {
    let mut bundle = BoxRoom::default().render(256);
    let semantic = bundle.semantic.clone().unwrap();
    let albedo = bundle.albedo.as_mut().unwrap();
    let empty = bundle.empty.as_mut().unwrap();
    for y in 0..semantic.height() {
        for x in 0..semantic.width() {
            if semantic.get(x, y) == nyu40::FLOOR {
                albedo.set(x, y, [0, 0, 0]);
                empty.set(x, y, [0, 0, 0]);
            }
        }
    }
    fit_checked(&bundle);
}

#[test]
fn nan_holes_in_depth() {
    let mut bundle = BoxRoom::default().render(256);
    let depth = bundle.depth_m.as_mut().unwrap();
    for y in 20..60 {
        for x in 0..256 {
            depth.set(x, y, f32::NAN);
        }
    }
    for x in 100..140 {
        depth.set(x, 100, f32::INFINITY);
        depth.set(x, 101, -1.0);
    }
    fit_checked(&bundle);
}

#[test]
fn no_window_or_lamp_labels() {
    let mut bundle = BoxRoom::default().render(256);
    let semantic = bundle.semantic.as_mut().unwrap();
    for v in semantic.data_mut() {
        if *v == nyu40::WINDOW || *v == nyu40::LAMP {
            *v = nyu40::WALL;
        }
    }
    let data = FitData::from_bundle(&bundle, 1024, 3).unwrap();
    assert_eq!(data.candidate_source, "ceiling");
    fit_checked(&bundle);
    bundle.semantic = None;
    let data = FitData::from_bundle(&bundle, 1024, 3).unwrap();
    assert_eq!(data.candidate_source, "upper view");
    fit_checked(&bundle);
}

#[test]
fn a_64_by_32_bundle() {
    let bundle = BoxRoom::default().render(64);
    assert_eq!(bundle.size(), Some((64, 32)));
    let result = fit_checked(&bundle);
    assert!(result.stages[result.chosen].sample_rmse < result.ambient_only_rmse);
}

#[test]
fn no_known_depth_is_an_input_error_that_says_so() {
    let mut bundle = BoxRoom::default().render(64);
    bundle.depth_m = Some(Plane::filled(64, 32, f32::NAN));
    let err = FitData::from_bundle(&bundle, 256, 1).unwrap_err();
    assert!(err.is_bad_input());
    assert!(err.to_string().contains("known depth"), "{err}");
    bundle.albedo = None;
    let err = FitData::from_bundle(&bundle, 256, 1).unwrap_err();
    assert!(err.to_string().contains("albedo.png"), "{err}");
}

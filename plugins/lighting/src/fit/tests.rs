#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

use pano::fixtures::BoxRoom;

use super::*;

fn box_data(room: &BoxRoom, width: u32, samples: usize) -> (Bundle, FitData) {
    let bundle = room.render(width);
    let data = FitData::from_bundle(&bundle, samples, 7).unwrap();
    (bundle, data)
}

/// Finite differences of the whole problem's gradient `Jᵀr` against the analytic one.
#[test]
fn problem_gradient_matches_finite_differences() {
    let (_, data) = box_data(&BoxRoom::default(), 128, 256);
    for ambient in [AmbientModel::Constant, AmbientModel::Sh2] {
        let problem = Problem {
            samples: &data.samples,
            lights: 2,
            ambient,
        };
        let n = problem.parameter_count();
        let mut x = vec![0.0; n];
        let lights = [
            [1.2, 0.9, 0.7, 0.3, 0.9, -0.4, 0.0, -2.0, 0.5, 2.0],
            [0.5, 0.6, 0.8, -1.0, 0.2, -2.0, 0.1, 0.3, 3.0, 1.5],
        ];
        for (i, l) in lights.iter().enumerate() {
            x[i * LIGHT_PARAMS..(i + 1) * LIGHT_PARAMS].copy_from_slice(l);
        }
        for v in x.iter_mut().skip(2 * LIGHT_PARAMS) {
            *v = 0.05;
        }
        let (cost, _, g) = problem.normal_equations(&x, &vec![true; n]);
        assert!((cost - problem.cost(&x)).abs() < 1e-12 * cost);
        for i in 0..n {
            let h = 1e-6;
            let (mut a, mut b) = (x.clone(), x.clone());
            a[i] += h;
            b[i] -= h;
            let fd = (problem.cost(&a) - problem.cost(&b)) / (2.0 * h);
            assert!(
                (g[i] - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                "{ambient:?} param {i}: {} vs {fd}",
                g[i]
            );
        }
    }
}

#[test]
fn samples_skip_emitters_unknown_depth_and_clipped_pixels() {
    let mut bundle = BoxRoom::default().render(128);
    if let Some(d) = bundle.depth_m.as_mut() {
        for y in 0..64 {
            for x in 0..32 {
                d.set(x, y, f32::NAN);
            }
        }
    }
    let data = FitData::from_bundle(&bundle, 2048, 1).unwrap();
    assert!(!data.samples.is_empty());
    assert_eq!(data.candidate_source, "window/lamp");
    let eq = Equirect::new(128, 64).unwrap();
    for s in &data.samples {
        assert!(s.point.is_finite());
        let (x, y) = eq.pixel_from_dir(s.point);
        assert!(x >= 32, "sample in the NaN hole at {x},{y}");
        let label = bundle.semantic.as_ref().unwrap().get(x, y);
        assert!(!is_emitter(label));
        assert!(s.target.max_element() < f64::from(SATURATED) / 255.0);
    }
}

#[test]
fn same_seed_same_fit() {
    let (_, data) = box_data(&BoxRoom::default(), 128, 512);
    let options = FitOptions {
        max_lights: 2,
        ..FitOptions::default()
    };
    let a = fit(&data, &options);
    let b = fit(&data, &options);
    assert_eq!(a.stages.len(), b.stages.len());
    for (sa, sb) in a.stages.iter().zip(&b.stages) {
        assert_eq!(sa.params, sb.params);
    }
}

/// The box room is lit by one point light and ambient: one light explains it, the fit stops
/// there and its error is small.
#[test]
fn box_room_gets_one_light_near_the_true_one() {
    let room = BoxRoom::default();
    let (_, data) = box_data(&room, 256, 1024);
    let result = fit(&data, &FitOptions::default());
    let chosen = &result.stages[result.chosen];
    assert_eq!(
        chosen.lights,
        1,
        "stages: {:?}",
        result
            .stages
            .iter()
            .map(|s| (s.lights, s.sample_rmse))
            .collect::<Vec<_>>()
    );
    assert!(chosen.sample_rmse < 0.02, "rmse {}", chosen.sample_rmse);
    assert!(chosen.sample_rmse < 0.5 * result.ambient_only_rmse);
    let light = chosen.lighting.lights[0];
    assert!(
        light.position_m.distance(room.light_pos) < 0.3,
        "light at {} vs {}",
        light.position_m,
        room.light_pos
    );
}

#[test]
fn stages_never_get_worse() {
    let (_, data) = box_data(&BoxRoom::default(), 128, 512);
    let result = fit(
        &data,
        &FitOptions {
            max_lights: 3,
            min_gain: 0.0,
            ..FitOptions::default()
        },
    );
    let mut prev = result.ambient_only_rmse;
    for s in &result.stages {
        if s.accepted {
            assert!(s.sample_rmse <= prev + 1e-15, "{} > {prev}", s.sample_rmse);
            prev = s.sample_rmse;
        }
    }
}

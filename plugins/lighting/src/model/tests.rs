#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

use proptest::prelude::*;

use super::*;
use pano::colour::{linear_from_srgb, linear_from_srgb8, srgb8_from_linear};

fn fd_check(position: DVec3, emission: DVec3, decay: f64, point: DVec3, normal: DVec3) {
    let t = light_term(position, emission, decay, point, normal);
    let h = 1e-6;
    let g = |p: DVec3, k: DVec3, dec: f64| light_term(p, k, dec, point, normal).value;
    for axis in 0..3 {
        let mut e = DVec3::ZERO;
        e[axis] = h;
        let fd_p =
            (g(position + e, emission, decay) - g(position - e, emission, decay)) / (2.0 * h);
        let fd_k =
            (g(position, emission + e, decay) - g(position, emission - e, decay)) / (2.0 * h);
        let tol = 1e-5 * (1.0 + t.value.abs() + fd_p.abs());
        assert!(
            (t.d_position[axis] - fd_p).abs() < tol,
            "∂p{axis} at {position}: {} vs {fd_p}",
            t.d_position[axis]
        );
        assert!(
            (t.d_emission[axis] - fd_k).abs() < 1e-5 * (1.0 + fd_k.abs()),
            "∂k{axis} at {emission}: {} vs {fd_k}",
            t.d_emission[axis]
        );
    }
    let fd_g = (g(position, emission, decay + h) - g(position, emission, decay - h)) / (2.0 * h);
    assert!((t.d_decay - fd_g).abs() < 1e-5 * (1.0 + fd_g.abs()));
}

#[test]
fn derivatives_match_finite_differences() {
    let point = DVec3::new(0.3, -1.2, -2.0);
    let n = DVec3::Y;
    for position in [
        DVec3::new(0.1, 1.0, -0.5),
        DVec3::new(0.3, -1.15, -2.0),  // 5 cm above the point
        DVec3::new(2.0, -1.3, -2.0),   // grazing, just below the horizon
        DVec3::new(0.31, -1.19, -2.0), // inside the light's radius
    ] {
        for emission in [
            DVec3::ZERO,
            DVec3::new(0.0, -3.0, 0.0),
            DVec3::new(1.0, 0.5, -40.0),
        ] {
            for decay in [0.0, 2.0, 3.5] {
                fd_check(position, emission, decay, point, n);
            }
        }
    }
}

#[test]
fn light_on_the_surface_is_finite_and_continuous() {
    let point = DVec3::new(1.0, 0.0, 0.0);
    let k = DVec3::new(0.0, 0.0, 30.0);
    let at = light_term(point, k, 2.0, point, DVec3::X);
    // e = 1, a = r₀^(−γ), D(·, 0) = ¼.
    let expected = LIGHT_RADIUS_M.powf(-2.0) / 4.0;
    assert!((at.value - expected).abs() < 1e-12, "{}", at.value);
    assert!(at.d_position.is_finite() && at.d_emission.is_finite());
    for dir in [DVec3::X, DVec3::Y, -DVec3::X, DVec3::new(0.0, 0.6, -0.8)] {
        let near = light_term(point + dir * 1e-7, k, 2.0, point, DVec3::X);
        assert!((near.value - at.value).abs() < 1e-6 * at.value, "{dir}");
    }
}

#[test]
fn far_isotropic_light_is_the_inverse_square_law() {
    let t = light_term(
        DVec3::new(0.0, 100.0, 0.0),
        DVec3::ZERO,
        2.0,
        DVec3::ZERO,
        DVec3::Y,
    );
    let expected = 1.0 / (1e4 + LIGHT_RADIUS_M * LIGHT_RADIUS_M);
    assert!((t.value - expected).abs() < 1e-6 * expected);
}

#[test]
fn spot_light_emits_along_its_axis() {
    let point = DVec3::ZERO;
    let light = DVec3::new(0.0, 2.0, 0.0);
    let down = light_term(light, DVec3::new(0.0, -20.0, 0.0), 2.0, point, DVec3::Y);
    let up = light_term(light, DVec3::new(0.0, 20.0, 0.0), 2.0, point, DVec3::Y);
    assert!(down.value > 1e10 * up.value && up.value >= 0.0);
}

#[test]
fn srgb_round_trip_and_derivative() {
    for v in [0.0, 0.001, 0.003_130_8, 0.01, 0.2, 0.5, 1.0] {
        let (e, de) = srgb_encode(v);
        assert!((linear_from_srgb(e) - v).abs() < 1e-9, "{v}");
        let h = 1e-8;
        let fd = (srgb_encode(v + h).0 - srgb_encode(v - h).0) / (2.0 * h);
        if v != 0.003_130_8 {
            assert!((de - fd).abs() < 1e-4 * fd, "{v}: {de} vs {fd}");
        }
    }
    assert!(srgb_encode(-0.1).0 < 0.0);
}

#[test]
fn srgb8_tables_agree_with_the_functions() {
    for code in 0..=255u8 {
        assert_eq!(
            linear_from_srgb8(code),
            linear_from_srgb(f64::from(code) / 255.0)
        );
        let lin = linear_from_srgb8(code);
        assert_eq!(srgb8_from_linear(lin), code);
    }
    for i in 0..10_000 {
        let v = i as f64 / 9_999.0;
        let direct = (srgb_encode(v).0 * 255.0).round() as u8;
        let fast = srgb8_from_linear(v);
        assert!(direct.abs_diff(fast) <= 1, "{v}: {direct} vs {fast}");
    }
    assert_eq!(srgb8_from_linear(-1.0), 0);
    assert_eq!(srgb8_from_linear(5.0), 255);
    assert_eq!(srgb8_from_linear(f64::NAN), 0);
}

#[test]
fn sh_basis_integrates_to_orthonormal() {
    let dirs = pano::sample::stratified_sphere(20000, 3);
    let mut gram = [[0.0f64; 9]; 9];
    for d in &dirs {
        let y = sh2_basis(*d);
        for i in 0..9 {
            for j in 0..9 {
                gram[i][j] += y[i] * y[j] * 4.0 * std::f64::consts::PI / dirs.len() as f64;
            }
        }
    }
    for (i, row) in gram.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let expected = if i == j { 1.0 } else { 0.0 };
            assert!((v - expected).abs() < 0.01, "{i},{j}: {v}");
        }
    }
}

proptest! {
    #[test]
    fn finite_everywhere(
        px in -5.0f64..5.0, py in -5.0f64..5.0, pz in -5.0f64..5.0,
        kx in -200.0f64..200.0, ky in -200.0f64..200.0, kz in -200.0f64..200.0,
        decay in 0.0f64..4.0, nx in -1.0f64..1.0, ny in -1.0f64..1.0,
        scale in prop_oneof![Just(0.0), Just(1e-12), Just(1e-3), Just(1.0)],
    ) {
        let point = DVec3::new(0.2, -0.3, 0.1);
        let pos = point + DVec3::new(px, py, pz) * scale;
        let normal = DVec3::new(nx, ny, 0.3).normalize_or_zero();
        let t = light_term(pos, DVec3::new(kx, ky, kz), decay, point, normal);
        prop_assert!(t.value.is_finite() && t.value >= 0.0);
        let v = light_value(pos, DVec3::new(kx, ky, kz), decay, point, normal);
        prop_assert!((v - t.value).abs() <= 1e-12 * t.value.abs() + 1e-300, "{} vs {}", v, t.value);
        prop_assert!(t.d_position.is_finite() && t.d_emission.is_finite() && t.d_decay.is_finite());
    }
}

/// The ambient's floor: none for a constant ambient (it is its own mean), and a dim, positive
/// light on every normal for an order-2 fit that goes negative (the demo room's, issue 21).
#[test]
fn the_ambient_floor_keeps_every_normal_lit() {
    let constant = Ambient::Constant([0.1, 0.2, 0.0]);
    let floor = constant.floor();
    assert!(
        (floor - DVec3::new(0.05, 0.1, 0.0)).abs().max_element() < 1e-12,
        "{floor}"
    );
    assert_eq!(constant.shading(DVec3::X, floor), DVec3::new(0.1, 0.2, 0.0));
    // The demo room's fitted ambient (red channel): zero mean, −0.31 towards −X.
    let mut sh = [[0.0; 3]; 9];
    for (k, c) in [(1, 0.043), (2, 0.231), (3, 0.381), (6, 0.058), (8, -0.197)] {
        sh[k] = [c; 3];
    }
    let fitted = Ambient::Sh2(sh);
    assert!(fitted.irradiance(-DVec3::X).x < -0.3);
    let floor = fitted.floor();
    assert!(floor.x > 0.02 && floor.x < 0.1, "{floor}");
    for dir in [
        DVec3::X,
        -DVec3::X,
        DVec3::Y,
        -DVec3::Y,
        DVec3::Z,
        -DVec3::Z,
    ] {
        let a = fitted.shading(dir, floor);
        assert!(
            a.x >= floor.x && a.x >= fitted.irradiance(dir).x,
            "{dir}: {a}"
        );
    }
    // A black room has no floor.
    assert_eq!(Ambient::Constant([0.0; 3]).floor(), DVec3::ZERO);
}

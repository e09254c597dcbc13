#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

use proptest::prelude::*;

use super::*;
use crate::diffuse;
use crate::model::{SgLight, sh2_basis, srgb_encode as srgb_encode_f64};

#[test]
fn exp2_over_its_range_and_beyond() {
    let mut worst = 0.0f64;
    for i in 0..=2_000_000 {
        let x = -126.0 + 252.0 * f64::from(i) / 2_000_000.0;
        let ours = f64::from(exp2(x as f32));
        let exact = (x as f32 as f64).exp2();
        worst = worst.max((ours - exact).abs() / exact);
    }
    assert!(worst < 3e-7, "{worst:e}");
    assert_eq!(exp2(0.0), 1.0);
    assert_eq!(exp2(1.0), 2.0);
    assert!(exp2(-1e30) > 0.0 && exp2(-1e30) < 1.2e-38);
    assert!(exp2(1e30).is_finite());
    assert!(exp2(f32::NAN).is_nan());
}

#[test]
fn log2_over_positive_normal_floats() {
    let mut worst = 0.0f64;
    for i in 0..=2_000_000 {
        let x = 10f64.powf(-37.0 + 74.0 * f64::from(i) / 2_000_000.0) as f32;
        let exact = f64::from(x).log2();
        // The result itself is an f32: half an ulp of |log₂ x| ≤ 126 is up to 3.8e-6.
        let err = (f64::from(log2(x)) - exact).abs() - 6e-8 * exact.abs();
        worst = worst.max(err);
    }
    assert!(worst < 3e-7, "{worst:e}");
    for k in -126..=127 {
        assert_eq!(log2(2f32.powi(k)), k as f32, "2^{k}");
    }
}

#[test]
fn erfcx_f32_matches_the_f64_one() {
    let mut worst = 0.0f64;
    for i in 0..=1_000_000 {
        let x = if i < 500_000 {
            12.0 * f64::from(i) / 500_000.0
        } else {
            12.0 * 10f64.powf(6.0 * f64::from(i - 500_000) / 500_000.0)
        };
        let exact = diffuse::erfcx(x);
        worst = worst.max((f64::from(erfcx(x as f32)) - exact).abs() / exact);
    }
    assert!(worst < 8e-7, "{worst:e}");
}

/// The f32 `D` against the f64 one over the kernel's range, both branches.
#[test]
fn diffuse_matches_the_f64_model() {
    let (mut full, mut band, mut sharp) = (0.0f64, 0.0f64, 0.0f64);
    for li in 0..=600 {
        let lambda = 10f64.powf(6.0 * f64::from(li) / 600.0).max(1.0 + 1e-6) as f32;
        for mi in 0..=800 {
            let mu = (-1.0 + 2.0 * f64::from(mi) / 800.0) as f32;
            let exact = diffuse::clamped_cosine_value(f64::from(mu), f64::from(lambda));
            if lambda < LAMBDA_SHARP {
                full = full.max((f64::from(diffuse_near(mu, lambda)) - exact).abs());
            } else if mu * mu * lambda <= LAMBDA_SHARP {
                band = band.max((f64::from(diffuse_band(mu, lambda)) - exact).abs());
            } else {
                let cheap = f64::from(mu.max(0.0) * (1.0 - 1.0 / lambda));
                sharp = sharp.max((cheap - exact).abs());
            }
        }
    }
    assert!(full < 2e-6, "near {full:e}");
    assert!(band < 2e-6, "band {band:e}");
    assert!(sharp < 1e-6, "sharp {sharp:e}");
}

fn ea_f64(light: DVec3, k: DVec3, decay: f64, point: DVec3) -> f64 {
    let r2 = LIGHT_RADIUS_M * LIGHT_RADIUS_M;
    let l = light - point;
    let q = l.length_squared();
    let omega = l.normalize_or_zero();
    let s = q / (q + r2);
    (-s * (k.length() + k.dot(omega))).exp() * (q + r2).powf(-0.5 * decay)
}

proptest! {
    /// `g` of the kernel against the f64 model from 1 mm to 100 m, every direction, emission and
    /// decay, the f64 fallback lanes included.
    #[test]
    fn light_factor_matches_the_f64_model(
        log_d in -3.0f64..2.0, dx in -1.0f64..1.0, dy in -1.0f64..1.0, dz in -1.0f64..1.0,
        nx in -1.0f64..1.0, ny in -1.0f64..1.0, nz in -1.0f64..1.0,
        kx in -200.0f64..200.0, ky in -200.0f64..200.0, kz in -200.0f64..200.0,
        k_scale in 0.0f64..1.0, decay in 0.0f64..4.0,
    ) {
        let dir = DVec3::new(dx, dy, dz).normalize_or(DVec3::Y);
        let normal = DVec3::new(nx, ny, nz).normalize_or(DVec3::Z);
        let point = DVec3::new(0.3, -1.2, 2.0);
        let light = point + dir * 10f64.powf(log_d);
        let k = DVec3::new(kx, ky, kz) * k_scale * k_scale;
        // The kernel's inputs are f32: the reference is the f64 model at the rounded inputs
        // (the exponent can reach 10², so rounding the inputs alone moves e·a by 1e-5).
        let round = |v: DVec3| v.as_vec3().as_dvec3();
        let (light, k, point, normal) = (round(light), round(k), round(point), round(normal));
        let kernel = RenderLight::new(light, k, decay);
        let mut out = [0.0f32];
        kernel.values(&[point.as_vec3().to_array()], &[normal.as_vec3().to_array()], &mut out);
        let exact32 = light_value(light, k, decay, point, normal);
        // e·a = exp(x) in f32 carries the rounding of x itself, |x|·6e-8; below f32's normal
        // range (1.2e-38) the kernel does not resolve values.
        let ea = ea_f64(light, k, decay, point);
        let tol = ea * (2e-6 + 4e-7 * ea.ln().abs()) + 1e-6 * exact32.abs() + 1e-37;
        prop_assert!((f64::from(out[0]) - exact32).abs() <= tol,
            "{} vs {exact32}, tol {tol:e}", out[0]);
    }
}

#[test]
fn irradiance_matches_the_f64_lighting_for_both_ambients() {
    let light = SgLight {
        colour: DVec3::new(3.0, 2.0, 1.0),
        position_m: DVec3::new(0.2, 1.3, -0.4),
        axis: DVec3::NEG_Y,
        sharpness: 4.0,
        decay: 2.0,
    };
    let mut sh = [[0.0; 3]; 9];
    for (b, c) in sh.iter_mut().enumerate() {
        *c = [0.3 - 0.05 * b as f64, 0.2, 0.1 + 0.02 * b as f64];
    }
    for ambient in [Ambient::Constant([0.1, 0.2, 0.3]), Ambient::Sh2(sh)] {
        let lighting = Lighting {
            lights: vec![
                light,
                SgLight {
                    position_m: DVec3::new(-1.0, 0.5, 1.0),
                    ..light
                },
            ],
            ambient,
        };
        let prepared = RenderLighting::new(&lighting);
        let mut s = Surfaces::default();
        for i in 0..CHUNK {
            let a = i as f64 * 0.37;
            let p = DVec3::new(a.cos() * 2.0, -1.0 + (i % 7) as f64 * 0.4, a.sin() * 1.5);
            let n = DVec3::new(a.sin(), (a * 1.7).cos(), 0.3).normalize_or_zero();
            for c in 0..3 {
                s.point[c][i] = p[c] as f32;
                s.normal[c][i] = n[c] as f32;
            }
        }
        s.len = CHUNK;
        let mut out = [[0.0; CHUNK]; 3];
        prepared.irradiance(&s, &mut out, &mut Scratch::default());
        for i in 0..CHUNK {
            let p = DVec3::new(
                s.point[0][i].into(),
                s.point[1][i].into(),
                s.point[2][i].into(),
            );
            let n = DVec3::new(
                s.normal[0][i].into(),
                s.normal[1][i].into(),
                s.normal[2][i].into(),
            );
            let exact = lighting.irradiance(p, n);
            for c in 0..3 {
                let e = exact[c];
                assert!(
                    (f64::from(out[c][i]) - e).abs() < 2e-5 * (1.0 + e.abs()),
                    "{i} {c}: {} {e}",
                    out[c][i]
                );
            }
        }
    }
    // The f32 SH constants are the f64 ones.
    let b = sh2_basis(DVec3::new(0.48, 0.6, 0.64));
    assert!(
        (b[0] - 0.282_094_8).abs() < 1e-7
            && (b[8] - 0.546_274_2 * (0.48 * 0.48 - 0.36)).abs() < 1e-7
    );
}

#[test]
fn srgb_encode_matches_the_exact_one() {
    let mut worst = 0.0f64;
    let n = 1_000_000;
    for i in 0..=n {
        let x = f64::from(i) / f64::from(n);
        let x = x * x; // dense near black, where the curve is steep
        let ours = f64::from(srgb_encode(x as f32));
        let exact = srgb_encode_f64(f64::from(x as f32)).0;
        worst = worst.max((ours - exact).abs() / exact.max(1e-3));
    }
    assert!(worst < 1e-6, "{worst:e}");
    assert_eq!(srgb_encode(0.0), 0.0);
}

#[test]
fn half_bits_are_those_of_the_half_crate() {
    use exr::prelude::f16;
    let check = |x: f32| {
        let ours = half_bits(x);
        let theirs = f16::from_f32(x).to_bits();
        if x.is_nan() {
            assert!(ours & 0x7C00 == 0x7C00 && ours & 0x03FF != 0, "{x}");
        } else {
            assert_eq!(ours, theirs, "{x} ({:#x})", x.to_bits());
        }
    };
    for bits in (0..=u32::MAX).step_by(997) {
        check(f32::from_bits(bits));
    }
    for x in [
        0.0,
        -0.0,
        65504.0,
        65520.0,
        65519.99,
        6.1e-5,
        5.96e-8,
        2.98e-8,
        1e-10,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        1.0,
        0.5,
    ] {
        check(x);
    }
}

/// The table agrees with pano's bisection on every f32 in [0, 1.5] that is a multiple of 61 ulps
/// apart, on both sides of every bucket boundary and every code edge, and on the special values.
#[test]
fn srgb8_table_is_exact() {
    let table = Srgb8Table::get();
    let check = |x: f32| {
        assert_eq!(
            table.code(x),
            pano::colour::srgb8_from_linear(f64::from(x)),
            "{x:e} ({:#x})",
            x.to_bits()
        );
    };
    for bits in (0..=1.5f32.to_bits()).step_by(61) {
        check(f32::from_bits(bits));
    }
    for b in 0..=((SRGB8_ONE_BITS - SRGB8_MIN_BITS) >> SRGB8_BUCKET_SHIFT) {
        let at = SRGB8_MIN_BITS + (b << SRGB8_BUCKET_SHIFT);
        for d in [-2i32, -1, 0, 1, 2] {
            check(f32::from_bits(at.wrapping_add_signed(d)));
        }
    }
    for e in table.edge.iter().filter(|e| e.is_finite()) {
        for d in [-1i32, 0, 1] {
            check(f32::from_bits(e.to_bits().wrapping_add_signed(d)));
        }
    }
    for x in [
        0.0,
        -0.0,
        -1.0,
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        1.0,
        1e-30,
        7.0,
    ] {
        check(x);
    }
}

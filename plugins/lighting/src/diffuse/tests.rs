#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

use proptest::prelude::*;

use super::*;

const SHARPNESSES: [f64; 17] = [
    1e-4, 1e-3, 1e-2, 0.1, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 5.0, 10.0, 30.0, 100.0, 1e3, 3e3, 1e4,
];

fn mus(n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |i| -1.0 + 2.0 * i as f64 / (n - 1) as f64)
}

/// The quadrature itself is right: closed forms at μ = ±1 (the upper and lower hemispherical
/// integrals, exact) and the flat-lobe value ¼.
#[test]
fn quadrature_matches_closed_forms() {
    for lambda in SHARPNESSES {
        let (u, _, m, _) = upper_lower(lambda);
        let den = 2.0 * exp_ratio(2.0 * lambda);
        let up = quadrature::clamped_cosine(1.0, lambda);
        let down = quadrature::clamped_cosine(-1.0, lambda);
        assert!(
            (up - u / den).abs() < 1e-10,
            "λ {lambda}: {up} vs {}",
            u / den
        );
        let lower = (-lambda).exp() * m / den;
        assert!(
            (down - lower).abs() < 1e-10,
            "λ {lambda}: {down} vs {lower}"
        );
    }
    assert!((quadrature::clamped_cosine(0.3, 0.0) - 0.25).abs() < 1e-10);
}

/// The accuracy table of the crate docs. Prints, per sharpness, the worst absolute error of `D`
/// over 401 cosines for Tokuyoshi's form and for Hill's fit, and asserts the former everywhere.
#[test]
fn accuracy_table() {
    let mut worst: f64 = 0.0;
    println!("| λ | worst abs. error, ours | at μ | worst abs. error, Hill | D(1, λ) |");
    println!("|---|---|---|---|---|");
    for lambda in SHARPNESSES {
        let (mut ours, mut at, mut hill) = (0.0f64, 0.0, 0.0f64);
        for mu in mus(401) {
            let reference = quadrature::clamped_cosine(mu, lambda);
            let err = (clamped_cosine(mu, lambda).value - reference).abs();
            if err > ours {
                ours = err;
                at = mu;
            }
            hill = hill.max((hill_fitted(mu, lambda) - reference).abs());
        }
        worst = worst.max(ours);
        println!(
            "| {lambda:e} | {ours:.2e} | {at:+.3} | {hill:.2e} | {:.6} |",
            quadrature::clamped_cosine(1.0, lambda)
        );
    }
    println!("worst error of ours over all: {worst:.3e}");
    assert!(worst < 2.5e-3, "worst {worst}");
}

#[test]
fn hill_is_wrong_below_one_ours_is_not() {
    let reference = quadrature::clamped_cosine(1.0, 0.5);
    assert!(hill_fitted(0.0, 0.5) < 0.0 || (hill_fitted(1.0, 0.5) - reference).abs() > 0.05);
    assert!((clamped_cosine(1.0, 0.5).value - reference).abs() < 1e-3);
}

#[test]
fn limits() {
    for mu in mus(21) {
        assert!((clamped_cosine(mu, 0.0).value - 0.25).abs() < 1e-15, "{mu}");
        let point = clamped_cosine(mu, f64::INFINITY).value;
        assert!((point - mu.max(0.0)).abs() < 1e-6, "{mu}: {point}");
    }
    let nan = clamped_cosine(f64::NAN, f64::NAN);
    assert!(nan.value.is_finite() && nan.d_mu.is_finite() && nan.d_lambda.is_finite());
    assert_eq!(clamped_cosine(0.5, -3.0), clamped_cosine(0.5, 0.0));
}

#[test]
fn derivatives_match_finite_differences() {
    for lambda in [0.0, 1e-3, 0.2, 0.999, 1.0, 1.001, 3.0, 40.0, 2e3] {
        for mu in [-0.95, -0.5, -0.01, 0.0, 0.2, 0.7, 0.99] {
            let d = clamped_cosine(mu, lambda);
            let h = 1e-6;
            let fd_mu = (clamped_cosine(mu + h, lambda).value
                - clamped_cosine(mu - h, lambda).value)
                / (2.0 * h);
            assert!(
                (d.d_mu - fd_mu).abs() < 1e-6 * (1.0 + fd_mu.abs()),
                "μ {mu} λ {lambda}: {} vs {fd_mu}",
                d.d_mu
            );
            let hl = 1e-6 * (1.0 + lambda);
            let lo = (lambda - hl).max(0.0);
            let fd_l = (clamped_cosine(mu, lambda + hl).value - clamped_cosine(mu, lo).value)
                / (lambda + hl - lo);
            assert!(
                (d.d_lambda - fd_l).abs() < 1e-6 * (1.0 + fd_l.abs()),
                "μ {mu} λ {lambda}: {} vs {fd_l}",
                d.d_lambda
            );
        }
    }
}

/// `erfc` against libm's (fdlibm, < 1 ulp) over its whole range and beyond: relative error below
/// 2e-13 where the value is above 1e-290, absolute below 1e-300 further out, exact limits.
#[test]
fn erfc_matches_libm_over_the_range_and_edges() {
    let mut worst = 0.0f64;
    let grid = (0..=400_000).map(|i| -8.0 + 36.0 * f64::from(i) / 400_000.0);
    let tiny = [
        0.0, -0.0, 1e-300, -1e-300, 1e-12, -1e-12, 0.5, -0.5, 0.84375, 1.25, 2.857, 6.0,
    ];
    for x in grid.chain(tiny) {
        let (ours, reference) = (erfc(x), libm::erfc(x));
        if reference > 1e-290 {
            worst = worst.max((ours - reference).abs() / reference);
        } else {
            assert!(ours.abs() < 1e-290 && ours >= 0.0, "{x}: {ours}");
        }
    }
    assert!(worst < 2e-13, "worst relative error {worst:e}");
    assert_eq!(erfc(f64::INFINITY), 0.0);
    assert_eq!(erfc(f64::NEG_INFINITY), 2.0);
    assert_eq!(erfc(1e300), 0.0);
    assert!((erfc(0.0) - 1.0).abs() < 1e-13);
    assert!(erfc(f64::NAN).is_nan());
    // erfcx: 1 at 0, its asymptote 1/(√π x)(1 − 1/(2x²)) far out, 0 at ∞, negative as 0.
    assert!((erfcx(0.0) - 1.0).abs() < 1e-13);
    for x in [1e3, 1e6, 1e12, 1e100] {
        let asymptote = INV_SQRT_PI / x * (1.0 - 0.5 / (x * x));
        assert!((erfcx(x) - asymptote).abs() < 1e-12 * asymptote, "{x}");
    }
    assert_eq!(erfcx(f64::INFINITY), 0.0);
    assert_eq!(erfcx(-3.0), erfcx(0.0));
}

#[test]
fn series_and_closed_forms_agree_at_the_switch() {
    let below = clamped_cosine(0.4, SERIES_BELOW);
    let above = clamped_cosine(0.4, SERIES_BELOW * (1.0 + 1e-12));
    assert!((below.value - above.value).abs() < 1e-12);
    assert!((below.d_lambda - above.d_lambda).abs() < 1e-10);
}

proptest! {
    #[test]
    fn value_only_path_is_the_same_number(mu in -1.5f64..1.5, log_l in -20.0f64..20.0) {
        let lambda = 10f64.powf(log_l);
        prop_assert_eq!(clamped_cosine_value(mu, lambda), clamped_cosine(mu, lambda).value);
    }

    #[test]
    fn finite_bounded_everywhere(mu in -1.5f64..1.5, log_l in -20.0f64..20.0) {
        let d = clamped_cosine(mu, 10f64.powf(log_l));
        prop_assert!(d.value.is_finite() && d.d_mu.is_finite() && d.d_lambda.is_finite());
        prop_assert!((-1e-12..=1.0 + 1e-12).contains(&d.value));
    }

    /// Continuity: a tiny change of the inputs changes D a little, across the series switch, the
    /// clamp of μ and every scale of λ.
    #[test]
    fn continuous(mu in -1.0f64..1.0, log_l in -12.0f64..12.0) {
        let lambda = 10f64.powf(log_l);
        let a = clamped_cosine(mu, lambda).value;
        let b = clamped_cosine(mu + 1e-9, lambda * (1.0 + 1e-9)).value;
        prop_assert!((a - b).abs() < 1e-6, "{} {}", a, b);
    }

    /// More light from above: D grows with μ.
    #[test]
    fn monotone_in_mu(mu in -1.0f64..0.999, log_l in -4.0f64..4.0) {
        let lambda = 10f64.powf(log_l);
        prop_assert!(clamped_cosine(mu + 1e-3, lambda).value >= clamped_cosine(mu, lambda).value - 1e-12);
    }
}

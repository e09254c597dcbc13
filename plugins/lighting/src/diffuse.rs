//! Diffuse irradiance from a spherical-Gaussian lobe: the integral of an SG times the clamped
//! cosine, accurate at every sharpness.
//!
//! For a lobe of unit amplitude, sharpness `λ` and an axis at cosine `μ` from the normal `n`,
//! the quantity used everywhere in VISPI is the *normalised* clamped-cosine integral
//!
//! ```text
//!          ∫ exp(λ(ω·ξ − 1)) max(ω·n, 0) dω
//! D(μ,λ) = ─────────────────────────────────   ∈ [0, 1]
//!              ∫ exp(λ(ω·ξ − 1)) dω
//! ```
//!
//! the irradiance that a lobe of unit total power delivers: `D → max(μ, 0)` as `λ → ∞` (a point
//! light) and `D → ¼` as `λ → 0` (a uniform sky).
//!
//! It follows Tokuyoshi et al. 2024, "Hierarchical Light Sampling with Accurate Spherical
//! Gaussian Lighting", supplementary document, listings 5–7 (`SGClampedCosineProductIntegral2024`
//! in `VSGL/Shaders/SphericalGaussian.hlsli` of the VSGL repository): the integral is interpolated
//! between its exact values for a lobe straight above (`μ = 1`) and straight below (`μ = −1`),
//!
//! ```text
//! U(λ) = (1 − E(λ))/λ                  (upper, /2π)
//! L(λ) = e^(−λ)(E(λ) − e^(−λ))/λ       (lower, /2π)        E(y) = (1 − e^(−y))/y
//! t(λ) = λ·sqrt(½((λ + A)λ + B) / (((λ + C)λ + D)λ + E₀))
//! s(μ,λ) = ½(μ·erfc(−tμ) + erfc(t)) − (1/(2√π))·e^(−t²μ²)·t(μ² − 1)·E*(t²(μ² − 1))
//! ∫ G·max(ω·n,0) dω = 2π·(L + s·(U − L)),     D = (L + s·(U − L)) / (2·E(2λ))
//! ```
//!
//! with `E*(y) = (e^y − 1)/y` and the constants `A … E₀` of that listing (below). `U`, `L` and
//! their derivatives use their power series for `λ ≤ 1`, where the closed forms cancel. f64 and an
//! accurate `erfc` (libm) make the clamping of `s` that the HLSL needs unnecessary; `s` is still
//! clamped to [0, 1] as a guard.
//!
//! Derivatives are analytic: `∂s/∂μ = ½·erfc(−tμ)` and `∂s/∂t = e^(−t²μ²)(μ² − 1)E*(t²(μ² − 1))/(2√π)`
//! (both derived by hand from `s`, and checked against finite differences in the tests).
//!
//! **Accuracy** against adaptive Gauss–Legendre quadrature over the sphere (see
//! [`quadrature`]), `μ` on 401 values of [−1, 1] and `λ` from 1e-4 to 1e4, the worst absolute
//! error of `D` is in the table of the crate docs (`cargo test -p lighting accuracy_table --
//! --nocapture` prints it). Hill's fit (the paper's diffuse term, `SGIrradianceFitted` in
//! BakingLab's `SG.hlsl`) is kept as [`hill_fitted`] for that comparison only.
//!
//! Valid range: every `μ` (clamped to [−1, 1]) and every `λ ≥ 0`; NaN or negative `λ` is taken as
//! 0 and `λ > LAMBDA_MAX` as `LAMBDA_MAX`, where `D` equals its point-light limit to 1e-7.

use crate::sg::{exp_ratio, exp_ratio_dy};

/// Fitted constants of `t(λ)`, Tokuyoshi et al. 2024, supplementary listing 7.
const T_A: f64 = 2.736_083_161_127_256;
const T_B: f64 = 17.021_297_781_741_875;
const T_C: f64 = 4.010_082_672_851_042;
const T_D: f64 = 15.219_156_263_147_21;
const T_E: f64 = 76.087_896_272_360_74;
const INV_SQRT_PI: f64 = 0.564_189_583_547_756_3;

/// Sharpness beyond which `D` is evaluated at this value: `t(λ)` would overflow to ∞/∞ at λ = ∞.
pub const LAMBDA_MAX: f64 = 1e15;

/// Below this the power series of `U`, `L` and their derivatives are used.
const SERIES_BELOW: f64 = 1.0;
const SERIES_TERMS: usize = 24;

/// `D(μ, λ)` and its partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diffuse {
    pub value: f64,
    pub d_mu: f64,
    pub d_lambda: f64,
}

/// `(e^y − 1)/y`, 1 at 0.
fn expm1_over_x(y: f64) -> f64 {
    if y == 0.0 { 1.0 } else { y.exp_m1() / y }
}

/// `U(λ)`, `U'(λ)`, `M(λ) = (E(λ) − e^(−λ))/λ`, `M'(λ)`; `L = e^(−λ)M`.
fn upper_lower(lambda: f64) -> (f64, f64, f64, f64) {
    if lambda <= SERIES_BELOW {
        // U = Σ (−λ)^k/(k+2)!,  M = Σ (−λ)^k (k+1)/(k+2)!
        let (mut u, mut du, mut m, mut dm) = (0.0, 0.0, 0.0, 0.0);
        let mut power = 1.0; // (−λ)^k
        let mut power_prev = 0.0; // (−λ)^(k−1)·(−1) derivative helper: d/dλ (−λ)^k = −k(−λ)^(k−1)
        let mut fact = 2.0; // (k+2)!
        for k in 0..SERIES_TERMS {
            let kf = k as f64;
            u += power / fact;
            m += power * (kf + 1.0) / fact;
            if k > 0 {
                du += -kf * power_prev / fact;
                dm += -kf * (kf + 1.0) * power_prev / fact;
            }
            power_prev = power;
            power *= -lambda;
            fact *= kf + 3.0;
        }
        (u, du, m, dm)
    } else {
        let e = exp_ratio(lambda);
        let de = exp_ratio_dy(lambda);
        let emx = (-lambda).exp();
        let u = (1.0 - e) / lambda;
        let du = (-de - u) / lambda;
        let m = (e - emx) / lambda;
        let dm = (de + emx - m) / lambda;
        (u, du, m, dm)
    }
}

/// `t(λ)` and `t'(λ)`.
fn steepness(lambda: f64) -> (f64, f64) {
    let p = (lambda + T_A) * lambda + T_B;
    let q = ((lambda + T_C) * lambda + T_D) * lambda + T_E;
    let dp = 2.0 * lambda + T_A;
    let dq = (3.0 * lambda + 2.0 * T_C) * lambda + T_D;
    let r = 0.5 * p / q;
    let dr = 0.5 * (dp * q - p * dq) / (q * q);
    let sr = r.sqrt();
    (lambda * sr, sr + lambda * dr / (2.0 * sr))
}

/// The normalised SG × clamped-cosine integral `D(μ, λ)` with its derivatives (module docs).
/// Finite and continuous for every input; `μ` outside [−1, 1] is clamped (zero `d_mu` there).
pub fn clamped_cosine(mu: f64, lambda: f64) -> Diffuse {
    let lambda = if lambda.is_nan() {
        0.0
    } else {
        lambda.clamp(0.0, LAMBDA_MAX)
    };
    let mu_in = if mu.is_nan() { 0.0 } else { mu };
    let mu = mu_in.clamp(-1.0, 1.0);
    let (u, du, m, dm) = upper_lower(lambda);
    let emx = (-lambda).exp();
    let (l, dl) = (emx * m, emx * (dm - m));
    let (t, dt) = steepness(lambda);

    let y = t * t * (mu * mu - 1.0);
    let gauss = (-t * t * mu * mu).exp();
    let ey = expm1_over_x(y);
    let s_raw = 0.5 * (mu * libm::erfc(-t * mu) + libm::erfc(t))
        - 0.5 * INV_SQRT_PI * gauss * t * (mu * mu - 1.0) * ey;
    let (s, ds_dmu, ds_dt) = if (0.0..=1.0).contains(&s_raw) {
        (
            s_raw,
            0.5 * libm::erfc(-t * mu),
            0.5 * INV_SQRT_PI * gauss * (mu * mu - 1.0) * ey,
        )
    } else {
        (s_raw.clamp(0.0, 1.0), 0.0, 0.0)
    };

    let num = l + s * (u - l);
    let dnum = dl + ds_dt * dt * (u - l) + s * (du - dl);
    let den = 2.0 * exp_ratio(2.0 * lambda);
    let dden = 4.0 * exp_ratio_dy(2.0 * lambda);
    // The value from the value-only path, so both give the same number bit for bit.
    let value = clamped_cosine_value(mu_in, lambda);
    debug_assert!((value - num / den).abs() <= 1e-12 + 1e-9 * value.abs());
    let d_mu = if mu_in.abs() <= 1.0 {
        ds_dmu * (u - l) / den
    } else {
        0.0
    };
    Diffuse {
        value,
        d_mu,
        d_lambda: (dnum - value * dden) / den,
    }
}

/// `erfc(x)` is 0 in f64 beyond this (erfc(27.3) < 2⁻¹⁰⁷⁴) and exactly 2 below its negative
/// counterpart `ERFC_TWO_BELOW` (2 − erfc(6) rounds to 2): skipping the call there changes no bit
/// that matters.
const ERFC_ZERO_BEYOND: f64 = 27.3;
const ERFC_TWO_BELOW: f64 = -6.0;

/// `erfc` with the saturated tails answered without the call.
fn erfc_fast(x: f64) -> f64 {
    if x > ERFC_ZERO_BEYOND {
        0.0
    } else if x < ERFC_TWO_BELOW {
        2.0
    } else {
        libm::erfc(x)
    }
}

/// `D(μ, λ)` without derivatives, at about a third of the cost of [`clamped_cosine`] (whose
/// `value` is this function's result). For rendering and cost evaluations.
pub fn clamped_cosine_value(mu: f64, lambda: f64) -> f64 {
    let lambda = if lambda.is_nan() {
        0.0
    } else {
        lambda.clamp(0.0, LAMBDA_MAX)
    };
    let mu = if mu.is_nan() {
        0.0
    } else {
        mu.clamp(-1.0, 1.0)
    };
    let emx = (-lambda).exp();
    // Above the series range nothing cancels: E(λ) = (1 − e^(−λ))/λ and
    // 2E(2λ) = (1 − e^(−2λ))/λ reuse e^(−λ).
    let (u, m, den) = if lambda <= SERIES_BELOW {
        let (u, _, m, _) = upper_lower(lambda);
        (u, m, 2.0 * exp_ratio(2.0 * lambda))
    } else {
        let e = (1.0 - emx) / lambda;
        (
            (1.0 - e) / lambda,
            (e - emx) / lambda,
            (1.0 - emx * emx) / lambda,
        )
    };
    let l = emx * m;
    let p = (lambda + T_A) * lambda + T_B;
    let q = ((lambda + T_C) * lambda + T_D) * lambda + T_E;
    let t = lambda * (0.5 * p / q).sqrt();
    let y = t * t * (mu * mu - 1.0);
    let gauss = (-t * t * mu * mu).exp();
    let s = (0.5 * (mu * erfc_fast(-t * mu) + erfc_fast(t))
        - 0.5 * INV_SQRT_PI * gauss * t * (mu * mu - 1.0) * expm1_over_x(y))
    .clamp(0.0, 1.0);
    (l + s * (u - l)) / den
}

/// Hill's fitted SG irradiance (`SGIrradianceFitted`, BakingLab `SG.hlsl`, c0 = 0.36), the
/// paper's "α·y + β", in the normalised units of [`clamped_cosine`]. Wrong below λ ≈ 1 (it goes
/// negative at 0.5); kept only to show that in the accuracy table. Not used by the model.
pub fn hill_fitted(mu: f64, lambda: f64) -> f64 {
    const C0: f64 = 0.36;
    const C1: f64 = 0.25 / C0;
    let eml = (-lambda).exp();
    let em2l = eml * eml;
    let rl = 1.0 / lambda;
    let scale = 1.0 + 2.0 * em2l - rl;
    let bias = (eml - em2l) * rl - em2l;
    let x = (1.0 - scale).max(0.0).sqrt();
    let x0 = C0 * mu;
    let x1 = C1 * x;
    let n = x0 + x1;
    let y = if x0.abs() <= x1 {
        n * n / x
    } else {
        mu.clamp(0.0, 1.0)
    };
    scale * y + bias
}

/// Reference values by numerical quadrature, for tests and the accuracy table.
pub mod quadrature {
    use std::f64::consts::{FRAC_PI_2, PI};

    use crate::sg::exp_ratio;

    /// Gauss–Legendre nodes and weights on [−1, 1] (Newton on Legendre polynomials).
    fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let kf = k as f64;
                    let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
        }
        out
    }

    /// `∫₀^{2π} max(a + b·cos φ, 0) dφ` for `b ≥ 0`, exactly.
    fn clamped_ring(a: f64, b: f64) -> f64 {
        if a >= b {
            2.0 * PI * a
        } else if a <= -b {
            0.0
        } else {
            let phi0 = (-a / b).clamp(-1.0, 1.0).acos();
            2.0 * (a * phi0 + b * phi0.sin())
        }
    }

    /// `D(μ, λ)` by quadrature: in coordinates around the lobe axis, with `u = 1 − cos θ`, the
    /// azimuthal integral of the clamped cosine is exact (`clamped_ring`), leaving
    /// `∫₀² e^(−λu) g(u) du`, integrated by 24-point Gauss–Legendre on panels that end at the
    /// kinks of `g` (where the horizon enters and leaves the ring), are graded geometrically
    /// towards them and towards `u = 0`, and are no wider than `2/64` or `60/(64λ)`.
    pub fn clamped_cosine(mu: f64, lambda: f64) -> f64 {
        let nodes = gauss_legendre(24);
        let psi = mu.clamp(-1.0, 1.0).acos();
        let sin_psi = (1.0 - mu * mu).max(0.0).sqrt();
        let kinks = [
            (FRAC_PI_2 - psi).abs(),
            PI - (FRAC_PI_2 - psi).abs(),
            0.0,
            PI,
        ]
        .map(|theta| 1.0 - theta.cos());
        let mut breaks: Vec<f64> = vec![0.0, 2.0];
        for &k in &kinks {
            breaks.push(k);
            for j in 1..=40 {
                let h = 2f64.powi(-j);
                breaks.push(k + h);
                breaks.push(k - h);
            }
        }
        for i in 0..=64 {
            breaks.push(2.0 * f64::from(i) / 64.0);
        }
        // Beyond u = 60/λ the weight e^(−λu) is below 1e-26.
        let reach = (60.0 / lambda.max(1e-300)).min(2.0);
        for i in 0..=64 {
            breaks.push(reach * f64::from(i) / 64.0);
        }
        for j in -12..=40 {
            breaks.push(2f64.powi(-j) / lambda.max(1e-300));
        }
        breaks.retain(|b| (0.0..=2.0).contains(b));
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        let mut sum = 0.0;
        for w in breaks.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            for &(x, wt) in &nodes {
                let u = mid + half * x;
                let cos_t = 1.0 - u;
                let sin_t = (u * (2.0 - u)).max(0.0).sqrt();
                let g = clamped_ring(mu * cos_t, sin_psi * sin_t);
                sum += wt * half * (-lambda * u).exp() * g;
            }
        }
        // The lobe's integral is 4π·E(2λ).
        sum / (4.0 * PI * exp_ratio(2.0 * lambda))
    }
}

#[cfg(test)]
mod tests;

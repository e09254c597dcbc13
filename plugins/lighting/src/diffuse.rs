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
//! accurate `erfc` make the clamping of `s` that the HLSL needs unnecessary; `s` is still clamped
//! to [0, 1] as a guard.
//!
//! **Cost.** `erfc(x) = e^(−x²)·erfcx(|x|)` with `erfcx` a fitted polynomial ([`erfcx`], relative
//! error below 2e-13, against `libm` in the tests), so `e^(−t²μ²)` is shared with `erfc(−tμ)` and
//! `e^(−t²)` with `erfc(t)`; the third term of `s` is `(e^(−t²μ²) − e^(−t²))/(2√π·t)` wherever
//! `y = t²(μ² − 1) ≤ −1` (no cancellation there), so `E*` costs an `exp_m1` only near `μ² = 1`.
//! One evaluation is four exponentials and two polynomials (libm's `erfc` alone is two
//! exponentials and a rational function).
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

/// From this `λ` on, where also `μ²λ` exceeds it, `D = max(μ, 0)·(1 − 1/λ)` to within 2e-17:
/// there `t² ≥ 0.4855·λ` (`λp/q > 0.971` for `λ ≥ 40`), so `t` and `t|μ|` exceed 6.07,
/// `erfc(t)`, `erfc(t|μ|)` and `e^(−t²μ²)` are below 1e-16 and `e^(−λ)` below 1e-33. In a room
/// most sample–light pairs are there (a light more than 62 cm away, the surface not near its
/// horizon), and they need no exponential at all.
const SHARP_LAMBDA: f64 = 76.0;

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

/// `K` of the change of variable `u = 1/(1 + x/K)` in [`erfcx`].
const ERFCX_K: f64 = 3.0;
/// `erfcx(x)/u` as a polynomial in `v = 2u − 1`, constant first: a Chebyshev least-squares fit
/// weighted for relative error, printed by `reference/erfcx_fit.py` (worst relative error of
/// `erfcx` 6.0e-14 over [0, 1e8] against `scipy.special.erfcx`).
const ERFCX_COEF: [f64; 19] = [
    0.358_002_302_362_766_76,
    0.294_464_817_722_966_95,
    0.196_742_785_703_467_65,
    0.103_489_087_321_723_86,
    0.039_842_587_040_233_24,
    0.008_942_411_130_362_826,
    -0.000_404_138_320_706_966_96,
    -0.001_011_350_452_879_870_8,
    -0.000_182_772_600_337_890_45,
    9.224_271_618_839_531e-5,
    3.586_089_068_328_699e-5,
    -1.008_704_242_217_445_2e-5,
    -5.833_397_163_526_132e-6,
    1.505_802_985_030_898_3e-6,
    9.279_615_844_704_637e-7,
    -2.525_702_672_586_606e-7,
    -1.355_712_528_166_18e-7,
    2.811_341_603_058_677e-8,
    1.318_871_013_822_098_2e-8,
];

/// The scaled complementary error function `erfcx(x) = e^(x²)·erfc(x)` for `x ≥ 0`: 1 at 0,
/// `≈ 1/(√π·x)` as `x → ∞`, 0 at `+∞`. Relative error below 1e-13 (tested through [`erfc`] against `libm` in
/// `diffuse/tests.rs`); negative `x` is taken as 0, NaN gives NaN.
pub fn erfcx(x: f64) -> f64 {
    let u = 1.0 / (1.0 + x.max(0.0) / ERFCX_K);
    let v = 2.0 * u - 1.0;
    // Estrin's scheme: five dependent multiply–adds instead of Horner's eighteen, whose latency
    // dominated the whole of `D`.
    let c = &ERFCX_COEF;
    let v2 = v * v;
    let v4 = v2 * v2;
    let v8 = v4 * v4;
    let p: [f64; 9] = std::array::from_fn(|i| c[2 * i] + c[2 * i + 1] * v);
    let q = [
        p[0] + p[1] * v2,
        p[2] + p[3] * v2,
        p[4] + p[5] * v2,
        p[6] + p[7] * v2,
        p[8] + c[18] * v2,
    ];
    let o0 = q[0] + q[1] * v4;
    let o1 = q[2] + q[3] * v4;
    u * (o0 + o1 * v8 + q[4] * (v8 * v8))
}

/// `erfc(x)` for every `x`, as `e^(−x²)·erfcx(|x|)` (reflected for `x < 0`): one exponential and
/// a polynomial, as fast as `libm::erfc` alone (microbench) and cheaper inside `D`, where the
/// exponential is `e^(−t²μ²)` or `e^(−t²)`, needed there anyway. Relative error below 2e-13 (6e-14 from
/// the fit, the rest from rounding `x²`, which grows like `x²·2⁻⁵³` up to 27.3, where `erfc`
/// underflows); 0 beyond, 2 at `−∞`, NaN for NaN.
pub fn erfc(x: f64) -> f64 {
    let a = x.abs();
    let tail = (-a * a).exp() * erfcx(a);
    if x >= 0.0 { tail } else { 2.0 - tail }
}

/// `erfc(−x)` and `e^(−x²)` together, sharing the exponential.
fn erfc_neg_and_gauss(x: f64) -> (f64, f64) {
    let gauss = (-x * x).exp();
    let tail = gauss * erfcx(x.abs());
    (if x <= 0.0 { tail } else { 2.0 - tail }, gauss)
}

/// `D` and, when `DERIVATIVES`, its partials: one implementation, so the value-only path
/// ([`clamped_cosine_value`]) and [`clamped_cosine`] give the same number bit for bit. Inputs
/// already sanitised: `μ` finite (possibly outside [−1, 1], then clamped with zero `d_mu`), `λ`
/// in [0, LAMBDA_MAX].
#[inline(always)]
fn evaluate<const DERIVATIVES: bool>(mu_in: f64, lambda: f64) -> Diffuse {
    let mu = mu_in.clamp(-1.0, 1.0);
    if lambda >= SHARP_LAMBDA && mu * mu * lambda > SHARP_LAMBDA {
        // A sharp lobe clearly above or below the horizon (SHARP_LAMBDA): D = max(μ, 0)·(1 − 1/λ).
        let above = mu.max(0.0);
        let value = above * (1.0 - 1.0 / lambda);
        return Diffuse {
            value,
            d_mu: if DERIVATIVES && mu_in.abs() <= 1.0 && mu > 0.0 {
                1.0 - 1.0 / lambda
            } else {
                0.0
            },
            d_lambda: if DERIVATIVES {
                above / (lambda * lambda)
            } else {
                0.0
            },
        };
    }
    let emx = (-lambda).exp();
    // U, its derivative, M, its derivative, the normaliser 2E(2λ) and its derivative. Above the
    // series range nothing cancels and everything follows from e^(−λ).
    let (u, du, m, dm, den, dden) = if lambda <= SERIES_BELOW {
        let (u, du, m, dm) = upper_lower(lambda);
        let den = 2.0 * exp_ratio(2.0 * lambda);
        let dden = if DERIVATIVES {
            4.0 * exp_ratio_dy(2.0 * lambda)
        } else {
            0.0
        };
        (u, du, m, dm, den, dden)
    } else {
        let e = (1.0 - emx) / lambda;
        let u = (1.0 - e) / lambda;
        let m = (e - emx) / lambda;
        let den = (1.0 - emx * emx) / lambda;
        if DERIVATIVES {
            let de = (emx - e) / lambda;
            let du = (-de - u) / lambda;
            let dm = (de + emx - m) / lambda;
            let dden = (2.0 * emx * emx - den) / lambda;
            (u, du, m, dm, den, dden)
        } else {
            (u, 0.0, m, 0.0, den, 0.0)
        }
    };
    let l = emx * m;
    let (t, dt) = if DERIVATIVES {
        steepness(lambda)
    } else {
        let p = (lambda + T_A) * lambda + T_B;
        let q = ((lambda + T_C) * lambda + T_D) * lambda + T_E;
        (lambda * (0.5 * p / q).sqrt(), 0.0)
    };
    let (erfc_neg_tmu, gauss) = erfc_neg_and_gauss(t * mu);
    let e_t2 = (-t * t).exp();
    let erfc_t = e_t2 * erfcx(t);
    // The third term of s, −(1/(2√π))·e^(−t²μ²)·t(μ² − 1)·E*(y) with y = t²(μ² − 1), equals
    // (e^(−t²μ²) − e^(−t²))/(2√π·t): that difference form costs nothing more (both exponentials
    // are at hand) but cancels as y → 0, where the E* form is used instead.
    let y = t * t * (mu * mu - 1.0);
    let (third, ds_dt) = if y > -1.0 {
        let ey = expm1_over_x(y);
        (
            -0.5 * INV_SQRT_PI * gauss * t * (mu * mu - 1.0) * ey,
            0.5 * INV_SQRT_PI * gauss * (mu * mu - 1.0) * ey,
        )
    } else {
        (
            0.5 * INV_SQRT_PI * (gauss - e_t2) / t,
            0.5 * INV_SQRT_PI * (e_t2 - gauss) / (t * t),
        )
    };
    let s_raw = 0.5 * (mu * erfc_neg_tmu + erfc_t) + third;
    let inside = (0.0..=1.0).contains(&s_raw);
    let s = s_raw.clamp(0.0, 1.0);
    let value = (l + s * (u - l)) / den;
    if !DERIVATIVES {
        return Diffuse {
            value,
            d_mu: 0.0,
            d_lambda: 0.0,
        };
    }
    let (ds_dmu, ds_dt) = if inside {
        (0.5 * erfc_neg_tmu, ds_dt)
    } else {
        (0.0, 0.0)
    };
    let dl = emx * (dm - m);
    let dnum = dl + ds_dt * dt * (u - l) + s * (du - dl);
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

/// `λ` as every entry point takes it: NaN and negative as 0, capped at [`LAMBDA_MAX`].
pub(crate) fn sanitise_lambda(lambda: f64) -> f64 {
    if lambda.is_nan() {
        0.0
    } else {
        lambda.clamp(0.0, LAMBDA_MAX)
    }
}

/// The normalised SG × clamped-cosine integral `D(μ, λ)` with its derivatives (module docs).
/// Finite and continuous for every input; `μ` outside [−1, 1] is clamped (zero `d_mu` there).
pub fn clamped_cosine(mu: f64, lambda: f64) -> Diffuse {
    evaluate::<true>(if mu.is_nan() { 0.0 } else { mu }, sanitise_lambda(lambda))
}

/// `D(μ, λ)` without derivatives, at about half the cost of [`clamped_cosine`] (whose `value` is
/// this function's result, bit for bit). For rendering and cost evaluations.
pub fn clamped_cosine_value(mu: f64, lambda: f64) -> f64 {
    evaluate::<false>(if mu.is_nan() { 0.0 } else { mu }, sanitise_lambda(lambda)).value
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

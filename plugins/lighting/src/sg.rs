//! Spherical Gaussians: the lobe, its integral and the integral of a product of two lobes.
//!
//! A spherical Gaussian (SG) of amplitude `a`, unit axis `ξ` and sharpness `σ ≥ 0` is the function
//! of a unit direction `ω`
//!
//! ```text
//! G(ω) = a·exp(σ(ω·ξ − 1)) = a·exp(−½σ|ω − ξ|²)
//! ```
//!
//! The second form is the one evaluated: near the peak `ω·ξ − 1` loses every digit to
//! cancellation, `|ω − ξ|²` none (Tokuyoshi 2025, "A numerically stable implementation of the von
//! Mises–Fisher distribution on S²", used in `SphericalGaussian.hlsli` of the VSGL repository).
//! Its integral over the sphere is `2π(a/σ)(1 − e^(−2σ)) = 4πa·E(2σ)` with
//! `E(y) = (1 − e^(−y))/y`, which [`exp_ratio`] computes without cancellation for every `y ≥ 0`
//! (`E(0) = 1`, so the flat lobe integrates to `4πa`).

use std::f64::consts::PI;

use glam::DVec3;

/// Terms of the power series used below `SERIES_BELOW`. The `k`-th term is at most
/// `1/(k+1)!`, so 22 terms leave an error under 1e-21 for arguments up to 1.
const SERIES_TERMS: usize = 22;

/// `E(y) = (1 − e^(−y))/y` for `y ≥ 0`, `E(0) = 1`; decreasing, in (0, 1]. Negative `y` is
/// accepted (it grows), NaN gives NaN.
pub fn exp_ratio(y: f64) -> f64 {
    if y == 0.0 {
        1.0
    } else {
        // exp_m1 keeps every digit for small |y|; y → ∞ gives 1/y → 0.
        -(-y).exp_m1() / y
    }
}

/// `dE/dy` for `y ≥ 0`: `(e^(−y) − E(y))/y`, by its series `Σ_{k≥1} (−1)^k k y^(k−1)/(k+1)!`
/// below 1 where the closed form cancels. In [−½, 0).
pub fn exp_ratio_dy(y: f64) -> f64 {
    if y.abs() < 1.0 {
        // term_k = (−1)^k k y^(k−1)/(k+1)!
        let mut sum = 0.0;
        let mut power = 1.0; // y^(k−1)
        let mut fact = 2.0; // (k+1)!
        for k in 1..SERIES_TERMS {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            sum += sign * k as f64 * power / fact;
            power *= y;
            fact *= (k + 2) as f64;
        }
        sum
    } else {
        ((-y).exp() - exp_ratio(y)) / y
    }
}

/// A lobe `a·exp(σ(ω·ξ − 1))`. The axis is expected unit; see [`Sg::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sg {
    pub amplitude: f64,
    pub axis: DVec3,
    pub sharpness: f64,
}

impl Sg {
    /// A lobe with the axis normalised; a zero or non-finite axis gives the flat lobe
    /// (sharpness 0), which is what every axis tends to as `σ → 0`. Negative or NaN sharpness is
    /// taken as 0.
    pub fn new(amplitude: f64, axis: DVec3, sharpness: f64) -> Sg {
        match axis.try_normalize() {
            Some(axis) => Sg {
                amplitude,
                axis,
                sharpness: sharpness.max(0.0),
            },
            None => Sg {
                amplitude,
                axis: DVec3::Y,
                sharpness: 0.0,
            },
        }
    }

    /// `G(ω)` for a unit `ω`.
    pub fn eval(&self, dir: DVec3) -> f64 {
        self.amplitude * (-0.5 * self.sharpness * (dir - self.axis).length_squared()).exp()
    }

    /// `∫ G dω = 4πa·E(2σ)`; finite for every σ ≥ 0, `4πa` at σ = 0, `→ 2πa/σ` as σ → ∞.
    pub fn integral(&self) -> f64 {
        4.0 * PI * self.amplitude * exp_ratio(2.0 * self.sharpness)
    }
}

/// `∫ G₁G₂ dω` (Tsai & Shih 2006), in the form that stays exact for opposite lobes of equal
/// sharpness (`d_m = |σ₁ξ₁ + σ₂ξ₂| → 0`, where `(1 − e^(−2d_m))/d_m → 2`) and for nearly equal axes:
/// the product is `a₁a₂·exp(−σ₁σ₂|ξ₁ − ξ₂|²/(d_m + σ₁ + σ₂))·exp(d_m(ω·ξ_m − 1))`
/// (VSGL `SGProduct`), whose integral is `4π·a₁a₂·e^(…)·E(2d_m)`. Finite for all σ ≥ 0.
pub fn product_integral(a: &Sg, b: &Sg) -> f64 {
    let dm = (a.axis * a.sharpness + b.axis * b.sharpness).length();
    let denom = dm + a.sharpness + b.sharpness;
    let log_amp = if denom > 0.0 {
        -a.sharpness * b.sharpness * (a.axis - b.axis).length_squared() / denom
    } else {
        0.0
    };
    4.0 * PI * a.amplitude * b.amplitude * log_amp.exp() * exp_ratio(2.0 * dm)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_ratio_matches_closed_form_and_limits() {
        for y in [1e-3f64, 0.1, 0.5, 1.0, 3.0, 50.0, 1e6] {
            let closed = (1.0 - (-y).exp()) / y;
            assert!((exp_ratio(y) - closed).abs() < 1e-12 * closed, "{y}");
        }
        // Where the closed form cancels, the series 1 − y/2 + y²/6.
        for y in [1e-12, 1e-8, 1e-5] {
            let series = 1.0 - y / 2.0 + y * y / 6.0;
            assert!((exp_ratio(y) - series).abs() < 1e-15, "{y}");
        }
        assert_eq!(exp_ratio(0.0), 1.0);
        assert!(exp_ratio(f64::INFINITY) == 0.0);
    }

    #[test]
    fn exp_ratio_derivative_matches_finite_differences() {
        for y in [1e-3, 0.3, 0.99, 1.0, 1.01, 2.0, 10.0, 300.0] {
            let h = 1e-6 * (1.0 + y);
            let fd = (exp_ratio(y + h) - exp_ratio((y - h).max(0.0))) / (y + h - (y - h).max(0.0));
            assert!(
                (exp_ratio_dy(y) - fd).abs() < 1e-7,
                "{y}: {} vs {fd}",
                exp_ratio_dy(y)
            );
        }
        assert!((exp_ratio_dy(0.0) + 0.5).abs() < 1e-15);
    }

    #[test]
    fn integral_of_flat_and_sharp_lobes() {
        let flat = Sg::new(2.0, DVec3::X, 0.0);
        assert!((flat.integral() - 8.0 * PI).abs() < 1e-12);
        let sharp = Sg::new(1.0, DVec3::X, 1e8);
        assert!((sharp.integral() - 2.0 * PI / 1e8).abs() < 1e-20);
        let degenerate = Sg::new(1.0, DVec3::ZERO, 5.0);
        assert_eq!(degenerate.sharpness, 0.0);
        assert!(degenerate.eval(DVec3::Z).is_finite());
    }

    #[test]
    fn product_of_a_lobe_and_a_flat_lobe_is_the_lobes_integral() {
        let g = Sg::new(1.5, DVec3::new(0.3, -0.2, 0.9), 7.0);
        let flat = Sg::new(1.0, DVec3::Z, 0.0);
        assert!((product_integral(&g, &flat) - g.integral()).abs() < 1e-12);
    }

    #[test]
    fn opposite_lobes_of_equal_sharpness_stay_finite() {
        for s in [1e-8, 1.0, 1e3, 1e8] {
            let a = Sg::new(1.0, DVec3::X, s);
            let b = Sg::new(1.0, -DVec3::X, s);
            let v = product_integral(&a, &b);
            // Exact: 4π·e^(−2σ)·E(0) = 4π e^(−2σ).
            let exact = 4.0 * PI * (-2.0 * s).exp();
            assert!(
                v.is_finite() && (v - exact).abs() <= 1e-12 * 4.0 * PI,
                "{s}: {v}"
            );
        }
    }
}

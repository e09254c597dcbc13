//! The sRGB transfer function (IEC 61966-2-1), the one every crate uses to move between 8-bit
//! images on disk and the linear values all lighting maths works in.

use std::sync::OnceLock;

use glam::DVec3;

/// Linear → sRGB-encoded, both in [0, 1]; values outside are clamped first.
pub fn srgb_from_linear(linear: f64) -> f64 {
    let c = linear.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB-encoded → linear, both in [0, 1]; values outside are clamped first.
pub fn linear_from_srgb(encoded: f64) -> f64 {
    let c = encoded.clamp(0.0, 1.0);
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear → the nearest 8-bit sRGB code (the code of rounding `255·srgb_from_linear(x)`), clamped,
/// NaN → 0. Found by bisection over the linear values halfway between codes: no `powf`.
pub fn srgb8_from_linear(linear: f64) -> u8 {
    static EDGES: OnceLock<[f64; 255]> = OnceLock::new();
    let edges =
        EDGES.get_or_init(|| std::array::from_fn(|i| linear_from_srgb((i as f64 + 0.5) / 255.0)));
    if linear.is_nan() {
        return 0;
    }
    // The number of codes whose lower edge is at or below the value.
    edges.partition_point(|&e| e <= linear) as u8
}

/// 8-bit sRGB → linear, by table (exactly `linear_from_srgb(code / 255)`).
pub fn linear_from_srgb8(code: u8) -> f64 {
    static TABLE: OnceLock<[f64; 256]> = OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| linear_from_srgb(i as f64 / 255.0)))
        [usize::from(code)]
}

/// A linear RGB colour → 8-bit sRGB.
pub fn srgb8_from_linear_rgb(linear: DVec3) -> [u8; 3] {
    [
        srgb8_from_linear(linear.x),
        srgb8_from_linear(linear.y),
        srgb8_from_linear(linear.z),
    ]
}

/// An 8-bit sRGB colour → linear RGB.
pub fn linear_rgb_from_srgb8(code: [u8; 3]) -> DVec3 {
    DVec3::new(
        linear_from_srgb8(code[0]),
        linear_from_srgb8(code[1]),
        linear_from_srgb8(code[2]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_code_round_trips() {
        for code in 0..=255u8 {
            assert_eq!(srgb8_from_linear(linear_from_srgb8(code)), code);
            assert_eq!(
                linear_from_srgb8(code),
                linear_from_srgb(f64::from(code) / 255.0)
            );
        }
    }

    /// The bisection gives the code that rounding the formula gives, on a fine sweep.
    #[test]
    fn bisection_equals_rounding() {
        for i in 0..=200_000 {
            let x = f64::from(i) / 200_000.0;
            let rounded = (srgb_from_linear(x) * 255.0).round() as u8;
            assert_eq!(srgb8_from_linear(x), rounded, "at {x}");
        }
    }

    #[test]
    fn known_values_and_edges() {
        assert_eq!(srgb8_from_linear(0.0), 0);
        assert_eq!(srgb8_from_linear(1.0), 255);
        assert_eq!(srgb8_from_linear(-3.0), 0);
        assert_eq!(srgb8_from_linear(7.0), 255);
        assert_eq!(srgb8_from_linear(f64::NAN), 0);
        assert_eq!(srgb8_from_linear(f64::INFINITY), 255);
        // Mid grey: linear 0.214 encodes to about 0.5.
        assert!((srgb_from_linear(0.214_041) - 0.5).abs() < 1e-5);
        // The two branches meet: continuous at the knee.
        let knee = 0.003_130_8;
        assert!(
            (srgb_from_linear(knee) - (1.055 * f64::powf(knee, 1.0 / 2.4) - 0.055)).abs() < 1e-6
        );
        assert!((linear_from_srgb(srgb_from_linear(0.37)) - 0.37).abs() < 1e-12);
    }
}

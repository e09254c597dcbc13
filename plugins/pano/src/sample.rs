//! Uniform, stratified, seedable sampling of the sphere of directions.
//!
//! Light fitting looks at a few thousand pixels of a panorama. Picking pixels uniformly would
//! over-weight the poles: a pixel of the top row covers about `π/H` times less solid angle than one
//! on the horizon. Instead the sphere is cut into `n` cells of exactly equal area and one direction
//! is drawn in each. By Archimedes' theorem the area between two heights `z₀ < z₁` on the unit sphere
//! is `2π(z₁ − z₀)`, so cells that are rectangles in `(z, φ)` have areas proportional to their sides:
//! the sphere is split into `b ≈ √(n/2)` bands of `z`, band `k` receives `nₖ` of the samples and a
//! height of `2nₖ/n`, and is split into `nₖ` equal longitude sectors. Every cell then has area `4π/n`.
//! A direction uniform in a cell is uniform in `(z, φ)` within it, hence uniform on that patch.
//!
//! The generator is SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014), written out here so the same seed gives the same samples on every
//! platform and with every dependency version.

use std::f64::consts::{PI, TAU};

use glam::DVec3;

use crate::equirect::Equirect;

/// SplitMix64: a 64-bit state advanced by the golden-ratio increment and finalised by two
/// xor-shift-multiply rounds (constants from the paper above).
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// `n` unit directions, one uniformly distributed in each of `n` equal-area cells of the sphere.
/// The same `(n, seed)` always gives the same directions. `n = 0` gives none.
pub fn stratified_sphere(n: usize, seed: u64) -> Vec<DVec3> {
    let mut rng = SplitMix64::new(seed);
    let mut dirs = Vec::with_capacity(n);
    if n == 0 {
        return dirs;
    }
    let bands = ((n as f64 / 2.0).sqrt().round() as usize).clamp(1, n);
    let mut assigned = 0usize;
    for band in 0..bands {
        // Spread n samples over the bands as evenly as integers allow.
        let end = (band + 1) * n / bands;
        let count = end - assigned;
        let z_top = 1.0 - 2.0 * assigned as f64 / n as f64;
        let z_height = 2.0 * count as f64 / n as f64;
        for sector in 0..count {
            let z = (z_top - z_height * rng.next_f64()).clamp(-1.0, 1.0);
            let lon = TAU * ((sector as f64 + rng.next_f64()) / count as f64) - PI;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let (sin_lon, cos_lon) = lon.sin_cos();
            // Same axes as the equirectangular mapping: longitude 0 along −Z, z is +Y.
            dirs.push(DVec3::new(sin_lon * r, z, -cos_lon * r));
        }
        assigned = end;
    }
    dirs
}

/// `n` pixels of an equirectangular image, uniform on the sphere (see [`stratified_sphere`]):
/// the pixel that contains each stratified direction. Near the poles several samples may share a
/// pixel when `n` is large compared with the width.
pub fn stratified_pixels(equirect: &Equirect, n: usize, seed: u64) -> Vec<(u32, u32)> {
    stratified_sphere(n, seed)
        .into_iter()
        .map(|dir| equirect.pixel_from_dir(dir))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_samples_other_seed_other_samples() {
        assert_eq!(stratified_sphere(257, 7), stratified_sphere(257, 7));
        assert_ne!(stratified_sphere(257, 7), stratified_sphere(257, 8));
        assert!(stratified_sphere(0, 1).is_empty());
        assert_eq!(stratified_sphere(1, 1).len(), 1);
    }

    #[test]
    fn samples_are_unit_and_counted_exactly() {
        for n in [1, 2, 3, 5, 17, 100, 1024, 4097] {
            let dirs = stratified_sphere(n, 3);
            assert_eq!(dirs.len(), n);
            for d in dirs {
                assert!((d.length() - 1.0).abs() < 1e-12, "{d}");
            }
        }
    }

    /// Uniform on the sphere means the fraction of samples in a cap above height z is (1 − z)/2
    /// and the mean direction is zero. Stratification makes these hold much more tightly than
    /// for independent samples (whose error would be ~1/√n = 0.016 here).
    #[test]
    fn equal_area_not_equal_pixel() {
        let n = 4096;
        let dirs = stratified_sphere(n, 11);
        for z in [-0.9, -0.5, 0.0, 0.3, 0.8, 0.99] {
            let above = dirs.iter().filter(|d| d.y > z).count() as f64 / n as f64;
            assert!((above - (1.0 - z) / 2.0).abs() < 0.004, "z {z}: {above}");
        }
        let mean = dirs.iter().copied().sum::<DVec3>() / n as f64;
        assert!(mean.length() < 0.003, "{mean}");
        // Per-pixel uniform sampling would put 1/H of the samples in the top row; on the sphere
        // the top row of a 512-row image holds only ~2e-5 of the area.
        let eq = Equirect::new(1024, 512).unwrap();
        let top_row = stratified_pixels(&eq, n, 11)
            .iter()
            .filter(|p| p.1 == 0)
            .count();
        assert!(top_row <= 1, "{top_row} samples in the top row");
    }

    #[test]
    fn quadrants_get_equal_shares() {
        let n = 2000;
        let dirs = stratified_sphere(n, 5);
        let mut counts = [0usize; 8];
        for d in dirs {
            let i =
                usize::from(d.x > 0.0) | usize::from(d.y > 0.0) << 1 | usize::from(d.z > 0.0) << 2;
            counts[i] += 1;
        }
        for c in counts {
            assert!((c as f64 - 250.0).abs() < 12.0, "{counts:?}");
        }
    }
}

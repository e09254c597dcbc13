//! Specular reflection of an SG light off a GGX surface, with the NDF approximated by a warped SG.
//!
//! Following BakingLab's `SpecularTermSGWarp` (Pettineo, MJP's BakingLab, `SGs.hlsl`): the GGX
//! normal distribution of roughness `m` (α = m) is approximated by an SG around the normal with
//! sharpness `2/m²` and amplitude `1/(πm²)`; it is warped into the space of reflected directions
//! (axis `reflect(−v, n)`, sharpness divided by `4·max(n·v, 0.1)`, the Jacobian of the half-vector
//! transform bounded away from grazing views); its product integral with the light's lobe gives
//! the NDF-weighted light, which is multiplied by the Smith visibility terms
//! `V₁(x) = 1/(x + sqrt(m² + (1 − m²)x²))` at `n·l` and `n·v`, Schlick's Fresnel
//! `F₀ + (1 − F₀)(1 − l·h)⁵` and the cosine `n·l`, all evaluated at the warped lobe's axis `l`.
//!
//! The bundle carries no roughness or specular colour, so the light fit uses the diffuse term only;
//! this term is here for the renderer (and the later shader) to share one definition.
//!
//! Valid range: any light lobe, `m` clamped to [`ROUGHNESS_MIN`, 1], `F₀` to [0, 1]; zero-length
//! normal or view give 0; the result is finite and ≥ 0.

use glam::DVec3;

use crate::diffuse::sanitise_lambda;
use crate::model::incident;
use crate::sg::{Sg, exp_ratio, product_integral};

/// Roughness below which the SG NDF is too sharp for f64 products to mean anything.
pub const ROUGHNESS_MIN: f64 = 1e-3;
/// Lower bound of `n·v` in the warp (BakingLab `WarpDistributionSG`).
const WARP_NDOTV_MIN: f64 = 0.1;

fn smith_v1(m2: f64, n_dot_x: f64) -> f64 {
    1.0 / (n_dot_x + (m2 + (1.0 - m2) * n_dot_x * n_dot_x).sqrt())
}

/// Specular radiance towards `view` (unit, from the surface to the eye) from the incident light
/// lobe `light` on a surface of normal `normal`, roughness `m` and normal-incidence reflectance
/// `f0`.
pub fn specular(light: &Sg, normal: DVec3, view: DVec3, roughness: f64, f0: f64) -> f64 {
    let (Some(n), Some(v)) = (normal.try_normalize(), view.try_normalize()) else {
        return 0.0;
    };
    let m = if roughness.is_nan() {
        1.0
    } else {
        roughness.clamp(ROUGHNESS_MIN, 1.0)
    };
    let f0 = if f0.is_nan() { 0.0 } else { f0.clamp(0.0, 1.0) };
    let m2 = m * m;
    let n_dot_v = n.dot(v);
    let warp_axis = (2.0 * n_dot_v * n - v).normalize_or(n);
    let warped = Sg {
        amplitude: 1.0 / (std::f64::consts::PI * m2),
        axis: warp_axis,
        sharpness: 2.0 / m2 / (4.0 * n_dot_v.max(WARP_NDOTV_MIN)),
    };
    let mut out = product_integral(&warped, light);
    let n_dot_l = n.dot(warp_axis).clamp(0.0, 1.0);
    let n_dot_v = n_dot_v.clamp(0.0, 1.0);
    out *= smith_v1(m2, n_dot_l) * smith_v1(m2, n_dot_v);
    let h = (warp_axis + v).normalize_or(n);
    let fresnel = f0 + (1.0 - f0) * (1.0 - warp_axis.dot(h).clamp(0.0, 1.0)).powi(5);
    (out * fresnel * n_dot_l).max(0.0)
}

/// The specular radiance, per unit of the light's colour, of an SG light (crate docs) seen at
/// `point` from the direction `view` (unit, surface to eye), on a GGX surface.
///
/// The light reaches `point` as a lobe around `ω` of sharpness `λ` ([`incident`]) whose power is
/// fixed by the diffuse term: a Lambertian surface of albedo `ρ` shows `ρ·c·e·a·D`, so the
/// incident radiance is `π·c·e·a·exp(λ(ω'·ω − 1))/(4π·E(2λ))` (the colour absorbs the 1/π of the
/// Lambertian BRDF), an SG of amplitude `e·a/(4·E(2λ))` per unit colour, handed to [`specular`].
/// The shader's `sg_light_specular` is the same function.
#[allow(
    clippy::too_many_arguments,
    reason = "the shader function it mirrors takes the same arguments"
)]
pub fn light_specular(
    position_m: DVec3,
    emission: DVec3,
    decay: f64,
    point: DVec3,
    normal: DVec3,
    view: DVec3,
    roughness: f64,
    f0: f64,
) -> f64 {
    let inc = incident(position_m, emission, decay, point);
    let lambda = sanitise_lambda(inc.lambda);
    let lobe = Sg {
        amplitude: inc.ea / (4.0 * exp_ratio(2.0 * lambda)),
        axis: inc.omega,
        sharpness: lambda,
    };
    specular(&lobe, normal, view, roughness, f0)
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    #[test]
    fn light_in_the_mirror_direction_beats_one_off_it() {
        let n = DVec3::Y;
        let v = DVec3::new(0.6, 0.8, 0.0);
        let mirror = DVec3::new(-0.6, 0.8, 0.0);
        let on = specular(&Sg::new(1.0, mirror, 50.0), n, v, 0.3, 0.04);
        let off = specular(
            &Sg::new(1.0, DVec3::new(0.6, 0.8, 0.0), 50.0),
            n,
            v,
            0.3,
            0.04,
        );
        assert!(on > 10.0 * off && on > 0.0, "{on} {off}");
    }

    #[test]
    fn degenerate_inputs_give_zero_or_finite() {
        let light = Sg::new(1.0, DVec3::Y, 10.0);
        assert_eq!(specular(&light, DVec3::ZERO, DVec3::Y, 0.5, 0.04), 0.0);
        assert_eq!(specular(&light, DVec3::Y, DVec3::ZERO, 0.5, 0.04), 0.0);
        assert!(specular(&light, DVec3::Y, DVec3::Y, 0.0, 0.04).is_finite());
        assert!(specular(&light, DVec3::Y, -DVec3::Y, f64::NAN, f64::NAN).is_finite());
    }

    #[test]
    fn a_light_in_the_mirror_of_the_eye_shines_and_at_the_point_stays_finite() {
        let (floor, up) = (DVec3::ZERO, DVec3::Y);
        let eye = DVec3::new(-1.0, 1.0, 0.0).normalize_or_zero();
        let lamp = |p: DVec3| light_specular(p, DVec3::ZERO, 2.0, floor, up, eye, 0.2, 0.04);
        let mirror = lamp(DVec3::new(2.0, 2.0, 0.0));
        let aside = lamp(DVec3::new(-2.0, 2.0, 0.0));
        assert!(
            mirror > 20.0 * aside && mirror.is_finite(),
            "{mirror} {aside}"
        );
        for p in [floor, DVec3::splat(1e-9), DVec3::new(1e5, 1e5, 0.0)] {
            let s = lamp(p);
            assert!(s.is_finite() && s >= 0.0, "{p}: {s}");
        }
    }

    proptest! {
        #[test]
        fn light_specular_is_finite(
            px in -5.0f64..5.0, py in -5.0f64..5.0, pz in -5.0f64..5.0,
            kx in -50.0f64..50.0, decay in 0.0f64..4.0, m in 0.0f64..1.0,
            vx in -1.0f64..1.0, vy in -1.0f64..1.0,
        ) {
            let s = light_specular(DVec3::new(px, py, pz), DVec3::new(kx, 0.0, 0.0), decay,
                DVec3::ZERO, DVec3::Y, DVec3::new(vx, vy, 0.3), m, 0.04);
            prop_assert!(s.is_finite() && s >= 0.0);
        }

        #[test]
        fn finite_and_non_negative(
            lx in -1.0f64..1.0, ly in -1.0f64..1.0, lz in -1.0f64..1.0,
            vx in -1.0f64..1.0, vy in -1.0f64..1.0, vz in -1.0f64..1.0,
            log_s in -8.0f64..8.0, m in 0.0f64..1.5, f0 in 0.0f64..1.0,
        ) {
            let light = Sg::new(1.0, DVec3::new(lx, ly, lz), 10f64.powf(log_s));
            let s = specular(&light, DVec3::Y, DVec3::new(vx, vy, vz), m, f0);
            prop_assert!(s.is_finite() && s >= 0.0);
        }
    }
}

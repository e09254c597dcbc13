//! The shading model: SG lights plus ambient, the radiance it predicts at a surface point, and its
//! derivatives. The equations are in the crate docs; this module is their one implementation.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::diffuse::{clamped_cosine, clamped_cosine_value};

/// Radius of every light (metres): the spread `r₀` that keeps the model finite when a light
/// touches a surface and softens it within reach. The incident lobe of a light at distance `d` has
/// sharpness `λ = 2d²/r₀²`, the vMF whose solid angle `2π/λ` equals that of a disc of radius `r₀`
/// seen from `d` (`πr₀²/d²`).
pub const LIGHT_RADIUS_M: f64 = 0.1;
/// Smoothing of `|k|` in the derivative with respect to the emission vector, so the gradient
/// exists at `k = 0` (the value uses the exact norm).
const EMISSION_NORM_EPS: f64 = 1e-9;

/// One spherical-Gaussian light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SgLight {
    /// Linear RGB, in radiance units per unit albedo at unit `e·a·D`.
    pub colour: DVec3,
    pub position_m: DVec3,
    /// The direction the light emits into, world frame. Need not be unit; zero means isotropic.
    pub axis: DVec3,
    /// Sharpness `σ ≥ 0` of the emission lobe (0: isotropic, 100: a narrow spot).
    pub sharpness: f64,
    /// Distance decay exponent `γ`: 2 is the inverse-square law.
    pub decay: f64,
}

impl SgLight {
    /// The emission vector `k = σ·ξ̂` (zero for a zero axis).
    pub fn emission(&self) -> DVec3 {
        self.axis.normalize_or_zero() * self.sharpness.max(0.0)
    }
}

/// Light that is in the room without a source of its own: inter-reflections, sky through
/// windows. Stored as irradiance over the normal, constant or in the 9 real spherical harmonics
/// of order ≤ 2 (coefficients are of the irradiance itself, already convolved).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Ambient {
    Constant([f64; 3]),
    Sh2([[f64; 3]; 9]),
}

/// Real SH basis of order ≤ 2 at a unit direction (Ramamoorthi & Hanrahan 2001, eq. 3
/// constants), in the world frame's (x, y, z).
pub fn sh2_basis(n: DVec3) -> [f64; 9] {
    const C0: f64 = 0.282_094_791_773_878_1; // 1/(2√π)
    const C1: f64 = 0.488_602_511_902_919_9; // √3/(2√π)
    const C2: f64 = 1.092_548_430_592_079_2; // √15/(2√π)
    const C3: f64 = 0.315_391_565_252_52; // √5/(4√π)
    const C4: f64 = 0.546_274_215_296_039_6; // √15/(4√π)
    [
        C0,
        C1 * n.y,
        C1 * n.z,
        C1 * n.x,
        C2 * n.x * n.y,
        C2 * n.y * n.z,
        C3 * (3.0 * n.z * n.z - 1.0),
        C2 * n.x * n.z,
        C4 * (n.x * n.x - n.y * n.y),
    ]
}

/// The share of the ambient's mean (over the sphere, of its non-negative part) that every normal
/// receives at least when a scene is rendered ([`Ambient::floor`]). The fit sees the room's
/// floor, ceiling and walls, six normals, and an order-2 fit is free elsewhere: on the demo room
/// it came out with a zero mean and −0.31 towards −X, so every face of a piece turned that way,
/// and every shadowed one, was pure black. Half the mean keeps those faces dim, as the unlit
/// side of an object in a lit room is.
pub const AMBIENT_FLOOR_SHARE: f64 = 0.5;

/// Directions of the quadrature that takes the ambient's mean ([`Ambient::floor`]): a Fibonacci
/// sphere (on the demo room's ambient within 0.03 % of the mean over 2 million directions).
const FLOOR_DIRECTIONS: usize = 512;

impl Ambient {
    /// The least ambient irradiance a rendered surface receives, per channel:
    /// [`AMBIENT_FLOOR_SHARE`] of the mean over the sphere of the irradiance's non-negative part.
    /// A constant ambient `c ≥ 0` is never below its floor `c/2`.
    pub fn floor(&self) -> DVec3 {
        let n = FLOOR_DIRECTIONS;
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let sum: DVec3 = (0..n)
            .map(|i| {
                let y = 1.0 - (i as f64 + 0.5) * 2.0 / n as f64;
                let r = (1.0 - y * y).max(0.0).sqrt();
                let phi = golden * i as f64;
                let dir = DVec3::new(r * phi.cos(), y, r * phi.sin());
                self.irradiance(dir).max(DVec3::ZERO)
            })
            .sum();
        sum / n as f64 * AMBIENT_FLOOR_SHARE
    }

    /// The ambient irradiance a rendered surface of unit normal `n` receives: the fitted one, but
    /// never below `floor` ([`Ambient::floor`]).
    pub fn shading(&self, n: DVec3, floor: DVec3) -> DVec3 {
        self.irradiance(n).max(floor)
    }

    /// Ambient irradiance at a surface of unit normal `n`.
    pub fn irradiance(&self, n: DVec3) -> DVec3 {
        match self {
            Ambient::Constant(c) => DVec3::from_array(*c),
            Ambient::Sh2(coef) => {
                let basis = sh2_basis(n);
                coef.iter()
                    .zip(basis)
                    .map(|(c, y)| DVec3::from_array(*c) * y)
                    .sum()
            }
        }
    }
}

/// A fitted lighting: lights and ambient.
#[derive(Clone, Debug, PartialEq)]
pub struct Lighting {
    pub lights: Vec<SgLight>,
    pub ambient: Ambient,
}

/// The scalar factor `g = e·a·D` of one light at one surface point, with its gradient with respect
/// to the light's position, emission vector and decay.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightTerm {
    pub value: f64,
    pub d_position: DVec3,
    pub d_emission: DVec3,
    pub d_decay: f64,
}

/// `g = e·a·D` (crate docs) for a light at `position_m` with emission vector `emission`
/// (`σ·ξ`) and decay `γ`, at `point` with unit normal `normal`. Finite for every input with finite
/// coordinates, including a light at the point itself (`g = r₀^(−γ)/4`), a zero normal and zero
/// emission.
pub fn light_term(
    position_m: DVec3,
    emission: DVec3,
    decay: f64,
    point: DVec3,
    normal: DVec3,
) -> LightTerm {
    let r2 = LIGHT_RADIUS_M * LIGHT_RADIUS_M;
    let l = position_m - point;
    let q = l.length_squared();
    let d = q.sqrt();
    let inv_d = if d > 1e-150 { 1.0 / d } else { 0.0 };
    let omega = l * inv_d;
    let mu = normal.dot(omega);
    let qr = q + r2;
    // Near-field blend: the emission lobe fades to isotropic inside the light's radius, where the
    // direction to the light stops meaning anything.
    let s = q / qr;
    let ds_dq = r2 / (qr * qr);
    let k_norm = emission.length();
    let k_omega = emission.dot(omega);
    // e·a as one exponential, exp(log e + log a), exactly as in `light_value`.
    let ln_qr = qr.ln();
    let ea = (-s * (k_norm + k_omega) - 0.5 * decay * ln_qr).exp();
    let lambda = 2.0 * q / r2;
    let diffuse = clamped_cosine(mu, lambda);
    let value = ea * diffuse.value;

    let d_mu_dl = (normal - mu * omega) * inv_d;
    let d_komega_dl = (emission - k_omega * omega) * inv_d;
    let dloge_dl = -(ds_dq * 2.0 * l * (k_norm + k_omega) + s * d_komega_dl);
    let dloga_dl = -decay * l / qr;
    let dd_dl = diffuse.d_mu * d_mu_dl + diffuse.d_lambda * (4.0 / r2) * l;
    let k_hat = emission / (k_norm * k_norm + EMISSION_NORM_EPS * EMISSION_NORM_EPS).sqrt();
    LightTerm {
        value,
        d_position: value * (dloge_dl + dloga_dl) + ea * dd_dl,
        d_emission: -value * s * (k_hat + omega),
        d_decay: -0.5 * value * ln_qr,
    }
}

/// The light as a point `x` receives it: `e·a`, the unit direction `ω` to the light (zero at the
/// light) and the sharpness `λ = 2q/r₀²` of its incident lobe (crate docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incident {
    pub ea: f64,
    pub omega: DVec3,
    pub lambda: f64,
}

/// [`Incident`] of a light at `position_m` with emission vector `emission` (`σ·ξ`) and decay `γ`,
/// at `point`.
pub fn incident(position_m: DVec3, emission: DVec3, decay: f64, point: DVec3) -> Incident {
    let r2 = LIGHT_RADIUS_M * LIGHT_RADIUS_M;
    let l = position_m - point;
    let q = l.length_squared();
    let d = q.sqrt();
    let inv_d = if d > 1e-150 { 1.0 / d } else { 0.0 };
    let omega = l * inv_d;
    let qr = q + r2;
    let s = q / qr;
    // e·a as one exponential: exp(log e + log a).
    let ea = (-s * (emission.length() + emission.dot(omega)) - 0.5 * decay * qr.ln()).exp();
    Incident {
        ea,
        omega,
        lambda: 2.0 * q / r2,
    }
}

/// `g` alone (see [`light_term`]): the same arithmetic for the value, without the gradient.
pub fn light_value(
    position_m: DVec3,
    emission: DVec3,
    decay: f64,
    point: DVec3,
    normal: DVec3,
) -> f64 {
    let inc = incident(position_m, emission, decay, point);
    inc.ea * clamped_cosine_value(normal.dot(inc.omega), inc.lambda)
}

impl Lighting {
    /// Irradiance-like light at a surface (linear RGB): `Σᵢ cᵢ·gᵢ + A(n)`.
    pub fn irradiance(&self, point: DVec3, normal: DVec3) -> DVec3 {
        let n = normal.normalize_or_zero();
        let mut sum = self.ambient.irradiance(n);
        for light in &self.lights {
            let g = light_value(light.position_m, light.emission(), light.decay, point, n);
            sum += light.colour * g;
        }
        sum
    }

    /// Linear radiance seen at a diffuse surface of linear albedo `albedo`.
    pub fn radiance(&self, point: DVec3, normal: DVec3, albedo: DVec3) -> DVec3 {
        albedo * self.irradiance(point, normal)
    }
}

/// The sRGB transfer function (IEC 61966-2-1) and its derivative, extended linearly below 0 so
/// a negative model value keeps a gradient, and by the power law above 1.
pub fn srgb_encode(linear: f64) -> (f64, f64) {
    if linear <= 0.003_130_8 {
        (12.92 * linear, 12.92)
    } else {
        // exp(ln x / 2.4): two library calls cost less than one `powf`; relative error ~1e-16.
        let p = (linear.ln() * (1.0 / 2.4)).exp();
        (1.055 * p - 0.055, 1.055 / 2.4 * p / linear)
    }
}

#[cfg(test)]
mod tests;

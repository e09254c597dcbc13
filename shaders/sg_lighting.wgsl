// The spherical-Gaussian lighting model of VISPI on the GPU.
//
// The same equations, constants and names as the `lighting` crate (its crate docs, `model.rs`,
// `diffuse.rs`, `specular.rs`), in f32 like the crate's `render.rs` kernel:
//
//   l = p − x,  q = |l|²,  ω = l/√q (0 at the light),  μ = n·ω
//   s = q/(q + r₀²),  e = exp(−s·½σ|ω + ξ|²),  a = (q + r₀²)^(−γ/2),  λ = 2q/r₀²
//   g = e·a·D(μ, λ)                     D: Tokuyoshi 2024's normalised SG × clamped cosine
//   E(x) = Σ cᵢ·gᵢ + A(n),  L = ρ ⊙ E    A: SH order 2 (or a constant)
//
// and the GGX specular of an SG light by the warped-SG method (`lighting::specular`). No library
// function of WGSL is trusted at the edges: every division is guarded, λ is clamped to
// [0, SG_LAMBDA_MAX], and the forms that cancel in f32 (small λ, μ² near 1) have series.
// `plugins/sg_material/tests/shaders.rs` composes and validates it with naga and runs it on the
// GPU against the crate's f64 model; `tests/render.rs` there draws with it through Bevy.

#define_import_path vispi::sg_lighting

// `lighting::model::LIGHT_RADIUS_M`: the radius r₀ of every light, metres.
const SG_LIGHT_RADIUS_M: f32 = 0.1;
// Tokuyoshi et al. 2024, supplementary listing 7 (`lighting::diffuse`).
const SG_T_A: f32 = 2.7360832;
const SG_T_B: f32 = 17.021297;
const SG_T_C: f32 = 4.0100827;
const SG_T_D: f32 = 15.219156;
const SG_T_E: f32 = 76.0879;
const SG_INV_SQRT_PI: f32 = 0.5641896;
const SG_PI: f32 = 3.14159265;
// Beyond this λ and μ²λ, D = max(μ, 0)·(1 − 1/λ) to f32 precision (`render.rs`: t ≥ 4.5).
const SG_LAMBDA_SHARP: f32 = 42.0;
// λ is clamped here: t(λ) needs λ³ in f32 (a light 22 km away is a point light anyway).
const SG_LAMBDA_MAX: f32 = 1e9;
// `lighting::specular`: the smallest roughness and the lower bound of n·v in the warp.
const SG_ROUGHNESS_MIN: f32 = 1e-3;
const SG_WARP_NDOTV_MIN: f32 = 0.1;

// One light as the GPU buffer holds it (`sg_material::GpuSgLight`): colour, position,
// unit emission axis (zero: isotropic), sharpness σ, decay γ.
struct SgLight {
    colour: vec3<f32>,
    sharpness: f32,
    position: vec3<f32>,
    decay: f32,
    axis: vec3<f32>,
    pad: f32,
}

// `erfcx(x) = e^(x²)·erfc(x)` for x ≥ 0: `render.rs`'s f32 fit (relative error 4.3e-7).
fn sg_erfcx(x: f32) -> f32 {
    let u = 1.0 / (1.0 + 0.4 * x);
    let v = 2.0 * u - 1.0;
    let p = 0.4216127 + v * (0.3218611 + v * (0.181568 + v * (0.06849508 + v * (0.011323783
        + v * (-0.003335731 + v * (-0.0018624818 + v * (0.00014167036 + v * 0.0001960441)))))));
    return u * p;
}

// Tokuyoshi's t(λ).
fn sg_steepness(lambda: f32) -> f32 {
    let p = (lambda + SG_T_A) * lambda + SG_T_B;
    let q = ((lambda + SG_T_C) * lambda + SG_T_D) * lambda + SG_T_E;
    return lambda * sqrt(0.5 * p / q);
}

// (e^y − 1)/y, 1 at 0, without cancellation near 0.
fn sg_expm1_over_x(y: f32) -> f32 {
    if abs(y) < 0.5 {
        return 1.0 + y * (0.5 + y * (1.0 / 6.0 + y * (1.0 / 24.0 + y * (1.0 / 120.0
            + y * (1.0 / 720.0 + y * (1.0 / 5040.0))))));
    }
    return (exp(y) - 1.0) / y;
}

// D(μ, λ) ∈ [0, 1]: the irradiance a lobe of unit power and sharpness λ, at cosine μ from the
// normal, delivers (`lighting::diffuse::clamped_cosine_value`). D → max(μ, 0) as λ → ∞, → ¼ as
// λ → 0.
fn sg_diffuse(mu_in: f32, lambda_in: f32) -> f32 {
    let mu = clamp(mu_in, -1.0, 1.0);
    let lambda = clamp(lambda_in, 0.0, SG_LAMBDA_MAX);
    if lambda >= SG_LAMBDA_SHARP && mu * mu * lambda > SG_LAMBDA_SHARP {
        return max(mu, 0.0) * (1.0 - 1.0 / lambda);
    }
    let emx = exp(-lambda);
    var u: f32;
    var m: f32;
    var den: f32;
    if lambda <= 1.0 {
        // U = Σ (−λ)^k/(k+2)!,  M = Σ (−λ)^k (k+1)/(k+2)!,  den = 2E(2λ) = 2 Σ (−2λ)^k/(k+1)!
        u = 0.0;
        m = 0.0;
        den = 0.0;
        var power = 1.0;
        var power2 = 1.0;
        var fact = 2.0;
        var fact1 = 1.0;
        for (var k = 0; k < 11; k++) {
            let kf = f32(k);
            u += power / fact;
            m += power * (kf + 1.0) / fact;
            den += power2 / fact1;
            power *= -lambda;
            power2 *= -2.0 * lambda;
            fact *= kf + 3.0;
            fact1 *= kf + 2.0;
        }
        den *= 2.0;
    } else {
        let e = (1.0 - emx) / lambda;
        u = (1.0 - e) / lambda;
        m = (e - emx) / lambda;
        den = (1.0 - emx * emx) / lambda;
    }
    let l = emx * m;
    let t = sg_steepness(lambda);
    let x = t * mu;
    let gauss = exp(-x * x);
    let tail = gauss * sg_erfcx(abs(x));
    let erfc_neg = select(2.0 - tail, tail, x <= 0.0);
    let e_t2 = exp(-t * t);
    let erfc_t = e_t2 * sg_erfcx(t);
    // The third term of s: −(1/(2√π))·e^(−t²μ²)·t(μ² − 1)·E*(y), y = t²(μ² − 1), or its
    // difference form (e^(−t²μ²) − e^(−t²))/(2√π·t) where that does not cancel.
    let y = t * t * (mu * mu - 1.0);
    var third: f32;
    if y > -1.0 {
        third = -0.5 * SG_INV_SQRT_PI * gauss * t * (mu * mu - 1.0) * sg_expm1_over_x(y);
    } else {
        third = 0.5 * SG_INV_SQRT_PI * (gauss - e_t2) / t;
    }
    let s = clamp(0.5 * (mu * erfc_neg + erfc_t) + third, 0.0, 1.0);
    return (l + s * (u - l)) / den;
}

// The light's e·a at x (the emission towards x times the distance decay) and the sharpness λ and
// cosine μ of its incident lobe: everything of g but D.
struct SgIncident {
    ea: f32,
    lambda: f32,
    mu: f32,
    omega: vec3<f32>,
}

fn sg_incident(light: SgLight, x: vec3<f32>, n: vec3<f32>) -> SgIncident {
    let r2 = SG_LIGHT_RADIUS_M * SG_LIGHT_RADIUS_M;
    let l = light.position - x;
    let q = dot(l, l);
    let d = sqrt(q);
    var omega = vec3<f32>(0.0);
    if d > 1e-30 {
        omega = l / d;
    }
    let qr = q + r2;
    // |k| + k·ω = ½σ|ω + ξ|²: no cancellation where the light faces the point.
    let o = omega + light.axis;
    let facing = 0.5 * light.sharpness * dot(o, o);
    var out: SgIncident;
    out.ea = exp(-(q / qr) * facing - 0.5 * light.decay * log(qr));
    out.lambda = 2.0 * q / r2;
    out.mu = dot(n, omega);
    out.omega = omega;
    return out;
}

// g = e·a·D (`lighting::model::light_value`).
fn sg_light_value(light: SgLight, x: vec3<f32>, n: vec3<f32>) -> f32 {
    let inc = sg_incident(light, x, n);
    return inc.ea * sg_diffuse(inc.mu, inc.lambda);
}

// The real SH basis of order ≤ 2 (`lighting::model::sh2_basis`) dotted with 9 coefficients.
fn sg_sh2(c: array<vec3<f32>, 9>, n: vec3<f32>) -> vec3<f32> {
    return c[0] * 0.28209479
        + c[1] * (0.48860251 * n.y)
        + c[2] * (0.48860251 * n.z)
        + c[3] * (0.48860251 * n.x)
        + c[4] * (1.09254843 * n.x * n.y)
        + c[5] * (1.09254843 * n.y * n.z)
        + c[6] * (0.31539157 * (3.0 * n.z * n.z - 1.0))
        + c[7] * (1.09254843 * n.x * n.z)
        + c[8] * (0.54627422 * (n.x * n.x - n.y * n.y));
}

// E(y) = (1 − e^(−y))/y for y ≥ 0, 1 at 0 (`lighting::sg::exp_ratio`).
fn sg_exp_ratio(y: f32) -> f32 {
    return sg_expm1_over_x(-y);
}

// ∫ G₁G₂ dω of two lobes (a, unit axis, σ) in the form that stays exact for opposite lobes
// (`lighting::sg::product_integral`).
fn sg_product_integral(a1: f32, x1: vec3<f32>, s1: f32, a2: f32, x2: vec3<f32>, s2: f32) -> f32 {
    let dm = length(x1 * s1 + x2 * s2);
    let denom = dm + s1 + s2;
    var log_amp = 0.0;
    if denom > 0.0 {
        let dx = x1 - x2;
        log_amp = -s1 * s2 * dot(dx, dx) / denom;
    }
    return 4.0 * SG_PI * a1 * a2 * exp(log_amp) * sg_exp_ratio(2.0 * dm);
}

fn sg_smith_v1(m2: f32, n_dot_x: f32) -> f32 {
    return 1.0 / (n_dot_x + sqrt(m2 + (1.0 - m2) * n_dot_x * n_dot_x));
}

// GGX specular radiance towards v from an incident lobe (amplitude a, unit axis, sharpness) on a
// surface of unit normal n, roughness m and reflectance f0 (`lighting::specular::specular`).
fn sg_specular(a: f32, axis: vec3<f32>, sharpness: f32, n: vec3<f32>, v: vec3<f32>,
               roughness: f32, f0: f32) -> f32 {
    let m = clamp(roughness, SG_ROUGHNESS_MIN, 1.0);
    let m2 = m * m;
    let n_dot_v = dot(n, v);
    var warp_axis = 2.0 * n_dot_v * n - v;
    let wl = length(warp_axis);
    warp_axis = select(n, warp_axis / wl, wl > 1e-20);
    let warped_sharpness = 2.0 / m2 / (4.0 * max(n_dot_v, SG_WARP_NDOTV_MIN));
    var out = sg_product_integral(1.0 / (SG_PI * m2), warp_axis, warped_sharpness,
                                  a, axis, sharpness);
    let n_dot_l = clamp(dot(n, warp_axis), 0.0, 1.0);
    out *= sg_smith_v1(m2, n_dot_l) * sg_smith_v1(m2, clamp(n_dot_v, 0.0, 1.0));
    var h = warp_axis + v;
    let hl = length(h);
    h = select(n, h / hl, hl > 1e-20);
    let c = 1.0 - clamp(dot(warp_axis, h), 0.0, 1.0);
    let c2 = c * c;
    let fresnel = f0 + (1.0 - f0) * c2 * c2 * c;
    return max(out * fresnel * n_dot_l, 0.0);
}

// The specular radiance of one light (`lighting::specular::light_specular`): its incident lobe
// around ω with sharpness λ and the power that makes its diffuse integral c·g, through
// `sg_specular`. Per unit colour.
fn sg_light_specular(light: SgLight, x: vec3<f32>, n: vec3<f32>, v: vec3<f32>,
                     roughness: f32, f0: f32) -> f32 {
    let inc = sg_incident(light, x, n);
    let lambda = clamp(inc.lambda, 0.0, SG_LAMBDA_MAX);
    let amplitude = inc.ea / (4.0 * sg_exp_ratio(2.0 * lambda));
    return sg_specular(amplitude, inc.omega, lambda, n, v, roughness, f0);
}

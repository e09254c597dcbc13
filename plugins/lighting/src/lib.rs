//! # lighting: spherical-Gaussian lights, their shading and their fit
//!
//! VISPI relights a room from one panorama. This crate holds the lighting model that every part
//! shares (the later WGSL shader implements the same equations, with the same names and
//! constants), its derivatives, and the fit that recovers lights from a signal bundle. It is
//! engine-free and computes in f64.
//!
//! ## The model
//!
//! A light is a spherical Gaussian with linear RGB colour `c`, position `p` (metres, world frame),
//! emission axis `ξ`, sharpness `σ ≥ 0` and distance decay `γ`, as in the paper; the emission
//! vector is `k = σ·ξ` (zero means isotropic, whatever the axis). For a surface point `x` with unit
//! normal `n` and linear albedo `ρ`:
//!
//! ```text
//! l = p − x,   q = |l|²,   d = √q,   ω = l/d  (0 when d = 0),   μ = n·ω
//! s = q/(q + r₀²)                          near-field blend, 0 at the light, → 1 beyond r₀
//! e = exp(−s·(|k| + k·ω))                  emission towards x: exp(σ(−ω·ξ − 1)) when s = 1
//! a = (q + r₀²)^(−γ/2)                     distance decay: 1/d^γ beyond r₀, finite at d = 0
//! λ = 2q/r₀²                               sharpness of the light's lobe as seen from x
//! g = e·a·D(μ, λ)                          D: the normalised SG × clamped-cosine integral
//! E(x) = Σᵢ cᵢ·gᵢ + A(n)                   A: ambient, constant or 9 SH coefficients per channel
//! L(x) = ρ ⊙ E(x)                          the diffuse radiance seen at x (linear RGB)
//! ```
//!
//! `r₀` = [`model::LIGHT_RADIUS_M`] = 0.1 m is the radius of every light: seen from distance `d` a
//! disc of radius `r₀` covers `πr₀²/d²` sr, the solid angle `2π/λ` of a lobe of sharpness
//! `λ = 2d²/r₀²`, so a far light is a point (`D → max(μ, 0)`) and a lamp touching a wall is a soft
//! glow (`λ → 0`, `D → ¼`, `e → 1`), all continuously. `D` is Tokuyoshi's 2024 form
//! ([`diffuse`]); the ambient SH basis is [`model::sh2_basis`]. The colour absorbs the 1/π of the
//! Lambertian BRDF. Specular reflection of an SG light off GGX, by the warped-SG method, is in
//! [`specular`]; the bundle has no roughness, so the fit is diffuse.
//!
//! Every function is finite and continuous over its whole domain: σ → 0 and σ → ∞, λ from 0 to ∞,
//! a light at distance 0, opposite lobes, zero-length directions (property tests in each module).
//! Derivatives are analytic ([`model::light_term`]) and checked against finite differences.
//!
//! ## Accuracy of the diffuse term
//!
//! Worst absolute error of `D(μ, λ)` (which lies in [0, 1]) over 401 values of `μ` in [−1, 1],
//! against adaptive Gauss–Legendre quadrature over the sphere ([`diffuse::quadrature`]); printed by
//! `cargo test -p lighting accuracy_table -- --nocapture`, measured 2026-12-14:
//!
//! | λ | ours (Tokuyoshi 2024) | Hill's fit (the paper's) |
//! |---|---|---|
//! | 1e-4 | 2.0e-12 | 4.9e5 |
//! | 1e-2 | 1.9e-8 | 5.1e2 |
//! | 0.5 | 3.0e-6 | 0.53 |
//! | 0.75 | 1.4e-5 | 0.15 |
//! | 1 | 3.6e-5 | 0.041 |
//! | 2 | 2.1e-4 | 9.3e-3 |
//! | 5 | **1.22e-3** (worst, at μ = 0.665, where D = 0.80) | 9.8e-3 |
//! | 10 | 8.7e-4 | 1.6e-2 |
//! | 100 | 3.4e-5 | 8.0e-3 |
//! | 1e4 | 3.8e-8 | 8.3e-4 |
//!
//! The worst error found over λ from 1e-4 to 1e4 is 1.22e-3 (0.15 % of the peak value at that
//! sharpness); the test fails above 2.5e-3.
//!
//! ## The fit
//!
//! [`mod@fit`]: bounded nonlinear least squares with exact Jacobians by [`solver`], a compact projected
//! Levenberg–Marquardt (the crate README says why and with what numbers), lights added one at a time
//! from window and lamp pixels. [`output`] renders the model over every pixel with the f32 kernel
//! of [`render`] (the shader's precision; tested against this crate's f64 model), measures it and
//! writes the files.
//!
//! ## Speed
//!
//! The hot loops are written for the compiler to vectorise: structure-of-arrays chunks, no
//! branches in lane loops, no library calls there (own `exp2`, `log2`, `erfcx`). Those loops, and
//! the Jacobian products of the fit, are compiled for AVX2 as well as the x86-64 baseline and the
//! version is chosen at run time (the `multiversion` crate, already in the tree through `exr`;
//! this crate itself has no `unsafe`). No fused multiply–add is written, so both versions give the
//! same bits. Numbers and the profile are in the README.
//!
//! | module | what |
//! |---|---|
//! | [`sg`] | the SG lobe, its integral, product integrals |
//! | [`diffuse`] | `D(μ, λ)` with derivatives, Hill's fit, quadrature |
//! | [`specular`] | GGX as a warped SG |
//! | [`model`] | lights, ambient, `g` and its gradient, sRGB |
//! | [`solver`] | bounded Levenberg–Marquardt |
//! | [`mod@fit`] | samples, the problem, staged light search |
//! | [`render`] | the model over pixels in f32 (SIMD chunks) |
//! | [`output`] | the one pass over the panorama, RMSE/SSIM, `lights.ron`, PNG and EXR |

pub mod diffuse;
mod error;
pub mod fit;
mod lights_file;
pub mod model;
pub mod output;
pub mod render;
pub mod sg;
pub mod solver;
pub mod specular;

pub use error::LightingError;
pub use fit::{FitData, FitOptions, FitResult, Skipped, fit};
pub use lights_file::{LightRecord, LightsFile};
pub use model::{Ambient, Lighting, SgLight};

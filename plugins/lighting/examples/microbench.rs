//! Nanoseconds per call of the model's hot functions (single thread), on-CPU time (from
//! `/proc/thread-self/schedstat`, so time spent waiting for a shared CPU does not count; wall
//! time where that file is missing; that clock may advance by scheduler ticks, hence 4 million
//! calls a round). Median of five rounds. The f32 kernel runs as the pass runs it (AVX2 where the
//! CPU has it), over varied inputs: 40 % of its lanes take the long form of `D`.
//!
//! ```text
//! cargo run --release -p lighting --example microbench
//! ```
use std::hint::black_box;
use std::time::Instant;

use lighting::diffuse::{clamped_cosine, clamped_cosine_value, erfc};
use lighting::model::{light_term, light_value};
use lighting::render::RenderLight;
use pano::glam::DVec3;

/// Nanoseconds this thread has run on a CPU.
fn on_cpu_ns(wall: Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .unwrap_or_else(|| wall.elapsed().as_nanos() as f64)
}

fn per_call(n: usize, mut f: impl FnMut() -> f64) -> (f64, f64) {
    let wall = Instant::now();
    let mut rounds = Vec::new();
    let mut acc = 0.0;
    for _ in 0..5 {
        let t0 = on_cpu_ns(wall);
        acc += f();
        rounds.push((on_cpu_ns(wall) - t0) / n as f64);
    }
    rounds.sort_by(f64::total_cmp);
    (rounds[2], acc)
}

fn main() {
    let n = 4_000_000;
    let pts: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let f = i as f64 / n as f64;
            (2.0 * ((f * 7919.0).fract()) - 1.0, 10f64.powf(4.0 * f))
        })
        .collect();
    let report = |name: &str, (ns, acc): (f64, f64)| println!("{name:<22} {ns:6.1} ns  ({acc:.3})");
    report(
        "clamped_cosine_value",
        per_call(n, || {
            pts.iter()
                .map(|&(mu, l)| clamped_cosine_value(black_box(mu), black_box(l)))
                .sum()
        }),
    );
    report(
        "clamped_cosine",
        per_call(n, || {
            pts.iter()
                .map(|&(mu, l)| clamped_cosine(black_box(mu), black_box(l)).d_lambda)
                .sum()
        }),
    );
    let light_at = |mu: f64, l: f64| DVec3::new(mu, 1.0, l.sqrt() * 0.05);
    report(
        "light_value",
        per_call(n, || {
            pts.iter()
                .map(|&(mu, l)| {
                    light_value(
                        black_box(light_at(mu, l)),
                        DVec3::new(0.0, -2.0, 0.0),
                        2.0,
                        DVec3::ZERO,
                        DVec3::Y,
                    )
                })
                .sum()
        }),
    );
    report(
        "light_term",
        per_call(n, || {
            pts.iter()
                .map(|&(mu, l)| {
                    light_term(
                        black_box(light_at(mu, l)),
                        DVec3::new(0.0, -2.0, 0.0),
                        2.0,
                        DVec3::ZERO,
                        DVec3::Y,
                    )
                    .d_decay
                })
                .sum()
        }),
    );
    // The f32 renderer's kernel, per light and pixel, over the same inputs.
    let light = RenderLight::new(DVec3::ZERO, DVec3::new(0.0, -2.0, 0.0), 2.0);
    let points: Vec<[f32; 3]> = pts
        .iter()
        .map(|&(mu, l)| (-light_at(mu, l)).as_vec3().to_array())
        .collect();
    let normals = vec![[0.0f32, 1.0, 0.0]; n];
    let mut out = vec![0.0f32; n];
    report(
        "render kernel (f32)",
        per_call(n, || {
            light.values(black_box(&points), black_box(&normals), &mut out);
            out.iter().map(|&v| f64::from(v)).sum()
        }),
    );
    report(
        "diffuse::erfc",
        per_call(n, || {
            pts.iter().map(|&(mu, _)| erfc(black_box(mu * 3.0))).sum()
        }),
    );
    report(
        "libm::erfc",
        per_call(n, || {
            pts.iter()
                .map(|&(mu, _)| libm::erfc(black_box(mu * 3.0)))
                .sum()
        }),
    );
}

//! Nanoseconds per call of the model's hot functions (single thread).
use std::hint::black_box;
use std::time::Instant;

use lighting::diffuse::{clamped_cosine, clamped_cosine_value};
use lighting::model::{light_term, light_value};
use pano::glam::DVec3;

fn main() {
    let n = 2_000_000;
    let pts: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let f = i as f64 / n as f64;
            (2.0 * ((f * 7919.0).fract()) - 1.0, 10f64.powf(4.0 * f))
        })
        .collect();
    let t = Instant::now();
    let mut acc = 0.0;
    for &(mu, l) in &pts {
        acc += clamped_cosine_value(black_box(mu), black_box(l));
    }
    println!(
        "clamped_cosine_value {:.1} ns ({acc:.3})",
        t.elapsed().as_nanos() as f64 / n as f64
    );
    let t = Instant::now();
    for &(mu, l) in &pts {
        acc += clamped_cosine(black_box(mu), black_box(l)).d_lambda;
    }
    println!(
        "clamped_cosine {:.1} ns",
        t.elapsed().as_nanos() as f64 / n as f64
    );
    let t = Instant::now();
    for &(mu, l) in &pts {
        let p = DVec3::new(mu, 1.0, l.sqrt() * 0.05);
        acc += light_value(
            black_box(p),
            DVec3::new(0.0, -2.0, 0.0),
            2.0,
            DVec3::ZERO,
            DVec3::Y,
        );
    }
    println!(
        "light_value {:.1} ns",
        t.elapsed().as_nanos() as f64 / n as f64
    );
    let t = Instant::now();
    for &(mu, l) in &pts {
        let p = DVec3::new(mu, 1.0, l.sqrt() * 0.05);
        acc += light_term(
            black_box(p),
            DVec3::new(0.0, -2.0, 0.0),
            2.0,
            DVec3::ZERO,
            DVec3::Y,
        )
        .d_decay;
    }
    println!(
        "light_term {:.1} ns",
        t.elapsed().as_nanos() as f64 / n as f64
    );
    let t = Instant::now();
    for &(mu, _) in &pts {
        acc += libm::erfc(black_box(mu * 3.0));
    }
    println!(
        "erfc {:.1} ns ({acc:.1})",
        t.elapsed().as_nanos() as f64 / n as f64
    );
}

//! Benchmark of the synthetic room renderer: seconds per room (generated, rendered full and
//! empty with every signal, and written as a bundle) by image size and samples per pixel, with
//! the noise left in the image next to the time it took.
//!
//! ```text
//! cargo run --release -p synth --example render_bench
//! ```
//!
//! Noise is the RMSE of the full room's tone-mapped colour (sRGB, 0–1) against a 64-sample
//! render of the same room at the same exposure, measured at 128×256 and 256×512 (a 64-sample
//! 512×1024 reference would take minutes per room). Times are the mean over the rooms.
//! `SYNTH_BENCH_SIZES=1` (or 2) stops after the first one (two) sizes.

use std::time::Instant;

use synth::{RenderConfig, render};

const SEEDS: [u64; 3] = [1, 2, 3];
const SIZES: [(u32, u32); 3] = [(128, 256), (256, 512), (512, 1024)];
const SPPS: [u32; 4] = [1, 2, 4, 8];
const REFERENCE_SPP: u32 = 64;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::temp_dir().join(format!("synth-bench-{}", std::process::id()));
    println!(
        "synth bench: {} rooms (seeds {SEEDS:?}), {} threads, 1 bounce\n",
        SEEDS.len(),
        rayon::current_num_threads()
    );
    println!(
        "| size (H×W) | samples/pixel | s per room (render) | s per room (render + write) | noise RMSE vs {REFERENCE_SPP} spp |"
    );
    println!("|---|---|---|---|---|");
    let sizes = std::env::var("SYNTH_BENCH_SIZES")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(SIZES.len());
    for &(height, width) in SIZES.iter().take(sizes) {
        let rooms: Vec<_> = SEEDS.iter().map(|&s| (s, synth::generate(s))).collect();
        // References, when affordable: the image a long render converges to, and its exposure.
        let references: Option<Vec<_>> = (height <= 256).then(|| {
            rooms
                .iter()
                .map(|(seed, g)| {
                    let config = RenderConfig {
                        samples_per_pixel: REFERENCE_SPP,
                        ..RenderConfig::new(width, height, *seed)
                    };
                    let r = render(&g.room, &config);
                    (r.exposure, r.image(&r.full.radiance))
                })
                .collect()
        });
        for spp in SPPS {
            let (mut render_secs, mut total_secs, mut sq_err, mut n) = (0.0, 0.0, 0.0f64, 0usize);
            for (k, seed) in SEEDS.iter().enumerate() {
                let config = RenderConfig {
                    samples_per_pixel: spp,
                    exposure: references.as_ref().map(|r| r[k].0),
                    ..RenderConfig::new(width, height, *seed)
                };
                let start = Instant::now();
                let generated = synth::generate(*seed);
                let rendering = render(&generated.room, &config);
                let rendered = start.elapsed().as_secs_f64();
                let bundle = rendering.bundle();
                let dir = pano::BundleDir::create(out.join(format!("{seed}")))?;
                bundle.save(&dir)?;
                total_secs += start.elapsed().as_secs_f64();
                render_secs += rendered;
                if let Some(refs) = &references {
                    let image = rendering.image(&rendering.full.radiance);
                    for (a, b) in image.data().iter().zip(refs[k].1.data()) {
                        for c in 0..3 {
                            let d = f64::from(a[c]) / 255.0 - f64::from(b[c]) / 255.0;
                            sq_err += d * d;
                            n += 1;
                        }
                    }
                }
            }
            let rooms = SEEDS.len() as f64;
            let noise = if n > 0 {
                format!("{:.4}", (sq_err / n as f64).sqrt())
            } else {
                "—".to_owned()
            };
            println!(
                "| {height}×{width} | {spp} | {:.2} | {:.2} | {noise} |",
                render_secs / rooms,
                total_secs / rooms
            );
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    Ok(())
}

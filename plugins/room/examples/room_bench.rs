//! Benchmark of a room build: three synthetic rooms at 512 × 1024 (one sample per pixel), each
//! meshed without a budget and at budgets of 100 000, 20 000, 5 000 and 2 000 triangles. Prints
//! per room and budget the triangles, the tolerance used, the depth error against the input, the
//! median wall time of five runs of `build_mesh` alone and of five runs of `build_room` (mesh and
//! layout side by side: what `vispi room` spends between loading and writing).
//!
//! `cargo run --release -p room --example room_bench [HEIGHT] [ROOMS]`

use std::time::Instant;

use room::mesh::{MeshOptions, build_mesh};
use room::{RoomOptions, build_room};
use synth::dataset::{Options, Size, room_seed, synthesize};

const RUNS: usize = 5;
const BUDGETS: [Option<usize>; 5] = [None, Some(100_000), Some(20_000), Some(5_000), Some(2_000)];

fn main() {
    let mut args = std::env::args().skip(1);
    let height: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(512);
    let rooms: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(3);
    let size = Size {
        width: 2 * height,
        height,
    };
    println!(
        "depth to mesh, {}×{} synthetic rooms, median of {RUNS} runs, {} threads",
        size.width,
        size.height,
        rayon::current_num_threads()
    );
    println!(
        "| room | budget | triangles | tolerance | rms m | p99 m | max m | mesh ms | mesh + layout ms |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for index in 0..rooms {
        let sample = synthesize(
            room_seed(1, index),
            &Options {
                samples_per_pixel: 1,
                ..Options::new(size)
            },
        );
        let bundle = sample.bundle();
        let (Some(depth), normal) = (bundle.depth_m.as_ref(), bundle.normal.as_ref()) else {
            eprintln!("room {index}: the synthetic bundle has no depth");
            std::process::exit(1);
        };
        for budget in BUDGETS {
            let options = MeshOptions {
                max_triangles: budget,
                ..MeshOptions::default()
            };
            let mut times = Vec::with_capacity(RUNS);
            let mut last = None;
            for _ in 0..RUNS {
                let started = Instant::now();
                let result = build_mesh(depth, normal, &options);
                times.push(started.elapsed().as_secs_f64() * 1e3);
                last = Some(result);
            }
            times.sort_by(f64::total_cmp);
            let room_options = RoomOptions {
                mesh: options.clone(),
                geometry: room::Geometry::Depth,
                ..RoomOptions::default()
            };
            let mut room_times: Vec<f64> = (0..RUNS)
                .map(|_| {
                    let started = Instant::now();
                    let _ = build_room(&bundle, &room_options);
                    started.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            room_times.sort_by(f64::total_cmp);
            let budget_text = budget.map_or("none".to_owned(), |b| b.to_string());
            match last {
                Some(Ok((_, stats))) => println!(
                    "| {index} | {budget_text} | {} | {:.2}× | {:.4} | {:.4} | {:.4} | {:.1} | {:.1} |",
                    stats.triangles,
                    stats.tolerance_scale,
                    stats.depth_error_rms_m,
                    stats.depth_error_p99_m,
                    stats.depth_error_max_m,
                    times[RUNS / 2],
                    room_times[RUNS / 2]
                ),
                Some(Err(e)) => println!("| {index} | {budget_text} | error: {e} | | | | | | |"),
                None => {}
            }
        }
    }
    println!("tolerance: × (max(1 cm, 1 % of depth), 0.5 px of texture slip)");
}

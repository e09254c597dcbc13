//! Benchmark of the planar room (issue 21): for each folder's `layout.ron` (written by
//! `vispi room`), the median time to build the planar mesh the GPU draws (the layout's planes,
//! projected per fragment; what a layout edit in the editor builds), the refined mesh `room.glb`
//! holds, and `rebuild_room` with the planes (what `vispi room` runs for a corrected layout: the
//! mesh and its comparison with the bundle's depth), with their triangle counts and whether the
//! mesh is closed.
//!
//! `cargo run --release -p room --example planar_bench -- DIR...` (each a bundle with
//! `layout.ron`)

use std::path::PathBuf;
use std::time::Instant;

use room::shell::{GLTF_MAX_EDGE_RAD, planar_mesh, planar_shell};
use room::{Geometry, RoomOptions, build_room, rebuild_room};

fn median_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            let started = Instant::now();
            f();
            started.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[runs / 2]
}

fn main() {
    let dirs: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    if dirs.is_empty() {
        eprintln!("give one or more bundle folders with a layout.ron");
        std::process::exit(2);
    }
    println!(
        "| room | walls | GPU mesh: triangles, ms | glTF mesh: triangles, ms | closed | rebuild_room ms |"
    );
    println!("|---|---:|---|---|---|---:|");
    for dir in dirs {
        let name = dir
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let layout = match room::build::read_layout(&dir.join(room::build::LAYOUT_FILE)) {
            Ok(l) => l,
            Err(e) => {
                println!("| {name} | {e} | | | | |");
                continue;
            }
        };
        let shell = match planar_shell(&layout) {
            Ok(s) => s,
            Err(e) => {
                println!("| {name} | {} | refused: {e} | | | |", layout.walls.len());
                continue;
            }
        };
        let gpu = planar_mesh(&layout, None).map_or(0, |m| m.triangle_count());
        let gpu_ms = median_ms(101, || {
            let _ = planar_mesh(&layout, None);
        });
        let gltf = planar_mesh(&layout, Some(GLTF_MAX_EDGE_RAD)).map_or(0, |m| m.triangle_count());
        let gltf_ms = median_ms(11, || {
            let _ = planar_mesh(&layout, Some(GLTF_MAX_EDGE_RAD));
        });
        let closed = shell.open_edges() == (0, 0);
        let edit_ms = pano::BundleDir::open(&dir)
            .and_then(|d| pano::Bundle::load(&d, "bench", &room::build::NEEDED, &[]))
            .ok()
            .and_then(|bundle| {
                let options = RoomOptions {
                    geometry: Geometry::Planar,
                    ..RoomOptions::default()
                };
                let built = build_room(&bundle, &options).ok()?;
                Some(median_ms(11, || {
                    let _ = rebuild_room(&bundle, &built.fit, &layout, &options);
                }))
            });
        println!(
            "| {name} | {} | {gpu}, {gpu_ms:.3} | {gltf}, {gltf_ms:.1} | {closed} | {} |",
            layout.walls.len(),
            edit_ms.map_or("no bundle".into(), |ms| format!("{ms:.1}"))
        );
    }
}

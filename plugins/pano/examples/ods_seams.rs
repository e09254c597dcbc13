//! How far each ODS tiling puts a point from where the exact projection shows it: for every
//! pixel of both eyes, the exact ray (`Ods::ray`) is traced into a round room (a wall 2.5 m out,
//! floor 1.5 m below, ceiling 1.2 m above, a pole 5 cm thick 1 m ahead), and the angle at the
//! pixel's tile camera between the ray's direction and the point it hit is the misregistration,
//! in the panorama's pixels. Strip widths and the room are the README's table.
//!
//! `cargo run --release -p pano --features fixtures --example ods_seams [WIDTH]`

use std::f64::consts::{PI, TAU};

use pano::fixtures::round_room_hit;
use pano::ods::{Eye, Ods};

fn main() -> Result<(), pano::ods::OdsError> {
    let width: u32 = std::env::args()
        .nth(1)
        .and_then(|w| w.parse().ok())
        .unwrap_or(4096);
    let ods = Ods::new(width, width, 64.0)?;
    let eq = ods.eye();
    let pixel = TAU / f64::from(width);
    println!("ODS {width}×{width}, eyes 64 mm apart; misregistration in pixels of the panorama");
    println!(
        "| strip (px) | tiles | pixels drawn / output | mean | p99 | max | max within 1.5 m of the axis, equator band |"
    );
    println!("|---|---|---|---|---|---|---|");
    for strip in [4.0, 8.0, 16.0, 32.0, 64.0] {
        let tiling = ods.tiles(strip)?;
        let mut errors = Vec::new();
        let mut near_worst = 0.0f64;
        // Every fourth row and column: the statistics, not the picture.
        for eye in [Eye::Left, Eye::Right] {
            for y in (0..eq.height).step_by(4) {
                for x in (0..eq.width).step_by(4) {
                    let lon = TAU * ((f64::from(x) + 0.5) / f64::from(eq.width) - 0.5);
                    let lat = PI * (0.5 - (f64::from(y) + 0.5) / f64::from(eq.height));
                    let (origin, dir) = ods.ray(eye, lon, lat);
                    let point = origin + dir * round_room_hit(origin, dir, 1.0).0;
                    let tile = tiling.tile_for(eye, x, y);
                    let seen = (point - tile.origin).normalize_or_zero();
                    let error = seen.dot(dir).clamp(-1.0, 1.0).acos() / pixel;
                    let rho = (point.x * point.x + point.z * point.z).sqrt();
                    if lat.abs() < 0.5 && rho < 1.5 {
                        near_worst = near_worst.max(error);
                    }
                    errors.push(error);
                }
            }
        }
        errors.sort_by(f64::total_cmp);
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let p99 = errors[errors.len() * 99 / 100];
        let max = errors.last().copied().unwrap_or(0.0);
        println!(
            "| {strip} | {} | {:.2} | {mean:.3} | {p99:.3} | {max:.3} | {near_worst:.3} |",
            tiling.tiles.len(),
            tiling.pixel_ratio()
        );
    }
    Ok(())
}

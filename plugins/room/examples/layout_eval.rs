//! Layout accuracy on synthetic rooms with known geometry.
//!
//! `cargo run --release -p room --example layout_eval -- [ROOMS] [HEIGHT]` renders rooms
//! 0..ROOMS of `vispi synth`'s seed 1 (geometry is exact at any sample count, so one sample per
//! pixel and no bounces) at HEIGHT×2·HEIGHT and prints, per room, the true and fitted wall counts,
//! the worst wall offset, the floor and ceiling errors and the fit time.

use std::time::Instant;

use room::layout::{LayoutOptions, WallComparison, fit_layout, polygon_from_grid};
use synth::dataset::{Options, Size, room_seed, synthesize};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let rooms: u64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(20);
    let height: u32 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(256);
    let options = Options {
        samples_per_pixel: 1,
        bounces: 0,
        ..Options::new(Size {
            width: 2 * height,
            height,
        })
    };
    println!(
        "| room | true walls | fitted walls | hidden | guessed | unseen | worst seen wall m | floor m | ceiling m | ms |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let (mut within, mut shape_ok) = (0, 0);
    let mut worst_floor = 0.0f32;
    let mut opening_errors: Vec<f32> = Vec::new();
    for index in 0..rooms {
        let sample = synthesize(room_seed(1, index), &options);
        let bundle = sample.bundle();
        let (Some(depth), Some(semantic)) = (&bundle.depth_m, &bundle.semantic) else {
            eprintln!("room {index}: the synthetic bundle lacks depth or semantics");
            std::process::exit(1);
        };
        let plan = &sample.truth.plan;
        let Some(truth) = polygon_from_grid(&plan.xs, &plan.zs, &plan.inside) else {
            eprintln!("room {index}: the plan is not one outline");
            continue;
        };
        let started = Instant::now();
        let fit = fit_layout(
            depth,
            semantic,
            bundle.normal.as_ref(),
            &LayoutOptions::default(),
        );
        let ms = started.elapsed().as_secs_f64() * 1e3;
        match fit {
            Ok(fit) => {
                let cmp = WallComparison::new(&fit.layout, &truth);
                let floor = (fit.layout.floor_y - sample.truth.floor_y).abs();
                let ceiling = (fit.layout.ceiling_y - sample.truth.ceiling_y).abs();
                worst_floor = worst_floor.max(floor).max(ceiling);
                within += usize::from(cmp.worst_m() <= 0.02);
                // Openings: each true one against the nearest fitted one of its kind, by the
                // larger distance between their lowest and highest corners.
                for truth in &sample.truth.openings {
                    let kind = match truth.kind {
                        synth::room::OpeningKind::Door => room::OpeningKind::Door,
                        synth::room::OpeningKind::Window => room::OpeningKind::Window,
                    };
                    let best = fit
                        .layout
                        .openings
                        .iter()
                        .filter(|o| o.kind == kind)
                        .map(|o| {
                            let (a, b) = fit.layout.wall(o.wall);
                            let dir = (b - a).normalize_or_zero();
                            let p = a + dir * o.along_m[0];
                            let q = a + dir * o.along_m[1];
                            let lo = glam::Vec3::new(p.x, o.bottom_y, p.y);
                            let hi = glam::Vec3::new(q.x, o.top_y, q.y);
                            // Both as boxes: componentwise corners, as truth.ron writes them.
                            let (min, max) = (lo.min(hi), lo.max(hi));
                            min.distance(truth.min).max(max.distance(truth.max))
                        })
                        .fold(f32::INFINITY, f32::min);
                    opening_errors.push(best);
                }
                shape_ok += usize::from(cmp.fitted_walls == cmp.true_walls);
                if std::env::var_os("LAYOUT_EVAL_VERBOSE").is_some() && cmp.worst_m() > 0.02 {
                    eprintln!(
                        "room {index}: truth {truth:?}\n  fitted {:?}",
                        fit.layout.walls
                    );
                }
                println!(
                    "| {index} | {} | {} | {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.1} |",
                    cmp.true_walls,
                    cmp.fitted_walls,
                    fit.hidden_walls,
                    fit.layout.guessed_walls.len(),
                    cmp.unseen(),
                    cmp.worst_m(),
                    floor,
                    ceiling,
                    ms
                );
            }
            Err(e) => println!(
                "| {index} | {} | error: {e} | | | | | {ms:.1} |",
                truth.len()
            ),
        }
    }
    opening_errors.sort_by(f32::total_cmp);
    let matched = |tol: f32| opening_errors.iter().filter(|e| **e <= tol).count();
    println!(
        "\nopenings: {} true; corners within 5 cm: {}, within 10 cm: {}, median error {:.3} m",
        opening_errors.len(),
        matched(0.05),
        matched(0.10),
        opening_errors
            .get(opening_errors.len() / 2)
            .copied()
            .unwrap_or(f32::NAN)
    );
    println!(
        "{within}/{rooms} rooms with every seen wall within 2 cm, {shape_ok}/{rooms} with the true \
         wall count; worst floor/ceiling error {worst_floor:.4} m"
    );
}

//! Layout accuracy: the geometric estimate on synthetic rooms with known layouts and on real
//! panoramas with published layouts (HorizonNet's and LGT-Net's demos), and, when given, the
//! network's layouts of the same photos (`vispi infer` + `vispi room`), side by side.
//!
//! `cargo run --release -p manhattan --example layouts -- [--synthetic N] [--real DATA]
//!  [--network-hnet LAYOUT.ron] [--network-lgt LAYOUT.ron] [--overlays DIR]`

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::{DMat3, Vec2};
use manhattan::metrics::{Comparison, compare};
use room::Layout;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let overlays = value("--overlays").map(PathBuf::from);
    let overlay = |name: &str| overlays.as_ref().map(|d| d.join(format!("{name}.png")));
    println!("| photo | method | corners (true) | corner error px | 2D IoU | 3D IoU | ms |");
    println!("|---|---|---|---|---|---|---|");
    if let Some(n) = value("--synthetic") {
        let n: u64 = n.parse()?;
        let mut rows = Vec::new();
        for i in 0..n {
            let options = synth::Options {
                samples_per_pixel: 8,
                bounces: 1,
                ..synth::Options::new(synth::Size {
                    width: 1024,
                    height: 512,
                })
            };
            let sample = synth::synthesize(synth::dataset::room_seed(9, i), &options);
            let truth = Layout {
                floor_y: sample.truth.floor_y,
                ceiling_y: sample.truth.ceiling_y,
                walls: room::layout::polygon_from_grid(
                    &sample.truth.plan.xs,
                    &sample.truth.plan.zs,
                    &sample.truth.plan.inside,
                )
                .unwrap_or_default(),
                openings: vec![],
                manhattan: true,
                guessed_walls: vec![],
            };
            let rgb = sample.bundle().rgb.ok_or("no rgb")?;
            let (cmp, ms) = geometric(
                rgb,
                &truth,
                f64::from(sample.truth.camera_height_m),
                overlay(&format!("synthetic-{i}")),
            );
            print_row(
                &format!("synthetic {i} ({})", sample.truth.room_type),
                "geometric",
                cmp,
                ms,
            );
            rows.push(cmp);
        }
        let ok: Vec<&Comparison> = rows.iter().flatten().collect();
        let mean = |f: &dyn Fn(&Comparison) -> f64| {
            ok.iter().map(|c| f(c)).sum::<f64>() / ok.len().max(1) as f64
        };
        println!(
            "| synthetic mean ({} of {n} found) | geometric | | {:.1} | {:.3} | {:.3} | |",
            ok.len(),
            mean(&|c| c.corner_error_px.unwrap_or(f64::NAN)),
            mean(&|c| c.iou_2d),
            mean(&|c| c.iou_3d)
        );
    }
    // A bundle of `vispi synth` after `vispi room`: its layout.ron and its geometric layout
    // against its truth.ron.
    if let Some(dir) = value("--bundle") {
        let dir = PathBuf::from(dir);
        let truth = synth::Truth::load(&dir.join("truth.ron"))?;
        let truth = Layout {
            floor_y: truth.floor_y,
            ceiling_y: truth.ceiling_y,
            walls: room::layout::polygon_from_grid(
                &truth.plan.xs,
                &truth.plan.zs,
                &truth.plan.inside,
            )
            .unwrap_or_default(),
            openings: vec![],
            manhattan: true,
            guessed_walls: vec![],
        };
        for file in ["layout.ron", "geometric-layout.ron"] {
            let layout = room::build::read_layout(&dir.join(file))?;
            let scaled = rescaled(&layout, -truth.floor_y);
            print_row(
                &dir.display().to_string(),
                file,
                Some(compare(&scaled, &truth, DMat3::IDENTITY, 512)),
                f64::NAN,
            );
        }
    }
    if let Some(data) = value("--real") {
        let data = PathBuf::from(data);
        let photos = [
            (
                "HorizonNet demo (aligned)",
                "horizonnet",
                "sunset1995+HorizonNet/assets/preprocessed/demo_aligned_rgb.png",
                horizonnet_truth(
                    &data.join("sunset1995+HorizonNet/assets/inferenced/demo_aligned_rgb.json"),
                )?,
                "--network-hnet",
            ),
            (
                "LGT-Net demo",
                "lgt-net",
                "zhigangjiang+LGT-Net/src/demo/demo.png",
                lgt_truth(&data.join("zhigangjiang+LGT-Net/src/demo/demo.json"))?,
                "--network-lgt",
            ),
        ];
        for (name, tag, image, truth, network) in photos {
            let rgb = pano::image_io::read_rgb8(&data.join(image))?;
            let (cmp, ms) = geometric(rgb, &truth, 1.6, overlay(tag));
            print_row(name, "geometric", cmp, ms);
            if let Some(path) = value(network) {
                let layout = room::build::read_layout(Path::new(&path))?;
                let cmp = compare(&rescaled(&layout, 1.6), &truth, DMat3::IDENTITY, 1024);
                print_row(name, "network + room fit", Some(cmp), f64::NAN);
            }
        }
    }
    Ok(())
}

/// A layout scaled so the camera is `h` above its floor (the network's depth has its own scale).
fn rescaled(layout: &Layout, h: f32) -> Layout {
    let s = h / -layout.floor_y;
    Layout {
        floor_y: layout.floor_y * s,
        ceiling_y: layout.ceiling_y * s,
        walls: layout.walls.iter().map(|c| *c * s).collect(),
        ..layout.clone()
    }
}

fn geometric(
    rgb: pano::Plane<[u8; 3]>,
    truth: &Layout,
    h: f64,
    overlay: Option<PathBuf>,
) -> (Option<Comparison>, f64) {
    let width = rgb.width();
    let start = Instant::now();
    let result = manhattan::pad(rgb)
        .and_then(|p| manhattan::align(&p))
        .and_then(|a| {
            let aligned_ms = start.elapsed().as_secs_f64() * 1e3;
            let options = manhattan::GeometricOptions { camera_height_m: h };
            let layout = manhattan::estimate_layout(&a.segments, &options);
            eprintln!(
                "  align {aligned_ms:.0} ms, layout {:.0} ms, ratio {:.3} (true {:.3})",
                start.elapsed().as_secs_f64() * 1e3 - aligned_ms,
                layout
                    .as_ref()
                    .map_or(f64::NAN, |g| g.evidence.ceiling_ratio),
                f64::from(truth.ceiling_y / -truth.floor_y)
            );
            layout.map(|g| (a, g))
        });
    let ms = start.elapsed().as_secs_f64() * 1e3;
    match result {
        Ok((aligned, g)) => {
            if let Some(path) = overlay {
                // The estimate over the aligned photo, the frame it lives in.
                let drawn = room::overlay::draw_layout(&aligned.rgb, &g.layout);
                let fast = pano::image_io::Compression::Fast;
                let _ = pano::image_io::write_rgb8_png(&path, &drawn, fast);
            }
            let rotation = aligned.frame.pano_from_room;
            (Some(compare(&g.layout, truth, rotation, width)), ms)
        }
        Err(e) => {
            eprintln!("  {e}");
            (None, ms)
        }
    }
}

fn print_row(photo: &str, method: &str, cmp: Option<Comparison>, ms: f64) {
    match cmp {
        Some(c) => println!(
            "| {photo} | {method} | {} ({}) | {:.1} | {:.3} | {:.3} | {} |",
            c.corners,
            c.true_corners,
            c.corner_error_px.unwrap_or(f64::NAN),
            c.iou_2d,
            c.iou_3d,
            if ms.is_nan() {
                String::new()
            } else {
                format!("{ms:.0}")
            }
        ),
        None => println!("| {photo} | {method} | failed | | | | {ms:.0} |"),
    }
}

/// HorizonNet's layout json: `uv` holds (ceiling, floor) pairs per corner, normalised image
/// coordinates of the aligned panorama; with the camera 1.6 m up, the floor points give the plan
/// and the ceiling points its height.
fn horizonnet_truth(path: &Path) -> Result<Layout, Box<dyn std::error::Error>> {
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    let uv: Vec<(f64, f64)> = json["uv"]
        .as_array()
        .ok_or("no uv")?
        .iter()
        .filter_map(|p| Some((p[0].as_f64()?, p[1].as_f64()?)))
        .collect();
    let h = 1.6;
    let mut walls = Vec::new();
    let mut heights = Vec::new();
    for pair in uv.chunks_exact(2) {
        let (c, f) = (
            pano::equirect::dir_from_uv(pair[0].0, pair[0].1),
            pano::equirect::dir_from_uv(pair[1].0, pair[1].1),
        );
        let t = -h / f.y;
        let p = f * t;
        walls.push(Vec2::new(p.x as f32, p.z as f32));
        let r = (p.x * p.x + p.z * p.z).sqrt();
        heights.push(c.y / (c.x * c.x + c.z * c.z).sqrt() * r);
    }
    let ceiling = heights.iter().sum::<f64>() / heights.len().max(1) as f64;
    let mut layout = Layout {
        floor_y: -h as f32,
        ceiling_y: ceiling as f32,
        walls,
        openings: vec![],
        manhattan: true,
        guessed_walls: vec![],
    };
    if Layout::signed_area(&layout.walls) < 0.0 {
        layout.walls.reverse();
    }
    Ok(layout)
}

/// LGT-Net's layout json: `layoutPoints` in VISPI's own (x, z) frame, on the floor with the
/// camera `cameraHeight` up, `layoutHeight` floor to ceiling.
fn lgt_truth(path: &Path) -> Result<Layout, Box<dyn std::error::Error>> {
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    let h = json["cameraHeight"].as_f64().ok_or("no cameraHeight")?;
    let height = json["layoutHeight"].as_f64().ok_or("no layoutHeight")?;
    let walls: Vec<Vec2> = json["layoutPoints"]["points"]
        .as_array()
        .ok_or("no layoutPoints")?
        .iter()
        .filter_map(|p| {
            Some(Vec2::new(
                p["xyz"][0].as_f64()? as f32,
                p["xyz"][2].as_f64()? as f32,
            ))
        })
        .collect();
    let mut layout = Layout {
        floor_y: -h as f32,
        ceiling_y: (height - h) as f32,
        walls,
        openings: vec![],
        manhattan: true,
        guessed_walls: vec![],
    };
    if Layout::signed_area(&layout.walls) < 0.0 {
        layout.walls.reverse();
    }
    Ok(layout)
}

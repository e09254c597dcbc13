//! Layout accuracy: the geometric estimate on synthetic rooms with known layouts and on real
//! panoramas with published layouts (HorizonNet's and LGT-Net's demos), and, when given, the
//! network's layouts of the same photos (`vispi infer` + `vispi room`), side by side.
//!
//! `cargo run --release -p manhattan --example layouts -- [--synthetic N] [--real DATA]
//!  [--network-hnet BUNDLE] [--network-lgt BUNDLE] [--bundle BUNDLE]... [--overlays DIR]`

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
    // Bundles of `vispi infer` run on `vispi synth` rooms (each with the room's truth.ron
    // copied in): the depth's fit, the lines' layout and the automatic choice against the truth.
    let bundles: Vec<PathBuf> = args
        .windows(2)
        .filter(|w| w[0] == "--bundle")
        .map(|w| PathBuf::from(&w[1]))
        .collect();
    let mut scores = Vec::new();
    for dir in &bundles {
        let truth = synth::Truth::load(&dir.join("truth.ron"))?;
        let truth_layout = Layout {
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
        let name = dir
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into());
        scores.push(network_rows(&name, dir, &truth_layout, -truth.floor_y)?);
    }
    if !scores.is_empty() {
        let n = scores.len() as f64;
        for (i, method) in ["depth's fit", "lines", "chosen"].iter().enumerate() {
            println!(
                "| mean of {} bundles | {method} | | | {:.3} | {:.3} | |",
                scores.len(),
                scores.iter().map(|s| s[i].0).sum::<f64>() / n,
                scores.iter().map(|s| s[i].1).sum::<f64>() / n,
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
            if let Some(dir) = value(network) {
                network_rows(name, Path::new(&dir), &truth, 1.6)?;
            }
        }
    }
    Ok(())
}

/// The rows of one `vispi infer` bundle: the room's fit to the network's depth, the photo's lines
/// (its `geometric-layout.ron` at the fit's scale), and what `vispi room` chooses of the two
/// (`manhattan::choose`), each with its support; returns their (2D, 3D) IoU.
fn network_rows(
    name: &str,
    dir: &Path,
    truth: &Layout,
    h: f32,
) -> Result<[(f64, f64); 3], Box<dyn std::error::Error>> {
    let bundle_dir = pano::BundleDir::open(dir)?;
    let bundle = pano::Bundle::load(
        &bundle_dir,
        "layouts",
        &room::build::NEEDED,
        &room::build::WANTED,
    )?;
    let built = room::build_room(&bundle, &room::RoomOptions::default())?;
    let geometric = room::build::read_layout(&dir.join(room::build::GEOMETRIC_LAYOUT_FILE))?;
    let lines = room::build::lines_layout(&built.fit, &geometric);
    let depth = bundle.depth_m.as_ref().ok_or("no depth")?;
    let semantic = bundle.semantic.as_ref().ok_or("no semantics")?;
    let rgb = bundle.rgb.clone().ok_or("no rgb")?;
    let segments = manhattan::as_is(&manhattan::pad(rgb)?).segments;
    let choice = lines
        .as_ref()
        .map(|l| manhattan::choose::choose(&built.fit.layout, l, depth, semantic, &segments));
    let chosen = match (&lines, choice) {
        (Some(l), Some(c)) if c.take_lines => l.clone(),
        _ => built.fit.layout.clone(),
    };
    let width = depth.width();
    let mut out = [(f64::NAN, f64::NAN); 3];
    for (i, (method, layout)) in [
        ("depth's fit", Some(&built.fit.layout)),
        ("lines", lines.as_ref()),
        ("chosen", Some(&chosen)),
    ]
    .into_iter()
    .enumerate()
    {
        let Some(layout) = layout else {
            print_row(name, method, None, f64::NAN);
            continue;
        };
        let depth_support = room::planar::depth_support(layout, depth, semantic, 2);
        let line_support = manhattan::choose::line_support(layout, &segments);
        let cmp = compare(&rescaled(layout, h), truth, DMat3::IDENTITY, width);
        out[i] = (cmp.iou_2d, cmp.iou_3d);
        print_row(
            name,
            &format!(
                "{method} ({} walls, support: depth {depth_support:.3}, lines {line_support:.3})",
                layout.walls.len()
            ),
            Some(cmp),
            f64::NAN,
        );
    }
    Ok(out)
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

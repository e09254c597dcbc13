//! How long one panorama takes through the shipped model, stage by stage, with the model's size.
//!
//!     cargo run --release -p inference --example infer_bench -- [PANORAMA] [--model M]
//!         [--threads N] [--runs R]
//!
//! Without a panorama it makes a 1024×512 test pattern. Each run reads the panorama from disk,
//! infers, and writes the bundle to a temporary folder (what `vispi infer` does); after one
//! warm-up run it reports the median and the range of each stage over R runs (default 10).

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a benchmark stops at the first failure"
)]

use std::path::PathBuf;
use std::time::Instant;

use inference::model::default_model;
use inference::{Model, ModelOptions};

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut panorama, mut model_path, mut threads, mut runs) = (None, None, None, 10usize);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--model" => model_path = args.next().map(PathBuf::from),
            "--threads" => threads = args.next().map(|v| v.parse().expect("--threads N")),
            "--runs" => runs = args.next().map(|v| v.parse().expect("--runs R")).unwrap(),
            other => panorama = Some(PathBuf::from(other)),
        }
    }
    let scratch = std::env::temp_dir().join(format!("vispi-infer-bench-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let panorama = panorama.unwrap_or_else(|| {
        let path = scratch.join("pattern.png");
        let rgb = pano::Plane::from_fn(1024, 512, |x, y| {
            [(x % 251) as u8, (y % 241) as u8, ((x ^ y) % 256) as u8]
        });
        pano::image_io::write_rgb8_png(&path, &rgb, pano::image_io::Compression::Fast).unwrap();
        path
    });
    let model_path = model_path.unwrap_or_else(|| default_model().unwrap());

    let t = Instant::now();
    let runtime = inference::runtime::shared().unwrap();
    let runtime_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let options = ModelOptions {
        threads,
        cpu_only: false,
    };
    let mut model = Model::load(runtime, &model_path, &options).unwrap();
    let load_s = t.elapsed().as_secs_f64();

    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut size = (0, 0);
    for run in 0..=runs {
        let start = Instant::now();
        let rgb = inference::io::read_panorama(&panorama).unwrap();
        size = (rgb.width(), rgb.height());
        let read = start.elapsed().as_secs_f64();
        let mut inf = model.infer(&rgb, |_| {}).unwrap();
        let t = Instant::now();
        inference::io::write_bundle(&scratch.join("out"), Some(&panorama), &rgb, &mut inf.bundle)
            .unwrap();
        let write = t.elapsed().as_secs_f64();
        let mut row = vec![read];
        row.extend(inf.timings.iter().map(|(_, d)| d.as_secs_f64()));
        row.push(write);
        row.push(start.elapsed().as_secs_f64());
        if run > 0 {
            rows.push(row);
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);

    let c = &model.contract;
    let about = c.description.as_deref().unwrap_or("");
    println!(
        "model {} — {:.2} MB on disk, {} parameters, runs at {}x{}, {} ({} threads); {}",
        model.path.display(),
        model.file_bytes as f64 / 1e6,
        model.parameters.map_or("?".into(), |p| p.to_string()),
        c.width,
        c.height,
        model.provider,
        threads.map_or("default".into(), |t| t.to_string()),
        about
    );
    println!(
        "panorama {}x{}; ONNX Runtime loaded in {:.0} ms, model in {:.0} ms; {runs} runs after a warm-up",
        size.0,
        size.1,
        runtime_s * 1e3,
        load_s * 1e3
    );
    println!("| stage | median ms | min ms | max ms |\n|---|---|---|---|");
    let names = [
        "read panorama",
        "preprocess",
        "network",
        "postprocess",
        "write bundle",
        "total (read → written)",
    ];
    for (i, name) in names.iter().enumerate() {
        let mut v: Vec<f64> = rows.iter().map(|r| r[i] * 1e3).collect();
        v.sort_by(f64::total_cmp);
        println!(
            "| {name} | {:.1} | {:.1} | {:.1} |",
            v[v.len() / 2],
            v[0],
            v[v.len() - 1]
        );
    }
}

//! Benchmark: our fit against the SciPy reference of the paper's method, on the same bundles and
//! the same samples, in one run. Prints (and writes to OUT/bench.md) the error-against-time table
//! for samples × lights, the whole-`vispi fit-lights` speed-up at 3 lights and 1024 samples, the
//! large-versus-small bundle timing, and plots RMSE and SSIM against seconds (OUT/bench.png).
//!
//! ```text
//! cargo build --release && cargo run --release -p lighting --example fit_bench -- \
//!     --vispi target/release/vispi --out /tmp/bench [--ref-samples 256,1024,4096] \
//!     [--large BIG_BUNDLE --small SMALL_BUNDLE] BUNDLE...
//! ```
//!
//! The reference is `plugins/lighting/reference/fit_reference.py`; it needs python3 with numpy and
//! scipy. Both fits are forced to 1–4 lights (no early stop) so every cell is filled; a cell's
//! seconds are cumulative over stages 1..L, since L lights need every stage before.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use lighting::fit::{FitData, FitOptions, fit, lighting_from_params};
use lighting::output;
use pano::{Bundle, BundleDir, Signal};
use plotters::prelude::*;

const SAMPLES: [usize; 4] = [256, 1024, 4096, 16384];
const LIGHTS: usize = 4;

#[derive(Clone, Debug)]
struct Cell {
    bundle: String,
    samples: usize,
    lights: usize,
    ours_s: f64,
    ours: output::Metrics,
    reference: Option<(f64, output::Metrics)>,
}

fn load(dir: &Path) -> Bundle {
    let dir = BundleDir::open(dir).unwrap_or_else(|e| panic!("{e}"));
    Bundle::load(
        &dir,
        "bench",
        &[Signal::Empty, Signal::Depth, Signal::Normal, Signal::Albedo],
        &[Signal::Semantic],
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn reference_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/fit_reference.py")
}

/// Runs the SciPy reference; per stage: cumulative solver seconds and parameters.
fn run_reference(samples_json: &Path, result_json: &Path) -> Option<Vec<(f64, Vec<f64>)>> {
    let status = Command::new("python3")
        .arg(reference_script())
        .arg(samples_json)
        .arg(result_json)
        .arg("--lights")
        .arg(LIGHTS.to_string())
        .status()
        .ok()?;
    if !status.success() {
        eprintln!("reference failed: {status}");
        return None;
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(result_json).ok()?).ok()?;
    let mut total = 0.0;
    let out = v["stages"]
        .as_array()?
        .iter()
        .map(|s| {
            total += s["seconds"].as_f64().unwrap_or(f64::NAN);
            let params = s["params"]
                .as_array()
                .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                .unwrap_or_default();
            (total, params)
        })
        .collect();
    Some(out)
}

/// Wall seconds of one `vispi fit-lights` process, and the load and total times it printed.
fn time_process(vispi: &Path, bundle: &Path, out: &Path, args: &[&str]) -> (f64, f64, f64) {
    let started = Instant::now();
    let run = Command::new(vispi)
        .arg("fit-lights")
        .arg(bundle)
        .arg("-o")
        .arg(out)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{}: {e}", vispi.display()));
    let wall = started.elapsed().as_secs_f64();
    let text = String::from_utf8_lossy(&run.stdout);
    let grab = |key: &str| {
        text.split(key)
            .nth(1)
            .and_then(|rest| rest.split_whitespace().next())
            .and_then(|n| n.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (wall, grab("load "), grab("total "))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn plot(cells: &[Cell], path: &Path) {
    // No text: plotters' fonts would need system libraries. Left panel RMSE, right SSIM, both
    // against log10 seconds from 1e-3 to 1e3; blue = ours, red = reference; marker size = lights.
    let (w, h) = (1200u32, 500u32);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    let _ = root.fill(&WHITE);
    let panels = root.split_evenly((1, 2));
    let rmse_max = cells
        .iter()
        .flat_map(|c| [Some(c.ours.rmse), c.reference.map(|r| r.1.rmse)])
        .flatten()
        .fold(0.0f64, f64::max)
        * 1.1;
    for (pi, panel) in panels.iter().enumerate() {
        let (pw, ph) = panel.dim_in_pixel();
        let (x0, y0, x1, y1) = (40i32, 20i32, pw as i32 - 20, ph as i32 - 40);
        let _ = panel.draw(&Rectangle::new([(x0, y0), (x1, y1)], BLACK.stroke_width(1)));
        for decade in -3..=3 {
            let x = x0 + ((decade + 3) as f64 / 6.0 * f64::from(x1 - x0)) as i32;
            let _ = panel.draw(&PathElement::new(vec![(x, y1), (x, y1 + 8)], BLACK));
        }
        let map = |secs: f64, v: f64, vmax: f64| -> (i32, i32) {
            let lx = (secs.max(1e-3).log10() + 3.0) / 6.0;
            (
                x0 + (lx * f64::from(x1 - x0)) as i32,
                y1 - (v / vmax * f64::from(y1 - y0)) as i32,
            )
        };
        for c in cells {
            let (vmax, ours, reference) = if pi == 0 {
                (rmse_max, c.ours.rmse, c.reference.map(|r| (r.0, r.1.rmse)))
            } else {
                (1.0, c.ours.ssim, c.reference.map(|r| (r.0, r.1.ssim)))
            };
            let size = 2 + c.lights as i32;
            let _ = panel.draw(&Circle::new(map(c.ours_s, ours, vmax), size, BLUE.filled()));
            if let Some((s, v)) = reference {
                let _ = panel.draw(&Circle::new(map(s, v, vmax), size, RED.filled()));
            }
        }
    }
    let _ = root.present();
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut bundles: Vec<PathBuf> = Vec::new();
    let mut out = PathBuf::from("/tmp/lighting-bench");
    let mut vispi = PathBuf::from("target/release/vispi");
    let mut ref_samples: Vec<usize> = vec![256, 1024, 4096];
    let (mut large, mut small) = (None, None);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = args.next().map(PathBuf::from).unwrap_or(out),
            "--vispi" => vispi = args.next().map(PathBuf::from).unwrap_or(vispi),
            "--ref-samples" => {
                ref_samples = args
                    .next()
                    .unwrap_or_default()
                    .split(',')
                    .filter_map(|s| s.parse().ok())
                    .collect()
            }
            "--large" => large = args.next().map(PathBuf::from),
            "--small" => small = args.next().map(PathBuf::from),
            _ => bundles.push(PathBuf::from(a)),
        }
    }
    std::fs::create_dir_all(&out).unwrap_or_else(|e| panic!("{}: {e}", out.display()));
    let mut report = String::new();
    let mut say = |line: String| {
        println!("{line}");
        report.push_str(&line);
        report.push('\n');
    };

    let mut cells = Vec::new();
    let options = FitOptions {
        max_lights: LIGHTS,
        min_gain: 0.0,
        ..FitOptions::default()
    };
    for dir in &bundles {
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let bundle = load(dir);
        for samples in SAMPLES {
            let started = Instant::now();
            let data = FitData::from_bundle(&bundle, samples, 0).unwrap_or_else(|e| panic!("{e}"));
            let prep = started.elapsed().as_secs_f64();
            let result = fit(&data, &options);
            let reference = if ref_samples.contains(&samples) {
                let sj = out.join(format!("{name}-{samples}-samples.json"));
                let rj = out.join(format!("{name}-{samples}-reference.json"));
                let json = serde_json::to_string(&data.to_json(&options)).unwrap_or_default();
                std::fs::write(&sj, json).unwrap_or_else(|e| panic!("{}: {e}", sj.display()));
                run_reference(&sj, &rj)
            } else {
                None
            };
            let mut cumulative = prep;
            for stage in &result.stages {
                cumulative += stage.seconds;
                let r = reference
                    .as_ref()
                    .and_then(|r| r.get(stage.lights - 1))
                    .map(|(s, p)| {
                        let lighting = lighting_from_params(p, stage.lights, options.ambient);
                        (*s, output::evaluate(&bundle, &lighting))
                    });
                cells.push(Cell {
                    bundle: name.clone(),
                    samples,
                    lights: stage.lights,
                    ours_s: cumulative,
                    ours: output::evaluate(&bundle, &stage.lighting),
                    reference: r,
                });
            }
        }
    }

    say("| bundle | samples | lights | ours s | ours RMSE | ours SSIM | SciPy s | SciPy RMSE | SciPy SSIM | speed-up |".into());
    say("|---|---|---|---|---|---|---|---|---|---|".into());
    for c in &cells {
        let (rs, rr, rss, ratio) = match c.reference {
            Some((s, m)) => (
                format!("{s:.2}"),
                format!("{:.4}", m.rmse),
                format!("{:.4}", m.ssim),
                format!("{:.0}×", s / c.ours_s),
            ),
            None => ("–".into(), "–".into(), "–".into(), "–".into()),
        };
        say(format!(
            "| {} | {} | {} | {:.4} | {:.4} | {:.4} | {rs} | {rr} | {rss} | {ratio} |",
            c.bundle, c.samples, c.lights, c.ours_s, c.ours.rmse, c.ours.ssim
        ));
    }

    // The whole process at 3 lights and 1024 samples against the reference's solver time.
    if vispi.is_file() {
        say(String::new());
        say("| bundle | `vispi fit-lights` wall s (median of 5) | SciPy solver s | ratio | ours RMSE | SciPy RMSE |".into());
        say("|---|---|---|---|---|---|".into());
        for dir in &bundles {
            let name = dir
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let tmp = out.join(format!("{name}-process"));
            let walls: Vec<f64> = (0..5)
                .map(|_| {
                    time_process(
                        &vispi,
                        dir,
                        &tmp,
                        &["--max-lights", "3", "--samples", "1024", "--min-gain", "0"],
                    )
                    .0
                })
                .collect();
            let wall = median(walls);
            let cell = cells
                .iter()
                .find(|c| c.bundle == name && c.samples == 1024 && c.lights == 3);
            if let Some(c) = cell {
                match c.reference {
                    Some((s, m)) => say(format!(
                        "| {name} | {wall:.3} | {s:.2} | {:.0}× | {:.4} | {:.4} |",
                        s / wall,
                        c.ours.rmse,
                        m.rmse
                    )),
                    None => say(format!(
                        "| {name} | {wall:.3} | – | – | {:.4} | – |",
                        c.ours.rmse
                    )),
                }
            }
        }
        if let (Some(large), Some(small)) = (&large, &small) {
            say(String::new());
            say("| bundle | size | wall s | load s | wall − load s |".into());
            say("|---|---|---|---|---|".into());
            let mut rest = Vec::new();
            for dir in [small, large] {
                let size = load(dir).size().unwrap_or((0, 0));
                let tmp = out.join("size-process");
                let runs: Vec<(f64, f64, f64)> = (0..3)
                    .map(|_| {
                        time_process(
                            &vispi,
                            dir,
                            &tmp,
                            &["--max-lights", "3", "--samples", "1024", "--min-gain", "0"],
                        )
                    })
                    .collect();
                let wall = median(runs.iter().map(|r| r.0).collect());
                let load_s = median(runs.iter().map(|r| r.1).collect());
                rest.push(wall - load_s);
                say(format!(
                    "| {} | {}×{} | {wall:.3} | {load_s:.3} | {:.3} |",
                    dir.display(),
                    size.0,
                    size.1,
                    wall - load_s
                ));
            }
            say(format!(
                "large / small, load apart: {:.2}×",
                rest[1] / rest[0]
            ));
        }
    }
    let md = out.join("bench.md");
    let png = out.join("bench.png");
    plot(&cells, &png);
    std::fs::write(&md, report).unwrap_or_else(|e| panic!("{}: {e}", md.display()));
    println!("wrote {} and {}", md.display(), png.display());
}

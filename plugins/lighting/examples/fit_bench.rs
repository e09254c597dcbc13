//! Benchmark: our fit against the SciPy reference of the paper's method, on the same bundles and
//! the same samples, in one run. Prints (and writes to OUT/bench.md):
//!
//! * the sweep: samples (256, 1024, 4096, 16384) × lights (1–4), error against time for ours and,
//!   for the `--ref-samples` sizes, the reference with its refinement capped at
//!   `SWEEP_MAX_NFEV` function evaluations (SciPy's default would take many minutes a cell);
//! * the headline: 1024 samples, 1–3 lights, the reference with SciPy's defaults (the paper's
//!   method), sample and panorama RMSE and SSIM of both;
//! * `vispi fit-lights` as a process (median of `PROCESS_RUNS` runs, its stage times, wall and
//!   CPU seconds) against the headline's solver seconds at 3 lights;
//! * the large-versus-small bundle timing, loading apart;
//!
//! and plots RMSE and SSIM against seconds (OUT/bench.png). The load average is printed at the
//! start and the end.
//!
//! ```text
//! cargo build --release && cargo run --release -p lighting --example fit_bench -- \
//!     --vispi target/release/vispi --out /tmp/bench [--ref-samples 256,1024,4096] \
//!     [--no-headline] [--large BIG_BUNDLE --small SMALL_BUNDLE] BUNDLE...
//! ```
//!
//! `--out DIR --replot BENCH.md` draws the plot again from the sweep table of an earlier run
//! (its `bench.md`, or the crate README's) without fitting anything.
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

/// One stage of a reference run: cumulative solver seconds, parameters, sample RMSE, function
/// evaluations and SciPy's status.
#[derive(Clone, Debug)]
struct RefStage {
    seconds: f64,
    params: Vec<f64>,
    sample_rmse: f64,
    nfev: u64,
    status: i64,
}

/// Runs the SciPy reference for `lights` lights, its refinement capped at `max_nfev` function
/// evaluations (`None`: SciPy's defaults, the paper's method).
fn run_reference(
    samples_json: &Path,
    result_json: &Path,
    lights: usize,
    max_nfev: Option<usize>,
) -> Option<Vec<RefStage>> {
    let mut command = Command::new("python3");
    command
        .arg(reference_script())
        .arg(samples_json)
        .arg(result_json)
        .arg("--lights")
        .arg(lights.to_string());
    if let Some(cap) = max_nfev {
        command.arg("--max-nfev").arg(cap.to_string());
    }
    let status = command.status().ok()?;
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
            RefStage {
                seconds: total,
                params: s["params"]
                    .as_array()
                    .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                    .unwrap_or_default(),
                sample_rmse: s["sample_rmse"].as_f64().unwrap_or(f64::NAN),
                nfev: s["nfev"].as_u64().unwrap_or(0),
                status: s["status"].as_i64().unwrap_or(-99),
            }
        })
        .collect();
    Some(out)
}

/// The machine's load averages (1, 5, 15 minutes), from `/proc/loadavg`.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// One `vispi fit-lights` process: its wall seconds and the stage times it printed.
#[derive(Clone, Copy, Debug)]
struct Process {
    wall: f64,
    load: f64,
    fit: f64,
    render: f64,
    write: f64,
    /// CPU seconds, all threads: the whole process and its loading.
    cpu: f64,
    cpu_load: f64,
}

/// Runs `vispi fit-lights` once.
fn time_process(vispi: &Path, bundle: &Path, out: &Path, args: &[&str]) -> Process {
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
    let (wall_line, cpu_line) = text.lines().fold(("", ""), |(w, c), l| match l {
        l if l.starts_with("chosen:") => (l, c),
        l if l.starts_with("cpu seconds") => (w, l),
        _ => (w, c),
    });
    let grab = |line: &str, key: &str| {
        line.split(key)
            .nth(1)
            .and_then(|rest| rest.split_whitespace().next())
            .and_then(|n| n.trim_end_matches(',').parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    Process {
        wall,
        load: grab(wall_line, "load "),
        fit: grab(wall_line, "fit "),
        render: grab(wall_line, "measure "),
        write: grab(wall_line, "write "),
        cpu: grab(cpu_line, "cpu total "),
        cpu_load: grab(cpu_line, "load "),
    }
}

/// The run with the median wall time.
fn median_run(mut runs: Vec<Process>) -> Process {
    runs.sort_by(|a, b| a.wall.total_cmp(&b.wall));
    runs[runs.len() / 2]
}

/// RMSE and SSIM against seconds, ours and the reference, one marker a cell (its size: the
/// lights), in two panels with labelled axes and a legend; text in the Ubuntu font egui ships
/// (`epaint_default_fonts`), so no system font is needed.
fn plot(cells: &[Cell], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    plotters::style::register_font(
        "sans-serif",
        FontStyle::Normal,
        epaint_default_fonts::UBUNTU_LIGHT,
    )
    .map_err(|_| "the Ubuntu font does not read")?;
    let root = BitMapBackend::new(path, (1400, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let (title, panels) = root.split_vertically(40);
    title.titled(
        "Light fit: error against time, per bundle, samples and lights (1–4, marker size)",
        ("sans-serif", 22),
    )?;
    let values = |of: fn(&output::Metrics) -> f64| {
        cells
            .iter()
            .flat_map(move |c| [Some(of(&c.ours)), c.reference.map(|r| of(&r.1))])
            .flatten()
            .filter(|v| v.is_finite())
    };
    let rmse_max = values(|m| m.rmse).fold(0.0f64, f64::max) * 1.1;
    // SSIM between the nearest twentieths around the values, so that their spread shows.
    let ssim_low = (values(|m| m.ssim).fold(1.0f64, f64::min) * 20.0).floor() / 20.0;
    let ssim_high = (values(|m| m.ssim).fold(0.0f64, f64::max) * 20.0).ceil() / 20.0;
    let (rmse, ssim) = panels.split_horizontally(700);
    type Value = fn(&output::Metrics) -> f64;
    for (panel, measure, range, value, legend) in [
        (
            rmse,
            "panorama RMSE (sRGB, 0–1; lower is better)",
            0.0..rmse_max,
            (|m| m.rmse) as Value,
            SeriesLabelPosition::UpperRight,
        ),
        (
            ssim,
            "panorama SSIM (higher is better)",
            ssim_low..ssim_high.max(ssim_low + 0.05),
            (|m| m.ssim) as Value,
            SeriesLabelPosition::LowerRight,
        ),
    ] {
        let mut chart = ChartBuilder::on(&panel)
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d((1e-3f64..1e3f64).log_scale(), range.clone())?;
        chart
            .configure_mesh()
            .x_desc("fit time, seconds (log scale)")
            .y_desc(measure)
            .x_label_formatter(&|s| format!("{s}"))
            .y_label_formatter(&|v| format!("{v:.2}"))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .draw()?;
        let size = |c: &Cell| 2 + c.lights as i32;
        chart
            .draw_series(cells.iter().map(|c| {
                Circle::new((c.ours_s.max(1e-3), value(&c.ours)), size(c), BLUE.filled())
            }))?
            .label("VISPI (Rust)")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, BLUE.filled()));
        chart
            .draw_series(cells.iter().filter_map(|c| {
                let (s, m) = c.reference.as_ref()?;
                Some(Circle::new((s.max(1e-3), value(m)), size(c), RED.filled()))
            }))?
            .label("reference (SciPy, capped refinement)")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
        chart
            .configure_series_labels()
            .position(legend)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// The sweep's cells as a run printed them (its table in `bench.md`, or the crate README's).
fn sweep_of(md: &Path) -> Vec<Cell> {
    let text = std::fs::read_to_string(md).unwrap_or_else(|e| panic!("{}: {e}", md.display()));
    let cells: Vec<Cell> = text
        .lines()
        .filter_map(|line| {
            let f: Vec<&str> = line
                .trim()
                .trim_matches('|')
                .split('|')
                .map(str::trim)
                .collect();
            let num = |i: usize| f.get(i)?.parse::<f64>().ok();
            let metrics = |i: usize| {
                Some(output::Metrics {
                    rmse: num(i)?,
                    ssim: num(i + 1)?,
                })
            };
            (f.len() == 10).then_some(())?;
            Some(Cell {
                bundle: f[0].to_owned(),
                samples: f[1].parse().ok()?,
                lights: f[2].parse().ok()?,
                ours_s: num(3)?,
                ours: metrics(4)?,
                reference: num(6).zip(metrics(7)),
            })
        })
        .collect();
    assert!(!cells.is_empty(), "{}: no sweep table", md.display());
    cells
}

/// One bundle of the headline comparison: the bundle, our sample RMSE and panorama measures per
/// stage, the uncapped reference's stages and their measures.
type Headline = (
    String,
    Vec<(f64, output::Metrics)>,
    Vec<(RefStage, output::Metrics)>,
);

/// The cap on the reference's refinement in the sweep (function evaluations), where SciPy's
/// default (100 × parameters) would run for many minutes a cell; the headline comparison runs
/// without it.
const SWEEP_MAX_NFEV: usize = 100;
/// Lights of the headline comparison.
const HEADLINE_LIGHTS: usize = 3;
const HEADLINE_SAMPLES: usize = 1024;
/// Runs of `vispi fit-lights` per timing (median taken).
const PROCESS_RUNS: usize = 7;

#[expect(
    clippy::too_many_lines,
    reason = "a benchmark script: the runs, the table and the plot in the order they are made"
)]
fn main() {
    let mut args = std::env::args().skip(1);
    let mut bundles: Vec<PathBuf> = Vec::new();
    let mut out = PathBuf::from("/tmp/lighting-bench");
    let mut vispi = PathBuf::from("target/release/vispi");
    let mut ref_samples: Vec<usize> = vec![256, 1024, 4096];
    let (mut large, mut small) = (None, None);
    let mut headline = true;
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
            "--no-headline" => headline = false,
            "--replot" => {
                let md = PathBuf::from(args.next().unwrap_or_default());
                let png = out.join("bench.png");
                std::fs::create_dir_all(&out).unwrap_or_else(|e| panic!("{}: {e}", out.display()));
                plot(&sweep_of(&md), &png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
                println!("wrote {}", png.display());
                return;
            }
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
    say(format!("load average at the start: {}", load_average()));

    let mut cells = Vec::new();
    let mut headlines: Vec<Headline> = Vec::new();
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
            let sj = out.join(format!("{name}-{samples}-samples.json"));
            let export = |path: &Path| {
                let json = serde_json::to_string(&data.to_json(&options)).unwrap_or_default();
                std::fs::write(path, json).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            };
            let reference = if ref_samples.contains(&samples) {
                export(&sj);
                let rj = out.join(format!("{name}-{samples}-reference.json"));
                run_reference(&sj, &rj, LIGHTS, Some(SWEEP_MAX_NFEV))
            } else {
                None
            };
            let measure = |params: &[f64], lights: usize| {
                output::evaluate(
                    &bundle,
                    &lighting_from_params(params, lights, options.ambient),
                )
            };
            if headline && samples == HEADLINE_SAMPLES {
                // The paper's method: SciPy's least_squares with its defaults.
                export(&sj);
                let rj = out.join(format!("{name}-{samples}-reference-defaults.json"));
                let stages = run_reference(&sj, &rj, HEADLINE_LIGHTS, None).unwrap_or_default();
                let theirs = stages
                    .iter()
                    .enumerate()
                    .map(|(i, st)| (st.clone(), measure(&st.params, i + 1)))
                    .collect();
                let ours = result
                    .stages
                    .iter()
                    .take(HEADLINE_LIGHTS)
                    .map(|st| (st.sample_rmse, output::evaluate(&bundle, &st.lighting)))
                    .collect();
                headlines.push((name.clone(), ours, theirs));
            }
            let mut cumulative = prep;
            for stage in &result.stages {
                cumulative += stage.seconds;
                let r = reference
                    .as_ref()
                    .and_then(|r| r.get(stage.lights - 1))
                    .map(|st| (st.seconds, measure(&st.params, stage.lights)));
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

    say(String::new());
    say(format!(
        "Sweep (SciPy refinement capped at {SWEEP_MAX_NFEV} function evaluations; seconds \
         cumulative over stages 1..L, in process, ours including sample extraction):"
    ));
    say(String::new());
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

    // The whole process at 3 lights and 1024 samples against the uncapped reference's solver
    // time, and the errors of both at every stage.
    if !headlines.is_empty() {
        say(String::new());
        say(format!(
            "Headline: SciPy least_squares with its defaults (trf, 2-point, ftol = xtol = gtol = \
             1e-8, max_nfev = 100·n), {HEADLINE_SAMPLES} samples; SciPy s cumulative over stages \
             1..L; status 2 = ftol reached:"
        ));
        say(String::new());
        say("| bundle | lights | SciPy s | SciPy nfev | status | sample RMSE ours / SciPy | panorama RMSE ours / SciPy | SSIM ours / SciPy |".into());
        say("|---|---|---|---|---|---|---|---|".into());
        for (name, ours, theirs) in &headlines {
            for (i, ((our_rmse, our_m), (st, their_m))) in ours.iter().zip(theirs).enumerate() {
                say(format!(
                    "| {name} | {} | {:.2} | {} | {} | {:.4} / {:.4} | {:.4} / {:.4} | {:.4} / {:.4} |",
                    i + 1,
                    st.seconds,
                    st.nfev,
                    st.status,
                    our_rmse,
                    st.sample_rmse,
                    our_m.rmse,
                    their_m.rmse,
                    our_m.ssim,
                    their_m.ssim
                ));
            }
        }
    }
    if vispi.is_file() {
        let args = ["--max-lights", "3", "--samples", "1024", "--min-gain", "0"];
        say(String::new());
        say(format!(
            "`vispi fit-lights --max-lights 3 --samples 1024 --min-gain 0`, median of \
             {PROCESS_RUNS} runs by wall time (stage times as the command prints them; cpu: \
             seconds on a CPU, all threads):"
        ));
        say(String::new());
        say("| bundle | wall s | load | fit | render + measure | write | cpu s | SciPy s (defaults) | ratio wall | ratio cpu |".into());
        say("|---|---|---|---|---|---|---|---|---|---|".into());
        for dir in &bundles {
            let name = dir
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let tmp = out.join(format!("{name}-process"));
            let run = median_run(
                (0..PROCESS_RUNS)
                    .map(|_| time_process(&vispi, dir, &tmp, &args))
                    .collect(),
            );
            let scipy = headlines
                .iter()
                .find(|h| h.0 == name)
                .and_then(|h| h.2.get(HEADLINE_LIGHTS - 1))
                .map(|(st, _)| st.seconds);
            let (s, rw, rc) = match scipy {
                Some(s) => (
                    format!("{s:.2}"),
                    format!("{:.0}×", s / run.wall),
                    format!("{:.0}×", s / run.cpu),
                ),
                None => ("–".into(), "–".into(), "–".into()),
            };
            say(format!(
                "| {name} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {s} | {rw} | {rc} |",
                run.wall, run.load, run.fit, run.render, run.write, run.cpu
            ));
        }
        if let (Some(large), Some(small)) = (&large, &small) {
            say(String::new());
            say("| bundle | size | wall s | load s | wall − load s | cpu − load cpu s |".into());
            say("|---|---|---|---|---|---|".into());
            let mut rest = Vec::new();
            for dir in [small, large] {
                let size = load(dir).size().unwrap_or((0, 0));
                let tmp = out.join("size-process");
                let runs: Vec<Process> = (0..PROCESS_RUNS)
                    .map(|_| time_process(&vispi, dir, &tmp, &args))
                    .collect();
                let mut apart: Vec<f64> = runs.iter().map(|r| r.wall - r.load).collect();
                let mut apart_cpu: Vec<f64> = runs.iter().map(|r| r.cpu - r.cpu_load).collect();
                apart.sort_by(f64::total_cmp);
                apart_cpu.sort_by(f64::total_cmp);
                let run = median_run(runs);
                let (a, c) = (apart[apart.len() / 2], apart_cpu[apart_cpu.len() / 2]);
                rest.push((a, c));
                say(format!(
                    "| {} | {}×{} | {:.3} | {:.3} | {a:.3} | {c:.3} |",
                    dir.display(),
                    size.0,
                    size.1,
                    run.wall,
                    run.load,
                ));
            }
            say(format!(
                "large / small, load apart (medians): {:.2}× wall, {:.2}× cpu",
                rest[1].0 / rest[0].0,
                rest[1].1 / rest[0].1
            ));
        }
    }
    say(String::new());
    say(format!("load average at the end: {}", load_average()));
    let md = out.join("bench.md");
    let png = out.join("bench.png");
    plot(&cells, &png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
    std::fs::write(&md, report).unwrap_or_else(|e| panic!("{}: {e}", md.display()));
    println!("wrote {} and {}", md.display(), png.display());
}

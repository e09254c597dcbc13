use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use lighting::LightsFile;
use lighting::fit::{AmbientModel, FitData, FitOptions};
use lighting::output;
use pano::{Bundle, BundleDir, Signal};

/// `vispi fit-lights BUNDLE [-o OUT] [--max-lights N] [--samples N] [--seed S]`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The signal bundle: needs empty.png, depth.exr, normal.exr and albedo.png; uses semantic.png
    pub bundle: PathBuf,
    /// Where to write lights.ron, approx.png, approx.exr and fit-report.json [default: BUNDLE]
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// The most lights to fit; fewer when another light gains too little
    #[arg(long, default_value_t = 4)]
    pub max_lights: usize,
    /// Pixels sampled uniformly on the sphere
    #[arg(long, default_value_t = 1024)]
    pub samples: usize,
    /// Seed of the sampler
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Starts tried for each new light
    #[arg(long, default_value_t = 4, hide = true)]
    pub starts: usize,
    /// Stop adding lights when one lowers the sample RMSE by less than this fraction
    #[arg(long, default_value_t = 0.03, hide = true)]
    pub min_gain: f64,
    /// A constant ambient term instead of order-2 spherical harmonics
    #[arg(long, hide = true)]
    pub constant_ambient: bool,
    /// Also write the fit's samples as JSON here (for the SciPy reference benchmark)
    #[arg(long, hide = true)]
    pub export_samples: Option<PathBuf>,
}

/// Seconds that the live threads of this process have run on a CPU so far: the sum of the first
/// field of `/proc/self/task/*/schedstat` (Linux; a thread that has ended, like the PNG encoder of
/// `output::render_and_measure`, is no longer counted). `None` where that is not available.
/// Printed next to the wall times because on a shared machine those include time spent waiting
/// for a CPU.
fn cpu_seconds() -> Option<f64> {
    let mut total_ns = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let stat = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        total_ns += stat.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total_ns as f64 * 1e-9)
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let cpu_started = cpu_seconds();
    let dir = BundleDir::open(&args.bundle)?;
    let bundle = Bundle::load(
        &dir,
        "fit-lights",
        &[Signal::Empty, Signal::Depth, Signal::Normal, Signal::Albedo],
        &[Signal::Semantic],
    )?;
    let loaded = started.elapsed().as_secs_f64();
    let cpu_loaded = cpu_seconds();

    let options = FitOptions {
        max_lights: args.max_lights,
        starts: args.starts,
        min_gain: args.min_gain,
        ambient: if args.constant_ambient {
            AmbientModel::Constant
        } else {
            AmbientModel::Sh2
        },
    };
    let fit_started = Instant::now();
    let data = FitData::from_bundle(&bundle, args.samples, args.seed)?;
    if let Some(path) = &args.export_samples {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating {}", parent.display()))?;
        }
        let json = serde_json::to_string(&data.to_json(&options)).context("encoding samples")?;
        output::write_text(path, &json)?;
    }
    let result = lighting::fit(&data, &options);
    let fitted = fit_started.elapsed().as_secs_f64();
    let cpu_fitted = cpu_seconds();

    let render_started = Instant::now();
    let lightings: Vec<&lighting::Lighting> = result.stages.iter().map(|s| &s.lighting).collect();
    let rendered = output::render_and_measure(&bundle, &lightings, Some(result.chosen));
    let metrics = &rendered.metrics;
    let chosen = result.chosen_lighting();
    let rendered_s = render_started.elapsed().as_secs_f64();
    let cpu_rendered = cpu_seconds();

    let write_started = Instant::now();
    let out = args.out.clone().unwrap_or_else(|| args.bundle.clone());
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let stages: Vec<serde_json::Value> = result
        .stages
        .iter()
        .zip(metrics)
        .map(|(s, m)| {
            serde_json::json!({
                "lights": s.lights,
                "seconds": s.seconds,
                "rmse": m.rmse,
                "ssim": m.ssim,
                "evaluations": s.evaluations,
            })
        })
        .collect();
    let chosen_lights = result.stages[result.chosen].lights;
    let skipped = data.skipped;
    let report = serde_json::json!({
        "stages": stages,
        "chosen": chosen_lights,
        "samples": {
            "drawn": args.samples,
            "usable": data.samples.len(),
            "no_geometry": skipped.no_geometry,
            "emitters": skipped.emitters,
            "clipped": skipped.clipped,
        },
    });
    let write = || -> Result<(), lighting::LightingError> {
        output::write_text(
            &out.join(pano::bundle::LIGHTS_FILE),
            &LightsFile::of(chosen).to_ron(),
        )?;
        output::write_images(&out.join("approx.png"), &out.join("approx.exr"), &rendered)?;
        let text = serde_json::to_string_pretty(&report).unwrap_or_default();
        output::write_text(&out.join("fit-report.json"), &(text + "\n"))
    };
    write()?;
    let written = write_started.elapsed().as_secs_f64();
    let cpu_written = cpu_seconds();

    println!(
        "{} samples ({} usable; skipped: {} without geometry, {} windows or lamps, {} clipped), \
         lights started at {} pixels",
        args.samples,
        data.samples.len(),
        skipped.no_geometry,
        skipped.emitters,
        skipped.clipped,
        data.candidate_source
    );
    if let Some(warning) = skipped.warning(data.samples.len()) {
        println!(
            "warning: {warning}; the fit describes those, and the panorama's rmse, which counts \
             every reflecting pixel, clipped ones included, can be far above the sample rmse"
        );
    }
    println!("| lights | seconds | rmse (sRGB) | ssim | evaluations | sample rmse | |");
    println!("|---|---|---|---|---|---|---|");
    for (i, (s, m)) in result.stages.iter().zip(metrics).enumerate() {
        let mark = if i == result.chosen {
            "chosen"
        } else if s.accepted {
            ""
        } else {
            "rejected"
        };
        println!(
            "| {} | {:.4} | {:.4} | {:.4} | {} | {:.4} | {mark} |",
            s.lights, s.seconds, m.rmse, m.ssim, s.evaluations, s.sample_rmse
        );
    }
    println!(
        "chosen: {chosen_lights} light(s); load {loaded:.3} s, fit {fitted:.3} s, render and \
         measure {rendered_s:.3} s, write {written:.3} s, total {:.3} s",
        started.elapsed().as_secs_f64()
    );
    if let (Some(a), Some(b), Some(c), Some(d), Some(e)) = (
        cpu_started,
        cpu_loaded,
        cpu_fitted,
        cpu_rendered,
        cpu_written,
    ) {
        println!(
            "cpu seconds, all threads: load {:.3}, fit {:.3}, render and measure {:.3}, write \
             {:.3}, cpu total {:.3}",
            b - a,
            c - b,
            d - c,
            e - d,
            e - a
        );
    }
    println!("wrote {}", out.display());
    Ok(())
}

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The data set folder to write (one bundle folder per room, plus split.txt)
    #[arg(short, long)]
    output: PathBuf,
    /// How many rooms
    #[arg(long, default_value_t = 1)]
    count: u64,
    /// Seed of the data set: the same seed gives the same bytes
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Panorama size as HEIGHTxWIDTH (width = 2 × height)
    #[arg(long, default_value = "256x512")]
    size: String,
    /// Samples per pixel (anti-aliasing and light noise)
    #[arg(long)]
    spp: Option<u32>,
    /// Indirect bounces (0 = direct light only)
    #[arg(long)]
    bounces: Option<u32>,
    /// Also write rgb.exr and empty.exr: linear, exposed, not tone-mapped
    #[arg(long)]
    hdr: bool,
    /// Write room 0 as one bundle straight into the output folder (no room folders, no split)
    #[arg(long, conflicts_with = "count")]
    bundle: bool,
    /// Write only the rooms of this split among the --count (the same rooms as in the whole set)
    #[arg(long, value_enum, conflicts_with = "bundle")]
    split: Option<SplitArg>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum SplitArg {
    Train,
    Val,
    Test,
}

impl From<SplitArg> for synth::Split {
    fn from(s: SplitArg) -> Self {
        match s {
            SplitArg::Train => synth::Split::Train,
            SplitArg::Val => synth::Split::Val,
            SplitArg::Test => synth::Split::Test,
        }
    }
}

/// `vispi synth -o DIR --count N --seed S [--size HxW]`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let size = synth::Size::parse(&args.size)?;
    let mut options = synth::Options::new(size);
    if let Some(spp) = args.spp {
        options.samples_per_pixel = spp.max(1);
    }
    if let Some(bounces) = args.bounces {
        options.bounces = bounces;
    }
    options.hdr = args.hdr;
    if args.bundle {
        synth::write_single(&args.output, args.seed, &options)
            .with_context(|| format!("writing the bundle {}", args.output.display()))?;
        println!("wrote {} ({size})", args.output.display());
        return Ok(());
    }
    let only = args.split.map(synth::Split::from);
    let rooms = synth::dataset::rooms_of(args.count, args.seed, only).len() as u64;
    let bar = ProgressBar::new(rooms);
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:32} {pos}/{len} rooms  {per_sec}  elapsed {elapsed}  eta {eta}",
        )
        .context("progress bar template")?,
    );
    let start = Instant::now();
    synth::write_dataset(&args.output, args.count, args.seed, only, &options, |_| {
        bar.inc(1)
    })
    .with_context(|| format!("writing the data set into {}", args.output.display()))?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    println!(
        "wrote {} rooms ({size}, {} samples per pixel, {} bounces) into {} in {secs:.1} s ({:.2} s per room)",
        rooms,
        options.samples_per_pixel,
        options.bounces,
        args.output.display(),
        secs / rooms.max(1) as f64,
    );
    Ok(())
}

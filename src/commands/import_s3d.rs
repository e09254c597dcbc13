use std::path::PathBuf;

use pano::s3d::{self, Lighting};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A Structured3D room's panorama/ folder (holding full/ and empty/)
    panorama: PathBuf,
    /// The bundle folder to write (created when missing)
    #[arg(short, long)]
    output: PathBuf,
    /// Which rendering to import as colour
    #[arg(long, value_enum, default_value_t = LightArg::Raw)]
    light: LightArg,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum LightArg {
    Raw,
    Cold,
    Warm,
}

/// `vispi import-s3d PANORAMA -o BUNDLE`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let lighting = match args.light {
        LightArg::Raw => Lighting::Raw,
        LightArg::Cold => Lighting::Cold,
        LightArg::Warm => Lighting::Warm,
    };
    let import = s3d::import(&args.panorama, lighting)?;
    let out = pano::BundleDir::create(&args.output)?;
    import.bundle.save(&out)?;
    if let Some((w, h)) = import.bundle.size() {
        println!("wrote {} ({w}×{h})", out.root().display());
    }
    let signals: Vec<&str> = import
        .bundle
        .signals()
        .iter()
        .map(|s| s.file_name())
        .collect();
    println!("signals  {}", signals.join(", "));
    if let Some(check) = &import.normal_frame {
        if check.samples > 0 {
            println!(
                "normals  stored frame {}: {:.1} % of {} depth-derived normals agree within 25°",
                check.frame,
                100.0 * check.agreement,
                check.samples
            );
        }
        if let Some(n) = check.floor_normal {
            println!(
                "         mean floor normal ({:.3}, {:.3}, {:.3}) (expected +Y)",
                n.x, n.y, n.z
            );
        }
    }
    for note in &import.notes {
        println!("note     {note}");
    }
    Ok(())
}

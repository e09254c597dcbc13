//! Renders one room into a folder: `cargo run --release -p synth --example one -- SEED HxW DIR [SPP]`.
//! A quick way to look at a single room; `vispi synth` is the real interface.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let seed: u64 = args.get(1).map_or(Ok(1), |s| s.parse())?;
    let size = synth::Size::parse(args.get(2).map_or("256x512", String::as_str))?;
    let dir = std::path::PathBuf::from(args.get(3).map_or("/tmp/synth/one", String::as_str));
    let mut options = synth::Options::new(size);
    if let Some(spp) = args.get(4) {
        options.samples_per_pixel = spp.parse()?;
    }
    if let Some(b) = args.get(5) {
        options.bounces = b.parse()?;
    }
    let start = std::time::Instant::now();
    let sample = synth::synthesize(seed, &options);
    let secs = start.elapsed().as_secs_f64();
    sample.save(&dir, false)?;
    println!(
        "seed {seed} {size}: {secs:.2} s, {} objects, {} lights, type {}",
        sample.generated.room.objects.len(),
        sample.truth.lights.len(),
        sample.generated.room_type
    );
    Ok(())
}

//! Times the click selection on a photo and draws what it selected:
//! `cargo run --release -p removal --example select -- PHOTO OUT.png X,Y [X,Y ...]` (the clicks
//! in the photo's pixels; a box as `X0,Y0,X1,Y1`). Prints each seed's time and selected share.

use std::path::Path;
use std::time::Instant;

use removal::select::{Seed, select};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [photo, out, seeds @ ..] = args.as_slice() else {
        return Err("usage: select PHOTO OUT.png X,Y|X0,Y0,X1,Y1 ...".into());
    };
    let photo = pano::image_io::read_rgb8(Path::new(photo))?;
    let mut picture = photo.clone();
    for text in seeds {
        let v: Vec<f32> = text.split(',').map(str::parse).collect::<Result<_, _>>()?;
        let seed = match v.as_slice() {
            [x, y] => Seed::Click { x: *x, y: *y },
            [x0, y0, x1, y1] => Seed::Box {
                min: [*x0, *y0],
                max: [*x1, *y1],
            },
            _ => return Err(format!("{text}: expected X,Y or X0,Y0,X1,Y1").into()),
        };
        let start = Instant::now();
        let got = select(&photo, seed);
        let seconds = start.elapsed().as_secs_f64();
        println!(
            "{text}: {:.3} s, {:.1} % selected",
            seconds,
            100.0 * removal::mask::share(&got)
        );
        let (w, h) = picture.size();
        let (gw, gh) = got.size();
        for y in 0..h {
            for x in 0..w {
                if got.get(x * gw / w, y * gh / h) {
                    let p = picture.get(x, y);
                    picture.set(x, y, [p[0] / 2 + 127, p[1] / 2, p[2] / 2]);
                }
            }
        }
    }
    pano::image_io::write_rgb8_png(Path::new(out), &picture, pano::image_io::Compression::Fast)?;
    Ok(())
}

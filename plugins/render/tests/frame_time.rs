//! Frame time of a staged room at 1280×720 with 50 pieces of furniture, on whatever Vulkan
//! device there is (Mesa's software one here). A measurement, not a check: run it with
//!
//! ```sh
//! cargo test --workspace --test frame_time -- --ignored --nocapture
//! ```
//!
//! (or the built test binary with `--ignored --nocapture`). It prints the median and 90th
//! percentile of 30 frames for shadows with 1024² and 512² cube maps, without shadows, and the
//! empty room, all in one run on one device.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stdout)]

use std::path::{Path, PathBuf};
use std::time::Duration;

use render::View;
use sg_material::SgShadows;

const PIECES: [&str; 8] = [
    "chair",
    "armchair",
    "side-table",
    "plant",
    "floor-lamp",
    "coffee-table",
    "bookshelf",
    "sideboard",
];

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// The demo bedroom with `n` pieces on a 10 × 5 grid over its floor.
fn scene(dir: &Path, n: usize) -> PathBuf {
    let mut furniture = String::new();
    for i in 0..n {
        let (col, row) = ((i % 10) as f32, (i / 10) as f32);
        let (x, z) = (-1.7 + col * 0.7, -0.9 + row * 0.55);
        let asset = repo(&format!(
            "assets/furniture/{}.glb",
            PIECES[i % PIECES.len()]
        ));
        furniture.push_str(&format!(
            "(asset: {asset:?}, translation_m: ({x}, -1.68, {z}), rotation_deg: (0.0, {}, 0.0), scale: (0.6, 0.6, 0.6)),",
            (i * 37) % 360
        ));
    }
    let text = format!(
        "(version: 1, source: {:?}, furniture: [{furniture}], cameras: [(name: \"corner\", position_m: (-1.9, 0.0, 1.4), yaw_deg: -70.0, pitch_deg: -15.0, fov_deg: 75.0)])",
        repo("assets/bundles/demo")
    );
    let path = dir.join(format!("scene-{n}.ron"));
    std::fs::write(&path, text).unwrap();
    path
}

fn summary(label: &str, mut times: Vec<Duration>) {
    times.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let median = ms(times[times.len() / 2]);
    let p90 = ms(times[times.len() * 9 / 10]);
    println!("| {label} | {median:.0} | {p90:.0} | {:.1} |", 1e3 / median);
}

#[test]
#[ignore = "a measurement: run with --ignored --nocapture"]
fn frame_time_at_1280x720_with_50_pieces() {
    let dir = std::env::temp_dir().join(format!("vispi-frame-time-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut app = render::headless_app();
    let adapter = app
        .world()
        .get_resource::<bevy::render::renderer::RenderAdapterInfo>()
        .map(|a| format!("{} ({:?})", a.name, a.device_type))
        .unwrap_or_else(|| "unknown adapter".into());
    println!("device: {adapter}; 1280×720, camera view, 30 frames each");
    println!("| configuration | median ms | p90 ms | fps |");
    println!("|---|---|---|---|");
    let frames =
        |app: &mut bevy::app::App| render::frame_times(app, View::Camera, 1280, 720, 30).unwrap();
    render::open(&mut app, &scene(&dir, 50), Duration::from_secs(120)).unwrap();
    for (label, shadows) in [
        (
            "50 pieces, shadows, 1024² maps",
            SgShadows {
                enabled: true,
                map_size: 1024,
            },
        ),
        (
            "50 pieces, shadows, 512² maps",
            SgShadows {
                enabled: true,
                map_size: 512,
            },
        ),
        (
            "50 pieces, no shadows",
            SgShadows {
                enabled: false,
                map_size: 512,
            },
        ),
    ] {
        app.insert_resource(shadows);
        let times = frames(&mut app);
        summary(label, times);
    }
    app.insert_resource(SgShadows::default());
    render::open(&mut app, &scene(&dir, 0), Duration::from_secs(120)).unwrap();
    summary("empty room, shadows, 1024² maps", frames(&mut app));
    std::fs::remove_dir_all(&dir).unwrap();
}

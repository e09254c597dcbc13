//! Frame time of a staged room at 1280×720 with 50 pieces of furniture, on whatever Vulkan
//! device there is (Mesa's software one here). A measurement, not a check: run it with
//!
//! ```sh
//! cargo test --workspace --test frame_time -- --ignored --nocapture
//! ```
//!
//! (or the built test binary with `--ignored --nocapture`). It prints the median and 90th
//! percentile of 30 frames for shadows with 1024² and 512² cube maps, without shadows, at the
//! fast quality (`SgQuality::FAST`), and the empty room at both qualities, all in one run on
//! one device. `passes` and `terms` below split a frame by render pass and by shading term.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::print_stdout,
    reason = "a test fails by panicking and prints its measurements"
)]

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
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_owned();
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
    // What the editor draws while its view or a piece moves (adaptive quality).
    app.insert_resource(render::SgQuality::FAST);
    summary("50 pieces, fast quality", frames(&mut app));
    app.insert_resource(render::SgQuality::FULL);
    render::open(&mut app, &scene(&dir, 0), Duration::from_secs(120)).unwrap();
    summary("empty room, shadows, 1024² maps", frames(&mut app));
    app.insert_resource(render::SgQuality::FAST);
    summary("empty room, fast quality", frames(&mut app));
}

/// Where a frame's time goes, per render pass, from Bevy's render diagnostics (timestamp
/// queries where the device has them — Mesa's lavapipe does — and the CPU time of recording
/// each pass, the median of 10 frames after the warm-up): 1280×720, the corner camera, the
/// 50-piece room at full quality and the empty room at full and fast quality, one run. A
/// measurement, not a check:
///
/// ```sh
/// cargo test --workspace --test frame_time passes -- --ignored --nocapture
/// ```
#[test]
#[ignore = "a measurement: run with --ignored --nocapture"]
fn frame_passes_at_1280x720() {
    use bevy::diagnostic::DiagnosticsStore;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_owned();
    let mut app = render::headless_app_with(|app| {
        app.add_plugins(bevy::render::diagnostic::RenderDiagnosticsPlugin);
    });
    for (n, quality) in [
        (50, render::SgQuality::FULL),
        (0, render::SgQuality::FULL),
        (0, render::SgQuality::FAST),
    ] {
        let label = format!(
            "{n} pieces, {} quality",
            if quality.shadows { "full" } else { "fast" }
        );
        app.insert_resource(quality);
        render::open(&mut app, &scene(&dir, n), Duration::from_secs(120)).unwrap();
        // A pass the previous configuration ran and this one does not must not be counted.
        let mut store = app.world_mut().resource_mut::<DiagnosticsStore>();
        store.iter_mut().for_each(|d| d.clear_history());
        let times = render::frame_times(&mut app, View::Camera, 1280, 720, 10).unwrap();
        summary(&format!("{label}: whole frame"), times);
        let store = app.world().resource::<DiagnosticsStore>();
        // The measured frames' median (the history also holds the warm-up's).
        let median = |d: &bevy::diagnostic::Diagnostic| {
            let all: Vec<f64> = d.values().copied().collect();
            let mut last = all[all.len().saturating_sub(10)..].to_vec();
            last.sort_by(f64::total_cmp);
            last.get(last.len() / 2).copied()
        };
        let mut rows: Vec<(String, f64)> = store
            .iter()
            .filter(|d| d.path().as_str().starts_with("render/"))
            .filter_map(|d| Some((d.path().as_str().to_owned(), median(d)?)))
            .collect();
        rows.sort_by(|a, b| b.1.total_cmp(&a.1));
        for (path, ms) in rows {
            if path.ends_with("elapsed_gpu") || path.ends_with("elapsed_cpu") {
                println!("| {label}: {path} | {ms:.1} ms |");
            }
        }
    }
}

/// What each shading term costs: the 50-piece room at 1280×720 (corner camera, 10 frames after
/// the warm-up, one run) with terms switched off on every material — the furniture's specular
/// (its GGX lobes and the photograph's reflection), the room's differential shadows and contact
/// shadows (the photo then shows as it is), and both. A measurement, not a check:
///
/// ```sh
/// cargo test --workspace --test frame_time terms -- --ignored --nocapture
/// ```
#[test]
#[ignore = "a measurement: run with --ignored --nocapture"]
fn frame_terms_at_1280x720() {
    use sg_material::SgMaterial;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_owned();
    let mut app = render::headless_app();
    render::open(&mut app, &scene(&dir, 50), Duration::from_secs(120)).unwrap();
    println!("| 50 pieces | median ms | p90 ms | fps |");
    println!("|---|---|---|---|");
    // (furniture specular, room shadows, furniture shadows)
    for (label, specular, room_shadows, piece_shadows) in [
        ("everything", true, true, true),
        ("no furniture specular or reflections", false, true, true),
        ("no room shadows (the photo as it is)", true, false, true),
        ("no furniture shadows", true, true, false),
        ("no specular, no shadows", false, false, false),
        ("everything again", true, true, true),
    ] {
        let mut materials = app
            .world_mut()
            .resource_mut::<bevy::asset::Assets<SgMaterial>>();
        for (_, m) in materials.iter_mut() {
            if m.unlit {
                m.shadows = room_shadows;
            } else {
                m.shadows = piece_shadows;
                m.specular = specular;
            }
        }
        let times = render::frame_times(&mut app, View::Camera, 1280, 720, 10).unwrap();
        summary(label, times);
    }
}

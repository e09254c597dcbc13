//! `vispi edit` in a real window: Xvfb (an X server without a screen) and Mesa's software
//! Vulkan, both installed by `.ci/setup`. The demo scene opens, a chair is placed (the command a
//! click in the asset browser sends), a screenshot is taken and checked.

#![allow(clippy::unwrap_used, clippy::expect_used)] // a test fails by panicking

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{Scratch, assert_bad_input, vispi};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Runs `vispi edit ARGS` under `xvfb-run` at 1280×720; the exit code and stderr.
fn edit_in_window(args: &[&str]) -> (i32, String) {
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x720x24"])
        .arg(env!("CARGO_BIN_EXE_vispi"))
        .arg("edit")
        .args(args)
        .output()
        .expect("xvfb-run runs (installed by .ci/setup)");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !stderr.contains("panicked"),
        "the editor panicked: {stderr}"
    );
    (out.status.code().unwrap_or(-1), stderr)
}

#[test]
fn the_editor_opens_the_demo_places_a_chair_and_shows_it() {
    let dir = Scratch::new("edit-window");
    let scene = dir.path("scene.ron");
    std::fs::write(
        &scene,
        format!(
            "(version: 1, source: {:?}, furniture: [(asset: {:?}, translation_m: (1.2, -1.68, -0.8))])",
            repo("assets/bundles/demo"),
            repo("assets/furniture/sofa.glb")
        ),
    )
    .unwrap();
    let chair = repo("assets/furniture/chair.glb");
    let (plain, placed) = (dir.path("plain.png"), dir.path("placed.png"));
    let common = ["--view", "top", "--frames", "6", "--size", "1280x720"];
    let args: Vec<&str> = [scene.as_str(), "--screenshot", plain.as_str()]
        .into_iter()
        .chain(common)
        .collect();
    let (code, err) = edit_in_window(&args);
    assert_eq!(code, 0, "{err}");
    let args: Vec<&str> = [
        scene.as_str(),
        "--screenshot",
        placed.as_str(),
        "--place",
        chair.to_str().unwrap(),
    ]
    .into_iter()
    .chain(common)
    .collect();
    let (code, err) = edit_in_window(&args);
    assert_eq!(code, 0, "{err}");
    let (a, b) = (
        image::open(&plain).unwrap().to_rgb8(),
        image::open(&placed).unwrap().to_rgb8(),
    );
    assert_eq!(a.dimensions(), (1280, 720));
    assert_eq!(b.dimensions(), (1280, 720));

    // The 3D view sits between the panels (x 380..990, y 30..690 at this size): the photograph's
    // floor seen from above, not a blank clear colour.
    let view = |img: &image::RgbImage| {
        let mut values = Vec::new();
        for y in (30..690).step_by(4) {
            for x in (380..990).step_by(4) {
                values.push(f64::from(img.get_pixel(x, y)[1]));
            }
        }
        values
    };
    let (va, vb) = (view(&a), view(&b));
    let mean = va.iter().sum::<f64>() / va.len() as f64;
    let sd = (va.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / va.len() as f64).sqrt();
    assert!(
        sd > 8.0,
        "the 3D view is flat (mean {mean:.1}, sd {sd:.1}): nothing drawn"
    );
    let clear = a.get_pixel(640, 360).0;
    assert_ne!(
        clear,
        [43, 44, 47],
        "Bevy's default clear colour covers the view"
    );
    // The panels are egui's dark grey.
    assert_eq!(a.get_pixel(100, 650).0, [27, 27, 27]);
    // The placed chair (and its gizmo, since a placed piece is selected) changes the view.
    let changed = va
        .iter()
        .zip(&vb)
        .filter(|(x, y)| (*x - *y).abs() > 24.0)
        .count();
    let share = changed as f64 / va.len() as f64;
    assert!(
        share > 0.002,
        "the chair changed only {:.3} % of the view",
        share * 100.0
    );
    assert!(
        share < 0.2,
        "placing a chair changed {:.1} % of the view",
        share * 100.0
    );
}

#[test]
fn bad_paths_are_refused_before_a_window_opens() {
    let run = vispi(&["edit", "/no/such/scene.ron"]);
    assert_bad_input(&run, &["/no/such/scene.ron", "no such file"]);
    let dir = Scratch::new("edit-bad");
    let scene = dir.path("bad.ron");
    std::fs::write(&scene, "(version: 1, source: \"x\"").unwrap();
    let run = vispi(&["edit", &scene, "--screenshot", &dir.path("shot.jpg")]);
    assert_bad_input(&run, &["shot.jpg", "expected a .png"]);
}

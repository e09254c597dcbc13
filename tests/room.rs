//! End-to-end runs of `vispi room`: the files it writes (a glTF binary read back with the `gltf`
//! crate, the layout, the report's schema) and the exit code and message for bad input.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

mod common;

use std::path::Path;

use common::{Scratch, assert_bad_input, vispi};
use pano::fixtures::BoxRoom;
use pano::{BundleDir, Signal};

fn box_bundle(dir: &Path, width: u32) -> BoxRoom {
    let room = BoxRoom::default();
    room.render(width)
        .save(&BundleDir::open(dir).unwrap())
        .unwrap();
    room
}

#[test]
fn builds_a_box_room_and_writes_every_file() {
    let dir = Scratch::new("room-box");
    let room = box_bundle(&dir, 256);
    let out = dir.join("out");
    let run = vispi(&["room", &dir.path(""), "-o", out.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    assert!(run.stdout.contains("4 walls (Manhattan)"), "{}", run.stdout);

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("room-report.json")).unwrap())
            .unwrap();
    let floor_y = report["floor_y"].as_f64().unwrap();
    let ceiling_y = report["ceiling_y"].as_f64().unwrap();
    assert!((floor_y - room.min.y).abs() < 0.01 && (ceiling_y - room.max.y).abs() < 0.01);
    let walls = report["walls"].as_array().unwrap();
    assert_eq!(walls.len(), 4, "{report}");
    for corner in walls {
        let [x, z] = [corner[0].as_f64().unwrap(), corner[1].as_f64().unwrap()];
        let on_x = (x - room.min.x).abs() < 0.02 || (x - room.max.x).abs() < 0.02;
        let on_z = (z - room.min.z).abs() < 0.02 || (z - room.max.z).abs() < 0.02;
        assert!(on_x && on_z, "corner ({x}, {z}) is not a corner of the box");
    }
    let triangles = report["triangles"].as_u64().unwrap() as usize;
    for key in ["depth_error_m", "seconds"] {
        let v = report[key].as_f64().unwrap();
        assert!(v.is_finite() && v >= 0.0, "{key} = {v}");
    }

    // The glTF binary reads back: one mesh with the reported triangles, an embedded texture of
    // the panorama's size, an unlit material.
    let (document, buffers, images) = gltf::import(out.join("room.glb")).unwrap();
    let primitive = document
        .meshes()
        .next()
        .unwrap()
        .primitives()
        .next()
        .unwrap();
    let reader = primitive.reader(|b| Some(&buffers[b.index()]));
    // The box's planes: two triangles a wall, the floor and the ceiling in four each (around
    // the point below and above the camera); the file refines them for linear UVs.
    assert_eq!(report["geometry"]["used"], "planar", "{report}");
    assert_eq!(triangles, 16, "{report}");
    let gltf_triangles = report["gltf_triangles"].as_u64().unwrap() as usize;
    assert_eq!(
        reader.read_indices().unwrap().into_u32().count(),
        3 * gltf_triangles
    );
    assert!(reader.read_tex_coords(0).is_some() && reader.read_normals().is_some());
    assert_eq!((images[0].width, images[0].height), (256, 128));
    assert!(primitive.material().unlit());

    let layout = std::fs::read_to_string(out.join("layout.ron")).unwrap();
    assert!(
        layout.contains("floor_y") && layout.contains("walls"),
        "{layout}"
    );
}

#[test]
fn camera_height_rescales_the_room() {
    let dir = Scratch::new("room-height");
    let room = box_bundle(&dir, 128);
    let run = vispi(&["room", &dir.path(""), "--camera-height", "1.6", "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let report: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let scale = 1.6 / -room.min.y;
    assert!(
        (report["floor_y"].as_f64().unwrap() + 1.6).abs() < 0.01,
        "{report}"
    );
    assert!((report["ceiling_y"].as_f64().unwrap() - room.max.y * scale).abs() < 0.02);
    assert!(
        Path::new(&dir.path("room.glb")).is_file(),
        "OUT defaults to the bundle"
    );
}

#[test]
fn triangle_budget_is_respected_or_refused() {
    let dir = Scratch::new("room-budget");
    box_bundle(&dir, 128);
    let run = vispi(&[
        "room",
        &dir.path(""),
        "--geometry",
        "depth",
        "--max-triangles",
        "3000",
        "--json",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let report: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert!(report["triangles"].as_u64().unwrap() <= 3000, "{report}");
    let run = vispi(&[
        "room",
        &dir.path(""),
        "--geometry",
        "depth",
        "--max-triangles",
        "10",
    ]);
    assert_bad_input(&run, &["triangles"]);
    let run = vispi(&["room", &dir.path(""), "--max-triangles", "0"]);
    assert_bad_input(&run, &["--max-triangles 0"]);
}

#[test]
fn bad_inputs_are_clear_errors() {
    let dir = Scratch::new("room-bad");
    box_bundle(&dir, 64);
    let bundle = BundleDir::open(&*dir).unwrap();
    for signal in [Signal::Semantic, Signal::Depth] {
        let moved = dir.join("moved");
        let path = bundle.path(signal);
        std::fs::rename(&path, &moved).unwrap();
        let run = vispi(&["room", &dir.path("")]);
        assert_bad_input(&run, &[signal.file_name(), "room"]);
        std::fs::rename(&moved, &path).unwrap();
    }
    // Without empty.png the photo is the texture; without either there is none.
    std::fs::rename(bundle.path(Signal::Empty), dir.join("moved-empty")).unwrap();
    std::fs::rename(bundle.path(Signal::Rgb), dir.join("moved-rgb")).unwrap();
    let run = vispi(&["room", &dir.path(""), "-o", &dir.path("no-texture")]);
    assert_bad_input(&run, &["empty.png", "room"]);
    std::fs::rename(dir.join("moved-rgb"), bundle.path(Signal::Rgb)).unwrap();
    let run = vispi(&["room", &dir.path(""), "-o", &dir.path("photo-texture")]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    assert!(
        run.stdout.contains("textured with the photo"),
        "{}",
        run.stdout
    );
    std::fs::rename(dir.join("moved-empty"), bundle.path(Signal::Empty)).unwrap();
    for height in ["0", "-1", "nan", "20"] {
        let run = vispi(&["room", &dir.path(""), "--camera-height", height]);
        assert_bad_input(&run, &["--camera-height"]);
    }
    assert!(
        !Path::new(&dir.path("room.glb")).exists(),
        "nothing written by failed runs"
    );
    let run = vispi(&["room", &dir.path("nothing-here")]);
    assert_eq!(run.code, 2, "{}", run.stderr);
}

/// `--layout`: by default (auto) the fit, when the photo's lines do not back the lines' layout
/// (here 1 m too wide), with both scored in the report; the lines' layout
/// (`geometric-layout.ron`) when asked, scaled to the depth's floor.
#[test]
fn layout_choice_between_the_fit_and_the_lines() {
    let dir = Scratch::new("room-layout-choice");
    let room = box_bundle(&dir, 128);
    let floor = room.min.y as f32;
    // The lines' room: 1 m wider on +X, its floor at 1.6 m (it will be scaled to the depth's).
    let s = -1.6 / floor;
    let (min, max) = (room.min.as_vec3() * s, room.max.as_vec3() * s);
    let lines = ::room::Layout::rect(
        pano::glam::Vec2::new(min.x, min.z),
        pano::glam::Vec2::new(max.x + s, max.z),
        -1.6,
        max.y,
    );
    std::fs::write(
        dir.join("geometric-layout.ron"),
        ::room::build::layout_ron(&lines).unwrap(),
    )
    .unwrap();
    let x_max = |run: &common::Run, out: &str| {
        assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
        let report: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(out).join("room-report.json")).unwrap(),
        )
        .unwrap();
        report["walls"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c[0].as_f64().unwrap())
            .fold(f64::MIN, f64::max)
    };
    let auto = vispi(&["room", &dir.path(""), "-o", &dir.path("auto")]);
    let auto_x = x_max(&auto, "auto");
    assert!((auto_x - room.max.x).abs() < 0.02, "{auto_x}");
    assert!(
        auto.stdout.contains("layout from the depth's fit"),
        "{}",
        auto.stdout
    );
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("auto").join("room-report.json")).unwrap(),
    )
    .unwrap();
    let choice = &report["layout_choice"];
    assert_eq!(choice["take_lines"], false, "{choice}");
    assert!(choice["fit"]["depth"].as_f64().unwrap() > 0.9, "{choice}");
    assert!(
        choice["lines"]["depth"].as_f64().unwrap() < choice["fit"]["depth"].as_f64().unwrap(),
        "{choice}"
    );
    let fit = vispi(&[
        "room",
        &dir.path(""),
        "--layout",
        "fit",
        "-o",
        &dir.path("fit"),
    ]);
    assert!((x_max(&fit, "fit") - room.max.x).abs() < 0.02);
    let run = vispi(&[
        "room",
        &dir.path(""),
        "--layout",
        "geometric",
        "-o",
        &dir.path("geo"),
    ]);
    assert!(
        run.stdout.contains("from the photo's lines"),
        "{}",
        run.stdout
    );
    assert!((x_max(&run, "geo") - (room.max.x + 1.0)).abs() < 0.02);
}

/// `--geometry`: the box room is drawn as its planes (auto and planar) or its depth mesh with a
/// backing behind it (depth); a layout that cannot be planes gets the depth mesh, with why.
#[test]
fn geometry_choice_and_bad_layouts() {
    let dir = Scratch::new("room-geometry");
    box_bundle(&dir, 128);
    let root = dir.path("");
    let report = |args: &[&str]| -> serde_json::Value {
        let mut all = vec!["room", &root, "--json"];
        all.extend_from_slice(args);
        let run = vispi(&all);
        assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
        serde_json::from_str(&std::fs::read_to_string(dir.join("room-report.json")).unwrap())
            .unwrap()
    };
    for (args, used, asked) in [
        (&[][..], "planar", "auto"),
        (&["--geometry", "planar"][..], "planar", "planar"),
        (&["--geometry", "depth"][..], "depth", "depth"),
    ] {
        let r = report(args);
        assert_eq!(r["geometry"]["used"], used, "{args:?}: {r}");
        assert_eq!(r["geometry"]["asked"], asked, "{args:?}: {r}");
        let triangles = r["triangles"].as_u64().unwrap();
        if used == "planar" {
            assert_eq!(triangles, 16);
        } else {
            assert!(triangles > 100, "{triangles}");
        }
    }
    // A layout from the lines that crosses itself, one of zero height and one with a NaN corner.
    let good = ::room::Layout::rect(
        pano::glam::Vec2::new(-1.0, -1.0),
        pano::glam::Vec2::new(1.0, 1.0),
        -1.6,
        1.0,
    );
    let mut crossing = good.clone();
    crossing.walls.swap(1, 2);
    let flat = ::room::Layout {
        ceiling_y: -1.6,
        ..good.clone()
    };
    let mut nan = good.clone();
    nan.walls[0].x = f32::NAN;
    for (bad, why) in [(crossing, "cross"), (flat, "ceiling"), (nan, "corner 0")] {
        let text = ::room::build::layout_ron(&bad).unwrap();
        std::fs::write(dir.join("geometric-layout.ron"), text).unwrap();
        let r = report(&["--layout", "geometric", "--geometry", "planar"]);
        assert_eq!(r["geometry"]["used"], "depth", "{r}");
        let reason = r["geometry"]["reason"].as_str().unwrap();
        assert!(
            reason.contains(why) && reason.contains("planar asked"),
            "{reason}"
        );
    }
}

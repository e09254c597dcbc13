//! Stages bundles as a user would and measures what the renders show (issue 21): five catalogue
//! pieces placed on each room's floor, a 360° panorama of the empty and of the staged room from
//! the capture point, and eight panoramas from points 0.5–1 m off it.
//!
//! For each bundle it prints the room's geometry (planes or depth mesh) and triangles, the share
//! of the staged panorama's pixels that are pure black (all three sRGB codes 0) where the empty
//! one is not, and the pixels of the off-centre panoramas where no surface was drawn (the void
//! behind the room, shown in a colour no render makes); it writes the pictures to `--out`.
//!
//! ```sh
//! cargo run --release -p render --example staging -- BUNDLE... [--width 1024] [--out DIR] \
//!     [--geometry auto|planar|depth]
//! ```
#![allow(clippy::print_stdout, reason = "a benchmark prints its table")]

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use bevy::prelude::*;
use pano::Plane;
use render::View;
use room_bevy::{RoomGeometry, RoomLayout};
use scene::{Piece, SceneFile};

/// The pieces, by catalogue file, in the order they are placed around the camera.
const PIECES: [&str; 5] = ["sofa", "rug", "armchair", "coffee-table", "bookshelf"];
/// What an off-centre panorama shows where nothing is drawn: no room's colour.
const VOID: Color = Color::linear_rgb(1.0, 0.0, 1.0);

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("staging: {e}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), String> {
    let mut bundles = Vec::new();
    let mut width = 1024u32;
    let mut out = PathBuf::from("target/staging");
    let mut geometry = room::Geometry::Auto;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--width" => width = value()?.parse().map_err(|e| format!("--width: {e}"))?,
            "--out" => out = PathBuf::from(value()?),
            "--geometry" => {
                geometry = match value()?.as_str() {
                    "auto" => room::Geometry::Auto,
                    "planar" => room::Geometry::Planar,
                    "depth" => room::Geometry::Depth,
                    other => return Err(format!("--geometry {other}: auto, planar or depth")),
                }
            }
            _ => bundles.push(PathBuf::from(arg)),
        }
    }
    if bundles.is_empty() {
        return Err("give one or more bundle folders".into());
    }
    let catalogue = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/furniture");
    let catalogue = catalogue
        .canonicalize()
        .map_err(|e| format!("{}: {e}", catalogue.display()))?;
    let mut app = render::headless_app();
    println!(
        "| bundle | geometry | triangles | black where lit (staged, centre) | void pixels off centre (8 views) | empty / staged pano s |"
    );
    println!("|---|---|---:|---:|---|---:|");
    for bundle in bundles {
        let bundle = bundle
            .canonicalize()
            .map_err(|e| format!("{}: {e}", bundle.display()))?;
        let name = bundle
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "bundle".into());
        let dir = out.join(&name);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut file = SceneFile::new(&bundle);
        file.geometry = geometry;
        let empty_scene = dir.join("empty.ron");
        write(&empty_scene, &file.to_ron())?;
        render::open(&mut app, &empty_scene, Duration::from_secs(300))
            .map_err(|e| e.to_string())?;
        let layout = first::<RoomLayout>(&mut app)
            .map(|l| l.0)
            .ok_or("no room layout")?;
        let started = Instant::now();
        let empty =
            render::render(&mut app, View::Pano, width, width / 2).map_err(|e| e.to_string())?;
        let empty_secs = started.elapsed().as_secs_f64();
        file.furniture = place(&layout, &catalogue)?;
        let staged_scene = dir.join("staged.ron");
        write(&staged_scene, &file.to_ron())?;
        render::open(&mut app, &staged_scene, Duration::from_secs(300))
            .map_err(|e| e.to_string())?;
        let started = Instant::now();
        let staged =
            render::render(&mut app, View::Pano, width, width / 2).map_err(|e| e.to_string())?;
        let staged_secs = started.elapsed().as_secs_f64();
        let (empty8, staged8) = (render::srgb8(&empty), render::srgb8(&staged));
        let lit = empty8.data().iter().filter(|c| **c != [0; 3]).count();
        let black = empty8
            .data()
            .iter()
            .zip(staged8.data())
            .filter(|(e, s)| **e != [0; 3] && **s == [0; 3])
            .count();
        save(&dir.join("empty.png"), &empty8)?;
        save(&dir.join("staged.png"), &staged8)?;
        let mut voids = Vec::new();
        for (k, centre) in off_centre(&layout).into_iter().enumerate() {
            let view = render::render_pano_from(&mut app, centre, width / 2, VOID)
                .map_err(|e| e.to_string())?;
            let void = view
                .data()
                .iter()
                .filter(|c| (**c - Vec3::new(1.0, 0.0, 1.0)).abs().max_element() < 1e-3)
                .count();
            voids.push(void);
            if k < 2 {
                save(
                    &dir.join(format!("off-centre-{k}.png")),
                    &render::srgb8(&view),
                )?;
            }
        }
        let geometry = first::<RoomGeometry>(&mut app)
            .map(|g| g.0.used.label())
            .unwrap_or("?");
        let triangles = room_triangles(&mut app);
        println!(
            "| {name} | {geometry} | {triangles} | {black} of {lit} ({:.3} %) | {} | {empty_secs:.2} / {staged_secs:.2} |",
            100.0 * black as f64 / lit.max(1) as f64,
            voids
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", "),
        );
    }
    Ok(())
}

/// The pieces on the floor around the camera, each turned to face it, pulled in from the walls
/// by its footprint's radius.
fn place(layout: &room::Layout, catalogue: &Path) -> Result<Vec<Piece>, String> {
    PIECES
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let asset = catalogue.join(format!("{name}.glb"));
            let model =
                furniture::Model::load(&asset).map_err(|e| format!("{}: {e}", asset.display()))?;
            let (lo, hi) = model.bounds();
            let radius = Vec2::new(hi.x - lo.x, hi.z - lo.z).length() / 2.0;
            let angle = (20.0 + 72.0 * i as f32).to_radians();
            let dir = Vec3::new(angle.sin(), 0.0, -angle.cos());
            let wall = room::planar::cast(layout, dir.as_dvec3()).map_or(3.0, |(t, _, _)| t as f32);
            let distance = (wall - radius - 0.1).clamp(0.3, 1.8);
            let at = dir * distance;
            Ok(Piece {
                asset,
                name: None,
                translation_m: [at.x, layout.floor_y, at.z],
                rotation_deg: [0.0, (-at.x).atan2(-at.z).to_degrees(), 0.0],
                scale: [1.0; 3],
                material: None,
            })
        })
        .collect()
}

/// Eight points at the camera's height, 0.5 and 1 m off the capture point in turn, in eight
/// directions; pulled in to stay 0.3 m inside the walls.
fn off_centre(layout: &room::Layout) -> Vec<Vec3> {
    (0..8)
        .map(|k| {
            let angle = (k as f32 * 45.0).to_radians();
            let dir = Vec3::new(angle.sin(), 0.0, -angle.cos());
            let wall = room::planar::cast(layout, dir.as_dvec3()).map_or(1.0, |(t, _, _)| t as f32);
            let r: f32 = if k % 2 == 0 { 0.5 } else { 1.0 };
            dir * r.min(wall - 0.3).max(0.0)
        })
        .collect()
}

fn first<C: Component + Clone>(app: &mut App) -> Option<C> {
    let world = app.world_mut();
    let mut q = world.query::<&C>();
    q.iter(world).next().cloned()
}

fn room_triangles(app: &mut App) -> usize {
    let world = app.world_mut();
    let mut q = world.query_filtered::<&Mesh3d, With<room_bevy::RoomEntity>>();
    let Some(handle) = q.iter(world).next().map(|m| m.0.clone()) else {
        return 0;
    };
    world
        .resource::<Assets<Mesh>>()
        .get(&handle)
        .and_then(|m| m.indices().map(|i| i.len() / 3))
        .unwrap_or(0)
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

fn save(path: &Path, image: &Plane<[u8; 3]>) -> Result<(), String> {
    pano::image_io::write_rgb8_png(path, image, pano::image_io::Compression::Fast)
        .map_err(|e| e.to_string())
}

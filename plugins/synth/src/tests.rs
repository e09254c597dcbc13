//! The signals the renderer writes, checked against what the geometry and the lighting say
//! they must be.

#![allow(
    clippy::unwrap_used,
    reason = "tests: a panic is how a failed check reports"
)]

use glam::{DVec3, Vec3, Vec3A};
use pano::{Equirect, nyu40};

use crate::render::{RenderConfig, Rendering, irradiance_at, polygon_form_factor, render};
use crate::room::{
    Axis, FloorPlan, Light, Object, ObjectKind, Opening, OpeningKind, Part, Room, Sun,
};
use crate::shape::{Aabb, Shape};
use crate::texture::{MAX_ALBEDO, Material};

const MIN: DVec3 = DVec3::new(-2.0, -1.5, -2.5);
const MAX: DVec3 = DVec3::new(3.0, 1.2, 1.5);
const WINDOW_X: (f32, f32) = (-0.8, 0.9);
const WINDOW_Y: (f32, f32) = (-0.6, 0.8);
const DOOR_Z: (f32, f32) = (-0.6, 0.3);
const DOOR_TOP: f32 = 0.5;

fn flat(v: f32) -> Material {
    Material::flat(Vec3::splat(v))
}

/// An analytic box room around the camera: a window on the −Z wall, a door on the +X wall.
fn box_room() -> Room {
    let mut room = Room::new(
        FloorPlan::rect(MIN.x as f32, MAX.x as f32, MIN.z as f32, MAX.z as f32),
        MIN.y as f32,
        MAX.y as f32,
        flat(0.6),
        flat(0.4),
        flat(0.8),
    );
    let wall_at = |axis: Axis, pos: f64| {
        room.walls
            .iter()
            .position(|w| w.axis == axis && w.pos == pos as f32)
            .unwrap()
    };
    let (window_wall, door_wall) = (wall_at(Axis::Z, MIN.z), wall_at(Axis::X, MAX.x));
    room.openings.push(Opening {
        kind: OpeningKind::Window,
        wall: window_wall,
        lo: WINDOW_X.0,
        hi: WINDOW_X.1,
        bottom_y: WINDOW_Y.0,
        top_y: WINDOW_Y.1,
        material: flat(0.85),
        radiance: Vec3::new(2.0, 2.2, 2.5),
    });
    room.openings.push(Opening {
        kind: OpeningKind::Door,
        wall: door_wall,
        lo: DOOR_Z.0,
        hi: DOOR_Z.1,
        bottom_y: MIN.y as f32,
        top_y: DOOR_TOP,
        material: flat(0.3),
        radiance: Vec3::ZERO,
    });
    room
}

/// The box room with a cabinet of clutter standing on the floor.
fn cluttered_box_room() -> Room {
    let mut room = box_room();
    room.objects.extend(Object::new(
        ObjectKind::Cabinet,
        vec![Part {
            shape: Shape::Cuboid(Aabb::new(
                Vec3::new(-1.9, -1.5, 0.2),
                Vec3::new(-1.0, -0.7, 1.4),
            )),
            material: flat(0.5),
            label: 3,
            emission: Vec3::ZERO,
            casts_shadow: true,
        }],
    ));
    room.lights.push(Light::Point {
        position: Vec3::new(0.3, 1.0, -0.4),
        intensity: Vec3::splat(3.0),
    });
    room
}

fn exact_config(width: u32) -> RenderConfig {
    RenderConfig {
        width,
        height: width / 2,
        samples_per_pixel: 1,
        bounces: 0,
        seed: 1,
        exposure: Some(1.0),
        indirect_clamp: Some(f32::INFINITY),
    }
}

/// Distance to the far side of the box along a unit `dir` from the origin, and the face's axis
/// and side.
fn analytic_exit(dir: DVec3) -> (f64, usize, bool) {
    let mut best = (f64::INFINITY, 0, false);
    for axis in 0..3 {
        let d = dir[axis];
        if d == 0.0 {
            continue;
        }
        let (plane, positive) = if d > 0.0 {
            (MAX[axis], true)
        } else {
            (MIN[axis], false)
        };
        let t = plane / d;
        if t < best.0 {
            best = (t, axis, positive);
        }
    }
    best
}

#[test]
fn depth_of_a_box_room_is_the_analytic_distance_at_every_pixel() {
    let rendering = render(&box_room(), &exact_config(128));
    let eq = Equirect::new(128, 64).unwrap();
    for y in 0..64 {
        for x in 0..128 {
            let (t, _, _) = analytic_exit(eq.dir_from_pixel_f64(x, y));
            let depth = f64::from(rendering.empty.depth_m.get(x, y));
            // f32 arithmetic on coordinates of a few metres: a few ulps of relative error.
            assert!((depth - t).abs() <= 2e-6 * t, "({x}, {y}): {depth} vs {t}");
            assert_eq!(
                rendering.full.depth_m.get(x, y),
                rendering.empty.depth_m.get(x, y)
            );
        }
    }
}

#[test]
fn semantic_labels_are_where_the_geometry_puts_them() {
    let rendering = render(&box_room(), &exact_config(256));
    let eq = Equirect::new(256, 128).unwrap();
    let mut seen = [0usize; 41];
    let mut checked = 0;
    for y in 0..128 {
        for x in 0..256 {
            let dir = eq.dir_from_pixel_f64(x, y);
            let (t, axis, positive) = analytic_exit(dir);
            let p = dir * t;
            // Pixels within 1 mm of an opening's edge may go either way in f32: skip them.
            let near = |v: f64, (a, b): (f32, f32)| {
                (v - f64::from(a)).abs() < 1e-3 || (v - f64::from(b)).abs() < 1e-3
            };
            let inside = |v: f64, (a, b): (f32, f32)| v > f64::from(a) && v < f64::from(b);
            let expected = match (axis, positive) {
                (1, false) => nyu40::FLOOR,
                (1, true) => nyu40::CEILING,
                (2, false) => {
                    if near(p.x, WINDOW_X) || near(p.y, WINDOW_Y) {
                        continue;
                    }
                    if inside(p.x, WINDOW_X) && inside(p.y, WINDOW_Y) {
                        nyu40::WINDOW
                    } else {
                        nyu40::WALL
                    }
                }
                (0, true) => {
                    if near(p.z, DOOR_Z) || (p.y - f64::from(DOOR_TOP)).abs() < 1e-3 {
                        continue;
                    }
                    if inside(p.z, DOOR_Z) && p.y < f64::from(DOOR_TOP) {
                        nyu40::DOOR
                    } else {
                        nyu40::WALL
                    }
                }
                _ => nyu40::WALL,
            };
            // Rays that end within 1 mm of a room edge: also either way.
            let edge = (0..3).any(|a| {
                a != axis && ((p[a] - MIN[a]).abs() < 1e-3 || (p[a] - MAX[a]).abs() < 1e-3)
            });
            if edge {
                continue;
            }
            let label = rendering.empty.semantic.get(x, y);
            assert_eq!(label, expected, "({x}, {y}) at {p}");
            seen[usize::from(label)] += 1;
            checked += 1;
        }
    }
    assert!(checked > 256 * 128 * 9 / 10, "{checked}");
    for label in [
        nyu40::WALL,
        nyu40::FLOOR,
        nyu40::CEILING,
        nyu40::WINDOW,
        nyu40::DOOR,
    ] {
        assert!(seen[usize::from(label)] > 50, "label {label}: {seen:?}");
    }
}

#[test]
fn normals_are_unit_and_face_the_camera() {
    let eq = Equirect::new(128, 64).unwrap();
    let check = |rendering: &Rendering| {
        for signals in [&rendering.full, &rendering.empty] {
            for y in 0..64 {
                for x in 0..128 {
                    let n = signals.normal.get(x, y);
                    assert!((n.length() - 1.0).abs() < 1e-5, "({x}, {y}): {n}");
                    let dir = eq.dir_from_pixel(x, y);
                    assert!(
                        n.dot(dir) < 0.0,
                        "({x}, {y}): {n} faces away from the camera, label {}",
                        signals.semantic.get(x, y)
                    );
                }
            }
        }
    };
    check(&render(&cluttered_box_room(), &exact_config(128)));
    for seed in [1, 2, 3, 4] {
        let g = crate::generate(seed);
        check(&render(&g.room, &exact_config(128)));
    }
}

#[test]
fn point_light_irradiance_on_the_floor_matches_the_inverse_square_law() {
    let mut room = box_room();
    room.openings.clear();
    let light = Vec3::new(0.3, 1.0, -0.4);
    let intensity = 3.0f32;
    room.lights.push(Light::Point {
        position: light,
        intensity: Vec3::splat(intensity),
    });
    // Direct query at chosen floor points.
    for (x, z) in [(0.0f32, 0.0f32), (2.5, 1.0), (-1.9, -2.4), (0.3, -0.4)] {
        let p = Vec3::new(x, MIN.y as f32, z);
        let e = irradiance_at(&room, p, Vec3::Y, true);
        let to = light - p;
        let expected = intensity * to.y / to.length().powi(3);
        assert!(
            (e.x - expected).abs() <= 1e-4 * expected,
            "{p}: {e} vs {expected}"
        );
    }
    // Through the renderer: with one centre sample and no bounce, shading is E/π exactly.
    let rendering = render(&room, &exact_config(128));
    let eq = Equirect::new(128, 64).unwrap();
    let mut floor_pixels = 0;
    for y in 40..64 {
        for x in 0..128 {
            if rendering.empty.semantic.get(x, y) != nyu40::FLOOR {
                continue;
            }
            let p = eq.dir_from_pixel(x, y) * rendering.empty.depth_m.get(x, y);
            let to = light - p;
            let expected = intensity * to.y / to.length().powi(3) / std::f32::consts::PI;
            let s = rendering.empty.shading.get(x, y).x;
            assert!(
                (s - expected).abs() <= 2e-3 * expected,
                "({x}, {y}): {s} vs {expected}"
            );
            floor_pixels += 1;
        }
    }
    assert!(floor_pixels > 500);
}

#[test]
fn shadows_and_spot_cones_cut_the_light() {
    let mut room = cluttered_box_room();
    room.openings.clear();
    // Under the cabinet's far side, seen from the light above: the full room is dark there.
    let p = Vec3::new(-1.5, MIN.y as f32, 1.45);
    let light_only = irradiance_at(&room, Vec3::new(-1.5, -0.69, 0.8), Vec3::Y, true);
    assert!(light_only.x > 0.0);
    let behind = Vec3::new(-1.95, MIN.y as f32, 1.45);
    let shadowed = irradiance_at(&room, behind, Vec3::Y, true);
    let unshadowed = irradiance_at(&room, behind, Vec3::Y, false);
    assert_eq!(shadowed, Vec3::ZERO, "{p}");
    assert!(unshadowed.x > 0.0);
    // A spot pointing down with a 30°–45° cone.
    room.lights = vec![Light::Spot {
        position: Vec3::new(0.0, 1.0, 0.0),
        direction: Vec3::NEG_Y,
        intensity: Vec3::splat(2.0),
        cos_inner: (30f32).to_radians().cos(),
        cos_outer: (45f32).to_radians().cos(),
    }];
    let h = 1.0 - MIN.y as f32;
    let inside = Vec3::new(h * (20f32).to_radians().tan(), MIN.y as f32, 0.0);
    let outside = Vec3::new(h * (50f32).to_radians().tan(), MIN.y as f32, 0.0);
    let e_in = irradiance_at(&room, inside, Vec3::Y, false).x;
    let d2 = inside.x * inside.x + h * h;
    let expected = 2.0 * (h / d2.sqrt()) / d2;
    assert!(
        (e_in - expected).abs() <= 1e-4 * expected,
        "{e_in} vs {expected}"
    );
    assert_eq!(irradiance_at(&room, outside, Vec3::Y, false), Vec3::ZERO);
}

#[test]
fn window_form_factor_matches_numerical_integration() {
    // Brute-force: integrate cos θ cos θ' / (π r²) over the quad on a fine grid.
    let numeric = |p: Vec3A, n: Vec3A, c: &[Vec3A; 4]| {
        let steps = 400;
        let (e1, e2) = (c[1] - c[0], c[3] - c[0]);
        let normal = e1.cross(e2).normalize_or_zero();
        let area = e1.cross(e2).length();
        let mut sum = 0.0f64;
        for i in 0..steps {
            for j in 0..steps {
                let q = c[0]
                    + e1 * ((i as f32 + 0.5) / steps as f32)
                    + e2 * ((j as f32 + 0.5) / steps as f32);
                let d = q - p;
                let r2 = d.length_squared();
                let dir = d / r2.sqrt();
                let cos = n.dot(dir).max(0.0);
                let cos_q = normal.dot(dir).abs();
                sum += f64::from(cos * cos_q / (std::f32::consts::PI * r2));
            }
        }
        sum * f64::from(area) / f64::from(steps * steps)
    };
    let quad = [
        Vec3A::new(-0.5, 0.0, -2.0),
        Vec3A::new(0.7, 0.0, -2.0),
        Vec3A::new(0.7, 1.3, -2.0),
        Vec3A::new(-0.5, 1.3, -2.0),
    ];
    let cases = [
        (Vec3A::ZERO, Vec3A::NEG_Z),
        (Vec3A::new(0.3, -1.0, 0.0), Vec3A::Y),
        // The quad straddles this point's horizon: clipping matters.
        (Vec3A::new(0.0, 0.6, -1.0), Vec3A::Y),
        (
            Vec3A::new(1.5, 0.2, -1.5),
            Vec3A::new(-1.0, 0.0, -1.0).normalize_or_zero(),
        ),
    ];
    for (p, n) in cases {
        let analytic = f64::from(polygon_form_factor(p, n, &quad));
        let brute = numeric(p, n, &quad);
        assert!(
            (analytic - brute).abs() <= 2e-3 * brute.max(1e-3),
            "{p} {n}: {analytic} vs {brute}"
        );
    }
    // Wholly behind the point.
    assert_eq!(polygon_form_factor(Vec3A::ZERO, Vec3A::Z, &quad), 0.0);
}

#[test]
fn sunlight_enters_only_through_the_glass() {
    let mut room = box_room();
    let to_sun = Vec3::new(0.0, 0.6, -0.8).normalize_or_zero();
    room.sun = Some(Sun {
        dir_to_sun: to_sun,
        irradiance: Vec3::splat(10.0),
    });
    // The floor point whose sun ray leaves through the middle of the window.
    let centre = Vec3::new(0.4, -0.1, MIN.z as f32);
    let t = (centre.y - MIN.y as f32) / to_sun.y;
    let lit = centre - to_sun * t;
    assert!(lit.z < MAX.z as f32, "the patch is inside the room");
    let mut no_sun = room.clone();
    no_sun.sun = None;
    let with = irradiance_at(&room, lit, Vec3::Y, false);
    let without = irradiance_at(&no_sun, lit, Vec3::Y, false);
    assert!(
        ((with.x - without.x) - 10.0 * to_sun.y).abs() < 1e-4,
        "{with} {without}"
    );
    // Two metres to the side the sun meets the wall, not the glass: no sunlight.
    let dark = lit + Vec3::new(2.0, 0.0, 0.0);
    assert_eq!(
        irradiance_at(&room, dark, Vec3::Y, false),
        irradiance_at(&no_sun, dark, Vec3::Y, false)
    );
}

#[test]
fn energy_is_conserved_and_albedo_bounded() {
    // A room lit only by its window (sky radiance, no delta lights): no surface can leave more
    // radiance than the brightest emitter, since albedo < 1 at every bounce.
    let room = box_room();
    let config = RenderConfig {
        samples_per_pixel: 4,
        bounces: 3,
        ..exact_config(64)
    };
    let rendering = render(&room, &config);
    let max_emitted = 2.5f32;
    for signals in [&rendering.full, &rendering.empty] {
        for (l, a) in signals.radiance.data().iter().zip(signals.albedo.data()) {
            assert!(l.max_element() <= max_emitted * (1.0 + 1e-5), "{l}");
            assert!(l.min_element() >= 0.0);
            assert!(a.max_element() <= 1.0 && a.min_element() >= 0.0, "{a}");
        }
    }
    // A black room reflects nothing: only the glass is non-zero.
    let mut black = box_room();
    black.wall_material = flat(0.0);
    black.floor_material = flat(0.0);
    black.ceiling_material = flat(0.0);
    black.openings[1].material = flat(0.0);
    black.openings[0].material = flat(0.0);
    // One centre sample per pixel, so no pixel mixes glass with the black wall beside it.
    let rendering = render(&black, &exact_config(64));
    for (l, label) in rendering
        .empty
        .radiance
        .data()
        .iter()
        .zip(rendering.empty.semantic.data())
    {
        if *label != nyu40::WINDOW {
            assert_eq!(*l, Vec3::ZERO);
        }
    }
    // Generated rooms: albedo within the material bound everywhere.
    for seed in [11, 12] {
        let g = crate::generate(seed);
        let r = render(&g.room, &exact_config(64));
        for a in r.full.albedo.data() {
            assert!(a.max_element() <= MAX_ALBEDO + 1e-6, "{a}");
        }
    }
}

#[test]
fn radiance_is_albedo_times_shading_at_one_sample() {
    let g = crate::generate(21);
    let config = RenderConfig {
        bounces: 1,
        ..exact_config(64)
    };
    let r = render(&g.room, &config);
    for i in 0..r.empty.radiance.data().len() {
        let (l, a, s) = (
            r.empty.radiance.data()[i],
            r.empty.albedo.data()[i],
            r.empty.shading.data()[i],
        );
        if r.empty.semantic.data()[i] == nyu40::WINDOW || r.empty.semantic.data()[i] == nyu40::LAMP
        {
            continue;
        }
        assert!(
            (l - a * s).abs().max_element() <= 1e-5 * (1.0 + l.max_element()),
            "{i}: {l} vs {a} × {s}"
        );
    }
}

#[test]
fn mask_is_exactly_where_geometry_changed_and_elsewhere_nothing_did() {
    for seed in [1u64, 2, 3, 4, 5, 6] {
        let g = crate::generate(seed);
        let r = render(&g.room, &RenderConfig::new(128, 64, seed));
        let mask = r.mask();
        let mut masked = 0;
        let mut relit = 0;
        for i in 0..mask.data().len() {
            let (f, e) = (&r.full, &r.empty);
            let changed = f.depth_m.data()[i] != e.depth_m.data()[i]
                || f.normal.data()[i] != e.normal.data()[i]
                || f.semantic.data()[i] != e.semantic.data()[i];
            assert_eq!(mask.data()[i] == 255, changed, "seed {seed}, pixel {i}");
            assert!(mask.data()[i] == 0 || mask.data()[i] == 255);
            if mask.data()[i] == 0 {
                assert_eq!(
                    f.albedo.data()[i],
                    e.albedo.data()[i],
                    "seed {seed}, pixel {i}"
                );
                if f.radiance.data()[i] != e.radiance.data()[i] {
                    relit += 1;
                }
            } else {
                masked += 1;
            }
        }
        let objects = g
            .room
            .objects
            .iter()
            .filter(|o| o.kind.is_clutter())
            .count();
        if objects > 0 {
            assert!(masked > 0, "seed {seed}: clutter but an empty mask");
            // Clutter shadows and bounces change the light on the untouched room too.
            assert!(relit > 0, "seed {seed}");
        }
    }
    // No clutter: the two versions are the same image.
    let mut room = box_room();
    room.lights.push(Light::Point {
        position: Vec3::new(0.0, 1.0, 0.0),
        intensity: Vec3::ONE,
    });
    let r = render(&room, &RenderConfig::new(64, 32, 3));
    assert_eq!(r.full, r.empty);
}

#[test]
fn same_seed_same_bytes_on_any_thread_count() {
    let options = crate::Options::new(crate::Size::parse("16x32").unwrap());
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap();
    let a = one.install(|| crate::synthesize(77, &options));
    let b = three.install(|| crate::synthesize(77, &options));
    assert_eq!(a.bundle(), b.bundle());
    assert_eq!(a.truth.to_ron().unwrap(), b.truth.to_ron().unwrap());
    let c = crate::synthesize(78, &options);
    assert_ne!(a.bundle().rgb, c.bundle().rgb);
    // And on disk, byte for byte.
    let dir = std::env::temp_dir().join(format!("synth-determinism-{}", std::process::id()));
    a.save(&dir.join("a"), true).unwrap();
    b.save(&dir.join("b"), true).unwrap();
    for name in [
        "rgb.png",
        "empty.png",
        "depth.exr",
        "normal.exr",
        "albedo.png",
        "shading.exr",
        "semantic.png",
        "mask.png",
        "truth.ron",
        "rgb.exr",
        "empty.exr",
    ] {
        let (x, y) = (
            std::fs::read(dir.join("a").join(name)).unwrap(),
            std::fs::read(dir.join("b").join(name)).unwrap(),
        );
        assert!(x == y, "{name} differs");
    }
    let truth = crate::Truth::load(&dir.join("a/truth.ron")).unwrap();
    assert_eq!(truth, a.truth);
    let _ = std::fs::remove_dir_all(&dir);
}

use pano::Blame as _;
use std::collections::HashMap;

use glam::{DVec3, Vec3};
use pano::fixtures::BoxRoom;
use pano::{Equirect, Plane};
use synth::dataset::{Options, Size, synthesize};

use super::lattice::{Lattice, MAX_EDGE_STRETCH, Tolerance, edge_is_surface};
use super::quadtree::Quadtree;
use super::*;

/// Depth (and camera-facing normals) of `room` at `width × width/2` by exact ray casting, with
/// the cabinet when `clutter`.
fn box_depth(room: &BoxRoom, width: u32, clutter: bool) -> (Plane<f32>, Plane<Vec3>) {
    let eq = Equirect::new(width, width / 2).unwrap();
    let hits = Plane::from_fn(eq.width, eq.height, |x, y| {
        room.trace(eq.dir_from_pixel_f64(x, y), clutter)
    });
    (
        hits.map(|h| h.depth_m as f32),
        hits.map(|h| h.normal.as_vec3()),
    )
}

fn mesh_of(depth: &Plane<f32>, options: &MeshOptions) -> (RoomMesh, MeshStats) {
    build_mesh(depth, None, options).unwrap()
}

fn triangles(mesh: &RoomMesh) -> impl Iterator<Item = [DVec3; 3]> + '_ {
    mesh.indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]].map(|i| Vec3::from(mesh.positions[i as usize]).as_dvec3()))
}

/// Undirected edges used by other than exactly two triangles, and directed edges used twice,
/// after welding vertices with equal positions (the seam column and the pole vertices).
fn open_edges(mesh: &RoomMesh) -> (usize, usize) {
    let mut id: HashMap<[u32; 3], usize> = HashMap::new();
    let weld: Vec<usize> = mesh
        .positions
        .iter()
        .map(|p| {
            let n = id.len();
            *id.entry(p.map(f32::to_bits)).or_insert(n)
        })
        .collect();
    let mut undirected: HashMap<(usize, usize), usize> = HashMap::new();
    let mut directed: HashMap<(usize, usize), usize> = HashMap::new();
    for t in mesh.indices.chunks_exact(3) {
        for k in 0..3 {
            let (a, b) = (weld[t[k] as usize], weld[t[(k + 1) % 3] as usize]);
            *undirected.entry((a.min(b), a.max(b))).or_default() += 1;
            *directed.entry((a, b)).or_default() += 1;
        }
    }
    (
        undirected.values().filter(|&&n| n != 2).count(),
        directed.values().filter(|&&n| n != 1).count(),
    )
}

/// The nearest hit of the unit ray `dir` with the mesh (Möller–Trumbore, both sides).
fn ray_mesh(mesh: &RoomMesh, dir: DVec3) -> Option<f64> {
    let mut best: Option<f64> = None;
    for [a, b, c] in triangles(mesh) {
        let (e1, e2) = (b - a, c - a);
        let p = dir.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-15 {
            continue;
        }
        let inv = 1.0 / det;
        let s = -a;
        let u = s.dot(p) * inv;
        let q = s.cross(e1);
        let v = dir.dot(q) * inv;
        let t = e2.dot(q) * inv;
        let eps = 1e-9;
        if u >= -eps && v >= -eps && u + v <= 1.0 + eps && t > 0.0 {
            best = Some(best.map_or(t, |b: f64| b.min(t)));
        }
    }
    best
}

fn tolerance_at(stats: &MeshStats, depth_m: f64) -> f64 {
    stats.tolerance_abs_m.max(stats.tolerance_rel * depth_m)
}

#[test]
fn lattice_rays_are_pano_rays() {
    let depth = Plane::filled(64, 32, 1.0f32);
    let lattice = Lattice::new(&depth);
    let eq = Equirect::new(64, 32).unwrap();
    for (x, y) in [(0, 0), (13, 7), (63, 31), (32, 16)] {
        let d = lattice.dir(x, y) - eq.dir_from_pixel_f64(x, y);
        assert!(d.length() < 1e-12, "({x}, {y})");
    }
    assert_eq!(
        lattice.dir(64, 5),
        lattice.dir(0, 5),
        "column W repeats column 0"
    );
    assert_eq!(
        lattice.dir(3, 32),
        lattice.dir(3, 31),
        "row H aliases row H − 1"
    );
}

#[test]
fn the_edge_test_keeps_oblique_surfaces_and_tears_steps() {
    let angle = 0.01f64;
    let (a, b) = (
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(angle.sin(), 0.0, -angle.cos()),
    );
    // A plane seen 80° from face-on: the far end lies farther by about tan 80° × the angle.
    let tilt = 80f64.to_radians();
    let normal = DVec3::new(-tilt.sin(), 0.0, tilt.cos());
    let (ta, tb) = (2.0, 2.0 * a.dot(normal) / b.dot(normal));
    assert!(edge_is_surface(a, ta, b, tb), "{ta} → {tb}");
    // The same at 87°, past the 84° of MAX_EDGE_STRETCH.
    let tilt = 87f64.to_radians();
    let normal = DVec3::new(-tilt.sin(), 0.0, tilt.cos());
    assert!(!edge_is_surface(
        a,
        2.0,
        b,
        2.0 * a.dot(normal) / b.dot(normal)
    ));
    // A door frame 30 cm in front of the wall.
    assert!(!edge_is_surface(a, 2.7, b, 3.0));
    assert!((MAX_EDGE_STRETCH - 1.0 / 84f64.to_radians().cos()).abs() < 1e-9);
}

#[test]
fn a_box_room_simplifies_within_the_bound() {
    let room = BoxRoom::default();
    let (depth, _) = box_depth(&room, 256, false);
    let (mesh, stats) = mesh_of(&depth, &MeshOptions::default());
    let (w, h) = (256usize, 128usize);
    assert!(
        stats.triangles * 5 < 2 * w * h,
        "{} triangles for {} pixels",
        stats.triangles,
        w * h
    );
    assert_eq!(stats.triangles, mesh.triangle_count());
    assert_eq!(stats.unknown_depth_pixels, 0);
    assert_eq!(stats.dropped_discontinuity_triangles, 0);
    assert_eq!(
        stats.covered_pixels,
        w * h,
        "a complete room covers every pixel"
    );
    assert!(stats.worst_error_over_tolerance <= 1.0 + 1e-6, "{stats:?}");
    let farthest = depth.data().iter().copied().fold(0.0f32, f32::max) as f64;
    assert!(stats.depth_error_max_m <= tolerance_at(&stats, farthest) + 1e-6);
    assert!(stats.depth_error_rms_m <= stats.depth_error_max_m);
    assert!(stats.depth_error_p99_m <= stats.depth_error_max_m);

    // Independently of the mesher's own measurement: rays through pixel centres meet the mesh
    // near the room (a little past the tolerance, where a ray crosses into the neighbour of
    // the triangle the lattice assigns it).
    let eq = Equirect::new(256, 128).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..400u32 {
        let (x, y) = ((k * 97 + 13) % 256, (k * 37 + 5) % 128);
        let dir = eq.dir_from_pixel_f64(x, y);
        let truth = room.trace(dir, false).depth_m;
        let hit = ray_mesh(&mesh, dir).expect("every ray meets a closed mesh");
        worst = worst.max((hit - truth).abs() / tolerance_at(&stats, truth));
    }
    assert!(worst <= 1.5, "ray–mesh error {worst} × tolerance");
}

#[test]
fn a_box_room_mesh_is_closed_faces_the_camera_and_keeps_its_uvs() {
    let room = BoxRoom::default();
    for width in [64, 256] {
        let (depth, normal) = box_depth(&room, width, false);
        for normals in [None, Some(&normal)] {
            let (mesh, _) = build_mesh(&depth, normals, &MeshOptions::default()).unwrap();
            assert_eq!(open_edges(&mesh), (0, 0), "watertight at {width}");
            for [a, b, c] in triangles(&mesh) {
                let n = (b - a).cross(c - a);
                assert!(n.dot(a + b + c) < 0.0, "a triangle faces away: {a} {b} {c}");
            }
            for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
                let (p, n) = (Vec3::from(*p), Vec3::from(*n));
                assert!(p.is_finite() && (n.length() - 1.0).abs() < 1e-4);
                assert!(n.dot(p) < 0.0, "normal {n} at {p} faces away");
            }
            let eq = Equirect::new(width, width / 2).unwrap();
            let (wf, hf) = (f64::from(width), f64::from(width / 2));
            for (p, uv) in mesh.positions.iter().zip(&mesh.uvs) {
                let (u, v) = (f64::from(uv[0]), f64::from(uv[1]));
                if v == 0.0 || v == 1.0 {
                    continue; // a pole vertex
                }
                // Seen from the centre the vertex shows its own pixel.
                let (px, py) = eq.continuous_from_dir(Vec3::from(*p).as_dvec3());
                let du = (u * wf - 0.5 - px).rem_euclid(wf);
                assert!(du.min(wf - du) < 1e-2 && (v * hf - 0.5 - py).abs() < 1e-2);
                assert!(u > 0.0 && u < 1.0 + 1.0 / wf && v > 0.0 && v < 1.0);
            }
            // No triangle reaches across the seam the long way: its u span is at most a root
            // block.
            for t in mesh.indices.chunks_exact(3) {
                let us = [t[0], t[1], t[2]].map(|i| mesh.uvs[i as usize][0]);
                let span = us.iter().fold(0.0f32, |m, &u| m.max(u))
                    - us.iter().fold(2.0f32, |m, &u| m.min(u));
                assert!(span <= 64.0 / width as f32 + 1e-6, "u span {span}");
            }
            if let Some(normal) = normals {
                // The bundle's normals are used where given.
                let eq = Equirect::new(width, width / 2).unwrap();
                for (p, n) in mesh.positions.iter().zip(&mesh.normals).step_by(7) {
                    let ((x, y), _) = eq.pixel_and_depth_from_world(Vec3::from(*p)).unwrap();
                    let given = normal.get(x, y);
                    if Vec3::from(*p).y.abs() < 1.0 {
                        assert!(Vec3::from(*n).dot(given) > 0.99, "{n:?} vs {given}");
                    }
                }
            }
        }
    }
}

#[test]
fn a_step_discontinuity_is_torn_not_bridged() {
    let room = BoxRoom::default();
    let (depth, _) = box_depth(&room, 256, true);
    let options = MeshOptions::default();
    let (mesh, stats) = mesh_of(&depth, &options);
    assert!(stats.dropped_discontinuity_triangles > 10, "{stats:?}");
    // No triangle joins the cabinet's front (x = −1) to the wall 1 m behind it (x = −2).
    let (front_x, wall_x) = (-1.0, room.min.x);
    let sheets = |mesh: &RoomMesh| {
        triangles(mesh)
            .filter(|t| {
                let on = |x: f64| t.iter().any(|p| (p.x - x).abs() < 1e-4);
                on(front_x) && on(wall_x)
            })
            .count()
    };
    let surface = |p: DVec3| room.trace(p.try_normalize().unwrap(), true).depth_m;
    assert_eq!(sheets(&mesh), 0);
    // And every triangle lies on a surface: its centroid is where the ray through it meets
    // the room or the cabinet, to a fraction of the step (a sheet across it would be off by
    // about half of it, 0.3 m and more). The cabinet's top edge against the wall 10 cm behind,
    // seen at a grazing angle, is a step of two pixel footprints here, which no local test can
    // tell from a steep surface: it stays joined, and its triangles are up to 0.16 m off.
    for [a, b, c] in triangles(&mesh) {
        let centroid = (a + b + c) / 3.0;
        let truth = surface(centroid);
        let off = (centroid.length() - truth).abs();
        assert!(
            off <= 0.2,
            "a triangle {a} {b} {c} is {off} m off the surface"
        );
    }
    // The tear costs a thin line of pixels, not the cabinet.
    assert!(
        stats.covered_pixels as f64 > 0.97 * 256.0 * 128.0,
        "{stats:?}"
    );
    // A budget loosens the tolerance but never merges across the tear.
    let loose = MeshOptions {
        max_triangles: Some(stats.triangles / 2),
        ..options
    };
    let (mesh, stats) = mesh_of(&depth, &loose);
    assert!(stats.tolerance_scale > 1.0);
    assert_eq!(sheets(&mesh), 0);
}

#[test]
fn unknown_depth_leaves_holes_not_spikes() {
    let room = BoxRoom::default();
    let (mut depth, _) = box_depth(&room, 128, false);
    let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -1.0];
    let mut unknown = 0;
    for y in 20..30 {
        for x in 0..128 {
            if x % 3 == 0 || (40..50).contains(&x) {
                depth.set(x, y, bad[(x as usize + y as usize) % bad.len()]);
                unknown += 1;
            }
        }
    }
    // Also across the seam and at the poles.
    for x in [0, 1, 127] {
        depth.set(x, 0, f32::NAN);
        depth.set(x, 63, 0.0);
        unknown += 2;
    }
    let (mesh, stats) = mesh_of(&depth, &MeshOptions::default());
    assert_eq!(stats.unknown_depth_pixels, unknown);
    assert!(stats.triangles > 0);
    let eq = Equirect::new(128, 64).unwrap();
    for p in &mesh.positions {
        let p = Vec3::from(*p);
        assert!(p.is_finite(), "{p}");
        assert!(
            p.length() > 0.5,
            "a vertex collapsed towards the camera: {p}"
        );
        if p.x.abs() + p.z.abs() > 1e-6 {
            let ((x, y), _) = eq.pixel_and_depth_from_world(p).unwrap();
            assert!(
                pano::bundle::depth_is_known(depth.get(x, y)),
                "vertex at unknown ({x}, {y})"
            );
        }
    }
    assert!(
        mesh.normals
            .iter()
            .chain(&mesh.positions)
            .flatten()
            .all(|c| c.is_finite())
    );
    assert!(mesh.uvs.iter().flatten().all(|c| c.is_finite()));
    assert!(open_edges(&mesh).0 > 0, "the holes are open");
    assert!(stats.covered_pixels <= 128 * 64 - unknown);
    assert!(stats.worst_error_over_tolerance <= 1.0 + 1e-6);
}

#[test]
fn a_triangle_budget_is_met_or_refused() {
    let room = BoxRoom::default();
    let (depth, _) = box_depth(&room, 128, false);
    let (_, free) = mesh_of(&depth, &MeshOptions::default());
    // A budget the default mesh meets changes nothing.
    let roomy = MeshOptions {
        max_triangles: Some(free.triangles),
        ..MeshOptions::default()
    };
    let (_, same) = mesh_of(&depth, &roomy);
    assert_eq!(
        (same.triangles, same.tolerance_scale),
        (free.triangles, 1.0)
    );
    // The smallest mesh within reach, from the error for a hopeless budget.
    let options = MeshOptions {
        max_triangles: Some(10),
        ..MeshOptions::default()
    };
    let smallest = match build_mesh(&depth, None, &options) {
        Err(RoomError::TriangleBudgetTooSmall { smallest, .. }) => smallest,
        other => panic!("ten triangles cannot hold a room: {other:?}"),
    };
    assert!(smallest < free.triangles / 8, "{smallest}");
    for budget in [free.triangles / 2, free.triangles / 8, smallest] {
        let options = MeshOptions {
            max_triangles: Some(budget),
            ..MeshOptions::default()
        };
        let (mesh, stats) = mesh_of(&depth, &options);
        assert!(
            mesh.triangle_count() <= budget,
            "{} > {budget}",
            mesh.triangle_count()
        );
        assert!(stats.tolerance_scale > 1.0);
        assert!(stats.worst_error_over_tolerance <= 1.0 + 1e-6, "{stats:?}");
        assert!(
            (stats.tolerance_abs_m / (0.01 * stats.tolerance_scale) - 1.0).abs() < 1e-6,
            "the reported tolerance is the one used"
        );
        assert_eq!(open_edges(&mesh), (0, 0), "still closed at budget {budget}");
    }
    // The cabinet's silhouette never merges, so a tiny budget cannot be met.
    let (cluttered, _) = box_depth(&room, 128, true);
    let options = MeshOptions {
        max_triangles: Some(10),
        ..MeshOptions::default()
    };
    match build_mesh(&cluttered, None, &options) {
        Err(RoomError::TriangleBudgetTooSmall {
            budget, smallest, ..
        }) => {
            assert_eq!(budget, 10);
            assert!(smallest > 10);
            let options = MeshOptions {
                max_triangles: Some(smallest),
                ..MeshOptions::default()
            };
            let (mesh, _) = build_mesh(&cluttered, None, &options).unwrap();
            assert!(
                mesh.triangle_count() <= smallest,
                "the smallest count is reachable"
            );
        }
        other => panic!("expected a budget error, got {other:?}"),
    }
    let err = build_mesh(&cluttered, None, &options).unwrap_err();
    assert!(
        err.to_string().contains("triangles") && err.is_bad_input(),
        "{err}"
    );
}

#[test]
fn leaves_are_balanced_across_sides_and_the_seam() {
    let room = BoxRoom::default();
    let (depth, _) = box_depth(&room, 256, true);
    let lattice = Lattice::new(&depth);
    let tolerance = Tolerance {
        abs_m: 0.01,
        rel: 0.01,
        uv_px: 0.5,
    };
    let mut tree = Quadtree::new(&lattice, 6, tolerance);
    for t in [1.0, 4.0, 1e3] {
        let config = tree.configure(t);
        let (w, h) = (256u32, 128u32);
        let mut levels = vec![u8::MAX; (w * h) as usize];
        for leaf in &config.leaves {
            for y in leaf.y..leaf.y + leaf.size() {
                for x in leaf.x..leaf.x + leaf.size() {
                    assert_eq!(levels[(y * w + x) as usize], u8::MAX, "leaves overlap");
                    levels[(y * w + x) as usize] = leaf.level;
                }
            }
        }
        assert!(!levels.contains(&u8::MAX), "leaves cover every cell");
        let level = |x: u32, y: u32| levels[(y * w + x) as usize];
        let mut levels_seen = [0usize; 7];
        for y in 0..h {
            for x in 0..w {
                let l = level(x, y);
                levels_seen[l as usize] += 1;
                let right = level((x + 1) % w, y);
                assert!(
                    l.abs_diff(right) <= 1,
                    "({x}, {y}) {l} vs {right} at t = {t}"
                );
                if y + 1 < h {
                    let below = level(x, y + 1);
                    assert!(l.abs_diff(below) <= 1, "({x}, {y}) {l} vs {below}");
                }
            }
        }
        assert!(
            levels_seen[3..].iter().sum::<usize>() > 0,
            "blocks merge at t = {t}"
        );
        for (&leaf, &split) in config.leaves.iter().zip(&config.splits) {
            assert!(tree.leaf_error(leaf, split) <= t);
        }
    }
}

#[test]
fn tiny_odd_and_empty_inputs_are_handled() {
    let room = BoxRoom::default();
    for width in [4, 8, 16] {
        let (depth, _) = box_depth(&room, width, false);
        let (mesh, stats) = mesh_of(&depth, &MeshOptions::default());
        assert!(stats.triangles > 0, "{width}");
        assert_eq!(open_edges(&mesh), (0, 0), "watertight at {width}");
    }
    // Odd heights: the root block is a single cell.
    let (depth, _) = box_depth(&room, 26, false);
    let (mesh, _) = mesh_of(&depth, &MeshOptions::default());
    assert_eq!(open_edges(&mesh), (0, 0));

    for (w, h) in [(2, 1), (0, 0), (6, 2), (8, 8)] {
        let depth = Plane::filled(w, h, 1.0f32);
        let err = build_mesh(&depth, None, &MeshOptions::default()).unwrap_err();
        assert!(matches!(err, RoomError::BadDepthSize { .. }), "{err}");
        assert!(err.to_string().contains("2:1"), "{err}");
    }
    for value in [f32::NAN, 0.0, -3.0, f32::INFINITY] {
        let depth = Plane::filled(64, 32, value);
        let (mesh, stats) = mesh_of(&depth, &MeshOptions::default());
        assert_eq!((mesh.triangle_count(), mesh.vertex_count()), (0, 0));
        assert_eq!(
            (stats.unknown_depth_pixels, stats.covered_pixels),
            (64 * 32, 0)
        );
        assert_eq!(stats.depth_error_max_m, 0.0);
    }
    // A budget on nothing is met by nothing.
    let depth = Plane::filled(64, 32, f32::NAN);
    let options = MeshOptions {
        max_triangles: Some(1),
        ..MeshOptions::default()
    };
    assert_eq!(
        build_mesh(&depth, None, &options)
            .unwrap()
            .0
            .triangle_count(),
        0
    );

    let (depth, _) = box_depth(&room, 64, false);
    let normal = Plane::filled(32, 16, Vec3::Y);
    let err = build_mesh(&depth, Some(&normal), &MeshOptions::default()).unwrap_err();
    assert!(matches!(err, RoomError::NormalSizeMismatch { .. }), "{err}");
}

#[test]
fn bad_options_are_refused_by_name() {
    let depth = Plane::filled(16, 8, 2.0f32);
    let cases = [
        MeshOptions {
            max_depth_error_m: f32::NAN,
            ..MeshOptions::default()
        },
        MeshOptions {
            max_relative_depth_error: -0.1,
            ..MeshOptions::default()
        },
        MeshOptions {
            max_depth_error_m: 0.0,
            max_relative_depth_error: 0.0,
            ..MeshOptions::default()
        },
        MeshOptions {
            max_uv_error_px: 0.0,
            ..MeshOptions::default()
        },
        MeshOptions {
            max_block_px: 48,
            ..MeshOptions::default()
        },
        MeshOptions {
            max_triangles: Some(0),
            ..MeshOptions::default()
        },
    ];
    for options in cases {
        let err = build_mesh(&depth, None, &options).unwrap_err();
        assert!(matches!(err, RoomError::BadMeshOption { .. }), "{err}");
    }
    // Tolerances of zero on one side are fine: only absolute, only relative.
    for (abs, rel) in [(0.0, 0.01), (0.01, 0.0)] {
        let options = MeshOptions {
            max_depth_error_m: abs,
            max_relative_depth_error: rel,
            ..MeshOptions::default()
        };
        let (_, stats) = build_mesh(&depth, None, &options).unwrap();
        assert!(stats.worst_error_over_tolerance <= 1.0 + 1e-6);
    }
}

#[test]
fn a_synthetic_room_meshes_within_the_bound() {
    let sample = synthesize(
        7,
        &Options {
            samples_per_pixel: 1,
            ..Options::new(Size {
                width: 512,
                height: 256,
            })
        },
    );
    let bundle = sample.bundle();
    let depth = bundle.depth_m.as_ref().unwrap();
    let (mesh, stats) = build_mesh(depth, bundle.normal.as_ref(), &MeshOptions::default()).unwrap();
    let pixels = 512 * 256;
    assert!(stats.triangles * 3 < 2 * pixels, "{stats:?}");
    assert!(stats.worst_error_over_tolerance <= 1.0 + 1e-6, "{stats:?}");
    let known = pixels - stats.unknown_depth_pixels;
    assert!(
        stats.covered_pixels as f64 >= 0.95 * known as f64,
        "{stats:?}"
    );
    assert!(mesh.positions.iter().flatten().all(|c| c.is_finite()));
    for [a, b, c] in triangles(&mesh) {
        assert!((b - a).cross(c - a).dot(a) < 0.0, "faces the camera");
    }
    // Scaling the stats with the mesh.
    let mut scaled = stats.clone();
    scaled.scale(2.0);
    assert!((scaled.depth_error_max_m - 2.0 * stats.depth_error_max_m).abs() < 1e-12);
    assert_eq!(scaled.tolerance_rel, stats.tolerance_rel);
}

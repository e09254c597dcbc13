use super::*;
use crate::layout::Layout;
use glam::Vec2;

/// A layout of the corners `(x, z)` from y = −1.5 to 1.2.
fn room(corners: &[(f32, f32)]) -> Layout {
    Layout {
        floor_y: -1.5,
        ceiling_y: 1.2,
        walls: corners.iter().map(|&(x, z)| Vec2::new(x, z)).collect(),
        openings: vec![],
        manhattan: true,
        guessed_walls: vec![],
    }
}

/// Box, L, T, U and a 12-wall room (a plus), each around the camera at the origin.
fn rooms() -> Vec<(&'static str, Layout)> {
    vec![
        (
            "box",
            Layout::rect(Vec2::new(-2.0, -1.5), Vec2::new(3.0, 2.5), -1.5, 1.2),
        ),
        (
            "L",
            room(&[
                (-1.0, -1.0),
                (4.0, -1.0),
                (4.0, 1.0),
                (1.0, 1.0),
                (1.0, 3.0),
                (-1.0, 3.0),
            ]),
        ),
        (
            "T",
            room(&[
                (-3.0, -1.0),
                (3.0, -1.0),
                (3.0, 1.0),
                (1.0, 1.0),
                (1.0, 4.0),
                (-1.0, 4.0),
                (-1.0, 1.0),
                (-3.0, 1.0),
            ]),
        ),
        (
            "U",
            room(&[
                (-3.0, -1.0),
                (3.0, -1.0),
                (3.0, 3.0),
                (1.5, 3.0),
                (1.5, 1.0),
                (-1.5, 1.0),
                (-1.5, 3.0),
                (-3.0, 3.0),
            ]),
        ),
        (
            "plus",
            room(&[
                (-1.0, -3.0),
                (1.0, -3.0),
                (1.0, -1.0),
                (3.0, -1.0),
                (3.0, 1.0),
                (1.0, 1.0),
                (1.0, 3.0),
                (-1.0, 3.0),
                (-1.0, 1.0),
                (-3.0, 1.0),
                (-3.0, -1.0),
                (-1.0, -1.0),
            ]),
        ),
    ]
}

#[test]
fn planar_rooms_are_closed_and_face_the_camera() {
    for (name, layout) in rooms() {
        assert!(Layout::signed_area(&layout.walls) > 0.0, "{name}");
        let shell = planar_shell(&layout).unwrap();
        assert_eq!(shell.open_edges(), (0, 0), "{name}: open or repeated edges");
        let n = layout.walls.len();
        // n − 2 floor triangles, two more for the point below the camera; the same above; two
        // per wall.
        assert_eq!(shell.triangles.len(), 2 * n + 2 * n, "{name}");
        let height = f64::from(layout.ceiling_y - layout.floor_y);
        let area = f64::from(Layout::signed_area(&layout.walls));
        let volume = shell.signed_volume();
        assert!(
            (volume + area * height).abs() < 1e-9 * area * height,
            "{name}: {volume}"
        );
        for (t, n) in shell.triangles.iter().zip(&shell.normals) {
            let [a, b, c] = t.map(|i| shell.positions[i as usize]);
            let face = (b - a).cross(c - a);
            // Winding agrees with the stored normal, which points into the room.
            assert!(
                face.normalize_or_zero().dot(*n) > 1.0 - 1e-9,
                "{name}: {face:?} {n:?}"
            );
            let inside = (a + b + c) / 3.0 + *n * 1e-3;
            assert!(
                crate::layout::polygon_contains(
                    &layout.walls,
                    Vec2::new(inside.x as f32, inside.z as f32)
                ) && inside.y > f64::from(layout.floor_y)
                    && inside.y < f64::from(layout.ceiling_y),
                "{name}: a face turned out of the room"
            );
        }
        // The camera's vertical is a vertex of the floor and of the ceiling.
        for y in [layout.floor_y, layout.ceiling_y] {
            let pole = DVec3::new(0.0, f64::from(y), 0.0);
            assert!(shell.positions.contains(&pole), "{name}: no pole at {y}");
        }
    }
}

/// Seen from the camera, the triangles of a planar room cover every direction once: the solid
/// angles they subtend add up to 4π.
#[test]
fn planar_rooms_cover_the_sphere_once() {
    for (name, layout) in rooms() {
        let shell = planar_shell(&layout).unwrap();
        let total: f64 = shell
            .triangles
            .iter()
            .map(|t| {
                // Van Oosterom and Strackee's solid angle of a triangle.
                let [a, b, c] = t.map(|i| shell.positions[i as usize]);
                let (la, lb, lc) = (a.length(), b.length(), c.length());
                let num = a.dot(b.cross(c));
                let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
                2.0 * num.atan2(den)
            })
            .sum();
        assert!(
            (total.abs() - 4.0 * std::f64::consts::PI).abs() < 1e-9,
            "{name}: {total}"
        );
    }
}

#[test]
fn refined_rooms_stay_closed_and_their_uvs_follow_the_projection() {
    for (name, layout) in rooms() {
        let mut shell = planar_shell(&layout).unwrap();
        shell.refine(GLTF_MAX_EDGE_RAD);
        assert_eq!(
            shell.open_edges(),
            (0, 0),
            "{name}: refinement opened the mesh"
        );
        let height = f64::from(layout.ceiling_y - layout.floor_y);
        let area = f64::from(Layout::signed_area(&layout.walls));
        assert!((shell.signed_volume() + area * height).abs() < 1e-6 * area * height);
        let mesh = shell.to_room_mesh();
        assert!(
            mesh.triangle_count() < 40_000,
            "{name}: {}",
            mesh.triangle_count()
        );
        // At each triangle's centroid the interpolated UV shows the centroid's own direction,
        // within a pixel of a 1024-wide panorama (6.1 mrad; 3.9 mrad measured, near the poles),
        // away from the poles where u means nothing.
        let mut worst: f64 = 0.0;
        for t in mesh.indices.chunks(3) {
            let p = t
                .iter()
                .map(|&i| glam::Vec3::from_array(mesh.positions[i as usize]).as_dvec3())
                .sum::<DVec3>()
                / 3.0;
            let uv = t
                .iter()
                .map(|&i| glam::Vec2::from_array(mesh.uvs[i as usize]).as_dvec2())
                .sum::<DVec2>()
                / 3.0;
            let dir = p.normalize_or_zero();
            let shown = pano::equirect::dir_from_uv(uv.x.rem_euclid(1.0), uv.y);
            if dir.y.abs() < 0.99 {
                worst = worst.max(shown.angle_between(dir));
            }
        }
        assert!(
            worst < 6.1e-3,
            "{name}: interpolated UVs miss by {worst} rad"
        );
    }
}

#[test]
fn bad_layouts_are_refused_with_the_reason() {
    let good = rooms().remove(0).1;
    let mut crossing = good.clone();
    crossing.walls.swap(1, 2);
    assert!(matches!(
        planar_shell(&crossing),
        Err(LayoutProblem::SelfCrossing { .. } | LayoutProblem::NotPositive { .. })
    ));
    let mut flat = good.clone();
    flat.ceiling_y = flat.floor_y;
    let err = planar_shell(&flat).unwrap_err();
    assert!(matches!(err, LayoutProblem::Heights { .. }));
    assert!(err.to_string().contains("ceiling"), "{err}");
    let mut nan = good.clone();
    nan.walls[2].x = f32::NAN;
    let err = planar_shell(&nan).unwrap_err();
    assert!(err.to_string().contains("corner 2 x"), "{err}");
    let mut inf = good.clone();
    inf.floor_y = f32::NEG_INFINITY;
    assert!(matches!(
        planar_shell(&inf),
        Err(LayoutProblem::NotFinite { .. })
    ));
    let two = Layout {
        walls: good.walls[..2].to_vec(),
        ..good.clone()
    };
    assert!(matches!(
        planar_shell(&two),
        Err(LayoutProblem::TooFewCorners { found: 2 })
    ));
    let mut clockwise = good.clone();
    clockwise.walls.reverse();
    assert!(matches!(
        planar_shell(&clockwise),
        Err(LayoutProblem::NotPositive { .. })
    ));
    let outside = Layout {
        walls: good
            .walls
            .iter()
            .map(|c| *c + Vec2::new(10.0, 0.0))
            .collect(),
        ..good.clone()
    };
    assert!(matches!(
        planar_shell(&outside),
        Err(LayoutProblem::CameraOutside { .. })
    ));
    let mut doubled = good.clone();
    doubled.walls.insert(1, doubled.walls[1]);
    assert!(matches!(
        planar_shell(&doubled),
        Err(LayoutProblem::ShortWall { wall: 1, .. })
    ));
    // A wall that folds back onto its neighbour.
    let folded = room(&[
        (-2.0, -1.0),
        (2.0, -1.0),
        (2.0, 2.0),
        (2.0, 1.0),
        (-2.0, 2.0),
    ]);
    assert!(planar_shell(&folded).is_err());
}

#[test]
fn the_backing_surrounds_the_camera() {
    let layout = rooms().remove(1).1;
    let behind = backing(Some(&layout), 3.0);
    assert_eq!(behind.open_edges(), (0, 0));
    let corner = DVec3::new(4.0, -1.5, -1.0) * BACKING_SCALE;
    assert!(behind.positions.iter().any(|p| p.distance(corner) < 1e-9));
    // No usable layout: a box past the farthest depth.
    let mut bad = layout.clone();
    bad.ceiling_y = f32::NAN;
    let boxed = backing(Some(&bad), 5.0);
    assert_eq!(boxed.open_edges(), (0, 0));
    let r = boxed
        .positions
        .iter()
        .map(|p| p.x.abs())
        .fold(0.0, f64::max);
    assert!((r - 6.0).abs() < 1e-9, "{r}");
    assert!(backing(None, f64::NAN).signed_volume() < 0.0);
}

#[test]
fn ear_clipping_keeps_straight_corners_and_covers_the_area() {
    // A square with an extra corner in the middle of one side.
    let corners = [
        DVec2::new(0.0, 0.0),
        DVec2::new(1.0, 0.0),
        DVec2::new(2.0, 0.0),
        DVec2::new(2.0, 2.0),
        DVec2::new(0.0, 2.0),
    ];
    let tris = triangulate(&corners);
    assert_eq!(tris.len(), 3);
    let area: f64 = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| corners[i as usize]);
            (b - a).perp_dot(c - a) / 2.0
        })
        .sum();
    assert!((area - 4.0).abs() < 1e-12);
    assert!(tris.iter().all(|t| {
        let [a, b, c] = t.map(|i| corners[i as usize]);
        (b - a).perp_dot(c - a) > 0.0
    }));
}

/// Auto takes the planes of a plausible Manhattan layout and the depth mesh otherwise, each with
/// its reason; depth asked is depth.
#[test]
fn the_geometry_is_chosen_by_the_layout() {
    use crate::build::{Geometry, choose_geometry};
    let layout = rooms().remove(4).1;
    let auto = choose_geometry(Geometry::Auto, &layout);
    assert_eq!(auto.used, Geometry::Planar);
    assert!(
        auto.reason.contains("12 Manhattan walls"),
        "{}",
        auto.reason
    );
    assert_eq!(
        choose_geometry(Geometry::Depth, &layout).used,
        Geometry::Depth
    );
    let slanted = Layout {
        manhattan: false,
        ..layout.clone()
    };
    let c = choose_geometry(Geometry::Auto, &slanted);
    assert!(
        c.used == Geometry::Depth && c.reason.contains("not Manhattan"),
        "{c:?}"
    );
    assert_eq!(
        choose_geometry(Geometry::Planar, &slanted).used,
        Geometry::Planar
    );
    // Fourteen walls: a plus with one wall split twice.
    let mut many = layout.clone();
    many.walls.insert(1, Vec2::new(-0.5, -3.0));
    many.walls.insert(2, Vec2::new(0.5, -3.0));
    let c = choose_geometry(Geometry::Auto, &many);
    assert!(
        c.used == Geometry::Depth && c.reason.contains("14 walls"),
        "{c:?}"
    );
}

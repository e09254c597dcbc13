use glam::{DVec2, Vec2, Vec3};
use pano::{Equirect, Plane, nyu40};
use synth::dataset::{Options, Size, room_seed, synthesize};

use super::*;
use crate::RoomError;

/// Depth, labels and normals of an empty prism room (walls `corners`, positive area) seen from
/// the origin at `height`×2·`height`, by exact ray casting. Pixels whose ray hits a wall within
/// `window` = (wall, along range, y range) are labelled window.
fn prism_room(
    corners: &[DVec2],
    floor_y: f64,
    ceiling_y: f64,
    height: u32,
    window: Option<(usize, [f64; 2], [f64; 2])>,
) -> (Plane<f32>, Plane<u8>, Plane<Vec3>) {
    let eq = Equirect::new(2 * height, height).unwrap();
    let n = corners.len();
    let mut depth = Plane::filled(eq.width, eq.height, 0.0f32);
    let mut label = Plane::filled(eq.width, eq.height, nyu40::UNKNOWN);
    let mut normal = Plane::filled(eq.width, eq.height, Vec3::ZERO);
    for y in 0..eq.height {
        for x in 0..eq.width {
            let d = eq.dir_from_pixel_f64(x, y);
            let h = DVec2::new(d.x, d.z);
            let mut best = (f64::INFINITY, nyu40::UNKNOWN, glam::DVec3::ZERO);
            if d.y < 0.0 {
                best = (floor_y / d.y, nyu40::FLOOR, glam::DVec3::Y);
            } else if d.y > 0.0 {
                best = (ceiling_y / d.y, nyu40::CEILING, -glam::DVec3::Y);
            }
            for i in 0..n {
                let (a, b) = (corners[i], corners[(i + 1) % n]);
                let e = b - a;
                let denom = h.perp_dot(e);
                if denom.abs() < 1e-12 {
                    continue;
                }
                let t = a.perp_dot(e) / denom;
                let s = a.perp_dot(h) / denom;
                if t > 0.0 && (0.0..=1.0).contains(&s) && t < best.0 {
                    let inward = DVec2::new(-e.y, e.x).normalize();
                    let mut l = nyu40::WALL;
                    if let Some((wall, along, ys)) = window {
                        let at = s * e.length();
                        let py = t * d.y;
                        if wall == i
                            && (along[0]..along[1]).contains(&at)
                            && (ys[0]..ys[1]).contains(&py)
                        {
                            l = nyu40::WINDOW;
                        }
                    }
                    best = (t, l, glam::DVec3::new(inward.x, 0.0, inward.y));
                }
            }
            depth.set(x, y, best.0 as f32);
            label.set(x, y, best.1);
            normal.set(x, y, best.2.as_vec3());
        }
    }
    (depth, label, normal)
}

fn rect(x0: f64, z0: f64, x1: f64, z1: f64) -> Vec<DVec2> {
    vec![
        DVec2::new(x0, z0),
        DVec2::new(x1, z0),
        DVec2::new(x1, z1),
        DVec2::new(x0, z1),
    ]
}

fn as_vec2(c: &[DVec2]) -> Vec<Vec2> {
    c.iter().map(|c| c.as_vec2()).collect()
}

#[test]
fn grid_polygon_of_an_l_has_six_corners_counter_clockwise() {
    let xs = [0.0, 1.0, 3.0];
    let zs = [0.0, 2.0, 5.0];
    // Cells (0,0), (1,0), (0,1): an L.
    let corners = polygon_from_grid(&xs, &zs, &[true, true, true, false]).unwrap();
    assert_eq!(corners.len(), 6, "{corners:?}");
    assert!((Layout::signed_area(&corners) - (3.0 * 2.0 + 1.0 * 3.0)).abs() < 1e-5);
    assert!(
        polygon_from_grid(&xs, &zs, &[true, false, false, true]).is_none(),
        "two pieces"
    );
}

#[test]
fn tukey_location_ignores_a_third_of_outliers() {
    let mut values = vec![1.0; 70];
    values.extend(std::iter::repeat_n(5.0, 30));
    values
        .iter_mut()
        .enumerate()
        .for_each(|(i, v)| *v += 1e-3 * (i % 7) as f64);
    let (location, _) = fit::tukey_location(&values);
    assert!((location - 1.003).abs() < 2e-3, "{location}");
}

#[test]
fn rotated_rectangle_is_recovered_exactly() {
    let angle = 0.5f64;
    let corners: Vec<DVec2> = rect(-2.0, -3.0, 2.5, 1.5)
        .into_iter()
        .map(|c| DVec2::from_angle(angle).rotate(c))
        .collect();
    let (depth, label, normal) = prism_room(&corners, -1.5, 1.2, 128, None);
    for normals in [Some(&normal), None] {
        let fit = fit_layout(&depth, &label, normals, &LayoutOptions::default()).unwrap();
        assert!(fit.layout.manhattan);
        assert!(
            (fit.layout.floor_y + 1.5).abs() < 1e-4 && (fit.layout.ceiling_y - 1.2).abs() < 1e-4
        );
        let cmp = WallComparison::new(&fit.layout, &as_vec2(&corners));
        assert_eq!(cmp.fitted_walls, 4, "{:?}", fit.layout.walls);
        assert!(
            cmp.worst_m() < 0.01,
            "normals {}: {cmp:?}",
            normals.is_some()
        );
        assert!(Layout::signed_area(&fit.layout.walls) > 0.0);
    }
}

#[test]
fn camera_height_rescales_everything() {
    let corners = rect(-2.0, -3.0, 2.5, 1.5);
    let (depth, label, normal) = prism_room(&corners, -1.25, 1.5, 64, None);
    let options = LayoutOptions {
        camera_height_m: Some(1.6),
    };
    let fit = fit_layout(&depth, &label, Some(&normal), &options).unwrap();
    let s = 1.6 / 1.25;
    assert!((fit.scale - s).abs() < 1e-6);
    assert!((fit.layout.floor_y + 1.6).abs() < 1e-4);
    assert!((fit.layout.ceiling_y - 1.5 * s as f32).abs() < 1e-4);
    let scaled: Vec<Vec2> = corners.iter().map(|c| (*c * s).as_vec2()).collect();
    assert!(WallComparison::new(&fit.layout, &scaled).worst_m() < 0.02);
    for bad in [0.0, -1.0, f64::NAN, 50.0] {
        let options = LayoutOptions {
            camera_height_m: Some(bad),
        };
        assert!(matches!(
            fit_layout(&depth, &label, Some(&normal), &options),
            Err(RoomError::BadCameraHeight { .. })
        ));
    }
}

#[test]
fn octagon_falls_back_to_a_general_polygon_with_a_warning() {
    let corners: Vec<DVec2> = (0..8)
        .map(|k| DVec2::from_angle(0.3 + k as f64 * std::f64::consts::TAU / 8.0) * 3.0)
        .collect();
    let (depth, label, normal) = prism_room(&corners, -1.5, 1.2, 128, None);
    let fit = fit_layout(&depth, &label, Some(&normal), &LayoutOptions::default()).unwrap();
    assert!(!fit.layout.manhattan);
    assert!(
        fit.wall_warnings
            .iter()
            .any(|w| w.contains("general polygon")),
        "{:?}",
        fit.wall_warnings
    );
    assert_eq!(fit.layout.walls.len(), 8, "{:?}", fit.layout.walls);
    assert!(WallComparison::new(&fit.layout, &as_vec2(&corners)).worst_m() < 0.06);
}

/// A network's depth of an L-shaped room: every wall wanders by up to ±8 % in long waves and
/// ±3 % from column to column, and the normals point anywhere within 30° of the truth. The
/// runs and the trace break into dozens of walls; the path gives the six.
#[test]
fn noisy_depth_still_gives_the_manhattan_room() {
    let corners = vec![
        DVec2::new(-2.0, -3.0),
        DVec2::new(2.5, -3.0),
        DVec2::new(2.5, 0.5),
        DVec2::new(1.0, 0.5),
        DVec2::new(1.0, 2.0),
        DVec2::new(-2.0, 2.0),
    ];
    let (clean, label, normal) = prism_room(&corners, -1.5, 1.2, 256, None);
    let (w, h) = clean.size();
    let wobble = |x: u32, y: u32| {
        let t = f64::from(x) / f64::from(w) * std::f64::consts::TAU;
        // A fixed pseudo-random jitter per column, and a little per pixel.
        let hash = |k: u32| f64::from(k.wrapping_mul(2_654_435_761) >> 16) / 65_536.0 - 0.5;
        1.0 + 0.08 * (3.0 * t).sin() * (5.0 * t + 1.0).cos()
            + 0.06 * hash(x)
            + 0.01 * hash(x * 7919 + y)
    };
    let depth = Plane::from_fn(w, h, |x, y| {
        (f64::from(clean.get(x, y)) * wobble(x, y)) as f32
    });
    let normal = Plane::from_fn(w, h, |x, y| {
        let a = 0.5 * (f64::from(x.wrapping_mul(40_503) % 1000) / 1000.0 - 0.5) as f32;
        let n = normal.get(x, y);
        Vec3::new(
            n.x * a.cos() - n.z * a.sin(),
            n.y,
            n.x * a.sin() + n.z * a.cos(),
        )
    });
    let fit = fit_layout(&depth, &label, Some(&normal), &LayoutOptions::default()).unwrap();
    assert!(fit.layout.manhattan, "{:?}", fit.wall_warnings);
    assert!(
        fit.wall_warnings
            .iter()
            .any(|w| w.contains("Manhattan room")),
        "{:?}",
        fit.wall_warnings
    );
    assert!(
        (4..=8).contains(&fit.layout.walls.len()),
        "{} walls: {:?}",
        fit.layout.walls.len(),
        fit.layout.walls
    );
    let worst = WallComparison::new(&fit.layout, &as_vec2(&corners)).worst_m();
    assert!(
        worst < 0.25,
        "worst wall {worst} m off: {:?}",
        fit.layout.walls
    );
}

#[test]
fn window_is_an_opening_of_its_wall() {
    let corners = rect(-2.0, -3.0, 2.5, 1.5);
    // Wall 0 runs from (−2, −3) to (2.5, −3), in front of the camera.
    let window = (0, [1.0, 2.5], [-0.3, 0.8]);
    let (depth, label, normal) = prism_room(&corners, -1.5, 1.2, 256, Some(window));
    let fit = fit_layout(&depth, &label, Some(&normal), &LayoutOptions::default()).unwrap();
    assert_eq!(fit.layout.openings.len(), 1, "{:?}", fit.layout.openings);
    let o = &fit.layout.openings[0];
    let (a, b) = fit.layout.wall(o.wall);
    assert!(
        (a.y + 3.0).abs() < 1e-3 && (b.y + 3.0).abs() < 1e-3,
        "on the front wall: {a} {b}"
    );
    // Along the fitted wall, which starts at the fitted corner (−2, −3).
    let start = a.x + 2.0;
    assert_eq!(o.kind, OpeningKind::Window);
    assert!(
        (o.along_m[0] + start - 1.0).abs() < 0.03 && (o.along_m[1] + start - 2.5).abs() < 0.03,
        "{o:?}"
    );
    assert!(
        (o.bottom_y + 0.3).abs() < 0.03 && (o.top_y - 0.8).abs() < 0.03,
        "{o:?}"
    );
}

/// A window label 15 cm square (a picture frame or a mirror's glint to a network) is no window.
#[test]
fn a_window_smaller_than_any_is_dropped() {
    let corners = rect(-2.0, -3.0, 2.5, 1.5);
    let fragment = (0, [1.0, 1.15], [0.2, 0.35]);
    let (depth, label, normal) = prism_room(&corners, -1.5, 1.2, 512, Some(fragment));
    assert!(label.data().contains(&nyu40::WINDOW));
    let fit = fit_layout(&depth, &label, Some(&normal), &LayoutOptions::default()).unwrap();
    assert!(fit.layout.openings.is_empty(), "{:?}", fit.layout.openings);
}

#[test]
fn too_few_labels_are_clear_errors() {
    let corners = rect(-2.0, -3.0, 2.5, 1.5);
    let (depth, label, normal) = prism_room(&corners, -1.5, 1.2, 32, None);
    let no_floor = label.map(|&l| if l == nyu40::FLOOR { nyu40::UNKNOWN } else { l });
    let err = fit_layout(&depth, &no_floor, Some(&normal), &LayoutOptions::default()).unwrap_err();
    assert!(
        matches!(err, RoomError::TooFewPixels { what: "floor", .. }),
        "{err}"
    );
    assert!(err.to_string().contains("floor"));
    let unknown = depth.map(|_| f32::NAN);
    assert!(fit_layout(&unknown, &label, Some(&normal), &LayoutOptions::default()).is_err());
    let flipped = label.map(|&l| match l {
        nyu40::FLOOR => nyu40::CEILING,
        nyu40::CEILING => nyu40::FLOOR,
        l => l,
    });
    let err = fit_layout(&depth, &flipped, Some(&normal), &LayoutOptions::default()).unwrap_err();
    assert!(err.to_string().contains("upside down"), "{err}");
}

#[test]
fn tiny_and_degenerate_inputs_do_not_panic() {
    let corners = rect(-2.0, -3.0, 2.5, 1.5);
    for h in [4, 8] {
        let (depth, label, normal) = prism_room(&corners, -1.5, 1.2, h, None);
        let _ = fit_layout(&depth, &label, Some(&normal), &LayoutOptions::default());
        let _ = fit_layout(&depth, &label, None, &LayoutOptions::default());
    }
    let (depth, label, _) = prism_room(&corners, -1.5, 1.2, 32, None);
    let bad_normals = Plane::filled(64, 32, Vec3::splat(f32::NAN));
    let fit = fit_layout(
        &depth,
        &label,
        Some(&bad_normals),
        &LayoutOptions::default(),
    )
    .unwrap();
    assert_eq!(fit.layout.walls.len(), 4, "normals from the trace");
}

/// Synthetic rooms of `vispi synth` (rectangles, L, T, U, Z and plus shapes): every wall the
/// camera sees within 2 cm, heights within 1 cm, and the true number of walls when all are seen.
#[test]
fn synthetic_rooms_within_two_centimetres() {
    let options = Options {
        samples_per_pixel: 1,
        bounces: 0,
        ..Options::new(Size {
            width: 512,
            height: 256,
        })
    };
    // Rooms 5 and 17 of seed 1 are not rectangles (8 and 6 walls; 17 hides a wall).
    for index in [0, 5, 17] {
        let sample = synthesize(room_seed(1, index), &options);
        let bundle = sample.bundle();
        let plan = &sample.truth.plan;
        let truth = polygon_from_grid(&plan.xs, &plan.zs, &plan.inside).unwrap();
        let fit = fit_layout(
            bundle.depth_m.as_ref().unwrap(),
            bundle.semantic.as_ref().unwrap(),
            bundle.normal.as_ref(),
            &LayoutOptions::default(),
        )
        .unwrap();
        let cmp = WallComparison::new(&fit.layout, &truth);
        assert!(cmp.worst_m() <= 0.02, "room {index}: {cmp:?}");
        if cmp.unseen() == 0 {
            assert_eq!(
                cmp.fitted_walls, cmp.true_walls,
                "room {index}: {:?}",
                fit.layout.walls
            );
        }
        assert!((fit.layout.floor_y - sample.truth.floor_y).abs() < 0.01);
        assert!((fit.layout.ceiling_y - sample.truth.ceiling_y).abs() < 0.01);
        if index != 0 {
            assert!(truth.len() > 4, "room {index} should not be a rectangle");
        }
    }
}

#[test]
fn what_the_mask_takes_away_is_no_wall() {
    // A wardrobe 0.6 m deep stands against the wall x = 2.5: its faces, labelled wall as a
    // network labels a wardrobe's front, would be fitted as a notch of the room.
    let room = rect(-2.0, -3.0, 2.5, 1.5);
    let with_wardrobe = vec![
        DVec2::new(-2.0, -3.0),
        DVec2::new(2.5, -3.0),
        DVec2::new(2.5, -1.0),
        DVec2::new(1.9, -1.0),
        DVec2::new(1.9, 0.0),
        DVec2::new(2.5, 0.0),
        DVec2::new(2.5, 1.5),
        DVec2::new(-2.0, 1.5),
    ];
    let (depth, label, normal) = prism_room(&with_wardrobe, -1.5, 1.2, 128, None);
    let (empty_depth, ..) = prism_room(&room, -1.5, 1.2, 128, None);
    // What goes: the pixels where the wardrobe is seen instead of the room.
    let mask = Plane::from_fn(256, 128, |x, y| {
        if (depth.get(x, y) - empty_depth.get(x, y)).abs() > 0.01 {
            255
        } else {
            0
        }
    });
    let options = LayoutOptions::default();
    let notched = fit_layout(&depth, &label, Some(&normal), &options).unwrap();
    assert_eq!(notched.layout.walls.len(), 8, "{:?}", notched.layout.walls);
    let without = labels_without(&label, Some(&mask));
    let fit = fit_layout(&depth, &without, Some(&normal), &options).unwrap();
    let cmp = WallComparison::new(&fit.layout, &as_vec2(&room));
    assert_eq!(cmp.fitted_walls, 4, "{:?}", fit.layout.walls);
    assert!(cmp.worst_m() < 0.02, "{cmp:?}");
    // No mask: the labels as they are; a mask of another size is resampled.
    assert!(matches!(
        labels_without(&label, None),
        std::borrow::Cow::Borrowed(_)
    ));
    let small = Plane::from_fn(64, 32, |x, y| mask.get(4 * x + 2, 4 * y + 2));
    let resampled = labels_without(&label, Some(&small));
    let unknown = |l: &Plane<u8>| l.data().iter().filter(|&&v| v == nyu40::UNKNOWN).count();
    assert!(unknown(&resampled).abs_diff(unknown(&without)) < unknown(&without) / 4);
}

use std::f64::consts::{FRAC_PI_2, PI};

use glam::{DVec3, Vec3};
use proptest::prelude::*;

use super::*;

const W: u32 = 1024;
const H: u32 = 512;

fn eq() -> Equirect {
    Equirect::new(W, H).unwrap()
}

/// The exact ray of a pixel from the mapping's formulas (the module's docs), written out independently.
fn design_dir(x: u32, y: u32) -> DVec3 {
    let u = (f64::from(x) + 0.5) / f64::from(W);
    let v = (f64::from(y) + 0.5) / f64::from(H);
    let lon = 2.0 * PI * (u - 0.5);
    let lat = PI * (0.5 - v);
    DVec3::new(lon.sin() * lat.cos(), lat.sin(), -lon.cos() * lat.cos())
}

fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
    (a - b).length() < tol
}

#[test]
fn key_columns_and_rows_point_where_design_md_says() {
    let eq = eq();
    // Half a pixel of longitude and latitude: the pixel centre is offset from the axis by this.
    let half_pixel = PI / f64::from(W);
    let row = H / 2; // just below the horizon: latitude −half a pixel
    let cases = [
        (0, DVec3::Z),         // column 0: the seam behind the viewer, +Z
        (W / 4, -DVec3::X),    // column W/4: −X
        (W / 2, -DVec3::Z),    // column W/2: −Z (Bevy's forward)
        (3 * W / 4, DVec3::X), // column 3W/4: +X
    ];
    for (x, axis) in cases {
        let d = eq.dir_from_pixel_f64(x, row);
        assert!(close(d, design_dir(x, row), 1e-12), "column {x}: {d}");
        assert!(
            close(d, axis, 2.0 * half_pixel),
            "column {x}: {d} is not near {axis}"
        );
        // The pixel centre sits half a pixel past the axis, to the right (growing longitude),
        // and half a pixel below the horizon.
        let expected_lon = 2.0 * PI * ((f64::from(x) + 0.5) / f64::from(W) - 0.5);
        assert!((d.x.atan2(-d.z) - expected_lon).abs() < 1e-12);
        assert!(
            (d.y.asin() + PI / f64::from(2 * H)).abs() < 1e-12,
            "row {row}: {d}"
        );
    }
    // Row 0 looks (nearly) straight up, row H−1 straight down, at every column.
    for x in [0, W / 4, W / 2, 3 * W / 4, W - 1] {
        let top = eq.dir_from_pixel_f64(x, 0);
        let bottom = eq.dir_from_pixel_f64(x, H - 1);
        assert!(
            (top.y - (FRAC_PI_2 - PI / f64::from(2 * H)).sin()).abs() < 1e-12,
            "{top}"
        );
        assert!(
            (bottom.y + (FRAC_PI_2 - PI / f64::from(2 * H)).sin()).abs() < 1e-12,
            "{bottom}"
        );
        assert!(top.y > 0.99998 && bottom.y < -0.99998);
    }
}

#[test]
fn axes_map_to_the_expected_pixels() {
    let eq = eq();
    assert_eq!(eq.pixel_from_dir(-DVec3::Z), (W / 2, H / 2));
    assert_eq!(eq.pixel_from_dir(DVec3::X), (3 * W / 4, H / 2));
    assert_eq!(eq.pixel_from_dir(-DVec3::X), (W / 4, H / 2));
    assert_eq!(eq.pixel_from_dir(DVec3::Z), (0, H / 2));
    assert_eq!(eq.pixel_from_dir(DVec3::Y).1, 0);
    assert_eq!(eq.pixel_from_dir(-DVec3::Y).1, H - 1);
    // Degenerate inputs stay inside the image.
    assert_eq!(eq.pixel_from_dir(DVec3::ZERO), (W / 2, H / 2));
    let (x, y) = eq.pixel_from_dir(DVec3::new(0.0, 0.0, -0.0));
    assert!(x < W && y < H);
}

#[test]
fn world_points_round_trip_through_depth() {
    let eq = eq();
    for (x, y, depth) in [
        (0, 0, 1.0f32),
        (17, 300, 3.25),
        (W - 1, H - 1, 0.01),
        (600, 200, 40.0),
    ] {
        let p = eq.world_from_pixel(x, y, depth);
        assert!((p.length() - depth).abs() < 1e-5 * depth.max(1.0));
        let ((px, py), d) = eq.pixel_and_depth_from_world(p).unwrap();
        assert_eq!((px, py), (x, y));
        assert!((d - depth).abs() < 1e-5 * depth.max(1.0));
    }
    assert!(eq.pixel_and_depth_from_world(Vec3::ZERO).is_none());
}

#[test]
fn solid_angles_sum_to_the_sphere_and_shrink_at_the_poles() {
    let eq = eq();
    let total: f64 = (0..H).map(|y| eq.pixel_solid_angle(y) * f64::from(W)).sum();
    assert!((total - 4.0 * PI).abs() < 1e-9, "{total}");
    let horizon = eq.pixel_solid_angle(H / 2);
    let pole = eq.pixel_solid_angle(0);
    assert!(pole < horizon / 200.0, "{pole} vs {horizon}");
    assert_eq!(eq.pixel_solid_angle(3), eq.pixel_solid_angle(H - 4));
}

#[test]
fn only_two_to_one_sizes_are_equirect() {
    assert!(Equirect::new(2, 1).is_some());
    assert!(Equirect::new(1000, 600).is_none());
    assert!(Equirect::new(0, 0).is_none());
    assert!(Equirect::new(u32::MAX, u32::MAX / 2).is_none());
}

#[test]
fn bilinear_wraps_in_longitude_and_clamps_at_the_poles() {
    // A plane whose value is its column index, and one whose value is its row index.
    let cols = Plane::from_fn(8, 4, |x, _| x as f32);
    let rows = Plane::from_fn(8, 4, |_, y| y as f32);
    assert_eq!(sample_bilinear(&cols, 2.0, 1.0), 2.0);
    assert_eq!(sample_bilinear(&cols, 2.25, 1.0), 2.25);
    // Between the last column and the first across the seam.
    assert!((sample_bilinear(&cols, 7.5, 1.0) - 3.5).abs() < 1e-6);
    assert!((sample_bilinear(&cols, -0.5, 1.0) - 3.5).abs() < 1e-6);
    assert!((sample_bilinear(&cols, 15.0, 1.0) - 7.0).abs() < 1e-6);
    // Beyond the poles the edge rows hold.
    assert_eq!(sample_bilinear(&rows, 3.0, -5.0), 0.0);
    assert_eq!(sample_bilinear(&rows, 3.0, 9.0), 3.0);
    assert_eq!(sample_bilinear(&rows, 3.0, 1.5), 1.5);
    // NaN coordinates do not panic.
    assert!(sample_bilinear(&rows, f64::NAN, f64::NAN).is_finite());
    // Direction sampling lands on the right pixel.
    let eq8 = Equirect::new(8, 4).unwrap();
    let d = eq8.dir_from_pixel_f64(5, 2);
    assert!((sample_dir(&cols, d) - 5.0).abs() < 1e-4);
    let v = Plane::from_fn(8, 4, |x, y| Vec3::new(x as f32, y as f32, 1.0));
    assert!((sample_bilinear(&v, 1.5, 2.0) - Vec3::new(1.5, 2.0, 1.0)).length() < 1e-6);
}

proptest! {
    #[test]
    fn direction_pixel_round_trip(x in 0u32..W, y in 0u32..H) {
        let eq = eq();
        let d = eq.dir_from_pixel_f64(x, y);
        prop_assert!((d.length() - 1.0).abs() < 1e-12);
        prop_assert_eq!(eq.pixel_from_dir(d), (x, y));
        let (px, py) = eq.continuous_from_dir(d);
        prop_assert!((px - f64::from(x)).abs() < 1e-6 && (py - f64::from(y)).abs() < 1e-6);
    }

    #[test]
    fn uv_round_trip_for_any_direction(x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0, scale in 1e-6f64..1e6) {
        let d = DVec3::new(x, y, z);
        prop_assume!(d.length() > 1e-3);
        let (u, v) = uv_from_dir(d * scale);
        prop_assert!((0.0..1.0).contains(&u) && (0.0..=1.0).contains(&v));
        prop_assert!(close(dir_from_uv(u, v), d.normalize_or_zero(), 1e-9));
    }
}

use std::f64::consts::PI;

use super::*;
use crate::fixtures::{BoxRoom, write_s3d};

const W: u32 = 256;

/// Structured3D's own projection (`misc/panorama.py`, `xyz_2_coorxy`), written out from its
/// formulas: `u = atan2(x, y)`, `v = −atan(z / √(x² + y²))`, pixel = (u/2π + ½)W, (v/π + ½)H.
fn s3d_pixel(p: DVec3, w: u32, h: u32) -> (f64, f64) {
    let u = p.x.atan2(p.y);
    let v = -(p.z / (p.x * p.x + p.y * p.y).sqrt()).atan();
    (
        (u / (2.0 * PI) + 0.5) * f64::from(w),
        (v / PI + 0.5) * f64::from(h),
    )
}

#[test]
fn structured3d_pixels_are_ours_with_axes_renamed() {
    // Our direction d, expressed in Structured3D's axes ((x, y, z)_S3D = (x, −z, y)_VISPI), must
    // project to the same pixel under Structured3D's formula.
    let eq = Equirect::new(W, W / 2).unwrap();
    for (x, y) in [
        (0, 10),
        (W / 4, 64),
        (W / 2, 64),
        (3 * W / 4, 30),
        (W - 1, 127),
        (100, 0),
    ] {
        let d = eq.dir_from_pixel_f64(x, y);
        let s3d = DVec3::new(d.x, -d.z, d.y);
        let (px, py) = s3d_pixel(s3d, eq.width, eq.height);
        assert!((px - (f64::from(x) + 0.5)).abs() < 1e-6, "column {x}: {px}");
        assert!((py - (f64::from(y) + 0.5)).abs() < 1e-6, "row {y}: {py}");
    }
}

fn check_import(frame: NormalFrame, name: &str) {
    let room = BoxRoom::default();
    let tmp = tempfile::Builder::new().prefix(name).tempdir().unwrap();
    let dir = tmp.path().to_owned();
    write_s3d(&room, &dir, W, frame).unwrap();
    let import = import(&dir, Lighting::Raw).unwrap();
    let truth = room.render(W);
    let b = &import.bundle;
    let check = import.normal_frame.as_ref().unwrap();
    assert_eq!(check.frame, frame, "detected {}", check.frame);
    assert!(check.agreement > 0.95, "{}", check.agreement);
    let floor = check.floor_normal.unwrap();
    assert!((floor - Vec3::Y).length() < 0.02, "{floor}");
    let (depth, true_depth) = (b.depth_m.as_ref().unwrap(), truth.depth_m.as_ref().unwrap());
    for (d, t) in depth.data().iter().zip(true_depth.data()) {
        assert!((d - t).abs() <= 0.0005 + 1e-6, "depth {d} vs {t}");
    }
    for (n, t) in b
        .normal
        .as_ref()
        .unwrap()
        .data()
        .iter()
        .zip(truth.normal.as_ref().unwrap().data())
    {
        assert!((*n - *t).length() < 0.02, "normal {n} vs {t}");
    }
    assert_eq!(b.semantic, truth.semantic);
    assert_eq!(b.mask, truth.mask);
    assert_eq!(b.rgb, truth.rgb);
    assert_eq!(b.empty, truth.empty);
    assert_eq!(b.albedo, truth.albedo);
}

#[test]
fn import_recovers_every_signal_in_the_documented_frame() {
    check_import(NormalFrame::DOCUMENTED, "documented");
}

#[test]
fn import_detects_a_world_frame_too() {
    // Normals stored as Structured3D world xyz (z up): ours = (R, B, −G).
    let world = NormalFrame {
        axis: [0, 2, 1],
        sign: [1, 1, -1],
    };
    check_import(world, "world");
}

#[test]
fn normals_that_match_no_frame_are_refused() {
    let tmp = tempfile::Builder::new().prefix("noise").tempdir().unwrap();
    let dir = tmp.path().to_owned();
    write_s3d(&BoxRoom::default(), &dir, W, NormalFrame::DOCUMENTED).unwrap();
    // Overwrite the normals with a pattern unrelated to the geometry.
    let noise = image::RgbImage::from_fn(W, W / 2, |x, y| {
        let h = (x.wrapping_mul(2_654_435_761) ^ y.wrapping_mul(40_503)) as u8;
        image::Rgb([h, h.wrapping_mul(7), h.wrapping_mul(13)])
    });
    noise.save(dir.join("empty/normal.png")).unwrap();
    let err = import(&dir, Lighting::Raw).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("normal.png") && msg.contains("no axis order"),
        "{msg}"
    );
}

#[test]
fn semantic_colours_map_back_to_ids_and_strangers_are_refused() {
    let tmp = tempfile::Builder::new()
        .prefix("colours")
        .tempdir()
        .unwrap();
    let dir = tmp.path().to_owned();
    let room = BoxRoom::default();
    write_s3d(&room, &dir, W, NormalFrame::DOCUMENTED).unwrap();
    let ids = room.render(W).semantic.unwrap();
    let coloured = image::RgbImage::from_fn(W, W / 2, |x, y| {
        image::Rgb(NYU40_PALETTE[usize::from(ids.get(x, y))])
    });
    coloured.save(dir.join("empty/semantic.png")).unwrap();
    let labels = read_labels(&dir.join("empty/semantic.png")).unwrap();
    assert_eq!(labels, ids);
    let mut stranger = coloured;
    stranger.put_pixel(5, 6, image::Rgb([1, 2, 3]));
    stranger.save(dir.join("empty/semantic.png")).unwrap();
    let msg = read_labels(&dir.join("empty/semantic.png"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("(5, 6)") && msg.contains("[1, 2, 3]"), "{msg}");
}

#[test]
fn missing_parts_are_named() {
    let tmp = tempfile::Builder::new()
        .prefix("missing")
        .tempdir()
        .unwrap();
    let dir = tmp.path().to_owned();
    let msg = import(&dir, Lighting::Raw).unwrap_err().to_string();
    assert!(msg.contains("full") && msg.contains("import-s3d"), "{msg}");
    write_s3d(&BoxRoom::default(), &dir, W, NormalFrame::DOCUMENTED).unwrap();
    std::fs::remove_file(dir.join("empty/depth.png")).unwrap();
    let msg = import(&dir, Lighting::Raw).unwrap_err().to_string();
    assert!(
        msg.contains("empty/depth.png") && msg.contains("depth"),
        "{msg}"
    );
    let msg = import(&dir, Lighting::Warm).unwrap_err().to_string();
    assert!(msg.contains("rgb_warmlight.png"), "{msg}");
}

#[test]
fn all_48_frames_are_distinct_and_documented_is_one_of_them() {
    let frames = NormalFrame::all();
    assert_eq!(frames.len(), 48);
    for (i, a) in frames.iter().enumerate() {
        for b in &frames[i + 1..] {
            assert_ne!(a, b);
        }
    }
    assert!(frames.contains(&NormalFrame::DOCUMENTED));
    // Documented: R = look-at (our −Z), G = up (+Y), B = left (−X).
    let stored = DVec3::new(0.1, 0.2, 0.3);
    assert_eq!(
        NormalFrame::DOCUMENTED.apply(stored),
        DVec3::new(-0.3, 0.2, -0.1)
    );
}

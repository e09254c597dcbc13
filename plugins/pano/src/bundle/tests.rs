use super::*;
use crate::Blame as _;
use crate::fixtures::BoxRoom;

#[test]
fn every_signal_round_trips_bit_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = BundleDir::open(tmp.path()).unwrap();
    let mut bundle = BoxRoom::default().render(64);
    // Unknown depth of every kind survives the round trip as it was written.
    let depth = bundle.depth_m.as_mut().unwrap();
    depth.set(0, 0, f32::NAN);
    depth.set(1, 0, f32::INFINITY);
    depth.set(2, 0, 0.0);
    depth.set(3, 0, -1.5);
    // Coloured shading is stored as R,G,B.
    bundle
        .shading
        .as_mut()
        .unwrap()
        .set(5, 5, Vec3::new(0.1, 0.2, 0.3));
    bundle.save(&dir).unwrap();
    let loaded = Bundle::load_all(&dir).unwrap();
    assert_eq!(loaded.signals(), Signal::ALL.to_vec());
    let (a, b) = (
        loaded.depth_m.as_ref().unwrap(),
        bundle.depth_m.as_ref().unwrap(),
    );
    for (x, y) in a.data().iter().zip(b.data()) {
        assert!(
            x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
            "{x} vs {y}"
        );
    }
    assert_eq!(loaded.rgb, bundle.rgb);
    assert_eq!(loaded.empty, bundle.empty);
    assert_eq!(loaded.normal, bundle.normal);
    assert_eq!(loaded.albedo, bundle.albedo);
    assert_eq!(loaded.shading, bundle.shading);
    assert_eq!(loaded.semantic, bundle.semantic);
    assert_eq!(loaded.mask, bundle.mask);
    // No temporary files are left behind.
    let names: Vec<String> = std::fs::read_dir(dir.root())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
}

#[test]
fn grey_shading_is_stored_as_one_channel() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = BundleDir::open(tmp.path()).unwrap();
    let bundle = Bundle {
        shading: Some(Plane::filled(8, 4, Vec3::splat(0.5))),
        ..Bundle::default()
    };
    bundle.save(&dir).unwrap();
    let y = image_io::read_exr_channels(&dir.path(Signal::Shading), &[&["Y"]]).unwrap();
    assert_eq!(y[0].data(), &[0.5; 32]);
}

#[test]
fn an_inconsistent_bundle_is_refused_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = BundleDir::open(tmp.path()).unwrap();
    let bundle = Bundle {
        rgb: Some(Plane::filled(16, 8, [1, 2, 3])),
        mask: Some(Plane::filled(8, 4, 0)),
        ..Bundle::default()
    };
    let err = bundle.save(&dir).unwrap_err().to_string();
    assert!(
        err.contains("mask.png is 8×4 but") && err.contains("rgb.png is 16×8"),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(dir.root()).unwrap().count(), 0);
    let not_equirect = Bundle {
        rgb: Some(Plane::filled(10, 6, [0; 3])),
        ..Bundle::default()
    };
    let err = not_equirect.save(&dir).unwrap_err().to_string();
    assert!(err.contains("10×6") && err.contains("12×6"), "{err}");
}

#[test]
fn load_names_the_missing_file_and_the_step() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = BundleDir::open(tmp.path()).unwrap();
    Bundle {
        rgb: Some(Plane::filled(8, 4, [9; 3])),
        ..Bundle::default()
    }
    .save(&dir)
    .unwrap();
    let err = Bundle::load(&dir, "fit-lights", &[Signal::Rgb, Signal::Depth], &[]).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("depth.exr is missing; fit-lights needs the depth"),
        "{msg}"
    );
    assert!(err.is_bad_input());
    // What is only wanted may be absent.
    let b = Bundle::load(&dir, "x", &[Signal::Rgb], &[Signal::Mask]).unwrap();
    assert_eq!(b.signals(), vec![Signal::Rgb]);
}

#[test]
fn jpeg_panoramas_are_read_as_rgb() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().to_owned();
    image::RgbImage::from_pixel(32, 16, image::Rgb([200, 100, 50]))
        .save(root.join("rgb.jpg"))
        .unwrap();
    let dir = BundleDir::open(&root).unwrap();
    assert_eq!(dir.find(Signal::Rgb), Some(root.join("rgb.jpg")));
    let b = Bundle::load(&dir, "x", &[Signal::Rgb], &[]).unwrap();
    let p = b.rgb.unwrap().get(3, 3);
    assert!(
        p.iter()
            .zip([200, 100, 50])
            .all(|(a, b)| a.abs_diff(b) <= 3),
        "{p:?}"
    );
}

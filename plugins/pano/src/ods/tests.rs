use super::*;

/// The round room (`fixtures::round_room_hit`) with a stripe texture on every surface and the
/// pole brighter than everything.
fn trace(origin: DVec3, dir: DVec3, pole_m: f64) -> f32 {
    let (t, pole) = crate::fixtures::round_room_hit(origin, dir, pole_m);
    if pole {
        return 1.0;
    }
    let p = origin + dir * t;
    (0.3 + 0.1 * (p.x * 9.0).sin() * (p.z * 7.0).cos() + 0.05 * (p.y * 11.0).sin()) as f32
}

/// Each tile's image traced from its own origin.
fn render_tiles(tiling: &Tiling, pole_m: f64) -> Vec<Plane<f32>> {
    tiling
        .tiles
        .iter()
        .map(|t| {
            Plane::from_fn(t.width, t.height, |x, y| {
                trace(t.origin, t.dir_of(x, y), pole_m)
            })
        })
        .collect()
}

/// Both eyes traced exactly, ray by ray, left on top.
fn exact(ods: &Ods, pole_m: f64) -> Plane<f32> {
    let eq = ods.eye();
    Plane::from_fn(eq.width, 2 * eq.height, |x, y| {
        let (eye, y) = if y < eq.height {
            (Eye::Left, y)
        } else {
            (Eye::Right, y - eq.height)
        };
        let lon = TAU * ((f64::from(x) + 0.5) / f64::from(eq.width) - 0.5);
        let lat = PI * (0.5 - (f64::from(y) + 0.5) / f64::from(eq.height));
        let (origin, dir) = ods.ray(eye, lon, lat);
        trace(origin, dir, pole_m)
    })
}

/// The pole's centre column in row `y` of `image`, continuous: the centroid of how far each pixel
/// stands out above the brightest the room gets (0.45), so a pixel the pole half covers counts
/// half.
fn pole_column(image: &Plane<f32>, y: u32) -> f64 {
    let (mut sum, mut weight) = (0.0, 0.0);
    for x in 0..image.width() {
        let w = f64::from((image.get(x, y) - 0.45).max(0.0));
        sum += w * f64::from(x);
        weight += w;
    }
    assert!(weight > 0.0, "no pole in row {y}");
    sum / weight
}

#[test]
fn sizes_distances_and_strips_are_checked() {
    for (w, h) in [
        (4096, 2048),
        (15, 15),
        (17, 17),
        (0, 0),
        (8, 8),
        (32768, 32768),
    ] {
        assert_eq!(
            Ods::new(w, h, 64.0),
            Err(OdsError::Size {
                width: w,
                height: h
            })
        );
    }
    let message = Ods::new(4096, 2048, 64.0).unwrap_err().to_string();
    assert!(message.contains("4096×2048") && message.contains("height equals its width"));
    for ipd in [-1.0, f64::NAN, f64::INFINITY, 1000.5] {
        assert!(
            matches!(Ods::new(64, 64, ipd), Err(OdsError::Ipd(_))),
            "{ipd}"
        );
    }
    let ods = Ods::new(64, 64, 64.0).unwrap();
    for strip in [0.0, 0.5, f64::NAN, -3.0] {
        assert!(
            matches!(ods.tiles(strip), Err(OdsError::Strip(_))),
            "{strip}"
        );
    }
    let tiling = ods.tiles(8.0).unwrap();
    assert!(matches!(
        tiling.assemble::<f32>(&[]),
        Err(OdsError::Images { found: 0, .. })
    ));
}

#[test]
fn the_separation_fades_smoothly_to_the_poles() {
    let ods = Ods::new(64, 64, 64.0).unwrap();
    assert_eq!(ods.fade(0.0), 1.0);
    assert_eq!(ods.fade(MERGE_FROM), 1.0);
    assert_eq!(ods.fade(-MERGE_TO), 0.0);
    assert_eq!(ods.fade(FRAC_PI_2), 0.0);
    let mid = 0.5 * (MERGE_FROM + MERGE_TO);
    assert!((ods.fade(mid) - 0.5).abs() < 1e-12);
    // Monotone, continuous.
    let mut last = 1.0;
    for i in 0..=1000 {
        let g = ods.fade(FRAC_PI_2 * f64::from(i) / 1000.0);
        assert!(g <= last && last - g < 0.02);
        last = g;
    }
    // Rays: the eyes on opposite sides, at the circle, across the view direction.
    for (lon, lat) in [(0.0, 0.0), (1.0, 0.3), (-2.5, -0.9), (3.0, 1.2)] {
        let (l, d) = ods.ray(Eye::Left, lon, lat);
        let (r, d2) = ods.ray(Eye::Right, lon, lat);
        assert!((d - d2).length() < 1e-15 && (d.length() - 1.0).abs() < 1e-12);
        assert!((l + r).length() < 1e-15);
        assert!((l.length() - 0.032 * ods.fade(lat)).abs() < 1e-12);
        assert!(
            l.dot(d).abs() < 1e-12,
            "the eye is beside the ray, not ahead of it"
        );
        // The left eye is to the left: seen from above, d × (r − l) points up.
        if ods.fade(lat) > 0.0 {
            assert!(DVec3::new(d.x, 0.0, d.z).cross(r - l).y < 0.0);
        }
    }
}

#[test]
fn rows_cover_the_sphere_and_every_pixel_falls_inside_its_tile() {
    for (width, ipd, strip) in [
        (16, 64.0, 1.0),
        (64, 64.0, 8.0),
        (256, 0.0, 16.0),
        (512, 120.0, 4.0),
    ] {
        let ods = Ods::new(width, width, ipd).unwrap();
        let rows = ods.rows();
        assert_eq!(rows[0].0, FRAC_PI_2);
        assert_eq!(rows.last().map(|r| r.1), Some(-FRAC_PI_2));
        for pair in rows.windows(2) {
            assert!((pair[0].1 - pair[1].0).abs() < 1e-12, "rows meet: {pair:?}");
            assert!(pair[0].0 > pair[0].1);
        }
        let tiling = ods.tiles(strip).unwrap();
        let eq = ods.eye();
        for eye in [Eye::Left, Eye::Right] {
            for y in 0..eq.height {
                for x in 0..eq.width {
                    let tile = &tiling.tiles[tiling.tile_of(eye, x, y)];
                    assert!(tile.eye.is_none() || tile.eye == Some(eye));
                    let (px, py) = tile.pixel_of(eq.dir_from_pixel_f64(x, y)).unwrap();
                    let (w, h) = (f64::from(tile.width), f64::from(tile.height));
                    assert!(
                        px >= 0.0 && py >= 0.0 && px <= w - 1.0 && py <= h - 1.0,
                        "{width} px, pixel ({x}, {y}) at ({px:.2}, {py:.2}) of {w}×{h}"
                    );
                }
            }
        }
        // Square pixels, and directions come back from their pixels.
        for tile in &tiling.tiles {
            let ratio = tile.tan_x / tile.tan_y * f64::from(tile.height) / f64::from(tile.width);
            assert!((ratio - 1.0).abs() < 1e-9);
            let (px, py) = tile.pixel_of(tile.dir_of(1, tile.height - 2)).unwrap();
            assert!((px - 1.0).abs() < 1e-9 && (py - f64::from(tile.height - 2)).abs() < 1e-9);
            assert!((tile.forward.dot(tile.up)).abs() < 1e-12);
        }
        eprintln!(
            "{width} {strip}: {} tiles, ratio {}",
            tiling.tiles.len(),
            tiling.pixel_ratio()
        );
        if width >= 256 {
            assert!(tiling.pixel_ratio() < 2.0, "{}", tiling.pixel_ratio());
        }
    }
}

#[test]
fn without_separation_the_halves_are_one_picture_seen_from_the_centre() {
    let ods = Ods::new(128, 128, 0.0).unwrap();
    let tiling = ods.tiles(8.0).unwrap();
    assert!(
        tiling
            .tiles
            .iter()
            .all(|t| t.eye.is_none() && t.origin == DVec3::ZERO)
    );
    let both = tiling.assemble(&render_tiles(&tiling, 1.0)).unwrap();
    let h = 64;
    for y in 0..h {
        for x in 0..128 {
            assert_eq!(both.get(x, y), both.get(x, y + h));
        }
    }
}

#[test]
fn a_pole_at_a_known_distance_shows_the_ods_disparity() {
    let width = 1024;
    let ods = Ods::new(width, width, 64.0).unwrap();
    let tiling = ods.tiles(8.0).unwrap();
    for pole_m in [0.8, 1.5] {
        let both = tiling.assemble(&render_tiles(&tiling, pole_m)).unwrap();
        let (w, h) = (f64::from(width), width / 2);
        let pixel = TAU / w;
        // At the equator and up the pole, below the ceiling (1.2 m up) and the fade.
        for y in [h / 2, h / 2 - 60] {
            let left = pole_column(&both, y);
            let right = pole_column(&both, y + h);
            let measured = (left - right) * pixel;
            let expected = disparity(ods.radius_m, pole_m);
            assert!(
                (measured - expected).abs() < 1.0 * pixel,
                "{pole_m} m, row {y}: {measured:.5} rad against {expected:.5}"
            );
            // The left eye sees it to the right of the centre column, the right eye to the left.
            assert!(left > w / 2.0 && right < w / 2.0);
        }
    }
}

#[test]
fn strips_of_eight_pixels_match_the_exact_projection_at_the_seams() {
    // The tiles against a ray per pixel: what remains is the bilinear resampling and, at the
    // seams, each strip's single eye point.
    let ods = Ods::new(512, 512, 64.0).unwrap();
    let truth = exact(&ods, 1.0);
    let mut worst = Vec::new();
    for strip in [2.0, 8.0, 32.0] {
        let tiling = ods.tiles(strip).unwrap();
        let both = tiling.assemble(&render_tiles(&tiling, 1.0)).unwrap();
        let errors: Vec<f32> = both
            .data()
            .iter()
            .zip(truth.data())
            .map(|(a, b)| (a - b).abs())
            .collect();
        let mean = errors.iter().sum::<f32>() / errors.len() as f32;
        worst.push(mean);
    }
    assert!(worst[0] < 0.004 && worst[1] < 0.004, "{worst:?}");
    assert!(worst[2] > worst[0], "wider strips err more: {worst:?}");
}

//! The fill on rooms with known textures: a tiled floor keeps its period, striped walls keep
//! their stripes and the skirting its height, the result is a function of the seed; masks are
//! read, checked and combined.

use glam::{DVec3, Vec2};
use pano::{Equirect, Plane};
use room::Layout;
use room::planar::{Surface, hit};

use crate::canvas::{Canvas, Texel};
use crate::fill::{self, FillMethod, FillOptions};
use crate::mask::{self, MaskMode};
use crate::planes::{RemovalOptions, remove};

/// Tiles of the floor, metres.
const TILE_M: f64 = 0.3;
/// Stripes of the walls, metres along the wall.
const STRIPE_M: f64 = 0.25;
/// Skirting height, metres above the floor.
const SKIRTING_M: f64 = 0.12;

fn layout() -> Layout {
    Layout::rect(Vec2::new(-2.0, -1.6), Vec2::new(2.4, 2.1), -1.5, 1.1)
}

/// The colour of the room at a world point on `surface`.
fn texture(layout: &Layout, surface: Surface, p: DVec3, along_m: f64) -> [f32; 3] {
    match surface {
        Surface::Floor => {
            let (i, j) = ((p.x / TILE_M).floor() as i64, (p.z / TILE_M).floor() as i64);
            let (fx, fz) = (p.x / TILE_M - i as f64, p.z / TILE_M - j as f64);
            if fx < 0.06 || fz < 0.06 {
                [200.0, 200.0, 190.0]
            } else if (i + j).rem_euclid(2) == 0 {
                [150.0, 60.0, 40.0]
            } else {
                [60.0, 90.0, 140.0]
            }
        }
        Surface::Ceiling => [235.0, 235.0, 230.0],
        Surface::Wall(_) => {
            if p.y < f64::from(layout.floor_y) + SKIRTING_M {
                [40.0, 30.0, 25.0]
            } else if (along_m / STRIPE_M).floor() as i64 % 2 == 0 {
                [210.0, 190.0, 120.0]
            } else {
                [120.0, 150.0, 110.0]
            }
        }
    }
}

/// The room's panorama, `height × 2·height`, and each pixel's surface and world point.
fn render(layout: &Layout, height: u32) -> (Plane<[u8; 3]>, Vec<(Surface, DVec3)>) {
    render_with(layout, height, texture)
}

/// [`render`] with another texture.
fn render_with(
    layout: &Layout,
    height: u32,
    texture: impl Fn(&Layout, Surface, DVec3, f64) -> [f32; 3],
) -> (Plane<[u8; 3]>, Vec<(Surface, DVec3)>) {
    let eq = Equirect {
        width: 2 * height,
        height,
    };
    let mut where_ = Vec::new();
    // 4 × 4 samples a pixel, like a camera's anti-aliasing; the centre ray says where it is.
    let photo = Plane::from_fn(eq.width, height, |x, y| {
        let dir = eq.dir_from_pixel_f64(x, y);
        let h = hit(layout, dir).expect("the camera is inside the room");
        where_.push((h.surface, dir * h.t));
        let mut sum = [0.0f32; 3];
        for k in 0..16 {
            let (sx, sy) = (
                f64::from(k % 4) / 4.0 - 0.375,
                f64::from(k / 4) / 4.0 - 0.375,
            );
            let dir = eq.dir_from_continuous(f64::from(x) + sx, f64::from(y) + sy);
            let h = hit(layout, dir).expect("the camera is inside the room");
            let c = texture(layout, h.surface, dir * h.t, h.along_m);
            for i in 0..3 {
                sum[i] += c[i] / 16.0;
            }
        }
        sum.map(|v| v.round() as u8)
    });
    (photo, where_)
}

/// The mask of the pixels (of a `2·height × height` panorama) whose surface and point `keep`
/// accepts.
fn mask_where(
    where_: &[(Surface, DVec3)],
    height: u32,
    keep: impl Fn(&(Surface, DVec3)) -> bool,
) -> Plane<bool> {
    Plane::from_vec(2 * height, height, where_.iter().map(keep).collect()).expect("size")
}

/// `remove` with the default options and no empty-room signals.
fn remove_plainly(
    photo: &Plane<[u8; 3]>,
    mask: &Plane<bool>,
    layout: Option<&Layout>,
) -> crate::Removal {
    remove(photo, mask, None, layout, None, &RemovalOptions::default())
}

/// With `VISPI_DEBUG_DIR` set, writes `image` there to look at.
fn debug_png(name: &str, image: &Plane<[u8; 3]>) {
    if let Ok(dir) = std::env::var("VISPI_DEBUG_DIR") {
        let path = std::path::Path::new(&dir).join(format!("{name}.png"));
        pano::image_io::write_rgb8_png(&path, image, pano::image_io::Compression::Fast).ok();
    }
}

/// Mean absolute difference over the marked pixels, per channel.
fn error(a: &Plane<[u8; 3]>, b: &Plane<[u8; 3]>, mask: &Plane<bool>) -> f64 {
    let (mut sum, mut n) = (0.0, 0.0);
    for ((p, q), &m) in a.data().iter().zip(b.data()).zip(mask.data()) {
        if m {
            for c in 0..3 {
                sum += (f64::from(p[c]) - f64::from(q[c])).abs();
            }
            n += 3.0;
        }
    }
    sum / n
}

/// The same removal with the fill replaced by a smooth one: what a fill that invents no
/// texture gets.
fn smooth_error(photo: &Plane<[u8; 3]>, mask: &Plane<bool>) -> f64 {
    let (w, h) = photo.size();
    let mut c = Canvas::void(w as usize, h as usize);
    for (i, (p, &m)) in photo.data().iter().zip(mask.data()).enumerate() {
        c.rgb[i] = p.map(f32::from);
        c.texel[i] = if m { Texel::Hole } else { Texel::Known };
    }
    fill::smooth_fill(&mut c);
    let smooth = Plane::from_vec(w, h, c.rgb.iter().map(|p| p.map(|v| v as u8)).collect())
        .expect("same size");
    error(&smooth, photo, mask)
}

#[test]
fn a_tiled_floor_keeps_its_period() {
    let layout = layout();
    let (photo, where_) = render(&layout, 256);
    // A 0.9 m square of floor, not aligned with the tiles.
    let mask = mask_where(&where_, 256, |&(s, p)| {
        s == Surface::Floor && (0.55..1.45).contains(&p.x) && (0.2..1.1).contains(&p.z)
    });
    let masked = mask.data().iter().filter(|&&m| m).count();
    assert!(masked > 500, "the square covers {masked} pixels");
    let mut hidden = photo.clone();
    for (p, &m) in hidden.data_mut().iter_mut().zip(mask.data()) {
        if m {
            *p = [128, 128, 128];
        }
    }
    let removal = remove_plainly(&hidden, &mask, Some(&layout));
    let ours = error(&removal.empty, &photo, &mask);
    let smooth = smooth_error(&photo, &mask);
    debug_png("floor-fill", &removal.empty);
    assert_eq!(removal.report.canvases.len(), 1, "{:?}", removal.report);
    assert_eq!(removal.report.canvases[0].fill.method, FillMethod::Exemplar);
    // The tiles' colours differ by ~90 per channel: a fill off by half a tile errs by ~45.
    assert!(
        ours < 0.45 * smooth && ours < 16.0,
        "mean error {ours:.1} (smooth fill {smooth:.1})"
    );
    // Outside the mask nothing changed.
    for ((a, b), &m) in removal
        .empty
        .data()
        .iter()
        .zip(hidden.data())
        .zip(mask.data())
    {
        if !m {
            assert_eq!(a, b);
        }
    }
}

#[test]
fn striped_walls_keep_their_stripes_and_the_skirting_its_height() {
    let layout = layout();
    let (photo, where_) = render(&layout, 256);
    // The lower part of the wall at x = 2.4 (to the camera's right), floor to 0.9 m up.
    let mask = mask_where(&where_, 256, |&(s, p)| {
        matches!(s, Surface::Wall(_)) && p.x > 2.39 && (-0.2..0.5).contains(&p.z) && p.y < -0.6
    });
    let masked = mask.data().iter().filter(|&&m| m).count();
    assert!(masked > 300, "the patch covers {masked} pixels");
    let removal = remove_plainly(&photo, &mask, Some(&layout));
    debug_png("wall-fill", &removal.empty);
    let ours = error(&removal.empty, &photo, &mask);
    let smooth = smooth_error(&photo, &mask);
    assert!(
        ours < 0.35 * smooth && ours < 15.0,
        "mean error {ours:.1} (smooth fill {smooth:.1})"
    );
    // The skirting's pixels inside the mask stay dark, the wall's above it stay light.
    let (mut skirting, mut above) = ((0.0, 0.0), (0.0, 0.0));
    for (i, &(_, p)) in where_.iter().enumerate() {
        if !mask.data()[i] {
            continue;
        }
        let v = removal.empty.data()[i]
            .iter()
            .map(|&c| f64::from(c))
            .sum::<f64>()
            / 3.0;
        let height = p.y - f64::from(layout.floor_y);
        if height < SKIRTING_M - 0.03 {
            skirting = (skirting.0 + v, skirting.1 + 1.0);
        } else if height > SKIRTING_M + 0.03 {
            above = (above.0 + v, above.1 + 1.0);
        }
    }
    let (skirting, above) = (skirting.0 / skirting.1, above.0 / above.1);
    assert!(
        skirting < 60.0 && above > 120.0,
        "skirting {skirting:.0}, above {above:.0}"
    );
}

#[test]
fn a_wall_band_hidden_all_round_takes_the_wall_above_not_what_shows_at_its_height() {
    // A bed, a desk and a wardrobe in a row hide every wall from 0.2 m to 1 m up, except a red
    // curtain that runs from floor to ceiling: the only wall at those heights that shows.
    let layout = layout();
    let curtain = |s: Surface, p: DVec3| {
        matches!(s, Surface::Wall(_)) && p.x > 2.39 && (0.8..1.2).contains(&p.z)
    };
    let (photo, where_) = render_with(&layout, 256, |l, s, p, along| {
        if curtain(s, p) {
            [200.0, 30.0, 30.0]
        } else {
            texture(l, s, p, along)
        }
    });
    let band = |p: DVec3| (0.2..1.0).contains(&(p.y - f64::from(layout.floor_y)));
    let mask = mask_where(&where_, 256, |&(s, p)| {
        matches!(s, Surface::Wall(_)) && band(p) && !curtain(s, p)
    });
    let removal = remove_plainly(&photo, &mask, Some(&layout));
    debug_png("wall-band", &removal.empty);
    let masked: Vec<usize> = (0..where_.len()).filter(|&i| mask.data()[i]).collect();
    let red = masked
        .iter()
        .filter(|&&i| {
            let [r, g, _] = removal.empty.data()[i];
            r > 150 && g < 90
        })
        .count();
    assert!(
        red * 50 < masked.len(),
        "{red} of {} masked pixels are the curtain's red",
        masked.len()
    );
    let ours = error(&removal.empty, &photo, &mask);
    assert!(ours < 25.0, "mean error {ours:.1}");
}

#[test]
fn a_door_the_labels_mark_is_not_copied_beside_it() {
    // A wardrobe stands against the wall right of a brown door, and the layout (from lines, as
    // on photos) has no opening there: only the network's labels say it is a door.
    let layout = layout();
    let door = |s: Surface, p: DVec3| {
        matches!(s, Surface::Wall(_))
            && p.x > 2.39
            && (0.2..1.0).contains(&p.z)
            && p.y < f64::from(layout.floor_y) + 2.0
    };
    let (photo, where_) = render_with(&layout, 256, |l, s, p, along| {
        if door(s, p) {
            // Panels: a darker line every 0.2 m across the door.
            if (p.z / 0.2).fract() < 0.15 {
                [70.0, 40.0, 20.0]
            } else {
                [120.0, 70.0, 35.0]
            }
        } else {
            texture(l, s, p, along)
        }
    });
    let mask = mask_where(&where_, 256, |&(s, p)| {
        matches!(s, Surface::Wall(_))
            && p.x > 2.39
            && (1.0..1.8).contains(&p.z)
            && p.y < f64::from(layout.floor_y) + 2.2
    });
    let labels = Plane::from_vec(
        512,
        256,
        where_
            .iter()
            .map(|&(s, p)| if door(s, p) { pano::nyu40::DOOR } else { 1 })
            .collect(),
    )
    .expect("size");
    let masked: Vec<usize> = (0..where_.len()).filter(|&i| mask.data()[i]).collect();
    let brown = |empty: &Plane<[u8; 3]>| {
        masked
            .iter()
            .filter(|&&i| {
                let [r, g, b] = empty.data()[i].map(i32::from);
                r > g + 30 && g > b + 15 && r < 150
            })
            .count()
    };
    let options = RemovalOptions::default();
    let unlabelled = remove(&photo, &mask, None, Some(&layout), None, &options);
    let labelled = remove(&photo, &mask, Some(&labels), Some(&layout), None, &options);
    debug_png("door-unlabelled", &unlabelled.empty);
    debug_png("door-labelled", &labelled.empty);
    let (before, after) = (brown(&unlabelled.empty), brown(&labelled.empty));
    eprintln!(
        "door-brown masked pixels: {before} unlabelled, {after} labelled of {}",
        masked.len()
    );
    assert!(
        after * 50 < masked.len(),
        "{after} of {} masked pixels are the door's brown",
        masked.len()
    );
    assert!(
        after * 4 < before,
        "the labels take the door out of the sources: {before} -> {after}"
    );
}

/// Mean squared difference of luminance between horizontal and vertical neighbours that are
/// both marked.
fn gradient_energy(image: &Plane<[u8; 3]>, mask: &Plane<bool>) -> f64 {
    let (w, h) = image.size();
    let y = |x: u32, yy: u32| {
        let p = image.get(x, yy).map(f64::from);
        0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]
    };
    let (mut sum, mut n) = (0.0, 0.0);
    for yy in 0..h - 1 {
        for x in 0..w - 1 {
            for (bx, by) in [(x + 1, yy), (x, yy + 1)] {
                if mask.get(x, yy) && mask.get(bx, by) {
                    sum += (y(x, yy) - y(bx, by)).powi(2);
                    n += 1.0;
                }
            }
        }
    }
    sum / n
}

#[test]
fn a_noisy_photo_keeps_its_grain() {
    // A camera's (or a path tracer's) noise, pixel by pixel: the fill's resamplings would
    // smooth it away where the photo's own grain is not given back.
    let layout = layout();
    let (mut photo, where_) = render(&layout, 256);
    for (i, p) in photo.data_mut().iter_mut().enumerate() {
        let noise = ((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 59) as i16 - 16;
        *p = p.map(|c| (i16::from(c) + noise).clamp(0, 255) as u8);
    }
    let mask = mask_where(&where_, 256, |&(s, p)| {
        s == Surface::Floor && (0.4..1.4).contains(&p.x) && (0.2..1.2).contains(&p.z)
    });
    let removal = remove_plainly(&photo, &mask, Some(&layout));
    debug_png("noisy-floor", &removal.empty);
    let (ours, truth) = (
        gradient_energy(&removal.empty, &mask),
        gradient_energy(&photo, &mask),
    );
    // Without the grain given back 0.57 of it is left; with it 0.75 (bilinear at the source
    // averages some of a pixel's noise with its neighbours'; nearest pixels would keep it all,
    // but overshoot on the benchmark's rooms and cost their SSIM, see the crate's README).
    assert!(
        (0.7..1.25).contains(&(ours / truth)),
        "gradient energy {ours:.1} against the photo's {truth:.1}"
    );
}

#[test]
fn the_fill_is_a_function_of_the_seed() {
    let layout = layout();
    let (photo, where_) = render(&layout, 128);
    let mask = mask_where(&where_, 128, |&(s, p)| {
        s == Surface::Floor && (0.3..1.3).contains(&p.x) && p.z > 0.4
    });
    let run = |seed| {
        let options = RemovalOptions {
            fill: FillOptions {
                seed,
                ..FillOptions::default()
            },
            ..RemovalOptions::default()
        };
        remove(&photo, &mask, None, Some(&layout), None, &options).empty
    };
    let a = run(7);
    assert_eq!(a.data(), run(7).data(), "the same seed, the same room");
    // On one thread too: the bands, not the threads, draw the random numbers.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    assert_eq!(a.data(), pool.install(|| run(7)).data());
    assert_ne!(a.data(), run(8).data(), "another seed draws other patches");
}

#[test]
fn without_a_layout_the_panorama_is_filled_in_place() {
    let layout = layout();
    let (photo, where_) = render(&layout, 128);
    let mask = mask_where(&where_, 128, |&(s, p)| {
        s == Surface::Floor && (0.3..1.0).contains(&p.x) && p.z > 0.4
    });
    let removal = remove_plainly(&photo, &mask, None);
    assert!(!removal.report.planar);
    assert_eq!(removal.report.canvases[0].surface, "panorama");
    assert_eq!(
        removal.report.canvases[0].pixels,
        mask.data().iter().filter(|&&m| m).count()
    );
}

#[test]
fn fills_at_the_edges() {
    // Nothing to fill.
    let mut c = Canvas::void(16, 16);
    c.texel.fill(Texel::Known);
    assert_eq!(
        fill::fill(&mut c, &FillOptions::default()).method,
        FillMethod::Nothing
    );
    // No whole known patch: smooth, from the known texels' mean.
    let mut c = Canvas::void(16, 16);
    for i in 0..256 {
        c.texel[i] = if i % 3 == 0 {
            Texel::Known
        } else {
            Texel::Hole
        };
        c.rgb[i] = [100.0, 50.0, 25.0];
    }
    for i in (0..256).filter(|i| i % 3 != 0) {
        c.rgb[i] = [f32::NAN; 3];
    }
    assert_eq!(
        fill::fill(&mut c, &FillOptions::default()).method,
        FillMethod::Smooth
    );
    for p in &c.rgb {
        assert!(
            (p[0] - 100.0).abs() < 1e-3 && (p[2] - 25.0).abs() < 1e-3,
            "{p:?}"
        );
    }
    // All holes, nothing known: smooth, and finite.
    let mut c = Canvas::void(8, 8);
    c.texel.fill(Texel::Hole);
    fill::fill(&mut c, &FillOptions::default());
    assert!(c.rgb.iter().all(|p| p.iter().all(|v| v.is_finite())));
    // An empty mask changes nothing, at the photo's size or another (taken at the nearest
    // pixel: a 1×1 mask).
    let (photo, _) = render(&layout(), 32);
    for none in [Plane::filled(64, 32, false), Plane::filled(1, 1, false)] {
        let removal = remove_plainly(&photo, &none, Some(&layout()));
        assert_eq!(removal.empty.data(), photo.data());
        assert!(removal.report.canvases.is_empty());
    }
}

fn write_mask(
    dir: &std::path::Path,
    name: &str,
    w: u32,
    h: u32,
    f: impl Fn(u32, u32) -> u8,
) -> std::path::PathBuf {
    let path = dir.join(name);
    pano::image_io::write_gray8_png(&path, &Plane::from_fn(w, h, f)).expect("write");
    path
}

#[test]
fn user_masks_are_checked_resampled_and_combined() {
    let dir = std::env::temp_dir().join(format!("vispi-removal-mask-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    // Any size of the photo's aspect: 100×50 onto 400×200, marked where x < 25.
    let path = write_mask(
        &dir,
        "small.png",
        100,
        50,
        |x, _| if x < 25 { 255 } else { 0 },
    );
    let m = mask::read_user_mask(&path, 400, 200).expect("a good mask");
    assert_eq!(m.size(), (400, 200));
    assert!(m.get(50, 100) > 0.99 && m.get(150, 100) < 0.01);
    // Bigger than the photo: area mean.
    let path = write_mask(
        &dir,
        "big.png",
        800,
        400,
        |x, _| if x < 200 { 255 } else { 0 },
    );
    let m = mask::read_user_mask(&path, 400, 200).expect("a good mask");
    assert!(m.get(90, 10) > 0.99 && m.get(110, 10) < 0.01);
    // Wrong aspect, nothing marked, everything marked: refused, naming the file.
    for (name, w, h, v, expected) in [
        ("square.png", 64, 64, 255u8, "aspect"),
        ("black.png", 64, 32, 0, "marks nothing"),
        ("white.png", 64, 32, 255, "whole photo"),
    ] {
        let path = write_mask(&dir, name, w, h, |x, _| {
            if x == 0 && name == "square.png" { 0 } else { v }
        });
        let e = mask::read_user_mask(&path, 400, 200)
            .expect_err(name)
            .to_string();
        assert!(e.contains(name) && e.contains(expected), "{e}");
    }
    // Combining: add unites, replace keeps only the user's; both grow.
    let network = Plane::from_fn(40, 20, |x, _| if x == 30 { 200 } else { 10 });
    let user = Plane::from_fn(40, 20, |x, _| if x == 5 { 1.0 } else { 0.0 });
    let add = mask::combine(Some(&network), Some(&user), MaskMode::Add, 1, 0).expect("mask");
    assert!(add.get(5, 3) && add.get(29, 3) && add.get(31, 3) && !add.get(20, 3));
    let replace =
        mask::combine(Some(&network), Some(&user), MaskMode::Replace, 1, 0).expect("mask");
    assert!(replace.get(5, 3) && !replace.get(30, 3));
    assert!(mask::combine(None, None, MaskMode::Add, 1, 1).is_none());
    // Growing wraps in longitude.
    let edge = Plane::from_fn(40, 20, |x, _| x == 0);
    assert!(mask::grow(&edge, 2).get(38, 0));
    // Where a hand-drawn mask starts: the network's kept suggestion grown as a removal grows
    // it, and the user's marks as they are (they grow when used), united or replaced.
    let (w, h) = (512, 256);
    let bundle = pano::Bundle {
        rgb: Some(Plane::filled(w, h, [90, 90, 90])),
        mask: Some(Plane::filled(w, h, 255)),
        ..pano::Bundle::default()
    };
    assert!(
        crate::bundle::what_goes(&dir, &pano::Bundle::default(), None)
            .expect("no photo is no error")
            .is_none()
    );
    let from_bundle = crate::bundle::what_goes(&dir, &bundle, None).expect("its own mask");
    assert_eq!(mask::share(&from_bundle.expect("a mask")), 1.0);
    write_mask(&dir, crate::bundle::NETWORK_MASK_FILE, w, h, |x, _| {
        if x == 300 { 255 } else { 0 }
    });
    let user = crate::bundle::UserMask {
        path: write_mask(
            &dir,
            "user.png",
            w,
            h,
            |x, _| if x == 100 { 255 } else { 0 },
        ),
        mode: MaskMode::Add,
    };
    let grow = mask::grow_radii(w, Some(crate::bundle::DEFAULT_MODEL_WIDTH)).0;
    let added = crate::bundle::what_goes(&dir, &bundle, Some(&user))
        .expect("good masks")
        .expect("a mask");
    assert!(added.get(300 + grow, 9) && !added.get(301 + grow, 9));
    assert!(added.get(100, 9) && !added.get(101, 9) && !added.get(99, 9));
    let replaced = crate::bundle::UserMask {
        mode: MaskMode::Replace,
        ..user
    };
    let alone = crate::bundle::what_goes(&dir, &bundle, Some(&replaced))
        .expect("good masks")
        .expect("a mask");
    assert!(alone.get(100, 9) && !alone.get(300, 9));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn shadows_of_what_goes_are_lifted_unless_the_empty_room_has_them() {
    let layout = layout();
    let (truth, where_) = render(&layout, 256);
    let (x0, x1, z0, z1) = (0.55, 1.45, 0.2, 1.1);
    let outside = |p: DVec3| {
        let dx = (x0 - p.x).max(p.x - x1).max(0.0);
        let dz = (z0 - p.z).max(p.z - z1).max(0.0);
        (dx * dx + dz * dz).sqrt()
    };
    let floor = |i: usize| where_[i].0 == Surface::Floor;
    let mask = Plane::from_vec(
        512,
        256,
        (0..where_.len())
            .map(|i| floor(i) && outside(where_[i].1) == 0.0)
            .collect(),
    )
    .expect("size");
    // The removed object's shadow: the floor within 0.25 m of it at 55 % of its light.
    let shadowed: Vec<bool> = (0..where_.len())
        .map(|i| floor(i) && !mask.data()[i] && (0.02..0.25).contains(&outside(where_[i].1)))
        .collect();
    let darken = |c: u8| {
        let lin = pano::colour::linear_from_srgb8(c) * 0.55;
        pano::colour::srgb8_from_linear(lin)
    };
    let mut photo = truth.clone();
    for (p, &s) in photo.data_mut().iter_mut().zip(&shadowed) {
        if s {
            *p = p.map(darken);
        }
    }
    let linear = |p: [u8; 3]| p.map(pano::colour::linear_from_srgb8);
    let remaining = |empty: &Plane<[u8; 3]>| {
        let (mut left, mut was) = (0.0, 0.0);
        for i in (0..where_.len()).filter(|&i| shadowed[i]) {
            let (t, e, p) = (
                linear(truth.data()[i]),
                linear(empty.data()[i]),
                linear(photo.data()[i]),
            );
            for c in 0..3 {
                left += (t[c] - e[c]).abs();
                was += (t[c] - p[c]).abs();
            }
        }
        left / was
    };
    let with_room = |room| {
        remove(
            &photo,
            &mask,
            None,
            Some(&layout),
            Some(room),
            &RemovalOptions::default(),
        )
    };
    // The empty room is lit evenly: the darkening is the object's shadow, lifted.
    let lit = Plane::filled(512, 256, glam::Vec3::ONE);
    let room = crate::EmptyRoom {
        albedo: &truth,
        shading: &lit,
    };
    let removal = with_room(room);
    let left = remaining(&removal.empty);
    let floor_report = &removal.report.canvases[0];
    assert!(floor_report.lifted_pixels > 100, "{floor_report:?}");
    assert!(left < 0.35, "{:.0} % of the shadow remains", 100.0 * left);
    // Away from the mask nothing is touched, tiles and all.
    for i in (0..where_.len()).filter(|&i| floor(i) && outside(where_[i].1) > 0.6) {
        assert_eq!(removal.empty.data()[i], photo.data()[i]);
    }
    // The empty room's own shading darkens there too (a corner's shade, say): kept.
    let shade = Plane::from_vec(
        512,
        256,
        shadowed
            .iter()
            .map(|&s| glam::Vec3::splat(if s { 0.55 } else { 1.0 }))
            .collect(),
    )
    .expect("size");
    let room = crate::EmptyRoom {
        albedo: &truth,
        shading: &shade,
    };
    let removal = with_room(room);
    assert!(
        remaining(&removal.empty) > 0.9,
        "a shade of the empty room was lifted"
    );
    // A shading of NaN and infinities, and a black albedo: nothing is lifted, nothing breaks.
    let broken = Plane::from_fn(512, 256, |x, _| {
        glam::Vec3::splat(if x % 2 == 0 { f32::NAN } else { f32::INFINITY })
    });
    let black = Plane::filled(512, 256, [0u8; 3]);
    for (albedo, shading) in [(&truth, &broken), (&black, &lit)] {
        let room = crate::EmptyRoom { albedo, shading };
        let removal = with_room(room);
        assert_eq!(removal.report.canvases[0].lifted_pixels, 0);
    }
}

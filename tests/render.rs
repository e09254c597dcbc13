//! End-to-end runs of `vispi render` on software Vulkan: the restaged panorama of a scene with
//! no furniture is the photograph again (which checks the six faces' orientation and the
//! cube-to-equirect step), furniture and its shadows change the picture, and bad input is
//! answered with exit code 2 and the file at fault.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

mod common;

use std::path::{Path, PathBuf};

use common::{Scratch, assert_bad_input, vispi};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A scene of the demo bundle in `dir` with `furniture` (RON list entries).
fn demo_scene(dir: &Path, furniture: &str) -> String {
    let text = format!(
        "(version: 1, source: {:?}, furniture: [{furniture}])",
        repo("assets/bundles/demo")
    );
    let path = dir.join("scene.ron");
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

fn read_rgb(path: &str) -> image::RgbImage {
    image::open(path).unwrap().to_rgb8()
}

/// `vispi render SCENE --view VIEW --size SIZE` into `dir/name`, read back.
fn render_view(dir: &Scratch, scene: &str, view: &str, size: &str, name: &str) -> image::RgbImage {
    render_with(dir, scene, &["--view", view, "--size", size], name)
}

/// `vispi render SCENE ARGS…` into `dir/name`, which must succeed, read back.
fn render_with(dir: &Scratch, scene: &str, args: &[&str], name: &str) -> image::RgbImage {
    let out = dir.path(name);
    let mut all = vec!["render", scene];
    all.extend_from_slice(args);
    all.extend_from_slice(&["-o", &out]);
    let run = vispi(&all);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    eprintln!("{}", run.stdout.trim());
    read_rgb(&out)
}

#[test]
fn an_empty_scene_renders_back_to_its_photograph_as_a_panorama() {
    let dir = Scratch::new("render-pano");
    let scene = demo_scene(&dir, "");
    let out = dir.path("pano.png");
    let run = vispi(&[
        "render", &scene, "--view", "pano", "--size", "512x256", "-o", &out,
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    let got = read_rgb(&out);
    assert_eq!(got.dimensions(), (512, 256));
    let photo = read_rgb(repo("assets/bundles/demo/empty.png").to_str().unwrap());
    assert_eq!(photo.dimensions(), (512, 256));
    // Rows near the poles resample the cube's corners most; the body of the panorama must be
    // the photograph within resampling.
    let (mut sum, mut n, mut far) = (0u64, 0u64, 0u64);
    for y in 16..240 {
        for x in 0..512 {
            for k in 0..3 {
                let d = (i32::from(got.get_pixel(x, y)[k]) - i32::from(photo.get_pixel(x, y)[k]))
                    .unsigned_abs();
                sum += u64::from(d);
                n += 1;
                far += u64::from(d > 24);
            }
        }
    }
    let mean = sum as f64 / n as f64;
    let far = far as f64 / n as f64;
    eprintln!(
        "mean |Δ| {mean:.2} codes, {:.2} % past 24 codes",
        far * 100.0
    );
    assert!(mean < 4.0, "mean difference {mean:.2} codes");
    assert!(
        far < 0.02,
        "{:.2} % of channels differ by more than 24 codes",
        far * 100.0
    );
}

#[test]
fn furniture_darkens_the_floor_near_it_and_leaves_the_rest_of_the_photo() {
    let dir = Scratch::new("render-views");
    let pano = |scene: &str, name: &str| render_view(&dir, scene, "pano", "256x128", name);
    let empty = pano(&demo_scene(&dir, ""), "plain.png");
    // A sideboard on the floor 2 m from the centre along +X (azimuth 90°, column 192 of 256).
    let sideboard = format!(
        "(asset: {:?}, translation_m: (2.0, -1.68, 0.0), rotation_deg: (0.0, -90.0, 0.0))",
        repo("assets/furniture/sideboard.glb")
    );
    let staged_scene = demo_scene(&dir, &sideboard);
    let staged = pano(&staged_scene, "staged.png");
    let luma = |p: &image::Rgb<u8>| f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2]);
    // The ceiling (top quarter) keeps the photo exactly.
    for y in 0..32 {
        for x in 0..256 {
            assert_eq!(
                empty.get_pixel(x, y),
                staged.get_pixel(x, y),
                "ceiling pixel ({x}, {y})"
            );
        }
    }
    // The floor just in front of the piece (rows 94-98: 0.2-0.4 m from it, towards the camera)
    // is darker, its contact shadow; the floor across the room (azimuth −90°) is not touched.
    let mean_luma = |img: &image::RgbImage, xs: std::ops::Range<u32>, ys: std::ops::Range<u32>| {
        let n = (xs.len() * ys.len()) as f64;
        let mut sum = 0.0;
        for y in ys.clone() {
            for x in xs.clone() {
                sum += luma(img.get_pixel(x, y));
            }
        }
        sum / n
    };
    let near = (
        mean_luma(&staged, 184..200, 94..99),
        mean_luma(&empty, 184..200, 94..99),
    );
    let far = (
        mean_luma(&staged, 56..72, 94..99),
        mean_luma(&empty, 56..72, 94..99),
    );
    eprintln!(
        "floor by the piece {:.1} -> {:.1}, across the room {:.1} -> {:.1}",
        near.1, near.0, far.1, far.0
    );
    assert!(
        near.0 < 0.95 * near.1,
        "the floor by the piece darkens: {near:?}"
    );
    assert!(
        (far.0 - far.1).abs() < 0.002 * far.1,
        "the floor across the room stays: {far:?}"
    );
    for view in ["camera", "top", "front", "side"] {
        let out = dir.path(&format!("{view}.png"));
        let run = vispi(&[
            "render",
            &staged_scene,
            "--view",
            view,
            "--size",
            "160x90",
            "-o",
            &out,
        ]);
        assert_eq!(run.code, 0, "{view}: {}{}", run.stdout, run.stderr);
        assert_eq!(read_rgb(&out).dimensions(), (160, 90));
    }
}

#[test]
fn bad_input_is_answered_with_the_file_at_fault() {
    let dir = Scratch::new("render-bad");
    let missing = dir.path("no-such-scene.ron");
    assert_bad_input(&vispi(&["render", &missing]), &["no-such-scene.ron"]);
    let broken = dir.path("broken.ron");
    std::fs::write(&broken, "(version: 1, source: \"x\", furnture: [])").unwrap();
    assert_bad_input(&vispi(&["render", &broken]), &["broken.ron", "1:"]);
    let no_source = dir.path("no-source.ron");
    std::fs::write(&no_source, "(version: 1, source: \"gone\")").unwrap();
    assert_bad_input(&vispi(&["render", &no_source]), &["gone"]);
    let scene = demo_scene(&dir, "");
    assert_bad_input(
        &vispi(&["render", &scene, "-o", &dir.path("out.jpg")]),
        &["out.jpg", ".png or .exr"],
    );
    let run = vispi(&["render", &scene, "--size", "1280"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("WIDTHxHEIGHT"), "{}", run.stderr);
    assert_bad_input(
        &vispi(&["render", &scene, "--size", "1x1", "-o", &dir.path("o.png")]),
        &["1×1"],
    );
}

/// `--view stereo`: the first camera for two eyes side by side. The right eye sits right of the
/// left, so what it sees is shifted left: its half matches the left half moved by a few pixels
/// leftwards better than unmoved, and better than moved the wrong way.
#[test]
fn stereo_puts_the_right_eye_to_the_right() {
    let dir = Scratch::new("render-stereo");
    let out = dir.path("stereo.png");
    let scene = repo("scenes/demo.ron");
    let run = vispi(&[
        "render",
        scene.to_str().unwrap(),
        "--view",
        "stereo",
        "--size",
        "512x192",
        "-o",
        &out,
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    let img = read_rgb(&out);
    assert_eq!(img.dimensions(), (512, 192));
    let err = |d: i32| {
        let (mut sum, mut n) = (0u64, 0u64);
        for y in 0..192 {
            for x in 8..248 {
                let l = img.get_pixel((x + d) as u32, y);
                let r = img.get_pixel(256 + x as u32, y);
                for k in 0..3 {
                    sum += u64::from((i32::from(l[k]) - i32::from(r[k])).unsigned_abs());
                    n += 1;
                }
            }
        }
        sum as f64 / n as f64
    };
    let errors: Vec<f64> = (-4..=4).map(err).collect();
    eprintln!("left(x + d) vs right(x), d = -4..4: {errors:.2?}");
    let best = (-4..=4)
        .zip(&errors)
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(d, _)| d)
        .unwrap();
    assert!(
        best > 0,
        "the eyes' images are shifted by {best} px: {errors:.2?}"
    );
    assert!(
        err(0) > 0.2,
        "the two eyes see the same picture: {errors:.2?}"
    );
    assert!(err(-best) > err(best), "{errors:.2?}");
}

/// A rug on the planar floor is seen whole from above: in the top view every pixel of its
/// footprint changes, where on the bumpy depth mesh parts of it sank under the floor.
#[test]
fn a_rug_on_the_planar_floor_is_seen_whole_from_above() {
    let dir = Scratch::new("render-rug");
    let top = |furniture: &str, name: &str| {
        let scene = demo_scene(&dir, furniture);
        let text = std::fs::read_to_string(&scene).unwrap();
        std::fs::write(
            &scene,
            text.replacen("(version: 1,", "(version: 1, geometry: planar,", 1),
        )
        .unwrap();
        render_view(&dir, &scene, "top", "320x320", name)
    };
    let layout = room_layout();
    let rug = format!(
        "(asset: {:?}, translation_m: (0.5, {}, 0.3))",
        repo("assets/furniture/rug.glb"),
        layout.floor_y
    );
    let (bare, staged) = (top("", "bare.png"), top(&rug, "rug.png"));
    // The top view frames the layout's box with an 8 % margin, +X to the right and +Z down: the
    // rug's footprint in pixels, two pixels in from its edges, must have changed throughout.
    let (w, h) = bare.dimensions();
    let (lo, hi) = layout.walls.iter().fold(
        (
            pano::glam::Vec2::splat(f32::INFINITY),
            pano::glam::Vec2::splat(f32::NEG_INFINITY),
        ),
        |(lo, hi), &c| (lo.min(c), hi.max(c)),
    );
    let centre = (lo + hi) / 2.0;
    let metres_per_px = (hi - lo).max_element() * 1.08 / h as f32;
    let (rug_lo, rug_hi) = furniture::Model::load(&repo("assets/furniture/rug.glb"))
        .unwrap()
        .bounds();
    let px = |x: f32| ((x - centre.x) / metres_per_px + w as f32 / 2.0) as i64;
    let py = |z: f32| ((z - centre.y) / metres_per_px + h as f32 / 2.0) as i64;
    let (x0, x1) = (px(0.5 + rug_lo.x) + 2, px(0.5 + rug_hi.x) - 2);
    let (y0, y1) = (py(0.3 + rug_lo.z) + 2, py(0.3 + rug_hi.z) - 2);
    assert!(
        x1 > x0 + 10 && y1 > y0 + 10,
        "the rug is {x0}..{x1} × {y0}..{y1}"
    );
    let (mut inside, mut seen) = (0, 0);
    for y in y0..=y1 {
        for x in x0..=x1 {
            inside += 1;
            let (x, y) = (x as u32, y as u32);
            seen += usize::from(bare.get_pixel(x, y) != staged.get_pixel(x, y));
        }
    }
    eprintln!("rug: {seen} of {inside} pixels of its footprint seen");
    assert_eq!(seen, inside, "parts of the rug are hidden under the floor");
}

/// The demo bundle's layout as `vispi room` finds it.
fn room_layout() -> room::Layout {
    let dir = Scratch::new("render-rug-room");
    let run = vispi(&[
        "room",
        repo("assets/bundles/demo").to_str().unwrap(),
        "-o",
        &dir.path(""),
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    room::build::read_layout(Path::new(&dir.path("layout.ron"))).unwrap()
}

/// The furnished demo scene as a 360° panorama has no pure-black pixel where the empty room's
/// panorama is lit (issue 21: the unlit sides of pieces and the room under them were black).
#[test]
fn a_staged_room_has_no_black_where_the_empty_one_is_lit() {
    let dir = Scratch::new("render-black");
    let pano = |scene: &str, name: &str| render_view(&dir, scene, "pano", "512x256", name);
    let empty = pano(&demo_scene(&dir, ""), "empty.png");
    let staged = pano(repo("scenes/demo.ron").to_str().unwrap(), "staged.png");
    let black = |p: &image::Rgb<u8>| p.0 == [0, 0, 0];
    let lit = empty.pixels().filter(|p| !black(p)).count();
    let blackened = empty
        .pixels()
        .zip(staged.pixels())
        .filter(|(e, s)| !black(e) && black(s))
        .count();
    let changed = empty
        .pixels()
        .zip(staged.pixels())
        .filter(|(e, s)| e != s)
        .count();
    eprintln!("{blackened} of {lit} lit pixels turned black; {changed} changed");
    assert!(changed > lit / 20, "the furniture is not in the picture");
    assert_eq!(blackened, 0);
}

/// Issue 23, item 3: the quality levels render. Fast leaves out the shadows: the sideboard no
/// longer darkens the floor in front of it, so a staged room at fast quality is the empty
/// room's photograph on the floor there; the furniture is still drawn.
#[test]
fn the_fast_quality_renders_without_the_shadows() {
    let dir = Scratch::new("render-quality");
    let sideboard = format!(
        "(asset: {:?}, translation_m: (2.0, -1.68, 0.0), rotation_deg: (0.0, -90.0, 0.0))",
        repo("assets/furniture/sideboard.glb")
    );
    let empty = render_view(&dir, &demo_scene(&dir, ""), "pano", "256x128", "plain.png");
    let staged = demo_scene(&dir, &sideboard);
    let shot = |quality: &str| {
        let out = dir.path(&format!("{quality}.png"));
        let args = ["render", &staged, "--view", "pano", "--size", "256x128"];
        let run = vispi(&[&args[..], &["--quality", quality, "-o", &out]].concat());
        assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
        read_rgb(&out)
    };
    let (full, fast) = (shot("full"), shot("fast"));
    let luma = |img: &image::RgbImage, xs: std::ops::Range<u32>, ys: std::ops::Range<u32>| {
        let mut sum = 0.0;
        for y in ys.clone() {
            for x in xs.clone() {
                let p = img.get_pixel(x, y);
                sum += f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2]);
            }
        }
        sum / (xs.len() * ys.len()) as f64
    };
    // The floor in front of the piece (as in the test above): darker at full quality only.
    let (plain, lit, shadowed) = (
        luma(&empty, 184..200, 94..99),
        luma(&fast, 184..200, 94..99),
        luma(&full, 184..200, 94..99),
    );
    assert!(shadowed < 0.95 * plain, "{shadowed} vs {plain}");
    assert!((lit - plain).abs() < 0.01 * plain, "{lit} vs {plain}");
    // The piece itself (columns 175–208, rows 78–92) is drawn at both.
    let piece = |img: &image::RgbImage| luma(img, 186..198, 80..90);
    assert!(
        (piece(&fast) - luma(&empty, 186..198, 80..90)).abs() > 10.0,
        "no sideboard at fast quality"
    );
    assert!((piece(&full) - piece(&fast)).abs() < 0.5 * piece(&full));
    let run = vispi(&["render", &staged, "--quality", "best"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
}

/// `vispi render SCENE --view ods --size WxW --ipd-mm IPD` into `dir/name`, read back.
fn render_ods(dir: &Scratch, scene: &str, width: u32, ipd_mm: &str, name: &str) -> image::RgbImage {
    let size = format!("{width}x{width}");
    let args = ["--view", "ods", "--size", &size, "--ipd-mm", ipd_mm];
    let img = render_with(dir, scene, &args, name);
    assert_eq!(img.dimensions(), (width, width));
    img
}

/// The mean absolute difference of two images' codes over `rows` (all columns), with image
/// `b` read `rows_b_from` rows lower than `a`.
fn mean_diff(
    a: &image::RgbImage,
    b: &image::RgbImage,
    rows: std::ops::Range<u32>,
    b_from: u32,
) -> f64 {
    let (mut sum, mut n) = (0u64, 0u64);
    for y in rows {
        for x in 0..a.width() {
            let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y + b_from));
            for k in 0..3 {
                sum += u64::from((i32::from(p[k]) - i32::from(q[k])).unsigned_abs());
                n += 1;
            }
        }
    }
    sum as f64 / n.max(1) as f64
}

/// The shift `d` (sub-pixel, by a parabola through the best three) for which row band `rows`
/// of `a` read at `x + d` best matches `b` at `x`, over columns `xs`.
fn best_shift(
    a: &image::RgbImage,
    b: &image::RgbImage,
    rows: std::ops::Range<u32>,
    xs: std::ops::Range<i32>,
) -> f64 {
    let err = |d: i32| {
        let mut sum = 0u64;
        for y in rows.clone() {
            for x in xs.clone() {
                let (p, q) = (a.get_pixel((x + d) as u32, y), b.get_pixel(x as u32, y));
                for k in 0..3 {
                    sum += u64::from((i32::from(p[k]) - i32::from(q[k])).unsigned_abs());
                }
            }
        }
        sum as f64
    };
    let errors: Vec<f64> = (-24..=24).map(err).collect();
    let (i, _) = errors
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .unwrap();
    let i = i.clamp(1, errors.len() - 2);
    let (l, c, r) = (errors[i - 1], errors[i], errors[i + 1]);
    let offset = if l + r - 2.0 * c > 0.0 {
        0.5 * (l - r) / (l + r - 2.0 * c)
    } else {
        0.0
    };
    i as f64 - 24.0 + offset
}

/// A sideboard with its front 1.3 m ahead: the left eye sees it further right than the right
/// eye by the ODS disparity `2·asin(r/ρ)` (read the other way round, the shift flips); without
/// separation both halves are one picture, the mono panorama's; and the pole caps, seen from
/// the centre by both eyes, are the mono panorama's too.
#[test]
fn ods_halves_show_the_disparity_of_a_piece_and_merge_at_the_poles() {
    let dir = Scratch::new("render-ods");
    let asset = repo("assets/furniture/sideboard.glb");
    let (lo, hi) = furniture::Model::load(&asset).unwrap().bounds();
    let front_m = 1.3f64;
    let centre_z = -front_m as f32 - hi.z;
    let sideboard = format!("(asset: {asset:?}, translation_m: (0.0, -1.68, {centre_z}))");
    let scene = demo_scene(&dir, &sideboard);
    let width = 512;
    let h = width / 2;
    let ipd_mm = 200.0;
    let both = render_ods(&dir, &scene, width, "200", "ods.png");
    let (left, right) = (
        image::imageops::crop_imm(&both, 0, 0, width, h).to_image(),
        image::imageops::crop_imm(&both, 0, h, width, h).to_image(),
    );
    // The front face's rows: between its top and bottom edges, 1.3 m away, below the fade.
    let lat = |height_m: f32| f64::from(height_m).atan2(front_m);
    let row = |lat: f64| ((0.5 - lat / std::f64::consts::PI) * f64::from(h)) as u32;
    let (top, bottom) = (lat(-1.68 + hi.y - lo.y), lat(-1.68));
    let rows = row(top) + 3..row(bottom) - 3;
    assert!(rows.len() > 8, "{rows:?}");
    // Columns around the centre (−Z), within the front face's width.
    let half_width = f64::from(hi.x.min(-lo.x)) * 0.6;
    let span = ((half_width / front_m).atan() / std::f64::consts::TAU * f64::from(width)) as i32;
    let xs = (width / 2) as i32 - span..(width / 2) as i32 + span;
    let shift = best_shift(&left, &right, rows.clone(), xs.clone());
    let back = best_shift(&right, &left, rows.clone(), xs);
    let expected =
        pano::ods::disparity(ipd_mm / 2000.0, front_m) / std::f64::consts::TAU * f64::from(width);
    eprintln!("disparity {shift:.2} px (swapped {back:.2}), ODS formula {expected:.2} px");
    assert!(
        (shift - expected).abs() < 1.0,
        "{shift:.2} against {expected:.2}"
    );
    assert!(
        (back + expected).abs() < 1.0,
        "{back:.2} against {:.2}",
        -expected
    );

    // Within 10° of the poles both eyes see from the centre: one picture.
    let cap = (f64::from(h) * 10.0 / 180.0) as u32;
    assert_eq!(mean_diff(&left, &right, 0..cap, 0), 0.0);
    assert_eq!(mean_diff(&left, &right, h - cap..h, 0), 0.0);
    let same = render_ods(&dir, &scene, width, "0", "ods-0.png");
    assert_eq!(
        mean_diff(&same, &same, 0..h, h),
        0.0,
        "without separation the halves are the same picture"
    );
    for rows in [0..cap, h - cap..h] {
        let d = mean_diff(&left, &same, rows.clone(), 0);
        assert!(
            d < 0.5,
            "the poles of {rows:?} with and without separation: {d:.2}"
        );
    }
    // Without separation, the mono panorama's picture, within resampling: the cube's faces
    // and the strips sample the floor's sharp grid differently.
    let mono = render_view(&dir, &scene, "pano", &format!("{width}x{h}"), "mono.png");
    let against_mono = mean_diff(&same, &mono, 0..h, 0);
    let stereo_against_mono = mean_diff(&left, &mono, h / 2 - 40..h / 2 + 40, 0);
    eprintln!(
        "ipd 0 against the mono panorama: {against_mono:.2} codes; the left eye at the \
         equator: {stereo_against_mono:.2}"
    );
    assert!(against_mono < 3.0, "{against_mono:.2}");
    assert!(stereo_against_mono > 1.5 * against_mono);
}

#[test]
fn ods_sizes_and_distances_out_of_range_are_refused() {
    let dir = Scratch::new("render-ods-bad");
    let scene = demo_scene(&dir, "");
    let out = dir.path("bad.png");
    for (size, ipd, says) in [
        ("512x256", "64", "height equals its width"),
        ("15x15", "64", "found 15×15"),
        ("512x512", "-3", "found -3 mm"),
    ] {
        let ipd = format!("--ipd-mm={ipd}");
        let run = vispi(&[
            "render", &scene, "--view", "ods", "--size", size, &ipd, "-o", &out,
        ]);
        assert_bad_input(&run, &[says]);
    }
}

/// What the editor's export reads: `--progress-lines` reports the share done after each batch,
/// rising to 1.
#[test]
fn ods_reports_its_progress_in_lines_for_the_editor() {
    let dir = Scratch::new("render-ods-progress");
    let scene = demo_scene(&dir, "");
    let out = dir.path("small.png");
    let run = vispi(&[
        "render",
        &scene,
        "--view",
        "ods",
        "--size",
        "512x512",
        "--progress-lines",
        "-o",
        &out,
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    let shares: Vec<f32> = run
        .stderr
        .lines()
        .filter_map(|l| l.strip_prefix("progress ")?.parse().ok())
        .collect();
    assert!(shares.len() >= 2, "{}", run.stderr);
    assert!(shares.windows(2).all(|w| w[0] < w[1]), "{shares:?}");
    assert_eq!(shares.last(), Some(&1.0));
}

//! Fixtures shared by the crate's tests: box rooms rendered analytically, with flat shades per
//! surface, so every edge is exact.

use glam::{DMat3, DVec3};
use pano::{Equirect, Plane};

use crate::lines::GreyPano;

/// The surface a room-frame ray hits in a Manhattan room whose walls are the polygon's edges
/// (`corners` (x, z) in order) between `floor_y` and `ceiling_y`, and its shade.
fn shade(corners: &[(f64, f64)], floor_y: f64, ceiling_y: f64, d: DVec3) -> f64 {
    let mut best = (f64::MAX, 0.0);
    if d.y < 0.0 {
        best = (floor_y / d.y, 60.0);
    } else if d.y > 0.0 {
        best = (ceiling_y / d.y, 235.0);
    }
    let n = corners.len();
    for i in 0..n {
        let (a, b) = (corners[i], corners[(i + 1) % n]);
        // Ray (dx, dz)·t against segment a + s (b − a), s ∈ [0, 1].
        let (ex, ez) = (b.0 - a.0, b.1 - a.1);
        let den = d.x * ez - d.z * ex;
        if den.abs() < 1e-12 {
            continue;
        }
        let t = (a.0 * ez - a.1 * ex) / den;
        let s = (a.0 * d.z - a.1 * d.x) / den;
        if t > 0.0 && (0.0..=1.0).contains(&s) && t < best.0 {
            best = (t, [120.0, 170.0, 145.0, 195.0][i % 4]);
        }
    }
    best.1
}

/// A Manhattan room rendered from the origin with 3×3 supersampling, photographed through
/// `pano_from_room`.
pub fn room_grey(
    width: u32,
    corners: &[(f64, f64)],
    floor_y: f64,
    ceiling_y: f64,
    pano_from_room: DMat3,
) -> Plane<f32> {
    let eq = Equirect {
        width,
        height: width / 2,
    };
    let room_from_pano = pano_from_room.transpose();
    Plane::from_fn(width, width / 2, |x, y| {
        let mut sum = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let d = eq.dir_from_continuous(
                    f64::from(x) + (f64::from(i) - 1.0) / 3.0,
                    f64::from(y) + (f64::from(j) - 1.0) / 3.0,
                );
                sum += shade(corners, floor_y, ceiling_y, room_from_pano * d);
            }
        }
        (sum / 9.0) as f32
    })
}

fn rect(r: [f64; 4]) -> Vec<(f64, f64)> {
    vec![(r[0], r[3]), (r[1], r[3]), (r[1], r[2]), (r[0], r[2])]
}

/// A box room `[x0, x1, z0, z1]` seen upright.
pub fn box_room_pano(width: u32, r: [f64; 4], floor_y: f64, ceiling_y: f64) -> GreyPano {
    let grey = room_grey(width, &rect(r), floor_y, ceiling_y, DMat3::IDENTITY);
    GreyPano {
        known: Plane::filled(width, width / 2, 1.0),
        grey,
    }
}

/// A 4.5 × 4 m box room, 2.7 m high, camera at 1.5 m, photographed through `pano_from_room`.
pub fn box_room_rotated(width: u32, pano_from_room: DMat3) -> GreyPano {
    let grey = room_grey(
        width,
        &rect([-2.0, 2.5, -1.5, 2.5]),
        -1.5,
        1.2,
        pano_from_room,
    );
    GreyPano {
        known: Plane::filled(width, width / 2, 1.0),
        grey,
    }
}

/// Item 3 of issue 9 as a test: the geometric layout of synthetic furnished rooms (`vispi
/// synth`, path traced, so the lines are a photo's, with noise and furniture in the way),
/// against their true layouts. The bounds are the accuracy measured when the estimate was
/// written (these four: 0.46, 0.32, 0.99, 0.01, mean 0.44; README has twelve), less a margin: a
/// change that makes the estimate worse fails here.
#[test]
fn synthetic_rooms_layout_accuracy() {
    use crate::metrics::compare;
    let options = synth::Options {
        samples_per_pixel: 8,
        bounces: 1,
        ..synth::Options::new(synth::Size {
            width: 1024,
            height: 512,
        })
    };
    let mut ious = Vec::new();
    for i in 0..4 {
        let sample = synth::synthesize(synth::dataset::room_seed(9, i), &options);
        let truth = room::Layout {
            floor_y: sample.truth.floor_y,
            ceiling_y: sample.truth.ceiling_y,
            walls: room::layout::polygon_from_grid(
                &sample.truth.plan.xs,
                &sample.truth.plan.zs,
                &sample.truth.plan.inside,
            )
            .unwrap(),
            openings: vec![],
            manhattan: true,
            guessed_walls: vec![],
        };
        let rgb = sample.bundle().rgb.unwrap();
        let width = rgb.width();
        let Ok(aligned) = crate::pad(rgb).and_then(|p| crate::align(&p)) else {
            ious.push(0.0);
            continue;
        };
        // The synthetic camera is upright: alignment must leave it so.
        assert!(
            aligned.frame.tilt_deg() < 1.0,
            "room {i}: {:?}",
            aligned.frame
        );
        let options = crate::GeometricOptions {
            camera_height_m: f64::from(sample.truth.camera_height_m),
        };
        let iou = crate::estimate_layout(&aligned.segments, &options).map_or(0.0, |g| {
            compare(&g.layout, &truth, aligned.frame.pano_from_room, width).iou_2d
        });
        ious.push(iou);
    }
    let mean = ious.iter().sum::<f64>() / ious.len() as f64;
    assert!(mean > 0.4, "mean 2D IoU {mean:.3}: {ious:?}");
}

//! The layout drawn over the panorama: the way to see whether a fitted layout matches the photo.
//!
//! Every edge of the layout's box (floor and ceiling outline, the vertical corners) and the
//! outline of every opening is sampled densely in 3D, each sample projected to its pixel by the
//! equirectangular mapping and stamped as a small disc; straight 3D edges become the familiar
//! curves of a panorama. Floor edges are drawn in one colour, ceiling edges in another, corners
//! and openings in others, and guessed (hidden) walls dimmed.

use glam::{DVec3, Vec2};
use pano::{Equirect, Plane};

use crate::layout::{Layout, OpeningKind};

const FLOOR_RGB: [u8; 3] = [255, 64, 64];
const CEILING_RGB: [u8; 3] = [64, 160, 255];
const CORNER_RGB: [u8; 3] = [255, 220, 0];
const DOOR_RGB: [u8; 3] = [64, 255, 96];
const WINDOW_RGB: [u8; 3] = [255, 96, 255];
/// Samples per metre of edge per 1000 image columns: dense enough that discs overlap at the
/// nearest walls.
const SAMPLES_PER_M_PER_1000_PX: f64 = 400.0;

/// `panorama` with `layout` drawn over it (the layout in the panorama's world frame, camera at
/// the origin). Lines are about `width / 512` pixels thick.
pub fn draw_layout(panorama: &Plane<[u8; 3]>, layout: &Layout) -> Plane<[u8; 3]> {
    let mut out = panorama.clone();
    let Some(eq) = Equirect::of(panorama) else {
        return out;
    };
    let radius = (f64::from(eq.width) / 1024.0).max(1.0);
    let n = layout.walls.len();
    let (floor, ceiling) = (f64::from(layout.floor_y), f64::from(layout.ceiling_y));
    let at = |c: Vec2, y: f64| DVec3::new(f64::from(c.x), y, f64::from(c.y));
    for i in 0..n {
        let (a, b) = layout.wall(i);
        let dim = layout.guessed_walls.contains(&i);
        let shade = |rgb: [u8; 3]| if dim { rgb.map(|c| c / 3) } else { rgb };
        draw_segment(
            &mut out,
            &eq,
            at(a, floor),
            at(b, floor),
            radius,
            shade(FLOOR_RGB),
        );
        draw_segment(
            &mut out,
            &eq,
            at(a, ceiling),
            at(b, ceiling),
            radius,
            shade(CEILING_RGB),
        );
        draw_segment(
            &mut out,
            &eq,
            at(a, floor),
            at(a, ceiling),
            radius,
            CORNER_RGB,
        );
    }
    for o in &layout.openings {
        let (a, b) = layout.wall(o.wall);
        let dir = (b - a).normalize_or_zero();
        let (p, q) = (a + dir * o.along_m[0], a + dir * o.along_m[1]);
        let (lo, hi) = (f64::from(o.bottom_y), f64::from(o.top_y));
        let rgb = match o.kind {
            OpeningKind::Door => DOOR_RGB,
            OpeningKind::Window => WINDOW_RGB,
        };
        let corners = [at(p, lo), at(q, lo), at(q, hi), at(p, hi)];
        for k in 0..4 {
            draw_segment(&mut out, &eq, corners[k], corners[(k + 1) % 4], radius, rgb);
        }
    }
    out
}

fn draw_segment(
    image: &mut Plane<[u8; 3]>,
    eq: &Equirect,
    from: DVec3,
    to: DVec3,
    radius_px: f64,
    rgb: [u8; 3],
) {
    let length = from.distance(to);
    if !length.is_finite() {
        return;
    }
    let density = SAMPLES_PER_M_PER_1000_PX * f64::from(eq.width) / 1000.0;
    let steps = ((length * density).ceil() as usize).clamp(2, 200_000);
    for s in 0..=steps {
        let p = from.lerp(to, s as f64 / steps as f64);
        if p.length_squared() == 0.0 {
            continue;
        }
        let (px, py) = eq.continuous_from_dir(p);
        stamp(image, eq, px, py, radius_px, rgb);
    }
}

/// A disc of `radius_px` at continuous pixel coordinates, wrapping in longitude.
fn stamp(
    image: &mut Plane<[u8; 3]>,
    eq: &Equirect,
    px: f64,
    py: f64,
    radius_px: f64,
    rgb: [u8; 3],
) {
    let r = radius_px.ceil() as i64;
    let (cx, cy) = (px.round() as i64, py.round() as i64);
    let (w, h) = (i64::from(eq.width), i64::from(eq.height));
    for dy in -r..=r {
        for dx in -r..=r {
            if ((dx * dx + dy * dy) as f64) > radius_px * radius_px + 0.5 {
                continue;
            }
            let y = cy + dy;
            if !(0..h).contains(&y) {
                continue;
            }
            let x = (cx + dx).rem_euclid(w);
            image.set(x as u32, y as u32, rgb);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_layout_draws_its_floor_edge_where_the_floor_meets_the_wall() {
        let layout = Layout {
            floor_y: -1.5,
            ceiling_y: 1.0,
            walls: vec![
                Vec2::new(-2.0, -2.0),
                Vec2::new(2.0, -2.0),
                Vec2::new(2.0, 2.0),
                Vec2::new(-2.0, 2.0),
            ],
            openings: vec![],
            manhattan: true,
            guessed_walls: vec![],
        };
        let black = Plane::filled(256, 128, [0u8; 3]);
        let drawn = draw_layout(&black, &layout);
        let eq = Equirect::of(&black).unwrap();
        // The middle of the front wall's floor edge, (0, −1.5, −2), straight ahead.
        let (x, y) = eq.pixel_from_dir(DVec3::new(0.0, -1.5, -2.0));
        assert_eq!(drawn.get(x, y), FLOOR_RGB);
        let (x, y) = eq.pixel_from_dir(DVec3::new(0.0, 1.0, -2.0));
        assert_eq!(drawn.get(x, y), CEILING_RGB);
        // Far from any edge: untouched.
        let (x, y) = eq.pixel_from_dir(DVec3::new(0.0, -0.2, -2.0));
        assert_eq!(drawn.get(x, y), [0, 0, 0]);
        let painted = drawn.data().iter().filter(|p| **p != [0, 0, 0]).count();
        assert!(painted > 500 && painted < 256 * 128 / 4, "{painted}");
    }
}

//! The signals a layout implies: the emptied room is planes, so its depth, normals and
//! semantics follow exactly from the layout by casting each pixel's ray against the floor, the
//! ceiling and the walls (and the openings in them).

use glam::{DVec2, DVec3, Vec3};
use pano::nyu40;
use pano::{Equirect, Plane};
use rayon::prelude::*;

use crate::layout::{Layout, OpeningKind};

/// Depth (metres along the ray), normal (unit, facing the camera) and NYU40 label of every pixel
/// of a `width × width/2` panorama of the empty room. A ray that meets nothing (a layout that
/// does not surround the camera) has depth NaN, a zero normal and label 0 (unknown).
#[derive(Clone, Debug)]
pub struct PlanarSignals {
    pub depth_m: Plane<f32>,
    pub normal: Plane<Vec3>,
    pub semantic: Plane<u8>,
}

/// Which of a layout's surfaces a ray meets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Surface {
    Floor,
    Ceiling,
    /// Wall `i`, from corner `i` to corner `i + 1`.
    Wall(usize),
}

/// Where a ray meets a layout first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray, metres.
    pub t: f64,
    /// Unit normal facing the camera.
    pub normal: DVec3,
    /// NYU40 label: floor, ceiling, wall, door or window.
    pub label: u8,
    pub surface: Surface,
    /// On a wall: metres from its first corner (0 on the floor and the ceiling).
    pub along_m: f64,
}

/// What the ray of unit direction `dir` meets first: distance, normal, label.
pub fn cast(layout: &Layout, dir: DVec3) -> Option<(f64, DVec3, u8)> {
    hit(layout, dir).map(|h| (h.t, h.normal, h.label))
}

/// What the ray of unit direction `dir` meets first, and where; `None` when it meets nothing (a
/// layout that does not surround the camera).
pub fn hit(layout: &Layout, dir: DVec3) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    let mut keep = |h: Hit| {
        if h.t > 0.0 && h.t.is_finite() && best.is_none_or(|b| h.t < b.t) {
            best = Some(h);
        }
    };
    let flat = |t: f64, normal: DVec3, label: u8, surface: Surface| Hit {
        t,
        normal,
        label,
        surface,
        along_m: 0.0,
    };
    if dir.y < 0.0 {
        keep(flat(
            f64::from(layout.floor_y) / dir.y,
            DVec3::Y,
            nyu40::FLOOR,
            Surface::Floor,
        ));
    } else if dir.y > 0.0 {
        keep(flat(
            f64::from(layout.ceiling_y) / dir.y,
            -DVec3::Y,
            nyu40::CEILING,
            Surface::Ceiling,
        ));
    }
    let ray = DVec2::new(dir.x, dir.z);
    for i in 0..layout.walls.len() {
        let (a, b) = layout.wall(i);
        let (a, b) = (a.as_dvec2(), b.as_dvec2());
        let e = b - a;
        let den = ray.perp_dot(e);
        if den.abs() < 1e-12 {
            continue;
        }
        // t·ray = a + s·e  ⇒  t = (a ⊥ e)/(ray ⊥ e), s = (a ⊥ ray)/(ray ⊥ e).
        let t = a.perp_dot(e) / den;
        let s = a.perp_dot(ray) / den;
        if !(0.0..=1.0).contains(&s) || t <= 0.0 {
            continue;
        }
        let y = t * dir.y;
        if y < f64::from(layout.floor_y) || y > f64::from(layout.ceiling_y) {
            continue;
        }
        let mut n = DVec3::new(-e.y, 0.0, e.x).normalize_or_zero();
        if n.dot(dir) > 0.0 {
            n = -n;
        }
        let along = s * e.length();
        let label = layout
            .openings
            .iter()
            .find(|o| {
                o.wall == i
                    && along >= f64::from(o.along_m[0])
                    && along <= f64::from(o.along_m[1])
                    && y >= f64::from(o.bottom_y)
                    && y <= f64::from(o.top_y)
            })
            .map_or(nyu40::WALL, |o| match o.kind {
                OpeningKind::Door => nyu40::DOOR,
                OpeningKind::Window => nyu40::WINDOW,
            });
        keep(Hit {
            t,
            normal: n,
            label,
            surface: Surface::Wall(i),
            along_m: along,
        });
    }
    best
}

/// The planar signals of `layout` at `width × width/2` (one ray per pixel centre).
pub fn planar_signals(layout: &Layout, width: u32) -> PlanarSignals {
    let eq = Equirect {
        width,
        height: width / 2,
    };
    let rows: Vec<Vec<(f32, Vec3, u8)>> = (0..eq.height)
        .into_par_iter()
        .map(|y| {
            (0..width)
                .map(|x| match cast(layout, eq.dir_from_pixel_f64(x, y)) {
                    Some((t, n, label)) => (t as f32, n.as_vec3(), label),
                    None => (f32::NAN, Vec3::ZERO, nyu40::UNKNOWN),
                })
                .collect()
        })
        .collect();
    let at = |x: u32, y: u32| rows[y as usize][x as usize];
    PlanarSignals {
        depth_m: Plane::from_fn(width, eq.height, |x, y| at(x, y).0),
        normal: Plane::from_fn(width, eq.height, |x, y| at(x, y).1),
        semantic: Plane::from_fn(width, eq.height, |x, y| at(x, y).2),
    }
}

/// Depth within this share of a layout's plane is that plane's: the part of the room a layout
/// edit moves.
pub const PLANAR_SHARE: f32 = 0.05;

/// The empty room's depth (and normals) after the layout `from` became `to`: pixels whose depth
/// lies on a plane of `from` (within [`PLANAR_SHARE`]) take the depth and normal of `to`'s
/// planes; the rest (what the layout does not explain: alcoves, beams, openings seen through)
/// is kept. Returns the new planes and how many pixels moved.
pub fn replan(
    depth_m: &Plane<f32>,
    normal: Option<&Plane<Vec3>>,
    from: &Layout,
    to: &Layout,
) -> (Plane<f32>, Option<Plane<Vec3>>, usize) {
    let (width, height) = depth_m.size();
    let eq = Equirect { width, height };
    let rows: Vec<Vec<Option<(f32, Vec3)>>> = (0..height)
        .into_par_iter()
        .map(|y| {
            (0..width)
                .map(|x| {
                    let d = depth_m.get(x, y);
                    if !pano::bundle::depth_is_known(d) {
                        return None;
                    }
                    let dir = eq.dir_from_pixel_f64(x, y);
                    let (old, _, _) = cast(from, dir)?;
                    if (f64::from(d) - old).abs() > f64::from(PLANAR_SHARE) * old {
                        return None;
                    }
                    let (new, n, _) = cast(to, dir)?;
                    Some((new as f32, n.as_vec3()))
                })
                .collect()
        })
        .collect();
    let mut depth = depth_m.clone();
    let mut normals = normal.cloned();
    let mut moved = 0;
    for (y, row) in rows.iter().enumerate() {
        for (x, hit) in row.iter().enumerate() {
            if let Some((d, n)) = hit {
                depth.set(x as u32, y as u32, *d);
                if let Some(normals) = normals.as_mut() {
                    normals.set(x as u32, y as u32, *n);
                }
                moved += 1;
            }
        }
    }
    (depth, normals, moved)
}

/// Depth within this share of a layout's cast supports it ([`depth_support`]).
pub const SUPPORT_SHARE: f64 = 0.1;

/// How much of the room's depth `layout` explains: the share of the pixels labelled floor,
/// ceiling, wall, door or window, with known depth, whose depth lies within [`SUPPORT_SHARE`] of
/// the layout's ray cast (every `step`-th pixel of every `step`-th row; furniture and unknown
/// labels are not counted). `NaN` when no pixel counts.
pub fn depth_support(
    layout: &Layout,
    depth_m: &Plane<f32>,
    semantic: &Plane<u8>,
    step: u32,
) -> f64 {
    let (width, height) = depth_m.size();
    let eq = Equirect { width, height };
    let step = step.max(1);
    let structural = [
        nyu40::FLOOR,
        nyu40::CEILING,
        nyu40::WALL,
        nyu40::DOOR,
        nyu40::WINDOW,
    ];
    let (near, all) = (0..height)
        .into_par_iter()
        .step_by(step as usize)
        .map(|y| {
            let mut counts = (0u32, 0u32);
            for x in (0..width).step_by(step as usize) {
                let d = depth_m.get(x, y);
                if !pano::bundle::depth_is_known(d) || !structural.contains(&semantic.get(x, y)) {
                    continue;
                }
                counts.1 += 1;
                let cast = cast(layout, eq.dir_from_pixel_f64(x, y));
                if cast.is_some_and(|(t, _, _)| (f64::from(d) - t).abs() <= SUPPORT_SHARE * t) {
                    counts.0 += 1;
                }
            }
            counts
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    if all == 0 {
        f64::NAN
    } else {
        f64::from(near) / f64::from(all)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::Opening;
    use glam::Vec2;

    /// A 5 × 4 m room, a window on wall 0 (the −Z wall, from x = −2 to 3) 3–4 m along it.
    fn box_layout() -> Layout {
        Layout {
            openings: vec![Opening {
                kind: OpeningKind::Window,
                wall: 0,
                along_m: [3.0, 4.0],
                bottom_y: -0.5,
                top_y: 0.8,
            }],
            ..Layout::rect(Vec2::new(-2.0, -1.5), Vec2::new(3.0, 2.5), -1.5, 1.2)
        }
    }

    #[test]
    fn rays_meet_the_planes_they_should() {
        let layout = box_layout();
        assert!(Layout::signed_area(&layout.walls) > 0.0);
        let (t, n, label) = cast(&layout, -DVec3::Y).unwrap();
        assert_eq!((label, t), (nyu40::FLOOR, 1.5));
        assert_eq!(n, DVec3::Y);
        let (t, _, label) = cast(&layout, DVec3::Y).unwrap();
        assert_eq!(label, nyu40::CEILING);
        assert!((t - 1.2).abs() < 1e-6);
        let (t, n, label) = cast(&layout, DVec3::X).unwrap();
        assert_eq!((label, t), (nyu40::WALL, 3.0));
        assert!((n + DVec3::X).length() < 1e-12, "{n:?}");
        // Wall 0 runs from (−2, −1.5) to (3, −1.5); 3.5 m along it is x = 1.5, in the window.
        let (t, _, label) = cast(&layout, DVec3::new(1.0, 0.0, -1.0) / 2f64.sqrt()).unwrap();
        assert_eq!(label, nyu40::WINDOW);
        assert!((t - 1.5 * 2f64.sqrt()).abs() < 1e-9);
        // Through a corner: the nearer of the two walls, both at the same distance.
        let corner = DVec3::new(3.0, 0.0, 2.5);
        let (t, _, _) = cast(&layout, corner / corner.length()).unwrap();
        assert!((t - (9.0f64 + 6.25).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn planar_signals_are_consistent() {
        let layout = box_layout();
        let s = planar_signals(&layout, 256);
        let eq = Equirect::of(&s.depth_m).unwrap();
        for y in (0..128).step_by(7) {
            for x in (0..256).step_by(5) {
                let d = s.depth_m.get(x, y);
                assert!(d > 0.0 && d.is_finite());
                let p = eq.world_from_pixel(x, y, d);
                // The point lies on the room's boundary: on the floor, the ceiling or a wall.
                let on = (p.y - layout.floor_y).abs() < 1e-3
                    || (p.y - layout.ceiling_y).abs() < 1e-3
                    || (p.x.abs() - 2.0).abs() < 1e-3 && p.x < 0.0
                    || (p.x - 3.0).abs() < 1e-3
                    || (p.z + 1.5).abs() < 1e-3
                    || (p.z - 2.5).abs() < 1e-3;
                assert!(on, "{p:?}");
                assert!((s.normal.get(x, y).length() - 1.0).abs() < 1e-5);
            }
        }
        // A layout that does not surround the camera leaves the rays that miss it unknown.
        let outside = Layout {
            walls: layout
                .walls
                .iter()
                .map(|c| *c + Vec2::new(10.0, 0.0))
                .collect(),
            floor_y: 0.5,
            ceiling_y: 1.0,
            ..layout
        };
        let s = planar_signals(&outside, 64);
        assert!(s.depth_m.data().iter().any(|d| d.is_nan()));
        assert!(s.semantic.data().contains(&nyu40::UNKNOWN));
    }

    /// The lines' layout at the fit's scale takes the fit's doors and windows onto its walls.
    #[test]
    fn the_lines_layout_takes_the_fits_openings() {
        use crate::build::{lines_layout, scaled_to_floor};
        let lines = Layout {
            openings: vec![],
            ..box_layout()
        };
        // The depth's fit: the same room, with its window.
        let fit = crate::layout::LayoutFit {
            layout: Layout {
                manhattan: false,
                ..box_layout()
            },
            scale: 1.0,
            floor_tilt_deg: 0.0,
            ceiling_tilt_deg: 0.0,
            hidden_walls: 0,
            manhattan_share: 0.4,
            warnings: vec![],
            wall_warnings: vec![],
        };
        let chosen = lines_layout(&fit, &lines).unwrap();
        assert_eq!(chosen.walls, lines.walls);
        assert_eq!(chosen.openings, box_layout().openings);
        // Scaled about the camera to another floor.
        let twice = scaled_to_floor(&lines, -3.0).unwrap();
        assert_eq!(twice.walls[1], Vec2::new(6.0, -3.0));
        assert!((twice.ceiling_y - 2.4).abs() < 1e-6);
        assert!(scaled_to_floor(&lines, 0.5).is_none());
    }

    /// Moving a wall 1 m out moves the depth of that wall and keeps what was not on a plane.
    #[test]
    fn replan_moves_only_planar_depth() {
        let from = box_layout();
        let mut to = from.clone();
        // Wall 1 is x = 3 (corners 1 and 2): move it to x = 4.
        to.walls[1].x = 4.0;
        to.walls[2].x = 4.0;
        let mut depth = planar_signals(&from, 128).depth_m;
        // A pixel off every plane (furniture the depth still shows) and one unknown.
        depth.set(96, 20, 0.7);
        depth.set(96, 21, f32::NAN);
        let (moved_depth, _, moved) = replan(&depth, None, &from, &to);
        assert!(moved > 0);
        let eq = Equirect::of(&depth).unwrap();
        // Column 96 of 128 looks along +X: the wall at x = 3 is now at 4.
        let p = eq.world_from_pixel(96, 32, moved_depth.get(96, 32));
        assert!((p.x - 4.0).abs() < 1e-3, "{p:?}");
        assert_eq!(moved_depth.get(96, 20), 0.7);
        assert!(moved_depth.get(96, 21).is_nan());
        // The floor straight down did not move.
        assert_eq!(moved_depth.get(0, 63), depth.get(0, 63));
    }
}

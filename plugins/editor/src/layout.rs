//! Corrections to the room's layout: what the top view's handles and the layout panel do.
//!
//! Each operation takes a layout and returns the corrected one (or `None` when the result would
//! not be a room), so an edit is a value the document records and undo restores. Dragging a wall
//! moves it along its normal, so a Manhattan room stays Manhattan; dragging a corner of a
//! Manhattan room moves the two walls that meet there with it (each stays on its axis), and in
//! any other room moves the corner alone. Splitting a wall adds a corner at its middle (drag it
//! to make a step); removing a corner joins its two walls. Doors and windows keep their place
//! along their wall through every edit (cut to fit when a wall or the ceiling shrinks under
//! them).

use glam::Vec2;
use room::{Layout, Opening, OpeningKind};

/// Walls within this angle of an axis are on it (0.5°).
const AXIS_TOLERANCE: f32 = 0.0087;

/// The shortest wall an edit may leave, metres.
pub const MIN_WALL_M: f32 = 0.05;

/// A door as it is added: 0.9 m wide, 2.05 m high from the floor.
pub const DOOR_SIZE_M: [f32; 2] = [0.9, 2.05];
/// A window as it is added: 1.2 m wide and high, its sill 0.9 m above the floor.
pub const WINDOW_SIZE_M: [f32; 2] = [1.2, 1.2];
/// The height of an added window's sill above the floor, metres.
pub const WINDOW_SILL_M: f32 = 0.9;

fn axis_of(d: Vec2) -> Option<bool> {
    let len = d.length();
    if len <= 0.0 {
        return None;
    }
    if (d.y / len).abs() < AXIS_TOLERANCE {
        Some(true) // along X: z constant
    } else if (d.x / len).abs() < AXIS_TOLERANCE {
        Some(false) // along Z: x constant
    } else {
        None
    }
}

/// Whether every wall runs along X or Z.
pub fn is_manhattan(corners: &[Vec2]) -> bool {
    let n = corners.len();
    n >= 4 && (0..n).all(|i| axis_of(corners[(i + 1) % n] - corners[i]).is_some())
}

/// The layout with its derived facts brought up to date, or `None` when it is not a room: fewer
/// than three corners, a wall shorter than [`MIN_WALL_M`], crossing walls, the camera outside,
/// or a floor not below the camera and a ceiling not above it.
pub fn checked(mut layout: Layout) -> Option<Layout> {
    let n = layout.walls.len();
    if n < 3
        || !layout.walls.iter().all(|c| c.is_finite())
        || !(layout.floor_y < 0.0 && layout.ceiling_y > 0.0)
    {
        return None;
    }
    if (0..n).any(|i| layout.wall(i).0.distance(layout.wall(i).1) < MIN_WALL_M) {
        return None;
    }
    for i in 0..n {
        for j in i + 1..n {
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            let (a, b) = layout.wall(i);
            let (c, d) = layout.wall(j);
            if crosses(a, b, c, d) {
                return None;
            }
        }
    }
    if Layout::signed_area(&layout.walls) < 0.0 {
        return None;
    }
    if !room::layout::polygon_contains(&layout.walls, Vec2::ZERO) {
        return None;
    }
    layout.manhattan = is_manhattan(&layout.walls);
    let lengths: Vec<f32> = (0..n)
        .map(|i| layout.wall(i).0.distance(layout.wall(i).1))
        .collect();
    for o in &mut layout.openings {
        let len = lengths.get(o.wall).copied().unwrap_or(0.0);
        o.along_m = [o.along_m[0].clamp(0.0, len), o.along_m[1].clamp(0.0, len)];
        o.bottom_y = o.bottom_y.max(layout.floor_y);
        o.top_y = o.top_y.min(layout.ceiling_y);
    }
    layout
        .openings
        .retain(|o| o.wall < n && o.along_m[1] > o.along_m[0] && o.top_y > o.bottom_y);
    Some(layout)
}

fn crosses(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let side = |p: Vec2, q: Vec2, r: Vec2| (q - p).perp_dot(r - p);
    let (d1, d2) = (side(a, b, c), side(a, b, d));
    let (d3, d4) = (side(c, d, a), side(c, d, b));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// Wall `i` moved `offset_m` along its inward normal (positive: into the room).
pub fn move_wall(layout: &Layout, i: usize, offset_m: f32) -> Option<Layout> {
    let n = layout.walls.len();
    if i >= n || !offset_m.is_finite() {
        return None;
    }
    let shift = layout.wall_inward_normal(i) * offset_m;
    let mut out = layout.clone();
    out.walls[i] += shift;
    out.walls[(i + 1) % n] += shift;
    // The neighbours stretch to meet the moved wall; in a Manhattan room they keep their axis,
    // since the move is along them.
    checked(out)
}

/// Corner `i` moved to `to` (see the module docs for Manhattan rooms).
pub fn move_corner(layout: &Layout, i: usize, to: Vec2) -> Option<Layout> {
    let n = layout.walls.len();
    if i >= n || !to.is_finite() {
        return None;
    }
    let mut out = layout.clone();
    if layout.manhattan {
        let (prev, next) = ((i + n - 1) % n, (i + 1) % n);
        match axis_of(layout.walls[i] - layout.walls[prev]) {
            Some(true) => out.walls[prev].y = to.y,
            Some(false) => out.walls[prev].x = to.x,
            None => {}
        }
        match axis_of(layout.walls[next] - layout.walls[i]) {
            Some(true) => out.walls[next].y = to.y,
            Some(false) => out.walls[next].x = to.x,
            None => {}
        }
    }
    out.walls[i] = to;
    checked(out)
}

/// Wall `i` split at its middle by a new corner (index `i + 1`).
pub fn split_wall(layout: &Layout, i: usize) -> Option<Layout> {
    let n = layout.walls.len();
    if i >= n {
        return None;
    }
    let (a, b) = layout.wall(i);
    let half = a.distance(b) / 2.0;
    let mut out = layout.clone();
    out.walls.insert(i + 1, (a + b) / 2.0);
    out.guessed_walls = renumber(&layout.guessed_walls, |w| match w {
        w if w < i => vec![w],
        w if w == i => vec![i, i + 1],
        w => vec![w + 1],
    });
    out.openings = layout
        .openings
        .iter()
        .map(|o| {
            let mut o = o.clone();
            if o.wall > i {
                o.wall += 1;
            } else if o.wall == i && o.along_m[0] >= half {
                o.wall = i + 1;
                o.along_m = [o.along_m[0] - half, o.along_m[1] - half];
            }
            o
        })
        .collect();
    checked(out)
}

/// Corner `i` removed: walls `i − 1` and `i` become one.
pub fn remove_corner(layout: &Layout, i: usize) -> Option<Layout> {
    let n = layout.walls.len();
    if i >= n || n <= 3 {
        return None;
    }
    let prev = (i + n - 1) % n;
    let mut out = layout.clone();
    out.walls.remove(i);
    // Wall `prev` now runs from corner `prev` to what was corner i + 1; walls after i shift down.
    let index = |w: usize| -> Option<usize> {
        if w == i {
            None
        } else if w > i {
            Some(w - 1)
        } else {
            Some(w)
        }
    };
    // The joined wall starts where wall `prev` did: its openings keep their place, and wall
    // i's move along by wall prev's length.
    let prev_len = layout.wall(prev).0.distance(layout.wall(prev).1);
    out.openings = layout
        .openings
        .iter()
        .filter_map(|o| {
            let mut o = o.clone();
            if o.wall == i {
                o.wall = prev;
                o.along_m = [o.along_m[0] + prev_len, o.along_m[1] + prev_len];
            }
            o.wall = index(o.wall)?;
            Some(o)
        })
        .collect();
    out.guessed_walls = renumber(&layout.guessed_walls, |w| index(w).into_iter().collect());
    checked(out)
}

fn renumber(walls: &[usize], f: impl Fn(usize) -> Vec<usize>) -> Vec<usize> {
    let mut out: Vec<usize> = walls.iter().flat_map(|&w| f(w)).collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// New floor and ceiling heights (world Y, metres).
pub fn set_heights(layout: &Layout, floor_y: f32, ceiling_y: f32) -> Option<Layout> {
    checked(Layout {
        floor_y,
        ceiling_y,
        ..layout.clone()
    })
}

/// A door or window of the standard size ([`DOOR_SIZE_M`], [`WINDOW_SIZE_M`]) at the middle of
/// wall `wall` (narrowed to fit a short wall).
pub fn add_opening(layout: &Layout, wall: usize, kind: OpeningKind) -> Option<Layout> {
    if wall >= layout.walls.len() {
        return None;
    }
    let (a, b) = layout.wall(wall);
    let len = a.distance(b);
    let (size, bottom) = match kind {
        OpeningKind::Door => (DOOR_SIZE_M, layout.floor_y),
        OpeningKind::Window => (WINDOW_SIZE_M, layout.floor_y + WINDOW_SILL_M),
    };
    let width = size[0].min(len * 0.8);
    let top = (bottom + size[1]).min(layout.ceiling_y);
    let mut out = layout.clone();
    out.openings.push(Opening {
        kind,
        wall,
        along_m: [(len - width) / 2.0, (len + width) / 2.0],
        bottom_y: bottom,
        top_y: top,
    });
    checked(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn room() -> Layout {
        Layout {
            openings: vec![Opening {
                kind: OpeningKind::Window,
                wall: 0,
                along_m: [3.0, 4.0],
                bottom_y: -0.5,
                top_y: 0.8,
            }],
            guessed_walls: vec![2],
            ..Layout::rect(Vec2::new(-2.0, -1.5), Vec2::new(3.0, 2.5), -1.5, 1.2)
        }
    }

    #[test]
    fn moving_a_wall_keeps_the_room_manhattan() {
        let r = room();
        assert!(checked(r.clone()).is_some(), "the fixture is a room");
        // Wall 1 is x = 3; its inward normal is −X: 0.5 m in puts it at 2.5.
        let m = move_wall(&r, 1, 0.5).unwrap();
        assert_eq!(m.walls[1], Vec2::new(2.5, -1.5));
        assert_eq!(m.walls[2], Vec2::new(2.5, 2.5));
        assert!(m.manhattan);
        // Past the camera: not a room.
        assert!(move_wall(&r, 1, 3.5).is_none());
        assert!(move_wall(&r, 9, 0.5).is_none());
        assert!(move_wall(&r, 1, f32::NAN).is_none());
    }

    #[test]
    fn moving_a_corner_drags_its_walls_in_a_manhattan_room() {
        let r = room();
        let m = move_corner(&r, 2, Vec2::new(4.0, 3.0)).unwrap();
        assert_eq!(
            m.walls[1],
            Vec2::new(4.0, -1.5),
            "wall 1 stays on x = const"
        );
        assert_eq!(
            m.walls[3],
            Vec2::new(-2.0, 3.0),
            "wall 2 stays on z = const"
        );
        assert!(m.manhattan);
        // In a free room only the corner moves, and the room is no longer Manhattan.
        let free = Layout {
            manhattan: false,
            ..r.clone()
        };
        let m = move_corner(&free, 2, Vec2::new(4.0, 3.0)).unwrap();
        assert_eq!(m.walls[1], r.walls[1]);
        assert!(!m.manhattan);
        // Crossing walls are refused.
        assert!(move_corner(&free, 2, Vec2::new(-3.0, -2.0)).is_none());
    }

    #[test]
    fn split_and_remove_corners_keep_openings_in_place() {
        let r = room();
        let s = split_wall(&r, 0).unwrap();
        assert_eq!(s.walls.len(), 5);
        assert_eq!(s.walls[1], Vec2::new(0.5, -1.5));
        // The window (3–4 m along a 5 m wall) is past the middle: on the new wall 1, 0.5–1.5 m.
        assert_eq!((s.openings[0].wall, s.openings[0].along_m), (1, [0.5, 1.5]));
        assert_eq!(s.guessed_walls, vec![3], "wall 2 is now wall 3");
        // Removing the new corner joins the halves again.
        let back = remove_corner(&s, 1).unwrap();
        assert_eq!(back.walls, r.walls);
        assert_eq!(back.openings, r.openings, "the window is back where it was");
        assert!(
            remove_corner(
                &Layout {
                    walls: r.walls[..3].to_vec(),
                    ..r.clone()
                },
                0
            )
            .is_none()
        );
    }

    #[test]
    fn heights_and_openings() {
        let r = room();
        let h = set_heights(&r, -1.6, 1.4).unwrap();
        assert_eq!((h.floor_y, h.ceiling_y), (-1.6, 1.4));
        assert!(
            set_heights(&r, 0.2, 1.4).is_none(),
            "floor above the camera"
        );
        assert!(set_heights(&r, -1.6, f32::NAN).is_none());
        let d = add_opening(&r, 1, OpeningKind::Door).unwrap();
        let door = d.openings.last().unwrap();
        assert_eq!(door.wall, 1);
        assert!((door.along_m[1] - door.along_m[0] - 0.9).abs() < 1e-6);
        assert_eq!(door.bottom_y, r.floor_y);
        let w = add_opening(&r, 2, OpeningKind::Window).unwrap();
        let window = w.openings.last().unwrap();
        assert!((window.bottom_y - (r.floor_y + 0.9)).abs() < 1e-6);
        assert!(add_opening(&r, 7, OpeningKind::Door).is_none());
        // Lower the ceiling under the window's top: the window is cut to fit.
        let low = set_heights(&r, -1.5, 0.5).unwrap();
        assert_eq!(low.openings[0].top_y, 0.5);
    }
}

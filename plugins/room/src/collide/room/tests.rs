use super::*;
use crate::collide::{ConvexHull, Obb, PosedHull};
use proptest::prelude::*;
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

const TOL: f32 = 1e-4;

fn layout(corners: &[(f32, f32)]) -> Layout {
    Layout {
        floor_y: 0.0,
        ceiling_y: 2.5,
        walls: corners.iter().map(|&(x, z)| Vec2::new(x, z)).collect(),
        openings: Vec::new(),
        manhattan: true,
        guessed_walls: Vec::new(),
    }
}

/// 4 m × 3 m, counter-clockwise in (x, z).
fn rectangle() -> Layout {
    layout(&[(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)])
}

/// The 4 × 4 square minus its [2, 4] × [2, 4] quarter; reflex corner at (2, 2).
fn l_room() -> Layout {
    layout(&[
        (0.0, 0.0),
        (4.0, 0.0),
        (4.0, 2.0),
        (2.0, 2.0),
        (2.0, 4.0),
        (0.0, 4.0),
    ])
}

/// 6 × 4 with a 2 m wide notch [2, 4] × [1, 4] cut from the top.
fn u_room() -> Layout {
    layout(&[
        (0.0, 0.0),
        (6.0, 0.0),
        (6.0, 4.0),
        (4.0, 4.0),
        (4.0, 1.0),
        (2.0, 1.0),
        (2.0, 4.0),
        (0.0, 4.0),
    ])
}

fn boxed(centre: Vec3, yaw: f32, half: Vec3) -> Collider {
    Collider::Box(Obb::new(centre, Quat::from_rotation_y(yaw), half).unwrap())
}

/// Independent of the code under test: inside by crossing number, or within `TOL` of a wall.
fn inside_polygon(corners: &[Vec2], p: Vec2) -> bool {
    let n = corners.len();
    let mut inside = false;
    let mut near = f32::INFINITY;
    for i in 0..n {
        let (a, b) = (corners[i], corners[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
        let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        near = near.min(p.distance(a + (b - a) * t));
    }
    inside || near < TOL
}

fn corners_of(c: &Collider) -> Vec<Vec3> {
    match c {
        Collider::Box(b) => b.corners().to_vec(),
        Collider::Hull(h) => h.vertices().to_vec(),
    }
}

/// Every vertex inside the polygon (and the piece's footprint edges do not cross a reflex
/// corner: checked by sampling points along them).
fn assert_inside(room: &Layout, c: &Collider) {
    let fp = c.footprint();
    let pts = fp.points();
    for i in 0..pts.len() {
        let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
        for k in 0..=20 {
            let p = a.lerp(b, k as f32 / 20.0);
            assert!(inside_polygon(&room.walls, p), "{p} of {c:?} is outside");
        }
    }
    for v in corners_of(c) {
        assert!(
            v.y >= room.floor_y - TOL && v.y <= room.ceiling_y + TOL,
            "{v} out of height"
        );
    }
}

fn resolved(room: &RoomCollider, c: &Collider, others: &[Collider]) -> (Collider, Resolution) {
    let r = room.resolve(c, others).unwrap();
    (c.translated(r.translation), r)
}

#[test]
fn bad_layouts_are_errors() {
    let too_few = layout(&[(0.0, 0.0), (1.0, 0.0)]);
    assert_eq!(
        RoomCollider::new(&too_few),
        Err(CollideError::TooFewCorners { found: 2 })
    );
    let duplicate = layout(&[(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (0.0, 0.0)]);
    assert!(matches!(
        RoomCollider::new(&duplicate),
        Err(CollideError::TooFewCorners { .. })
    ));
    assert!(matches!(
        RoomCollider::new(&layout(&[])),
        Err(CollideError::TooFewCorners { found: 0 })
    ));
    let clockwise = layout(&[(0.0, 0.0), (0.0, 3.0), (4.0, 3.0), (4.0, 0.0)]);
    assert!(matches!(
        RoomCollider::new(&clockwise),
        Err(CollideError::NotCounterClockwise { .. })
    ));
    let nan = layout(&[(0.0, 0.0), (f32::NAN, 0.0), (4.0, 3.0)]);
    assert!(matches!(
        RoomCollider::new(&nan),
        Err(CollideError::NonFinite { .. })
    ));
    let upside_down = Layout {
        floor_y: 3.0,
        ..rectangle()
    };
    assert!(matches!(
        RoomCollider::new(&upside_down),
        Err(CollideError::FloorAboveCeiling { .. })
    ));
    let inf = Layout {
        ceiling_y: f32::INFINITY,
        ..rectangle()
    };
    assert!(matches!(
        RoomCollider::new(&inf),
        Err(CollideError::NonFinite { .. })
    ));
}

#[test]
fn slabs_reach_to_the_next_wall_behind() {
    let u = RoomCollider::new(&u_room()).unwrap();
    // The notch's sides (walls 3 and 5) have the 2 m notch behind them, the rest nothing.
    for w in &u.walls {
        let expected = if w.index == 3 || w.index == 5 {
            2.0
        } else {
            f32::INFINITY
        };
        assert!(
            (w.depth_m - expected).abs() < 1e-5 || w.depth_m == expected,
            "wall {}: {}",
            w.index,
            w.depth_m
        );
    }
    let l = RoomCollider::new(&l_room()).unwrap();
    assert!(l.walls.iter().all(|w| w.depth_m == f32::INFINITY));
}

#[test]
fn a_turned_box_pushed_into_each_wall_and_corner_ends_inside() {
    let layout = rectangle();
    let room = RoomCollider::new(&layout).unwrap();
    let half = Vec3::new(0.4, 0.4, 0.25);
    let spots = [
        (2.0, 0.0),
        (4.0, 1.5),
        (2.0, 3.0),
        (0.0, 1.5),
        (0.1, 0.1),
        (3.9, 0.05),
        (4.0, 3.0),
        (-0.1, 3.1),
    ];
    for yaw in [0.0, 0.5, FRAC_PI_4, 2.0] {
        for (x, z) in spots {
            let piece = boxed(Vec3::new(x, 0.4, z), yaw, half);
            let (after, r) = resolved(&room, &piece, &[]);
            assert!(r.resolved, "{x},{z} yaw {yaw}: {r:?}");
            assert_inside(&layout, &after);
            assert_eq!(r.translation.y, 0.0);
        }
    }
    // Pushed into one wall only, the move is straight out of it and just enough.
    let piece = boxed(Vec3::new(2.0, 0.4, 0.1), 0.0, half);
    let r = room.resolve_room(&piece).unwrap();
    assert!(
        r.translation.abs_diff_eq(Vec3::new(0.0, 0.0, 0.15), 1e-5),
        "{r:?}"
    );
    // Already inside: no move.
    let r = room
        .resolve_room(&boxed(Vec3::new(2.0, 0.4, 1.5), 0.3, half))
        .unwrap();
    assert_eq!(r.translation, Vec3::ZERO);
    assert!(r.resolved);
}

#[test]
fn a_box_at_the_reflex_corner_of_an_l_goes_into_the_room() {
    let layout = l_room();
    let room = RoomCollider::new(&layout).unwrap();
    for (x, z, yaw) in [
        (2.1, 2.1, 0.0),
        (2.0, 2.0, FRAC_PI_4),
        (2.3, 1.9, 0.3),
        (1.9, 2.3, -0.3),
        (2.2, 2.2, 1.0),
        (2.6, 2.6, 0.0),
    ] {
        let piece = boxed(Vec3::new(x, 0.5, z), yaw, Vec3::new(0.5, 0.5, 0.4));
        let (after, r) = resolved(&room, &piece, &[]);
        assert!(r.resolved, "({x}, {z}): {r:?}");
        assert_inside(&layout, &after);
    }
}

#[test]
fn at_a_reflex_corner_the_piece_leaves_the_wall_it_went_into() {
    // In the upper arm, poking 0.3 m through the inner wall x = 2 (wall 3), and so also into
    // the slab behind wall 2 (z = 2) from its end: out along −x by 0.3, not down by 1 m.
    let room = RoomCollider::new(&l_room()).unwrap();
    let piece = boxed(Vec3::new(1.9, 0.5, 2.75), 0.0, Vec3::new(0.4, 0.5, 0.25));
    let r = room.resolve_room(&piece).unwrap();
    assert!(
        r.translation.abs_diff_eq(Vec3::new(-0.3, 0.0, 0.0), 1e-5),
        "{r:?}"
    );
}

#[test]
fn non_convex_rooms_do_not_push_across_themselves() {
    // In the U's left arm, wholly inside, behind the infinite line of the notch's right side.
    let layout = u_room();
    let room = RoomCollider::new(&layout).unwrap();
    let piece = boxed(Vec3::new(1.0, 0.5, 2.5), 0.0, Vec3::new(0.5, 0.5, 0.5));
    let r = room.resolve_room(&piece).unwrap();
    assert_eq!(r.translation, Vec3::ZERO);
    // Poking into the notch from the left arm: back out to the left.
    let piece = boxed(Vec3::new(1.8, 0.5, 2.5), 0.0, Vec3::new(0.5, 0.5, 0.5));
    let (after, r) = resolved(&room, &piece, &[]);
    assert!(
        r.translation.abs_diff_eq(Vec3::new(-0.3, 0.0, 0.0), 1e-5),
        "{r:?}"
    );
    assert_inside(&layout, &after);
}

#[test]
fn a_piece_dragged_out_of_the_room_comes_back_in() {
    let layout = l_room();
    let room = RoomCollider::new(&layout).unwrap();
    for (x, z) in [
        (2.0, -3.0),
        (6.0, 1.0),
        (3.0, 3.0),
        (6.0, 6.0),
        (-2.0, -2.0),
    ] {
        let piece = boxed(Vec3::new(x, 0.5, z), 0.4, Vec3::new(0.4, 0.5, 0.3));
        let (after, r) = resolved(&room, &piece, &[]);
        assert!(r.resolved, "({x}, {z}): {r:?}");
        assert_inside(&layout, &after);
    }
}

#[test]
fn floor_and_ceiling_push_vertically() {
    let room = RoomCollider::new(&rectangle()).unwrap();
    let half = Vec3::new(0.3, 0.4, 0.3);
    let sunk = room
        .resolve_room(&boxed(Vec3::new(2.0, 0.1, 1.5), 0.2, half))
        .unwrap();
    assert!(
        sunk.translation.abs_diff_eq(Vec3::new(0.0, 0.3, 0.0), 1e-5),
        "{sunk:?}"
    );
    let high = room
        .resolve_room(&boxed(Vec3::new(2.0, 2.3, 1.5), 0.2, half))
        .unwrap();
    assert!(
        high.translation
            .abs_diff_eq(Vec3::new(0.0, -0.2, 0.0), 1e-5),
        "{high:?}"
    );
    // Taller than the room: stands on the floor, reported unresolved.
    let tall = boxed(Vec3::new(2.0, 1.0, 1.5), 0.0, Vec3::new(0.3, 1.5, 0.3));
    let r = room.resolve_room(&tall).unwrap();
    assert!(!r.resolved);
    assert!((r.residual_depth_m - 0.5).abs() < 1e-5, "{r:?}");
    assert!((tall.aabb().0.y + r.translation.y).abs() < 1e-5);
}

#[test]
fn a_piece_larger_than_the_room_is_best_effort_and_flagged() {
    let room = RoomCollider::new(&rectangle()).unwrap();
    let huge = boxed(Vec3::new(2.0, 0.5, 1.5), 0.3, Vec3::new(3.0, 0.5, 0.5));
    let r = room.resolve_room(&huge).unwrap();
    assert!(!r.resolved);
    assert!(r.translation.is_finite() && r.residual_depth_m.is_finite());
    assert!(r.residual_depth_m > 0.5);
}

#[test]
fn snap_to_floor_puts_the_lowest_point_on_the_floor() {
    let layout = Layout {
        floor_y: -1.4,
        ..rectangle()
    };
    let room = RoomCollider::new(&layout).unwrap();
    let tilted = Collider::Box(
        Obb::new(
            Vec3::new(1.0, 0.3, 1.0),
            Quat::from_rotation_x(0.4) * Quat::from_rotation_y(0.8),
            Vec3::new(0.3, 0.2, 0.5),
        )
        .unwrap(),
    );
    let t = room.snap_to_floor(&tilted).unwrap();
    assert_eq!((t.x, t.z), (0.0, 0.0));
    let lowest = corners_of(&tilted.translated(t))
        .iter()
        .map(|c| c.y)
        .fold(f32::INFINITY, f32::min);
    assert!((lowest - -1.4).abs() < 1e-5, "{lowest}");
}

/// Checks a snap against wall `wall` of `layout`: front along the inward normal, back on the
/// wall, inside the room.
fn check_snap(layout: &Layout, piece: &Collider, snap: &WallSnap, wall: usize) {
    assert_eq!(snap.wall, wall);
    let n = layout.wall_inward_normal(wall);
    let front = snap.rotation * Vec3::Z;
    assert!(
        front.abs_diff_eq(Vec3::new(n.x, 0.0, n.y), 1e-5),
        "front {front} vs {n}"
    );
    let (start, _) = layout.wall(wall);
    let mut after = piece.clone();
    if let Collider::Box(b) = &mut after {
        b.rotation = snap.rotation;
        b.centre += snap.translation;
    }
    let back = corners_of(&after)
        .iter()
        .map(|c| n.dot(Vec2::new(c.x, c.z) - start))
        .fold(f32::INFINITY, f32::min);
    assert!(back.abs() < TOL, "back {back} m from wall {wall}");
    assert_inside(layout, &after);
}

#[test]
fn snap_to_wall_on_every_wall_of_a_rectangle_and_an_l() {
    for layout in [rectangle(), l_room()] {
        let room = RoomCollider::new(&layout).unwrap();
        let half = Vec3::new(0.45, 0.4, 0.3);
        for wall in 0..layout.walls.len() {
            let (a, b) = layout.wall(wall);
            let n = layout.wall_inward_normal(wall);
            for yaw in [0.0, 0.7, -2.0, PI] {
                // 0.7 m in front of the middle of the wall (0.16 to 0.4 m from the footprint),
                // nearer to it than to any other wall, turned arbitrarily.
                let p = a.lerp(b, 0.5) + n * 0.7;
                let piece = boxed(Vec3::new(p.x, 0.4, p.y), yaw, half);
                let snap = room.snap_to_wall(&piece, 0.5).unwrap().unwrap();
                check_snap(&layout, &piece, &snap, wall);
                assert!(snap.fits_along_wall);
                assert!(snap.translation.y == 0.0);
            }
        }
    }
}

#[test]
fn snap_slides_a_piece_back_within_the_wall_ends() {
    // Below wall 2 of the L (z = 2, from x = 4 to the reflex corner at x = 2), turned with its
    // long side across; once turned along the wall it would overhang the reflex corner by
    // 0.15 m, so it slides back to start at x = 2.
    let layout = l_room();
    let room = RoomCollider::new(&layout).unwrap();
    let piece = boxed(
        Vec3::new(2.3, 0.4, 1.4),
        FRAC_PI_2,
        Vec3::new(0.45, 0.4, 0.2),
    );
    let snap = room.snap_to_wall(&piece, 0.5).unwrap().unwrap();
    check_snap(&layout, &piece, &snap, 2);
    assert!(snap.fits_along_wall);
    assert!(
        snap.translation
            .abs_diff_eq(Vec3::new(0.15, 0.0, 0.4), 1e-5),
        "{snap:?}"
    );
    // Longer than the wall: kept where it is along it. (As near to the reflex corner's other
    // wall; its back already faces wall 2, which breaks the tie.)
    let long = boxed(Vec3::new(2.6, 0.4, 1.75), PI, Vec3::new(1.2, 0.4, 0.2));
    let snap = room.snap_to_wall(&long, 1.0).unwrap().unwrap();
    assert_eq!(snap.wall, 2);
    assert!(!snap.fits_along_wall);
    assert!(snap.translation.x.abs() < 1e-5, "{snap:?}");
}

#[test]
fn snap_keeps_the_position_along_the_wall_and_respects_the_distance() {
    let room = RoomCollider::new(&rectangle()).unwrap();
    let piece = boxed(Vec3::new(1.7, 0.4, 0.8), 0.3, Vec3::new(0.5, 0.4, 0.25));
    let snap = room.snap_to_wall(&piece, 1.0).unwrap().unwrap();
    assert_eq!(snap.wall, 0);
    // Turning about the centre keeps x; only z moves, to put the back (0.25 deep) on z = 0.
    assert!(
        snap.translation
            .abs_diff_eq(Vec3::new(0.0, 0.0, 0.25 - 0.8), 1e-5),
        "{snap:?}"
    );
    assert_eq!(room.snap_to_wall(&piece, 0.1).unwrap(), None);
    assert!(matches!(
        room.snap_to_wall(&piece, -1.0),
        Err(CollideError::NegativeDistance { .. })
    ));
    assert!(matches!(
        room.snap_to_wall(&piece, f32::NAN),
        Err(CollideError::NonFinite { .. })
    ));
    // The Bevy recipe gives the same box.
    let (t, r) = snap.apply(Vec3::new(1.7, 0.4, 0.8), Quat::from_rotation_y(0.3));
    assert!(t.abs_diff_eq(Vec3::new(1.7, 0.4, 0.25), 1e-5) && r.abs_diff_eq(snap.rotation, 1e-6));
}

#[test]
fn snap_turns_a_hull_about_its_pose_origin() {
    let layout = l_room();
    let room = RoomCollider::new(&layout).unwrap();
    // A chair-like hull whose origin is at its back bottom, not its centre.
    let pts: Vec<Vec3> = (0..8)
        .map(|k| {
            Vec3::new(
                if k & 1 != 0 { 0.25 } else { -0.25 },
                if k & 2 != 0 { 0.9 } else { 0.0 },
                if k & 4 != 0 { 0.5 } else { 0.0 },
            )
        })
        .collect();
    let local = ConvexHull::from_points(&pts).unwrap();
    let (t0, r0) = (Vec3::new(1.5, 0.0, 3.0), Quat::from_rotation_y(2.5));
    let piece = Collider::Hull(PosedHull::new(&local, t0, r0, Vec3::ONE).unwrap());
    // Nearest: the inner wall x = 2 (wall 3), facing −x.
    let snap = room.snap_to_wall(&piece, 1.0).unwrap().unwrap();
    assert_eq!(snap.wall, 3);
    let (t, r) = snap.apply(t0, r0);
    let after = Collider::Hull(PosedHull::new(&local, t, r, Vec3::ONE).unwrap());
    assert!((r * Vec3::Z).abs_diff_eq(Vec3::NEG_X, 1e-5));
    let back = after.aabb().1.x;
    assert!((back - 2.0).abs() < TOL, "{back}");
    assert_inside(&layout, &after);
    // The pose origin is at the back: on the wall too.
    assert!((t.x - 2.0).abs() < TOL, "{t}");
}

#[test]
fn resolve_separates_a_piece_from_the_others() {
    let layout = rectangle();
    let room = RoomCollider::new(&layout).unwrap();
    let table = boxed(Vec3::new(2.0, 0.4, 1.5), 0.3, Vec3::new(0.6, 0.4, 0.4));
    let chair = boxed(Vec3::new(2.5, 0.4, 1.3), -0.2, Vec3::new(0.25, 0.4, 0.25));
    let (after, r) = resolved(&room, &chair, std::slice::from_ref(&table));
    assert!(r.resolved, "{r:?}");
    assert!(after.penetration(&table).is_none_or(|p| p.depth_m < TOL));
    assert_inside(&layout, &after);
}

#[test]
fn between_a_wall_and_a_piece_the_piece_slides_along_the_wall() {
    // A cabinet 0.3 m off wall 0 (z = 0); a chair squeezed in between. Its MTV out of the
    // cabinet is −z, straight into the wall, so after the wall pushes back it must leave
    // sideways: +x by 0.45 m, the shorter way.
    let layout = rectangle();
    let room = RoomCollider::new(&layout).unwrap();
    let cabinet = boxed(Vec3::new(2.0, 0.4, 0.6), 0.0, Vec3::new(0.5, 0.4, 0.3));
    let chair = boxed(Vec3::new(2.3, 0.4, 0.25), 0.0, Vec3::new(0.25, 0.4, 0.25));
    let (after, r) = resolved(&room, &chair, std::slice::from_ref(&cabinet));
    assert!(r.resolved, "{r:?}");
    assert!(after.penetration(&cabinet).is_none_or(|p| p.depth_m < TOL));
    assert_inside(&layout, &after);
    assert!(
        r.translation.abs_diff_eq(Vec3::new(0.45, 0.0, 0.0), 1e-4),
        "{r:?}"
    );
}

/// Six pieces standing clear of each other in the L room.
fn furniture() -> Vec<Collider> {
    vec![
        boxed(Vec3::new(0.5, 0.4, 0.4), 0.0, Vec3::new(0.5, 0.4, 0.4)),
        boxed(Vec3::new(2.5, 0.3, 0.8), 0.4, Vec3::new(0.4, 0.3, 0.3)),
        boxed(Vec3::new(3.6, 0.5, 1.5), 0.0, Vec3::new(0.4, 0.5, 0.5)),
        boxed(Vec3::new(0.4, 0.4, 2.0), 1.2, Vec3::new(0.3, 0.4, 0.2)),
        boxed(Vec3::new(1.5, 0.2, 3.5), 0.0, Vec3::new(0.5, 0.2, 0.5)),
        boxed(Vec3::new(1.3, 0.4, 1.5), 0.8, Vec3::new(0.25, 0.4, 0.25)),
    ]
}

#[test]
fn small_pieces_dropped_anywhere_in_a_furnished_room_find_a_place() {
    let layout = l_room();
    let room = RoomCollider::new(&layout).unwrap();
    let others = furniture();
    for (i, a) in others.iter().enumerate() {
        for b in &others[i + 1..] {
            assert!(a.penetration(b).is_none(), "the furniture itself overlaps");
        }
    }
    let mut found = 0;
    let mut tried = 0;
    for i in 0..20 {
        for j in 0..20 {
            let p = Vec2::new(0.1 + 0.2 * i as f32, 0.1 + 0.2 * j as f32);
            if !inside_polygon(&layout.walls, p) {
                continue;
            }
            tried += 1;
            let piece = boxed(Vec3::new(p.x, 0.25, p.y), 0.3 * i as f32, Vec3::splat(0.2));
            let (after, r) = resolved(&room, &piece, &others);
            if r.resolved {
                found += 1;
                assert_inside(&layout, &after);
            }
        }
    }
    assert!(found * 100 >= tried * 97, "{found} of {tried} resolved");
}

#[test]
fn a_wedged_piece_is_flagged() {
    // A corridor of furniture narrower than the piece, against a wall on one side.
    let layout = rectangle();
    let room = RoomCollider::new(&layout).unwrap();
    let left = boxed(Vec3::new(0.5, 0.4, 1.5), 0.0, Vec3::new(0.5, 0.4, 1.5));
    let right = boxed(Vec3::new(3.5, 0.4, 1.5), 0.0, Vec3::new(0.5, 0.4, 1.5));
    let wide = boxed(Vec3::new(2.0, 0.4, 1.5), 0.0, Vec3::new(1.2, 0.4, 0.3));
    let r = room.resolve(&wide, &[left, right]).unwrap();
    assert!(!r.resolved, "{r:?}");
    assert!(r.translation.is_finite() && r.residual_depth_m > 0.1);
}

#[test]
fn non_finite_pieces_are_errors_and_non_finite_others_are_skipped() {
    let room = RoomCollider::new(&rectangle()).unwrap();
    let bad = Collider::Box(Obb {
        centre: Vec3::new(f32::NAN, 0.0, 0.0),
        rotation: Quat::IDENTITY,
        half_extents_m: Vec3::ONE,
    });
    let good = boxed(Vec3::new(2.0, 0.4, 1.5), 0.0, Vec3::splat(0.3));
    assert!(matches!(
        room.resolve_room(&bad),
        Err(CollideError::NonFinite { .. })
    ));
    assert!(room.snap_to_floor(&bad).is_err());
    assert!(room.snap_to_wall(&bad, 1.0).is_err());
    let negative = Collider::Box(Obb {
        half_extents_m: Vec3::new(1.0, -1.0, 1.0),
        ..Obb::new(Vec3::ZERO, Quat::IDENTITY, Vec3::ONE).unwrap()
    });
    assert!(matches!(
        room.resolve_room(&negative),
        Err(CollideError::NegativeExtent { .. })
    ));
    let r = room.resolve(&good, &[bad]).unwrap();
    assert!(r.resolved && r.translation == Vec3::ZERO);
}

proptest! {
    #[test]
    fn any_box_that_fits_ends_inside_the_l(
        x in -1.0f32..5.0,
        z in -1.0f32..5.0,
        y in -0.5f32..3.0,
        yaw in 0.0f32..6.3,
        half in prop::array::uniform3(0.05f32..0.6),
    ) {
        let layout = l_room();
        let room = RoomCollider::new(&layout).unwrap();
        let piece = boxed(Vec3::new(x, y, z), yaw, Vec3::from_array(half));
        let (after, r) = resolved(&room, &piece, &[]);
        prop_assert!(r.resolved, "{r:?}");
        assert_inside(&layout, &after);
    }

    #[test]
    fn any_box_that_fits_ends_inside_the_u(
        x in -1.0f32..7.0,
        z in -1.0f32..5.0,
        yaw in 0.0f32..6.3,
        half in prop::array::uniform3(0.05f32..0.35),
    ) {
        // Pieces under 1 m across fit even the U's 1 m deep bottom strip.
        let layout = u_room();
        let room = RoomCollider::new(&layout).unwrap();
        let piece = boxed(Vec3::new(x, 0.5, z), yaw, Vec3::from_array(half));
        let (after, r) = resolved(&room, &piece, &[]);
        prop_assert!(r.resolved, "{r:?}");
        assert_inside(&layout, &after);
    }

    #[test]
    fn a_resolved_piece_is_clear_of_room_and_furniture(
        x in 0.0f32..4.0,
        z in 0.0f32..4.0,
        yaw in 0.0f32..6.3,
        half in prop::array::uniform3(0.1f32..0.4),
    ) {
        let layout = l_room();
        let room = RoomCollider::new(&layout).unwrap();
        let others = furniture();
        let piece = boxed(Vec3::new(x, 0.4, z), yaw, Vec3::from_array(half));
        let (after, r) = resolved(&room, &piece, &others);
        if r.resolved {
            assert_inside(&layout, &after);
            for o in &others {
                prop_assert!(after.penetration(o).is_none_or(|p| p.depth_m < TOL), "{r:?}");
            }
        } else {
            prop_assert!(r.residual_depth_m > CONTACT_TOLERANCE_M && r.translation.is_finite());
        }
    }

    #[test]
    fn snapping_then_snapping_again_stays_put(
        x in 0.3f32..3.7, z in 0.3f32..2.7, yaw in 0.0f32..6.3,
    ) {
        let layout = rectangle();
        let room = RoomCollider::new(&layout).unwrap();
        let piece = boxed(Vec3::new(x, 0.4, z), yaw, Vec3::new(0.4, 0.4, 0.2));
        let Some(s) = room.snap_to_wall(&piece, 5.0).unwrap() else {
            return Err(TestCaseError::fail("a wall is always within 5 m"));
        };
        check_snap(&layout, &piece, &s, s.wall);
        let Collider::Box(b) = piece else { unreachable!() };
        let snapped = Collider::Box(Obb { centre: b.centre + s.translation, rotation: s.rotation, ..b });
        let again = room.snap_to_wall(&snapped, 5.0).unwrap().unwrap();
        prop_assert_eq!(again.wall, s.wall);
        prop_assert!(again.translation.length() < 1e-4, "{:?}", again);
        prop_assert!(again.delta_rotation.angle_between(Quat::IDENTITY) < 1e-3);
    }
}

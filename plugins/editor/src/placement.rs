//! Where a dragged piece may go.
//!
//! A drag proposes a new position every frame; the pointer can jump half a room in one frame, so
//! resolving only the proposed position would let a piece tunnel through a thin table or snap to
//! the far side of a wall. [`sweep`] walks from the last valid position towards the proposed one
//! in steps no longer than a third of the piece's smallest horizontal size (and at most
//! [`MAX_STEPS`] of them), and resolves the collisions with the room and the other pieces after
//! each step (`room::collide`'s [`RoomCollider::resolve`]): the piece slides along what it
//! meets and stops where the pointer's pull is balanced, as a real piece of furniture pushed
//! against a wall would.
//!
//! [`drop_to_support`] is what happens when the piece is released: it comes down onto the
//! highest thing under it that is not above it: the floor, or the top of another piece (a lamp
//! onto a side table). The candidates are exact: the height at which the piece, lowered to the
//! floor, would leave each other piece upwards (`Collider::penetration_along`).

use glam::Vec3;
use room::collide::{CONTACT_TOLERANCE_M, CollideError, Collider, RoomCollider};

/// The most steps a sweep takes (a drag across a 10 m room with a 20 cm piece: 150).
pub const MAX_STEPS: usize = 256;

/// The end of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Swept {
    /// The move of the piece from where it was, world frame, m.
    pub translation: Vec3,
    /// Whether the piece is clear of everything where it ends.
    pub resolved: bool,
}

/// Moves `piece` towards `piece + wanted` through the room and around `others` (see the module
/// docs). Without a room, only the other pieces stop it. Fails on a non-finite piece; a
/// non-finite `wanted` moves nothing.
pub fn sweep(
    room: Option<&RoomCollider>,
    piece: &Collider,
    wanted: Vec3,
    others: &[Collider],
) -> Result<Swept, CollideError> {
    piece.validate()?;
    if !wanted.is_finite() {
        return Ok(Swept {
            translation: Vec3::ZERO,
            resolved: true,
        });
    }
    let (lo, hi) = piece.aabb();
    let size = hi - lo;
    let step_m = (size.x.min(size.z).min(size.y) / 3.0).max(0.01);
    let steps = ((wanted.length() / step_m).ceil() as usize).clamp(1, MAX_STEPS);
    let step = wanted / steps as f32;
    let mut at = Vec3::ZERO;
    let mut resolved = true;
    for _ in 0..steps {
        let moved = piece.translated(at + step);
        let fix = resolve(room, &moved, others)?;
        at += step + fix.0;
        resolved = fix.1;
    }
    Ok(Swept {
        translation: at,
        resolved,
    })
}

/// The push that takes `piece` out of the room's boundary and `others` (without a room, out of
/// `others` alone), and whether it is then free.
pub fn resolve(
    room: Option<&RoomCollider>,
    piece: &Collider,
    others: &[Collider],
) -> Result<(Vec3, bool), CollideError> {
    if let Some(room) = room {
        let r = room.resolve(piece, others)?;
        return Ok((r.translation, r.resolved));
    }
    // No room: push out of the others one by one, a few rounds.
    let mut total = Vec3::ZERO;
    for _ in 0..8 {
        let moved = piece.translated(total);
        match others.iter().find_map(|o| moved.penetration(o)) {
            Some(p) => total += p.translation(),
            None => return Ok((total, true)),
        }
    }
    Ok((total, false))
}

/// How far a piece may still be pushed and count as clear, m.
pub const CLEAR_M: f32 = 1e-3;
/// How far a piece may be lifted and count as clear (onto a rug), m.
pub const STEP_UP_M: f32 = 0.05;

/// Where a group may slide to find room: along its wall, and out of it into the room.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slide {
    /// Along the wall (either way), unit or zero.
    pub along: Vec3,
    /// Out of the wall into the room, unit or zero.
    pub out: Vec3,
    /// The step between the places tried, metres.
    pub step_m: f32,
    /// How far along the wall to look, either way, metres.
    pub reach_along_m: f32,
    /// How far out of the wall to look, metres.
    pub reach_out_m: f32,
}

/// The nearest slide of `pieces` together (along the wall first: a step out of it counts as
/// three along) after which each is clear of the room and of `others`, or needs at most a lift of
/// [`STEP_UP_M`] (onto a rug). The pieces' own arrangement is kept: they may touch or overlap
/// each other, as a table on a rug does. `None` when no slide within reach clears them all.
pub fn slide_clear(
    room: Option<&RoomCollider>,
    pieces: &[Collider],
    others: &[Collider],
    slide: &Slide,
) -> Result<Option<Vec3>, CollideError> {
    for piece in pieces {
        piece.validate()?;
    }
    let steps = |reach: f32, dir: Vec3| {
        if dir == Vec3::ZERO || slide.step_m.is_nan() || slide.step_m <= 0.0 || !reach.is_finite() {
            0
        } else {
            ((reach.max(0.0) / slide.step_m) as i32).min(4 * MAX_STEPS as i32)
        }
    };
    let (along, out) = (
        steps(slide.reach_along_m, slide.along),
        steps(slide.reach_out_m, slide.out),
    );
    let mut candidates: Vec<(i32, i32)> = (0..=out)
        .flat_map(|o| (-along..=along).map(move |a| (a, o)))
        .collect();
    candidates.sort_by_key(|&(a, o)| (a.abs() + 3 * o, a < 0));
    let clear = |shift: Vec3| -> Result<bool, CollideError> {
        for piece in pieces {
            let (fix, resolved) = resolve(room, &piece.translated(shift), others)?;
            let sideways = fix.x.hypot(fix.z);
            if !resolved || sideways > CLEAR_M || !(-CLEAR_M..=STEP_UP_M).contains(&fix.y) {
                return Ok(false);
            }
        }
        Ok(true)
    };
    for (a, o) in candidates {
        let shift = (slide.along * a as f32 + slide.out * o as f32) * slide.step_m;
        if clear(shift)? {
            return Ok(Some(shift));
        }
    }
    Ok(None)
}

/// The vertical move that sets `piece` down on the floor or on the highest other piece below
/// its bottom (within [`CONTACT_TOLERANCE_M`]); it never moves a piece up, except out of the
/// floor. Without a room the floor is `floor_y`.
pub fn drop_to_support(
    room: Option<&RoomCollider>,
    floor_y: f32,
    piece: &Collider,
    others: &[Collider],
) -> Result<Vec3, CollideError> {
    piece.validate()?;
    let floor_y = room.map_or(floor_y, RoomCollider::floor_y);
    let bottom = piece.aabb().0.y;
    let height = (bottom - floor_y).max(0.0);
    let on_floor = piece.translated(Vec3::Y * (floor_y - bottom));
    let clear_at = |lift: f32| {
        let p = on_floor.translated(Vec3::Y * lift);
        others.iter().all(|o| p.penetration(o).is_none())
    };
    let mut candidates: Vec<f32> = others
        .iter()
        .filter_map(|o| on_floor.penetration_along(o, Vec3::Y))
        .filter(|&lift| lift <= height + CONTACT_TOLERANCE_M)
        .collect();
    candidates.sort_by(|a, b| b.total_cmp(a));
    let lift = candidates
        .into_iter()
        .find(|&lift| clear_at(lift))
        .unwrap_or(0.0);
    Ok(Vec3::Y * (floor_y + lift - bottom))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;
    use room::collide::Obb;

    fn cube(centre: Vec3, half: Vec3) -> Collider {
        Obb::new(centre, Quat::IDENTITY, half)
            .unwrap_or_else(|e| panic!("{e}"))
            .into()
    }

    /// A 4 × 3 m room, floor at −1.6, ceiling at 1.2, walls at x = ±2, z = ±1.5.
    fn room() -> RoomCollider {
        RoomCollider::new(&crate::test_room(-1.6, 1.2)).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn a_group_slides_along_the_wall_to_the_nearest_clear_stretch() {
        let room = room();
        // A cabinet against the wall z = −1.5 at x ∈ [−0.5, 0.5]; a pair (a rug under a table)
        // placed right on it.
        let cabinet = cube(Vec3::new(0.0, -1.1, -1.2), Vec3::new(0.5, 0.5, 0.3));
        let rug = cube(Vec3::new(0.3, -1.595, -1.0), Vec3::new(0.6, 0.005, 0.4));
        let table = cube(Vec3::new(0.3, -1.3, -1.0), Vec3::new(0.4, 0.3, 0.3));
        let pair = [rug, table];
        let slide = Slide {
            along: Vec3::X,
            out: Vec3::Z,
            step_m: 0.05,
            reach_along_m: 3.0,
            reach_out_m: 0.0,
        };
        let others = [cabinet.clone()];
        let shift = slide_clear(Some(&room), &pair, &others, &slide)
            .unwrap_or_else(|e| panic!("{e}"))
            .unwrap_or_else(|| panic!("no clear stretch"));
        // The rug's left edge must clear the cabinet's right (x = 0.5): 0.3 − 0.6 + s ≥ 0.5.
        assert!((shift.x - 0.8).abs() < 0.051, "{shift}");
        assert!(shift.y == 0.0 && shift.z == 0.0);
        // Too short a reach along the wall: out of it instead, past the cabinet's front.
        let short = Slide {
            reach_along_m: 0.3,
            reach_out_m: 1.0,
            ..slide
        };
        let out = slide_clear(Some(&room), &pair, &others, &short)
            .unwrap_or_else(|e| panic!("{e}"))
            .unwrap_or_else(|| panic!("no way out"));
        assert!(out.z > 0.0 && out.x.abs() <= 0.3 + 1e-6, "{out}");
        let none = Slide {
            reach_out_m: 0.0,
            ..short
        };
        assert_eq!(
            slide_clear(Some(&room), &pair, &others, &none).ok(),
            Some(None)
        );
        // Already clear needs no slide.
        let free = slide_clear(Some(&room), &pair, &[], &none);
        assert_eq!(free.ok(), Some(Some(Vec3::ZERO)));
    }

    #[test]
    fn a_fast_drag_does_not_tunnel_through_a_thin_piece() {
        // A 10 cm-thick panel across the room at x = 0; a chair dragged from x = −1 to x = +1 in
        // one frame stops against it.
        let panel = cube(Vec3::new(0.0, -1.0, 0.0), Vec3::new(0.05, 0.6, 1.4));
        let chair = cube(Vec3::new(-1.0, -1.3, 0.0), Vec3::splat(0.25));
        let r = room();
        let s = sweep(
            Some(&r),
            &chair,
            Vec3::new(2.0, 0.0, 0.0),
            std::slice::from_ref(&panel),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let end = chair.translated(s.translation);
        assert!(end.penetration(&panel).is_none());
        let right = end.aabb().1.x;
        assert!(
            (right - -0.05).abs() < 1e-3,
            "stopped at {right}, expected at the panel's face"
        );
        assert!(s.resolved);
    }

    #[test]
    fn a_drag_into_a_wall_slides_along_it() {
        let chair = cube(Vec3::new(1.0, -1.3, 0.0), Vec3::splat(0.25));
        let r = room();
        let s = sweep(Some(&r), &chair, Vec3::new(3.0, 0.0, 0.5), &[])
            .unwrap_or_else(|e| panic!("{e}"));
        let (lo, hi) = chair.translated(s.translation).aabb();
        assert!((hi.x - 2.0).abs() < 1e-3, "against the wall at x = 2: {hi}");
        assert!(
            (lo.z - (-0.25 + 0.5)).abs() < 1e-3,
            "kept its motion along the wall: {lo}"
        );
    }

    #[test]
    fn a_drag_down_stops_at_the_floor_and_up_at_the_ceiling() {
        let chair = cube(Vec3::new(0.0, -1.0, 0.0), Vec3::splat(0.25));
        let r = room();
        let down = sweep(Some(&r), &chair, Vec3::new(0.0, -5.0, 0.0), &[])
            .unwrap_or_else(|e| panic!("{e}"));
        assert!((chair.translated(down.translation).aabb().0.y - -1.6).abs() < 1e-3);
        let up = sweep(Some(&r), &chair, Vec3::new(0.0, 5.0, 0.0), &[])
            .unwrap_or_else(|e| panic!("{e}"));
        assert!((chair.translated(up.translation).aabb().1.y - 1.2).abs() < 1e-3);
    }

    #[test]
    fn non_finite_input_is_refused_or_ignored() {
        let chair = cube(Vec3::ZERO, Vec3::splat(0.25));
        let s = sweep(None, &chair, Vec3::NAN, &[]).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.translation, Vec3::ZERO);
        let bad = cube(Vec3::ZERO, Vec3::splat(0.25)).translated(Vec3::splat(f32::INFINITY));
        assert!(sweep(None, &bad, Vec3::X, &[]).is_err());
        assert!(drop_to_support(None, 0.0, &bad, &[]).is_err());
    }

    #[test]
    fn a_released_lamp_lands_on_the_table_under_it_and_a_chair_beside_it_on_the_floor() {
        let r = room();
        // A table top from y = −0.9 to −0.85 (a slab standing on the floor as one box).
        let table = cube(Vec3::new(0.0, -1.225, 0.0), Vec3::new(0.6, 0.375, 0.4));
        let lamp = cube(Vec3::new(0.1, 0.0, 0.1), Vec3::new(0.1, 0.2, 0.1));
        let drop = drop_to_support(Some(&r), 0.0, &lamp, std::slice::from_ref(&table))
            .unwrap_or_else(|e| panic!("{e}"));
        let bottom = lamp.translated(drop).aabb().0.y;
        assert!((bottom - -0.85).abs() < 1e-4, "on the table top: {bottom}");
        let chair = cube(Vec3::new(1.2, 0.0, 0.0), Vec3::splat(0.25));
        let drop = drop_to_support(Some(&r), 0.0, &chair, std::slice::from_ref(&table))
            .unwrap_or_else(|e| panic!("{e}"));
        assert!((chair.translated(drop).aabb().0.y - -1.6).abs() < 1e-4);
        // Under the table's top (inside its box) a piece is not lifted onto it: it never goes up.
        let low = cube(Vec3::new(0.0, -1.4, 0.0), Vec3::splat(0.1));
        let drop = drop_to_support(Some(&r), 0.0, &low, &[table]).unwrap_or_else(|e| panic!("{e}"));
        assert!(drop.y <= 0.0);
        // Sunk into the floor, a piece comes up onto it.
        let sunk = cube(Vec3::new(1.0, -1.7, 0.0), Vec3::splat(0.25));
        let drop = drop_to_support(Some(&r), 0.0, &sunk, &[]).unwrap_or_else(|e| panic!("{e}"));
        assert!((sunk.translated(drop).aabb().0.y - -1.6).abs() < 1e-4);
    }
}

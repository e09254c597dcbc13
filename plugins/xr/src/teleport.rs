//! Teleport on the floor: the arc a controller throws, where it lands, and why it may not.
//!
//! The controller throws a point at [`LAUNCH_SPEED_M_S`] along its aim; it falls under
//! [`GRAVITY_M_S2`] and is followed in steps of [`STEP_S`] for at most [`MAX_FLIGHT_S`] (a
//! level throw from a hand at 1.2 m lands about 4 m away, a 45° one about 7.5 m). The first thing
//! the arc meets decides: the floor is a landing, a wall, the ceiling or a piece of furniture
//! stops it (a user cannot stand on a sofa or outside the room). A landing is only offered where
//! the walker's body ([`editor::walk::body`]) fits: pushed clear of the walls and the furniture
//! by at most [`MAX_NUDGE_M`], else it is refused as [`Blocked::NoSpace`]. What lies lower than
//! the walker's ankle (a rug) neither stops the arc nor the body.

use editor::walk;
use glam::{Quat, Vec2, Vec3};
use room::collide::{Collider, Obb, RoomCollider};

/// The speed the arc leaves the controller at, m/s.
pub const LAUNCH_SPEED_M_S: f32 = 8.0;
/// The arc's fall, m/s².
pub const GRAVITY_M_S2: f32 = 9.81;
/// The time step the arc is followed in, s.
pub const STEP_S: f32 = 0.02;
/// The longest the arc is followed, s.
pub const MAX_FLIGHT_S: f32 = 2.5;
/// The most a landing is moved to fit the walker's body, m.
pub const MAX_NUDGE_M: f32 = 0.25;

/// What stopped an arc.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Blocked {
    Wall,
    Ceiling,
    Furniture,
    /// It reached the floor where the walker's body does not fit.
    NoSpace,
}

/// Where an arc ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Landing {
    /// A floor point the head can be brought over.
    Floor(Vec3),
    /// Stopped at `at` by `by`.
    Blocked { at: Vec3, by: Blocked },
    /// It met nothing in its flight (aimed up into an open room, or the aim is not finite).
    Nowhere,
}

/// An arc and its end.
#[derive(Debug, Clone, PartialEq)]
pub struct Aim {
    /// The arc's points from the controller to where it ends, for drawing.
    pub points: Vec<Vec3>,
    pub landing: Landing,
}

/// The arc thrown from `from` along `dir` in the room (`None`: only the floor at `floor_y` and
/// `pieces` are there).
pub fn aim(
    room: Option<&RoomCollider>,
    floor_y: f32,
    pieces: &[Collider],
    from: Vec3,
    dir: Vec3,
) -> Aim {
    let dir = dir.normalize_or_zero();
    let floor_y = room.map_or(floor_y, RoomCollider::floor_y);
    if !from.is_finite() || dir == Vec3::ZERO || !floor_y.is_finite() {
        return Aim {
            points: Vec::new(),
            landing: Landing::Nowhere,
        };
    }
    // Rugs and the like are walked over and thrown across.
    let tall: Vec<&Collider> = pieces
        .iter()
        .filter(|p| p.aabb().1.y > floor_y + walk::ANKLE_M)
        .collect();
    let at = |t: f32| from + dir * LAUNCH_SPEED_M_S * t - Vec3::Y * (GRAVITY_M_S2 / 2.0 * t * t);
    let mut points = vec![from];
    let steps = (MAX_FLIGHT_S / STEP_S).round() as usize;
    for i in 1..=steps {
        let (a, b) = (at((i - 1) as f32 * STEP_S), at(i as f32 * STEP_S));
        if let Some((f, by)) = first_stop(room, floor_y, &tall, a, b) {
            let stop = a.lerp(b, f);
            points.push(stop);
            let landing = match by {
                None => land(room, floor_y, pieces, stop),
                Some(by) => Landing::Blocked { at: stop, by },
            };
            return Aim { points, landing };
        }
        points.push(b);
    }
    Aim {
        points,
        landing: Landing::Nowhere,
    }
}

/// Where along the segment `a`→`b` (a fraction) the arc first meets something, and what: `None`
/// for the floor.
fn first_stop(
    room: Option<&RoomCollider>,
    floor_y: f32,
    tall: &[&Collider],
    a: Vec3,
    b: Vec3,
) -> Option<(f32, Option<Blocked>)> {
    let mut hits: Vec<(f32, Option<Blocked>)> = Vec::new();
    if b.y <= floor_y {
        hits.push((crossing(a.y, b.y, floor_y), None));
    }
    if let Some(room) = room {
        if b.y >= room.ceiling_y() {
            hits.push((crossing(a.y, b.y, room.ceiling_y()), Some(Blocked::Ceiling)));
        }
        let inside = |f: f32| {
            let p = a.lerp(b, f);
            room.contains_point(Vec2::new(p.x, p.z))
        };
        if !inside(1.0) {
            hits.push((bisect(|f| !inside(f)), Some(Blocked::Wall)));
        }
    }
    if tall.iter().any(|p| touches(p, a, b)) {
        let f = bisect(|f| tall.iter().any(|p| touches(p, a, a.lerp(b, f))));
        hits.push((f, Some(Blocked::Furniture)));
    }
    hits.into_iter().min_by(|x, y| x.0.total_cmp(&y.0))
}

/// Where between `a` and `b` a value going linearly crosses `level`, as a fraction.
fn crossing(a: f32, b: f32, level: f32) -> f32 {
    if a == b {
        0.0
    } else {
        ((level - a) / (b - a)).clamp(0.0, 1.0)
    }
}

/// The smallest fraction of the segment where `hit` turns true, given that it is true at 1, to a
/// 1/1024 of the segment.
fn bisect(hit: impl Fn(f32) -> bool) -> f32 {
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..10 {
        let mid = (lo + hi) / 2.0;
        if hit(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Whether the segment `a`→`b` passes through `piece` (as a rod 1 cm thick).
fn touches(piece: &Collider, a: Vec3, b: Vec3) -> bool {
    let along = b - a;
    let length = along.length();
    let rotation = Quat::from_rotation_arc(Vec3::X, along.normalize_or_zero());
    let half = Vec3::new(length / 2.0 + 0.005, 0.005, 0.005);
    Obb::new((a + b) / 2.0, rotation, half)
        .map(|rod| Collider::from(rod).penetration(piece).is_some())
        .unwrap_or(false)
}

/// The landing at the floor point `at`: the walker's body there, nudged clear if it must be.
fn land(room: Option<&RoomCollider>, floor_y: f32, pieces: &[Collider], at: Vec3) -> Landing {
    let refused = Landing::Blocked {
        at,
        by: Blocked::NoSpace,
    };
    let Some(body) = walk::body(floor_y, at + Vec3::Y * walk::EYE_HEIGHT_M) else {
        return refused;
    };
    match editor::placement::resolve(room, &body, pieces) {
        Ok((push, true)) => {
            let nudge = push * Vec3::new(1.0, 0.0, 1.0);
            if nudge.length() <= MAX_NUDGE_M {
                Landing::Floor(Vec3::new(at.x + nudge.x, floor_y, at.z + nudge.z))
            } else {
                refused
            }
        }
        _ => refused,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 × 3 m room, floor at −1.5, ceiling at 1.1 (the capture point is the origin).
    fn room() -> RoomCollider {
        let layout = room::Layout::rect(Vec2::new(-2.0, -1.5), Vec2::new(2.0, 1.5), -1.5, 1.1);
        RoomCollider::new(&layout).expect("room")
    }

    fn piece(centre: Vec3, half: Vec3) -> Collider {
        Obb::new(centre, Quat::IDENTITY, half)
            .expect("piece")
            .into()
    }

    /// A hand 1.2 m above the floor at x = −1.5.
    const HAND: Vec3 = Vec3::new(-1.5, -0.3, 0.0);

    /// The horizontal range of a throw at `deg` from a height `h`, by the ballistic formula.
    fn range(deg: f32, h: f32) -> f32 {
        let (v, g, a) = (LAUNCH_SPEED_M_S, GRAVITY_M_S2, deg.to_radians());
        let (vx, vy) = (v * a.cos(), v * a.sin());
        vx * (vy + (vy * vy + 2.0 * g * h).sqrt()) / g
    }

    #[test]
    fn a_downward_throw_lands_where_the_ballistic_formula_says() {
        let room = room();
        // 40° below the horizontal, to stay inside the 4 m room.
        let dir = Vec3::new(1.0, -(40f32.to_radians().tan()), 0.0);
        let aim = aim(Some(&room), -1.5, &[], HAND, dir);
        let Landing::Floor(p) = aim.landing else {
            panic!("{:?}", aim.landing)
        };
        let expected = HAND.x + range(-40.0, 1.2);
        assert!((p.x - expected).abs() < 0.02, "{p} vs x = {expected}");
        assert_eq!(p.y, -1.5);
        assert!(p.z.abs() < 1e-5);
        assert_eq!(aim.points.first(), Some(&HAND));
        assert_eq!(aim.points.last().map(|q| q.y), Some(-1.5));
    }

    #[test]
    fn walls_and_the_ceiling_stop_the_arc() {
        let room = room();
        let level = aim(Some(&room), -1.5, &[], HAND, Vec3::X);
        // Level, it would land ~4 m away: the wall at x = 2 stops it first.
        assert!(range(0.0, 1.2) > 3.5);
        match level.landing {
            Landing::Blocked {
                at,
                by: Blocked::Wall,
            } => assert!((at.x - 2.0).abs() < 0.01, "{at}"),
            other => panic!("{other:?}"),
        }
        let up = aim(Some(&room), -1.5, &[], HAND, Vec3::new(0.2, 1.0, 0.0));
        match up.landing {
            Landing::Blocked {
                at,
                by: Blocked::Ceiling,
            } => assert!((at.y - 1.1).abs() < 0.01, "{at}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn furniture_stops_the_arc_and_a_rug_does_not() {
        let room = room();
        let dir = Vec3::new(1.0, -(40f32.to_radians().tan()), 0.0);
        let free = aim(Some(&room), -1.5, &[], HAND, dir);
        let Landing::Floor(p) = free.landing else {
            panic!()
        };
        // A 90 cm table standing where the free arc lands.
        let table = piece(Vec3::new(p.x, -1.05, 0.0), Vec3::new(0.4, 0.45, 0.4));
        match aim(Some(&room), -1.5, &[table], HAND, dir).landing {
            Landing::Blocked {
                at,
                by: Blocked::Furniture,
            } => assert!(at.y > -1.5 && at.x < p.x, "{at}"),
            other => panic!("{other:?}"),
        }
        let rug = piece(Vec3::new(p.x, -1.49, 0.0), Vec3::new(1.0, 0.01, 1.0));
        assert_eq!(
            aim(Some(&room), -1.5, &[rug], HAND, dir).landing,
            free.landing
        );
    }

    #[test]
    fn a_landing_by_a_wall_or_a_piece_is_nudged_clear_or_refused() {
        let room = room();
        // Straight down, 5 cm from the wall: the body (20 cm half-width) is nudged in by 15 cm.
        let by_wall = Vec3::new(1.95, -0.3, 0.0);
        let Landing::Floor(p) = aim(Some(&room), -1.5, &[], by_wall, -Vec3::Y).landing else {
            panic!()
        };
        assert!((p.x - (2.0 - walk::BODY_HALF_WIDTH_M)).abs() < 0.01, "{p}");
        // Between two pieces 30 cm apart there is no room for a 40 cm body.
        let left = piece(Vec3::new(-0.55, -1.0, 0.0), Vec3::new(0.4, 0.5, 1.0));
        let right = piece(Vec3::new(0.55, -1.0, 0.0), Vec3::new(0.4, 0.5, 1.0));
        let above = Vec3::new(0.0, -0.3, 0.0);
        match aim(Some(&room), -1.5, &[left, right], above, -Vec3::Y).landing {
            Landing::Blocked {
                by: Blocked::NoSpace,
                ..
            } => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn degenerate_aims_land_nowhere() {
        let room = room();
        for (from, dir) in [
            (HAND, Vec3::ZERO),
            (HAND, Vec3::NAN),
            (Vec3::new(f32::NAN, 0.0, 0.0), Vec3::X),
            (HAND, Vec3::splat(f32::INFINITY)),
        ] {
            let a = aim(Some(&room), -1.5, &[], from, dir);
            assert_eq!(a.landing, Landing::Nowhere, "{from} {dir}");
        }
        // Without a room, straight up comes back down at the hand's feet; thrown from 30 m up it
        // is still falling when the flight time is out.
        let Landing::Floor(p) = aim(None, -1.5, &[], HAND, Vec3::Y).landing else {
            panic!()
        };
        assert!(p.distance(Vec3::new(HAND.x, -1.5, HAND.z)) < 1e-3, "{p}");
        let high = Vec3::new(0.0, 30.0, 0.0);
        assert_eq!(
            aim(None, -1.5, &[], high, Vec3::Y).landing,
            Landing::Nowhere
        );
        let without = aim(None, -1.5, &[], HAND, Vec3::new(1.0, 0.1, 0.0));
        let Landing::Floor(p) = without.landing else {
            panic!()
        };
        assert!((p.x - HAND.x - range(0.1f32.atan().to_degrees(), 1.2)).abs() < 0.05);
    }
}

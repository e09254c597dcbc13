//! Walking through the room: an eye at standing height whose body is swept past the walls and the
//! furniture, as the editor's walk view and the headset's walkthrough (`xr`) both move it.
//!
//! The body is a box [`BODY_HALF_WIDTH_M`] × 2 wide from ankle height ([`ANKLE_M`] above the
//! floor, so a rug does not stop it) to just above the eye. A step moves it horizontally only,
//! through [`crate::placement::sweep`], so it slides along a wall or a sofa it walks into
//! instead of stopping dead or passing through.

use glam::{Quat, Vec3};
use room::collide::{Collider, Obb, RoomCollider};

/// Eye height above the floor, m (the usual camera height of layout datasets).
pub const EYE_HEIGHT_M: f32 = 1.6;
/// Walking speed, m/s.
pub const WALK_SPEED_M_S: f32 = 1.4;
/// Half the walker's width, m.
pub const BODY_HALF_WIDTH_M: f32 = 0.2;
/// How high above the floor the body starts, m: what is lower is stepped over.
pub const ANKLE_M: f32 = 0.2;

/// The walker's body for an eye at `eye` over a floor at `floor_y`; `None` for a non-finite eye.
pub fn body(floor_y: f32, eye: Vec3) -> Option<Collider> {
    let (bottom, top) = (floor_y + ANKLE_M, eye.y.max(floor_y + ANKLE_M + 0.1) + 0.1);
    let half = Vec3::new(BODY_HALF_WIDTH_M, (top - bottom) / 2.0, BODY_HALF_WIDTH_M);
    let centre = Vec3::new(eye.x, (top + bottom) / 2.0, eye.z);
    Obb::new(centre, Quat::IDENTITY, half).ok().map(Into::into)
}

/// The eye at `eye` moved by the horizontal part of `wanted`, its body swept past the room and
/// `others`. Without a room only `others` stop it; a non-finite eye does not move.
pub fn step(room: Option<&RoomCollider>, eye: Vec3, wanted: Vec3, others: &[Collider]) -> Vec3 {
    let floor_y = room.map_or(eye.y - EYE_HEIGHT_M, RoomCollider::floor_y);
    let Some(body) = body(floor_y, eye) else {
        return eye;
    };
    let horizontal = wanted * Vec3::new(1.0, 0.0, 1.0);
    match crate::placement::sweep(room, &body, horizontal, others) {
        Ok(s) => eye + s.translation * Vec3::new(1.0, 0.0, 1.0),
        Err(_) => eye,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn room() -> RoomCollider {
        RoomCollider::new(&crate::test_room(-1.6, 1.2)).expect("room")
    }

    #[test]
    fn a_step_into_a_wall_stops_at_the_body_s_half_width() {
        let room = room();
        let eye = Vec3::new(1.0, 0.0, 0.0);
        let to = step(Some(&room), eye, Vec3::new(5.0, 0.0, 0.0), &[]);
        assert!((to.x - (2.0 - BODY_HALF_WIDTH_M)).abs() < 0.01, "{to}");
        assert_eq!(to.y, eye.y);
    }

    #[test]
    fn a_step_slides_along_a_wall_and_round_a_piece() {
        let room = room();
        let eye = Vec3::new(1.5, 0.0, 0.0);
        let to = step(Some(&room), eye, Vec3::new(1.0, 0.0, 1.0), &[]);
        assert!(
            (to.x - 1.8).abs() < 0.01 && (to.z - 1.0).abs() < 0.01,
            "{to}"
        );
        // A sofa across the way: the walker stops against it, it does not pass.
        let sofa: Collider = Obb::new(Vec3::new(0.0, -1.2, 0.0), Quat::IDENTITY, Vec3::splat(0.4))
            .expect("sofa")
            .into();
        let to = step(
            Some(&room),
            Vec3::new(-1.5, 0.0, 0.0),
            Vec3::X * 3.0,
            &[sofa],
        );
        assert!(to.x <= -0.4 - BODY_HALF_WIDTH_M + 0.01, "{to}");
    }

    #[test]
    fn what_is_lower_than_the_ankle_is_stepped_over() {
        let room = room();
        let rug: Collider = Obb::new(
            Vec3::new(0.0, -1.59, 0.0),
            Quat::IDENTITY,
            Vec3::new(1.0, 0.01, 1.0),
        )
        .expect("rug")
        .into();
        let to = step(
            Some(&room),
            Vec3::new(-1.5, 0.0, 0.0),
            Vec3::X * 2.0,
            &[rug],
        );
        assert!((to.x - 0.5).abs() < 1e-4, "{to}");
    }

    #[test]
    fn vertical_or_non_finite_moves_leave_the_eye() {
        let room = room();
        let eye = Vec3::new(0.0, 0.0, 0.0);
        assert_eq!(step(Some(&room), eye, Vec3::Y * 3.0, &[]), eye);
        assert_eq!(step(Some(&room), eye, Vec3::NAN, &[]), eye);
        let nan = Vec3::new(f32::NAN, 0.0, 0.0);
        assert!(step(Some(&room), nan, Vec3::X, &[]).x.is_nan());
        // Without a room nothing but the pieces stops it.
        assert!(step(None, eye, Vec3::X * 9.0, &[]).distance(Vec3::X * 9.0) < 1e-4);
    }
}

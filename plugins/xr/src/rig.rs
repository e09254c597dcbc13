//! Where the headset's tracked space lies in the room.
//!
//! OpenXR's *stage* space has its origin on the floor at the middle of the play area, +Y up, in
//! metres (OpenXR 1.0, `XR_REFERENCE_SPACE_TYPE_STAGE`). Everything the headset tracks (head,
//! eyes, controllers) comes as a pose in that space; the [`Rig`] maps it into the room: a turn
//! about +Y and a translation, never a scale, so the room is seen at its true size. It starts with
//! the stage's origin on the room's floor under the capture point, so a standing user sees the
//! room from where the photo was taken, at their own eye height.
//!
//! The rig is what teleport and the thumbstick move: the user's body stays where it is in the
//! play area and the room moves around it. When the user walks for real, [`Rig::follow`] keeps
//! them out of walls and furniture as the walk view does: the head's move since the last frame
//! is swept as a walker's body ([`editor::walk::step`]), and whatever part of it the room or a
//! piece stopped is taken back by moving the rig, so the user slides along a wall instead of
//! putting their head through it.

use editor::walk;
use glam::{Quat, Vec3};
use room::collide::{Collider, RoomCollider};

/// The stage in the room.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rig {
    /// The stage's origin in the room, m; its `y` is the room's floor.
    pub origin: Vec3,
    /// The stage's turn about +Y in the room, radians.
    pub yaw: f32,
    /// The head's last position in the room, for [`Rig::follow`].
    last_head: Option<Vec3>,
}

impl Rig {
    /// The stage's origin on the floor at `floor_y` under the capture point, facing the
    /// panorama's forward direction (−Z).
    pub fn on_floor(floor_y: f32) -> Rig {
        Rig {
            origin: Vec3::new(0.0, floor_y, 0.0),
            yaw: 0.0,
            last_head: None,
        }
    }

    /// The room from stage rotation.
    pub fn rotation(&self) -> Quat {
        Quat::from_rotation_y(self.yaw)
    }

    /// A point of the stage in the room.
    pub fn to_world(&self, stage: Vec3) -> Vec3 {
        self.origin + self.rotation() * stage
    }

    /// A pose of the stage (an eye, a controller) in the room.
    pub fn pose_to_world(&self, translation: Vec3, rotation: Quat) -> (Vec3, Quat) {
        (self.to_world(translation), self.rotation() * rotation)
    }

    /// The rig after a teleport that brings the head, at `head` in the stage, over the floor
    /// point `target` (its height is ignored: the floor stays where it is).
    pub fn teleported(&self, head: Vec3, target: Vec3) -> Rig {
        let now = self.to_world(head);
        let by = (target - now) * Vec3::new(1.0, 0.0, 1.0);
        if !by.is_finite() {
            return *self;
        }
        Rig {
            origin: self.origin + by,
            yaw: self.yaw,
            last_head: Some(now + by),
        }
    }

    /// The rig turned by `by_rad` about the vertical through the head (a snap turn: the head
    /// stays where it is in the room).
    pub fn turned(&self, head: Vec3, by_rad: f32) -> Rig {
        if !by_rad.is_finite() {
            return *self;
        }
        let keep = self.to_world(head);
        let yaw = (self.yaw + by_rad).rem_euclid(std::f32::consts::TAU);
        let rotation = Quat::from_rotation_y(yaw);
        let offset = (keep - rotation * head) - self.origin;
        Rig {
            origin: self.origin + offset * Vec3::new(1.0, 0.0, 1.0),
            yaw,
            last_head: self.last_head,
        }
    }

    /// Walks the head, at `head` in the stage, by `wanted` in the room (the thumbstick), its
    /// body swept past the room and `others` as in the walk view.
    pub fn walk(
        &mut self,
        head: Vec3,
        wanted: Vec3,
        room: Option<&RoomCollider>,
        others: &[Collider],
    ) {
        let now = self.to_world(head);
        let to = walk::step(room, now, wanted, others);
        self.origin += to - now;
        self.last_head = Some(to);
    }

    /// Keeps the head, now at `head` in the stage, out of what it walked into since the last
    /// call (see the module docs). The first call only remembers where the head is.
    pub fn follow(&mut self, head: Vec3, room: Option<&RoomCollider>, others: &[Collider]) {
        let now = self.to_world(head);
        let Some(last) = self.last_head.filter(|l| l.is_finite()) else {
            self.last_head = Some(now).filter(|n| n.is_finite());
            return;
        };
        let to = walk::step(room, Vec3::new(last.x, now.y, last.z), now - last, others);
        let back = (to - now) * Vec3::new(1.0, 0.0, 1.0);
        if back.is_finite() {
            self.origin += back;
            self.last_head = Some(now + back);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use room::collide::Obb;

    fn room() -> RoomCollider {
        let layout = room::Layout::rect(
            glam::Vec2::new(-2.0, -1.5),
            glam::Vec2::new(2.0, 1.5),
            -1.5,
            1.1,
        );
        RoomCollider::new(&layout).expect("room")
    }

    const HEAD: Vec3 = Vec3::new(0.3, 1.5, -0.2);

    #[test]
    fn the_eyes_see_from_the_capture_point_at_true_scale() {
        let rig = Rig::on_floor(-1.5);
        // A user whose eyes are at the photo's camera height sees from the capture point.
        let left = rig.to_world(Vec3::new(-0.032, 1.5, 0.0));
        let right = rig.to_world(Vec3::new(0.032, 1.5, 0.0));
        assert_eq!((left + right) / 2.0, Vec3::ZERO);
        assert!((left.distance(right) - 0.064).abs() < 1e-6);
        // Turned and moved, distances and the vertical stay.
        let moved = rig
            .teleported(HEAD, Vec3::new(1.0, -1.5, 1.0))
            .turned(HEAD, 1.0);
        let (l, r) = (
            moved.to_world(Vec3::new(-0.032, 1.5, 0.0)),
            moved.to_world(Vec3::new(0.032, 1.5, 0.0)),
        );
        assert!((l.distance(r) - 0.064).abs() < 1e-6);
        assert!((l.y - 0.0).abs() < 1e-6 && (r.y - 0.0).abs() < 1e-6);
        let (_, up) = moved.pose_to_world(Vec3::ZERO, Quat::IDENTITY);
        assert!((up * Vec3::Y - Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn a_teleport_brings_the_head_over_the_target_and_keeps_the_floor() {
        let rig = Rig::on_floor(-1.5).turned(HEAD, 0.7);
        let target = Vec3::new(1.2, -1.5, 0.4);
        let after = rig.teleported(HEAD, target);
        let head = after.to_world(HEAD);
        assert!(
            (head.x - 1.2).abs() < 1e-5 && (head.z - 0.4).abs() < 1e-5,
            "{head}"
        );
        assert_eq!(after.origin.y, -1.5);
        assert_eq!(after.yaw, rig.yaw);
        assert_eq!(rig.teleported(HEAD, Vec3::NAN), rig);
    }

    #[test]
    fn a_snap_turn_keeps_the_head_where_it_is() {
        let rig = Rig::on_floor(-1.5);
        let before = rig.to_world(HEAD);
        let turned = rig.turned(HEAD, std::f32::consts::FRAC_PI_4);
        assert!(turned.to_world(HEAD).distance(before) < 1e-5);
        assert!((turned.yaw - std::f32::consts::FRAC_PI_4).abs() < 1e-6);
        // Eight turns come round.
        let round = (0..8).fold(rig, |r, _| r.turned(HEAD, std::f32::consts::FRAC_PI_4));
        assert!(round.to_world(HEAD).distance(before) < 1e-4);
        assert_eq!(rig.turned(HEAD, f32::INFINITY), rig);
    }

    #[test]
    fn walking_into_a_wall_for_real_slides_the_room_back() {
        let room = room();
        let mut rig = Rig::on_floor(-1.5);
        rig.follow(Vec3::new(1.0, 1.5, 0.0), Some(&room), &[]);
        // The user walks 2 m towards +X; the wall is at x = 2.
        rig.follow(Vec3::new(3.0, 1.5, 0.0), Some(&room), &[]);
        let head = rig.to_world(Vec3::new(3.0, 1.5, 0.0));
        assert!(
            (head.x - (2.0 - walk::BODY_HALF_WIDTH_M)).abs() < 0.01,
            "{head}"
        );
        // Stepping back moves freely again.
        rig.follow(Vec3::new(2.0, 1.5, 0.0), Some(&room), &[]);
        let back = rig.to_world(Vec3::new(2.0, 1.5, 0.0));
        assert!((back.x - 0.8).abs() < 0.01, "{back}");
    }

    #[test]
    fn the_thumbstick_walks_round_furniture() {
        let room = room();
        let table: Collider = Obb::new(
            Vec3::new(1.0, -1.1, 0.0),
            Quat::IDENTITY,
            Vec3::new(0.3, 0.4, 0.3),
        )
        .expect("table")
        .into();
        let mut rig = Rig::on_floor(-1.5);
        rig.walk(HEAD, Vec3::X * 2.0, Some(&room), &[table]);
        let head = rig.to_world(HEAD);
        assert!(head.x <= 0.7 - walk::BODY_HALF_WIDTH_M + 0.01, "{head}");
        assert_eq!(rig.origin.y, -1.5);
    }
}

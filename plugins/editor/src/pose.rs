//! A piece's transform in the world and in the file.
//!
//! The file stores Euler angles in degrees applied yaw first (about Y, then X, then Z: a piece
//! turns on the floor first, then tilts), the editor works with a quaternion. Converting back
//! and forth must not drift: a piece saved, opened and saved again keeps its numbers, so angles
//! read back from a quaternion are rounded to [`ANGLE_EPSILON_DEG`] and translations to
//! [`LENGTH_EPSILON_M`] (a micrometre: far below what a drag or a field can set, far above the
//! f32 noise of a conversion at room scale).

use glam::{EulerRot, Quat, Vec3};
use scene::Piece;

/// Angles read back from a rotation are rounded to this, degrees.
pub const ANGLE_EPSILON_DEG: f32 = 1e-4;
/// Positions read back are rounded to this, metres.
pub const LENGTH_EPSILON_M: f32 = 1e-6;

/// Translation, rotation (world from local) and scale: the three fields of a Bevy `Transform`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// The origin's position, metres.
    pub translation: Vec3,
    /// World from local.
    pub rotation: Quat,
    /// Along the local axes.
    pub scale: Vec3,
}

impl Pose {
    /// The pose a piece's file entry describes.
    pub fn of(piece: &Piece) -> Pose {
        let [x, y, z] = piece.rotation_deg.map(f32::to_radians);
        Pose {
            translation: Vec3::from_array(piece.translation_m),
            rotation: Quat::from_euler(EulerRot::YXZ, y, x, z),
            scale: Vec3::from_array(piece.scale),
        }
    }

    /// Writes this pose into `piece` (rounded as the module explains). A non-finite component
    /// leaves that field of the piece as it was.
    pub fn write_to(&self, piece: &mut Piece) {
        if self.translation.is_finite() {
            piece.translation_m = self
                .translation
                .to_array()
                .map(|v| round(v, LENGTH_EPSILON_M));
        }
        if self.rotation.is_finite() {
            let (y, x, z) = self.rotation.normalize().to_euler(EulerRot::YXZ);
            piece.rotation_deg =
                [x, y, z].map(|a| round(wrap_degrees(a.to_degrees()), ANGLE_EPSILON_DEG));
        }
        if self.scale.is_finite() {
            piece.scale = self.scale.to_array().map(|v| round(v, LENGTH_EPSILON_M));
        }
    }
}

/// `value` rounded to a multiple of `step` (`step` ≤ 0 or not finite: unchanged). −0 becomes 0
/// so that a saved file never shows `-0.0`.
pub fn round(value: f32, step: f32) -> f32 {
    if !(step > 0.0 && step.is_finite() && value.is_finite()) {
        return value;
    }
    let r = (value / step).round() * step;
    if r == 0.0 { 0.0 } else { r }
}

/// The angle in `(-180, 180]` equivalent to `deg`.
pub fn wrap_degrees(deg: f32) -> f32 {
    let w = deg.rem_euclid(360.0);
    if w > 180.0 { w - 360.0 } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piece(t: [f32; 3], r: [f32; 3], s: [f32; 3]) -> Piece {
        Piece {
            asset: "a.glb".into(),
            name: None,
            translation_m: t,
            rotation_deg: r,
            scale: s,
            material: None,
        }
    }

    #[test]
    fn file_pose_file_round_trips_without_drift() {
        let cases = [
            ([0.0; 3], [0.0; 3], [1.0; 3]),
            ([1.25, -1.6, 3.5], [0.0, 30.0, 0.0], [1.0; 3]),
            ([-4.0, 0.0, 0.1], [10.0, -135.0, 5.0], [0.5, 2.0, 1.0]),
            ([0.0; 3], [0.0, 180.0, 0.0], [1.0; 3]),
            ([0.0; 3], [-45.0, 90.0, 12.5], [1.0; 3]),
        ];
        for (t, r, s) in cases {
            let original = piece(t, r, s);
            let mut copy = piece([9.0; 3], [9.0; 3], [9.0; 3]);
            Pose::of(&original).write_to(&mut copy);
            // The same rotation, whatever the Euler branch.
            let (a, b) = (Pose::of(&original).rotation, Pose::of(&copy).rotation);
            assert!(
                a.dot(b).abs() > 1.0 - 1e-6,
                "{r:?} came back as {:?}",
                copy.rotation_deg
            );
            assert_eq!(copy.translation_m, t);
            assert_eq!(copy.scale, s);
            // A second trip changes nothing at all.
            let mut again = copy.clone();
            Pose::of(&copy).write_to(&mut again);
            assert_eq!(again, copy);
        }
    }

    #[test]
    fn yaw_only_comes_back_as_yaw_only() {
        for yaw in [-179.0, -90.0, -30.0, 0.0, 45.0, 90.0, 179.0] {
            let mut p = piece([0.0; 3], [0.0, yaw, 0.0], [1.0; 3]);
            Pose::of(&p.clone()).write_to(&mut p);
            assert_eq!(p.rotation_deg, [0.0, yaw, 0.0]);
        }
    }

    #[test]
    fn non_finite_poses_leave_the_piece_alone() {
        let original = piece([1.0, 2.0, 3.0], [0.0, 10.0, 0.0], [1.0; 3]);
        let mut p = original.clone();
        Pose {
            translation: Vec3::NAN,
            rotation: Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0),
            scale: Vec3::INFINITY,
        }
        .write_to(&mut p);
        assert_eq!(p, original);
    }

    #[test]
    fn rounding_and_wrapping_at_the_edges() {
        assert_eq!(round(0.26, 0.25), 0.25);
        assert_eq!(round(-0.1, 0.25), 0.0);
        assert!(round(-0.1, 0.25).is_sign_positive());
        assert_eq!(round(1.3, 0.0), 1.3);
        assert_eq!(round(1.3, f32::NAN), 1.3);
        assert!(round(f32::NAN, 0.1).is_nan());
        assert_eq!(wrap_degrees(190.0), -170.0);
        assert_eq!(wrap_degrees(-180.0), 180.0);
        assert_eq!(wrap_degrees(720.0), 0.0);
    }
}

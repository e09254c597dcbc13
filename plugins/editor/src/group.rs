//! Furniture groups in a room: the anchor frame of [`scene::group`] laid on a wall.
//!
//! Saving a group takes the wall nearest to the pieces' centre as the wall behind them and
//! anchors the frame at the foot of the perpendicular from that centre; placing one lays the
//! frame on the chosen wall at the chosen point. Colliders are not known here (the pieces' sizes
//! come with their models): the editor resolves what overlaps once they are.

use glam::{Quat, Vec2, Vec3};
use room::Layout;
use scene::Piece;

use crate::pose::Pose;

/// The anchor frame in the world: its origin on the floor at a wall's foot, its rotation taking
/// the frame's axes to the world's (+Z to the wall's inward normal, +X along the wall from its
/// first corner to its second).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    /// The point on the floor at the wall, metres.
    pub origin: Vec3,
    /// World from anchor: the anchor's +Z points out of the wall into the room.
    pub rotation: Quat,
}

impl Anchor {
    /// On wall `wall` of `layout`, `along_m` from its first corner (clamped to the wall), on the
    /// floor; `None` for a degenerate wall or an empty layout.
    pub fn on_wall(layout: &Layout, wall: usize, along_m: f32) -> Option<Anchor> {
        if layout.walls.len() < 3 || wall >= layout.walls.len() {
            return None;
        }
        let (a, b) = layout.wall(wall);
        let length = a.distance(b);
        let normal = layout.wall_inward_normal(wall);
        if length.is_nan() || length <= 0.0 || normal == Vec2::ZERO || !along_m.is_finite() {
            return None;
        }
        let at = a + (b - a) / length * along_m.clamp(0.0, length);
        Some(Anchor {
            origin: Vec3::new(at.x, layout.floor_y, at.y),
            rotation: Quat::from_rotation_y(normal.x.atan2(normal.y)),
        })
    }

    /// The wall nearest to `point` (x, z) and the anchor at the foot of the perpendicular from
    /// it.
    pub fn nearest_wall(layout: &Layout, point: Vec2) -> Option<(usize, Anchor)> {
        (0..layout.walls.len())
            .filter_map(|i| {
                let (a, b) = layout.wall(i);
                let d = b - a;
                let along = ((point - a).dot(d) / d.length_squared().max(1e-12)).clamp(0.0, 1.0)
                    * d.length();
                let foot = a + d.normalize_or_zero() * along;
                Some((point.distance(foot), i, Anchor::on_wall(layout, i, along)?))
            })
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .map(|(_, i, anchor)| (i, anchor))
    }

    /// Where the horizontal ray from `eye` (x, z) along `direction` first meets a wall from
    /// inside, as that wall and an anchor there.
    pub fn wall_ahead(layout: &Layout, eye: Vec2, direction: Vec2) -> Option<(usize, Anchor)> {
        let dir = direction.normalize_or_zero();
        if dir == Vec2::ZERO {
            return None;
        }
        (0..layout.walls.len())
            .filter_map(|i| {
                let (a, b) = layout.wall(i);
                let d = b - a;
                let denom = dir.perp_dot(d);
                if denom.abs() < 1e-9 || layout.wall_inward_normal(i).dot(dir) >= 0.0 {
                    return None;
                }
                // eye + t dir = a + s d
                let t = (a - eye).perp_dot(d) / denom;
                let s = (a - eye).perp_dot(dir) / denom;
                (t > 0.0 && (0.0..=1.0).contains(&s))
                    .then(|| Some((t, i, Anchor::on_wall(layout, i, s * d.length())?)))
                    .flatten()
            })
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .map(|(_, i, anchor)| (i, anchor))
    }

    /// A world pose in this frame.
    pub fn to_local(&self, pose: Pose) -> Pose {
        let back = self.rotation.inverse();
        Pose {
            translation: back * (pose.translation - self.origin),
            rotation: back * pose.rotation,
            scale: pose.scale,
        }
    }

    /// A pose in this frame in the world.
    pub fn to_world(&self, pose: Pose) -> Pose {
        Pose {
            translation: self.origin + self.rotation * pose.translation,
            rotation: self.rotation * pose.rotation,
            scale: pose.scale,
        }
    }
}

/// `pieces` as a group: posed in the frame anchored on the wall nearest to their centre; `None`
/// without pieces or walls.
pub fn gather(layout: &Layout, pieces: &[Piece]) -> Option<Vec<Piece>> {
    if pieces.is_empty() {
        return None;
    }
    let centre = pieces
        .iter()
        .map(|p| Vec2::new(p.translation_m[0], p.translation_m[2]))
        .sum::<Vec2>()
        / pieces.len() as f32;
    let (_, anchor) = Anchor::nearest_wall(layout, centre)?;
    Some(repose(pieces, |pose| anchor.to_local(pose)))
}

/// A group's pieces laid on `anchor`: posed in the world.
pub fn lay(anchor: &Anchor, pieces: &[Piece]) -> Vec<Piece> {
    repose(pieces, |pose| anchor.to_world(pose))
}

fn repose(pieces: &[Piece], map: impl Fn(Pose) -> Pose) -> Vec<Piece> {
    pieces
        .iter()
        .map(|p| {
            let mut out = p.clone();
            map(Pose::of(p)).write_to(&mut out);
            out
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 m × 3 m room, floor at −1.5 m.
    fn room() -> Layout {
        crate::test_room(-1.5, 1.1)
    }

    fn piece(at: [f32; 3], yaw_deg: f32) -> Piece {
        Piece {
            asset: "a.glb".into(),
            name: None,
            translation_m: at,
            rotation_deg: [0.0, yaw_deg, 0.0],
            scale: [1.0; 3],
            material: None,
        }
    }

    #[test]
    fn the_layout_winds_as_documented() {
        assert!(Layout::signed_area(&room().walls) > 0.0);
    }

    #[test]
    fn a_group_against_a_wall_is_posed_from_that_wall_and_lands_on_another() {
        let layout = room();
        // A sofa with its back to the wall at x = −2 (facing +X), a table in front of it.
        let sofa = piece([-1.55, -1.5, 0.2], 90.0);
        let table = piece([-0.8, -1.5, 0.2], 0.0);
        let group = gather(&layout, &[sofa.clone(), table.clone()]).unwrap();
        // In the frame: the sofa 0.45 m out of the wall, on the floor, facing the room.
        assert!((group[0].translation_m[2] - 0.45).abs() < 1e-5, "{group:?}");
        assert!(group[0].translation_m[1].abs() < 1e-6);
        assert!(group[0].rotation_deg[1].abs() < 1e-3, "{group:?}");
        assert!((group[1].translation_m[2] - 1.2).abs() < 1e-5);
        // Laid on the same spot it comes back; on the wall z = 1.5 it faces −Z, 0.45 m out.
        let (_, here) = Anchor::nearest_wall(&layout, Vec2::new(-1.175, 0.2)).unwrap();
        let back = lay(&here, &group);
        for (a, b) in back.iter().zip([&sofa, &table]) {
            for k in 0..3 {
                assert!(
                    (a.translation_m[k] - b.translation_m[k]).abs() < 1e-5,
                    "{back:?}"
                );
            }
            assert!(
                (a.rotation_deg[1] - b.rotation_deg[1]).abs() < 1e-3,
                "{back:?}"
            );
        }
        let (wall, there) = Anchor::wall_ahead(&layout, Vec2::ZERO, Vec2::Y).unwrap();
        assert_eq!(wall, 2);
        let placed = lay(&there, &group);
        let front = Pose::of(&placed[0]).rotation * Vec3::Z;
        assert!(front.distance(Vec3::NEG_Z) < 1e-5, "{front}");
        assert!((placed[0].translation_m[2] - (1.5 - 0.45)).abs() < 1e-5);
        assert!((placed[1].translation_m[2] - (1.5 - 1.2)).abs() < 1e-5);
        assert!((placed[0].translation_m[1] + 1.5).abs() < 1e-6);
    }

    #[test]
    fn heights_are_kept_above_the_floor_of_the_new_room() {
        let mut other = room();
        other.floor_y = -1.7;
        let shelf = piece([1.0, -0.5, -1.3], 0.0);
        let group = gather(&room(), &[shelf]).unwrap();
        assert!((group[0].translation_m[1] - 1.0).abs() < 1e-6);
        let anchor = Anchor::on_wall(&other, 3, 1.5).unwrap();
        assert!((lay(&anchor, &group)[0].translation_m[1] + 0.7).abs() < 1e-6);
    }

    #[test]
    fn degenerate_input_gives_none() {
        let layout = room();
        assert!(gather(&layout, &[]).is_none());
        let empty = Layout {
            walls: Vec::new(),
            ..room()
        };
        assert!(gather(&empty, &[piece([0.0; 3], 0.0)]).is_none());
        assert!(Anchor::on_wall(&layout, 9, 0.0).is_none());
        assert!(Anchor::on_wall(&layout, 0, f32::NAN).is_none());
        assert!(Anchor::wall_ahead(&layout, Vec2::ZERO, Vec2::ZERO).is_none());
        // From outside, looking away from the room: no wall is met from inside.
        assert!(Anchor::wall_ahead(&layout, Vec2::new(5.0, 0.0), Vec2::X).is_none());
    }
}

//! The headset walkthrough inside a Bevy app.
//!
//! The headset's tracked space (OpenXR's stage: origin on the floor, +Y up, metres) hangs under
//! one entity, the [`StageRoot`]; the eyes ([`Eye`]) and the aiming hand ([`AimHand`]) are its
//! children, their `Transform`s their poses in the stage as the runtime tracks them. This plugin
//! owns where the stage lies in the room ([`Stage`], an [`xr::rig::Rig`]) and writes it to the
//! root's `Transform` every frame, so the room is seen at its true size with its floor under the
//! user's feet, from the capture point at first. It moves the stage for [`WalkInput`]s (the
//! thumbstick, snap turns, teleport) and keeps the user's real steps out of walls and furniture,
//! with the walk view's body and collision ([`editor::walk`]).
//!
//! Without the `openxr` feature nothing here talks to a headset: a test (or another input)
//! spawns the root and its children and writes the inputs. With it, the `openxr` module runs
//! the session through bevy_mod_openxr, which spawns and tracks those entities, and turns the
//! controllers' actions into [`WalkInput`]s.
//!
//! | | |
//! |---|---|
//! | reads | `RoomCollision` (room_bevy), pieces' `Transform` + `FurnitureBounds` (furniture_bevy), [`WalkInput`] messages, the [`Eye`]s' and [`AimHand`]'s `Transform`s |
//! | writes | the [`StageRoot`]'s `Transform`, the [`Stage`] and [`TeleportArc`] resources |
//! | sets | [`XrWalkSystems::Move`] then [`XrWalkSystems::Place`], in `Update` |

use bevy::prelude::*;
use furniture_bevy::FurnitureBounds;
use room::collide::Collider;
use room_bevy::RoomCollision;
use xr::rig::Rig;
use xr::teleport::{self, Aim, Landing};

#[cfg(feature = "openxr")]
pub mod openxr;

/// The entity whose `Transform` places the headset's stage in the room.
#[derive(Component, Debug, Default, Clone, Copy)]
pub struct StageRoot;

/// One eye's view, a child of the [`StageRoot`]: its `Transform` is its pose in the stage.
#[derive(Component, Debug, Default, Clone, Copy)]
pub struct Eye;

/// The hand that throws the teleport arc, a child of the [`StageRoot`]: its `Transform` is its
/// aim pose in the stage (forward is −Z).
#[derive(Component, Debug, Default, Clone, Copy)]
pub struct AimHand;

/// What the user asks for this frame.
#[derive(Message, Debug, Clone, Copy, PartialEq)]
pub enum WalkInput {
    /// The thumbstick, `x` right and `y` forward (where the head looks), each in −1..1; the
    /// walker moves at [`editor::walk::WALK_SPEED_M_S`] at full tilt.
    Move(Vec2),
    /// A snap turn by this many radians, counter-clockwise seen from above (to the left).
    Turn(f32),
    /// The teleport button is held: the arc is shown ([`TeleportArc`]).
    Aim,
    /// It was let go: the head is brought over where the arc lands, if it lands on the floor.
    Release,
}

/// Where the stage lies in the room.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct Stage {
    pub rig: Rig,
    /// The floor the rig was put on, to put it back on the capture point when the room changes.
    floor_y: f32,
}

impl Default for Stage {
    fn default() -> Stage {
        let floor_y = -editor::walk::EYE_HEIGHT_M;
        Stage {
            rig: Rig::on_floor(floor_y),
            floor_y,
        }
    }
}

/// The teleport arc while the button is held, for drawing; `None` otherwise.
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct TeleportArc(pub Option<Aim>);

/// The walkthrough's systems, in `Update`.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum XrWalkSystems {
    /// The stage moved by the inputs and the user's real steps.
    Move,
    /// The root's `Transform` written from the stage.
    Place,
}

/// The walkthrough (see the crate docs).
#[derive(Debug, Default)]
pub struct XrWalkPlugin;

impl Plugin for XrWalkPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<WalkInput>()
            .init_resource::<Stage>()
            .init_resource::<TeleportArc>()
            .init_resource::<RoomCollision>()
            .configure_sets(Update, (XrWalkSystems::Move, XrWalkSystems::Place).chain())
            .add_systems(
                Update,
                (
                    (on_floor, walk).chain().in_set(XrWalkSystems::Move),
                    place_root.in_set(XrWalkSystems::Place),
                ),
            );
    }
}

/// The floor under the room now, or a floor at eye height under the capture point.
fn floor_of(room: &RoomCollision) -> f32 {
    room.0
        .as_ref()
        .map_or(-editor::walk::EYE_HEIGHT_M, |r| r.floor_y())
}

/// A new room (or its floor moved): the stage goes back under the capture point, on its floor.
fn on_floor(room: Res<RoomCollision>, mut stage: ResMut<Stage>) {
    let floor_y = floor_of(&room);
    if room.is_changed() && floor_y != stage.floor_y {
        *stage = Stage {
            rig: Rig::on_floor(floor_y),
            floor_y,
        };
    }
}

/// The head in the stage (between the eyes) and the way it looks, flattened, in the stage.
fn head(eyes: &Query<&Transform, With<Eye>>) -> Option<(Vec3, Vec3)> {
    let (mut sum, mut n, mut forward) = (Vec3::ZERO, 0.0, Vec3::ZERO);
    for eye in eyes {
        sum += eye.translation;
        n += 1.0;
        forward += eye.rotation * Vec3::NEG_Z;
    }
    (n > 0.0).then(|| {
        (
            sum / n,
            (forward * Vec3::new(1.0, 0.0, 1.0)).normalize_or_zero(),
        )
    })
}

/// Moves the stage: the user's real step since the last frame first (kept out of what it walks
/// into), then this frame's inputs.
#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn walk(
    mut inputs: MessageReader<WalkInput>,
    time: Res<Time>,
    room: Res<RoomCollision>,
    eyes: Query<&Transform, With<Eye>>,
    hands: Query<&Transform, With<AimHand>>,
    pieces: Query<(&Transform, &FurnitureBounds)>,
    mut stage: ResMut<Stage>,
    mut arc: ResMut<TeleportArc>,
) {
    let Some((head, forward)) = head(&eyes) else {
        inputs.clear();
        return;
    };
    let room = room.0.as_ref();
    let others: Vec<Collider> = pieces.iter().filter_map(|(t, b)| b.collider(t)).collect();
    let floor_y = stage.floor_y;
    let rig = &mut stage.rig;
    rig.follow(head, room, &others);
    let mut aimed = None;
    for input in inputs.read() {
        match *input {
            WalkInput::Move(stick) => {
                let stick = stick.clamp_length_max(1.0);
                if !stick.is_finite() {
                    continue;
                }
                let right = forward.cross(Vec3::Y);
                let wanted = rig.rotation() * (right * stick.x + forward * stick.y);
                let dt = time.delta_secs().min(0.1);
                rig.walk(
                    head,
                    wanted * editor::walk::WALK_SPEED_M_S * dt,
                    room,
                    &others,
                );
            }
            WalkInput::Turn(by) => *rig = rig.turned(head, by),
            WalkInput::Aim | WalkInput::Release => {
                let Some(hand) = hands.iter().next() else {
                    continue;
                };
                let (from, rotation) = rig.pose_to_world(hand.translation, hand.rotation);
                let aim = teleport::aim(room, floor_y, &others, from, rotation * Vec3::NEG_Z);
                if *input == WalkInput::Release {
                    if let Landing::Floor(target) = aim.landing {
                        *rig = rig.teleported(head, target);
                    }
                    aimed = None;
                } else {
                    aimed = Some(aim);
                }
            }
        }
    }
    if arc.0 != aimed {
        arc.0 = aimed;
    }
}

/// The root's `Transform` from the stage.
fn place_root(stage: Res<Stage>, mut roots: Query<&mut Transform, With<StageRoot>>) {
    let placed = Transform::from_translation(stage.rig.origin).with_rotation(stage.rig.rotation());
    for mut root in &mut roots {
        if *root != placed {
            *root = placed;
        }
    }
}

#[cfg(test)]
mod tests;

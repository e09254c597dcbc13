//! The gizmo's drag, clamped by collision and made one edit.
//!
//! Bevy's gizmo writes the pose the pointer asks for into the focused piece's `Transform`
//! (`PostUpdate`, before transform propagation), recomputed every frame from where the drag
//! started. `constrain_drag` runs after the gizmo's systems and replaces that pose by where the
//! piece can actually go from its last valid pose ([`editor::placement::sweep`] for moves; for
//! turns and scaling, the pose pushed out of whatever it now overlaps), then brings the piece's
//! and its parts' `GlobalTransform`s up to date itself, since propagation has already run. When
//! the button is released the piece drops onto its support and the whole drag becomes one
//! [`editor::Command::SetPose`].
//!
//! The other selected pieces ([`crate::AlsoSelected`]) follow the dragged one rigidly: moved by
//! its move, turned about its centre by its turn (a scale is its own). The dragged piece
//! collides with everything but them; on release each of them is pushed out of the room's walls
//! and the furniture left behind, and the drag is one [`editor::Command::SetPoses`].

use bevy::gizmos::transform_gizmo::{
    TransformGizmoMode, TransformGizmoSettings, TransformGizmoState, TransformGizmoSystems,
};
use bevy::prelude::*;
use editor::placement;
use editor::pose::Pose;
use furniture_bevy::FurnitureBounds;
use room_bevy::RoomCollision;
use scene_bevy::ScenePiece;

use crate::basics::other_colliders;
use crate::{AlsoSelected, EditorCommand, EditorDocument, EditorSettings, EditorSystems};

pub(crate) fn plugin(app: &mut App) {
    app.init_resource::<Drag>()
        .configure_sets(
            PostUpdate,
            (EditorSystems::Drag, EditorSystems::Dragged)
                .chain()
                .after(TransformGizmoSystems)
                .before(bevy::camera::visibility::VisibilitySystems::CheckVisibility),
        )
        .add_systems(
            PostUpdate,
            (sync_gizmo_settings, constrain_drag)
                .chain()
                .in_set(EditorSystems::Drag),
        );
}

/// The drag under way, if any.
#[derive(Resource, Debug, Default, Clone)]
pub struct Drag {
    /// The dragged piece.
    pub entity: Option<Entity>,
    pub mode: Option<TransformGizmoMode>,
    /// Its pose when the drag began and the last pose that collided with nothing.
    pub start: Transform,
    pub valid: Transform,
    /// The other selected pieces, with their poses when the drag began.
    pub followers: Vec<(Entity, usize, Transform)>,
}

/// Where a follower goes when the dragged piece went from `start` to `now`.
fn follow(
    start: &Transform,
    now: &Transform,
    mode: Option<TransformGizmoMode>,
    at: &Transform,
) -> Transform {
    match mode {
        Some(TransformGizmoMode::Scale) => *at,
        _ => {
            let turn = now.rotation * start.rotation.inverse();
            Transform {
                translation: now.translation + turn * (at.translation - start.translation),
                rotation: turn * at.rotation,
                scale: at.scale,
            }
        }
    }
}

/// The editor's snapping settings are the gizmo's.
fn sync_gizmo_settings(settings: Res<EditorSettings>, mut gizmo: ResMut<TransformGizmoSettings>) {
    if !settings.is_changed() {
        return;
    }
    gizmo.snap_translate = settings.grid_m;
    gizmo.snap_rotate = settings.angle_deg.map(f32::to_radians);
    gizmo.snap_scale = settings.scale_step;
}

#[allow(
    clippy::too_many_arguments,
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn constrain_drag(
    state: Res<TransformGizmoState>,
    gizmo: Res<TransformGizmoSettings>,
    settings: Res<EditorSettings>,
    room: Res<RoomCollision>,
    document: Res<EditorDocument>,
    also: Res<AlsoSelected>,
    mut drag: ResMut<Drag>,
    mut pieces: Pieces,
    mut parts: Query<(&Transform, &mut GlobalTransform), Without<ScenePiece>>,
    mut commands: MessageWriter<EditorCommand>,
) {
    if state.active
        && let Some(entity) = state.entity
    {
        if drag.entity != Some(entity) {
            let followers = pieces
                .iter()
                .filter(|(e, .., p, _)| *e != entity && also.0.contains(&p.index))
                .map(|(e, t, .., p, _)| (e, p.index, *t))
                .collect();
            *drag = Drag {
                entity: Some(entity),
                mode: Some(gizmo.mode),
                start: state.start_transform,
                valid: state.start_transform,
                followers,
            };
        }
        let others = still_colliders(&pieces, entity, &drag.followers);
        let Ok((_, transform, _, bounds, _, _)) = pieces.get(entity) else {
            return;
        };
        let proposed = *transform;
        let constrained = if settings.collide {
            constrain(&room, &drag, &proposed, bounds, &others)
        } else {
            proposed
        };
        drag.valid = constrained;
        put(&mut pieces, &mut parts, entity, constrained);
        for (follower, _, at) in &drag.followers {
            let moved = follow(&drag.start, &constrained, drag.mode, at);
            put(&mut pieces, &mut parts, *follower, moved);
        }
        return;
    }
    // Released: set the piece down and make the drag one edit.
    let Some(entity) = drag.entity.take() else {
        return;
    };
    let Ok((_, _, _, bounds, piece, _)) = pieces.get(entity) else {
        return;
    };
    let mut end = drag.valid;
    if settings.drop && settings.collide && drag.mode == Some(TransformGizmoMode::Translate) {
        let all = pieces.iter().map(|(e, t, _, b, _, _)| (e, t, b));
        let others = other_colliders(all, entity);
        let floor_y = room.0.as_ref().map_or(end.translation.y, |r| r.floor_y());
        if let Some(c) = bounds.collider(&end)
            && let Ok(drop) = placement::drop_to_support(room.0.as_ref(), floor_y, &c, &others)
        {
            end.translation += drop;
        }
    }
    let name = document
        .doc
        .as_ref()
        .and_then(|d| d.file().furniture.get(piece.index))
        .map_or_else(|| "piece".into(), scene::Piece::display_name);
    let verb = match drag.mode {
        Some(TransformGizmoMode::Rotate) => "Rotate",
        Some(TransformGizmoMode::Scale) => "Scale",
        _ => "Move",
    };
    let pose = |t: &Transform| Pose {
        translation: t.translation,
        rotation: t.rotation,
        scale: t.scale,
    };
    if drag.followers.is_empty() {
        commands.write(EditorCommand::Edit(editor::Command::SetPose {
            index: piece.index,
            pose: pose(&end),
            label: format!("{verb} {name}"),
        }));
        return;
    }
    // The followers where the dragged piece's end takes them, each pushed out of the walls and
    // of the furniture that stayed.
    let stayed = still_colliders(&pieces, entity, &drag.followers);
    let mut poses = vec![(piece.index, pose(&end))];
    for (follower, index, at) in &drag.followers {
        let mut t = follow(&drag.start, &end, drag.mode, at);
        if settings.collide
            && let Ok((.., bounds, _, _)) = pieces.get(*follower)
            && let Some(c) = bounds.collider(&t)
            && let Ok((fix, _)) = placement::resolve(room.0.as_ref(), &c, &stayed)
        {
            t.translation += fix;
        }
        poses.push((*index, pose(&t)));
    }
    commands.write(EditorCommand::Edit(editor::Command::SetPoses {
        label: format!("{verb} {} pieces", poses.len()),
        poses,
    }));
}

/// The pieces a drag moves and collides with.
type Pieces<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static mut Transform,
        &'static mut GlobalTransform,
        &'static FurnitureBounds,
        &'static ScenePiece,
        Option<&'static Children>,
    ),
>;

/// The colliders of the pieces a drag of `entity` with `followers` leaves where they are.
fn still_colliders(
    pieces: &Pieces,
    entity: Entity,
    followers: &[(Entity, usize, Transform)],
) -> Vec<room::collide::Collider> {
    let moving = |e: Entity| e == entity || followers.iter().any(|f| f.0 == e);
    pieces
        .iter()
        .filter(|(e, ..)| !moving(*e))
        .filter_map(|(_, t, _, b, _, _)| b.collider(t))
        .collect()
}

/// Puts piece `entity` at `to`, its `GlobalTransform` and its parts' too: propagation already
/// ran this frame (the piece is a root, its parts its children).
fn put(
    pieces: &mut Pieces,
    parts: &mut Query<(&Transform, &mut GlobalTransform), Without<ScenePiece>>,
    entity: Entity,
    to: Transform,
) {
    let Ok((_, mut transform, mut global, _, _, children)) = pieces.get_mut(entity) else {
        return;
    };
    if *transform != to {
        *transform = to;
    }
    *global = GlobalTransform::from(to);
    for child in children.into_iter().flatten() {
        if let Ok((local, mut g)) = parts.get_mut(*child) {
            *g = global.mul_transform(*local);
        }
    }
}

/// Where the piece may be, given the pose the gizmo proposes.
fn constrain(
    room: &RoomCollision,
    drag: &Drag,
    proposed: &Transform,
    bounds: &FurnitureBounds,
    others: &[room::collide::Collider],
) -> Transform {
    let Some(from) = bounds.collider(&drag.valid) else {
        return *proposed;
    };
    if proposed.rotation == drag.valid.rotation && proposed.scale == drag.valid.scale {
        let wanted = proposed.translation - drag.valid.translation;
        return match placement::sweep(room.0.as_ref(), &from, wanted, others) {
            Ok(swept) => Transform {
                translation: drag.valid.translation + swept.translation,
                ..drag.valid
            },
            Err(_) => drag.valid,
        };
    }
    // A turn or a scale: keep the pose, pushed out of what it now overlaps (from where the drag
    // began, so the push does not accumulate frame after frame).
    let posed = Transform {
        translation: drag.start.translation,
        ..*proposed
    };
    let Some(collider) = bounds.collider(&posed) else {
        return drag.valid;
    };
    // With a room, only a pose that ends free of it is taken.
    let fix = match placement::resolve(room.0.as_ref(), &collider, others) {
        Ok((fix, resolved)) if resolved || room.0.is_none() => fix,
        _ => return drag.valid,
    };
    Transform {
        translation: posed.translation + fix,
        ..posed
    }
}

//! Keyboard shortcuts and clicks in the view, as commands.

use bevy::gizmos::transform_gizmo::{
    TransformGizmoMode, TransformGizmoSettings, TransformGizmoSpace, TransformGizmoState,
    TransformGizmoSystems,
};
use bevy::picking::mesh_picking::ray_cast::{MeshRayCast, MeshRayCastSettings};
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_egui::input::EguiWantsInput;
use scene_bevy::{SceneLight, ScenePiece};

use crate::basics::{EditorCamera, LayoutDrag, ViewMode, cursor_ray, keyboard_free, pointer_free};
use crate::lights::pick_light;
use crate::{EditorCommand, EditorSystems, Selected};

pub(crate) fn plugin(app: &mut App) {
    app.configure_sets(PostUpdate, TransformGizmoSystems.run_if(gizmo_may_run))
        .add_systems(
            Update,
            (
                keyboard
                    .run_if(keyboard_free)
                    .run_if(crate::paint::painter_closed),
                click_to_select.run_if(pointer_free),
            )
                .in_set(EditorSystems::Input),
        );
}

/// The gizmo never takes a click meant for a panel, but a drag under way goes on over one.
fn gizmo_may_run(egui: Option<Res<EguiWantsInput>>, state: Res<TransformGizmoState>) -> bool {
    state.active || pointer_free(egui)
}

fn keyboard(
    keys: Res<ButtonInput<KeyCode>>,
    mut commands: MessageWriter<EditorCommand>,
    mut gizmo: ResMut<TransformGizmoSettings>,
    mut view: ResMut<ViewMode>,
) {
    let ctrl = keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]);
    let shift = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    let walking = *view == ViewMode::Walk;
    let pressed = |k| keys.just_pressed(k);
    if ctrl {
        if pressed(KeyCode::KeyZ) && shift || pressed(KeyCode::KeyY) {
            commands.write(EditorCommand::Redo);
        } else if pressed(KeyCode::KeyZ) {
            commands.write(EditorCommand::Undo);
        } else if pressed(KeyCode::KeyS) && !shift {
            commands.write(EditorCommand::Save);
        } else if pressed(KeyCode::KeyD) {
            commands.write(EditorCommand::Duplicate);
        } else if pressed(KeyCode::KeyQ) {
            commands.write(EditorCommand::Quit);
        }
        return;
    }
    if pressed(KeyCode::Delete) || pressed(KeyCode::Backspace) {
        commands.write(EditorCommand::Delete);
    }
    if pressed(KeyCode::Escape) {
        commands.write(EditorCommand::Select(None));
        if walking {
            *view = ViewMode::Orbit;
        }
    }
    // In the walk, W/S/A/D move the walker, not the gizmo.
    if walking {
        return;
    }
    let mode = if pressed(KeyCode::KeyG) || pressed(KeyCode::KeyW) {
        Some(TransformGizmoMode::Translate)
    } else if pressed(KeyCode::KeyR) || pressed(KeyCode::KeyE) {
        Some(TransformGizmoMode::Rotate)
    } else if pressed(KeyCode::KeyS) {
        Some(TransformGizmoMode::Scale)
    } else {
        None
    };
    if let Some(mode) = mode {
        gizmo.mode = mode;
    }
    if pressed(KeyCode::KeyL) {
        gizmo.space = match gizmo.space {
            TransformGizmoSpace::World => TransformGizmoSpace::Local,
            TransformGizmoSpace::Local => TransformGizmoSpace::World,
        };
    }
    if pressed(KeyCode::KeyB) {
        commands.write(EditorCommand::SnapToWall);
    }
}

/// A click on a piece selects it (Ctrl+click adds it to the selection or takes it out); a click
/// on the room clears the selection. Clicks that start a gizmo drag are the gizmo's.
#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn click_to_select(
    mouse: Res<ButtonInput<MouseButton>>,
    keys: Res<ButtonInput<KeyCode>>,
    gizmo: Res<TransformGizmoState>,
    window: Single<&Window, With<PrimaryWindow>>,
    cameras: Query<(&Camera, &GlobalTransform), With<EditorCamera>>,
    mut ray_cast: MeshRayCast,
    parents: Query<&ChildOf>,
    pieces: Query<&ScenePiece>,
    lights: Query<(&SceneLight, &Transform)>,
    mut commands: MessageWriter<EditorCommand>,
    layout_drag: Res<LayoutDrag>,
) {
    if !mouse.just_pressed(MouseButton::Left)
        || gizmo.active
        || gizmo.hovered_axis.is_some()
        || layout_drag.0.is_some()
    {
        return;
    }
    let Some(ray) = cursor_ray(&window, cameras.iter()) else {
        return;
    };
    let light = pick_light(ray, lights.iter());
    let hits = ray_cast.cast_ray(ray, &MeshRayCastSettings::default());
    let mesh = hits.first().map(|(entity, hit)| (hit.distance, *entity));
    let selected = match (light, mesh) {
        (Some((at, index)), mesh) if mesh.is_none_or(|(d, _)| at <= d) => {
            Some(Selected::Light(index))
        }
        (_, Some((_, hit))) => std::iter::once(hit)
            .chain(parents.iter_ancestors(hit))
            .find_map(|e| pieces.get(e).ok())
            .map(|p| Selected::Piece(p.index)),
        _ => None,
    };
    let ctrl = keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]);
    match selected {
        Some(Selected::Piece(index)) if ctrl => commands.write(EditorCommand::SelectAlso(index)),
        _ => commands.write(EditorCommand::Select(selected)),
    };
}

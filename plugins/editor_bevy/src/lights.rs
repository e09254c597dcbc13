//! The scene's lights in the editor: drawn as markers, picked by a click, moved and turned by the
//! gizmo, edited in the lights panel, switched on and off, added, deleted and fitted again. Each
//! change is one edit of the document's lights; the file takes its own copy of the lights (the
//! bundle's or the opening fit's) at the first change, and undoing that returns to them.

use std::sync::Arc;

use bevy::gizmos::transform_gizmo::{
    TransformGizmoMode, TransformGizmoSettings, TransformGizmoState,
};
use bevy::prelude::*;
use editor::Command;
use lighting::LightsFile;
use lighting_bevy::{FitLights, LightsFitted, SgAmbient, SgLight};
use pano_bevy::SignalsReady;
use scene_bevy::{SceneLight, spawn_lights};

use crate::{EditorCommand, EditorDocument, EditorLog, EditorSystems, Selection};

/// The radius of a light's marker, and of the sphere a click picks it by, m.
pub const MARKER_M: f32 = 0.1;

pub(crate) fn plugin(app: &mut App) {
    app.init_resource::<Refit>()
        .add_systems(
            Update,
            (
                (refit_lights, collect_refit)
                    .chain()
                    .in_set(EditorSystems::Features),
                sync_lights.in_set(EditorSystems::Sync),
                draw_lights.after(EditorSystems::Sync),
            ),
        )
        .add_systems(PostUpdate, finish_light_drag.in_set(EditorSystems::Dragged));
}

/// A fit asked for by the user, not answered yet.
#[derive(Resource, Debug, Default)]
pub struct Refit {
    pub pending: bool,
}

/// A re-fit asked for in the lights panel goes to the fit with the photograph's signals.
fn refit_lights(
    mut commands: MessageReader<EditorCommand>,
    mut log: ResMut<EditorLog>,
    mut refit: ResMut<Refit>,
    mut fits: MessageWriter<FitLights>,
    mut signals: MessageReader<SignalsReady>,
    mut bundle: Local<Option<Arc<pano::Bundle>>>,
) {
    if let Some(ready) = signals.read().last() {
        *bundle = Some(ready.bundle.clone());
    }
    for command in commands.read() {
        let EditorCommand::RefitLights { max_lights } = command else {
            continue;
        };
        let Some(bundle) = bundle.clone() else {
            log.say("the photograph's signals are not there yet");
            continue;
        };
        fits.write(FitLights {
            bundle,
            samples: 1024,
            seed: 0,
            options: lighting::FitOptions {
                max_lights: (*max_lights).max(1),
                ..default()
            },
        });
        refit.pending = true;
        log.say(format!("fitting at most {max_lights} lights…"));
    }
}

/// The user's fit, when it comes back, replaces the lights as one edit.
fn collect_refit(
    mut fitted: MessageReader<LightsFitted>,
    mut refit: ResMut<Refit>,
    mut document: ResMut<EditorDocument>,
    mut selection: ResMut<Selection>,
    mut log: ResMut<EditorLog>,
) {
    for done in fitted.read() {
        if !refit.pending {
            continue;
        }
        refit.pending = false;
        match &done.result {
            Ok(fit) => {
                let lights = LightsFile::of(fit.chosen_lighting());
                let n = lights.lights.len();
                let label = "Re-fit lights".to_owned();
                document.apply(Command::SetLights { lights, label }).ok();
                if selection.light().is_some_and(|i| i >= n) {
                    selection.0 = None;
                }
                log.say(format!("fitted {n} lights"));
            }
            Err(err) => log.say(format!("the fit failed: {err}")),
        }
    }
}

/// The lights in the world are the document's: rebuilt when their number or origin differs (a
/// fit's own entities are replaced), updated in place after every change.
#[allow(
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn sync_lights(
    mut commands: Commands,
    document: Res<EditorDocument>,
    mut ambient: ResMut<SgAmbient>,
    mut lights: Query<(Entity, Option<&SceneLight>, &mut SgLight, &mut Transform)>,
    mut synced: Local<u64>,
) {
    let Some(file) = document.lights().filter(|_| !document.opening) else {
        return;
    };
    let n = file.lights.len();
    let same_set = lights.iter().len() == n
        && lights
            .iter()
            .all(|(_, index, ..)| index.is_some_and(|i| i.index < n));
    if !same_set {
        for (entity, ..) in &lights {
            commands.entity(entity).despawn();
        }
        spawn_lights(&mut commands, &mut ambient, file);
        *synced = document.revision;
        return;
    }
    if *synced == document.revision {
        return;
    }
    *synced = document.revision;
    for (_, index, mut light, mut transform) in &mut lights {
        let Some(record) = index.and_then(|i| file.lights.get(i.index)) else {
            continue;
        };
        let (want, at) = SgLight::from_record(record);
        if *light != want {
            *light = want;
        }
        if *transform != at {
            *transform = at;
        }
    }
    if ambient.0 != file.ambient {
        ambient.0 = file.ambient.clone();
    }
}

/// A marker per light: a sphere in its colour (grey when off, yellow when selected) and an arrow
/// along the direction it shines.
fn draw_lights(
    mut gizmos: Gizmos,
    selection: Res<Selection>,
    lights: Query<(&SceneLight, &SgLight, &Transform)>,
) {
    for (index, light, transform) in &lights {
        let at = transform.translation;
        let peak = light.colour.max_element();
        let colour = if selection.light() == Some(index.index) {
            Color::srgb(1.0, 0.85, 0.1)
        } else if !light.enabled || peak <= 0.0 {
            Color::srgb(0.45, 0.45, 0.45)
        } else {
            let c = light.colour / peak;
            Color::linear_rgb(c.x, c.y, c.z)
        };
        gizmos.sphere(Isometry3d::from_translation(at), MARKER_M, colour);
        gizmos.sphere(Isometry3d::from_translation(at), MARKER_M * 0.5, colour);
        let axis = (transform.rotation * light.axis).normalize_or_zero();
        if axis != Vec3::ZERO {
            gizmos.arrow(at, at + axis * 3.5 * MARKER_M, colour);
        }
    }
}

/// The distance along `ray` to the first light marker it passes through, and that light.
pub fn pick_light<'a>(
    ray: Ray3d,
    lights: impl Iterator<Item = (&'a SceneLight, &'a Transform)>,
) -> Option<(f32, usize)> {
    lights
        .filter_map(|(light, transform)| {
            let to = transform.translation - ray.origin;
            let along = to.dot(*ray.direction);
            let miss2 = to.length_squared() - along * along;
            (along > 0.0 && miss2 <= MARKER_M * MARKER_M * 2.25).then_some((along, light.index))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// A gizmo drag on a light becomes one edit when released: the move, or the turn of its axis.
fn finish_light_drag(
    state: Res<TransformGizmoState>,
    gizmo: Res<TransformGizmoSettings>,
    lights: Query<(&SceneLight, &SgLight, &Transform)>,
    mut dragging: Local<Option<(Entity, TransformGizmoMode)>>,
    mut commands: MessageWriter<EditorCommand>,
) {
    if state.active {
        if let Some(entity) = state.entity
            && lights.contains(entity)
        {
            dragging.get_or_insert((entity, gizmo.mode));
        }
        return;
    }
    let Some((entity, mode)) = dragging.take() else {
        return;
    };
    let Ok((index, light, transform)) = lights.get(entity) else {
        return;
    };
    let mut record = light.to_record(transform);
    record.axis = (transform.rotation * light.axis).as_dvec3().to_array();
    let verb = match mode {
        TransformGizmoMode::Rotate => "Turn",
        _ => "Move",
    };
    commands.write(EditorCommand::Edit(editor::Command::SetLight {
        index: index.index,
        light: record,
        label: format!("{verb} light {}", index.index + 1),
        merge: false,
    }));
}

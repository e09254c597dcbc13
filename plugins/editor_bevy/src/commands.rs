//! Commands into edits of the document, and the world made to follow the document.

use std::path::{Path, PathBuf};

use bevy::ecs::system::SystemParam;
use bevy::gizmos::transform_gizmo::TransformGizmoFocus;
use bevy::prelude::*;
use editor::placement;
use editor::pose::Pose;
use editor::{Applied, Command, Document};
use furniture_bevy::FurnitureBounds;
use room::collide::Collider;
use room_bevy::RoomCollision;
use scene_bevy::{
    CurrentScene, OpenScene, SceneFailed, SceneLight, ScenePiece, SceneReady, spawn_piece,
};

use crate::basics::other_colliders;
use crate::{
    EditorCommand, EditorDocument, EditorLog, EditorSettings, EditorSystems, Selected, Selection,
};

pub(crate) fn plugin(app: &mut App) {
    app.add_systems(
        Update,
        (
            (adopt_opened_scene, apply_commands, keep_also_selected)
                .chain()
                .in_set(EditorSystems::Apply),
            (
                sync_world,
                settle_placed,
                focus_selection,
                outline_selection,
                report_unreadable_furniture,
            )
                .chain()
                .in_set(EditorSystems::Sync),
        ),
    );
}

/// A piece whose file cannot be read is said in the status bar (once a file) and stays in the
/// scene, marked in the outliner; the editor goes on.
fn report_unreadable_furniture(
    mut failed: MessageReader<furniture_bevy::FurnitureFailed>,
    pieces: Query<&ScenePiece>,
    document: Res<EditorDocument>,
    mut log: ResMut<EditorLog>,
    mut said: Local<std::collections::HashSet<String>>,
) {
    for f in failed.read() {
        let reason = f.error.to_string();
        if !said.insert(reason.clone()) {
            continue;
        }
        let name = pieces
            .get(f.entity)
            .ok()
            .and_then(|p| document.doc.as_ref()?.file().furniture.get(p.index))
            .map_or_else(|| "a piece".to_owned(), scene::Piece::display_name);
        log.say(format!("{name} is not shown (kept in the scene): {reason}"));
    }
}

/// Pieces are selected along with a selected piece only: none with a light or nothing, and
/// never the selected piece twice.
fn keep_also_selected(selection: Res<Selection>, mut also: ResMut<crate::AlsoSelected>) {
    match selection.piece() {
        None if !also.0.is_empty() => also.0.clear(),
        Some(primary) if also.0.contains(&primary) => {
            also.0.remove(&primary);
        }
        _ => {}
    }
}

/// A piece placed or duplicated that has not been set down yet (its size comes with its file).
#[derive(Component, Debug, Clone, Copy)]
pub(crate) struct Unsettled;

/// A finished opening becomes the document; a failed one is reported.
#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn adopt_opened_scene(
    mut ready: MessageReader<SceneReady>,
    mut failed: MessageReader<SceneFailed>,
    scene: Option<Res<CurrentScene>>,
    mut document: ResMut<EditorDocument>,
    mut selection: ResMut<Selection>,
    mut log: ResMut<EditorLog>,
    mut pending_new: Local<Option<std::path::PathBuf>>,
    mut opens: MessageReader<OpenScene>,
) {
    for open in opens.read() {
        *pending_new = open.unsaved.as_ref().map(|_| open.path.clone());
        document.opening = true;
    }
    for f in failed.read() {
        log.say(format!("cannot open {}: {}", f.path.display(), f.error));
        document.opening = false;
    }
    let Some(r) = ready.read().last() else {
        return;
    };
    let Some(scene) = scene else {
        return;
    };
    let doc = if pending_new.as_deref() == Some(r.path.as_path()) {
        Document::new_at(&scene.0.path, scene.0.file.clone())
    } else {
        Document::open(scene.0.clone())
    };
    *pending_new = None;
    let missing = doc.scene().missing.len();
    log.say(format!(
        "{} open: {} pieces{}",
        r.path.display(),
        doc.file().furniture.len(),
        if missing > 0 {
            format!(", {missing} with missing files (kept)")
        } else {
            String::new()
        }
    ));
    if let Some(mask) = doc
        .file()
        .mask
        .as_ref()
        .filter(|_| doc.scene().mask_missing)
    {
        log.say(format!(
            "warning: the scene's mask {} is missing (kept): the room is emptied with the \
             network's mask alone",
            doc.scene().resolve(mask).display()
        ));
    }
    let mut doc = doc;
    doc.set_lights_base(r.lights.clone());
    document.doc = Some(doc);
    document.opening = false;
    document.touch();
    selection.0 = None;
}

/// What a command needs of the world to become an edit of the document.
#[derive(SystemParam)]
pub(crate) struct EditContext<'w, 's> {
    settings: Res<'w, EditorSettings>,
    room: Res<'w, RoomCollision>,
    pieces: Query<
        'w,
        's,
        (
            Entity,
            &'static Transform,
            &'static FurnitureBounds,
            &'static ScenePiece,
        ),
    >,
    cameras: Query<'w, 's, &'static GlobalTransform, With<crate::basics::EditorCamera>>,
}

/// The editor's commands: opening, selection, history and saving here, every edit through
/// [`editor::Document::apply`] (what it needs of the world resolved by [`EditContext::edit`]).
#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn apply_commands(
    mut commands: MessageReader<EditorCommand>,
    mut document: ResMut<EditorDocument>,
    mut selection: ResMut<Selection>,
    mut also: ResMut<crate::AlsoSelected>,
    mut log: ResMut<EditorLog>,
    mut opens: MessageWriter<OpenScene>,
    world: EditContext,
    mut recent: Local<Option<Vec<std::path::PathBuf>>>,
    mut unsaved: ResMut<crate::autosave::UnsavedPrompt>,
) {
    for command in commands.read() {
        match command {
            EditorCommand::Open(path) => {
                let unsaved_work = document
                    .doc
                    .as_ref()
                    .is_some_and(Document::has_unsaved_work);
                if !unsaved.may_open(path, unsaved_work) {
                    continue;
                }
                match open_request(path) {
                    Ok(request) => {
                        log.say(format!("opening {}", path.display()));
                        opens.write(request);
                    }
                    Err(reason) => log.say(reason),
                }
            }
            EditorCommand::Select(index) => {
                selection.0 = *index;
                also.0.clear();
            }
            EditorCommand::SelectAlso(index) => select_also(&mut selection, &mut also, *index),
            // The autosave module's.
            EditorCommand::Quit | EditorCommand::Recover { .. } | EditorCommand::SetAutosave(_) => {
            }
            _ if document.doc.is_none() => log.say("the scene is still opening"),
            EditorCommand::Undo | EditorCommand::Redo => {
                // The furniture list may change under the indices: one piece stays selected.
                also.0.clear();
                let doc = document.doc.as_mut();
                let (done, did, verb) = match command {
                    EditorCommand::Undo => (doc.and_then(Document::undo), "undid", "undo"),
                    _ => (doc.and_then(Document::redo), "redid", "redo"),
                };
                match done {
                    Some(label) => log.say(format!("{did} {label}")),
                    None => log.say(format!("nothing to {verb}")),
                }
                document.touch();
            }
            EditorCommand::Save | EditorCommand::SaveAs(_) => {
                if let Some(said) = save(&mut document, command, &mut recent) {
                    log.say(said);
                }
            }
            other => {
                let edit = match world.edit(other, &selection, &also) {
                    Ok(Some(edit)) => edit,
                    Ok(None) => continue,
                    Err(reason) => {
                        log.say(reason);
                        continue;
                    }
                };
                match document.apply(edit) {
                    Ok(Applied::AddedPieces(new)) => {
                        selection.0 = new.first().map(|&i| Selected::Piece(i));
                        also.0 = new.iter().skip(1).copied().collect();
                    }
                    Ok(Applied::AddedLight(index)) => selection.0 = Some(Selected::Light(index)),
                    Ok(Applied::Removed) => {
                        selection.0 = None;
                        also.0.clear();
                    }
                    Ok(Applied::Changed | Applied::Unchanged) => {}
                    Err(err) => log.say(err.to_string()),
                }
            }
        }
    }
}

/// Ctrl+click: `index` added to the selection, or taken out of it.
fn select_also(selection: &mut Selection, also: &mut crate::AlsoSelected, index: usize) {
    match selection.piece() {
        None => {
            selection.0 = Some(Selected::Piece(index));
            also.0.clear();
        }
        // The selected piece taken out: another of the selection takes its place.
        Some(primary) if primary == index => {
            selection.0 = also.0.pop_first().map(Selected::Piece);
        }
        Some(_) => {
            if !also.0.remove(&index) {
                also.0.insert(index);
            }
        }
    }
}

/// Saves (or saves as) and remembers the scene among the recent ones; what to tell the user.
fn save(
    document: &mut EditorDocument,
    command: &EditorCommand,
    recent: &mut Option<Vec<PathBuf>>,
) -> Option<String> {
    let doc = document.doc.as_mut()?;
    let result = match command {
        EditorCommand::SaveAs(path) => doc.save_as(path),
        _ => doc.save(),
    };
    let path = doc.scene().path.clone();
    // The paths in the file may have been rewritten for a new folder.
    document.touch();
    Some(match result {
        Ok(()) => match remember(recent, &path) {
            Some(reason) => format!("saved {}; {reason}", path.display()),
            None => format!("saved {}", path.display()),
        },
        Err(err) => format!("not saved: {err}"),
    })
}

impl EditContext<'_, '_> {
    /// The edit `command` makes, with what it needs of the world filled in: the selected pieces,
    /// where the camera looks, the models' sizes, the wall behind a piece. `None`: a command of
    /// another module's, or nothing selected; `Err`: what to tell the user.
    fn edit(
        &self,
        command: &EditorCommand,
        selection: &Selection,
        also: &crate::AlsoSelected,
    ) -> Result<Option<Command>, String> {
        let selected = || selection.piece().map(|_| also.pieces(selection));
        Ok(Some(match command.clone() {
            EditorCommand::Delete => match selection.0 {
                Some(Selected::Light(index)) => Command::DeleteLight(index),
                Some(Selected::Piece(_)) => Command::DeletePieces(also.pieces(selection)),
                None => return Ok(None),
            },
            EditorCommand::Duplicate => {
                let Some(pieces) = selected() else {
                    return Ok(None);
                };
                let width = |i: usize| {
                    let bounds = self.pieces.iter().find(|p| p.3.index == i).map(|p| p.2);
                    bounds.map(|b| b.max.x - b.min.x)
                };
                Command::Duplicate(pieces.into_iter().map(|i| (i, width(i))).collect())
            }
            EditorCommand::Place { asset, at_m } => {
                let floor_y = self.room.0.as_ref().map_or(-1.6, |r| r.floor_y());
                let camera = self.camera();
                let at = at_m.unwrap_or_else(|| in_front_of(&camera, floor_y));
                // Facing the camera: the piece's front (+Z) towards it, about the vertical.
                let to_camera = (camera.translation() - at) * Vec3::new(1.0, 0.0, 1.0);
                let yaw_rad = if to_camera.length_squared() > 1e-6 {
                    to_camera.x.atan2(to_camera.z)
                } else {
                    0.0
                };
                Command::Place {
                    asset,
                    at: Vec3::new(at.x, floor_y, at.z),
                    yaw_rad,
                }
            }
            EditorCommand::Edit(edit) => edit,
            EditorCommand::SnapToWall => {
                let Some(index) = selection.piece() else {
                    return Ok(None);
                };
                let Some(pose) = self.snapped_to_wall(index)? else {
                    return Ok(None);
                };
                Command::SnapToWall { index, pose }
            }
            EditorCommand::AddLight => {
                // Under the ceiling above the camera.
                let eye = self.camera().translation();
                let y = self.room.0.as_ref().map_or(1.0, |r| r.ceiling_y() - 0.3);
                Command::AddLight {
                    at: Vec3::new(eye.x, y, eye.z),
                }
            }
            // Other modules' (lights, groups, pipeline, autosave) or handled above.
            _ => return Ok(None),
        }))
    }

    fn camera(&self) -> GlobalTransform {
        self.cameras.iter().next().copied().unwrap_or_default()
    }

    /// The pose of piece `index` with its back against the nearest wall within reach, clear of
    /// the neighbouring wall and the other pieces; `None` when its size is not known yet.
    fn snapped_to_wall(&self, index: usize) -> Result<Option<Pose>, String> {
        let Some((entity, transform, bounds, _)) = self.pieces.iter().find(|p| p.3.index == index)
        else {
            return Ok(None);
        };
        let Some(collider) = bounds.collider(transform) else {
            return Ok(None);
        };
        let reach = self.settings.wall_snap_m;
        let snap = match self.room.snap_to_wall(&collider, reach) {
            Some(Ok(Some(snap))) => snap,
            Some(Ok(None)) => return Err(format!("no wall within {reach} m")),
            Some(Err(err)) => return Err(format!("cannot snap: {err}")),
            None => return Err("there is no room to snap to yet".into()),
        };
        let (translation, rotation) = snap.apply(transform.translation, transform.rotation);
        let mut pose = Pose {
            translation,
            rotation,
            scale: transform.scale,
        };
        // The neighbouring wall or a piece may still overlap (at a corner).
        let moved = Transform {
            translation,
            rotation,
            scale: transform.scale,
        };
        if let Some(c) = bounds.collider(&moved) {
            let pieces = self.pieces.iter().map(|p| (p.0, p.1, p.2));
            if let Some(Ok(fix)) = self.room.resolve(&c, &other_colliders(pieces, entity)) {
                pose.translation += fix.translation;
            }
        }
        Ok(Some(pose))
    }
}

/// The request that opens `path`: a scene file, or a new scene of a bundle folder or panorama
/// (to be saved as `NAME.ron` beside it).
pub fn open_request(path: &Path) -> Result<OpenScene, String> {
    if !path.exists() {
        return Err(format!("{}: no such file or folder", path.display()));
    }
    let is_scene = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ron"));
    if is_scene {
        return Ok(OpenScene::file(path));
    }
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    let Some(name) = name else {
        return Err(format!(
            "{}: not a scene, bundle or panorama",
            path.display()
        ));
    };
    let scene_path = path.with_file_name(format!("{name}.ron"));
    let source = path.file_name().map(PathBuf::from).unwrap_or_default();
    Ok(OpenScene {
        path: scene_path,
        unsaved: Some(scene::SceneFile::new(source)),
    })
}

/// Puts `path` first in the recent list; the reason when the list cannot be written.
fn remember(recent: &mut Option<Vec<PathBuf>>, path: &Path) -> Option<String> {
    let file = editor::recent::default_path()?;
    let list = recent.take().unwrap_or_else(|| editor::recent::read(&file));
    let list = editor::recent::push(list, path);
    let failed = editor::recent::write(&file, &list)
        .err()
        .map(|err| format!("cannot update {}: {err}", file.display()));
    *recent = Some(list);
    failed
}

/// Where the camera's view axis meets the floor, at most 3 m away (1.5 m ahead when it looks up).
fn in_front_of(camera: &GlobalTransform, floor_y: f32) -> Vec3 {
    let eye = camera.translation();
    let forward = camera.forward().as_vec3();
    let t = if forward.y < -1e-3 {
        ((floor_y - eye.y) / forward.y).min(3.0)
    } else {
        1.5
    };
    let flat = (forward * Vec3::new(1.0, 0.0, 1.0)).normalize_or_zero();
    let p = eye
        + if forward.y < -1e-3 {
            forward * t
        } else {
            flat * t
        };
    Vec3::new(p.x, floor_y, p.z)
}

/// Makes the pieces in the world match the document: poses always, the set of pieces when one
/// came or went or changed its file.
#[allow(
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn sync_world(
    mut commands: Commands,
    mut document: ResMut<EditorDocument>,
    mut current: Option<ResMut<CurrentScene>>,
    mut pieces: Query<(
        Entity,
        &ScenePiece,
        &mut Transform,
        &furniture_bevy::FurnitureAsset,
    )>,
) {
    if document.synced == document.revision {
        return;
    }
    document.synced = document.revision;
    let Some(doc) = document.doc.as_ref() else {
        return;
    };
    let scene = doc.scene().clone();
    if let Some(current) = current.as_mut() {
        current.0 = scene.clone();
    }
    let file = &scene.file;
    let same_set = pieces.iter().count() == file.furniture.len()
        && pieces.iter().all(|(_, p, _, asset)| {
            file.furniture.get(p.index).is_some_and(|piece| {
                asset.path == scene.resolve(&piece.asset) && asset.material == piece.material
            })
        });
    if same_set {
        for (_, p, mut transform, _) in &mut pieces {
            if let Some(piece) = file.furniture.get(p.index) {
                let pose = Pose::of(piece);
                let target = Transform {
                    translation: pose.translation,
                    rotation: pose.rotation,
                    scale: pose.scale,
                };
                if *transform != target {
                    *transform = target;
                }
            }
        }
        return;
    }
    // Pieces came or went: the entities are rebuilt from the file (their models are read once
    // per file and kept, so this is cheap).
    for (entity, ..) in &pieces {
        commands.entity(entity).despawn();
    }
    for index in 0..file.furniture.len() {
        if let Some(entity) = spawn_piece(&mut commands, &scene, index)
            && document.settle.contains(&index)
        {
            commands.entity(entity).insert(Unsettled);
        }
    }
    document.settle.clear();
}

/// A piece placed from the browser, once its size is known, is resolved against the room and the
/// other pieces and set down; this amends the placing edit rather than adding one. A group waits
/// for all its pieces, then slides along its wall (or out of it) to the nearest place where none
/// of them collides, and is set down there as it was arranged; where there is no such place, its
/// pieces are set down one after the other in file order, each slid to the nearest clear spot on
/// its own (else pushed out of what it overlaps), against the room, the furniture and the pieces
/// before it.
#[allow(
    clippy::too_many_arguments,
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn settle_placed(
    mut commands: Commands,
    placed: Query<(Entity, &ScenePiece, &Transform, &FurnitureBounds), With<Unsettled>>,
    failed: Query<Entity, (With<Unsettled>, With<furniture_bevy::FurnitureMissing>)>,
    waiting_for_size: Query<
        (),
        (
            With<Unsettled>,
            Without<FurnitureBounds>,
            Without<furniture_bevy::FurnitureMissing>,
        ),
    >,
    all: Query<(Entity, &Transform, &FurnitureBounds), With<ScenePiece>>,
    room: Res<RoomCollision>,
    settings: Res<EditorSettings>,
    mut document: ResMut<EditorDocument>,
    mut log: ResMut<EditorLog>,
) {
    for entity in &failed {
        commands.entity(entity).remove::<Unsettled>();
    }
    // A group waits for all its pieces' sizes, then slides along its wall as one.
    let slide = document.settle_slide;
    if placed.is_empty() || slide.is_some() && !waiting_for_size.is_empty() {
        return;
    }
    document.settle_slide = None;
    let mut placed: Vec<_> = placed.iter().collect();
    placed.sort_by_key(|p| p.1.index);
    let waiting: Vec<Entity> = placed.iter().map(|p| p.0).collect();
    let mut others: Vec<Collider> = all
        .iter()
        .filter(|(e, ..)| !waiting.contains(e))
        .filter_map(|(_, t, b)| b.collider(t))
        .collect();
    let group: Vec<Collider> = placed
        .iter()
        .filter_map(|(_, _, t, b)| b.collider(t))
        .collect();
    let slide = slide.map(|(along, out)| placement::Slide {
        along,
        out,
        step_m: 0.05,
        reach_along_m: 8.0,
        reach_out_m: 3.0,
    });
    let shift = slide.filter(|_| settings.collide).and_then(|slide| {
        placement::slide_clear(room.0.as_ref(), &group, &others, &slide)
            .ok()
            .flatten()
    });
    let fixed = others.len();
    if slide.is_some() && shift.is_none() && settings.collide {
        log.say("no clear stretch by that wall for the whole group: its pieces were set down one by one");
    }
    for (entity, piece, transform, bounds) in placed {
        commands.entity(entity).remove::<Unsettled>();
        if !settings.collide {
            continue;
        }
        let floor_y = room
            .0
            .as_ref()
            .map_or(transform.translation.y, |r| r.floor_y());
        let mut t = *transform;
        // A group clear along its wall keeps its arrangement: each piece is lifted at most onto
        // what it stands on, ignoring the others of the group.
        t.translation += shift.unwrap_or(Vec3::ZERO);
        let against = if shift.is_some() {
            &others[..fixed]
        } else {
            &others[..]
        };
        let Some(collider) = bounds.collider(&t) else {
            continue;
        };
        // A group with no clear place as a whole: each piece to the nearest clear spot on the
        // floor, else pushed out of what it overlaps.
        let alone = match (shift, slide) {
            (None, Some(slide)) => placement::slide_clear(
                room.0.as_ref(),
                std::slice::from_ref(&collider),
                against,
                &slide,
            )
            .ok()
            .flatten(),
            _ => None,
        };
        if let Some(alone) = alone {
            t.translation += alone;
        }
        let collider = collider.translated(alone.unwrap_or(Vec3::ZERO));
        if let Some(Ok(r)) = room.resolve(&collider, against) {
            t.translation += r.translation;
        }
        if let Some(c) = bounds.collider(&t)
            && let Ok(drop) = placement::drop_to_support(room.0.as_ref(), floor_y, &c, &others)
        {
            t.translation += drop;
        }
        others.extend(bounds.collider(&t));
        if t != *transform
            && let Some(doc) = document.doc.as_mut()
        {
            let index = piece.index;
            doc.amend(|f| {
                if let Some(p) = f.furniture.get_mut(index) {
                    Pose {
                        translation: t.translation,
                        rotation: t.rotation,
                        scale: t.scale,
                    }
                    .write_to(p);
                }
            });
            document.touch();
        }
    }
}

/// Each piece of a selection of several gets a box drawn round it (the gizmo marks one only).
fn outline_selection(
    mut gizmos: Gizmos,
    selection: Res<Selection>,
    also: Res<crate::AlsoSelected>,
    pieces: Query<(&ScenePiece, &Transform, &FurnitureBounds)>,
) {
    if also.0.is_empty() {
        return;
    }
    let chosen = also.pieces(&selection);
    for (piece, t, b) in &pieces {
        if chosen.contains(&piece.index) {
            let centre = t.transform_point((b.min + b.max) / 2.0);
            let outline = Transform {
                translation: centre,
                rotation: t.rotation,
                scale: (b.max - b.min) * t.scale,
            };
            gizmos.cube(outline, Color::srgb(1.0, 0.85, 0.1));
        }
    }
}

/// The gizmo follows the selection.
fn focus_selection(
    mut commands: Commands,
    selection: Res<Selection>,
    pieces: Query<(Entity, &ScenePiece, Has<TransformGizmoFocus>)>,
    lights: Query<(Entity, &SceneLight, Has<TransformGizmoFocus>)>,
) {
    let pieces = pieces
        .iter()
        .map(|(e, p, f)| (e, Selected::Piece(p.index), f));
    let lights = lights
        .iter()
        .map(|(e, l, f)| (e, Selected::Light(l.index), f));
    for (entity, what, focused) in pieces.chain(lights) {
        let wanted = selection.0 == Some(what);
        if wanted && !focused {
            commands.entity(entity).insert(TransformGizmoFocus);
        } else if !wanted && focused {
            commands.entity(entity).remove::<TransformGizmoFocus>();
        }
    }
}

//! Furniture groups: pieces saved as their own file, anchored on the wall behind them, and
//! placed into another room against a chosen wall, on its floor, collisions resolved as for a
//! placed piece.

use std::path::Path;

use bevy::prelude::*;
use editor::group::{Anchor, gather, lay};
use room_bevy::RoomLayout;
use scene::group::GroupFile;

use crate::basics::EditorCamera;
use crate::{EditorCommand, EditorDocument, EditorLog, EditorSystems, Selected, Selection};

pub(crate) fn plugin(app: &mut App) {
    app.add_systems(Update, apply_group_commands.in_set(EditorSystems::Features));
}

fn apply_group_commands(
    mut commands: MessageReader<EditorCommand>,
    mut document: ResMut<EditorDocument>,
    mut selection: ResMut<Selection>,
    mut also: ResMut<crate::AlsoSelected>,
    mut log: ResMut<EditorLog>,
    layouts: Query<&RoomLayout>,
    cameras: Query<&GlobalTransform, With<EditorCamera>>,
) {
    for command in commands.read() {
        let outcome = match command {
            EditorCommand::SaveGroup { pieces, path } => {
                save_group(&document, layouts.iter().next(), pieces, path)
            }
            EditorCommand::PlaceGroup { path, wall } => {
                let camera = cameras.iter().next().copied().unwrap_or_default();
                place_group(
                    &mut document,
                    &mut selection,
                    &mut also,
                    layouts.iter().next(),
                    path,
                    *wall,
                    &camera,
                )
            }
            _ => continue,
        };
        log.say(outcome.unwrap_or_else(|reason| reason));
    }
}

fn save_group(
    document: &EditorDocument,
    layout: Option<&RoomLayout>,
    indices: &[usize],
    path: &Path,
) -> Result<String, String> {
    let doc = document.doc.as_ref().ok_or("the scene is still opening")?;
    let layout = layout.ok_or("there is no room yet to anchor the group to")?;
    let scene = doc.scene();
    let pieces: Vec<_> = indices
        .iter()
        .filter_map(|&i| scene.file.furniture.get(i).cloned())
        .collect();
    let mut local = gather(&layout.0, &pieces).ok_or("pick at least one piece")?;
    let folder = scene::folder_of(path);
    for piece in &mut local {
        piece.asset = scene::relative_path(&scene.resolve(&piece.asset), &folder);
    }
    GroupFile::new(local)
        .save(path)
        .map_err(|e| format!("group not saved: {e}"))?;
    Ok(format!(
        "saved {} pieces as {}",
        pieces.len(),
        path.display()
    ))
}

fn place_group(
    document: &mut EditorDocument,
    selection: &mut Selection,
    also: &mut crate::AlsoSelected,
    layout: Option<&RoomLayout>,
    path: &Path,
    wall: Option<usize>,
    camera: &GlobalTransform,
) -> Result<String, String> {
    let group = GroupFile::load(path).map_err(|e| e.to_string())?;
    let layout = &layout
        .ok_or("there is no room yet to place the group in")?
        .0;
    let flat = |v: Vec3| Vec2::new(v.x, v.z);
    let anchor = match wall {
        Some(i) => layout.walls.get(i).and_then(|_| {
            let (a, b) = layout.wall(i);
            Anchor::on_wall(layout, i, a.distance(b) / 2.0)
        }),
        None => {
            let eye = flat(camera.translation());
            Anchor::wall_ahead(layout, eye, flat(camera.forward().as_vec3()))
                .or_else(|| Anchor::nearest_wall(layout, eye))
                .map(|(_, anchor)| anchor)
        }
    };
    let anchor = anchor.ok_or_else(|| match wall {
        Some(i) => format!("the room has no wall {}", i + 1),
        None => "the room has no walls to place the group against".into(),
    })?;
    let folder = scene::folder_of(path);
    let doc = document.doc.as_ref().ok_or("the scene is still opening")?;
    let mut pieces = lay(&anchor, &group.pieces);
    for piece in &mut pieces {
        piece.asset = doc.scene().relative(&folder.join(&piece.asset));
    }
    let name = path
        .file_stem()
        .map_or_else(|| "group".into(), |s| s.to_string_lossy().into_owned());
    let n = pieces.len();
    let mut first = 0;
    document.edit(&format!("Place group {name}"), |f| {
        first = f.furniture.len();
        f.furniture.extend(pieces);
    });
    document.settle = (first..first + n).collect();
    document.settle_slide = Some((anchor.rotation * Vec3::X, anchor.rotation * Vec3::Z));
    // The group stays selected as a whole.
    if n > 0 {
        selection.0 = Some(Selected::Piece(first));
        also.0 = (first + 1..first + n).collect();
    }
    Ok(format!("placed {n} pieces of {name}"))
}

//! # editor_bevy: `vispi edit`, the staging editor
//!
//! The editor is the other plugins put together, plus what a designer does with them. The scene
//! file is the truth ([`EditorDocument`], the `editor` crate's `Document`, with undo and redo);
//! the world is drawn from it. Input and panels never change the world directly: they write
//! [`EditorCommand`] messages, [`EditorSystems::Apply`] resolves each against the world (the
//! selection, the camera, the models' sizes) into an `editor::Command`, which
//! `Document::apply` makes one named edit of the document (the editing rules live there, engine
//! free and unit-tested), and [`EditorSystems::Sync`] makes the pieces in the world match the
//! file again (their poses, and the set of pieces when one came or went). What the gizmo moves
//! during a drag is the world only; the drag becomes one edit when the button is released.
//!
//! * **Opening** (`scene_bevy`): a scene file, or a new scene of a panorama (inference, light
//!   fitting and the room run off the frame, each stage shown as it finishes) or of a bundle.
//! * **Gizmo**: Bevy 0.19's own `TransformGizmoPlugin` (translate, rotate, scale; world or local
//!   axes; snapping; a constant size on screen). It is part of the engine, so it follows Bevy's
//!   API and needs no dependency; `transform-gizmo-bevy` 0.11 would need rustc 1.96. Its systems
//!   do not run while the pointer is over a panel, unless a drag is already under way.
//! * **Collision while dragging** ([`drag`]): the gizmo proposes a pose every frame; the editor
//!   sweeps the piece there through the room (`editor::placement`), so it cannot pass through a
//!   wall, the floor, the ceiling or another piece, and on release it drops onto the floor or the
//!   piece under it. `B` snaps its back to the nearest wall.
//! * **Views** ([`views`]): from the panorama's centre (what the photo shows, head-look), a
//!   free orbit, orthographic top, front and side views with the layout, a grid and dimensions in
//!   metres, a split of top and perspective side by side, and a first-person walk at eye height
//!   that collides with walls and furniture.
//! * **Lights** (`lights`): markers picked by a click, moved and turned by the gizmo, edited in
//!   the lights panel, added, deleted, switched off and fitted again, each one edit of the
//!   document's lights; the file takes its own copy of the lights it opened with at the first.
//! * **Groups** (`groups`): pieces saved as a `scene::group` file posed from the wall behind
//!   them, placed against a wall of another room and slid to where they are clear.
//! * **Pipeline** (`pipeline`): the stages of opening as they finish, the signals as thumbnails,
//!   and the first stage run again (the photograph inferred, or the bundle read, again) after it
//!   changed on disk: the room is rebuilt, the user's lights, furniture and layout edits stay.
//! * **Removal** (`paint`): the scene's mask file, or a mask drawn over the photograph (brush,
//!   box, a click's object), saved beside the scene and applied as one edit; the room is
//!   emptied again with it off the frame.
//! * **Export 360° stereo** ([`export`]): the scene as it stands as an omnidirectional stereo
//!   panorama for headsets, rendered by a `vispi render` process of its own with a progress bar.
//! * **Autosave and recovery** ([`autosave`]): unsaved work written every minute of changes on a
//!   thread of its own, offered back after a crash; closing with unsaved changes asks.
//! * **Redraw on demand and quality** ([`redraw`], [`quality`]): the window sleeps until input
//!   or work it waits on; the view drops its costliest terms while it moves (View menu).
//! * **Panels** ([`ui`], egui): file, pipeline, asset browser, outliner, inspector (exact fields
//!   in metres and degrees, material overrides), lights, views, history.
//! * **Shortcuts**: Ctrl+Z, Ctrl+Shift+Z (and Ctrl+Y), Ctrl+S, Ctrl+Shift+S, Ctrl+Q, Delete, Ctrl+D, F,
//!   G/R/S or W/E/R for the gizmo modes, L for local/world axes, B back to wall, Esc.
//!
//! | | |
//! |---|---|
//! | schedule | `Update`; the drag constraint in `PostUpdate` after the gizmo |
//! | sets | [`ui::EditorUiSystems::Panels`] → [`ui::EditorUiSystems::Windows`] in `EguiPrimaryContextPass`; [`EditorSystems::Handles`] → [`EditorSystems::Input`] → [`EditorSystems::Apply`] → [`EditorSystems::Features`] → [`EditorSystems::Sync`]; [`EditorSystems::Drag`] → [`EditorSystems::Dragged`] in `PostUpdate` |
//! | reads | `SceneReady` / `SceneFailed`, `SignalsReady`, `InferenceDone` / `InferenceFailed`, `BundleFailed`, `RoomBuilt`, `LightsFitted`, `CurrentScene`, `RoomCollision`, `RoomLayout`, `FurnitureBounds`, `FurnitureFailed`, `TransformGizmoState`, `WindowCloseRequested`, keyboard and mouse |
//! | writes | [`EditorDocument`], [`Selection`], `CurrentScene`, `SgAmbient`, piece and light entities and their `Transform`s, `TransformGizmoFocus`, `OpenScene`; [`EditorCommand`], `FitLights`, `OpenBundle`, `RunInference` and `AppExit` messages; the recovery file (a thread of its own); a 360° stereo export (a `vispi render` process of its own) |

use std::path::PathBuf;

use bevy::prelude::*;
use editor::Document;
use lighting::LightsFile;

pub mod app;
pub mod autosave;
pub mod basics;
mod commands;
pub mod drag;
pub mod export;
mod groups;
pub mod layout;
mod lights;
mod paint;
mod pipeline;
pub mod quality;
pub mod redraw;
mod shortcuts;
pub mod ui;
pub mod views;

pub use app::{EditOptions, run};

/// The editor's systems and resources (the other VISPI plugins and egui are added by
/// [`app::editor_app`]).
#[derive(Debug, Default)]
pub struct EditorPlugin;

/// The editor's systems, for others to order against.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum EditorSystems {
    /// Handles in the view (the layout's corners and walls) take a press before it selects.
    Handles,
    /// Keyboard shortcuts and clicks in the view become commands.
    Input,
    /// Commands become edits of the document: the scene and its pieces.
    Apply,
    /// The features' own commands (lights, groups), once the document has taken its.
    Features,
    /// The world follows the document.
    Sync,
    /// The gizmo's proposed pose is clamped by collision (`PostUpdate`).
    Drag,
    /// What follows a dragged pose, once it is clamped (`PostUpdate`).
    Dragged,
}

/// The scene being edited; `None` while the first scene is still opening.
#[derive(Resource, Debug, Default)]
pub struct EditorDocument {
    pub doc: Option<Document>,
    /// Bumped by every change of the document; the world is in sync with `synced`.
    revision: u64,
    synced: u64,
    /// Pieces just placed or duplicated, to be set down once their sizes are known.
    settle: Vec<usize>,
    /// Pieces placed as a group slide together along their wall (the first direction) or out
    /// of it (the second) to where they are clear, keeping their arrangement, before they are
    /// set down.
    settle_slide: Option<(Vec3, Vec3)>,
    /// Another scene is opening: the world is not the document's until it is adopted.
    opening: bool,
}

/// A file or folder that ships with VISPI (`assets/furniture`, `scenes/demo.ron`), wherever the
/// editor is started from: in the working folder when it is there, else beside the executable,
/// else in the source tree the executable was built from (as the shipped model is found).
pub fn shipped(relative: &str) -> std::path::PathBuf {
    let beside_exe = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(|dir| dir.join(relative)));
    let source_tree = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(relative);
    [Some(relative.into()), beside_exe, Some(source_tree)]
        .into_iter()
        .flatten()
        .find(|p: &std::path::PathBuf| p.exists())
        .map_or_else(|| relative.into(), |p| p.canonicalize().unwrap_or(p))
}

impl EditorDocument {
    /// Applies `change` as one undoable edit; marks the world for sync when it changed anything.
    pub fn edit(&mut self, label: &str, change: impl FnOnce(&mut scene::SceneFile)) -> bool {
        let changed = self.doc.as_mut().is_some_and(|d| d.edit(label, change));
        if changed {
            self.revision += 1;
        }
        changed
    }

    /// Applies `command` through [`Document::apply`] and marks the world for sync (always: a
    /// drag that ended where it began changes nothing, but the world must return); new pieces
    /// are set down once their size is known.
    pub fn apply(
        &mut self,
        command: editor::Command,
    ) -> Result<editor::Applied, editor::CommandError> {
        let Some(doc) = self.doc.as_mut() else {
            return Ok(editor::Applied::Unchanged);
        };
        let applied = doc.apply(command);
        self.revision += 1;
        if let Ok(editor::Applied::AddedPieces(new)) = &applied {
            self.settle.clone_from(new);
        }
        applied
    }

    /// Marks the world for sync (after undo, redo, open).
    fn touch(&mut self) {
        self.revision += 1;
    }

    /// The scene's lights: the file's own, else those it opened with.
    pub fn lights(&self) -> Option<&LightsFile> {
        self.doc.as_ref()?.lights()
    }
}

/// What can be selected, by its index in the scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selected {
    Piece(usize),
    Light(usize),
}

/// What is selected.
#[derive(Resource, Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Selection(pub Option<Selected>);

impl Selection {
    /// The selected piece's index.
    pub fn piece(&self) -> Option<usize> {
        match self.0 {
            Some(Selected::Piece(i)) => Some(i),
            _ => None,
        }
    }

    /// The selected light's index.
    pub fn light(&self) -> Option<usize> {
        match self.0 {
            Some(Selected::Light(i)) => Some(i),
            _ => None,
        }
    }
}

/// Pieces selected along with [`Selection`]'s piece (Ctrl+click in the view or the outliner):
/// Delete and Ctrl+D act on all of them, the group dialog starts with them ticked, and they
/// follow a gizmo drag of the selected piece. Emptied by any other selection, and by undo, redo
/// and opening (the furniture list may have changed under it).
#[derive(Resource, Debug, Default, Clone, PartialEq, Eq)]
pub struct AlsoSelected(pub std::collections::BTreeSet<usize>);

impl AlsoSelected {
    /// Every selected piece: the selection's and these, in order.
    pub fn pieces(&self, selection: &Selection) -> Vec<usize> {
        let mut all: std::collections::BTreeSet<usize> = self.0.clone();
        all.extend(selection.piece());
        all.into_iter().collect()
    }
}

/// How the editor snaps and constrains.
#[derive(Resource, Debug, Clone, PartialEq)]
pub struct EditorSettings {
    /// Grid step for translation, m; `None`: free.
    pub grid_m: Option<f32>,
    /// Angle step for rotation, degrees; `None`: free.
    pub angle_deg: Option<f32>,
    /// Scale step; `None`: free.
    pub scale_step: Option<f32>,
    /// Whether drags collide with the room and other pieces.
    pub collide: bool,
    /// Whether a released piece drops onto the floor or the piece under it.
    pub drop: bool,
    /// Back-to-wall snapping reaches walls this far away, m.
    pub wall_snap_m: f32,
}

impl Default for EditorSettings {
    fn default() -> Self {
        EditorSettings {
            grid_m: None,
            angle_deg: Some(15.0),
            scale_step: None,
            collide: true,
            drop: true,
            wall_snap_m: 1.0,
        }
    }
}

/// What the user asked for. Every change of the scene goes through one of these.
#[derive(Message, Debug, Clone, PartialEq)]
#[allow(
    clippy::large_enum_variant,
    reason = "a few commands a frame at most: a box would only add an allocation to each edit"
)]
pub enum EditorCommand {
    Undo,
    Redo,
    Save,
    SaveAs(PathBuf),
    /// Open another scene file, panorama or bundle (asking first when the work is unsaved).
    Open(PathBuf),
    /// Close the editor (asking first when the work is unsaved).
    Quit,
    /// Take the work autosaved before a crash (one edit), or throw it away.
    Recover {
        accept: bool,
    },
    /// Autosave after this many seconds of changes (0: off), remembered for the next session.
    SetAutosave(u32),
    Select(Option<Selected>),
    /// Add piece `index` to the selection, or take it out ([`AlsoSelected`]).
    SelectAlso(usize),
    /// Delete the selected pieces or light.
    Delete,
    /// Duplicate the selected pieces, each beside itself.
    Duplicate,
    /// Add a piece of `asset` standing at `at_m` (on the floor, facing the camera), or in front
    /// of the camera when `None`.
    Place {
        asset: PathBuf,
        at_m: Option<Vec3>,
    },
    /// Turn the selected piece's back to the nearest wall.
    SnapToWall,
    /// Add a light under the ceiling above the camera.
    AddLight,
    /// Run the first stage again: infer the photograph again, or read the bundle again from disk;
    /// the room is rebuilt from the new signals, and the lights and furniture stay.
    RunAgain,
    /// Fit the lights to the photograph again, with at most this many lights; one edit.
    RefitLights {
        max_lights: usize,
    },
    /// Save these pieces as a furniture group file, anchored on the wall behind them.
    SaveGroup {
        pieces: Vec<usize>,
        path: PathBuf,
    },
    /// Place the group file at `path` against wall `wall` (at its middle), or where the camera
    /// looks at a wall when `None`; one edit.
    PlaceGroup {
        path: PathBuf,
        wall: Option<usize>,
    },
    /// An edit that needs nothing of the world: applied as it is by `Document::apply` (a pose
    /// the gizmo or a field set, a rename, a material, a light's fields, the layout, the room's
    /// geometry, the mask). `merge`, where a command has it: a run of edits with the same label,
    /// each within `editor::command::MERGE_WINDOW` of the one before (a colour picked by
    /// dragging, a handle's drag), is one undo entry.
    Edit(editor::Command),
}

/// What the editor told the user, the newest last (the status bar shows it).
#[derive(Resource, Debug, Default)]
pub struct EditorLog {
    pub lines: Vec<String>,
}

impl EditorLog {
    /// Shows `line` in the status bar; it also goes to stderr, for a terminal and for scripts
    /// that wait on it.
    pub fn say(&mut self, line: impl Into<String>) {
        let line = line.into();
        eprintln!("{line}");
        self.lines.push(line);
        if self.lines.len() > 200 {
            self.lines.remove(0);
        }
    }

    pub fn last(&self) -> &str {
        self.lines.last().map(String::as_str).unwrap_or("")
    }
}

impl Plugin for EditorPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<EditorCommand>()
            .init_resource::<EditorDocument>()
            .init_resource::<Selection>()
            .init_resource::<AlsoSelected>()
            .init_resource::<EditorSettings>()
            .init_resource::<EditorLog>()
            .configure_sets(
                Update,
                (
                    EditorSystems::Handles,
                    EditorSystems::Input,
                    EditorSystems::Apply,
                    EditorSystems::Features,
                    EditorSystems::Sync,
                )
                    .chain()
                    .after(scene_bevy::SceneSystems::Follow),
            )
            .add_plugins((
                commands::plugin,
                autosave::plugin,
                shortcuts::plugin,
                drag::plugin,
                lights::plugin,
                groups::plugin,
                layout::plugin,
                views::plugin,
                paint::plugin,
                export::plugin,
                pipeline::plugin,
                quality::plugin,
                redraw::plugin,
            ));
    }
}

#[cfg(test)]
mod tests;

//! Adaptive quality: the 3D view without its costliest terms while it moves, every term at rest.
//!
//! On a software rasteriser the shadows are most of a frame and the furniture's specular a tenth
//! of it (`plugins/sg_material/README.md`, "Frame time"): 935 ms a frame with 50 pieces at
//! 1280×720 on this project's 2-core machine, 170 ms without them. The View menu picks the
//! quality (`editor::prefs::Quality`, remembered between sessions in `editor.ron`): **Full**
//! always draws every term, **Fast** never draws shadows or specular, and **Adaptive** (the
//! default) leaves them out while a camera, a piece or a light moves, and draws them again
//! [`REST`] after the last movement. Until it has, it asks for frames (the window would
//! otherwise sleep with the view still coarse).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use bevy::prelude::*;
use bevy::window::RequestRedraw;
use editor::prefs::{Prefs, Quality};
use scene_bevy::{SceneLight, ScenePiece};
use sg_material::SgQuality;

use crate::{EditorLog, EditorSystems};

pub(crate) fn plugin(app: &mut App) {
    app.init_resource::<ViewQuality>()
        .add_systems(Update, (remember, adapt).chain().after(EditorSystems::Sync));
}

/// How long the view rests before it draws every term again.
pub const REST: Duration = Duration::from_millis(400);

/// The quality picked in the View menu, and where it is remembered (`None`: not remembered,
/// as in tests).
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct ViewQuality {
    pub choice: Quality,
    pub remember_at: Option<PathBuf>,
}

impl ViewQuality {
    /// The quality remembered at `path` (the defaults when there is none), remembered there.
    pub fn remembered(path: Option<PathBuf>) -> ViewQuality {
        let prefs = path.as_deref().map(editor::prefs::read).unwrap_or_default();
        ViewQuality {
            choice: prefs.quality,
            remember_at: path,
        }
    }
}

/// Writes the choice to the preferences when it changes.
fn remember(quality: Res<ViewQuality>, mut log: ResMut<EditorLog>) {
    if !quality.is_changed() || quality.is_added() {
        return;
    }
    if let Some(path) = &quality.remember_at {
        let prefs = Prefs {
            quality: quality.choice,
            ..editor::prefs::read(path)
        };
        if let Err(err) = editor::prefs::write(path, &prefs) {
            log.say(format!(
                "the quality was not remembered ({}): {err}",
                path.display()
            ));
        }
    }
}

/// What can move: a camera, a piece or a light.
type Movable = Or<(With<Camera3d>, With<ScenePiece>, With<SceneLight>)>;

fn adapt(
    choice: Res<ViewQuality>,
    quality: Option<ResMut<SgQuality>>,
    movable: Query<(Entity, &Transform), Movable>,
    mut last_poses: Local<bevy::platform::collections::HashMap<Entity, Transform>>,
    mut last_move: Local<Option<Instant>>,
    mut redraw: MessageWriter<RequestRedraw>,
) {
    let Some(mut quality) = quality else {
        return;
    };
    let now = Instant::now();
    // By value, not by change detection: some systems write a camera's pose every frame
    // unchanged (the transform gizmo's while a piece is selected).
    let mut moved = false;
    for (entity, pose) in &movable {
        moved |= last_poses.insert(entity, *pose) != Some(*pose);
    }
    last_poses.retain(|&entity, _| movable.contains(entity));
    if moved {
        *last_move = Some(now);
    }
    let resting = last_move.is_none_or(|t| now.duration_since(t) >= REST);
    let wanted = match choice.choice {
        Quality::Full => SgQuality::FULL,
        Quality::Fast => SgQuality::FAST,
        Quality::Adaptive if resting => SgQuality::FULL,
        Quality::Adaptive => SgQuality::FAST,
    };
    quality.set_if_neq(wanted);
    if choice.choice == Quality::Adaptive && !resting {
        redraw.write(RequestRedraw);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn app(choice: Quality) -> App {
        let mut app = App::new();
        app.add_message::<RequestRedraw>()
            .init_resource::<EditorLog>()
            .init_resource::<SgQuality>()
            .insert_resource(ViewQuality {
                choice,
                remember_at: None,
            })
            .add_systems(Update, (remember, adapt).chain());
        app
    }

    /// Adaptive: fast while a piece moves, full again after the rest, asking for frames until
    /// then; Full and Fast whatever moves.
    #[test]
    fn adaptive_quality_is_fast_while_moving_and_full_at_rest() {
        let mut app = app(Quality::Adaptive);
        app.update();
        assert_eq!(*app.world().resource::<SgQuality>(), SgQuality::FULL);
        let piece = app
            .world_mut()
            .spawn((ScenePiece { index: 0 }, Transform::default()))
            .id();
        app.update();
        assert_eq!(*app.world().resource::<SgQuality>(), SgQuality::FAST);
        let redraws = app.world().resource::<Messages<RequestRedraw>>();
        assert!(redraws.iter_current_update_messages().count() > 0);
        std::thread::sleep(REST + Duration::from_millis(50));
        app.update();
        assert_eq!(*app.world().resource::<SgQuality>(), SgQuality::FULL);
        for (choice, expected) in [
            (Quality::Full, SgQuality::FULL),
            (Quality::Fast, SgQuality::FAST),
        ] {
            app.world_mut().resource_mut::<ViewQuality>().choice = choice;
            app.world_mut()
                .get_mut::<Transform>(piece)
                .unwrap()
                .translation
                .x += 1.0;
            app.update();
            assert_eq!(*app.world().resource::<SgQuality>(), expected, "{choice:?}");
        }
    }

    /// A change of the choice is written where it is remembered, and read back.
    #[test]
    fn the_choice_is_remembered() {
        let dir = std::env::temp_dir().join(format!("vispi-quality-{}", std::process::id()));
        let path = dir.join("editor.ron");
        let mut app = app(Quality::Adaptive);
        app.world_mut().resource_mut::<ViewQuality>().remember_at = Some(path.clone());
        app.update();
        app.world_mut().resource_mut::<ViewQuality>().choice = Quality::Fast;
        app.update();
        assert_eq!(ViewQuality::remembered(Some(path)).choice, Quality::Fast);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

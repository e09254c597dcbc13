//! The walkthrough in a headset, through OpenXR with bevy_mod_openxr (the `openxr` feature).
//!
//! [`run`] checks first what a user can fix, each with its own message: the scene reads, an
//! OpenXR runtime is active (found by the loader's rules, [`xr::runtime`]), the OpenXR loader
//! library loads. Then it starts Bevy with bevy_mod_openxr's plugins (stereo views rendered into
//! the runtime's swapchain, the primary reference space the stage), every VISPI plugin (the
//! room, its SG material and lights, the furniture) and [`crate::XrWalkPlugin`], and opens the
//! scene. A runtime that is installed but cannot give a session (no headset, its service not
//! running) is reported before the scene opens.
//!
//! The controllers, by interaction profile (OpenXR 1.0, *Interaction Profiles*): the right
//! hand's aim pose throws the teleport arc while its trigger (select, on the simple controller)
//! is held, and letting go teleports; the right thumbstick (trackpad on Vive wands) snaps the
//! view 45° left or right; the left one walks, with collision.

use std::f32::consts::FRAC_PI_4;
use std::path::{Path, PathBuf};

use bevy::prelude::*;
use bevy::render::pipelined_rendering::PipelinedRenderingPlugin;
use bevy_mod_openxr::action_binding::{OxrSendActionBindings, OxrSuggestActionBinding};
use bevy_mod_openxr::action_set_attaching::OxrAttachActionSet;
use bevy_mod_openxr::action_set_syncing::{OxrActionSetSyncSet, OxrSyncActionSet};
use bevy_mod_openxr::resources::OxrInstance;
use bevy_mod_openxr::session::OxrSession;
use bevy_mod_openxr::{add_xr_plugins, openxr_session_running};
use bevy_mod_xr::camera::XrCamera;
use bevy_mod_xr::session::{XrSessionCreated, XrState, XrTrackingRoot, session_available};
use scene_bevy::{OpenScene, SceneFailed};
use xr::runtime::{Env, Runtime, RuntimeError};
use xr::teleport::Landing;

use crate::{AimHand, Eye, StageRoot, TeleportArc, WalkInput, XrWalkSystems};

/// Why the walkthrough did not start.
#[derive(Debug, thiserror::Error)]
pub enum XrRunError {
    #[error(transparent)]
    Scene(scene::SceneError),
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    #[error(
        "the OpenXR loader (libopenxr_loader.so) could not be loaded: {0}. Debian and Ubuntu \
         ship it in libopenxr-loader1, with the name the loader is opened by in libopenxr-dev \
         (apt install libopenxr-dev)"
    )]
    Loader(String),
    #[error(
        "the OpenXR runtime {runtime} ({manifest}) is active but gave no session: is the \
         headset connected and the runtime's service running? (OpenXR's own answer is in the \
         log above)"
    )]
    NoSession { runtime: String, manifest: PathBuf },
    #[error("the walkthrough stopped with an error (see the log above)")]
    Stopped,
}

/// What must be there before a session can start: the active runtime and the loader.
pub fn check() -> Result<Runtime, XrRunError> {
    let runtime = xr::runtime::active(&Env::from_process())?;
    load_loader()?;
    Ok(runtime)
}

#[allow(
    unsafe_code,
    reason = "loading the OpenXR loader is unsafe in the openxr crate"
)]
fn load_loader() -> Result<(), XrRunError> {
    // SAFETY: this loads the OpenXR loader the session itself loads next (bevy_mod_openxr's
    // init makes the same call); nothing of it is used before it is dropped.
    let entry = unsafe { openxr::Entry::load() };
    entry
        .map(drop)
        .map_err(|e| XrRunError::Loader(e.to_string()))
}

/// Walks through the scene at `scene` in the headset until the session ends.
pub fn run(scene: &Path) -> Result<(), XrRunError> {
    scene::Scene::load(scene).map_err(XrRunError::Scene)?;
    let runtime = check()?;
    let mut app = App::new();
    // Without pipelined rendering the eyes' poses are read just before their frame is drawn.
    app.add_plugins(add_xr_plugins(
        DefaultPlugins.build().disable::<PipelinedRenderingPlugin>(),
    ));
    if matches!(
        app.world().get_resource::<XrState>(),
        None | Some(XrState::Unavailable)
    ) {
        return Err(XrRunError::NoSession {
            runtime: runtime
                .name
                .unwrap_or_else(|| runtime.library.display().to_string()),
            manifest: runtime.manifest,
        });
    }
    let scene = scene.to_path_buf();
    app.add_plugins((render::VispiPlugins, crate::XrWalkPlugin))
        .add_systems(Startup, move |mut open: MessageWriter<OpenScene>| {
            open.write(OpenScene::file(scene.clone()));
        })
        .add_systems(Startup, create_controls.run_if(session_available))
        .add_systems(OxrSendActionBindings, suggest_bindings)
        .add_systems(XrSessionCreated, (attach_controls, spawn_aim_hand))
        .add_systems(
            PreUpdate,
            sync_controls
                .before(OxrActionSetSyncSet)
                .run_if(openxr_session_running),
        )
        .add_systems(
            Update,
            (
                (tag_tracked, read_controls.run_if(openxr_session_running))
                    .before(XrWalkSystems::Move),
                draw_arc.after(XrWalkSystems::Move),
                stop_on_scene_failure,
            ),
        );
    if app.run().is_success() {
        Ok(())
    } else {
        Err(XrRunError::Stopped)
    }
}

/// The walkthrough's actions.
#[derive(Resource)]
struct Controls {
    set: openxr::ActionSet,
    aim: openxr::Action<openxr::Posef>,
    teleport: openxr::Action<bool>,
    walk: openxr::Action<openxr::Vector2f>,
    turn: openxr::Action<openxr::Vector2f>,
    /// Whether the turn stick was pushed past [`TURN_PUSH`] and not yet let back.
    turning: bool,
}

/// How far the turn stick is pushed for a snap turn, and let back for the next one.
const TURN_PUSH: f32 = 0.7;
const TURN_RELEASE: f32 = 0.3;

fn create_controls(instance: Res<OxrInstance>, mut commands: Commands) {
    let created = (|| -> openxr::Result<Controls> {
        let set = instance.create_action_set("walkthrough", "Walkthrough", 0)?;
        Ok(Controls {
            aim: set.create_action("aim", "Teleport aim", &[])?,
            teleport: set.create_action("teleport", "Teleport", &[])?,
            walk: set.create_action("walk", "Walk", &[])?,
            turn: set.create_action("turn", "Snap turn", &[])?,
            set,
            turning: false,
        })
    })();
    match created {
        Ok(controls) => commands.insert_resource(controls),
        Err(e) => error!(
            "the controllers' actions could not be made ({e}): only walking for real moves you"
        ),
    }
}

/// One interaction profile's bindings: the teleport button, and the walk and turn sticks where
/// it has them.
struct Profile {
    path: &'static str,
    trigger: &'static str,
    sticks: Option<(&'static str, &'static str)>,
}

const PROFILES: [Profile; 4] = [
    Profile {
        path: "/interaction_profiles/khr/simple_controller",
        trigger: "/user/hand/right/input/select/click",
        sticks: None,
    },
    Profile {
        path: "/interaction_profiles/oculus/touch_controller",
        trigger: "/user/hand/right/input/trigger/value",
        sticks: Some((
            "/user/hand/left/input/thumbstick",
            "/user/hand/right/input/thumbstick",
        )),
    },
    Profile {
        path: "/interaction_profiles/valve/index_controller",
        trigger: "/user/hand/right/input/trigger/click",
        sticks: Some((
            "/user/hand/left/input/thumbstick",
            "/user/hand/right/input/thumbstick",
        )),
    },
    Profile {
        path: "/interaction_profiles/htc/vive_controller",
        trigger: "/user/hand/right/input/trigger/click",
        sticks: Some((
            "/user/hand/left/input/trackpad",
            "/user/hand/right/input/trackpad",
        )),
    },
];

fn suggest_bindings(
    controls: Option<Res<Controls>>,
    mut out: MessageWriter<OxrSuggestActionBinding>,
) {
    let Some(c) = controls else {
        return;
    };
    const RIGHT_AIM: &str = "/user/hand/right/input/aim/pose";
    for Profile {
        path: profile,
        trigger,
        sticks,
    } in PROFILES
    {
        let mut bind = |action: openxr::sys::Action, path: &'static str| {
            out.write(OxrSuggestActionBinding {
                action,
                interaction_profile: profile.into(),
                bindings: vec![path.into()],
            });
        };
        bind(c.aim.as_raw(), RIGHT_AIM);
        bind(c.teleport.as_raw(), trigger);
        if let Some((walk, turn)) = sticks {
            bind(c.walk.as_raw(), walk);
            bind(c.turn.as_raw(), turn);
        }
    }
}

fn attach_controls(controls: Option<Res<Controls>>, mut attach: MessageWriter<OxrAttachActionSet>) {
    if let Some(c) = controls {
        attach.write(OxrAttachActionSet(c.set.clone()));
    }
}

fn sync_controls(controls: Option<Res<Controls>>, mut sync: MessageWriter<OxrSyncActionSet>) {
    if let Some(c) = controls {
        sync.write(OxrSyncActionSet(c.set.clone()));
    }
}

/// The right hand's aim pose as an entity under the stage, tracked by bevy_mod_openxr.
fn spawn_aim_hand(
    controls: Option<Res<Controls>>,
    session: Res<OxrSession>,
    mut commands: Commands,
) {
    let Some(c) = controls else {
        return;
    };
    match session.create_action_space(&c.aim, openxr::Path::NULL, Isometry3d::IDENTITY) {
        Ok(space) => {
            commands.spawn((space, AimHand));
        }
        Err(e) => error!("the controller's aim could not be tracked ({e}): no teleport"),
    }
}

/// Marks bevy_mod_openxr's tracking root and eye cameras as this crate's.
fn tag_tracked(
    roots: Query<Entity, (With<XrTrackingRoot>, Without<StageRoot>)>,
    eyes: Query<Entity, (With<XrCamera>, Without<Eye>)>,
    mut commands: Commands,
) {
    for root in &roots {
        commands.entity(root).insert(StageRoot);
    }
    for eye in &eyes {
        commands.entity(eye).insert(Eye);
    }
}

/// The actions' states as this frame's [`WalkInput`]s.
fn read_controls(
    session: Res<OxrSession>,
    controls: Option<ResMut<Controls>>,
    mut out: MessageWriter<WalkInput>,
) {
    let Some(mut c) = controls else {
        return;
    };
    let session: &openxr::Session<openxr::AnyGraphics> = &session;
    if let Ok(s) = c.walk.state(session, openxr::Path::NULL)
        && s.is_active
    {
        out.write(WalkInput::Move(Vec2::new(
            s.current_state.x,
            s.current_state.y,
        )));
    }
    if let Ok(s) = c.turn.state(session, openxr::Path::NULL)
        && s.is_active
    {
        let x = s.current_state.x;
        if !c.turning && x.abs() > TURN_PUSH {
            // Right (+x) turns the view clockwise seen from above.
            out.write(WalkInput::Turn(-x.signum() * FRAC_PI_4));
            c.turning = true;
        } else if c.turning && x.abs() < TURN_RELEASE {
            c.turning = false;
        }
    }
    if let Ok(s) = c.teleport.state(session, openxr::Path::NULL)
        && s.is_active
    {
        if s.current_state {
            out.write(WalkInput::Aim);
        } else if s.changed_since_last_sync {
            out.write(WalkInput::Release);
        }
    }
}

/// The teleport arc, green where it lands on the floor (with the landing's ring), red where it
/// is stopped.
fn draw_arc(arc: Res<TeleportArc>, mut gizmos: Gizmos) {
    let Some(aim) = &arc.0 else {
        return;
    };
    let colour = match aim.landing {
        Landing::Floor(_) => Color::srgb(0.2, 0.9, 0.4),
        _ => Color::srgb(0.95, 0.25, 0.2),
    };
    gizmos.linestrip(aim.points.iter().copied(), colour);
    if let Landing::Floor(at) = aim.landing {
        let flat = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        gizmos.circle(Isometry3d::new(at + Vec3::Y * 0.01, flat), 0.25, colour);
    }
}

/// A scene that does not open ends the walkthrough, said in the log.
fn stop_on_scene_failure(mut failed: MessageReader<SceneFailed>, mut exit: MessageWriter<AppExit>) {
    for f in failed.read() {
        error!("{}: {}", f.path.display(), f.error);
        exit.write(AppExit::from_code(2));
    }
}

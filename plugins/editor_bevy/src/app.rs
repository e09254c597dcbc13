//! The editor as an application: a window, every VISPI plugin, the panels, and the scripted
//! screenshot mode (`--screenshot OUT.png --frames N`) for checks and documentation.

use std::path::PathBuf;

use bevy::app::AppExit;
use bevy::camera::CameraOutputMode;
use bevy::camera::visibility::RenderLayers;
use bevy::prelude::*;
use bevy::render::render_resource::BlendState;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured, save_to_disk};
use bevy::window::{ExitCondition, WindowResolution};
use bevy_egui::{EguiGlobalSettings, EguiPlugin, PrimaryEguiContext};
use scene_bevy::{SceneFailed, SceneReady};

use crate::commands::open_request;
use crate::{EditorCommand, EditorLog, EditorPlugin};

/// What `vispi edit` was asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct EditOptions {
    /// A scene file, a panorama or a signal bundle folder.
    pub path: PathBuf,
    /// Save a screenshot here after [`EditOptions::frames`] frames and exit.
    pub screenshot: Option<PathBuf>,
    /// Frames to run once the scene is open (or failed) before the screenshot.
    pub frames: u32,
    /// Window size, logical pixels.
    pub size: UVec2,
    /// The view the window opens in, and whether it is split with the top plan.
    pub view: crate::basics::ViewMode,
    pub split: bool,
    /// Whether the perspective views open for two eyes side by side.
    pub stereo: bool,
    /// Select this piece or light once the scene is open.
    pub select: Option<crate::Selected>,
    /// Place these assets, as a click in the asset browser does, once the scene is open.
    pub place: Vec<PathBuf>,
    /// Place this group file, against this wall (`None`: the wall ahead of the camera).
    pub place_group: Option<(PathBuf, Option<usize>)>,
    /// Take work autosaved before a crash without asking.
    pub recover: bool,
    /// Seconds of changes between autosaves for this session (0: off); `None`: the user's
    /// preference.
    pub autosave_s: Option<u32>,
    /// The `vispi` program, which File > Export 360° stereo runs to render in the background;
    /// `None`: no export.
    pub render_program: Option<PathBuf>,
}

/// Why the editor could not start, or a scripted run failed.
#[derive(Debug, thiserror::Error)]
pub enum EditError {
    #[error("{0}")]
    Open(String),
    #[error("{path}: expected a .png screenshot path")]
    ScreenshotPath { path: PathBuf },
    #[error("the scene could not be opened: {0}")]
    Scene(String),
    #[error(
        "no display to open the window on (neither DISPLAY nor WAYLAND_DISPLAY is set); on a \
         machine without a screen run it under xvfb-run"
    )]
    NoDisplay,
    #[error("the editor stopped with code {0}")]
    Exit(u8),
}

impl pano::Blame for EditError {
    /// Whether the user's input is at fault (exit code 2).
    fn is_bad_input(&self) -> bool {
        matches!(
            self,
            EditError::Open(_) | EditError::ScreenshotPath { .. } | EditError::Scene(_)
        )
    }
}

/// The scripted run: frames left, and whether it failed.
#[derive(Resource, Debug)]
struct Script {
    path: PathBuf,
    frames: u32,
    /// Frames counted since the scene opened (or failed); `None` before.
    counted: Option<u32>,
    taken: bool,
    /// Why the scene did not open; shared with [`run`], which outlives the app (the window's
    /// runner takes the app out of its `App` and drops it on exit).
    failure: std::sync::Arc<std::sync::Mutex<Option<String>>>,
}

/// The editor app for `options`, ready to run.
pub fn editor_app(options: &EditOptions) -> Result<App, EditError> {
    let request = open_request(&options.path).map_err(EditError::Open)?;
    if let Some(path) = &options.screenshot
        && !path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        return Err(EditError::ScreenshotPath { path: path.clone() });
    }
    // winit cannot open a window without one (and panics trying).
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        return Err(EditError::NoDisplay);
    }
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title: "VISPI".into(),
            resolution: WindowResolution::new(options.size.x, options.size.y),
            ..default()
        }),
        exit_condition: ExitCondition::OnPrimaryClosed,
        // The close button asks first when the work is unsaved (`autosave`).
        close_when_requested: false,
        ..default()
    }))
    .add_plugins(EguiPlugin::default())
    .add_plugins(render::VispiPlugins)
    .add_plugins((
        bevy::gizmos::transform_gizmo::TransformGizmoPlugin,
        bevy::picking::mesh_picking::MeshPickingPlugin,
        EditorPlugin,
        crate::ui::EditorUiPlugin,
    ));
    // The panels get a camera of their own that draws nothing else: egui lays itself out in its
    // camera's viewport, and the 3D cameras' viewports are what the panels leave.
    app.world_mut()
        .resource_mut::<EguiGlobalSettings>()
        .auto_create_primary_context = false;
    app.add_systems(Startup, spawn_panel_camera);
    // A scripted screenshot counts frames, so it runs them; a window for a person sleeps until
    // something changes.
    app.insert_resource(if options.screenshot.is_some() {
        bevy::winit::WinitSettings::continuous()
    } else {
        crate::redraw::on_demand()
    });
    // A scripted screenshot shows the scene as it looks at rest, whenever its last frame comes
    // (adaptive quality would draw it coarse within 0.4 s of a piece settling), and neither
    // reads nor writes the user's preferences.
    app.insert_resource(if options.screenshot.is_some() {
        crate::quality::ViewQuality {
            choice: editor::prefs::Quality::Full,
            remember_at: None,
        }
    } else {
        crate::quality::ViewQuality::remembered(editor::prefs::default_path())
    });
    // A scripted run leaves nothing behind: it autosaves nothing (it still shows what a recovery
    // file offers, for the documentation's screenshot).
    let prefs = editor::prefs::default_path().filter(|_| options.screenshot.is_none());
    let every_s = match (options.screenshot.is_some(), options.autosave_s) {
        (true, _) => 0,
        (false, Some(s)) => s,
        (false, None) => prefs
            .as_deref()
            .map_or(editor::recovery::DEFAULT_EVERY_S, |p| {
                editor::prefs::read(p).autosave_s
            }),
    };
    app.insert_resource(crate::autosave::Autosaving::new(
        every_s,
        prefs.filter(|_| options.autosave_s.is_none()),
        options.recover,
    ));
    app.insert_resource(crate::export::StereoExport::new(
        options.render_program.clone(),
    ));
    app.insert_resource(options.view)
        .insert_resource(crate::basics::SplitView(options.split))
        .insert_resource(crate::basics::StereoView(options.stereo));
    let mut script: Vec<_> = options
        .select
        .map(|s| EditorCommand::Select(Some(s)))
        .into_iter()
        .collect();
    script.extend(options.place.iter().map(|asset| EditorCommand::Place {
        asset: asset.clone(),
        at_m: None,
    }));
    script.extend(
        options
            .place_group
            .iter()
            .map(|(path, wall)| EditorCommand::PlaceGroup {
                path: path.clone(),
                wall: *wall,
            }),
    );
    if !script.is_empty() {
        app.add_systems(Update, when_open(script).after(crate::EditorSystems::Sync));
    }
    app.world_mut().write_message(request);
    if let Some(path) = &options.screenshot {
        app.insert_resource(Script {
            path: path.clone(),
            frames: options.frames,
            counted: None,
            taken: false,
            failure: default(),
        })
        .add_systems(Last, scripted_screenshot);
    }
    Ok(app)
}

fn spawn_panel_camera(mut commands: Commands) {
    commands.spawn((
        PrimaryEguiContext,
        Camera3d::default(),
        RenderLayers::none(),
        Msaa::Off,
        Camera {
            order: 10,
            output_mode: CameraOutputMode::Write {
                blend_state: Some(BlendState::ALPHA_BLENDING),
                clear_color: ClearColorConfig::None,
            },
            clear_color: ClearColorConfig::Custom(Color::NONE),
            ..default()
        },
    ));
}

/// A system that writes `script` once, when the document is there.
fn when_open(
    script: Vec<EditorCommand>,
) -> impl FnMut(Res<crate::EditorDocument>, MessageWriter<EditorCommand>, Local<bool>) {
    move |document, mut commands, mut done| {
        if !*done && document.doc.is_some() {
            commands.write_batch(script.iter().cloned());
            *done = true;
        }
    }
}

/// Opens the window and runs until it is closed (or the scripted screenshot is saved).
pub fn run(options: &EditOptions) -> Result<(), EditError> {
    let mut app = editor_app(options)?;
    let failure = app
        .world()
        .get_resource::<Script>()
        .map(|s| s.failure.clone());
    let exit = app.run();
    let failure = failure.and_then(|f| f.lock().ok().and_then(|mut f| f.take()));
    if let Some(reason) = failure {
        return Err(EditError::Scene(reason));
    }
    match exit {
        AppExit::Success => Ok(()),
        AppExit::Error(code) => Err(EditError::Exit(code.get())),
    }
}

fn scripted_screenshot(
    mut commands: Commands,
    mut script: ResMut<Script>,
    mut ready: MessageReader<SceneReady>,
    mut failed: MessageReader<SceneFailed>,
    mut log: ResMut<EditorLog>,
) {
    if ready.read().count() > 0 && script.counted.is_none() {
        script.counted = Some(0);
    }
    if let Some(f) = failed.read().last() {
        if let Ok(mut failure) = script.failure.lock() {
            *failure = Some(f.error.to_string());
        }
        script.counted.get_or_insert(0);
    }
    let Some(counted) = script.counted.as_mut() else {
        return;
    };
    *counted += 1;
    if *counted < script.frames || script.taken {
        return;
    }
    script.taken = true;
    let path = script.path.clone();
    log.say(format!("screenshot {}", path.display()));
    commands
        .spawn(Screenshot::primary_window())
        .observe(save_to_disk(path))
        // After the file is written (observers run in the order they were added).
        .observe(
            |_: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>| {
                exit.write(AppExit::Success);
            },
        );
}

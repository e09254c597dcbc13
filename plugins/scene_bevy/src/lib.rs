//! # scene_bevy: a scene file opened into the world
//!
//! [`ScenePlugin`] opens a `scene` file into entities and keeps what it opened as the
//! [`CurrentScene`] resource. On an [`OpenScene`] message it reads the file (a bad file gives
//! [`SceneFailed`] and changes nothing), removes the previous scene's lights and furniture, and
//! asks the other plugins for the rest, by their messages and components:
//!
//! * the source ([`SignalSource`]): a signal bundle folder is opened (`OpenBundle`), a
//!   photograph is inferred (`RunInference`); either ends in `SignalsReady`, and the room plugin
//!   builds the room from it, scaled to the scene's camera height when the scene sets one;
//! * the lights: the scene's own, else the bundle's `lights.ron`, else a fit (`FitLights`) once
//!   the signals are there;
//! * the furniture: one entity a piece, with its transform and a `FurnitureAsset` that the
//!   furniture plugin dresses, and a [`ScenePiece`] with the piece's index in the file. A piece
//!   whose file is missing stays (marked by the furniture plugin), so a save keeps it.
//!
//! When the room is built, the lights are there and every piece is dressed or marked missing,
//! [`SceneReady`] is written; a stage that fails gives [`SceneFailed`] with its reason.
//!
//! | | |
//! |---|---|
//! | schedule | `Update` |
//! | sets | [`SceneSystems::Open`] then [`SceneSystems::Follow`] |
//! | reads | `OpenScene`, `SignalsReady`, `RoomBuilt` / `RoomFailed`, `LightsFitted`, `BundleFailed`, `InferenceFailed` messages; `FurnitureBounds` / `FurnitureMissing` |
//! | writes | `CurrentScene`, `RoomConfig`, `SgAmbient`; piece and light entities; `OpenBundle`, `RunInference`, `FitLights`, `SceneReady` / `SceneFailed` messages |

use std::path::{Path, PathBuf};
use std::sync::Arc;

use bevy::prelude::*;
use furniture_bevy::{FurnitureAsset, FurnitureBounds, FurnitureMissing};
use inference_bevy::{InferenceFailed, RunInference};
use lighting::LightsFile;
use lighting_bevy::{FitLights, FittedLight, LightsFitted, SgAmbient, SgLight};
use pano::Bundle;
use pano_bevy::{BundleEdit, BundleFailed, OpenBundle, SignalsReady};
use removal::bundle::UserMask;
use removal::{MaskMode, RemovalOptions};
use room_bevy::{RoomBuilt, RoomConfig, RoomFailed};
use scene::{Piece, Scene, SceneError, SceneFile};

/// Adds the scene's messages, resources and systems.
#[derive(Debug, Default)]
pub struct ScenePlugin;

/// The plugin's systems, for others to order against.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum SceneSystems {
    /// Reads `OpenScene` files and spawns their pieces and lights.
    Open,
    /// Follows the stages of an opening scene to `SceneReady`.
    Follow,
}

/// Open the scene file at `path`, or a scene not saved yet that will live there.
#[derive(Message, Debug, Clone)]
pub struct OpenScene {
    pub path: PathBuf,
    /// The contents of a new scene, not on disk yet; `None`: read the file at `path`.
    pub unsaved: Option<SceneFile>,
}

impl OpenScene {
    /// Open the scene file at `path`.
    pub fn file(path: impl Into<PathBuf>) -> OpenScene {
        OpenScene {
            path: path.into(),
            unsaved: None,
        }
    }
}

/// The scene is in the world: room built, lights there, every piece dressed or marked missing.
#[derive(Message, Debug, Clone)]
pub struct SceneReady {
    pub path: PathBuf,
    /// The lights it opened with: the scene's own, its bundle's or a fit's.
    pub lights: LightsFile,
}

/// Why a scene could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    #[error(transparent)]
    File(#[from] SceneError),
    #[error("the scene's source {} does not exist", .0.display())]
    NoSource(PathBuf),
    #[error("cannot read the lights {}: {reason}", path.display())]
    Lights { path: PathBuf, reason: String },
    #[error("{stage}: {reason}")]
    Stage { stage: &'static str, reason: String },
}

/// A scene could not be opened (the file), or a stage of opening it failed.
#[derive(Message, Debug, Clone)]
pub struct SceneFailed {
    pub path: PathBuf,
    pub error: Arc<OpenError>,
}

/// The scene last opened, as read from its file.
#[derive(Resource, Debug, Clone)]
pub struct CurrentScene(pub Scene);

/// Where a scene's signals come from: a bundle folder is read (and emptied again with the
/// scene's own mask, when it has one that exists), a photograph is inferred.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SignalSource {
    Bundle(PathBuf, Option<UserMask>),
    Photograph(PathBuf),
}

impl SignalSource {
    /// The source of `scene`, resolved against its folder.
    pub fn of(scene: &Scene) -> SignalSource {
        let source = scene.resolve(&scene.file.source);
        if source.is_dir() {
            let mask = scene
                .file
                .mask
                .as_ref()
                .filter(|_| !scene.mask_missing)
                .map(|m| UserMask {
                    path: scene.resolve(m),
                    mode: if scene.file.mask_replaces {
                        MaskMode::Replace
                    } else {
                        MaskMode::Add
                    },
                });
            SignalSource::Bundle(source, mask)
        } else {
            SignalSource::Photograph(source)
        }
    }

    /// Asks for the signals: the bundle plugin opens a folder, the inference plugin infers a
    /// photograph (writing no bundle); either ends in `SignalsReady`.
    pub fn request(
        &self,
        bundles: &mut MessageWriter<OpenBundle>,
        inferences: &mut MessageWriter<RunInference>,
    ) {
        match self {
            SignalSource::Bundle(dir, mask) => {
                let edit = mask.clone().map(|mask| {
                    BundleEdit(Arc::new(move |dir: &Path, bundle: &mut Bundle| {
                        let options = RemovalOptions::default();
                        removal::bundle::redo(dir, bundle, Some(&mask), &options)
                            .map(|_| ())
                            .map_err(|e| removal::bundle::as_pano_error(e, &mask.path))
                    }))
                });
                bundles.write(OpenBundle {
                    edit,
                    ..OpenBundle::all(dir)
                });
            }
            SignalSource::Photograph(panorama) => {
                inferences.write(RunInference {
                    panorama: panorama.clone(),
                    out: None,
                });
            }
        }
    }
}

/// A piece of the current scene: its index in `SceneFile::furniture`.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScenePiece {
    pub index: usize,
}

/// A light the current scene brought (its own, or its bundle's `lights.ron`): its index in the
/// lights file.
#[derive(Component, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SceneLight {
    pub index: usize,
}

/// What an opening scene still waits for.
#[derive(Resource, Debug, Default)]
struct Opening {
    path: PathBuf,
    /// The lights, once known.
    lights: Option<LightsFile>,
    room: bool,
}

impl Plugin for ScenePlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<OpenScene>()
            .add_message::<SceneReady>()
            .add_message::<SceneFailed>()
            .configure_sets(Update, (SceneSystems::Open, SceneSystems::Follow).chain())
            .add_systems(Update, open_scenes.in_set(SceneSystems::Open))
            .add_systems(
                Update,
                (light_from_signals, follow)
                    .chain()
                    .in_set(SceneSystems::Follow),
            );
    }
}

/// A piece's transform: Euler angles applied yaw first (Y, then X, then Z).
pub fn piece_transform(piece: &Piece) -> Transform {
    let [x, y, z] = piece.rotation_deg.map(f32::to_radians);
    Transform {
        translation: Vec3::from_array(piece.translation_m),
        rotation: Quat::from_euler(EulerRot::YXZ, y, x, z),
        scale: Vec3::from_array(piece.scale),
    }
}

#[allow(
    clippy::too_many_arguments,
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn open_scenes(
    mut commands: Commands,
    mut requests: MessageReader<OpenScene>,
    old: Query<Entity, Or<(With<ScenePiece>, With<SceneLight>, With<FittedLight>)>>,
    mut config: ResMut<RoomConfig>,
    mut ambient: ResMut<SgAmbient>,
    mut bundles: MessageWriter<OpenBundle>,
    mut inferences: MessageWriter<RunInference>,
    mut failed: MessageWriter<SceneFailed>,
) {
    let Some(request) = requests.read().last() else {
        return;
    };
    let fail = |failed: &mut MessageWriter<SceneFailed>, error: OpenError| {
        failed.write(SceneFailed {
            path: request.path.clone(),
            error: Arc::new(error),
        });
    };
    let loaded = match &request.unsaved {
        Some(file) => Ok(Scene::at(&request.path, file.clone())),
        None => Scene::load(&request.path),
    };
    let scene = match loaded {
        Ok(scene) => scene,
        Err(err) => return fail(&mut failed, err.into()),
    };
    if scene.source_missing {
        let source = scene.resolve(&scene.file.source);
        return fail(&mut failed, OpenError::NoSource(source));
    }
    for entity in &old {
        commands.entity(entity).despawn();
    }
    config.options.layout.camera_height_m = scene.file.camera_height_m.map(f64::from);
    config.layout = scene.file.layout.clone();
    config.options.geometry = scene.file.geometry;
    SignalSource::of(&scene).request(&mut bundles, &mut inferences);
    let mut opening = Opening {
        path: request.path.clone(),
        ..default()
    };
    if let Some(lights) = &scene.file.lights {
        spawn_lights(&mut commands, &mut ambient, lights);
        opening.lights = Some(lights.clone());
    }
    for index in 0..scene.file.furniture.len() {
        spawn_piece(&mut commands, &scene, index);
    }
    commands.insert_resource(opening);
    commands.insert_resource(CurrentScene(scene));
}

/// Spawns piece `index` of `scene` (its asset, transform, index and name); the furniture plugin
/// dresses it.
pub fn spawn_piece(commands: &mut Commands, scene: &Scene, index: usize) -> Option<Entity> {
    let piece = scene.file.furniture.get(index)?;
    let entity = commands.spawn((
        FurnitureAsset {
            path: scene.resolve(&piece.asset),
            material: piece.material.clone(),
        },
        piece_transform(piece),
        ScenePiece { index },
        Name::new(piece.display_name()),
    ));
    Some(entity.id())
}

/// Spawns the lights of `lights` (those switched off too, as disabled `SgLight`s) and sets the
/// ambient term.
pub fn spawn_lights(commands: &mut Commands, ambient: &mut SgAmbient, lights: &LightsFile) {
    for (index, record) in lights.lights.iter().enumerate() {
        let (light, transform) = SgLight::from_record(record);
        commands.spawn((light, transform, SceneLight { index }));
    }
    if ambient.0 != lights.ambient {
        ambient.0 = lights.ambient.clone();
    }
}

/// Once the signals are there, the bundle's `lights.ron`, or a fit.
fn light_from_signals(
    mut commands: Commands,
    mut signals: MessageReader<SignalsReady>,
    opening: Option<ResMut<Opening>>,
    mut ambient: ResMut<SgAmbient>,
    mut fits: MessageWriter<FitLights>,
    mut failed: MessageWriter<SceneFailed>,
) {
    let Some(mut opening) = opening else {
        signals.clear();
        return;
    };
    let Some(ready) = signals.read().last() else {
        return;
    };
    if opening.lights.is_some() {
        return;
    }
    let path = ready.dir.join("lights.ron");
    if path.exists() {
        let read = std::fs::read_to_string(&path)
            .map_err(|e| e.to_string())
            .and_then(|text| ron::from_str::<LightsFile>(&text).map_err(|e| e.to_string()));
        match read {
            Ok(lights) => {
                spawn_lights(&mut commands, &mut ambient, &lights);
                opening.lights = Some(lights);
            }
            Err(reason) => {
                failed.write(SceneFailed {
                    path: opening.path.clone(),
                    error: Arc::new(OpenError::Lights { path, reason }),
                });
                commands.remove_resource::<Opening>();
            }
        }
    } else {
        fits.write(FitLights {
            bundle: ready.bundle.clone(),
            samples: 1024,
            seed: 0,
            options: default(),
        });
    }
}

/// Ticks off the stages; writes `SceneReady` when all are done, `SceneFailed` when one fails.
#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn follow(
    mut commands: Commands,
    opening: Option<ResMut<Opening>>,
    mut built: MessageReader<RoomBuilt>,
    mut room_failed: MessageReader<RoomFailed>,
    mut fitted: MessageReader<LightsFitted>,
    mut bundle_failed: MessageReader<BundleFailed>,
    mut inference_failed: MessageReader<InferenceFailed>,
    pieces: Query<(Has<FurnitureBounds>, Has<FurnitureMissing>), With<ScenePiece>>,
    mut ready: MessageWriter<SceneReady>,
    mut failed: MessageWriter<SceneFailed>,
) {
    let Some(mut opening) = opening else {
        built.clear();
        room_failed.clear();
        fitted.clear();
        bundle_failed.clear();
        inference_failed.clear();
        return;
    };
    opening.room |= built.read().count() > 0;
    let mut failure: Option<(&'static str, String)> = None;
    for f in room_failed.read() {
        failure = Some(("the room", f.error.to_string()));
    }
    for f in bundle_failed.read() {
        failure = Some(("the bundle", f.error.to_string()));
    }
    for f in inference_failed.read() {
        failure = Some(("inference", f.error.to_string()));
    }
    for f in fitted.read() {
        match &f.result {
            Ok(fit) => opening.lights = Some(LightsFile::of(fit.chosen_lighting())),
            Err(err) => failure = Some(("the light fit", err.to_string())),
        }
    }
    if let Some((stage, reason)) = failure {
        failed.write(SceneFailed {
            path: opening.path.clone(),
            error: Arc::new(OpenError::Stage { stage, reason }),
        });
        commands.remove_resource::<Opening>();
        return;
    }
    let dressed = pieces.iter().all(|(bounds, missing)| bounds || missing);
    if opening.room
        && dressed
        && let Some(lights) = opening.lights.take()
    {
        ready.write(SceneReady {
            path: opening.path.clone(),
            lights,
        });
        commands.remove_resource::<Opening>();
    }
}

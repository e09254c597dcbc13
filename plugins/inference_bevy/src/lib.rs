//! # inference_bevy: the panorama network inside a Bevy app
//!
//! [`InferencePlugin`] runs the network on a photograph without stalling the frame. Something asks
//! by writing a [`RunInference`] message with the panorama's path (and, optionally, a folder to
//! save the bundle in); the plugin loads ONNX Runtime and the model once (the [`InferenceConfig`]
//! resource names the model, threads and provider), runs the panorama on Bevy's
//! `AsyncComputeTaskPool`, polls once per frame without waiting, and writes
//! [`SignalsReady`] — the message a bundle opened from disk also arrives as, so the room, the
//! light fit and the editor do not care where signals came from — or [`InferenceFailed`] with the
//! reason (no ONNX Runtime, a model that breaks the contract, a panorama that is not 360° wide).
//! The photo is prepared as `vispi infer` prepares it (`manhattan::pipeline`): padded to 2:1,
//! aligned upright, its layout estimated from lines, and the network's depth snapped to the
//! layout's planes where they agree; the signals are in the aligned frame.
//! Nothing else changes on failure. While a run is in flight its entity carries [`Inferring`],
//! which a status bar can show.
//!
//! | | |
//! |---|---|
//! | schedule | `Update` |
//! | sets | [`InferenceSystems::Start`] then [`InferenceSystems::Collect`], before `BundleSystems::Collect` |
//! | reads | `RunInference` messages, the [`InferenceConfig`] resource |
//! | writes | `SignalsReady`, `InferenceFailed`, [`InferenceDone`] messages; [`Inferring`] entities |

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bevy::prelude::*;
use inference::model::default_model;
use inference::{InferenceError, Model, ModelOptions, Stage};
use pano_bevy::work::Work;
use pano_bevy::{BundleSystems, SignalsReady};

/// Adds the inference messages, the configuration and the systems.
#[derive(Debug, Default)]
pub struct InferencePlugin;

/// The plugin's systems, for others to order against.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum InferenceSystems {
    /// Starts a run for each `RunInference` message.
    Start,
    /// Turns finished runs into `SignalsReady` / `InferenceFailed` messages.
    Collect,
}

/// Which model runs, and how.
#[derive(Resource, Debug, Clone, Default)]
pub struct InferenceConfig {
    /// The ONNX model; `None` uses the shipped one (`inference::model::default_model`).
    pub model: Option<PathBuf>,
    pub options: ModelOptions,
}

/// A request to infer the signals of the panorama at `panorama`; with `out`, the bundle is also
/// written there (and `SignalsReady::dir` is `out`, else the panorama's folder).
#[derive(Message, Debug, Clone)]
pub struct RunInference {
    pub panorama: PathBuf,
    pub out: Option<PathBuf>,
}

/// A run failed; nothing else changed.
#[derive(Message, Debug, Clone)]
pub struct InferenceFailed {
    pub panorama: PathBuf,
    pub error: Arc<InferenceError>,
}

/// A run succeeded (sent with its `SignalsReady`): which model, on what, and how long each
/// stage took.
#[derive(Message, Debug, Clone)]
pub struct InferenceDone {
    pub panorama: PathBuf,
    pub model: PathBuf,
    pub provider: &'static str,
    pub timings: Vec<(Stage, Duration)>,
}

/// A run in flight, on its own entity.
#[derive(Component, Debug, Clone)]
pub struct Inferring {
    pub panorama: PathBuf,
}

/// A run's job ([`pano_bevy::work`]).
type RunWork = Work<Result<Finished, InferenceError>>;

struct Finished {
    ready: SignalsReady,
    done: InferenceDone,
}

/// The loaded model, kept between runs (loading takes a few hundred milliseconds); reloaded when
/// the configuration names another file.
#[derive(Resource, Default, Clone)]
struct LoadedModel(Arc<Mutex<Option<Model>>>);

impl Plugin for InferencePlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<RunInference>()
            .add_message::<SignalsReady>()
            .add_message::<InferenceFailed>()
            .add_message::<InferenceDone>()
            .init_resource::<InferenceConfig>()
            .init_resource::<LoadedModel>()
            .configure_sets(
                Update,
                (InferenceSystems::Start, InferenceSystems::Collect)
                    .chain()
                    .before(BundleSystems::Collect),
            )
            .add_systems(Update, start_runs.in_set(InferenceSystems::Start))
            .add_systems(Update, collect_runs.in_set(InferenceSystems::Collect));
    }
}

fn start_runs(
    mut commands: Commands,
    mut requests: MessageReader<RunInference>,
    config: Res<InferenceConfig>,
    loaded: Res<LoadedModel>,
) {
    for request in requests.read() {
        let request = request.clone();
        let config = config.clone();
        let loaded = loaded.clone();
        let panorama = request.panorama.clone();
        let work = RunWork::start("inferring the photograph", move || {
            run(&request, &config, &loaded)
        });
        commands.spawn((Inferring { panorama }, work));
    }
}

/// One run, on the task pool; runs queue on the one model.
fn run(
    request: &RunInference,
    config: &InferenceConfig,
    loaded: &LoadedModel,
) -> Result<Finished, InferenceError> {
    // As `vispi infer` does: aligned, its layout from lines, the depth snapped to its planes.
    let photo = pano::image_io::read_rgb8(&request.panorama)?;
    let options = manhattan::pipeline::PrepareOptions {
        align: true,
        require_frame: false,
        camera_height_m: manhattan::layout::DEFAULT_CAMERA_HEIGHT_M,
    };
    let prepared =
        manhattan::pipeline::prepare(photo, &options).map_err(|e| InferenceError::Photo {
            path: request.panorama.clone(),
            reason: e.to_string(),
        })?;
    let rgb = prepared.aligned.rgb.clone();
    let path = match &config.model {
        Some(path) => path.clone(),
        None => default_model()?,
    };
    let mut slot = loaded.0.lock().unwrap_or_else(|p| p.into_inner());
    if slot.as_ref().is_none_or(|m| m.path != path) {
        *slot = None;
        *slot = Some(Model::load(
            inference::runtime::shared()?,
            &path,
            &config.options,
        )?);
    }
    let Some(model) = slot.as_mut() else {
        unreachable!("the model was loaded above")
    };
    let mut inference = model.infer(&rgb, |_| {})?;
    let provider = model.provider;
    drop(slot);
    manhattan::pipeline::finish(&mut inference.bundle, &prepared, true);
    let dir = match &request.out {
        Some(out) => {
            let source = prepared.unchanged().then_some(request.panorama.as_path());
            inference::io::write_bundle(out, source, &rgb, &mut inference.bundle)?;
            if let Ok(g) = &prepared.layout {
                let text =
                    room::build::layout_ron(&g.layout).map_err(|e| InferenceError::Photo {
                        path: out.join(room::build::GEOMETRIC_LAYOUT_FILE),
                        reason: e.to_string(),
                    })?;
                pano::image_io::write_text(&out.join(room::build::GEOMETRIC_LAYOUT_FILE), &text)?;
            }
            out.clone()
        }
        None => request
            .panorama
            .parent()
            .map(PathBuf::from)
            .unwrap_or_default(),
    };
    Ok(Finished {
        ready: SignalsReady {
            dir,
            bundle: Arc::new(inference.bundle),
        },
        done: InferenceDone {
            panorama: request.panorama.clone(),
            model: path,
            provider,
            timings: inference.timings,
        },
    })
}

fn collect_runs(
    mut commands: Commands,
    mut tasks: Query<(Entity, &Inferring, &mut RunWork)>,
    mut ready: MessageWriter<SignalsReady>,
    mut done: MessageWriter<InferenceDone>,
    mut failed: MessageWriter<InferenceFailed>,
) {
    for (entity, inferring, mut task) in &mut tasks {
        let Some(outcome) = task.poll() else {
            continue;
        };
        commands.entity(entity).despawn();
        match outcome {
            Ok(finished) => {
                ready.write(finished.ready);
                done.write(finished.done);
            }
            Err(error) => {
                failed.write(InferenceFailed {
                    panorama: inferring.panorama.clone(),
                    error: Arc::new(error),
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use pano::{Plane, Signal};
    use pano_bevy::testing::wait_for;

    use super::*;
    use pano::Blame as _;

    fn fixture(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../inference/tests/fixtures")
            .join(name)
    }

    fn test_app(model: &str) -> App {
        let mut app = App::new();
        app.add_plugins((MinimalPlugins, InferencePlugin));
        app.insert_resource(InferenceConfig {
            model: Some(fixture(model)),
            options: ModelOptions {
                threads: Some(1),
                cpu_only: true,
            },
        });
        app
    }

    fn write_panorama(dir: &Path, w: u32, h: u32) -> PathBuf {
        let path = dir.join("photo.png");
        let rgb = Plane::from_fn(w, h, |x, y| [(x % 256) as u8, (y % 256) as u8, 128]);
        pano::image_io::write_rgb8_png(&path, &rgb, pano::image_io::Compression::Fast).unwrap();
        path
    }

    #[test]
    fn a_photograph_arrives_as_signals_ready_and_is_saved() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_owned();
        let panorama = write_panorama(&dir, 128, 64);
        let out = dir.join("bundle");
        let mut app = test_app("tiny.onnx");
        app.world_mut().write_message(RunInference {
            panorama: panorama.clone(),
            out: Some(out.clone()),
        });
        app.update();
        assert_eq!(
            app.world_mut()
                .query::<&Inferring>()
                .iter(app.world())
                .count(),
            1
        );
        let ready: SignalsReady = wait_for(&mut app);
        assert_eq!(ready.dir, out);
        assert_eq!(ready.bundle.signals(), Signal::ALL.to_vec());
        assert_eq!(ready.bundle.size(), Some((128, 64)));
        let saved = pano::Bundle::load_all(&pano::BundleDir::open(&out).unwrap()).unwrap();
        assert_eq!(saved.signals(), Signal::ALL.to_vec());
        assert_eq!(
            std::fs::read(out.join("rgb.png")).unwrap(),
            std::fs::read(&panorama).unwrap()
        );
        let done: InferenceDone = wait_for(&mut app);
        assert_eq!(done.timings.len(), 3);
        app.update();
        assert_eq!(
            app.world_mut()
                .query::<&Inferring>()
                .iter(app.world())
                .count(),
            0
        );
    }

    #[test]
    fn failures_are_reported_not_panicked() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_owned();
        // a model that breaks the contract
        let panorama = write_panorama(&dir, 128, 64);
        let mut app = test_app("unknown-output.onnx");
        app.world_mut().write_message(RunInference {
            panorama: panorama.clone(),
            out: None,
        });
        let failed: InferenceFailed = wait_for(&mut app);
        assert_eq!(failed.panorama, panorama);
        assert!(
            matches!(*failed.error, InferenceError::Contract { .. }),
            "{}",
            failed.error
        );
        // a panorama that is not 2:1
        let square = dir.join("square.png");
        let rgb = Plane::from_fn(64, 64, |_, _| [0u8; 3]);
        pano::image_io::write_rgb8_png(&square, &rgb, pano::image_io::Compression::Fast).unwrap();
        let mut app2 = test_app("tiny.onnx");
        app2.world_mut().write_message(RunInference {
            panorama: square,
            out: None,
        });
        let failed: InferenceFailed = wait_for(&mut app2);
        assert!(failed.error.to_string().contains("2:1"), "{}", failed.error);
        assert!(failed.error.is_bad_input());
    }
}

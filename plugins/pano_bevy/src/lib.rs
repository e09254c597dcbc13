//! # pano_bevy: signal bundles inside a Bevy app
//!
//! [`BundlePlugin`] loads a signal bundle from disk off the frame. Something asks by writing an
//! [`OpenBundle`] message with the folder and the signals it wants; the plugin reads them on
//! Bevy's `AsyncComputeTaskPool`, polls once per frame without waiting, and writes
//! [`SignalsReady`] with the bundle, or [`BundleFailed`] with the error (a missing file, a
//! corrupt image: nothing else changes). A request may carry a [`BundleEdit`], run on the
//! loaded bundle in the same task (a scene's own removal mask).
//!
//! [`SignalsReady`] is the message every consumer of signals listens to, whoever produced them:
//! this plugin for a bundle on disk, the inference plugin for a photograph it has just run the
//! network on. The room, the light fit and the editor react to it and do not care which.
//!
//! [`work`] is how every adapter runs its job off the frame ([`work::Work`], [`work::Working`]).
//!
//! | | |
//! |---|---|
//! | schedule | `Update` |
//! | sets | [`BundleSystems::Start`] then [`BundleSystems::Collect`] |
//! | reads | `OpenBundle` messages |
//! | writes | `SignalsReady`, `BundleFailed` messages |

use std::path::PathBuf;
use std::sync::Arc;

use bevy::prelude::*;
use pano::{Bundle, BundleDir, PanoError, Signal};

#[cfg(any(test, feature = "test-support"))]
pub mod testing;
pub mod work;

use work::Work;

/// Adds the bundle messages and the loading systems.
#[derive(Debug, Default)]
pub struct BundlePlugin;

/// The plugin's systems, for others to order against.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum BundleSystems {
    /// Starts a load for each `OpenBundle` message.
    Start,
    /// Turns finished loads into `SignalsReady` / `BundleFailed` messages.
    Collect,
}

/// A request to load the bundle in `dir`: the `needed` signals must be there (else
/// [`BundleFailed`]), the `wanted` ones are loaded when present; `edit`, when given, works on
/// the loaded bundle in the same task, before it is announced.
#[derive(Message, Debug, Clone)]
pub struct OpenBundle {
    pub dir: PathBuf,
    pub needed: Vec<Signal>,
    pub wanted: Vec<Signal>,
    pub edit: Option<BundleEdit>,
}

/// Work on a loaded bundle (of the folder given), off the frame and before anyone sees it: a
/// scene's own removal mask applied, say. Its error fails the load ([`BundleFailed`]).
#[derive(Clone)]
#[allow(
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
pub struct BundleEdit(
    pub Arc<dyn Fn(&std::path::Path, &mut Bundle) -> Result<(), PanoError> + Send + Sync>,
);

impl std::fmt::Debug for BundleEdit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("BundleEdit(..)")
    }
}

impl OpenBundle {
    /// Everything the folder holds.
    pub fn all(dir: impl Into<PathBuf>) -> Self {
        OpenBundle {
            dir: dir.into(),
            needed: Vec::new(),
            wanted: Signal::ALL.to_vec(),
            edit: None,
        }
    }
}

/// Signals of one panorama are ready: loaded from `dir`, or inferred for a photograph stored
/// there.
#[derive(Message, Debug, Clone)]
pub struct SignalsReady {
    pub dir: PathBuf,
    pub bundle: Arc<Bundle>,
}

/// A bundle could not be loaded.
#[derive(Message, Debug, Clone)]
pub struct BundleFailed {
    pub dir: PathBuf,
    pub error: Arc<PanoError>,
}

/// A bundle's reading ([`work`]).
type ReadWork = Work<Result<Bundle, PanoError>>;

/// The folder a bundle is read from, beside its [`Work`].
#[derive(Component, Debug)]
struct Reading(PathBuf);

impl Plugin for BundlePlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<OpenBundle>()
            .add_message::<SignalsReady>()
            .add_message::<BundleFailed>()
            .configure_sets(
                Update,
                (BundleSystems::Start, BundleSystems::Collect).chain(),
            )
            .add_systems(Update, start_loads.in_set(BundleSystems::Start))
            .add_systems(Update, collect_loads.in_set(BundleSystems::Collect));
    }
}

fn start_loads(mut commands: Commands, mut requests: MessageReader<OpenBundle>) {
    for request in requests.read() {
        let request = request.clone();
        let dir = request.dir.clone();
        let work = Work::start(
            "reading the signals",
            move || -> Result<Bundle, PanoError> {
                let bundle_dir = BundleDir::open(&request.dir)?;
                let mut bundle =
                    Bundle::load(&bundle_dir, "open", &request.needed, &request.wanted)?;
                if let Some(edit) = &request.edit {
                    (edit.0)(&request.dir, &mut bundle)?;
                }
                Ok(bundle)
            },
        );
        commands.spawn((work, Reading(dir)));
    }
}

fn collect_loads(
    mut commands: Commands,
    mut tasks: Query<(Entity, &Reading, &mut ReadWork)>,
    mut ready: MessageWriter<SignalsReady>,
    mut failed: MessageWriter<BundleFailed>,
) {
    for (entity, reading, mut work) in &mut tasks {
        let Some(outcome) = work.poll() else {
            continue;
        };
        commands.entity(entity).despawn();
        let dir = reading.0.clone();
        match outcome {
            Ok(bundle) => {
                ready.write(SignalsReady {
                    dir,
                    bundle: Arc::new(bundle),
                });
            }
            Err(error) => {
                failed.write(BundleFailed {
                    dir,
                    error: Arc::new(error),
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use pano::fixtures::BoxRoom;

    use super::testing::wait_for;
    use super::*;

    fn app() -> App {
        let mut app = App::new();
        app.add_plugins((MinimalPlugins, BundlePlugin));
        app
    }

    #[test]
    fn plugin_loads_without_errors() {
        let mut app = app();
        app.update();
        assert!(app.world().contains_resource::<Messages<SignalsReady>>());
    }

    #[test]
    fn an_opened_bundle_arrives_as_signals_ready() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_owned();
        let bundle = BoxRoom::default().render(32);
        bundle.save(&BundleDir::create(&dir).unwrap()).unwrap();
        let mut app = app();
        app.world_mut().write_message(OpenBundle::all(&dir));
        let ready: SignalsReady = wait_for(&mut app);
        assert_eq!(ready.dir, dir);
        assert_eq!(ready.bundle.size(), Some((32, 16)));
        assert!(ready.bundle.depth_m.is_some() && ready.bundle.semantic.is_some());
    }

    #[test]
    fn a_missing_needed_signal_is_reported_not_panicked() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_owned();
        let mut bundle = BoxRoom::default().render(32);
        bundle.semantic = None;
        bundle.save(&BundleDir::create(&dir).unwrap()).unwrap();
        let mut app = app();
        app.world_mut().write_message(OpenBundle {
            dir: dir.clone(),
            needed: vec![Signal::Depth, Signal::Semantic],
            wanted: vec![],
            edit: None,
        });
        let failed: BundleFailed = wait_for(&mut app);
        assert!(
            failed.error.to_string().contains("semantic.png"),
            "{}",
            failed.error
        );
    }

    #[test]
    fn an_edit_works_on_the_bundle_before_it_is_announced_and_its_error_fails_the_load() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_owned();
        BoxRoom::default()
            .render(32)
            .save(&BundleDir::create(&dir).unwrap())
            .unwrap();
        let mut app = app();
        let clear = BundleEdit(Arc::new(|_: &std::path::Path, b: &mut Bundle| {
            b.mask = Some(pano::Plane::filled(32, 16, 0));
            Ok(())
        }));
        app.world_mut().write_message(OpenBundle {
            edit: Some(clear),
            ..OpenBundle::all(&dir)
        });
        let ready: SignalsReady = wait_for(&mut app);
        assert!(
            ready
                .bundle
                .mask
                .as_ref()
                .unwrap()
                .data()
                .iter()
                .all(|&m| m == 0)
        );
        let refuse = BundleEdit(Arc::new(|dir: &std::path::Path, _: &mut Bundle| {
            Err(PanoError::Invalid {
                path: dir.join("mask.png"),
                reason: "refused".into(),
            })
        }));
        app.world_mut().write_message(OpenBundle {
            edit: Some(refuse),
            ..OpenBundle::all(&dir)
        });
        let failed: BundleFailed = wait_for(&mut app);
        assert!(
            failed.error.to_string().contains("refused"),
            "{}",
            failed.error
        );
    }
}

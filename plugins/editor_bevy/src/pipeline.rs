//! The pipeline panel's state: the stages of opening the scene as they finished, the previews of
//! its signals, and running the first stage again ([`EditorCommand::RunAgain`]): the photograph
//! inferred again, or the bundle read again from disk (after it was re-inferred or edited
//! outside). The new signals rebuild the room (room_bevy does on every `SignalsReady`); the
//! lights, the furniture and the layout edits are the user's work and stay, and "Fit the lights
//! again" fits to the new signals.

use std::time::Instant;

use bevy::prelude::*;
use bevy_egui::egui;
use inference_bevy::{InferenceDone, InferenceFailed, RunInference};
use lighting_bevy::LightsFitted;
use pano_bevy::{BundleFailed, OpenBundle, SignalsReady};
use room_bevy::RoomBuilt;
use scene_bevy::{CurrentScene, OpenScene, SignalSource};

use crate::{EditorCommand, EditorDocument, EditorLog, EditorSystems};

pub(crate) fn plugin(app: &mut App) {
    app.init_resource::<Pipeline>()
        .init_resource::<Thumbnails>()
        .add_systems(
            Update,
            (
                run_again.in_set(EditorSystems::Apply),
                (follow_pipeline, note_source, follow_mask)
                    .chain()
                    .after(EditorSystems::Sync),
            ),
        );
}

/// The stages of opening the current scene, and of running them again, as they finished.
#[derive(Resource, Debug)]
pub struct Pipeline {
    pub started: Instant,
    pub stages: Vec<(String, String)>,
    /// What is running again, while it runs.
    pub running: Option<String>,
    /// Where the current scene's signals come from (what running again does).
    pub source: Option<SignalSource>,
    /// What the current signals were read from, with which mask.
    pub read: Option<SignalSource>,
}

impl Default for Pipeline {
    fn default() -> Self {
        Pipeline {
            started: Instant::now(),
            stages: Vec::new(),
            running: None,
            source: None,
            read: None,
        }
    }
}

impl Pipeline {
    /// Adds a finished stage, stamped with the time since the scene began opening.
    fn push(&mut self, line: String) {
        let when = format!("{:.1} s", self.started.elapsed().as_secs_f32());
        self.stages.push((line, when));
    }
}

/// Width of a signal's preview, pixels; it is drawn at half that and at full size on hover.
pub(crate) const THUMBNAIL_WIDTH: u32 = 256;

/// Previews of the current bundle's signals (`pano::preview`) for the pipeline panel: made when
/// the signals arrive, handed to egui the next time the panels draw.
#[derive(Resource, Default)]
pub(crate) struct Thumbnails {
    pending: Vec<(pano::Signal, pano::Plane<[u8; 3]>)>,
    shown: Vec<(pano::Signal, egui::TextureHandle)>,
}

impl Thumbnails {
    /// Uploads what is pending to `ctx`.
    pub(crate) fn upload(&mut self, ctx: &egui::Context) {
        for (signal, picture) in self.pending.drain(..) {
            let (w, h) = picture.size();
            let bytes: Vec<u8> = picture.data().iter().flatten().copied().collect();
            let image = egui::ColorImage::from_rgb([w as usize, h as usize], &bytes);
            let name = format!("signal {}", signal.file_name());
            let texture = ctx.load_texture(name, image, egui::TextureOptions::LINEAR);
            self.shown.push((signal, texture));
        }
    }

    /// The previews two to a row, each named by its file; hovering shows it larger.
    pub(crate) fn show(&self, ui: &mut egui::Ui) {
        let small = egui::vec2(THUMBNAIL_WIDTH as f32 / 2.0, THUMBNAIL_WIDTH as f32 / 4.0);
        let large = egui::vec2(2.0 * THUMBNAIL_WIDTH as f32, THUMBNAIL_WIDTH as f32);
        egui::Grid::new("signal-previews").show(ui, |ui| {
            for (i, (signal, texture)) in self.shown.iter().enumerate() {
                let sized = egui::load::SizedTexture::from_handle(texture);
                ui.vertical(|ui| {
                    ui.add(egui::Image::from_texture(sized).fit_to_exact_size(small))
                        .on_hover_ui(|ui| {
                            ui.add(egui::Image::from_texture(sized).fit_to_exact_size(large));
                        });
                    ui.small(signal.file_name());
                });
                if i % 2 == 1 {
                    ui.end_row();
                }
            }
        });
    }
}

/// [`EditorCommand::RunAgain`]: infers the scene's photograph again, or reads its bundle again.
fn run_again(
    mut commands: MessageReader<EditorCommand>,
    document: Res<EditorDocument>,
    mut pipeline: ResMut<Pipeline>,
    mut log: ResMut<EditorLog>,
    mut bundles: MessageWriter<OpenBundle>,
    mut inferences: MessageWriter<RunInference>,
) {
    for command in commands.read() {
        if !matches!(command, EditorCommand::RunAgain) {
            continue;
        }
        let Some(source) = pipeline.source.clone().filter(|_| !document.opening) else {
            log.say("the scene is still opening");
            continue;
        };
        if let Some(running) = &pipeline.running {
            log.say(format!("already {running}"));
            continue;
        }
        source.request(&mut bundles, &mut inferences);
        let running = match &source {
            SignalSource::Bundle(dir, _) => {
                format!("reading the signals of {} again", dir.display())
            }
            SignalSource::Photograph(photo) => format!("inferring {} again", photo.display()),
        };
        log.say(format!("{running}…"));
        pipeline.push(running.clone());
        pipeline.running = Some(running);
    }
}

#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn follow_pipeline(
    mut pipeline: ResMut<Pipeline>,
    mut thumbnails: ResMut<Thumbnails>,
    mut opens: MessageReader<OpenScene>,
    mut signals: MessageReader<SignalsReady>,
    mut inferred: MessageReader<InferenceDone>,
    mut built: MessageReader<RoomBuilt>,
    mut fitted: MessageReader<LightsFitted>,
    mut bundle_failed: MessageReader<BundleFailed>,
    mut inference_failed: MessageReader<InferenceFailed>,
    mut log: ResMut<EditorLog>,
) {
    for open in opens.read() {
        *pipeline = Pipeline::default();
        let what = if open.unsaved.is_some() {
            "new scene"
        } else {
            "scene"
        };
        pipeline
            .stages
            .push((format!("{what} {}", open.path.display()), "opening".into()));
    }
    for done in inferred.read() {
        let total: f32 = done.timings.iter().map(|(_, d)| d.as_secs_f32()).sum();
        let line = format!("inference ({}) {total:.2} s", done.provider);
        pipeline.push(line);
    }
    for s in signals.read() {
        *thumbnails = Thumbnails {
            pending: pano::Signal::ALL
                .into_iter()
                .filter_map(|signal| {
                    pano::preview::preview(&s.bundle, signal, THUMBNAIL_WIDTH).map(|p| (signal, p))
                })
                .collect(),
            shown: Vec::new(),
        };
        pipeline.push(format!("signals {}", s.dir.display()));
        if pipeline.running.take().is_some() {
            log.say(
                "new signals: the room is rebuilt from them; Fit the lights again fits to them",
            );
        }
    }
    // A failure while opening is the scene plugin's to report; one of a run again is told here,
    // and nothing changed.
    let failures = bundle_failed
        .read()
        .map(|f| f.error.to_string())
        .chain(inference_failed.read().map(|f| f.error.to_string()));
    for reason in failures {
        if pipeline.running.take().is_some() {
            log.say(format!("{reason}; nothing changed"));
            pipeline.push(format!("failed: {reason}"));
        }
    }
    for f in fitted.read() {
        let line = match &f.result {
            Ok(fit) => {
                let stage = &fit.stages[fit.chosen.min(fit.stages.len().saturating_sub(1))];
                let secs: f64 = fit.stages.iter().map(|s| s.seconds).sum();
                let mut line = format!(
                    "light fit: {} lights, RMSE {:.4}, {secs:.2} s",
                    stage.lights, stage.sample_rmse
                );
                if let Some(warning) = fit.skipped.warning(fit.usable) {
                    line += &format!("; {warning}");
                }
                line
            }
            Err(err) => format!("light fit failed: {err}"),
        };
        pipeline.push(line);
    }
    for b in built.read() {
        let r = &b.report;
        let line = format!(
            "room: {} walls, {} triangles, depth error {:.3} m, {:.2} s",
            r.walls.len(),
            r.triangles,
            r.depth_error_m,
            r.seconds
        );
        pipeline.push(line);
    }
}

/// Keeps [`Pipeline::source`] to the current scene: once a scene is there, and again when it
/// changes (a new scene, or the scene saved elsewhere), not every frame.
fn note_source(scene: Option<Res<CurrentScene>>, mut pipeline: ResMut<Pipeline>) {
    if let Some(scene) = scene
        && (scene.is_changed() || pipeline.source.is_none())
    {
        let source = SignalSource::of(&scene.0);
        if pipeline.read.is_none() {
            pipeline.read = Some(source.clone());
        }
        pipeline.source = Some(source);
    }
}

/// Reads the bundle again, emptied with the document's mask, when that is not the mask its
/// signals were read with: a mask set, changed or cleared, or such an edit undone or redone.
fn follow_mask(
    document: Res<EditorDocument>,
    mut pipeline: ResMut<Pipeline>,
    mut log: ResMut<EditorLog>,
    mut bundles: MessageWriter<OpenBundle>,
    mut inferences: MessageWriter<RunInference>,
) {
    let Some(doc) = document.doc.as_ref().filter(|_| !document.opening) else {
        return;
    };
    let Some(SignalSource::Bundle(read_from, _)) = &pipeline.read else {
        return;
    };
    let wanted = SignalSource::of(&scene::Scene::at(&doc.scene().path, doc.file().clone()));
    let SignalSource::Bundle(dir, mask) = &wanted else {
        return;
    };
    if dir != read_from || pipeline.read.as_ref() == Some(&wanted) || pipeline.running.is_some() {
        return;
    }
    let running = match mask {
        Some(m) => format!("emptying the room with {}", m.path.display()),
        None => "emptying the room with the network's mask".to_owned(),
    };
    wanted.request(&mut bundles, &mut inferences);
    log.say(format!("{running}…"));
    pipeline.push(running.clone());
    pipeline.running = Some(running);
    pipeline.read = Some(wanted.clone());
    pipeline.source = Some(wanted);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use std::sync::Arc;

    fn pipeline_app() -> App {
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .add_message::<OpenScene>()
            .add_message::<SignalsReady>()
            .add_message::<InferenceDone>()
            .add_message::<RoomBuilt>()
            .add_message::<LightsFitted>()
            .add_message::<BundleFailed>()
            .add_message::<InferenceFailed>()
            .init_resource::<EditorLog>()
            .init_resource::<Pipeline>()
            .init_resource::<Thumbnails>()
            .add_systems(Update, follow_pipeline);
        app
    }

    /// A fit on a mostly clipped photograph says how few samples it could use; a normal one
    /// does not.
    #[test]
    fn a_fit_that_used_few_samples_says_so_in_the_pipeline() {
        let mut app = pipeline_app();
        let stage = lighting::fit::Stage {
            lights: 1,
            seconds: 0.01,
            sample_rmse: 0.05,
            evaluations: 40,
            accepted: true,
            params: Vec::new(),
            lighting: lighting::Lighting {
                lights: Vec::new(),
                ambient: lighting::Ambient::Constant([0.5; 3]),
            },
        };
        let skipped = lighting::Skipped {
            no_geometry: 0,
            emitters: 23,
            clipped: 821,
        };
        for (usable, skipped) in [(180, skipped), (1000, lighting::Skipped::default())] {
            let result = lighting::FitResult {
                stages: vec![stage.clone()],
                chosen: 0,
                ambient_only_rmse: 0.1,
                usable,
                skipped,
            };
            app.world_mut().write_message(LightsFitted {
                result: Ok(Arc::new(result)),
            });
            app.update();
        }
        let stages = &app.world().resource::<Pipeline>().stages;
        let lines: Vec<&str> = stages.iter().map(|(line, _)| line.as_str()).collect();
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(
            lines[0].ends_with(
                "only 180 of 1024 samples usable (821 clipped, 23 windows or lamps, 0 without \
                 geometry)"
            ),
            "{lines:?}"
        );
        assert!(!lines[1].contains("usable"), "{lines:?}");
    }

    /// Signals arriving make one preview per signal the bundle holds; egui gets them once.
    #[test]
    fn signals_become_previews_in_the_pipeline_panel() {
        let mut app = pipeline_app();
        let bundle = pano::Bundle {
            rgb: Some(pano::Plane::filled(512, 256, [200, 100, 50])),
            depth_m: Some(pano::Plane::filled(512, 256, 2.0)),
            semantic: Some(pano::Plane::filled(512, 256, pano::nyu40::WALL)),
            ..pano::Bundle::default()
        };
        app.world_mut().write_message(SignalsReady {
            dir: PathBuf::from("bundle"),
            bundle: Arc::new(bundle),
        });
        app.update();
        let thumbnails = app.world().resource::<Thumbnails>();
        let made: Vec<_> = thumbnails
            .pending
            .iter()
            .map(|(s, p)| (*s, p.size()))
            .collect();
        let size = (THUMBNAIL_WIDTH, THUMBNAIL_WIDTH / 2);
        assert_eq!(
            made,
            vec![
                (pano::Signal::Rgb, size),
                (pano::Signal::Depth, size),
                (pano::Signal::Semantic, size)
            ]
        );
        assert!(
            app.world().resource::<Pipeline>().stages[0]
                .0
                .contains("signals bundle")
        );
        let ctx = egui::Context::default();
        let mut thumbnails = app.world_mut().resource_mut::<Thumbnails>();
        thumbnails.upload(&ctx);
        thumbnails.upload(&ctx);
        assert!(thumbnails.pending.is_empty());
        assert_eq!(thumbnails.shown.len(), 3);
        assert_eq!(thumbnails.shown[0].1.size(), [512 / 2, 256 / 2]);
    }
}

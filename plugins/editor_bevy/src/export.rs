//! File > Export 360° stereo: the scene as it stands, unsaved edits too, written as an
//! omnidirectional stereo panorama for headsets (`render::render_ods`, top-bottom, left eye on
//! top), in the background.
//!
//! A 4096-pixel ODS image is some two thousand narrow views; drawn in the editor's own frames it
//! would hold the window for half a minute on a software rasteriser. So the export runs the same
//! `vispi render --view ods` the command line has, as a process of its own, on a copy of the
//! document written beside the scene (its relative paths stay true) and removed afterwards. Its
//! progress comes back line by line on its stderr; the thread that reads it wakes the window for
//! each step, so the editor draws the progress bar without drawing continuously, and the user
//! goes on editing meanwhile. Cancel stops the process. Only one export runs at a time.
//!
//! | | |
//! |---|---|
//! | schedule | `Update` (polling), the egui pass (the dialog) |
//! | reads | [`EditorDocument`], `EventLoopProxyWrapper` (when there is a window) |
//! | writes | [`StereoExport`], [`EditorLog`]; the image and a scene copy beside the scene |

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};

use crate::{EditorDocument, EditorLog};

pub(crate) fn plugin(app: &mut App) {
    app.init_resource::<StereoExport>()
        .add_systems(Update, follow_export);
}

/// The export dialog and the export under way.
#[derive(Resource, Debug, Default)]
pub struct StereoExport {
    /// The `vispi` program that renders (set by `vispi edit`); without it there is no export.
    pub program: Option<PathBuf>,
    /// The dialog, while it is open.
    pub form: Option<ExportForm>,
    running: Option<Running>,
}

/// What the dialog asks.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportForm {
    pub out: String,
    /// Each eye's width, pixels; the image is this square.
    pub width: u32,
    pub ipd_mm: f64,
}

#[derive(Debug)]
struct Running {
    child: Child,
    /// The share done, and the last line that was not progress (the error, if it fails).
    heard: Arc<Mutex<(f32, String)>>,
    /// The thread reading the process's stderr. Its last line may still be unread when the
    /// process is seen to have exited; the pipe is closed by then, so joining it is quick.
    reader: Option<std::thread::JoinHandle<()>>,
    started: Instant,
    out: PathBuf,
    copy: PathBuf,
}

impl StereoExport {
    /// No export under way, rendering with `program`.
    pub fn new(program: Option<PathBuf>) -> Self {
        StereoExport {
            program,
            ..default()
        }
    }

    /// The dialog for `scene`, its image named as headset players expect beside it.
    pub fn open_form(&mut self, scene: &Path) {
        self.form = Some(ExportForm {
            out: render::ods_file_for(scene).display().to_string(),
            width: 4096,
            ipd_mm: 64.0,
        });
    }

    /// The share done of the export under way.
    pub fn done(&self) -> Option<f32> {
        let running = self.running.as_ref()?;
        Some(running.heard.lock().map_or(0.0, |h| h.0.clamp(0.0, 1.0)))
    }

    /// "exporting 360° stereo 37 %" while an export runs.
    pub fn busy(&self) -> Option<String> {
        let done = self.done()?;
        Some(format!("exporting 360° stereo {:.0} %", done * 100.0))
    }

    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// Starts `form` on the document's scene as it stands; `wake` is called for each step. What
    /// the renderer refuses (the size, the distance, the file's kind) comes back as its failure:
    /// the command line holds those checks, once.
    fn start(
        &mut self,
        form: &ExportForm,
        document: &EditorDocument,
        wake: impl Fn() + Send + 'static,
    ) -> Result<(), String> {
        let program = self
            .program
            .clone()
            .ok_or("this editor has no renderer to export with (run it as `vispi edit`)")?;
        let doc = document.doc.as_ref().ok_or("no scene is open")?;
        let scene = &doc.scene().path;
        let out = PathBuf::from(form.out.trim());
        let stem = scene
            .file_stem()
            .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
        let copy = scene.with_file_name(format!(".{stem}.export-{}.ron", std::process::id()));
        std::fs::write(&copy, doc.scene().file.to_ron())
            .map_err(|e| format!("cannot write {}: {e}", copy.display()))?;
        let size = format!("{0}x{0}", form.width);
        let spawned = Command::new(&program)
            .args([
                "render",
                "--view",
                "ods",
                "--progress-lines",
                "--size",
                &size,
            ])
            .arg("--ipd-mm")
            .arg(form.ipd_mm.to_string())
            .arg("-o")
            .arg(&out)
            .arg(&copy)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn();
        let mut child = match spawned {
            Ok(child) => child,
            Err(e) => {
                let _ = std::fs::remove_file(&copy);
                return Err(format!("cannot run {}: {e}", program.display()));
            }
        };
        let heard = Arc::new(Mutex::new((0.0, String::new())));
        let reader = child.stderr.take().map(|stderr| {
            let heard = heard.clone();
            std::thread::spawn(move || {
                for line in std::io::BufReader::new(stderr)
                    .lines()
                    .map_while(Result::ok)
                {
                    if let Ok(mut h) = heard.lock() {
                        match line.strip_prefix("progress ").map(str::parse::<f32>) {
                            Some(Ok(done)) => h.0 = done,
                            _ if !line.trim().is_empty() => h.1 = line,
                            _ => {}
                        }
                    }
                    wake();
                }
                // The pipe closed: the process ended.
                wake();
            })
        });
        self.running = Some(Running {
            child,
            heard,
            reader,
            started: Instant::now(),
            out,
            copy,
        });
        Ok(())
    }

    /// Stops the export under way; `true` if there was one.
    fn cancel(&mut self) -> bool {
        self.running.take().is_some()
    }

    /// What the export said when it ended, once; `None` while it runs.
    fn finished(&mut self) -> Option<String> {
        let running = self.running.as_mut()?;
        let status = match running.child.try_wait() {
            Ok(None) => return None,
            Ok(Some(status)) => Ok(status),
            Err(e) => Err(e),
        };
        let mut running = self.running.take()?;
        if let Some(reader) = running.reader.take() {
            let _ = reader.join();
        }
        let last = running
            .heard
            .lock()
            .map(|h| h.1.clone())
            .unwrap_or_default();
        Some(match status {
            Ok(s) if s.success() => format!(
                "exported 360° stereo to {} in {:.0} s",
                running.out.display(),
                running.started.elapsed().as_secs_f64()
            ),
            Ok(_) if !last.is_empty() => format!("the 360° stereo export failed: {last}"),
            Ok(s) => format!("the 360° stereo export failed ({s})"),
            Err(e) => format!("the 360° stereo export was lost: {e}"),
        })
    }
}

/// An export dropped (cancelled, or the editor closing) stops its process and removes its copy
/// of the document.
impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_file(&self.copy);
    }
}

fn follow_export(mut export: ResMut<StereoExport>, mut log: ResMut<EditorLog>) {
    if let Some(said) = export.finished() {
        log.say(said);
    }
}

/// The dialog: where, how large, how far apart the eyes; the progress while it runs.
pub(crate) fn export_ui(
    mut contexts: EguiContexts,
    mut export: ResMut<StereoExport>,
    document: Res<EditorDocument>,
    mut log: ResMut<EditorLog>,
    proxy: Option<Res<bevy::winit::EventLoopProxyWrapper>>,
) -> Result {
    let Some(mut form) = export.form.clone() else {
        return Ok(());
    };
    let ctx = contexts.ctx_mut()?.clone();
    let mut open = true;
    let mut start = false;
    let mut cancel = false;
    egui::Window::new("Export 360° stereo")
        .open(&mut open)
        .collapsible(false)
        .resizable(false)
        .show(&ctx, |ui| {
            ui.label("Two 360° panoramas, left eye on top, for headset viewers.");
            egui::Grid::new("ods-form").num_columns(2).show(ui, |ui| {
                ui.label("File");
                ui.add(egui::TextEdit::singleline(&mut form.out).desired_width(320.0));
                ui.end_row();
                ui.label("Size");
                egui::ComboBox::from_id_salt("ods-size")
                    .selected_text(format!("{0}×{0}", form.width))
                    .show_ui(ui, |ui| {
                        for w in [2048, 4096, 8192] {
                            ui.selectable_value(&mut form.width, w, format!("{w}×{w}"));
                        }
                    });
                ui.end_row();
                ui.label("Eyes apart");
                ui.add(
                    egui::DragValue::new(&mut form.ipd_mm)
                        .range(0.0..=100.0)
                        .speed(0.5)
                        .suffix(" mm"),
                );
                ui.end_row();
            });
            if let Some(done) = export.done() {
                ui.add(egui::ProgressBar::new(done).show_percentage());
                cancel = ui.button("Cancel").clicked();
            } else {
                start = ui.button("Export").clicked();
            }
        });
    if start {
        let wake = proxy.map(|p| (**p).clone());
        let result = export.start(&form, &document, move || {
            if let Some(proxy) = &wake {
                let _ = proxy.send_event(bevy::winit::WinitUserEvent::WakeUp);
            }
        });
        match result {
            Ok(()) => log.say(format!("exporting 360° stereo to {}", form.out.trim())),
            Err(why) => log.say(format!("cannot export: {why}")),
        }
    }
    if cancel && export.cancel() {
        log.say("the 360° stereo export was cancelled");
    }
    export.form = open.then_some(form);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_form_names_the_image_for_headset_players_and_checks_what_it_is_given() {
        let mut export = StereoExport::default();
        export.open_form(Path::new("/rooms/flat.ron"));
        let form = export.form.clone().unwrap_or_else(|| unreachable!());
        assert_eq!(form.out, "/rooms/flat-ods_360_TB.png");
        assert_eq!((form.width, form.ipd_mm), (4096, 64.0));
        let document = EditorDocument::default();
        let no_program = export.start(&form, &document, || {});
        assert!(no_program.unwrap_err().contains("vispi edit"));
        export.program = Some(PathBuf::from("/bin/true"));
        assert_eq!(
            export.start(&form, &document, || {}),
            Err("no scene is open".into())
        );
        assert!(!export.is_running() && export.busy().is_none());
    }

    /// A stand-in renderer that reports half, then fails or succeeds: the progress comes back,
    /// the end is told once, and the document's copy is gone either way.
    #[test]
    fn an_export_reports_its_progress_and_its_end_and_cleans_up() {
        let dir = std::env::temp_dir().join(format!("vispi-export-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        let document = EditorDocument {
            doc: Some(editor::Document::new_at(
                &dir.join("flat.ron"),
                scene::SceneFile::new("bundle"),
            )),
            ..default()
        };
        for (code, said) in [(0, "exported 360° stereo to"), (2, "failed: no room here")] {
            let script = dir.join(format!("render-{code}.sh"));
            let body = format!(
                "#!/bin/sh\necho \"$@\" > {args:?}\necho progress 0.5 >&2\nsleep 0.3\n\
                 echo no room here >&2\nexit {code}\n",
                args = dir.join("args")
            );
            std::fs::write(&script, body).unwrap_or_else(|e| panic!("{e}"));
            let run = Command::new("chmod").arg("+x").arg(&script).status();
            assert!(run.is_ok_and(|s| s.success()));
            let mut export = StereoExport::new(Some(script));
            export.open_form(&dir.join("flat.ron"));
            let form = export.form.clone().unwrap_or_else(|| unreachable!());
            let woken = Arc::new(Mutex::new(0));
            let count = woken.clone();
            export
                .start(&form, &document, move || {
                    if let Ok(mut n) = count.lock() {
                        *n += 1;
                    }
                })
                .unwrap_or_else(|e| panic!("{e}"));
            let start = Instant::now();
            let mut half = false;
            let end = loop {
                half |= export.done() == Some(0.5);
                if let Some(end) = export.finished() {
                    break end;
                }
                assert!(start.elapsed().as_secs() < 20, "the export never ended");
                std::thread::sleep(std::time::Duration::from_millis(10));
            };
            assert!(half, "the progress line was heard");
            assert!(end.contains(said), "{end}");
            assert!(export.finished().is_none() && !export.is_running());
            assert!(woken.lock().is_ok_and(|n| *n >= 2));
            let args = std::fs::read_to_string(dir.join("args")).unwrap_or_default();
            assert!(
                args.contains("--view ods") && args.contains("--size 4096x4096"),
                "{args}"
            );
            let copies = std::fs::read_dir(&dir)
                .map(|d| {
                    d.flatten()
                        .filter(|e| e.file_name().to_string_lossy().contains(".export-"))
                        .count()
                })
                .unwrap_or(99);
            assert_eq!(copies, 0, "the document's copy is removed");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

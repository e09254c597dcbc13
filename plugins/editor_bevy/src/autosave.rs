//! Nothing a designer makes is lost: autosave, recovery after a crash, and the question asked
//! before unsaved work is closed.
//!
//! * **Autosave** (`editor::recovery`): the document's unsaved state goes to a thread of its own,
//!   which writes it to the recovery file when the interval since the first change not yet
//!   written has passed (60 s unless the File menu or `--autosave` says otherwise; off
//!   possible). A save removes the file; so does discarding the changes on quit.
//! * **Recovery**: when a scene opens and a recovery file newer than it holds other work, a
//!   window offers it (Recover, or Discard it); `vispi edit --recover` takes it without asking.
//!   Recovering is one edit ("Recover autosaved work"), so Undo goes back to the saved file.
//! * **Unsaved changes**: closing the window, File > Quit (Ctrl+Q) and opening another scene ask
//!   first when there is unsaved work: Save, Discard or Cancel. A save that fails
//!   asks again with the reason.

use std::path::PathBuf;
use std::time::SystemTime;

use bevy::app::AppExit;
use bevy::prelude::*;
use bevy::window::{RequestRedraw, WindowCloseRequested};
use bevy_egui::{EguiContexts, egui};
use editor::recovery::{self, Autosave, Found, Outcome};
use scene_bevy::SceneReady;

use crate::{EditorCommand, EditorDocument, EditorLog, EditorSystems};

pub(crate) fn plugin(app: &mut App) {
    // The window plugin registers it; a headless editor has no window to close.
    app.add_message::<WindowCloseRequested>()
        .init_resource::<Autosaving>()
        .init_resource::<UnsavedPrompt>()
        .add_systems(
            Update,
            (
                offer_recovery,
                answer_recovery,
                quit_or_ask,
                after_saving,
                follow,
            )
                .chain()
                // After the commands became edits (the scene adopted, Save and Open done), before
                // the world follows the document: ordered by the sets, so this module needs
                // nothing of `commands`, which asks it whether an Open may go ahead.
                .after(EditorSystems::Features)
                .before(EditorSystems::Sync),
        );
}

/// Autosave's state in the editor.
#[derive(Resource, Debug)]
pub struct Autosaving {
    pub saver: Autosave,
    /// Where the chosen interval is remembered (`None`: nowhere).
    prefs: Option<PathBuf>,
    /// Recover what is found without asking (`vispi edit --recover`).
    pub recover_at_once: bool,
    /// Work found for the open scene, waiting for the user's answer. Autosave waits with it.
    pub offer: Option<Found>,
}

impl Default for Autosaving {
    fn default() -> Self {
        Autosaving {
            saver: Autosave::new(Autosave::interval(recovery::DEFAULT_EVERY_S)),
            prefs: None,
            recover_at_once: false,
            offer: None,
        }
    }
}

impl Autosaving {
    /// Autosave every `every_s` seconds (0: off), remembered in `prefs` when the user changes it.
    pub fn new(every_s: u32, prefs: Option<PathBuf>, recover_at_once: bool) -> Autosaving {
        Autosaving {
            saver: Autosave::new(Autosave::interval(every_s)),
            prefs,
            recover_at_once,
            offer: None,
        }
    }

    /// The interval, seconds (0: off).
    pub fn every_s(&self) -> u32 {
        self.saver.every.map_or(0, |d| d.as_secs() as u32)
    }

    /// Sets the interval and remembers it; the reason when it cannot be remembered.
    pub fn set_every_s(&mut self, every_s: u32) -> Option<String> {
        self.saver.every = Autosave::interval(every_s);
        let path = self.prefs.as_ref()?;
        let mut prefs = editor::prefs::read(path);
        prefs.autosave_s = every_s;
        editor::prefs::write(path, &prefs).err().map(|e| {
            format!(
                "cannot remember the autosave interval in {}: {e}",
                path.display()
            )
        })
    }

    /// What the status bar says about it.
    pub fn status(&self) -> Option<String> {
        match &self.saver.last {
            _ if self.saver.every.is_none() => Some("autosave off".into()),
            Some(Outcome::Written { at, .. }) => Some(format!("autosaved {}", ago(*at))),
            Some(Outcome::Failed { reason, .. }) => Some(format!("autosave failed: {reason}")),
            None => None,
        }
    }
}

/// What comes after the unsaved-changes question.
#[derive(Debug, Clone, PartialEq)]
pub enum Then {
    Quit,
    Open(PathBuf),
}

/// The question asked before unsaved work is closed.
#[derive(Resource, Debug, Default)]
pub struct UnsavedPrompt {
    /// Asking now, before this.
    pub asking: Option<Then>,
    /// Saving, then this.
    saving: Option<Then>,
    /// Why the last save asked for failed.
    failed: Option<String>,
    /// The user answered: the next `Open` goes ahead without asking.
    confirmed: bool,
}

impl UnsavedPrompt {
    /// Whether `Open` may go ahead now (it asks first when `dirty`); takes the user's answer.
    pub(crate) fn may_open(&mut self, path: &std::path::Path, dirty: bool) -> bool {
        if !dirty || std::mem::take(&mut self.confirmed) {
            return true;
        }
        self.asking = Some(Then::Open(path.to_owned()));
        false
    }
}

/// A scene just opened: the work a recovery file holds for it, offered or taken.
fn offer_recovery(
    mut ready: MessageReader<SceneReady>,
    document: Res<EditorDocument>,
    mut autosaving: ResMut<Autosaving>,
    mut commands: MessageWriter<EditorCommand>,
) {
    if ready.read().count() == 0 {
        return;
    }
    let Some(doc) = document.doc.as_ref() else {
        return;
    };
    autosaving.saver.reset();
    let saved = doc.is_on_disk().then(|| doc.file());
    autosaving.offer = recovery::find(&doc.scene().path, saved);
    if autosaving.offer.is_some() && autosaving.recover_at_once {
        commands.write(EditorCommand::Recover { accept: true });
    }
}

/// The recovery offer answered; the autosave interval chosen.
fn answer_recovery(
    mut commands: MessageReader<EditorCommand>,
    mut document: ResMut<EditorDocument>,
    mut autosaving: ResMut<Autosaving>,
    mut log: ResMut<EditorLog>,
) {
    for command in commands.read() {
        if let EditorCommand::SetAutosave(every_s) = command {
            if let Some(reason) = autosaving.set_every_s(*every_s) {
                log.say(reason);
            }
            continue;
        }
        let EditorCommand::Recover { accept } = command else {
            continue;
        };
        let Some(found) = autosaving.offer.take() else {
            continue;
        };
        if *accept {
            let file = found.file;
            document.edit("Recover autosaved work", |f| *f = file);
            log.say(format!(
                "recovered the work autosaved {} from {}",
                ago(found.written),
                found.path.display()
            ));
        } else if let Some(doc) = document.doc.as_ref() {
            autosaving.saver.discard(&doc.scene().path);
            log.say(format!(
                "discarded the autosaved work in {}",
                found.path.display()
            ));
        }
    }
}

/// Quit, or a click on the window's close button: at once when nothing is unsaved, else ask.
fn quit_or_ask(
    mut commands: MessageReader<EditorCommand>,
    mut closes: MessageReader<WindowCloseRequested>,
    document: Res<EditorDocument>,
    mut prompt: ResMut<UnsavedPrompt>,
    mut exit: MessageWriter<AppExit>,
    mut log: ResMut<EditorLog>,
) {
    let quit = commands.read().any(|c| *c == EditorCommand::Quit);
    if !(closes.read().count() > 0 || quit) {
        return;
    }
    if let Some(doc) = document.doc.as_ref().filter(|d| d.has_unsaved_work()) {
        log.say(format!(
            "{} has unsaved changes: save, discard or cancel",
            doc.scene().path.display()
        ));
        prompt.asking = Some(Then::Quit);
    } else {
        exit.write(AppExit::Success);
    }
}

/// Goes on with what was asked once the save it waited for is done; asks again if it failed.
fn after_saving(
    mut prompt: ResMut<UnsavedPrompt>,
    document: Res<EditorDocument>,
    log: Res<EditorLog>,
    mut commands: MessageWriter<EditorCommand>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some(then) = prompt.saving.take() else {
        return;
    };
    if document
        .doc
        .as_ref()
        .is_some_and(editor::Document::is_dirty)
    {
        prompt.failed = Some(log.last().to_owned());
        prompt.asking = Some(then);
        return;
    }
    go_on(&mut prompt, then, &mut commands, &mut exit);
}

fn go_on(
    prompt: &mut UnsavedPrompt,
    then: Then,
    commands: &mut MessageWriter<EditorCommand>,
    exit: &mut MessageWriter<AppExit>,
) {
    match then {
        Then::Quit => {
            exit.write(AppExit::Success);
        }
        Then::Open(path) => {
            prompt.confirmed = true;
            commands.write(EditorCommand::Open(path));
        }
    }
}

/// Hands the document to the autosave thread; reports a failed write.
fn follow(
    document: Res<EditorDocument>,
    mut autosaving: ResMut<Autosaving>,
    mut log: ResMut<EditorLog>,
) {
    let Some(doc) = document.doc.as_ref() else {
        return;
    };
    if autosaving.offer.is_some() {
        return;
    }
    for outcome in autosaving.saver.follow(doc) {
        if let Outcome::Failed { path, reason } = outcome {
            log.say(format!("autosave to {} failed: {reason}", path.display()));
        }
    }
}

/// How long ago `at` was, in words.
fn ago(at: SystemTime) -> String {
    let s = at.elapsed().map_or(0, |d| d.as_secs());
    match s {
        0..5 => "just now".into(),
        5..60 => format!("{s} s ago"),
        60..7200 => format!("{} min ago", s / 60),
        _ => format!("{} h ago", s / 3600),
    }
}

/// The recovery offer and the unsaved-changes question, each a modal window (added by the
/// panels' plugin). Enter recovers, or saves; Esc cancels closing.
#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
pub(crate) fn windows(
    mut contexts: EguiContexts,
    mut autosaving: ResMut<Autosaving>,
    mut prompt: ResMut<UnsavedPrompt>,
    document: Res<EditorDocument>,
    mut commands: MessageWriter<EditorCommand>,
    mut exit: MessageWriter<AppExit>,
    mut redraw: MessageWriter<RequestRedraw>,
    mut log: ResMut<EditorLog>,
    mut shown: Local<bool>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let Some(doc) = document.doc.as_ref() else {
        return Ok(());
    };
    // A window is laid out over its first frames: draw those even when nothing else moves.
    let showing = autosaving.offer.is_some() || prompt.asking.is_some();
    if showing && !*shown {
        redraw.write(RequestRedraw);
    }
    *shown = showing;
    let enter = ctx.input(|i| i.key_pressed(egui::Key::Enter));
    let name = doc
        .scene()
        .path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    if let Some(found) = &autosaving.offer {
        let saved = doc.file();
        let mut answer = None;
        egui::Modal::new(egui::Id::new("vispi-recover")).show(&ctx, |ui| {
            ui.heading("Recover unsaved work?");
            ui.label(format!(
                "VISPI stopped before the work on {name} was saved. It was autosaved {}{}.",
                ago(found.written),
                if doc.is_on_disk() {
                    ", after the file was last saved"
                } else {
                    "; the scene was never saved"
                }
            ));
            ui.label(format!(
                "In the file: {} pieces, {}. Autosaved: {} pieces, {}.",
                saved.furniture.len(),
                lights_words(saved),
                found.file.furniture.len(),
                lights_words(&found.file),
            ));
            ui.label(found.path.display().to_string());
            ui.horizontal(|ui| {
                if ui.button("Recover  Enter").clicked() {
                    answer = Some(true);
                }
                if ui.button("Discard it").clicked() {
                    answer = Some(false);
                }
            });
        });
        if enter {
            answer = answer.or(Some(true));
        }
        if let Some(accept) = answer {
            commands.write(EditorCommand::Recover { accept });
            redraw.write(RequestRedraw);
        }
        return Ok(());
    }
    let Some(then) = prompt.asking.clone() else {
        return Ok(());
    };
    let mut answer = None;
    egui::Modal::new(egui::Id::new("vispi-unsaved")).show(&ctx, |ui| {
        ui.heading(match &then {
            Then::Quit => format!("Save the changes to {name} before closing?"),
            Then::Open(path) => format!(
                "Save the changes to {name} before opening {}?",
                path.display()
            ),
        });
        ui.label("Your changes are lost if you do not save them.");
        if let Some(failed) = &prompt.failed {
            ui.colored_label(egui::Color32::LIGHT_RED, failed);
        }
        ui.horizontal(|ui| {
            for (label, choice) in [("Save  Enter", 0), ("Discard", 1), ("Cancel  Esc", 2)] {
                if ui.button(label).clicked() {
                    answer = Some(choice);
                }
            }
        });
    });
    if enter {
        answer = answer.or(Some(0));
    } else if ctx.input(|i| i.key_pressed(egui::Key::Escape)) {
        answer = answer.or(Some(2));
    }
    let Some(choice) = answer else {
        return Ok(());
    };
    prompt.asking = None;
    prompt.failed = None;
    redraw.write(RequestRedraw);
    match choice {
        0 => {
            prompt.saving = Some(then);
            commands.write(EditorCommand::Save);
        }
        1 => {
            // Thrown away: not autosaved again on the way out either.
            autosaving.saver.discard(&doc.scene().path);
            autosaving.saver.stop();
            go_on(&mut prompt, then, &mut commands, &mut exit);
        }
        _ => log.say("closing cancelled"),
    }
    Ok(())
}

fn lights_words(file: &scene::SceneFile) -> &'static str {
    if file.lights.is_some() {
        "its own lights"
    } else {
        "the fitted lights"
    }
}

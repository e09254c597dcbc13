//! Redraw on demand: the window sleeps until something changes.
//!
//! A software-rendered frame costs up to seconds (issue 23's table in `plugins/sg_material`), so
//! the editor does not redraw continuously as a game does. Winit wakes it on input and window
//! events (`on_demand`, as `WinitSettings::desktop_app` but without its periodic wake-ups); egui
//! asks for a frame when its panels animate (bevy_egui writes `RequestRedraw`); and while the
//! editor waits for background work — a bundle read, an inference, a fit, a room built, furniture
//! loading, an object being selected, a scene opening, the room being emptied again, shaders
//! compiling (a mesh is not drawn until its pipeline is ready) —
//! `keep_awake` asks for the next frame, and the status bar says what is under way ([`Busy`]);
//! the walk asks for frames while its keys move the walker. bevy_egui 0.42 tells egui the
//! modifier keys every frame, which egui takes as input to answer at once: the window would
//! never sleep, so [`drop_unchanged_modifiers`] keeps only the changes. A scripted screenshot
//! runs continuously, so its frames are counted.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy::render::render_resource::PipelineCache;
use bevy::render::{Render, RenderApp, RenderSystems};
use bevy::window::RequestRedraw;
use bevy::winit::{UpdateMode, WinitSettings};
use bevy_egui::{EguiInput, EguiPreUpdateSet, egui};
use furniture_bevy::{FurnitureBounds, FurnitureMissing};
use scene_bevy::ScenePiece;

use crate::EditorDocument;
use crate::paint::MaskPainter;
use crate::pipeline::Pipeline;

pub(crate) fn plugin(app: &mut App) {
    let compiling = Compiling::default();
    if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
        render_app
            .insert_resource(compiling.clone())
            .add_systems(Render, note_compiling.in_set(RenderSystems::Cleanup));
    }
    app.insert_resource(compiling)
        // Registered by the window plugin; here too for the headless editor, where nothing
        // reads it.
        .add_message::<RequestRedraw>()
        .init_resource::<Busy>()
        .add_systems(
            PreUpdate,
            drop_unchanged_modifiers
                .after(EguiPreUpdateSet::ProcessInput)
                .before(EguiPreUpdateSet::BeginPass),
        )
        .add_systems(Last, keep_awake);
}

/// The longest the window sleeps without input: long enough to cost nothing (a frame every hour),
/// since nothing it shows changes by itself.
pub const IDLE_WAIT: Duration = Duration::from_secs(3600);

/// Sleep until input, a window event or a `RequestRedraw`.
pub fn on_demand() -> WinitSettings {
    WinitSettings {
        focused_mode: UpdateMode::reactive(IDLE_WAIT),
        unfocused_mode: UpdateMode::reactive_low_power(IDLE_WAIT),
    }
}

/// Whether the renderer is compiling pipelines. A mesh whose pipeline is not ready is left out
/// of the frame, so the window must draw again once it is (after a scene opens, or the quality
/// changes the materials' variants). The render world sets it every frame.
#[derive(Resource, Debug, Clone, Default)]
pub struct Compiling(Arc<AtomicBool>);

impl Compiling {
    pub fn get(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

fn note_compiling(cache: Res<PipelineCache>, compiling: Res<Compiling>) {
    let waiting = cache.waiting_pipelines().next().is_some();
    compiling.0.store(waiting, Ordering::Relaxed);
}

/// What the editor is waiting for, if anything.
#[derive(Resource, Debug, Default, Clone, PartialEq, Eq)]
pub struct Busy(pub Option<String>);

/// The background work the editor waits on: the adapters' jobs (reading, inferring, building,
/// fitting; `pano_bevy::work`), pieces whose models are still being read, and an export.
#[derive(SystemParam)]
struct Work<'w, 's> {
    jobs: Query<'w, 's, &'static pano_bevy::work::Working>,
    loading: Query<'w, 's, (), Loading>,
    /// An export runs in a process of its own (`export`).
    export: Res<'w, crate::export::StereoExport>,
}

/// A piece neither loaded nor known to be missing.
type Loading = (
    With<ScenePiece>,
    Without<FurnitureBounds>,
    Without<FurnitureMissing>,
);

fn keep_awake(
    document: Res<EditorDocument>,
    pipeline: Res<Pipeline>,
    painter: Res<MaskPainter>,
    compiling: Res<Compiling>,
    work: Work,
    mut busy: ResMut<Busy>,
    mut redraw: MessageWriter<RequestRedraw>,
) {
    let what = if let Some(running) = &pipeline.running {
        Some(running.clone())
    } else {
        [
            work.jobs.iter().next().map(|job| job.0),
            (!work.loading.is_empty()).then_some("loading furniture"),
            painter.busy(),
            document.opening.then_some("opening the scene"),
            compiling.get().then_some("preparing shaders"),
        ]
        .into_iter()
        .flatten()
        .next()
        .map(str::to_owned)
    };
    if what.is_some() {
        redraw.write(RequestRedraw);
    }
    // An export runs in a process of its own and wakes the window at each step: drawing
    // continuously would only take the cores it renders with.
    busy.set_if_neq(Busy(what.or_else(|| work.export.busy())));
}

/// Drops the modifier-keys events that repeat what egui already has: bevy_egui 0.42
/// (`write_egui_input_system`) sends one every frame, and egui asks for an immediate repaint on
/// any event (`InputState::wants_repaint_after`), so without this a frame would always ask for
/// the next. egui keeps the modifiers from pass to pass, so only changes carry news.
pub fn drop_unchanged_modifiers(
    mut inputs: Query<(Entity, &mut EguiInput)>,
    mut last: Local<bevy::platform::collections::HashMap<Entity, egui::Modifiers>>,
) {
    for (entity, mut input) in &mut inputs {
        input.events.retain(|event| match event {
            egui::Event::ModifiersChanged(m) => last.insert(entity, *m) != Some(*m),
            _ => true,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn redraws(app: &mut App) -> usize {
        let messages = app.world().resource::<Messages<RequestRedraw>>();
        messages.iter_current_update_messages().count()
    }

    /// Work under way asks for the next frame and is named in the status bar; nothing under way
    /// asks for none.
    #[test]
    fn work_under_way_keeps_the_window_drawing_and_idle_lets_it_sleep() {
        let mut app = App::new();
        app.add_message::<RequestRedraw>()
            .init_resource::<EditorDocument>()
            .init_resource::<Pipeline>()
            .init_resource::<MaskPainter>()
            .init_resource::<Compiling>()
            .init_resource::<crate::export::StereoExport>()
            .init_resource::<Busy>()
            .add_systems(Update, keep_awake);
        app.update();
        assert_eq!(redraws(&mut app), 0);
        assert_eq!(app.world().resource::<Busy>().0, None);
        app.world_mut().resource_mut::<Pipeline>().running = Some("emptying the room".into());
        app.update();
        assert_eq!(redraws(&mut app), 1);
        assert_eq!(
            app.world().resource::<Busy>().0.as_deref(),
            Some("emptying the room")
        );
        app.world_mut().resource_mut::<Pipeline>().running = None;
        app.world_mut().spawn(ScenePiece { index: 0 });
        app.update();
        assert_eq!(
            redraws(&mut app),
            1,
            "a piece still loading keeps it drawing"
        );
        assert_eq!(
            app.world().resource::<Busy>().0.as_deref(),
            Some("loading furniture")
        );
        // An adapter's job, whichever: named by what it says it does.
        let job = app
            .world_mut()
            .spawn(pano_bevy::work::Working("building the room"))
            .id();
        app.update();
        assert_eq!(
            app.world().resource::<Busy>().0.as_deref(),
            Some("building the room")
        );
        app.world_mut().despawn(job);
        app.update();
        assert_eq!(
            app.world().resource::<Busy>().0.as_deref(),
            Some("loading furniture")
        );
    }

    /// The same modifiers again are dropped; a change and every other event stay.
    #[test]
    fn only_changes_of_the_modifier_keys_reach_egui() {
        let mut app = App::new();
        app.add_systems(Update, drop_unchanged_modifiers);
        let none = egui::Event::ModifiersChanged(egui::Modifiers::NONE);
        let ctrl = egui::Event::ModifiersChanged(egui::Modifiers::CTRL);
        let text = egui::Event::Text("a".into());
        let entity = app.world_mut().spawn(EguiInput::default()).id();
        let after = |app: &mut App, events: Vec<egui::Event>| {
            app.world_mut().get_mut::<EguiInput>(entity).unwrap().events = events;
            app.update();
            app.world().get::<EguiInput>(entity).unwrap().events.clone()
        };
        assert_eq!(after(&mut app, vec![none.clone()]), vec![none.clone()]);
        assert_eq!(
            after(&mut app, vec![none.clone(), text.clone()]),
            vec![text.clone()]
        );
        assert_eq!(after(&mut app, vec![ctrl.clone()]), vec![ctrl.clone()]);
        assert_eq!(after(&mut app, vec![none.clone()]), vec![none]);
    }
}

//! The panels (egui): file and edit menus, pipeline, asset browser, outliner, inspector, lights,
//! views, history, status. They read the world and the document and write [`EditorCommand`]s;
//! the only state they change directly is their own (view, split, snapping settings).
//!
//! Each panel is a system of its own with its own `SystemParam` (`menu_bar_ui`, `status_bar_ui`,
//! `left_panel_ui`, `right_panel_ui`), chained in [`EditorUiSystems::Panels`]: egui lays panels out
//! in the order they are shown, so each takes its side of what the ones before left (the
//! `FreeArea` resource) and the 3D view gets the rest. The windows over them (opening, prompts,
//! the plans' dimensions, an asset being dragged, autosave, export) follow in
//! [`EditorUiSystems::Windows`]. A panel's sections are plain functions of that panel's parameters.

use std::path::{Path, PathBuf};

use bevy::ecs::system::SystemParam;
use bevy::gizmos::transform_gizmo::{
    TransformGizmoMode, TransformGizmoSettings, TransformGizmoSpace,
};
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use editor::pose::Pose;
use furniture_bevy::{FurnitureBounds, FurnitureMissing};
use lighting_bevy::SgLight;
use room_bevy::RoomLayout;
use scene_bevy::{SceneLight, ScenePiece};

use crate::basics::{
    EditorCamera, PlanCamera, SplitView, StereoView, ViewArea, ViewMode, cursor_ray,
};
use crate::pipeline::{Pipeline, Thumbnails};
use crate::views::wall_labels;
use crate::{EditorCommand, EditorDocument, EditorLog, EditorSettings, Selected, Selection};

/// The panels' systems, in `EguiPrimaryContextPass`: the panels one after the other (each lays
/// itself out in what the ones before left, the 3D view gets the rest), then the windows over
/// them. A feature's own window joins [`EditorUiSystems::Windows`].
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EditorUiSystems {
    Panels,
    Windows,
}

/// Adds the panels (needs `EguiPlugin`).
#[derive(Debug, Default)]
pub struct EditorUiPlugin;

impl Plugin for EditorUiPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Browser>()
            .init_resource::<Prompt>()
            .init_resource::<LightPanel>()
            .init_resource::<FreeArea>()
            .configure_sets(
                EguiPrimaryContextPass,
                (EditorUiSystems::Panels, EditorUiSystems::Windows).chain(),
            )
            .add_systems(
                EguiPrimaryContextPass,
                (
                    (
                        menu_bar_ui,
                        status_bar_ui,
                        left_panel_ui,
                        right_panel_ui,
                        claim_view_area,
                    )
                        .chain()
                        .in_set(EditorUiSystems::Panels),
                    (
                        opening_ui,
                        prompts_ui,
                        plan_labels_ui,
                        asset_drop_ui,
                        crate::autosave::windows,
                        crate::export::export_ui,
                    )
                        .chain()
                        .in_set(EditorUiSystems::Windows),
                ),
            );
    }
}

/// The asset browser's folders and their GLB/glTF files.
#[derive(Resource, Debug)]
struct Browser {
    folders: Vec<PathBuf>,
    files: Vec<PathBuf>,
    new_folder: String,
    scanned: bool,
    /// An asset being dragged out of the browser.
    dragging: Option<PathBuf>,
}

impl Default for Browser {
    fn default() -> Self {
        Browser {
            folders: vec![crate::shipped("assets/furniture")],
            files: Vec::new(),
            new_folder: String::new(),
            scanned: false,
            dragging: None,
        }
    }
}

impl Browser {
    fn scan(&mut self) {
        self.files.clear();
        for folder in &self.folders {
            let Ok(entries) = std::fs::read_dir(folder) else {
                continue;
            };
            let mut found: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.extension().is_some_and(|e| {
                        e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf")
                    })
                })
                .collect();
            found.sort();
            self.files.extend(found);
        }
        self.scanned = true;
    }
}

/// The lights panel's own state.
#[derive(Resource, Debug)]
struct LightPanel {
    /// The most lights a re-fit may use.
    max_lights: usize,
}

impl Default for LightPanel {
    fn default() -> Self {
        LightPanel {
            max_lights: lighting::FitOptions::default().max_lights,
        }
    }
}

/// A path typed for Open or Save as; the group window.
#[derive(Resource, Debug, Default)]
struct Prompt {
    open: Option<(PromptKind, String)>,
    recent: Option<Vec<PathBuf>>,
    group: Option<GroupPrompt>,
}

/// Saving pieces as a group (which ones, where) or placing one (which file, which wall).
#[derive(Debug, Clone)]
struct GroupPrompt {
    save: bool,
    picked: Vec<bool>,
    path: String,
    /// `None`: the wall ahead of the camera.
    wall: Option<usize>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PromptKind {
    Open,
    SaveAs,
}

/// The part of the window the panels shown so far have left, handed from one panel system to
/// the next (egui lays panels out in the order they are shown); what is left at the end is the
/// 3D view.
#[derive(Resource, Debug, Clone, Copy)]
struct FreeArea(egui::Rect);

impl Default for FreeArea {
    fn default() -> Self {
        FreeArea(egui::Rect::NOTHING)
    }
}

/// A root `Ui` over what is left of the window, for one panel system.
fn free_ui(ctx: &egui::Context, free: &FreeArea, id: &'static str) -> egui::Ui {
    egui::Ui::new(
        ctx.clone(),
        id.into(),
        egui::UiBuilder::new()
            .layer_id(egui::LayerId::background())
            .max_rect(free.0),
    )
}

/// The scene's title: its path, `•` when it has unsaved changes.
fn title(doc: Option<&editor::Document>) -> String {
    doc.map_or_else(
        || "opening…".to_owned(),
        |d| {
            let dirty = if d.is_dirty() { " •" } else { "" };
            format!("{}{dirty}", d.scene().path.display())
        },
    )
}

/// What the menu bar reads and changes.
#[derive(SystemParam)]
struct MenuBar<'w> {
    document: Res<'w, EditorDocument>,
    selection: Res<'w, Selection>,
    also: Res<'w, crate::AlsoSelected>,
    autosave: Res<'w, crate::autosave::Autosaving>,
    prompt: ResMut<'w, Prompt>,
    export: ResMut<'w, crate::export::StereoExport>,
    view: ResMut<'w, ViewMode>,
    split: ResMut<'w, SplitView>,
    stereo: ResMut<'w, StereoView>,
    quality: ResMut<'w, crate::quality::ViewQuality>,
    commands: MessageWriter<'w, EditorCommand>,
}

/// The menu bar (File, Edit, View), first of the panels: it starts the frame's layout.
fn menu_bar_ui(mut contexts: EguiContexts, mut free: ResMut<FreeArea>, mut m: MenuBar) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    free.0 = ctx.viewport_rect();
    let mut root = free_ui(&ctx, &free, "vispi-menu");
    egui::Panel::top("menu").show(&mut root, |ui| {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| file_menu(ui, &mut m));
            ui.menu_button("Edit", |ui| edit_menu(ui, &mut m));
            ui.menu_button("View", |ui| view_menu(ui, &mut m));
            ui.separator();
            ui.label(title(m.document.doc.as_ref()));
        });
    });
    free.0 = root.available_rect_before_wrap();
    Ok(())
}

fn file_menu(ui: &mut egui::Ui, m: &mut MenuBar) {
    let doc = m.document.doc.as_ref();
    if ui.button("Open…").clicked() {
        m.prompt.open = Some((PromptKind::Open, String::new()));
    }
    if ui
        .add_enabled(doc.is_some(), egui::Button::new("Save  Ctrl+S"))
        .clicked()
    {
        m.commands.write(EditorCommand::Save);
    }
    if ui
        .add_enabled(doc.is_some(), egui::Button::new("Save as…"))
        .clicked()
    {
        let current = doc
            .map(|d| d.scene().path.display().to_string())
            .unwrap_or_default();
        m.prompt.open = Some((PromptKind::SaveAs, current));
    }
    let can_export = doc.is_some() && m.export.program.is_some() && !m.export.is_running();
    if ui
        .add_enabled(can_export, egui::Button::new("Export 360° stereo…"))
        .on_disabled_hover_text(
            "no scene is open, an export is under way, or this editor was not started as \
             `vispi edit`",
        )
        .clicked()
        && let Some(d) = doc
    {
        m.export.open_form(&d.scene().path);
    }
    ui.menu_button("Autosave", |ui| {
        let every = m.autosave.every_s();
        let choices = [
            (30, "every 30 s"),
            (60, "every minute"),
            (300, "every 5 minutes"),
            (0, "off"),
        ];
        for (s, label) in choices {
            if ui.radio(every == s, label).clicked() && every != s {
                m.commands.write(EditorCommand::SetAutosave(s));
            }
        }
    });
    ui.separator();
    ui.label("Recent");
    let file = editor::recent::default_path();
    let recent = m
        .prompt
        .recent
        .get_or_insert_with(|| {
            file.as_deref()
                .map(editor::recent::read)
                .unwrap_or_default()
        })
        .clone();
    for path in recent {
        if ui.button(path.display().to_string()).clicked() {
            m.commands.write(EditorCommand::Open(path));
        }
    }
    ui.separator();
    if ui.button("Quit  Ctrl+Q").clicked() {
        m.commands.write(EditorCommand::Quit);
    }
}

fn edit_menu(ui: &mut egui::Ui, m: &mut MenuBar) {
    let doc = m.document.doc.as_ref();
    let undo = doc.and_then(|d| d.undo_labels().next().map(str::to_owned));
    let redo = doc.and_then(|d| d.redo_labels().next().map(str::to_owned));
    let label = |verb: &str, what: &Option<String>, keys: &str| match what {
        Some(w) => format!("{verb} {w}  {keys}"),
        None => format!("{verb}  {keys}"),
    };
    let items = [
        (
            undo.is_some(),
            label("Undo", &undo, "Ctrl+Z"),
            EditorCommand::Undo,
        ),
        (
            redo.is_some(),
            label("Redo", &redo, "Ctrl+Shift+Z"),
            EditorCommand::Redo,
        ),
    ];
    for (enabled, text, command) in items {
        if ui.add_enabled(enabled, egui::Button::new(text)).clicked() {
            m.commands.write(command);
        }
    }
    ui.separator();
    let some = m.selection.piece().is_some();
    let items = [
        (some, "Duplicate  Ctrl+D", EditorCommand::Duplicate),
        (
            m.selection.0.is_some(),
            "Delete  Del",
            EditorCommand::Delete,
        ),
        (some, "Back to wall  B", EditorCommand::SnapToWall),
    ];
    for (enabled, text, command) in items {
        if ui.add_enabled(enabled, egui::Button::new(text)).clicked() {
            m.commands.write(command);
        }
    }
    ui.separator();
    let Some(d) = doc else {
        return;
    };
    let path = d.scene().folder().join("group.ron").display().to_string();
    if ui.button("Save pieces as a group…").clicked() {
        let chosen = m.also.pieces(&m.selection);
        let picked = (0..d.file().furniture.len())
            .map(|i| chosen.contains(&i))
            .collect();
        m.prompt.group = Some(GroupPrompt {
            save: true,
            picked,
            path: path.clone(),
            wall: None,
        });
    }
    if ui.button("Place a group…").clicked() {
        m.prompt.group = Some(GroupPrompt {
            save: false,
            picked: Vec::new(),
            path,
            wall: None,
        });
    }
}

fn view_menu(ui: &mut egui::Ui, m: &mut MenuBar) {
    for mode in ViewMode::ALL {
        ui.radio_value(&mut *m.view, mode, mode.label());
    }
    ui.separator();
    ui.add_enabled(
        !m.stereo.0,
        egui::Checkbox::new(&mut m.split.0, "Split: top plan beside the view"),
    );
    ui.checkbox(&mut m.stereo.0, "Stereo: two eyes side by side");
    ui.separator();
    ui.label("Quality");
    for q in editor::prefs::Quality::ALL {
        let hover = match q {
            editor::prefs::Quality::Full => "every shading term, always",
            editor::prefs::Quality::Adaptive => {
                "no shadows or reflections while the view or a piece moves; everything once it \
                 rests"
            }
            editor::prefs::Quality::Fast => "no shadows or reflections",
        };
        if ui
            .radio(m.quality.choice == q, q.label())
            .on_hover_text(hover)
            .clicked()
        {
            m.quality.choice = q;
        }
    }
}

/// The status bar: work under way, the last message, autosave.
fn status_bar_ui(
    mut contexts: EguiContexts,
    mut free: ResMut<FreeArea>,
    busy: Res<crate::redraw::Busy>,
    log: Res<EditorLog>,
    autosave: Res<crate::autosave::Autosaving>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let mut root = free_ui(&ctx, &free, "vispi-status");
    egui::Panel::bottom("status").show(&mut root, |ui| {
        ui.horizontal(|ui| {
            if let Some(what) = &busy.0 {
                ui.spinner();
                ui.strong(what);
                ui.separator();
            }
            ui.label(log.last());
            if let Some(status) = autosave.status() {
                ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    ui.weak(status);
                });
            }
        });
    });
    free.0 = root.available_rect_before_wrap();
    Ok(())
}

/// What the left panel (outliner and assets) reads and changes.
#[derive(SystemParam)]
struct LeftPanel<'w> {
    document: Res<'w, EditorDocument>,
    selection: Res<'w, Selection>,
    also: Res<'w, crate::AlsoSelected>,
    browser: ResMut<'w, Browser>,
    commands: MessageWriter<'w, EditorCommand>,
}

/// The left panel: the outliner, and the asset browser to place from.
fn left_panel_ui(
    mut contexts: EguiContexts,
    mut free: ResMut<FreeArea>,
    mut p: LeftPanel,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    if !p.browser.scanned {
        p.browser.scan();
    }
    let mut root = free_ui(&ctx, &free, "vispi-left");
    egui::Panel::left("left")
        .resizable(true)
        .default_size(220.0)
        .show(&mut root, |ui| {
            egui::ScrollArea::vertical()
                .id_salt("left-scroll")
                .show(ui, |ui| {
                    ui.heading("Outliner");
                    outliner(ui, &mut p);
                    ui.separator();
                    ui.heading("Assets");
                    assets(ui, &mut p);
                });
        });
    free.0 = root.available_rect_before_wrap();
    Ok(())
}

fn outliner(ui: &mut egui::Ui, p: &mut LeftPanel) {
    let Some(d) = p.document.doc.as_ref() else {
        return;
    };
    if d.file().furniture.is_empty() {
        ui.label("No furniture yet: pick an asset below.");
    }
    for (index, piece) in d.file().furniture.iter().enumerate() {
        let name = piece.display_name();
        let text = if d.scene().missing.contains(&index) {
            format!("⚠ {name} (file missing)")
        } else {
            name
        };
        let selected = p.selection.piece() == Some(index) || p.also.0.contains(&index);
        let r = ui
            .selectable_label(selected, text)
            .on_hover_text("Ctrl+click: add to the selection, or take out");
        if r.clicked() {
            p.commands.write(if ui.input(|i| i.modifiers.command) {
                EditorCommand::SelectAlso(index)
            } else {
                EditorCommand::Select(Some(Selected::Piece(index)))
            });
        }
    }
}

fn assets(ui: &mut egui::Ui, p: &mut LeftPanel) {
    ui.label("Click to place in front of the camera, or drag onto the floor.");
    for file in p.browser.files.clone() {
        let name = file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let r = ui.add(egui::Button::new(name).sense(egui::Sense::click_and_drag()));
        if r.clicked() {
            p.commands.write(EditorCommand::Place {
                asset: file.clone(),
                at_m: None,
            });
        }
        if r.drag_started() {
            p.browser.dragging = Some(file);
        }
    }
    ui.horizontal(|ui| {
        ui.text_edit_singleline(&mut p.browser.new_folder);
        if ui.button("Add folder").clicked() && !p.browser.new_folder.trim().is_empty() {
            let folder = PathBuf::from(p.browser.new_folder.trim());
            p.browser.folders.push(folder);
            p.browser.new_folder.clear();
            p.browser.scan();
        }
    });
}

/// What the right panel (inspector, gizmo, view, lights, layout, pipeline, removal, history)
/// reads and changes.
#[derive(SystemParam)]
#[allow(
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
struct RightPanel<'w, 's> {
    document: Res<'w, EditorDocument>,
    selection: Res<'w, Selection>,
    also: Res<'w, crate::AlsoSelected>,
    pipeline: Res<'w, Pipeline>,
    room_source: Option<Res<'w, room_bevy::RoomSource>>,
    settings: ResMut<'w, EditorSettings>,
    gizmo: ResMut<'w, TransformGizmoSettings>,
    view: ResMut<'w, ViewMode>,
    split: ResMut<'w, SplitView>,
    stereo: ResMut<'w, StereoView>,
    light_panel: ResMut<'w, LightPanel>,
    thumbnails: ResMut<'w, Thumbnails>,
    painter: ResMut<'w, crate::paint::MaskPainter>,
    commands: MessageWriter<'w, EditorCommand>,
    pieces: Query<
        'w,
        's,
        (
            &'static ScenePiece,
            &'static mut Transform,
            Has<FurnitureBounds>,
            Option<&'static FurnitureMissing>,
        ),
    >,
    lights: Query<
        'w,
        's,
        (
            &'static SceneLight,
            &'static mut SgLight,
            &'static mut Transform,
        ),
        Without<ScenePiece>,
    >,
    geometry: Query<'w, 's, &'static room_bevy::RoomGeometry>,
}

/// The right panel, one section after the other.
fn right_panel_ui(
    mut contexts: EguiContexts,
    mut free: ResMut<FreeArea>,
    mut layout_wall: Local<usize>,
    mut removal_form: Local<(String, bool)>,
    mut p: RightPanel,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    p.thumbnails.upload(&ctx);
    let mut root = free_ui(&ctx, &free, "vispi-right");
    egui::Panel::right("right")
        .resizable(true)
        .default_size(280.0)
        .show(&mut root, |ui| {
            egui::ScrollArea::vertical()
                .id_salt("right-scroll")
                .show(ui, |ui| {
                    ui.heading("Inspector");
                    inspector_section(ui, &mut p);
                    ui.separator();
                    ui.heading("Gizmo");
                    gizmo_section(ui, &mut p);
                    ui.separator();
                    ui.heading("View");
                    view_section(ui, &mut p);
                    ui.separator();
                    ui.heading("Lights");
                    lights_panel(
                        ui,
                        &p.document,
                        &p.selection,
                        &mut p.lights,
                        &mut p.light_panel,
                        &mut p.commands,
                    );
                    ui.separator();
                    ui.heading("Layout");
                    let doc = p.document.doc.as_ref();
                    geometry_panel(
                        ui,
                        doc.map(|d| d.file().geometry),
                        p.geometry.iter().next().map(|g| &g.0),
                        &mut p.commands,
                    );
                    let source = p.room_source.as_deref();
                    layout_panel(
                        ui,
                        crate::layout::current_layout(&p.document, source),
                        doc.is_some_and(|d| d.file().layout.is_some()),
                        source.is_some_and(|s| s.automatic != s.fitted.layout),
                        &mut layout_wall,
                        &mut p.commands,
                    );
                    ui.separator();
                    ui.heading("Pipeline");
                    pipeline_section(ui, &mut p);
                    ui.separator();
                    let doc = p.document.doc.as_ref();
                    removal_panel(
                        ui,
                        doc.map(|d| d.file()),
                        &mut removal_form,
                        &mut p.painter,
                        &mut p.commands,
                    );
                    ui.separator();
                    ui.heading("History");
                    history_section(ui, p.document.doc.as_ref());
                });
        });
    free.0 = root.available_rect_before_wrap();
    Ok(())
}

fn inspector_section(ui: &mut egui::Ui, p: &mut RightPanel) {
    match (p.document.doc.as_ref(), p.selection.0) {
        (Some(d), Some(Selected::Piece(index))) if index < d.file().furniture.len() => {
            if !p.also.0.is_empty() {
                ui.strong(format!(
                    "{} pieces selected: Delete, Ctrl+D and the gizmo act on all; the fields on \
                     this one",
                    p.also.0.len() + 1
                ));
            }
            inspector(ui, d, index, &mut p.pieces, &mut p.commands);
        }
        (_, Some(Selected::Light(index))) => {
            ui.label(format!("Light {} (see Lights below).", index + 1));
        }
        _ => {
            ui.label("Select a piece (click it, or pick it in the outliner).");
        }
    }
}

fn gizmo_section(ui: &mut egui::Ui, p: &mut RightPanel) {
    let gizmo = &mut *p.gizmo;
    ui.horizontal(|ui| {
        ui.selectable_value(&mut gizmo.mode, TransformGizmoMode::Translate, "Move G");
        ui.selectable_value(&mut gizmo.mode, TransformGizmoMode::Rotate, "Rotate R");
        ui.selectable_value(&mut gizmo.mode, TransformGizmoMode::Scale, "Scale S");
    });
    ui.horizontal(|ui| {
        ui.selectable_value(&mut gizmo.space, TransformGizmoSpace::World, "World");
        ui.selectable_value(&mut gizmo.space, TransformGizmoSpace::Local, "Local  L");
    });
    let mut s = p.settings.clone();
    snap_row(ui, "Grid", &mut s.grid_m, 0.1, " m");
    snap_row(ui, "Angle", &mut s.angle_deg, 15.0, "°");
    snap_row(ui, "Scale", &mut s.scale_step, 0.1, "");
    ui.checkbox(&mut s.collide, "Collide with room and furniture");
    ui.checkbox(&mut s.drop, "Drop onto the floor on release");
    if s != *p.settings {
        *p.settings = s;
    }
}

fn view_section(ui: &mut egui::Ui, p: &mut RightPanel) {
    ui.horizontal_wrapped(|ui| {
        for mode in ViewMode::ALL {
            ui.selectable_value(&mut *p.view, mode, mode.label());
        }
    });
    ui.add_enabled(
        !p.stereo.0,
        egui::Checkbox::new(&mut p.split.0, "Split with the top plan"),
    )
    .on_disabled_hover_text("the stereo pair takes both halves");
    ui.checkbox(&mut p.stereo.0, "Stereo (two eyes, 64 mm apart)")
        .on_hover_text(
            "centre, orbit and walk for a headset's side-by-side mode: left eye left; picking \
             and the gizmo stay in the left half",
        );
}

fn pipeline_section(ui: &mut egui::Ui, p: &mut RightPanel) {
    for (stage, when) in &p.pipeline.stages {
        ui.label(format!("{when}  {stage}"));
    }
    if let Some(running) = &p.pipeline.running {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label(running);
        });
    }
    let again = match p.pipeline.source {
        Some(scene_bevy::SignalSource::Bundle(..)) => "Read the signals again",
        _ => "Infer the photograph again",
    };
    let open = p.document.doc.is_some();
    if ui
        .add_enabled(
            open && p.pipeline.running.is_none(),
            egui::Button::new(again),
        )
        .on_hover_text(
            "after the photograph or the bundle changed on disk: the room is rebuilt from the \
             new signals; lights and furniture stay",
        )
        .clicked()
    {
        p.commands.write(EditorCommand::RunAgain);
    }
    if ui
        .add_enabled(open, egui::Button::new("Fit the lights again"))
        .on_hover_text("at most as many lights as the Lights panel says; one edit")
        .clicked()
    {
        p.commands.write(EditorCommand::RefitLights {
            max_lights: p.light_panel.max_lights,
        });
    }
    p.thumbnails.show(ui);
}

/// The edits redo would re-apply (faint), then the ones undo reverts, the last marked.
fn history_section(ui: &mut egui::Ui, doc: Option<&editor::Document>) {
    let Some(d) = doc else {
        return;
    };
    for label in d.redo_labels().collect::<Vec<_>>().into_iter().rev() {
        ui.weak(format!("  {label}"));
    }
    for (i, label) in d.undo_labels().enumerate() {
        if i == 0 {
            ui.strong(format!("▶ {label}"));
        } else {
            ui.label(format!("  {label}"));
        }
    }
}

/// What the panels left is the 3D view.
fn claim_view_area(free: Res<FreeArea>, area: Option<ResMut<ViewArea>>, mut commands: Commands) {
    let rect = free.0;
    let left = ViewArea {
        min: Vec2::new(rect.min.x, rect.min.y),
        max: Vec2::new(rect.max.x, rect.max.y),
    };
    match area {
        Some(a) if *a == left => {}
        Some(mut a) => *a = left,
        None => commands.insert_resource(left),
    }
}

/// While the first scene opens: the stages so far, and for how long.
fn opening_ui(
    mut contexts: EguiContexts,
    document: Res<EditorDocument>,
    pipeline: Res<Pipeline>,
    log: Res<EditorLog>,
) -> Result {
    if document.doc.is_some() {
        return Ok(());
    }
    egui::Window::new("Opening")
        .collapsible(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
        .show(contexts.ctx_mut()?, |ui| {
            for (stage, when) in &pipeline.stages {
                ui.label(format!("{when}  {stage}"));
            }
            ui.label(format!("{:.1} s", pipeline.started.elapsed().as_secs_f32()));
            ui.label(log.last());
            ui.spinner();
        });
    Ok(())
}

/// The path typed for Open or Save as, and the group window.
fn prompts_ui(
    mut contexts: EguiContexts,
    mut prompt: ResMut<Prompt>,
    document: Res<EditorDocument>,
    layouts: Query<&RoomLayout>,
    mut commands: MessageWriter<EditorCommand>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    if let Some((kind, mut text)) = prompt.open.take() {
        let mut keep = true;
        let title = match kind {
            PromptKind::Open => "Open a scene (.ron), a panorama or a bundle folder",
            PromptKind::SaveAs => "Save the scene as",
        };
        egui::Window::new(title).collapsible(false).show(ctx, |ui| {
            let field = ui.text_edit_singleline(&mut text);
            let enter = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            ui.horizontal(|ui| {
                if (ui.button("OK").clicked() || enter) && !text.trim().is_empty() {
                    let path = PathBuf::from(text.trim());
                    commands.write(match kind {
                        PromptKind::Open => EditorCommand::Open(path),
                        PromptKind::SaveAs => EditorCommand::SaveAs(path),
                    });
                    keep = false;
                }
                if ui.button("Cancel").clicked() {
                    keep = false;
                }
            });
        });
        if keep {
            prompt.open = Some((kind, text));
        } else {
            prompt.recent = None;
        }
    }
    if let Some(mut group) = prompt.group.take() {
        let layout = layouts.iter().next().map(|l| &l.0);
        if !group_window(
            ctx,
            &mut group,
            document.doc.as_ref(),
            layout,
            &mut commands,
        ) {
            prompt.group = Some(group);
        }
    }
    Ok(())
}

/// Wall lengths written over the plan views.
#[allow(
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn plan_labels_ui(
    mut contexts: EguiContexts,
    view: Res<ViewMode>,
    split: Res<SplitView>,
    layouts: Query<&RoomLayout>,
    cameras: Query<
        (&Camera, &GlobalTransform, Has<PlanCamera>),
        Or<(With<EditorCamera>, With<PlanCamera>)>,
    >,
) -> Result {
    let Some(layout) = layouts.iter().next().filter(|_| view.is_plan() || split.0) else {
        return Ok(());
    };
    let ctx = contexts.ctx_mut()?;
    let painter = ctx.layer_painter(egui::LayerId::new(egui::Order::Background, "dims".into()));
    for (camera, transform, is_plan) in &cameras {
        let shows_plan = if is_plan { split.0 } else { view.is_plan() };
        if !shows_plan || !camera.is_active {
            continue;
        }
        let Some(rect) = camera.logical_viewport_rect() else {
            continue;
        };
        for (at, text) in wall_labels(&layout.0) {
            // In window coordinates (Bevy adds the viewport's corner).
            if let Ok(p) = camera.world_to_viewport(transform, at)
                && rect.contains(p)
            {
                painter.text(
                    egui::pos2(p.x, p.y),
                    egui::Align2::CENTER_CENTER,
                    text,
                    egui::FontId::proportional(14.0),
                    egui::Color32::from_rgb(255, 220, 60),
                );
            }
        }
    }
    Ok(())
}

/// An asset dragged out of the browser follows the pointer and lands on the floor under it.
#[allow(
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn asset_drop_ui(
    mut contexts: EguiContexts,
    mut browser: ResMut<Browser>,
    mouse: Res<ButtonInput<MouseButton>>,
    window: Single<&Window, With<PrimaryWindow>>,
    layouts: Query<&RoomLayout>,
    cameras: Query<(&Camera, &GlobalTransform), Or<(With<EditorCamera>, With<PlanCamera>)>>,
    mut commands: MessageWriter<EditorCommand>,
) -> Result {
    if browser.dragging.is_none() {
        return Ok(());
    }
    let ctx = contexts.ctx_mut()?.clone();
    if !mouse.pressed(MouseButton::Left) {
        let asset = browser.dragging.take();
        if let (Some(asset), false) = (asset, ctx.is_pointer_over_egui()) {
            let floor_y = layouts.iter().next().map_or(-1.6, |l| l.0.floor_y);
            let at = cursor_ray(&window, cameras.iter()).and_then(|ray| {
                let t = (floor_y - ray.origin.y) / ray.direction.y;
                (t.is_finite() && t > 0.0).then(|| ray.origin + ray.direction * t)
            });
            commands.write(EditorCommand::Place { asset, at_m: at });
        }
    }
    if let Some(asset) = &browser.dragging {
        egui::Tooltip::always_open(
            ctx.clone(),
            egui::LayerId::background(),
            "drag-asset".into(),
            egui::PopupAnchor::Pointer,
        )
        .show(|ui| ui.label(format!("place {}", file_name(asset))));
    }
    Ok(())
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// A snapping toggle with its step.
fn snap_row(ui: &mut egui::Ui, label: &str, step: &mut Option<f32>, default: f32, unit: &str) {
    optional_row(
        ui,
        &format!("{label} snap"),
        step,
        default,
        0.001..=360.0,
        unit,
    );
}

/// A value that may be unset: a checkbox, and the value when set; whether it changed.
fn optional_row(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut Option<f32>,
    default: f32,
    range: std::ops::RangeInclusive<f32>,
    unit: &str,
) -> bool {
    let before = *value;
    ui.horizontal(|ui| {
        let mut on = value.is_some();
        ui.checkbox(&mut on, label);
        match (on, value.as_mut()) {
            (true, Some(v)) => {
                ui.add(
                    egui::DragValue::new(v)
                        .speed(0.01)
                        .range(range)
                        .suffix(unit),
                );
            }
            (true, None) => *value = Some(default),
            (false, _) => *value = None,
        }
    });
    *value != before
}

/// The selected piece's material override: colour, roughness and F0, each the asset's own until
/// set. A drag in a field or the colour picker is one edit.
fn material_fields(
    ui: &mut egui::Ui,
    index: usize,
    piece: &scene::Piece,
    commands: &mut MessageWriter<EditorCommand>,
) {
    let mut m = piece.material.clone().unwrap_or_default();
    let mut changed = false;
    ui.horizontal(|ui| {
        let mut on = m.base_colour.is_some();
        changed |= ui.checkbox(&mut on, "Colour").changed();
        match (on, m.base_colour.as_mut()) {
            (true, Some(c)) => {
                let mut rgb = [c[0], c[1], c[2]];
                if egui::color_picker::color_edit_button_rgb(ui, &mut rgb).changed() {
                    c[..3].copy_from_slice(&rgb);
                    changed = true;
                }
            }
            (true, None) => m.base_colour = Some([0.8, 0.8, 0.8, 1.0]),
            (false, _) => m.base_colour = None,
        }
    });
    changed |= optional_row(ui, "Roughness", &mut m.roughness, 0.5, 0.0..=1.0, "");
    changed |= optional_row(ui, "F0", &mut m.f0, 0.04, 0.0..=1.0, "");
    let material = (m != scene::MaterialOverride::default()).then_some(m);
    if changed && material != piece.material {
        commands.write(EditorCommand::Edit(editor::Command::SetMaterial {
            index,
            material,
            label: format!("Material of {}", piece.display_name()),
            merge: true,
        }));
    }
}

/// The selected piece's name and exact transform. Dragging a field moves the piece live; the
/// edit is made when the field is let go (one entry per drag, not per frame).
#[allow(
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn inspector(
    ui: &mut egui::Ui,
    doc: &editor::Document,
    index: usize,
    pieces: &mut Query<(
        &ScenePiece,
        &mut Transform,
        Has<FurnitureBounds>,
        Option<&FurnitureMissing>,
    )>,
    commands: &mut MessageWriter<EditorCommand>,
) {
    let piece = &doc.file().furniture[index];
    let mut name = piece.display_name();
    ui.horizontal(|ui| {
        ui.label("Name");
        let r = ui.text_edit_singleline(&mut name);
        if r.lost_focus() && name != piece.display_name() {
            commands.write(EditorCommand::Edit(editor::Command::Rename {
                index,
                name: name.clone(),
            }));
        }
    });
    ui.label(format!("Asset: {}", piece.asset.display()));
    let Some((_, mut transform, dressed, missing)) = pieces.iter_mut().find(|p| p.0.index == index)
    else {
        return;
    };
    if let Some(missing) = missing {
        ui.colored_label(
            egui::Color32::from_rgb(255, 160, 60),
            format!("missing: {}", missing.reason),
        );
    } else if !dressed {
        ui.label("reading the model…");
    }
    // The fields show the world's pose (live during a drag), in the file's units.
    let mut shown = piece.clone();
    Pose {
        translation: transform.translation,
        rotation: transform.rotation,
        scale: transform.scale,
    }
    .write_to(&mut shown);
    let mut edited = shown.clone();
    let mut commit = false;
    egui::Grid::new("transform").num_columns(4).show(ui, |ui| {
        let mut row = |ui: &mut egui::Ui, label: &str, v: &mut [f32; 3], speed: f64, unit: &str| {
            ui.label(label);
            for x in v.iter_mut() {
                let r = ui.add(
                    egui::DragValue::new(x)
                        .speed(speed)
                        .suffix(unit)
                        .max_decimals(4),
                );
                commit |= r.drag_stopped() || r.lost_focus();
            }
            ui.end_row();
        };
        row(ui, "Position", &mut edited.translation_m, 0.01, " m");
        row(ui, "Rotation", &mut edited.rotation_deg, 0.5, "°");
        row(ui, "Scale", &mut edited.scale, 0.01, "");
    });
    let pose = Pose::of(&edited);
    if edited != shown {
        // Live: the world only.
        *transform = Transform {
            translation: pose.translation,
            rotation: pose.rotation,
            scale: pose.scale,
        };
    }
    ui.label("Material");
    material_fields(ui, index, piece, commands);
    let in_file = Pose::of(piece);
    if commit && pose != in_file {
        commands.write(EditorCommand::Edit(editor::Command::SetPose {
            index,
            pose,
            label: format!("Edit {}", piece.display_name()),
        }));
    }
}

/// The lights: a list to pick from, the picked light's fields (live while dragged, one edit when
/// let go), add and re-fit.
fn lights_panel(
    ui: &mut egui::Ui,
    document: &EditorDocument,
    selection: &Selection,
    lights: &mut Query<(&SceneLight, &mut SgLight, &mut Transform), Without<ScenePiece>>,
    panel: &mut LightPanel,
    commands: &mut MessageWriter<EditorCommand>,
) {
    let Some(file) = document.lights() else {
        ui.label("No lights yet.");
        return;
    };
    for (index, record) in file.lights.iter().enumerate() {
        let [x, y, z] = record.position_m;
        let text = format!(
            "Light {}  ({x:.2}, {y:.2}, {z:.2}) m{}",
            index + 1,
            if record.enabled { "" } else { "  (off)" }
        );
        let selected = selection.light() == Some(index);
        if ui.selectable_label(selected, text).clicked() {
            commands.write(EditorCommand::Select(Some(Selected::Light(index))));
        }
    }
    ui.label(match &file.ambient {
        lighting::Ambient::Constant(c) => {
            format!("Ambient ({:.3}, {:.3}, {:.3})", c[0], c[1], c[2])
        }
        lighting::Ambient::Sh2(_) => "Ambient: 2nd-order spherical harmonics".into(),
    });
    ui.horizontal(|ui| {
        if ui.button("Add light").clicked() {
            commands.write(EditorCommand::AddLight);
        }
        if ui.button("Re-fit").clicked() {
            commands.write(EditorCommand::RefitLights {
                max_lights: panel.max_lights,
            });
        }
        ui.add(
            egui::DragValue::new(&mut panel.max_lights)
                .range(1..=8)
                .prefix("at most "),
        );
    });
    let Some(index) = selection.light() else {
        return;
    };
    let Some(in_file) = file.lights.get(index) else {
        return;
    };
    let Some((_, mut light, mut transform)) = lights.iter_mut().find(|l| l.0.index == index) else {
        return;
    };
    let shown = light.to_record(&transform);
    let mut edited = shown.clone();
    let name = format!("light {}", index + 1);
    let mut commit: Option<(String, bool)> = None;
    if ui.checkbox(&mut edited.enabled, "On").changed() {
        let verb = if edited.enabled {
            "Switch on"
        } else {
            "Switch off"
        };
        commit = Some((format!("{verb} {name}"), false));
    }
    // Colour as a hue picked in the picker and an intensity: the brightest channel.
    let peak = edited.colour.iter().copied().fold(0.0, f64::max);
    let mut hue = if peak > 0.0 {
        edited.colour.map(|c| (c / peak) as f32)
    } else {
        [1.0; 3]
    };
    let mut intensity = peak;
    let mut field_done = false;
    egui::Grid::new("light").num_columns(4).show(ui, |ui| {
        ui.label("Colour");
        if egui::color_picker::color_edit_button_rgb(ui, &mut hue).changed() {
            commit = Some((format!("Colour of {name}"), true));
        }
        ui.end_row();
        let mut field = |ui: &mut egui::Ui, v: &mut f64, speed: f64, range, unit: &str| {
            let r = ui.add(
                egui::DragValue::new(v)
                    .speed(speed)
                    .range(range)
                    .suffix(unit)
                    .max_decimals(4),
            );
            field_done |= r.drag_stopped() || r.lost_focus();
        };
        ui.label("Intensity");
        field(ui, &mut intensity, 0.01, 0.0..=1e4, "");
        ui.end_row();
        ui.label("Position");
        for x in edited.position_m.iter_mut() {
            field(ui, x, 0.01, -1e3..=1e3, " m");
        }
        ui.end_row();
        ui.label("Sharpness");
        field(ui, &mut edited.sharpness, 0.05, 0.0..=1e4, "");
        ui.end_row();
        ui.label("Decay");
        field(ui, &mut edited.decay, 0.01, 0.0..=4.0, "");
        ui.end_row();
    });
    edited.colour = hue.map(|c| f64::from(c) * intensity);
    if edited != shown {
        // Live: the world only, until the field is let go.
        let (l, t) = SgLight::from_record(&edited);
        *light = l;
        *transform = t;
    }
    if field_done && commit.is_none() {
        commit = Some((format!("Edit {name}"), false));
    }
    // The world holds lights in f32: the file's light differs when it differs there.
    if let Some((label, merge)) = commit
        && SgLight::from_record(&edited) != SgLight::from_record(in_file)
    {
        commands.write(EditorCommand::Edit(editor::Command::SetLight {
            index,
            light: edited,
            label,
            merge,
        }));
    }
}

/// The group window; whether it is done (saved, placed or cancelled).
fn group_window(
    ctx: &egui::Context,
    group: &mut GroupPrompt,
    doc: Option<&editor::Document>,
    layout: Option<&room::Layout>,
    commands: &mut MessageWriter<EditorCommand>,
) -> bool {
    let mut done = false;
    let title = if group.save {
        "Save pieces as a group"
    } else {
        "Place a group"
    };
    egui::Window::new(title).collapsible(false).show(ctx, |ui| {
        if group.save {
            let pieces = doc.map(|d| d.file().furniture.as_slice()).unwrap_or(&[]);
            for (piece, picked) in pieces.iter().zip(group.picked.iter_mut()) {
                ui.checkbox(picked, piece.display_name());
            }
            ui.label("Positions are kept from the wall nearest to the pieces, and the floor.");
        } else {
            let ahead = "the wall ahead of the camera";
            let name = |i: usize| {
                let length = layout.map_or(0.0, |l| {
                    let (a, b) = l.wall(i);
                    a.distance(b)
                });
                format!("wall {} ({length:.2} m)", i + 1)
            };
            egui::ComboBox::from_label("against")
                .selected_text(group.wall.map_or(ahead.to_owned(), name))
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut group.wall, None, ahead);
                    for i in 0..layout.map_or(0, |l| l.walls.len()) {
                        ui.selectable_value(&mut group.wall, Some(i), name(i));
                    }
                });
        }
        ui.horizontal(|ui| {
            ui.label("File");
            ui.text_edit_singleline(&mut group.path);
        });
        ui.horizontal(|ui| {
            let verb = if group.save { "Save" } else { "Place" };
            if ui.button(verb).clicked() && !group.path.trim().is_empty() {
                let path = PathBuf::from(group.path.trim());
                commands.write(if group.save {
                    let pieces = (0..group.picked.len())
                        .filter(|&i| group.picked[i])
                        .collect();
                    EditorCommand::SaveGroup { pieces, path }
                } else {
                    EditorCommand::PlaceGroup {
                        path,
                        wall: group.wall,
                    }
                });
                done = true;
            }
            if ui.button("Cancel").clicked() {
                done = true;
            }
        });
    });
    done
}

/// What the room is drawn as, and the user's choice: the layout's planes, the depth mesh, or
/// auto (the planes when the layout is plausible). A change is one edit, saved in the scene.
/// What goes: the scene's own mask file (white = remove, in the bundle photo's frame), with
/// the network's or instead of it, or the network's alone; each change one edit.
fn removal_panel(
    ui: &mut egui::Ui,
    file: Option<&scene::SceneFile>,
    (path, replaces): &mut (String, bool),
    painter: &mut crate::paint::MaskPainter,
    commands: &mut MessageWriter<EditorCommand>,
) {
    let Some(file) = file else {
        return;
    };
    ui.heading("Removal");
    if ui
        .button("Draw the mask…")
        .on_hover_text("brush, box or a click on an object, over the photograph (M)")
        .clicked()
    {
        painter.open = true;
    }
    ui.label(match &file.mask {
        Some(m) if file.mask_replaces => format!("What goes: {} alone", m.display()),
        Some(m) => format!("What goes: {} and the network's clutter", m.display()),
        None => "What goes: the network's clutter".to_owned(),
    });
    ui.horizontal(|ui| {
        ui.label("Mask");
        ui.text_edit_singleline(path)
            .on_hover_text("a PNG of the photo's aspect, white where things go");
    });
    ui.checkbox(replaces, "instead of the network's");
    ui.horizontal(|ui| {
        if ui
            .add_enabled(!path.trim().is_empty(), egui::Button::new("Empty with it"))
            .on_hover_text("the room is filled again behind what the mask marks; one edit")
            .clicked()
        {
            commands.write(EditorCommand::Edit(editor::Command::SetMask {
                mask: Some(PathBuf::from(path.trim())),
                replaces: *replaces,
            }));
        }
        if ui
            .add_enabled(file.mask.is_some(), egui::Button::new("Network's only"))
            .clicked()
        {
            commands.write(EditorCommand::Edit(editor::Command::SetMask {
                mask: None,
                replaces: false,
            }));
        }
    });
}

fn geometry_panel(
    ui: &mut egui::Ui,
    asked: Option<room::Geometry>,
    used: Option<&room::GeometryChoice>,
    commands: &mut MessageWriter<EditorCommand>,
) {
    let Some(asked) = asked else {
        return;
    };
    if let Some(used) = used {
        ui.label(format!(
            "Drawn as {}",
            match used.used {
                room::Geometry::Planar => "the layout's planes",
                _ => "the depth mesh",
            }
        ))
        .on_hover_text(&used.reason);
    }
    ui.horizontal(|ui| {
        for (g, label, hover) in [
            (
                room::Geometry::Auto,
                "Auto",
                "the planes when the layout is plausible",
            ),
            (
                room::Geometry::Planar,
                "Planes",
                "floor, ceiling and walls: flat, closed, exact",
            ),
            (
                room::Geometry::Depth,
                "Depth mesh",
                "the network's depth: keeps what stands in the room, bumpy",
            ),
        ] {
            if ui
                .selectable_label(asked == g, label)
                .on_hover_text(hover)
                .clicked()
                && asked != g
            {
                commands.write(EditorCommand::Edit(editor::Command::SetGeometry(g)));
            }
        }
    });
}

/// The layout's fields: heights, corners (each removable), a split per wall, the doors and
/// windows, and a reset to the room's own layout (`RoomSource::automatic`). Every change is a `SetLayout`; a
/// drag on a field is one edit.
fn layout_panel(
    ui: &mut egui::Ui,
    layout: Option<&room::Layout>,
    corrected: bool,
    from_lines: bool,
    wall: &mut usize,
    commands: &mut MessageWriter<EditorCommand>,
) {
    use editor::layout as ops;
    let Some(layout) = layout else {
        ui.label("No room yet.");
        return;
    };
    let mut send = |l: Option<room::Layout>, label: &str| {
        if let Some(l) = l {
            commands.write(EditorCommand::Edit(editor::Command::SetLayout {
                layout: Some(l),
                label: label.into(),
                merge: true,
            }));
        }
    };
    ui.label(format!(
        "{} walls{}{}",
        layout.walls.len(),
        if layout.manhattan { " (Manhattan)" } else { "" },
        if corrected {
            ", corrected"
        } else if from_lines {
            ", from the photo's lines"
        } else {
            ", as fitted"
        }
    ));
    ui.weak("Drag corners and walls in the Top view.");
    let (mut floor, mut ceiling) = (layout.floor_y, layout.ceiling_y);
    ui.horizontal(|ui| {
        ui.label("Floor");
        let a = ui.add(egui::DragValue::new(&mut floor).speed(0.01).suffix(" m"));
        ui.label("Ceiling");
        let b = ui.add(egui::DragValue::new(&mut ceiling).speed(0.01).suffix(" m"));
        if a.changed() || b.changed() {
            send(ops::set_heights(layout, floor, ceiling), "Set heights");
        }
    });
    egui::CollapsingHeader::new("Corners")
        .id_salt("layout-corners")
        .show(ui, |ui| {
            for (i, c) in layout.walls.iter().enumerate() {
                let (mut x, mut z) = (c.x, c.y);
                ui.horizontal(|ui| {
                    ui.label(format!("{}", i + 1));
                    let a = ui.add(egui::DragValue::new(&mut x).speed(0.01).prefix("x "));
                    let b = ui.add(egui::DragValue::new(&mut z).speed(0.01).prefix("z "));
                    if a.changed() || b.changed() {
                        let label = format!("Move corner {}", i + 1);
                        send(ops::move_corner(layout, i, Vec2::new(x, z)), &label);
                    }
                    if ui
                        .small_button("split →")
                        .on_hover_text("Add a corner in the middle of the wall to the next corner")
                        .clicked()
                    {
                        send(ops::split_wall(layout, i), "Add a corner");
                    }
                    if ui
                        .small_button("✕")
                        .on_hover_text("Remove this corner")
                        .clicked()
                    {
                        send(ops::remove_corner(layout, i), "Remove a corner");
                    }
                });
            }
        });
    egui::CollapsingHeader::new(format!("Doors and windows ({})", layout.openings.len()))
        .id_salt("layout-openings")
        .show(ui, |ui| {
            for (k, o) in layout.openings.iter().enumerate() {
                let kind = match o.kind {
                    room::OpeningKind::Door => "door",
                    room::OpeningKind::Window => "window",
                };
                ui.horizontal(|ui| {
                    ui.label(format!(
                        "{kind} on wall {}, {:.2}–{:.2} m, {:.2}–{:.2} m high",
                        o.wall + 1,
                        o.along_m[0],
                        o.along_m[1],
                        o.bottom_y - layout.floor_y,
                        o.top_y - layout.floor_y
                    ));
                    if ui.small_button("✕").clicked() {
                        let mut l = layout.clone();
                        l.openings.remove(k);
                        send(ops::checked(l), "Remove an opening");
                    }
                });
            }
            let n = layout.walls.len().max(1);
            *wall = (*wall).min(n - 1);
            ui.horizontal(|ui| {
                ui.label("On wall");
                ui.add(
                    egui::DragValue::new(wall)
                        .range(0..=n - 1)
                        .custom_formatter(|v, _| format!("{}", v as usize + 1)),
                );
                if ui.button("Add door").clicked() {
                    send(
                        ops::add_opening(layout, *wall, room::OpeningKind::Door),
                        "Add a door",
                    );
                }
                if ui.button("Add window").clicked() {
                    send(
                        ops::add_opening(layout, *wall, room::OpeningKind::Window),
                        "Add a window",
                    );
                }
            });
        });
    if corrected && ui.button("Back to the layout as found").clicked() {
        commands.write(EditorCommand::Edit(editor::Command::SetLayout {
            layout: None,
            label: "Reset the layout".into(),
            merge: false,
        }));
    }
}

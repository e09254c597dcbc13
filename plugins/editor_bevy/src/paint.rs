//! The mask painter: what goes, drawn over the photograph (the Removal panel's "Draw the
//! mask…", or `M`).
//!
//! The window shows the bundle's photo with what goes over it in blue. It starts from what the
//! last removal took away before the user's marks grew (`removal::bundle::what_goes`: the
//! network's suggestion, and the scene's own mask). Three tools mark pixels to go or to stay:
//! a **brush** round in the room (`removal::draft`, its radius in degrees), a **box**, and a
//! **click** on an object, which selects its region from the photo's colours and edges
//! (`removal::select`, GrabCut; a box can do the same with "Cut out"). Each stroke, box or click
//! can be stepped back. **Apply** saves the drawing beside the scene as
//! `NAME.mask-HASH.png` (named by its pixels: a drawing is never overwritten, so undoing
//! returns to a file that is still there) and sets it as the scene's only mask, one edit
//! ([`editor::Command::SetMask`]); the pipeline then empties the room with it off the frame, and
//! the room is re-textured when it is done. Preparing the drawing and selecting run on Bevy's
//! `AsyncComputeTaskPool`, polled once a frame.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, futures::check_ready};
use bevy_egui::input::EguiWantsInput;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use pano::{Bundle, Plane};
use pano_bevy::SignalsReady;
use removal::bundle::UserMask;
use removal::draft::{Mark, MaskDraft};
use removal::select::Seed;
use scene_bevy::SignalSource;

use crate::pipeline::Pipeline;
use crate::{EditorCommand, EditorDocument, EditorLog, EditorSystems};

pub(crate) fn plugin(app: &mut App) {
    app.init_resource::<MaskPainter>()
        .add_systems(
            Update,
            (
                toggle.in_set(EditorSystems::Input),
                (follow_signals, prepare, collect)
                    .chain()
                    .after(EditorSystems::Sync),
            ),
        )
        .add_systems(EguiPrimaryContextPass, painter_window);
}

/// The widest the photo and the marks are shown, pixels.
pub const SHOWN_WIDTH: u32 = 1024;
/// The colour the marks are drawn in, and its opacity: a blue, which rooms (warm woods, beige
/// walls, red quilts) seldom are.
const MARK_COLOUR: [u8; 4] = [40, 110, 255, 120];

/// What a drag or a click on the photo does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PaintTool {
    #[default]
    Brush,
    Box,
    Click,
}

/// The painter's state: its window, its tools, and the drawing.
#[derive(Resource)]
pub struct MaskPainter {
    pub open: bool,
    pub tool: PaintTool,
    /// Marking what goes (else what stays).
    pub remove: bool,
    pub radius_deg: f32,
    /// A box selects the object in it (GrabCut) instead of marking all of it.
    pub cut_out: bool,
    /// The signals the drawing is over: their folder and bundle.
    source: Option<(PathBuf, Arc<Bundle>)>,
    drawing: Option<Drawing>,
    preparing: Option<Task<Result<Started, String>>>,
    selecting: Option<Task<(Mark, Plane<bool>)>>,
    /// A drag under way: where it started and where it was last, in draft pixels.
    drag: Option<([f32; 2], [f32; 2])>,
    /// What went wrong last, shown in the window.
    problem: Option<String>,
}

impl Default for MaskPainter {
    fn default() -> Self {
        MaskPainter {
            open: false,
            tool: PaintTool::Brush,
            remove: true,
            radius_deg: 2.0,
            cut_out: true,
            source: None,
            drawing: None,
            preparing: None,
            selecting: None,
            drag: None,
            problem: None,
        }
    }
}

/// The photo at the draft's size and the draft it starts as.
type Started = (Plane<[u8; 3]>, MaskDraft);

/// The photo at the draft's size (what a click selects in), the drawing, and their textures.
struct Drawing {
    photo: Arc<Plane<[u8; 3]>>,
    draft: MaskDraft,
    textures: Option<(egui::TextureHandle, egui::TextureHandle)>,
}

impl MaskPainter {
    fn mark(&self) -> Mark {
        if self.remove {
            Mark::Remove
        } else {
            Mark::Keep
        }
    }

    /// What the painter is computing off the frame, if anything.
    pub fn busy(&self) -> Option<&'static str> {
        if self.preparing.is_some() {
            Some("preparing the mask")
        } else if self.selecting.is_some() {
            Some("selecting")
        } else {
            None
        }
    }

    /// The share of the photo the drawing marks, when there is one.
    pub fn share(&self) -> Option<f64> {
        self.drawing.as_ref().map(|d| d.draft.share())
    }
}

/// `M` opens and closes the painter, `Esc` closes it (when no text field has the keyboard).
fn toggle(
    keys: Res<ButtonInput<KeyCode>>,
    egui: Option<Res<EguiWantsInput>>,
    mut painter: ResMut<MaskPainter>,
) {
    let typing = egui.is_some_and(|e| e.wants_any_keyboard_input());
    let ctrl = keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]);
    if typing || ctrl {
        return;
    }
    if keys.just_pressed(KeyCode::KeyM) || painter.open && keys.just_pressed(KeyCode::Escape) {
        painter.open = !painter.open;
        painter.drag = None;
    }
}

/// Whether the painter is closed: while it is open, its keys are its own (the editor's
/// shortcuts wait).
pub fn painter_closed(painter: Res<MaskPainter>) -> bool {
    !painter.open
}

/// The painter's keys: `B` brush, `X` box, `O` object, `K` keep or remove, `[` and `]` the
/// brush's radius, Ctrl+Z a step back.
fn keys(ctx: &egui::Context, painter: &mut MaskPainter) {
    if ctx.egui_wants_keyboard_input() {
        return;
    }
    let (brush, boxed, object, keep, smaller, larger, back) = ctx.input(|i| {
        let p = |k| i.key_pressed(k);
        (
            p(egui::Key::B),
            p(egui::Key::X),
            p(egui::Key::O),
            p(egui::Key::K),
            p(egui::Key::OpenBracket),
            p(egui::Key::CloseBracket),
            i.modifiers.command && p(egui::Key::Z),
        )
    });
    for (pressed, tool) in [
        (brush, PaintTool::Brush),
        (boxed, PaintTool::Box),
        (object, PaintTool::Click),
    ] {
        if pressed {
            painter.tool = tool;
        }
    }
    if keep {
        painter.remove = !painter.remove;
    }
    if smaller || larger {
        let factor = if larger { 1.25 } else { 0.8 };
        painter.radius_deg = (painter.radius_deg * factor).clamp(MIN_RADIUS_DEG, MAX_RADIUS_DEG);
    }
    if back && let Some(d) = painter.drawing.as_mut() {
        d.draft.back();
    }
}

/// The brush's radius, degrees: from a fine edge to a wall at once.
const MIN_RADIUS_DEG: f32 = 0.2;
const MAX_RADIUS_DEG: f32 = 20.0;

/// New signals: the drawing stays when they are of the same photo (the room emptied again with
/// it), and starts again for another.
fn follow_signals(mut signals: MessageReader<SignalsReady>, mut painter: ResMut<MaskPainter>) {
    for s in signals.read() {
        let size = |b: &Bundle| b.rgb.as_ref().map(Plane::size);
        let same = painter
            .source
            .as_ref()
            .is_some_and(|(dir, old)| *dir == s.dir && size(old) == size(&s.bundle));
        if !same {
            painter.drawing = None;
            painter.preparing = None;
            painter.selecting = None;
        }
        painter.source = Some((s.dir.clone(), s.bundle.clone()));
    }
}

/// Starts preparing the drawing when the painter is open without one.
fn prepare(mut painter: ResMut<MaskPainter>, pipeline: Res<Pipeline>) {
    if !painter.open || painter.drawing.is_some() || painter.preparing.is_some() {
        return;
    }
    let Some((dir, bundle)) = painter.source.clone() else {
        return;
    };
    let user = match &pipeline.read {
        Some(SignalSource::Bundle(_, user)) => user.clone(),
        _ => None,
    };
    painter.problem = None;
    let task = AsyncComputeTaskPool::get().spawn(async move { start(&dir, &bundle, user) });
    painter.preparing = Some(task);
}

/// The photo at the draft's size and the draft, started from what the last removal took away.
fn start(dir: &Path, bundle: &Bundle, user: Option<UserMask>) -> Result<Started, String> {
    let rgb = bundle.rgb.as_ref().ok_or("the signals have no photo")?;
    let (w, _) = MaskDraft::size_for(rgb.width(), rgb.height());
    let photo =
        pano::preview::preview(bundle, pano::Signal::Rgb, w).ok_or("the signals have no photo")?;
    let (w, h) = photo.size();
    let start = removal::bundle::what_goes(dir, bundle, user.as_ref())
        .map_err(|e| e.to_string())?
        .map(|m| m.map(|&v| f32::from(u8::from(v))));
    Ok((photo, MaskDraft::new(w, h, start.as_ref())))
}

/// Takes in a finished preparation or selection.
fn collect(mut painter: ResMut<MaskPainter>, mut log: ResMut<EditorLog>) {
    if let Some(task) = painter.preparing.as_mut()
        && let Some(outcome) = check_ready(task)
    {
        painter.preparing = None;
        match outcome {
            Ok((photo, draft)) => {
                painter.drawing = Some(Drawing {
                    photo: Arc::new(photo),
                    draft,
                    textures: None,
                });
            }
            Err(reason) => {
                log.say(format!("the mask painter cannot start: {reason}"));
                painter.problem = Some(reason);
            }
        }
    }
    if let Some(task) = painter.selecting.as_mut()
        && let Some((mark, region)) = check_ready(task)
    {
        painter.selecting = None;
        if let Some(drawing) = painter.drawing.as_mut() {
            if region.data().iter().any(|&m| m) {
                drawing.draft.checkpoint();
                drawing.draft.region(&region, mark);
            } else {
                log.say("nothing was found there: mark it with the brush or a box");
            }
        }
    }
}

/// Selects the object at `seed` (draft pixels) off the frame.
fn select(painter: &mut MaskPainter, seed: Seed) {
    let Some(drawing) = &painter.drawing else {
        return;
    };
    let (photo, mark) = (drawing.photo.clone(), painter.mark());
    let task = AsyncComputeTaskPool::get()
        .spawn(async move { (mark, removal::select::select(&photo, seed)) });
    painter.selecting = Some(task);
}

/// Saves the drawing beside the scene at `scene_path` (named by its pixels) and returns where.
pub fn save_beside(draft: &MaskDraft, scene_path: &Path) -> Result<PathBuf, String> {
    let stem = scene_path
        .file_stem()
        .map_or_else(|| "scene".into(), |s| s.to_string_lossy());
    let dir = scene_path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let path = dir.join(draft.file_name(&stem));
    if !path.is_file() {
        draft.save(&path).map_err(|e| e.to_string())?;
    }
    Ok(path)
}

fn painter_window(
    mut contexts: EguiContexts,
    mut painter: ResMut<MaskPainter>,
    document: Res<EditorDocument>,
    pipeline: Res<Pipeline>,
    mut log: ResMut<EditorLog>,
    mut commands: MessageWriter<EditorCommand>,
) -> Result {
    if !painter.open {
        return Ok(());
    }
    let ctx = contexts.ctx_mut()?.clone();
    let mut open = true;
    egui::Window::new("What goes")
        .open(&mut open)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
        .show(&ctx, |ui| {
            keys(&ctx, &mut painter);
            tools(ui, &mut painter);
            let Some(shown) = show_photo(ui, &ctx, &mut painter) else {
                if let Some(problem) = &painter.problem {
                    ui.colored_label(egui::Color32::LIGHT_RED, problem);
                } else {
                    ui.horizontal(|ui| {
                        ui.spinner();
                        ui.label("preparing the photo and the mask…");
                    });
                }
                return;
            };
            interact(ui, &shown, &mut painter);
            ui.horizontal(|ui| {
                if let Some(share) = painter.share() {
                    ui.label(format!("{:.1} % goes", 100.0 * share));
                }
                if let Some(what) = painter.busy() {
                    ui.spinner();
                    ui.label(format!("{what}…"));
                }
                if let Some(running) = &pipeline.running {
                    ui.spinner();
                    ui.label(running);
                }
            });
            ui.horizontal(|ui| {
                let can_back = painter
                    .drawing
                    .as_ref()
                    .is_some_and(|d| d.draft.can_go_back());
                if ui
                    .add_enabled(can_back, egui::Button::new("Step back"))
                    .on_hover_text("Ctrl+Z: the last stroke, box or selection, undone")
                    .clicked()
                    && let Some(d) = painter.drawing.as_mut()
                {
                    d.draft.back();
                }
                if ui.button("Clear").clicked()
                    && let Some(d) = painter.drawing.as_mut()
                {
                    d.draft.checkpoint();
                    d.draft.clear();
                }
                if ui
                    .button("Start again")
                    .on_hover_text("from what the last removal took away")
                    .clicked()
                {
                    painter.drawing = None;
                }
                let can_apply = document.doc.is_some() && pipeline.running.is_none();
                let apply = ui
                    .add_enabled(can_apply, egui::Button::new("Apply"))
                    .on_hover_text(
                        "saved beside the scene and used as its only mask; the room is emptied \
                         again with it (one edit: Ctrl+Z returns to the mask before)",
                    );
                let enter = !ctx.egui_wants_keyboard_input()
                    && ui.input(|i| i.key_pressed(egui::Key::Enter));
                if (apply.clicked() || enter && can_apply)
                    && let (Some(doc), Some(d)) = (document.doc.as_ref(), painter.drawing.as_ref())
                {
                    match save_beside(&d.draft, &doc.scene().path) {
                        Ok(path) => {
                            log.say(format!("mask drawn: {}", path.display()));
                            commands.write(EditorCommand::Edit(editor::Command::SetMask {
                                mask: Some(path),
                                replaces: true,
                            }));
                        }
                        Err(reason) => log.say(format!("the mask was not saved: {reason}")),
                    }
                }
            });
        });
    if !open {
        painter.open = false;
        painter.drag = None;
    }
    Ok(())
}

/// The tool, mark and brush controls.
fn tools(ui: &mut egui::Ui, painter: &mut MaskPainter) {
    ui.horizontal(|ui| {
        ui.selectable_value(&mut painter.tool, PaintTool::Brush, "Brush")
            .on_hover_text("B: drag to paint; round in the room, its radius in degrees ([ and ])");
        ui.selectable_value(&mut painter.tool, PaintTool::Box, "Box")
            .on_hover_text("X: drag a box");
        ui.selectable_value(&mut painter.tool, PaintTool::Click, "Object")
            .on_hover_text("O: click an object: its region is found from colours and edges");
        ui.separator();
        ui.selectable_value(&mut painter.remove, true, "Remove")
            .on_hover_text("K: remove or keep");
        ui.selectable_value(&mut painter.remove, false, "Keep")
            .on_hover_text("K: remove or keep");
        ui.separator();
        match painter.tool {
            PaintTool::Brush => {
                ui.add(
                    egui::Slider::new(&mut painter.radius_deg, MIN_RADIUS_DEG..=MAX_RADIUS_DEG)
                        .logarithmic(true)
                        .suffix("°")
                        .text("radius"),
                );
            }
            PaintTool::Box => {
                ui.checkbox(&mut painter.cut_out, "Cut out")
                    .on_hover_text("only the object in the box, not all of it");
            }
            PaintTool::Click => {}
        }
    });
}

/// Where the photo is shown: its rectangle on screen and the draft's size.
struct Shown {
    rect: egui::Rect,
    draft: (u32, u32),
}

impl Shown {
    /// The draft pixel under screen point `p`.
    fn to_draft(&self, p: egui::Pos2) -> [f32; 2] {
        let u = (p - self.rect.min) / self.rect.size();
        [u.x * self.draft.0 as f32, u.y * self.draft.1 as f32]
    }

    fn to_screen(&self, d: [f32; 2]) -> egui::Pos2 {
        self.rect.min
            + egui::vec2(
                d[0] / self.draft.0 as f32 * self.rect.width(),
                d[1] / self.draft.1 as f32 * self.rect.height(),
            )
    }
}

/// Shows the photo and the marks over it (uploading what changed), or `None` while there is
/// no drawing yet.
fn show_photo(ui: &mut egui::Ui, ctx: &egui::Context, painter: &mut MaskPainter) -> Option<Shown> {
    let drawing = painter.drawing.as_mut()?;
    let (w, h) = drawing.draft.mask().size();
    let (sw, sh) = (w.min(SHOWN_WIDTH), (h * w.min(SHOWN_WIDTH) / w).max(1));
    let changed = drawing.draft.take_changed();
    let textures = drawing.textures.get_or_insert_with(|| {
        let photo = shrink_rgb(&drawing.photo, sw, sh);
        let photo = ctx.load_texture("mask-photo", photo, egui::TextureOptions::LINEAR);
        let marks = marks_image(drawing.draft.mask(), [0, 0, sw, sh], (sw, sh));
        let marks = ctx.load_texture("mask-marks", marks, egui::TextureOptions::NEAREST);
        (photo, marks)
    });
    if let Some(r) = changed {
        // The changed rectangle, in shown pixels.
        let shown = [
            r[0] * sw / w,
            r[1] * sh / h,
            (r[2] * sw).div_ceil(w).min(sw),
            (r[3] * sh).div_ceil(h).min(sh),
        ];
        if shown[2] > shown[0] && shown[3] > shown[1] {
            let image = marks_image(drawing.draft.mask(), shown, (sw, sh));
            textures.1.set_partial(
                [shown[0] as usize, shown[1] as usize],
                image,
                egui::TextureOptions::NEAREST,
            );
        }
    }
    // As wide as the screen allows, at most the widest shown (a small photo is enlarged).
    let width = (ctx.content_rect().width() - 80.0).clamp(240.0, SHOWN_WIDTH as f32);
    let size = egui::vec2(width, width * sh as f32 / sw as f32);
    let (rect, _) = ui.allocate_exact_size(size, egui::Sense::hover());
    let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
    ui.painter()
        .image(textures.0.id(), rect, uv, egui::Color32::WHITE);
    ui.painter()
        .image(textures.1.id(), rect, uv, egui::Color32::WHITE);
    Some(Shown {
        rect,
        draft: (w, h),
    })
}

/// Pointer input over the photo, as marks; the brush's outline and the box being dragged.
fn interact(ui: &mut egui::Ui, shown: &Shown, painter: &mut MaskPainter) {
    let response = ui.interact(
        shown.rect,
        ui.id().with("mask-photo"),
        egui::Sense::click_and_drag(),
    );
    let pointer = response
        .interact_pointer_pos()
        .or_else(|| response.hover_pos());
    let radius = painter.radius_deg.to_radians();
    let mark = painter.mark();
    let at = pointer.map(|p| shown.to_draft(p));
    // A drag starts where the button went down, not where it had moved to when egui saw a drag.
    let origin = ui
        .input(|i| i.pointer.press_origin())
        .map(|p| shown.to_draft(p))
        .or(at);
    match painter.tool {
        PaintTool::Brush => {
            if let Some(p) = at {
                outline(ui, shown, p, radius);
            }
            if let (Some(drawing), Some(p)) = (painter.drawing.as_mut(), at) {
                if response.drag_started() || response.clicked() {
                    let o = origin.unwrap_or(p);
                    drawing.draft.checkpoint();
                    drawing.draft.stroke(o, p, radius, mark);
                    painter.drag = Some((o, p));
                } else if response.dragged()
                    && let Some((from, last)) = painter.drag
                {
                    drawing.draft.stroke(last, p, radius, mark);
                    painter.drag = Some((from, p));
                }
            }
            if response.drag_stopped() {
                painter.drag = None;
            }
        }
        PaintTool::Box => {
            if let Some(p) = at {
                if response.drag_started() {
                    painter.drag = Some((origin.unwrap_or(p), p));
                } else if response.dragged()
                    && let Some((from, _)) = painter.drag
                {
                    painter.drag = Some((from, p));
                }
            }
            if let Some((from, to)) = painter.drag {
                let rect = egui::Rect::from_two_pos(shown.to_screen(from), shown.to_screen(to));
                let stroke = egui::Stroke::new(1.5, egui::Color32::YELLOW);
                ui.painter()
                    .rect_stroke(rect, 0.0, stroke, egui::StrokeKind::Middle);
            }
            if response.drag_stopped()
                && let Some((from, to)) = painter.drag.take()
            {
                if painter.cut_out {
                    select(painter, Seed::Box { min: from, max: to });
                } else if let Some(drawing) = painter.drawing.as_mut() {
                    drawing.draft.checkpoint();
                    drawing.draft.rect(from, to, mark);
                }
            }
        }
        PaintTool::Click => {
            if response.clicked()
                && let Some(p) = at
                && painter.selecting.is_none()
            {
                select(painter, Seed::Click { x: p[0], y: p[1] });
            }
        }
    }
}

/// The brush's outline at draft pixel `p`: its disc on the sphere, as the panorama shows it.
fn outline(ui: &egui::Ui, shown: &Shown, p: [f32; 2], radius: f32) {
    use std::f32::consts::PI;
    let (w, h) = (shown.draft.0 as f32, shown.draft.1 as f32);
    let latitude = (0.5 - p[1] / h) * PI;
    let centre = Vec3::new(latitude.cos(), 0.0, latitude.sin());
    // A circle of angular radius `radius` around the centre, walked and projected back.
    let side = Vec3::Y;
    let up = centre.cross(side);
    let points: Vec<egui::Pos2> = (0..=48)
        .map(|k| {
            let t = k as f32 / 48.0 * 2.0 * PI;
            let d = centre * radius.cos() + (side * t.cos() + up * t.sin()) * radius.sin();
            let lon = d.y.atan2(d.x);
            let lat = d.z.clamp(-1.0, 1.0).asin();
            let x = p[0] + lon / (2.0 * PI) * w;
            let y = (0.5 - lat / PI) * h;
            shown.to_screen([x, y])
        })
        .collect();
    let stroke = egui::Stroke::new(1.0, egui::Color32::WHITE);
    ui.painter()
        .with_clip_rect(shown.rect)
        .add(egui::Shape::line(points, stroke));
}

/// `photo` shrunk to `w × h` as an egui image.
fn shrink_rgb(photo: &Plane<[u8; 3]>, w: u32, h: u32) -> egui::ColorImage {
    let (pw, ph) = photo.size();
    let bytes: Vec<u8> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .flat_map(|(x, y)| photo.get(x * pw / w, y * ph / h))
        .collect();
    egui::ColorImage::from_rgb([w as usize, h as usize], &bytes)
}

/// The marks of `mask` over the shown rectangle `r` (shown pixels of a `shown`-sized view), in
/// [`MARK_COLOUR`].
fn marks_image(mask: &Plane<bool>, r: [u32; 4], shown: (u32, u32)) -> egui::ColorImage {
    let (w, h) = mask.size();
    let bytes: Vec<u8> = (r[1]..r[3])
        .flat_map(|y| (r[0]..r[2]).map(move |x| (x, y)))
        .flat_map(|(x, y)| {
            let m = mask.get(
                ((2 * x + 1) * w / (2 * shown.0)).min(w - 1),
                ((2 * y + 1) * h / (2 * shown.1)).min(h - 1),
            );
            if m { MARK_COLOUR } else { [0; 4] }
        })
        .collect();
    egui::ColorImage::from_rgba_unmultiplied(
        [(r[2] - r[0]) as usize, (r[3] - r[1]) as usize],
        &bytes,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A drawing is saved beside the scene under a name of its pixels: the same drawing is the
    /// same file (written once), another drawing another file, and the first stays.
    #[test]
    fn drawings_are_saved_beside_the_scene_by_their_pixels() {
        let dir = std::env::temp_dir().join(format!("vispi-paint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let scene = dir.join("living.ron");
        let mut draft = MaskDraft::new(64, 32, None);
        assert!(
            save_beside(&draft, &scene).is_err(),
            "an empty drawing is refused"
        );
        draft.brush(10.0, 16.0, 0.3, Mark::Remove);
        let first = save_beside(&draft, &scene).unwrap();
        assert_eq!(first.parent(), Some(dir.as_path()));
        let name = first.file_name().unwrap().to_string_lossy().into_owned();
        assert!(name.starts_with("living.mask-"), "{name}");
        assert_eq!(save_beside(&draft, &scene).unwrap(), first);
        draft.brush(40.0, 16.0, 0.3, Mark::Remove);
        let second = save_beside(&draft, &scene).unwrap();
        assert_ne!(second, first);
        assert!(first.is_file() && second.is_file());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// New signals of the same photo keep the drawing (the room emptied again with it); those
    /// of another photo start it again.
    #[test]
    fn the_drawing_stays_for_the_same_photo_only() {
        let mut app = App::new();
        app.add_message::<SignalsReady>()
            .init_resource::<MaskPainter>()
            .add_systems(Update, follow_signals);
        let bundle = |w: u32| {
            Arc::new(Bundle {
                rgb: Some(Plane::filled(w, w / 2, [100, 100, 100])),
                ..Bundle::default()
            })
        };
        let send = |app: &mut App, dir: &str, w: u32| {
            app.world_mut().write_message(SignalsReady {
                dir: PathBuf::from(dir),
                bundle: bundle(w),
            });
            app.update();
        };
        send(&mut app, "room", 64);
        let drawn = |app: &mut App| {
            app.world_mut().resource_mut::<MaskPainter>().drawing = Some(Drawing {
                photo: Arc::new(Plane::filled(64, 32, [0; 3])),
                draft: MaskDraft::new(64, 32, None),
                textures: None,
            });
        };
        drawn(&mut app);
        send(&mut app, "room", 64);
        assert!(app.world().resource::<MaskPainter>().drawing.is_some());
        send(&mut app, "room", 128);
        assert!(app.world().resource::<MaskPainter>().drawing.is_none());
        drawn(&mut app);
        send(&mut app, "other", 128);
        assert!(app.world().resource::<MaskPainter>().drawing.is_none());
    }
}

//! The room's layout, corrected in the editor (issue 9): handles on the corners and walls in the
//! top view, the layout panel's fields, and the sync that makes the room follow the document.
//!
//! The scene file keeps no layout until the first correction; the room's own (fitted to its
//! depth, `RoomSource`) is what it starts from and what undoing the first correction returns to.
//! Every correction is an [`editor::Command::SetLayout`]: one undo entry per drag (edits of the
//! same label merge, as colour picks do). When the document's layout differs from the room's,
//! `sync_layout` asks room_bevy to rebuild the room ([`RebuildRoom`]): its layout and collision
//! change in that frame, its mesh when the background rebuild is done.

use bevy::gizmos::transform_gizmo::TransformGizmoState;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use room::Layout;
use room_bevy::{RebuildRoom, RoomConfig, RoomLayout, RoomSource};

use crate::basics::{
    EditorCamera, LayoutDrag, LayoutHandle, PlanCamera, SplitView, ViewMode, cursor_ray,
    pointer_free,
};
use crate::{EditorCommand, EditorDocument, EditorSystems};

pub(crate) fn plugin(app: &mut App) {
    app.init_resource::<LayoutDrag>()
        .add_systems(
            Update,
            (start_layout_drag.run_if(pointer_free), drive_layout_drag)
                .chain()
                .in_set(EditorSystems::Handles),
        )
        .add_systems(Update, sync_layout.in_set(EditorSystems::Sync))
        .add_systems(Update, draw_handles.after(EditorSystems::Sync));
}

/// The main and the plan cameras, and which is the plan's.
type ViewCameras<'w, 's> = Query<
    'w,
    's,
    (&'static Camera, &'static GlobalTransform, Has<PlanCamera>),
    Or<(With<EditorCamera>, With<PlanCamera>)>,
>;

/// How near the pointer must be to a handle, metres on the plan.
const GRAB_M: f32 = 0.2;

/// The document's layout: the file's correction, else the room's own (`RoomSource::automatic`).
pub fn current_layout<'a>(
    document: &'a EditorDocument,
    source: Option<&'a RoomSource>,
) -> Option<&'a Layout> {
    let doc = document.doc.as_ref()?;
    doc.file().layout.as_ref().or(source.map(|s| &s.automatic))
}

/// The handle under a plan point: a corner first, else a wall (between its ends).
pub fn handle_at(layout: &Layout, p: Vec2) -> Option<LayoutHandle> {
    let corner = layout
        .walls
        .iter()
        .enumerate()
        .map(|(i, c)| (i, c.distance(p)))
        .filter(|(_, d)| *d < GRAB_M)
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if let Some((i, _)) = corner {
        return Some(LayoutHandle::Corner(i));
    }
    (0..layout.walls.len())
        .filter_map(|i| {
            let (a, b) = layout.wall(i);
            let d = b - a;
            let t = (p - a).dot(d) / d.length_squared().max(1e-12);
            (0.0..=1.0)
                .contains(&t)
                .then(|| (i, (a + d * t).distance(p)))
        })
        .filter(|(_, d)| *d < GRAB_M)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| LayoutHandle::Wall(i))
}

/// The layout after dragging `handle` of `start` from `grab` to `to` (plan points), rounded to
/// the centimetre; `None` when that is not a room.
pub fn dragged(start: &Layout, handle: LayoutHandle, grab: Vec2, to: Vec2) -> Option<Layout> {
    let cm = |v: f32| (v * 100.0).round() / 100.0;
    match handle {
        LayoutHandle::Corner(i) => {
            editor::layout::move_corner(start, i, Vec2::new(cm(to.x), cm(to.y)))
        }
        LayoutHandle::Wall(i) => {
            let offset = (to - grab).dot(start.wall_inward_normal(i));
            editor::layout::move_wall(start, i, cm(offset))
        }
    }
}

/// The floor-plan point under the cursor in a plan view (the top view, or the split's plan).
fn plan_point(window: &Window, view: ViewMode, split: bool, cameras: &ViewCameras) -> Option<Vec2> {
    let plans = cameras
        .iter()
        .filter(|(_, _, is_plan)| *is_plan && split || !*is_plan && view == ViewMode::Top)
        .map(|(c, t, _)| (c, t));
    let ray = cursor_ray(window, plans)?;
    // The plan cameras look straight down: the ray's (x, z) is the point.
    Some(Vec2::new(ray.origin.x, ray.origin.z))
}

#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn start_layout_drag(
    mouse: Res<ButtonInput<MouseButton>>,
    gizmo: Res<TransformGizmoState>,
    view: Res<ViewMode>,
    split: Res<SplitView>,
    window: Single<&Window, With<PrimaryWindow>>,
    cameras: ViewCameras,
    document: Res<EditorDocument>,
    source: Option<Res<RoomSource>>,
    mut drag: ResMut<LayoutDrag>,
) {
    if !mouse.just_pressed(MouseButton::Left) || gizmo.active || gizmo.hovered_axis.is_some() {
        return;
    }
    let Some(layout) = current_layout(&document, source.as_deref()) else {
        return;
    };
    let Some(p) = plan_point(&window, *view, split.0, &cameras) else {
        return;
    };
    drag.0 = handle_at(layout, p).map(|h| (h, layout.clone(), p));
}

fn drive_layout_drag(
    mouse: Res<ButtonInput<MouseButton>>,
    view: Res<ViewMode>,
    split: Res<SplitView>,
    window: Single<&Window, With<PrimaryWindow>>,
    cameras: ViewCameras,
    mut drag: ResMut<LayoutDrag>,
    mut commands: MessageWriter<EditorCommand>,
) {
    let Some((handle, start, grab)) = drag.0.clone() else {
        return;
    };
    if !mouse.pressed(MouseButton::Left) {
        drag.0 = None;
        return;
    }
    let Some(p) = plan_point(&window, *view, split.0, &cameras) else {
        return;
    };
    if let Some(layout) = dragged(&start, handle, grab, p) {
        let label = match handle {
            LayoutHandle::Corner(i) => format!("Move corner {}", i + 1),
            LayoutHandle::Wall(i) => format!("Move wall {}", i + 1),
        };
        commands.write(EditorCommand::Edit(editor::Command::SetLayout {
            layout: Some(layout),
            label,
            merge: true,
        }));
    }
}

/// Asks for a rebuild when the document's layout is not the room's, or its geometry (planes or
/// depth mesh) not the one the room was built for. `sent` remembers the last request, so a
/// rebuild in flight is not asked for again.
pub(crate) fn sync_layout(
    document: Res<EditorDocument>,
    source: Option<Res<RoomSource>>,
    rooms: Query<&RoomLayout>,
    mut config: ResMut<RoomConfig>,
    mut rebuilds: MessageWriter<RebuildRoom>,
    mut sent: Local<Option<Layout>>,
) {
    if document.opening {
        return;
    }
    let Some(wanted) = current_layout(&document, source.as_deref()) else {
        return;
    };
    let Some(room) = rooms.iter().next() else {
        return;
    };
    let geometry = document.doc.as_ref().map(|d| d.file().geometry);
    if let Some(geometry) = geometry
        && config.options.geometry != geometry
    {
        config.options.geometry = geometry;
        rebuilds.write(RebuildRoom {
            layout: wanted.clone(),
        });
        *sent = Some(wanted.clone());
    } else if &room.0 == wanted {
        *sent = None;
    } else if sent.as_ref() != Some(wanted) {
        rebuilds.write(RebuildRoom {
            layout: wanted.clone(),
        });
        *sent = Some(wanted.clone());
    }
}

/// Corner discs and wall-middle ticks in the plan views; the dragged handle is yellow.
fn draw_handles(
    mut gizmos: Gizmos,
    view: Res<ViewMode>,
    split: Res<SplitView>,
    document: Res<EditorDocument>,
    source: Option<Res<RoomSource>>,
    drag: Res<LayoutDrag>,
) {
    if !(*view == ViewMode::Top || split.0) {
        return;
    }
    let Some(layout) = current_layout(&document, source.as_deref()) else {
        return;
    };
    let active = drag.0.as_ref().map(|(h, _, _)| *h);
    let y = layout.floor_y + 0.01;
    let colour = |h: LayoutHandle| {
        if active == Some(h) {
            Color::srgb(1.0, 0.9, 0.1)
        } else {
            Color::srgb(0.2, 0.9, 1.0)
        }
    };
    let flat = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    for (i, c) in layout.walls.iter().enumerate() {
        let at = Isometry3d::new(Vec3::new(c.x, y, c.y), flat);
        gizmos.circle(at, GRAB_M * 0.6, colour(LayoutHandle::Corner(i)));
    }
    for i in 0..layout.walls.len() {
        let (a, b) = layout.wall(i);
        let mid = (a + b) / 2.0;
        let n = layout.wall_inward_normal(i) * GRAB_M * 0.6;
        gizmos.line(
            Vec3::new(mid.x - n.x, y, mid.y - n.y),
            Vec3::new(mid.x + n.x, y, mid.y + n.y),
            colour(LayoutHandle::Wall(i)),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn room() -> Layout {
        Layout::rect(Vec2::new(-2.0, -1.5), Vec2::new(3.0, 2.5), -1.5, 1.2)
    }

    #[test]
    fn handles_and_drags() {
        let r = room();
        assert_eq!(
            handle_at(&r, Vec2::new(2.9, 2.4)),
            Some(LayoutHandle::Corner(2))
        );
        assert_eq!(
            handle_at(&r, Vec2::new(3.1, 0.0)),
            Some(LayoutHandle::Wall(1))
        );
        assert_eq!(handle_at(&r, Vec2::new(0.0, 0.0)), None);
        // Wall 1 (x = 3) grabbed at (3, 0) and pulled to (3.504, 0.3): 50 cm out.
        let out = dragged(
            &r,
            LayoutHandle::Wall(1),
            Vec2::new(3.0, 0.0),
            Vec2::new(3.504, 0.3),
        )
        .unwrap();
        assert_eq!(out.walls[1].x, 3.5);
        assert_eq!(out.walls[2].x, 3.5);
        let moved = dragged(
            &r,
            LayoutHandle::Corner(0),
            Vec2::ZERO,
            Vec2::new(-2.5, -2.0),
        )
        .unwrap();
        assert_eq!(moved.walls[0], Vec2::new(-2.5, -2.0));
        assert_eq!(moved.walls[1].y, -2.0);
        assert_eq!(moved.walls[3].x, -2.5);
        // Past the camera is no room.
        assert!(
            dragged(
                &r,
                LayoutHandle::Wall(1),
                Vec2::new(3.0, 0.0),
                Vec2::new(-1.0, 0.0)
            )
            .is_none()
        );
    }
}

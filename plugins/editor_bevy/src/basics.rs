//! What the editor's modules share, and nothing else: the cameras' markers, the view mode and
//! the view's flags, the area the panels leave, the layout drag in progress, whether the
//! keyboard and the pointer are free of the panels, the ray under the cursor, and the colliders
//! of the other pieces. A leaf: it imports no other module of the crate, so the modules that
//! use these import it and not each other.

use bevy::prelude::*;
use bevy_egui::input::EguiWantsInput;
use furniture_bevy::FurnitureBounds;
use room::Layout;
use room::collide::Collider;

/// The main view's camera.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct EditorCamera;

/// The top plan of the split view.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct PlanCamera;

/// What the main camera shows.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViewMode {
    /// From the panorama's centre, looking around: what the photograph shows.
    #[default]
    Centre,
    /// Around a point, from anywhere.
    Orbit,
    /// Orthographic from above, north (−Z) up.
    Top,
    /// Orthographic along −Z.
    Front,
    /// Orthographic from +X, looking along −X.
    Side,
    /// First person at eye height, colliding.
    Walk,
}

impl ViewMode {
    pub const ALL: [ViewMode; 6] = [
        ViewMode::Centre,
        ViewMode::Orbit,
        ViewMode::Top,
        ViewMode::Front,
        ViewMode::Side,
        ViewMode::Walk,
    ];

    pub fn label(self) -> &'static str {
        match self {
            ViewMode::Centre => "Centre",
            ViewMode::Orbit => "Orbit",
            ViewMode::Top => "Top",
            ViewMode::Front => "Front",
            ViewMode::Side => "Side",
            ViewMode::Walk => "Walk",
        }
    }

    pub fn is_plan(self) -> bool {
        matches!(self, ViewMode::Top | ViewMode::Front | ViewMode::Side)
    }
}

/// Whether the view is split: the main view left, the top plan right.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SplitView(pub bool);

/// Whether the perspective views (centre, orbit, walk) are shown for two eyes side by side, the
/// left eye on the left: a headset's side-by-side mode, or a phone in a viewer.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StereoView(pub bool);

/// The ray through the cursor of whichever camera's viewport holds it.
pub fn cursor_ray<'a>(
    window: &Window,
    cameras: impl Iterator<Item = (&'a Camera, &'a GlobalTransform)>,
) -> Option<Ray3d> {
    let cursor = window.cursor_position()?;
    for (camera, transform) in cameras {
        if !camera.is_active {
            continue;
        }
        // Bevy's viewport coordinates are the window's (the viewport's corner is added back).
        if camera
            .logical_viewport_rect()
            .is_some_and(|r| !r.contains(cursor))
        {
            continue;
        }
        if let Ok(ray) = camera.viewport_to_world(transform, cursor) {
            return Some(ray);
        }
    }
    None
}

/// Whether no panel wants the keyboard (a text field being typed in, say).
pub fn keyboard_free(egui: Option<Res<EguiWantsInput>>) -> bool {
    !egui.is_some_and(|e| e.wants_any_keyboard_input())
}

/// Whether the pointer is over the 3D view, not over a panel.
pub fn pointer_free(egui: Option<Res<EguiWantsInput>>) -> bool {
    !egui.is_some_and(|e| e.wants_any_pointer_input())
}

/// What the panels leave of the window for the 3D view, logical pixels.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct ViewArea {
    pub min: Vec2,
    pub max: Vec2,
}

/// A handle of the top view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LayoutHandle {
    Corner(usize),
    Wall(usize),
}

/// The layout drag in progress: the handle, the layout it started from and where it was
/// grabbed on the floor plan (x, z).
#[derive(Resource, Debug, Default, Clone)]
pub struct LayoutDrag(pub Option<(LayoutHandle, Layout, Vec2)>);

/// The colliders of every dressed piece except `except`.
pub(crate) fn other_colliders<'a>(
    pieces: impl Iterator<Item = (Entity, &'a Transform, &'a FurnitureBounds)>,
    except: Entity,
) -> Vec<Collider> {
    pieces
        .filter(|(e, _, _)| *e != except)
        .filter_map(|(_, t, b)| b.collider(t))
        .collect()
}

//! The views: the panorama's centre, an orbit, top/front/side plans, a walk; and a split.
//!
//! One [`EditorCamera`] shows the chosen [`ViewMode`]; with [`SplitView`] on, it takes the left
//! half of the view and a second camera ([`PlanCamera`]) shows the top plan in the right half.
//! With [`StereoView`] on, a perspective view is seen by two eyes [`render::EYE_SEPARATION_M`]
//! apart: the editor's camera is the left eye in the left half, [`RightEyeCamera`] the right eye
//! in the right half (the split's plan gives way).
//! Mouse: right button drag looks (centre, walk) or orbits (orbit) or pans (plans); the middle
//! button pans; the wheel zooms (field of view at the centre, distance in the orbit, scale in
//! the plans). The walk keeps the eye 1.6 m above the floor, moves with W/A/S/D (Shift: faster)
//! and collides with walls and furniture as a body 40 cm wide.
//!
//! The plans (and the split's plan) draw the layout: walls at floor and ceiling, openings, a
//! 50 cm grid on the floor, and each wall's length in metres ([`wall_labels`], drawn by the UI).

use bevy::camera::visibility::RenderLayers;
use bevy::camera::{ScalingMode, Viewport};
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::gizmos::transform_gizmo::{
    TransformGizmoCamera, TransformGizmoFocus, TransformGizmoSettings,
};
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use furniture_bevy::FurnitureBounds;
use room_bevy::{RoomCollision, RoomLayout};
use scene_bevy::{SceneLight, ScenePiece};
use sg_material::{SgLightBuffer, photo_skybox};

use crate::basics::{EditorCamera, PlanCamera, SplitView, StereoView, ViewMode};
use crate::basics::{LayoutDrag, ViewArea, keyboard_free, pointer_free};
use crate::{EditorSystems, Selected, Selection};

pub use editor::walk::{BODY_HALF_WIDTH_M, EYE_HEIGHT_M, WALK_SPEED_M_S};

pub(crate) fn plugin(app: &mut App) {
    app.init_resource::<ViewMode>()
        .init_resource::<SplitView>()
        .init_resource::<StereoView>()
        .init_resource::<Rig>()
        .add_systems(Startup, spawn_cameras)
        .add_systems(
            Update,
            (
                (
                    mouse_controls.run_if(pointer_free),
                    walk.run_if(keyboard_free),
                ),
                (
                    frame_room,
                    focus_key.run_if(keyboard_free),
                    place_cameras,
                    skybox,
                    draw_layout,
                    match_gizmo_overlay,
                )
                    .chain(),
            )
                .chain()
                .after(EditorSystems::Sync),
        );
}

/// The right eye of [`StereoView`]: it shows what the editor's camera shows, from
/// [`render::EYE_SEPARATION_M`] to its right; picking and the gizmo stay with the left eye.
#[derive(Component, Debug)]
pub struct RightEyeCamera;

/// Where each view's camera is; kept across switches so a view comes back as it was left.
#[derive(Resource, Debug, Clone, PartialEq)]
pub struct Rig {
    /// Heading and elevation at the centre and in the walk, radians (0, 0: along −Z).
    pub yaw: f32,
    pub pitch: f32,
    pub fov_deg: f32,
    pub orbit_target: Vec3,
    pub orbit_distance_m: f32,
    pub orbit_yaw: f32,
    pub orbit_pitch: f32,
    /// The plans' centre (in the plan's own axes, m) and zoom (1: the room fits the view).
    pub plan_centre: Vec2,
    pub plan_zoom: f32,
    pub walker: Vec3,
    /// The room the rig was last framed for (its corner count and floor), to frame a new one.
    framed: Option<(usize, i32)>,
}

impl Default for Rig {
    fn default() -> Self {
        Rig {
            yaw: 0.0,
            pitch: 0.0,
            fov_deg: EYE_FOV_DEG,
            orbit_target: Vec3::new(0.0, -1.0, 0.0),
            orbit_distance_m: 5.0,
            orbit_yaw: 0.6,
            orbit_pitch: -0.6,
            plan_centre: Vec2::ZERO,
            plan_zoom: 1.0,
            walker: Vec3::ZERO,
            framed: None,
        }
    }
}

fn spawn_cameras(mut commands: Commands) {
    commands.spawn((
        Camera3d::default(),
        Camera {
            clear_color: ClearColorConfig::Custom(Color::linear_rgb(0.18, 0.18, 0.18)),
            ..default()
        },
        Tonemapping::None,
        Msaa::Off,
        EditorCamera,
        TransformGizmoCamera,
        Transform::default(),
    ));
    commands.spawn((
        Camera3d::default(),
        Camera {
            order: 2,
            is_active: false,
            clear_color: ClearColorConfig::Custom(Color::linear_rgb(0.18, 0.18, 0.18)),
            ..default()
        },
        Tonemapping::None,
        Msaa::Off,
        PlanCamera,
        Transform::default(),
    ));
    commands.spawn((
        Camera3d::default(),
        Camera {
            order: 3,
            is_active: false,
            clear_color: ClearColorConfig::Custom(Color::linear_rgb(0.18, 0.18, 0.18)),
            ..default()
        },
        Tonemapping::None,
        Msaa::Off,
        RightEyeCamera,
        Transform::default(),
    ));
}

/// The vertical field of view of the centre view when it opens and of the walk, degrees.
const EYE_FOV_DEG: f32 = 75.0;

/// Bevy's screen-size factor of the gizmo: its size in metres is this times its distance from a
/// perspective camera.
const GIZMO_SCREEN_SCALE: f32 = 0.1;

/// The gizmo's overlay camera (Bevy's, order 1, its own render layer) draws into the same
/// texture as the main camera only when their settings match; otherwise it clears its own and
/// covers the view. The views are plain (not HDR: the photo's 8-bit pixels pass unchanged either
/// way), without MSAA and tone mapping, and so is it.
///
/// Bevy 0.19's gizmo copies the main camera's transform and viewport to its overlay but not its
/// projection, and sizes itself by distance: in a plan (orthographic, the camera 50 m up) it was
/// drawn in perspective away from the piece, and its view-plane handle covered the whole view,
/// so no arrow could be grabbed. The overlay gets the main camera's projection here, and in a
/// plan the size factor is set for the gizmo to take the share of the view it takes in the
/// perspective views (at [`EYE_FOV_DEG`]).
#[allow(
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn match_gizmo_overlay(
    mut commands: Commands,
    mut overlays: Query<
        (Entity, &Msaa, &mut Camera, &mut Projection),
        (
            With<Camera3d>,
            With<RenderLayers>,
            Without<EditorCamera>,
            Without<PlanCamera>,
            Without<bevy_egui::PrimaryEguiContext>,
        ),
    >,
    main: Query<(&Projection, &GlobalTransform), With<EditorCamera>>,
    focus: Query<&GlobalTransform, With<TransformGizmoFocus>>,
    mut settings: ResMut<TransformGizmoSettings>,
) {
    let Ok((projection, eye)) = main.single() else {
        return;
    };
    for (entity, msaa, mut camera, mut overlay) in &mut overlays {
        if *msaa != Msaa::Off {
            commands
                .entity(entity)
                .insert((Msaa::Off, Tonemapping::None));
            camera.clear_color = ClearColorConfig::None;
        }
        if !same_projection(&overlay, projection) {
            *overlay = projection.clone();
        }
    }
    let factor = match (projection, focus.iter().next()) {
        (Projection::Orthographic(ortho), Some(piece)) => {
            let visible_m = ortho.area.height();
            let distance_m = eye.translation().distance(piece.translation());
            let share = GIZMO_SCREEN_SCALE / (2.0 * (EYE_FOV_DEG.to_radians() / 2.0).tan());
            if distance_m > 1e-3 && visible_m > 0.0 {
                share * visible_m / distance_m
            } else {
                GIZMO_SCREEN_SCALE
            }
        }
        _ => GIZMO_SCREEN_SCALE,
    };
    if settings.screen_scale_factor != factor {
        settings.screen_scale_factor = factor;
    }
}

/// The room's bounds in the plane: min and max of (x, z), and floor and ceiling heights.
fn room_box(layout: &room::Layout) -> (Vec2, Vec2) {
    let min = layout
        .walls
        .iter()
        .fold(Vec2::splat(f32::INFINITY), |m, c| m.min(*c));
    let max = layout
        .walls
        .iter()
        .fold(Vec2::splat(f32::NEG_INFINITY), |m, c| m.max(*c));
    (min, max)
}

/// A new room frames every view: the orbit around its middle, the plans fitting it, the walker
/// at the panorama's centre on the floor.
fn frame_room(layouts: Query<&RoomLayout, Changed<RoomLayout>>, mut rig: ResMut<Rig>) {
    let Some(layout) = layouts.iter().last() else {
        return;
    };
    let layout = &layout.0;
    if layout.walls.is_empty() {
        return;
    }
    let key = (layout.walls.len(), (layout.floor_y * 1000.0) as i32);
    if rig.framed == Some(key) {
        return;
    }
    rig.framed = Some(key);
    let (min, max) = room_box(layout);
    let mid = (min + max) / 2.0;
    let size = max - min;
    rig.orbit_target = Vec3::new(mid.x, layout.floor_y + 0.5, mid.y);
    rig.orbit_distance_m = size.length().max(2.0) * 1.1;
    rig.plan_zoom = 1.0;
    rig.plan_centre = Vec2::ZERO;
    rig.walker = Vec3::new(0.0, layout.floor_y + EYE_HEIGHT_M, 0.0);
}

#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn mouse_controls(
    mouse: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    view: Res<ViewMode>,
    mut rig: ResMut<Rig>,
    window: Single<&Window, With<PrimaryWindow>>,
) {
    let look = mouse.pressed(MouseButton::Right);
    let pan = mouse.pressed(MouseButton::Middle);
    let delta = motion.delta;
    let wheel = scroll.delta.y;
    // Radians per pixel: a drag across the window turns about 180°.
    let turn = std::f32::consts::PI / window.width().max(1.0);
    match *view {
        ViewMode::Centre | ViewMode::Walk => {
            if look {
                rig.yaw -= delta.x * turn;
                rig.pitch = (rig.pitch - delta.y * turn).clamp(-1.5, 1.5);
            }
            if wheel != 0.0 && *view == ViewMode::Centre {
                rig.fov_deg = (rig.fov_deg - wheel * 3.0).clamp(20.0, 120.0);
            }
        }
        ViewMode::Orbit => {
            if look {
                rig.orbit_yaw -= delta.x * turn;
                rig.orbit_pitch = (rig.orbit_pitch - delta.y * turn).clamp(-1.55, 1.55);
            }
            if pan {
                let per_px = rig.orbit_distance_m / window.height().max(1.0);
                let rotation = Quat::from_euler(EulerRot::YXZ, rig.orbit_yaw, rig.orbit_pitch, 0.0);
                let shift = rotation * Vec3::new(-delta.x, delta.y, 0.0) * per_px;
                rig.orbit_target += shift;
            }
            if wheel != 0.0 {
                rig.orbit_distance_m = (rig.orbit_distance_m * 0.9f32.powf(wheel)).clamp(0.3, 60.0);
            }
        }
        ViewMode::Top | ViewMode::Front | ViewMode::Side => {
            if look || pan {
                let per_px = 8.0 / rig.plan_zoom / window.height().max(1.0);
                rig.plan_centre += Vec2::new(-delta.x, delta.y) * per_px;
            }
            if wheel != 0.0 {
                rig.plan_zoom = (rig.plan_zoom / 0.9f32.powf(wheel)).clamp(0.1, 20.0);
            }
        }
    }
}

/// W/A/S/D through the room, colliding with walls and furniture.
fn walk(
    keys: Res<ButtonInput<KeyCode>>,
    time: Res<Time>,
    view: Res<ViewMode>,
    mut rig: ResMut<Rig>,
    room: Res<RoomCollision>,
    pieces: Query<(&Transform, &FurnitureBounds), With<ScenePiece>>,
    mut redraw: MessageWriter<bevy::window::RequestRedraw>,
) {
    if *view != ViewMode::Walk {
        return;
    }
    let mut dir = Vec3::ZERO;
    for (key, d) in [
        (KeyCode::KeyW, Vec3::NEG_Z),
        (KeyCode::KeyS, Vec3::Z),
        (KeyCode::KeyA, Vec3::NEG_X),
        (KeyCode::KeyD, Vec3::X),
    ] {
        if keys.pressed(key) {
            dir += d;
        }
    }
    let Some(dir) = dir.try_normalize() else {
        return;
    };
    // The window sleeps without input; a held key is no new input, so the walk asks for frames.
    redraw.write(bevy::window::RequestRedraw);
    let fast = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    let speed = WALK_SPEED_M_S * if fast { 3.0 } else { 1.0 };
    let wanted = Quat::from_rotation_y(rig.yaw) * dir * speed * time.delta_secs().min(0.1);
    rig.walker = walk_step(&room, rig.walker, wanted, pieces.iter());
}

/// The walker's eye moved by `wanted`, its body swept past walls and furniture.
pub fn walk_step<'a>(
    room: &RoomCollision,
    eye: Vec3,
    wanted: Vec3,
    pieces: impl Iterator<Item = (&'a Transform, &'a FurnitureBounds)>,
) -> Vec3 {
    let others: Vec<_> = pieces.filter_map(|(t, b)| b.collider(t)).collect();
    editor::walk::step(room.0.as_ref(), eye, wanted, &others)
}

/// F frames the selected piece in the orbit view.
fn focus_key(
    keys: Res<ButtonInput<KeyCode>>,
    selection: Res<Selection>,
    pieces: Query<(&ScenePiece, &GlobalTransform, &FurnitureBounds)>,
    lights: Query<(&SceneLight, &Transform)>,
    mut view: ResMut<ViewMode>,
    mut rig: ResMut<Rig>,
) {
    if !keys.just_pressed(KeyCode::KeyF) {
        return;
    }
    let framed = match selection.0 {
        Some(Selected::Piece(index)) => {
            pieces
                .iter()
                .find(|p| p.0.index == index)
                .map(|(_, transform, bounds)| {
                    let centre = transform.transform_point((bounds.min + bounds.max) / 2.0);
                    let size = ((bounds.max - bounds.min) * transform.scale()).length();
                    (centre, (size * 2.0).max(0.8))
                })
        }
        Some(Selected::Light(index)) => lights
            .iter()
            .find(|l| l.0.index == index)
            .map(|(_, t)| (t.translation, 1.5)),
        None => None,
    };
    let Some((centre, distance)) = framed else {
        return;
    };
    rig.orbit_target = centre;
    rig.orbit_distance_m = distance;
    if *view != ViewMode::Orbit {
        *view = ViewMode::Orbit;
    }
}

/// The plan view's projection and pose: looking along `-axis` at the room's middle, scaled so
/// the room fits a viewport of `aspect` (width / height) at zoom 1.
fn plan_pose(
    mode: ViewMode,
    rig: &Rig,
    layout: Option<&room::Layout>,
    aspect: f32,
) -> (Transform, Projection) {
    let (min, max, floor, ceiling) = match layout {
        Some(l) if !l.walls.is_empty() => {
            let (min, max) = room_box(l);
            (min, max, l.floor_y, l.ceiling_y)
        }
        _ => (Vec2::splat(-3.0), Vec2::splat(3.0), -1.6, 1.2),
    };
    let mid = Vec3::new(
        (min.x + max.x) / 2.0,
        (floor + ceiling) / 2.0,
        (min.y + max.y) / 2.0,
    );
    let (across, up) = match mode {
        ViewMode::Front => (max.x - min.x, ceiling - floor),
        ViewMode::Side => (max.y - min.y, ceiling - floor),
        _ => (max.x - min.x, max.y - min.y),
    };
    let fit = (up.max(across / aspect.max(0.1)) * 1.15).max(0.5);
    let far = 50.0;
    let c = rig.plan_centre;
    let transform = match mode {
        ViewMode::Front => Transform::from_translation(mid + Vec3::new(c.x, c.y, far))
            .looking_to(Vec3::NEG_Z, Vec3::Y),
        ViewMode::Side => Transform::from_translation(mid + Vec3::new(far, c.y, -c.x))
            .looking_to(Vec3::NEG_X, Vec3::Y),
        _ => Transform::from_translation(Vec3::new(mid.x + c.x, ceiling + far, mid.z - c.y))
            .looking_to(Vec3::NEG_Y, Vec3::NEG_Z),
    };
    let projection = Projection::Orthographic(OrthographicProjection {
        scaling_mode: ScalingMode::FixedVertical {
            viewport_height: fit / rig.plan_zoom,
        },
        near: 0.0,
        far: far * 2.0 + 20.0,
        ..OrthographicProjection::default_3d()
    });
    (transform, projection)
}

/// Puts each camera where its view wants it and shares the window between them.
#[allow(
    clippy::type_complexity,
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn place_cameras(
    view: Res<ViewMode>,
    split: Res<SplitView>,
    stereo: Res<StereoView>,
    rig: Res<Rig>,
    layouts: Query<&RoomLayout>,
    window: Single<&Window, With<PrimaryWindow>>,
    area: Option<Res<ViewArea>>,
    mut main: Query<
        (&mut Camera, &mut Transform, &mut Projection),
        (
            With<EditorCamera>,
            Without<PlanCamera>,
            Without<RightEyeCamera>,
        ),
    >,
    mut plan: Query<
        (&mut Camera, &mut Transform, &mut Projection),
        (With<PlanCamera>, Without<RightEyeCamera>),
    >,
    mut right_eye: Query<(&mut Camera, &mut Transform, &mut Projection), With<RightEyeCamera>>,
    layout_drag: Res<LayoutDrag>,
) {
    let stereo = stereo.0 && !view.is_plan();
    let split = split.0 && !stereo;
    // While a wall or corner is dragged the plans keep the fit of the room it started from, so
    // the handle stays under the pointer.
    let layout = layout_drag
        .0
        .as_ref()
        .map(|(_, start, _)| start)
        .or(layouts.iter().next().map(|l| &l.0));
    // The view is what the panels leave of the window (physical pixels).
    let scale = window.scale_factor();
    let (min, max) = area.map_or(
        (Vec2::ZERO, Vec2::new(window.width(), window.height())),
        |a| (a.min, a.max),
    );
    let (min, max) = ((min * scale).as_uvec2(), (max * scale).as_uvec2());
    let full = UVec2::new(window.physical_width(), window.physical_height());
    let size = max.min(full).saturating_sub(min).max(UVec2::ONE);
    let main_size = if split || stereo {
        UVec2::new((size.x / 2).max(1), size.y)
    } else {
        size
    };
    let plan_size = UVec2::new(size.x.saturating_sub(main_size.x).max(1), size.y);
    let aspect = |s: UVec2| s.x as f32 / s.y.max(1) as f32;

    let Ok((mut camera, mut transform, mut projection)) = main.single_mut() else {
        return;
    };
    let look = Quat::from_euler(EulerRot::YXZ, rig.yaw, rig.pitch, 0.0);
    let (t, p) = match *view {
        ViewMode::Centre => (Transform::from_rotation(look), perspective(rig.fov_deg)),
        ViewMode::Walk => (
            Transform::from_translation(rig.walker).with_rotation(look),
            perspective(EYE_FOV_DEG),
        ),
        ViewMode::Orbit => {
            let rotation = Quat::from_euler(EulerRot::YXZ, rig.orbit_yaw, rig.orbit_pitch, 0.0);
            let eye = rig.orbit_target + rotation * Vec3::Z * rig.orbit_distance_m;
            (
                Transform::from_translation(eye).with_rotation(rotation),
                perspective(60.0),
            )
        }
        mode => plan_pose(mode, &rig, layout, aspect(main_size)),
    };
    // Each eye half the separation to its side of where the view's camera would be.
    let eye = |side: f32| {
        let mut at = t;
        at.translation += t.rotation * Vec3::X * (side * render::EYE_SEPARATION_M / 2.0);
        at
    };
    set_if_changed(&mut transform, if stereo { eye(-1.0) } else { t });
    if !same_projection(&projection, &p) {
        *projection = p.clone();
    }
    set_viewport(&mut camera, min, main_size);
    if let Ok((mut right, mut right_transform, mut right_projection)) = right_eye.single_mut() {
        if right.is_active != stereo {
            right.is_active = stereo;
        }
        if stereo {
            set_if_changed(&mut right_transform, eye(1.0));
            if !same_projection(&right_projection, &p) {
                *right_projection = p;
            }
            set_viewport(
                &mut right,
                UVec2::new(min.x + main_size.x, min.y),
                plan_size,
            );
        }
    }

    let Ok((mut plan_camera, mut plan_transform, mut plan_projection)) = plan.single_mut() else {
        return;
    };
    if plan_camera.is_active != split {
        plan_camera.is_active = split;
    }
    if split {
        let (t, p) = plan_pose(ViewMode::Top, &rig, layout, aspect(plan_size));
        set_if_changed(&mut plan_transform, t);
        if !same_projection(&plan_projection, &p) {
            *plan_projection = p;
        }
        set_viewport(
            &mut plan_camera,
            UVec2::new(min.x + main_size.x, min.y),
            plan_size,
        );
    }
}

fn set_viewport(camera: &mut Mut<Camera>, at: UVec2, size: UVec2) {
    let same = camera
        .viewport
        .as_ref()
        .is_some_and(|v| v.physical_position == at && v.physical_size == size);
    if !same {
        camera.viewport = Some(Viewport {
            physical_position: at,
            physical_size: size,
            ..default()
        });
    }
}

fn set_if_changed(transform: &mut Mut<Transform>, t: Transform) {
    if **transform != t {
        **transform = t;
    }
}

fn perspective(fov_deg: f32) -> Projection {
    Projection::Perspective(PerspectiveProjection {
        fov: fov_deg.to_radians(),
        near: 0.02,
        ..default()
    })
}

fn same_projection(a: &Projection, b: &Projection) -> bool {
    match (a, b) {
        (Projection::Perspective(a), Projection::Perspective(b)) => a.fov == b.fov,
        (Projection::Orthographic(a), Projection::Orthographic(b)) => {
            let height = |p: &OrthographicProjection| match p.scaling_mode {
                ScalingMode::FixedVertical { viewport_height } => Some(viewport_height),
                _ => None,
            };
            height(a) == height(b) && a.far == b.far
        }
        _ => false,
    }
}

/// The photograph behind every view (through the mesh's holes and past its edges).
#[allow(
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn skybox(
    mut commands: Commands,
    lights: Res<SgLightBuffer>,
    cameras: Query<
        (Entity, Option<&bevy::core_pipeline::Skybox>),
        Or<(With<EditorCamera>, With<PlanCamera>, With<RightEyeCamera>)>,
    >,
) {
    let Some(cube) = &lights.environment else {
        return;
    };
    for (entity, sky) in &cameras {
        if sky.and_then(|s| s.image.as_ref()) != Some(cube) {
            commands.entity(entity).insert(photo_skybox(
                cube.clone(),
                &bevy::camera::Exposure::default(),
            ));
        }
    }
}

/// Walls, openings and a grid, drawn in the plans (and in the orbit, faintly).
fn draw_layout(
    mut gizmos: Gizmos,
    view: Res<ViewMode>,
    split: Res<SplitView>,
    layouts: Query<&RoomLayout>,
) {
    if !(view.is_plan() || split.0 || *view == ViewMode::Orbit) {
        return;
    }
    let Some(layout) = layouts.iter().next().map(|l| &l.0) else {
        return;
    };
    if layout.walls.len() < 2 {
        return;
    }
    let wall = Color::srgb(1.0, 0.85, 0.2);
    let faint = Color::srgba(1.0, 0.85, 0.2, 0.5);
    for i in 0..layout.walls.len() {
        let (a, b) = layout.wall(i);
        let at = |p: Vec2, y: f32| Vec3::new(p.x, y, p.y);
        gizmos.line(
            at(a, layout.floor_y + 0.005),
            at(b, layout.floor_y + 0.005),
            wall,
        );
        gizmos.line(
            at(a, layout.ceiling_y - 0.005),
            at(b, layout.ceiling_y - 0.005),
            faint,
        );
        gizmos.line(at(a, layout.floor_y), at(a, layout.ceiling_y), faint);
    }
    for opening in &layout.openings {
        let (a, b) = layout.wall(opening.wall);
        let dir = (b - a).normalize_or_zero();
        let p0 = a + dir * opening.along_m[0];
        let p1 = a + dir * opening.along_m[1];
        let at = |p: Vec2, y: f32| Vec3::new(p.x, y, p.y);
        let colour = Color::srgb(0.3, 0.8, 1.0);
        gizmos.line(at(p0, opening.bottom_y), at(p1, opening.bottom_y), colour);
        gizmos.line(at(p0, opening.top_y), at(p1, opening.top_y), colour);
        gizmos.line(at(p0, opening.bottom_y), at(p0, opening.top_y), colour);
        gizmos.line(at(p1, opening.bottom_y), at(p1, opening.top_y), colour);
    }
    // A 50 cm grid over the room's box, on the floor.
    let (min, max) = room_box(layout);
    let grid = Color::srgba(1.0, 1.0, 1.0, 0.18);
    let step = 0.5;
    let (x0, x1) = ((min.x / step).floor() as i32, (max.x / step).ceil() as i32);
    let (z0, z1) = ((min.y / step).floor() as i32, (max.y / step).ceil() as i32);
    let y = layout.floor_y + 0.002;
    for i in x0..=x1 {
        let x = i as f32 * step;
        gizmos.line(
            Vec3::new(x, y, z0 as f32 * step),
            Vec3::new(x, y, z1 as f32 * step),
            grid,
        );
    }
    for k in z0..=z1 {
        let z = k as f32 * step;
        gizmos.line(
            Vec3::new(x0 as f32 * step, y, z),
            Vec3::new(x1 as f32 * step, y, z),
            grid,
        );
    }
}

/// Each wall's length and where to write it: its middle on the floor, world frame.
pub fn wall_labels(layout: &room::Layout) -> Vec<(Vec3, String)> {
    (0..layout.walls.len())
        .map(|i| {
            let (a, b) = layout.wall(i);
            let mid = (a + b) / 2.0;
            (
                Vec3::new(mid.x, layout.floor_y, mid.y),
                format!("{:.2} m", (b - a).length()),
            )
        })
        .collect()
}

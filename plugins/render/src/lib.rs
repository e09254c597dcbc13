//! # render: a staged scene rendered without a window
//!
//! What `vispi render` does, as a library: [`headless_app`] is Bevy with every VISPI plugin and
//! no window (a render target image, read back to the CPU; Mesa's software Vulkan serves on a
//! machine without a GPU), [`open`] opens a scene file and runs frames until the scene is in the
//! world, and [`render`] draws one [`View`] of it as linear radiance:
//!
//! * [`View::Camera`]: the scene's first camera bookmark, else the panorama's centre looking
//!   along −Z, with the photograph behind everything (a cube-map skybox at its own colours);
//! * [`View::Stereo`]: the same camera for two eyes, side by side;
//! * [`View::Pano`]: a new 360° equirectangular panorama of the restaged room, from six 90°
//!   square views at the centre (`pano::cube::to_equirect`), for VR viewers;
//! * [`render_ods`]: a 360° panorama for each eye (omnidirectional stereo, top-bottom), from
//!   narrow strips each seen from its own point of the viewing circle (`pano::ods`), for
//!   headsets;
//! * [`View::Top`], [`View::Front`], [`View::Side`]: orthographic plan and elevations framing the
//!   room's layout. Seen from outside, the room's inward-facing walls nearest the viewer are
//!   culled, so the views look into the room like a doll's house.
//!
//! Colours are the photograph's: the room is drawn unlit from it, the furniture in the fitted
//! lights' linear units, no tone mapping, so [`srgb8`] of a camera view at the centre gives the
//! photo's own pixel codes where no furniture stands.

pub use sg_material::SgQuality;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bevy::app::{PluginGroupBuilder, PluginsState};
use bevy::camera::primitives::MeshAabb;
use bevy::camera::{Exposure, Hdr, RenderTarget, ScalingMode};
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::ecs::message::MessageCursor;
use bevy::prelude::*;
use bevy::render::RenderPlugin;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::window::ExitCondition;
use pano::Plane;
use room_bevy::{RoomLayout, RoomSurface};
use scene_bevy::{CurrentScene, OpenScene, SceneFailed, SceneReady};
use sg_material::{SgLightBuffer, photo_skybox};
use wgpu_types::TextureFormat;

/// What to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    Camera,
    /// The camera view for two eyes [`EYE_SEPARATION_M`] apart, side by side (left eye on the
    /// left), each eye half the width: for a stereo viewer or a headset's side-by-side mode.
    Stereo,
    Pano,
    Top,
    Front,
    Side,
}

/// The distance between the eyes of [`View::Stereo`]: the mean adult interpupillary distance,
/// 63–64 mm (Dodgson, "Variation and extrema of human interpupillary distance", SPIE 2004).
pub const EYE_SEPARATION_M: f32 = 0.064;

/// Why a scene could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("{0}")]
    Scene(Arc<scene_bevy::OpenError>),
    #[error("the scene did not open within {0:?}")]
    Timeout(Duration),
    #[error("the room has no layout or mesh to frame the {0:?} view")]
    NothingToFrame(View),
    #[error("the render target was not read back ({0})")]
    Readback(String),
    #[error(transparent)]
    Ods(#[from] pano::ods::OdsError),
    #[error("a {width}×{height} image is not possible{why}")]
    Size {
        width: u32,
        height: u32,
        why: &'static str,
    },
}

impl pano::Blame for RenderError {
    /// Whether the input is at fault (a bad scene file, a missing source, a bad size).
    fn is_bad_input(&self) -> bool {
        match self {
            RenderError::Scene(e) => matches!(
                **e,
                scene_bevy::OpenError::File(_)
                    | scene_bevy::OpenError::NoSource(_)
                    | scene_bevy::OpenError::Lights { .. }
            ),
            RenderError::Size { .. } => true,
            RenderError::Ods(e) => !matches!(e, pano::ods::OdsError::Images { .. }),
            _ => false,
        }
    }
}

/// Every VISPI plugin: bundles, inference, light fitting, the room, the SG material,
/// furniture and scenes. Needs Bevy's rendering plugins (`DefaultPlugins`) first. A group, so an
/// app can leave one out or replace it (`VispiPlugins.build().disable::<InferencePlugin>()`).
#[derive(Debug, Default, Clone, Copy)]
pub struct VispiPlugins;

impl PluginGroup for VispiPlugins {
    fn build(self) -> PluginGroupBuilder {
        PluginGroupBuilder::start::<Self>()
            .add(pano_bevy::BundlePlugin)
            .add(inference_bevy::InferencePlugin)
            .add(lighting_bevy::LightingPlugin)
            .add(room_bevy::RoomPlugin)
            .add(sg_material::SgMaterialPlugin)
            .add(furniture_bevy::FurniturePlugin)
            .add(scene_bevy::ScenePlugin)
    }
}

/// Bevy without a window, with every VISPI plugin, pipelines compiled before the frame that
/// needs them (no frame misses a mesh), ready to update.
pub fn headless_app() -> App {
    headless_app_with(|_| {})
}

/// [`headless_app`] with `more` added before the plugins finish (a diagnostics plugin, say).
pub fn headless_app_with(more: impl FnOnce(&mut App)) -> App {
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .build()
            // No window: the event loop would need a display.
            .disable::<bevy::winit::WinitPlugin>()
            .set(WindowPlugin {
                primary_window: None,
                exit_condition: ExitCondition::DontExit,
                ..default()
            })
            .set(RenderPlugin {
                synchronous_pipeline_compilation: true,
                ..default()
            }),
    )
    .add_plugins(VispiPlugins);
    more(&mut app);
    // What `App::run` does first: wait for the render device, then finish the plugins.
    while app.plugins_state() == PluginsState::Adding {
        bevy::tasks::tick_global_task_pools_on_main_thread();
    }
    app.finish();
    app.cleanup();
    app
}

/// Opens `scene` and runs frames until it is in the world (room, lights, furniture).
pub fn open(app: &mut App, scene: &Path, timeout: Duration) -> Result<(), RenderError> {
    app.world_mut().write_message(OpenScene::file(scene));
    let mut ready = MessageCursor::<SceneReady>::default();
    let mut failed = MessageCursor::<SceneFailed>::default();
    let start = Instant::now();
    loop {
        app.update();
        let world = app.world();
        if let Some(f) = failed
            .read(world.resource::<Messages<SceneFailed>>())
            .last()
        {
            return Err(RenderError::Scene(f.error.clone()));
        }
        if ready
            .read(world.resource::<Messages<SceneReady>>())
            .next()
            .is_some()
        {
            return Ok(());
        }
        if start.elapsed() > timeout {
            return Err(RenderError::Timeout(timeout));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// One view of the open scene, `width`×`height` (for [`View::Pano`], `height` is `width / 2`),
/// as linear RGB, rows top to bottom.
pub fn render(
    app: &mut App,
    view: View,
    width: u32,
    height: u32,
) -> Result<Plane<Vec3>, RenderError> {
    let plan = plan(app, view, width, height)?;
    let mut images = capture(app, &plan, &mut |_| {})?;
    if view == View::Stereo {
        let (left, right) = (&images[0], &images[1]);
        let eye = left.width();
        return Ok(Plane::from_fn(eye * 2, left.height(), |x, y| {
            if x < eye {
                left.get(x, y)
            } else {
                right.get(x - eye, y)
            }
        }));
    }
    if view != View::Pano {
        return Ok(images.remove(0));
    }
    equirect_of(images, width)
}

/// The `width`-wide panorama of the six cube faces a [`View::Pano`] plan captured.
fn equirect_of(faces: Vec<Plane<Vec3>>, width: u32) -> Result<Plane<Vec3>, RenderError> {
    let faces: [Plane<Vec3>; 6] = faces
        .try_into()
        .map_err(|_| RenderError::Readback("six faces".into()))?;
    pano::cube::to_equirect(&faces, width)
        .ok_or_else(|| RenderError::Readback("the faces are not six squares".into()))
}

/// A 360° panorama of the open scene seen from `centre` (the capture point is the origin),
/// `width`×`width/2`, as linear RGB; where nothing is drawn it shows `void` instead of the
/// photograph (to find where a view off the capture point sees past the room).
pub fn render_pano_from(
    app: &mut App,
    centre: Vec3,
    width: u32,
    void: Color,
) -> Result<Plane<Vec3>, RenderError> {
    let mut plan = plan(app, View::Pano, width, width / 2)?;
    for shot in &mut plan.shots {
        shot.transform.translation = centre;
        shot.skybox = false;
    }
    plan.clear = void;
    equirect_of(capture(app, &plan, &mut |_| {})?, width)
}

/// An omnidirectional stereo panorama of the open scene (`pano::ods`), `width`×`height` (equal:
/// two 360° panoramas `width`×`width/2`, left eye on top), every column seen from its own point
/// on a circle `ipd_mm` across around the capture point, as linear RGB. The tiles are strips about
/// `strip_px` wide ([`ODS_STRIP_PX`] by default); `progress` hears the share rendered after each
/// batch of them.
pub fn render_ods(
    app: &mut App,
    (width, height): (u32, u32),
    ipd_mm: f64,
    strip_px: f64,
    progress: &mut dyn FnMut(f32),
) -> Result<Plane<Vec3>, RenderError> {
    let ods = pano::ods::Ods::new(width, height, ipd_mm)?;
    let tiling = ods.tiles(strip_px)?;
    let shots = tiling
        .tiles
        .iter()
        .map(|t| Shot {
            transform: Transform::from_translation(t.origin.as_vec3())
                .looking_to(t.forward.as_vec3(), t.up.as_vec3()),
            projection: Projection::Perspective(PerspectiveProjection {
                fov: 2.0 * (t.tan_y as f32).atan(),
                aspect_ratio: (t.tan_x / t.tan_y) as f32,
                ..default()
            }),
            mirror: false,
            skybox: true,
            size: (t.width, t.height),
        })
        .collect();
    let plan = Plan {
        shots,
        clear: CLEAR,
    };
    let images = capture(app, &plan, progress)?;
    Ok(tiling.assemble(&images)?)
}

/// Where an ODS image of `scene` goes by default: beside it, named `NAME-ods_360_TB.png`, the
/// ending by which headset players take a file for a 360° top-bottom pair (README).
pub fn ods_file_for(scene: &Path) -> PathBuf {
    let stem = scene
        .file_stem()
        .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
    scene.with_file_name(format!("{stem}-ods_360_TB.png"))
}

/// The width of an ODS strip where the eyes are fully apart, pixels: at 64 mm apart and 4096
/// pixels across, a column at the edge of a strip is seen from 0.4 mm beside its own point, and
/// that almost along its own ray, so between the fade bands nothing within 1.5 m moves by more
/// than a tenth of a pixel (README's seam table).
pub const ODS_STRIP_PX: f64 = 16.0;

/// The wall time of each of `frames` frames drawing `view` at `width`×`height` (after four
/// frames that bring meshes and textures to the GPU): what a window showing it would take.
pub fn frame_times(
    app: &mut App,
    view: View,
    width: u32,
    height: u32,
    frames: usize,
) -> Result<Vec<Duration>, RenderError> {
    let plan = plan(app, view, width, height)?;
    let (cameras, _) = spawn_cameras(app, &plan.shots, plan.clear, None, true);
    for _ in 0..4 {
        app.update();
    }
    let times = (0..frames)
        .map(|_| {
            let start = Instant::now();
            app.update();
            start.elapsed()
        })
        .collect();
    for camera in cameras {
        app.world_mut().despawn(camera);
    }
    Ok(times)
}

/// The cameras a view takes.
struct Plan {
    shots: Vec<Shot>,
    /// What a camera without the photograph behind shows where nothing is drawn.
    clear: Color,
}

/// The background of views without the photograph (plans): a neutral grey.
const CLEAR: Color = Color::linear_rgb(0.18, 0.18, 0.18);

fn plan(app: &mut App, view: View, width: u32, height: u32) -> Result<Plan, RenderError> {
    let size_error = |why| RenderError::Size { width, height, why };
    if width < 2 || height < 2 || width > 16384 || height > 16384 {
        return Err(size_error(" (each side from 2 to 16384 pixels)"));
    }
    match view {
        View::Pano => {
            if width < 8 {
                return Err(size_error(" (a panorama is at least 8 pixels wide)"));
            }
            // A face of a quarter of the panorama's width keeps its pixels about as wide.
            let face = (width / 4).max(2);
            let shots: Vec<Shot> = pano::cube::FACES
                .iter()
                .map(|f| {
                    let forward = f.major.as_vec3();
                    let up = -f.t_axis.as_vec3();
                    Shot {
                        transform: Transform::IDENTITY.looking_to(forward, up),
                        projection: Projection::Perspective(PerspectiveProjection {
                            fov: std::f32::consts::FRAC_PI_2,
                            aspect_ratio: 1.0,
                            ..default()
                        }),
                        // The camera's right is forward × up; the face's s axis runs the other
                        // way when they differ (a cube map is seen from inside).
                        mirror: forward.cross(up).dot(f.s_axis.as_vec3()) < 0.0,
                        skybox: true,
                        size: (face, face),
                    }
                })
                .collect();
            Ok(Plan {
                shots,
                clear: CLEAR,
            })
        }
        View::Camera | View::Stereo => {
            let stereo = view == View::Stereo;
            if stereo && width < 4 {
                return Err(size_error(" (two eyes side by side need 4 pixels across)"));
            }
            let eye_width = if stereo { width / 2 } else { width };
            let aspect = eye_width as f32 / height as f32;
            let bookmark = app
                .world()
                .get_resource::<CurrentScene>()
                .and_then(|s| s.0.file.cameras.first().cloned());
            let (position, yaw, pitch, fov) = match bookmark {
                Some(b) => (
                    Vec3::from_array(b.position_m),
                    b.yaw_deg,
                    b.pitch_deg,
                    b.fov_deg,
                ),
                None => (Vec3::ZERO, 0.0, 0.0, 60.0),
            };
            let rotation =
                Quat::from_euler(EulerRot::YXZ, yaw.to_radians(), pitch.to_radians(), 0.0);
            // Parallel eyes, each shifted half the separation along the camera's right.
            let offsets = if stereo {
                vec![-EYE_SEPARATION_M / 2.0, EYE_SEPARATION_M / 2.0]
            } else {
                vec![0.0]
            };
            let shots = offsets
                .into_iter()
                .map(|offset| Shot {
                    transform: Transform::from_translation(position + rotation * Vec3::X * offset)
                        .with_rotation(rotation),
                    projection: Projection::Perspective(PerspectiveProjection {
                        fov: fov.to_radians(),
                        aspect_ratio: aspect,
                        ..default()
                    }),
                    mirror: false,
                    skybox: true,
                    size: (eye_width, height),
                })
                .collect();
            Ok(Plan {
                shots,
                clear: CLEAR,
            })
        }
        View::Top | View::Front | View::Side => {
            let (lo, hi) = room_bounds(app).ok_or(RenderError::NothingToFrame(view))?;
            let centre = (lo + hi) / 2.0;
            let extent = hi - lo;
            let margin = 1.08;
            let (transform, across, up) = match view {
                View::Top => (
                    Transform::from_translation(Vec3::new(centre.x, hi.y + 1.0, centre.z))
                        .looking_to(Vec3::NEG_Y, Vec3::NEG_Z),
                    extent.x,
                    extent.z,
                ),
                View::Front => (
                    Transform::from_translation(Vec3::new(centre.x, centre.y, hi.z + 1.0))
                        .looking_to(Vec3::NEG_Z, Vec3::Y),
                    extent.x,
                    extent.y,
                ),
                _ => (
                    Transform::from_translation(Vec3::new(hi.x + 1.0, centre.y, centre.z))
                        .looking_to(Vec3::NEG_X, Vec3::Y),
                    extent.z,
                    extent.y,
                ),
            };
            let aspect = width as f32 / height as f32;
            let shot = Shot {
                transform,
                projection: Projection::Orthographic(OrthographicProjection {
                    scaling_mode: ScalingMode::FixedVertical {
                        viewport_height: (up.max(across / aspect) * margin).max(0.01),
                    },
                    far: extent.length() + 10.0,
                    ..OrthographicProjection::default_3d()
                }),
                mirror: false,
                skybox: false,
                size: (width, height),
            };
            Ok(Plan {
                shots: vec![shot],
                clear: CLEAR,
            })
        }
    }
}

/// The room's box: its layout (walls, floor, ceiling), else its mesh's bounds.
fn room_bounds(app: &mut App) -> Option<(Vec3, Vec3)> {
    let world = app.world_mut();
    let mut layouts = world.query::<&RoomLayout>();
    if let Some(RoomLayout(layout)) = layouts.iter(world).next()
        && !layout.walls.is_empty()
    {
        let (lo, hi) = layout
            .walls
            .iter()
            .fold((Vec2::INFINITY, Vec2::NEG_INFINITY), |(lo, hi), &c| {
                (lo.min(c), hi.max(c))
            });
        return Some((
            Vec3::new(lo.x, layout.floor_y, lo.y),
            Vec3::new(hi.x, layout.ceiling_y, hi.y),
        ));
    }
    let mut rooms = world.query_filtered::<&Mesh3d, With<RoomSurface>>();
    let mesh = rooms.iter(world).next()?.0.clone();
    let mesh = world.resource::<Assets<Mesh>>().get(&mesh)?;
    let aabb = mesh.compute_aabb()?;
    Some((aabb.min().into(), aabb.max().into()))
}

/// One camera to capture.
struct Shot {
    transform: Transform,
    projection: Projection,
    /// Whether the image is read back mirrored left to right.
    mirror: bool,
    /// The photograph behind everything, else a neutral grey.
    skybox: bool,
    /// The image's width and height, pixels.
    size: (u32, u32),
}

type Captures = Arc<Mutex<Vec<Option<Vec<u8>>>>>;

/// A camera for every shot of `shots`, each drawing into its own image of the shot's size (or
/// of `size`, to prepare with), active or not.
fn spawn_cameras(
    app: &mut App,
    shots: &[Shot],
    clear: Color,
    size: Option<(u32, u32)>,
    active: bool,
) -> (Vec<Entity>, Vec<Handle<Image>>) {
    let skybox = app.world().resource::<SgLightBuffer>().environment.clone();
    let world = app.world_mut();
    let mut cameras = Vec::new();
    let mut targets = Vec::new();
    for shot in shots {
        let (width, height) = size.unwrap_or(shot.size);
        let target = world
            .resource_mut::<Assets<Image>>()
            .add(Image::new_target_texture(
                width,
                height,
                TextureFormat::Rgba16Float,
                None,
            ));
        let mut camera = world.spawn((
            Camera3d::default(),
            Camera {
                clear_color: ClearColorConfig::Custom(clear),
                is_active: active,
                ..default()
            },
            RenderTarget::Image(target.clone().into()),
            Hdr,
            Tonemapping::None,
            Msaa::Off,
            shot.projection.clone(),
            shot.transform,
        ));
        if shot.skybox
            && let Some(cube) = &skybox
        {
            camera.insert(photo_skybox(cube.clone(), &Exposure::default()));
        }
        cameras.push(camera.id());
        targets.push(target);
    }
    (cameras, targets)
}

/// Renders every shot of `plan` and reads the images back, telling `progress` the share done
/// after each batch.
///
/// A frame costs what its cameras draw (on a software rasteriser, about a second for six
/// 512-pixel faces), so each shot draws once: the frames before the first, in which meshes,
/// textures and the skybox reach the GPU and the pipelines compile, are drawn by cameras of the
/// same kind into images of [`PREPARE_SIDE`] pixels, and the frames after each batch, which only
/// wait for the read-back, draw nothing. Shots draw [`BATCH`] to a frame, so the images in flight
/// stay few.
fn capture(
    app: &mut App,
    plan: &Plan,
    progress: &mut dyn FnMut(f32),
) -> Result<Vec<Plane<Vec3>>, RenderError> {
    let shots = &plan.shots;
    let kinds = &shots[..shots.len().min(8)];
    let (preparing, _) = spawn_cameras(
        app,
        kinds,
        plan.clear,
        Some((PREPARE_SIDE, PREPARE_SIDE)),
        true,
    );
    // The first batch's cameras wait, inactive, while their images reach the GPU too.
    let mut first = Some(spawn_cameras(
        app,
        &shots[..shots.len().min(BATCH)],
        plan.clear,
        None,
        false,
    ));
    for _ in 0..4 {
        app.update();
    }
    for camera in preparing {
        app.world_mut().despawn(camera);
    }
    let mut images = Vec::with_capacity(shots.len());
    for batch in shots.chunks(BATCH) {
        let (cameras, targets) = first
            .take()
            .unwrap_or_else(|| spawn_cameras(app, batch, plan.clear, None, false));
        images.extend(capture_batch(app, batch, cameras, targets)?);
        progress(images.len() as f32 / shots.len() as f32);
    }
    Ok(images)
}

/// The shots of one frame, by their `cameras` (inactive until now) into their `targets`.
fn capture_batch(
    app: &mut App,
    shots: &[Shot],
    cameras: Vec<Entity>,
    targets: Vec<Handle<Image>>,
) -> Result<Vec<Plane<Vec3>>, RenderError> {
    set_active(app, &cameras, true);
    let captures: Captures = Arc::new(Mutex::new(vec![None; shots.len()]));
    for (i, target) in targets.iter().enumerate() {
        let captures = captures.clone();
        app.world_mut()
            .spawn(Screenshot::image(target.clone()))
            .observe(move |done: On<ScreenshotCaptured>| {
                if let Ok(mut c) = captures.lock() {
                    c[i] = done.image.data.clone();
                }
            });
    }
    // The frame that draws the shots and copies them out.
    app.update();
    set_active(app, &cameras, false);
    let start = Instant::now();
    let all_back = |c: &Captures| {
        c.lock()
            .map(|c| c.iter().all(Option::is_some))
            .unwrap_or(false)
    };
    while !all_back(&captures) {
        if start.elapsed() > Duration::from_secs(60) {
            return Err(RenderError::Readback("no image after 60 s".into()));
        }
        app.update();
        std::thread::sleep(Duration::from_millis(1));
    }
    for camera in cameras {
        app.world_mut().despawn(camera);
    }
    for target in targets {
        app.world_mut()
            .resource_mut::<Assets<Image>>()
            .remove(&target);
    }
    let captures = captures
        .lock()
        .map_err(|_| RenderError::Readback("a capture panicked".into()))?
        .clone();
    captures
        .into_iter()
        .zip(shots)
        .map(|(bytes, shot)| {
            let bytes = bytes.unwrap_or_default();
            decode_rgba16f(&bytes, shot.size.0, shot.size.1, shot.mirror)
        })
        .collect()
}

/// Shots drawn in one frame: the tiles of a 4096-pixel ODS image take a dozen frames.
const BATCH: usize = 256;

/// The side of the images the cameras draw into while the scene reaches the GPU, pixels.
const PREPARE_SIDE: u32 = 16;

fn set_active(app: &mut App, cameras: &[Entity], active: bool) {
    for &entity in cameras {
        if let Some(mut camera) = app.world_mut().get_mut::<Camera>(entity) {
            camera.is_active = active;
        }
    }
}

/// Rows of RGBA16F (row padding allowed) as linear RGB, mirrored left to right if asked.
fn decode_rgba16f(
    bytes: &[u8],
    width: u32,
    height: u32,
    mirror: bool,
) -> Result<Plane<Vec3>, RenderError> {
    let row = bytes.len() / height.max(1) as usize;
    if row < width as usize * 8 || bytes.len() != row * height as usize {
        return Err(RenderError::Readback(format!(
            "{} bytes for a {width}×{height} RGBA16F image",
            bytes.len()
        )));
    }
    Ok(Plane::from_fn(width, height, |x, y| {
        let x = if mirror { width - 1 - x } else { x };
        let p = y as usize * row + x as usize * 8;
        let h = |k: usize| half::f16::from_le_bytes([bytes[p + k], bytes[p + k + 1]]).to_f32();
        Vec3::new(h(0), h(2), h(4))
    }))
}

/// Linear radiance as 8-bit sRGB (clamped to [0, 1]; NaN gives 0).
pub fn srgb8(linear: &Plane<Vec3>) -> Plane<[u8; 3]> {
    let (w, h) = linear.size();
    Plane::from_fn(w, h, |x, y| {
        let c = linear.get(x, y);
        pano::colour::srgb8_from_linear_rgb(c.as_dvec3())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padded_rows_and_mirroring_decode() {
        // 2×1 pixels, rows padded to 24 bytes: (1, 0, 0) then (0, 1, 0).
        let mut bytes = vec![0u8; 24];
        bytes[0..2].copy_from_slice(&0x3c00u16.to_le_bytes());
        bytes[10..12].copy_from_slice(&0x3c00u16.to_le_bytes());
        let plain = decode_rgba16f(&bytes, 2, 1, false).unwrap();
        assert_eq!(plain.get(0, 0), Vec3::X);
        let mirrored = decode_rgba16f(&bytes, 2, 1, true).unwrap();
        assert_eq!(mirrored.get(0, 0), Vec3::Y);
        assert!(
            decode_rgba16f(&bytes[..12], 2, 1, false).is_err(),
            "a row shorter than its pixels"
        );
        assert!(
            decode_rgba16f(&bytes[..23], 2, 2, false).is_err(),
            "rows of unequal length"
        );
    }
}

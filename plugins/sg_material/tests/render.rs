//! The material through Bevy's real renderer: a floor and a turned box lit by SG lights, drawn
//! headless into a half-float image (Mesa's software Vulkan where there is no GPU), read back and
//! compared pixel by pixel with the `lighting` crate's f64 model, evaluated on the CPU at each
//! pixel centre's ray hit. Also checks that the room surface is drawn exactly as its photograph.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

use bevy::app::PluginsState;
use bevy::asset::RenderAssetUsages;
use bevy::camera::{Exposure, Hdr, RenderTarget};
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::image::ImageSampler;
use bevy::math::DVec3;
use bevy::prelude::*;
use bevy::render::RenderPlugin;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};
use bevy::render::storage::ShaderBuffer;
use bevy::render::view::Msaa;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::window::ExitCondition;
use lighting::model::light_value;
use lighting::specular::light_specular;
use lighting::{Ambient, Lighting};
use lighting_bevy::{SgAmbient, SgLight};
use room_bevy::RoomSurface;
use sg_material::{
    SgLightBuffer, SgMaterial, SgMaterialPlugin, SgSurface, panorama_cubemap, photo_skybox,
};

const W: u32 = 160;
const H: u32 = 120;
const FOV_Y: f32 = 0.9;
const EYE: Vec3 = Vec3::new(0.2, 1.3, 2.4);

/// The box: centre, half size, turn about +Y.
const BOX_CENTRE: Vec3 = Vec3::new(0.3, 0.35, -0.2);
const BOX_HALF: f32 = 0.35;
const BOX_TURN: f32 = 0.5;
const FLOOR_HALF: f32 = 3.0;

const FLOOR_ALBEDO: Vec3 = Vec3::new(0.7, 0.6, 0.5);
const BOX_ALBEDO: Vec3 = Vec3::new(0.3, 0.5, 0.8);
const BOX_ROUGHNESS: f32 = 0.3;
const BOX_F0: f32 = 0.04;

fn lights() -> Vec<lighting::SgLight> {
    vec![
        // A spot overhead.
        lighting::SgLight {
            colour: DVec3::new(3.0, 2.7, 2.2),
            position_m: DVec3::new(-0.2, 2.2, 0.1),
            axis: DVec3::new(0.1, -1.0, 0.0),
            sharpness: 3.0,
            decay: 2.0,
        },
        // A lamp 25 cm off the floor beside the box: a soft, near light (small λ).
        lighting::SgLight {
            colour: DVec3::new(0.25, 0.3, 0.45),
            position_m: DVec3::new(-0.6, 0.25, 0.4),
            axis: DVec3::ZERO,
            sharpness: 0.0,
            decay: 1.5,
        },
    ]
}

/// A dim ambient brighter towards +X, negative towards −X (as order-2 fits of real rooms come
/// out on normals no room surface has): the shader must raise it to its floor as the CPU model
/// does.
fn ambient() -> Ambient {
    const Y00: f64 = 0.282_094_791_773_878_1;
    let mut sh = [[0.0; 3]; 9];
    sh[0] = [0.04 / Y00, 0.045 / Y00, 0.05 / Y00];
    sh[3] = [0.15, 0.16, 0.17];
    Ambient::Sh2(sh)
}

#[derive(Resource, Default)]
struct Captured(Option<Vec<u8>>);

fn standard_view() -> Transform {
    Transform::from_translation(EYE).looking_at(Vec3::new(0.2, 0.3, -0.2), Vec3::Y)
}

fn app() -> App {
    app_with(|_| {})
}

/// The headless app with the plugins `more` adds, ready to run.
fn app_with(more: impl FnOnce(&mut App)) -> App {
    // Bevy reports pipeline and asset errors through `tracing`: show them.
    let _ = tracing_subscriber::fmt()
        .with_max_level(tracing_subscriber::filter::LevelFilter::WARN)
        .try_init();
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
    .add_plugins(SgMaterialPlugin)
    .init_resource::<Captured>();
    more(&mut app);
    // What `App::run` does first: wait for the render device, then finish the plugins.
    while app.plugins_state() == PluginsState::Adding {
        bevy::tasks::tick_global_task_pools_on_main_thread();
    }
    app.finish();
    app.cleanup();
    app
}

fn camera(app: &mut App, clear: Color, view: Transform) -> Handle<Image> {
    let world = app.world_mut();
    let target = world
        .resource_mut::<Assets<Image>>()
        .add(Image::new_target_texture(
            W,
            H,
            TextureFormat::Rgba16Float,
            None,
        ));
    world.spawn((
        Camera3d::default(),
        Camera {
            clear_color: ClearColorConfig::Custom(clear),
            ..default()
        },
        RenderTarget::Image(target.clone().into()),
        Hdr,
        Tonemapping::None,
        Msaa::Off,
        Projection::Perspective(PerspectiveProjection {
            fov: FOV_Y,
            ..default()
        }),
        view,
    ));
    target
}

/// The only camera of `app`: [`camera`] with the photo skybox of `cube` behind everything.
fn skybox_camera(app: &mut App, view: Transform, cube: Handle<Image>) -> Handle<Image> {
    let mut cameras = app.world_mut().query_filtered::<Entity, With<Camera3d>>();
    let old: Vec<Entity> = cameras.iter(app.world()).collect();
    for entity in old {
        app.world_mut().despawn(entity);
    }
    let target = camera(app, Color::BLACK, view);
    let cam = cameras.single(app.world()).unwrap();
    app.world_mut()
        .entity_mut(cam)
        .insert(photo_skybox(cube, &Exposure::default()));
    target
}

/// Runs frames until the pipelines are ready, then reads the target back as linear RGB.
fn render(app: &mut App, target: Handle<Image>) -> Vec<[f32; 3]> {
    for _ in 0..4 {
        app.update();
    }
    app.world_mut().spawn(Screenshot::image(target)).observe(
        |done: On<ScreenshotCaptured>, mut out: ResMut<Captured>| {
            out.0 = done.image.data.clone();
        },
    );
    for _ in 0..200 {
        app.update();
        if app.world().resource::<Captured>().0.is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let bytes = app
        .world_mut()
        .resource_mut::<Captured>()
        .0
        .take()
        .expect("the render target was read back");
    assert_eq!(bytes.len(), (W * H * 8) as usize, "RGBA16F, no row padding");
    bytes
        .chunks_exact(8)
        .map(|p| {
            let h = |i: usize| half::f16::from_le_bytes([p[i], p[i + 1]]).to_f32();
            [h(0), h(2), h(4)]
        })
        .collect()
}

/// The world direction of the ray through pixel position `(px, py)`.
fn ray(px: f64, py: f64, view: &Transform) -> DVec3 {
    let t = (f64::from(FOV_Y) * 0.5).tan();
    let aspect = f64::from(W) / f64::from(H);
    let local = DVec3::new(
        (2.0 * px / f64::from(W) - 1.0) * t * aspect,
        (1.0 - 2.0 * py / f64::from(H)) * t,
        -1.0,
    );
    (view.rotation.as_dquat() * local).normalize_or_zero()
}

/// What a pixel's ray hits: the surface (0 floor, 1..=6 a box face), point and normal.
fn trace(px: f64, py: f64, view: &Transform) -> Option<(u32, DVec3, DVec3)> {
    let dir = ray(px, py, view);
    let origin = view.translation.as_dvec3();
    let mut best: Option<(f64, u32, DVec3)> = None;
    // The floor, y = 0.
    if dir.y < 0.0 {
        let s = -origin.y / dir.y;
        let p = origin + s * dir;
        if p.x.abs() <= f64::from(FLOOR_HALF) && p.z.abs() <= f64::from(FLOOR_HALF) {
            best = Some((s, 0, DVec3::Y));
        }
    }
    // The box, by slabs in its own frame.
    let turn = Quat::from_rotation_y(BOX_TURN).as_dquat();
    let (o, d) = (
        turn.inverse() * (origin - BOX_CENTRE.as_dvec3()),
        turn.inverse() * dir,
    );
    let half = f64::from(BOX_HALF);
    let (mut near, mut far, mut axis) = (f64::NEG_INFINITY, f64::INFINITY, 0usize);
    for k in 0..3 {
        let (a, b) = ((-half - o[k]) / d[k], (half - o[k]) / d[k]);
        let (a, b) = (a.min(b), a.max(b));
        if a > near {
            near = a;
            axis = k;
        }
        far = far.min(b);
    }
    if near <= far && near > 0.0 && best.is_none_or(|(s, _, _)| near < s) {
        let mut n = DVec3::ZERO;
        n[axis] = -d[axis].signum();
        let face = 1 + 2 * axis as u32 + u32::from(n[axis] > 0.0);
        best = Some((near, face, turn * n));
    }
    best.map(|(s, id, n)| (id, origin + s * dir, n))
}

/// Whether the box blocks the segment from just off the surface at `p` (normal `n`) to `light`.
fn blocked(p: DVec3, n: DVec3, light: DVec3) -> bool {
    let turn = Quat::from_rotation_y(BOX_TURN).as_dquat();
    let o = turn.inverse() * (p + 1e-4 * n - BOX_CENTRE.as_dvec3());
    let d = turn.inverse() * (light - p);
    let half = f64::from(BOX_HALF);
    let (mut near, mut far) = (0.0f64, 1.0f64);
    for k in 0..3 {
        if d[k].abs() < 1e-12 {
            if o[k].abs() > half {
                return false;
            }
            continue;
        }
        let (a, b) = ((-half - o[k]) / d[k], (half - o[k]) / d[k]);
        near = near.max(a.min(b));
        far = far.min(a.max(b));
    }
    near <= far
}

/// Whether light `light` is seen alike from every point within 3 cm of `p` on its surface: the
/// shadow map's filter blurs its edge over about that.
fn clear_of_shadow_edges(p: DVec3, n: DVec3, light: DVec3) -> bool {
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let here = blocked(p, n, light);
    [u, -u, v, -v, u + v, u - v, -u + v, -u - v]
        .iter()
        .all(|&t| blocked(p + 0.03 * t, n, light) == here)
}

#[test]
#[expect(
    clippy::too_many_lines,
    reason = "one scene, then each term checked against the model in turn, as the README's table lists them"
)]
fn the_gpu_draws_what_the_cpu_model_computes() {
    let mut app = app();
    app.insert_resource(SgAmbient(ambient()));
    for light in lights() {
        app.world_mut().spawn(SgLight::from_model(&light));
    }
    app.update(); // the light buffer is written, its count known
    let buffer = app.world().resource::<SgLightBuffer>().clone();
    assert_eq!(buffer.count, 2);
    let world = app.world_mut();
    let (floor_mesh, box_mesh) = {
        let mut meshes = world.resource_mut::<Assets<Mesh>>();
        (
            meshes.add(
                Plane3d::default()
                    .mesh()
                    .size(2.0 * FLOOR_HALF, 2.0 * FLOOR_HALF),
            ),
            meshes.add(Cuboid::from_length(2.0 * BOX_HALF)),
        )
    };
    let (floor_material, box_material) = {
        let mut materials = world.resource_mut::<Assets<SgMaterial>>();
        let surface = |albedo: Vec3| SgSurface {
            base_colour: albedo.extend(1.0),
            roughness: BOX_ROUGHNESS,
            f0: BOX_F0,
        };
        (
            materials.add(SgMaterial::lit(&buffer, surface(FLOOR_ALBEDO), false)),
            materials.add(SgMaterial::lit(&buffer, surface(BOX_ALBEDO), true)),
        )
    };
    world.spawn((Mesh3d(floor_mesh), MeshMaterial3d(floor_material)));
    // A piece of furniture: the lights have shadow maps while there is one.
    world.spawn((
        Mesh3d(box_mesh),
        MeshMaterial3d(box_material),
        sg_material::SgOccluder {
            centre: Vec3::ZERO,
            half_extents: Vec3::splat(BOX_HALF),
        },
        Transform::from_translation(BOX_CENTRE).with_rotation(Quat::from_rotation_y(BOX_TURN)),
    ));
    let view = standard_view();
    let target = camera(&mut app, Color::BLACK, view);
    let gpu = render(&mut app, target);

    let lighting = Lighting {
        lights: lights(),
        ambient: ambient(),
    };
    let eye = EYE.as_dvec3();
    let (mut compared, mut worst, mut worst_at) = (0, 0.0f64, (0, 0));
    let mut shadowed = 0usize;
    let mut picture = Vec::with_capacity((W * H * 3) as usize);
    for y in 0..H {
        for x in 0..W {
            let g = gpu[(y * W + x) as usize];
            picture.extend(g.map(|v| lighting::output::srgb8(f64::from(v))));
            let centre = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let Some((id, p, n)) = trace(centre.0, centre.1, &view) else {
                assert!(
                    g.iter().all(|&v| v == 0.0),
                    "({x}, {y}) hits nothing: {g:?}"
                );
                continue;
            };
            // Skip pixels whose neighbourhood sees another surface: edges rasterise by coverage.
            let edge = [(-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0)]
                .iter()
                .any(|(dx, dy)| {
                    trace(centre.0 + dx, centre.1 + dy, &view).map(|h| h.0) != Some(id)
                });
            if edge {
                continue;
            }
            let (albedo, specular) = if id == 0 {
                (FLOOR_ALBEDO, false)
            } else {
                (BOX_ALBEDO, true)
            };
            // The CPU model with each light's visibility past the box (the GPU's shadow maps).
            if lighting
                .lights
                .iter()
                .any(|l| !clear_of_shadow_edges(p, n, l.position_m))
            {
                continue;
            }
            let seen: Vec<f64> = lighting
                .lights
                .iter()
                .map(|l| {
                    if blocked(p, n, l.position_m) {
                        0.0
                    } else {
                        1.0
                    }
                })
                .collect();
            shadowed += usize::from(id == 0 && seen.contains(&0.0));
            let mut irradiance = lighting.ambient.shading(n, lighting.ambient.floor());
            for (l, v) in lighting.lights.iter().zip(&seen) {
                irradiance +=
                    *v * l.colour * light_value(l.position_m, l.emission(), l.decay, p, n);
            }
            let mut cpu = albedo.as_dvec3() * irradiance;
            if specular {
                for (l, v) in lighting.lights.iter().zip(&seen) {
                    let s = *v
                        * light_specular(
                            l.position_m,
                            l.emission(),
                            l.decay,
                            p,
                            n,
                            (eye - p).normalize_or_zero(),
                            f64::from(BOX_ROUGHNESS),
                            f64::from(BOX_F0),
                        );
                    cpu += l.colour * s;
                }
            }
            for k in 0..3 {
                let err = (f64::from(g[k]) - cpu[k]).abs() / (cpu[k].abs() + 1e-3);
                if err > worst {
                    worst = err;
                    worst_at = (x, y);
                }
            }
            compared += 1;
        }
    }
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("sg_material_render.png");
    image_png(&out, &picture);
    println!(
        "{compared} pixels compared ({shadowed} of the floor in the box's shadow), worst relative error {worst:.2e} at {worst_at:?}; picture: {}",
        out.display()
    );
    assert!(
        shadowed > 200,
        "the box's shadow is compared: {shadowed} pixels"
    );
    assert!(
        compared > (W * H / 2) as usize,
        "only {compared} pixels compared"
    );
    // Half floats hold 11 significant bits (4.9e-4); the shader's f32 adds ~1e-5.
    assert!(
        worst < 2e-3,
        "worst relative error {worst:.3e} at {worst_at:?}"
    );
    // The comparison is not carried by the ambient term: under the spot the floor gets more than
    // ten times the ambient light.
    let spot = &lights()[0];
    let lit = light_value(
        spot.position_m,
        spot.emission(),
        spot.decay,
        DVec3::ZERO,
        DVec3::Y,
    );
    assert!(lit * spot.colour.x > 10.0 * 0.04, "{lit}");
}

#[test]
fn the_room_is_drawn_as_its_photograph() {
    let mut app = app();
    // A 4×4 texture of distinct sRGB codes (sampled nearest, so every pixel is one texel), as a
    // room's surface on a quad that fills most of the view.
    let codes: Vec<u8> = (0..16u16)
        .flat_map(|i| [i * 16 + 3, 255 - i * 13, (i * 37) % 251, 255].map(|c| c as u8))
        .collect();
    let world = app.world_mut();
    let mut image = Image::new(
        Extent3d {
            width: 4,
            height: 4,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        codes.clone(),
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::default(),
    );
    image.sampler = ImageSampler::nearest();
    let texture = world.resource_mut::<Assets<Image>>().add(image);
    let quad = world
        .resource_mut::<Assets<Mesh>>()
        .add(Rectangle::new(6.0, 4.4));
    let view = standard_view();
    let room = world
        .spawn((
            Mesh3d(quad),
            RoomSurface { texture },
            Transform::from_translation(EYE + view.forward() * 5.0).with_rotation(view.rotation),
        ))
        .id();
    let target = camera(&mut app, Color::BLACK, view);
    let gpu = render(&mut app, target);
    let handle = app
        .world()
        .get::<MeshMaterial3d<SgMaterial>>(room)
        .expect("the room got its material")
        .0
        .clone();
    let material = app
        .world()
        .resource::<Assets<SgMaterial>>()
        .get(&handle)
        .unwrap();
    assert!(material.unlit && material.texture.is_some());
    // Every pixel is the clear colour or one texel: encoded back to 8-bit sRGB, exactly its
    // codes. The unlit path adds nothing to the photograph.
    let texel_codes: Vec<[u8; 3]> = codes.chunks_exact(4).map(|c| [c[0], c[1], c[2]]).collect();
    let mut texels = 0;
    for (i, g) in gpu.iter().enumerate() {
        if g.iter().all(|&v| v == 0.0) {
            continue;
        }
        let code = g.map(|v| lighting::output::srgb8(f64::from(v)));
        assert!(
            texel_codes.contains(&code),
            "pixel {i}: {g:?} = {code:?} is no texel"
        );
        texels += 1;
    }
    assert!(
        texels > gpu.len() * 3 / 4,
        "{texels} of {} pixels show the room",
        gpu.len()
    );
}

#[test]
fn the_panorama_is_the_background_in_every_direction() {
    // A panorama whose colour says its direction: R, G, B = (d + 1)/2, in linear light.
    let eq = pano::Equirect::new(256, 128).unwrap();
    let colour = |d: DVec3| (d + DVec3::ONE) * 0.5;
    let photo = pano::Plane::from_fn(256, 128, |x, y| {
        pano::colour::srgb8_from_linear_rgb(colour(eq.dir_from_pixel_f64(x, y)))
    });
    let mut worst = 0i32;
    // Towards −Z and down, towards +X, and up towards +Z: every face is seen by one of them.
    let views = [
        standard_view(),
        Transform::from_translation(EYE).looking_at(EYE + Vec3::new(1.0, 0.1, 0.2), Vec3::Y),
        Transform::from_translation(EYE).looking_at(EYE + Vec3::new(-0.3, 0.9, 1.0), Vec3::Y),
        Transform::from_translation(EYE).looking_at(EYE + Vec3::new(-1.0, -0.8, 0.6), Vec3::Y),
    ];
    for view in views {
        let mut app = app();
        let cube = app
            .world_mut()
            .resource_mut::<Assets<Image>>()
            .add(panorama_cubemap(&photo, 64));
        let target = skybox_camera(&mut app, view, cube);
        let gpu = render(&mut app, target);
        for y in 0..H {
            for x in 0..W {
                let dir = ray(f64::from(x) + 0.5, f64::from(y) + 0.5, &view);
                let want = pano::colour::srgb8_from_linear_rgb(colour(dir));
                let got = gpu[(y * W + x) as usize].map(|v| lighting::output::srgb8(f64::from(v)));
                for k in 0..3 {
                    worst = worst.max((i32::from(got[k]) - i32::from(want[k])).abs());
                }
            }
        }
    }
    println!(
        "skybox: worst 8-bit difference {worst} over 4 views of {} pixels",
        W * H
    );
    // Two bilinear resamplings (panorama to faces, faces to pixels) and 8-bit faces: a few codes.
    // A face turned or mirrored would be off by a hundred.
    assert!(worst <= 4, "worst 8-bit difference {worst}");
}

/// The bundled demo room, built by `room_bevy` as `geometry` and drawn from the panorama's
/// centre in `views` (with the photograph as background where a depth mesh has holes), compared
/// pixel by pixel with the photograph sampled along each pixel's ray: the share of pixels within
/// 3 codes, the mean and the worst difference of a channel's sRGB code.
fn demo_room_against_photo(
    geometry: room::Geometry,
    views: &[Transform],
    picture: &str,
) -> (f64, f64, i32) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/bundles/demo");
    let bundle = pano::Bundle::load_all(&pano::BundleDir::open(&dir).unwrap()).unwrap();
    let photo = bundle.empty.clone().unwrap();
    let mut app = app_with(|app| {
        app.add_plugins(room_bevy::RoomPlugin);
    });
    app.world_mut()
        .resource_mut::<room_bevy::RoomConfig>()
        .options
        .geometry = geometry;
    app.world_mut().write_message(pano_bevy::SignalsReady {
        dir,
        bundle: std::sync::Arc::new(bundle),
    });
    let start = std::time::Instant::now();
    loop {
        app.update();
        let mut rooms = app
            .world_mut()
            .query_filtered::<(), (With<RoomSurface>, With<MeshMaterial3d<SgMaterial>>)>();
        if rooms.iter(app.world()).next().is_some() {
            break;
        }
        assert!(start.elapsed().as_secs() < 60, "no room within 60 s");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let used = app
        .world_mut()
        .query::<&room_bevy::RoomGeometry>()
        .iter(app.world())
        .next()
        .map(|g| g.0.used)
        .unwrap();
    if geometry != room::Geometry::Auto {
        assert_eq!(used, geometry);
    }
    let cube = app
        .world_mut()
        .resource_mut::<Assets<Image>>()
        .add(panorama_cubemap(&photo, 128));
    let (w, h) = photo.size();
    let linear = pano::Plane::from_fn(w, h, |x, y| {
        pano::colour::linear_rgb_from_srgb8(photo.get(x, y)).as_vec3()
    });
    let (mut worst, mut total, mut close, mut n) = (0i32, 0i64, 0usize, 0usize);
    let mut pixels = Vec::new();
    for view in views {
        let target = skybox_camera(&mut app, *view, cube.clone());
        let gpu = render(&mut app, target);
        for y in 0..H {
            for x in 0..W {
                let d = ray(f64::from(x) + 0.5, f64::from(y) + 0.5, view);
                let want = pano::colour::srgb8_from_linear_rgb(
                    pano::equirect::sample_dir(&linear, d).as_dvec3(),
                );
                let got = gpu[(y * W + x) as usize].map(|v| lighting::output::srgb8(f64::from(v)));
                let diff = (0..3)
                    .map(|k| (i32::from(got[k]) - i32::from(want[k])).abs())
                    .max()
                    .unwrap_or(0);
                worst = worst.max(diff);
                total += i64::from(diff);
                close += usize::from(diff <= 3);
                n += 1;
                if pixels.len() < (W * H * 3) as usize {
                    pixels.extend(got);
                }
            }
        }
    }
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(picture);
    image_png(&out, &pixels);
    let (share, mean) = (close as f64 / n as f64, total as f64 / n as f64);
    println!(
        "demo room as {:?}: {:.1} % of {n} pixels within 3 codes of the photograph, mean {mean:.2}, worst {worst}; picture: {}",
        used,
        100.0 * share,
        out.display()
    );
    (share, mean, worst)
}

/// The demo's depth mesh seen from its centre is its photograph, pixel for pixel within the two
/// resamplings.
#[test]
fn the_demo_room_seen_from_its_centre_is_its_photograph() {
    // Towards the image centre, towards +X and a little down, and up towards a corner.
    let views = [
        Transform::IDENTITY,
        Transform::IDENTITY.looking_to(Vec3::new(1.0, -0.3, 0.1), Vec3::Y),
        Transform::IDENTITY.looking_to(Vec3::new(-0.6, 0.5, 0.7), Vec3::Y),
    ];
    let (share, mean, _) =
        demo_room_against_photo(room::Geometry::Depth, &views, "sg_material_demo_room.png");
    assert!(
        share > 0.97 && mean < 1.5,
        "{share} within 3 codes, mean {mean}"
    );
}

/// The demo's planar room (a dozen triangles, the photo projected per fragment) seen from its
/// centre is its photograph, across the longitude seam (+Z) and at both poles too.
#[test]
fn the_planar_room_seen_from_its_centre_is_its_photograph() {
    let views = [
        Transform::IDENTITY,
        // The seam: column 0 and column W meet along +Z.
        Transform::IDENTITY.looking_to(Vec3::Z, Vec3::Y),
        Transform::IDENTITY.looking_to(Vec3::new(-0.2, 0.3, 1.0), Vec3::Y),
        // The poles, with the seam running through them.
        Transform::IDENTITY.looking_to(Vec3::Y, Vec3::Z),
        Transform::IDENTITY.looking_to(Vec3::NEG_Y, Vec3::Z),
    ];
    let (share, mean, worst) = demo_room_against_photo(
        room::Geometry::Planar,
        &views,
        "sg_material_planar_room.png",
    );
    assert!(
        share > 0.99 && mean <= 1.0,
        "{share} within 3 codes, mean {mean}, worst {worst}"
    );
}

/// On the room's layout floor the contact shadow is sampled from the texture baked on the CPU;
/// it draws what the shader's loop over the occluders draws wherever the floor is outside the
/// pieces' boxes, and is no lighter under them (where the loop leaves a piece out of its own
/// box). A piece moved after the bake moves its shadow.
#[test]
fn the_baked_floor_contact_draws_what_the_loop_draws() {
    let mut app = app();
    app.insert_resource(SgAmbient(ambient()));
    for light in lights() {
        app.world_mut().spawn(SgLight::from_model(&light));
    }
    // Two occluders without meshes: nothing casts a shadow map, the floor shows only the contact.
    // The first stands on the floor, the second 5 cm into it (the floor is inside its box).
    let boxes = [
        (BOX_CENTRE, Vec3::splat(BOX_HALF), BOX_TURN),
        (Vec3::new(-0.8, 0.2, 0.5), Vec3::new(0.5, 0.25, 0.3), 0.0),
    ];
    let pieces: Vec<Entity> = boxes
        .iter()
        .map(|&(centre, half, turn)| {
            app.world_mut()
                .spawn((
                    sg_material::SgOccluder {
                        centre: Vec3::ZERO,
                        half_extents: half,
                    },
                    Transform::from_translation(centre).with_rotation(Quat::from_rotation_y(turn)),
                ))
                .id()
        })
        .collect();
    let world = app.world_mut();
    let grey = Image::new(
        Extent3d {
            width: 2,
            height: 2,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        [180, 170, 160, 255].repeat(4),
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::default(),
    );
    let texture = world.resource_mut::<Assets<Image>>().add(grey);
    let floor = world.resource_mut::<Assets<Mesh>>().add(
        Plane3d::default()
            .mesh()
            .size(2.0 * FLOOR_HALF, 2.0 * FLOOR_HALF),
    );
    let layout = room_bevy::RoomLayout(room::Layout {
        floor_y: 0.0,
        ceiling_y: 2.5,
        walls: [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(x, z)| Vec2::new(x, z) * FLOOR_HALF)
            .to_vec(),
        openings: Vec::new(),
        manhattan: true,
        guessed_walls: Vec::new(),
    });
    let room = world
        .spawn((Mesh3d(floor), RoomSurface { texture }, layout.clone()))
        .id();
    let view = standard_view();
    let target = camera(&mut app, Color::BLACK, view);
    let baked = render(&mut app, target.clone());
    app.world_mut()
        .entity_mut(room)
        .remove::<room_bevy::RoomLayout>();
    let looped = render(&mut app, target.clone());
    // Where each pixel meets the floor, and whether that is inside a box (with a texel's margin).
    let origin = view.translation.as_dvec3();
    let inside = |x: u32, y: u32| -> Option<bool> {
        let d = ray(f64::from(x) + 0.5, f64::from(y) + 0.5, &view);
        let p = (origin - d * (origin.y / d.y)).as_vec3();
        (d.y < 0.0).then(|| {
            boxes.iter().any(|&(centre, half, turn)| {
                let local = Quat::from_rotation_y(-turn) * (p - centre);
                local.x.abs() < half.x + 0.02 && local.z.abs() < half.z + 0.02
            })
        })
    };
    let photo = pano::colour::linear_from_srgb8(180);
    let (mut compared, mut darkened, mut worst, mut under, mut dimmer) = (0, 0, 0.0f32, 0, 0);
    for y in 0..H {
        for x in 0..W {
            let i = (y * W + x) as usize;
            let (a, b) = (baked[i][0], looped[i][0]);
            match inside(x, y) {
                Some(false) => {
                    worst = worst.max((a - b).abs() / b.max(1e-3));
                    compared += 1;
                    darkened += usize::from(b < 0.95 * photo as f32);
                }
                Some(true) => {
                    assert!(
                        a <= b * 1.001,
                        "({x}, {y}) under a piece: {a} baked, {b} looped"
                    );
                    under += 1;
                    dimmer += usize::from(a < 0.98 * b);
                }
                None => {}
            }
        }
    }
    println!(
        "{compared} floor pixels compared, {darkened} darkened by the pieces, worst relative difference {worst:.2e}; {under} under the boxes, {dimmer} of them dimmer baked"
    );
    assert!(compared > (W * H / 2) as usize && darkened > 400 && under > 200);
    // The floor took the texture's path: only it darkens the floor inside a piece's own box.
    assert!(dimmer > 300, "{dimmer} of {under}");
    assert!(worst < 5e-3, "worst relative difference {worst:.3e}");
    // Baked again after the first piece moves 1 m along x: the floor by its old place clears.
    app.world_mut().entity_mut(room).insert(layout);
    app.world_mut()
        .get_mut::<Transform>(pieces[0])
        .unwrap()
        .translation
        .x += 1.0;
    let moved = render(&mut app, target.clone());
    let changed = baked
        .iter()
        .zip(&moved)
        .filter(|(a, b)| (a[0] - b[0]).abs() > 0.01 * a[0])
        .count();
    assert!(changed > 400, "{changed} pixels changed");
    // Moved back at the fast quality, which bakes nothing, then at full quality again: baked
    // where it stands.
    app.insert_resource(sg_material::SgQuality::FAST);
    app.world_mut()
        .get_mut::<Transform>(pieces[0])
        .unwrap()
        .translation
        .x -= 1.0;
    app.update();
    app.insert_resource(sg_material::SgQuality::FULL);
    let back = render(&mut app, target);
    let worst = baked
        .iter()
        .zip(&back)
        .map(|(a, b)| (a[0] - b[0]).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-3, "{worst}");
}

/// The light buffer is written in a frame where a light, its transform or the ambient term
/// changed, and in no other; materials follow the number of lights.
#[test]
fn the_light_buffer_is_rewritten_only_when_a_light_changes() {
    let mut app = app();
    app.update();
    let buffer = app.world().resource::<SgLightBuffer>().clone();
    let material = app
        .world_mut()
        .resource_mut::<Assets<SgMaterial>>()
        .add(SgMaterial::lit(&buffer, SgSurface::default(), false));
    let mut events = app
        .world()
        .resource::<Messages<AssetEvent<ShaderBuffer>>>()
        .get_cursor();
    let mut writes = |app: &mut App, frames: usize| {
        let mut n = 0;
        for _ in 0..frames {
            app.update();
            let messages = app.world().resource::<Messages<AssetEvent<ShaderBuffer>>>();
            n += events
                .read(messages)
                .filter(|e| e.is_modified(&buffer.buffer))
                .count();
        }
        n
    };
    writes(&mut app, 3); // whatever start-up did
    let lights: Vec<Entity> = lights()
        .iter()
        .map(|l| app.world_mut().spawn(SgLight::from_model(l)).id())
        .collect();
    assert_eq!(writes(&mut app, 5), 1, "spawning two lights");
    assert_eq!(writes(&mut app, 10), 0, "ten idle frames");
    let count = |app: &App| {
        let m = app
            .world()
            .resource::<Assets<SgMaterial>>()
            .get(&material)
            .unwrap();
        (app.world().resource::<SgLightBuffer>().count, m.light_count)
    };
    assert_eq!(count(&app), (2, 2));
    app.world_mut()
        .get_mut::<Transform>(lights[0])
        .unwrap()
        .translation
        .x += 0.5;
    assert_eq!(writes(&mut app, 5), 1, "moving a light");
    app.world_mut()
        .get_mut::<SgLight>(lights[1])
        .unwrap()
        .enabled = false;
    assert_eq!(writes(&mut app, 5), 1, "switching a light off");
    assert_eq!(count(&app), (1, 1));
    app.world_mut().despawn(lights[0]);
    assert_eq!(writes(&mut app, 5), 1, "removing a light");
    assert_eq!(count(&app), (0, 0));
    app.insert_resource(SgAmbient(Ambient::Constant([0.2; 3])));
    assert_eq!(writes(&mut app, 5), 1, "a new ambient term");
}

fn image_png(path: &std::path::Path, rgb: &[u8]) {
    let file = std::fs::File::create(path).unwrap();
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), W, H);
    encoder.set_color(png::ColorType::Rgb);
    encoder
        .write_header()
        .unwrap()
        .write_image_data(rgb)
        .unwrap();
}

//! # sg_material: the spherical-Gaussian material
//!
//! Furniture placed in a VISPI room is shaded by the lights fitted to the photograph. This crate
//! puts those lights on the GPU and draws with them:
//!
//! * [`SgMaterial`], a Bevy [`Material`] whose fragment shader (`shaders/sg_material.wgsl`, with
//!   the model in `shaders/sg_lighting.wgsl`) evaluates the `lighting` crate's model: the same
//!   equations, constants and names, in f32. Diffuse `ρ ⊙ (Σ cᵢ·gᵢ + A(n))`, optionally GGX
//!   specular by the warped-SG method, or unlit (the texture as it is).
//! * One storage buffer of lights and ambient for the whole scene ([`SgLightBuffer`]), built from
//!   the `lighting_bevy` [`SgLight`] entities and the [`SgAmbient`] resource and rewritten only in
//!   a frame where one of them changed.
//! * Shader definitions compile in only what a material uses: `SG_LIGHTS` (the number of lights,
//!   a constant loop bound), `SG_SPECULAR`, `SG_TEXTURE`, `SG_UNLIT`, `SG_SHADOWS`,
//!   `SG_ENVIRONMENT`, `SG_PROJECTED`.
//! * The room: every `room_bevy` room entity gets an unlit [`SgMaterial`] ([`SgMaterial::room`])
//!   with the emptied panorama as its texture, projected from the capture point per fragment
//!   (`SG_PROJECTED`: each fragment's equirectangular coordinate from its world position, so the
//!   layout's planes need two triangles a wall, and the seam and the poles are exact), so from
//!   the panorama's centre the room looks exactly like the photo (with `Tonemapping::None` on
//!   the camera, which is the caller's to set).
//! * Shadows ([`SgShadows`]): every enabled light also gets a Bevy `PointLight` of no intensity
//!   whose only use is its cube shadow map of the furniture; the shader finds the map of the
//!   light at its light's position. Furniture is shadowed light by light; the photographed room,
//!   which casts no shadows itself (its light is already in the photo), is darkened by the ratio
//!   of its SG shading with and without those shadows, so a chair darkens the floor under it
//!   without repainting the floor. Soft contact shadows: the room's ambient term is also
//!   occluded by an ellipsoid around the box of every [`SgOccluder`] (the analytic occlusion of a
//!   sphere, cos θ · (r/d)², in the ellipsoid's unit-sphere frame, faded out at two radii), so
//!   furniture stands on the photographed floor instead of floating over it; on the floor of the
//!   room's layout this is baked into a texture when a piece moves ([`Occluders::floor_contact`],
//!   [`SgLightBuffer::floor_contact`]) and sampled, not looped over per pixel. On the room, the
//!   lights' shadows fade out three radii from any piece: fitted lights sit where the fit to the
//!   photo's shading put them, not where the lamps are, and the long shadows they would throw
//!   across the room land where the photo shows none.
//! * The environment: [`panorama_cubemap`] turns the room's panorama into a cube map with mips
//!   when the room arrives (Bevy has no equirectangular skybox), kept in
//!   [`SgLightBuffer::environment`]. Specular surfaces reflect it (`SG_ENVIRONMENT`, in place
//!   of the lights' own specular lobes, which it already shows as the photo's windows and
//!   lamps), and [`photo_skybox`] shows it behind everything at the photograph's own colours.
//!
//! | | |
//! |---|---|
//! | schedule | `PostUpdate`, after transform propagation |
//! | sets | [`SgMaterialSystems::Upload`] |
//! | reads | `SgLight` + `GlobalTransform`, `SgOccluder` + `GlobalTransform`, `SgAmbient`, `SgShadows`, `SgQuality`, `RoomSurface` (added), `RoomLayout` (its floor) |
//! | writes | the `SgLightBuffer` storage buffers and floor contact texture, `SgMaterial` assets (light count, quality), the lights' `PointLight` (shadow maps only), the room's `MeshMaterial3d<SgMaterial>` and `NotShadowCaster` |

use bevy::asset::{RenderAssetUsages, uuid_handle};
use bevy::image::ImageSampler;
use bevy::light::{NotShadowCaster, PointLightShadowMap};
use bevy::mesh::MeshVertexBufferLayoutRef;
use bevy::pbr::{MaterialPipeline, MaterialPipelineKey};
use bevy::prelude::*;
use bevy::render::render_resource::{
    AsBindGroup, Extent3d, RenderPipelineDescriptor, ShaderType, SpecializedMeshPipelineError,
    TextureDimension, TextureFormat,
};
use bevy::render::storage::ShaderBuffer;
use bevy::shader::{Shader, ShaderDefVal, ShaderRef};
use bevy::transform::TransformSystems;
use lighting::Ambient;
use lighting_bevy::{SgAmbient, SgLight};
use room_bevy::{RoomLayout, RoomSurface};

mod environment;
mod pack;

pub use environment::{panorama_cubemap, photo_skybox};
pub use pack::{
    FLOOR_CONTACT_TEXELS, GPU_HEADER_BYTES, GPU_LIGHT_BYTES, GPU_OCCLUDER_BYTES,
    GPU_OCCLUDER_HEADER_BYTES, GpuLight, OCCLUDER_GRID, OCCLUDER_INFLATION, Occluders, pack_lights,
};

/// The model's functions (`#import vispi::sg_lighting`).
pub const SG_LIGHTING_SHADER: Handle<Shader> = uuid_handle!("6f0e7f5c-2d1b-4c8e-9a51-1f3b7c0d9e21");
/// The material's fragment shader.
pub const SG_MATERIAL_SHADER: Handle<Shader> = uuid_handle!("b3a4c1d2-8e7f-4a6b-9c0d-2e1f3a4b5c6d");

/// Registers the shaders, the material, the light buffer and its systems.
#[derive(Debug, Default)]
pub struct SgMaterialPlugin;

/// The plugin's systems, for others to order against.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum SgMaterialSystems {
    /// Writes the light buffer and gives new rooms their material.
    Upload,
}

/// The scene's one light buffer (ambient SH and the enabled lights, `pack::pack_lights` layout),
/// which every [`SgMaterial`] binds.
#[derive(Resource, Debug, Clone)]
pub struct SgLightBuffer {
    pub buffer: Handle<ShaderBuffer>,
    /// Lights in the buffer (the enabled `SgLight` entities).
    pub count: u32,
    /// The contact-shadow ellipsoids of the [`SgOccluder`]s ([`Occluders`] layout).
    pub occluders: Handle<ShaderBuffer>,
    /// What they do to the room's floor ([`Occluders::floor_contact`]): RG16F, the fraction of
    /// the ambient light left and how much of the lights' shadows to keep, over the occluder
    /// grid. The room's floor samples it instead of looping over the occluders.
    pub floor_contact: Handle<Image>,
    /// The room's photograph as a cube map with mips ([`panorama_cubemap`]), once there is a
    /// room: the background ([`photo_skybox`]) and what specular surfaces reflect.
    pub environment: Option<Handle<Image>>,
    /// The [`SgQuality`] the materials are at (new ones start at it): the resource's, without
    /// the shadows while no [`SgOccluder`] casts any.
    pub quality: SgQuality,
}

/// A box that darkens the photographed room's ambient light around it (a soft contact shadow):
/// its centre and half extents in the entity's frame. The furniture plugin gives every piece
/// its model's box. The lights' shadow maps are drawn only while there is at least one: the
/// shadow casters are the furniture.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct SgOccluder {
    pub centre: Vec3,
    pub half_extents: Vec3,
}

/// Whether the lights cast shadows (on by default), and the resolution of their cube maps.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct SgShadows {
    pub enabled: bool,
    /// Texels along a face's side (Bevy's `PointLightShadowMap`).
    pub map_size: usize,
}

impl Default for SgShadows {
    fn default() -> Self {
        SgShadows {
            enabled: true,
            map_size: 1024,
        }
    }
}

/// Which of the costly shading terms the materials draw (all, by default). On a software
/// rasteriser the shadows are most of a frame and the furniture's specular a tenth of it
/// (README, "Frame time"): an editor leaves them out while its view moves.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct SgQuality {
    /// The lights' shadows on the furniture, and the room's differential and contact shadows
    /// (without them the room is the photograph as it is).
    pub shadows: bool,
    /// The furniture's specular lobes and the photograph's reflection.
    pub specular: bool,
}

impl SgQuality {
    pub const FULL: SgQuality = SgQuality {
        shadows: true,
        specular: true,
    };
    pub const FAST: SgQuality = SgQuality {
        shadows: false,
        specular: false,
    };
}

impl Default for SgQuality {
    fn default() -> Self {
        SgQuality::FULL
    }
}

/// What a surface reflects.
#[derive(Clone, Copy, Debug, PartialEq, ShaderType)]
pub struct SgSurface {
    /// Linear albedo (multiplied by the texture, when there is one); alpha is opacity.
    pub base_colour: Vec4,
    /// GGX roughness `m` in [0.001, 1] (used with `specular`).
    pub roughness: f32,
    /// Reflectance at normal incidence (used with `specular`).
    pub f0: f32,
}

impl Default for SgSurface {
    fn default() -> Self {
        SgSurface {
            base_colour: Vec4::new(0.8, 0.8, 0.8, 1.0),
            roughness: 0.5,
            f0: 0.04,
        }
    }
}

/// The spherical-Gaussian material. Build it with [`SgMaterial::lit`] or [`SgMaterial::unlit`]:
/// both bind the scene's [`SgLightBuffer`].
#[derive(Asset, TypePath, AsBindGroup, Debug, Clone)]
#[bind_group_data(SgMaterialKey)]
pub struct SgMaterial {
    #[uniform(0)]
    pub surface: SgSurface,
    /// sRGB colour texture (the albedo, or what an unlit surface shows).
    #[texture(1)]
    #[sampler(2)]
    pub texture: Option<Handle<Image>>,
    #[storage(3, read_only)]
    pub lights: Handle<ShaderBuffer>,
    #[storage(4, read_only)]
    pub occluders: Handle<ShaderBuffer>,
    /// The floor's contact shadow ([`SgLightBuffer::floor_contact`]).
    #[texture(7)]
    #[sampler(8)]
    pub floor_contact: Handle<Image>,
    /// The photograph as a cube map, reflected by specular surfaces (set by the plugin).
    #[texture(5, dimension = "cube")]
    #[sampler(6)]
    pub environment: Option<Handle<Image>>,
    /// GGX specular on top of the diffuse term.
    pub specular: bool,
    /// Shows the texture (times `base_colour`) as it is: the photographed room.
    pub unlit: bool,
    /// The texture is an equirectangular panorama seen from the world origin: each fragment
    /// shows the texel of its own direction from there, whatever the mesh's UVs (the room,
    /// whose photograph was taken there).
    pub projected: bool,
    /// Each light's term is shadowed by the shadow casters (lit), or the photo is darkened by
    /// what the shadows take away (unlit): see [`SgShadows`].
    pub shadows: bool,
    /// Lights compiled into the shader; kept equal to [`SgLightBuffer::count`] by the plugin.
    pub light_count: u32,
    /// The terms drawn; kept equal to [`SgLightBuffer::quality`] by the plugin.
    pub quality: SgQuality,
}

/// The pipeline variant of a material: what its shader compiles in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SgMaterialKey {
    pub light_count: u32,
    pub specular: bool,
    pub textured: bool,
    pub unlit: bool,
    pub projected: bool,
    pub shadows: bool,
    pub environment: bool,
}

impl From<&SgMaterial> for SgMaterialKey {
    fn from(m: &SgMaterial) -> Self {
        SgMaterialKey {
            light_count: m.light_count,
            specular: m.specular && m.quality.specular,
            textured: m.texture.is_some(),
            unlit: m.unlit,
            projected: m.projected && m.texture.is_some(),
            shadows: m.shadows && m.quality.shadows,
            environment: m.specular && m.quality.specular && !m.unlit && m.environment.is_some(),
        }
    }
}

impl SgMaterial {
    /// A surface shaded by the scene's lights.
    pub fn lit(lights: &SgLightBuffer, surface: SgSurface, specular: bool) -> SgMaterial {
        SgMaterial {
            surface,
            texture: None,
            lights: lights.buffer.clone(),
            occluders: lights.occluders.clone(),
            floor_contact: lights.floor_contact.clone(),
            environment: lights.environment.clone(),
            specular,
            unlit: false,
            projected: false,
            shadows: true,
            light_count: lights.count,
            quality: lights.quality,
        }
    }

    /// A surface that shows `texture` as it is.
    pub fn unlit(lights: &SgLightBuffer, texture: Handle<Image>) -> SgMaterial {
        SgMaterial {
            surface: SgSurface {
                base_colour: Vec4::ONE,
                ..default()
            },
            texture: Some(texture),
            lights: lights.buffer.clone(),
            occluders: lights.occluders.clone(),
            floor_contact: lights.floor_contact.clone(),
            environment: None,
            specular: false,
            unlit: true,
            projected: false,
            shadows: true,
            light_count: lights.count,
            quality: lights.quality,
        }
    }

    /// The photographed room: `panorama` (equirectangular, taken at the world origin) projected
    /// from the origin per fragment and shown unlit, darkened by what the furniture takes away.
    pub fn room(lights: &SgLightBuffer, panorama: Handle<Image>) -> SgMaterial {
        SgMaterial {
            projected: true,
            ..SgMaterial::unlit(lights, panorama)
        }
    }

    /// The shader definitions of a pipeline variant.
    pub fn shader_defs(key: &SgMaterialKey) -> Vec<ShaderDefVal> {
        let mut defs = vec![ShaderDefVal::UInt("SG_LIGHTS".into(), key.light_count)];
        for (on, name) in [
            (key.specular, "SG_SPECULAR"),
            (key.textured, "SG_TEXTURE"),
            (key.unlit, "SG_UNLIT"),
            (key.projected, "SG_PROJECTED"),
            (key.shadows && key.light_count > 0, "SG_SHADOWS"),
            (key.environment, "SG_ENVIRONMENT"),
        ] {
            if on {
                defs.push(name.into());
            }
        }
        defs
    }
}

impl Material for SgMaterial {
    fn fragment_shader() -> ShaderRef {
        SG_MATERIAL_SHADER.into()
    }

    /// Blended where the base colour is not opaque. The room is drawn in Bevy's alpha-mask phase
    /// (its alpha is 1, so nothing is masked out; the shader discards nothing either), which
    /// comes after every opaque mesh: Bevy batches opaque meshes by material, not front to
    /// back, and drawn first the room shaded every pixel behind the furniture that then covered
    /// it; drawn last it fails the depth test there before it is shaded (a 50-piece frame on
    /// llvmpipe 0.75 times as long, the same pixels; README, "Frame time").
    fn alpha_mode(&self) -> AlphaMode {
        if self.surface.base_colour.w < 1.0 {
            AlphaMode::Blend
        } else if self.unlit && self.projected {
            AlphaMode::Mask(0.5)
        } else {
            AlphaMode::Opaque
        }
    }

    fn specialize(
        _pipeline: &MaterialPipeline,
        descriptor: &mut RenderPipelineDescriptor,
        _layout: &MeshVertexBufferLayoutRef,
        key: MaterialPipelineKey<Self>,
    ) -> Result<(), SpecializedMeshPipelineError> {
        if let Some(fragment) = descriptor.fragment.as_mut() {
            fragment
                .shader_defs
                .extend(SgMaterial::shader_defs(&key.bind_group_data));
        }
        Ok(())
    }
}

impl Plugin for SgMaterialPlugin {
    fn build(&self, app: &mut App) {
        let mut shaders = app.world_mut().resource_mut::<Assets<Shader>>();
        for (handle, source, path) in [
            (
                SG_LIGHTING_SHADER,
                include_str!("../../../shaders/sg_lighting.wgsl"),
                "shaders/sg_lighting.wgsl",
            ),
            (
                SG_MATERIAL_SHADER,
                include_str!("../../../shaders/sg_material.wgsl"),
                "shaders/sg_material.wgsl",
            ),
        ] {
            // Inserting under a fixed id cannot fail for a live `Assets` (the id is a UUID).
            let _ = shaders.insert(handle.id(), Shader::from_wgsl(source, path));
        }
        let mut buffers = app.world_mut().resource_mut::<Assets<ShaderBuffer>>();
        let mut add =
            |bytes: Vec<u8>| buffers.add(ShaderBuffer::new(&bytes, RenderAssetUsages::default()));
        let buffer = add(pack_lights(&[], &Ambient::Constant([0.0; 3])));
        let none = Occluders::new(&[]);
        let occluders = add(none.gpu_bytes(None));
        let floor_contact = app
            .world_mut()
            .resource_mut::<Assets<Image>>()
            .add(floor_contact_image(&none.floor_contact(0.0)));
        app.insert_resource(SgLightBuffer {
            buffer,
            count: 0,
            occluders,
            floor_contact,
            environment: None,
            quality: SgQuality::FULL,
        })
        .init_resource::<SgAmbient>()
        .init_resource::<SgShadows>()
        .init_resource::<SgQuality>()
        .add_plugins(MaterialPlugin::<SgMaterial>::default())
        .add_systems(
            PostUpdate,
            (
                upload_lights,
                upload_occluders,
                texture_rooms,
                shadow_maps,
                follow_quality,
            )
                .in_set(SgMaterialSystems::Upload)
                .after(TransformSystems::Propagate),
        );
    }
}

/// Rewrites the light buffer in a frame where a light or the ambient term changed, and keeps
/// every material's compiled light count equal to the buffer's.
#[allow(
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn upload_lights(
    lights: Query<(&SgLight, &GlobalTransform)>,
    changed: Query<
        (),
        (
            With<SgLight>,
            Or<(Changed<SgLight>, Changed<GlobalTransform>)>,
        ),
    >,
    mut removed: RemovedComponents<SgLight>,
    ambient: Res<SgAmbient>,
    mut state: ResMut<SgLightBuffer>,
    mut buffers: ResMut<Assets<ShaderBuffer>>,
    mut materials: ResMut<Assets<SgMaterial>>,
) {
    let removed = removed.read().count() > 0;
    if changed.is_empty() && !removed && !ambient.is_changed() {
        return;
    }
    let gpu: Vec<GpuLight> = lights
        .iter()
        .filter(|(light, _)| light.enabled)
        .map(|(light, at)| GpuLight::new(light, at.translation()))
        .collect();
    if let Some(mut buffer) = buffers.get_mut(&state.buffer) {
        buffer.data = Some(pack_lights(&gpu, &ambient.0));
    }
    let count = gpu.len() as u32;
    if count != state.count {
        state.count = count;
        let stale: Vec<_> = materials
            .iter()
            .filter(|(_, m)| m.light_count != count)
            .map(|(id, _)| id)
            .collect();
        for id in stale {
            if let Some(mut m) = materials.get_mut(id) {
                m.light_count = count;
            }
        }
    }
}

/// Puts every material at the [`SgQuality`] asked for, in a frame where it changed, without
/// the shadows while no furniture casts any (an unfurnished room is the photo as it is). The
/// shader's early return for the room's pixels that no piece darkens saves nothing on Mesa's
/// llvmpipe, which runs both sides of a branch that differs between pixels under a mask: the
/// compiled variant without shadows is what makes the empty room cheap (1280×720: its main
/// pass 142 → 27 ms, README "Frame time").
fn follow_quality(
    quality: Res<SgQuality>,
    casters: Query<(), With<SgOccluder>>,
    mut state: ResMut<SgLightBuffer>,
    mut materials: ResMut<Assets<SgMaterial>>,
) {
    let drawn = SgQuality {
        shadows: quality.shadows && !casters.is_empty(),
        ..*quality
    };
    if state.quality == drawn {
        return;
    }
    state.quality = drawn;
    let stale: Vec<_> = materials
        .iter()
        .filter(|(_, m)| m.quality != drawn)
        .map(|(id, _)| id)
        .collect();
    for id in stale {
        if let Some(mut m) = materials.get_mut(id) {
            m.quality = drawn;
        }
    }
}

/// Rewrites the occluder buffer in a frame where an occluder moved, changed, came or went, or
/// the room's layout did, and bakes the occluders' contact on the layout's floor (18 ms for
/// 50 pieces on this project's two cores, the dev profile), at a quality with shadows.
#[allow(
    clippy::type_complexity,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn upload_occluders(
    occluders: Query<(&SgOccluder, &GlobalTransform)>,
    changed: Query<
        (),
        Or<(
            (
                With<SgOccluder>,
                Or<(Changed<SgOccluder>, Changed<GlobalTransform>)>,
            ),
            Changed<RoomLayout>,
        )>,
    >,
    rooms: Query<&RoomLayout>,
    (mut removed, mut unlaid): (RemovedComponents<SgOccluder>, RemovedComponents<RoomLayout>),
    (state, quality): (Res<SgLightBuffer>, Res<SgQuality>),
    (mut buffers, mut images): (ResMut<Assets<ShaderBuffer>>, ResMut<Assets<Image>>),
) {
    let removed = removed.read().count() + unlaid.read().count() > 0;
    let resumed = quality.is_changed() && quality.shadows;
    if changed.is_empty() && !removed && !resumed {
        return;
    }
    let boxes: Vec<_> = occluders
        .iter()
        .map(|(o, at)| (at.affine(), o.centre, o.half_extents))
        .collect();
    let occluders = Occluders::new(&boxes);
    let floor_y = rooms
        .iter()
        .next()
        .map(|room| room.0.floor_y)
        // At a quality without shadows the shader takes no contact, and a piece dragged at
        // it is not baked every frame, only when the shadows come back.
        .filter(|y| y.is_finite() && !boxes.is_empty() && quality.shadows);
    if let Some(mut buffer) = buffers.get_mut(&state.occluders) {
        buffer.data = Some(occluders.gpu_bytes(floor_y));
    }
    if let Some(y) = floor_y
        && let Some(mut image) = images.get_mut(&state.floor_contact)
    {
        // The same size and format every time, so the texture is rewritten in place and the
        // materials' bind groups stay valid.
        *image = floor_contact_image(&occluders.floor_contact(y));
    }
}

/// The floor's contact texture: [`FLOOR_CONTACT_TEXELS`]² RG16F texels, filtered linearly.
fn floor_contact_image(texels: &[[f32; 2]]) -> Image {
    let side = FLOOR_CONTACT_TEXELS as u32;
    let data = texels
        .iter()
        .flatten()
        .flat_map(|v| half::f16::from_f32(*v).to_le_bytes())
        .collect();
    let mut image = Image::new(
        Extent3d {
            width: side,
            height: side,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        data,
        TextureFormat::Rg16Float,
        RenderAssetUsages::default(),
    );
    image.sampler = ImageSampler::linear();
    image
}

/// Keeps a shadow-only Bevy `PointLight` on every enabled light while shadows are on and used.
/// Bevy renders every shadow map in every frame, so a light has one only while something can
/// use it: shadows on, at a quality that draws them, and furniture to cast them (an empty room
/// is the photo as it is).
fn shadow_maps(
    mut commands: Commands,
    lights: Query<(Entity, &SgLight, Has<PointLight>)>,
    casters: Query<(), With<SgOccluder>>,
    (settings, quality): (Res<SgShadows>, Res<SgQuality>),
    mut map: ResMut<PointLightShadowMap>,
) {
    if settings.is_changed() && map.size != settings.map_size {
        map.size = settings.map_size;
    }
    let used = settings.enabled && quality.shadows && !casters.is_empty();
    for (entity, light, has) in &lights {
        let want = used && light.enabled;
        if want && !has {
            commands.entity(entity).insert(PointLight {
                intensity: 0.0,
                range: SHADOW_RANGE_M,
                radius: 0.0,
                shadow_maps_enabled: true,
                ..default()
            });
        } else if !want && has {
            commands.entity(entity).remove::<PointLight>();
        }
    }
}

/// The cube map of an RGBA8 panorama image, with faces a quarter of its width (16 to 1024).
fn environment_of(photo: &Image) -> Option<Image> {
    let (w, h) = (photo.width(), photo.height());
    let data = photo.data.as_ref()?;
    if data.len() != (w as usize) * (h as usize) * 4 {
        return None;
    }
    let photo = pano::Plane::from_fn(w, h, |x, y| {
        let i = ((y * w + x) * 4) as usize;
        [data[i], data[i + 1], data[i + 2]]
    });
    let mut cube = panorama_cubemap(&photo, (w / 4).clamp(16, 1024));
    cube.asset_usage = RenderAssetUsages::default();
    Some(cube)
}

/// How far a light's shadow map reaches: past any room.
const SHADOW_RANGE_M: f32 = 100.0;

/// Gives each new room entity its unlit photograph, and makes the photograph the environment
/// that every material reflects.
fn texture_rooms(
    mut commands: Commands,
    rooms: Query<(Entity, &RoomSurface), Added<RoomSurface>>,
    mut lights: ResMut<SgLightBuffer>,
    mut materials: ResMut<Assets<SgMaterial>>,
    mut images: ResMut<Assets<Image>>,
) {
    for (entity, surface) in &rooms {
        if let Some(cube) = images.get(&surface.texture).and_then(environment_of) {
            let cube = images.add(cube);
            lights.environment = Some(cube.clone());
            let ids: Vec<_> = materials.ids().collect();
            for id in ids {
                if let Some(mut m) = materials.get_mut(id)
                    && !m.unlit
                {
                    m.environment = Some(cube.clone());
                }
            }
        }
        let material = materials.add(SgMaterial::room(&lights, surface.texture.clone()));
        commands
            .entity(entity)
            .insert((MeshMaterial3d(material), NotShadowCaster));
    }
}

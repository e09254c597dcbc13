//! # furniture_bevy: pieces of furniture inside a Bevy app
//!
//! An entity with a [`FurnitureAsset`] (the glTF file it shows, and the scene's material
//! override) becomes a piece of furniture: [`FurniturePlugin`] reads the file with the
//! `furniture` crate on Bevy's `AsyncComputeTaskPool` (once per file, however many pieces show
//! it; the frame never waits), turns it into meshes, textures and [`SgMaterial`]s, and gives the
//! entity one child a part. The entity then carries [`FurnitureBounds`] (the model's box, for
//! collision and placement) and an [`SgOccluder`] of that box (its contact shadow) and a [`FurnitureReady`] message is written; a file that cannot be
//! read gives [`FurnitureFailed`] with the reason and a [`FurnitureMissing`] marker, and the
//! entity stays (a scene keeps the piece).
//!
//! Materials: glTF's metallic-roughness values are turned into the SG material's: the diffuse
//! albedo is the base colour times (1 − metalness), the normal-incidence reflectance is 0.04 for
//! a dielectric and the base colour's luminance for a metal (mixed by metalness), the GGX α is the
//! perceptual roughness squared. Pieces without an override share their file's materials.
//!
//! | | |
//! |---|---|
//! | schedule | `Update` |
//! | sets | [`FurnitureSystems::Load`] then [`FurnitureSystems::Dress`] |
//! | reads | `FurnitureAsset` (added or changed), the `SgLightBuffer` resource |
//! | writes | child entities (`Mesh3d`, `MeshMaterial3d<SgMaterial>`, `FurniturePart`), `FurnitureBounds`, `SgOccluder`, `FurnitureMissing`, `FurnitureReady` / `FurnitureFailed` messages, `Mesh`, `Image` and `SgMaterial` assets |

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use bevy::asset::RenderAssetUsages;
use bevy::image::{ImageAddressMode, ImageSampler, ImageSamplerDescriptor};
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, futures::check_ready};
use furniture::MaterialOverride;
use furniture::{FurnitureError, Model, Surface};
use sg_material::{SgLightBuffer, SgMaterial, SgOccluder, SgSurface};
use wgpu_types::{Extent3d, TextureDimension, TextureFormat};

/// Adds the furniture library, its messages and systems.
#[derive(Debug, Default)]
pub struct FurniturePlugin;

/// The plugin's systems, for others to order against.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum FurnitureSystems {
    /// Starts reading files no piece has asked for before; collects finished reads.
    Load,
    /// Gives pieces whose file is read their parts.
    Dress,
}

/// A piece of furniture: the glTF or GLB file it shows (an absolute path, or relative to the
/// working directory) and what replaces the file's material values.
#[derive(Component, Debug, Clone, PartialEq)]
#[require(Transform, Visibility)]
pub struct FurnitureAsset {
    pub path: PathBuf,
    pub material: Option<MaterialOverride>,
}

/// The model's box in the piece's own frame (metres), once it is read.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct FurnitureBounds {
    pub min: Vec3,
    pub max: Vec3,
}

impl FurnitureBounds {
    /// The piece's collider in the world: this box under its `transform`; `None` for a
    /// degenerate or non-finite one.
    pub fn collider(&self, transform: &Transform) -> Option<room::collide::Collider> {
        room::collide::Obb::from_local_aabb(
            transform.translation,
            transform.rotation,
            transform.scale,
            self.min,
            self.max,
        )
        .ok()
        .map(room::collide::Collider::Box)
    }
}

/// A piece whose file could not be read (it has no parts).
#[derive(Component, Debug, Clone)]
pub struct FurnitureMissing {
    pub reason: Arc<FurnitureError>,
}

/// One drawn part of a piece (a child of the `FurnitureAsset` entity).
#[derive(Component, Debug, Clone, Copy)]
pub struct FurniturePart;

/// A piece got its parts.
#[derive(Message, Debug, Clone)]
pub struct FurnitureReady {
    pub entity: Entity,
}

/// A piece's file could not be read.
#[derive(Message, Debug, Clone)]
pub struct FurnitureFailed {
    pub entity: Entity,
    pub error: Arc<FurnitureError>,
}

/// A file as the GPU draws it.
#[derive(Debug)]
struct Loaded {
    /// Each part's mesh and surface index.
    parts: Vec<(Handle<Mesh>, usize)>,
    surfaces: Vec<Surface>,
    textures: Vec<Handle<Image>>,
    /// The file's own materials, shared by pieces without an override.
    materials: Vec<Handle<SgMaterial>>,
    bounds: FurnitureBounds,
}

enum Entry {
    Reading(Task<Result<Model, FurnitureError>>),
    Ready(Arc<Loaded>),
    Failed(Arc<FurnitureError>),
}

/// Every file a piece has asked for, read once.
#[derive(Resource, Default)]
struct Library {
    files: HashMap<PathBuf, Entry>,
}

impl Plugin for FurniturePlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<FurnitureReady>()
            .add_message::<FurnitureFailed>()
            .init_resource::<Library>()
            .configure_sets(
                Update,
                (FurnitureSystems::Load, FurnitureSystems::Dress).chain(),
            )
            .add_systems(
                Update,
                (start_reads, collect_reads)
                    .chain()
                    .in_set(FurnitureSystems::Load),
            )
            .add_systems(Update, dress.in_set(FurnitureSystems::Dress));
    }
}

/// Marks a piece whose current file and override are drawn (or failed).
#[derive(Component, Debug, Clone, PartialEq)]
struct Dressed(FurnitureAsset);

fn start_reads(
    pieces: Query<&FurnitureAsset, Changed<FurnitureAsset>>,
    mut library: ResMut<Library>,
) {
    let pool = AsyncComputeTaskPool::get();
    for piece in &pieces {
        if !library.files.contains_key(&piece.path) {
            let path = piece.path.clone();
            let task = pool.spawn(async move { Model::load(&path) });
            library
                .files
                .insert(piece.path.clone(), Entry::Reading(task));
        }
    }
}

fn collect_reads(
    mut library: ResMut<Library>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut materials: ResMut<Assets<SgMaterial>>,
    lights: Res<SgLightBuffer>,
) {
    for entry in library.files.values_mut() {
        let Entry::Reading(task) = entry else {
            continue;
        };
        let Some(outcome) = check_ready(task) else {
            continue;
        };
        *entry = match outcome {
            Ok(model) => {
                let textures: Vec<Handle<Image>> = model
                    .textures
                    .iter()
                    .map(|t| images.add(texture_image(t)))
                    .collect();
                let (min, max) = model.bounds();
                let loaded = Loaded {
                    parts: model
                        .parts
                        .iter()
                        .map(|p| (meshes.add(part_mesh(p)), p.surface))
                        .collect(),
                    materials: model
                        .surfaces
                        .iter()
                        .map(|s| materials.add(sg_material(s, None, &textures, &lights)))
                        .collect(),
                    surfaces: model.surfaces,
                    textures,
                    bounds: FurnitureBounds { min, max },
                };
                Entry::Ready(Arc::new(loaded))
            }
            Err(err) => Entry::Failed(Arc::new(err)),
        };
    }
}

#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn dress(
    mut commands: Commands,
    pieces: Query<(Entity, &FurnitureAsset, Option<&Dressed>, Option<&Children>)>,
    parts: Query<(), With<FurniturePart>>,
    library: Res<Library>,
    lights: Res<SgLightBuffer>,
    mut materials: ResMut<Assets<SgMaterial>>,
    mut ready: MessageWriter<FurnitureReady>,
    mut failed: MessageWriter<FurnitureFailed>,
) {
    for (entity, piece, dressed, children) in &pieces {
        if dressed.is_some_and(|d| d.0 == *piece) {
            continue;
        }
        let loaded = match library.files.get(&piece.path) {
            Some(Entry::Ready(loaded)) => loaded.clone(),
            Some(Entry::Failed(err)) => {
                commands
                    .entity(entity)
                    .insert((
                        FurnitureMissing {
                            reason: err.clone(),
                        },
                        Dressed(piece.clone()),
                    ))
                    .remove::<FurnitureBounds>();
                failed.write(FurnitureFailed {
                    entity,
                    error: err.clone(),
                });
                continue;
            }
            _ => continue,
        };
        for child in children.into_iter().flatten() {
            if parts.contains(*child) {
                commands.entity(*child).despawn();
            }
        }
        let own: Vec<Handle<SgMaterial>> = match &piece.material {
            None => loaded.materials.clone(),
            Some(over) => loaded
                .surfaces
                .iter()
                .map(|s| materials.add(sg_material(s, Some(over), &loaded.textures, &lights)))
                .collect(),
        };
        commands
            .entity(entity)
            .remove::<FurnitureMissing>()
            .insert((
                loaded.bounds,
                SgOccluder {
                    centre: (loaded.bounds.min + loaded.bounds.max) / 2.0,
                    half_extents: (loaded.bounds.max - loaded.bounds.min) / 2.0,
                },
                Dressed(piece.clone()),
            ))
            .with_children(|c| {
                for (mesh, surface) in &loaded.parts {
                    c.spawn((
                        Mesh3d(mesh.clone()),
                        MeshMaterial3d(own[*surface].clone()),
                        FurniturePart,
                    ));
                }
            });
        ready.write(FurnitureReady { entity });
    }
}

/// glTF's metallic-roughness values as the SG material's (module docs), with the scene's
/// override on top.
fn sg_material(
    surface: &Surface,
    over: Option<&MaterialOverride>,
    textures: &[Handle<Image>],
    lights: &SgLightBuffer,
) -> SgMaterial {
    let metal = surface.metallic.clamp(0.0, 1.0);
    let [r, g, b, a] = surface.base_colour;
    let luminance = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let mut sg = SgSurface {
        base_colour: Vec4::new(r * (1.0 - metal), g * (1.0 - metal), b * (1.0 - metal), a),
        roughness: surface.roughness * surface.roughness,
        f0: 0.04 * (1.0 - metal) + luminance * metal,
    };
    if let Some(over) = over {
        if let Some(c) = over.base_colour {
            sg.base_colour = Vec4::from_array(c);
        }
        if let Some(m) = over.roughness {
            sg.roughness = m;
        }
        if let Some(f0) = over.f0 {
            sg.f0 = f0;
        }
    }
    sg.roughness = sg.roughness.clamp(1e-3, 1.0);
    let mut material = SgMaterial::lit(lights, sg, true);
    material.texture = surface.texture.and_then(|t| textures.get(t).cloned());
    material
}

fn part_mesh(part: &furniture::Part) -> Mesh {
    let uvs = if part.uvs.is_empty() {
        vec![[0.0, 0.0]; part.positions.len()]
    } else {
        part.uvs.clone()
    };
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, part.positions.clone())
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, part.normals.clone())
    .with_inserted_attribute(Mesh::ATTRIBUTE_UV_0, uvs)
    .with_inserted_indices(Indices::U32(part.indices.clone()))
}

/// An sRGB texture that repeats, as glTF's default sampler does.
fn texture_image(texture: &furniture::Texture) -> Image {
    let mut image = Image::new(
        Extent3d {
            width: texture.width,
            height: texture.height,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        texture.rgba.clone(),
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::default(),
    );
    image.sampler = ImageSampler::Descriptor(ImageSamplerDescriptor {
        address_mode_u: ImageAddressMode::Repeat,
        address_mode_v: ImageAddressMode::Repeat,
        ..ImageSamplerDescriptor::linear()
    });
    image
}

#[cfg(test)]
mod tests;

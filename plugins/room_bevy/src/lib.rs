//! # room_bevy: the emptied room inside a Bevy app
//!
//! [`RoomPlugin`] turns signals into the room furniture stands in. When a [`SignalsReady`]
//! message arrives (a bundle opened from disk, or signals just inferred), the plugin builds the
//! room's mesh and layout with the `room` crate on Bevy's `AsyncComputeTaskPool`, polling once
//! per frame and never waiting. When the build finishes it replaces the previous room with one
//! entity carrying the mesh ([`Mesh3d`]), the layout ([`RoomLayout`]), what the room is drawn
//! as and why ([`RoomGeometry`]: the layout's planes when it is plausible, else the depth mesh
//! with a closed backing behind its tears; `RoomConfig::options.geometry` asks) and the emptied
//! panorama as an image ([`RoomSurface`], which the material plugin projects from the capture
//! point per fragment so that from the centre the room looks exactly like the photo), puts the
//! collision geometry in the [`RoomCollision`] resource, and writes [`RoomBuilt`] (or
//! [`RoomFailed`] with the reason: missing depth or labels, no floor, walls that do not close).
//!
//! A [`RebuildRoom`] of a room drawn as planes is built in the frame it arrives (a few dozen
//! triangles) and replaces the room's mesh in place; one drawn from depth is rebuilt in the
//! background as on opening.
//!
//! The editor's drag asks [`RoomCollision`] every frame: resolve a piece against the floor,
//! ceiling, walls and other pieces, snap it to the floor or back-to-wall. Those queries take
//! microseconds (`room::collide`).
//!
//! | | |
//! |---|---|
//! | schedule | `Update` |
//! | sets | [`RoomSystems::Start`] then [`RoomSystems::Collect`], after `BundleSystems::Collect` |
//! | reads | `SignalsReady` and [`RebuildRoom`] messages, the [`RoomConfig`] resource, the bundle's `geometric-layout.ron` when there is one |
//! | writes | the room entity (`Mesh3d`, `RoomLayout`, `RoomGeometry`, `RoomSurface`, `Transform`), `RoomCollision`, `RoomSource`, `RoomBuilt` / `RoomFailed` messages, `Mesh` and `Image` assets |

use std::sync::Arc;

use bevy::asset::RenderAssetUsages;
use bevy::image::{Image, ImageAddressMode, ImageSampler, ImageSamplerDescriptor};
use bevy::mesh::{Indices, Mesh, Mesh3d, PrimitiveTopology};
use bevy::prelude::*;
use pano::Plane;
use pano_bevy::work::Work;
use pano_bevy::{BundleSystems, SignalsReady};
use room::collide::{CollideError, Collider, Resolution, RoomCollider, WallSnap};
use room::{Layout, Room, RoomError, RoomMesh, RoomOptions, RoomReport, build_room, rebuild_room};
use wgpu_types::{Extent3d, TextureDimension, TextureFormat};

/// Adds the room's messages, resources and systems.
#[derive(Debug, Default)]
pub struct RoomPlugin;

/// The plugin's systems, for others to order against.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum RoomSystems {
    /// Starts a build for each `SignalsReady` message.
    Start,
    /// Replaces the room entity with each finished build.
    Collect,
}

/// How rooms are built (camera height, triangle budget, depth tolerance), and the user's layout
/// when a scene has one: the room is then fitted to its depth and rebuilt with that layout.
#[derive(Resource, Debug, Clone, Default)]
pub struct RoomConfig {
    pub options: RoomOptions,
    pub layout: Option<Layout>,
}

/// Rebuild the current room with this layout: [`RoomLayout`] and [`RoomCollision`] change at
/// once, the mesh (the depth that lay on the old layout's planes moved onto the new ones)
/// follows from a background task with a [`RoomBuilt`].
#[derive(Message, Debug, Clone, PartialEq)]
pub struct RebuildRoom {
    pub layout: Layout,
}

/// What the current room was built from: its bundle, the layout fitted to its depth (what a
/// layout edit moves the depth from), and the layout the room has when nobody corrected it: the
/// fit's, or the photo's lines' (the bundle's `geometric-layout.ron`) where
/// `manhattan::choose` finds them the better, as `vispi room` does.
#[derive(Resource, Debug, Clone)]
pub struct RoomSource {
    pub bundle: Arc<pano::Bundle>,
    pub fitted: room::layout::LayoutFit,
    pub automatic: Layout,
}

/// The room's metric layout: floor, ceiling, walls, openings.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct RoomLayout(pub Layout);

/// What the room is drawn as (the layout's planes or the depth mesh), as asked, and why.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct RoomGeometry(pub room::GeometryChoice);

/// The emptied panorama the room is textured with: projected from the capture point (the world
/// origin) per fragment, as an equirectangular image that repeats in longitude.
#[derive(Component, Debug, Clone)]
pub struct RoomSurface {
    pub texture: Handle<Image>,
}

/// A room was built and spawned as `entity`.
#[derive(Message, Debug, Clone)]
pub struct RoomBuilt {
    pub entity: Entity,
    pub report: Arc<RoomReport>,
    /// Why the layout gives no collision geometry, when it does not ([`RoomCollision`] is then
    /// empty).
    pub collision_error: Option<Arc<CollideError>>,
}

/// A room could not be built from the signals; the previous room stays.
#[derive(Message, Debug, Clone)]
pub struct RoomFailed {
    pub error: Arc<RoomError>,
}

/// The current room's collision geometry; `None` until a room is built.
#[derive(Resource, Debug, Clone, Default)]
pub struct RoomCollision(pub Option<RoomCollider>);

impl RoomCollision {
    /// The translation that takes `piece` out of the room's walls, floor and ceiling and out of
    /// `others`; `None` while there is no room.
    pub fn resolve(
        &self,
        piece: &Collider,
        others: &[Collider],
    ) -> Option<Result<Resolution, CollideError>> {
        self.0.as_ref().map(|room| room.resolve(piece, others))
    }

    /// The vertical translation that puts `piece` on the floor.
    pub fn snap_to_floor(&self, piece: &Collider) -> Option<Result<Vec3, CollideError>> {
        self.0.as_ref().map(|room| room.snap_to_floor(piece))
    }

    /// Back-to-wall magnetism within `max_distance_m` of the nearest wall.
    pub fn snap_to_wall(
        &self,
        piece: &Collider,
        max_distance_m: f32,
    ) -> Option<Result<Option<WallSnap>, CollideError>> {
        self.0
            .as_ref()
            .map(|room| room.snap_to_wall(piece, max_distance_m))
    }
}

/// Marks the room entity, which the next build replaces.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct RoomEntity;

/// What a finished build hands to the main thread.
struct Built {
    room: Room,
    collider: Result<RoomCollider, CollideError>,
    bundle: Arc<pano::Bundle>,
    fitted: room::layout::LayoutFit,
    automatic: Layout,
    verdict: Option<room::build::LayoutVerdict>,
}

impl Built {
    fn new(
        room: Room,
        bundle: Arc<pano::Bundle>,
        fitted: room::layout::LayoutFit,
        automatic: Layout,
    ) -> Built {
        Built {
            collider: RoomCollider::new(&room.fit.layout),
            room,
            bundle,
            fitted,
            automatic,
            verdict: None,
        }
    }
}

/// A build's job ([`pano_bevy::work`]).
type BuildWork = Work<Result<Built, RoomError>>;

/// Marks a rebuild with a corrected layout: a newer one makes it moot.
#[derive(Component)]
struct Rebuilding;

impl Plugin for RoomPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<SignalsReady>()
            .add_message::<RoomBuilt>()
            .add_message::<RoomFailed>()
            .add_message::<RebuildRoom>()
            .init_resource::<RoomConfig>()
            .init_resource::<RoomCollision>()
            .configure_sets(
                Update,
                (RoomSystems::Start, RoomSystems::Collect)
                    .chain()
                    .after(BundleSystems::Collect),
            )
            .add_systems(
                Update,
                (start_builds, start_rebuilds).in_set(RoomSystems::Start),
            )
            .add_systems(Update, collect_builds.in_set(RoomSystems::Collect));
    }
}

fn start_builds(
    mut commands: Commands,
    mut signals: MessageReader<SignalsReady>,
    config: Res<RoomConfig>,
) {
    for ready in signals.read() {
        let bundle = ready.bundle.clone();
        let options = config.options.clone();
        let edited = config.layout.clone();
        let lines_file = ready.dir.join(room::build::GEOMETRIC_LAYOUT_FILE);
        let work = BuildWork::start("building the room", move || {
            let built = build_room(&bundle, &options)?;
            let fitted = built.fit.clone();
            // A bundle of `vispi infer` holds the lines' layout too: weighed as `vispi room`
            // weighs it (a broken file is no layout).
            let geometric = lines_file
                .exists()
                .then(|| room::build::read_layout(&lines_file).ok())
                .flatten();
            let (lines, verdict) =
                manhattan::choose::automatic(&bundle, &fitted, geometric.as_ref());
            let automatic = lines.unwrap_or_else(|| fitted.layout.clone());
            let room = match edited
                .as_ref()
                .or((automatic != fitted.layout).then_some(&automatic))
            {
                Some(layout) => rebuild_room(&bundle, &fitted, layout, &options)?,
                None => built,
            };
            let mut done = Built::new(room, bundle, fitted, automatic);
            done.verdict = verdict;
            Ok(done)
        });
        commands.spawn(work);
    }
}

#[allow(
    clippy::too_many_arguments,
    reason = "a Bevy system: its parameters are what it reads and writes"
)]
fn start_rebuilds(
    mut commands: Commands,
    mut rebuilds: MessageReader<RebuildRoom>,
    source: Option<Res<RoomSource>>,
    config: Res<RoomConfig>,
    mut rooms: Query<(&mut RoomLayout, &mut RoomGeometry, &Mesh3d), With<RoomEntity>>,
    mut collision: ResMut<RoomCollision>,
    in_flight: Query<Entity, With<Rebuilding>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut failed: MessageWriter<RoomFailed>,
) {
    let Some(last) = rebuilds.read().last() else {
        return;
    };
    let Some(source) = source else {
        return;
    };
    // A drag asks for a rebuild every frame: only the newest is wanted, and dropping a task
    // cancels it (an older one finishing last would also put back an older layout).
    for entity in &in_flight {
        commands.entity(entity).despawn();
    }
    // The layout and the collision follow at once; the mesh too when it is the layout's planes,
    // else when its task is done.
    collision.0 = RoomCollider::new(&last.layout).ok();
    // The planes are the layout itself: built here, without the comparison with the depth
    // that `rebuild_room` makes for the report.
    let choice = room::choose_geometry(config.options.geometry, &last.layout);
    if choice.used == room::Geometry::Planar {
        match room::shell::planar_mesh(&last.layout, None) {
            Ok(mesh) => {
                for (mut layout, mut geometry, handle) in &mut rooms {
                    layout.0 = last.layout.clone();
                    geometry.0 = choice.clone();
                    let _ = meshes.insert(handle.id(), bevy_mesh(&mesh));
                }
            }
            Err(problem) => {
                failed.write(RoomFailed {
                    error: Arc::new(problem.into()),
                });
            }
        }
        return;
    }
    for (mut layout, _, _) in &mut rooms {
        layout.0 = last.layout.clone();
    }
    let (bundle, fitted) = (source.bundle.clone(), source.fitted.clone());
    let (layout, options) = (last.layout.clone(), config.options.clone());
    let automatic = source.automatic.clone();
    let work = BuildWork::start("building the room", move || {
        let room = rebuild_room(&bundle, &fitted, &layout, &options)?;
        Ok(Built::new(room, bundle, fitted, automatic))
    });
    commands.spawn((work, Rebuilding));
}

fn collect_builds(
    mut commands: Commands,
    mut tasks: Query<(Entity, &mut BuildWork)>,
    rooms: Query<Entity, With<RoomEntity>>,
    (mut meshes, mut images): (ResMut<Assets<Mesh>>, ResMut<Assets<Image>>),
    mut collision: ResMut<RoomCollision>,
    mut built: MessageWriter<RoomBuilt>,
    mut failed: MessageWriter<RoomFailed>,
) {
    for (task_entity, mut task) in &mut tasks {
        let Some(outcome) = task.poll() else {
            continue;
        };
        commands.entity(task_entity).despawn();
        let done = match outcome {
            Ok(done) => done,
            Err(error) => {
                failed.write(RoomFailed {
                    error: Arc::new(error),
                });
                continue;
            }
        };
        for old in &rooms {
            commands.entity(old).despawn();
        }
        let mut report = RoomReport::new(&done.room);
        report.layout_choice = done.verdict;
        let report = Arc::new(report);
        let (collider, collision_error) = match done.collider {
            Ok(collider) => (Some(collider), None),
            Err(error) => (None, Some(Arc::new(error))),
        };
        collision.0 = collider;
        let mut entity = commands.spawn((
            RoomEntity,
            Mesh3d(meshes.add(bevy_mesh(&done.room.drawn_mesh()))),
            RoomLayout(done.room.fit.layout.clone()),
            RoomGeometry(done.room.geometry.clone()),
            Transform::default(),
            Name::new("room"),
        ));
        if let Some(empty) = done.bundle.empty.as_ref() {
            entity.insert(RoomSurface {
                texture: images.add(bevy_image(empty)),
            });
        }
        let id = entity.id();
        commands.insert_resource(RoomSource {
            bundle: done.bundle.clone(),
            fitted: done.fitted.clone(),
            automatic: done.automatic.clone(),
        });
        built.write(RoomBuilt {
            entity: id,
            report,
            collision_error,
        });
    }
}

/// The room mesh as a Bevy mesh: a triangle list with positions, normals and UVs.
pub fn bevy_mesh(mesh: &RoomMesh) -> Mesh {
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, mesh.positions.clone())
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, mesh.normals.clone())
    .with_inserted_attribute(Mesh::ATTRIBUTE_UV_0, mesh.uvs.clone())
    .with_inserted_indices(Indices::U32(mesh.indices.clone()))
}

/// An sRGB panorama as a Bevy image (RGBA8, sRGB) whose sampler repeats in longitude (u) and
/// clamps at the poles (v), filtering linearly without mipmaps: the photo at its own resolution,
/// with no seam where u wraps.
pub fn bevy_image(rgb: &Plane<[u8; 3]>) -> Image {
    let (width, height) = rgb.size();
    let data = rgb
        .data()
        .iter()
        .flat_map(|&[r, g, b]| [r, g, b, 255])
        .collect();
    let mut image = Image::new(
        Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        data,
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::default(),
    );
    image.sampler = ImageSampler::Descriptor(ImageSamplerDescriptor {
        address_mode_u: ImageAddressMode::Repeat,
        ..ImageSamplerDescriptor::linear()
    });
    image
}

#[cfg(test)]
mod tests;

//! The room the photo shows, emptied: what furniture stands in and collides with.
//!
//! Four parts, all engine-free (the Bevy adapter is the sibling crate `room_bevy`):
//!
//! * [`shell`]: the planar room, what a Manhattan photograph's empty room is drawn as: the
//!   layout's floor, ceiling and walls as one closed mesh, the panorama projected onto it from
//!   the capture point ([`build::choose_geometry`] decides between it and the depth mesh).
//! * [`mesh`]: the emptied room's depth as a triangle mesh on the sphere, closed across the
//!   longitude seam and at the poles, torn at depth discontinuities, simplified where the room is
//!   flat, textured with `empty.png` by equirectangular UVs so that from the panorama's centre it
//!   shows the photo; [`glb`] writes it as a glTF 2.0 binary.
//! * [`layout`]: the metric layout: floor and ceiling planes, the walls as a (Manhattan) polygon,
//!   doors and windows as openings in the walls.
//! * [`collide`]: the queries the editor's drag runs every frame: oriented boxes and convex hulls
//!   against the layout and against each other, the smallest translation out of a penetration,
//!   snapping to the floor and back-to-wall.
//!
//! World frame as everywhere in VISPI: metres, right-handed, +Y up, the panorama's centre of
//! projection at the origin.

pub mod build;
pub mod collide;
pub mod error;
pub mod glb;
pub mod layout;
pub mod mesh;
pub mod overlay;
pub mod planar;
pub mod shell;

pub use build::{
    Geometry, GeometryChoice, Room, RoomOptions, RoomReport, build_room, choose_geometry,
    rebuild_room, write_room,
};
pub use error::RoomError;
pub use layout::{Layout, LayoutProblem, Opening, OpeningKind};
pub use mesh::RoomMesh;

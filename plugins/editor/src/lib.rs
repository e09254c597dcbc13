//! # editor: the staging editor's document and its geometry, without the engine
//!
//! What a designer edits is a scene file ([`scene::SceneFile`]); everything on screen is drawn
//! from it. This crate holds the parts of `vispi edit` that need no window, so they build and
//! test in seconds:
//!
//! * [`Document`]: the open scene with undo and redo. Every change is one named [`Document::edit`]
//!   that keeps a copy of the file as it was before (scene files are a few kilobytes: a copy per
//!   entry is simpler and safer than inverse operations, and an undo restores exactly what was
//!   there). A drag is one entry, made when the drag ends, not one per frame. The document knows
//!   whether it differs from what was last saved, and saves atomically through `scene`.
//! * [`command`]: the edits as values ([`Command`]); [`Document::apply`] holds the editing rules
//!   (labels, what a duplicate is offset by, where a placed piece stands, which edits merge).
//! * [`pose`]: a piece's transform as translation, rotation and scale, to and from the file's
//!   Euler angles in degrees, and the snapping of the inspector's fields.
//! * [`placement`]: what a drag may do in the room: [`placement::sweep`] moves a piece towards
//!   where the pointer wants it in steps shorter than the piece, resolving collisions with the
//!   walls, floor, ceiling and other pieces at each step, so nothing passes through anything;
//!   [`placement::drop_to_support`] lowers a piece onto the floor or onto the highest piece
//!   under it.
//! * [`group`]: furniture groups (`scene::group`) taken from the wall behind them and laid on a
//!   wall of another room.
//! * [`layout`]: corrections to the room's layout (walls and corners moved, corners added and
//!   removed, heights, doors and windows), each checked to still be a room.
//! * [`recent`]: the list of recently opened scenes, kept in the user's config folder.
//! * [`recovery`]: autosave on a thread of its own, and the work it holds offered back when the
//!   scene opens again after a crash.
//! * [`walk`]: a walker's eye moved through the room, its body swept past walls and furniture
//!   (the walk view, and the headset's walkthrough in `xr`).
//!
//! Conventions are VISPI's: metres, right-handed, +Y up; the file's angles are degrees, applied
//! yaw first (Y, then X, then Z).

#![warn(missing_docs)]

pub mod command;
mod document;
pub mod group;
pub mod layout;
pub mod placement;
pub mod pose;
pub mod prefs;
pub mod recent;
pub mod recovery;
pub mod walk;

pub use command::{Applied, Command, CommandError};
pub use document::{Document, Edit};

/// A 4 × 3 m room for tests: walls at x = ±2, z = ±1.5.
#[cfg(test)]
fn test_room(floor_y: f32, ceiling_y: f32) -> room::Layout {
    room::Layout {
        floor_y,
        ceiling_y,
        walls: vec![
            glam::Vec2::new(-2.0, -1.5),
            glam::Vec2::new(2.0, -1.5),
            glam::Vec2::new(2.0, 1.5),
            glam::Vec2::new(-2.0, 1.5),
        ],
        openings: Vec::new(),
        manhattan: true,
        guessed_walls: Vec::new(),
    }
}

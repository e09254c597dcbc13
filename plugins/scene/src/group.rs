//! A furniture group: pieces arranged against a wall, saved on their own to be placed in other
//! rooms (a reading corner, a bed with its night tables).
//!
//! The pieces are [`Piece`]s whose transforms are in the group's **anchor frame**, not the
//! world's: the origin is on the floor at the foot of the wall behind the group, +X runs along
//! that wall (to the right for someone in the room facing it), +Y is up from the floor and +Z
//! points out of the wall into the room. A piece with its back to the wall and its front to the
//! room has no rotation. Assets are relative to the group file's folder. Placed in a room, the
//! frame is laid on the chosen wall and the pieces follow it; the file itself says nothing about
//! either room.
//!
//! ```ron
//! (
//!     version: 1,
//!     pieces: [
//!         (asset: "../assets/furniture/sofa.glb", translation_m: (0.0, 0.0, 0.45)),
//!         (asset: "../assets/furniture/side-table.glb", translation_m: (1.3, 0.0, 0.3)),
//!     ],
//! )
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::{Piece, SceneError, parse, read_text, read_version, to_ron, write_atomic};

/// The newest group format this crate reads and the one it writes.
pub const GROUP_VERSION: u32 = 1;

/// A furniture group as it is on disk.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupFile {
    pub version: u32,
    /// The pieces, posed in the anchor frame.
    pub pieces: Vec<Piece>,
}

impl GroupFile {
    pub fn new(pieces: Vec<Piece>) -> GroupFile {
        GroupFile {
            version: GROUP_VERSION,
            pieces,
        }
    }

    pub fn to_ron(&self) -> String {
        to_ron(&GroupFile {
            version: GROUP_VERSION,
            ..self.clone()
        })
    }

    /// Parses `text` (the contents of `path`, for messages).
    pub fn from_ron(path: &Path, text: &str) -> Result<GroupFile, SceneError> {
        match read_version(path, text, GROUP_VERSION)? {
            1 => parse(path, text),
            found => Err(SceneError::UnknownVersion {
                path: path.to_owned(),
                found,
                known: GROUP_VERSION,
            }),
        }
    }

    pub fn load(path: &Path) -> Result<GroupFile, SceneError> {
        GroupFile::from_ron(path, &read_text(path)?)
    }

    /// Saves atomically, keeping the previous file as `.bak`.
    pub fn save(&self, path: &Path) -> Result<(), SceneError> {
        write_atomic(path, &self.to_ron())
    }
}

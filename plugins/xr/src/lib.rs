//! The headset walkthrough without the engine (the `xr_bevy` crate runs it in Bevy through
//! OpenXR):
//!
//! - [`runtime`]: which OpenXR runtime the loader will use, found by the loader's own rules, so a
//!   walkthrough that cannot start says why;
//! - [`rig`]: where the headset's tracked space (the stage) lies in the room, at true scale with
//!   its floor on the room's floor, and how teleport, snap turn, the thumbstick and real steps
//!   move it without putting the user's head through a wall;
//! - [`teleport`]: the arc the controller throws and where on the floor it may land.
//!
//! The walker's body and its collision are the editor's walk view's ([`editor::walk`]), so the
//! headset and the desktop walk through a room the same way.

pub mod rig;
pub mod runtime;
pub mod teleport;

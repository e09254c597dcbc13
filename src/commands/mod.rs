//! One module per subcommand: each turns parsed arguments into calls on the capability crates
//! and prints what the user asked for.

pub mod align;
pub mod bundle;
pub mod doctor;
pub mod edit;
pub mod empty;
pub mod fit_lights;
pub mod import_s3d;
pub mod infer;
pub mod render;
pub mod room;
pub mod synth;

//! Writes the project's furniture catalogue as GLB files.
//!
//! `cargo run -p furniture --example make_furniture -- assets/furniture`

use std::path::PathBuf;

fn main() -> Result<(), String> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "assets/furniture".into()),
    );
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    for (name, model) in furniture::catalogue() {
        let path = dir.join(format!("{name}.glb"));
        let bytes = model.to_glb(name)?;
        std::fs::write(&path, &bytes)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        let (lo, hi) = model.bounds();
        println!(
            "{}: {} triangles, {:.2} × {:.2} × {:.2} m, {} KB",
            path.display(),
            model.triangle_count(),
            hi.x - lo.x,
            hi.y - lo.y,
            hi.z - lo.z,
            bytes.len() / 1024
        );
    }
    Ok(())
}

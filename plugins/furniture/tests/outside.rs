//! Models the project did not make: the Khronos SheenChair and Bevy's test scenes, when the
//! shared data folder is there (skipped otherwise, with a note).

use std::path::PathBuf;

use furniture::Model;

fn shared(relative: &str) -> Option<PathBuf> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/models")
        .join(relative);
    if path.exists() {
        Some(path)
    } else {
        eprintln!("skipped: {} is not here", path.display());
        None
    }
}

#[test]
fn reads_a_textured_gltf_with_node_transforms() {
    let Some(path) =
        shared("bevyengine+bevy/assets/models/MixedLightingExample/MixedLightingExample.gltf")
    else {
        return;
    };
    let model = Model::load(&path).unwrap();
    let (lo, hi) = model.bounds();
    eprintln!(
        "{} parts, {} surfaces, {} textures, {} triangles, bounds {lo} .. {hi}",
        model.parts.len(),
        model.surfaces.len(),
        model.textures.len(),
        model.triangle_count()
    );
    for s in &model.surfaces {
        eprintln!(
            "  {} {:?} tex {:?} r {} m {}",
            s.name, s.base_colour, s.texture, s.roughness, s.metallic
        );
    }
    assert!(
        !model.textures.is_empty(),
        "the chair's base colour is a texture"
    );
    for t in &model.textures {
        assert_eq!(t.rgba.len(), (t.width * t.height * 4) as usize);
    }
    assert!(model.parts.iter().all(|p| p.uvs.len() == p.positions.len()));
}

#[test]
fn reads_a_glb() {
    let Some(path) = shared("bevyengine+bevy/assets/models/CornellBox/CornellBox.glb") else {
        return;
    };
    let model = Model::load(&path).unwrap();
    let (lo, hi) = model.bounds();
    eprintln!(
        "{} parts, {} triangles, bounds {lo} .. {hi}",
        model.parts.len(),
        model.triangle_count()
    );
    assert!(model.triangle_count() > 10);
}

#[test]
fn a_missing_or_broken_file_is_a_clear_error() {
    let err = Model::load(std::path::Path::new("/no/such/chair.glb")).unwrap_err();
    assert!(err.to_string().contains("/no/such/chair.glb"), "{err}");
    let dir = std::env::temp_dir().join(format!("vispi-broken-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("broken.glb");
    std::fs::write(&path, b"glTF\x02\0\0\0garbage").unwrap();
    let err = Model::load(&path).unwrap_err();
    assert!(err.to_string().contains("broken.glb"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

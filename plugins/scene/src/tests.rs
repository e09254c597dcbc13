#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

use super::*;

fn chair() -> Piece {
    Piece {
        asset: PathBuf::from("assets/chair.glb"),
        name: None,
        translation_m: [0.5, -1.4, -1.0],
        rotation_deg: [0.0, 30.0, 0.0],
        scale: [1.0; 3],
        material: None,
    }
}

fn full_scene() -> SceneFile {
    let mut file = SceneFile::new("bundle");
    file.furniture.push(chair());
    file.furniture.push(Piece {
        name: Some("table".into()),
        scale: [1.2, 1.0, 1.2],
        material: Some(MaterialOverride {
            roughness: Some(0.3),
            ..Default::default()
        }),
        ..chair()
    });
    file.cameras.push(CameraBookmark {
        name: "door".into(),
        position_m: [1.0, 0.2, 2.0],
        yaw_deg: 45.0,
        pitch_deg: 0.0,
        fov_deg: DEFAULT_FOV_DEG,
    });
    file.camera_height_m = Some(1.6);
    file.geometry = room::Geometry::Depth;
    file.mask = Some("bundle-mask.png".into());
    file.mask_replaces = true;
    file.lights = Some(LightsFile {
        light_radius_m: 0.1,
        lights: Vec::new(),
        ambient: lighting::Ambient::Constant([0.1, 0.1, 0.1]),
    });
    file
}

#[test]
fn a_scene_round_trips_through_its_text() {
    let file = full_scene();
    let text = file.to_ron();
    assert!(text.contains("geometry: depth"), "{text}");
    assert!(
        text.contains("mask: \"bundle-mask.png\"") && text.contains("mask_replaces: true"),
        "{text}"
    );
    // Auto is the default and is left out, as are no mask and a mask that adds.
    assert!(!SceneFile::new("bundle").to_ron().contains("geometry"));
    assert!(!SceneFile::new("bundle").to_ron().contains("mask"));
    assert_eq!(
        SceneFile::from_ron(Path::new("s.ron"), &text).unwrap(),
        file
    );
}

#[test]
fn a_hand_written_scene_may_leave_options_bare() {
    let text = "(version: 1, source: \"b\", camera_height_m: 1.6, furniture: [(asset: \"c.glb\")])";
    let file = SceneFile::from_ron(Path::new("s.ron"), text).unwrap();
    assert_eq!(file.camera_height_m, Some(1.6));
    assert_eq!(file.furniture[0].scale, [1.0; 3]);
}

#[test]
fn fields_at_their_default_are_not_written() {
    let text = full_scene().to_ron();
    // The chair has scale 1, no name, no material; the bookmark the default field of view.
    assert_eq!(text.matches("scale").count(), 1, "{text}");
    assert_eq!(text.matches("name").count(), 2, "{text}");
    assert!(
        !text.contains("fov_deg") && !text.contains("pitch_deg"),
        "{text}"
    );
    assert!(
        !text.contains("layout") && !text.contains("base_colour"),
        "{text}"
    );
    let minimal = SceneFile::new("pano.jpg").to_ron();
    assert_eq!(
        minimal,
        "#![enable(implicit_some)]\n(\n    version: 1,\n    source: \"pano.jpg\",\n)\n"
    );
}

#[test]
fn parse_errors_say_the_line_and_column() {
    let text = "(\n    version: 1,\n    source: \"b\",\n    furnitur: [],\n)\n";
    let err = SceneFile::from_ron(Path::new("s.ron"), text).unwrap_err();
    let SceneError::Parse { line, column, .. } = &err else {
        panic!("{err}");
    };
    assert_eq!((*line, *column), (4, 5), "{err}");
    assert!(err.to_string().starts_with("s.ron:4:5: "), "{err}");
    assert!(err.to_string().contains("furnitur"), "{err}");
    let broken = SceneFile::from_ron(Path::new("s.ron"), "(version: 1, source: \"b\"").unwrap_err();
    assert!(
        matches!(broken, SceneError::Parse { line: 1, .. }),
        "{broken}"
    );
}

#[test]
fn a_newer_version_is_refused_and_no_version_is_an_error() {
    let err = SceneFile::from_ron(
        Path::new("s.ron"),
        "(version: 7, source: \"b\", hologram: 1)",
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            SceneError::TooNew {
                found: 7,
                known: 1,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("newer VISPI"), "{err}");
    let err = SceneFile::from_ron(Path::new("s.ron"), "(source: \"b\")").unwrap_err();
    assert!(matches!(err, SceneError::NoVersion { .. }), "{err}");
    let err = SceneFile::from_ron(Path::new("s.ron"), "(version: 0, source: \"b\")").unwrap_err();
    assert!(
        matches!(err, SceneError::UnknownVersion { found: 0, .. }),
        "{err}"
    );
}

#[test]
fn missing_assets_are_marked_and_saved_unchanged() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_owned();
    std::fs::create_dir_all(dir.join("bundle")).unwrap();
    std::fs::create_dir_all(dir.join("assets")).unwrap();
    std::fs::write(dir.join("assets/table.glb"), b"glTF").unwrap();
    let mut file = full_scene();
    file.furniture[1].asset = PathBuf::from("assets/table.glb");
    let path = dir.join("room.ron");
    std::fs::write(&path, file.to_ron()).unwrap();
    let scene = Scene::load(&path).unwrap();
    assert_eq!(scene.missing, vec![0]);
    assert!(!scene.source_missing);
    // The mask file is not there either: marked, and kept in the file.
    assert!(scene.mask_missing);
    scene.save().unwrap();
    assert_eq!(Scene::load(&path).unwrap().file, file);
    std::fs::write(dir.join("bundle-mask.png"), b"png").unwrap();
    assert!(!Scene::load(&path).unwrap().mask_missing);
}

#[test]
fn saving_keeps_the_previous_version_and_a_failed_save_changes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_owned();
    let path = dir.join("room.ron");
    let first = SceneFile::new("a.jpg");
    Scene::at(&path, first.clone()).save().unwrap();
    let second = full_scene();
    Scene::at(&path, second.clone()).save().unwrap();
    assert_eq!(Scene::load(&path).unwrap().file, second);
    let bak = std::fs::read_to_string(bak_path(&path)).unwrap();
    assert_eq!(SceneFile::from_ron(&path, &bak).unwrap(), first);
    // Nothing but the scene and its backup is left behind.
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["room.ron", "room.ron.bak"]);
    // Into a folder that does not exist: an error naming the file, and the scene keeps its path.
    let mut scene = Scene::load(&path).unwrap();
    let nowhere = dir.join("no/such/folder/room.ron");
    let err = scene.save_as(&nowhere).unwrap_err();
    assert!(err.to_string().contains("no/such/folder/room.ron"), "{err}");
    assert_eq!(scene.path, path);
    let err = Scene::load(&dir.join("absent.ron")).unwrap_err();
    assert!(matches!(err, SceneError::Read { .. }), "{err}");
}

#[test]
fn save_as_rewrites_relative_paths_for_the_new_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_owned();
    for d in ["bundle", "assets", "scenes/mine"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
    }
    std::fs::write(dir.join("assets/chair.glb"), b"glTF").unwrap();
    let mut scene = Scene::at(&dir.join("room.ron"), full_scene());
    assert!(!scene.source_missing);
    scene.save_as(&dir.join("scenes/mine/copy.ron")).unwrap();
    assert_eq!(scene.file.source, PathBuf::from("../../bundle"));
    assert_eq!(
        scene.file.mask,
        Some(PathBuf::from("../../bundle-mask.png"))
    );
    assert_eq!(
        scene.file.furniture[0].asset,
        PathBuf::from("../../assets/chair.glb")
    );
    let again = Scene::load(&dir.join("scenes/mine/copy.ron")).unwrap();
    assert!(!again.source_missing);
    assert_eq!(again.missing, Vec::<usize>::new());
}

#[test]
fn paths_are_made_relative_lexically() {
    let r = |t: &str, b: &str| relative_to(&normalise(Path::new(t)), &normalise(Path::new(b)));
    assert_eq!(r("/a/b/c.glb", "/a/d"), PathBuf::from("../b/c.glb"));
    assert_eq!(r("/a/./x/../b", "/a"), PathBuf::from("b"));
    assert_eq!(r("/a/b", "/a/b"), PathBuf::from(""));
}

#[test]
fn a_path_is_stored_relative_to_the_scene_folder() {
    let scene = Scene::at(Path::new("/rooms/flat/scene.ron"), SceneFile::new("bundle"));
    assert_eq!(
        scene.relative(Path::new("/rooms/assets/chair.glb")),
        PathBuf::from("../assets/chair.glb")
    );
    assert_eq!(
        scene.relative(Path::new("/rooms/flat/./lamp.glb")),
        PathBuf::from("lamp.glb")
    );
    assert_eq!(
        scene.resolve(&scene.relative(Path::new("/x/y.glb"))),
        PathBuf::from("/rooms/flat/../../x/y.glb")
    );
}

#[test]
fn a_group_round_trips_and_is_versioned() {
    use crate::group::GroupFile;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_owned();
    let group = GroupFile::new(vec![Piece {
        asset: "sofa.glb".into(),
        name: Some("sofa".into()),
        translation_m: [0.0, 0.0, 0.45],
        rotation_deg: [0.0; 3],
        scale: [1.0; 3],
        material: None,
    }]);
    let path = dir.join("corner.ron");
    group.save(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        !text.contains("rotation_deg"),
        "defaults are omitted: {text}"
    );
    assert_eq!(GroupFile::load(&path).unwrap(), group);
    let err = GroupFile::from_ron(&path, "(version: 2, pieces: [])").unwrap_err();
    assert!(matches!(err, SceneError::TooNew { found: 2, .. }), "{err}");
    let err = GroupFile::from_ron(&path, "(version: 1, pieces: [(asset: \"a\", colour: 1)])")
        .unwrap_err();
    assert!(matches!(err, SceneError::Parse { line: 1, .. }), "{err}");
    let err = GroupFile::load(&dir.join("none.ron")).unwrap_err();
    assert!(err.to_string().contains("none.ron"), "{err}");
}

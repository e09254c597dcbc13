//! The editor headless: every plugin but the window, egui and the renderer, on the demo scene.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use bevy::gizmos::transform_gizmo::{TransformGizmoPlugin, TransformGizmoState};
use bevy::render::storage::ShaderBuffer;
use furniture_bevy::FurnitureBounds;
use room_bevy::RoomCollision;
use scene_bevy::{OpenScene, ScenePiece};
use sg_material::{SgLightBuffer, SgMaterial};

use super::*;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn app() -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin::default(),
        bevy::input::InputPlugin,
        bevy::gizmos::GizmoPlugin,
        TransformGizmoPlugin,
        bevy::transform::TransformPlugin,
    ))
    .init_asset::<Mesh>()
    .init_asset::<bevy::mesh::skinning::SkinnedMeshInverseBindposes>()
    .init_asset::<Image>()
    .init_asset::<ShaderBuffer>()
    .init_asset::<SgMaterial>()
    .insert_resource(SgLightBuffer {
        buffer: Handle::default(),
        count: 0,
        occluders: Handle::default(),
        environment: None,
    })
    .add_plugins((
        pano_bevy::BundlePlugin,
        inference_bevy::InferencePlugin,
        lighting_bevy::LightingPlugin,
        room_bevy::RoomPlugin,
        furniture_bevy::FurniturePlugin,
        scene_bevy::ScenePlugin,
        EditorPlugin,
    ));
    app
}

fn run_until(app: &mut App, what: &str, done: impl Fn(&mut App) -> bool) {
    let start = Instant::now();
    while !done(app) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "timed out waiting for {what}"
        );
        app.update();
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// The demo scene copied into a scratch folder (so saves do not touch the repository).
fn scratch_scene(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vispi-editor-bevy-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let demo = workspace().join("scenes/demo.ron");
    let mut scene = scene::Scene::load(&demo).unwrap_or_else(|e| panic!("{e}"));
    let path = dir.join("demo.ron");
    scene.save_as(&path).unwrap_or_else(|e| panic!("{e}"));
    path
}

fn open(app: &mut App, path: &Path) {
    app.world_mut().write_message(OpenScene::file(path));
    run_until(app, "the scene", |app| {
        app.world().resource::<EditorDocument>().doc.is_some()
            && app.world().resource::<RoomCollision>().0.is_some()
            && pieces(app).iter().all(|p| p.2.is_some())
    });
    // One more frame: the world follows the adopted document.
    app.update();
}

/// Every piece: index, transform, bounds.
fn pieces(app: &mut App) -> Vec<(usize, Transform, Option<FurnitureBounds>)> {
    let mut q = app
        .world_mut()
        .query::<(&ScenePiece, &Transform, Option<&FurnitureBounds>)>();
    let mut v: Vec<_> = q
        .iter(app.world())
        .map(|(p, t, b)| (p.index, *t, b.copied()))
        .collect();
    v.sort_by_key(|p| p.0);
    v
}

fn piece_entity(app: &mut App, index: usize) -> Entity {
    let mut q = app.world_mut().query::<(Entity, &ScenePiece)>();
    q.iter(app.world())
        .find(|(_, p)| p.index == index)
        .map(|(e, _)| e)
        .unwrap_or_else(|| panic!("no piece {index}"))
}

/// Presses `keys` together as a keyboard would (the input plugin's messages), then lets go.
fn keys(app: &mut App, keys: &[KeyCode]) {
    use bevy::input::ButtonState;
    use bevy::input::keyboard::{Key, KeyboardInput};
    for state in [ButtonState::Pressed, ButtonState::Released] {
        for &key_code in keys {
            app.world_mut().write_message(KeyboardInput {
                key_code,
                logical_key: Key::Unidentified(bevy::input::keyboard::NativeKey::Unidentified),
                state,
                text: None,
                repeat: false,
                window: Entity::PLACEHOLDER,
            });
        }
        app.update();
    }
    app.update();
}

fn command(app: &mut App, c: EditorCommand) {
    app.world_mut().write_message(c);
    app.update();
    app.update();
}

fn doc(app: &App) -> &editor::Document {
    app.world()
        .resource::<EditorDocument>()
        .doc
        .as_ref()
        .unwrap_or_else(|| panic!("no document"))
}

/// Drives the gizmo's state as its drag system would: the drag starts on `entity`, the pointer
/// proposes `to` for a few frames, then the button is released.
fn drag(app: &mut App, entity: Entity, to: Vec3) {
    let start = *app
        .world()
        .get::<Transform>(entity)
        .unwrap_or_else(|| panic!("no transform"));
    {
        let mut state = app.world_mut().resource_mut::<TransformGizmoState>();
        state.active = true;
        state.entity = Some(entity);
        state.start_transform = start;
    }
    for i in 1..=4 {
        let proposed = start.translation.lerp(to, i as f32 / 4.0);
        if let Some(mut t) = app.world_mut().get_mut::<Transform>(entity) {
            t.translation = proposed;
        }
        app.update();
    }
    app.world_mut().resource_mut::<TransformGizmoState>().active = false;
    app.update();
    app.update();
}

#[test]
fn drag_collides_undo_restores_and_a_saved_scene_reopens_the_same() {
    let path = scratch_scene("drag");
    let mut app = app();
    open(&mut app, &path);
    let before = pieces(&mut app);
    assert_eq!(before.len(), 9);
    assert_eq!(doc(&app).undo_labels().count(), 0);
    let room = app
        .world()
        .resource::<RoomCollision>()
        .0
        .clone()
        .unwrap_or_else(|| panic!());

    // The armchair (piece 4, at x = −1.5) dragged 20 m through the wall behind it.
    let armchair = piece_entity(&mut app, 4);
    let start = before[4].1;
    drag(
        &mut app,
        armchair,
        start.translation + Vec3::new(-20.0, 0.0, 0.0),
    );
    let after = pieces(&mut app);
    let moved = after[4].1;
    let bounds = after[4].2.unwrap_or_else(|| panic!());
    let collider = commands::piece_collider(&moved, &bounds).unwrap_or_else(|| panic!());
    let inside = room
        .resolve_room(&collider)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        inside.translation.length() < 1e-3,
        "the armchair ended in the wall: pushed {:?}",
        inside.translation
    );
    assert!(
        moved.translation.x < start.translation.x - 0.05,
        "it moved towards the wall"
    );
    assert!(
        moved.translation.x > -20.0,
        "it did not follow the pointer through the wall"
    );
    // On the floor, one edit for the whole drag, the file as the world.
    let (lo, _) = collider.aabb();
    assert!(
        (lo.y - room.floor_y()).abs() < 2e-3,
        "dropped onto the floor: {}",
        lo.y
    );
    assert_eq!(
        doc(&app).undo_labels().collect::<Vec<_>>(),
        ["Move armchair"]
    );
    let in_file = editor::pose::Pose::of(&doc(&app).file().furniture[4]);
    assert!(in_file.translation.distance(moved.translation) < 1e-4);
    assert!(doc(&app).is_dirty());

    // Undo puts it back, in the file and the world; Ctrl+Shift+Z redoes.
    command(&mut app, EditorCommand::Undo);
    assert!(
        pieces(&mut app)[4]
            .1
            .translation
            .distance(start.translation)
            < 1e-4
    );
    assert!(!doc(&app).is_dirty());
    keys(
        &mut app,
        &[KeyCode::ControlLeft, KeyCode::ShiftLeft, KeyCode::KeyZ],
    );
    assert!(
        pieces(&mut app)[4]
            .1
            .translation
            .distance(moved.translation)
            < 1e-4
    );

    // Place a chair in front of the camera, delete the plant, save, reopen: the same world.
    command(
        &mut app,
        EditorCommand::Place {
            asset: workspace().join("assets/furniture/chair.glb"),
            at_m: Some(Vec3::new(0.5, 0.0, 1.0)),
        },
    );
    run_until(&mut app, "the chair", |app| {
        pieces(app).iter().all(|p| p.2.is_some())
    });
    for _ in 0..3 {
        app.update();
    }
    let placed = pieces(&mut app);
    assert_eq!(placed.len(), 10);
    let chair = placed[9].1;
    assert!(
        (chair.translation.y - room.floor_y()).abs() < 2e-3,
        "on the floor: {chair:?}"
    );
    command(&mut app, EditorCommand::Select(Some(7)));
    command(&mut app, EditorCommand::Delete);
    assert_eq!(pieces(&mut app).len(), 9);
    assert_eq!(
        doc(&app).undo_labels().collect::<Vec<_>>(),
        ["Delete plant", "Place chair", "Move armchair"]
    );
    command(&mut app, EditorCommand::Save);
    assert!(!doc(&app).is_dirty());
    assert!(scene::bak_path(&path).exists(), "the previous file is kept");
    let saved = pieces(&mut app);

    let mut again = self::app();
    open(&mut again, &path);
    let reopened = pieces(&mut again);
    assert_eq!(reopened.len(), saved.len());
    for (a, b) in saved.iter().zip(&reopened) {
        assert!(
            a.1.translation.distance(b.1.translation) < 1e-4,
            "{a:?} vs {b:?}"
        );
        assert!(a.1.rotation.dot(b.1.rotation).abs() > 1.0 - 1e-6);
    }
    let _ = std::fs::remove_dir_all(path.parent().unwrap_or(Path::new("/nonexistent")));
}

#[test]
fn duplicate_lands_beside_and_snap_to_wall_turns_the_back_to_it() {
    let path = scratch_scene("snap");
    let mut app = app();
    open(&mut app, &path);
    let room = app
        .world()
        .resource::<RoomCollision>()
        .0
        .clone()
        .unwrap_or_else(|| panic!());
    // The bookshelf (piece 5) duplicated: a tenth piece clear of the first.
    command(&mut app, EditorCommand::Select(Some(5)));
    command(&mut app, EditorCommand::Duplicate);
    run_until(&mut app, "the copy", |app| {
        pieces(app).len() == 10 && pieces(app).iter().all(|p| p.2.is_some())
    });
    for _ in 0..3 {
        app.update();
    }
    let all = pieces(&mut app);
    let collider = |i: usize| {
        commands::piece_collider(&all[i].1, &all[i].2.unwrap_or_else(|| panic!()))
            .unwrap_or_else(|| panic!())
    };
    assert!(
        collider(9).penetration(&collider(5)).is_none(),
        "the copy overlaps the original"
    );
    assert_eq!(app.world().resource::<Selection>().0, Some(9));
    // The armchair (piece 4) turned 40° and snapped: its back against the nearest wall.
    let armchair = piece_entity(&mut app, 4);
    let mut pose = editor::pose::Pose::of(&doc(&app).file().furniture[4]);
    pose.rotation = Quat::from_rotation_y(40f32.to_radians());
    command(
        &mut app,
        EditorCommand::SetPose {
            index: 4,
            pose,
            label: "Turn".into(),
        },
    );
    command(&mut app, EditorCommand::Select(Some(4)));
    command(&mut app, EditorCommand::SnapToWall);
    let t = *app
        .world()
        .get::<Transform>(armchair)
        .unwrap_or_else(|| panic!());
    let b = *app
        .world()
        .get::<FurnitureBounds>(armchair)
        .unwrap_or_else(|| panic!());
    let c = commands::piece_collider(&t, &b).unwrap_or_else(|| panic!());
    let snap = room
        .snap_to_wall(&c, 0.05)
        .unwrap_or_else(|e| panic!("{e}"));
    let snap = snap.unwrap_or_else(|| panic!("not against a wall after snapping: {t:?}"));
    assert!(
        snap.distance_m < 0.01,
        "back {} m from the wall",
        snap.distance_m
    );
    assert!(
        snap.delta_rotation.angle_between(Quat::IDENTITY) < 0.01,
        "not square to the wall"
    );
    assert_eq!(
        doc(&app).undo_labels().next(),
        Some("Snap armchair to wall")
    );
    let _ = std::fs::remove_dir_all(path.parent().unwrap_or(Path::new("/nonexistent")));
}

#[test]
fn a_new_scene_from_a_bundle_is_unsaved_until_saved_and_bad_paths_are_refused() {
    assert!(commands::open_request(Path::new("/no/such/room.jpg")).is_err());
    let request = commands::open_request(&workspace().join("assets/bundles/demo"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(request.path, workspace().join("assets/bundles/demo.ron"));
    assert_eq!(
        request.unsaved.as_ref().map(|f| f.source.clone()),
        Some(PathBuf::from("demo"))
    );
    let mut app = app();
    // Opened as a new scene that would be saved in a scratch folder.
    let dir = std::env::temp_dir().join(format!("vispi-editor-bevy-new-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let mut file = scene::SceneFile::new(workspace().join("assets/bundles/demo"));
    file.furniture.clear();
    app.world_mut().write_message(OpenScene {
        path: dir.join("new.ron"),
        unsaved: Some(file),
    });
    run_until(&mut app, "the new scene", |app| {
        app.world().resource::<EditorDocument>().doc.is_some()
    });
    assert!(doc(&app).is_dirty(), "a scene never saved is unsaved");
    assert!(!dir.join("new.ron").exists());
    command(&mut app, EditorCommand::Save);
    assert!(dir.join("new.ron").exists());
    assert!(!doc(&app).is_dirty());
    let _ = std::fs::remove_dir_all(&dir);
}

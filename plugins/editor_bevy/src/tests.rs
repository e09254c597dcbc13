//! The editor headless: every plugin but the window, egui and the renderer, on the demo scene.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use bevy::gizmos::transform_gizmo::{TransformGizmoPlugin, TransformGizmoState};
use bevy::render::storage::ShaderBuffer;
use furniture_bevy::FurnitureBounds;
use lighting::LightRecord;
use room_bevy::RoomCollision;
use scene_bevy::{OpenScene, ScenePiece};
use sg_material::{SgLightBuffer, SgMaterial};

use super::*;
use crate::pipeline::Pipeline;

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
        floor_contact: Handle::default(),
        environment: None,
        quality: sg_material::SgQuality::FULL,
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
    let collider = bounds.collider(&moved).unwrap_or_else(|| panic!());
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
    let said = |app: &App| app.world().resource::<EditorLog>().last().to_owned();
    assert_eq!(said(&app), "undid Move armchair");
    command(&mut app, EditorCommand::Undo);
    assert_eq!(said(&app), "nothing to undo");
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
    command(&mut app, EditorCommand::Select(Some(Selected::Piece(7))));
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
    command(&mut app, EditorCommand::Select(Some(Selected::Piece(5))));
    command(&mut app, EditorCommand::Duplicate);
    run_until(&mut app, "the copy", |app| {
        pieces(app).len() == 10 && pieces(app).iter().all(|p| p.2.is_some())
    });
    for _ in 0..3 {
        app.update();
    }
    let all = pieces(&mut app);
    let collider = |i: usize| {
        all[i]
            .2
            .unwrap_or_else(|| panic!())
            .collider(&all[i].1)
            .unwrap_or_else(|| panic!())
    };
    assert!(
        collider(9).penetration(&collider(5)).is_none(),
        "the copy overlaps the original"
    );
    assert_eq!(
        app.world().resource::<Selection>().0,
        Some(Selected::Piece(9))
    );
    // The armchair (piece 4) turned 40° and snapped: its back against the nearest wall.
    let armchair = piece_entity(&mut app, 4);
    let mut pose = editor::pose::Pose::of(&doc(&app).file().furniture[4]);
    pose.rotation = Quat::from_rotation_y(40f32.to_radians());
    command(
        &mut app,
        EditorCommand::Edit(editor::Command::SetPose {
            index: 4,
            pose,
            label: "Turn".into(),
        }),
    );
    command(&mut app, EditorCommand::Select(Some(Selected::Piece(4))));
    command(&mut app, EditorCommand::SnapToWall);
    let t = *app
        .world()
        .get::<Transform>(armchair)
        .unwrap_or_else(|| panic!());
    let b = *app
        .world()
        .get::<FurnitureBounds>(armchair)
        .unwrap_or_else(|| panic!());
    let c = b.collider(&t).unwrap_or_else(|| panic!());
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

/// The lights in the world, by index: their records.
fn world_lights(app: &mut App) -> Vec<LightRecord> {
    let mut q = app
        .world_mut()
        .query::<(&scene_bevy::SceneLight, &lighting_bevy::SgLight, &Transform)>();
    let mut v: Vec<_> = q
        .iter(app.world())
        .map(|(i, l, t)| (i.index, l.to_record(t)))
        .collect();
    v.sort_by_key(|p| p.0);
    v.into_iter().map(|p| p.1).collect()
}

fn light_entity(app: &mut App, index: usize) -> Entity {
    let mut q = app.world_mut().query::<(Entity, &scene_bevy::SceneLight)>();
    q.iter(app.world())
        .find(|(_, l)| l.index == index)
        .map(|(e, _)| e)
        .unwrap_or_else(|| panic!("no light {index}"))
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

/// The same lights, to the world's f32 precision.
fn same_lights(a: &[LightRecord], b: &[LightRecord]) -> bool {
    let tol = |x: f64| 1e-6 * x.abs().max(1.0);
    a.len() == b.len()
        && a.iter().zip(b).all(|(a, b)| {
            let near3 =
                |x: [f64; 3], y: [f64; 3]| x.iter().zip(y).all(|(p, q)| (p - q).abs() <= tol(*p));
            a.enabled == b.enabled
                && near3(a.colour, b.colour)
                && near3(a.position_m, b.position_m)
                && near3(a.axis, b.axis)
                && (a.sharpness - b.sharpness).abs() <= tol(a.sharpness)
                && (a.decay - b.decay).abs() <= tol(a.decay)
        })
}

#[test]
fn lights_move_switch_off_undo_save_reopen_add_delete_and_refit() {
    let path = scratch_scene("lights");
    let mut app = app();
    open(&mut app, &path);
    // The demo bundle has no lights.ron: the opening fit's lights are shown, not in the file.
    let base = world_lights(&mut app);
    assert!(!base.is_empty());
    assert!(doc(&app).file().lights.is_none());
    let shown = app.world().resource::<EditorDocument>().lights().cloned();
    assert!(shown.is_some_and(|l| same_lights(&l.lights, &base)));

    // A gizmo drag moves light 1: one edit, the file takes its own copy of the lights.
    command(&mut app, EditorCommand::Select(Some(Selected::Light(0))));
    let entity = light_entity(&mut app, 0);
    let from = Vec3::from_array(base[0].position_m.map(|x| x as f32));
    drag(&mut app, entity, from + Vec3::new(0.5, -0.2, 0.0));
    let moved = doc(&app)
        .file()
        .lights
        .clone()
        .unwrap_or_else(|| panic!("no lights"));
    let want = [
        base[0].position_m[0] + 0.5,
        base[0].position_m[1] - 0.2,
        base[0].position_m[2],
    ];
    assert!(close(moved.lights[0].position_m, want, 1e-5), "{moved:?}");
    assert_eq!(doc(&app).undo_labels().next(), Some("Move light 1"));

    // Switched off: kept, drawn grey, lights nothing.
    let off = LightRecord {
        enabled: false,
        ..moved.lights[0].clone()
    };
    command(
        &mut app,
        EditorCommand::Edit(editor::Command::SetLight {
            index: 0,
            light: off,
            label: "Switch off light 1".into(),
            merge: false,
        }),
    );
    assert!(!world_lights(&mut app)[0].enabled);

    // A colour dragged in the picker: many commands, one edit.
    for step in 1..=5 {
        let mut c = world_lights(&mut app)[0].clone();
        c.colour = [0.2 * f64::from(step), 0.5, 0.5];
        command(
            &mut app,
            EditorCommand::Edit(editor::Command::SetLight {
                index: 0,
                light: c,
                label: "Colour of light 1".into(),
                merge: true,
            }),
        );
    }
    let labels: Vec<_> = doc(&app).undo_labels().take(3).map(str::to_owned).collect();
    assert_eq!(
        labels,
        ["Colour of light 1", "Switch off light 1", "Move light 1"]
    );
    assert!(close(
        world_lights(&mut app)[0].colour,
        [1.0, 0.5, 0.5],
        1e-6
    ));

    // Undone to the start: the file has no lights again and the world shows the fit's.
    for _ in 0..3 {
        command(&mut app, EditorCommand::Undo);
    }
    assert!(doc(&app).file().lights.is_none());
    assert!(same_lights(&world_lights(&mut app), &base));
    for _ in 0..3 {
        command(&mut app, EditorCommand::Redo);
    }
    let edited = world_lights(&mut app);
    assert!(!edited[0].enabled);

    // Saved and reopened: the same lights.
    command(&mut app, EditorCommand::Save);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(text.contains("enabled: false"), "{text}");
    let mut again = self::app();
    open(&mut again, &path);
    assert!(same_lights(&world_lights(&mut again), &edited));

    // Added under the ceiling and selected; deleted again.
    let n = edited.len();
    command(&mut again, EditorCommand::AddLight);
    let added = world_lights(&mut again);
    assert_eq!(added.len(), n + 1);
    let ceiling = again
        .world()
        .resource::<RoomCollision>()
        .0
        .as_ref()
        .map(|r| f64::from(r.ceiling_y()))
        .unwrap_or_else(|| panic!("no room"));
    assert!((added[n].position_m[1] - (ceiling - 0.3)).abs() < 1e-5);
    assert_eq!(
        again.world().resource::<Selection>().0,
        Some(Selected::Light(n))
    );
    command(&mut again, EditorCommand::Delete);
    assert!(same_lights(&world_lights(&mut again), &edited));

    // Fitted again with one light: one edit, the fit's lights replace the edited ones.
    command(&mut again, EditorCommand::RefitLights { max_lights: 1 });
    run_until(&mut again, "the re-fit", |app| {
        doc(app).undo_labels().next() == Some("Re-fit lights")
    });
    again.update();
    let refit = world_lights(&mut again);
    assert_eq!(refit.len(), 1);
    assert!(refit[0].enabled);
    let in_file = doc(&again).file().lights.clone();
    assert!(in_file.is_some_and(|l| same_lights(&l.lights, &refit)));
    let _ = std::fs::remove_dir_all(path.parent().unwrap_or(Path::new("/nonexistent")));
}

#[test]
fn a_group_saved_against_one_wall_lands_against_another_on_the_floor_clear_of_all() {
    let path = scratch_scene("group");
    let mut app = app();
    open(&mut app, &path);
    // The sofa (3) and the side table (8), backs to the far wall (−Z).
    let group = path.with_file_name("sofa-corner.ron");
    command(
        &mut app,
        EditorCommand::SaveGroup {
            pieces: vec![3, 8],
            path: group.clone(),
        },
    );
    let file = scene::group::GroupFile::load(&group).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(file.pieces.len(), 2);
    for piece in &file.pieces {
        let asset = group.with_file_name("").join(&piece.asset);
        assert!(asset.exists(), "{}", asset.display());
        // Backs to the wall: no turn in the anchor frame, on the floor.
        assert!(piece.rotation_deg[1].abs() < 1e-3, "{piece:?}");
        assert!(piece.translation_m[1].abs() < 0.01, "{piece:?}");
    }

    // Placed against the opposite wall (+Z): they face −Z now.
    let layout = {
        let mut q = app.world_mut().query::<&room_bevy::RoomLayout>();
        q.iter(app.world()).next().map(|l| l.0.clone())
    }
    .unwrap_or_else(|| panic!("no layout"));
    let wall = (0..layout.walls.len())
        .min_by(|&a, &b| {
            let n = |i| layout.wall_inward_normal(i).y;
            n(a).total_cmp(&n(b))
        })
        .unwrap_or_else(|| panic!("no walls"));
    let before = doc(&app).file().furniture.len();
    command(
        &mut app,
        EditorCommand::PlaceGroup {
            path: group.clone(),
            wall: Some(wall),
        },
    );
    run_until(&mut app, "the group set down", |app| {
        let mut q = app
            .world_mut()
            .query_filtered::<(), With<crate::commands::Unsettled>>();
        q.iter(app.world()).next().is_none() && pieces(app).iter().all(|p| p.2.is_some())
    });
    app.update();
    assert_eq!(doc(&app).file().furniture.len(), before + 2);
    assert_eq!(
        doc(&app).undo_labels().next(),
        Some("Place group sofa-corner")
    );
    let all = pieces(&mut app);
    let colliders: Vec<_> = all
        .iter()
        .map(|(_, t, b)| {
            let b = b.unwrap_or_else(|| panic!("undressed"));
            b.collider(t).unwrap_or_else(|| panic!("no collider"))
        })
        .collect();
    let room = app.world().resource::<RoomCollision>();
    for i in before..before + 2 {
        let (_, t, _) = all[i];
        let front = t.rotation * Vec3::Z;
        assert!(front.z < -0.99, "piece {i} faces {front}");
        let others: Vec<_> = (0..all.len())
            .filter(|&j| j != i)
            .map(|j| colliders[j].clone())
            .collect();
        let fix = room
            .resolve(&colliders[i], &others)
            .unwrap_or_else(|| panic!("no room"))
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(
            fix.translation.length() < 2e-3,
            "piece {i} overlaps: {fix:?} {all:?}"
        );
        assert!((t.translation.y - layout.floor_y).abs() < 0.02, "{t:?}");
    }
    command(&mut app, EditorCommand::Undo);
    assert_eq!(doc(&app).file().furniture.len(), before);
    let _ = std::fs::remove_dir_all(path.parent().unwrap_or(Path::new("/nonexistent")));
}

#[test]
fn a_material_dragged_in_the_picker_is_one_edit_and_reaches_the_piece() {
    let path = scratch_scene("material");
    let mut app = app();
    open(&mut app, &path);
    for red in [0.5, 0.7, 0.9] {
        command(
            &mut app,
            EditorCommand::Edit(editor::Command::SetMaterial {
                index: 3,
                material: Some(scene::MaterialOverride {
                    base_colour: Some([red, 0.1, 0.1, 1.0]),
                    ..default()
                }),
                label: "Material of sofa".into(),
                merge: true,
            }),
        );
    }
    let labels: Vec<_> = doc(&app).undo_labels().collect();
    assert_eq!(labels, ["Material of sofa"]);
    let entity = piece_entity(&mut app, 3);
    let asset = app.world().get::<furniture_bevy::FurnitureAsset>(entity);
    let colour = asset.and_then(|a| a.material.as_ref()?.base_colour);
    assert_eq!(colour, Some([0.9, 0.1, 0.1, 1.0]));
    command(&mut app, EditorCommand::Undo);
    assert!(doc(&app).file().furniture[3].material.is_none());
    let entity = piece_entity(&mut app, 3);
    let asset = app.world().get::<furniture_bevy::FurnitureAsset>(entity);
    assert!(asset.is_some_and(|a| a.material.is_none()));
    let _ = std::fs::remove_dir_all(path.parent().unwrap_or(Path::new("/nonexistent")));
}

fn room_layout(app: &mut App) -> room::Layout {
    let mut q = app.world_mut().query::<&room_bevy::RoomLayout>();
    q.iter(app.world())
        .next()
        .map(|l| l.0.clone())
        .unwrap_or_else(|| panic!("no room"))
}

fn room_mesh_max_x(app: &mut App) -> f32 {
    let mut q = app
        .world_mut()
        .query_filtered::<&Mesh3d, With<room_bevy::RoomEntity>>();
    let handle = q
        .iter(app.world())
        .next()
        .map(|m| m.0.clone())
        .unwrap_or_else(|| panic!("no room mesh"));
    let meshes = app.world().resource::<Assets<Mesh>>();
    let mesh = meshes.get(&handle).unwrap_or_else(|| panic!("mesh asset"));
    let Some(bevy::mesh::VertexAttributeValues::Float32x3(positions)) =
        mesh.attribute(Mesh::ATTRIBUTE_POSITION)
    else {
        panic!("no positions")
    };
    positions.iter().map(|p| p[0]).fold(f32::MIN, f32::max)
}

/// Issue 9, item 4: the +X wall dragged 60 cm out in the top view's terms (a `SetLayout` from
/// the drag helper): the layout and the collision change in the same frame, the mesh follows,
/// undo goes back to the fitted room, and a saved correction reopens.
#[test]
fn a_wall_moved_out_moves_the_room_mesh_and_collision_and_reopens() {
    let path = scratch_scene("layout");
    let mut app = app();
    open(&mut app, &path);
    let fitted = room_layout(&mut app);
    let wall = (0..fitted.walls.len())
        .min_by(|&a, &b| {
            let n = |i| fitted.wall_inward_normal(i).x;
            n(a).total_cmp(&n(b))
        })
        .unwrap_or_else(|| panic!("no walls"));
    let x = fitted.wall(wall).0.x;
    let mesh_x = room_mesh_max_x(&mut app);
    assert!(
        (mesh_x - x).abs() < 0.1,
        "mesh reaches {mesh_x}, wall at {x}"
    );
    let grab = (fitted.wall(wall).0 + fitted.wall(wall).1) / 2.0;
    let handle = crate::basics::LayoutHandle::Wall(wall);
    // A drag in three steps is one edit.
    for step in [0.2, 0.4, 0.6] {
        let moved = crate::layout::dragged(&fitted, handle, grab, grab + Vec2::new(step, 0.0))
            .unwrap_or_else(|| panic!("not a room"));
        command(
            &mut app,
            EditorCommand::Edit(editor::Command::SetLayout {
                layout: Some(moved),
                label: format!("Move wall {}", wall + 1),
                merge: true,
            }),
        );
    }
    app.update();
    let edited = room_layout(&mut app);
    assert!(
        (edited.wall(wall).0.x - (x + 0.6)).abs() < 1e-4,
        "{edited:?}"
    );
    assert_eq!(
        doc(&app).undo_labels().next(),
        Some(format!("Move wall {}", wall + 1).as_str())
    );
    assert_eq!(doc(&app).undo_labels().count(), 1, "one drag, one edit");
    // Collision: a point 30 cm past the old wall is inside the room now.
    let probe = Vec2::new(x + 0.3, grab.y);
    let room = app.world().resource::<RoomCollision>();
    assert!(room.0.as_ref().is_some_and(|r| r.contains_point(probe)));
    // The mesh follows once its rebuild is done: the wall's depth moved with it.
    run_until(&mut app, "the rebuilt mesh", |app| {
        (room_mesh_max_x(app) - (x + 0.6)).abs() < 0.1
    });

    command(&mut app, EditorCommand::Undo);
    app.update();
    assert_eq!(room_layout(&mut app), fitted);
    assert!(doc(&app).file().layout.is_none());
    command(&mut app, EditorCommand::Redo);
    command(&mut app, EditorCommand::Save);
    let saved = scene::Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(saved.file.layout.as_ref(), Some(&edited));

    let mut again = self::app();
    open(&mut again, &path);
    run_until(&mut again, "the reopened room", |app| {
        let mut q = app.world_mut().query::<&room_bevy::RoomLayout>();
        q.iter(app.world()).next().is_some_and(|l| l.0 == edited)
    });
    assert!((room_mesh_max_x(&mut again) - (x + 0.6)).abs() < 0.1);
}

fn room_geometry(app: &mut App) -> (room::Geometry, usize) {
    let mut q = app
        .world_mut()
        .query::<(&room_bevy::RoomGeometry, &Mesh3d)>();
    let (geometry, mesh) = q
        .iter(app.world())
        .next()
        .map(|(g, m)| (g.0.used, m.0.clone()))
        .unwrap_or_else(|| panic!("no room"));
    let meshes = app.world().resource::<Assets<Mesh>>();
    let triangles = meshes
        .get(&mesh)
        .and_then(|m| m.indices().map(|i| i.len() / 3))
        .unwrap_or(0);
    (geometry, triangles)
}

/// Issue 21: the demo room opens as its layout's planes; the layout panel's switch to the depth
/// mesh is one edit that rebuilds the room as the depth mesh (with its backing), undo brings the
/// planes back, and the choice is saved in the scene and reopens.
#[test]
fn the_room_switches_between_its_planes_and_its_depth_mesh() {
    let path = scratch_scene("geometry");
    let mut app = app();
    open(&mut app, &path);
    let (used, planar_triangles) = room_geometry(&mut app);
    assert_eq!(used, room::Geometry::Planar);
    assert!(planar_triangles <= 48, "{planar_triangles}");
    command(
        &mut app,
        EditorCommand::Edit(editor::Command::SetGeometry(room::Geometry::Depth)),
    );
    run_until(&mut app, "the depth mesh", |app| {
        room_geometry(app).0 == room::Geometry::Depth
    });
    assert!(room_geometry(&mut app).1 > 1000);
    assert_eq!(
        doc(&app).undo_labels().next(),
        Some("Draw the room as depth")
    );
    command(&mut app, EditorCommand::Undo);
    run_until(&mut app, "the planes again", |app| {
        room_geometry(app) == (room::Geometry::Planar, planar_triangles)
    });
    command(&mut app, EditorCommand::Redo);
    command(&mut app, EditorCommand::Save);
    let saved = scene::Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(saved.file.geometry, room::Geometry::Depth);
    let mut again = self::app();
    open(&mut again, &path);
    assert_eq!(room_geometry(&mut again).0, room::Geometry::Depth);
}

/// Stereo: the centre view's camera is the left eye in the left half of the window, the right
/// eye 64 mm to its right in the right half, both looking the same way; a plan has no eyes.
#[test]
fn stereo_shows_two_eyes_side_by_side_and_plans_keep_one_camera() {
    use crate::basics::{EditorCamera, StereoView, ViewMode};
    use crate::views::RightEyeCamera;
    use bevy::window::{PrimaryWindow, WindowResolution};
    let mut app = app();
    app.world_mut().spawn((
        Window {
            resolution: WindowResolution::new(800, 400),
            ..default()
        },
        PrimaryWindow,
    ));
    app.insert_resource(StereoView(true));
    app.update();
    app.update();
    let eye = |app: &mut App, right: bool| {
        let mut q = app
            .world_mut()
            .query::<(&Camera, &Transform, Has<EditorCamera>, Has<RightEyeCamera>)>();
        q.iter(app.world())
            .find(|(_, _, main, r)| if right { *r } else { *main })
            .map(|(c, t, ..)| (c.is_active, c.viewport.clone(), *t))
            .unwrap_or_else(|| panic!("no camera"))
    };
    let (left_on, left_view, left) = eye(&mut app, false);
    let (right_on, right_view, right) = eye(&mut app, true);
    assert!(left_on && right_on);
    let (lv, rv) = (left_view.unwrap(), right_view.unwrap());
    assert_eq!(
        (lv.physical_position, lv.physical_size),
        (UVec2::ZERO, UVec2::new(400, 400))
    );
    assert_eq!(
        (rv.physical_position, rv.physical_size),
        (UVec2::new(400, 0), UVec2::new(400, 400))
    );
    let apart = right.translation - left.translation;
    assert!(
        (apart.length() - render::EYE_SEPARATION_M).abs() < 1e-6,
        "{apart}"
    );
    assert!(apart.dot(left.rotation * Vec3::X) > 0.99 * render::EYE_SEPARATION_M);
    assert!(left.rotation.angle_between(right.rotation) < 1e-6);
    // The top plan is seen by one camera over the whole view.
    app.insert_resource(ViewMode::Top);
    app.update();
    let (_, left_view, _) = eye(&mut app, false);
    let (right_on, ..) = eye(&mut app, true);
    assert!(!right_on);
    assert_eq!(left_view.unwrap().physical_size, UVec2::new(800, 400));
}

/// Several pieces selected (Ctrl+click's command): one duplicate of each in one edit, clear of
/// the originals, the copies selected; one delete of them all; a light's selection empties the
/// set; a drag of one moves the other with it as one edit; undo leaves one piece selected.
#[test]
fn several_pieces_are_duplicated_and_deleted_as_one_edit() {
    let path = scratch_scene("multi");
    let mut app = app();
    open(&mut app, &path);
    let also = |app: &App| app.world().resource::<AlsoSelected>().0.clone();
    // The rug (1), the bookshelf (5) and the plant (7); Ctrl+click on the rug again takes it
    // out, and once more puts it back.
    command(&mut app, EditorCommand::Select(Some(Selected::Piece(5))));
    for i in [7, 1, 1, 1] {
        command(&mut app, EditorCommand::SelectAlso(i));
    }
    assert_eq!(also(&app).into_iter().collect::<Vec<_>>(), vec![1, 7]);
    let before = doc(&app).undo_labels().count();
    command(&mut app, EditorCommand::Duplicate);
    run_until(&mut app, "the copies", |app| {
        pieces(app).len() == 12 && pieces(app).iter().all(|p| p.2.is_some())
    });
    for _ in 0..3 {
        app.update();
    }
    assert_eq!(doc(&app).undo_labels().count(), before + 1);
    assert_eq!(doc(&app).undo_labels().next(), Some("Duplicate 3 pieces"));
    // Copies of 1, 5 and 7, in that order, each clear of its original.
    let all = pieces(&mut app);
    let collider = |i: usize| {
        all[i]
            .2
            .unwrap_or_else(|| panic!())
            .collider(&all[i].1)
            .unwrap_or_else(|| panic!())
    };
    for (copy, original) in [(9, 1), (10, 5), (11, 7)] {
        assert_eq!(
            doc(&app).file().furniture[copy].asset,
            doc(&app).file().furniture[original].asset
        );
        // The rug lies under other pieces: only the standing pieces' copies must be clear.
        if original != 1 {
            assert!(
                collider(copy).penetration(&collider(original)).is_none(),
                "copy {copy} overlaps {original}"
            );
        }
    }
    assert_eq!(
        app.world().resource::<Selection>().0,
        Some(Selected::Piece(9))
    );
    assert_eq!(also(&app).into_iter().collect::<Vec<_>>(), vec![10, 11]);
    command(&mut app, EditorCommand::Delete);
    run_until(&mut app, "the copies gone", |app| pieces(app).len() == 9);
    assert_eq!(doc(&app).undo_labels().next(), Some("Delete 3 pieces"));
    assert!(also(&app).is_empty() && app.world().resource::<Selection>().0.is_none());
    // A light selected: no pieces with it.
    command(&mut app, EditorCommand::Select(Some(Selected::Piece(2))));
    command(&mut app, EditorCommand::SelectAlso(3));
    command(&mut app, EditorCommand::Select(Some(Selected::Light(0))));
    assert!(also(&app).is_empty());
    command(&mut app, EditorCommand::Undo);
    assert_eq!(pieces(&mut app).len(), 12);
    // The coffee table follows a drag of the sofa: both 30 cm along +X, one edit.
    command(&mut app, EditorCommand::Select(Some(Selected::Piece(3))));
    command(&mut app, EditorCommand::SelectAlso(2));
    let before: Vec<Vec3> = pieces(&mut app).iter().map(|p| p.1.translation).collect();
    let sofa = piece_entity(&mut app, 3);
    drag(&mut app, sofa, before[3] + Vec3::new(0.3, 0.0, 0.0));
    let after: Vec<Vec3> = pieces(&mut app).iter().map(|p| p.1.translation).collect();
    let moved = |i: usize| after[i] - before[i];
    assert!((moved(3).x - 0.3).abs() < 0.02, "sofa {}", moved(3));
    assert!(
        (moved(2) - moved(3)).length() < 0.02,
        "table {} sofa {}",
        moved(2),
        moved(3)
    );
    assert!(moved(4).length() < 1e-4, "the armchair stays");
    assert_eq!(doc(&app).undo_labels().next(), Some("Move 2 pieces"));
    command(&mut app, EditorCommand::Undo);
    assert!(also(&app).is_empty());
    // A piece placed from the browser is the selection alone.
    command(&mut app, EditorCommand::Select(Some(Selected::Piece(3))));
    command(&mut app, EditorCommand::SelectAlso(2));
    command(
        &mut app,
        EditorCommand::Place {
            asset: workspace().join("assets/furniture/chair.glb"),
            at_m: None,
        },
    );
    assert!(also(&app).is_empty());
    let _ = std::fs::remove_dir_all(path.parent().unwrap_or(Path::new("/nonexistent")));
}

/// Issue 8, item 2: the pipeline's first stage run again. The bundle on disk changed (its depth
/// 25 % farther, as a re-inference might give): "Read the signals again" rebuilds the room from
/// it, keeps the lights and the furniture, and makes no edit; a bundle gone from disk is a
/// message and changes nothing.
#[test]
fn the_bundle_read_again_rebuilds_the_room_and_keeps_the_user_s_work() {
    let path = scratch_scene("again");
    let dir = path
        .parent()
        .unwrap_or_else(|| panic!("no folder"))
        .join("bundle");
    let demo = pano::BundleDir::open(workspace().join("assets/bundles/demo"))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut bundle = pano::Bundle::load_all(&demo).unwrap_or_else(|e| panic!("{e}"));
    let target = pano::BundleDir::create(&dir).unwrap_or_else(|e| panic!("{e}"));
    bundle.save(&target).unwrap_or_else(|e| panic!("{e}"));
    let mut scene = scene::Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.file.source = PathBuf::from("bundle");
    scene.save().unwrap_or_else(|e| panic!("{e}"));

    let mut app = app();
    open(&mut app, &path);
    let lights = world_lights(&mut app);
    let before = pieces(&mut app);
    let edits = doc(&app).undo_labels().count();
    let width = room_mesh_max_x(&mut app);

    if let Some(depth) = bundle.depth_m.as_mut() {
        depth.data_mut().iter_mut().for_each(|d| *d *= 1.25);
    }
    bundle.save(&target).unwrap_or_else(|e| panic!("{e}"));
    command(&mut app, EditorCommand::RunAgain);
    assert!(app.world().resource::<Pipeline>().running.is_some());
    run_until(&mut app, "the room from the new signals", |app| {
        app.world().resource::<Pipeline>().running.is_none() && room_mesh_max_x(app) > 1.2 * width
    });
    let wider = room_mesh_max_x(&mut app);
    assert!((wider / width - 1.25).abs() < 0.05, "{width} → {wider}");
    assert!(same_lights(&world_lights(&mut app), &lights));
    let after = pieces(&mut app);
    assert_eq!(after.len(), before.len());
    for (a, b) in after.iter().zip(&before) {
        assert_eq!(a.1, b.1, "piece {} moved", a.0);
    }
    assert_eq!(doc(&app).undo_labels().count(), edits);
    assert!(!doc(&app).is_dirty());

    std::fs::remove_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    command(&mut app, EditorCommand::RunAgain);
    run_until(&mut app, "the failure", |app| {
        app.world().resource::<Pipeline>().running.is_none()
    });
    assert!(
        app.world()
            .resource::<EditorLog>()
            .last()
            .ends_with("nothing changed"),
        "{}",
        app.world().resource::<EditorLog>().last()
    );
    assert_eq!(room_mesh_max_x(&mut app), wider);
}

/// The user's mask the scene references: the room opens emptied with it (added to the
/// network's); a mask file that is missing opens the scene with a warning, the network's mask
/// alone, and the reference kept.
#[test]
fn a_scene_opens_emptied_with_its_own_mask_and_a_missing_mask_is_kept() {
    let path = scratch_scene("mask");
    let folder = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let network = pano::image_io::read_gray8(
        &workspace().join("assets/bundles/demo/mask.png"),
        "the demo's clutter mask",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let (w, h) = network.size();
    // A patch of floor the network leaves: rows 200–215, columns 40–63.
    let patch = |x: u32, y: u32| (40..64).contains(&x) && (200..216).contains(&y);
    assert!((0..w).all(|x| (0..h).all(|y| !patch(x, y) || network.get(x, y) == 0)));
    let mask = pano::Plane::from_fn(w, h, |x, y| if patch(x, y) { 255 } else { 0 });
    pano::image_io::write_gray8_png(&folder.join("user-mask.png"), &mask)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut scene = scene::Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.file.mask = Some(PathBuf::from("user-mask.png"));
    scene.save().unwrap_or_else(|e| panic!("{e}"));

    let mut first = app();
    open(&mut first, &path);
    let bundle = first
        .world()
        .resource::<room_bevy::RoomSource>()
        .bundle
        .clone();
    let used = bundle.mask.as_ref().unwrap_or_else(|| panic!("no mask"));
    assert_eq!(used.get(50, 208), 255, "the user's patch goes");
    let marked = (0..w * h)
        .filter(|&i| network.data()[i as usize] >= 128)
        .count();
    let kept = (0..w * h)
        .filter(|&i| network.data()[i as usize] >= 128 && used.data()[i as usize] == 255)
        .count();
    assert_eq!(kept, marked, "the network's mask is added to");
    let (rgb, empty) = (bundle.rgb.as_ref(), bundle.empty.as_ref());
    let changed = (0..w * h)
        .filter(|&i| patch(i % w, i / w))
        .filter(|&i| rgb.map(|p| p.data()[i as usize]) != empty.map(|p| p.data()[i as usize]))
        .count();
    assert!(changed > 0, "the patch was filled");

    std::fs::remove_file(folder.join("user-mask.png")).unwrap_or_else(|e| panic!("{e}"));
    let mut second = app();
    open(&mut second, &path);
    let log = &second.world().resource::<EditorLog>().lines;
    assert!(
        log.iter()
            .any(|l| l.contains("user-mask.png") && l.contains("missing")),
        "{log:?}"
    );
    let bundle = second
        .world()
        .resource::<room_bevy::RoomSource>()
        .bundle
        .clone();
    assert_eq!(bundle.mask.as_ref().map(|m| m.get(50, 208)), Some(0));
    let doc = second.world().resource::<EditorDocument>().doc.as_ref();
    assert_eq!(
        doc.and_then(|d| d.file().mask.clone()),
        Some(PathBuf::from("user-mask.png"))
    );
}

/// Setting the scene's mask in the editor is one edit: the bundle is read again emptied with
/// it, undoing it reads it again without; a mask file that is not there is refused.
#[test]
fn the_removal_mask_set_in_the_editor_empties_the_room_and_undo_takes_it_back() {
    let path = scratch_scene("set-mask");
    let folder = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let patch = |x: u32, y: u32| (40..64).contains(&x) && (200..216).contains(&y);
    let mask = pano::Plane::from_fn(512, 256, |x, y| if patch(x, y) { 255 } else { 0 });
    let file = folder.join("user-mask.png");
    pano::image_io::write_gray8_png(&file, &mask).unwrap_or_else(|e| panic!("{e}"));
    let mut app = app();
    open(&mut app, &path);
    let marked = |app: &App| {
        app.world()
            .resource::<room_bevy::RoomSource>()
            .bundle
            .mask
            .as_ref()
            .map(|m| m.get(50, 208))
    };
    assert_eq!(marked(&app), Some(0));
    command(
        &mut app,
        EditorCommand::Edit(editor::Command::SetMask {
            mask: Some(folder.join("nowhere.png")),
            replaces: false,
        }),
    );
    assert!(doc(&app).file().mask.is_none(), "a missing file is not set");
    command(
        &mut app,
        EditorCommand::Edit(editor::Command::SetMask {
            mask: Some(file.clone()),
            replaces: false,
        }),
    );
    assert_eq!(doc(&app).file().mask, Some(PathBuf::from("user-mask.png")));
    run_until(&mut app, "the room emptied with the mask", |app| {
        marked(app) == Some(255)
    });
    command(&mut app, EditorCommand::Undo);
    assert!(doc(&app).file().mask.is_none());
    run_until(&mut app, "the room without the mask", |app| {
        marked(app) == Some(0)
    });
}

/// Issue 25: unsaved work is autosaved; closing with it asks and closes nothing; after a crash
/// the scene offers it again, recovering is one edit, and a save removes the recovery file;
/// with nothing unsaved, closing closes.
#[test]
fn unsaved_work_is_autosaved_offered_after_a_crash_and_closing_asks_first() {
    use crate::autosave::{Autosaving, Then, UnsavedPrompt};
    let path = scratch_scene("autosave");
    let recovery = path.with_extension("ron.autosave");
    let start = |path: &Path| {
        let mut app = app();
        app.insert_resource(Autosaving::new(1, None, false));
        open(&mut app, path);
        app
    };
    let mut app = start(&path);
    command(&mut app, EditorCommand::Select(Some(Selected::Piece(0))));
    command(&mut app, EditorCommand::Delete);
    assert_eq!(doc(&app).file().furniture.len(), 8);
    run_until(&mut app, "the autosave", |_| recovery.exists());
    let close = |app: &mut App| {
        app.world_mut()
            .write_message(bevy::window::WindowCloseRequested {
                window: Entity::PLACEHOLDER,
            });
        app.update();
    };
    close(&mut app);
    assert_eq!(
        app.world().resource::<UnsavedPrompt>().asking,
        Some(Then::Quit)
    );
    assert_eq!(app.should_exit(), None, "closed with unsaved work");
    // The crash: the app goes without a save.
    drop(app);
    assert!(recovery.exists());
    assert_eq!(
        scene::Scene::load(&path)
            .map(|s| s.file.furniture.len())
            .ok(),
        Some(9)
    );

    let mut app = start(&path);
    let offered = |app: &App| app.world().resource::<Autosaving>().offer.clone();
    assert_eq!(offered(&app).map(|f| f.file.furniture.len()), Some(8));
    assert_eq!(
        doc(&app).file().furniture.len(),
        9,
        "nothing is taken without asking"
    );
    command(&mut app, EditorCommand::Recover { accept: true });
    assert_eq!(offered(&app), None);
    assert_eq!(doc(&app).file().furniture.len(), 8);
    assert!(doc(&app).is_dirty());
    command(&mut app, EditorCommand::Undo);
    assert_eq!(
        doc(&app).file().furniture.len(),
        9,
        "undo goes back to the saved file"
    );
    command(&mut app, EditorCommand::Redo);
    command(&mut app, EditorCommand::Save);
    run_until(&mut app, "the recovery file removed", |_| {
        !recovery.exists()
    });
    assert_eq!(
        scene::Scene::load(&path)
            .map(|s| s.file.furniture.len())
            .ok(),
        Some(8)
    );
    close(&mut app);
    assert_eq!(app.should_exit(), Some(AppExit::Success));
    drop(app);

    // Opened again after a clean close: nothing is offered.
    let app = start(&path);
    assert_eq!(offered(&app), None);
}

/// Issue 25, item 5: a furniture file that does not read (one that once made the glTF crate
/// panic) is said in the status bar; the piece stays in the scene and the editor goes on.
#[test]
fn a_malformed_furniture_file_is_reported_and_the_editor_goes_on() {
    let path = scratch_scene("malformed");
    let bad = path.with_file_name("broken.glb");
    let regression = workspace().join("plugins/fuzz/regressions/glb-gltf-reader-unreachable.bin");
    std::fs::copy(&regression, &bad).unwrap_or_else(|e| panic!("{e}"));
    let mut app = app();
    open(&mut app, &path);
    command(
        &mut app,
        EditorCommand::Place {
            asset: bad.clone(),
            at_m: None,
        },
    );
    run_until(&mut app, "the failure said", |app| {
        app.world()
            .resource::<EditorLog>()
            .lines
            .iter()
            .any(|l| l.contains("is not shown (kept in the scene)") && l.contains("broken.glb"))
    });
    assert_eq!(doc(&app).file().furniture.len(), 10);
    command(&mut app, EditorCommand::Undo);
    assert_eq!(doc(&app).file().furniture.len(), 9);
}

/// Issue 25: a new scene of a bundle, never saved, is autosaved in the cache once edited and
/// offered when the bundle is opened again; saving it removes the cache's copy.
#[test]
fn a_new_scene_never_saved_is_recovered_from_the_cache() {
    use crate::autosave::Autosaving;
    let dir =
        std::env::temp_dir().join(format!("vispi-editor-bevy-unsaved-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let bundle = dir.join("room");
    std::fs::create_dir_all(&bundle).unwrap_or_else(|e| panic!("{e}"));
    for entry in std::fs::read_dir(workspace().join("assets/bundles/demo"))
        .into_iter()
        .flatten()
        .flatten()
    {
        std::fs::copy(entry.path(), bundle.join(entry.file_name()))
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let scene_path = dir.join("room.ron");
    let cached = editor::recovery::recovery_path(&scene_path, false)
        .unwrap_or_else(|| panic!("no cache folder"));
    let start = || {
        let mut app = app();
        app.insert_resource(Autosaving::new(1, None, false));
        app.world_mut()
            .write_message(EditorCommand::Open(bundle.clone()));
        run_until(&mut app, "the new scene", |app| {
            app.world().resource::<EditorDocument>().doc.is_some()
        });
        app
    };
    let mut app = start();
    assert_eq!(doc(&app).scene().path, scene_path);
    command(
        &mut app,
        EditorCommand::Place {
            asset: workspace().join("assets/furniture/chair.glb"),
            at_m: None,
        },
    );
    run_until(&mut app, "the autosave in the cache", |_| cached.exists());
    assert!(!scene_path.exists(), "nothing saved beside the bundle");
    drop(app);

    let mut app = start();
    let offered = app.world().resource::<Autosaving>().offer.clone();
    assert_eq!(offered.map(|f| f.file.furniture.len()), Some(1));
    command(&mut app, EditorCommand::Recover { accept: true });
    assert_eq!(doc(&app).file().furniture.len(), 1);
    command(&mut app, EditorCommand::Save);
    assert!(scene_path.exists());
    run_until(&mut app, "the cache's copy removed", |_| !cached.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

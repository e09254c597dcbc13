use bevy::asset::AssetPlugin;
use pano::fixtures::BoxRoom;
use room::collide::Obb;

use super::*;

fn app() -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, AssetPlugin::default(), RoomPlugin))
        .init_asset::<Mesh>()
        .init_asset::<Image>();
    app
}

use pano_bevy::testing::Reader;

fn signals(bundle: pano::Bundle) -> SignalsReady {
    SignalsReady {
        dir: "box-room".into(),
        bundle: Arc::new(bundle),
    }
}

#[test]
fn plugin_loads_without_errors() {
    let mut app = app();
    app.update();
    assert!(app.world().resource::<RoomCollision>().0.is_none());
}

#[test]
fn signals_become_a_room_entity_with_mesh_layout_texture_and_collision() {
    let mut app = app();
    let room = BoxRoom::default();
    app.world_mut().write_message(signals(room.render(128)));
    let built: RoomBuilt = Reader::new().wait(&mut app);
    let world = app.world();
    let entity = world.entity(built.entity);
    let layout = &entity.get::<RoomLayout>().unwrap().0;
    assert_eq!(layout.walls.len(), 4, "{:?}", layout.walls);
    assert!(
        (layout.floor_y - room.min.y as f32).abs() < 0.01,
        "{}",
        layout.floor_y
    );
    let mesh = world
        .resource::<Assets<Mesh>>()
        .get(&entity.get::<Mesh3d>().unwrap().0)
        .unwrap();
    assert_eq!(mesh.indices().unwrap().len(), 3 * built.report.triangles);
    let image = world
        .resource::<Assets<Image>>()
        .get(&entity.get::<RoomSurface>().unwrap().texture)
        .unwrap();
    assert_eq!((image.width(), image.height()), (128, 64));

    // A box poking through the +X wall (x = 3) is pushed back in by the collision resource.
    let piece = Collider::Box(
        Obb::new(Vec3::new(2.9, 0.0, 0.0), Quat::IDENTITY, Vec3::splat(0.3)).unwrap(),
    );
    let resolution = world
        .resource::<RoomCollision>()
        .resolve(&piece, &[])
        .unwrap()
        .unwrap();
    assert!(resolution.resolved);
    assert!(
        (resolution.translation.x + 0.2).abs() < 0.02,
        "{resolution:?}"
    );
}

#[test]
fn a_new_room_replaces_the_old_and_a_failed_build_keeps_it() {
    let mut app = app();
    app.world_mut()
        .write_message(signals(BoxRoom::default().render(64)));
    let mut built = Reader::<RoomBuilt>::new();
    let first = built.wait(&mut app);
    app.world_mut()
        .write_message(signals(BoxRoom::default().render(64)));
    let second = built.wait(&mut app);
    app.update();
    assert_ne!(first.entity, second.entity);
    let rooms = app
        .world_mut()
        .query_filtered::<Entity, With<RoomEntity>>()
        .iter(app.world())
        .collect::<Vec<_>>();
    assert_eq!(rooms, vec![second.entity], "the old room is gone");
    let mut no_labels = BoxRoom::default().render(64);
    no_labels.semantic = None;
    app.world_mut().write_message(signals(no_labels));
    let failed: RoomFailed = Reader::new().wait(&mut app);
    assert!(
        failed.error.to_string().contains("semantic"),
        "{}",
        failed.error
    );
    app.update();
    assert!(
        app.world().get_entity(second.entity).is_ok(),
        "the room stays"
    );
    assert!(app.world().resource::<RoomCollision>().0.is_some());
}

/// A bundle with its lines' layout (`geometric-layout.ron`): the room gets the lines' walls when
/// the photo's lines back them and not the depth's (here the depth is of a room 1.5 m wider and
/// 1 m deeper than the photo's), and keeps the fit when the lines' layout is the wrong one; the
/// report says both ways why, and `RoomSource::automatic` is what the room got.
#[test]
fn the_lines_layout_is_taken_where_the_photo_backs_it() {
    let photo = BoxRoom::default();
    let wider = BoxRoom {
        max: photo.max + pano::glam::DVec3::new(1.5, 0.0, 0.0),
        min: photo.min - pano::glam::DVec3::new(0.0, 0.0, 1.0),
        ..BoxRoom::default()
    };
    let lines_of = |room: &BoxRoom| {
        room::Layout::rect(
            pano::glam::Vec2::new(room.min.x as f32, room.min.z as f32),
            pano::glam::Vec2::new(room.max.x as f32, room.max.z as f32),
            room.min.y as f32,
            room.max.y as f32,
        )
    };
    let dir = std::env::temp_dir().join(format!("vispi-room-bevy-lines-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(room::build::GEOMETRIC_LAYOUT_FILE);
    let mut bundle = wider.render(512);
    bundle.rgb = photo.render(512).rgb;
    let max_x = |app: &App| {
        let layout = &app.world().resource::<RoomSource>().automatic;
        layout.walls.iter().map(|c| c.x).fold(f32::MIN, f32::max)
    };
    for (lines, take, x) in [(&photo, true, photo.max.x), (&wider, false, wider.max.x)] {
        let mut app = app();
        // Taken: the photo's room. Kept: the fit (the depth's wider room), when the lines'
        // layout is that same wider room, which the photo's lines do not back.
        std::fs::write(&file, room::build::layout_ron(&lines_of(lines)).unwrap()).unwrap();
        app.world_mut().write_message(SignalsReady {
            dir: dir.clone(),
            bundle: Arc::new(bundle.clone()),
        });
        let built: RoomBuilt = Reader::new().wait(&mut app);
        let verdict = built.report.layout_choice.expect("weighed");
        assert_eq!(verdict.take_lines, take, "{verdict:?}");
        assert!(
            (f64::from(max_x(&app)) - x).abs() < 0.05,
            "{} vs {x}",
            max_x(&app)
        );
        let room_layout = app
            .world()
            .entity(built.entity)
            .get::<RoomLayout>()
            .unwrap()
            .0
            .clone();
        assert_eq!(room_layout, app.world().resource::<RoomSource>().automatic);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

use std::time::{Duration, Instant};

use bevy::render::storage::ShaderBuffer;

use super::*;

fn app() -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, AssetPlugin::default()))
        .init_asset::<Mesh>()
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
        .add_plugins(FurniturePlugin);
    app
}

fn run_until(app: &mut App, done: impl Fn(&mut App) -> bool) {
    let start = Instant::now();
    while !done(app) {
        assert!(start.elapsed() < Duration::from_secs(20), "timed out");
        app.update();
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn pieces_get_their_parts_share_a_file_and_keep_their_overrides() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_owned();
    let (_, chair) = furniture::catalogue().into_iter().next().unwrap();
    let path = dir.join("chair.glb");
    std::fs::write(&path, chair.to_glb("chair").unwrap()).unwrap();
    let mut app = app();
    let plain = |x: f32| {
        (
            FurnitureAsset {
                path: path.clone(),
                material: None,
            },
            Transform::from_xyz(x, 0.0, 0.0),
        )
    };
    let a = app.world_mut().spawn(plain(0.0)).id();
    let b = app.world_mut().spawn(plain(1.0)).id();
    let red = MaterialOverride {
        base_colour: Some([0.5, 0.0, 0.0, 1.0]),
        ..default()
    };
    let c = app
        .world_mut()
        .spawn(FurnitureAsset {
            path: path.clone(),
            material: Some(red),
        })
        .id();
    let gone = app
        .world_mut()
        .spawn(FurnitureAsset {
            path: dir.join("no-such-piece.glb"),
            material: None,
        })
        .id();
    run_until(&mut app, |app| {
        [a, b, c, gone].iter().all(|&e| {
            app.world().get::<FurnitureBounds>(e).is_some()
                || app.world().get::<FurnitureMissing>(e).is_some()
        })
    });
    let world = app.world_mut();
    let (lo, hi) = chair.bounds();
    assert_eq!(
        *world.get::<FurnitureBounds>(a).unwrap(),
        FurnitureBounds { min: lo, max: hi }
    );
    let materials_of = |world: &mut World, e: Entity| -> Vec<AssetId<SgMaterial>> {
        let children: Vec<Entity> = world.get::<Children>(e).unwrap().iter().collect();
        children
            .iter()
            .map(|&c| world.get::<MeshMaterial3d<SgMaterial>>(c).unwrap().0.id())
            .collect()
    };
    let (ma, mb, mc) = (
        materials_of(world, a),
        materials_of(world, b),
        materials_of(world, c),
    );
    assert_eq!(ma.len(), chair.parts.len());
    assert_eq!(ma, mb, "two plain pieces of one file share its materials");
    assert_ne!(ma, mc, "an override gets materials of its own");
    let assets = world.resource::<Assets<SgMaterial>>();
    assert_eq!(
        assets.get(mc[0]).unwrap().surface.base_colour,
        Vec4::new(0.5, 0.0, 0.0, 1.0)
    );
    let oak = assets.get(ma[0]).unwrap();
    assert!(oak.specular && !oak.unlit);
    assert_eq!(
        oak.surface.roughness,
        0.55 * 0.55,
        "GGX α is the perceptual roughness squared"
    );
    assert_eq!(
        world.resource::<Assets<Mesh>>().len(),
        chair.parts.len(),
        "the file is read once"
    );

    let missing = world.get::<FurnitureMissing>(gone).unwrap();
    assert!(missing.reason.to_string().contains("no-such-piece.glb"));
    assert!(world.get::<Children>(gone).is_none());
    let failed: Vec<_> = world
        .resource_mut::<Messages<FurnitureFailed>>()
        .drain()
        .collect();
    assert_eq!(failed.len(), 1);
    assert_eq!(failed[0].entity, gone);
}

#[test]
fn changing_the_file_replaces_the_parts() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_owned();
    let mut catalogue = furniture::catalogue().into_iter();
    let (_, chair) = catalogue.next().unwrap();
    let (_, rug) = catalogue.find(|(n, _)| *n == "rug").unwrap();
    for (name, model) in [("chair", &chair), ("rug", &rug)] {
        std::fs::write(dir.join(format!("{name}.glb")), model.to_glb(name).unwrap()).unwrap();
    }
    let mut app = app();
    let piece = app
        .world_mut()
        .spawn(FurnitureAsset {
            path: dir.join("chair.glb"),
            material: None,
        })
        .id();
    run_until(&mut app, |app| {
        app.world().get::<FurnitureBounds>(piece).is_some()
    });
    app.world_mut()
        .get_mut::<FurnitureAsset>(piece)
        .unwrap()
        .path = dir.join("rug.glb");
    let rug_bounds = rug.bounds();
    run_until(&mut app, |app| {
        app.world()
            .get::<FurnitureBounds>(piece)
            .is_some_and(|b| b.max == rug_bounds.1)
    });
    app.update();
    let children = app.world().get::<Children>(piece).unwrap().len();
    assert_eq!(children, rug.parts.len(), "the chair's parts are gone");
}

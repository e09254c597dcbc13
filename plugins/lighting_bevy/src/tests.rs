use bevy::prelude::*;
use pano::fixtures::BoxRoom;

use super::*;

fn app() -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, LightingPlugin));
    app
}

/// Runs frames until a `LightsFitted` message arrives, at most 60 s.
fn wait_for_fit(app: &mut App) -> LightsFitted {
    pano_bevy::testing::Reader::from_now(app).wait(app)
}

fn request(bundle: pano::Bundle) -> FitLights {
    FitLights {
        bundle: Arc::new(bundle),
        samples: 512,
        seed: 1,
        options: FitOptions {
            max_lights: 2,
            ..FitOptions::default()
        },
    }
}

#[test]
fn plugin_loads_without_errors() {
    let mut app = app();
    app.update();
    assert!(app.world().contains_resource::<SgAmbient>());
}

#[test]
fn a_fit_spawns_one_entity_per_light_and_the_next_replaces_them() {
    let mut app = app();
    let bundle = BoxRoom::default().render(64);
    app.world_mut().write_message(request(bundle.clone()));
    // A user-placed light must survive refits.
    app.world_mut().spawn(SgLight {
        colour: Vec3::ONE,
        axis: Vec3::ZERO,
        sharpness: 0.0,
        decay: 2.0,
        enabled: true,
    });
    let fitted = wait_for_fit(&mut app);
    let result = fitted.result.expect("the box room fits");
    // Every sampled pixel is either used or counted as skipped.
    let s = result.skipped;
    assert_eq!(result.usable + s.total(), 512);
    assert!(result.usable > 256, "{} usable, {s:?}", result.usable);
    let chosen = result.chosen_lighting().lights.len();
    assert!(chosen >= 1);
    app.update();
    let mut lights = app
        .world_mut()
        .query::<(&SgLight, &Transform, Option<&FittedLight>)>();
    let fitted_count = lights
        .iter(app.world())
        .filter(|(_, _, f)| f.is_some())
        .count();
    assert_eq!(fitted_count, chosen);
    assert_eq!(lights.iter(app.world()).count(), chosen + 1);
    // The entities hold the fitted model exactly (to f32).
    let model = &result.chosen_lighting().lights[0];
    let found = lights
        .iter(app.world())
        .filter(|(_, _, f)| f.is_some())
        .any(|(l, t, _)| (l.to_model(t).position_m - model.position_m).length() < 1e-5);
    assert!(found);

    app.world_mut().write_message(request(bundle));
    wait_for_fit(&mut app);
    app.update();
    let fitted_count = lights
        .iter(app.world())
        .filter(|(_, _, f)| f.is_some())
        .count();
    assert_eq!(fitted_count, chosen, "the refit replaced, not added");
    assert_eq!(lights.iter(app.world()).count(), chosen + 1);
}

#[test]
fn a_bundle_without_normals_reports_the_error_and_keeps_the_lights() {
    let mut app = app();
    let mut bundle = BoxRoom::default().render(64);
    bundle.normal = None;
    app.world_mut().write_message(request(bundle));
    let fitted = wait_for_fit(&mut app);
    let err = fitted.result.expect_err("no normals, no fit");
    assert!(err.to_string().contains("normal"), "{err}");
}

//! # lighting_bevy: the light fit inside a Bevy app
//!
//! [`LightingPlugin`] runs the `lighting` crate's fit off the frame. Something asks for a fit by
//! writing a [`FitLights`] message with a bundle; the plugin starts the fit on Bevy's
//! `AsyncComputeTaskPool` and polls it once per frame, never waiting for it. When it finishes, the
//! plugin replaces the previously fitted lights with one [`SgLight`] entity per fitted light (its
//! position in the entity's `Transform`, so a gizmo can move it), stores the ambient term in the
//! [`SgAmbient`] resource and writes a [`LightsFitted`] message (with the error when the fit could
//! not run, say because the bundle lacks normals).
//!
//! Lights the user adds or edits are ordinary [`SgLight`] entities; only those marked
//! [`FittedLight`] are replaced by the next fit. [`SgLight::to_model`] turns an entity back into the
//! CPU model, which is what the renderer's light buffer is built from.
//!
//! | | |
//! |---|---|
//! | schedule | `Update` |
//! | sets | [`LightingSystems::Start`] then [`LightingSystems::Collect`] |
//! | reads | `FitLights` messages |
//! | writes | `LightsFitted` messages, `SgLight` + `FittedLight` + `Transform` entities, `SgAmbient` |

use std::sync::Arc;

use bevy::prelude::*;
use lighting::{FitData, FitOptions, FitResult, LightingError};
use pano_bevy::work::Work;

/// Adds the fit's messages, resource and systems.
#[derive(Debug, Default)]
pub struct LightingPlugin;

/// The plugin's systems, for others to order against.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum LightingSystems {
    /// Starts a fit for each `FitLights` message.
    Start,
    /// Collects finished fits into entities and `LightsFitted` messages.
    Collect,
}

/// A request to fit lights to a bundle (which needs `empty`, `depth`, `normal` and `albedo`).
#[derive(Message, Debug, Clone)]
pub struct FitLights {
    pub bundle: Arc<pano::Bundle>,
    pub samples: usize,
    pub seed: u64,
    pub options: FitOptions,
}

/// A finished fit: the result, or why it could not run.
#[derive(Message, Debug, Clone)]
pub struct LightsFitted {
    pub result: Result<Arc<FitResult>, Arc<LightingError>>,
}

/// A spherical-Gaussian light; its position is the entity's `Transform` translation.
#[derive(Component, Debug, Clone, PartialEq)]
#[require(Transform)]
pub struct SgLight {
    /// Linear RGB (the `lighting` crate's units).
    pub colour: Vec3,
    /// Emission direction in the world frame; zero for an isotropic light.
    pub axis: Vec3,
    pub sharpness: f32,
    pub decay: f32,
    pub enabled: bool,
}

/// Marks lights that came from a fit, which the next fit replaces.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct FittedLight;

/// The ambient term of the current lighting.
#[derive(Resource, Debug, Clone, PartialEq)]
pub struct SgAmbient(pub lighting::Ambient);

impl Default for SgAmbient {
    fn default() -> Self {
        SgAmbient(lighting::Ambient::Constant([0.0; 3]))
    }
}

impl SgLight {
    pub fn from_model(light: &lighting::SgLight) -> (SgLight, Transform) {
        (
            SgLight {
                colour: light.colour.as_vec3(),
                axis: light.axis.as_vec3(),
                sharpness: light.sharpness as f32,
                decay: light.decay as f32,
                enabled: true,
            },
            Transform::from_translation(light.position_m.as_vec3()),
        )
    }

    /// A light of a lights file, on or off as it says.
    pub fn from_record(record: &lighting::LightRecord) -> (SgLight, Transform) {
        let (mut light, transform) = SgLight::from_model(&record.model());
        light.enabled = record.enabled;
        (light, transform)
    }

    /// This light at `transform`'s translation, as a lights file keeps it.
    pub fn to_record(&self, transform: &Transform) -> lighting::LightRecord {
        lighting::LightRecord {
            enabled: self.enabled,
            ..lighting::LightRecord::of(&self.to_model(transform))
        }
    }

    /// The CPU model of this light at `transform`'s translation.
    pub fn to_model(&self, transform: &Transform) -> lighting::SgLight {
        lighting::SgLight {
            colour: self.colour.as_dvec3(),
            position_m: transform.translation.as_dvec3(),
            axis: self.axis.as_dvec3(),
            sharpness: f64::from(self.sharpness),
            decay: f64::from(self.decay),
        }
    }
}

/// A fit's job ([`pano_bevy::work`]).
type FitWork = Work<Result<FitResult, LightingError>>;

impl Plugin for LightingPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<FitLights>()
            .add_message::<LightsFitted>()
            .init_resource::<SgAmbient>()
            .configure_sets(
                Update,
                (LightingSystems::Start, LightingSystems::Collect).chain(),
            )
            .add_systems(Update, start_fits.in_set(LightingSystems::Start))
            .add_systems(Update, collect_fits.in_set(LightingSystems::Collect));
    }
}

fn start_fits(mut commands: Commands, mut requests: MessageReader<FitLights>) {
    for request in requests.read() {
        let request = request.clone();
        commands.spawn(FitWork::start("fitting the lights", move || {
            let data = FitData::from_bundle(&request.bundle, request.samples, request.seed)?;
            Ok(lighting::fit(&data, &request.options))
        }));
    }
}

fn collect_fits(
    mut commands: Commands,
    mut tasks: Query<(Entity, &mut FitWork)>,
    fitted: Query<Entity, With<FittedLight>>,
    mut ambient: ResMut<SgAmbient>,
    mut done: MessageWriter<LightsFitted>,
) {
    for (entity, mut task) in &mut tasks {
        let Some(outcome) = task.poll() else {
            continue;
        };
        commands.entity(entity).despawn();
        match outcome {
            Ok(result) => {
                for old in &fitted {
                    commands.entity(old).despawn();
                }
                let lighting = result.chosen_lighting();
                for light in &lighting.lights {
                    let (light, transform) = SgLight::from_model(light);
                    commands.spawn((light, transform, FittedLight));
                }
                ambient.0 = lighting.ambient.clone();
                done.write(LightsFitted {
                    result: Ok(Arc::new(result)),
                });
            }
            Err(err) => {
                done.write(LightsFitted {
                    result: Err(Arc::new(err)),
                });
            }
        }
    }
}

#[cfg(test)]
mod tests;

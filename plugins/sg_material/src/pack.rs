//! The byte layout of the light buffer, as `shaders/sg_material.wgsl` declares it:
//!
//! ```text
//! struct SgLights {            // offset
//!     ambient: array<vec4<f32>, 9>,   //   0: SH order-2 irradiance coefficients, RGB + pad
//!     count: u32, (12 bytes pad)      // 144
//!     lights: array<SgLight>,         // 160: 48 bytes each, at least one (zero) entry
//! }
//! struct SgLight { colour: vec3, sharpness, position: vec3, decay, axis: vec3, pad }
//! ```
//!
//! WGSL's storage layout rules fix these offsets: `vec3<f32>` aligns to 16 and takes 12 bytes, so
//! each vec3 is followed by one scalar. A runtime-sized array needs at least one element bound,
//! so an empty scene carries one disabled light.

use bevy::math::Vec3;
use bevy::transform::components::Transform;
use lighting::Ambient;
use lighting_bevy::SgLight;

/// Bytes before the first light.
pub const GPU_HEADER_BYTES: usize = 160;
/// Bytes per light.
pub const GPU_LIGHT_BYTES: usize = 48;
/// `Y₀₀ = 1/(2√π)`: a constant ambient `c` is the SH coefficient `c/Y₀₀`.
const SH_Y00: f64 = 0.282_094_791_773_878_1;

/// One light as the shader reads it: the unit emission axis (zero for an isotropic light) and
/// the sharpness that goes with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpuLight {
    pub colour: Vec3,
    pub position: Vec3,
    pub axis: Vec3,
    pub sharpness: f32,
    pub decay: f32,
}

impl GpuLight {
    /// The light of an `SgLight` entity at world position `position`, with its emission vector
    /// as the CPU model forms it (`lighting::SgLight::emission`): a zero axis or a negative
    /// sharpness gives an isotropic light.
    pub fn new(light: &SgLight, position: Vec3) -> GpuLight {
        let model = light.to_model(&Transform::from_translation(position));
        let emission = model.emission();
        GpuLight {
            colour: light.colour,
            position,
            axis: emission.normalize_or_zero().as_vec3(),
            sharpness: emission.length() as f32,
            decay: light.decay,
        }
    }
}

fn push_vec3(out: &mut Vec<u8>, v: Vec3, w: f32) {
    for x in [v.x, v.y, v.z, w] {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

/// The buffer's bytes for `lights` and `ambient`.
pub fn pack_lights(lights: &[GpuLight], ambient: &Ambient) -> Vec<u8> {
    let mut out = Vec::with_capacity(GPU_HEADER_BYTES + GPU_LIGHT_BYTES * lights.len().max(1));
    let mut sh = [[0.0f64; 3]; 9];
    match ambient {
        Ambient::Constant(c) => sh[0] = c.map(|x| x / SH_Y00),
        Ambient::Sh2(coef) => sh = *coef,
    }
    for c in sh {
        push_vec3(
            &mut out,
            Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32),
            0.0,
        );
    }
    out.extend_from_slice(&(lights.len() as u32).to_le_bytes());
    out.extend_from_slice(&[0; 12]);
    for l in lights {
        push_vec3(&mut out, l.colour, l.sharpness);
        push_vec3(&mut out, l.position, l.decay);
        push_vec3(&mut out, l.axis, 0.0);
    }
    if lights.is_empty() {
        out.resize(GPU_HEADER_BYTES + GPU_LIGHT_BYTES, 0);
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)] // a test fails by panicking
mod tests {
    use super::*;

    fn f32_at(bytes: &[u8], offset: usize) -> f32 {
        f32::from_le_bytes(bytes[offset..offset + 4].try_into().unwrap())
    }

    #[test]
    fn the_layout_has_the_offsets_the_shader_declares() {
        let light = GpuLight {
            colour: Vec3::new(1.0, 2.0, 3.0),
            position: Vec3::new(4.0, 5.0, 6.0),
            axis: Vec3::Y,
            sharpness: 7.0,
            decay: 2.0,
        };
        let bytes = pack_lights(&[light, light], &Ambient::Constant([0.5, 0.0, 1.0]));
        assert_eq!(bytes.len(), GPU_HEADER_BYTES + 2 * GPU_LIGHT_BYTES);
        assert!((f32_at(&bytes, 0) - (0.5 / SH_Y00) as f32).abs() < 1e-6);
        assert_eq!(f32_at(&bytes, 8), (1.0 / SH_Y00) as f32);
        assert_eq!(f32_at(&bytes, 16), 0.0);
        assert_eq!(u32::from_le_bytes(bytes[144..148].try_into().unwrap()), 2);
        let second = GPU_HEADER_BYTES + GPU_LIGHT_BYTES;
        let read: Vec<f32> = (0..12).map(|i| f32_at(&bytes, second + 4 * i)).collect();
        assert_eq!(read, [1., 2., 3., 7., 4., 5., 6., 2., 0., 1., 0., 0.]);
    }

    #[test]
    fn an_empty_scene_still_binds_one_light() {
        let bytes = pack_lights(&[], &Ambient::Constant([0.0; 3]));
        assert_eq!(bytes.len(), GPU_HEADER_BYTES + GPU_LIGHT_BYTES);
        assert!(bytes.iter().all(|&b| b == 0));
    }

    #[test]
    fn an_axis_of_zero_length_is_an_isotropic_light() {
        let entity = SgLight {
            colour: Vec3::ONE,
            axis: Vec3::ZERO,
            sharpness: 50.0,
            decay: 2.0,
            enabled: true,
        };
        let gpu = GpuLight::new(&entity, Vec3::ZERO);
        assert_eq!((gpu.axis, gpu.sharpness), (Vec3::ZERO, 0.0));
        let cpu = entity.to_model(&bevy::prelude::Transform::IDENTITY);
        assert_eq!(cpu.emission(), bevy::math::DVec3::ZERO);
    }
}

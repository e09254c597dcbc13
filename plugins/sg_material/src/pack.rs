//! The byte layout of the light buffer, as `shaders/sg_material.wgsl` declares it:
//!
//! ```text
//! struct SgLights {            // offset
//!     ambient: array<vec4<f32>, 9>,   //   0: SH order-2 irradiance coefficients, RGB; the w of
//!                                     //      the first three: the floor's R, G, B (`Ambient::floor`)
//!     count: u32, (12 bytes pad)      // 144
//!     lights: array<SgLight>,         // 160: 48 bytes each, at least one (zero) entry
//! }
//! struct SgLight { colour: vec3, sharpness, position: vec3, decay, axis: vec3, pad }
//! ```
//!
//! WGSL's storage layout rules fix these offsets: `vec3<f32>` aligns to 16 and takes 12 bytes, so
//! each vec3 is followed by one scalar. A runtime-sized array needs at least one element bound,
//! so an empty scene carries one disabled light.

use bevy::math::{Affine3A, Vec3};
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
    let floor = ambient.floor().to_array();
    for (k, c) in sh.iter().enumerate() {
        push_vec3(
            &mut out,
            Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32),
            floor.get(k).map_or(0.0, |&f| f as f32),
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

/// Bytes before the first occluder (the count and its padding).
pub const GPU_OCCLUDER_HEADER_BYTES: usize = 16;
/// Bytes per occluder: the ellipsoid's world centre and the squared radius of the sphere it acts
/// within, then three rows of the map into its unit-sphere frame.
pub const GPU_OCCLUDER_BYTES: usize = 64;

/// How much larger than the box's inscribed ellipsoid the contact-shadow ellipsoid is, so that
/// it reaches the box's footprint corners about as far as its sides.
pub const OCCLUDER_INFLATION: f32 = 1.2;

/// The occluder buffer (`shaders/sg_material.wgsl`'s `SgOccluders`) for boxes given as the
/// piece's world transform and its box (centre and half extents) in the piece's frame:
///
/// ```text
/// struct SgOccluders { count: u32, (12 bytes pad), boxes: array<SgOccluder> }
/// struct SgOccluder { bound: vec4<f32>, unit_from_world: array<vec4<f32>, 3> }
/// ```
///
/// `bound` is the centre and the squared radius of a sphere holding the ellipsoid scaled by
/// three, past which it has no effect: the shader tests that first and reads the rest only for
/// the few pieces near a pixel.
///
/// A box whose transform cannot be inverted (a zero scale, a zero extent) is left out.
pub fn pack_occluders(boxes: &[(Affine3A, Vec3, Vec3)]) -> Vec<u8> {
    let mut out =
        Vec::with_capacity(GPU_OCCLUDER_HEADER_BYTES + GPU_OCCLUDER_BYTES * boxes.len().max(1));
    out.extend_from_slice(&[0; GPU_OCCLUDER_HEADER_BYTES]);
    let mut count = 0u32;
    for (world, centre, half) in boxes {
        // World from the unit sphere: the piece's transform after the box's centre and scale.
        let ellipsoid = *world
            * Affine3A::from_scale_rotation_translation(
                *half * OCCLUDER_INFLATION,
                Default::default(),
                *centre,
            );
        if ellipsoid.matrix3.determinant().abs() < 1e-12 || !ellipsoid.is_finite() {
            continue;
        }
        let unit = ellipsoid.inverse();
        let m = unit.matrix3.transpose();
        let reach = 3.0
            * [
                ellipsoid.matrix3.x_axis,
                ellipsoid.matrix3.y_axis,
                ellipsoid.matrix3.z_axis,
            ]
            .iter()
            .map(|a| a.length())
            .fold(0.0f32, f32::max);
        push_vec3(&mut out, ellipsoid.translation.into(), reach * reach);
        for (row, t) in [
            (m.x_axis, unit.translation.x),
            (m.y_axis, unit.translation.y),
            (m.z_axis, unit.translation.z),
        ] {
            push_vec3(&mut out, row.into(), t);
        }
        count += 1;
    }
    out[..4].copy_from_slice(&count.to_le_bytes());
    if count == 0 {
        out.resize(GPU_OCCLUDER_HEADER_BYTES + GPU_OCCLUDER_BYTES, 0);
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
    fn occluders_map_their_ellipsoid_onto_the_unit_sphere() {
        let world = Affine3A::from_rotation_translation(
            bevy::math::Quat::from_rotation_y(0.7),
            Vec3::new(1.0, -1.6, 2.0),
        );
        let (centre, half) = (Vec3::new(0.0, 0.4, 0.0), Vec3::new(1.0, 0.4, 0.45));
        let bytes = pack_occluders(&[(world, centre, half), (world, centre, Vec3::ZERO)]);
        assert_eq!(
            u32::from_le_bytes(bytes[..4].try_into().unwrap()),
            1,
            "the flat box is left out"
        );
        assert_eq!(bytes.len(), GPU_OCCLUDER_HEADER_BYTES + GPU_OCCLUDER_BYTES);
        let at = |i: usize| f32_at(&bytes, GPU_OCCLUDER_HEADER_BYTES + 16 + 4 * i);
        let bound = |i: usize| f32_at(&bytes, GPU_OCCLUDER_HEADER_BYTES + 4 * i);
        let unit = |p: Vec3| {
            Vec3::new(
                at(0) * p.x + at(1) * p.y + at(2) * p.z + at(3),
                at(4) * p.x + at(5) * p.y + at(6) * p.z + at(7),
                at(8) * p.x + at(9) * p.y + at(10) * p.z + at(11),
            )
        };
        let world_centre = world.transform_point3(centre);
        assert!(unit(world_centre).length() < 1e-5);
        assert!((Vec3::new(bound(0), bound(1), bound(2)) - world_centre).length() < 1e-5);
        let reach = 3.0 * half.max_element() * OCCLUDER_INFLATION;
        assert!((bound(3) - reach * reach).abs() < 1e-4, "{}", bound(3));
        // The top of the box, inflated, is on the unit sphere.
        let top = world.transform_point3(centre + Vec3::Y * half.y * OCCLUDER_INFLATION);
        assert!((unit(top).length() - 1.0).abs() < 1e-5, "{}", unit(top));
        let empty = pack_occluders(&[]);
        assert_eq!(empty.len(), GPU_OCCLUDER_HEADER_BYTES + GPU_OCCLUDER_BYTES);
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

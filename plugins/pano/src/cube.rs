//! Cube maps from and to equirectangular panoramas.
//!
//! GPUs sample environments from cube maps, and a restaged room rendered from its centre comes
//! back as six square views; VR viewers want an equirectangular panorama. This module converts
//! both ways. Faces are in the order and orientation of wgpu (Vulkan and Direct3D too): +X, −X,
//! +Y, −Y, +Z, −Z, and texel `(s, t)` of a face (`s` to the right, `t` down, both in [0, 1])
//! looks along `major + (2s − 1)·s_axis + (2t − 1)·t_axis` ([`FACES`]; the table of the Vulkan
//! specification, "Cube Map Face Selection"). A renderer whose cube lookups differ from the
//! world frame (Bevy negates z) passes the map from lookup to world direction.
//!
//! Both directions sample bilinearly: from the panorama with its longitude wrap
//! ([`crate::equirect::sample_dir`]), from a face clamped at its edges. Faces much smaller than
//! the panorama's pixels alias (no prefilter).

use glam::DVec3;

use crate::Plane;
use crate::equirect::{Blend, Equirect, sample_bilinear, sample_dir};

/// One face: the axis it looks along and the directions of its `s` and `t` texel axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    pub major: DVec3,
    pub s_axis: DVec3,
    pub t_axis: DVec3,
}

/// The six faces in wgpu's layer order.
pub const FACES: [Face; 6] = [
    Face {
        major: DVec3::X,
        s_axis: DVec3::NEG_Z,
        t_axis: DVec3::NEG_Y,
    },
    Face {
        major: DVec3::NEG_X,
        s_axis: DVec3::Z,
        t_axis: DVec3::NEG_Y,
    },
    Face {
        major: DVec3::Y,
        s_axis: DVec3::X,
        t_axis: DVec3::Z,
    },
    Face {
        major: DVec3::NEG_Y,
        s_axis: DVec3::X,
        t_axis: DVec3::NEG_Z,
    },
    Face {
        major: DVec3::Z,
        s_axis: DVec3::X,
        t_axis: DVec3::NEG_Y,
    },
    Face {
        major: DVec3::NEG_Z,
        s_axis: DVec3::NEG_X,
        t_axis: DVec3::NEG_Y,
    },
];

/// The unit direction of texel `(x, y)`'s centre on face `face` of a `size`×`size` cube map.
pub fn face_dir(face: usize, size: u32, x: u32, y: u32) -> DVec3 {
    let f = FACES[face % 6];
    let n = f64::from(size.max(1));
    let s = 2.0 * (f64::from(x) + 0.5) / n - 1.0;
    let t = 2.0 * (f64::from(y) + 0.5) / n - 1.0;
    (f.major + s * f.s_axis + t * f.t_axis).normalize_or_zero()
}

/// The face a direction falls on and its `(s, t)` in [0, 1]. A zero or non-finite direction is
/// taken as the centre of the +Z face.
pub fn face_of(dir: DVec3) -> (usize, f64, f64) {
    let dir = if dir.is_finite() && dir != DVec3::ZERO {
        dir
    } else {
        DVec3::Z
    };
    let a = dir.abs();
    let face = if a.x >= a.y && a.x >= a.z {
        if dir.x > 0.0 { 0 } else { 1 }
    } else if a.y >= a.z {
        if dir.y > 0.0 { 2 } else { 3 }
    } else if dir.z > 0.0 {
        4
    } else {
        5
    };
    let f = FACES[face];
    let m = dir.dot(f.major);
    let s = (dir.dot(f.s_axis) / m + 1.0) * 0.5;
    let t = (dir.dot(f.t_axis) / m + 1.0) * 0.5;
    (face, s.clamp(0.0, 1.0), t.clamp(0.0, 1.0))
}

/// Six `size`×`size` faces of `pano`, where texel direction `d` shows the panorama in direction
/// `world_from_lookup(d)` (the identity for a cube map in the world frame).
pub fn from_equirect<T: Blend>(
    pano: &Plane<T>,
    size: u32,
    world_from_lookup: impl Fn(DVec3) -> DVec3,
) -> [Plane<T>; 6] {
    std::array::from_fn(|face| {
        Plane::from_fn(size, size, |x, y| {
            sample_dir(pano, world_from_lookup(face_dir(face, size, x, y)))
        })
    })
}

/// The `width`×`width/2` panorama of six square faces (wgpu's order, in the world frame).
/// `None` when the faces are not six squares of one size or `width` is below 2.
pub fn to_equirect<T: Blend>(faces: &[Plane<T>; 6], width: u32) -> Option<Plane<T>> {
    let size = faces[0].width();
    if size == 0 || faces.iter().any(|f| f.size() != (size, size)) {
        return None;
    }
    let eq = Equirect::new(width, width / 2)?;
    let n = f64::from(size);
    Some(Plane::from_fn(width, width / 2, |x, y| {
        let (face, s, t) = face_of(eq.dir_from_pixel_f64(x, y));
        // Clamped at the face's edge: sample_bilinear wraps in x, so keep x inside.
        let px = (s * n - 0.5).clamp(0.0, n - 1.0);
        sample_bilinear(&faces[face], px, t * n - 0.5)
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_centres_look_along_their_axes_and_t_runs_down() {
        for (i, f) in FACES.iter().enumerate() {
            let (face, s, t) = face_of(f.major);
            assert_eq!(face, i);
            assert!((s - 0.5).abs() < 1e-12 && (t - 0.5).abs() < 1e-12);
            // Seen from inside the cube, s runs right and t down on every face: s × t = −major.
            assert!(
                (f.s_axis.cross(f.t_axis) + f.major).length() < 1e-12,
                "face {i}"
            );
        }
        // The side faces have +Y at their top row.
        for i in [0, 1, 4, 5] {
            assert!(face_dir(i, 64, 32, 0).y > 0.6);
        }
        // +Z's right edge is +X, −Z's is −X (seen from inside the cube).
        assert!(face_dir(4, 64, 63, 32).x > 0.6 && face_dir(5, 64, 63, 32).x < -0.6);
    }

    #[test]
    fn every_direction_comes_back_from_its_face() {
        let size = 37;
        for face in 0..6 {
            for y in 0..size {
                for x in 0..size {
                    let d = face_dir(face, size, x, y);
                    let (f, s, t) = face_of(d);
                    assert_eq!(f, face, "({x}, {y}) of face {face}");
                    let n = f64::from(size);
                    assert!((s * n - 0.5 - f64::from(x)).abs() < 1e-9);
                    assert!((t * n - 0.5 - f64::from(y)).abs() < 1e-9);
                }
            }
        }
        assert_eq!(face_of(DVec3::ZERO).0, 4);
        assert_eq!(face_of(DVec3::new(f64::NAN, 0.0, 1.0)).0, 4);
    }

    #[test]
    fn a_panorama_survives_the_round_trip_through_a_cube() {
        // A smooth function of direction: the round trip's error is the two bilinear samplings.
        let f = |d: DVec3| (d.x + 2.0 * d.y - 0.5 * d.z) as f32;
        let eq = Equirect::new(256, 128).unwrap_or_else(|| unreachable!());
        let pano = Plane::from_fn(256, 128, |x, y| f(eq.dir_from_pixel_f64(x, y)));
        let faces = from_equirect(&pano, 64, |d| d);
        let worst_face = (0..6)
            .flat_map(|i| {
                let faces = &faces;
                (0..64u32).flat_map(move |y| {
                    (0..64u32).map(move |x| (faces[i].get(x, y) - f(face_dir(i, 64, x, y))).abs())
                })
            })
            .fold(0.0f32, f32::max);
        assert!(worst_face < 0.01, "{worst_face}");
        let back = to_equirect(&faces, 256).unwrap_or_else(|| unreachable!());
        let worst = back
            .data()
            .iter()
            .zip(pano.data())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(worst < 0.02, "{worst}");
    }

    #[test]
    fn a_lookup_map_turns_the_faces() {
        let eq = Equirect::new(64, 32).unwrap_or_else(|| unreachable!());
        let pano = Plane::from_fn(64, 32, |x, y| eq.dir_from_pixel_f64(x, y).z as f32);
        let plain = from_equirect(&pano, 8, |d| d);
        let flipped = from_equirect(&pano, 8, |d| DVec3::new(d.x, d.y, -d.z));
        // The +Z face of the flipped map shows what the −Z direction sees.
        assert!(plain[4].get(4, 4) > 0.8 && flipped[4].get(4, 4) < -0.8);
        let bad: [Plane<f32>; 6] = std::array::from_fn(|i| Plane::filled(4 + i as u32 % 2, 4, 0.0));
        assert!(to_equirect(&bad, 64).is_none());
    }
}

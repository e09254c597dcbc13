//! The photograph as the world around the room: a cube map of the panorama for Bevy's `Skybox`
//! (the background wherever the room mesh has holes) and for the reflections of placed objects
//! (`SG_ENVIRONMENT`: rougher surfaces read coarser levels of its mip chain, each a 2×2 box
//! filter of the one above in linear light).
//!
//! Bevy has no equirectangular skybox, so the panorama becomes six faces on load
//! (`pano::cube`), filtered in linear light and stored as 8-bit sRGB. Bevy's cube lookups negate
//! z (its skybox and environment shaders sample `d · (1, 1, −1)`), so texel direction `d` shows
//! the panorama in world direction `(dₓ, d_y, −d_z)`: the camera then sees, in every direction,
//! what the photograph shows there.

use bevy::asset::{Handle, RenderAssetUsages};
use bevy::camera::Exposure;
use bevy::image::Image;
use bevy::light::Skybox;
use bevy::math::DVec3;
use bevy::render::render_resource::{
    Extent3d, TextureDimension, TextureFormat, TextureViewDescriptor, TextureViewDimension,
};
use pano::Plane;
use pano::colour::{linear_rgb_from_srgb8, srgb8_from_linear_rgb};

/// The background of a camera with exposure `exposure`: the panorama's cube map
/// ([`panorama_cubemap`]) at the brightness that shows the photograph's own colours (Bevy's
/// skybox is multiplied by the camera's exposure, `2^(−EV100)/1.2`, about 1/1000 by default; the
/// SG material's radiance is not). With `Tonemapping::None` the pixels are the photograph's.
pub fn photo_skybox(cubemap: Handle<Image>, exposure: &Exposure) -> Skybox {
    Skybox {
        image: Some(cubemap),
        brightness: 1.0 / exposure.exposure(),
        ..Default::default()
    }
}

/// Mip levels of a cube map with `size`×`size` faces (down to 1×1).
pub fn mip_levels(size: u32) -> u32 {
    32 - size.max(1).leading_zeros()
}

/// A cube map image of the sRGB panorama `pano` with `size`×`size` faces and its full mip chain,
/// for [`photo_skybox`] and the SG material's reflections. A face of about a quarter of the
/// panorama's width keeps its resolution.
pub fn panorama_cubemap(pano: &Plane<[u8; 3]>, size: u32) -> Image {
    let size = size.max(1);
    let (w, h) = pano.size();
    let linear = Plane::from_fn(w, h, |x, y| linear_rgb_from_srgb8(pano.get(x, y)).as_vec3());
    let faces = pano::cube::from_equirect(&linear, size, |d| DVec3::new(d.x, d.y, -d.z));
    let levels = mip_levels(size);
    // Layer-major, as Bevy uploads by default: each face with all of its levels.
    let mut data = Vec::with_capacity(6 * (size * size * 4) as usize * 4 / 3 + 24);
    for face in faces {
        let mut level = face;
        for _ in 0..levels {
            for &c in level.data() {
                let [r, g, b] = srgb8_from_linear_rgb(c.as_dvec3());
                data.extend_from_slice(&[r, g, b, 255]);
            }
            let half = (level.width() / 2).max(1);
            level = Plane::from_fn(half, half, |x, y| {
                let at = |dx: u32, dy: u32| {
                    level.get(
                        (2 * x + dx).min(level.width() - 1),
                        (2 * y + dy).min(level.height() - 1),
                    )
                };
                (at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1)) / 4.0
            });
        }
    }
    let mut image = Image::new_uninit(
        Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 6,
        },
        TextureDimension::D2,
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::RENDER_WORLD,
    );
    image.texture_descriptor.mip_level_count = levels;
    image.data = Some(data);
    image.texture_view_descriptor = Some(TextureViewDescriptor {
        dimension: Some(TextureViewDimension::Cube),
        ..Default::default()
    });
    image
}

#[cfg(test)]
#[allow(clippy::unwrap_used, reason = "a test fails by panicking")]
mod tests {
    use super::*;

    #[test]
    fn the_mip_chain_is_complete_and_averages_in_linear_light() {
        assert_eq!([1, 2, 3, 4, 128].map(mip_levels), [1, 2, 2, 3, 8]);
        // Half black, half white columns: the 1×1 level is their linear mean, not the sRGB one.
        let pano = Plane::from_fn(
            64,
            32,
            |x, _| if x % 2 == 0 { [0u8; 3] } else { [255u8; 3] },
        );
        let cube = panorama_cubemap(&pano, 8);
        assert_eq!(cube.texture_descriptor.mip_level_count, 4);
        let per_face = (64 + 16 + 4 + 1) * 4;
        let data = cube.data.as_ref().unwrap();
        assert_eq!(data.len(), 6 * per_face);
        let last = &data[per_face - 4..per_face];
        let expected = srgb8_from_linear_rgb(DVec3::splat(0.5))[0];
        assert!(
            (i32::from(last[0]) - i32::from(expected)).abs() <= 3,
            "{last:?} vs {expected}"
        );
    }
}

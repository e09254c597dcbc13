//! The photograph as the world around the room: a cube map of the panorama for Bevy's `Skybox`
//! (the background wherever the room mesh has holes) and, later, for the reflections of placed
//! objects.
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

/// A cube map image of the sRGB panorama `pano` with `size`×`size` faces, for
/// [`photo_skybox`]. A face of about a quarter of the panorama's width keeps its resolution.
pub fn panorama_cubemap(pano: &Plane<[u8; 3]>, size: u32) -> Image {
    let (w, h) = pano.size();
    let linear = Plane::from_fn(w, h, |x, y| linear_rgb_from_srgb8(pano.get(x, y)).as_vec3());
    let faces = pano::cube::from_equirect(&linear, size, |d| DVec3::new(d.x, d.y, -d.z));
    let mut data = Vec::with_capacity(6 * (size * size * 4) as usize);
    for face in &faces {
        for &c in face.data() {
            let [r, g, b] = srgb8_from_linear_rgb(c.as_dvec3());
            data.extend_from_slice(&[r, g, b, 255]);
        }
    }
    let mut image = Image::new(
        Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 6,
        },
        TextureDimension::D2,
        data,
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::RENDER_WORLD,
    );
    image.texture_view_descriptor = Some(TextureViewDescriptor {
        dimension: Some(TextureViewDimension::Cube),
        ..Default::default()
    });
    image
}

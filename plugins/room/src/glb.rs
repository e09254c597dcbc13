//! The room mesh as a glTF 2.0 binary (`room.glb`): one mesh, one triangle primitive, an unlit
//! material whose base colour is the emptied panorama, embedded as PNG.
//!
//! Layout of the file (glTF 2.0 §4.4): a 12-byte header (`glTF`, version 2, total length), a
//! JSON chunk padded with spaces to a multiple of 4 bytes, and a BIN chunk padded with zeros.
//! The BIN chunk holds, in order, positions (f32 × 3), normals (f32 × 3), texture coordinates
//! (f32 × 2), indices (u32) and the PNG; every block starts on a 4-byte boundary, as accessors
//! of 4-byte components require.
//!
//! The material is `KHR_materials_unlit`: the texture already is the room's light, and the mesh
//! is meant to reproduce the photo, not to be lit again. The sampler repeats in `u` (the mesh's
//! seam vertices have `u` half a pixel past 1) and clamps in `v` (nothing lies past the poles),
//! with linear filtering and no mipmaps (the texture is the photo at its own resolution).

use std::path::Path;

use gltf::json;
use gltf::json::validation::Checked::Valid;
use pano::Plane;
use pano::glb::GlbBuilder;

use crate::error::RoomError;
use crate::mesh::RoomMesh;

/// Writes `mesh` textured with `texture` (sRGB) to `path` as a glTF binary, atomically.
pub fn write_glb(path: &Path, mesh: &RoomMesh, texture: &Plane<[u8; 3]>) -> Result<(), RoomError> {
    let bytes = glb_bytes(mesh, texture)?;
    pano::image_io::write_atomically(path, |tmp| {
        std::fs::write(tmp, &bytes).map_err(|e| e.to_string())
    })
    .map_err(|e| match e {
        pano::PanoError::Encode { path, reason } => RoomError::Gltf { path, reason },
        other => RoomError::Pano(other),
    })
}

/// The glTF binary of `mesh` textured with `texture`. Fails for an empty or inconsistent mesh
/// (attributes of different lengths, an index past the vertices), an empty texture, or a file
/// past glTF's 4 GiB.
pub fn glb_bytes(mesh: &RoomMesh, texture: &Plane<[u8; 3]>) -> Result<Vec<u8>, RoomError> {
    let bad = |reason: String| RoomError::GltfContent { reason };
    let n = mesh.positions.len();
    if n == 0 || mesh.indices.is_empty() {
        return Err(bad(
            "the mesh has no triangles (is all of the depth unknown?)".into(),
        ));
    }
    if mesh.normals.len() != n || mesh.uvs.len() != n || !mesh.indices.len().is_multiple_of(3) {
        return Err(bad(format!(
            "inconsistent mesh: {n} positions, {} normals, {} uvs, {} indices",
            mesh.normals.len(),
            mesh.uvs.len(),
            mesh.indices.len()
        )));
    }
    if let Some(&i) = mesh.indices.iter().find(|&&i| i as usize >= n) {
        return Err(bad(format!("index {i} is past the {n} vertices")));
    }
    let (width, height) = texture.size();
    if width == 0 || height == 0 {
        return Err(bad(format!("the texture is {width}×{height}")));
    }
    let png = pano::image_io::encode_rgb8_png(texture, pano::image_io::Compression::Fast)
        .map_err(|e| bad(format!("cannot encode the texture: {e}")))?;

    let mut glb = GlbBuilder::default();
    let positions = glb.vec3(&mesh.positions, true);
    let normals = glb.vec3(&mesh.normals, false);
    let uvs = glb.vec2(&mesh.uvs);
    let indices = glb.indices(&mesh.indices);
    let image_view = glb.view(&png, None);
    let root = &mut glb.root;
    root.extensions_used.push("KHR_materials_unlit".into());
    let image = root.push(json::Image {
        buffer_view: Some(image_view),
        mime_type: Some(json::image::MimeType("image/png".into())),
        name: Some("empty".into()),
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let sampler = root.push(json::texture::Sampler {
        mag_filter: Some(Valid(json::texture::MagFilter::Linear)),
        min_filter: Some(Valid(json::texture::MinFilter::Linear)),
        wrap_s: Valid(json::texture::WrappingMode::Repeat),
        wrap_t: Valid(json::texture::WrappingMode::ClampToEdge),
        ..Default::default()
    });
    let texture = root.push(json::Texture {
        name: None,
        sampler: Some(sampler),
        source: image,
        extensions: None,
        extras: Default::default(),
    });
    let material = root.push(json::Material {
        name: Some("empty room".into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_texture: Some(json::texture::Info {
                index: texture,
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            }),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(1.0),
            ..Default::default()
        },
        extensions: Some(unlit()),
        ..Default::default()
    });
    let room = GlbBuilder::triangles(positions, normals, Some(uvs), indices, Some(material));
    glb.single_mesh("room", vec![room]);
    glb.finish("VISPI room mesher").map_err(bad)
}

/// The `KHR_materials_unlit` extension alone. Which other extension fields the struct has
/// depends on the `gltf` features the whole build enables (the furniture crate's add several).
#[allow(
    clippy::needless_update,
    reason = "needless only when no other crate of the build enables more glTF extensions"
)]
fn unlit() -> json::extensions::material::Material {
    json::extensions::material::Material {
        unlit: Some(json::extensions::material::Unlit {}),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> RoomMesh {
        RoomMesh {
            positions: vec![[0.0, 0.0, -1.0], [1.0, 0.0, -1.0], [0.0, 1.0, -1.0]],
            normals: vec![[0.0, 0.0, 1.0]; 3],
            uvs: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            indices: vec![0, 1, 2],
        }
    }

    #[test]
    fn reads_back_with_the_gltf_crate() {
        let texture = Plane::from_fn(6, 3, |x, y| [x as u8 * 40, y as u8 * 80, 7]);
        let mesh = square();
        let bytes = glb_bytes(&mesh, &texture).unwrap();
        assert_eq!(bytes.len() % 4, 0);
        let (document, buffers, images) = gltf::import_slice(&bytes).unwrap();
        let primitive = document
            .meshes()
            .next()
            .unwrap()
            .primitives()
            .next()
            .unwrap();
        let reader = primitive.reader(|b| Some(&buffers[b.index()]));
        let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        assert_eq!(positions, mesh.positions);
        let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        assert_eq!(indices, mesh.indices);
        let uvs: Vec<[f32; 2]> = reader.read_tex_coords(0).unwrap().into_f32().collect();
        assert_eq!(uvs, mesh.uvs);
        assert_eq!(reader.read_normals().unwrap().count(), 3);
        let material = primitive.material();
        assert!(material.unlit());
        let texture_info = material
            .pbr_metallic_roughness()
            .base_color_texture()
            .unwrap();
        let sampler = texture_info.texture().sampler();
        assert_eq!(sampler.wrap_s(), gltf::texture::WrappingMode::Repeat);
        assert_eq!(sampler.wrap_t(), gltf::texture::WrappingMode::ClampToEdge);
        assert_eq!((images[0].width, images[0].height), (6, 3));
        assert_eq!(&images[0].pixels[..3], &[0, 0, 7]);
        let bounds = primitive.bounding_box();
        assert_eq!(
            (bounds.min, bounds.max),
            ([0.0, 0.0, -1.0], [1.0, 1.0, -1.0])
        );
        assert!(
            document
                .extensions_used()
                .any(|e| e == "KHR_materials_unlit")
        );
    }

    #[test]
    fn a_room_mesh_round_trips_with_its_texture() {
        let bundle = pano::fixtures::BoxRoom::default().render(128);
        let (depth, empty) = (bundle.depth_m.unwrap(), bundle.empty.unwrap());
        let (mesh, _) =
            crate::mesh::build_mesh(&depth, None, &crate::mesh::MeshOptions::default()).unwrap();
        let bytes = glb_bytes(&mesh, &empty).unwrap();
        let (document, buffers, images) = gltf::import_slice(&bytes).unwrap();
        assert_eq!(document.meshes().count(), 1);
        let primitive = document
            .meshes()
            .next()
            .unwrap()
            .primitives()
            .next()
            .unwrap();
        assert_eq!(primitive.mode(), gltf::mesh::Mode::Triangles);
        let reader = primitive.reader(|b| Some(&buffers[b.index()]));
        assert_eq!(
            reader.read_positions().unwrap().count(),
            mesh.vertex_count()
        );
        assert_eq!(reader.read_normals().unwrap().count(), mesh.vertex_count());
        let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        assert_eq!(indices, mesh.indices);
        let uvs: Vec<[f32; 2]> = reader.read_tex_coords(0).unwrap().into_f32().collect();
        assert_eq!(uvs, mesh.uvs);
        assert_eq!((images[0].width, images[0].height), empty.size());
        let first: Vec<u8> = empty.data()[..4].iter().flatten().copied().collect();
        assert_eq!(
            &images[0].pixels[..12],
            &first[..],
            "the texture is the photo, unchanged"
        );
        assert!(primitive.material().unlit());
    }

    #[test]
    fn refuses_empty_and_inconsistent_meshes() {
        let texture = Plane::filled(4, 2, [0u8; 3]);
        let err = glb_bytes(&RoomMesh::default(), &texture).unwrap_err();
        assert!(err.to_string().contains("no triangles"), "{err}");
        let mut mesh = square();
        mesh.indices[2] = 9;
        let err = glb_bytes(&mesh, &texture).unwrap_err();
        assert!(err.to_string().contains("index 9"), "{err}");
        let mut mesh = square();
        mesh.uvs.pop();
        assert!(glb_bytes(&mesh, &texture).is_err());
    }

    #[test]
    fn writes_atomically_and_reports_the_path() {
        let dir = std::env::temp_dir().join(format!("vispi-glb-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("room.glb");
        let texture = Plane::filled(4, 2, [9u8; 3]);
        write_glb(&path, &square(), &texture).unwrap();
        let (document, _, _) = gltf::import(&path).unwrap();
        assert_eq!(document.meshes().count(), 1);
        let leftovers = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(leftovers, 1, "no temporary file is left behind");
        let missing = dir.join("no-such-folder").join("room.glb");
        let err = write_glb(&missing, &square(), &texture).unwrap_err();
        assert!(err.to_string().contains("room.glb"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

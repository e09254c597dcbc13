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

use pano::Plane;
use serde_json::{Value, json};

use crate::error::RoomError;
use crate::mesh::RoomMesh;

/// glTF enums (glTF 2.0 §5): component types, buffer targets, sampler filters and wraps.
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const LINEAR: u32 = 9729;
const REPEAT: u32 = 10497;
const CLAMP_TO_EDGE: u32 = 33071;
/// Primitive mode TRIANGLES.
const TRIANGLES: u32 = 4;

const GLB_MAGIC: &[u8; 4] = b"glTF";
const GLB_VERSION: u32 = 2;
const CHUNK_JSON: &[u8; 4] = b"JSON";
const CHUNK_BIN: &[u8; 4] = b"BIN\0";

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
    let png = encode_png(texture).map_err(|e| bad(format!("cannot encode the texture: {e}")))?;

    let mut glb = GlbBuilder::default();
    let positions = glb.vec3(&mesh.positions, true);
    let normals = glb.vec3(&mesh.normals, false);
    let uvs = glb.vec2(&mesh.uvs);
    let indices = glb.indices(&mesh.indices);
    let image_view = glb.view(&png, None);
    let document = json!({
        "asset": { "version": "2.0", "generator": "VISPI room mesher" },
        "extensionsUsed": ["KHR_materials_unlit"],
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0, "name": "room" }],
        "meshes": [{
            "name": "room",
            "primitives": [{
                "attributes": { "POSITION": positions, "NORMAL": normals, "TEXCOORD_0": uvs },
                "indices": indices,
                "material": 0,
                "mode": TRIANGLES,
            }],
        }],
        "materials": [{
            "name": "empty room",
            "pbrMetallicRoughness": {
                "baseColorTexture": { "index": 0 },
                "metallicFactor": 0.0,
                "roughnessFactor": 1.0,
            },
            "extensions": { "KHR_materials_unlit": {} },
        }],
        "textures": [{ "sampler": 0, "source": 0 }],
        "samplers": [{
            "magFilter": LINEAR,
            "minFilter": LINEAR,
            "wrapS": REPEAT,
            "wrapT": CLAMP_TO_EDGE,
        }],
        "images": [{ "bufferView": image_view, "mimeType": "image/png", "name": "empty" }],
    });
    glb.finish(document).map_err(bad)
}

/// Builds a glTF binary: attribute and index blocks go into the BIN chunk, each with its buffer
/// view and accessor; [`GlbBuilder::finish`] adds those to the caller's JSON document (which
/// holds everything else: scenes, nodes, meshes, materials) and frames both chunks.
#[derive(Debug, Default)]
pub struct GlbBuilder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

/// Primitive mode TRIANGLES, for callers' primitives.
pub const GLTF_TRIANGLES: u32 = TRIANGLES;

impl GlbBuilder {
    /// Appends raw bytes (an image, say) as a buffer view; returns the view's index.
    pub fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        pad_to_4(&mut self.bin, 0);
        let mut view =
            json!({ "buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len() });
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(view);
        self.views.len() - 1
    }

    fn accessor(&mut self, bytes: &[u8], target: u32, mut accessor: Value) -> usize {
        accessor["bufferView"] = json!(self.view(bytes, Some(target)));
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    /// A VEC3 float attribute; `with_bounds` records its min and max (POSITION requires them).
    /// Returns the accessor's index.
    pub fn vec3(&mut self, xs: &[[f32; 3]], with_bounds: bool) -> usize {
        let bytes: Vec<u8> = xs.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let mut accessor = json!({ "componentType": FLOAT, "count": xs.len(), "type": "VEC3" });
        if with_bounds {
            let (min, max) = bounds(xs);
            accessor["min"] = json!(min);
            accessor["max"] = json!(max);
        }
        self.accessor(&bytes, ARRAY_BUFFER, accessor)
    }

    /// A VEC2 float attribute (texture coordinates); returns the accessor's index.
    pub fn vec2(&mut self, xs: &[[f32; 2]]) -> usize {
        let bytes: Vec<u8> = xs.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let accessor = json!({ "componentType": FLOAT, "count": xs.len(), "type": "VEC2" });
        self.accessor(&bytes, ARRAY_BUFFER, accessor)
    }

    /// Triangle indices (u32); returns the accessor's index.
    pub fn indices(&mut self, xs: &[u32]) -> usize {
        let bytes: Vec<u8> = xs.iter().flat_map(|i| i.to_le_bytes()).collect();
        let accessor =
            json!({ "componentType": UNSIGNED_INT, "count": xs.len(), "type": "SCALAR" });
        self.accessor(&bytes, ELEMENT_ARRAY_BUFFER, accessor)
    }

    /// The file: `document` with the buffer views, accessors and buffer added, framed as a
    /// glTF binary. Fails past glTF's 4 GiB.
    pub fn finish(mut self, mut document: Value) -> Result<Vec<u8>, String> {
        pad_to_4(&mut self.bin, 0);
        document["bufferViews"] = Value::Array(self.views);
        document["accessors"] = Value::Array(self.accessors);
        document["buffers"] = json!([{ "byteLength": self.bin.len() }]);
        let mut json_bytes =
            serde_json::to_vec(&document).map_err(|e| format!("cannot write the JSON: {e}"))?;
        pad_to_4(&mut json_bytes, b' ');
        let total = 12 + 8 + json_bytes.len() + 8 + self.bin.len();
        let total = u32::try_from(total)
            .map_err(|_| format!("{total} bytes is more than glTF's 4 GiB limit"))?;
        let mut out = Vec::with_capacity(total as usize);
        out.extend_from_slice(GLB_MAGIC);
        out.extend(GLB_VERSION.to_le_bytes());
        out.extend(total.to_le_bytes());
        for (kind, chunk) in [(CHUNK_JSON, &json_bytes), (CHUNK_BIN, &self.bin)] {
            // Both lengths are below `total`, which fits in u32.
            out.extend((chunk.len() as u32).to_le_bytes());
            out.extend_from_slice(kind);
            out.extend_from_slice(chunk);
        }
        Ok(out)
    }
}

fn pad_to_4(bytes: &mut Vec<u8>, with: u8) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(with);
    }
}

/// Per-axis minimum and maximum of the positions, as glTF requires for POSITION.
fn bounds(positions: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    positions.iter().fold(
        ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
        |(lo, hi), p| {
            (
                std::array::from_fn(|k| lo[k].min(p[k])),
                std::array::from_fn(|k| hi[k].max(p[k])),
            )
        },
    )
}

fn encode_png(texture: &Plane<[u8; 3]>) -> Result<Vec<u8>, image::ImageError> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let (width, height) = texture.size();
    let raw: Vec<u8> = texture.data().iter().flatten().copied().collect();
    let mut png = Vec::new();
    // Fast deflate: a 1024 × 512 photo compresses in milliseconds instead of a tenth of a
    // second, for a file about a tenth larger.
    PngEncoder::new_with_quality(&mut png, CompressionType::Fast, FilterType::Adaptive)
        .write_image(&raw, width, height, image::ExtendedColorType::Rgb8)?;
    Ok(png)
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

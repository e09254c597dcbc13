//! glTF 2.0 binaries (`.glb`) built through the `gltf` crate's JSON types and framed by its
//! `binary::Glb`: the room mesh (`room`) and the furniture catalogue (`furniture`) both write
//! theirs with [`GlbBuilder`].
//!
//! Every block of the one buffer (attributes, indices, images) starts on a 4-byte boundary, as
//! accessors of 4-byte components require (glTF 2.0 §3.6.2.4); the framing pads the JSON chunk
//! with spaces and the BIN chunk with zeros (§4.4.3).

use std::borrow::Cow;

use gltf::json;
use json::validation::Checked::Valid;
use json::validation::USize64;

pub use json::Index;

/// A glTF binary being built: the document's [`json::Root`] and its one buffer.
#[derive(Debug, Default)]
pub struct GlbBuilder {
    /// The document; push scenes, nodes, meshes, materials, textures here.
    pub root: json::Root,
    bin: Vec<u8>,
}

impl GlbBuilder {
    /// Appends raw bytes (an image, say) as a buffer view of the one buffer.
    pub fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> Index<json::buffer::View> {
        pad_to_4(&mut self.bin, 0);
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            extensions: None,
            extras: Default::default(),
            name: None,
            target: target.map(Valid),
        })
    }

    fn accessor(
        &mut self,
        bytes: &[u8],
        count: usize,
        kind: json::accessor::Type,
        component: json::accessor::ComponentType,
        target: json::buffer::Target,
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> Index<json::Accessor> {
        let view = self.view(bytes, Some(target));
        let (min, max) = bounds.map_or((None, None), |(lo, hi)| {
            (
                Some(json::Value::from(lo.to_vec())),
                Some(json::Value::from(hi.to_vec())),
            )
        });
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(kind),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// A VEC3 float attribute; `with_bounds` records its min and max (POSITION requires them).
    pub fn vec3(&mut self, xs: &[[f32; 3]], with_bounds: bool) -> Index<json::Accessor> {
        let bytes: Vec<u8> = xs.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let bounds = with_bounds.then(|| bounds(xs));
        let (kind, float) = (
            json::accessor::Type::Vec3,
            json::accessor::ComponentType::F32,
        );
        let target = json::buffer::Target::ArrayBuffer;
        self.accessor(&bytes, xs.len(), kind, float, target, bounds)
    }

    /// A VEC2 float attribute (texture coordinates).
    pub fn vec2(&mut self, xs: &[[f32; 2]]) -> Index<json::Accessor> {
        let bytes: Vec<u8> = xs.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let (kind, float) = (
            json::accessor::Type::Vec2,
            json::accessor::ComponentType::F32,
        );
        let target = json::buffer::Target::ArrayBuffer;
        self.accessor(&bytes, xs.len(), kind, float, target, None)
    }

    /// Triangle indices (u32).
    pub fn indices(&mut self, xs: &[u32]) -> Index<json::Accessor> {
        let bytes: Vec<u8> = xs.iter().flat_map(|i| i.to_le_bytes()).collect();
        let (kind, int) = (
            json::accessor::Type::Scalar,
            json::accessor::ComponentType::U32,
        );
        let target = json::buffer::Target::ElementArrayBuffer;
        self.accessor(&bytes, xs.len(), kind, int, target, None)
    }

    /// A triangle list of `positions`, `normals`, optional `uvs` and `indices` (accessors made
    /// by this builder).
    pub fn triangles(
        positions: Index<json::Accessor>,
        normals: Index<json::Accessor>,
        uvs: Option<Index<json::Accessor>>,
        indices: Index<json::Accessor>,
        material: Option<Index<json::Material>>,
    ) -> json::mesh::Primitive {
        use json::mesh::Semantic;
        let mut attributes = std::collections::BTreeMap::new();
        attributes.insert(Valid(Semantic::Positions), positions);
        attributes.insert(Valid(Semantic::Normals), normals);
        if let Some(uvs) = uvs {
            attributes.insert(Valid(Semantic::TexCoords(0)), uvs);
        }
        json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: Default::default(),
            indices: Some(indices),
            material,
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
        }
    }

    /// The document's one scene: one node named `name` holding one mesh of `primitives`.
    pub fn single_mesh(&mut self, name: &str, primitives: Vec<json::mesh::Primitive>) {
        let mesh = self.root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some(name.to_owned()),
            primitives,
            weights: None,
        });
        let node = self.root.push(json::Node {
            mesh: Some(mesh),
            name: Some(name.to_owned()),
            ..Default::default()
        });
        let scene = self.root.push(json::Scene {
            extensions: None,
            extras: Default::default(),
            name: None,
            nodes: vec![node],
        });
        self.root.scene = Some(scene);
    }

    /// The file, `generator` named in its asset: the document with its buffer, framed as a glTF
    /// binary. Fails past glTF's 4 GiB.
    pub fn finish(mut self, generator: &str) -> Result<Vec<u8>, String> {
        pad_to_4(&mut self.bin, 0);
        self.root.asset.generator = Some(generator.to_owned());
        self.root.push(json::Buffer {
            byte_length: USize64::from(self.bin.len()),
            extensions: None,
            extras: Default::default(),
            name: None,
            uri: None,
        });
        let text = self
            .root
            .to_string()
            .map_err(|e| format!("cannot write the JSON: {e}"))?;
        let total = 12 + 8 + text.len().next_multiple_of(4) + 8 + self.bin.len();
        if u32::try_from(total).is_err() {
            return Err(format!("{total} bytes is more than glTF's 4 GiB limit"));
        }
        let glb = gltf::binary::Glb {
            header: gltf::binary::Header {
                magic: *b"glTF",
                version: 2,
                // Written from the chunks' lengths.
                length: 0,
            },
            json: Cow::Owned(text.into_bytes()),
            bin: Some(Cow::Owned(self.bin)),
        };
        glb.to_vec()
            .map_err(|e| format!("cannot frame the glTF binary: {e}"))
    }
}

fn pad_to_4(bytes: &mut Vec<u8>, with: u8) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(with);
    }
}

/// The componentwise min and max of `positions` (zeros for none).
fn bounds(positions: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    if positions.is_empty() {
        return ([0.0; 3], [0.0; 3]);
    }
    positions.iter().fold(
        ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
        |(mut lo, mut hi), p| {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
            (lo, hi)
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangle written and read back by the `gltf` crate: positions, bounds, indices.
    #[test]
    fn a_triangle_reads_back_with_its_bounds() {
        let mut glb = GlbBuilder::default();
        let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, -2.0], [0.0, 3.0, 0.0]];
        let p = glb.vec3(&positions, true);
        let n = glb.vec3(&[[0.0, 0.0, 1.0]; 3], false);
        let i = glb.indices(&[0, 1, 2]);
        glb.single_mesh("tri", vec![GlbBuilder::triangles(p, n, None, i, None)]);
        let bytes = glb.finish("test").unwrap_or_default();
        assert_eq!(bytes.len() % 4, 0);
        let gltf = gltf::Gltf::from_slice(&bytes).unwrap_or_else(|e| panic!("{e}"));
        let bin = gltf.blob.clone().unwrap_or_default();
        let mesh = gltf.meshes().next().unwrap_or_else(|| panic!("no mesh"));
        assert_eq!(mesh.name(), Some("tri"));
        let primitive = mesh
            .primitives()
            .next()
            .unwrap_or_else(|| panic!("no primitive"));
        let bounds = primitive.bounding_box();
        assert_eq!(
            (bounds.min, bounds.max),
            ([0.0, 0.0, -2.0], [1.0, 3.0, 0.0])
        );
        let reader = primitive.reader(|_| Some(&bin));
        let read: Vec<[f32; 3]> = reader.read_positions().into_iter().flatten().collect();
        assert_eq!(read, positions);
        let indices: Vec<u32> = reader
            .read_indices()
            .map(|r| r.into_u32().collect())
            .unwrap_or_default();
        assert_eq!(indices, [0, 1, 2]);
        assert_eq!(
            gltf.document.as_json().asset.generator.as_deref(),
            Some("test")
        );
    }
}

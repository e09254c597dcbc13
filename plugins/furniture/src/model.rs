//! A glTF file as plain triangles and materials.

use std::path::{Path, PathBuf};

use glam::{Affine2, Mat2, Mat3, Mat4, Vec2, Vec3};
use gltf::json;
use pano::glb::GlbBuilder;

/// Why a model could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FurnitureError {
    #[error("cannot read the glTF file {path}: {reason}")]
    Read { path: PathBuf, reason: String },
    #[error("{path}: {reason}")]
    Content { path: PathBuf, reason: String },
    #[error("cannot write {path}: {reason}")]
    Write { path: PathBuf, reason: String },
}

/// The largest furniture file read, bytes: a piece with 4K textures is a few tens of MB.
pub const MAX_FILE_BYTES: u64 = 512 << 20;

/// An sRGB RGBA8 image (a base-colour texture).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub width: u32,
    pub height: u32,
    /// Rows top to bottom, 4 bytes a pixel.
    pub rgba: Vec<u8>,
}

/// What a surface reflects, as the SG material draws it.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    pub name: String,
    /// Linear RGBA (glTF's `baseColorFactor`), multiplied by the texture when there is one.
    pub base_colour: [f32; 4],
    /// Index into [`Model::textures`].
    pub texture: Option<usize>,
    /// glTF's perceptual roughness; the GGX α the SG model takes is its square.
    pub roughness: f32,
    pub metallic: f32,
}

impl Default for Surface {
    /// glTF's default material (§3.9.2): white, fully rough, fully metallic.
    fn default() -> Self {
        Surface {
            name: "default".into(),
            base_colour: [1.0; 4],
            texture: None,
            roughness: 1.0,
            metallic: 1.0,
        }
    }
}

/// One triangle list in the model's frame (node transforms applied).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Part {
    pub positions: Vec<[f32; 3]>,
    /// Unit normals, one a vertex.
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates (set 0), one a vertex, or empty.
    pub uvs: Vec<[f32; 2]>,
    /// Counter-clockwise triangles, three indices each.
    pub indices: Vec<u32>,
    /// Index into [`Model::surfaces`].
    pub surface: usize,
}

/// A piece of furniture.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Model {
    pub parts: Vec<Part>,
    pub surfaces: Vec<Surface>,
    pub textures: Vec<Texture>,
    /// Primitives that are not triangle lists (points, lines, strips), left out.
    pub skipped: usize,
}

impl Model {
    /// Reads a `.gltf` (with the buffers and images it refers to) or `.glb` file: its default
    /// scene, or its first one when none is marked default.
    ///
    /// A file over `MAX_FILE_BYTES` is refused before it is read. The `gltf` crate panics on
    /// some malformed files (found by fuzzing: an out-of-range index in its validation, an
    /// accessor of an unexpected type in its reader); such a panic is caught here and is an
    /// error like any other, so that an editor reading a user's file keeps running.
    pub fn load(path: &Path) -> Result<Model, FurnitureError> {
        let size = std::fs::metadata(path)
            .map_err(|e| FurnitureError::Read {
                path: path.to_path_buf(),
                reason: e.to_string(),
            })?
            .len();
        if size > MAX_FILE_BYTES {
            return Err(FurnitureError::Read {
                path: path.to_path_buf(),
                reason: format!(
                    "{} MB; furniture files are read up to {} MB",
                    size >> 20,
                    MAX_FILE_BYTES >> 20
                ),
            });
        }
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| Model::read(path))).unwrap_or_else(
            |panic| {
                let message = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                    .unwrap_or_default();
                Err(FurnitureError::Content {
                    path: path.to_path_buf(),
                    reason: format!("malformed glTF (the glTF reader failed: {message})"),
                })
            },
        )
    }

    fn read(path: &Path) -> Result<Model, FurnitureError> {
        let (document, buffers, images) = gltf::import(path).map_err(|e| FurnitureError::Read {
            path: path.to_path_buf(),
            reason: missing_files(path).unwrap_or_else(|| e.to_string()),
        })?;
        let content = |reason: String| FurnitureError::Content {
            path: path.to_path_buf(),
            reason,
        };
        let scene = document
            .default_scene()
            .or_else(|| document.scenes().next())
            .ok_or_else(|| content("the file has no scene".into()))?;

        let mut model = Model::default();
        // glTF texture index → our texture index, decoded only when a base colour uses it.
        let mut textures: Vec<Option<usize>> = vec![None; document.textures().len()];
        // glTF material index (None: the default material) → our surface index and the
        // texture transform of its base colour.
        let mut surfaces: Vec<Option<(usize, Affine2)>> =
            vec![None; document.materials().len() + 1];
        let mut stack: Vec<(gltf::Node, Mat4)> =
            scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
        while let Some((node, parent)) = stack.pop() {
            let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
            stack.extend(node.children().map(|c| (c, world)));
            let Some(mesh) = node.mesh() else { continue };
            for primitive in mesh.primitives() {
                if primitive.mode() != gltf::mesh::Mode::Triangles {
                    model.skipped += 1;
                    continue;
                }
                let material = primitive.material();
                let slot = material.index().unwrap_or(document.materials().len());
                let (surface, uv_transform) = match surfaces[slot] {
                    Some(s) => s,
                    None => {
                        let s = model.surface(&material, &images, &mut textures, path)?;
                        surfaces[slot] = Some(s);
                        s
                    }
                };
                let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
                let Some(positions) = reader.read_positions() else {
                    return Err(content(format!(
                        "a primitive of mesh {} has no positions",
                        mesh.index()
                    )));
                };
                let positions: Vec<[f32; 3]> = positions.collect();
                let indices: Vec<u32> = match reader.read_indices() {
                    Some(i) => i.into_u32().collect(),
                    None => (0..positions.len() as u32).collect(),
                };
                let normals = reader.read_normals().map(|n| n.collect());
                let uvs = reader
                    .read_tex_coords(0)
                    .map(|t| {
                        t.into_f32()
                            .map(|uv| uv_transform.transform_point2(uv.into()).into())
                            .collect()
                    })
                    .unwrap_or_default();
                let part = Part::transformed(positions, normals, uvs, indices, surface, world)
                    .map_err(|reason| content(format!("mesh {}: {reason}", mesh.index())))?;
                if !part.indices.is_empty() {
                    model.parts.push(part);
                }
            }
        }
        if model.parts.is_empty() {
            return Err(content("the default scene has no triangles".into()));
        }
        Ok(model)
    }

    fn surface(
        &mut self,
        material: &gltf::Material,
        images: &[gltf::image::Data],
        textures: &mut [Option<usize>],
        path: &Path,
    ) -> Result<(usize, Affine2), FurnitureError> {
        let pbr = material.pbr_metallic_roughness();
        let mut uv_transform = Affine2::IDENTITY;
        let texture = match pbr.base_color_texture() {
            Some(info) if info.tex_coord() == 0 => {
                if let Some(t) = info.texture_transform() {
                    uv_transform = khr_texture_transform(t.offset(), t.rotation(), t.scale());
                }
                let index = info.texture().index();
                match textures[index] {
                    Some(t) => Some(t),
                    None => {
                        let image = &images[info.texture().source().index()];
                        let rgba = to_rgba8(image).map_err(|reason| FurnitureError::Content {
                            path: path.to_path_buf(),
                            reason: format!("texture {index}: {reason}"),
                        })?;
                        self.textures.push(Texture {
                            width: image.width,
                            height: image.height,
                            rgba,
                        });
                        textures[index] = Some(self.textures.len() - 1);
                        textures[index]
                    }
                }
            }
            _ => None,
        };
        // The SG material takes one roughness and metalness a surface: a metallic-roughness
        // texture scales the factors by its mean green (roughness) and blue (metal) channels.
        let (mut roughness, mut metallic) = (pbr.roughness_factor(), pbr.metallic_factor());
        if let Some(info) = pbr.metallic_roughness_texture() {
            let image = &images[info.texture().source().index()];
            if let Ok(rgba) = to_rgba8(image) {
                let n = (rgba.len() / 4).max(1) as f64;
                let mean = |k: usize| {
                    rgba.iter()
                        .skip(k)
                        .step_by(4)
                        .map(|&v| v as f64)
                        .sum::<f64>()
                        / n
                        / 255.0
                };
                roughness *= mean(1) as f32;
                metallic *= mean(2) as f32;
            }
        }
        self.surfaces.push(Surface {
            name: material
                .name()
                .map(str::to_owned)
                .unwrap_or_else(|| format!("material {}", self.surfaces.len())),
            base_colour: pbr.base_color_factor(),
            texture,
            roughness,
            metallic,
        });
        Ok((self.surfaces.len() - 1, uv_transform))
    }

    /// Per-axis minimum and maximum over every vertex, metres.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.parts
            .iter()
            .flat_map(|p| &p.positions)
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
                (lo.min(p.into()), hi.max(p.into()))
            })
    }

    pub fn triangle_count(&self) -> usize {
        self.parts.iter().map(|p| p.indices.len() / 3).sum()
    }

    /// The model as a glTF binary: one node and mesh, a primitive a part, factor-only materials
    /// (the project's own pieces have no textures; a model with textures is refused).
    pub fn to_glb(&self, name: &str) -> Result<Vec<u8>, String> {
        if !self.textures.is_empty() {
            return Err("writing textured models is not supported".into());
        }
        let mut glb = GlbBuilder::default();
        let materials: Vec<_> = self
            .surfaces
            .iter()
            .map(|s| {
                glb.root.push(json::Material {
                    name: Some(s.name.clone()),
                    pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                        base_color_factor: json::material::PbrBaseColorFactor(s.base_colour),
                        metallic_factor: json::material::StrengthFactor(s.metallic),
                        roughness_factor: json::material::StrengthFactor(s.roughness),
                        ..Default::default()
                    },
                    ..Default::default()
                })
            })
            .collect();
        let mut primitives = Vec::new();
        for part in &self.parts {
            let positions = glb.vec3(&part.positions, true);
            let normals = glb.vec3(&part.normals, false);
            let uvs = (!part.uvs.is_empty()).then(|| glb.vec2(&part.uvs));
            let indices = glb.indices(&part.indices);
            let material = materials.get(part.surface).copied();
            primitives.push(GlbBuilder::triangles(
                positions, normals, uvs, indices, material,
            ));
        }
        glb.single_mesh(name, primitives);
        glb.finish("VISPI furniture catalogue")
    }
}

impl Part {
    /// A primitive's attributes in its node's frame, moved into the model's frame by `world`:
    /// positions by `world`, normals by its inverse transpose, the winding flipped where `world`
    /// mirrors. Missing normals are the area-weighted average of the faces around a vertex.
    fn transformed(
        positions: Vec<[f32; 3]>,
        normals: Option<Vec<[f32; 3]>>,
        uvs: Vec<[f32; 2]>,
        mut indices: Vec<u32>,
        surface: usize,
        world: Mat4,
    ) -> Result<Part, String> {
        let n = positions.len();
        if !indices.len().is_multiple_of(3) {
            return Err(format!("{} indices is not whole triangles", indices.len()));
        }
        if let Some(&i) = indices.iter().find(|&&i| i as usize >= n) {
            return Err(format!("index {i} is past the {n} vertices"));
        }
        if normals.as_ref().is_some_and(|v| v.len() != n) || !(uvs.is_empty() || uvs.len() == n) {
            return Err("attributes of different lengths".into());
        }
        if let Some(p) = positions.iter().find(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(format!("a position is not finite: {p:?}"));
        }
        let positions: Vec<[f32; 3]> = positions
            .iter()
            .map(|&p| world.transform_point3(p.into()).into())
            .collect();
        let linear = Mat3::from_mat4(world);
        if linear.determinant() < 0.0 {
            indices.chunks_exact_mut(3).for_each(|t| t.swap(1, 2));
        }
        let normals = match normals {
            Some(normals) => {
                let to_world = linear.inverse().transpose();
                normals
                    .iter()
                    .map(|&v| (to_world * Vec3::from(v)).normalize_or_zero().into())
                    .collect()
            }
            None => face_normals(&positions, &indices),
        };
        Ok(Part {
            positions,
            normals,
            uvs,
            indices,
            surface,
        })
    }
}

/// Vertex normals as the area-weighted sum of the normals of the triangles around each vertex.
pub(crate) fn face_normals(positions: &[[f32; 3]], indices: &[u32]) -> Vec<[f32; 3]> {
    let mut sum = vec![Vec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(positions[i as usize]));
        let area_normal = (b - a).cross(c - a);
        for &i in t {
            sum[i as usize] += area_normal;
        }
    }
    sum.iter().map(|v| v.normalize_or_zero().into()).collect()
}

/// `KHR_texture_transform` (ratified text): uv' = T(offset) · R(rotation) · S(scale) · uv, with
/// R's columns (cos r, −sin r) and (sin r, cos r).
fn khr_texture_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> Affine2 {
    let (sin, cos) = rotation.sin_cos();
    let r = Mat2::from_cols(Vec2::new(cos, -sin), Vec2::new(sin, cos));
    Affine2::from_mat2_translation(r * Mat2::from_diagonal(scale.into()), offset.into())
}

/// An image of glTF's decoded formats as RGBA8 (8-bit formats only; a base colour is 8-bit).
/// The buffers and textures a `.gltf` names that are not beside it, in words; `None` when it
/// names none missing (the `gltf` crate's error then says what is wrong; its own for a missing
/// file names no file).
fn missing_files(path: &Path) -> Option<String> {
    let gltf = gltf::Gltf::open(path).ok()?;
    let base = path.parent().unwrap_or(Path::new("."));
    let buffers = gltf.buffers().filter_map(|b| match b.source() {
        gltf::buffer::Source::Uri(uri) => Some(format!("buffer {uri}")),
        gltf::buffer::Source::Bin => None,
    });
    let images = gltf.images().filter_map(|i| match i.source() {
        gltf::image::Source::Uri { uri, .. } => Some(format!("texture {uri}")),
        gltf::image::Source::View { .. } => None,
    });
    let missing: Vec<String> = buffers
        .chain(images)
        .filter(|named| {
            let uri = named.split_once(' ').map_or("", |(_, u)| u);
            !uri.starts_with("data:") && !base.join(uri).exists()
        })
        .collect();
    (!missing.is_empty()).then(|| format!("missing beside it: {}", missing.join(", ")))
}

fn to_rgba8(image: &gltf::image::Data) -> Result<Vec<u8>, String> {
    use gltf::image::Format;
    let p = &image.pixels;
    let rgba = match image.format {
        Format::R8G8B8A8 => p.clone(),
        Format::R8G8B8 => p
            .chunks_exact(3)
            .flat_map(|c| [c[0], c[1], c[2], 255])
            .collect(),
        Format::R8G8 => p
            .chunks_exact(2)
            .flat_map(|c| [c[0], c[0], c[0], c[1]])
            .collect(),
        Format::R8 => p.iter().flat_map(|&v| [v, v, v, 255]).collect(),
        other => {
            return Err(format!(
                "a {other:?} base colour (expected 8 bits a channel)"
            ));
        }
    };
    if rgba.len() != image.width as usize * image.height as usize * 4 {
        return Err(format!(
            "{} bytes for a {}×{} image",
            p.len(),
            image.width,
            image.height
        ));
    }
    Ok(rgba)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `.gltf` whose texture is not beside it is refused, naming the texture.
    #[test]
    fn a_missing_texture_is_named() {
        let dir =
            std::env::temp_dir().join(format!("vispi-furniture-missing-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let path = dir.join("board.gltf");
        let text = include_str!("../tests/missing-texture.gltf");
        assert!(std::fs::write(&path, text).is_ok());
        let err = Model::load(&path).map(|_| ()).map_err(|e| e.to_string());
        assert!(
            err.as_ref()
                .is_err_and(|e| e.contains("missing beside it: texture wood.png")),
            "{err:?}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn texture_transform_follows_the_extension() {
        let t = khr_texture_transform([0.5, 0.25], 0.0, [2.0, 3.0]);
        assert_eq!(
            t.transform_point2(Vec2::new(1.0, 1.0)),
            Vec2::new(2.5, 3.25)
        );
        // A quarter turn takes u to −v: (1, 0) → (0, −1) before the offset.
        let t = khr_texture_transform([0.0, 0.0], std::f32::consts::FRAC_PI_2, [1.0, 1.0]);
        let uv = t.transform_point2(Vec2::new(1.0, 0.0));
        assert!((uv - Vec2::new(0.0, -1.0)).length() < 1e-6, "{uv}");
    }

    #[test]
    fn a_mirroring_node_keeps_faces_outward() {
        let positions = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let mirror = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
        let part = Part::transformed(positions, None, vec![], vec![0, 1, 2], 0, mirror).unwrap();
        let [a, b, c] = [0, 1, 2].map(|i| Vec3::from(part.positions[part.indices[i] as usize]));
        assert!(
            (b - a).cross(c - a).z > 0.0,
            "still faces +z after the mirror"
        );
        assert_eq!(part.normals[0], [0.0, 0.0, 1.0]);
    }

    #[test]
    fn bad_primitives_are_refused() {
        let p = vec![[0.0; 3]; 3];
        assert!(Part::transformed(p.clone(), None, vec![], vec![0, 1], 0, Mat4::IDENTITY).is_err());
        assert!(
            Part::transformed(p.clone(), None, vec![], vec![0, 1, 3], 0, Mat4::IDENTITY).is_err()
        );
        let nan = vec![[f32::NAN, 0.0, 0.0], [0.0; 3], [0.0; 3]];
        let err =
            Part::transformed(nan, None, vec![], vec![0, 1, 2], 0, Mat4::IDENTITY).unwrap_err();
        assert!(err.contains("not finite"), "{err}");
    }
}

//! The project's own furniture, built from boxes, cylinders and ellipsoids.
//!
//! Every piece faces +Z and stands with the centre of its footprint at the origin on the floor
//! (y = 0). Sizes are those of ordinary furniture, in metres; colours are linear RGB. One part a
//! material, so a piece is a handful of draw calls.

use std::f32::consts::TAU;

use glam::{Vec2, Vec3};

use crate::model::{Model, Part, Surface};

/// Builds a [`Model`] from solids; faces are counter-clockwise seen from outside.
#[derive(Debug, Default)]
pub struct Builder {
    model: Model,
}

impl Builder {
    /// A material; returns its index for the solids that use it.
    pub fn surface(
        &mut self,
        name: &str,
        linear_rgb: [f32; 3],
        roughness: f32,
        metallic: f32,
    ) -> usize {
        let [r, g, b] = linear_rgb;
        self.model.surfaces.push(Surface {
            name: name.into(),
            base_colour: [r, g, b, 1.0],
            texture: None,
            roughness,
            metallic,
        });
        self.model.parts.push(Part {
            surface: self.model.surfaces.len() - 1,
            ..Part::default()
        });
        self.model.surfaces.len() - 1
    }

    fn part(&mut self, surface: usize) -> &mut Part {
        &mut self.model.parts[surface]
    }

    /// An axis-aligned box between two corners: 24 vertices, flat normals, UVs per face.
    pub fn cuboid(&mut self, surface: usize, a: Vec3, b: Vec3) -> &mut Self {
        let (lo, hi) = (a.min(b), a.max(b));
        let part = self.part(surface);
        for axis in 0..3 {
            for positive in [false, true] {
                let mut n = Vec3::ZERO;
                n[axis] = if positive { 1.0 } else { -1.0 };
                // Two tangents with u × v = n, so the quad winds counter-clockwise about n.
                let u = Vec3::new(n.y + n.z, 0.0, -n.x).normalize_or_zero();
                let v = n.cross(u);
                let centre = (lo + hi) / 2.0 + n * (hi - lo) / 2.0;
                let half = (hi - lo) / 2.0;
                let (hu, hv) = (u * u.dot(half).abs(), v * v.dot(half).abs());
                let base = part.positions.len() as u32;
                for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    part.positions.push((centre + hu * su + hv * sv).into());
                    part.normals.push(n.into());
                    part.uvs.push([(su + 1.0) / 2.0, (1.0 - sv) / 2.0]);
                }
                part.indices
                    .extend([base, base + 1, base + 2, base, base + 2, base + 3]);
            }
        }
        self
    }

    /// An upright cylinder (elliptic when `radii` differ) from `base` up by `height`, with caps.
    pub fn cylinder(&mut self, surface: usize, base: Vec3, radii: Vec2, height: f32) -> &mut Self {
        const SEGMENTS: u32 = 24;
        let part = self.part(surface);
        let ring = |i: u32| {
            let t = i as f32 / SEGMENTS as f32 * TAU;
            (Vec3::new(t.cos() * radii.x, 0.0, t.sin() * radii.y), t)
        };
        let top = Vec3::Y * height;
        let side = part.positions.len() as u32;
        for i in 0..=SEGMENTS {
            let (r, t) = ring(i);
            let normal = Vec3::new(r.x / (radii.x * radii.x), 0.0, r.z / (radii.y * radii.y));
            for y in [Vec3::ZERO, top] {
                part.positions.push((base + r + y).into());
                part.normals.push(normal.normalize_or_zero().into());
                part.uvs.push([t / TAU, if y == top { 0.0 } else { 1.0 }]);
            }
        }
        for i in 0..SEGMENTS {
            let (b0, t0, b1, t1) = (
                side + 2 * i,
                side + 2 * i + 1,
                side + 2 * i + 2,
                side + 2 * i + 3,
            );
            part.indices.extend([b0, t1, b1, b0, t0, t1]);
        }
        for (y, up) in [(Vec3::ZERO, false), (top, true)] {
            let centre = part.positions.len() as u32;
            let n = if up { Vec3::Y } else { -Vec3::Y };
            part.positions.push((base + y).into());
            part.normals.push(n.into());
            part.uvs.push([0.5, 0.5]);
            for i in 0..SEGMENTS {
                let (r, t) = ring(i);
                part.positions.push((base + r + y).into());
                part.normals.push(n.into());
                part.uvs.push([0.5 + t.cos() / 2.0, 0.5 + t.sin() / 2.0]);
            }
            for i in 0..SEGMENTS {
                let (a, b) = (centre + 1 + i, centre + 1 + (i + 1) % SEGMENTS);
                part.indices
                    .extend(if up { [centre, b, a] } else { [centre, a, b] });
            }
        }
        self
    }

    /// An ellipsoid about `centre` with semi-axes `radii`.
    pub fn ellipsoid(&mut self, surface: usize, centre: Vec3, radii: Vec3) -> &mut Self {
        const RINGS: u32 = 12;
        const SEGMENTS: u32 = 24;
        let part = self.part(surface);
        let base = part.positions.len() as u32;
        for j in 0..=RINGS {
            let phi = j as f32 / RINGS as f32 * std::f32::consts::PI;
            for i in 0..=SEGMENTS {
                let theta = i as f32 / SEGMENTS as f32 * TAU;
                let unit = Vec3::new(phi.sin() * theta.cos(), phi.cos(), phi.sin() * theta.sin());
                part.positions.push((centre + unit * radii).into());
                part.normals.push((unit / radii).normalize_or_zero().into());
                part.uvs.push([theta / TAU, phi / std::f32::consts::PI]);
            }
        }
        let row = SEGMENTS + 1;
        for j in 0..RINGS {
            for i in 0..SEGMENTS {
                let (a, b) = (base + j * row + i, base + (j + 1) * row + i);
                part.indices.extend([a, a + 1, b + 1, a, b + 1, b]);
            }
        }
        self
    }

    pub fn finish(mut self) -> Model {
        self.model.parts.retain(|p| !p.indices.is_empty());
        self.model
    }
}

/// Four square legs under a rectangle of `width` × `depth` (centred), `inset` from its edges.
fn legs(
    b: &mut Builder,
    surface: usize,
    width: f32,
    depth: f32,
    height: f32,
    side: f32,
    inset: f32,
) {
    for sx in [-1.0, 1.0] {
        for sz in [-1.0, 1.0] {
            let x = sx * (width / 2.0 - inset - side / 2.0);
            let z = sz * (depth / 2.0 - inset - side / 2.0);
            b.cuboid(
                surface,
                Vec3::new(x - side / 2.0, 0.0, z - side / 2.0),
                Vec3::new(x + side / 2.0, height, z + side / 2.0),
            );
        }
    }
}

const OAK: [f32; 3] = [0.30, 0.16, 0.067];
const WALNUT: [f32; 3] = [0.10, 0.045, 0.021];
const LINEN: [f32; 3] = [0.79, 0.72, 0.58];
const SLATE_FABRIC: [f32; 3] = [0.115, 0.155, 0.205];
const BLACK_METAL: [f32; 3] = [0.02, 0.02, 0.02];

fn chair() -> Model {
    let mut b = Builder::default();
    let wood = b.surface("oak", OAK, 0.55, 0.0);
    legs(&mut b, wood, 0.44, 0.44, 0.43, 0.04, 0.0);
    b.cuboid(
        wood,
        Vec3::new(-0.22, 0.43, -0.22),
        Vec3::new(0.22, 0.47, 0.22),
    );
    for x in [-0.2, 0.2] {
        b.cuboid(
            wood,
            Vec3::new(x - 0.02, 0.47, -0.22),
            Vec3::new(x + 0.02, 0.90, -0.18),
        );
    }
    b.cuboid(
        wood,
        Vec3::new(-0.18, 0.62, -0.215),
        Vec3::new(0.18, 0.88, -0.185),
    );
    b.finish()
}

/// An upholstered seat `width` wide with `seats` cushions: the sofa and the armchair.
fn upholstered(width: f32, seats: u32) -> Model {
    let depth = 0.88;
    let mut b = Builder::default();
    let fabric = b.surface("slate fabric", SLATE_FABRIC, 0.9, 0.0);
    let cushion = b.surface("linen cushion", LINEN, 0.85, 0.0);
    let wood = b.surface("walnut", WALNUT, 0.5, 0.0);
    let (hw, hd) = (width / 2.0, depth / 2.0);
    legs(&mut b, wood, width, depth, 0.1, 0.05, 0.04);
    b.cuboid(fabric, Vec3::new(-hw, 0.1, -hd), Vec3::new(hw, 0.3, hd));
    b.cuboid(
        fabric,
        Vec3::new(-hw, 0.1, -hd),
        Vec3::new(hw, 0.84, -hd + 0.2),
    );
    for x in [-hw, hw - 0.16] {
        b.cuboid(
            fabric,
            Vec3::new(x, 0.1, -hd),
            Vec3::new(x + 0.16, 0.62, hd),
        );
    }
    let inner = width - 0.32;
    let each = inner / seats as f32;
    for i in 0..seats {
        let x0 = -hw + 0.16 + i as f32 * each;
        b.cuboid(
            cushion,
            Vec3::new(x0 + 0.01, 0.3, -hd + 0.2),
            Vec3::new(x0 + each - 0.01, 0.44, hd - 0.02),
        );
    }
    b.finish()
}

fn dining_table() -> Model {
    let mut b = Builder::default();
    let wood = b.surface("oak", OAK, 0.45, 0.0);
    legs(&mut b, wood, 1.6, 0.9, 0.72, 0.06, 0.05);
    b.cuboid(
        wood,
        Vec3::new(-0.8, 0.72, -0.45),
        Vec3::new(0.8, 0.76, 0.45),
    );
    b.finish()
}

fn coffee_table() -> Model {
    let mut b = Builder::default();
    let wood = b.surface("walnut", WALNUT, 0.35, 0.0);
    legs(&mut b, wood, 1.1, 0.6, 0.38, 0.045, 0.03);
    b.cuboid(
        wood,
        Vec3::new(-0.55, 0.38, -0.3),
        Vec3::new(0.55, 0.42, 0.3),
    );
    b.cuboid(
        wood,
        Vec3::new(-0.5, 0.1, -0.25),
        Vec3::new(0.5, 0.12, 0.25),
    );
    b.finish()
}

fn side_table() -> Model {
    let mut b = Builder::default();
    let metal = b.surface("black metal", BLACK_METAL, 0.35, 1.0);
    let wood = b.surface("oak", OAK, 0.4, 0.0);
    b.cylinder(metal, Vec3::ZERO, Vec2::splat(0.18), 0.02);
    b.cylinder(metal, Vec3::Y * 0.02, Vec2::splat(0.02), 0.51);
    b.cylinder(wood, Vec3::Y * 0.53, Vec2::splat(0.25), 0.03);
    b.finish()
}

fn bookshelf() -> Model {
    let mut b = Builder::default();
    let wood = b.surface("oak", OAK, 0.5, 0.0);
    let books = [
        b.surface("red books", [0.35, 0.04, 0.03], 0.7, 0.0),
        b.surface("blue books", [0.03, 0.07, 0.22], 0.7, 0.0),
        b.surface("cream books", LINEN, 0.7, 0.0),
    ];
    let (hw, d, h) = (0.45, 0.32, 1.9);
    for x in [-hw, hw - 0.02] {
        b.cuboid(
            wood,
            Vec3::new(x, 0.0, -d / 2.0),
            Vec3::new(x + 0.02, h, d / 2.0),
        );
    }
    b.cuboid(
        wood,
        Vec3::new(-hw, 0.0, -d / 2.0),
        Vec3::new(hw, h, -d / 2.0 + 0.01),
    );
    for i in 0..6 {
        let y = 0.05 + i as f32 * 0.36;
        b.cuboid(
            wood,
            Vec3::new(-hw + 0.02, y, -d / 2.0),
            Vec3::new(hw - 0.02, y + 0.02, d / 2.0),
        );
        if i == 5 {
            break;
        }
        // A row of books of varied width and height on each shelf.
        let mut x = -hw + 0.04;
        let mut k = i;
        while x < hw - 0.12 {
            let w = 0.03 + 0.01 * ((k * 7) % 4) as f32;
            let tall = 0.2 + 0.02 * ((k * 5) % 5) as f32;
            b.cuboid(
                books[k % 3],
                Vec3::new(x, y + 0.02, -d / 2.0 + 0.03),
                Vec3::new(x + w, y + 0.02 + tall, d / 2.0 - 0.04),
            );
            x += w + 0.004;
            k += 1;
        }
    }
    b.finish()
}

fn bed() -> Model {
    let mut b = Builder::default();
    let wood = b.surface("walnut", WALNUT, 0.5, 0.0);
    let sheet = b.surface("white linen", [0.83, 0.83, 0.79], 0.9, 0.0);
    let throw = b.surface("slate throw", SLATE_FABRIC, 0.9, 0.0);
    let (hw, hd) = (0.82, 1.05);
    b.cuboid(wood, Vec3::new(-hw, 0.0, -hd), Vec3::new(hw, 0.32, hd));
    b.cuboid(
        wood,
        Vec3::new(-hw, 0.0, -hd),
        Vec3::new(hw, 1.05, -hd + 0.06),
    );
    b.cuboid(
        sheet,
        Vec3::new(-hw + 0.03, 0.32, -hd + 0.06),
        Vec3::new(hw - 0.03, 0.55, hd - 0.03),
    );
    b.cuboid(
        throw,
        Vec3::new(-hw + 0.02, 0.4, 0.35),
        Vec3::new(hw - 0.02, 0.57, hd - 0.01),
    );
    for x in [-0.4, 0.4] {
        b.ellipsoid(
            sheet,
            Vec3::new(x, 0.62, -hd + 0.28),
            Vec3::new(0.32, 0.08, 0.18),
        );
    }
    b.finish()
}

fn floor_lamp() -> Model {
    let mut b = Builder::default();
    let metal = b.surface("black metal", BLACK_METAL, 0.3, 1.0);
    let shade = b.surface("linen shade", LINEN, 0.9, 0.0);
    b.cylinder(metal, Vec3::ZERO, Vec2::splat(0.16), 0.03);
    b.cylinder(metal, Vec3::Y * 0.03, Vec2::splat(0.012), 1.37);
    b.cylinder(shade, Vec3::Y * 1.32, Vec2::splat(0.2), 0.3);
    b.finish()
}

fn plant() -> Model {
    let mut b = Builder::default();
    let pot = b.surface("terracotta", [0.456, 0.102, 0.045], 0.8, 0.0);
    let leaves = b.surface("leaves", [0.045, 0.155, 0.031], 0.6, 0.0);
    b.cylinder(pot, Vec3::ZERO, Vec2::splat(0.17), 0.34);
    b.ellipsoid(leaves, Vec3::Y * 0.75, Vec3::new(0.3, 0.45, 0.3));
    b.ellipsoid(
        leaves,
        Vec3::new(0.12, 1.05, 0.05),
        Vec3::new(0.2, 0.3, 0.2),
    );
    b.finish()
}

fn rug() -> Model {
    let mut b = Builder::default();
    let wool = b.surface("wool", [0.40, 0.25, 0.16], 1.0, 0.0);
    b.cuboid(wool, Vec3::new(-1.0, 0.0, -0.7), Vec3::new(1.0, 0.012, 0.7));
    b.finish()
}

fn sideboard() -> Model {
    let mut b = Builder::default();
    let wood = b.surface("walnut", WALNUT, 0.4, 0.0);
    let metal = b.surface("brass", [0.8, 0.55, 0.2], 0.3, 1.0);
    legs(&mut b, metal, 1.6, 0.45, 0.15, 0.03, 0.05);
    b.cuboid(
        wood,
        Vec3::new(-0.8, 0.15, -0.225),
        Vec3::new(0.8, 0.8, 0.225),
    );
    for x in [-0.42, -0.02, 0.38] {
        b.cuboid(
            metal,
            Vec3::new(x, 0.6, 0.225),
            Vec3::new(x + 0.04, 0.62, 0.245),
        );
    }
    b.finish()
}

/// Every piece the project ships, by file stem (`assets/furniture/STEM.glb`).
pub fn catalogue() -> Vec<(&'static str, Model)> {
    vec![
        ("chair", chair()),
        ("armchair", upholstered(0.9, 1)),
        ("sofa", upholstered(2.1, 3)),
        ("dining-table", dining_table()),
        ("coffee-table", coffee_table()),
        ("side-table", side_table()),
        ("bookshelf", bookshelf()),
        ("bed", bed()),
        ("floor-lamp", floor_lamp()),
        ("plant", plant()),
        ("rug", rug()),
        ("sideboard", sideboard()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_piece_stands_on_the_floor_centred_and_closed() {
        for (name, model) in catalogue() {
            let (lo, hi) = model.bounds();
            assert!(lo.y.abs() < 1e-6, "{name} stands on y = 0, not {}", lo.y);
            let centre = (lo + hi) / 2.0;
            assert!(
                centre.x.abs() < 0.05 && centre.z.abs() < 0.1,
                "{name} is centred: {centre}"
            );
            assert!(hi.y > 0.01 && hi.y < 2.0, "{name} is {} m tall", hi.y);
            for part in &model.parts {
                assert_eq!(part.normals.len(), part.positions.len());
                assert!(
                    part.normals
                        .iter()
                        .all(|n| (Vec3::from(*n).length() - 1.0).abs() < 1e-5)
                );
            }
        }
    }

    #[test]
    fn faces_wind_counter_clockwise_about_their_normals() {
        // A closed solid's outward faces: the signed volume of its triangles is positive.
        for (name, model) in catalogue() {
            for part in &model.parts {
                let volume: f32 = part
                    .indices
                    .chunks_exact(3)
                    .map(|t| {
                        let [a, b, c] =
                            [t[0], t[1], t[2]].map(|i| Vec3::from(part.positions[i as usize]));
                        a.dot(b.cross(c)) / 6.0
                    })
                    .sum();
                assert!(
                    volume > 0.0,
                    "{name}: part of surface {} has volume {volume}",
                    part.surface
                );
                for t in part.indices.chunks_exact(3) {
                    let [a, b, c] =
                        [t[0], t[1], t[2]].map(|i| Vec3::from(part.positions[i as usize]));
                    let face = (b - a).cross(c - a);
                    let n = Vec3::from(part.normals[t[0] as usize]);
                    assert!(
                        face.dot(n) >= -1e-7,
                        "{name}: a face winds against its normal"
                    );
                }
            }
        }
    }

    #[test]
    fn a_piece_round_trips_through_its_glb() {
        let dir = std::env::temp_dir().join(format!("vispi-furniture-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, model) in catalogue() {
            let path = dir.join(format!("{name}.glb"));
            std::fs::write(&path, model.to_glb(name).unwrap()).unwrap();
            let back = Model::load(&path).unwrap();
            assert_eq!(back.surfaces, model.surfaces, "{name}");
            assert_eq!(back.parts.len(), model.parts.len(), "{name}");
            for (a, b) in back.parts.iter().zip(&model.parts) {
                assert_eq!(a.indices, b.indices);
                assert_eq!(a.positions, b.positions);
                assert_eq!(a.uvs, b.uvs);
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! Analytic box rooms for tests: every signal is exact because the room is six planes and an
//! optional axis-aligned box of clutter, so depth is a ray–plane distance and labels are known by
//! construction. Shading is a single unshadowed point light plus a constant ambient term: enough
//! to give images structure, and no more (physically based rooms are the `synth` crate's job).

use glam::{DVec3, Vec3};

use crate::bundle::Bundle;
use crate::colour::srgb8_from_linear_rgb as srgb8;
use crate::equirect::Equirect;
use crate::nyu40;
use crate::plane::Plane;

/// An axis-aligned room around the camera at the origin, in the world frame (metres, +Y up).
#[derive(Clone, Debug)]
pub struct BoxRoom {
    /// Corner with the smallest coordinates: (−x extent, −camera height, −z extent).
    pub min: DVec3,
    pub max: DVec3,
    /// A window on the −Z wall: x range and y range.
    pub window_x: (f64, f64),
    pub window_y: (f64, f64),
    /// A door on the +X wall: z range and top height (it starts at the floor).
    pub door_z: (f64, f64),
    pub door_top: f64,
    /// An axis-aligned cabinet standing on the floor, present in the "full" room only.
    pub clutter: Option<(DVec3, DVec3)>,
    pub light_pos: DVec3,
    /// Radiant intensity of the point light per unit albedo, linear.
    pub light_intensity: f64,
    pub ambient: f64,
}

/// What a ray from the camera meets first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub depth_m: f64,
    /// Unit normal facing the camera.
    pub normal: DVec3,
    pub label: u8,
    pub point: DVec3,
    pub is_clutter: bool,
}

impl Default for BoxRoom {
    fn default() -> Self {
        BoxRoom {
            min: DVec3::new(-2.0, -1.6, -2.5),
            max: DVec3::new(3.0, 1.2, 1.5),
            window_x: (-0.8, 0.9),
            window_y: (-0.6, 0.8),
            door_z: (-0.6, 0.3),
            door_top: 0.5,
            clutter: Some((DVec3::new(-1.9, -1.6, 0.2), DVec3::new(-1.0, -0.7, 1.4))),
            light_pos: DVec3::new(0.3, 1.0, -0.4),
            light_intensity: 3.0,
            ambient: 0.12,
        }
    }
}

/// Distance along `dir` to the far side of an axis-aligned box containing the origin, and the
/// axis (0, 1, 2) and side (−1 or +1) of the face hit.
fn exit_distance(min: DVec3, max: DVec3, dir: DVec3) -> (f64, usize, f64) {
    let mut best = (f64::INFINITY, 0, 1.0);
    for axis in 0..3 {
        let d = dir[axis];
        if d == 0.0 {
            continue;
        }
        let (plane, side) = if d > 0.0 {
            (max[axis], 1.0)
        } else {
            (min[axis], -1.0)
        };
        let t = plane / d;
        if t < best.0 {
            best = (t, axis, side);
        }
    }
    best
}

/// Entry distance of a ray from the origin into a box not containing it (slab method).
fn entry_distance(min: DVec3, max: DVec3, dir: DVec3) -> Option<(f64, usize, f64)> {
    let mut t_near = 0.0f64;
    let mut t_far = f64::INFINITY;
    let mut face = (0, 1.0);
    for axis in 0..3 {
        let d = dir[axis];
        if d == 0.0 {
            if min[axis] > 0.0 || max[axis] < 0.0 {
                return None;
            }
            continue;
        }
        let (t0, t1) = (min[axis] / d, max[axis] / d);
        let (near, far, side) = if t0 < t1 {
            (t0, t1, -1.0)
        } else {
            (t1, t0, 1.0)
        };
        if near > t_near {
            t_near = near;
            face = (axis, side);
        }
        t_far = t_far.min(far);
    }
    (t_near > 0.0 && t_near <= t_far).then_some((t_near, face.0, face.1))
}

impl BoxRoom {
    /// The first surface along the unit ray `dir`; with `clutter` the cabinet can be hit.
    pub fn trace(&self, dir: DVec3, clutter: bool) -> Hit {
        let (t, axis, side) = exit_distance(self.min, self.max, dir);
        let point = dir * t;
        let mut normal = DVec3::ZERO;
        normal[axis] = -side;
        let label = match (axis, side > 0.0) {
            (1, false) => nyu40::FLOOR,
            (1, true) => nyu40::CEILING,
            (2, false)
                if (self.window_x.0..self.window_x.1).contains(&point.x)
                    && (self.window_y.0..self.window_y.1).contains(&point.y) =>
            {
                nyu40::WINDOW
            }
            (0, true)
                if (self.door_z.0..self.door_z.1).contains(&point.z) && point.y < self.door_top =>
            {
                nyu40::DOOR
            }
            _ => nyu40::WALL,
        };
        let wall = Hit {
            depth_m: t,
            normal,
            label,
            point,
            is_clutter: false,
        };
        match self.clutter.filter(|_| clutter) {
            Some((min, max)) => match entry_distance(min, max, dir) {
                Some((tc, axis, side)) if tc < t => {
                    let mut normal = DVec3::ZERO;
                    normal[axis] = side;
                    Hit {
                        depth_m: tc,
                        normal,
                        label: 3, // NYU40 cabinet
                        point: dir * tc,
                        is_clutter: true,
                    }
                }
                _ => wall,
            },
            None => wall,
        }
    }

    /// Reflectance at a hit: a checkered floor, plain walls and ceiling, a bright window.
    pub fn albedo(&self, hit: &Hit) -> DVec3 {
        match hit.label {
            nyu40::FLOOR => {
                let checker = ((hit.point.x * 2.0).floor() + (hit.point.z * 2.0).floor()) as i64;
                if checker.rem_euclid(2) == 0 {
                    DVec3::new(0.55, 0.38, 0.22)
                } else {
                    DVec3::new(0.35, 0.22, 0.12)
                }
            }
            nyu40::CEILING => DVec3::splat(0.85),
            nyu40::WINDOW => DVec3::splat(0.95),
            nyu40::DOOR => DVec3::new(0.45, 0.3, 0.2),
            3 => DVec3::new(0.2, 0.35, 0.5),
            _ => DVec3::new(0.7, 0.68, 0.62),
        }
    }

    /// Unshadowed Lambertian shading from the point light plus ambient, linear.
    pub fn shading(&self, hit: &Hit) -> f64 {
        let to_light = self.light_pos - hit.point;
        let r2 = to_light.length_squared().max(1e-6);
        let cos = hit.normal.dot(to_light / r2.sqrt()).max(0.0);
        self.ambient + self.light_intensity * cos / r2
    }

    /// Renders a full bundle at `width × width/2`: `rgb` with the cabinet, every other signal of
    /// the empty room, `mask` = 255 where the cabinet hides the room.
    pub fn render(&self, width: u32) -> Bundle {
        let eq = Equirect {
            width,
            height: width / 2,
        };
        let trace_all = |clutter| {
            Plane::from_fn(eq.width, eq.height, |x, y| {
                self.trace(eq.dir_from_pixel_f64(x, y), clutter)
            })
        };
        let (empty, full) = (trace_all(false), trace_all(true));
        let colour = |hit: &Hit| srgb8(self.albedo(hit) * self.shading(hit));
        Bundle {
            rgb: Some(full.map(colour)),
            empty: Some(empty.map(colour)),
            depth_m: Some(empty.map(|hit| hit.depth_m as f32)),
            normal: Some(empty.map(|hit| hit.normal.as_vec3())),
            albedo: Some(empty.map(|hit| srgb8(self.albedo(hit)))),
            shading: Some(empty.map(|hit| Vec3::splat(self.shading(hit) as f32))),
            semantic: Some(empty.map(|hit| hit.label)),
            mask: Some(full.map(|hit| if hit.is_clutter { 255 } else { 0 })),
        }
    }
}

/// Writes `room` as a Structured3D `panorama/` folder (`full/`, `empty/`) at `width × width/2`:
/// RGBA colour, uint16 millimetre depth, normals stored as `128·(1 + n)` in `frame` (so that
/// importing with that frame recovers ours), indexed-palette semantics and albedo.
pub fn write_s3d(
    room: &BoxRoom,
    panorama: &std::path::Path,
    width: u32,
    frame: crate::s3d::NormalFrame,
) -> std::io::Result<()> {
    let eq = Equirect {
        width,
        height: width / 2,
    };
    for (folder, clutter) in [("full", true), ("empty", false)] {
        let dir = panorama.join(folder);
        std::fs::create_dir_all(&dir)?;
        let hits = Plane::from_fn(eq.width, eq.height, |x, y| {
            room.trace(eq.dir_from_pixel_f64(x, y), clutter)
        });
        let rgba: Vec<u8> = hits
            .data()
            .iter()
            .flat_map(|hit| {
                let [r, g, b] = srgb8(room.albedo(hit) * room.shading(hit));
                [r, g, b, 255]
            })
            .collect();
        let albedo: Vec<u8> = hits
            .data()
            .iter()
            .flat_map(|hit| srgb8(room.albedo(hit)))
            .collect();
        let depth_mm: Vec<u8> = hits
            .data()
            .iter()
            .flat_map(|hit| ((hit.depth_m * 1000.0).round() as u16).to_be_bytes())
            .collect();
        let normals: Vec<u8> = hits
            .data()
            .iter()
            .flat_map(|hit| {
                let mut stored = [0.0; 3];
                for i in 0..3 {
                    stored[frame.axis[i]] = f64::from(frame.sign[i]) * hit.normal[i];
                }
                stored.map(|c| (128.0 * (1.0 + c)).round().min(255.0) as u8)
            })
            .collect();
        let labels: Vec<u8> = hits.data().iter().map(|hit| hit.label).collect();
        let write = |name: &str, color: png::ColorType, depth: png::BitDepth, data: &[u8]| {
            let file = std::fs::File::create(dir.join(name))?;
            let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), eq.width, eq.height);
            encoder.set_color(color);
            encoder.set_depth(depth);
            if color == png::ColorType::Indexed {
                encoder.set_palette(crate::s3d::NYU40_PALETTE.concat());
            }
            let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
            writer.write_image_data(data).map_err(std::io::Error::other)
        };
        use png::{BitDepth::*, ColorType::*};
        write("rgb_rawlight.png", Rgba, Eight, &rgba)?;
        write("albedo.png", Rgb, Eight, &albedo)?;
        write("depth.png", Grayscale, Sixteen, &depth_mm)?;
        write("normal.png", Rgb, Eight, &normals)?;
        write("semantic.png", Indexed, Eight, &labels)?;
    }
    std::fs::write(panorama.join("camera_xyz.txt"), "1200.0 -800.0 1600.0\n")
}

/// A round room for the ODS tests and their seam measurement (`examples/ods_seams.rs`): a
/// cylinder wall 2.5 m from the vertical axis through the origin, the floor 1.5 m below it and
/// the ceiling 1.2 m above, and a pole 5 cm thick standing `pole_m` along −Z. The distance along
/// `dir` (unit) from `origin` (inside the room) to what it hits, and whether that is the pole.
pub fn round_room_hit(origin: DVec3, dir: DVec3, pole_m: f64) -> (f64, bool) {
    let (ox, oz, dx, dz) = (origin.x, origin.z, dir.x, dir.z);
    let a = dx * dx + dz * dz;
    // The pole: the near root of |(o + t·d) − (0, ·, −pole_m)|² = 5 cm², horizontally.
    let (px, pz) = (ox, oz + pole_m);
    let b = 2.0 * (px * dx + pz * dz);
    let c = px * px + pz * pz - 0.05 * 0.05;
    let disc = b * b - 4.0 * a * c;
    let pole = (a > 0.0 && disc >= 0.0)
        .then(|| (-b - disc.sqrt()) / (2.0 * a))
        .filter(|&t| t > 0.0);
    // The wall: the far root of |o + t·d|² = R², horizontally, with the origin inside.
    let c = ox * ox + oz * oz - 2.5 * 2.5;
    let b = 2.0 * (ox * dx + oz * dz);
    let wall = (a > 0.0).then(|| (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a));
    let flat = if dir.y > 0.0 {
        1.2 / dir.y
    } else if dir.y < 0.0 {
        -1.5 / dir.y
    } else {
        f64::INFINITY
    };
    let t = wall.unwrap_or(f64::INFINITY).min(flat);
    match pole {
        Some(p) if p < t => (p, true),
        _ => (t, false),
    }
}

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

use bevy::math::{Affine3A, Mat2, Vec2, Vec3, Vec4};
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

/// The most cells of the occluder grid along x and along z.
pub const OCCLUDER_GRID: usize = 32;
/// Bytes before the first occluder: the grid's frame, its side, the floor's height and whether
/// the floor's contact is baked, then the cells.
pub const GPU_OCCLUDER_HEADER_BYTES: usize = 32 + 8 * OCCLUDER_GRID * OCCLUDER_GRID;
/// Bytes per occluder: the ellipsoid's world centre and the squared radius of the sphere it acts
/// within, then three rows of the map into its unit-sphere frame.
pub const GPU_OCCLUDER_BYTES: usize = 64;
/// The grid is as fine as it can be while it holds at most this many entries per occluder. A
/// piece's reach (three radii) spans metres, so a coarse cell lists pieces that reach some of
/// it but not the pixel being shaded; with up to 32 × 32 cells instead of 16 × 16 the contact
/// loop reads fewer of those, and a 50-piece frame on llvmpipe took 0.85 times as long (README,
/// "Frame time").
const ENTRIES_PER_OCCLUDER: usize = 64;

/// How much larger than the box's inscribed ellipsoid the contact-shadow ellipsoid is, so that
/// it reaches the box's footprint corners about as far as its sides.
pub const OCCLUDER_INFLATION: f32 = 1.2;

/// Texels along each side of the floor's contact texture ([`Occluders::floor_contact`]), which
/// spans the occluder grid: 2 cm in a grid 10 m across.
pub const FLOOR_CONTACT_TEXELS: usize = 512;

/// The least fraction of the ambient light the occluders leave (the shader's `CONTACT_KEEP`):
/// under a sofa a real room is dim, not black.
const CONTACT_KEEP: f32 = 0.4;

/// The contact-shadow ellipsoids of a frame's furniture boxes, binned into cells of a grid on the
/// floor plane: what the occluder buffer (`shaders/sg_material.wgsl`'s `SgOccluders`) holds.
///
/// ```text
/// struct SgOccluders {                 // offset
///     grid: vec4<f32>,                 //    0: x and z of the grid's corner, cells per metre along x and z
///     side: u32,                       //   16: cells along each axis, 0 (no occluders) to 32
///     floor_y: f32,                    //   20: the floor's height
///     floor_baked: u32, (4 bytes pad)  //   24: 1 when the floor's contact texture holds the contact at floor_y
///     cells: array<vec2<u32>, 1024>,   //   32: the first entry and the entries of cell (i, j) at j·side + i
///     boxes: array<SgOccluder>,        // 8224: each cell's occluders, one cell after another
/// }
/// struct SgOccluder { bound: vec4<f32>, unit_from_world: array<vec4<f32>, 3> }
/// ```
///
/// `bound` is the centre and the squared radius of a sphere holding the ellipsoid scaled by
/// three, past which it has no effect. The grid lies on the floor plane over every such
/// ellipsoid, and each of its cells lists the occluders whose ellipsoid reaches over it (seen
/// from above, `Footprint`), so a pixel reads only the pieces near it (a copy of an occluder
/// per cell it reaches; the grid is coarser where that would take more than 64 copies per
/// occluder); a pixel outside the grid has none.
#[derive(Debug, Clone)]
pub struct Occluders {
    /// Each occluder as the shader reads it: `bound`, then `unit_from_world`'s rows.
    boxes: Vec<[Vec4; 4]>,
    /// The grid's corner (x, z) and cells per metre.
    lo: Vec2,
    per_m: Vec2,
    side: usize,
    /// Each cell's occluders, at j·side + i.
    cells: Vec<Vec<usize>>,
}

impl Occluders {
    /// The occluders of boxes given as the piece's world transform and its box (centre and half
    /// extents) in the piece's frame. A box whose transform cannot be inverted (a zero scale, a
    /// zero extent) is left out.
    pub fn new(boxes: &[(Affine3A, Vec3, Vec3)]) -> Occluders {
        let (boxes, footprints): (Vec<[Vec4; 4]>, Vec<Footprint>) =
            boxes.iter().filter_map(gpu_occluder).unzip();
        if boxes.is_empty() {
            // Cells per metre of zero and no cells: every pixel is outside the grid.
            return Occluders {
                boxes,
                lo: Vec2::ZERO,
                per_m: Vec2::ZERO,
                side: 0,
                cells: Vec::new(),
            };
        }
        let (mut lo, mut hi) = (Vec2::INFINITY, Vec2::NEG_INFINITY);
        for f in &footprints {
            lo = lo.min(f.centre - f.half);
            hi = hi.max(f.centre + f.half);
        }
        let size = (hi - lo).max(Vec2::splat(1e-6));
        // Each cell's occluders, on the finest grid that keeps to the copies allowed.
        let cells_of = |side: usize| -> Vec<Vec<usize>> {
            let cell = size / side as f32;
            let mut cells = vec![Vec::new(); side * side];
            for (k, f) in footprints.iter().enumerate() {
                for (j, i) in (0..side).flat_map(|j| (0..side).map(move |i| (j, i))) {
                    let corner = lo + cell * Vec2::new(i as f32, j as f32);
                    if f.meets(corner, corner + cell) {
                        cells[j * side + i].push(k);
                    }
                }
            }
            cells
        };
        let mut side = OCCLUDER_GRID;
        let mut cells = cells_of(side);
        while side > 1
            && cells.iter().map(Vec::len).sum::<usize>() > ENTRIES_PER_OCCLUDER * boxes.len()
        {
            side /= 2;
            cells = cells_of(side);
        }
        Occluders {
            boxes,
            lo,
            per_m: side as f32 / size,
            side,
            cells,
        }
    }

    /// The occluder buffer, with the floor at `floor_y` when its contact is baked
    /// ([`Occluders::floor_contact`]) for the shader to sample there instead of looping.
    pub fn gpu_bytes(&self, floor_y: Option<f32>) -> Vec<u8> {
        let mut out = vec![0; GPU_OCCLUDER_HEADER_BYTES];
        for (i, v) in [self.lo.x, self.lo.y, self.per_m.x, self.per_m.y]
            .into_iter()
            .enumerate()
        {
            out[4 * i..4 * i + 4].copy_from_slice(&v.to_le_bytes());
        }
        out[16..20].copy_from_slice(&(self.side as u32).to_le_bytes());
        out[20..24].copy_from_slice(&floor_y.unwrap_or(0.0).to_le_bytes());
        out[24..28].copy_from_slice(&u32::from(floor_y.is_some()).to_le_bytes());
        let mut first = 0u32;
        for (c, list) in self.cells.iter().enumerate() {
            let at = 32 + 8 * c;
            out[at..at + 4].copy_from_slice(&first.to_le_bytes());
            out[at + 4..at + 8].copy_from_slice(&(list.len() as u32).to_le_bytes());
            first += list.len() as u32;
            for v in list.iter().flat_map(|&k| self.boxes[k]) {
                push_vec3(&mut out, v.truncate(), v.w);
            }
        }
        if self.boxes.is_empty() {
            // A runtime-sized array needs at least one element bound.
            out.resize(GPU_OCCLUDER_HEADER_BYTES + GPU_OCCLUDER_BYTES, 0);
        }
        out
    }

    /// What the occluders do to the horizontal floor at height `floor_y`, sampled at the centres
    /// of [`FLOOR_CONTACT_TEXELS`]² texels over the grid (row j along z, column i along x): the
    /// shader's `contact` for a floor point, the fraction of the ambient light left and how much
    /// of the lights' shadows to keep. The floor under a piece counts its own piece too (the
    /// shader's loop leaves a piece out inside its own box, for walls a piece was pushed into):
    /// the floor under a sofa or between a table's legs is as dim as the floor just beside it,
    /// and the texture has no step at the box's edge for its filtering to blur. All ones and
    /// zeros when there are no occluders.
    pub fn floor_contact(&self, floor_y: f32) -> Vec<[f32; 2]> {
        let n = FLOOR_CONTACT_TEXELS;
        let mut texels = vec![[1.0, 0.0]; n * n];
        if self.side == 0 {
            return texels;
        }
        let texel = Vec2::splat(self.side as f32) / self.per_m / n as f32;
        // Rows split between the cores: a piece dragged at full quality is baked every frame.
        let threads = std::thread::available_parallelism().map_or(1, |t| t.get().min(8));
        let rows = n.div_ceil(threads);
        std::thread::scope(|scope| {
            for (chunk, part) in texels.chunks_mut(rows * n).enumerate() {
                scope.spawn(move || {
                    for (t, out) in part.iter_mut().enumerate() {
                        let (i, j) = (t % n, chunk * rows + t / n);
                        let at = self.lo + texel * (Vec2::new(i as f32, j as f32) + 0.5);
                        *out = self.contact_on_floor(Vec3::new(at.x, floor_y, at.y));
                    }
                });
            }
        });
        texels
    }

    /// The shader's `contact` at the floor point `x` (normal up), its own pieces included.
    fn contact_on_floor(&self, x: Vec3) -> [f32; 2] {
        let cell = (Vec2::new(x.x, x.z) - self.lo) * self.per_m;
        let side = self.side as f32;
        if !(cell.cmpge(Vec2::ZERO).all() && cell.cmplt(Vec2::splat(side)).all()) {
            return [1.0, 0.0];
        }
        let (mut open, mut near) = (1.0f32, 0.0f32);
        for &k in &self.cells[cell.y as usize * self.side + cell.x as usize] {
            let [bound, rows @ ..] = self.boxes[k];
            let offset = x - bound.truncate();
            if offset.length_squared() >= bound.w {
                continue;
            }
            let p = Vec3::from(rows.map(|r| r.truncate().dot(x) + r.w));
            let d2 = p.length_squared();
            if d2 >= 9.0 {
                continue;
            }
            let cosine = (-offset).normalize_or_zero().y.max(0.0);
            let fade = ((4.0 - d2) / 3.0).clamp(0.0, 1.0);
            open *= 1.0 - (cosine / d2.max(1e-6) * fade * fade).clamp(0.0, 1.0);
            near = near.max((9.0 - d2) / 8.0);
        }
        [open.max(CONTACT_KEEP), near]
    }
}

/// Where an occluder acts, seen from above: its ellipsoid scaled by three (past which the shader
/// skips it) projected onto the floor plane, an ellipse. A cell lists the occluders whose
/// ellipse meets it: for a long, flat or tall piece far fewer cells than the disc of its
/// bounding sphere, whose radius is three times the ellipsoid's longest axis.
struct Footprint {
    centre: Vec2,
    /// Maps a point's offset from `centre` (x, z) into the frame where the ellipse is the unit
    /// disc.
    to_unit: Mat2,
    /// The half extents of the ellipse's bounding box.
    half: Vec2,
}

impl Footprint {
    /// The footprint of the ball of radius 3 mapped by `ellipsoid` (world from unit sphere).
    fn of(ellipsoid: &Affine3A) -> Footprint {
        let m = ellipsoid.matrix3 * 3.0;
        // The rows of x and z of the map: the ellipse is { N u : |u| <= 1 }, whose quadratic
        // form is S = N Nᵀ; with S = L Lᵀ (Cholesky), L⁻¹ maps it onto the unit disc.
        let (rx, rz) = (m.row(0), m.row(2));
        let (a, b, d) = (rx.dot(rx), rx.dot(rz), rz.dot(rz));
        let l11 = a.sqrt().max(1e-12);
        let l21 = b / l11;
        let l22 = (d - l21 * l21).max(0.0).sqrt().max(1e-12);
        let to_unit = Mat2::from_cols(
            Vec2::new(1.0 / l11, -l21 / (l11 * l22)),
            Vec2::new(0.0, 1.0 / l22),
        );
        Footprint {
            centre: Vec2::new(ellipsoid.translation.x, ellipsoid.translation.z),
            to_unit,
            half: Vec2::new(a.sqrt(), d.sqrt()),
        }
    }

    /// Whether the ellipse meets the rectangle from `lo` to `hi`: its centre is inside, or an
    /// edge comes within the unit disc in the ellipse's frame (a linear map keeps segments).
    fn meets(&self, lo: Vec2, hi: Vec2) -> bool {
        if self.centre.cmpge(lo).all() && self.centre.cmple(hi).all() {
            return true;
        }
        let corners = [lo, Vec2::new(hi.x, lo.y), hi, Vec2::new(lo.x, hi.y)]
            .map(|c| self.to_unit * (c - self.centre));
        (0..4).any(|e| {
            let (p, q) = (corners[e], corners[(e + 1) % 4]);
            let along = q - p;
            let t = (-p.dot(along) / along.length_squared().max(1e-30)).clamp(0.0, 1.0);
            (p + along * t).length_squared() <= 1.0
        })
    }
}

/// One box as the shader reads it (`bound`, then `unit_from_world`'s rows) and where it acts
/// seen from above, or `None` for a box whose transform cannot be inverted.
fn gpu_occluder((world, centre, half): &(Affine3A, Vec3, Vec3)) -> Option<([Vec4; 4], Footprint)> {
    // World from the unit sphere: the piece's transform after the box's centre and scale.
    let ellipsoid = *world
        * Affine3A::from_scale_rotation_translation(
            *half * OCCLUDER_INFLATION,
            Default::default(),
            *centre,
        );
    if ellipsoid.matrix3.determinant().abs() < 1e-12 || !ellipsoid.is_finite() {
        return None;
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
    let centre = Vec3::from(ellipsoid.translation);
    Some((
        [
            centre.extend(reach * reach),
            Vec3::from(m.x_axis).extend(unit.translation.x),
            Vec3::from(m.y_axis).extend(unit.translation.y),
            Vec3::from(m.z_axis).extend(unit.translation.z),
        ],
        Footprint::of(&ellipsoid),
    ))
}
#[cfg(test)]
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
        let bytes =
            Occluders::new(&[(world, centre, half), (world, centre, Vec3::ZERO)]).gpu_bytes(None);
        let grid = Grid::read(&bytes);
        assert!(
            grid.entries.iter().all(|e| *e == grid.entries[0]),
            "the flat box is left out"
        );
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
        let empty = Occluders::new(&[]).gpu_bytes(None);
        assert_eq!(empty.len(), GPU_OCCLUDER_HEADER_BYTES + GPU_OCCLUDER_BYTES);
        assert!(Grid::read(&empty).occluders_at(Vec3::ZERO).is_empty());
    }

    /// The occluder buffer read back as the shader reads it.
    struct Grid {
        frame: [f32; 4],
        side: usize,
        cells: Vec<(usize, usize)>,
        /// Each entry's `bound`.
        entries: Vec<[f32; 4]>,
    }

    impl Grid {
        fn read(bytes: &[u8]) -> Grid {
            let u32_at =
                |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as usize;
            let cells = (0..OCCLUDER_GRID * OCCLUDER_GRID)
                .map(|c| (u32_at(32 + 8 * c), u32_at(36 + 8 * c)))
                .collect();
            let entries = bytes[GPU_OCCLUDER_HEADER_BYTES..]
                .chunks(GPU_OCCLUDER_BYTES)
                .map(|e| std::array::from_fn(|i| f32_at(e, 4 * i)))
                .collect();
            Grid {
                frame: std::array::from_fn(|i| f32_at(bytes, 4 * i)),
                side: u32_at(16),
                cells,
                entries,
            }
        }

        /// The bounds the shader loops over at `x` (`contact`'s cell lookup).
        fn occluders_at(&self, x: Vec3) -> &[[f32; 4]] {
            let c = [
                (x.x - self.frame[0]) * self.frame[2],
                (x.z - self.frame[1]) * self.frame[3],
            ];
            let side = self.side as f32;
            if !c.iter().all(|c| (0.0..side).contains(c)) {
                return &[];
            }
            let (first, count) = self.cells[c[1] as usize * self.side + c[0] as usize];
            &self.entries[first..first + count]
        }
    }

    fn boxes_around(centres: &[Vec3]) -> Vec<(Affine3A, Vec3, Vec3)> {
        centres
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                let turn = bevy::math::Quat::from_rotation_y(0.4 * i as f32);
                let half = Vec3::new(0.2 + 0.1 * (i % 3) as f32, 0.4, 0.3);
                (
                    Affine3A::from_rotation_translation(turn, c),
                    Vec3::Y * 0.4,
                    half,
                )
            })
            .collect()
    }

    #[test]
    fn every_point_reads_every_occluder_that_reaches_it() {
        let mut centres: Vec<Vec3> = (0..50)
            .map(|i| {
                Vec3::new(
                    -1.7 + (i % 10) as f32 * 0.7,
                    -1.6,
                    -0.9 + (i / 10) as f32 * 0.55,
                )
            })
            .collect();
        centres.push(Vec3::new(6.0, 0.0, -4.0));
        let boxes = boxes_around(&centres);
        let grid = Grid::read(&Occluders::new(&boxes).gpu_bytes(None));
        assert!(grid.side > 1, "50 pieces over a room get a grid");
        let occluders: Vec<[Vec4; 4]> = boxes
            .iter()
            .filter_map(gpu_occluder)
            .map(|(o, _)| o)
            .collect();
        let every: Vec<[f32; 4]> = occluders.iter().map(|o| o[0].into()).collect();
        assert!(grid.entries.len() <= ENTRIES_PER_OCCLUDER * every.len());
        let mut read = 0;
        for (i, j, k) in
            (0..60).flat_map(|i| (0..60).flat_map(move |j| (0..3).map(move |k| (i, j, k))))
        {
            let x = Vec3::new(
                -6.0 + 0.23 * i as f32,
                -1.6 + 1.3 * k as f32,
                -8.0 + 0.21 * j as f32,
            );
            let here = grid.occluders_at(x);
            read += here.len();
            for (o, b) in occluders.iter().zip(&every) {
                // Where the shader's loop does anything: inside the ellipsoid scaled by three.
                let unit = Vec3::new(
                    o[1].truncate().dot(x) + o[1].w,
                    o[2].truncate().dot(x) + o[2].w,
                    o[3].truncate().dot(x) + o[3].w,
                );
                let reaches = unit.length_squared() < 9.0;
                assert!(
                    !reaches || here.contains(b),
                    "{x} misses the occluder at {b:?}"
                );
            }
        }
        assert!(
            read < 60 * 60 * 3 * every.len() / 4,
            "a point reads few of the pieces: {read}"
        );
    }

    #[test]
    fn pieces_stacked_in_one_place_keep_the_buffer_small() {
        let boxes = boxes_around(&[Vec3::ZERO; 50]);
        let bytes = Occluders::new(&boxes).gpu_bytes(None);
        let grid = Grid::read(&bytes);
        assert!(
            grid.entries.len() <= ENTRIES_PER_OCCLUDER * 50,
            "{}",
            grid.entries.len()
        );
        assert_eq!(grid.occluders_at(Vec3::ZERO).len(), 50);
    }

    #[test]
    fn the_floor_texture_holds_the_contact_at_each_texel_centre() {
        let floor = -1.6;
        let centres: Vec<Vec3> = (0..12)
            .map(|i| {
                Vec3::new(
                    -1.5 + (i % 4) as f32 * 1.1,
                    floor,
                    -1.0 + (i / 4) as f32 * 0.9,
                )
            })
            .collect();
        let boxes = boxes_around(&centres);
        let occluders = Occluders::new(&boxes);
        let bytes = occluders.gpu_bytes(Some(floor));
        assert_eq!(f32_at(&bytes, 20), floor);
        assert_eq!(bytes[24..28], 1u32.to_le_bytes());
        let texels = occluders.floor_contact(floor);
        let n = FLOOR_CONTACT_TEXELS;
        assert_eq!(texels.len(), n * n);
        // Against every occluder, without the grid's cells or the bounding spheres.
        let every: Vec<[Vec4; 4]> = boxes
            .iter()
            .filter_map(gpu_occluder)
            .map(|(o, _)| o)
            .collect();
        let size = Vec2::splat(occluders.side as f32) / occluders.per_m;
        let (mut dim, mut near, mut worst) = (0, 0, 0.0f32);
        for (t, got) in texels.iter().enumerate().step_by(7) {
            let at =
                occluders.lo + size * (Vec2::new((t % n) as f32, (t / n) as f32) + 0.5) / n as f32;
            let x = Vec3::new(at.x, floor, at.y);
            let (mut open, mut reach) = (1.0f32, 0.0f32);
            for o in &every {
                let d2 = Vec3::new(
                    o[1].truncate().dot(x) + o[1].w,
                    o[2].truncate().dot(x) + o[2].w,
                    o[3].truncate().dot(x) + o[3].w,
                )
                .length_squared();
                if d2 < 9.0 {
                    let up = (o[0].truncate() - x).normalize_or_zero().y.max(0.0);
                    let fade = ((4.0 - d2) / 3.0).clamp(0.0, 1.0);
                    open *= 1.0 - (up / d2 * fade * fade).min(1.0);
                    reach = reach.max((9.0 - d2) / 8.0);
                }
            }
            worst = worst.max(
                (got[0] - open.max(CONTACT_KEEP))
                    .abs()
                    .max((got[1] - reach).abs()),
            );
            dim += usize::from(open < 0.9);
            near += usize::from(reach > 0.0);
        }
        assert!(worst < 1e-5, "{worst}");
        assert!(
            dim > 1000 && near > 2 * dim,
            "{dim} darkened, {near} near a piece"
        );
        // Nothing to bake: the floor is as it is.
        let none = Occluders::new(&[]);
        assert!(none.floor_contact(floor).iter().all(|t| *t == [1.0, 0.0]));
        assert_eq!(none.gpu_bytes(None)[24..28], [0; 4]);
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

//! The vertex lattice: every pixel centre as a point on its ray, and the two measurements the
//! mesher makes with it.
//!
//! Lattice vertex `(x, y)`, `x ∈ 0..=W`, `y ∈ 0..H`, is pixel `(x mod W, y)` pushed out along its
//! ray to its depth; column `W` repeats column 0 (same point, `u = (W + ½)/W`). Lattice row `H`
//! (the bottom edge of the last row of cells) is an alias of row `H − 1`: the cells of the last
//! row have zero height, so the quadtree tiles `W × H` cells, a grid that every power of two
//! dividing `H` tiles exactly (see the parent module for why).
//!
//! The two measurements:
//!
//! * [`Tri::hit`] and [`Tri::error`]: where a pixel's ray meets a triangle's plane, how far that
//!   is from the pixel's depth (against the tolerance `max(abs, rel · depth)`) and how far the
//!   barycentric interpolation of the triangle's lattice coordinates lands from the pixel's own
//!   (the texture the GPU would show there). Barycentrics come from signed volumes,
//!   `λᵢ = d·(pⱼ × pₖ) / d·n`, so one pixel costs four dot products and a division.
//! * [`edge_is_surface`]: whether the edge between two vertices lies on one surface or
//!   jumps across a depth discontinuity.

use std::f64::consts::{PI, TAU};

use glam::{DVec2, DVec3};
use pano::Plane;
use pano::bundle::depth_is_known;

/// How much longer than the pixel footprint an edge between neighbouring vertices may be before
/// it counts as a jump: `1 / cos 84°` ≈ 9.57. An edge between rays `α` apart on a surface tilted
/// `β` from facing the camera is about `depth · α / cos β` long, so this keeps every surface seen
/// less obliquely than 84° (a floor 14 m away from a camera 1.5 m above it, a wall seen along
/// its length from 0.5 m at 5 m) and drops a step of more than about ten pixel footprints (a
/// door frame 0.3 m in front of the wall behind it at 3 m: 30 cm against a 1.8 cm footprint).
pub(super) const MAX_EDGE_STRETCH: f64 = 9.566_772_233_505_37;

/// The lattice of one depth plane: sizes, depth and the per-row and per-column trigonometry of
/// the equirectangular mapping (`pano::equirect`), so a ray costs three multiplications.
#[derive(Debug)]
pub(super) struct Lattice<'a> {
    pub width: u32,
    pub height: u32,
    depth_m: &'a [f32],
    sin_lon: Vec<f64>,
    cos_lon: Vec<f64>,
    sin_lat: Vec<f64>,
    cos_lat: Vec<f64>,
    /// Per row `y`: the chord between the rays of `(x, y)` and `(x + 1, y)`, of `(x, y)` and
    /// `(x, y + 1)`, and of `(x, y)` and `(x ± 1, y + 1)` (the same for every `x`: turning about
    /// the vertical axis keeps distances).
    chords: Vec<[f64; 3]>,
}

impl<'a> Lattice<'a> {
    pub fn new(depth_m: &'a Plane<f32>) -> Self {
        let (width, height) = depth_m.size();
        let (w, h) = (f64::from(width), f64::from(height));
        let (sin_lon, cos_lon) = (0..width)
            .map(|x| (TAU * ((f64::from(x) + 0.5) / w - 0.5)).sin_cos())
            .unzip();
        let (sin_lat, cos_lat) = (0..height)
            .map(|y| (PI * (0.5 - (f64::from(y) + 0.5) / h)).sin_cos())
            .unzip();
        let mut lattice = Lattice {
            width,
            height,
            depth_m: depth_m.data(),
            sin_lon,
            cos_lon,
            sin_lat,
            cos_lat,
            chords: Vec::new(),
        };
        lattice.chords = (0..height)
            .map(|y| {
                let below = lattice.row(y + 1);
                let d = lattice.dir(0, y);
                [
                    (lattice.dir(1, y) - d).length(),
                    (lattice.dir(0, below) - d).length(),
                    (lattice.dir(1, below) - d).length(),
                ]
            })
            .collect();
        lattice
    }

    /// The depths of pixel row `y`.
    #[inline]
    pub fn depth_row(&self, y: u32) -> &[f32] {
        let w = self.width as usize;
        &self.depth_m[y as usize * w..(y as usize + 1) * w]
    }

    /// [`Lattice::chords`] of row `y`: right, down, diagonal.
    #[inline]
    pub fn chords(&self, y: u32) -> [f64; 3] {
        self.chords[self.row(y) as usize]
    }

    /// Whether the edge between known lattice vertices `a` and `b`, whose rays are `chord` apart,
    /// lies on a surface ([`edge_is_surface`]).
    #[inline]
    pub fn edge_with_chord(&self, a: (u32, u32), b: (u32, u32), chord: f64) -> bool {
        let (ta, tb) = (
            f64::from(self.depth_m(a.0, a.1)),
            f64::from(self.depth_m(b.0, b.1)),
        );
        let reach = MAX_EDGE_STRETCH * ta.min(tb) * chord;
        self.point(a.0, a.1).distance_squared(self.point(b.0, b.1)) <= reach * reach
    }

    /// The pixel column of lattice column `x ∈ 0..=W`.
    #[inline]
    pub fn column(&self, x: u32) -> u32 {
        if x >= self.width { x - self.width } else { x }
    }

    /// The pixel row of lattice row `y ∈ 0..=H` (row `H` aliases `H − 1`).
    #[inline]
    pub fn row(&self, y: u32) -> u32 {
        y.min(self.height - 1)
    }

    #[inline]
    fn index(&self, x: u32, y: u32) -> usize {
        self.row(y) as usize * self.width as usize + self.column(x) as usize
    }

    /// The unit ray of lattice vertex `(x, y)`.
    #[inline]
    pub fn dir(&self, x: u32, y: u32) -> DVec3 {
        let (c, r) = (self.column(x) as usize, self.row(y) as usize);
        let cos_lat = self.cos_lat[r];
        DVec3::new(
            self.sin_lon[c] * cos_lat,
            self.sin_lat[r],
            -self.cos_lon[c] * cos_lat,
        )
    }

    /// Calls `each(x, dir, depth_m)` for lattice vertices `x0..=x1` (`x1 ≤ W`) of row `y`, the
    /// error measurement's inner loop.
    #[inline]
    pub fn for_each_in_row(&self, y: u32, x0: u32, x1: u32, mut each: impl FnMut(u32, DVec3, f64)) {
        let r = self.row(y) as usize;
        let (sin_lat, cos_lat) = (self.sin_lat[r], self.cos_lat[r]);
        let w = self.width as usize;
        let depth = &self.depth_m[r * w..(r + 1) * w];
        let (start, end) = (x0 as usize, (x1 as usize + 1).min(w));
        if start < end {
            let columns = self.sin_lon[start..end]
                .iter()
                .zip(&self.cos_lon[start..end])
                .zip(&depth[start..end]);
            for (k, ((&sin_lon, &cos_lon), &d)) in columns.enumerate() {
                let dir = DVec3::new(sin_lon * cos_lat, sin_lat, -cos_lon * cos_lat);
                each(x0 + k as u32, dir, f64::from(d));
            }
        }
        if x1 as usize >= w {
            let dir = DVec3::new(
                self.sin_lon[0] * cos_lat,
                sin_lat,
                -self.cos_lon[0] * cos_lat,
            );
            each(self.width, dir, f64::from(depth[0]));
        }
    }

    /// cos(latitude) of lattice row `y`: how much narrower than at the equator a pixel of that
    /// row is on the sphere.
    #[inline]
    pub fn cos_lat(&self, y: u32) -> f64 {
        self.cos_lat[self.row(y) as usize]
    }

    #[inline]
    pub fn depth_m(&self, x: u32, y: u32) -> f32 {
        self.depth_m[self.index(x, y)]
    }

    #[inline]
    pub fn known(&self, x: u32, y: u32) -> bool {
        depth_is_known(self.depth_m(x, y))
    }

    /// The world point of lattice vertex `(x, y)` (meaningless where depth is unknown).
    #[inline]
    pub fn point(&self, x: u32, y: u32) -> DVec3 {
        self.dir(x, y) * f64::from(self.depth_m(x, y))
    }
}

/// Whether the edge between the points at depths `ta`, `tb` along unit rays `da`, `db` lies on
/// one surface: no longer than [`MAX_EDGE_STRETCH`] times the nearer end's depth times the angle
/// between the rays (their chord, which equals the angle to 1e-5 at pixel separations). A
/// zero-length edge (the aliased last row) passes.
#[inline]
pub(super) fn edge_is_surface(da: DVec3, ta: f64, db: DVec3, tb: f64) -> bool {
    let length = (da * ta - db * tb).length();
    length <= MAX_EDGE_STRETCH * ta.min(tb) * (da - db).length()
}

/// The error budget of a simplified surface, already scaled by the tolerance factor the triangle
/// budget chose.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tolerance {
    pub abs_m: f64,
    pub rel: f64,
    pub uv_px: f64,
}

impl Tolerance {
    /// The depth error allowed at `depth_m`.
    #[inline]
    pub fn depth_m(&self, depth_m: f64) -> f64 {
        self.abs_m.max(self.rel * depth_m)
    }
}

/// A triangle prepared for ray queries: the signed-volume form of its plane and the lattice
/// coordinates (pixel units, the texture coordinates times the image size less ½) of its
/// corners.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tri {
    /// `cross[i] = p[i+1] × p[i+2]`.
    cross: [DVec3; 3],
    /// `(p1 − p0) × (p2 − p0)`, the sum of `cross`.
    normal: DVec3,
    /// `det(p0, p1, p2) = p0 · cross[0]`.
    volume: f64,
    pixel: [DVec2; 3],
}

/// How far a pixel is from a triangle, as fractions of the tolerance: depth error over the depth
/// tolerance, and the squared texture error over the squared texture tolerance. Infinite when the
/// ray misses the plane (parallel, or behind the camera).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Error {
    pub depth: f64,
    pub uv_sq: f64,
}

impl Error {
    pub const MISS: Error = Error {
        depth: f64::INFINITY,
        uv_sq: f64::INFINITY,
    };

    #[inline]
    pub fn max(self, other: Error) -> Error {
        Error {
            depth: self.depth.max(other.depth),
            uv_sq: self.uv_sq.max(other.uv_sq),
        }
    }

    /// The larger of the two fractions: at most 1 when both bounds hold.
    #[inline]
    pub fn ratio(self) -> f64 {
        self.depth.max(self.uv_sq.sqrt())
    }
}

impl Tri {
    pub fn new(p: [DVec3; 3], pixel: [DVec2; 3]) -> Tri {
        let cross = [p[1].cross(p[2]), p[2].cross(p[0]), p[0].cross(p[1])];
        Tri {
            cross,
            normal: cross[0] + cross[1] + cross[2],
            volume: p[0].dot(cross[0]),
            pixel,
        }
    }

    /// The distance along the unit ray `dir` to the triangle's plane, NaN or negative when the
    /// ray is parallel to it or meets it behind the camera.
    #[inline]
    pub fn distance(&self, dir: DVec3) -> f64 {
        self.volume / dir.dot(self.normal)
    }

    /// Where the unit ray `dir` meets the triangle's plane: the distance along the ray and the
    /// barycentric interpolation of the corners' lattice coordinates. `None` when the ray is
    /// parallel to the plane or meets it behind the camera.
    #[inline]
    pub fn hit(&self, dir: DVec3) -> Option<(f64, DVec2)> {
        let inv = 1.0 / dir.dot(self.normal);
        let distance = self.volume * inv;
        if !(distance > 0.0 && distance.is_finite()) {
            return None;
        }
        let pixel = self.pixel[0] * (dir.dot(self.cross[0]) * inv)
            + self.pixel[1] * (dir.dot(self.cross[1]) * inv)
            + self.pixel[2] * (dir.dot(self.cross[2]) * inv);
        Some((distance, pixel))
    }

    /// The error of the pixel at lattice coordinates `pixel`, seen along `dir` at `depth_m`, in
    /// a row whose pixels are `cos_lat` as wide as at the equator: texture errors along u count
    /// by the angle they span, so a texel's worth of slip beside the pole, where texels crowd,
    /// weighs what it shows.
    #[inline]
    pub fn error(
        &self,
        dir: DVec3,
        depth_m: f64,
        pixel: DVec2,
        cos_lat: f64,
        tolerance: &Tolerance,
    ) -> Error {
        match self.hit(dir) {
            Some((distance, at)) => {
                let slip = at - pixel;
                let (du, dv) = (slip.x * cos_lat, slip.y);
                Error {
                    depth: (distance - depth_m).abs() / tolerance.depth_m(depth_m),
                    uv_sq: (du * du + dv * dv) / (tolerance.uv_px * tolerance.uv_px),
                }
            }
            None => Error::MISS,
        }
    }
}

//! The primitives furniture is built from, and their ray intersections.
//!
//! Rooms are Manhattan, so almost everything is an axis-aligned box; plants, pots, lamp poles
//! and shades add spheres and vertical cylinders. Every intersection returns the distance along
//! the ray and the *outward* normal at the hit; the caller flips it to face the ray. A ray that
//! starts inside a solid does not hit it: rays leave surfaces from a point nudged outward along
//! the normal, and the camera is kept out of every solid by construction.

use glam::{Vec3, Vec3A};
use serde::{Deserialize, Serialize};

/// A ray with its direction's reciprocal (for slab tests). `dir` is unit length.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: Vec3A,
    pub dir: Vec3A,
    pub inv_dir: Vec3A,
}

impl Ray {
    pub fn new(origin: Vec3A, dir: Vec3A) -> Self {
        Ray {
            origin,
            dir,
            inv_dir: dir.recip(),
        }
    }

    pub fn at(&self, t: f32) -> Vec3A {
        self.origin + self.dir * t
    }
}

/// An axis-aligned box, `min ≤ max` componentwise.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub fn new(min: Vec3, max: Vec3) -> Self {
        Aabb {
            min: min.min(max),
            max: min.max(max),
        }
    }

    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// Whether the boxes overlap by more than `margin` (touching faces do not overlap).
    pub fn overlaps(&self, other: &Aabb, margin: f32) -> bool {
        (self.min.cmplt(other.max + margin) & other.min.cmplt(self.max + margin)).all()
    }

    /// Whether the ray enters the box before `t_max` (slab test).
    pub fn hit_by(&self, ray: &Ray, t_max: f32) -> bool {
        let t0 = (Vec3A::from(self.min) - ray.origin) * ray.inv_dir;
        let t1 = (Vec3A::from(self.max) - ray.origin) * ray.inv_dir;
        let near = t0.min(t1).max_element();
        let far = t0.max(t1).min_element();
        near <= far && far >= 0.0 && near < t_max
    }
}

/// A solid primitive.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    Cuboid(Aabb),
    Sphere {
        centre: Vec3,
        radius: f32,
    },
    /// A vertical (axis +Y) closed cylinder.
    Cylinder {
        centre_x: f32,
        centre_z: f32,
        radius: f32,
        bottom_y: f32,
        top_y: f32,
    },
}

impl Shape {
    pub fn bounds(&self) -> Aabb {
        match *self {
            Shape::Cuboid(b) => b,
            Shape::Sphere { centre, radius } => Aabb::new(centre - radius, centre + radius),
            Shape::Cylinder {
                centre_x,
                centre_z,
                radius,
                bottom_y,
                top_y,
            } => Aabb::new(
                Vec3::new(centre_x - radius, bottom_y, centre_z - radius),
                Vec3::new(centre_x + radius, top_y, centre_z + radius),
            ),
        }
    }

    /// The first hit with `0 < t < t_max`: distance and outward unit normal.
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<(f32, Vec3A)> {
        match *self {
            Shape::Cuboid(b) => {
                let t0 = (Vec3A::from(b.min) - ray.origin) * ray.inv_dir;
                let t1 = (Vec3A::from(b.max) - ray.origin) * ray.inv_dir;
                let tn = t0.min(t1);
                let near = tn.max_element();
                let far = t0.max(t1).min_element();
                if near > far || near <= 0.0 || near >= t_max {
                    return None;
                }
                let normal = if near == tn.x {
                    Vec3A::new(-ray.dir.x.signum(), 0.0, 0.0)
                } else if near == tn.y {
                    Vec3A::new(0.0, -ray.dir.y.signum(), 0.0)
                } else {
                    Vec3A::new(0.0, 0.0, -ray.dir.z.signum())
                };
                Some((near, normal))
            }
            Shape::Sphere { centre, radius } => {
                let oc = ray.origin - Vec3A::from(centre);
                let b = oc.dot(ray.dir);
                let c = oc.length_squared() - radius * radius;
                let disc = b * b - c;
                if c <= 0.0 || disc < 0.0 {
                    return None;
                }
                let t = -b - disc.sqrt();
                // Normalised rather than divided by the radius: f32 error in t would leave it ~1e-5
                // off unit length.
                (t > 0.0 && t < t_max)
                    .then(|| (t, (ray.at(t) - Vec3A::from(centre)).normalize_or_zero()))
            }
            Shape::Cylinder {
                centre_x,
                centre_z,
                radius,
                bottom_y,
                top_y,
            } => {
                let (ox, oz) = (ray.origin.x - centre_x, ray.origin.z - centre_z);
                let (dx, dz) = (ray.dir.x, ray.dir.z);
                let mut best: Option<(f32, Vec3A)> = None;
                let a = dx * dx + dz * dz;
                let c = ox * ox + oz * oz - radius * radius;
                if a > 1e-12 && c > 0.0 {
                    let b = ox * dx + oz * dz;
                    let disc = b * b - a * c;
                    if disc >= 0.0 {
                        let t = (-b - disc.sqrt()) / a;
                        let y = ray.origin.y + t * ray.dir.y;
                        if t > 0.0 && t < t_max && (bottom_y..=top_y).contains(&y) {
                            let n = Vec3A::new(ox + t * dx, 0.0, oz + t * dz).normalize_or_zero();
                            best = Some((t, n));
                        }
                    }
                }
                // Caps: the top seen from above, the bottom from below.
                for (cap_y, facing) in [(top_y, 1.0f32), (bottom_y, -1.0)] {
                    if ray.dir.y * facing >= 0.0 || (ray.origin.y - cap_y) * facing <= 0.0 {
                        continue;
                    }
                    let t = (cap_y - ray.origin.y) * ray.inv_dir.y;
                    let (px, pz) = (ox + t * dx, oz + t * dz);
                    if t > 0.0
                        && t < best.map_or(t_max, |b| b.0)
                        && px * px + pz * pz <= radius * radius
                    {
                        best = Some((t, Vec3A::new(0.0, facing, 0.0)));
                    }
                }
                best
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
        Ray::new(Vec3A::from(o), Vec3A::from(d).normalize_or_zero())
    }

    #[test]
    fn cuboid_hits_near_face_with_outward_normal() {
        let b = Shape::Cuboid(Aabb::new(
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(2.0, 1.0, 1.0),
        ));
        let (t, n) = b
            .intersect(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), 10.0)
            .unwrap();
        assert!((t - 1.0).abs() < 1e-6);
        assert_eq!(n, Vec3A::new(-1.0, 0.0, 0.0));
        assert!(
            b.intersect(&ray([0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]), 10.0)
                .is_none()
        );
        assert!(
            b.intersect(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), 0.5)
                .is_none()
        );
        // From inside: no hit.
        assert!(
            b.intersect(&ray([1.5, 0.0, 0.0], [1.0, 0.0, 0.0]), 10.0)
                .is_none()
        );
    }

    #[test]
    fn sphere_and_cylinder_distances() {
        let s = Shape::Sphere {
            centre: Vec3::new(0.0, 0.0, -5.0),
            radius: 1.0,
        };
        let (t, n) = s
            .intersect(&ray([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]), 10.0)
            .unwrap();
        assert!((t - 4.0).abs() < 1e-5 && (n - Vec3A::Z).length() < 1e-5);
        let c = Shape::Cylinder {
            centre_x: 3.0,
            centre_z: 0.0,
            radius: 0.5,
            bottom_y: -1.0,
            top_y: 1.0,
        };
        let (t, n) = c
            .intersect(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), 10.0)
            .unwrap();
        assert!((t - 2.5).abs() < 1e-5 && (n + Vec3A::X).length() < 1e-5);
        // Straight down onto the top cap.
        let (t, n) = c
            .intersect(&ray([3.1, 3.0, 0.0], [0.0, -1.0, 0.0]), 10.0)
            .unwrap();
        assert!((t - 2.0).abs() < 1e-5 && n == Vec3A::Y);
        // Over the top.
        assert!(
            c.intersect(&ray([0.0, 1.5, 0.0], [1.0, 0.0, 0.0]), 10.0)
                .is_none()
        );
    }

    #[test]
    fn overlap_margin() {
        let a = Aabb::new(Vec3::ZERO, Vec3::ONE);
        let b = Aabb::new(Vec3::new(1.0, 0.0, 0.0), Vec3::new(2.0, 1.0, 1.0));
        assert!(!a.overlaps(&b, 0.0));
        assert!(a.overlaps(&b, 0.01));
    }
}

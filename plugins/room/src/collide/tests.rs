//! Pairwise queries through [`Collider`]: boxes and hulls mixed.

use super::*;
use glam::Quat;
use proptest::prelude::*;

fn cube_hull() -> ConvexHull {
    let pts: Vec<Vec3> = (0..8)
        .map(|k| {
            Vec3::new(
                if k & 1 != 0 { 1.0 } else { -1.0 },
                if k & 2 != 0 { 1.0 } else { -1.0 },
                if k & 4 != 0 { 1.0 } else { -1.0 },
            )
        })
        .collect();
    ConvexHull::from_points(&pts).unwrap()
}

/// Two-sided overlap of the projections of `a` and `b` on unit `u`.
fn overlap_along(a: &Collider, b: &Collider, u: Vec3) -> f32 {
    let (a_lo, a_hi) = (-a.support(-u).dot(-u), a.support(u).dot(u));
    let (b_lo, b_hi) = (-b.support(-u).dot(-u), b.support(u).dot(u));
    (a_hi - b_lo).min(b_hi - a_lo)
}

fn random_hull(points: &[[f32; 3]], centre: Vec3, yaw: f32) -> Collider {
    let pts: Vec<Vec3> = points.iter().map(|p| Vec3::from_array(*p)).collect();
    let local = ConvexHull::from_points(&pts).unwrap();
    Collider::Hull(PosedHull::new(&local, centre, Quat::from_rotation_y(yaw), Vec3::ONE).unwrap())
}

#[test]
fn hull_and_box_of_the_same_cube_answer_alike_in_every_pairing() {
    let local = cube_hull();
    let scale = Vec3::new(0.4, 0.5, 0.3);
    let make = |t: Vec3, r: Quat| {
        (
            Collider::Box(Obb::new(t, r, scale).unwrap()),
            Collider::Hull(PosedHull::new(&local, t, r, scale).unwrap()),
        )
    };
    let (box_a, hull_a) = make(Vec3::ZERO, Quat::from_rotation_y(0.2));
    for (t, r) in [
        (Vec3::new(0.5, 0.1, 0.2), Quat::from_rotation_x(0.5)),
        (
            Vec3::new(0.1, 0.8, -0.1),
            Quat::from_rotation_z(0.9) * Quat::from_rotation_y(0.4),
        ),
        (
            Vec3::new(0.6, 0.6, 0.5),
            Quat::from_rotation_x(0.8) * Quat::from_rotation_z(0.8),
        ),
    ] {
        let (box_b, hull_b) = make(t, r);
        let exact = box_a.penetration(&box_b).unwrap();
        for (a, b) in [(&box_a, &hull_b), (&hull_a, &box_b), (&hull_a, &hull_b)] {
            let p = a.penetration(b).unwrap();
            assert!(
                (p.depth_m - exact.depth_m).abs() < 1e-5,
                "{p:?} vs {exact:?}"
            );
            assert!(
                p.normal.abs_diff_eq(exact.normal, 1e-4),
                "{p:?} vs {exact:?}"
            );
            let dir = Vec3::new(0.3, 0.4, -0.2);
            let t_exact = box_a.penetration_along(&box_b, dir).unwrap();
            let t = a.penetration_along(b, dir).unwrap();
            assert!((t - t_exact).abs() < 1e-4, "{t} vs {t_exact}");
        }
    }
    let (far_box, far_hull) = make(Vec3::new(2.0, 0.0, 0.0), Quat::IDENTITY);
    assert_eq!(hull_a.penetration(&far_hull), None);
    assert_eq!(box_a.penetration(&far_hull), None);
    assert_eq!(hull_a.penetration(&far_box), None);
    assert_eq!(hull_a.penetration_along(&hull_a, Vec3::ZERO), None);
}

#[test]
fn non_finite_colliders_give_none_and_fail_validation() {
    let good = Collider::Box(Obb::new(Vec3::ZERO, Quat::IDENTITY, Vec3::ONE).unwrap());
    let mut hull = PosedHull::new(&cube_hull(), Vec3::ZERO, Quat::IDENTITY, Vec3::ONE).unwrap();
    hull.translate(Vec3::new(f32::NAN, 0.0, 0.0));
    let bad = Collider::Hull(hull);
    assert_eq!(good.penetration(&bad), None);
    assert_eq!(bad.penetration(&good), None);
    assert_eq!(bad.penetration(&bad), None);
    assert_eq!(good.penetration_along(&bad, Vec3::X), None);
    assert!(matches!(
        bad.validate(),
        Err(CollideError::NonFinite { .. })
    ));
    assert!(good.validate().is_ok());
}

#[test]
fn footprint_of_a_turned_box_is_its_rotated_rectangle() {
    let b = Collider::Box(
        Obb::new(
            Vec3::new(1.0, 0.5, 2.0),
            Quat::from_rotation_y(std::f32::consts::FRAC_PI_4),
            Vec3::new(0.5, 0.5, 0.5),
        )
        .unwrap(),
    );
    let fp = b.footprint();
    assert_eq!(fp.points().len(), 4);
    let r = 0.5 * 2f32.sqrt();
    for p in fp.points() {
        assert!(
            ((p.x - 1.0).abs() + (p.y - 2.0).abs() - r).abs() < 1e-5,
            "{p}"
        );
    }
}

proptest! {
    #[test]
    fn hull_mtv_separates_and_is_at_most_the_overlap_in_any_direction(
        pa in prop::collection::vec(prop::array::uniform3(-0.5f32..0.5), 8..40),
        pb in prop::collection::vec(prop::array::uniform3(-0.5f32..0.5), 8..40),
        offset in prop::array::uniform3(-0.6f32..0.6),
        yaw in 0.0f32..6.3,
        dirs in prop::collection::vec(prop::array::uniform3(-1.0f32..1.0), 16),
    ) {
        let a = random_hull(&pa, Vec3::ZERO, 0.0);
        let b = random_hull(&pb, Vec3::from_array(offset), yaw);
        let Some(p) = a.penetration(&b) else {
            // Separated: some direction must show it (a face normal or edge cross; sampled
            // directions are not enough, so check the reverse query agrees instead).
            prop_assert!(b.penetration(&a).is_none());
            return Ok(());
        };
        let moved = a.translated(p.translation());
        prop_assert!(moved.penetration(&b).is_none_or(|q| q.depth_m < 1e-4),
            "{:?} after {p:?}", moved.penetration(&b));
        // The penetration depth is the least overlap over all directions.
        for d in &dirs {
            if let Some(u) = Vec3::from_array(*d).try_normalize() {
                prop_assert!(p.depth_m <= overlap_along(&a, &b, u) + 1e-5);
            }
        }
        prop_assert!((overlap_along(&a, &b, p.normal) - p.depth_m).abs() < 1e-4);
        let q = b.penetration(&a).unwrap();
        prop_assert!((q.depth_m - p.depth_m).abs() < 1e-4, "{p:?} vs {q:?}");
    }
}

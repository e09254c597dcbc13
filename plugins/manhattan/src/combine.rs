//! The network's empty-room depth and the geometric layout's planes, combined: where they agree,
//! the planes (exact, flat, sharp at the corners) replace the network's depth and normals; where
//! they disagree, the network's stay, and the disagreement is measured for the report. A network
//! trained on synthetic rooms and a layout from lines fail in different places, so agreement is
//! the evidence that both are right.

use glam::Vec3;
use pano::Plane;
use pano::bundle::depth_is_known;
use room::planar::PlanarSignals;
use serde::Serialize;

/// The planes are taken where the network's depth is within this share of theirs.
pub const AGREE_SHARE: f32 = 0.1;

/// How the network and the planes compare, over the pixels where both know the depth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Agreement {
    /// Pixels where both know the depth.
    pub compared: usize,
    /// Share of those within [`AGREE_SHARE`], whose depth and normal became the planes'.
    pub agree_share: f64,
    /// Median of |network − planes| / planes over all compared pixels.
    pub median_relative_difference: f64,
    /// Median over the disagreeing pixels only (0 when none disagree).
    pub median_disagreement: f64,
}

/// Replaces the network's depth (and normals, when given) by the planes' wherever they agree
/// and the pixel is known; unknown pixels (padding) lose their depth.
pub fn constrain(
    depth_m: &mut Plane<f32>,
    normal: Option<&mut Plane<Vec3>>,
    planes: &PlanarSignals,
    known: &Plane<bool>,
) -> Agreement {
    let mut normal = normal;
    let mut all = Vec::new();
    let mut disagree = Vec::new();
    for i in 0..depth_m.data().len() {
        if !known.data()[i] {
            depth_m.data_mut()[i] = 0.0;
            continue;
        }
        let (net, plane) = (depth_m.data()[i], planes.depth_m.data()[i]);
        if !(depth_is_known(net) && depth_is_known(plane)) {
            continue;
        }
        let rel = (net - plane).abs() / plane;
        all.push(rel);
        if rel <= AGREE_SHARE {
            depth_m.data_mut()[i] = plane;
            if let Some(n) = normal.as_deref_mut() {
                n.data_mut()[i] = planes.normal.data()[i];
            }
        } else {
            disagree.push(rel);
        }
    }
    let compared = all.len();
    let agreeing = compared - disagree.len();
    Agreement {
        compared,
        agree_share: if compared > 0 {
            agreeing as f64 / compared as f64
        } else {
            0.0
        },
        median_relative_difference: median(&mut all),
        median_disagreement: median(&mut disagree),
    }
}

fn median(values: &mut [f32]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f32::total_cmp);
    f64::from(*m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planes_replace_agreeing_depth_only() {
        let planes = PlanarSignals {
            depth_m: Plane::filled(4, 2, 2.0),
            normal: Plane::filled(4, 2, Vec3::Y),
            semantic: Plane::filled(4, 2, 1),
        };
        // Within 10 %, far off, unknown to the network, NaN, and one pixel of padding.
        let mut depth =
            Plane::from_vec(4, 2, vec![2.1, 1.9, 3.0, 0.0, f32::NAN, 2.0, 1.0, 2.0]).unwrap();
        let mut normal = Plane::filled(4, 2, Vec3::X);
        let known = Plane::from_fn(4, 2, |x, y| !(x == 3 && y == 1));
        let a = constrain(&mut depth, Some(&mut normal), &planes, &known);
        let d = depth.data();
        assert_eq!(
            [d[0], d[1], d[2], d[3], d[5], d[6], d[7]],
            [2.0, 2.0, 3.0, 0.0, 2.0, 1.0, 0.0]
        );
        assert!(d[4].is_nan());
        assert_eq!(normal.get(0, 0), Vec3::Y);
        assert_eq!(normal.get(2, 0), Vec3::X);
        assert_eq!(a.compared, 5);
        assert!((a.agree_share - 3.0 / 5.0).abs() < 1e-12, "{a:?}");
        assert!((a.median_disagreement - 0.5).abs() < 1e-6, "{a:?}");
    }
}

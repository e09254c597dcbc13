//! Which walls a room gets when two layouts are on offer: the one fitted to the network's depth
//! (`room::layout::fit_layout`) and the one from the photo's lines ([`crate::estimate_layout`]).
//!
//! Each is scored by two kinds of evidence. **Depth support** (`room::planar::depth_support`):
//! the share of the floor, ceiling and wall pixels whose depth lies within 10 % of the layout.
//! **Line support** ([`line_support`]): the share of the directions around the camera in which a
//! horizontal segment of the photo lies on the layout's floor or ceiling boundary, within
//! [`LINE_TOLERANCE_RAD`]. A boundary's elevation does not depend on the layout's scale, so the
//! lines judge any layout, whatever its depth scale.
//!
//! The depth's fit explains the depth best by construction, and the lines' layout the lines, so
//! neither score alone decides. Where the network knows the room (its own synthetic kind) its
//! fit is right and the lines often wrong: white walls on white ceilings leave faint boundaries,
//! and a window's edge or a sofa's is taken for one. There the lines' layout is backed along
//! fewer directions, or hardly more than the fit is. Where the photo is real, the network's depth
//! wanders, and a room whose boundaries are clear lines gets a lines' layout backed almost all
//! round, far more than the fit. So the lines are taken when they back their layout in at least
//! [`MIN_LINE_SUPPORT`] of the directions and in [`MIN_LINE_GAIN`] more of them than the fit,
//! and their ceiling ratio agrees with the depth's within [`MAX_RATIO_LOG`]: a network that
//! misplaces walls still measures the floor and the ceiling well, and lines that back a wrong
//! room (a window's top read as the ceiling's edge) do so at a wrong ratio.

use glam::DVec3;
use room::Layout;
use room::build::{LayoutSupport, LayoutVerdict};
use room::layout::path::{BINS, angle_diff, bin_lon};

use crate::lines::{Segment, longitude};

/// A horizontal segment backs a boundary within this elevation (1°).
pub const LINE_TOLERANCE_RAD: f64 = std::f64::consts::PI / 180.0;
/// The lines' layout is taken when its line support is at least this …
pub const MIN_LINE_SUPPORT: f64 = 0.75;
/// … and at least this much above the fit's, …
pub const MIN_LINE_GAIN: f64 = 0.2;
/// … and its ceiling ratio (ceiling height over camera height) within this log-ratio (28 %) of
/// the depth's: the lines name ceiling-side walls only up to that ratio, so where it is far from
/// the floor and ceiling the network measured, they named the wrong walls.
pub const MAX_RATIO_LOG: f64 = 0.25;

/// Share of the 360 one-degree directions around the camera in which a horizontal segment
/// (any segment whose great circle does not pass near the zenith) lies, at that longitude,
/// within [`LINE_TOLERANCE_RAD`] of the elevation of `layout`'s floor or ceiling boundary.
/// Segments are in the layout's frame (the aligned photo's).
pub fn line_support(layout: &Layout, segments: &[Segment]) -> f64 {
    // Horizontal segments with their longitude span (start, signed width).
    let horizontal: Vec<(&Segment, f64, f64)> = segments
        .iter()
        .filter(|s| s.normal.y.abs() > 0.2)
        .map(|s| {
            let from = longitude(s.a);
            (s, from, angle_diff(longitude(s.b), from))
        })
        .collect();
    // Walls alone: the floor and the ceiling moved out of the way.
    let walls = Layout {
        floor_y: -1e6,
        ceiling_y: 1e6,
        ..layout.clone()
    };
    let backed = (0..BINS)
        .filter(|&j| {
            let lon = bin_lon(j);
            let h = DVec3::new(lon.sin(), 0.0, -lon.cos());
            let Some((t, _, _)) = room::planar::cast(&walls, h) else {
                return false;
            };
            let floor = (f64::from(layout.floor_y) / t).atan();
            let ceiling = (f64::from(layout.ceiling_y) / t).atan();
            horizontal.iter().any(|&(s, from, width)| {
                let off = angle_diff(lon, from);
                let covers = if width >= 0.0 {
                    (0.0..=width).contains(&off)
                } else {
                    (width..=0.0).contains(&off)
                };
                // The great circle n·d = 0 at longitude φ: tan e = −(n·h) / n_y.
                let e = (-s.normal.dot(h) / s.normal.y).atan();
                covers
                    && ((e - floor).abs() < LINE_TOLERANCE_RAD
                        || (e - ceiling).abs() < LINE_TOLERANCE_RAD)
            })
        })
        .count();
    backed as f64 / BINS as f64
}

/// The lines' layout of a bundle (its `geometric-layout.ron`, `geometric`, at the depth fit's
/// scale with the fit's openings: `room::build::lines_layout`) and how it weighs against the fit
/// ([`choose`], on the bundle's depth and labels and the lines of its photo, the aligned rgb.png
/// `vispi infer` wrote). `None` when the bundle lacks depth or labels or the lines' layout has no
/// floor below the camera.
pub fn weigh(
    bundle: &pano::Bundle,
    fit: &room::layout::LayoutFit,
    geometric: &Layout,
) -> Option<(Layout, LayoutVerdict)> {
    let lines = room::build::lines_layout(fit, geometric)?;
    let (depth, semantic) = (bundle.depth_m.as_ref()?, bundle.semantic.as_ref()?);
    let segments = match &bundle.rgb {
        Some(rgb) => crate::pad(rgb.clone())
            .map(|p| crate::as_is(&p).segments)
            .unwrap_or_default(),
        None => Vec::new(),
    };
    let verdict = choose(&fit.layout, &lines, depth, semantic, &segments);
    Some((lines, verdict))
}

/// What a room of `bundle` gets when nobody corrected it: the lines' layout when [`weigh`]
/// prefers it, else `None` (the fit's); and the verdict, when there were lines to weigh.
pub fn automatic(
    bundle: &pano::Bundle,
    fit: &room::layout::LayoutFit,
    geometric: Option<&Layout>,
) -> (Option<Layout>, Option<LayoutVerdict>) {
    match geometric.and_then(|g| weigh(bundle, fit, g)) {
        Some((lines, verdict)) => (verdict.take_lines.then_some(lines), Some(verdict)),
        None => (None, None),
    }
}

/// The layout the room of `bundle` is drawn with when nobody corrected it — the fit to its
/// depth, or the photo's lines' where [`automatic`] prefers them, as `vispi room` chooses — when
/// it is plausible enough to be drawn as planes (`room::choose_geometry`); `None` without depth
/// and semantics, when the fit fails, or when the room would be the depth mesh.
pub fn planar_layout(bundle: &pano::Bundle, geometric: Option<&Layout>) -> Option<Layout> {
    let (depth, semantic) = (bundle.depth_m.as_ref()?, bundle.semantic.as_ref()?);
    let fit = room::layout::fit_layout(
        depth,
        &room::layout::labels_without(semantic, bundle.mask.as_ref()),
        bundle.normal.as_ref(),
        &room::layout::LayoutOptions::default(),
    )
    .ok()?;
    let layout = automatic(bundle, &fit, geometric).0.unwrap_or(fit.layout);
    let choice = room::choose_geometry(room::Geometry::Auto, &layout);
    (choice.used == room::Geometry::Planar).then_some(layout)
}

/// Scores the depth's `fit` and the `lines`' layout (both in the depth's scale and the aligned
/// frame) against the bundle's `depth_m` and `semantic` and the photo's `segments`, and chooses.
pub fn choose(
    fit: &Layout,
    lines: &Layout,
    depth_m: &pano::Plane<f32>,
    semantic: &pano::Plane<u8>,
    segments: &[Segment],
) -> LayoutVerdict {
    let support = |layout: &Layout| LayoutSupport {
        walls: layout.walls.len(),
        depth: room::planar::depth_support(layout, depth_m, semantic, 2),
        lines: line_support(layout, segments),
        ceiling_ratio: f64::from(layout.ceiling_y / -layout.floor_y),
    };
    let (fit, lines) = (support(fit), support(lines));
    let ratios_agree = (lines.ceiling_ratio / fit.ceiling_ratio).ln().abs() <= MAX_RATIO_LOG;
    LayoutVerdict {
        fit,
        lines,
        take_lines: lines.lines >= MIN_LINE_SUPPORT
            && lines.lines - fit.lines >= MIN_LINE_GAIN
            && ratios_agree,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lines::{GreyPano, LineOptions, detect};
    use glam::{DMat3, Vec2};

    /// The segments of a rendered box room, and its layout.
    fn box_room() -> (Vec<Segment>, Layout) {
        let corners = [(-2.0, 2.5), (3.0, 2.5), (3.0, -1.5), (-2.0, -1.5)];
        let grey = crate::tests::room_grey(1024, &corners, -1.5, 1.2, DMat3::IDENTITY);
        let pano = GreyPano {
            known: pano::Plane::filled(1024, 512, 1.0),
            grey,
        };
        let segments = detect(&pano, &LineOptions::default());
        let layout = Layout::rect(Vec2::new(-2.0, -1.5), Vec2::new(3.0, 2.5), -1.5, 1.2);
        (segments, layout)
    }

    #[test]
    fn lines_back_the_true_room_whatever_its_scale_and_not_a_wrong_one() {
        let (segments, truth) = box_room();
        let exact = line_support(&truth, &segments);
        assert!(exact > 0.9, "{exact}");
        // Twice the size, twice the heights: the same boundaries in the photo.
        let scaled = room::build::scaled_to_floor(&truth, -3.0).unwrap();
        assert!((line_support(&scaled, &segments) - exact).abs() < 0.02);
        // A room 40 % wider the same height: its boundaries are elsewhere.
        let wrong = Layout::rect(Vec2::new(-2.8, -2.1), Vec2::new(4.2, 3.5), -1.5, 1.2);
        let off = line_support(&wrong, &segments);
        assert!(off < 0.2, "{off}");
        assert_eq!(line_support(&truth, &[]), 0.0);
    }

    #[test]
    fn the_lines_win_only_when_they_back_their_layout_far_better() {
        let (segments, truth) = box_room();
        let wrong = Layout::rect(Vec2::new(-2.8, -2.1), Vec2::new(4.2, 3.5), -1.5, 1.2);
        // The depth of the wrong room, labelled wall, floor and ceiling.
        let planes = room::planar::planar_signals(&wrong, 256);
        let choice = choose(&wrong, &truth, &planes.depth_m, &planes.semantic, &segments);
        assert!(choice.take_lines, "{choice:?}");
        assert!(choice.fit.depth > 0.99 && choice.lines.depth < choice.fit.depth);
        // The same layout on both sides gains nothing.
        let same = choose(&truth, &truth, &planes.depth_m, &planes.semantic, &segments);
        assert!(!same.take_lines, "{same:?}");
        // The same lines' room with its ceiling far higher than the depth's: refused.
        let tall = Layout {
            ceiling_y: 3.0,
            ..truth.clone()
        };
        let refused = choose(&wrong, &tall, &planes.depth_m, &planes.semantic, &segments);
        assert!(!refused.take_lines, "{refused:?}");
        assert!((refused.lines.ceiling_ratio - 2.0).abs() < 1e-6);
        // No segments: the fit stays.
        let none = choose(&wrong, &truth, &planes.depth_m, &planes.semantic, &[]);
        assert!(!none.take_lines && none.lines.lines == 0.0);
    }
}

//! Small pictures of a bundle's signals that a person can read at a glance (the editor's
//! pipeline panel shows them): colour images averaged down, depth as grey (near is light, on a
//! log scale between the 2nd and 98th percentiles), normals as `(n + 1) / 2` in RGB, labels in
//! the NYU40 palette, shading exposed so its 98th percentile is white, the clutter mask as white
//! on black. Pixels that say nothing (unknown depth, a zero normal, a non-finite shading) are
//! [`UNKNOWN`].

use glam::{DVec3, Vec3};

use crate::bundle::{depth_is_known, normal_is_known};
use crate::{Bundle, Plane, Signal, colour};

/// The colour of a preview pixel whose signal is unknown there (a dark purple, unlike any
/// signal's own colours).
pub const UNKNOWN: [u8; 3] = [48, 0, 48];

/// A `width × width/2` preview of `signal`, or `None` when the bundle does not hold it. `width`
/// is clamped to 2 … the signal's own width.
pub fn preview(bundle: &Bundle, signal: Signal, width: u32) -> Option<Plane<[u8; 3]>> {
    match signal {
        Signal::Rgb => bundle.rgb.as_ref().map(|p| colour_preview(p, width)),
        Signal::Empty => bundle.empty.as_ref().map(|p| colour_preview(p, width)),
        Signal::Albedo => bundle.albedo.as_ref().map(|p| colour_preview(p, width)),
        Signal::Depth => bundle.depth_m.as_ref().map(|p| depth_preview(p, width)),
        Signal::Normal => bundle.normal.as_ref().map(|p| {
            shrink(p, width, |n| {
                let n: Vec3 = *n;
                normal_is_known(n).then(|| (n.normalize_or_zero() + Vec3::ONE) * 127.5)
            })
            .map(|c| c.map_or(UNKNOWN, |v| [v.x as u8, v.y as u8, v.z as u8]))
        }),
        Signal::Shading => bundle.shading.as_ref().map(|p| shading_preview(p, width)),
        Signal::Semantic => bundle.semantic.as_ref().map(|p| {
            // Labels are not averaged: each preview pixel takes the label at its block's centre.
            let (w, h) = size_of(p, width);
            let (sw, sh) = p.size();
            Plane::from_fn(w, h, |x, y| {
                let label = p.get(
                    ((2 * x + 1) * sw / (2 * w)).min(sw - 1),
                    ((2 * y + 1) * sh / (2 * h)).min(sh - 1),
                );
                crate::s3d::NYU40_PALETTE
                    .get(usize::from(label))
                    .copied()
                    .unwrap_or(UNKNOWN)
            })
        }),
        Signal::Mask => bundle.mask.as_ref().map(|p| {
            shrink(p, width, |m| Some(Vec3::splat(f32::from(*m))))
                .map(|c| c.map_or(UNKNOWN, |v| [v.x as u8; 3]))
        }),
    }
}

/// The preview's size for a source plane.
fn size_of<T: Copy>(source: &Plane<T>, width: u32) -> (u32, u32) {
    let w = width.clamp(2, source.width().max(2)) & !1;
    (w, (w / 2).max(1))
}

/// Each preview pixel the mean of what `value` gives over its block of the source (`None`
/// where no pixel of the block gives anything).
fn shrink<T>(
    source: &Plane<T>,
    width: u32,
    value: impl Fn(&T) -> Option<Vec3>,
) -> Plane<Option<Vec3>>
where
    T: Copy,
{
    let (w, h) = size_of(source, width);
    let (sw, sh) = source.size();
    Plane::from_fn(w, h, |x, y| {
        let (x0, x1) = (x * sw / w, ((x + 1) * sw / w).max(x * sw / w + 1).min(sw));
        let (y0, y1) = (y * sh / h, ((y + 1) * sh / h).max(y * sh / h + 1).min(sh));
        let (mut sum, mut n) = (Vec3::ZERO, 0u32);
        for sy in y0..y1 {
            for sx in x0..x1 {
                if let Some(v) = value(&source.get(sx, sy)) {
                    sum += v;
                    n += 1;
                }
            }
        }
        (n > 0).then(|| sum / n as f32)
    })
}

fn colour_preview(source: &Plane<[u8; 3]>, width: u32) -> Plane<[u8; 3]> {
    // Averaged in linear light, as the eye would see the block from afar.
    shrink(source, width, |c| {
        Some(colour::linear_rgb_from_srgb8(*c).as_vec3())
    })
    .map(|c| c.map_or(UNKNOWN, |v| colour::srgb8_from_linear_rgb(v.as_dvec3())))
}

/// The `q`-quantile of `values` (which it reorders); `None` when empty.
fn quantile(values: &mut [f32], q: f64) -> Option<f32> {
    if values.is_empty() {
        return None;
    }
    let i = ((values.len() - 1) as f64 * q).round() as usize;
    Some(*values.select_nth_unstable_by(i, f32::total_cmp).1)
}

fn depth_preview(source: &Plane<f32>, width: u32) -> Plane<[u8; 3]> {
    let means = shrink(source, width, |d| {
        depth_is_known(*d).then(|| Vec3::splat(d.ln()))
    });
    let mut known: Vec<f32> = means.data().iter().flatten().map(|v| v.x).collect();
    let lo = quantile(&mut known, 0.02).unwrap_or(0.0);
    let hi = quantile(&mut known, 0.98).unwrap_or(1.0).max(lo + 1e-3);
    means.map(|m| {
        m.map_or(UNKNOWN, |v| {
            let near = 1.0 - ((v.x - lo) / (hi - lo)).clamp(0.0, 1.0);
            [(20.0 + 235.0 * near) as u8; 3]
        })
    })
}

fn shading_preview(source: &Plane<Vec3>, width: u32) -> Plane<[u8; 3]> {
    let means = shrink(source, width, |s| {
        (s.is_finite() && s.min_element() >= 0.0).then_some(*s)
    });
    let mut luma: Vec<f32> = means
        .data()
        .iter()
        .flatten()
        .map(|v| v.dot(Vec3::new(0.2126, 0.7152, 0.0722)))
        .collect();
    let white = quantile(&mut luma, 0.98).unwrap_or(1.0).max(1e-6);
    means.map(|m| {
        m.map_or(UNKNOWN, |v| {
            colour::srgb8_from_linear_rgb((v.as_dvec3() / f64::from(white)).min(DVec3::ONE))
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bundle() -> Bundle {
        let (w, h) = (64, 32);
        Bundle {
            rgb: Some(Plane::from_fn(w, h, |x, _| [(x * 4) as u8, 0, 255])),
            // Near on the left, far on the right, a hole in the middle column.
            depth_m: Some(Plane::from_fn(w, h, |x, _| {
                if x == 32 || x == 33 {
                    f32::NAN
                } else {
                    1.0 + x as f32 / 4.0
                }
            })),
            normal: Some(Plane::from_fn(w, h, |x, _| {
                if x < 8 { Vec3::ZERO } else { Vec3::Y }
            })),
            shading: Some(Plane::from_fn(w, h, |x, _| {
                if x == 0 {
                    Vec3::splat(f32::INFINITY)
                } else {
                    Vec3::splat(x as f32)
                }
            })),
            semantic: Some(Plane::filled(w, h, crate::nyu40::FLOOR)),
            mask: Some(Plane::from_fn(w, h, |x, _| if x < 32 { 0 } else { 255 })),
            ..Bundle::default()
        }
    }

    #[test]
    fn every_held_signal_has_a_preview_of_the_asked_size() {
        let b = bundle();
        for signal in Signal::ALL {
            let p = preview(&b, signal, 16);
            match signal {
                Signal::Empty | Signal::Albedo => assert!(p.is_none()),
                _ => assert_eq!(p.unwrap().size(), (16, 8), "{signal:?}"),
            }
        }
        // Never wider than the signal, never less than 2 × 1.
        assert_eq!(preview(&b, Signal::Rgb, 1000).unwrap().size(), (64, 32));
        assert_eq!(preview(&b, Signal::Rgb, 0).unwrap().size(), (2, 1));
    }

    #[test]
    fn previews_read_as_their_signal() {
        let b = bundle();
        let depth = preview(&b, Signal::Depth, 32).unwrap();
        // Near is light; the hole (source columns 32, 33 → preview column 16) is unknown.
        assert!(depth.get(0, 4)[0] > depth.get(31, 4)[0]);
        assert_eq!(depth.get(16, 4), UNKNOWN);
        let normal = preview(&b, Signal::Normal, 32).unwrap();
        assert_eq!(normal.get(0, 0), UNKNOWN);
        assert_eq!(normal.get(20, 0), [127, 255, 127]);
        let semantic = preview(&b, Signal::Semantic, 32).unwrap();
        assert_eq!(
            semantic.get(5, 5),
            crate::s3d::NYU40_PALETTE[usize::from(crate::nyu40::FLOOR)]
        );
        let mask = preview(&b, Signal::Mask, 32).unwrap();
        assert_eq!((mask.get(0, 0), mask.get(31, 0)), ([0; 3], [255; 3]));
        // An infinite shading pixel is left out of its block, not spread over the picture.
        let shading = preview(&b, Signal::Shading, 32).unwrap();
        assert!(shading.get(31, 0)[0] == 255 && shading.get(1, 0)[0] < 255);
        assert!(shading.data().iter().all(|c| *c != UNKNOWN));
    }

    #[test]
    fn a_black_or_empty_signal_does_not_fail() {
        let black = Bundle {
            depth_m: Some(Plane::filled(8, 4, f32::NAN)),
            shading: Some(Plane::filled(8, 4, Vec3::ZERO)),
            rgb: Some(Plane::filled(8, 4, [0; 3])),
            ..Bundle::default()
        };
        let depth = preview(&black, Signal::Depth, 8).unwrap();
        assert!(depth.data().iter().all(|c| *c == UNKNOWN));
        let shading = preview(&black, Signal::Shading, 8).unwrap();
        assert!(shading.data().iter().all(|c| *c == [0; 3]));
        assert!(
            preview(&black, Signal::Rgb, 8)
                .unwrap()
                .data()
                .iter()
                .all(|c| *c == [0; 3])
        );
    }
}

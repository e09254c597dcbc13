//! The shadows removed objects leave behind: a bed goes, but the dark halo it cast on the floor
//! around its footprint stays in the photo, outside any mask — a grey ghost of the bed.
//!
//! A shadow is light, not texture, so it is looked for in the photo's shading: the photo over
//! the bundle's albedo (the empty room's reflectance), against the bundle's shading (the
//! network's, or the renderer's, shading of the *empty* room, which has no shadow of furniture).
//! On a rectified plane, at the known texels within [`SHADOW_BAND_M`] of a hole, the observed
//! shading's local mean (a blur at [`LOCAL_SCALE_M`]) is compared with its mean beyond the band
//! (at [`FAR_SCALE_M`]), and the empty room's shading is compared the same way. Where the
//! observed ratio is darker than the empty room's by more than [`MIN_DARKENING`], the difference
//! is a shadow of something that is gone: the texel is lifted by it (at most [`MAX_LIFT`]),
//! fully next to the hole and fading to nothing at the band's edge. The lift is applied before
//! the fill (the fill then meets a lifted border) and to the photo's own pixels around the mask.

use serde::Serialize;

use crate::canvas::{Canvas, Texel, box_pass, chamfer};

/// How far around a hole a shadow is looked for, metres (a bed's or a sofa's shadow under a
/// lamp or a window reaches a few tens of centimetres past its footprint).
pub const SHADOW_BAND_M: f64 = 0.4;
/// The blur of the local shading, metres: the scale of a soft shadow's edge, and coarse
/// enough that the albedo's own blur does not leave its texture in the observed shading.
pub const LOCAL_SCALE_M: f64 = 0.12;
/// The blur of the shading beyond the band, metres.
pub const FAR_SCALE_M: f64 = 0.8;
/// The least darkening, against the empty room's shading, that counts as a shadow.
pub const MIN_DARKENING: f32 = 0.08;
/// The most a texel is lifted: a contact shadow is not brightened past twice.
pub const MAX_LIFT: f32 = 2.0;

/// What the shadow lift found on one canvas.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ShadowStats {
    /// Known texels within the band.
    pub band_texels: usize,
    /// Of those, lifted.
    pub lifted_texels: usize,
    /// Their mean darkening against the empty room's shading, before the lift.
    pub mean_darkening: f32,
}

/// The empty room's reflectance and shading over a canvas, rectified like its colour.
#[derive(Clone, Debug)]
pub struct Signals {
    /// Luminance of the albedo, [0, 1].
    pub albedo: Vec<f32>,
    /// Luminance of the shading, linear.
    pub shading: Vec<f32>,
}

/// The lift factor of every texel of `canvas` (1 where nothing is lifted), with the band and the
/// blur scales in texels.
pub fn lift(
    canvas: &Canvas,
    signals: &Signals,
    band: f32,
    local: f32,
    far: f32,
) -> (Vec<f32>, ShadowStats) {
    let (w, h) = (canvas.width, canvas.height);
    let distance = chamfer(canvas, |t| t == Texel::Hole, std::f32::consts::SQRT_2);
    // Observed shading: linear luminance over albedo (where the albedo says something).
    let observed: Vec<f32> = canvas
        .rgb
        .iter()
        .zip(&signals.albedo)
        .map(|(p, &a)| {
            let lin = p.map(|v| pano::colour::linear_from_srgb(f64::from(v) / 255.0) as f32);
            (0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]) / a.max(0.02)
        })
        .collect();
    let usable = |i: usize| {
        canvas.texel[i] == Texel::Known
            && signals.albedo[i] > 0.02
            && signals.shading[i].is_finite()
            && signals.shading[i] > 0.0
    };
    let beyond = |i: usize| usable(i) && distance[i] > band;
    let (obs_local, obs_far) = (
        blur(&observed, w, h, local, &usable),
        blur(&observed, w, h, far, &beyond),
    );
    let (exp_local, exp_far) = (
        blur(&signals.shading, w, h, local, &usable),
        blur(&signals.shading, w, h, far, &beyond),
    );
    let mut factor = vec![1.0f32; w * h];
    let mut stats = ShadowStats::default();
    let mut darkening = 0.0;
    for i in 0..w * h {
        if canvas.texel[i] != Texel::Known || distance[i] > band {
            continue;
        }
        stats.band_texels += 1;
        let (Some(ol), Some(of), Some(el), Some(ef)) =
            (obs_local[i], obs_far[i], exp_local[i], exp_far[i])
        else {
            continue;
        };
        if of <= 0.0 || ef <= 0.0 {
            continue;
        }
        let (observed_ratio, expected_ratio) = (ol / of, el / ef);
        let left = observed_ratio / expected_ratio;
        if !(left.is_finite() && left < 1.0 - MIN_DARKENING) {
            continue;
        }
        let t = ((band - distance[i]) / (0.5 * band)).clamp(0.0, 1.0);
        let fade = t * t * (3.0 - 2.0 * t);
        factor[i] = 1.0 + fade * ((1.0 / left).min(MAX_LIFT) - 1.0);
        stats.lifted_texels += 1;
        darkening += 1.0 - left;
    }
    if stats.lifted_texels > 0 {
        stats.mean_darkening = darkening / stats.lifted_texels as f32;
    }
    (factor, stats)
}

/// Multiplies an sRGB colour's linear value by `factor`.
pub fn brighten(srgb: [f32; 3], factor: f32) -> [f32; 3] {
    srgb.map(|v| {
        let lin = pano::colour::linear_from_srgb(f64::from(v) / 255.0) as f32 * factor;
        255.0 * pano::colour::srgb_from_linear(f64::from(lin.min(1.0))) as f32
    })
}

/// The mean of `values` over the texels `take` accepts, in a window about `scale` texels wide
/// (three box passes each way); `None` where the window holds none.
fn blur(
    values: &[f32],
    w: usize,
    h: usize,
    scale: f32,
    take: &dyn Fn(usize) -> bool,
) -> Vec<Option<f32>> {
    let radius = ((scale / 2.0).round() as usize).max(1);
    let mut acc: Vec<[f32; 2]> = (0..w * h)
        .map(|i| if take(i) { [values[i], 1.0] } else { [0.0; 2] })
        .collect();
    for _ in 0..3 {
        box_pass(&mut acc, w, h, radius, 1, w);
        box_pass(&mut acc, h, w, radius, w, 1);
    }
    acc.iter()
        .map(|a| (a[1] > 1e-4).then(|| a[0] / a[1]))
        .collect()
}

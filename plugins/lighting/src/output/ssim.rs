//! SSIM (Wang et al. 2004, C₁ = (0.01)², C₂ = (0.03)², 7×7 box windows fully inside the image,
//! their mean) of luma images, the measure of [`super::render_and_measure`].

#![allow(
    clippy::needless_range_loop,
    reason = "the per-band loops index their lanes across several arrays, the form the compiler vectorises"
)]

use rayon::prelude::*;

const SSIM_RADIUS: usize = 3;
const SSIM_C1: f64 = 0.01 * 0.01;
const SSIM_C2: f64 = 0.03 * 0.03;

/// SSIM of two equally sized luma images with 7×7 box windows (windows fully inside), their
/// mean. See [`ssim_many`].
pub fn ssim(a: &[f64], b: &[f64], w: usize, h: usize) -> f64 {
    let to32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
    if a.len() != w * h || b.len() != w * h {
        return ssim_window(a.iter().copied().zip(b.iter().copied()));
    }
    ssim_many(&[&to32(a)], &to32(b), w, h)
        .first()
        .copied()
        .unwrap_or(f64::NAN)
}

/// SSIM of each of `models` against `target` (f32 luma, `w × h`, row-major), as [`ssim`]. The
/// target's moments are shared; parallel over bands of output rows, the bands' totals summed in
/// order (so the result does not depend on the threads).
pub fn ssim_many(models: &[&[f32]], target: &[f32], w: usize, h: usize) -> Vec<f64> {
    let side = 2 * SSIM_RADIUS + 1;
    let sizes_ok = target.len() == w * h && models.iter().all(|m| m.len() == w * h);
    if w < side || h < side || !sizes_ok {
        // Too small for one window (or inconsistent): compare the whole images as one window.
        return models
            .iter()
            .map(|m| {
                ssim_window(
                    m.iter()
                        .zip(target)
                        .map(|(&p, &q)| (f64::from(p), f64::from(q))),
                )
            })
            .collect();
    }
    let out_rows = h - side + 1;
    let per_band: Vec<Vec<f64>> = (0..out_rows.div_ceil(SSIM_BAND))
        .into_par_iter()
        .map(|band| {
            let first = band * SSIM_BAND;
            ssim_band(models, target, w, first, (first + SSIM_BAND).min(out_rows))
        })
        .collect();
    let windows = (out_rows * (w - side + 1)) as f64;
    (0..models.len())
        .map(|k| per_band.iter().map(|r| r[k]).sum::<f64>() / windows)
        .collect()
}

/// Output rows per parallel SSIM band.
const SSIM_BAND: usize = 32;

/// Adds `sign·f(a, b)` of image row `y` to the column sums `col`.
#[inline(always)]
fn add_row(
    col: &mut [f64],
    a: &[f32],
    b: &[f32],
    y: usize,
    sign: f64,
    f: impl Fn(f64, f64) -> f64,
) {
    let w = col.len();
    let (ra, rb) = (&a[y * w..y * w + w], &b[y * w..y * w + w]);
    for x in 0..w {
        col[x] += sign * f(f64::from(ra[x]), f64::from(rb[x]));
    }
}

/// Window means along a row from column sums: the seven-term sums written out (independent per
/// window, so they vectorise; a prefix sum would be one long dependency chain).
#[inline(always)]
fn window_means(col: &[f64], out: &mut [f64]) {
    let side = 2 * SSIM_RADIUS + 1;
    let inv = 1.0 / (side * side) as f64;
    for (x, o) in out.iter_mut().enumerate() {
        let c = &col[x..x + side];
        *o = (c[0] + c[1] + c[2] + c[3] + c[4] + c[5] + c[6]) * inv;
    }
}

/// The SSIM totals, one per model, of the windows whose top rows are `first..last`: column sums
/// over the window's seven rows, slid down the band (one row added, one taken away, in f64).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn ssim_band(models: &[&[f32]], target: &[f32], w: usize, first: usize, last: usize) -> Vec<f64> {
    let side = 2 * SSIM_RADIUS + 1;
    let n = w - side + 1;
    let col = || vec![0.0f64; w];
    let (mut cb, mut cbb) = (col(), col());
    let mut per_model: Vec<[Vec<f64>; 3]> = models.iter().map(|_| [col(), col(), col()]).collect();
    let mut mean: [Vec<f64>; 5] = std::array::from_fn(|_| vec![0.0f64; n]);
    let mut totals = vec![0.0f64; models.len()];
    for y in first..last {
        let rows: Vec<(usize, f64)> = if y == first {
            (y..y + side).map(|r| (r, 1.0)).collect()
        } else {
            vec![(y + side - 1, 1.0), (y - 1, -1.0)]
        };
        for &(r, sign) in &rows {
            add_row(&mut cb, target, target, r, sign, |_, q| q);
            add_row(&mut cbb, target, target, r, sign, |_, q| q * q);
            for (m, [ca, caa, cab]) in models.iter().zip(per_model.iter_mut()) {
                add_row(ca, m, target, r, sign, |p, _| p);
                add_row(caa, m, target, r, sign, |p, _| p * p);
                add_row(cab, m, target, r, sign, |p, q| p * q);
            }
        }
        let [ma, mb, maa, mbb, mab] = &mut mean;
        window_means(&cb, mb);
        window_means(&cbb, mbb);
        for (total, [ca, caa, cab]) in totals.iter_mut().zip(&per_model) {
            window_means(ca, ma);
            window_means(caa, maa);
            window_means(cab, mab);
            let mut sum = 0.0;
            for x in 0..n {
                sum += ssim_of_moments([ma[x], mb[x], maa[x], mbb[x], mab[x]]);
            }
            *total += sum;
        }
    }
    totals
}

#[inline(always)]
fn ssim_of_moments(m: [f64; 5]) -> f64 {
    let (ma, mb) = (m[0], m[1]);
    let va = (m[2] - ma * ma).max(0.0);
    let vb = (m[3] - mb * mb).max(0.0);
    let cov = m[4] - ma * mb;
    ((2.0 * ma * mb + SSIM_C1) * (2.0 * cov + SSIM_C2))
        / ((ma * ma + mb * mb + SSIM_C1) * (va + vb + SSIM_C2))
}

fn ssim_window(pairs: impl Iterator<Item = (f64, f64)>) -> f64 {
    let mut m = [0.0; 5];
    let mut n = 0.0;
    for (p, q) in pairs {
        for (r, v) in m.iter_mut().zip([p, q, p * p, q * q, p * q]) {
            *r += v;
        }
        n += 1.0;
    }
    if n == 0.0 {
        return 1.0;
    }
    ssim_of_moments(m.map(|v| v / n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ssim_of_identical_images_is_one_and_of_different_less() {
        let w = 32;
        let h = 16;
        let a: Vec<f64> = (0..w * h)
            .map(|i| ((i * 7919) % 97) as f64 / 97.0)
            .collect();
        assert!((ssim(&a, &a, w, h) - 1.0).abs() < 1e-12);
        let b: Vec<f64> = a.iter().map(|v| 1.0 - v).collect();
        assert!(ssim(&a, &b, w, h) < 0.5);
        assert!(ssim(&a[..4], &a[..4], 2, 2).is_finite());
    }
}

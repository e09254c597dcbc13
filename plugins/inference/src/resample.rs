//! Resampling between the panorama's size and the model's: an area filter into the model,
//! bilinear (continuous signals) and nearest (labels) back out. Longitude wraps around in every
//! filter: column 0 and column W−1 are neighbours on the sphere.
//!
//! Images are planar `f32` channels, row-major, `channels × height × width`.

/// Pixel-area weights of one output sample over input samples: the overlap of output sample
/// `i`'s footprint `[i·s, (i+1)·s)` (in input pixels, `s = n_in / n_out`) with each input pixel,
/// normalised. When upsampling (`s < 1`) each footprint lies within one or two input pixels.
fn area_weights(n_in: usize, n_out: usize) -> Vec<Vec<(usize, f32)>> {
    let scale = n_in as f64 / n_out as f64;
    (0..n_out)
        .map(|i| {
            let (a, b) = (i as f64 * scale, (i + 1) as f64 * scale);
            let mut taps = Vec::new();
            let mut j = a.floor() as usize;
            while (j as f64) < b && j < n_in {
                let overlap = (b.min(j as f64 + 1.0) - a.max(j as f64)).max(0.0);
                if overlap > 0.0 {
                    taps.push((j, (overlap / scale) as f32));
                }
                j += 1;
            }
            taps
        })
        .collect()
}

/// Area-filtered resize of `channels` planes from `sw × sh` to `dw × dh` (separable: rows, then
/// columns). Footprints align with pixel edges, so the seam needs no wrapping.
pub fn area(src: &[f32], channels: usize, sw: usize, sh: usize, dw: usize, dh: usize) -> Vec<f32> {
    let (wx, wy) = (area_weights(sw, dw), area_weights(sh, dh));
    let mut out = vec![0.0f32; channels * dw * dh];
    let mut row = vec![0.0f32; dw];
    for c in 0..channels {
        let plane = &src[c * sw * sh..(c + 1) * sw * sh];
        let dst = &mut out[c * dw * dh..(c + 1) * dw * dh];
        for (y, taps_y) in wy.iter().enumerate() {
            let line = &mut dst[y * dw..(y + 1) * dw];
            for &(sy, ky) in taps_y {
                let src_row = &plane[sy * sw..(sy + 1) * sw];
                for (r, taps_x) in row.iter_mut().zip(&wx) {
                    *r = taps_x.iter().map(|&(sx, kx)| src_row[sx] * kx).sum();
                }
                for (l, r) in line.iter_mut().zip(&row) {
                    *l += ky * r;
                }
            }
        }
    }
    out
}

/// Source coordinate of destination pixel centre `i` (pixel-centre alignment).
fn source(i: usize, n_src: usize, n_dst: usize) -> f64 {
    (i as f64 + 0.5) * n_src as f64 / n_dst as f64 - 0.5
}

/// Bilinear resize of one plane, wrapping in x and clamping in y.
pub fn bilinear(src: &[f32], sw: usize, sh: usize, dw: usize, dh: usize) -> Vec<f32> {
    let xs: Vec<(usize, usize, f32)> = (0..dw)
        .map(|x| {
            let s = source(x, sw, dw);
            let x0 = s.floor();
            let t = (s - x0) as f32;
            let x0 = x0.rem_euclid(sw as f64) as usize;
            (x0, (x0 + 1) % sw, t)
        })
        .collect();
    let mut out = Vec::with_capacity(dw * dh);
    for y in 0..dh {
        let s = source(y, sh, dh).clamp(0.0, (sh - 1) as f64);
        let y0 = s.floor() as usize;
        let y1 = (y0 + 1).min(sh - 1);
        let ty = (s - y0 as f64) as f32;
        let (r0, r1) = (&src[y0 * sw..(y0 + 1) * sw], &src[y1 * sw..(y1 + 1) * sw]);
        out.extend(xs.iter().map(|&(x0, x1, tx)| {
            let top = r0[x0] + tx * (r0[x1] - r0[x0]);
            let bottom = r1[x0] + tx * (r1[x1] - r1[x0]);
            top + ty * (bottom - top)
        }));
    }
    out
}

/// Nearest-neighbour resize of a label plane.
pub fn nearest<T: Copy>(src: &[T], sw: usize, sh: usize, dw: usize, dh: usize) -> Vec<T> {
    let pick = |i: usize, n_src: usize, n_dst: usize| ((i * n_src) / n_dst).min(n_src - 1);
    let xs: Vec<usize> = (0..dw).map(|x| pick(x, sw, dw)).collect();
    let mut out = Vec::with_capacity(dw * dh);
    for y in 0..dh {
        let row = &src[pick(y, sh, dh) * sw..];
        out.extend(xs.iter().map(|&x| row[x]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_averages_blocks_and_keeps_the_mean() {
        // 4x2 -> 2x1: each output is the mean of a 2x2 block
        let src = [1.0, 3.0, 5.0, 7.0, 3.0, 5.0, 7.0, 9.0];
        assert_eq!(area(&src, 1, 4, 2, 2, 1), vec![3.0, 7.0]);
        // non-integer factors keep the mean of the image
        let src: Vec<f32> = (0..(30 * 15)).map(|i| ((i * 37) % 101) as f32).collect();
        let mean = |v: &[f32]| v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len() as f64;
        for (dw, dh) in [(8, 4), (14, 7), (64, 32)] {
            let out = area(&src, 1, 30, 15, dw, dh);
            assert!((mean(&out) - mean(&src)).abs() < 1e-3, "{dw}x{dh}");
        }
        // constant stays constant, channel by channel
        let two = [vec![2.0; 30 * 15], vec![5.0; 30 * 15]].concat();
        let out = area(&two, 2, 30, 15, 8, 4);
        assert!(out[..32].iter().all(|&v| (v - 2.0).abs() < 1e-5));
        assert!(out[32..].iter().all(|&v| (v - 5.0).abs() < 1e-5));
    }

    #[test]
    fn bilinear_interpolates_across_the_seam() {
        // 2 columns -> 4: the outer outputs sit between column 1 and column 0 (wrapped)
        let out = bilinear(&[0.0, 4.0], 2, 1, 4, 1);
        assert_eq!(out, vec![1.0, 1.0, 3.0, 3.0]);
        // identity at the same size, and constants stay constant
        let src: Vec<f32> = (0..8).map(|i| i as f32).collect();
        assert_eq!(bilinear(&src, 4, 2, 4, 2), src);
        assert!(bilinear(&[7.0; 8], 4, 2, 13, 5).iter().all(|&v| v == 7.0));
    }

    #[test]
    fn nearest_picks_labels_without_mixing() {
        let src = [1u8, 2, 3, 4];
        assert_eq!(nearest(&src, 2, 2, 4, 2), vec![1, 1, 2, 2, 3, 3, 4, 4]);
        assert_eq!(nearest(&[1u8, 2, 3, 4], 4, 1, 2, 1), vec![1, 3]);
    }
}

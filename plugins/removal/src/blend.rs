//! The gradient-domain blend of a fill into the image around it (Pérez, Gangnet and Blake,
//! "Poisson image editing", 2003): the filled region keeps the fill's gradients and meets the
//! known image exactly at its border. Written as a correction `c` added to the fill, it is the
//! harmonic function (`Δc = 0` inside the hole) equal, at the known texels beside the hole, to
//! what the photo has there minus what the fill's patches say is there; void texels are a free
//! (Neumann) border. `c` is smooth, so it is solved coarse to fine: Gauss–Seidel on a small
//! coarse grid, then over-relaxed sweeps at each finer level started from the coarser answer.

use crate::canvas::{Canvas, Texel, add_scaled, children};

/// Below this many free texels a level is solved directly.
const DIRECT_TEXELS: usize = 256;
/// Sweeps at each level above the coarsest, and the over-relaxation factor.
const SWEEPS: usize = 6;
const OMEGA: f32 = 1.8;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Ignore,
    Fixed,
    Free,
}

struct Grid {
    w: usize,
    h: usize,
    kind: Vec<Kind>,
    value: Vec<[f32; 3]>,
}

/// Adds to the hole texels of `canvas` the harmonic correction that makes them meet `ring`'s
/// known texels (each `(texel, the fill's vote there)`).
pub fn seamless(canvas: &mut Canvas, ring: &[(usize, [f32; 3])]) {
    let offsets: Vec<(usize, [f32; 3])> = ring
        .iter()
        .map(|&(i, vote)| {
            let known = canvas.rgb[i];
            (
                i,
                [known[0] - vote[0], known[1] - vote[1], known[2] - vote[2]],
            )
        })
        .collect();
    let correction = harmonic(canvas, &offsets);
    for ((p, c), &t) in canvas.rgb.iter_mut().zip(&correction).zip(&canvas.texel) {
        if t == Texel::Hole {
            add_scaled(p, *c, 1.0);
        }
    }
}

/// The harmonic function over `canvas`'s hole texels that takes the `fixed` values (at texels
/// beside the holes); void texels are a free border. Zero outside the holes.
pub fn harmonic(canvas: &Canvas, fixed: &[(usize, [f32; 3])]) -> Vec<[f32; 3]> {
    let (w, h) = (canvas.width, canvas.height);
    let mut grid = Grid {
        w,
        h,
        kind: canvas
            .texel
            .iter()
            .map(|&t| {
                if t == Texel::Hole {
                    Kind::Free
                } else {
                    Kind::Ignore
                }
            })
            .collect(),
        value: vec![[0.0; 3]; w * h],
    };
    for &(i, v) in fixed {
        grid.kind[i] = Kind::Fixed;
        grid.value[i] = v;
    }
    solve(&mut grid);
    for (v, &k) in grid.value.iter_mut().zip(&grid.kind) {
        if k != Kind::Free {
            *v = [0.0; 3];
        }
    }
    grid.value
}

fn solve(g: &mut Grid) {
    let free = g.kind.iter().filter(|&&k| k == Kind::Free).count();
    if free == 0 {
        return;
    }
    if free <= DIRECT_TEXELS || g.w < 4 || g.h < 4 {
        sweeps(g, 5_000, 1.5, Some(1e-2));
        return;
    }
    let mut coarse = coarsen(g);
    solve(&mut coarse);
    for y in 0..g.h {
        for x in 0..g.w {
            let i = y * g.w + x;
            if g.kind[i] == Kind::Free {
                g.value[i] = coarse.value[(y / 2) * coarse.w + x / 2];
            }
        }
    }
    sweeps(g, SWEEPS, OMEGA, None);
}

fn coarsen(g: &Grid) -> Grid {
    let (w2, h2) = (g.w.div_ceil(2), g.h.div_ceil(2));
    let mut out = Grid {
        w: w2,
        h: h2,
        kind: vec![Kind::Ignore; w2 * h2],
        value: vec![[0.0; 3]; w2 * h2],
    };
    for y in 0..h2 {
        for x in 0..w2 {
            let (mut sum, mut n, mut free) = ([0.0f32; 3], 0.0f32, false);
            for i in children(g.w, g.h, x, y) {
                match g.kind[i] {
                    Kind::Free => free = true,
                    Kind::Fixed => {
                        add_scaled(&mut sum, g.value[i], 1.0);
                        n += 1.0;
                    }
                    Kind::Ignore => {}
                }
            }
            // A block with a fixed texel stays fixed, so that the border survives coarsening
            // (it is one texel thick, and its blocks nearly always hold hole texels too).
            let o = y * w2 + x;
            if n > 0.0 {
                out.kind[o] = Kind::Fixed;
                out.value[o] = sum.map(|s| s / n);
            } else if free {
                out.kind[o] = Kind::Free;
            }
        }
    }
    out
}

/// Over-relaxed Gauss–Seidel sweeps of `Δc = 0` over the free texels; stops early when the
/// largest change of a sweep falls below `tolerance`.
fn sweeps(g: &mut Grid, count: usize, omega: f32, tolerance: Option<f32>) {
    let (w, h) = (g.w, g.h);
    let free: Vec<usize> = (0..w * h).filter(|&i| g.kind[i] == Kind::Free).collect();
    for _ in 0..count {
        let mut change = 0.0f32;
        for &i in &free {
            let (x, y) = (i % w, i / w);
            let (mut sum, mut n) = ([0.0f32; 3], 0.0f32);
            let mut add = |j: usize| {
                if g.kind[j] != Kind::Ignore {
                    add_scaled(&mut sum, g.value[j], 1.0);
                    n += 1.0;
                }
            };
            if x > 0 {
                add(i - 1);
            }
            if x + 1 < w {
                add(i + 1);
            }
            if y > 0 {
                add(i - w);
            }
            if y + 1 < h {
                add(i + w);
            }
            if n == 0.0 {
                continue;
            }
            for (v, s) in g.value[i].iter_mut().zip(sum) {
                let delta = omega * (s / n - *v);
                *v += delta;
                change = change.max(delta.abs());
            }
        }
        if tolerance.is_some_and(|t| change < t) {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fill 100 too bright, whose patches also say 100 too much at the border: the blend
    /// takes the offset away everywhere (the correction is constant, so exactly).
    #[test]
    fn a_constant_offset_is_removed() {
        for size in [12, 90] {
            let mut c = Canvas::void(size, size);
            let mut ring = Vec::new();
            for y in 0..size {
                for x in 0..size {
                    let i = y * size + x;
                    let hole = (size / 4..3 * size / 4).contains(&x)
                        && (size / 4..3 * size / 4).contains(&y);
                    c.texel[i] = if hole { Texel::Hole } else { Texel::Known };
                    c.rgb[i] = if hole { [200.0; 3] } else { [100.0; 3] };
                }
            }
            for i in (0..size * size).filter(|&i| c.on_border(i)) {
                ring.push((i, [200.0; 3]));
            }
            seamless(&mut c, &ring);
            for (p, t) in c.rgb.iter().zip(&c.texel) {
                if *t == Texel::Hole {
                    assert!((p[0] - 100.0).abs() < 0.5, "{size}: {p:?}");
                }
            }
        }
    }
}

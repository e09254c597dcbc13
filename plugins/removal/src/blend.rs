//! The gradient-domain blend of a fill into the image around it (Pérez, Gangnet and Blake,
//! "Poisson image editing", 2003): the filled region keeps the fill's gradients and meets the
//! known image exactly at its border. Written as a correction `c` added to the fill, it is the
//! harmonic function (`Δc = 0` inside the hole) equal, at the known texels beside the hole, to
//! what the photo has there minus what the fill's patches say is there; void texels are a free
//! (Neumann) border. `c` is smooth, so it is solved coarse to fine: Gauss–Seidel on a small
//! coarse grid, then over-relaxed sweeps at each finer level started from the coarser answer.

use crate::fill::{Canvas, Texel, add_scaled};

/// Below this many free texels a level is solved directly.
const DIRECT_TEXELS: usize = 4096;
/// Sweeps at each level above the coarsest, and the over-relaxation factor.
const SWEEPS: usize = 24;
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
    for &(i, vote) in ring {
        grid.kind[i] = Kind::Fixed;
        let known = canvas.rgb[i];
        grid.value[i] = [known[0] - vote[0], known[1] - vote[1], known[2] - vote[2]];
    }
    solve(&mut grid);
    for (i, &k) in grid.kind.iter().enumerate() {
        if k == Kind::Free {
            for c in 0..3 {
                canvas.rgb[i][c] += grid.value[i][c];
            }
        }
    }
}

fn solve(g: &mut Grid) {
    let free = g.kind.iter().filter(|&&k| k == Kind::Free).count();
    if free == 0 {
        return;
    }
    if free <= DIRECT_TEXELS || g.w < 4 || g.h < 4 {
        sweeps(g, 20_000, 1.5, Some(1e-3));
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
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let (cx, cy) = (2 * x + dx, 2 * y + dy);
                if cx >= g.w || cy >= g.h {
                    continue;
                }
                let i = cy * g.w + cx;
                match g.kind[i] {
                    Kind::Free => free = true,
                    Kind::Fixed => {
                        add_scaled(&mut sum, g.value[i], 1.0);
                        n += 1.0;
                    }
                    Kind::Ignore => {}
                }
            }
            let o = y * w2 + x;
            if free {
                out.kind[o] = Kind::Free;
            } else if n > 0.0 {
                out.kind[o] = Kind::Fixed;
                out.value[o] = sum.map(|s| s / n);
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

//! Exemplar-based filling of the holes of one image (a rectified plane, or the panorama itself).
//!
//! The method is PatchMatch inpainting in the style of Wexler, Shechtman and Irani ("Space-time
//! completion of video", 2007) with Barnes et al.'s randomised nearest-neighbour search
//! ("PatchMatch", 2009): every hole texel's square patch gets the most similar patch that holds
//! no hole (its *source*); each hole texel then becomes the weighted mean of what the patches
//! covering it say it is (the *vote*, from every other patch in each direction); search and
//! vote alternate, coarse to fine over an image pyramid, the nearest-neighbour field of one
//! level seeding the next, the top level started from the holes' border inwards (onion peel).
//! The finest field is copied centre by centre, which keeps the texture sharp where neighbours
//! copy neighbours. Copying whole patches by translation only keeps a texture's scale and
//! direction, which is why the planes are rectified first (`crate::planes`): on a rectified
//! floor, floorboards run the same way and have the same width everywhere.
//!
//! Three refinements matter for rooms. A canvas may restrict sources to rows near the target's
//! ([`Canvas::max_row_shift`]): on the walls' strip a row is a height above the floor, so
//! skirting boards, dados and wallpaper courses continue at their height. A copied patch may
//! keep its texture but take the light of where it lands ([`Canvas::light_scale`]). And the
//! fill is blended into the known image in the gradient domain (`crate::blend`): the hole takes
//! the fill's gradients and the photo's values at its border, so no seam is left at the border.
//!
//! Search runs in parallel over fixed bands of rows (propagation stays inside a band), each band
//! with its own random stream derived from the seed, the level, the iteration and the band: the
//! result depends on the seed only, not on the thread count.

use rayon::prelude::*;

use crate::canvas::{Canvas, Texel, add_scaled, box_pass, chamfer, children};
use serde::Serialize;
use std::time::Instant;

/// How a canvas is filled.
#[derive(Clone, Debug)]
pub struct FillOptions {
    /// The fill is a pure function of the canvas and the seed.
    pub seed: u64,
    /// Patches are `2r + 1` texels square.
    pub patch_radius: usize,
    /// Search-and-vote rounds at the finest level, and at each coarser one.
    pub iterations_fine: usize,
    pub iterations_coarse: usize,
    /// Blend the fill into the known image in the gradient domain.
    pub blend: bool,
}

impl Default for FillOptions {
    fn default() -> Self {
        FillOptions {
            seed: 0,
            patch_radius: PATCH_RADIUS,
            iterations_fine: 2,
            iterations_coarse: 4,
            blend: true,
        }
    }
}

/// 7 × 7 patches: big enough to carry a plank's edge or a tile's grout line at the photo's
/// resolution, small enough that a hole a few patches wide still finds whole known sources.
pub const PATCH_RADIUS: usize = 3;

/// A canvas with fewer whole known patches than this is filled smoothly instead: there is no
/// exemplar to copy from (a floor hidden almost entirely under a rug and a bed).
pub const MIN_SOURCES: usize = 64;

/// Rows of one search band (fixed, so that the result does not depend on the thread count).
const BAND_ROWS: usize = 32;

/// How a canvas was filled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FillMethod {
    /// Nothing to fill.
    Nothing,
    /// Patches copied from the known image (PatchMatch).
    Exemplar,
    /// Too few known patches: smooth interpolation from the border (push–pull).
    Smooth,
}

/// What one fill did and cost.
#[derive(Clone, Debug, Serialize)]
pub struct FillStats {
    pub method: FillMethod,
    pub hole_texels: usize,
    /// Whole known patches at the finest level.
    pub source_patches: usize,
    pub levels: usize,
    pub seconds: f64,
}

/// Fills the holes of `canvas` in place (see the module docs); known and void texels keep
/// their values.
pub fn fill(canvas: &mut Canvas, options: &FillOptions) -> FillStats {
    fill_traced(canvas, options).0
}

/// [`fill`], also returning where each hole texel's colour came from when patches were copied:
/// per texel the index of the known texel whose patch it copies (meaningful at holes only).
pub fn fill_traced(canvas: &mut Canvas, options: &FillOptions) -> (FillStats, Option<Vec<u32>>) {
    let started = Instant::now();
    let holes = canvas.holes();
    let r = options.patch_radius.max(1);
    let mut stats = FillStats {
        method: FillMethod::Nothing,
        hole_texels: holes,
        source_patches: 0,
        levels: 0,
        seconds: 0.0,
    };
    if holes == 0 {
        return (stats, None);
    }
    let cost = canvas.row_cost.unwrap_or(0.0);
    let mut finest = Level::new(canvas.clone(), r, canvas.max_row_shift, cost);
    if finest.sources.len() < MIN_SOURCES && canvas.sharp.is_some() {
        // Too few sharp sources: any known patch will do.
        let any = Canvas {
            sharp: None,
            ..canvas.clone()
        };
        finest = Level::new(any, r, canvas.max_row_shift, cost);
    }
    stats.source_patches = finest.sources.len();
    if finest.sources.len() < MIN_SOURCES {
        smooth_fill(canvas);
        stats.method = FillMethod::Smooth;
        stats.levels = 1;
        stats.seconds = started.elapsed().as_secs_f64();
        return (stats, None);
    }
    // The pyramid, finest first, down to where the widest hole is about a patch across.
    let mut depth_left = hole_depth(canvas) as f64;
    let mut pyramid = vec![finest];
    while depth_left > 2.0 * r as f64 {
        let last = &pyramid[pyramid.len() - 1];
        if last.c.width.min(last.c.height) < 8 * r {
            break;
        }
        // A row of this level is two of the last's: the same height in fewer rows.
        let shift = last.shift.map(|s| s.div_ceil(2).max(1));
        let coarser = Level::new(downsample(&last.c), r, shift, 2.0 * last.cost);
        if coarser.sources.len() < MIN_SOURCES {
            break;
        }
        pyramid.push(coarser);
        depth_left /= 2.0;
    }
    stats.levels = pyramid.len();
    let coarsest = pyramid.len() - 1;
    let mut previous: Option<Level> = None;
    for index in (0..=coarsest).rev() {
        let mut level = pyramid
            .pop()
            .unwrap_or_else(|| unreachable!("one level per index"));
        let salt = options.seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        match &previous {
            None => {
                level.onion(salt);
                level.measure();
            }
            Some(coarse) => {
                level.upsample_field(coarse, salt);
                level.vote(false);
                level.measure();
            }
        }
        let (iterations, radius) = if index == coarsest {
            (options.iterations_coarse, level.c.width.max(level.c.height))
        } else if index == 0 {
            (options.iterations_fine, level.c.width.max(level.c.height))
        } else {
            (options.iterations_coarse, level.c.width.max(level.c.height))
        };
        for round in 0..iterations {
            level.search(
                salt ^ (round as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03),
                radius,
            );
            // The finest level's last field is copied, not voted (below).
            if index > 0 || round + 1 < iterations {
                level.vote(true);
                level.measure();
            }
        }
        previous = Some(level);
    }
    let mut level = previous.unwrap_or_else(|| unreachable!("at least one level"));
    let light = canvas.light_scale.map(|s| light(&level, s));
    level.copy_centres(light.as_deref());
    if options.blend {
        let ring = level.ring_votes(light.as_deref());
        canvas.rgb = level.c.rgb;
        crate::blend::seamless(canvas, &ring);
    } else {
        canvas.rgb = level.c.rgb;
    }
    stats.method = FillMethod::Exemplar;
    stats.seconds = started.elapsed().as_secs_f64();
    (stats, Some(level.field))
}

/// The light over `level`'s canvas (see [`Canvas::light_scale`]): at known texels the
/// known-weighted mean over a window of about `scale` texels (three box passes of half-width
/// `scale / 2`), in the holes its harmonic continuation from their border.
fn light(level: &Level, scale: f32) -> Vec<[f32; 3]> {
    let c = &level.c;
    let (w, h) = (c.width, c.height);
    let radius = ((scale / 2.0).round() as usize).max(1);
    let mut acc = known_sums(c);
    // Rows that are heights (the walls' strip) are blurred along the row only: the skirting's
    // and the cornice's shade stay in their rows.
    let rows = c.max_row_shift.is_some();
    for _ in 0..3 {
        box_pass(&mut acc, w, h, radius, 1, w);
        if !rows {
            box_pass(&mut acc, h, w, radius, w, 1);
        }
    }
    let mut light: Vec<[f32; 3]> = acc
        .iter()
        .map(|a| {
            if a[3] > 1e-6 {
                [a[0] / a[3], a[1] / a[3], a[2] / a[3]]
            } else {
                [0.0; 3]
            }
        })
        .collect();
    // On the walls the light is a profile over height, common to every wall (the mean of each
    // row's known light), plus what varies along the walls; only the variation is continued
    // into the holes, so a row that is hole from one end of its wall to the other still gets
    // its skirting's shade.
    let profile = if rows {
        row_profile(c, &light)
    } else {
        vec![[0.0; 3]; h]
    };
    for (i, l) in light.iter_mut().enumerate() {
        add_scaled(l, profile[i / w], -1.0);
    }
    let ring: Vec<(usize, [f32; 3])> = (0..w * h)
        .filter(|&i| c.on_border(i))
        .map(|i| (i, light[i]))
        .collect();
    let inside = crate::blend::harmonic(c, &ring);
    for (i, ((l, v), &t)) in light.iter_mut().zip(inside).zip(&c.texel).enumerate() {
        if t == Texel::Hole {
            *l = v;
        }
        add_scaled(l, profile[i / w], 1.0);
    }
    light
}

/// A row of the walls' strip speaks for the light at its height only where at least this share
/// of its texels on the walls is known: a row seen only through a gap (a curtain between a bed
/// and a wardrobe, a door) would otherwise give its colour to the whole height as light.
const PROFILE_MIN_KNOWN: f32 = 0.2;

/// The mean of `light` over each row's known texels where the row has enough of them
/// ([`PROFILE_MIN_KNOWN`]); the other rows are interpolated between the nearest such rows above
/// and below (the nearest one's past the last).
fn row_profile(c: &Canvas, light: &[[f32; 3]]) -> Vec<[f32; 3]> {
    let w = c.width;
    // The rows that speak for their height, with their mean light.
    let rows: Vec<(usize, [f32; 3])> = (0..c.height)
        .filter_map(|y| {
            let (mut sum, mut known, mut wall) = ([0.0f32; 3], 0.0f32, 0.0f32);
            for x in 0..w {
                match c.texel[y * w + x] {
                    Texel::Known => {
                        add_scaled(&mut sum, light[y * w + x], 1.0);
                        known += 1.0;
                        wall += 1.0;
                    }
                    Texel::Hole => wall += 1.0,
                    Texel::Void => {}
                }
            }
            (known > 0.0 && known >= PROFILE_MIN_KNOWN * wall).then(|| (y, sum.map(|s| s / known)))
        })
        .collect();
    (0..c.height)
        .map(|y| {
            let next = rows.partition_point(|&(r, _)| r < y);
            match (next.checked_sub(1).map(|i| rows[i]), rows.get(next)) {
                (_, Some(&(b, pb))) if b == y => pb,
                (Some((a, pa)), Some(&(b, pb))) => {
                    let t = (y - a) as f32 / (b - a) as f32;
                    std::array::from_fn(|k| pa[k] + t * (pb[k] - pa[k]))
                }
                (Some((_, p)), None) | (None, Some(&(_, p))) => p,
                (None, None) => [0.0; 3],
            }
        })
        .collect()
}

/// Each known texel's colour with a weight of 1, every other texel zero: the sums a
/// known-weighted mean accumulates.
fn known_sums(c: &Canvas) -> Vec<[f32; 4]> {
    c.rgb
        .iter()
        .zip(&c.texel)
        .map(|(p, &t)| {
            if t == Texel::Known {
                [p[0], p[1], p[2], 1.0]
            } else {
                [0.0; 4]
            }
        })
        .collect()
}

/// The largest distance (chessboard metric, texels) from a hole texel to the nearest texel that
/// is not a hole: how wide the widest hole is, half.
fn hole_depth(c: &Canvas) -> f32 {
    chamfer(c, |t| t != Texel::Hole, 1.0)
        .into_iter()
        .fold(0.0, f32::max)
}

/// Half the size: a coarse texel is a hole where any of its children is, else known where any
/// is (their mean), else void; sharp where a known child is.
fn downsample(c: &Canvas) -> Canvas {
    let (w2, h2) = (c.width.div_ceil(2), c.height.div_ceil(2));
    let mut out = Canvas::void(w2, h2);
    let mut sharp = vec![false; w2 * h2];
    for y in 0..h2 {
        for x in 0..w2 {
            let (mut sum, mut n, mut hole) = ([0.0f32; 3], 0.0f32, false);
            for i in children(c.width, c.height, x, y) {
                match c.texel[i] {
                    Texel::Hole => hole = true,
                    Texel::Known => {
                        add_scaled(&mut sum, c.rgb[i], 1.0);
                        n += 1.0;
                        sharp[y * w2 + x] |= c.sharp.as_ref().is_none_or(|s| s[i]);
                    }
                    Texel::Void => {}
                }
            }
            let o = y * w2 + x;
            out.texel[o] = if hole {
                Texel::Hole
            } else if n > 0.0 {
                Texel::Known
            } else {
                Texel::Void
            };
            if n > 0.0 {
                out.rgb[o] = sum.map(|s| s / n);
            }
        }
    }
    out.sharp = c.sharp.as_ref().map(|_| sharp);
    out
}

/// Fills the holes of `c` smoothly from the known texels around them (push–pull: a pyramid of
/// known-weighted means, each hole texel the bilinear value of the finest level that knows it).
pub fn smooth_fill(c: &mut Canvas) {
    // Level 0 is the canvas: (sum of colour × weight, weight).
    let mut levels: Vec<(usize, usize, Vec<[f32; 4]>)> = vec![(c.width, c.height, known_sums(c))];
    loop {
        let (w, h, data) = &levels[levels.len() - 1];
        if (*w <= 1 && *h <= 1) || data.iter().all(|v| v[3] > 0.0) {
            break;
        }
        let (w2, h2) = (w.div_ceil(2), h.div_ceil(2));
        let mut next = vec![[0.0f32; 4]; w2 * h2];
        for y in 0..*h {
            for x in 0..*w {
                let v = data[y * w + x];
                let o = &mut next[(y / 2) * w2 + x / 2];
                for k in 0..4 {
                    o[k] += v[k];
                }
            }
        }
        levels.push((w2, h2, next));
    }
    // Pull: normalise the coarsest, then fill each finer level's unknown texels from the one
    // above it.
    let normalise = |v: [f32; 4]| [v[0] / v[3], v[1] / v[3], v[2] / v[3], 1.0];
    let top = levels.len() - 1;
    for v in &mut levels[top].2 {
        *v = if v[3] > 0.0 { normalise(*v) } else { [0.0; 4] };
    }
    for k in (0..top).rev() {
        let (upper, lower) = levels.split_at_mut(k + 1);
        let (cw, ch, coarse) = (&lower[0].0, &lower[0].1, &lower[0].2);
        let (w, h, fine) = (upper[k].0, upper[k].1, &mut upper[k].2);
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if fine[i][3] > 0.0 {
                    fine[i] = normalise(fine[i]);
                    continue;
                }
                let px = ((x as f32 + 0.5) / 2.0 - 0.5).clamp(0.0, (*cw - 1) as f32);
                let py = ((y as f32 + 0.5) / 2.0 - 0.5).clamp(0.0, (*ch - 1) as f32);
                let (x0, y0) = (px.floor() as usize, py.floor() as usize);
                let (x1, y1) = ((x0 + 1).min(cw - 1), (y0 + 1).min(ch - 1));
                let (tx, ty) = (px - x0 as f32, py - y0 as f32);
                let mut v = [0.0f32; 4];
                for (xx, yy, wt) in [
                    (x0, y0, (1.0 - tx) * (1.0 - ty)),
                    (x1, y0, tx * (1.0 - ty)),
                    (x0, y1, (1.0 - tx) * ty),
                    (x1, y1, tx * ty),
                ] {
                    let s = coarse[yy * cw + xx];
                    for k in 0..3 {
                        v[k] += wt * s[k];
                    }
                }
                v[3] = 1.0;
                fine[i] = v;
            }
        }
    }
    for ((p, &t), v) in c.rgb.iter_mut().zip(&c.texel).zip(&levels[0].2) {
        if t == Texel::Hole {
            *p = [v[0], v[1], v[2]];
        }
    }
}

/// One level of the pyramid: its canvas, where whole known patches are, and the
/// nearest-neighbour field of its hole texels.
struct Level {
    c: Canvas,
    r: usize,
    shift: Option<usize>,
    /// Centres of whole known patches, as texel indices.
    sources: Vec<u32>,
    /// The same, by row (for row-restricted canvases).
    rows: Vec<Vec<u32>>,
    valid: Vec<bool>,
    /// Hole texels by row.
    holes: Vec<Vec<u32>>,
    /// Source centre and patch distance per texel (meaningful at hole texels).
    field: Vec<u32>,
    dist: Vec<f32>,
    /// Texels of each hole texel's patch that are not void.
    count: Vec<f32>,
    /// [`Canvas::row_cost`] at this level's rows (0: none).
    cost: f32,
}

impl Level {
    fn new(c: Canvas, r: usize, shift: Option<usize>, cost: f32) -> Level {
        let (w, h) = (c.width, c.height);
        // Summed-area tables of known and of hole texels.
        let mut known_sat = vec![0u32; (w + 1) * (h + 1)];
        let mut hole_sat = vec![0u32; (w + 1) * (h + 1)];
        for y in 0..h {
            let (mut known, mut hole) = (0u32, 0u32);
            for x in 0..w {
                known += u32::from(c.texel[y * w + x] == Texel::Known);
                hole += u32::from(c.texel[y * w + x] == Texel::Hole);
                known_sat[(y + 1) * (w + 1) + x + 1] = known_sat[y * (w + 1) + x + 1] + known;
                hole_sat[(y + 1) * (w + 1) + x + 1] = hole_sat[y * (w + 1) + x + 1] + hole;
            }
        }
        let sum = |sat: &[u32], x0: usize, y0: usize, x1: usize, y1: usize| {
            sat[y1 * (w + 1) + x1] + sat[y0 * (w + 1) + x0]
                - sat[y0 * (w + 1) + x1]
                - sat[y1 * (w + 1) + x0]
        };
        // A source is a known centre whose patch holds no hole and is at least half known
        // where it lies inside the canvas: patches at the canvas's edge are clipped and void
        // texels skipped, so the bottom rows of the walls' strip (the skirting) and the texels
        // beside an occluded part still have sources.
        let mut valid = vec![false; w * h];
        let mut rows = vec![Vec::new(); h];
        let mut sources = Vec::new();
        for (y, row) in rows.iter_mut().enumerate() {
            for x in 0..w {
                let i = y * w + x;
                if c.texel[i] != Texel::Known {
                    continue;
                }
                let (x0, y0) = (x.saturating_sub(r), y.saturating_sub(r));
                let (x1, y1) = ((x + r + 1).min(w), (y + r + 1).min(h));
                let known = sum(&known_sat, x0, y0, x1, y1) as usize;
                let sharp = c.sharp.as_ref().is_none_or(|s| s[i]);
                if sharp
                    && sum(&hole_sat, x0, y0, x1, y1) == 0
                    && 2 * known >= (x1 - x0) * (y1 - y0)
                {
                    valid[i] = true;
                    sources.push(i as u32);
                    row.push(i as u32);
                }
            }
        }
        let mut holes = vec![Vec::new(); h];
        for (i, &t) in c.texel.iter().enumerate() {
            if t == Texel::Hole {
                holes[i / w].push(i as u32);
            }
        }
        let mut count = vec![0.0f32; w * h];
        for row in &holes {
            for &p in row {
                let (px, py) = (p as usize % w, p as usize / w);
                let mut n = 0;
                for y in py.saturating_sub(r)..(py + r + 1).min(h) {
                    for x in px.saturating_sub(r)..(px + r + 1).min(w) {
                        n += usize::from(c.texel[y * w + x] != Texel::Void);
                    }
                }
                count[p as usize] = n as f32;
            }
        }
        Level {
            field: vec![0; w * h],
            dist: vec![f32::INFINITY; w * h],
            count,
            cost,
            c,
            r,
            shift,
            sources,
            rows,
            valid,
            holes,
        }
    }

    /// A random source for the hole texel at row `y` (one within the row shift, if any).
    fn random_source(&self, y: usize, rng: &mut Rng) -> Option<u32> {
        match self.shift {
            None => Some(self.sources[rng.below(self.sources.len())]),
            Some(k) => {
                let lo = y.saturating_sub(k);
                let hi = (y + k).min(self.c.height - 1);
                for _ in 0..4 {
                    let row = &self.rows[lo + rng.below(hi - lo + 1)];
                    if !row.is_empty() {
                        return Some(row[rng.below(row.len())]);
                    }
                }
                (lo..=hi).find_map(|yy| self.rows[yy].first().copied())
            }
        }
    }

    /// What source `s` costs for a target in row `target_y` besides its patch distance
    /// ([`Canvas::row_cost`]).
    fn row_cost(&self, target_y: usize, s: usize) -> f32 {
        if self.cost == 0.0 {
            return 0.0;
        }
        let side = (2 * self.r + 1) as f32;
        let e = self.cost * (s / self.c.width).abs_diff(target_y) as f32;
        e * e * 3.0 * side * side
    }

    /// The patch distance of target `p` (in row `y`, `count` non-void texels, compared on
    /// `view`) to source `s` plus its row cost, stopping early once past `bound`.
    fn cost(
        &self,
        view: &[Texel],
        (p, y, count): (usize, usize, f32),
        s: usize,
        bound: f32,
    ) -> f32 {
        let extra = self.row_cost(y, s);
        if extra >= bound {
            return extra;
        }
        let (w, h, r) = (self.c.width, self.c.height, self.r);
        extra
            + distance(
                &self.c.rgb,
                (view, &self.c.texel),
                (w, h, r),
                (p, count),
                s,
                bound - extra,
            )
    }

    fn allowed(&self, target_y: usize, source: usize) -> bool {
        self.valid[source]
            && self
                .shift
                .is_none_or(|k| (source / self.c.width).abs_diff(target_y) <= k)
    }

    /// The coarsest level's first field, from the border inwards (onion peeling): each ring of
    /// hole texels is matched on the known and already filled texels around it only, then
    /// takes its sources' centres, so the middle of a hole continues its border's texture
    /// instead of matching a blurred guess.
    fn onion(&mut self, salt: u64) {
        let (w, h) = (self.c.width, self.c.height);
        let mut rng = Rng::new(salt);
        // Rings: 4-neighbour steps from the nearest texel that is not a hole.
        let mut ring = vec![u32::MAX; w * h];
        let mut front: Vec<usize> = Vec::new();
        for (i, &t) in self.c.texel.iter().enumerate() {
            if t == Texel::Hole && self.c.neighbours(i).any(|j| self.c.texel[j] != Texel::Hole) {
                ring[i] = 0;
                front.push(i);
            }
        }
        let mut rings: Vec<Vec<usize>> = Vec::new();
        while !front.is_empty() {
            let mut next = Vec::new();
            for &i in &front {
                for j in self.c.neighbours(i) {
                    if self.c.texel[j] == Texel::Hole && ring[j] == u32::MAX {
                        ring[j] = ring[i] + 1;
                        next.push(j);
                    }
                }
            }
            rings.push(std::mem::replace(&mut front, next));
        }
        // Holes not reached (none: every hole texel is 4-connected to its hole's border).
        let mut view: Vec<Texel> = self
            .c
            .texel
            .iter()
            .map(|&t| if t == Texel::Hole { Texel::Void } else { t })
            .collect();
        let span = w.max(h);
        for layer in rings {
            for &p in &layer {
                let y = p / w;
                let mut best = self
                    .random_source(y, &mut rng)
                    .unwrap_or_else(|| self.sources[rng.below(self.sources.len())])
                    as usize;
                let mut best_d = self.cost(&view, (p, y, 0.0), best, f32::INFINITY);
                let consider = |s: usize, best: &mut usize, best_d: &mut f32| {
                    if self.allowed(y, s) {
                        let d = self.cost(&view, (p, y, 0.0), s, *best_d);
                        if d < *best_d {
                            *best = s;
                            *best_d = d;
                        }
                    }
                };
                // Filled neighbours' matches, shifted; then random draws and a local search.
                let x = p % w;
                for (inside, n, dx, dy) in [
                    (x > 0, p.wrapping_sub(1), 1isize, 0isize),
                    (x + 1 < w, p + 1, -1, 0),
                    (y > 0, p.wrapping_sub(w), 0, 1),
                    (y + 1 < h, p + w, 0, -1),
                ] {
                    if inside && view[n] == Texel::Hole {
                        let s = self.field[n] as isize + dx + dy * w as isize;
                        if s >= 0 && (s as usize) < w * h {
                            consider(s as usize, &mut best, &mut best_d);
                        }
                    }
                }
                for _ in 0..8 {
                    if let Some(s) = self.random_source(y, &mut rng) {
                        consider(s as usize, &mut best, &mut best_d);
                    }
                }
                let mut rad = span as isize;
                while rad >= 1 {
                    let (bx, by) = ((best % w) as isize, (best / w) as isize);
                    let (sx, sy) = (bx + rng.span(rad), by + rng.span(rad));
                    if (0..w as isize).contains(&sx) && (0..h as isize).contains(&sy) {
                        consider(sy as usize * w + sx as usize, &mut best, &mut best_d);
                    }
                    rad /= 2;
                }
                self.field[p] = best as u32;
            }
            for &p in &layer {
                self.c.rgb[p] = self.c.rgb[self.field[p] as usize];
                view[p] = Texel::Hole;
            }
        }
    }

    /// Seeds the field from the coarser level's: a child copies its parent's match, doubled.
    fn upsample_field(&mut self, coarse: &Level, salt: u64) {
        let mut rng = Rng::new(salt);
        let (w, cw) = (self.c.width, coarse.c.width);
        for y in 0..self.c.height {
            for i in 0..self.holes[y].len() {
                let p = self.holes[y][i] as usize;
                let x = p % w;
                let parent = (y / 2) * cw + x / 2;
                let mut chosen = None;
                if coarse.c.texel[parent] == Texel::Hole {
                    let s = coarse.field[parent] as usize;
                    let (sx, sy) = (2 * (s % cw) + x % 2, 2 * (s / cw) + y % 2);
                    if sx < w && sy < self.c.height && self.allowed(y, sy * w + sx) {
                        chosen = Some((sy * w + sx) as u32);
                    }
                }
                self.field[p] = chosen
                    .or_else(|| self.random_source(y, &mut rng))
                    .unwrap_or_else(|| self.sources[rng.below(self.sources.len())]);
            }
        }
    }

    /// The patch distance of every hole texel to its current source.
    fn measure(&mut self) {
        let w = self.c.width;
        let mut dist = std::mem::take(&mut self.dist);
        dist.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for &p in &self.holes[y] {
                let p = p as usize;
                row[p % w] = self.cost(
                    &self.c.texel,
                    (p, y, self.count[p]),
                    self.field[p] as usize,
                    f32::INFINITY,
                );
            }
        });
        self.dist = dist;
    }

    /// One round of propagation and random search over every hole texel.
    fn search(&mut self, salt: u64, radius: usize) {
        let (w, h) = (self.c.width, self.c.height);
        let forward = salt.count_ones().is_multiple_of(2);
        let band_len = BAND_ROWS * w;
        let this = &*self;
        let mut field = self.field.clone();
        let mut dist = self.dist.clone();
        field
            .par_chunks_mut(band_len)
            .zip(dist.par_chunks_mut(band_len))
            .enumerate()
            .for_each(|(band, (field, dist))| {
                let mut rng =
                    Rng::new(salt ^ (band as u64 + 1).wrapping_mul(0xA24B_AED4_963E_E407));
                let y0 = band * BAND_ROWS;
                let y1 = (y0 + BAND_ROWS).min(h);
                let rows: Vec<usize> = if forward {
                    (y0..y1).collect()
                } else {
                    (y0..y1).rev().collect()
                };
                for y in rows {
                    let holes = &this.holes[y];
                    let order: Box<dyn Iterator<Item = &u32>> = if forward {
                        Box::new(holes.iter())
                    } else {
                        Box::new(holes.iter().rev())
                    };
                    for &p in order {
                        let p = p as usize;
                        let x = p % w;
                        let local = p - y0 * w;
                        let mut best = field[local] as usize;
                        let mut best_d = dist[local];
                        let try_source = |s: usize, best: &mut usize, best_d: &mut f32| {
                            if s != *best && this.allowed(y, s) {
                                let d = this.cost(&this.c.texel, (p, y, this.count[p]), s, *best_d);
                                if d < *best_d {
                                    *best = s;
                                    *best_d = d;
                                }
                            }
                        };
                        // Propagation: the neighbour already visited this round, shifted by one.
                        let step: isize = if forward { -1 } else { 1 };
                        let nx = x as isize + step;
                        if (0..w as isize).contains(&nx) {
                            let n = local as isize + step;
                            if this.c.texel[(p as isize + step) as usize] == Texel::Hole {
                                // A shift off the row's end lands on an invalid edge centre.
                                let s = field[n as usize] as isize - step;
                                if s >= 0 && (s as usize) < w * h {
                                    try_source(s as usize, &mut best, &mut best_d);
                                }
                            }
                        }
                        let ny = y as isize + step;
                        if ny >= y0 as isize && ny < y1 as isize {
                            let n = (local as isize + step * w as isize) as usize;
                            if this.c.texel[(p as isize + step * w as isize) as usize]
                                == Texel::Hole
                            {
                                let s = field[n] as isize - step * w as isize;
                                if s >= 0 && (s as usize) < w * h {
                                    try_source(s as usize, &mut best, &mut best_d);
                                }
                            }
                        }
                        // Random search around the match, the window halving each step.
                        let mut rad = radius as isize;
                        while rad >= 1 {
                            let (bx, by) = ((best % w) as isize, (best / w) as isize);
                            let sx = bx + rng.span(rad);
                            let mut dy = rng.span(rad);
                            if let Some(k) = this.shift {
                                let k = k as isize;
                                dy = (by + dy).clamp(y as isize - k, y as isize + k) - by;
                            }
                            let sy = by + dy;
                            if (0..w as isize).contains(&sx) && (0..h as isize).contains(&sy) {
                                try_source(sy as usize * w + sx as usize, &mut best, &mut best_d);
                            }
                            rad /= 2;
                        }
                        // One draw from anywhere, to escape a poor neighbourhood.
                        if let Some(s) = this.random_source(y, &mut rng) {
                            try_source(s as usize, &mut best, &mut best_d);
                        }
                        field[local] = best as u32;
                        dist[local] = best_d;
                    }
                }
            });
        self.field = field;
        self.dist = dist;
    }

    /// The weight of hole texel `q`'s patch in a vote: patches that match better count more
    /// (Wexler et al.'s similarity weight, with the scale the level's median distance).
    fn weights(&self, weighted: bool) -> Vec<f32> {
        if !weighted {
            return vec![1.0; self.field.len()];
        }
        let mut per_texel: Vec<f32> = self
            .holes
            .iter()
            .flatten()
            .map(|&q| self.dist[q as usize] / self.count[q as usize].max(1.0))
            .filter(|d| d.is_finite())
            .collect();
        let sigma2 = if per_texel.is_empty() {
            1.0
        } else {
            let mid = per_texel.len() / 2;
            let (_, m, _) = per_texel.select_nth_unstable_by(mid, f32::total_cmp);
            m.max(1.0)
        };
        let mut w = vec![0.0f32; self.field.len()];
        for &q in self.holes.iter().flatten() {
            let q = q as usize;
            let d = self.dist[q] / self.count[q].max(1.0);
            w[q] = if d.is_finite() {
                (-d / (2.0 * sigma2)).exp().max(1e-6)
            } else {
                1e-6
            };
        }
        w
    }

    /// The vote at texel `p`: the weighted mean of what the hole patches covering it copy there
    /// (with `light`, their texture in `p`'s light).
    fn vote_at(&self, p: usize, weights: &[f32], light: Option<&[[f32; 3]]>) -> Option<[f32; 3]> {
        let (w, h, r) = (self.c.width, self.c.height, self.r);
        let (px, py) = (p % w, p / w);
        let (mut sum, mut total) = ([0.0f32; 3], 0.0f32);
        // Every other patch in each direction: a ninth to a quarter of the work, and the
        // overlapping patches of a coherent field agree anyway.
        for qy in (py.saturating_sub(r)..(py + r + 1).min(h)).filter(|qy| (qy + r - py) % 2 == 0) {
            for qx in
                (px.saturating_sub(r)..(px + r + 1).min(w)).filter(|qx| (qx + r - px) % 2 == 0)
            {
                let q = qy * w + qx;
                if self.c.texel[q] != Texel::Hole {
                    continue;
                }
                let s = self.field[q] as usize;
                // p − q added to the source centre: known, unless clipped or void.
                let sx = (s % w + px).wrapping_sub(qx);
                let sy = (s / w + py).wrapping_sub(qy);
                if sx >= w || sy >= h || self.c.texel[sy * w + sx] != Texel::Known {
                    continue;
                }
                let wt = weights[q];
                add_scaled(&mut sum, self.c.rgb[sy * w + sx], wt);
                if let Some(light) = light {
                    add_scaled(&mut sum, light[sy * w + sx], -wt);
                }
                total += wt;
            }
        }
        let mut v = (total > 0.0).then(|| sum.map(|s| s / total))?;
        if let Some(light) = light {
            add_scaled(&mut v, light[p], 1.0);
        }
        Some(v)
    }

    /// Every hole texel becomes the centre of its own source patch: sharp where the field is
    /// coherent (neighbours copy neighbours), a clean cut between two sources where it is not.
    fn copy_centres(&mut self, light: Option<&[[f32; 3]]>) {
        for &p in self.holes.iter().flatten() {
            let (p, s) = (p as usize, self.field[p as usize] as usize);
            self.c.rgb[p] = self.c.rgb[s];
            if let Some(light) = light {
                add_scaled(&mut self.c.rgb[p], light[s], -1.0);
                add_scaled(&mut self.c.rgb[p], light[p], 1.0);
            }
        }
    }

    /// Every hole texel becomes its vote.
    fn vote(&mut self, weighted: bool) {
        let weights = self.weights(weighted);
        let w = self.c.width;
        let mut rgb = self.c.rgb.clone();
        rgb.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for &p in &self.holes[y] {
                if let Some(v) = self.vote_at(p as usize, &weights, None) {
                    row[p as usize % w] = v;
                }
            }
        });
        self.c.rgb = rgb;
    }

    /// The votes at the known texels beside a hole (4-neighbours): what the fill says is there,
    /// against which the gradient-domain blend measures its offset.
    fn ring_votes(&self, light: Option<&[[f32; 3]]>) -> Vec<(usize, [f32; 3])> {
        let weights = self.weights(true);
        (0..self.c.width * self.c.height)
            .filter(|&i| self.c.on_border(i))
            .filter_map(|i| self.vote_at(i, &weights, light).map(|v| (i, v)))
            .collect()
    }
}

/// Sum of squared differences between the patch around target `p` and the patch around
/// source `s`, over the offsets where the target texel is not void in `target` (the canvas's
/// texels, or a view of them) and the source texel is known (both inside the canvas), scaled up to the target's `count` non-void texels when fewer
/// were compared (so a clipped source is not favoured for comparing less); stops early once it
/// passes `bound`.
#[inline]
fn distance(
    rgb: &[[f32; 3]],
    (target, texel): (&[Texel], &[Texel]),
    (w, h, r): (usize, usize, usize),
    (p, count): (usize, f32),
    s: usize,
    bound: f32,
) -> f32 {
    let (px, py) = (p % w, p / w);
    let (sx, sy) = (s % w, s / w);
    // Offsets o with p + o and s + o both inside.
    let lo_x = px.min(sx).min(r);
    let hi_x = (w - 1 - px.max(sx)).min(r);
    let lo_y = py.min(sy).min(r);
    let hi_y = (h - 1 - py.max(sy)).min(r);
    let (mut d, mut compared) = (0.0f32, 0usize);
    for oy in 0..=lo_y + hi_y {
        let trow = (py + oy - lo_y) * w;
        let srow = (sy + oy - lo_y) * w;
        for ox in 0..=lo_x + hi_x {
            let t = trow + px + ox - lo_x;
            let u = srow + sx + ox - lo_x;
            if target[t] == Texel::Void || texel[u] != Texel::Known {
                continue;
            }
            let (a, b) = (rgb[t], rgb[u]);
            let (e0, e1, e2) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
            d += e0 * e0 + e1 * e1 + e2 * e2;
            compared += 1;
        }
        if d >= bound {
            return d;
        }
    }
    if compared == 0 {
        return f32::INFINITY;
    }
    if count > 0.0 && (compared as f32) < count {
        d *= count / compared as f32;
    }
    d
}

/// SplitMix64: small, fast, and a pure function of its seed.
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64) -> Rng {
        Rng(seed ^ 0x5851_F42D_4C95_7F2D)
    }

    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n` ≥ 1).
    pub(crate) fn below(&mut self, n: usize) -> usize {
        ((self.next() >> 11) as f64 / (1u64 << 53) as f64 * n as f64) as usize % n.max(1)
    }

    /// Uniform in `−r..=r`.
    fn span(&mut self, r: isize) -> isize {
        self.below(2 * r as usize + 1) as isize - r
    }
}

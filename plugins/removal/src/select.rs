//! A click's object, or a box's: the photo segmented around it, a starting mask the user then
//! corrects with the brush.
//!
//! GrabCut (Rother, Kolmogorov and Blake, "GrabCut: interactive foreground extraction using
//! iterated graph cuts", SIGGRAPH 2004): the object's and the background's colours are each a
//! mixture of five Gaussians; each pixel pays the negative log-likelihood of the mixture of the
//! side it is given, each pair of 8-neighbours on different sides pays
//! `γ / distance · exp(−β ‖Δcolour‖²)` (cheap across a strong edge), and a minimum cut
//! ([`crate::cut`]) finds the cheapest labelling. The mixtures are learnt again from the labels
//! and the cut repeated.
//!
//! * **A box** is GrabCut's own start: outside it is background, inside it starts as object.
//! * **A click** has no box, so it makes one: the pixels connected to the click by a colour like
//!   the click's (a flood fill, out to [`CLICK_REACH`] on the sphere) give the box, grown by
//!   [`CLICK_MARGIN`] of its size each way, and is then used as a box is; the window reaches
//!   [`CLICK_MARGIN`] further again, a ring of background for its mixture to learn from. The
//!   first object mixture is learnt from the flood, whose core is sure object, as the click
//!   itself is, and the object is the part connected to the click, its holes filled. An object of
//!   one colour (a wardrobe, a chair, a rug) is found whole; an object of many colours (a
//!   patterned quilt) only where its colour runs, and is better marked by a box.
//!
//! The photo is segmented at most [`WORK_WIDTH`] wide and the graph is over cells, at most
//! [`MAX_CELLS`] a side (a selection is a start, corrected by hand), wrapping in longitude so an
//! object across the panorama's seam is one object.

use pano::Plane;

use crate::cut::Network;

/// The photo is segmented at most this wide (pixels): ~0.35° a pixel, finer than a brush.
pub const WORK_WIDTH: u32 = 1024;
/// The most cells a side of the graph has (a minimum cut over 160 × 160 cells takes tens of
/// milliseconds).
pub const MAX_CELLS: u32 = 160;
/// The pairwise weight γ (Rother et al. use 50 for colours 0–255).
pub const GAMMA: f32 = 50.0;
/// Gaussians per colour mixture (Rother et al.).
pub const COMPONENTS: usize = 5;
/// Rounds of learning the mixtures and cutting (Rother et al. report convergence in a few).
pub const ROUNDS: usize = 4;
/// How far from a click its colour is followed, radians on the sphere (a bed seen from beside
/// it spans about this).
pub const CLICK_REACH: f32 = 60.0 * std::f32::consts::PI / 180.0;
/// A click's box grows by this share of its size each way, and the sure background lies as far
/// again beyond it.
pub const CLICK_MARGIN: f32 = 0.25;
/// The click's flood fill takes neighbours within this colour distance (0–255 units) of the
/// colour around the click, or 2.5 of its standard deviations when that is more (at most twice
/// this).
pub const FLOOD_TOLERANCE: f32 = 24.0;

/// What the user gave: a click, or a box's two corners, in the photo's pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Seed {
    Click { x: f32, y: f32 },
    Box { min: [f32; 2], max: [f32; 2] },
}

/// The object around `seed` in `photo`: a mask at the working size (`photo` shrunk to at most
/// [`WORK_WIDTH`] wide, same aspect); nothing when the seed lies outside the photo.
pub fn select(photo: &Plane<[u8; 3]>, seed: Seed) -> Plane<bool> {
    let (pw, ph) = photo.size();
    let scale = (f64::from(WORK_WIDTH) / f64::from(pw.max(1))).min(1.0);
    let (w, h) = (
        ((f64::from(pw) * scale).round() as u32).max(1),
        ((f64::from(ph) * scale).round() as u32).max(1),
    );
    let image = shrink(photo, w, h);
    let s = scale as f32;
    let mut out = Plane::filled(w, h, false);
    let (grabbed, window) = match seed {
        Seed::Click { x, y } => {
            let (cx, cy) = (x * s, y * s);
            if !(cx >= 0.0 && cy >= 0.0 && cx < w as f32 && cy < h as f32) {
                return out;
            }
            let (cx, cy) = (cx as u32, cy as u32);
            // The clicked colour's extent, in the reach's window.
            let reach = Window::around((w, h), cx, cy, CLICK_REACH);
            let colour = reach.colours(&image);
            let (cw, ch) = reach.cells();
            let click = reach.cell_of(cx, cy);
            let region = flood(&colour, cw, ch, click);
            let [i0, j0, i1, j1] = bounds(&region, cw);
            let step = reach.step as i64;
            let found = [
                reach.x0 + i0 as i64 * step,
                i64::from(reach.y0) + j0 as i64 * step,
                reach.x0 + (i1 as i64 + 1) * step,
                i64::from(reach.y0) + (j1 as i64 + 1) * step,
            ];
            // Neither the box nor its ring of background reaches past the reach.
            let limit = [
                reach.x0,
                i64::from(reach.y0),
                reach.x0 + i64::from(reach.width),
                i64::from(reach.y0 + reach.height),
            ];
            let within = |b: [i64; 4]| {
                [
                    b[0].max(limit[0]),
                    b[1].max(limit[1]),
                    b[2].min(limit[2]),
                    b[3].min(limit[3]),
                ]
            };
            let grown = within(widen(found, CLICK_MARGIN, (w, h)));
            let window = Window::enclosing(within(widen(grown, CLICK_MARGIN, (w, h))), (w, h));
            let (mut seen, mut sure) = (Plane::filled(w, h, false), Plane::filled(w, h, false));
            reach.paste(&region, &mut seen);
            reach.paste(&erode(&region, cw, ch), &mut sure);
            let start = Start {
                inside: grown,
                click: Some((cx, cy)),
                seen: Some((seen, sure)),
            };
            (window.grab(&image, &start), window)
        }
        Seed::Box { min, max } => {
            let corner = |v: f32| if v.is_finite() { v * s } else { f32::NAN };
            let (x0, x1) = (corner(min[0].min(max[0])), corner(min[0].max(max[0])));
            let (y0, y1) = (corner(min[1].min(max[1])), corner(min[1].max(max[1])));
            if !(x1 - x0 > 1.0 && y1 - y0 > 1.0) {
                return out;
            }
            let clamp = |v: f32, n: u32| v.clamp(0.0, n as f32) as i64;
            let inside = [
                clamp(x0, w),
                clamp(y0, h),
                clamp(x1.ceil(), w),
                clamp(y1.ceil(), h),
            ];
            if inside[2] <= inside[0] + 1 || inside[3] <= inside[1] + 1 {
                return out;
            }
            // The box and a margin of background around it (a tenth of its size).
            let window = Window::enclosing(widen(inside, 0.1, (w, h)), (w, h));
            let start = Start {
                inside,
                click: None,
                seen: None,
            };
            (window.grab(&image, &start), window)
        }
    };
    window.paste(&grabbed, &mut out);
    out
}

/// The box `[x0, y0, x1, y1)` (columns unwrapped) grown by `share` of its size each way, at
/// least 4 pixels; rows stay in the image, columns within one turn.
fn widen(b: [i64; 4], share: f32, (w, h): (u32, u32)) -> [i64; 4] {
    let mx = (((b[2] - b[0]) as f32 * share) as i64).max(4);
    let my = (((b[3] - b[1]) as f32 * share) as i64).max(4);
    let (mut x0, mut x1) = (b[0] - mx, b[2] + mx);
    if x1 - x0 > i64::from(w) {
        let centre = (b[0] + b[2]) / 2;
        (x0, x1) = (
            centre - i64::from(w) / 2,
            centre - i64::from(w) / 2 + i64::from(w),
        );
    }
    [x0, (b[1] - my).max(0), x1, (b[3] + my).min(i64::from(h))]
}

/// `photo` shrunk to `w × h` by area means, as colours 0–255.
fn shrink(photo: &Plane<[u8; 3]>, w: u32, h: u32) -> Plane<[f32; 3]> {
    let (pw, ph) = photo.size();
    let (fx, fy) = (pw as f32 / w as f32, ph as f32 / h as f32);
    Plane::from_fn(w, h, |x, y| {
        let (xa, ya) = ((x as f32 * fx) as u32, (y as f32 * fy) as u32);
        let xb = (((x + 1) as f32 * fx).ceil() as u32).clamp(xa + 1, pw);
        let yb = (((y + 1) as f32 * fy).ceil() as u32).clamp(ya + 1, ph);
        let mut sum = [0.0_f32; 3];
        for yy in ya..yb {
            for xx in xa..xb {
                let p = photo.get(xx, yy);
                for c in 0..3 {
                    sum[c] += f32::from(p[c]);
                }
            }
        }
        let n = ((xb - xa) * (yb - ya)) as f32;
        sum.map(|v| v / n)
    })
}

/// A rectangle of the working image, its columns unwrapped (`x0` may be negative, the image's
/// column is `x mod width`), cut in square cells of `step` pixels: the graph is over cells, at
/// most [`MAX_CELLS`] a side, so a large window costs no more than a small one.
#[derive(Clone, Copy, Debug)]
struct Window {
    x0: i64,
    y0: u32,
    width: u32,
    height: u32,
    image: (u32, u32),
    step: u32,
}

/// How the labels start: object inside the box `inside` (columns unwrapped as the window's),
/// background outside it; the working image's pixel clicked, which must be object, and what is
/// surely of the object's colours.
#[derive(Clone, Debug)]
struct Start {
    inside: [i64; 4],
    click: Option<(u32, u32)>,
    /// The working image's pixels the first object mixture is learnt from (when not the
    /// box's), and those inside them that are surely object.
    seen: Option<(Plane<bool>, Plane<bool>)>,
}

/// A cell's part in the cut.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Hard {
    Object,
    Background,
    Free,
}

impl Window {
    /// The window over the box `[x0, y0, x1, y1)` of the working image `image`.
    fn enclosing(b: [i64; 4], image: (u32, u32)) -> Window {
        let width = (b[2] - b[0]).clamp(1, i64::from(image.0)) as u32;
        let (y0, y1) = (b[1].max(0) as u32, (b[3].min(i64::from(image.1))) as u32);
        let height = y1.saturating_sub(y0).max(1);
        Window {
            x0: b[0],
            y0,
            width,
            height,
            image,
            step: width.max(height).div_ceil(MAX_CELLS).max(1),
        }
    }

    /// The window of half-angle `half` around `(cx, cy)`: `half` of latitude up and down, and
    /// as many pixels across as `half` of great circle spans at the click's latitude.
    fn around(image: (u32, u32), cx: u32, cy: u32, half: f32) -> Window {
        let (w, h) = image;
        let per_radian_y = h as f32 / std::f32::consts::PI;
        let latitude = (0.5 - (cy as f32 + 0.5) / h as f32) * std::f32::consts::PI;
        let stretch = 1.0 / latitude.cos().max(0.25);
        let hx = (half * per_radian_y * stretch).ceil() as i64;
        let hy = (half * per_radian_y).ceil() as i64;
        let (cx, cy) = (i64::from(cx), i64::from(cy));
        let x0 = if 2 * hx + 1 >= i64::from(w) {
            cx - i64::from(w) / 2
        } else {
            cx - hx
        };
        Window::enclosing([x0, cy - hy, x0 + 2 * hx + 1, cy + hy + 1], image)
    }

    fn is_whole(&self) -> bool {
        self.width >= self.image.0
    }

    fn cells(&self) -> (usize, usize) {
        (
            self.width.div_ceil(self.step) as usize,
            self.height.div_ceil(self.step) as usize,
        )
    }

    /// The cell of the working image's pixel `(x, y)` (inside the window).
    fn cell_of(&self, x: u32, y: u32) -> usize {
        let i = (i64::from(x) - self.x0).rem_euclid(i64::from(self.image.0)) as u32 / self.step;
        let j = y.saturating_sub(self.y0) / self.step;
        (j as usize) * self.cells().0 + i as usize
    }

    /// The working image's pixels of the window: column, row, cell, and the column unwrapped.
    fn pixels(&self) -> impl Iterator<Item = (u32, u32, usize, i64)> + '_ {
        let cw = self.cells().0;
        (0..self.height).flat_map(move |j| {
            (0..self.width).map(move |i| {
                let unwrapped = self.x0 + i64::from(i);
                let x = unwrapped.rem_euclid(i64::from(self.image.0)) as u32;
                let cell = (j / self.step) as usize * cw + (i / self.step) as usize;
                (x, self.y0 + j, cell, unwrapped)
            })
        })
    }

    /// The mean colour of each cell.
    fn colours(&self, image: &Plane<[f32; 3]>) -> Vec<[f32; 3]> {
        let (w, h) = self.cells();
        let mut sums = vec![[0.0_f32; 4]; w * h];
        for (x, y, cell, _) in self.pixels() {
            let c = image.get(x, y);
            let s = &mut sums[cell];
            *s = [s[0] + c[0], s[1] + c[1], s[2] + c[2], s[3] + 1.0];
        }
        sums.iter()
            .map(|s| [s[0], s[1], s[2]].map(|v| v / s[3].max(1.0)))
            .collect()
    }

    /// Whether cell `(i, j)` lies on a border that is not the image's own edge (the top and
    /// bottom rows of the photo are the poles; a window as wide as the photo wraps).
    fn on_border(&self, i: usize, j: usize) -> bool {
        let (cw, ch) = self.cells();
        let sides = !self.is_whole() && (i == 0 || i + 1 == cw);
        let top = j == 0 && self.y0 > 0;
        let bottom = j + 1 == ch && self.y0 + self.height < self.image.1;
        sides || top || bottom
    }

    /// Copies the window's object cells into `out` (the working image's mask).
    fn paste(&self, object: &[bool], out: &mut Plane<bool>) {
        for (x, y, cell, _) in self.pixels() {
            if object[cell] {
                out.set(x, y, true);
            }
        }
    }

    /// GrabCut in the window: the object's cells.
    fn grab(&self, image: &Plane<[f32; 3]>, start: &Start) -> Vec<bool> {
        let (w, h) = self.cells();
        let colour = self.colours(image);
        let b = start.inside;
        let mut inside = vec![false; w * h];
        for (_, y, cell, x) in self.pixels() {
            if x >= b[0] && x < b[2] && i64::from(y) >= b[1] && i64::from(y) < b[3] {
                inside[cell] = true;
            }
        }
        let mut hard: Vec<Hard> = (0..w * h)
            .map(|p| {
                if self.on_border(p % w, p / w) || !inside[p] {
                    Hard::Background
                } else {
                    Hard::Free
                }
            })
            .collect();
        let click = start.click.map(|(x, y)| self.cell_of(x, y));
        if let Some(c) = click {
            hard[c] = Hard::Object;
        }
        let pairs = Pairs::new(&colour, w, h);
        let mut learn = inside.clone();
        if let Some((seen, sure)) = &start.seen {
            learn.fill(false);
            for (x, y, cell, _) in self.pixels() {
                learn[cell] |= seen.get(x, y);
                if sure.get(x, y) && hard[cell] == Hard::Free {
                    hard[cell] = Hard::Object;
                }
            }
        }
        let mut labels = inside;
        for _ in 0..ROUNDS {
            // The sure background is background however the cut went.
            let outside: Vec<bool> = labels
                .iter()
                .zip(&hard)
                .map(|(&l, &part)| !l || part == Hard::Background)
                .collect();
            let object = Mixture::learn(&colour, &learn);
            let background = Mixture::learn(&colour, &outside);
            let (Some(object), Some(background)) = (object, background) else {
                break;
            };
            let next = cut(&colour, &hard, &pairs, &object, &background);
            let changed = next.iter().zip(&labels).filter(|(a, b)| a != b).count();
            labels = next;
            learn.clone_from(&labels);
            if changed * 1000 <= w * h {
                break;
            }
        }
        match click {
            Some(c) => without_holes(&connected(&labels, w, h, c), w, h),
            None => labels,
        }
    }
}

/// `region` (a grid `w × h`) less its cells next to one outside it or on the grid's edge.
fn erode(region: &[bool], w: usize, h: usize) -> Vec<bool> {
    (0..w * h)
        .map(|p| {
            let (x, y) = (p % w, p / w);
            region[p]
                && x > 0
                && y > 0
                && x + 1 < w
                && y + 1 < h
                && [p - 1, p + 1, p - w, p + w].iter().all(|&q| region[q])
        })
        .collect()
}

/// The bounding cells `[i0, j0, i1, j1]` (inclusive) of `region`, a grid `w` wide that holds
/// at least one marked cell.
fn bounds(region: &[bool], w: usize) -> [usize; 4] {
    let (mut lo, mut hi) = ([usize::MAX; 2], [0; 2]);
    for (p, _) in region.iter().enumerate().filter(|(_, r)| **r) {
        let (x, y) = (p % w, p / w);
        lo = [lo[0].min(x), lo[1].min(y)];
        hi = [hi[0].max(x), hi[1].max(y)];
    }
    [lo[0].min(hi[0]), lo[1].min(hi[1]), hi[0], hi[1]]
}

/// The pixels connected to `click` (4-neighbours) whose colour is within the tolerance of the
/// colour around it.
fn flood(colour: &[[f32; 3]], w: usize, h: usize, click: usize) -> Vec<bool> {
    let (cx, cy) = (click % w, click / w);
    let mut near = Vec::new();
    for j in cy.saturating_sub(2)..(cy + 3).min(h) {
        for i in cx.saturating_sub(2)..(cx + 3).min(w) {
            near.push(colour[j * w + i]);
        }
    }
    let mean = mean_of(&near);
    let spread = (near.iter().map(|c| distance2(c, &mean)).sum::<f32>() / near.len() as f32).sqrt();
    let tolerance2 = (2.5 * spread)
        .clamp(FLOOD_TOLERANCE, 2.0 * FLOOD_TOLERANCE)
        .powi(2);
    grow_from(vec![click], w, h, |q| {
        distance2(&colour[q], &mean) <= tolerance2
    })
}

/// The cells of a grid `w × h` reached from `seeds` through 4-neighbours that `takes`.
fn grow_from(seeds: Vec<usize>, w: usize, h: usize, takes: impl Fn(usize) -> bool) -> Vec<bool> {
    let mut reached = vec![false; w * h];
    for &p in &seeds {
        reached[p] = true;
    }
    let mut stack = seeds;
    while let Some(p) = stack.pop() {
        let (x, y) = (p % w, p / w);
        let around = [
            (x > 0).then(|| p - 1),
            (x + 1 < w).then(|| p + 1),
            (y > 0).then(|| p - w),
            (y + 1 < h).then(|| p + w),
        ];
        for q in around.into_iter().flatten() {
            if !reached[q] && takes(q) {
                reached[q] = true;
                stack.push(q);
            }
        }
    }
    reached
}

/// `object` (a grid `w × h`) with its holes filled: what the background cannot reach from the
/// grid's edge (the gap between cushions, a dark seat inside a light frame) goes with it.
fn without_holes(object: &[bool], w: usize, h: usize) -> Vec<bool> {
    let edge: Vec<usize> = (0..w * h)
        .filter(|&p| {
            let (x, y) = (p % w, p / w);
            !object[p] && (x == 0 || y == 0 || x + 1 == w || y + 1 == h)
        })
        .collect();
    let outside = grow_from(edge, w, h, |q| !object[q]);
    outside.iter().map(|&o| !o).collect()
}

/// The part of `labels` connected (8-neighbours) to pixel `from`.
fn connected(labels: &[bool], w: usize, h: usize, from: usize) -> Vec<bool> {
    let mut kept = vec![false; w * h];
    if !labels[from] {
        return kept;
    }
    kept[from] = true;
    let mut stack = vec![from];
    while let Some(p) = stack.pop() {
        let (x, y) = ((p % w) as i64, (p / w) as i64);
        for (dx, dy) in NEIGHBOURS_8 {
            let (nx, ny) = (x + dx, y + dy);
            if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                continue;
            }
            let q = ny as usize * w + nx as usize;
            if labels[q] && !kept[q] {
                kept[q] = true;
                stack.push(q);
            }
        }
    }
    kept
}

const NEIGHBOURS_8: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// The pairwise costs: for each pixel, to its right, lower-left, lower and lower-right
/// neighbours (each undirected pair once).
struct Pairs {
    /// `(a, b, weight)`.
    edges: Vec<(u32, u32, f32)>,
}

impl Pairs {
    fn new(colour: &[[f32; 3]], w: usize, h: usize) -> Pairs {
        let offsets: [(i64, i64, f32); 4] = [
            (1, 0, 1.0),
            (-1, 1, std::f32::consts::FRAC_1_SQRT_2),
            (0, 1, 1.0),
            (1, 1, std::f32::consts::FRAC_1_SQRT_2),
        ];
        let mut raw = Vec::with_capacity(4 * w * h);
        for y in 0..h as i64 {
            for x in 0..w as i64 {
                for (dx, dy, weight) in offsets {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let (a, b) = ((y * w as i64 + x) as usize, (ny * w as i64 + nx) as usize);
                    raw.push((
                        a as u32,
                        b as u32,
                        weight,
                        distance2(&colour[a], &colour[b]),
                    ));
                }
            }
        }
        // β = 1 / (2 ⟨‖Δz‖²⟩) (Rother et al., eq. 5); an image without contrast gets β = 0.
        let mean = raw.iter().map(|r| f64::from(r.3)).sum::<f64>() / raw.len().max(1) as f64;
        let beta = if mean > 1e-9 {
            (0.5 / mean) as f32
        } else {
            0.0
        };
        Pairs {
            edges: raw
                .into_iter()
                .map(|(a, b, weight, d2)| (a, b, GAMMA * weight * (-beta * d2).exp()))
                .collect(),
        }
    }
}

/// The labelling of least cost: object where `true`.
fn cut(
    colour: &[[f32; 3]],
    hard: &[Hard],
    pairs: &Pairs,
    object: &Mixture,
    background: &Mixture,
) -> Vec<bool> {
    let n = colour.len();
    let mut net = Network::new(n);
    let (s, t) = (net.source(), net.sink());
    // A hard pixel's terminal edge costs more than all its pairs could save (8 γ) plus any
    // data cost.
    let mut data = Vec::with_capacity(n);
    for c in colour {
        data.push((background.cost(c), object.cost(c)));
    }
    let most = data.iter().map(|&(b, o)| b.max(o)).fold(0.0_f32, f32::max);
    let sure = 8.0 * GAMMA + most + 1.0;
    for (p, (&(to_background, to_object), part)) in data.iter().zip(hard).enumerate() {
        // Cutting s → p labels p background (it pays the background's cost); p → t, object.
        let (source_cap, sink_cap) = match part {
            Hard::Object => (sure, 0.0),
            Hard::Background => (0.0, sure),
            Hard::Free => (to_background, to_object),
        };
        net.connect(s, p, source_cap, 0.0);
        net.connect(p, t, sink_cap, 0.0);
    }
    for &(a, b, weight) in &pairs.edges {
        net.connect(a as usize, b as usize, weight, weight);
    }
    net.min_cut().1
}

/// A mixture of Gaussians over colours.
#[derive(Clone, Debug)]
struct Mixture {
    /// Each component's `ln weight − ½ ln det Σ` and its inverse covariance, mean.
    components: Vec<(f32, [[f32; 3]; 3], [f32; 3])>,
}

/// Added to each covariance's diagonal (0–255 units²): noise-free flat colours stay finite.
const COVARIANCE_FLOOR: f32 = 4.0;

impl Mixture {
    /// Learns the mixture of the `members`: k-means (farthest-point start, a few
    /// Lloyd rounds) on at most 4 000 of them, then each cluster's weight, mean and covariance.
    /// `None` when there are none.
    fn learn(colour: &[[f32; 3]], members: &[bool]) -> Option<Mixture> {
        let members: Vec<[f32; 3]> = colour
            .iter()
            .zip(members)
            .filter(|&(_, &m)| m)
            .map(|(c, _)| *c)
            .collect();
        if members.is_empty() {
            return None;
        }
        let stride = members.len().div_ceil(4000);
        let samples: Vec<[f32; 3]> = members.iter().step_by(stride).copied().collect();
        let mut centres = vec![mean_of(&samples)];
        while centres.len() < COMPONENTS.min(samples.len()) {
            let farthest = samples
                .iter()
                .max_by(|a, b| nearest(a, &centres).1.total_cmp(&nearest(b, &centres).1))
                .copied()
                .unwrap_or(centres[0]);
            centres.push(farthest);
        }
        let mut assigned = vec![0; samples.len()];
        for _ in 0..4 {
            for (a, c) in assigned.iter_mut().zip(&samples) {
                *a = nearest(c, &centres).0;
            }
            for (k, centre) in centres.iter_mut().enumerate() {
                let own: Vec<[f32; 3]> = samples
                    .iter()
                    .zip(&assigned)
                    .filter(|&(_, &a)| a == k)
                    .map(|(c, _)| *c)
                    .collect();
                if !own.is_empty() {
                    *centre = mean_of(&own);
                }
            }
        }
        let mut components = Vec::new();
        for (k, centre) in centres.iter().enumerate() {
            let own: Vec<&[f32; 3]> = samples
                .iter()
                .zip(&assigned)
                .filter(|&(_, &a)| a == k)
                .map(|(c, _)| c)
                .collect();
            if own.is_empty() {
                continue;
            }
            let mut cov = [[0.0_f32; 3]; 3];
            for c in &own {
                for (r, row) in cov.iter_mut().enumerate() {
                    for (q, v) in row.iter_mut().enumerate() {
                        *v += (c[r] - centre[r]) * (c[q] - centre[q]);
                    }
                }
            }
            for (r, row) in cov.iter_mut().enumerate() {
                for v in row.iter_mut() {
                    *v /= own.len() as f32;
                }
                row[r] += COVARIANCE_FLOOR;
            }
            let (inverse, det) = invert(&cov);
            let weight = own.len() as f32 / samples.len() as f32;
            components.push((weight.ln() - 0.5 * det.ln(), inverse, *centre));
        }
        Some(Mixture { components })
    }

    /// `−ln p(colour)`, up to a constant shared by both mixtures.
    fn cost(&self, colour: &[f32; 3]) -> f32 {
        // Log-sum-exp over the components, stable for far-off colours.
        let terms: Vec<f32> = self
            .components
            .iter()
            .map(|(log_norm, inverse, mean)| {
                let d = [
                    colour[0] - mean[0],
                    colour[1] - mean[1],
                    colour[2] - mean[2],
                ];
                let mut q = 0.0;
                for r in 0..3 {
                    for c in 0..3 {
                        q += d[r] * inverse[r][c] * d[c];
                    }
                }
                log_norm - 0.5 * q
            })
            .collect();
        let top = terms.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let sum: f32 = terms.iter().map(|t| (t - top).exp()).sum();
        let cost = -(top + sum.ln());
        if cost.is_finite() { cost.max(0.0) } else { 0.0 }
    }
}

/// The inverse and determinant of a symmetric positive-definite 3×3 matrix.
fn invert(m: &[[f32; 3]; 3]) -> ([[f32; 3]; 3], f32) {
    let c = |r: usize, q: usize| {
        let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
        let (q1, q2) = ((q + 1) % 3, (q + 2) % 3);
        m[r1][q1] * m[r2][q2] - m[r1][q2] * m[r2][q1]
    };
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    let det = det.max(f32::MIN_POSITIVE);
    let mut inverse = [[0.0; 3]; 3];
    for (r, row) in inverse.iter_mut().enumerate() {
        for (q, v) in row.iter_mut().enumerate() {
            *v = c(q, r) / det;
        }
    }
    (inverse, det)
}

fn mean_of(colours: &[[f32; 3]]) -> [f32; 3] {
    let mut sum = [0.0_f64; 3];
    for c in colours {
        for k in 0..3 {
            sum[k] += f64::from(c[k]);
        }
    }
    let n = colours.len().max(1) as f64;
    sum.map(|v| (v / n) as f32)
}

fn distance2(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// The index of the centre nearest `c`, and its squared distance.
fn nearest(c: &[f32; 3], centres: &[[f32; 3]]) -> (usize, f32) {
    centres
        .iter()
        .enumerate()
        .map(|(k, m)| (k, distance2(c, m)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1024 × 512 panorama: a wall of two-tone stripes with noise, and an object (a
    /// brown ellipse with lighter cushions) centred at `(cx, cy)`, half-sizes `(rx, ry)`,
    /// wrapping in longitude. Returns the photo and the truth.
    fn room(cx: f32, cy: f32, rx: f32, ry: f32) -> (Plane<[u8; 3]>, Plane<bool>) {
        let (w, h) = (1024, 512);
        let noise = |x: u32, y: u32| {
            let v = (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663)) % 17;
            v as i32 - 8
        };
        let inside = |x: u32, y: u32| {
            let dx = (x as f32 - cx + w as f32 / 2.0).rem_euclid(w as f32) - w as f32 / 2.0;
            let dy = y as f32 - cy;
            (dx / rx).powi(2) + (dy / ry).powi(2) <= 1.0
        };
        let photo = Plane::from_fn(w, h, |x, y| {
            let n = noise(x, y);
            let base: [i32; 3] = if inside(x, y) {
                let dx = (x as f32 - cx + w as f32 / 2.0).rem_euclid(w as f32) - w as f32 / 2.0;
                if dx.abs() < rx * 0.3 && (y as f32) < cy {
                    [200, 180, 150]
                } else {
                    [120, 70, 40]
                }
            } else if (y / 12) % 2 == 0 {
                [210, 210, 200]
            } else {
                [170, 175, 180]
            };
            base.map(|v| (v + n).clamp(0, 255) as u8)
        });
        (photo, Plane::from_fn(w, h, inside))
    }

    fn iou(a: &Plane<bool>, b: &Plane<bool>) -> f64 {
        let both = a
            .data()
            .iter()
            .zip(b.data())
            .filter(|(x, y)| **x && **y)
            .count();
        let any = a
            .data()
            .iter()
            .zip(b.data())
            .filter(|(x, y)| **x || **y)
            .count();
        both as f64 / any.max(1) as f64
    }

    #[test]
    fn a_click_on_an_object_selects_it() {
        let (photo, truth) = room(400.0, 300.0, 60.0, 40.0);
        let got = select(&photo, Seed::Click { x: 400.0, y: 320.0 });
        let score = iou(&got, &truth);
        assert!(score > 0.9, "IoU {score:.3}");
    }

    /// A large object of one colour, much larger than the colour patch around the click.
    #[test]
    fn a_click_on_a_large_object_of_one_colour_selects_all_of_it() {
        let (photo, truth) = room(500.0, 360.0, 200.0, 90.0);
        let plain = Plane::from_fn(1024, 512, |x, y| {
            if truth.get(x, y) {
                let n = ((x * 7 + y * 13) % 17) as u8;
                [112 + n, 62 + n, 32 + n]
            } else {
                photo.get(x, y)
            }
        });
        let got = select(&plain, Seed::Click { x: 450.0, y: 400.0 });
        let score = iou(&got, &truth);
        assert!(score > 0.9, "IoU {score:.3}");
    }

    /// An object across the seam is one object, from a click on either side.
    #[test]
    fn an_object_across_the_seam_is_selected_on_both_sides() {
        let (photo, truth) = room(5.0, 280.0, 50.0, 40.0);
        for x in [20.0, 1010.0] {
            let got = select(&photo, Seed::Click { x, y: 300.0 });
            let score = iou(&got, &truth);
            assert!(score > 0.85, "click at {x}: IoU {score:.3}");
            assert!(got.get(1020, 280) && got.get(30, 280));
        }
    }

    #[test]
    fn a_box_around_an_object_selects_it() {
        let (photo, truth) = room(600.0, 250.0, 70.0, 50.0);
        let got = select(
            &photo,
            Seed::Box {
                min: [520.0, 190.0],
                max: [680.0, 310.0],
            },
        );
        let score = iou(&got, &truth);
        assert!(score > 0.9, "IoU {score:.3}");
    }

    /// The photo is segmented at the working width; the selection has that size, and a seed
    /// in full-size pixels lands on the same object.
    #[test]
    fn a_large_photo_is_segmented_at_the_working_width() {
        let (small, truth) = room(400.0, 300.0, 60.0, 40.0);
        let photo = Plane::from_fn(2048, 1024, |x, y| small.get(x / 2, y / 2));
        let got = select(&photo, Seed::Click { x: 800.0, y: 640.0 });
        assert_eq!(got.size(), (WORK_WIDTH, WORK_WIDTH / 2));
        assert!(iou(&got, &truth) > 0.9);
    }

    /// Black, saturated and flat photos, clicks at the poles, at the seam and outside the
    /// photo, and empty or inverted boxes: no panic, a mask of the working size, nothing
    /// outside the photo.
    #[test]
    fn degenerate_photos_and_seeds_give_a_mask_without_panicking() {
        for value in [0u8, 255, 128] {
            let photo = Plane::filled(512, 256, [value; 3]);
            for seed in [
                Seed::Click { x: 0.0, y: 0.0 },
                Seed::Click { x: 511.9, y: 255.9 },
                Seed::Click { x: 256.0, y: 128.0 },
                Seed::Box {
                    min: [300.0, 200.0],
                    max: [100.0, 20.0],
                },
            ] {
                let got = select(&photo, seed);
                assert_eq!(got.size(), (512, 256));
            }
        }
        let (photo, _) = room(400.0, 300.0, 60.0, 40.0);
        for seed in [
            Seed::Click { x: -1.0, y: 10.0 },
            Seed::Click {
                x: f32::NAN,
                y: 10.0,
            },
            Seed::Click { x: 10.0, y: 4000.0 },
            Seed::Box {
                min: [10.0, 10.0],
                max: [10.5, 300.0],
            },
        ] {
            let got = select(&photo, seed);
            assert!(
                got.data().iter().all(|&m| !m),
                "{seed:?} selected something"
            );
        }
    }
}

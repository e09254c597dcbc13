//! The image a fill works on: colour per texel and what each texel is (void, known, a hole),
//! with the small grid tools the fill, the blend and the shadow lift share.

/// What a texel of a canvas is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Texel {
    /// Not part of the image (outside the plane, or hidden from the camera): neither filled nor
    /// a source.
    Void,
    /// Seen in the photo: a source.
    Known,
    /// To fill.
    Hole,
}

/// An image with holes: `rgb` (any units; the product uses sRGB values 0–255), row-major.
#[derive(Clone, Debug)]
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<[f32; 3]>,
    pub texel: Vec<Texel>,
    /// Sources may lie at most this many rows above or below their target (`None`: anywhere).
    /// A canvas with it is one whose rows are heights (the walls' strip).
    pub max_row_shift: Option<usize>,
    /// What a source's rows away from its target cost: a source `dy` rows off compares as if
    /// each of its patch's values differed by `row_cost · dy` more (`None`: nothing), so a
    /// patch stays at its height where one there matches, and comes from higher up where
    /// nothing at its height does.
    pub row_cost: Option<f32>,
    /// The scale, texels, above which a change across the canvas is light rather than texture
    /// (`None`: copy patches as they are). With it, a copied patch keeps its texture but takes
    /// the light of where it lands: the known image's light (its known-weighted blur at this
    /// scale) continued smoothly into the holes from their border.
    pub light_scale: Option<f32>,
    /// Known texels sharp enough to be sources (`None`: all of them); ignored when fewer than
    /// `fill::MIN_SOURCES` patches would be left.
    pub sharp: Option<Vec<bool>>,
}

impl Canvas {
    /// A canvas of `width × height` void texels.
    pub fn void(width: usize, height: usize) -> Canvas {
        Canvas {
            width,
            height,
            rgb: vec![[0.0; 3]; width * height],
            texel: vec![Texel::Void; width * height],
            max_row_shift: None,
            row_cost: None,
            light_scale: None,
            sharp: None,
        }
    }

    pub fn holes(&self) -> usize {
        self.texel.iter().filter(|&&t| t == Texel::Hole).count()
    }

    /// The 4-neighbours of texel `i` that lie inside the canvas.
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> {
        let (w, h) = (self.width, self.height);
        let (x, y) = (i % w, i / w);
        [
            (x > 0).then(|| i - 1),
            (x + 1 < w).then(|| i + 1),
            (y > 0).then(|| i - w),
            (y + 1 < h).then(|| i + w),
        ]
        .into_iter()
        .flatten()
    }

    /// Whether texel `i` is known with a hole among its 4-neighbours: the border a fill meets.
    pub fn on_border(&self, i: usize) -> bool {
        self.texel[i] == Texel::Known && self.neighbours(i).any(|j| self.texel[j] == Texel::Hole)
    }
}

/// The texels (indices, row-major in a `width × height` grid) of the 2 × 2 block under texel
/// `(x, y)` of the grid half its size; fewer at an odd edge.
pub(crate) fn children(
    width: usize,
    height: usize,
    x: usize,
    y: usize,
) -> impl Iterator<Item = usize> {
    [(0, 0), (1, 0), (0, 1), (1, 1)]
        .into_iter()
        .map(move |(dx, dy)| (2 * x + dx, 2 * y + dy))
        .filter(move |&(cx, cy)| cx < width && cy < height)
        .map(move |(cx, cy)| cy * width + cx)
}

/// `acc += weight · v`, per channel.
#[inline]
pub(crate) fn add_scaled(acc: &mut [f32; 3], v: [f32; 3], weight: f32) {
    for (a, b) in acc.iter_mut().zip(v) {
        *a += weight * b;
    }
}

/// One box-filter pass of half-width `radius` along lines of `len` texels (`step` apart within
/// a line, `stride` between lines), edges clamped to the line; each texel carries `N` sums.
pub(crate) fn box_pass<const N: usize>(
    acc: &mut [[f32; N]],
    len: usize,
    lines: usize,
    radius: usize,
    step: usize,
    stride: usize,
) {
    let mut prefix = vec![[0.0f32; N]; len + 1];
    for l in 0..lines {
        for k in 0..len {
            let v = acc[l * stride + k * step];
            for j in 0..N {
                prefix[k + 1][j] = prefix[k][j] + v[j];
            }
        }
        for k in 0..len {
            let (a, b) = (k.saturating_sub(radius), (k + radius + 1).min(len));
            let o = &mut acc[l * stride + k * step];
            for j in 0..N {
                o[j] = (prefix[b][j] - prefix[a][j]) / (b - a) as f32;
            }
        }
    }
}

/// Chamfer distance (texels: steps of 1 along rows and columns, `diagonal` across) from every
/// texel to the nearest texel whose kind `seed` accepts; infinite when there is none.
pub(crate) fn chamfer(c: &Canvas, seed: impl Fn(Texel) -> bool, diagonal: f32) -> Vec<f32> {
    let (w, h) = (c.width, c.height);
    let mut d: Vec<f32> = c
        .texel
        .iter()
        .map(|&t| if seed(t) { 0.0 } else { f32::INFINITY })
        .collect();
    let steps: [(isize, isize, f32); 4] = [
        (-1, 0, 1.0),
        (0, -1, 1.0),
        (-1, -1, diagonal),
        (1, -1, diagonal),
    ];
    for pass in 0..2 {
        for k in 0..w * h {
            let i = if pass == 0 { k } else { w * h - 1 - k };
            let (x, y) = ((i % w) as isize, (i / w) as isize);
            let sign = if pass == 0 { 1 } else { -1 };
            let mut v = d[i];
            for &(dx, dy, cost) in &steps {
                let (nx, ny) = (x + sign * dx, y + sign * dy);
                if nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h {
                    v = v.min(d[ny as usize * w + nx as usize] + cost);
                }
            }
            d[i] = v;
        }
    }
    d
}

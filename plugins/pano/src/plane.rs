//! A [`Plane`] is one signal of a panorama: a row-major `width × height` grid of values, row 0 at
//! the top (the zenith of an equirectangular image). Depth is a `Plane<f32>`, normals a
//! `Plane<Vec3>`, labels a `Plane<u8>`, 8-bit colour a `Plane<[u8; 3]>`.

/// A row-major image of `T`. Invariant: `data.len() == width * height`.
#[derive(Clone, Debug, PartialEq)]
pub struct Plane<T> {
    width: u32,
    height: u32,
    data: Vec<T>,
}

impl<T: Copy> Plane<T> {
    /// A plane filled with `value`.
    pub fn filled(width: u32, height: u32, value: T) -> Self {
        Plane {
            width,
            height,
            data: vec![value; width as usize * height as usize],
        }
    }

    /// A plane whose pixel `(x, y)` is `f(x, y)`.
    pub fn from_fn(width: u32, height: u32, mut f: impl FnMut(u32, u32) -> T) -> Self {
        let mut data = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            for x in 0..width {
                data.push(f(x, y));
            }
        }
        Plane {
            width,
            height,
            data,
        }
    }

    /// Wraps row-major `data`; `None` when its length is not `width × height`.
    pub fn from_vec(width: u32, height: u32, data: Vec<T>) -> Option<Self> {
        (data.len() == width as usize * height as usize).then_some(Plane {
            width,
            height,
            data,
        })
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The value at `(x, y)`. Panics when out of bounds, like slice indexing: callers index with
    /// coordinates they derived from this plane's size.
    pub fn get(&self, x: u32, y: u32) -> T {
        self.data[self.index(x, y)]
    }

    /// The value of the pixel that covers pixel `(x, y)` of a `width × height` grid over the
    /// same picture (the nearest, by proportion): a plane of another size read as if it had that
    /// one. Panics when `(x, y)` is outside that grid.
    pub fn get_scaled(&self, x: u32, y: u32, (width, height): (u32, u32)) -> T {
        self.get(
            ((u64::from(x) * u64::from(self.width)) / u64::from(width)) as u32,
            ((u64::from(y) * u64::from(self.height)) / u64::from(height)) as u32,
        )
    }

    pub fn set(&mut self, x: u32, y: u32, value: T) {
        let i = self.index(x, y);
        self.data[i] = value;
    }

    pub fn data(&self) -> &[T] {
        &self.data
    }

    pub fn data_mut(&mut self) -> &mut [T] {
        &mut self.data
    }

    pub fn into_vec(self) -> Vec<T> {
        self.data
    }

    /// A plane of the same size with `f` applied to every value.
    pub fn map<U: Copy>(&self, f: impl FnMut(&T) -> U) -> Plane<U> {
        Plane {
            width: self.width,
            height: self.height,
            data: self.data.iter().map(f).collect(),
        }
    }

    fn index(&self, x: u32, y: u32) -> usize {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside a {}×{} plane",
            self.width,
            self.height
        );
        y as usize * self.width as usize + x as usize
    }
}

#[cfg(test)]
mod tests {
    use super::Plane;

    #[test]
    fn a_plane_of_another_size_is_read_at_the_pixel_covering_each() {
        // 4 × 2, each pixel its index.
        let p = Plane::from_fn(4, 2, |x, y| y * 4 + x);
        // Read as 8 × 4: each pixel twice along each axis.
        let up: Vec<u32> = (0..4)
            .flat_map(|y| (0..8).map(move |x| (x, y)))
            .map(|(x, y)| p.get_scaled(x, y, (8, 4)))
            .collect();
        assert_eq!(&up[..8], &[0, 0, 1, 1, 2, 2, 3, 3]);
        assert_eq!(&up[16..24], &[4, 4, 5, 5, 6, 6, 7, 7]);
        // Read as 2 × 1: the top-left pixel of each 2 × 2 block; at its own size, itself.
        assert_eq!(
            [p.get_scaled(0, 0, (2, 1)), p.get_scaled(1, 0, (2, 1))],
            [0, 2]
        );
        assert_eq!(p.get_scaled(3, 1, (4, 2)), 7);
    }
}

//! The OpenEXR writer of `approx.exr`.
//!
//! **approx.exr** holds half floats (linear R, G, B, scan lines RLE-compressed, a block a row),
//! written here directly in the OpenEXR file layout rather than through the `exr` crate, whose
//! writer takes 1.7 times as long even with its parallel compression (180 against 106 ms at
//! 4096×2048, `exr_writers_at_4096x2048`, crate README): half precision (11 significant bits, relative error
//! ≤ 4.9e-4) is OpenEXR's native pixel type and finer than the 8-bit preview by a factor of eight
//! at mid grey; the fitted model itself is no better than about 5 % (its RMSE). Each row is
//! compressed by the thread that renders it ([`exr_rle_block`], called by
//! [`super::render_and_measure`]). RLE is OpenEXR's cheapest
//! lossless compression: the model is smooth, so a 4096×2048 file shrinks to about a third
//! (18 MB, not 50 MB), and the time it takes is won back in writing (crate README).

/// A single-part scan-line OpenEXR file of `B, G, R` half channels, `w × h`, RLE-compressed
/// (compression 1), one block a row, in pieces: the header with the offset table, then the rows'
/// blocks (each from [`exr_rle_block`]) in order, as they are (not copied into one buffer).
pub(crate) fn exr_file(w: u32, h: u32, blocks: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
    let mut head = exr_header(w, h);
    let mut offset = head.len() + 8 * blocks.len();
    for block in &blocks {
        head.extend_from_slice(&(offset as u64).to_le_bytes());
        offset += block.len();
    }
    std::iter::once(head).chain(blocks).collect()
}

/// Row `y`'s OpenEXR block into `out` (cleared first): `y`, the byte count, the data. `split` is
/// the row's B, G, R half planes byte-split (every low byte, then every high byte), the
/// reordering of OpenEXR's RLE compression, and is used as scratch. The data is that compression:
/// the split bytes as differences of neighbours plus 128, in runs (a count `n − 1` in 2..=127,
/// then the byte repeated `n` times) and literal groups (`−n`, then the `n` bytes); or, where that
/// would not be smaller, the halves as they are (little-endian planes), which is how OpenEXR
/// readers tell the two apart. The fitted model is smooth, so the high bytes barely change along
/// a row: a 4096×2048 file is about a third of its uncompressed size.
pub(crate) fn exr_rle_block(y: usize, split: &mut [u8], out: &mut Vec<u8>) {
    let n = split.len();
    // Differences in place (each byte less the one before it, as it was).
    let mut before = split.first().copied().unwrap_or(0);
    for v in split.iter_mut().skip(1) {
        let now = *v;
        *v = now.wrapping_sub(before).wrapping_add(128);
        before = now;
    }
    out.clear();
    out.reserve(8 + n + n / 127 + 1);
    out.extend_from_slice(&(y as i32).to_le_bytes());
    out.extend_from_slice(&[0; 4]);
    rle_tokens(split, out);
    if out.len() - 8 >= n {
        // Not smaller: the bytes back from their differences, stored as they are.
        let mut sum = split.first().copied().unwrap_or(0);
        for v in split.iter_mut().skip(1) {
            sum = sum.wrapping_add(*v).wrapping_sub(128);
            *v = sum;
        }
        out.truncate(8);
        let (low, high) = split.split_at(n / 2);
        for (&lo, &hi) in low.iter().zip(high) {
            out.extend_from_slice(&[lo, hi]);
        }
    }
    let size = (out.len() - 8) as i32;
    out[4..8].copy_from_slice(&size.to_le_bytes());
}

/// OpenEXR's RLE tokens of `bytes` appended to `out` ([`exr_rle_block`]): every run of three or
/// more equal bytes (up to 128 a token), the bytes between as literal groups of up to 127. The
/// scans go eight bytes at a time.
fn rle_tokens(bytes: &[u8], out: &mut Vec<u8>) {
    fn literals(group: &[u8], out: &mut Vec<u8>) {
        for part in group.chunks(127) {
            out.push((part.len() as i8).wrapping_neg() as u8);
            out.extend_from_slice(part);
        }
    }
    let n = bytes.len();
    let mut pending = 0;
    let mut start = next_triple(bytes, 0);
    while start < n {
        let value = bytes[start];
        let end = run_end(bytes, start + 3, value);
        literals(&bytes[pending..start], out);
        let mut k = start;
        while end - k >= 3 {
            let len = (end - k).min(128);
            out.extend_from_slice(&[(len - 1) as u8, value]);
            k += len;
        }
        // One or two bytes of a run over 128 are left to the next literal group.
        pending = k;
        start = next_triple(bytes, end);
    }
    literals(&bytes[pending..], out);
}

fn word(bytes: &[u8], at: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&bytes[at..at + 8]);
    u64::from_le_bytes(w)
}

const ONES: u64 = 0x0101_0101_0101_0101;
const HIGHS: u64 = 0x8080_8080_8080_8080;

/// The first `k ≥ from` where `bytes[k..k + 3]` are equal, or `bytes.len()`. Eight starts at a
/// time: byte `b` of `(x₀ ⊕ x₁) | (x₁ ⊕ x₂)` (the words at `k`, `k + 1`, `k + 2`) is zero where a
/// triple starts at `k + b`, and the lowest zero byte of a word `v` is the lowest set high bit of
/// `(v − 0x01…01) & ¬v & 0x80…80`.
fn next_triple(bytes: &[u8], from: usize) -> usize {
    let n = bytes.len();
    let mut k = from;
    while k + 10 <= n {
        let (x0, x1, x2) = (word(bytes, k), word(bytes, k + 1), word(bytes, k + 2));
        let v = (x0 ^ x1) | (x1 ^ x2);
        let zero = v.wrapping_sub(ONES) & !v & HIGHS;
        if zero != 0 {
            return k + (zero.trailing_zeros() / 8) as usize;
        }
        k += 8;
    }
    while k + 3 <= n {
        if bytes[k] == bytes[k + 1] && bytes[k + 1] == bytes[k + 2] {
            return k;
        }
        k += 1;
    }
    n
}

/// The first `k ≥ from` where `bytes[k] ≠ value`, or `bytes.len()`; eight at a time.
fn run_end(bytes: &[u8], from: usize, value: u8) -> usize {
    let n = bytes.len();
    let splat = ONES * u64::from(value);
    let mut k = from;
    while k + 8 <= n {
        let x = word(bytes, k) ^ splat;
        if x != 0 {
            return k + (x.trailing_zeros() / 8) as usize;
        }
        k += 8;
    }
    while k < n && bytes[k] == value {
        k += 1;
    }
    k
}

/// The header of [`exr_file`] (OpenEXR file layout: magic, version 2, the required attributes,
/// a zero byte).
fn exr_header(w: u32, h: u32) -> Vec<u8> {
    let mut out: Vec<u8> = Vec::new();
    out.extend(20_000_630i32.to_le_bytes());
    out.extend(2i32.to_le_bytes());
    let mut attribute = |name: &str, kind: &str, value: &[u8]| {
        out.extend(name.as_bytes());
        out.push(0);
        out.extend(kind.as_bytes());
        out.push(0);
        out.extend((value.len() as i32).to_le_bytes());
        out.extend(value);
    };
    let mut channels = Vec::new();
    for name in ["B", "G", "R"] {
        channels.extend(name.as_bytes());
        channels.push(0);
        channels.extend(1i32.to_le_bytes()); // HALF
        channels.extend([0u8; 4]); // pLinear, reserved
        channels.extend(1i32.to_le_bytes()); // x sampling
        channels.extend(1i32.to_le_bytes()); // y sampling
    }
    channels.push(0);
    attribute("channels", "chlist", &channels);
    attribute("compression", "compression", &[1]); // RLE
    let window: Vec<u8> = [0i32, 0, w as i32 - 1, h as i32 - 1]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    attribute("dataWindow", "box2i", &window);
    attribute("displayWindow", "box2i", &window);
    attribute("lineOrder", "lineOrder", &[0]);
    attribute("pixelAspectRatio", "float", &1.0f32.to_le_bytes());
    attribute("screenWindowCenter", "v2f", &[0u8; 8]);
    attribute("screenWindowWidth", "float", &1.0f32.to_le_bytes());
    out.push(0);
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The channels of an OpenEXR file read by the `exr` crate: name and half samples each.
    pub(crate) fn read_halves(file: Vec<u8>) -> Vec<(String, Vec<exr::prelude::f16>)> {
        use exr::prelude::{ReadChannels as _, ReadLayers as _};
        let image = exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_buffered(std::io::Cursor::new(file))
            .unwrap();
        let channels = image.layer_data.channel_data.list;
        channels
            .into_iter()
            .map(|c| match c.sample_data {
                exr::prelude::FlatSamples::F16(values) => (c.name.to_string(), values),
                _ => panic!("{} is not half", c.name),
            })
            .collect()
    }

    /// OpenEXR's RLE tokens decoded (a count `c ≥ 0`: the next byte `c + 1` times; `c < 0`: the
    /// next `−c` bytes), with the limits every reader keeps checked.
    fn unpack_rle(tokens: &[u8]) -> Vec<u8> {
        let (mut out, mut at) = (Vec::new(), 0);
        while at < tokens.len() {
            let count = tokens[at] as i8;
            if count < 0 {
                let n = usize::from(count.unsigned_abs());
                assert!(n <= 127, "a literal group of {n}");
                out.extend_from_slice(&tokens[at + 1..at + 1 + n]);
                at += 1 + n;
            } else {
                assert!(count >= 2, "a run of {} bytes", count + 1);
                out.extend(std::iter::repeat_n(tokens[at + 1], count as usize + 1));
                at += 2;
            }
        }
        out
    }

    #[test]
    fn rle_tokens_round_trip_at_every_boundary() {
        let mut cases: Vec<Vec<u8>> = vec![vec![], vec![7], vec![7, 7], vec![7, 7, 7]];
        for n in [127, 128, 129, 130, 131, 255, 256, 257, 1000] {
            cases.push(vec![9; n]);
            cases.push((0..n).map(|i| (i * 37 % 251) as u8).collect());
            // Pairs never make a run; a third equal byte every so often does.
            cases.push((0..n).map(|i| (i / 2) as u8).collect());
            cases.push((0..n).map(|i| (i / 3) as u8).collect());
            let mut mixed = vec![1u8; n];
            mixed.extend((0..n).map(|i| i as u8));
            mixed.extend(vec![2u8; n + 1]);
            cases.push(mixed);
        }
        for bytes in &cases {
            let mut tokens = Vec::new();
            rle_tokens(bytes, &mut tokens);
            assert_eq!(&unpack_rle(&tokens), bytes, "{bytes:?}");
        }
        // A constant kilobyte is eight run tokens; distinct bytes cost one count per 127.
        let mut tokens = Vec::new();
        rle_tokens(&[5; 1024], &mut tokens);
        assert_eq!(tokens.len(), 16);
        tokens.clear();
        rle_tokens(&cases[5], &mut tokens);
        assert_eq!(tokens.len(), 127 + 1);
    }

    /// The blocks of [`exr_file`] read back with the `exr` crate, bit for bit, whatever a row
    /// holds: one value (runs past 128), noise (stored as it is, RLE being no smaller), a ramp, and
    /// stretches of noise between runs.
    #[test]
    fn rle_exr_files_read_back_bit_for_bit() {
        let (w, h) = (300usize, 4usize);
        let mut state = 0x2545_f491_u32;
        let mut noise = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            (state % 0x7BFF) as u16
        };
        // planes[y][plane][x]: B, G, R halves.
        let planes: Vec<[Vec<u16>; 3]> = (0..h)
            .map(|y| {
                std::array::from_fn(|plane| {
                    (0..w)
                        .map(|x| match y {
                            0 => 0x3C00 + plane as u16,
                            1 => noise(),
                            2 => 0x3000 + x as u16,
                            _ if (x / 150) % 2 == plane % 2 => 0x3555,
                            _ => noise(),
                        })
                        .collect()
                })
            })
            .collect();
        let blocks: Vec<Vec<u8>> = planes
            .iter()
            .enumerate()
            .map(|(y, row)| {
                let mut split = vec![0u8; 6 * w];
                let (low, high) = split.split_at_mut(3 * w);
                for (plane, values) in row.iter().enumerate() {
                    for (x, v) in values.iter().enumerate() {
                        [low[plane * w + x], high[plane * w + x]] = v.to_le_bytes();
                    }
                }
                let mut block = Vec::new();
                exr_rle_block(y, &mut split, &mut block);
                block
            })
            .collect();
        let data = |y: usize| blocks[y].len() - 8;
        assert!(data(0) < 64, "a constant row takes {} bytes", data(0));
        assert_eq!(data(1), 6 * w, "noise is stored as it is");
        assert!(data(2) < 100, "a ramp takes {} bytes", data(2));
        assert!(data(3) < 6 * w);

        let channels = read_halves(exr_file(w as u32, h as u32, blocks).concat());
        for (plane, (name, values)) in channels.iter().enumerate() {
            for (i, v) in values.iter().enumerate() {
                let (y, x) = (i / w, i % w);
                assert_eq!(v.to_bits(), planes[y][plane][x], "{name} at ({x}, {y})");
            }
        }
    }
}

//! The parity check between PyTorch and ONNX Runtime: `models/vispi_net/export.py` writes, next to
//! each model, PyTorch's outputs for a deterministic input (`<model>.parity.bin`); [`check`] runs
//! the same input here and reports the largest difference per output.
//!
//! File format (little-endian): `VPAR`, u32 version (1), u32 H, u32 W, u32 stride, u32 outputs;
//! then per output: u8 name length, the name, u32 channels, u32 count, `count` f32 values — every
//! `stride`-th value of the flattened `[1, C, H, W]` output.

use std::path::Path;

use crate::{InferenceError, Model};

/// The parity input: 0.5 + 0.45 sin(0.37 x + 0.23 y + 1.7 c), computed in f64 and rounded to f32,
/// planar `[3, H, W]`.
pub fn input(h: usize, w: usize) -> Vec<f32> {
    let mut v = Vec::with_capacity(3 * h * w);
    for c in 0..3 {
        for y in 0..h {
            for x in 0..w {
                let t = 0.37 * x as f64 + 0.23 * y as f64 + 1.7 * c as f64;
                v.push((0.5 + 0.45 * t.sin()) as f32);
            }
        }
    }
    v
}

/// A parity file's contents.
#[derive(Clone, Debug)]
pub struct Reference {
    pub height: usize,
    pub width: usize,
    pub stride: usize,
    /// Name, channels, values.
    pub outputs: Vec<(String, usize, Vec<f32>)>,
}

fn malformed(path: &Path, reason: &str) -> InferenceError {
    InferenceError::ModelUnreadable {
        path: path.to_owned(),
        reason: format!("not a parity file: {reason}"),
    }
}

/// Reads a parity file.
pub fn read(path: &Path) -> Result<Reference, InferenceError> {
    let bytes = std::fs::read(path).map_err(|e| InferenceError::ModelUnreadable {
        path: path.to_owned(),
        reason: e.to_string(),
    })?;
    let mut at = 0usize;
    let mut take = |n: usize| -> Result<&[u8], InferenceError> {
        let s = bytes
            .get(at..at + n)
            .ok_or_else(|| malformed(path, "truncated"))?;
        at += n;
        Ok(s)
    };
    if take(4)? != b"VPAR" {
        return Err(malformed(path, "no VPAR signature"));
    }
    let mut u32s = |n: usize| -> Result<Vec<usize>, InferenceError> {
        (0..n)
            .map(|_| {
                let b = take(4)?;
                Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
            })
            .collect()
    };
    let head = u32s(5)?;
    if head[0] != 1 {
        return Err(malformed(path, "version is not 1"));
    }
    let (height, width, stride, count) = (head[1], head[2], head[3], head[4]);
    let mut outputs = Vec::new();
    for _ in 0..count {
        let len = usize::from(take(1)?[0]);
        let name = String::from_utf8_lossy(take(len)?).into_owned();
        let dims = {
            let b = take(8)?;
            [
                u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
                u32::from_le_bytes([b[4], b[5], b[6], b[7]]) as usize,
            ]
        };
        let raw = take(4 * dims[1])?;
        let values = raw
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        outputs.push((name, dims[0], values));
    }
    Ok(Reference {
        height,
        width,
        stride: stride.max(1),
        outputs,
    })
}

/// Runs the parity input through `model` and returns, per output, the largest
/// |ONNX Runtime − PyTorch| over the reference's values.
pub fn check(
    model: &mut Model,
    reference: &Reference,
) -> Result<Vec<(String, f32)>, InferenceError> {
    let mismatch = |reason: String| InferenceError::Run { reason };
    let (h, w) = (
        model.contract.height as usize,
        model.contract.width as usize,
    );
    if (h, w) != (reference.height, reference.width) {
        return Err(mismatch(format!(
            "the parity file is for {}x{}, the model runs at {h}x{w}",
            reference.height, reference.width
        )));
    }
    let raw = model.run(input(h, w))?;
    let mut worst = Vec::new();
    for (name, channels, want) in &reference.outputs {
        let (_, got) = raw
            .iter()
            .find(|(head, _)| head.name() == name)
            .ok_or_else(|| mismatch(format!("the model has no output '{name}'")))?;
        let picked: Vec<f32> = got.iter().step_by(reference.stride).copied().collect();
        if got.len() != channels * h * w || picked.len() != want.len() {
            return Err(mismatch(format!(
                "output '{name}' has {} values",
                got.len()
            )));
        }
        let err = picked
            .iter()
            .zip(want)
            .map(|(a, b)| (a - b).abs())
            .fold(
                0.0f32,
                |m, e| if e.is_nan() { f32::INFINITY } else { m.max(e) },
            );
        worst.push((name.clone(), err));
    }
    Ok(worst)
}

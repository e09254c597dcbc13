//! The ONNX model contract (`models/README.md`), checked on a model's description
//! before it runs.
//!
//! - One input, `rgb`: float32 `[N, 3, H, W]`, sRGB in [0, 1].
//! - Outputs, by name, any subset of the [`Head`]s, each float32 `[N, C, H, W]` with the head's
//!   channel count (`semantic`: one channel per declared class). An output of another name is
//!   refused: a misspelt `depht` would otherwise vanish silently.
//! - Metadata `vispi.resolution` = `HxW` (the training resolution, W = 2H), which fixed input and
//!   output dimensions must equal; and, when there is a `semantic` output, `vispi.semantic_classes`
//!   = the comma-separated NYU40 id (0–40, no repeats) of each channel, in channel order.
//!
//! Dimensions a model leaves dynamic (−1) are accepted; the runtime feeds the training resolution.

use std::collections::BTreeMap;
use std::fmt;

use pano::Signal;

/// Metadata key of the training resolution.
pub const RESOLUTION_KEY: &str = "vispi.resolution";
/// Metadata key of the semantic channels' NYU40 ids.
pub const CLASSES_KEY: &str = "vispi.semantic_classes";
/// Metadata key of a free-text description.
pub const DESCRIPTION_KEY: &str = "vispi.description";
/// The input's name.
pub const INPUT: &str = "rgb";

/// One output the contract knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Head {
    Depth,
    Normal,
    Semantic,
    Albedo,
    Shading,
    Empty,
    Mask,
}

impl Head {
    pub const ALL: [Head; 7] = [
        Head::Depth,
        Head::Normal,
        Head::Semantic,
        Head::Albedo,
        Head::Shading,
        Head::Empty,
        Head::Mask,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Head::Depth => "depth",
            Head::Normal => "normal",
            Head::Semantic => "semantic",
            Head::Albedo => "albedo",
            Head::Shading => "shading",
            Head::Empty => "empty",
            Head::Mask => "mask",
        }
    }

    pub fn from_name(name: &str) -> Option<Head> {
        Head::ALL.into_iter().find(|h| h.name() == name)
    }

    /// Channels the output has; `classes` is the number of declared semantic classes.
    pub fn channels(self, classes: usize) -> usize {
        match self {
            Head::Depth | Head::Shading | Head::Mask => 1,
            Head::Normal | Head::Albedo | Head::Empty => 3,
            Head::Semantic => classes,
        }
    }

    /// The bundle signal this output becomes.
    pub fn signal(self) -> Signal {
        match self {
            Head::Depth => Signal::Depth,
            Head::Normal => Signal::Normal,
            Head::Semantic => Signal::Semantic,
            Head::Albedo => Signal::Albedo,
            Head::Shading => Signal::Shading,
            Head::Empty => Signal::Empty,
            Head::Mask => Signal::Mask,
        }
    }
}

impl fmt::Display for Head {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A tensor the model declares: name, element type (as ort names it, e.g. `f32`) and shape
/// (−1 where dynamic).
#[derive(Clone, Debug, PartialEq)]
pub struct TensorInfo {
    pub name: String,
    pub element: String,
    pub shape: Vec<i64>,
}

/// What a model declares about itself: what [`check`] reads.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Description {
    pub inputs: Vec<TensorInfo>,
    pub outputs: Vec<TensorInfo>,
    pub metadata: BTreeMap<String, String>,
}

/// A model that meets the contract.
#[derive(Clone, Debug, PartialEq)]
pub struct Contract {
    /// The training resolution, height × width.
    pub height: u32,
    pub width: u32,
    /// The NYU40 id of each semantic channel (empty without a `semantic` output).
    pub classes: Vec<u8>,
    /// The outputs, in the model's order.
    pub heads: Vec<Head>,
    pub description: Option<String>,
}

impl Contract {
    pub fn has(&self, head: Head) -> bool {
        self.heads.contains(&head)
    }
}

/// How a model breaks the contract: what was expected, what was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{what}: expected {expected}, found {found}")]
pub struct Breach {
    pub what: String,
    pub expected: String,
    pub found: String,
}

fn breach(
    what: impl Into<String>,
    expected: impl Into<String>,
    found: impl Into<String>,
) -> Breach {
    Breach {
        what: what.into(),
        expected: expected.into(),
        found: found.into(),
    }
}

fn shape_text(shape: &[i64]) -> String {
    let dims: Vec<String> = shape
        .iter()
        .map(|&d| if d < 0 { "?".into() } else { d.to_string() })
        .collect();
    format!("[{}]", dims.join(", "))
}

/// Checks a description against the contract.
pub fn check(desc: &Description) -> Result<Contract, Breach> {
    let (height, width) = resolution(desc.metadata.get(RESOLUTION_KEY))?;
    let input = match desc.inputs.as_slice() {
        [one] if one.name == INPUT => one,
        inputs => {
            let names: Vec<&str> = inputs.iter().map(|i| i.name.as_str()).collect();
            return Err(breach(
                "the model's inputs",
                format!("one input named '{INPUT}'"),
                format!("{names:?}"),
            ));
        }
    };
    check_tensor(input, 3, height, width, "the input 'rgb'")?;

    if desc.outputs.is_empty() {
        return Err(breach(
            "the model's outputs",
            "at least one of depth, normal, semantic, albedo, shading, empty, mask",
            "none",
        ));
    }
    let mut heads = Vec::new();
    for out in &desc.outputs {
        let head = Head::from_name(&out.name).ok_or_else(|| {
            breach(
                format!("output '{}'", out.name),
                "one of depth, normal, semantic, albedo, shading, empty, mask",
                format!("'{}'", out.name),
            )
        })?;
        heads.push(head);
    }
    let classes = if heads.contains(&Head::Semantic) {
        semantic_classes(desc.metadata.get(CLASSES_KEY))?
    } else {
        Vec::new()
    };
    for (out, &head) in desc.outputs.iter().zip(&heads) {
        let what = format!("output '{head}'");
        check_tensor(out, head.channels(classes.len()), height, width, &what)?;
    }
    Ok(Contract {
        height,
        width,
        classes,
        heads,
        description: desc.metadata.get(DESCRIPTION_KEY).cloned(),
    })
}

fn check_tensor(t: &TensorInfo, channels: usize, h: u32, w: u32, what: &str) -> Result<(), Breach> {
    if t.element != "f32" {
        return Err(breach(
            format!("{what}'s element type"),
            "f32",
            t.element.clone(),
        ));
    }
    let expected = format!("[N, {channels}, {h}, {w}]");
    let fits = |dim: i64, want: u64| dim < 0 || dim as u64 == want;
    let ok = matches!(t.shape.as_slice(), [_, c, y, x]
        if fits(*c, channels as u64) && fits(*y, h.into()) && fits(*x, w.into()));
    if ok {
        Ok(())
    } else {
        Err(breach(
            format!("{what}'s shape"),
            expected,
            shape_text(&t.shape),
        ))
    }
}

fn resolution(value: Option<&String>) -> Result<(u32, u32), Breach> {
    let what = format!("metadata '{RESOLUTION_KEY}'");
    let expected = "the training resolution as HxW with W = 2H, e.g. 128x256";
    let value = value.ok_or_else(|| breach(&what, expected, "no such key"))?;
    let parsed = value
        .split_once(['x', 'X'])
        .and_then(|(h, w)| Some((h.trim().parse::<u32>().ok()?, w.trim().parse::<u32>().ok()?)));
    match parsed {
        Some((h, w)) if h > 0 && u64::from(w) == 2 * u64::from(h) => Ok((h, w)),
        _ => Err(breach(what, expected, format!("'{value}'"))),
    }
}

fn semantic_classes(value: Option<&String>) -> Result<Vec<u8>, Breach> {
    let what = format!("metadata '{CLASSES_KEY}'");
    let expected = "comma-separated NYU40 ids (0 to 40, no repeats), one per semantic channel";
    let value = value.ok_or_else(|| breach(&what, expected, "no such key"))?;
    let mut ids = Vec::new();
    for part in value.split(',') {
        match part.trim().parse::<u8>() {
            Ok(id) if usize::from(id) < pano::nyu40::NAMES.len() && !ids.contains(&id) => {
                ids.push(id)
            }
            _ => return Err(breach(what, expected, format!("'{value}'"))),
        }
    }
    Ok(ids)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tensor(name: &str, shape: &[i64]) -> TensorInfo {
        TensorInfo {
            name: name.into(),
            element: "f32".into(),
            shape: shape.to_vec(),
        }
    }

    fn good() -> Description {
        Description {
            inputs: vec![tensor("rgb", &[1, 3, 64, 128])],
            outputs: vec![
                tensor("depth", &[1, 1, 64, 128]),
                tensor("semantic", &[-1, 3, -1, -1]),
            ],
            metadata: [
                (RESOLUTION_KEY.to_owned(), "64x128".to_owned()),
                (CLASSES_KEY.to_owned(), "1, 2,22".to_owned()),
            ]
            .into(),
        }
    }

    #[test]
    fn a_model_that_meets_the_contract_is_described() {
        let c = check(&good()).unwrap();
        assert_eq!((c.height, c.width), (64, 128));
        assert_eq!(c.classes, vec![1, 2, 22]);
        assert_eq!(c.heads, vec![Head::Depth, Head::Semantic]);
        assert!(c.has(Head::Depth) && !c.has(Head::Normal));
    }

    #[test]
    fn each_breach_names_what_was_expected_and_found() {
        type Edit = Box<dyn Fn(&mut Description)>;
        let cases: Vec<(Edit, &str)> = vec![
            (
                Box::new(|d| d.inputs[0].name = "image".into()),
                "[\"image\"]",
            ),
            (
                Box::new(|d| d.inputs[0].shape = vec![1, 4, 64, 128]),
                "[1, 4, 64, 128]",
            ),
            (
                Box::new(|d| d.inputs[0].shape = vec![3, 64, 128]),
                "[3, 64, 128]",
            ),
            (Box::new(|d| d.inputs[0].element = "u8".into()), "u8"),
            (Box::new(|d| d.outputs[0].name = "depht".into()), "'depht'"),
            (
                Box::new(|d| d.outputs[0].shape = vec![1, 2, 64, 128]),
                "[1, 2, 64, 128]",
            ),
            (
                Box::new(|d| d.outputs[0].shape = vec![1, 1, 32, 64]),
                "[1, 1, 32, 64]",
            ),
            (Box::new(|d| d.outputs.clear()), "none"),
            (
                Box::new(|d| drop(d.metadata.remove(RESOLUTION_KEY))),
                "no such key",
            ),
            (
                Box::new(|d| drop(d.metadata.insert(RESOLUTION_KEY.into(), "64x64".into()))),
                "'64x64'",
            ),
            (
                Box::new(|d| drop(d.metadata.remove(CLASSES_KEY))),
                "no such key",
            ),
            (
                Box::new(|d| drop(d.metadata.insert(CLASSES_KEY.into(), "1,2,41".into()))),
                "'1,2,41'",
            ),
            (
                Box::new(|d| drop(d.metadata.insert(CLASSES_KEY.into(), "1,1,2".into()))),
                "'1,1,2'",
            ),
            // two classes declared for three semantic channels
            (
                Box::new(|d| drop(d.metadata.insert(CLASSES_KEY.into(), "1,2".into()))),
                "[?, 3, ?, ?]",
            ),
        ];
        for (edit, found) in cases {
            let mut d = good();
            edit(&mut d);
            let e = check(&d).unwrap_err();
            assert_eq!(e.found, found, "{e}");
            assert!(!e.expected.is_empty());
        }
    }

    #[test]
    fn semantic_classes_are_only_needed_with_a_semantic_output() {
        let mut d = good();
        d.outputs.pop();
        d.metadata.remove(CLASSES_KEY);
        assert!(check(&d).unwrap().classes.is_empty());
    }
}

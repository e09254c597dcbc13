//! A loaded model: an ONNX Runtime session that met the contract, and one panorama through it.
//!
//! [`Model::infer`] takes an sRGB panorama of any 2:1 size and returns a [`pano::Bundle`] of the
//! panorama's size:
//! 1. *preprocess*: area-filter the panorama to the model's resolution, sRGB values in [0, 1];
//! 2. *network*: one run;
//! 3. *postprocess*: each output back to the panorama's size, bilinearly (depth, normals, albedo,
//!    shading, empty RGB, mask) or by nearest neighbour (labels); normals renormalised (a zero
//!    vector stays unknown); semantics the argmax over the declared classes, as their NYU40 ids;
//!    the mask kept as a probability (`mask.png` = p × 255) — [`clutter_share`] thresholds it;
//!    with both a mask and an empty RGB, the empty RGB is the full-resolution photograph where
//!    the mask sees no clutter (`empty = p · empty + (1 − p) · photo`).
//!
//! Outputs the model lacks are absent from the bundle; the input is kept as `rgb`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glam::Vec3;
use ort::session::Session;
use ort::value::{Tensor, ValueType};
use pano::{Bundle, Plane};

use crate::contract::{self, Contract, Description, Head, TensorInfo};
use crate::resample;
use crate::runtime::{InferenceError, Runtime};

/// Metadata key of the parameter count (informative, not part of the contract).
pub const PARAMETERS_KEY: &str = "vispi.parameters";

/// How sessions run.
#[derive(Clone, Debug, Default)]
pub struct ModelOptions {
    /// Intra-op threads; `None` lets ONNX Runtime choose (one per core).
    pub threads: Option<usize>,
    /// Never try the CUDA execution provider.
    pub cpu_only: bool,
}

/// The stages of one inference, in order, for progress and timing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    Preprocess,
    Network,
    Postprocess,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Preprocess => "preprocess",
            Stage::Network => "network",
            Stage::Postprocess => "postprocess",
        }
    }
}

/// A model that met the contract, ready to run.
#[derive(Debug)]
pub struct Model {
    session: Session,
    pub path: PathBuf,
    pub contract: Contract,
    /// The execution provider sessions run on: "CUDA" or "CPU".
    pub provider: &'static str,
    /// Size of the model file, bytes.
    pub file_bytes: u64,
    /// Parameter count, when the metadata says (`vispi.parameters`).
    pub parameters: Option<u64>,
}

/// One inference's signals and the time each stage took.
#[derive(Debug)]
pub struct Inference {
    pub bundle: Bundle,
    pub timings: Vec<(Stage, Duration)>,
}

impl Model {
    /// Loads `path`, reads what it declares and checks it against the contract.
    pub fn load(
        runtime: &Runtime,
        path: &Path,
        options: &ModelOptions,
    ) -> Result<Model, InferenceError> {
        let file_bytes = std::fs::metadata(path)
            .map_err(|e| InferenceError::ModelUnreadable {
                path: path.to_owned(),
                reason: e.to_string(),
            })?
            .len();
        let unreadable = |e: ort::Error| InferenceError::ModelUnreadable {
            path: path.to_owned(),
            reason: e.to_string(),
        };
        let mut builder = Session::builder(&runtime.env).map_err(unreadable)?;
        if let Some(n) = options.threads {
            builder = builder
                .with_intra_threads(n)
                .map_err(|e| unreadable(e.into()))?;
        }
        let mut provider = "CPU";
        if !options.cpu_only && cuda_available() {
            builder = builder
                .with_execution_providers([ort::ep::CUDA::default().build()])
                .map_err(|e| unreadable(e.into()))?;
            provider = "CUDA";
        }
        let session = builder.commit_from_file(path).map_err(unreadable)?;
        let description = describe(&session).map_err(unreadable)?;
        let parameters = description
            .metadata
            .get(PARAMETERS_KEY)
            .and_then(|v| v.parse().ok());
        let contract =
            contract::check(&description).map_err(|breach| InferenceError::Contract {
                path: path.to_owned(),
                breach,
            })?;
        Ok(Model {
            session,
            path: path.to_owned(),
            contract,
            provider,
            file_bytes,
            parameters,
        })
    }

    /// Runs one panorama (any 2:1 size) through the model; `on_stage` is called as each stage
    /// starts.
    pub fn infer(
        &mut self,
        rgb: &Plane<[u8; 3]>,
        mut on_stage: impl FnMut(Stage),
    ) -> Result<Inference, InferenceError> {
        let (pw, ph) = (rgb.width() as usize, rgb.height() as usize);
        let (mh, mw) = (self.contract.height as usize, self.contract.width as usize);
        let mut timings = Vec::new();
        let mut clock = Instant::now();
        let mut lap = |stage: Stage, timings: &mut Vec<(Stage, Duration)>| {
            timings.push((stage, clock.elapsed()));
            clock = Instant::now();
        };

        on_stage(Stage::Preprocess);
        let input = preprocess(rgb, mw, mh);
        lap(Stage::Preprocess, &mut timings);

        on_stage(Stage::Network);
        let raw = self.run(input)?;
        lap(Stage::Network, &mut timings);

        on_stage(Stage::Postprocess);
        let mut bundle = Bundle {
            rgb: Some(rgb.clone()),
            ..Bundle::default()
        };
        let size = Size { mw, mh, pw, ph };
        for (head, data) in raw {
            size.place(&mut bundle, head, &data, &self.contract.classes);
        }
        keep_photo_outside_clutter(&mut bundle, rgb);
        lap(Stage::Postprocess, &mut timings);
        Ok(Inference { bundle, timings })
    }

    /// The network alone on a planar `[1, 3, H, W]` input at the model's resolution: each output
    /// the model has, planar, at that resolution.
    pub fn run(&mut self, input: Vec<f32>) -> Result<Vec<(Head, Vec<f32>)>, InferenceError> {
        let (mh, mw) = (self.contract.height as usize, self.contract.width as usize);
        if input.len() != 3 * mh * mw {
            return Err(InferenceError::Run {
                reason: format!("{} input values, expected 3 × {mh} × {mw}", input.len()),
            });
        }
        let tensor = Tensor::from_array(([1usize, 3, mh, mw], input)).map_err(run_error)?;
        let outputs = self
            .session
            .run(ort::inputs![contract::INPUT => tensor])
            .map_err(run_error)?;
        let mut raw = Vec::new();
        for &head in &self.contract.heads {
            let (shape, data) = outputs[head.name()]
                .try_extract_tensor::<f32>()
                .map_err(run_error)?;
            let channels = head.channels(self.contract.classes.len());
            let expected = [1, channels as i64, mh as i64, mw as i64];
            if shape[..] != expected {
                return Err(InferenceError::Run {
                    reason: format!(
                        "output '{head}' has shape {:?}, expected {expected:?}",
                        &shape[..]
                    ),
                });
            }
            raw.push((head, data.to_vec()));
        }
        Ok(raw)
    }
}

/// Where the model sees no clutter, the empty room is the photograph itself, at its full
/// resolution: `empty = p · empty + (1 − p) · photo` with p the clutter probability (a model runs
/// at a fraction of the photo's size, so its own empty RGB is blurred everywhere).
fn keep_photo_outside_clutter(bundle: &mut Bundle, photo: &Plane<[u8; 3]>) {
    let (Some(empty), Some(mask)) = (bundle.empty.as_mut(), bundle.mask.as_ref()) else {
        return;
    };
    for ((e, &m), p) in empty
        .data_mut()
        .iter_mut()
        .zip(mask.data())
        .zip(photo.data())
    {
        let t = f32::from(m) / 255.0;
        for c in 0..3 {
            let v = t * f32::from(e[c]) + (1.0 - t) * f32::from(p[c]);
            e[c] = v.round().clamp(0.0, 255.0) as u8;
        }
    }
}

/// Share of pixels whose clutter probability (`mask.png` / 255) is at least one half.
pub fn clutter_share(mask: &Plane<u8>) -> f64 {
    let data = mask.data();
    data.iter().filter(|&&p| p >= 128).count() as f64 / data.len().max(1) as f64
}

fn run_error(e: ort::Error) -> InferenceError {
    InferenceError::Run {
        reason: e.to_string(),
    }
}

fn cuda_available() -> bool {
    use ort::ep::ExecutionProvider;
    ort::ep::CUDA::is_available().unwrap_or(false)
}

/// What a session declares, as the contract check reads it.
fn describe(session: &Session) -> Result<Description, ort::Error> {
    let info = |o: &ort::value::Outlet| TensorInfo {
        name: o.name().to_owned(),
        element: o
            .dtype()
            .tensor_type()
            .map_or_else(|| value_kind(o.dtype()).to_owned(), |t| t.to_string()),
        shape: o
            .dtype()
            .tensor_shape()
            .map(|s| s.to_vec())
            .unwrap_or_default(),
    };
    let meta = session.metadata()?;
    let mut metadata = std::collections::BTreeMap::new();
    for key in meta.custom_keys()? {
        if let Some(value) = meta.custom(&key) {
            metadata.insert(key, value);
        }
    }
    Ok(Description {
        inputs: session.inputs().iter().map(info).collect(),
        outputs: session.outputs().iter().map(info).collect(),
        metadata,
    })
}

fn value_kind(t: &ValueType) -> &'static str {
    match t {
        ValueType::Tensor { .. } => "tensor",
        ValueType::Sequence(_) => "sequence",
        ValueType::Map { .. } => "map",
        ValueType::Optional(_) => "optional",
    }
}

/// The panorama at the model's size, planar RGB, sRGB in [0, 1].
pub fn preprocess(rgb: &Plane<[u8; 3]>, mw: usize, mh: usize) -> Vec<f32> {
    let (pw, ph) = (rgb.width() as usize, rgb.height() as usize);
    let mut planar = vec![0.0f32; 3 * pw * ph];
    for (i, px) in rgb.data().iter().enumerate() {
        for c in 0..3 {
            planar[c * pw * ph + i] = f32::from(px[c]) / 255.0;
        }
    }
    resample::area(&planar, 3, pw, ph, mw, mh)
}

#[derive(Clone, Copy)]
struct Size {
    mw: usize,
    mh: usize,
    pw: usize,
    ph: usize,
}

impl Size {
    fn up(&self, plane: &[f32]) -> Vec<f32> {
        resample::bilinear(plane, self.mw, self.mh, self.pw, self.ph)
    }

    /// Channel `c` of a planar output, at the panorama's size.
    fn channel(&self, data: &[f32], c: usize) -> Vec<f32> {
        let n = self.mw * self.mh;
        self.up(&data[c * n..(c + 1) * n])
    }

    fn plane<T: Copy>(&self, data: Vec<T>) -> Plane<T> {
        Plane::from_vec(self.pw as u32, self.ph as u32, data)
            .unwrap_or_else(|| unreachable!("resampling gives width × height values"))
    }

    fn srgb8(&self, data: &[f32]) -> Plane<[u8; 3]> {
        let [r, g, b] = [0, 1, 2].map(|c| self.channel(data, c));
        let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        self.plane((0..r.len()).map(|i| [q(r[i]), q(g[i]), q(b[i])]).collect())
    }

    fn place(&self, bundle: &mut Bundle, head: Head, data: &[f32], classes: &[u8]) {
        match head {
            Head::Depth => {
                let depth = self.channel(data, 0);
                bundle.depth_m = Some(self.plane(depth));
            }
            Head::Normal => {
                let [x, y, z] = [0, 1, 2].map(|c| self.channel(data, c));
                let n = (0..x.len())
                    .map(|i| Vec3::new(x[i], y[i], z[i]).normalize_or_zero())
                    .collect();
                bundle.normal = Some(self.plane(n));
            }
            Head::Semantic => {
                let n = self.mw * self.mh;
                let labels: Vec<u8> = (0..n)
                    .map(|i| {
                        let best = (0..classes.len())
                            .max_by(|&a, &b| data[a * n + i].total_cmp(&data[b * n + i]))
                            .unwrap_or(0);
                        classes.get(best).copied().unwrap_or(pano::nyu40::UNKNOWN)
                    })
                    .collect();
                let up = resample::nearest(&labels, self.mw, self.mh, self.pw, self.ph);
                bundle.semantic = Some(self.plane(up));
            }
            Head::Albedo => bundle.albedo = Some(self.srgb8(data)),
            Head::Empty => bundle.empty = Some(self.srgb8(data)),
            Head::Shading => {
                let s = self.channel(data, 0).into_iter().map(Vec3::splat).collect();
                bundle.shading = Some(self.plane(s));
            }
            Head::Mask => {
                let p = self.channel(data, 0);
                let q = p.iter().map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
                bundle.mask = Some(self.plane(q.collect()));
            }
        }
    }
}

/// The file name of the model VISPI ships, in the repository's `models/`.
pub const SHIPPED_MODEL: &str = "vispi-net.onnx";

/// The environment variable that names the default model.
pub const MODEL_ENV: &str = "VISPI_MODEL";

/// Where the default model is looked for, in order: `VISPI_MODEL`; `models/` next to the
/// executable; the `models/` folder of the source tree this crate was built from.
pub fn default_model_candidates() -> Vec<PathBuf> {
    if let Some(path) = std::env::var_os(MODEL_ENV) {
        return vec![PathBuf::from(path)];
    }
    let mut paths = Vec::new();
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(Path::to_owned))
    {
        paths.push(dir.join("models").join(SHIPPED_MODEL));
    }
    paths.push(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../models")
            .join(SHIPPED_MODEL),
    );
    paths
}

/// The first default model candidate that exists.
pub fn default_model() -> Result<PathBuf, InferenceError> {
    let candidates = default_model_candidates();
    candidates
        .iter()
        .find(|p| p.is_file())
        .map(|p| p.canonicalize().unwrap_or_else(|_| p.clone()))
        .ok_or_else(|| InferenceError::ModelMissing {
            looked: candidates
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
        })
}

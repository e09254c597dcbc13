//! Finding and loading the ONNX Runtime shared library.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// The ONNX Runtime release the `ort` bindings are built for (`api-31` feature), and the file
/// name PyPI's `onnxruntime==1.31.1` wheel ships it under (`onnxruntime/capi/`).
pub const ORT_VERSION: &str = "1.31.1";
pub const LIBRARY_FILE: &str = "libonnxruntime.so.1.31.1";

/// The environment variable that overrides the search.
pub const DYLIB_ENV: &str = "ORT_DYLIB_PATH";

/// How README's setup installs the library, quoted in errors.
const INSTALL_HINT: &str = "run README's setup command (.ci/setup), which extracts \
     onnxruntime/capi/libonnxruntime.so.1.31.1 from PyPI's onnxruntime==1.31.1 wheel into \
     ~/.cache/vispi/onnxruntime/, or set ORT_DYLIB_PATH to that file";

#[derive(Debug, thiserror::Error)]
pub enum InferenceError {
    #[error("ONNX Runtime {ORT_VERSION} was not found (looked for {looked}); {INSTALL_HINT}")]
    RuntimeMissing { looked: String },
    #[error("cannot load ONNX Runtime from {path}: {reason}; {INSTALL_HINT}")]
    RuntimeUnusable { path: PathBuf, reason: String },
    #[error("no model found (looked for {looked}); pass one with --model")]
    ModelMissing { looked: String },
    #[error("{path}: cannot load the model: {reason}")]
    ModelUnreadable { path: PathBuf, reason: String },
    #[error("{path} breaks the model contract (models/README.md): {breach}")]
    Contract {
        path: PathBuf,
        breach: crate::contract::Breach,
    },
    #[error("the model failed to run: {reason}")]
    Run { reason: String },
    #[error(transparent)]
    Panorama(#[from] pano::PanoError),
    /// The photo could not be prepared for the network (not 360° wide, say).
    #[error("{path}: {reason}")]
    Photo { path: PathBuf, reason: String },
}

impl pano::Blame for InferenceError {
    /// Whether the user fixes it (installing the runtime, pointing at a valid model), as opposed
    /// to a failure inside a model that loaded.
    fn is_bad_input(&self) -> bool {
        match self {
            InferenceError::Run { .. } => false,
            InferenceError::Panorama(e) => e.is_bad_input(),
            _ => true,
        }
    }
}

/// Where the library was found, and what it says about itself.
#[derive(Clone, Debug)]
pub struct RuntimeInfo {
    pub path: PathBuf,
    pub source: &'static str,
    /// ONNX Runtime's build string (version, commit, flags).
    pub build: String,
}

/// Paths tried, in order, each with where it comes from.
pub fn candidates() -> Vec<(&'static str, PathBuf)> {
    if let Some(path) = std::env::var_os(DYLIB_ENV) {
        return vec![(DYLIB_ENV, PathBuf::from(path))];
    }
    let mut paths = Vec::new();
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(Path::to_owned))
    {
        paths.push(("next to the executable", dir.join(LIBRARY_FILE)));
    }
    if let Some(cache) = cache_dir() {
        paths.push(("the VISPI cache", cache.join(LIBRARY_FILE)));
    }
    paths
}

/// `$XDG_CACHE_HOME/vispi/onnxruntime`, else `$HOME/.cache/vispi/onnxruntime`.
pub fn cache_dir() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CACHE_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(base.join("vispi").join("onnxruntime"))
}

/// The first candidate that exists.
pub fn locate() -> Result<(&'static str, PathBuf), InferenceError> {
    let candidates = candidates();
    candidates
        .iter()
        .find(|(_, path)| path.is_file())
        .cloned()
        .ok_or_else(|| InferenceError::RuntimeMissing {
            looked: candidates
                .iter()
                .map(|(source, path)| format!("{} ({source})", path.display()))
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// A loaded ONNX Runtime: the process-wide environment sessions are built from.
#[derive(Debug)]
pub struct Runtime {
    pub env: ort::environment::Environment,
    pub info: RuntimeInfo,
}

/// The process's runtime, loaded on first use ([`init`]); a failed load is retried next time.
pub fn shared() -> Result<&'static Runtime, InferenceError> {
    static RUNTIME: OnceLock<Runtime> = OnceLock::new();
    static LOADING: Mutex<()> = Mutex::new(());
    if let Some(rt) = RUNTIME.get() {
        return Ok(rt);
    }
    let _guard = LOADING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some(rt) = RUNTIME.get() {
        return Ok(rt);
    }
    let rt = init()?;
    Ok(RUNTIME.get_or_init(|| rt))
}

/// Loads the library and builds ONNX Runtime's environment (once per process: a second call is
/// an error; [`shared`] keeps the one). Errors, never panics, when the file is missing, is not a shared library or is too old
/// for the bindings.
pub fn init() -> Result<Runtime, InferenceError> {
    let (source, path) = locate()?;
    let unusable = |reason: String| InferenceError::RuntimeUnusable {
        path: path.clone(),
        reason,
    };
    let builder = ort::init_from(&path).map_err(|e| unusable(load_reason(&e)))?;
    let env = builder
        .with_name("vispi")
        .build()
        .map_err(|e| unusable(error_chain(&e)))?;
    Ok(Runtime {
        env,
        info: RuntimeInfo {
            build: ort::info().to_owned(),
            path,
            source,
        },
    })
}

/// ort's load error does not chain its cause; the real reason of a failed dlopen (not an ELF file,
/// a missing dependency, the wrong architecture) is in the libloading error it holds.
fn load_reason(e: &ort::LoadDynamicError) -> String {
    match e {
        ort::LoadDynamicError::Dlopen { error, .. } => error_chain(error),
        other => other.to_string(),
    }
}

/// An error and its sources, joined with ": ".
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

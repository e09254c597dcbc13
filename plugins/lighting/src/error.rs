use std::path::PathBuf;

/// What can go wrong fitting lights or writing their results. Input errors name what is missing
/// or unusable; the binary exits with 2 for those (`pano::Blame`).
#[derive(Debug, thiserror::Error)]
pub enum LightingError {
    #[error(transparent)]
    Bundle(#[from] pano::PanoError),
    #[error("the bundle has no {file}; the light fit needs {what}")]
    MissingSignal {
        file: &'static str,
        what: &'static str,
    },
    #[error(
        "no pixel can be used to fit lights: {reason} (the fit needs pixels with known depth and \
         normal that are not windows, lamps or clipped)"
    )]
    NoUsableSamples { reason: String },
    #[error("{path}: {source}")]
    BadLightsFile {
        path: PathBuf,
        #[source]
        source: Box<ron::error::SpannedError>,
    },
    #[error("cannot write {path}: {reason}")]
    Write { path: PathBuf, reason: String },
}

impl pano::Blame for LightingError {
    /// Whether the error is the input's fault (exit code 2) rather than the machine's.
    fn is_bad_input(&self) -> bool {
        match self {
            LightingError::Bundle(e) => e.is_bad_input(),
            LightingError::MissingSignal { .. }
            | LightingError::NoUsableSamples { .. }
            | LightingError::BadLightsFile { .. } => true,
            LightingError::Write { .. } => false,
        }
    }
}

use std::path::PathBuf;

use pano::PanoError;

/// What can go wrong generating a synthetic data set. Each variant says what to change.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    #[error(
        "bad size {text:?}: {reason}; expected HEIGHTxWIDTH with WIDTH = 2 × HEIGHT, e.g. 256x512"
    )]
    BadSize { text: String, reason: String },
    #[error("{what} must be {expected}, got {found}")]
    BadArgument {
        what: &'static str,
        expected: &'static str,
        found: String,
    },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot encode {what}: {reason}")]
    Encode { what: &'static str, reason: String },
    #[error("{path}: not a valid truth.ron: {source}")]
    BadTruth {
        path: PathBuf,
        #[source]
        source: Box<ron::error::SpannedError>,
    },
    #[error(transparent)]
    Pano(#[from] PanoError),
}

impl SynthError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        SynthError::Io {
            path: path.into(),
            source,
        }
    }
}

impl pano::Blame for SynthError {
    /// Whether the error is the user's input (a size, a count, an output path that is a file)
    /// rather than the machine's; command-line tools exit with 2 for these.
    fn is_bad_input(&self) -> bool {
        match self {
            SynthError::BadSize { .. }
            | SynthError::BadArgument { .. }
            | SynthError::BadTruth { .. } => true,
            SynthError::Pano(e) => e.is_bad_input(),
            SynthError::Io { .. } | SynthError::Encode { .. } => false,
        }
    }
}

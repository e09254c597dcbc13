use std::path::PathBuf;

/// Whose fault an error is: the user's input (a file that is missing, malformed or
/// inconsistent; `vispi` exits with 2) or the machine's and the program's (1). Every VISPI error
/// type answers it, so the command line classifies with one rule.
pub trait Blame: std::error::Error + Send + Sync + 'static {
    /// Whether the user's input is at fault.
    fn is_bad_input(&self) -> bool;
}

/// Everything that can go wrong reading, checking or writing panoramas and bundles. Each variant
/// names the file and says what was expected and what was found, so the message alone tells the
/// user what to fix.
#[derive(Debug, thiserror::Error)]
pub enum PanoError {
    /// The I/O error is part of the message, not a separate cause, so it is printed once.
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path} is not a directory; expected a signal bundle folder")]
    NotADirectory { path: PathBuf },
    #[error("{path} holds no signal file; expected at least one of {expected}")]
    EmptyBundle { path: PathBuf, expected: String },
    #[error("{path} is missing; {step} needs {what}")]
    MissingFile {
        path: PathBuf,
        step: String,
        what: &'static str,
    },
    #[error("{path}: cannot decode {format}: {reason} (is the file truncated or corrupt?)")]
    Decode {
        path: PathBuf,
        format: &'static str,
        reason: String,
    },
    #[error(
        "{path} is {width}×{height}; expected a 2:1 equirectangular image (width = 2 × height, \
         e.g. {expected_width}×{height})"
    )]
    NotEquirect {
        path: PathBuf,
        width: u32,
        height: u32,
        expected_width: u64,
    },
    #[error(
        "{path} is {found_width}×{found_height} but {reference} is {width}×{height}; \
         every file of a bundle must have the same size"
    )]
    SizeMismatch {
        path: PathBuf,
        found_width: u32,
        found_height: u32,
        reference: PathBuf,
        width: u32,
        height: u32,
    },
    #[error("{path} has channels [{found}]; expected {expected}")]
    MissingChannels {
        path: PathBuf,
        expected: String,
        found: String,
    },
    #[error(
        "{path} is {width}×{height}, more than the {max_width}×{max_height} VISPI reads; \
         downsample it first"
    )]
    TooLarge {
        path: PathBuf,
        width: u32,
        height: u32,
        max_width: u32,
        max_height: u32,
    },
    #[error("{path}: {reason}")]
    Invalid { path: PathBuf, reason: String },
    #[error("cannot write {path}: {reason}")]
    Encode { path: PathBuf, reason: String },
}

impl PanoError {
    pub fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        PanoError::Io {
            path: path.into(),
            error,
        }
    }
}

impl Blame for PanoError {
    /// Whether the error is the input's fault (a file the user gave is missing, malformed or
    /// inconsistent) rather than the machine's (a disk that refuses a write). Command-line tools exit
    /// with code 2 for the former.
    fn is_bad_input(&self) -> bool {
        !matches!(self, PanoError::Encode { .. })
            && !matches!(self, PanoError::Io { error, .. }
                if error.kind() != std::io::ErrorKind::NotFound
                    && error.kind() != std::io::ErrorKind::InvalidData)
    }
}

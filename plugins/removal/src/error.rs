//! What can go wrong with a removal, in terms a user can act on.

use std::path::PathBuf;

use pano::PanoError;

#[derive(Debug, thiserror::Error)]
pub enum RemovalError {
    #[error(transparent)]
    Pano(#[from] PanoError),
    #[error(
        "{path} is {width}×{height} (aspect {found:.3}); a mask must have the photo's aspect \
         {expected:.3} ({photo_width}×{photo_height}, any size of that shape)"
    )]
    MaskAspect {
        path: PathBuf,
        width: u32,
        height: u32,
        found: f64,
        expected: f64,
        photo_width: u32,
        photo_height: u32,
    },
    #[error(transparent)]
    Layout(#[from] room::RoomError),
    #[error("{path} is missing; a removal needs the photo")]
    NoPhoto { path: PathBuf },
    #[error("{path} is missing and no mask of your own was given (--mask): nothing says what goes")]
    NoMask { path: PathBuf },
    #[error("{path} marks nothing to remove; expected white (≥ 128) where things go")]
    MaskEmpty { path: PathBuf },
    #[error(
        "{path} marks the whole photo for removal; expected white only where things go and \
         black where the room stays"
    )]
    MaskFull { path: PathBuf },
}

impl pano::Blame for RemovalError {
    /// Whether the error is the input's fault (every variant: a mask or a bundle file).
    fn is_bad_input(&self) -> bool {
        match self {
            RemovalError::Pano(e) => e.is_bad_input(),
            RemovalError::Layout(e) => e.is_bad_input(),
            _ => true,
        }
    }
}

//! The editor's own preferences, kept between sessions in `editor.ron` beside the recent list
//! (`$XDG_CONFIG_HOME/vispi`, or `~/.config/vispi`). A missing or unreadable file is the
//! defaults: preferences never stop the editor. Written atomically.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// How the 3D view trades quality for speed (the View menu).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quality {
    /// Every shading term, always.
    Full,
    /// Without the costliest terms while the view or a piece moves, every term once it rests.
    #[default]
    Adaptive,
    /// Without the costliest terms, always.
    Fast,
}

impl Quality {
    /// Every level, as the View menu lists them.
    pub const ALL: [Quality; 3] = [Quality::Full, Quality::Adaptive, Quality::Fast];

    /// The level's name in the View menu.
    pub fn label(self) -> &'static str {
        match self {
            Quality::Full => "Full",
            Quality::Adaptive => "Adaptive",
            Quality::Fast => "Fast",
        }
    }
}

/// What the editor remembers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct Prefs {
    /// The view's quality (View menu).
    pub quality: Quality,
    /// Seconds of changes between autosaves; 0: off.
    pub autosave_s: u32,
}

impl Default for Prefs {
    fn default() -> Self {
        Prefs {
            quality: Quality::default(),
            autosave_s: crate::recovery::DEFAULT_EVERY_S,
        }
    }
}

/// Where the preferences live on this machine, if there is a home or config folder.
pub fn default_path() -> Option<PathBuf> {
    crate::recent::config_file("editor.ron")
}

/// The preferences at `path`; the defaults when it is missing or not readable as them.
pub fn read(path: &Path) -> Prefs {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|text| ron::from_str::<Prefs>(&text).ok())
        .unwrap_or_default()
}

/// Writes `prefs` to `path` through a temporary file.
pub fn write(path: &Path, prefs: &Prefs) -> std::io::Result<()> {
    crate::recent::write_ron(path, prefs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preferences_round_trip_and_bad_files_are_the_defaults() {
        let file =
            std::env::temp_dir().join(format!("vispi-prefs-{}/editor.ron", std::process::id()));
        let prefs = Prefs {
            quality: Quality::Fast,
            autosave_s: 0,
        };
        assert!(write(&file, &prefs).is_ok());
        assert_eq!(read(&file), prefs);
        for text in ["not ron (", "(quality: sometimes)", ""] {
            std::fs::write(&file, text).ok();
            assert_eq!(read(&file), Prefs::default(), "{text:?}");
        }
        // A file that leaves a field out: the default for it, what it has for the rest.
        std::fs::write(&file, "(quality: full)").ok();
        assert_eq!(read(&file).quality, Quality::Full);
        assert_eq!(read(&file).autosave_s, 60);
        assert_eq!(read(Path::new("/no/such/editor.ron")), Prefs::default());
        assert_eq!(Prefs::default().quality, Quality::Adaptive);
        let _ = std::fs::remove_dir_all(file.parent().unwrap_or(Path::new("/nonexistent")));
    }
}

//! Recently opened scenes, newest first, in `$XDG_CONFIG_HOME/vispi/recent.ron` (or
//! `~/.config/vispi/recent.ron`). A missing or unreadable list is an empty one: the list is a
//! convenience and never stops the editor; it is written atomically.

use std::path::{Path, PathBuf};

/// How many scenes the list keeps.
pub const RECENT_LIMIT: usize = 10;

/// Where the list lives on this machine, if there is a home or config folder.
pub fn default_path() -> Option<PathBuf> {
    config_file("recent.ron")
}

/// The file `name` in VISPI's configuration folder (`$XDG_CONFIG_HOME/vispi`, or
/// `~/.config/vispi`), if there is a home or config folder.
pub fn config_file(name: &str) -> Option<PathBuf> {
    let config = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
    Some(config.join("vispi").join(name))
}

/// VISPI's cache folder (`$XDG_CACHE_HOME/vispi`, or `~/.cache/vispi`), if there is a home or
/// cache folder.
pub fn cache_folder() -> Option<PathBuf> {
    let cache = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(cache.join("vispi"))
}

/// Reads the list at `path`; nothing when it is missing or not a list of paths.
pub fn read(path: &Path) -> Vec<PathBuf> {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|text| ron::from_str::<Vec<PathBuf>>(&text).ok())
        .unwrap_or_default()
}

/// `list` with `scene` (made absolute) first, without duplicates, at most [`RECENT_LIMIT`] long.
pub fn push(mut list: Vec<PathBuf>, scene: &Path) -> Vec<PathBuf> {
    let scene = std::path::absolute(scene).unwrap_or_else(|_| scene.to_owned());
    list.retain(|p| p != &scene);
    list.insert(0, scene);
    list.truncate(RECENT_LIMIT);
    list
}

/// Writes `list` to `path` through a temporary file.
pub fn write(path: &Path, list: &[PathBuf]) -> std::io::Result<()> {
    write_ron(path, &list)
}

/// Writes `value` as RON to `path` atomically ([`pano::atomic`]), making its folder if need be.
pub fn write_ron(path: &Path, value: &impl serde::Serialize) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let text = ron::ser::to_string_pretty(value, ron::ser::PrettyConfig::default())
        .map_err(std::io::Error::other)?;
    pano::atomic::write(path, (text + "\n").as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newest_first_no_duplicates_bounded_and_round_trips() {
        let mut list = Vec::new();
        for i in 0..15 {
            list = push(list, Path::new(&format!("/scenes/{}.ron", i % 12)));
        }
        assert_eq!(list.len(), RECENT_LIMIT);
        assert_eq!(list[0], PathBuf::from("/scenes/2.ron"));
        assert_eq!(list.iter().filter(|p| p.ends_with("2.ron")).count(), 1);
        let file =
            std::env::temp_dir().join(format!("vispi-recent-{}/recent.ron", std::process::id()));
        assert!(write(&file, &list).is_ok());
        assert_eq!(read(&file), list);
        std::fs::write(&file, "not ron (").ok();
        assert!(read(&file).is_empty());
        assert!(read(Path::new("/no/such/recent.ron")).is_empty());
        let _ = std::fs::remove_dir_all(file.parent().unwrap_or(Path::new("/nonexistent")));
    }
}

//! Which OpenXR runtime the loader will use, found as the loader finds it, so that a walkthrough
//! that cannot start says why in words a user can act on.
//!
//! The OpenXR loader's rules on Linux (Khronos, "OpenXR Loader Design", *Runtime Discovery*):
//! `XR_RUNTIME_JSON`, when set, names the runtime's manifest and nothing else is looked at.
//! Otherwise the active runtime's manifest is `openxr/1/active_runtime.<arch>.json` or, failing
//! that, `openxr/1/active_runtime.json`, looked up in `$XDG_CONFIG_HOME` (default
//! `~/.config`), then each folder of `$XDG_CONFIG_DIRS` (default `/etc/xdg`), then `/etc`. The
//! manifest is JSON, `{"file_format_version": "1.0.0", "runtime": {"library_path": …,
//! "name": …}}`; a `library_path` with a slash is a file (relative to the manifest's folder when
//! not absolute), one without is a bare name for the system's library search.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// The OpenXR major version whose runtimes are looked for.
pub const MAJOR: u32 = 1;

/// The process's environment as far as runtime discovery reads it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Env {
    pub xr_runtime_json: Option<OsString>,
    pub xdg_config_home: Option<OsString>,
    pub home: Option<OsString>,
    pub xdg_config_dirs: Option<OsString>,
    /// The system's configuration folder (`/etc`).
    pub sysconfdir: PathBuf,
}

impl Env {
    /// This process's environment.
    pub fn from_process() -> Env {
        Env {
            xr_runtime_json: std::env::var_os("XR_RUNTIME_JSON"),
            xdg_config_home: std::env::var_os("XDG_CONFIG_HOME"),
            home: std::env::var_os("HOME"),
            xdg_config_dirs: std::env::var_os("XDG_CONFIG_DIRS"),
            sysconfdir: PathBuf::from("/etc"),
        }
    }

    /// The manifests the loader would try, first to last.
    pub fn candidates(&self) -> Vec<PathBuf> {
        if let Some(path) = self.xr_runtime_json.as_ref().filter(|p| !p.is_empty()) {
            return vec![PathBuf::from(path)];
        }
        let non_empty = |v: &Option<OsString>| v.clone().filter(|v| !v.is_empty());
        let mut folders: Vec<PathBuf> = Vec::new();
        match (non_empty(&self.xdg_config_home), non_empty(&self.home)) {
            (Some(config), _) => folders.push(config.into()),
            (None, Some(home)) => folders.push(Path::new(&home).join(".config")),
            (None, None) => {}
        }
        let dirs = non_empty(&self.xdg_config_dirs).unwrap_or_else(|| "/etc/xdg".into());
        folders.extend(std::env::split_paths(&dirs).filter(|d| !d.as_os_str().is_empty()));
        folders.push(self.sysconfdir.clone());
        let relative = Path::new("openxr").join(MAJOR.to_string());
        folders
            .iter()
            .flat_map(|folder| {
                let dir = folder.join(&relative);
                [
                    dir.join(format!("active_runtime.{}.json", std::env::consts::ARCH)),
                    dir.join("active_runtime.json"),
                ]
            })
            .collect()
    }
}

/// The active runtime.
#[derive(Debug, Clone, PartialEq)]
pub struct Runtime {
    pub manifest: PathBuf,
    /// The manifest's `runtime.name`, when it has one.
    pub name: Option<String>,
    /// The runtime's library: a file, or a bare name the system's library search resolves.
    pub library: PathBuf,
}

/// Why no runtime can be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RuntimeError {
    #[error(
        "no OpenXR runtime is installed or active: none of {} exists. Install a runtime \
         (Monado, SteamVR, WiVRn, ALVR), make it the active one (its setup does, or link its \
         manifest to ~/.config/openxr/1/active_runtime.json), or name a manifest in \
         XR_RUNTIME_JSON",
        list(searched)
    )]
    NoRuntime { searched: Vec<PathBuf> },
    #[error("{path}: not an OpenXR runtime manifest ({reason})")]
    Manifest { path: PathBuf, reason: String },
    #[error(
        "{manifest}: the runtime's library {library} does not exist (the runtime was removed or \
         moved; reinstall it or make another one active)"
    )]
    Library { manifest: PathBuf, library: PathBuf },
}

fn list(paths: &[PathBuf]) -> String {
    let names: Vec<_> = paths.iter().map(|p| p.display().to_string()).collect();
    names.join(", ")
}

#[derive(serde::Deserialize)]
struct Manifest {
    file_format_version: String,
    runtime: ManifestRuntime,
}

#[derive(serde::Deserialize)]
struct ManifestRuntime {
    library_path: String,
    name: Option<String>,
}

/// The runtime the loader would load under `env`: the first candidate manifest that exists,
/// read and checked (its library present where it names a file).
pub fn active(env: &Env) -> Result<Runtime, RuntimeError> {
    let searched = env.candidates();
    let Some(path) = searched.iter().find(|p| p.exists()) else {
        return Err(RuntimeError::NoRuntime { searched });
    };
    read_manifest(path)
}

/// Reads and checks one runtime manifest.
pub fn read_manifest(path: &Path) -> Result<Runtime, RuntimeError> {
    let bad = |reason: String| RuntimeError::Manifest {
        path: path.to_path_buf(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let manifest: Manifest = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if !manifest.file_format_version.starts_with("1.") {
        return Err(bad(format!(
            "file_format_version {} where 1.x.y was expected",
            manifest.file_format_version
        )));
    }
    let written = manifest.runtime.library_path;
    if written.is_empty() {
        return Err(bad("runtime.library_path is empty".into()));
    }
    let library = if written.contains('/') {
        let written = Path::new(&written);
        let full = match path.parent() {
            Some(dir) if written.is_relative() => dir.join(written),
            _ => written.to_path_buf(),
        };
        if !full.exists() {
            return Err(RuntimeError::Library {
                manifest: path.to_path_buf(),
                library: full,
            });
        }
        full
    } else {
        PathBuf::from(written)
    };
    Ok(Runtime {
        manifest: path.to_path_buf(),
        name: manifest.runtime.name,
        library,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env_in(root: &Path) -> Env {
        Env {
            xr_runtime_json: None,
            xdg_config_home: None,
            home: Some(root.join("home").into()),
            xdg_config_dirs: Some(root.join("xdg").into()),
            sysconfdir: root.join("etc"),
        }
    }

    fn write(path: &Path, text: &str) {
        std::fs::create_dir_all(path.parent().expect("parent")).expect("mkdir");
        std::fs::write(path, text).expect("write");
    }

    const MONADO: &str = r#"{"file_format_version": "1.0.0",
        "runtime": {"name": "Monado", "library_path": "../../lib/libopenxr_monado.so"}}"#;

    #[test]
    fn the_search_order_is_the_loader_s() {
        let env = Env {
            xdg_config_dirs: Some("/a:/b".into()),
            home: Some("/home/u".into()),
            sysconfdir: "/etc".into(),
            ..Env::default()
        };
        let arch = std::env::consts::ARCH;
        let c = env.candidates();
        let expected: Vec<PathBuf> = ["/home/u/.config", "/a", "/b", "/etc"]
            .iter()
            .flat_map(|d| {
                [
                    PathBuf::from(format!("{d}/openxr/1/active_runtime.{arch}.json")),
                    PathBuf::from(format!("{d}/openxr/1/active_runtime.json")),
                ]
            })
            .collect();
        assert_eq!(c, expected);
        let set = Env {
            xdg_config_home: Some("/c".into()),
            ..env.clone()
        };
        assert!(set.candidates()[0].starts_with("/c/openxr/1"));
        let forced = Env {
            xr_runtime_json: Some("/r.json".into()),
            ..env
        };
        assert_eq!(forced.candidates(), vec![PathBuf::from("/r.json")]);
        // XDG_CONFIG_DIRS unset: /etc/xdg.
        let default = Env {
            sysconfdir: "/etc".into(),
            ..Env::default()
        };
        assert_eq!(
            default.candidates()[0],
            PathBuf::from(format!("/etc/xdg/openxr/1/active_runtime.{arch}.json"))
        );
    }

    #[test]
    fn none_installed_names_every_place_looked_at() {
        let dir = tempfile::tempdir().expect("tempdir");
        let err = active(&env_in(dir.path())).expect_err("nothing installed");
        let RuntimeError::NoRuntime { searched } = &err else {
            panic!("{err}");
        };
        assert_eq!(searched.len(), 6);
        let text = err.to_string();
        assert!(
            text.contains("home/.config/openxr/1/active_runtime.json"),
            "{text}"
        );
        assert!(text.contains("Monado"), "{text}");
    }

    #[test]
    fn the_user_s_runtime_wins_and_its_library_is_found_beside_it() {
        let dir = tempfile::tempdir().expect("tempdir");
        let env = env_in(dir.path());
        let user = dir.path().join("home/.config/openxr/1/active_runtime.json");
        write(&user, MONADO);
        write(
            &dir.path().join("etc/openxr/1/active_runtime.json"),
            r#"{"file_format_version": "1.0.0", "runtime": {"library_path": "libother.so"}}"#,
        );
        // The library is missing: said so, with where it was looked for.
        let err = active(&env).expect_err("no library");
        assert!(
            matches!(&err, RuntimeError::Library { library, .. }
                if library.ends_with("lib/libopenxr_monado.so")),
            "{err}"
        );
        write(&dir.path().join("home/.config/lib/libopenxr_monado.so"), "");
        let found = active(&env).expect("runtime");
        assert_eq!(found.manifest, user);
        assert_eq!(found.name.as_deref(), Some("Monado"));
        // The system's runtime, by a bare name, once the user's is gone.
        std::fs::remove_file(&user).expect("rm");
        let system = active(&env).expect("system runtime");
        assert_eq!(system.library, PathBuf::from("libother.so"));
        assert_eq!(system.name, None);
    }

    #[test]
    fn broken_manifests_say_what_is_wrong() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("r.json");
        for (text, says) in [
            ("{", "EOF"),
            (
                r#"{"runtime": {"library_path": "x.so"}}"#,
                "file_format_version",
            ),
            (
                r#"{"file_format_version": "2.0.0", "runtime": {"library_path": "x.so"}}"#,
                "2.0.0",
            ),
            (
                r#"{"file_format_version": "1.0.0", "runtime": {"library_path": ""}}"#,
                "empty",
            ),
        ] {
            write(&path, text);
            let err = read_manifest(&path).expect_err(text).to_string();
            assert!(
                err.contains("r.json") && err.contains(says),
                "{text}: {err}"
            );
        }
        let env = Env {
            xr_runtime_json: Some(dir.path().join("absent.json").into()),
            ..Env::default()
        };
        assert!(
            matches!(active(&env), Err(RuntimeError::NoRuntime { searched }) if searched.len() == 1)
        );
    }
}

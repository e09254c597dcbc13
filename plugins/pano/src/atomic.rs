//! Files written whole or not at all: every file VISPI writes goes to a temporary file beside
//! its destination, is flushed to the disk and renamed over it, so a process killed at any
//! instant leaves the destination as it was or as it should be, never half written.
//!
//! The temporary is `.NAME.PID-N.tmp` in the destination's folder (hidden, one per write, so two
//! writers of one file never share it); a failed write removes it, and one a killed process left
//! behind goes at the next write of the same file, once it is older than [`STALE_AFTER`].

use std::io::{self, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// A write takes milliseconds to seconds: a temporary file older than this was left by a process
/// killed while writing, and goes at the next write of its file.
pub const STALE_AFTER: Duration = Duration::from_secs(600);

/// Writes `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_with(path, |tmp| {
        let mut file = std::fs::File::create(tmp)?;
        file.write_all(bytes)
    })
}

/// Lets `write` make the file at the temporary path it is given (with any writer: an image
/// encoder, the exr crate), then syncs it and renames it over `path`. `write`'s error type
/// takes the I/O errors of the steps around it.
pub fn write_with<E: From<io::Error>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let tmp = temporary_beside(path)?;
    let written = write(&tmp).and_then(|()| {
        std::fs::File::open(&tmp)?.sync_all()?;
        Ok(std::fs::rename(&tmp, path)?)
    });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    } else {
        remove_stale_temporaries(path);
    }
    written
}

/// The folder `path` is in (`.` for a bare file name), where its temporary goes.
pub fn folder_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

fn temporary_beside(path: &Path) -> io::Result<PathBuf> {
    static COUNT: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not a file name"))?;
    let n = COUNT.fetch_add(1, Ordering::Relaxed);
    Ok(folder_of(path).join(format!(
        ".{}.{}-{n}.tmp",
        name.to_string_lossy(),
        std::process::id()
    )))
}

fn remove_stale_temporaries(path: &Path) {
    let Some(prefix) = path
        .file_name()
        .map(|n| format!(".{}.", n.to_string_lossy()))
    else {
        return;
    };
    for entry in std::fs::read_dir(folder_of(path))
        .into_iter()
        .flatten()
        .flatten()
    {
        let file = entry.file_name().to_string_lossy().into_owned();
        let stale = entry
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > STALE_AFTER);
        if file.starts_with(&prefix) && file.ends_with(".tmp") && stale {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_write_replaces_the_file_and_leaves_nothing_beside_it() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_owned();
        let path = dir.join("scene.ron");
        write(&path, b"first").unwrap();
        write(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        assert_eq!(names(&dir), ["scene.ron"]);
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_removes_its_temporary() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_owned();
        let path = dir.join("mask.png");
        write(&path, b"old").unwrap();
        let failed = write_with(&path, |tmp| {
            std::fs::write(tmp, b"half")?;
            Err(io::Error::other("the encoder gave up"))
        });
        assert_eq!(failed.unwrap_err().to_string(), "the encoder gave up");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(names(&dir), ["mask.png"]);
        // A folder that does not exist: the error, and no file anywhere.
        let missing = dir.join("no").join("such.png");
        assert_eq!(
            write(&missing, b"x").unwrap_err().kind(),
            io::ErrorKind::NotFound
        );
    }

    #[test]
    fn a_temporary_left_by_a_killed_writer_goes_at_the_next_write_once_stale() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_owned();
        let path = dir.join("lights.ron");
        let fresh = dir.join(".lights.ron.1-0.tmp");
        let stale = dir.join(".lights.ron.2-0.tmp");
        let other = dir.join(".rgb.png.3-0.tmp");
        for p in [&fresh, &stale, &other] {
            std::fs::write(p, b"left").unwrap();
        }
        let old = std::time::SystemTime::now() - STALE_AFTER - Duration::from_secs(60);
        for p in [&stale, &other] {
            std::fs::File::options()
                .write(true)
                .open(p)
                .unwrap()
                .set_modified(old)
                .unwrap();
        }
        write(&path, b"new").unwrap();
        assert_eq!(
            names(&dir),
            [".lights.ron.1-0.tmp", ".rgb.png.3-0.tmp", "lights.ron"]
        );
    }
}

//! Autosave and recovery: work not yet saved is written to a recovery file every so many seconds
//! of changes, by a thread of its own (a frame never waits for the disk), and offered back when
//! the scene is next opened.
//!
//! * **Where.** Beside the scene as `NAME.ron.autosave` once the scene is on disk; in the cache
//!   folder (`~/.cache/vispi/autosave/NAME-HASH.ron.autosave`, the hash of the scene's absolute
//!   path) while it has never been saved, since the folder of a photo may not be the user's.
//! * **What.** A [`RecoveryFile`]: the scene's path and its whole file, relative paths as the
//!   scene has them. The user's removal mask is a file of its own already, written when applied
//!   and never overwritten (its name is its pixels' hash), so the scene's reference is enough.
//! * **When.** [`Autosave::follow`] sees the document each frame; the first change after a write
//!   starts the clock, and when it runs out the newest state is written (through a temporary file
//!   renamed into place, so a kill at any instant leaves the previous recovery file or the new
//!   one). A save, or undoing back to what is saved, removes the recovery file; so does
//!   discarding the changes on quit. A killed editor leaves it for [`find`].

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};

use scene::SceneFile;
use serde::{Deserialize, Serialize};

use crate::Document;

/// The newest recovery format this crate reads and the one it writes.
pub const RECOVERY_VERSION: u32 = 1;

/// Seconds of changes between autosaves unless the user chose otherwise.
pub const DEFAULT_EVERY_S: u32 = 60;

/// What a recovery file holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecoveryFile {
    /// The format's version.
    pub version: u32,
    /// The scene file the work belongs to, absolute.
    pub scene: PathBuf,
    /// The document's file; its relative paths start from the scene's folder.
    pub file: SceneFile,
}

impl RecoveryFile {
    /// The file's text.
    pub fn to_ron(&self) -> String {
        let config = ron::ser::PrettyConfig::default()
            .struct_names(false)
            .extensions(ron::extensions::Extensions::IMPLICIT_SOME);
        // Plain numbers, strings, lists and options: encoding cannot fail.
        ron::ser::to_string_pretty(self, config).unwrap_or_default() + "\n"
    }

    /// Parses `text`; why not, in words with the line and column.
    pub fn from_ron(text: &str) -> Result<RecoveryFile, String> {
        let file: RecoveryFile = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(text)
            .map_err(|e| e.to_string())?;
        if file.version > RECOVERY_VERSION {
            return Err(format!(
                "recovery format {} is newer than this VISPI reads ({RECOVERY_VERSION})",
                file.version
            ));
        }
        Ok(file)
    }
}

/// The recovery file of the scene at `scene`: beside it when `on_disk`, in the cache folder
/// otherwise (`None` when there is no cache folder).
pub fn recovery_path(scene: &Path, on_disk: bool) -> Option<PathBuf> {
    if on_disk {
        Some(beside(scene))
    } else {
        in_cache(scene)
    }
}

/// Every place a recovery file of `scene` may be.
pub fn candidates(scene: &Path) -> Vec<PathBuf> {
    std::iter::once(beside(scene))
        .chain(in_cache(scene))
        .collect()
}

fn beside(scene: &Path) -> PathBuf {
    let mut name = scene.as_os_str().to_owned();
    name.push(".autosave");
    PathBuf::from(name)
}

fn in_cache(scene: &Path) -> Option<PathBuf> {
    let absolute = absolute(scene);
    let stem = absolute
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    // FNV-1a of the path: stable across runs and machines, unlike std's hasher.
    let hash = absolute
        .as_os_str()
        .as_encoded_bytes()
        .iter()
        .fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        });
    let folder = crate::recent::cache_folder()?.join("autosave");
    Some(folder.join(format!("{stem}-{hash:016x}.ron.autosave")))
}

fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_owned())
}

/// Work autosaved and not saved since.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    /// The recovery file.
    pub path: PathBuf,
    /// The work it holds.
    pub file: SceneFile,
    /// When the recovery file was written.
    pub written: SystemTime,
}

/// The work on `scene` that a recovery file holds and the scene file does not: the newest
/// recovery file that parses, names this scene, is newer than the scene file (or there is none)
/// and differs from `saved`, the scene's file as read (`None` for a scene never saved). A
/// recovery file that does not parse is skipped: it is never what a completed autosave wrote.
pub fn find(scene: &Path, saved: Option<&SceneFile>) -> Option<Found> {
    let scene_written = std::fs::metadata(scene).and_then(|m| m.modified()).ok();
    let me = absolute(scene);
    candidates(scene)
        .into_iter()
        .filter_map(|path| {
            let written = std::fs::metadata(&path).and_then(|m| m.modified()).ok()?;
            let file = RecoveryFile::from_ron(&std::fs::read_to_string(&path).ok()?).ok()?;
            (file.scene == me
                && scene_written.is_none_or(|s| written >= s)
                && saved != Some(&file.file))
            .then_some(Found {
                path,
                file: file.file,
                written,
            })
        })
        .max_by_key(|f| f.written)
}

/// What the autosave thread did.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The work is on disk.
    Written {
        /// The recovery file.
        path: PathBuf,
        /// When it was written.
        at: SystemTime,
    },
    /// It could not be written.
    Failed {
        /// The recovery file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

enum Message {
    /// The newest state of the work, due on disk `after` this from the first change not written.
    Changed {
        path: PathBuf,
        text: String,
        after: Duration,
    },
    /// Forget what is pending and remove these files.
    Clean(Vec<PathBuf>),
}

/// The autosave thread. Dropping it stops the thread (what is pending is not written: the editor
/// only stops once the user saved or discarded the work) after it has done what it was sent.
#[derive(Debug)]
pub struct Autosaver {
    to_thread: Option<mpsc::Sender<Message>>,
    /// Behind a lock so that the saver can live in shared state (an ECS resource).
    outcomes: std::sync::Mutex<mpsc::Receiver<Outcome>>,
    thread: Option<JoinHandle<()>>,
}

impl Default for Autosaver {
    fn default() -> Self {
        Self::start()
    }
}

impl Autosaver {
    /// The autosave thread started (none when the system refuses a thread: then nothing is
    /// autosaved, and the editor goes on).
    pub fn start() -> Autosaver {
        let (to_thread, messages) = mpsc::channel();
        let (report, outcomes) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("vispi-autosave".into())
            .spawn(move || autosave_thread(&messages, &report))
            .ok();
        Autosaver {
            to_thread: Some(to_thread),
            outcomes: std::sync::Mutex::new(outcomes),
            thread,
        }
    }

    fn send(&self, message: Message) {
        if let Some(tx) = &self.to_thread {
            // The thread only stops when this sender is dropped.
            let _ = tx.send(message);
        }
    }

    /// What the thread has done since the last call.
    pub fn outcomes(&self) -> Vec<Outcome> {
        self.outcomes
            .lock()
            .map(|rx| rx.try_iter().collect())
            .unwrap_or_default()
    }
}

impl Drop for Autosaver {
    fn drop(&mut self) {
        self.to_thread = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

fn autosave_thread(messages: &mpsc::Receiver<Message>, report: &mpsc::Sender<Outcome>) {
    let mut pending: Option<(PathBuf, String)> = None;
    let mut due: Option<Instant> = None;
    loop {
        let message = match due {
            Some(due) => match messages.recv_timeout(due.saturating_duration_since(Instant::now()))
            {
                Ok(m) => Some(m),
                Err(mpsc::RecvTimeoutError::Timeout) => None,
                Err(mpsc::RecvTimeoutError::Disconnected) => return,
            },
            None => match messages.recv() {
                Ok(m) => Some(m),
                Err(_) => return,
            },
        };
        match message {
            Some(Message::Changed { path, text, after }) => {
                let at = Instant::now() + after;
                due = Some(due.map_or(at, |d| d.min(at)));
                pending = Some((path, text));
            }
            Some(Message::Clean(paths)) => {
                (pending, due) = (None, None);
                for path in paths {
                    let _ = std::fs::remove_file(path);
                }
            }
            None => {
                due = None;
                if let Some((path, text)) = pending.take() {
                    let written = path
                        .parent()
                        .map_or(Ok(()), std::fs::create_dir_all)
                        .and_then(|()| pano::atomic::write(&path, text.as_bytes()));
                    let _ = report.send(match written {
                        Ok(()) => Outcome::Written {
                            path,
                            at: SystemTime::now(),
                        },
                        Err(e) => Outcome::Failed {
                            path,
                            reason: e.to_string(),
                        },
                    });
                }
            }
        }
    }
}

/// The editor's side of autosave: sends each new state of the document once, and cleans up
/// after a save.
#[derive(Debug, Default)]
pub struct Autosave {
    saver: Autosaver,
    /// Seconds of changes between writes; `None`: off.
    pub every: Option<Duration>,
    /// The recovery file last sent to and the state sent.
    sent: Option<(PathBuf, SceneFile)>,
    /// The last thing the thread did.
    pub last: Option<Outcome>,
    /// The document's work was thrown away: nothing more is sent until another opens.
    stopped: bool,
}

impl Autosave {
    /// Autosave every `every` (`None`: off).
    pub fn new(every: Option<Duration>) -> Autosave {
        Autosave {
            every,
            ..Autosave::default()
        }
    }

    /// `every_s` seconds as the interval (0: off).
    pub fn interval(every_s: u32) -> Option<Duration> {
        (every_s > 0).then(|| Duration::from_secs(u64::from(every_s)))
    }

    /// Looks at the document (call it once a frame): unsaved work goes to the thread, a saved
    /// document's recovery file is removed. Returns what the thread did since the last call.
    pub fn follow(&mut self, doc: &Document) -> Vec<Outcome> {
        let path = &doc.scene().path;
        let want = match self.every {
            _ if self.stopped => None,
            Some(every) if doc.has_unsaved_work() => {
                recovery_path(path, doc.is_on_disk()).map(|recovery| (recovery, doc.file(), every))
            }
            _ => None,
        };
        match want {
            Some((recovery, file, _))
                if self
                    .sent
                    .as_ref()
                    .is_some_and(|(p, f)| *p == recovery && f == file) => {}
            Some((recovery, file, every)) => {
                if let Some((old, _)) = self.sent.take().filter(|(old, _)| *old != recovery) {
                    self.saver.send(Message::Clean(vec![old]));
                }
                let text = RecoveryFile {
                    version: RECOVERY_VERSION,
                    scene: absolute(path),
                    file: file.clone(),
                }
                .to_ron();
                self.saver.send(Message::Changed {
                    path: recovery.clone(),
                    text,
                    after: every,
                });
                self.sent = Some((recovery, file.clone()));
            }
            None if !doc.has_unsaved_work() && !self.stopped => {
                if let Some((old, _)) = self.sent.take() {
                    let mut paths = candidates(path);
                    if !paths.contains(&old) {
                        paths.push(old);
                    }
                    self.saver.send(Message::Clean(paths));
                }
            }
            // Off with work unsaved: the last recovery file stays.
            None => self.sent = None,
        }
        let outcomes = self.saver.outcomes();
        if let Some(last) = outcomes.last() {
            self.last = Some(last.clone());
        }
        outcomes
    }

    /// The user threw the work on `scene` away: its recovery files go.
    pub fn discard(&mut self, scene: &Path) {
        let mut paths = candidates(scene);
        paths.extend(self.sent.take().map(|(p, _)| p));
        self.saver.send(Message::Clean(paths));
    }

    /// Nothing more of this document is autosaved (its work was thrown away as it closes).
    pub fn stop(&mut self) {
        self.stopped = true;
    }

    /// Another document is open: what was sent belongs to the last one.
    pub fn reset(&mut self) {
        self.sent = None;
        self.stopped = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("vispi-recovery-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).ok();
        dir
    }

    fn wait_for(mut done: impl FnMut() -> bool) -> bool {
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(5) {
            if done() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        false
    }

    fn piece(x: f32) -> scene::Piece {
        scene::Piece {
            asset: "chair.glb".into(),
            name: None,
            translation_m: [x, 0.0, 0.0],
            rotation_deg: [0.0; 3],
            scale: [1.0; 3],
            material: None,
        }
    }

    #[test]
    fn a_recovery_file_round_trips_and_a_newer_format_is_refused() {
        let mut file = SceneFile::new("bundle");
        file.furniture.push(piece(0.5));
        let r = RecoveryFile {
            version: RECOVERY_VERSION,
            scene: "/rooms/a.ron".into(),
            file,
        };
        assert_eq!(RecoveryFile::from_ron(&r.to_ron()), Ok(r.clone()));
        let newer = r.to_ron().replacen("version: 1", "version: 9", 1);
        assert!(RecoveryFile::from_ron(&newer).is_err_and(|e| e.contains("newer")));
        assert!(RecoveryFile::from_ron("(version: 1").is_err());
        assert!(RecoveryFile::from_ron("").is_err());
    }

    /// Unsaved work is written after the interval, found again, and removed by a save; undoing
    /// back to the saved file removes it too.
    #[test]
    fn work_is_autosaved_found_and_removed_by_a_save() {
        let dir = folder("cycle");
        let scene_path = dir.join("room.ron");
        let mut doc = Document::new_at(&scene_path, SceneFile::new("bundle"));
        assert!(doc.save().is_ok());
        let mut autosave = Autosave::new(Some(Duration::from_millis(30)));
        autosave.follow(&doc);
        let recovery = dir.join("room.ron.autosave");
        assert!(!recovery.exists(), "nothing to save yet");

        doc.edit("Place", |f| f.furniture.push(piece(1.0)));
        autosave.follow(&doc);
        assert!(wait_for(|| {
            autosave.follow(&doc);
            autosave.last
                == Some(Outcome::Written {
                    path: recovery.clone(),
                    at: match &autosave.last {
                        Some(Outcome::Written { at, .. }) => *at,
                        _ => SystemTime::UNIX_EPOCH,
                    },
                })
        }));
        assert!(recovery.exists());
        let found = find(&scene_path, Some(&SceneFile::new("bundle")));
        assert_eq!(found.as_ref().map(|f| f.file.furniture.len()), Some(1));
        // What is on disk already holds it: nothing to offer.
        assert_eq!(find(&scene_path, Some(doc.file())), None);

        doc.undo();
        autosave.follow(&doc);
        assert!(wait_for(|| !recovery.exists()), "back to the saved file");

        doc.redo();
        autosave.follow(&doc);
        assert!(wait_for(|| recovery.exists()));
        assert!(doc.save().is_ok());
        autosave.follow(&doc);
        assert!(wait_for(|| !recovery.exists()), "saved");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A new scene as it opened is not work to keep: nothing is autosaved until an edit.
    #[test]
    fn a_new_scene_is_autosaved_only_once_edited() {
        let dir = folder("new");
        let scene_path = dir.join("photo.ron");
        let mut doc = Document::new_at(&scene_path, SceneFile::new("photo.jpg"));
        assert!(doc.is_dirty() && !doc.has_unsaved_work());
        let mut autosave = Autosave::new(Some(Duration::ZERO));
        autosave.follow(&doc);
        std::thread::sleep(Duration::from_millis(50));
        let none = autosave.follow(&doc);
        assert!(none.is_empty(), "nothing written: {none:?}");
        doc.edit("Place", |f| f.furniture.push(piece(1.0)));
        assert!(doc.has_unsaved_work());
        assert!(wait_for(|| !autosave.follow(&doc).is_empty()));
        let cached = recovery_path(&scene_path, false).unwrap_or_default();
        assert!(cached.exists());
        assert_eq!(
            find(&scene_path, None).map(|f| f.path),
            Some(cached.clone())
        );
        doc.undo();
        autosave.follow(&doc);
        assert!(wait_for(|| !cached.exists()), "undone back to nothing");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The clock starts at the first change after a write: a stream of changes is written once
    /// the interval after the first has passed, with the newest state.
    #[test]
    fn changes_are_written_every_interval_with_the_newest_state() {
        let dir = folder("clock");
        let scene_path = dir.join("room.ron");
        let mut doc = Document::new_at(&scene_path, SceneFile::new("bundle"));
        assert!(doc.save().is_ok());
        let mut autosave = Autosave::new(Some(Duration::from_millis(300)));
        let recovery = dir.join("room.ron.autosave");
        let start = Instant::now();
        for i in 0..10 {
            doc.edit("Move", |f| f.furniture = vec![piece(i as f32)]);
            autosave.follow(&doc);
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(!recovery.exists() || start.elapsed() >= Duration::from_millis(300));
        assert!(wait_for(|| recovery.exists()));
        assert!(start.elapsed() >= Duration::from_millis(290));
        let text = std::fs::read_to_string(&recovery).unwrap_or_default();
        let written = RecoveryFile::from_ron(&text).map(|r| r.file.furniture[0].translation_m[0]);
        assert_eq!(written, Ok(9.0));
        autosave.discard(&scene_path);
        assert!(wait_for(|| !recovery.exists()));
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A scene never saved is autosaved in the cache folder; an older recovery file than the
    /// scene, one of another scene or one that does not parse is not offered.
    #[test]
    fn unsaved_scenes_go_to_the_cache_and_stale_files_are_not_offered() {
        let dir = folder("cache");
        let scene_path = dir.join("photo.ron");
        let cached = in_cache(&scene_path);
        assert_eq!(recovery_path(&scene_path, false), cached);
        assert_eq!(
            recovery_path(&scene_path, true),
            Some(dir.join("photo.ron.autosave"))
        );
        assert!(
            cached
                .as_ref()
                .is_some_and(|c| c.starts_with(crate::recent::cache_folder().unwrap_or_default()))
        );
        assert_ne!(in_cache(&dir.join("other.ron")), cached);

        let write = |path: &Path, scene: &Path, x: f32| {
            let mut file = SceneFile::new("photo.jpg");
            file.furniture.push(piece(x));
            let r = RecoveryFile {
                version: RECOVERY_VERSION,
                scene: absolute(scene),
                file,
            };
            assert!(pano::atomic::write(path, r.to_ron().as_bytes()).is_ok());
        };
        let beside_file = dir.join("photo.ron.autosave");
        write(&beside_file, &scene_path, 2.0);
        assert_eq!(
            find(&scene_path, None).map(|f| f.file.furniture[0].translation_m[0]),
            Some(2.0)
        );
        write(&beside_file, &dir.join("other.ron"), 2.0);
        assert_eq!(find(&scene_path, None), None, "another scene's");
        std::fs::write(&beside_file, "(version: 1, scene: \"").ok();
        assert_eq!(find(&scene_path, None), None, "cut short");
        write(&beside_file, &scene_path, 2.0);
        std::thread::sleep(Duration::from_millis(20));
        assert!(
            pano::atomic::write(&scene_path, SceneFile::new("photo.jpg").to_ron().as_bytes())
                .is_ok()
        );
        assert_eq!(
            find(&scene_path, Some(&SceneFile::new("photo.jpg"))),
            None,
            "older than the scene"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! The open scene with its undo and redo stacks.

use std::path::Path;
use std::time::Instant;

use lighting::LightsFile;

use scene::{Scene, SceneError, SceneFile};

/// At most this many edits can be undone; the oldest go first. A scene file is a few KB, so the
/// history costs a few MB at most.
pub const UNDO_LIMIT: usize = 500;

/// One entry of the history: what the edit was called and the file before it.
#[derive(Clone, Debug, PartialEq)]
pub struct Edit {
    /// What the edit is called in the history and the Edit menu.
    pub label: String,
    before: SceneFile,
}

/// A scene being edited.
#[derive(Debug, Clone)]
pub struct Document {
    scene: Scene,
    undo: Vec<Edit>,
    redo: Vec<Edit>,
    /// The file as it was last read or written; `None` for a scene never saved.
    saved: Option<SceneFile>,
    /// The lights the scene opened with where its file has none (a fit's); the file takes its
    /// own copy at the first light edit.
    lights_base: Option<LightsFile>,
    /// The last edit that asked to be merged with the next of its name, and when.
    pub(crate) merging: Option<(String, Instant)>,
}

impl Document {
    /// A document of `scene` as read from its file.
    pub fn open(scene: Scene) -> Document {
        let saved = Some(scene.file.clone());
        Document {
            scene,
            undo: Vec::new(),
            redo: Vec::new(),
            saved,
            lights_base: None,
            merging: None,
        }
    }

    /// A new scene that will be saved at `path` (not written yet).
    pub fn new_at(path: &Path, file: SceneFile) -> Document {
        Document {
            scene: Scene::at(path, file),
            undo: Vec::new(),
            redo: Vec::new(),
            saved: None,
            lights_base: None,
            merging: None,
        }
    }

    /// The scene: its path, its file and which of its assets are missing.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The scene file as it stands, edits applied.
    pub fn file(&self) -> &SceneFile {
        &self.scene.file
    }

    /// The lights shown: the file's own, else those the scene opened with.
    pub fn lights(&self) -> Option<&LightsFile> {
        self.scene
            .file
            .lights
            .as_ref()
            .or(self.lights_base.as_ref())
    }

    /// The lights shown while the file has none of its own (what the fit found on opening).
    pub fn set_lights_base(&mut self, lights: LightsFile) {
        self.lights_base = Some(lights);
    }

    /// Whether the file differs from what is on disk (always, for a scene never saved).
    pub fn is_dirty(&self) -> bool {
        self.saved.as_ref() != Some(&self.scene.file)
    }

    /// Whether closing would lose something: the file differs from what is on disk, or, for a
    /// scene never saved, an edit was made (a new scene as it opened holds nothing of the
    /// user's: opening the photo again makes it again).
    pub fn has_unsaved_work(&self) -> bool {
        match &self.saved {
            Some(saved) => *saved != self.scene.file,
            None => !self.undo.is_empty(),
        }
    }

    /// Whether the scene has been read from or written to its file (not a new scene).
    pub fn is_on_disk(&self) -> bool {
        self.saved.is_some()
    }

    /// Applies `change` as one undoable edit named `label`. An edit that changes nothing leaves
    /// no entry. Clears the redo stack. Returns whether the file changed.
    pub fn edit(&mut self, label: impl Into<String>, change: impl FnOnce(&mut SceneFile)) -> bool {
        let before = self.scene.file.clone();
        let mut file = before.clone();
        change(&mut file);
        if file == before {
            return false;
        }
        self.undo.push(Edit {
            label: label.into(),
            before,
        });
        if self.undo.len() > UNDO_LIMIT {
            self.undo.remove(0);
        }
        self.redo.clear();
        self.replace(file);
        true
    }

    /// Changes the file as part of the last edit, without a new entry: what an edit settles into
    /// once more is known (a placed piece set down when its size arrives). Undo restores the file
    /// from before that edit. With no edit to amend it is a new edit, named "Settle".
    pub fn amend(&mut self, change: impl FnOnce(&mut SceneFile)) {
        if self.undo.is_empty() {
            self.edit("Settle", change);
            return;
        }
        let mut file = self.scene.file.clone();
        change(&mut file);
        self.replace(file);
    }

    /// Restores the file before the last edit; its label, or `None` when there is nothing to undo.
    pub fn undo(&mut self) -> Option<String> {
        let edit = self.undo.pop()?;
        let label = edit.label.clone();
        self.redo.push(Edit {
            label: edit.label,
            before: self.scene.file.clone(),
        });
        self.replace(edit.before);
        Some(label)
    }

    /// Re-applies the last undone edit; its label, or `None`.
    pub fn redo(&mut self) -> Option<String> {
        let edit = self.redo.pop()?;
        let label = edit.label.clone();
        self.undo.push(Edit {
            label: edit.label,
            before: self.scene.file.clone(),
        });
        self.replace(edit.before);
        Some(label)
    }

    /// The labels of the edits that undo would revert, the last first.
    pub fn undo_labels(&self) -> impl Iterator<Item = &str> {
        self.undo.iter().rev().map(|e| e.label.as_str())
    }

    /// The labels that redo would re-apply, the next first.
    pub fn redo_labels(&self) -> impl Iterator<Item = &str> {
        self.redo.iter().rev().map(|e| e.label.as_str())
    }

    /// Saves to the scene's path (atomically, the previous file kept as `.bak`).
    pub fn save(&mut self) -> Result<(), SceneError> {
        self.scene.save()?;
        self.saved = Some(self.scene.file.clone());
        Ok(())
    }

    /// Saves to `path`, with the relative paths rewritten for its folder; the document then lives
    /// there. On error nothing changes.
    pub fn save_as(&mut self, path: &Path) -> Result<(), SceneError> {
        self.scene.save_as(path)?;
        self.saved = Some(self.scene.file.clone());
        Ok(())
    }

    /// The scene with `file`, its missing assets found again (indices move when pieces come and go).
    fn replace(&mut self, file: SceneFile) {
        self.scene = Scene::at(&self.scene.path, file);
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use scene::Piece;

    /// A scratch folder; `path` as the tests name it.
    pub(crate) struct Dir {
        pub path: std::path::PathBuf,
        _dir: tempfile::TempDir,
    }

    impl Dir {
        fn new() -> Dir {
            let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("a scratch folder: {e}"));
            Dir {
                path: dir.path().to_path_buf(),
                _dir: dir,
            }
        }
    }

    pub(crate) fn piece(asset: &str, x: f32) -> Piece {
        Piece {
            asset: asset.into(),
            name: None,
            translation_m: [x, 0.0, 0.0],
            rotation_deg: [0.0; 3],
            scale: [1.0; 3],
            material: None,
        }
    }

    pub(crate) fn doc() -> (Dir, Document) {
        let dir = Dir::new();
        std::fs::write(dir.path.join("chair.glb"), b"not read here").ok();
        let path = dir.path.join("room.ron");
        let mut file = SceneFile::new("bundle");
        file.furniture.push(piece("chair.glb", 0.0));
        std::fs::write(&path, file.to_ron()).ok();
        let doc = Document::open(Scene::load(&path).unwrap_or_else(|e| panic!("{e}")));
        (dir, doc)
    }

    #[test]
    fn undo_and_redo_restore_exactly_and_no_op_edits_leave_no_entry() {
        let (_dir, mut doc) = doc();
        let original = doc.file().clone();
        assert!(!doc.is_dirty());
        assert!(!doc.edit("nothing", |_| {}));
        assert_eq!(doc.undo_labels().count(), 0);
        assert!(doc.edit("Move chair", |f| f.furniture[0].translation_m[0] = 1.5));
        assert!(doc.edit("Add lamp", |f| f.furniture.push(piece("lamp.glb", 2.0))));
        assert!(doc.is_dirty());
        // The new piece's asset does not exist: it is marked missing at its index.
        assert_eq!(doc.scene().missing, vec![1]);
        assert_eq!(
            doc.undo_labels().collect::<Vec<_>>(),
            ["Add lamp", "Move chair"]
        );
        let after = doc.file().clone();
        assert_eq!(doc.undo().as_deref(), Some("Add lamp"));
        assert!(doc.scene().missing.is_empty());
        assert_eq!(doc.undo().as_deref(), Some("Move chair"));
        assert_eq!(doc.undo(), None);
        assert_eq!(doc.file(), &original);
        assert!(!doc.is_dirty(), "undone back to what is saved");
        assert_eq!(doc.redo().as_deref(), Some("Move chair"));
        assert_eq!(doc.redo().as_deref(), Some("Add lamp"));
        assert_eq!(doc.redo(), None);
        assert_eq!(doc.file(), &after);
        // A new edit after an undo drops the redo stack.
        doc.undo();
        doc.edit("Turn chair", |f| f.furniture[0].rotation_deg[1] = 90.0);
        assert_eq!(doc.redo_labels().count(), 0);
    }

    #[test]
    fn save_clears_dirty_and_keeps_the_previous_file() {
        let (dir, mut doc) = doc();
        let before = std::fs::read_to_string(dir.path.join("room.ron")).unwrap_or_default();
        doc.edit("Move chair", |f| f.furniture[0].translation_m[2] = -1.0);
        assert!(doc.is_dirty());
        assert!(doc.save().is_ok());
        assert!(!doc.is_dirty());
        let bak = std::fs::read_to_string(dir.path.join("room.ron.bak")).unwrap_or_default();
        assert_eq!(bak, before);
        let reread = Scene::load(&dir.path.join("room.ron")).map(|s| s.file);
        assert_eq!(reread.ok().as_ref(), Some(doc.file()));
        // Undo after a save makes it dirty again.
        doc.undo();
        assert!(doc.is_dirty());
    }

    #[test]
    fn amend_joins_the_last_edit() {
        let (_dir, mut doc) = doc();
        let original = doc.file().clone();
        doc.amend(|f| f.furniture[0].translation_m[1] = -1.0);
        assert_eq!(doc.undo_labels().collect::<Vec<_>>(), ["Settle"]);
        doc.undo();
        doc.edit("Place lamp", |f| f.furniture.push(piece("lamp.glb", 1.0)));
        doc.amend(|f| f.furniture[1].translation_m[1] = -1.6);
        assert_eq!(doc.undo_labels().collect::<Vec<_>>(), ["Place lamp"]);
        assert_eq!(doc.file().furniture[1].translation_m, [1.0, -1.6, 0.0]);
        doc.undo();
        assert_eq!(doc.file(), &original);
    }

    #[test]
    fn the_history_is_bounded() {
        let (_dir, mut doc) = doc();
        for i in 0..UNDO_LIMIT + 10 {
            doc.edit("Move", |f| f.furniture[0].translation_m[0] = i as f32 + 1.0);
        }
        assert_eq!(doc.undo_labels().count(), UNDO_LIMIT);
    }

    #[test]
    fn a_failed_save_changes_nothing() {
        let (dir, mut doc) = doc();
        doc.edit("Move chair", |f| f.furniture[0].translation_m[0] = 3.0);
        let target = dir.path.join("no-such-folder").join("room.ron");
        assert!(doc.save_as(&target).is_err());
        assert!(doc.is_dirty());
        assert_eq!(doc.scene().path, dir.path.join("room.ron"));
    }
}

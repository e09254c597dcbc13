//! The edits a designer makes, as values: [`Document::apply`] turns each [`Command`] into one
//! named, undoable edit of the scene file. What a command needs of the world (which pieces are
//! selected, where the camera looks, how wide a model is) is resolved by the caller first, so the
//! editing rules live here and are tested without a window.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use glam::{Quat, Vec3};
use lighting::{LightRecord, LightsFile};
use scene::{MaterialOverride, Piece};

use crate::Document;
use crate::pose::Pose;

/// Edits of the same name with `merge` set, closer together than this, are one entry of the
/// history (a slider dragged, a field typed into).
pub const MERGE_WINDOW: Duration = Duration::from_millis(1500);

/// One edit of the document. Pieces and lights are named by their index in the scene file;
/// an index that is not there changes nothing. `label` is the edit's name in the history;
/// `merge`: a run of edits with the same label, each within [`MERGE_WINDOW`] of the one before,
/// is one entry (a colour picked by dragging, a handle's drag).
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// These pieces removed (indices into the furniture list; out of range ones are skipped).
    DeletePieces(Vec<usize>),
    /// The light at this index removed.
    DeleteLight(usize),
    /// A copy of each piece beside its original, along the piece's right by its width and 5 cm;
    /// the width is the model's along its x before scaling (`None`: not known yet, 0.5 m).
    Duplicate(Vec<(usize, Option<f32>)>),
    /// A new piece, facing +Z turned about the vertical.
    Place {
        /// Its model file (made relative to the scene's folder).
        asset: PathBuf,
        /// Where its origin stands, metres; its y is the floor's.
        at: Vec3,
        /// Its turn about +Y, radians.
        yaw_rad: f32,
    },
    /// A piece's pose (a drag, a field of the inspector).
    SetPose {
        /// The piece.
        index: usize,
        /// Its new pose.
        pose: Pose,
        /// The edit's name.
        label: String,
    },
    /// Several pieces' poses as one edit (a drag of a selection).
    SetPoses {
        /// Each piece with its new pose.
        poses: Vec<(usize, Pose)>,
        /// The edit's name.
        label: String,
    },
    /// A piece moved back against a wall, named after it.
    SnapToWall {
        /// The piece.
        index: usize,
        /// Its pose against the wall (found by the caller against the room).
        pose: Pose,
    },
    /// A piece's name.
    Rename {
        /// The piece.
        index: usize,
        /// Its name, trimmed; blank gives it back its asset's.
        name: String,
    },
    /// A piece's material override.
    SetMaterial {
        /// The piece.
        index: usize,
        /// The override; `None`: the asset's own material.
        material: Option<MaterialOverride>,
        /// The edit's name.
        label: String,
        /// Whether it may merge with the last edit of its name.
        merge: bool,
    },
    /// The room's layout corrected.
    SetLayout {
        /// The layout; `None`: back to the one fitted to the depth.
        layout: Option<room::Layout>,
        /// The edit's name.
        label: String,
        /// Whether it may merge with the last edit of its name.
        merge: bool,
    },
    /// The room drawn as its layout's planes, its depth mesh, or either as the layout allows.
    SetGeometry(room::Geometry),
    /// The mask the room is emptied with. The signals are read again with it, and again when it
    /// is undone.
    SetMask {
        /// The mask file, as typed (absolute or from the working folder; stored relative to the
        /// scene); `None`: the network's mask alone.
        mask: Option<PathBuf>,
        /// Whether the file replaces the network's mask instead of adding to it.
        replaces: bool,
    },
    /// A light's record (moved, turned, recoloured, switched).
    SetLight {
        /// The light.
        index: usize,
        /// Its new record.
        light: LightRecord,
        /// The edit's name.
        label: String,
        /// Whether it may merge with the last edit of its name.
        merge: bool,
    },
    /// A white isotropic lamp, as bright as the brightest light there.
    AddLight {
        /// Where it hangs, metres.
        at: Vec3,
    },
    /// All lights replaced (a new fit).
    SetLights {
        /// The new lights.
        lights: LightsFile,
        /// The edit's name.
        label: String,
    },
}

/// What a command did, for the caller's selection.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Applied {
    /// The file is as it was (the edit changed nothing, or named what is not there).
    Unchanged,
    /// The file changed.
    Changed,
    /// New pieces at these indices, in order: to select and to set down once their size is known.
    AddedPieces(Vec<usize>),
    /// A new light at this index.
    AddedLight(usize),
    /// What was selected is gone.
    Removed,
}

/// A command that cannot be applied; the document is unchanged.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CommandError {
    /// The mask file named is not there.
    #[error("{}: no such mask file", .0.display())]
    NoSuchMask(PathBuf),
    /// A light edit before the scene has lights (it is still opening).
    #[error("the scene has no lights yet (still opening)")]
    NoLights,
}

/// `Removed` or `Unchanged`.
fn removed(removed: bool) -> Applied {
    if removed {
        Applied::Removed
    } else {
        Applied::Unchanged
    }
}

/// `Changed` or `Unchanged`.
fn changed(changed: bool) -> Applied {
    if changed {
        Applied::Changed
    } else {
        Applied::Unchanged
    }
}

impl Document {
    /// Applies `command` as one named edit (merged into the last one where it asks to be and
    /// came within [`MERGE_WINDOW`]).
    pub fn apply(&mut self, command: Command) -> Result<Applied, CommandError> {
        self.apply_at(command, Instant::now())
    }

    /// [`Document::apply`] at a given time (what decides merging).
    pub fn apply_at(&mut self, command: Command, now: Instant) -> Result<Applied, CommandError> {
        Ok(match command {
            Command::DeletePieces(mut pieces) => {
                pieces.sort_unstable();
                pieces.dedup();
                let label = self.pieces_label("Delete", &pieces);
                removed(self.edit(label, |f| {
                    for &i in pieces.iter().rev() {
                        if i < f.furniture.len() {
                            f.furniture.remove(i);
                        }
                    }
                }))
            }
            Command::Duplicate(pieces) => {
                let copies: Vec<Piece> = pieces
                    .iter()
                    .filter_map(|&(i, width)| {
                        let mut copy = self.file().furniture.get(i)?.clone();
                        let pose = Pose::of(&copy);
                        let width = width.map_or(0.5, |w| w * pose.scale.x);
                        Pose {
                            translation: pose.translation
                                + pose.rotation * Vec3::X * (width + 0.05),
                            ..pose
                        }
                        .write_to(&mut copy);
                        Some(copy)
                    })
                    .collect();
                let indices: Vec<usize> = pieces.iter().map(|p| p.0).collect();
                let label = self.pieces_label("Duplicate", &indices);
                self.add_pieces(label, copies)
            }
            Command::Place { asset, at, yaw_rad } => {
                let mut piece = Piece {
                    asset: self.scene().relative(&asset),
                    name: None,
                    translation_m: [0.0; 3],
                    rotation_deg: [0.0; 3],
                    scale: [1.0; 3],
                    material: None,
                };
                Pose {
                    translation: at,
                    rotation: Quat::from_rotation_y(yaw_rad),
                    scale: Vec3::ONE,
                }
                .write_to(&mut piece);
                let label = format!("Place {}", piece.display_name());
                self.add_pieces(label, vec![piece])
            }
            Command::SetPose { index, pose, label } => changed(self.edit(label, |f| {
                if let Some(piece) = f.furniture.get_mut(index) {
                    pose.write_to(piece);
                }
            })),
            Command::SetPoses { poses, label } => changed(self.edit(label, |f| {
                for (index, pose) in poses {
                    if let Some(piece) = f.furniture.get_mut(index) {
                        pose.write_to(piece);
                    }
                }
            })),
            Command::SnapToWall { index, pose } => {
                let label = self.pieces_label("Snap", &[index]) + " to wall";
                changed(self.edit(label, |f| {
                    if let Some(piece) = f.furniture.get_mut(index) {
                        pose.write_to(piece);
                    }
                }))
            }
            Command::Rename { index, name } => {
                let name = name.trim().to_owned();
                changed(self.edit("Rename", |f| {
                    if let Some(piece) = f.furniture.get_mut(index) {
                        piece.name = (!name.is_empty()).then_some(name);
                    }
                }))
            }
            Command::SetMaterial {
                index,
                material,
                label,
                merge,
            } => changed(self.edit_merging(&label, merge, now, |f| {
                if let Some(piece) = f.furniture.get_mut(index) {
                    piece.material = material;
                }
            })),
            Command::SetLayout {
                layout,
                label,
                merge,
            } => changed(self.edit_merging(&label, merge, now, |f| f.layout = layout)),
            Command::SetGeometry(geometry) => {
                let label = format!("Draw the room as {}", geometry.label());
                changed(self.edit(label, |f| f.geometry = geometry))
            }
            Command::SetMask { mask, replaces } => {
                if let Some(m) = mask.as_ref().filter(|m| !m.is_file()) {
                    return Err(CommandError::NoSuchMask(m.clone()));
                }
                let stored = mask.map(|m| self.scene().relative(&m));
                let replaces = replaces && stored.is_some();
                let label = match &stored {
                    Some(m) => format!("Empty the room with {}", m.display()),
                    None => "Empty the room with the network's mask".to_owned(),
                };
                changed(self.edit(label, |f| {
                    f.mask = stored;
                    f.mask_replaces = replaces;
                }))
            }
            Command::DeleteLight(index) => {
                let label = format!("Delete light {}", index + 1);
                removed(self.edit_lights(&label, false, now, |l| {
                    if index < l.lights.len() {
                        l.lights.remove(index);
                    }
                })?)
            }
            Command::SetLight {
                index,
                light,
                label,
                merge,
            } => changed(self.edit_lights(&label, merge, now, |l| {
                if let Some(slot) = l.lights.get_mut(index) {
                    *slot = light;
                }
            })?),
            Command::AddLight { at } => self.add_light(at, now)?,
            Command::SetLights { lights, label } => {
                changed(self.edit(label, |f| f.lights = Some(lights)))
            }
        })
    }

    /// A white isotropic lamp at `at`, as bright as the brightest light there.
    fn add_light(&mut self, at: Vec3, now: Instant) -> Result<Applied, CommandError> {
        let lights = self.lights().ok_or(CommandError::NoLights)?;
        let brightest = lights
            .lights
            .iter()
            .map(|l| l.colour.iter().copied().fold(0.0, f64::max))
            .fold(0.0, f64::max);
        let level = if brightest > 0.0 { brightest } else { 1.0 };
        let record = LightRecord {
            colour: [level; 3],
            position_m: [f64::from(at.x), f64::from(at.y), f64::from(at.z)],
            axis: [0.0, -1.0, 0.0],
            sharpness: 0.0,
            decay: 2.0,
            enabled: true,
        };
        let index = lights.lights.len();
        let label = format!("Add light {}", index + 1);
        self.edit_lights(&label, false, now, |l| l.lights.push(record))?;
        Ok(Applied::AddedLight(index))
    }

    /// Like [`Document::edit`], but an edit named as the last one, with `merge` set, within
    /// [`MERGE_WINDOW`] of it, amends that one instead of making a new entry.
    pub fn edit_merging(
        &mut self,
        label: &str,
        merge: bool,
        now: Instant,
        change: impl FnOnce(&mut scene::SceneFile),
    ) -> bool {
        let on_top = self.undo_labels().next() == Some(label);
        let recent = self
            .merging
            .as_ref()
            .is_some_and(|(l, at)| l == label && now.saturating_duration_since(*at) < MERGE_WINDOW);
        self.merging = merge.then(|| (label.to_owned(), now));
        if merge && on_top && recent {
            let before = self.file().clone();
            self.amend(change);
            return *self.file() != before;
        }
        self.edit(label, change)
    }

    /// Changes the lights as one edit (merging as [`Document::edit_merging`] does); the file
    /// takes its own copy of the lights the scene opened with at the first.
    fn edit_lights(
        &mut self,
        label: &str,
        merge: bool,
        now: Instant,
        change: impl FnOnce(&mut LightsFile),
    ) -> Result<bool, CommandError> {
        let base = self.lights().cloned().ok_or(CommandError::NoLights)?;
        Ok(self.edit_merging(label, merge, now, |f| change(f.lights.get_or_insert(base))))
    }

    /// `pieces` added as one edit named `label`.
    fn add_pieces(&mut self, label: String, pieces: Vec<Piece>) -> Applied {
        let first = self.file().furniture.len();
        let count = pieces.len();
        if !self.edit(label, |f| f.furniture.extend(pieces)) {
            return Applied::Unchanged;
        }
        Applied::AddedPieces((first..first + count).collect())
    }

    /// The undo label of `verb` on `pieces`: the piece's name when it is alone.
    fn pieces_label(&self, verb: &str, pieces: &[usize]) -> String {
        match pieces {
            [one] => {
                let name = self.file().furniture.get(*one);
                let name = name.map_or_else(|| "piece".into(), Piece::display_name);
                format!("{verb} {name}")
            }
            _ => format!("{verb} {} pieces", pieces.len()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::tests::{doc, piece};

    fn light(level: f64) -> LightRecord {
        LightRecord {
            colour: [level; 3],
            position_m: [0.0, 1.0, 0.0],
            axis: [0.0, -1.0, 0.0],
            sharpness: 2.0,
            decay: 2.0,
            enabled: true,
        }
    }

    fn lights(levels: &[f64]) -> LightsFile {
        LightsFile {
            light_radius_m: 0.1,
            lights: levels.iter().map(|&l| light(l)).collect(),
            ambient: lighting::Ambient::Constant([0.1; 3]),
        }
    }

    #[test]
    fn deleting_several_pieces_is_one_edit_named_by_count_and_out_of_range_changes_nothing() {
        let (_dir, mut doc) = doc();
        doc.edit("Add", |f| {
            f.furniture.push(piece("lamp.glb", 1.0));
            f.furniture.push(piece("sofa.glb", 2.0));
        });
        let applied = doc.apply(Command::DeletePieces(vec![2, 0, 2]));
        assert_eq!(applied, Ok(Applied::Removed));
        assert_eq!(doc.undo_labels().next(), Some("Delete 2 pieces"));
        let left: Vec<_> = doc
            .file()
            .furniture
            .iter()
            .map(|p| p.display_name())
            .collect();
        assert_eq!(left, ["lamp"]);
        assert_eq!(
            doc.apply(Command::DeletePieces(vec![0])),
            Ok(Applied::Removed)
        );
        assert_eq!(doc.undo_labels().next(), Some("Delete lamp"));
        assert_eq!(
            doc.apply(Command::DeletePieces(vec![5])),
            Ok(Applied::Unchanged)
        );
        doc.undo();
        doc.undo();
        assert_eq!(doc.file().furniture.len(), 3);
    }

    #[test]
    fn a_duplicate_stands_beside_its_original_along_its_right_by_its_scaled_width() {
        let (_dir, mut doc) = doc();
        let turned = Pose {
            translation: Vec3::new(1.0, -1.6, 0.5),
            rotation: Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
            scale: Vec3::new(2.0, 1.0, 1.0),
        };
        doc.apply(Command::SetPose {
            index: 0,
            pose: turned,
            label: "Turn".into(),
        })
        .ok();
        let applied = doc.apply(Command::Duplicate(vec![(0, Some(0.8))]));
        assert_eq!(applied, Ok(Applied::AddedPieces(vec![1])));
        assert_eq!(doc.undo_labels().next(), Some("Duplicate chair"));
        let copy = Pose::of(&doc.file().furniture[1]);
        // Its right (+X) turned a quarter about +Y is −Z; 0.8 m × 2 + 5 cm.
        let expected = turned.translation + Vec3::new(0.0, 0.0, -1.65);
        assert!((copy.translation - expected).length() < 1e-4, "{copy:?}");
        assert!(copy.rotation.dot(turned.rotation).abs() > 1.0 - 1e-6);
        // A width not known yet: 0.5 m, whatever the scale.
        doc.apply(Command::Duplicate(vec![(0, None), (7, None)]))
            .ok();
        let copy = Pose::of(&doc.file().furniture[2]);
        let expected = turned.translation + Vec3::new(0.0, 0.0, -0.55);
        assert!((copy.translation - expected).length() < 1e-4, "{copy:?}");
        assert_eq!(doc.file().furniture.len(), 3, "index 7 is not there");
    }

    #[test]
    fn a_placed_piece_names_its_asset_from_the_scene_folder_and_stands_where_asked() {
        let (dir, mut doc) = doc();
        let asset = dir.path.join("models").join("sofa.glb");
        let at = Vec3::new(0.5, -1.6, -1.0);
        let applied = doc.apply(Command::Place {
            asset,
            at,
            yaw_rad: std::f32::consts::PI,
        });
        assert_eq!(applied, Ok(Applied::AddedPieces(vec![1])));
        let placed = &doc.file().furniture[1];
        assert_eq!(placed.asset, std::path::Path::new("models/sofa.glb"));
        assert_eq!(placed.translation_m, at.to_array());
        assert!(
            (placed.rotation_deg[1].abs() - 180.0).abs() < 1e-3,
            "{placed:?}"
        );
        assert_eq!(doc.undo_labels().next(), Some("Place sofa"));
    }

    #[test]
    fn edits_asking_to_merge_are_one_entry_within_the_window_and_two_after_it() {
        let (_dir, mut doc) = doc();
        let t0 = Instant::now();
        let tint = |r: f32| Command::SetMaterial {
            index: 0,
            material: Some(MaterialOverride {
                base_colour: Some([r, 0.5, 0.5, 1.0]),
                ..MaterialOverride::default()
            }),
            label: "Material of chair".into(),
            merge: true,
        };
        for (i, r) in [0.1, 0.2, 0.3].into_iter().enumerate() {
            let at = t0 + Duration::from_millis(400 * i as u64);
            assert_eq!(doc.apply_at(tint(r), at), Ok(Applied::Changed));
        }
        assert_eq!(doc.undo_labels().count(), 1);
        let late = t0 + Duration::from_millis(800) + MERGE_WINDOW;
        doc.apply_at(tint(0.4), late).ok();
        assert_eq!(doc.undo_labels().count(), 2);
        // Not asking to merge: a new entry even at once.
        let mut once = tint(0.6);
        if let Command::SetMaterial { merge, .. } = &mut once {
            *merge = false;
        }
        doc.apply_at(once, late).ok();
        assert_eq!(doc.undo_labels().count(), 3);
        doc.undo();
        doc.undo();
        doc.undo();
        assert_eq!(doc.file().furniture[0].material, None, "one undo per entry");
    }

    #[test]
    fn a_missing_mask_is_refused_and_changes_nothing() {
        let (dir, mut doc) = doc();
        let before = doc.file().clone();
        let missing = dir.path.join("no-mask.png");
        let refused = doc.apply(Command::SetMask {
            mask: Some(missing.clone()),
            replaces: true,
        });
        assert_eq!(refused, Err(CommandError::NoSuchMask(missing)));
        assert_eq!(doc.file(), &before);
        std::fs::write(dir.path.join("mask.png"), b"read by removal").ok();
        doc.apply(Command::SetMask {
            mask: Some(dir.path.join("mask.png")),
            replaces: true,
        })
        .ok();
        assert_eq!(
            doc.file().mask.as_deref(),
            Some(std::path::Path::new("mask.png"))
        );
        assert!(doc.file().mask_replaces);
        // Back to the network's mask: it cannot replace what is not there.
        doc.apply(Command::SetMask {
            mask: None,
            replaces: true,
        })
        .ok();
        assert!(doc.file().mask.is_none() && !doc.file().mask_replaces);
    }

    #[test]
    fn lights_are_copied_into_the_file_at_the_first_edit_and_a_new_lamp_is_as_bright_as_the_brightest()
     {
        let (_dir, mut doc) = doc();
        let add = Command::AddLight {
            at: Vec3::new(0.0, 2.2, 0.0),
        };
        assert_eq!(doc.apply(add.clone()), Err(CommandError::NoLights));
        doc.set_lights_base(lights(&[0.5, 3.0]));
        assert!(doc.file().lights.is_none());
        assert_eq!(doc.apply(add), Ok(Applied::AddedLight(2)));
        let file = doc.file().lights.clone().unwrap_or_else(|| lights(&[]));
        assert_eq!(file.lights.len(), 3);
        assert_eq!(file.lights[2].colour, [3.0; 3]);
        assert_eq!(file.lights[2].position_m, [0.0, f64::from(2.2_f32), 0.0]);
        assert_eq!(doc.undo_labels().next(), Some("Add light 3"));
        assert_eq!(doc.apply(Command::DeleteLight(0)), Ok(Applied::Removed));
        assert_eq!(doc.apply(Command::DeleteLight(9)), Ok(Applied::Unchanged));
        doc.undo();
        doc.undo();
        assert!(
            doc.file().lights.is_none(),
            "undone: the fit's lights again"
        );
        assert_eq!(doc.lights().map(|l| l.lights.len()), Some(2));
        // All lights dark: a new lamp of level 1.
        doc.set_lights_base(lights(&[0.0]));
        doc.apply(Command::AddLight { at: Vec3::ZERO }).ok();
        assert_eq!(doc.lights().map(|l| l.lights[1].colour), Some([1.0; 3]));
    }

    #[test]
    fn a_blank_name_gives_the_piece_back_its_assets() {
        let (_dir, mut doc) = doc();
        let rename = |name: &str| Command::Rename {
            index: 0,
            name: name.into(),
        };
        doc.apply(rename("  Grandma's chair ")).ok();
        assert_eq!(doc.file().furniture[0].display_name(), "Grandma's chair");
        doc.apply(rename("   ")).ok();
        assert_eq!(doc.file().furniture[0].name, None);
        assert_eq!(doc.file().furniture[0].display_name(), "chair");
    }
}

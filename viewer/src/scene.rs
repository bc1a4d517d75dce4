//! What one rendered frame draws: per character, its joint matrices turned
//! into rows of a bone texture (one row per skin, or per rigidly attached
//! mesh), with the character's world placement already applied, and a
//! draw item per mesh pointing at its row. The GPU side then needs one
//! texture upload per frame and one uniform per draw.

use crate::{assets::Asset, markers, skinning};
use footfall::{wire::CharacterFrame, Attachment, Model, ModelSpace, Pose};
use glam::{Mat4, Vec3};
use std::collections::HashMap;

/// Floats per matrix in a bone row (column-major mat4 = 4 RGBA texels).
pub const FLOATS_PER_MATRIX: usize = 16;

/// Reusable pose buffers for one model.
pub struct Poser {
    pose: Pose,
    ms: ModelSpace,
    palette: Vec<Mat4>,
}

impl Poser {
    pub fn new(model: &Model) -> Self {
        Self {
            pose: model.skeleton.rest_pose(),
            ms: ModelSpace::new(&model.skeleton),
            palette: Vec::new(),
        }
    }
}

impl Poser {
    /// Joint `j` where the last [`DrawList::character`] posed it (model
    /// space: place it with the character's root).
    pub fn joint(&self, j: usize) -> Option<Vec3> {
        self.ms.matrices().get(j).map(|m| Vec3::from(m.translation))
    }
}

/// The most matrices one row needs for `model`: its largest skin (at
/// least one, for rigid meshes).
pub fn slots_needed(model: &Model) -> usize {
    model
        .skins
        .iter()
        .map(|s| s.joints.len())
        .max()
        .unwrap_or(0)
        .max(1)
}

/// One mesh to draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawItem {
    /// The key the caller gave the character's asset.
    pub asset: u32,
    pub mesh: usize,
    /// Row of the bone texture its vertices are transformed by.
    pub row: u32,
}

/// A character's place for picking: a sphere around its body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pickable {
    pub id: u32,
    pub centre: Vec3,
    pub radius: f32,
}

/// Everything one frame draws.
#[derive(Default)]
pub struct DrawList {
    /// Matrices per row.
    pub width: usize,
    /// `rows × width × 16` floats.
    pub bones: Vec<f32>,
    pub items: Vec<DrawItem>,
    pub pickables: Vec<Pickable>,
    /// Footprint slabs (the debug view), each with its row.
    pub markers: Vec<(markers::Kind, u32)>,
}

impl DrawList {
    /// Starts a frame whose rows hold `width` matrices.
    pub fn begin(&mut self, width: usize) {
        self.width = width.max(1);
        self.bones.clear();
        self.items.clear();
        self.pickables.clear();
        self.markers.clear();
    }

    pub fn rows(&self) -> usize {
        self.bones.len() / (self.width * FLOATS_PER_MATRIX)
    }

    /// A row of matrices (padded with zeros to the width); returns its index.
    fn row(&mut self, matrices: impl Iterator<Item = Mat4>) -> u32 {
        let row = self.rows() as u32;
        let start = self.bones.len();
        for m in matrices.take(self.width) {
            self.bones.extend_from_slice(&m.to_cols_array());
        }
        self.bones
            .resize(start + self.width * FLOATS_PER_MATRIX, 0.0);
        row
    }

    /// Poses character `id` (asset `key`) in `state` and adds its meshes.
    pub fn character(
        &mut self,
        id: u32,
        key: u32,
        asset: &Asset,
        state: &CharacterFrame,
        poser: &mut Poser,
    ) {
        let model = asset.model();
        state.write_pose(&mut poser.pose);
        poser.ms.compute(&model.skeleton, &poser.pose);
        let world = Mat4::from_rotation_translation(state.root_orientation, state.root_position);
        let first_skin_row = self.rows() as u32;
        for skin in &model.skins {
            skinning::palette(skin, &poser.ms, &mut poser.palette);
            let pal = std::mem::take(&mut poser.palette);
            self.row(pal.iter().map(|m| world * *m));
            poser.palette = pal;
        }
        for (i, mesh) in model.meshes.iter().enumerate() {
            let row = match mesh.attachment {
                Attachment::Skin(s) if s < model.skins.len() => first_skin_row + s as u32,
                Attachment::Skin(_) => continue,
                _ => match skinning::rigid_matrix(mesh, &poser.ms) {
                    Some(m) => self.row(std::iter::once(world * m)),
                    None => continue,
                },
            };
            self.items.push(DrawItem {
                asset: key,
                mesh: i,
                row,
            });
        }
        let up = state.root_orientation * Vec3::Y;
        let leg = asset.loco.leg_length;
        self.pickables.push(Pickable {
            id,
            centre: state.root_position + up * leg,
            radius: leg,
        });
    }

    /// [`DrawList::character`] with the asset's poser from `posers` (made
    /// on first use); false, drawing nothing, when `state` is not of this
    /// asset's skeleton.
    pub fn posed(
        &mut self,
        posers: &mut HashMap<u32, Poser>,
        id: u32,
        key: u32,
        asset: &Asset,
        state: &CharacterFrame,
    ) -> bool {
        if state.rotations.len() != asset.model().skeleton.len() {
            return false;
        }
        let poser = posers
            .entry(key)
            .or_insert_with(|| Poser::new(asset.model()));
        self.character(id, key, asset, state, poser);
        true
    }

    /// A footprint slab placed by `m`.
    pub fn marker(&mut self, kind: markers::Kind, m: Mat4) {
        let row = self.row(std::iter::once(m));
        self.markers.push((kind, row));
    }

    /// A row holding the identity (for the terrain).
    pub fn identity_row(&mut self) -> u32 {
        self.row(std::iter::once(Mat4::IDENTITY))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use footfall::solver::Character;

    /// A character drawn at its rest state, placed at `p`: every skinned
    /// vertex lands where the bind pose puts it, moved by `p`.
    #[test]
    fn rows_carry_placement_times_palette() {
        let asset = Asset::builtin("biped").unwrap();
        let model = asset.model();
        let ch = Character::new(&asset.loco).unwrap();
        let mut state = CharacterFrame::capture(&ch);
        let rest = model.skeleton.rest_pose();
        for (i, t) in rest.locals().iter().enumerate() {
            state.rotations[i] = t.rotation;
            state.translations[i] = t.translation;
        }
        let p = Vec3::new(3.0, 0.5, -2.0);
        state.root_position = p;
        state.root_orientation = glam::Quat::IDENTITY;
        let mut list = DrawList::default();
        list.begin(slots_needed(model));
        let mut poser = Poser::new(model);
        list.character(9, 0, &asset, &state, &mut poser);
        assert_eq!(list.items.len(), model.meshes.len());
        assert_eq!(list.pickables[0].id, 9);
        let ankle = asset.loco.rig.legs[0].ankle as usize;
        let mut rest_ms = ModelSpace::new(&model.skeleton);
        rest_ms.compute(&model.skeleton, &model.skeleton.rest_pose());
        assert_eq!(
            poser.joint(ankle),
            Some(Vec3::from(rest_ms.matrices()[ankle].translation))
        );
        assert_eq!(poser.joint(usize::MAX), None);
        for item in &list.items {
            let row = &list.bones[item.row as usize * list.width * FLOATS_PER_MATRIX..];
            let mesh = &model.meshes[item.mesh];
            let slot = mesh.joints.first().map_or(0, |j| j[0] as usize);
            let m = Mat4::from_cols_slice(&row[slot * FLOATS_PER_MATRIX..][..FLOATS_PER_MATRIX]);
            if let Attachment::Skin(_) = mesh.attachment {
                let v = mesh.positions[0];
                let drawn = m.transform_point3(v);
                assert!((drawn - (v + p)).length() < 1e-3, "{drawn} vs {}", v + p);
            }
        }
        assert_eq!(
            list.rows() * list.width * FLOATS_PER_MATRIX,
            list.bones.len()
        );
    }
}

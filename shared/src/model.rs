//! What an imported file gives us: a skeleton, its clips, and what the
//! viewer needs to draw it (skins, meshes, materials, images).
//!
//! Everything here is plain data in character space (+Y up, +Z forward,
//! metres) and serialisable.

use crate::{skeleton::JointIndex, Clip, Skeleton};
use glam::{Mat4, Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// A skin: the joints a mesh is bound to, with their inverse bind matrices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skin {
    pub name: Option<String>,
    /// Skeleton joint for each of the skin's joint slots (what a vertex's
    /// `JOINTS_0` value indexes).
    pub joints: Vec<JointIndex>,
    /// One per slot: model space → the joint's bind space.
    pub inverse_bind: Vec<Mat4>,
}

/// How a mesh follows the skeleton.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Attachment {
    /// Skinned with `Model::skins[i]`.
    Skin(usize),
    /// Rigidly attached to a joint (its model-space transform applies).
    Joint(JointIndex),
    /// Fixed in character space.
    Static(Mat4),
}

/// One drawable triangle list with one material (a glTF primitive).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mesh {
    pub name: Option<String>,
    pub attachment: Attachment,
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// Texture coordinates; empty when the primitive has none.
    pub uvs: Vec<Vec2>,
    /// Skin slots per vertex; empty unless attached to a skin.
    pub joints: Vec<[u16; 4]>,
    /// Weights per vertex, summing to 1; empty unless attached to a skin.
    pub weights: Vec<[f32; 4]>,
    /// Triangle list.
    pub indices: Vec<u32>,
    /// Index into `Model::materials`.
    pub material: Option<usize>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    pub name: Option<String>,
    /// Linear RGBA.
    pub base_color: [f32; 4],
    /// Index into `Model::images`.
    pub base_color_texture: Option<usize>,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            name: None,
            base_color: [1.0; 4],
            base_color_texture: None,
        }
    }
}

/// An encoded image as found in the file (PNG or JPEG bytes): decoding is
/// left to whoever draws it (the browser, in the viewer).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Image {
    pub name: Option<String>,
    pub mime_type: String,
    pub bytes: Vec<u8>,
}

/// A character: skeleton, clips and drawables.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Model {
    pub skeleton: Skeleton,
    pub clips: Vec<Clip>,
    pub skins: Vec<Skin>,
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub images: Vec<Image>,
    /// What the importer had to leave out or assume (one sentence each),
    /// for the analysis report to pass on.
    #[serde(default)]
    pub warnings: Vec<String>,
}

impl Model {
    pub fn clip(&self, name: &str) -> Option<&Clip> {
        self.clips.iter().find(|c| c.name == name)
    }

    /// Joints that some skin binds vertices to.
    pub fn is_skinned_joint(&self, joint: JointIndex) -> bool {
        self.skins.iter().any(|s| s.joints.contains(&joint))
    }
}

//! A summary of a [`Model`] for people and scripts: what `footfall inspect`
//! prints, as text or JSON.

use crate::{Attachment, Model};
use serde::Serialize;
use std::fmt::Write;

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub joints: Vec<JointInfo>,
    pub skins: Vec<SkinInfo>,
    pub clips: Vec<ClipInfo>,
    pub meshes: Vec<MeshInfo>,
    pub materials: Vec<MaterialInfo>,
    pub images: usize,
    /// What the importer left out or assumed.
    pub warnings: Vec<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct JointInfo {
    pub index: usize,
    pub name: String,
    /// Parent joint's name; `null` for roots.
    pub parent: Option<String>,
    pub parent_index: Option<usize>,
    /// Rest position in model space (metres, +Y up).
    pub rest_position: [f32; 3],
}

#[derive(Clone, Debug, Serialize)]
pub struct SkinInfo {
    pub name: Option<String>,
    pub joints: usize,
    pub joint_names: Vec<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ClipInfo {
    pub name: String,
    pub duration_s: f32,
    pub channels: usize,
    pub keys: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct MeshInfo {
    pub name: Option<String>,
    pub vertices: usize,
    pub triangles: usize,
    /// `skin N`, `joint NAME` or `static`.
    pub attachment: String,
    pub material: Option<usize>,
}

#[derive(Clone, Debug, Serialize)]
pub struct MaterialInfo {
    pub name: Option<String>,
    pub base_color: [f32; 4],
    pub textured: bool,
}

impl Summary {
    pub fn of(model: &Model) -> Self {
        let sk = &model.skeleton;
        let mut ms = crate::ModelSpace::new(sk);
        ms.compute(sk, &sk.rest_pose());
        let name_of = |j: u16| sk.joint(j).name.clone();
        Self {
            joints: sk
                .joints()
                .iter()
                .enumerate()
                .map(|(i, j)| JointInfo {
                    index: i,
                    name: j.name.clone(),
                    parent: j.parent.map(name_of),
                    parent_index: j.parent.map(usize::from),
                    rest_position: ms.get(i).translation.to_array(),
                })
                .collect(),
            skins: model
                .skins
                .iter()
                .map(|s| SkinInfo {
                    name: s.name.clone(),
                    joints: s.joints.len(),
                    joint_names: s.joints.iter().map(|&j| name_of(j)).collect(),
                })
                .collect(),
            clips: model
                .clips
                .iter()
                .map(|c| ClipInfo {
                    name: c.name.clone(),
                    duration_s: c.duration(),
                    channels: c.channel_count(),
                    keys: c.tracks().iter().map(|t| t.key_count()).sum(),
                })
                .collect(),
            meshes: model
                .meshes
                .iter()
                .map(|m| MeshInfo {
                    name: m.name.clone(),
                    vertices: m.positions.len(),
                    triangles: m.indices.len() / 3,
                    attachment: match m.attachment {
                        Attachment::Skin(s) => format!("skin {s}"),
                        Attachment::Joint(j) => format!("joint {}", name_of(j)),
                        Attachment::Static(_) => "static".into(),
                    },
                    material: m.material,
                })
                .collect(),
            materials: model
                .materials
                .iter()
                .map(|m| MaterialInfo {
                    name: m.name.clone(),
                    base_color: m.base_color,
                    textured: m.base_color_texture.is_some(),
                })
                .collect(),
            images: model.images.len(),
            warnings: model.warnings.clone(),
        }
    }

    /// The human form: the joint tree, then skins, clips and meshes.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "joints ({}):", self.joints.len());
        let mut depth = vec![0usize; self.joints.len()];
        for j in &self.joints {
            let d = j.parent_index.map_or(0, |p| depth[p] + 1);
            depth[j.index] = d;
            let p = j.rest_position;
            let _ = writeln!(
                s,
                "  {:>3} {}{}  [{:.3}, {:.3}, {:.3}]",
                j.index,
                "  ".repeat(d),
                j.name,
                p[0],
                p[1],
                p[2]
            );
        }
        let _ = writeln!(s, "skins ({}):", self.skins.len());
        for (i, k) in self.skins.iter().enumerate() {
            let _ = writeln!(
                s,
                "  {i}: {} ({} joints)",
                k.name.as_deref().unwrap_or("-"),
                k.joints
            );
        }
        let _ = writeln!(s, "clips ({}):", self.clips.len());
        let _ = writeln!(
            s,
            "  {:<24} {:>10} {:>9} {:>7}",
            "name", "duration s", "channels", "keys"
        );
        for c in &self.clips {
            let _ = writeln!(
                s,
                "  {:<24} {:>10.3} {:>9} {:>7}",
                c.name, c.duration_s, c.channels, c.keys
            );
        }
        let _ = writeln!(s, "meshes ({}):", self.meshes.len());
        for m in &self.meshes {
            let _ = writeln!(
                s,
                "  {:<24} {:>7} verts {:>7} tris  {}",
                m.name.as_deref().unwrap_or("-"),
                m.vertices,
                m.triangles,
                m.attachment
            );
        }
        let _ = writeln!(
            s,
            "materials ({}), images ({})",
            self.materials.len(),
            self.images
        );
        for w in &self.warnings {
            let _ = writeln!(s, "warning: {w}");
        }
        s
    }
}

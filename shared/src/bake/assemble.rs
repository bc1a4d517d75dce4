//! The baked [`Model`]: the character under a root joint that carries its
//! world motion, one clip of every frame's solved pose, and the terrain as
//! a mesh of its own in the world frame.
//!
//! The root joint is why the file plays anywhere: the solver's pose is in
//! character space and the character moves through the world, so a node
//! above the skeleton takes the root position and orientation and the
//! skins, joint-attached meshes and joints below it follow.

use super::record::Frame;
use crate::{
    terrain::Tessellation, Attachment, Clip, Error, Interpolation, Joint, Material, Mesh, Model,
    Property, Skeleton, Skin, Track, Transform,
};
use glam::{Mat3, Quat, Vec3};

/// The root joint's name, unless the model already has a joint so named.
pub const ROOT_NAME: &str = "footfall_root";
/// The terrain mesh's (and node's) name.
pub const TERRAIN_NAME: &str = "terrain";

/// Between two runs the character starts again somewhere else; the
/// previous run's last pose is held until this long before the next run's
/// first frame, so a viewer jumps rather than slides across (the frames
/// themselves stay exactly on the frame rate).
pub const RUN_CHANGE_SECONDS: f32 = 1e-3;

/// `model`'s skeleton under a new root joint (joint 0), its skins, meshes,
/// materials and images, the terrain mesh with a material of its own, and
/// one clip named `clip_name` with the frames. Returns the model and the
/// terrain material's index.
pub fn assemble(
    model: &Model,
    frames: &[Frame],
    terrain: Tessellation,
    clip_name: &str,
) -> Result<(Model, usize), Error> {
    let first = frames
        .first()
        .ok_or_else(|| Error::invalid("a bake needs at least one frame"))?;
    let mut name = ROOT_NAME.to_owned();
    while model.skeleton.find(&name).is_some() {
        name.push('_');
    }
    let mut joints = vec![Joint {
        name,
        parent: None,
        // At rest the character stands where the animation starts.
        rest: Transform::from_translation_rotation(first.root_position, first.root_orientation),
    }];
    joints.extend(model.skeleton.joints().iter().map(|j| Joint {
        parent: Some(j.parent.map_or(0, |p| p + 1)),
        ..j.clone()
    }));
    let skeleton = Skeleton::new(joints)?;

    let skins = model
        .skins
        .iter()
        .map(|s| Skin {
            joints: s.joints.iter().map(|j| j + 1).collect(),
            ..s.clone()
        })
        .collect();
    let mut meshes: Vec<Mesh> = model.meshes.iter().map(carried).collect();
    let mut materials = model.materials.clone();
    materials.push(Material {
        name: Some(TERRAIN_NAME.to_owned()),
        // A muted grey-green, far from any character's colours.
        base_color: [0.42, 0.46, 0.40, 1.0],
        base_color_texture: None,
    });
    let terrain_material = materials.len() - 1;
    meshes.push(Mesh {
        name: Some(TERRAIN_NAME.to_owned()),
        attachment: Attachment::Static(glam::Mat4::IDENTITY),
        positions: terrain.positions,
        normals: terrain.normals,
        uvs: Vec::new(),
        joints: Vec::new(),
        weights: Vec::new(),
        indices: terrain.indices,
        material: Some(terrain_material),
    });

    let clip = Clip::new(clip_name, tracks(model, frames)?, &skeleton)?;
    Ok((
        Model {
            skeleton,
            clips: vec![clip],
            skins,
            meshes,
            materials,
            images: model.images.clone(),
            warnings: Vec::new(),
        },
        terrain_material,
    ))
}

/// A mesh of the character as it rides under the root joint: joint and
/// skin attachments move one joint down; a mesh fixed in character space
/// is attached to the root, its vertices carried into the root's frame.
fn carried(m: &Mesh) -> Mesh {
    let mut m = m.clone();
    match m.attachment {
        Attachment::Joint(j) => m.attachment = Attachment::Joint(j + 1),
        Attachment::Skin(_) => {}
        Attachment::Static(mat) => {
            let normal = Mat3::from_mat4(mat).inverse().transpose();
            for p in &mut m.positions {
                *p = mat.transform_point3(*p);
            }
            for n in &mut m.normals {
                *n = (normal * *n).normalize_or(Vec3::Y);
            }
            m.attachment = Attachment::Joint(0);
        }
    }
    m
}

/// The clip's tracks: the root's translation and rotation, every joint's
/// rotation, and a joint's translation or scale only where some frame
/// departs from its rest value (elsewhere the node's rest already says
/// it). Rotations keep the sign of the previous key, so a player that
/// interpolates without taking the short way turns the short way anyway.
fn tracks(model: &Model, frames: &[Frame]) -> Result<Vec<Track>, Error> {
    let mut times = Vec::with_capacity(frames.len() + 4);
    // Index of the frame each key holds (a run change adds a hold key).
    let mut holds = Vec::with_capacity(frames.len() + 4);
    for (k, f) in frames.iter().enumerate() {
        if k > 0 && f.run != frames[k - 1].run {
            let t = f.time - RUN_CHANGE_SECONDS;
            if t > times[times.len() - 1] {
                times.push(t);
                holds.push(k - 1);
            }
        }
        times.push(f.time);
        holds.push(k);
    }
    let vectors = |get: &dyn Fn(&Frame) -> Vec3| -> Vec<f32> {
        holds
            .iter()
            .flat_map(|&k| get(&frames[k]).to_array())
            .collect()
    };
    let rotations = |get: &dyn Fn(&Frame) -> Quat| -> Vec<f32> {
        let mut last = Quat::IDENTITY;
        let mut out = Vec::with_capacity(holds.len() * 4);
        for &k in &holds {
            let mut q = get(&frames[k]).normalize();
            if q.dot(last) < 0.0 {
                q = -q;
            }
            last = q;
            out.extend_from_slice(&q.to_array());
        }
        out
    };
    let track = |joint: usize, property, values| {
        Track::new(
            joint as u16,
            property,
            Interpolation::Linear,
            times.clone(),
            values,
        )
    };
    if frames.iter().any(|f| f.pose.len() != model.skeleton.len()) {
        return Err(Error::invalid(
            "a frame's pose does not match the model's skeleton",
        ));
    }
    let mut out = vec![
        track(0, Property::Translation, vectors(&|f| f.root_position))?,
        track(0, Property::Rotation, rotations(&|f| f.root_orientation))?,
    ];
    for (j, joint) in model.skeleton.joints().iter().enumerate() {
        out.push(track(
            j + 1,
            Property::Rotation,
            rotations(&|f| f.pose[j].rotation),
        )?);
        if frames
            .iter()
            .any(|f| f.pose[j].translation != joint.rest.translation)
        {
            out.push(track(
                j + 1,
                Property::Translation,
                vectors(&|f| f.pose[j].translation),
            )?);
        }
        if frames.iter().any(|f| f.pose[j].scale != joint.rest.scale) {
            out.push(track(
                j + 1,
                Property::Scale,
                vectors(&|f| f.pose[j].scale),
            )?);
        }
    }
    Ok(out)
}

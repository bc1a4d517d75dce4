//! glTF 2.0 / GLB import.
//!
//! What becomes the [`Skeleton`]: every joint of every skin, every ancestor
//! of those joints (so a root node carrying a Z-up→Y-up rotation or a unit
//! scale is part of the hierarchy and model space *is* scene space: +Y up,
//! +Z forward, metres, as glTF defines), and every node below them that
//! carries a rigid mesh or is animated. Several skins over one armature
//! share those joints. Skinned mesh nodes' own transforms are ignored, as
//! the glTF spec requires.
//!
//! The `gltf` crate parses the container and JSON and runs its validation;
//! everything after that reads the plain JSON structs with our own checks
//! (see the `accessor` module for why). Morph targets and second
//! texture-coordinate / joint sets are not imported.

use super::accessor::{usize_of, Source};
use crate::{
    skeleton::{JointIndex, MAX_JOINTS},
    Attachment, Clip, Error, Image, Interpolation, Joint, Material, Mesh, Model, Property,
    Skeleton, Skin, Track, Transform,
};
use base64::Engine;
use glam::{Mat4, Quat, Vec2, Vec3};
use gltf::json::{self, accessor::Type, validation::Checked};
use std::borrow::Cow;

/// Imports a self-contained glTF or GLB (embedded or data-URI buffers and
/// images). External files are an error; use [`import`] with a resolver.
pub fn import_slice(bytes: &[u8]) -> Result<Model, Error> {
    import(bytes, &mut |_| None)
}

/// Imports glTF or GLB; `resolve` loads external URIs (relative paths as
/// written in the file, percent-decoded), returning `None` when a file is
/// missing.
pub fn import(
    bytes: &[u8],
    resolve: &mut dyn FnMut(&str) -> Option<Vec<u8>>,
) -> Result<Model, Error> {
    let (mut json, blob) = parse(bytes)?;
    let mut buffers = load_buffers(&json, blob.as_deref(), resolve)?;
    let warnings = super::extensions::decompress(&mut json, &mut buffers)?;
    validate(&json)?;
    let src = Source {
        json: &json,
        buffers,
    };
    let tree = NodeTree::new(&json)?;
    let included = tree.included(&json)?;
    let skeleton = build_skeleton(&json, &tree, &included)?;

    let skins = json
        .skins
        .iter()
        .enumerate()
        .map(|(i, s)| read_skin(&src, i, s, &included.joint_of))
        .collect::<Result<Vec<_>, _>>()?;
    let clips = read_clips(&src, &skeleton, &included.joint_of)?;
    if clips.is_empty() {
        return Err(Error::NoAnimation);
    }
    let images = read_images(&src, resolve)?;
    let materials = read_materials(&json)?;
    let meshes = read_meshes(&src, &tree, &included.joint_of, &skins, materials.len())?;
    Ok(Model {
        skeleton,
        clips,
        skins,
        meshes,
        materials,
        images,
        warnings,
    })
}

/// Container and JSON, plus checks for the holes in the `gltf` crate's
/// validation (which runs once the file is decompressed, [`validate`]).
fn parse(bytes: &[u8]) -> Result<(json::Root, Option<Vec<u8>>), Error> {
    check_glb_header(bytes)?;
    let fmt = |e: gltf::Error| Error::GltfFormat(e.to_string());
    let raw = gltf::Gltf::from_slice_without_validation(bytes).map_err(fmt)?;
    let json = raw.document.into_json();
    check_what_validation_assumes(&json)?;
    Ok((json, raw.blob))
}

/// The `gltf` crate's validation, less its one departure from the spec: an
/// accessor with neither a buffer view nor sparse values is legal (all
/// zeros, which the accessor reader gives, within its element limit).
fn validate(root: &json::Root) -> Result<(), Error> {
    use json::validation::{Error as E, Validate};
    let mut errors = Vec::new();
    root.validate(root, json::Path::new, &mut |path, error| {
        let path = path().to_string();
        let zeros = matches!(error, E::Missing)
            && path.starts_with("accessors[")
            && path.ends_with("].bufferView");
        if !zeros {
            errors.push(format!("{path}: {error}"));
        }
    });
    if errors.is_empty() {
        return Ok(());
    }
    Err(Error::GltfFormat(format!(
        "invalid glTF: {}",
        errors.join("; ")
    )))
}

/// The `gltf` crate subtracts the header size from the declared length
/// without checking it first; reject such headers before it sees them.
pub(crate) fn check_glb_header(bytes: &[u8]) -> Result<(), Error> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    if bytes.len() < 20 {
        return Err(Error::GltfFormat(format!(
            "GLB of {} bytes is shorter than its headers (20 bytes)",
            bytes.len()
        )));
    }
    let length = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
    if length < 20 || length > bytes.len() {
        return Err(Error::GltfFormat(format!(
            "GLB header declares {length} bytes but the file has {}",
            bytes.len()
        )));
    }
    Ok(())
}

/// The one spot where the `gltf` crate's validation itself indexes without
/// a bounds check: a primitive's POSITION accessor.
fn check_what_validation_assumes(json: &json::Root) -> Result<(), Error> {
    for (mi, mesh) in json.meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            for acc in prim.attributes.values() {
                if acc.value() >= json.accessors.len() {
                    return Err(Error::Mesh {
                        index: mi,
                        name: mesh.name.clone(),
                        reason: format!(
                            "primitive {pi} refers to accessor {}, but there are {}",
                            acc.value(),
                            json.accessors.len()
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

fn load_buffers<'a>(
    json: &json::Root,
    blob: Option<&'a [u8]>,
    resolve: &mut dyn FnMut(&str) -> Option<Vec<u8>>,
) -> Result<Vec<Cow<'a, [u8]>>, Error> {
    let mut data = Vec::with_capacity(json.buffers.len().min(64));
    for (index, b) in json.buffers.iter().enumerate() {
        let berr = |reason: String| Error::Buffer { index, reason };
        if b.uri.is_none() && super::meshopt::is_fallback(b) {
            data.push(Cow::Borrowed(&[][..]));
            continue;
        }
        let bytes: Cow<[u8]> =
            match &b.uri {
                None => Cow::Borrowed(blob.ok_or_else(|| {
                    berr("refers to the GLB binary chunk, but there is none".into())
                })?),
                Some(uri) => Cow::Owned(load_uri(uri, resolve).map_err(berr)?),
            };
        let declared = usize_of(b.byte_length.0);
        if bytes.len() < declared {
            return Err(berr(format!(
                "declares {declared} bytes but only {} are present",
                bytes.len()
            )));
        }
        data.push(bytes);
    }
    Ok(data)
}

/// Loads a data URI (base64) or asks the resolver for an external file.
fn load_uri(
    uri: &str,
    resolve: &mut dyn FnMut(&str) -> Option<Vec<u8>>,
) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, payload) = rest
            .split_once(";base64,")
            .ok_or_else(|| "data URI is not base64".to_string())?;
        return base64::engine::general_purpose::STANDARD
            .decode(payload)
            .map_err(|e| format!("data URI is not valid base64: {e}"));
    }
    let path = percent_decode(uri);
    resolve(&path).ok_or_else(|| format!("external file '{path}' could not be loaded"))
}

/// URIs in glTF are percent-encoded (`my%20file.bin`).
fn percent_decode(s: &str) -> String {
    let hex = |b: u8| (b as char).to_digit(16);
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn node_err(json: &json::Root, index: usize, reason: impl Into<String>) -> Error {
    Error::Node {
        index,
        name: json.nodes.get(index).and_then(|n| n.name.clone()),
        reason: reason.into(),
    }
}

/// Parent links of the node graph, checked to be a forest.
struct NodeTree {
    parent: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
}

impl NodeTree {
    fn new(json: &json::Root) -> Result<Self, Error> {
        let n = json.nodes.len();
        let mut parent = vec![None; n];
        let mut children = vec![Vec::new(); n];
        for (i, node) in json.nodes.iter().enumerate() {
            for c in node.children.iter().flatten().map(|c| c.value()) {
                if c >= n {
                    return Err(node_err(
                        json,
                        i,
                        format!("has child {c}, but there are {n} nodes"),
                    ));
                }
                if c == i {
                    return Err(node_err(json, i, "is its own child"));
                }
                if let Some(p) = parent[c] {
                    return Err(node_err(
                        json,
                        c,
                        format!("has two parents (nodes {p} and {i})"),
                    ));
                }
                parent[c] = Some(i);
                children[i].push(c);
            }
        }
        // With one parent per node, a cycle is what never reaches a root.
        // Walk up from every node, marking nodes known to reach one.
        let mut rooted = vec![false; n];
        for start in 0..n {
            let mut path = Vec::new();
            let mut cur = start;
            while !rooted[cur] {
                path.push(cur);
                match parent[cur] {
                    Some(p) if path.len() <= n => cur = p,
                    Some(_) => {
                        return Err(node_err(
                            json,
                            start,
                            "is part of a cycle in the node hierarchy",
                        ))
                    }
                    None => break,
                }
            }
            path.into_iter().for_each(|p| rooted[p] = true);
        }
        Ok(Self { parent, children })
    }

    /// Marks `node` and its ancestors up to an already kept node.
    fn keep_with_ancestors(&self, node: usize, keep: &mut [bool]) {
        let mut cur = Some(node);
        while let Some(c) = cur {
            if keep[c] {
                break;
            }
            keep[c] = true;
            cur = self.parent[c];
        }
    }

    fn has_kept_ancestor(&self, mut node: usize, keep: &[bool]) -> bool {
        while let Some(p) = self.parent[node] {
            if keep[p] {
                return true;
            }
            node = p;
        }
        false
    }
}

/// Which nodes become joints, and the joint index of each.
struct Included {
    /// Skeleton joint of each node, if it is one.
    joint_of: Vec<Option<JointIndex>>,
    /// Nodes in skeleton order (parents first).
    order: Vec<usize>,
}

impl NodeTree {
    fn included(&self, json: &json::Root) -> Result<Included, Error> {
        let n = self.parent.len();
        let mut keep = vec![false; n];
        for (si, skin) in json.skins.iter().enumerate() {
            for j in &skin.joints {
                if j.value() >= n {
                    return Err(Error::GltfFormat(format!(
                        "skin {si} names joint node {}, but there are {n} nodes",
                        j.value()
                    )));
                }
                self.keep_with_ancestors(j.value(), &mut keep);
            }
        }
        if !keep.contains(&true) {
            return Err(Error::NoSkin);
        }
        // Rigid meshes and animated helper nodes below the armature ride
        // along with it: keep them and the path up to a kept node.
        let mut animated = vec![false; n];
        for a in &json.animations {
            for ch in &a.channels {
                if let Some(x) = animated.get_mut(ch.target.node.value()) {
                    *x = true;
                }
            }
        }
        for (i, node) in json.nodes.iter().enumerate() {
            let rigid_mesh = node.mesh.is_some() && node.skin.is_none();
            if !keep[i] && (rigid_mesh || animated[i]) && self.has_kept_ancestor(i, &keep) {
                self.keep_with_ancestors(i, &mut keep);
            }
        }
        // Parents must precede children. Emit the lowest-index node whose
        // parent is already out: a file whose node order is already
        // parent-first (ours, when exported) keeps its order exactly.
        use std::{cmp::Reverse, collections::BinaryHeap};
        let mut order = Vec::new();
        let mut ready: BinaryHeap<Reverse<usize>> = (0..n)
            .filter(|&i| self.parent[i].is_none() && keep[i])
            .map(Reverse)
            .collect();
        while let Some(Reverse(i)) = ready.pop() {
            order.push(i);
            if order.len() > MAX_JOINTS {
                return Err(Error::GltfFormat(format!(
                    "the skeleton would have more than {MAX_JOINTS} joints"
                )));
            }
            ready.extend(
                self.children[i]
                    .iter()
                    .filter(|&&c| keep[c])
                    .map(|&c| Reverse(c)),
            );
        }
        let mut joint_of = vec![None; n];
        for (j, &node) in order.iter().enumerate() {
            joint_of[node] = Some(j as JointIndex);
        }
        Ok(Included { joint_of, order })
    }
}

fn node_transform(json: &json::Root, index: usize) -> Result<Transform, Error> {
    let node = &json.nodes[index];
    let x = match node.matrix {
        Some(m) => Transform::from_affine(&glam::Affine3A::from_mat4(Mat4::from_cols_array(&m))),
        None => Transform {
            translation: node.translation.map_or(Vec3::ZERO, Vec3::from),
            rotation: node
                .rotation
                .map_or(Quat::IDENTITY, |r| Quat::from_array(r.0)),
            scale: node.scale.map_or(Vec3::ONE, Vec3::from),
        },
    };
    if !x.is_finite() || x.rotation.length_squared() < 1e-6 {
        return Err(node_err(
            json,
            index,
            "has a non-finite or degenerate transform (NaN, or zero scale or rotation)",
        ));
    }
    Ok(Transform {
        rotation: crate::clip::renormalize(x.rotation),
        ..x
    })
}

fn build_skeleton(
    json: &json::Root,
    tree: &NodeTree,
    included: &Included,
) -> Result<Skeleton, Error> {
    let mut used_names = std::collections::HashSet::new();
    let mut joints = Vec::with_capacity(included.order.len());
    for &i in &included.order {
        // Names must be unique: rig files refer to joints by name.
        let base = json.nodes[i]
            .name
            .clone()
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| format!("node{i}"));
        let name = if used_names.contains(&base) {
            format!("{base}#{i}")
        } else {
            base
        };
        used_names.insert(name.clone());
        joints.push(Joint {
            name,
            parent: tree.parent[i].and_then(|p| included.joint_of[p]),
            rest: node_transform(json, i)?,
        });
    }
    Skeleton::new(joints)
}

fn read_skin(
    src: &Source,
    index: usize,
    skin: &json::Skin,
    joint_of: &[Option<JointIndex>],
) -> Result<Skin, Error> {
    let joints: Vec<JointIndex> = skin
        .joints
        .iter()
        .map(|j| joint_of[j.value()].expect("skin joints are always included"))
        .collect();
    let inverse_bind = match skin.inverse_bind_matrices {
        Some(acc) => {
            let m = src.floats(acc.value(), &[Type::Mat4], "inverse bind matrices")?;
            if m.len() / 16 < joints.len() {
                return Err(Error::Accessor {
                    index: acc.value(),
                    name: None,
                    reason: format!(
                        "skin {index} has {} joints but only {} inverse bind matrices",
                        joints.len(),
                        m.len() / 16
                    ),
                });
            }
            m.chunks_exact(16)
                .take(joints.len())
                .map(Mat4::from_cols_slice)
                .collect()
        }
        None => vec![Mat4::IDENTITY; joints.len()],
    };
    Ok(Skin {
        name: skin.name.clone(),
        joints,
        inverse_bind,
    })
}

fn read_clips(
    src: &Source,
    skeleton: &Skeleton,
    joint_of: &[Option<JointIndex>],
) -> Result<Vec<Clip>, Error> {
    use json::animation::{Interpolation as I, Property as P};
    let mut clips: Vec<Clip> = Vec::new();
    for (ai, anim) in src.json.animations.iter().enumerate() {
        let aerr = |reason: String| Error::Animation {
            index: ai,
            name: anim.name.clone(),
            reason,
        };
        let mut tracks = Vec::new();
        for (ci, ch) in anim.channels.iter().enumerate() {
            let property = match ch.target.path {
                Checked::Valid(P::Translation) => Property::Translation,
                Checked::Valid(P::Rotation) => Property::Rotation,
                Checked::Valid(P::Scale) => Property::Scale,
                Checked::Valid(P::MorphTargetWeights) => continue,
                Checked::Invalid => {
                    return Err(aerr(format!("channel {ci} has an unknown target path")))
                }
            };
            let node = ch.target.node.value();
            let Some(joint) = joint_of.get(node).ok_or_else(|| {
                aerr(format!(
                    "channel {ci} targets node {node}, which does not exist"
                ))
            })?
            else {
                continue; // a node outside the character (a camera, a prop)
            };
            let sampler = anim
                .samplers
                .get(ch.sampler.value())
                .ok_or_else(|| aerr(format!("channel {ci} uses a missing sampler")))?;
            let interpolation = match sampler.interpolation {
                Checked::Valid(I::Step) => Interpolation::Step,
                Checked::Valid(I::Linear) => Interpolation::Linear,
                Checked::Valid(I::CubicSpline) => Interpolation::CubicSpline,
                Checked::Invalid => {
                    return Err(aerr(format!("channel {ci} has an unknown interpolation")))
                }
            };
            let times = src.floats(sampler.input.value(), &[Type::Scalar], "animation input")?;
            let dims = if property == Property::Rotation {
                Type::Vec4
            } else {
                Type::Vec3
            };
            let values = src.floats(sampler.output.value(), &[dims], "animation output")?;
            let track = Track::new(*joint, property, interpolation, times, values)
                .map_err(|e| aerr(format!("channel {ci}: {e}")))?;
            tracks.push(track);
        }
        if tracks.is_empty() {
            continue; // e.g. an animation of morph weights only
        }
        let base = anim
            .name
            .clone()
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| format!("animation{ai}"));
        let name = if clips.iter().any(|c| c.name == base) {
            format!("{base}#{ai}")
        } else {
            base
        };
        clips.push(Clip::new(name, tracks, skeleton).map_err(|e| aerr(e.to_string()))?);
    }
    Ok(clips)
}

fn read_materials(json: &json::Root) -> Result<Vec<Material>, Error> {
    json.materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let pbr = &m.pbr_metallic_roughness;
            let texture = match &pbr.base_color_texture {
                None => None,
                Some(info) => {
                    let t = json.textures.get(info.index.value()).ok_or_else(|| {
                        Error::GltfFormat(format!(
                            "material {i} uses missing texture {}",
                            info.index.value()
                        ))
                    })?;
                    if t.source.value() >= json.images.len() {
                        return Err(Error::GltfFormat(format!(
                            "texture {} uses missing image {}",
                            info.index.value(),
                            t.source.value()
                        )));
                    }
                    Some(t.source.value())
                }
            };
            let base_color = pbr.base_color_factor.0;
            if base_color.iter().any(|c| !c.is_finite()) {
                return Err(Error::GltfFormat(format!(
                    "material {i} has a non-finite base colour"
                )));
            }
            Ok(Material {
                name: m.name.clone(),
                base_color,
                base_color_texture: texture,
            })
        })
        .collect()
}

fn read_images(
    src: &Source,
    resolve: &mut dyn FnMut(&str) -> Option<Vec<u8>>,
) -> Result<Vec<Image>, Error> {
    let mut images = Vec::new();
    for (i, img) in src.json.images.iter().enumerate() {
        let ierr = |reason: String| Error::GltfFormat(format!("image {i}: {reason}"));
        let bytes = match (&img.buffer_view, &img.uri) {
            (Some(view), _) => {
                let v = src
                    .json
                    .buffer_views
                    .get(view.value())
                    .ok_or_else(|| ierr(format!("missing buffer view {}", view.value())))?;
                let data = src
                    .buffers
                    .get(v.buffer.value())
                    .ok_or_else(|| ierr(format!("missing buffer {}", v.buffer.value())))?;
                let off = usize_of(v.byte_offset.map_or(0, |o| o.0));
                let len = usize_of(v.byte_length.0);
                match off.checked_add(len) {
                    Some(end) if end <= data.len() => data[off..end].to_vec(),
                    _ => {
                        return Err(ierr(format!(
                            "buffer view {} lies outside its buffer",
                            view.value()
                        )))
                    }
                }
            }
            (None, Some(uri)) => load_uri(uri, resolve).map_err(ierr)?,
            (None, None) => return Err(ierr("has neither a buffer view nor a URI".into())),
        };
        let mime_type = img
            .mime_type
            .as_ref()
            .map(|m| m.0.clone())
            .or_else(|| sniff_image(&bytes).map(str::to_owned))
            .unwrap_or_else(|| "application/octet-stream".to_owned());
        images.push(Image {
            name: img.name.clone(),
            mime_type,
            bytes,
        });
    }
    Ok(images)
}

/// The image format from its first bytes, where the file does not say or
/// says wrongly (PNG, JPEG, WebP, KTX2).
pub fn sniff_image(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some("image/png")
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some("image/jpeg")
    } else if bytes.len() >= 12 && bytes.starts_with(b"RIFF") && &bytes[8..12] == b"WEBP" {
        Some("image/webp")
    } else if bytes.starts_with(b"\xABKTX 20\xBB\r\n\x1a\n") {
        Some("image/ktx2")
    } else {
        None
    }
}

fn read_meshes(
    src: &Source,
    tree: &NodeTree,
    joint_of: &[Option<JointIndex>],
    skins: &[Skin],
    material_count: usize,
) -> Result<Vec<Mesh>, Error> {
    let json = src.json;
    let mut out = Vec::new();
    for (ni, node) in json.nodes.iter().enumerate() {
        let Some(mesh_index) = node.mesh.map(|m| m.value()) else {
            continue;
        };
        let mesh = json
            .meshes
            .get(mesh_index)
            .ok_or_else(|| node_err(json, ni, format!("uses missing mesh {mesh_index}")))?;
        let attachment = match (node.skin, joint_of[ni]) {
            (Some(s), _) if s.value() < skins.len() => Attachment::Skin(s.value()),
            (Some(s), _) => {
                return Err(node_err(
                    json,
                    ni,
                    format!("uses missing skin {}", s.value()),
                ))
            }
            (None, Some(j)) => Attachment::Joint(j),
            (None, None) => Attachment::Static(world_matrix(json, tree, ni)?),
        };
        let merr = |reason: String| Error::Mesh {
            index: mesh_index,
            name: mesh.name.clone(),
            reason,
        };
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            let m =
                read_primitive(src, prim, attachment, skins, material_count).map_err(
                    |e| match e {
                        Error::Invalid(r) => merr(format!("primitive {pi}: {r}")),
                        other => other,
                    },
                )?;
            if let Some(m) = m {
                out.push(Mesh {
                    name: mesh.name.clone(),
                    ..m
                });
            }
        }
    }
    Ok(out)
}

fn world_matrix(json: &json::Root, tree: &NodeTree, mut i: usize) -> Result<Mat4, Error> {
    let mut m = Mat4::IDENTITY;
    loop {
        m = Mat4::from(node_transform(json, i)?.to_affine()) * m;
        match tree.parent[i] {
            Some(p) => i = p,
            None => return Ok(m),
        }
    }
}

/// One primitive → one [`Mesh`]; `None` for points and lines, which the
/// viewer does not draw.
fn read_primitive(
    src: &Source,
    prim: &json::mesh::Primitive,
    attachment: Attachment,
    skins: &[Skin],
    material_count: usize,
) -> Result<Option<Mesh>, Error> {
    use json::mesh::{Mode, Semantic};
    let mode = match prim.mode {
        Checked::Valid(m @ (Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan)) => m,
        Checked::Valid(_) => return Ok(None),
        Checked::Invalid => return Err(Error::invalid("has an unknown primitive mode")),
    };
    let attr = |s: Semantic| prim.attributes.get(&Checked::Valid(s)).map(|a| a.value());
    let pos =
        attr(Semantic::Positions).ok_or_else(|| Error::invalid("has no POSITION attribute"))?;
    let positions: Vec<Vec3> = src
        .floats(pos, &[Type::Vec3], "POSITION")?
        .chunks_exact(3)
        .map(Vec3::from_slice)
        .collect();
    let n = positions.len();
    let same_len = |what: &str, len: usize| {
        if len == n {
            Ok(())
        } else {
            Err(Error::invalid(format!(
                "{what} has {len} elements but POSITION has {n}"
            )))
        }
    };
    let raw_indices: Vec<u32> = match prim.indices {
        Some(acc) => src.uints(acc.value(), &[Type::Scalar], "indices")?,
        None => (0..n as u32).collect(),
    };
    if let Some(bad) = raw_indices.iter().find(|&&i| i as usize >= n) {
        return Err(Error::invalid(format!(
            "index {bad} is out of range for {n} vertices"
        )));
    }
    let indices = triangulate(mode, &raw_indices);
    let normals = match attr(Semantic::Normals) {
        Some(acc) => {
            let v: Vec<Vec3> = src
                .floats(acc, &[Type::Vec3], "NORMAL")?
                .chunks_exact(3)
                .map(|c| unit_normal(Vec3::from_slice(c)))
                .collect();
            same_len("NORMAL", v.len())?;
            v
        }
        None => vertex_normals(&positions, &indices),
    };
    let uvs = match attr(Semantic::TexCoords(0)) {
        Some(acc) => {
            let v: Vec<Vec2> = src
                .floats(acc, &[Type::Vec2], "TEXCOORD_0")?
                .chunks_exact(2)
                .map(Vec2::from_slice)
                .collect();
            same_len("TEXCOORD_0", v.len())?;
            match uv_transform(src.json, prim.material.map(|m| m.value()))? {
                Some(t) => v.into_iter().map(t).collect(),
                None => v,
            }
        }
        None => Vec::new(),
    };
    let (joints, weights) = match attachment {
        Attachment::Skin(s) => {
            let (Some(j), Some(w)) = (attr(Semantic::Joints(0)), attr(Semantic::Weights(0))) else {
                return Err(Error::invalid(
                    "is on a skinned node but has no JOINTS_0/WEIGHTS_0",
                ));
            };
            read_skinning(src, j, w, &skins[s], n)?
        }
        _ => (Vec::new(), Vec::new()),
    };
    let material = match prim.material.map(|m| m.value()) {
        Some(m) if m >= material_count => {
            return Err(Error::invalid(format!("uses missing material {m}")))
        }
        m => m,
    };
    Ok(Some(Mesh {
        name: None,
        attachment,
        positions,
        normals,
        uvs,
        joints,
        weights,
        indices,
        material,
    }))
}

/// The base colour texture's `KHR_texture_transform`, as a map on UVs:
/// offset · rotation · scale, as the extension defines it.
fn uv_transform(
    json: &json::Root,
    material: Option<usize>,
) -> Result<Option<impl Fn(Vec2) -> Vec2>, Error> {
    let Some(t) = material
        .and_then(|m| json.materials.get(m))
        .and_then(|m| m.pbr_metallic_roughness.base_color_texture.as_ref())
        .and_then(|info| info.extensions.as_ref())
        .and_then(|e| e.texture_transform.as_ref())
    else {
        return Ok(None);
    };
    let (offset, scale) = (Vec2::from(t.offset.0), Vec2::from(t.scale.0));
    if !(offset.is_finite() && scale.is_finite() && t.rotation.0.is_finite()) {
        return Err(Error::invalid("has a non-finite KHR_texture_transform"));
    }
    let (sin, cos) = t.rotation.0.sin_cos();
    Ok(Some(move |uv: Vec2| {
        let s = uv * scale;
        offset + Vec2::new(cos * s.x + sin * s.y, cos * s.y - sin * s.x)
    }))
}

type SkinSlots = Vec<[u16; 4]>;
type SkinWeights = Vec<[f32; 4]>;

fn read_skinning(
    src: &Source,
    jacc: usize,
    wacc: usize,
    skin: &Skin,
    n: usize,
) -> Result<(SkinSlots, SkinWeights), Error> {
    let j = src.uints(jacc, &[Type::Vec4], "JOINTS_0")?;
    let w = src.floats(wacc, &[Type::Vec4], "WEIGHTS_0")?;
    if j.len() != n * 4 || w.len() != n * 4 {
        return Err(Error::invalid(format!(
            "JOINTS_0/WEIGHTS_0 have {}/{} elements but POSITION has {n}",
            j.len() / 4,
            w.len() / 4
        )));
    }
    let slots = skin.joints.len();
    let mut joints = Vec::with_capacity(n);
    let mut weights = Vec::with_capacity(n);
    for v in 0..n {
        let mut jw = [0u16; 4];
        let mut ww = [0f32; 4];
        for k in 0..4 {
            let (ji, wi) = (j[v * 4 + k], w[v * 4 + k].max(0.0));
            if wi > 0.0 && ji as usize >= slots {
                return Err(Error::invalid(format!(
                    "vertex {v} uses joint slot {ji} but the skin has {slots} joints"
                )));
            }
            // A zero weight may carry any index; point it at slot 0 so a
            // renderer never reads out of range.
            jw[k] = if wi > 0.0 { ji as u16 } else { 0 };
            ww[k] = wi;
        }
        let sum: f32 = ww.iter().sum();
        if sum > 1e-6 {
            // Already-normalised weights pass through bit-exact.
            if (sum - 1.0).abs() > 1e-5 {
                ww.iter_mut().for_each(|x| *x /= sum);
            }
        } else {
            ww = [1.0, 0.0, 0.0, 0.0];
        }
        joints.push(jw);
        weights.push(ww);
    }
    Ok((joints, weights))
}

fn triangulate(mode: json::mesh::Mode, idx: &[u32]) -> Vec<u32> {
    use json::mesh::Mode;
    match mode {
        Mode::TriangleStrip => (2..idx.len())
            .flat_map(|i| {
                if i % 2 == 0 {
                    [idx[i - 2], idx[i - 1], idx[i]]
                } else {
                    [idx[i - 1], idx[i - 2], idx[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..idx.len())
            .flat_map(|i| [idx[0], idx[i - 1], idx[i]])
            .collect(),
        _ => idx[..idx.len() / 3 * 3].to_vec(),
    }
}

/// Normals as given when already unit (so our own exports re-import
/// bit-exact), normalised otherwise; degenerate ones point up.
fn unit_normal(n: Vec3) -> Vec3 {
    if (n.length() - 1.0).abs() > 1e-5 {
        n.normalize_or(Vec3::Y)
    } else {
        n
    }
}

/// Area-weighted vertex normals, for primitives that have none.
fn vertex_normals(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let (a, b, c) = (t[0] as usize, t[1] as usize, t[2] as usize);
        let face = (positions[b] - positions[a]).cross(positions[c] - positions[a]);
        n[a] += face;
        n[b] += face;
        n[c] += face;
    }
    n.into_iter().map(|v| v.normalize_or(Vec3::Y)).collect()
}

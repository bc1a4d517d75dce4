//! glTF 2.0 / GLB import.
//!
//! What becomes the [`Skeleton`]: every joint of every skin, every ancestor
//! of those joints (so a root node carrying a Z-up→Y-up rotation or a
//! 0.01 unit scale is part of the hierarchy, and model space *is* scene
//! space: +Y up, +Z forward, metres, as glTF defines), and every node below
//! them that carries a rigid mesh or is animated. Several skins over one
//! armature share those joints. Skinned mesh nodes' own transforms are
//! ignored, as the glTF spec requires.
//!
//! The JSON and container are parsed and validated by the `gltf` crate;
//! buffer data is read by our own bounds-checked [`accessor`](super::accessor)
//! code. Morph targets and extra texture coordinate / joint sets are not
//! imported.

use super::accessor::{read_f32, read_u32, Buffers};
use crate::{
    skeleton::{JointIndex, MAX_JOINTS},
    Attachment, Clip, Error, Image, Interpolation, Joint, Material, Mesh, Model, Property,
    Skeleton, Skin, Track, Transform,
};
use base64::Engine;
use glam::{Mat4, Quat, Vec2, Vec3};
use gltf::accessor::Dimensions;
use std::borrow::Cow;

/// Imports a self-contained glTF or GLB (embedded or data-URI buffers and
/// images). External files are an error; use [`import`] with a resolver.
pub fn import_slice(bytes: &[u8]) -> Result<Model, Error> {
    import(bytes, &mut |_| None)
}

/// Imports glTF or GLB; `resolve` loads external URIs (relative paths as
/// written in the file), returning `None` when a file is missing.
pub fn import(
    bytes: &[u8],
    resolve: &mut dyn FnMut(&str) -> Option<Vec<u8>>,
) -> Result<Model, Error> {
    check_glb_header(bytes)?;
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| Error::GltfFormat(e.to_string()))?;
    let doc = &gltf.document;
    let buffers = load_buffers(doc, gltf.blob.as_deref(), resolve)?;

    let nodes = NodeTree::new(doc)?;
    let included = nodes.included(doc)?;
    let skeleton = build_skeleton(doc, &nodes, &included)?;
    let joint_of = |node: usize| included.joint_of[node];

    let skins = doc
        .skins()
        .map(|s| read_skin(&s, &buffers, &joint_of))
        .collect::<Result<Vec<_>, _>>()?;
    let clips = read_clips(doc, &buffers, &skeleton, &joint_of)?;
    if clips.is_empty() {
        return Err(Error::NoAnimation);
    }
    let images = read_images(doc, &buffers, resolve)?;
    let materials = doc.materials().map(read_material).collect();
    let meshes = read_meshes(doc, &buffers, &nodes, &skins, &joint_of)?;

    Ok(Model {
        skeleton,
        clips,
        skins,
        meshes,
        materials,
        images,
    })
}

/// The `gltf` crate subtracts the header size from the declared length
/// without checking it first; reject such headers before it sees them.
fn check_glb_header(bytes: &[u8]) -> Result<(), Error> {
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

fn load_buffers<'a>(
    doc: &gltf::Document,
    blob: Option<&'a [u8]>,
    resolve: &mut dyn FnMut(&str) -> Option<Vec<u8>>,
) -> Result<Buffers<'a>, Error> {
    let mut data = Vec::new();
    for b in doc.buffers() {
        let bytes: Cow<[u8]> = match b.source() {
            gltf::buffer::Source::Bin => Cow::Borrowed(blob.ok_or_else(|| Error::Buffer {
                index: b.index(),
                reason: "refers to the GLB binary chunk, but the file has none".into(),
            })?),
            gltf::buffer::Source::Uri(uri) => {
                Cow::Owned(load_uri(uri, resolve).map_err(|reason| Error::Buffer {
                    index: b.index(),
                    reason,
                })?)
            }
        };
        if bytes.len() < b.length() {
            return Err(Error::Buffer {
                index: b.index(),
                reason: format!(
                    "declares {} bytes but only {} are present",
                    b.length(),
                    bytes.len()
                ),
            });
        }
        data.push(bytes);
    }
    Ok(Buffers { data })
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

fn node_err(node: &gltf::Node, reason: impl Into<String>) -> Error {
    Error::Node {
        index: node.index(),
        name: node.name().map(str::to_owned),
        reason: reason.into(),
    }
}

/// Parent links of the node graph, checked to be a forest.
struct NodeTree {
    parent: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
}

impl NodeTree {
    fn new(doc: &gltf::Document) -> Result<Self, Error> {
        let n = doc.nodes().len();
        let mut parent = vec![None; n];
        let mut children = vec![Vec::new(); n];
        for node in doc.nodes() {
            for child in node.children() {
                let c = child.index();
                if c == node.index() {
                    return Err(node_err(&node, "is its own child"));
                }
                if let Some(p) = parent[c] {
                    return Err(node_err(
                        &child,
                        format!("has two parents (nodes {p} and {})", node.index()),
                    ));
                }
                parent[c] = Some(node.index());
                children[node.index()].push(c);
            }
        }
        // Every node must reach a root within n steps, or the graph has a
        // cycle (which one-parent-per-node alone does not rule out).
        for start in 0..n {
            let mut cur = start;
            let mut steps = 0;
            while let Some(p) = parent[cur] {
                cur = p;
                steps += 1;
                if steps > n {
                    let node = doc.nodes().nth(start).expect("index in range");
                    return Err(node_err(&node, "is part of a cycle in the node hierarchy"));
                }
            }
        }
        Ok(Self { parent, children })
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
    fn included(&self, doc: &gltf::Document) -> Result<Included, Error> {
        let n = self.parent.len();
        let mut keep = vec![false; n];
        let mut any_joint = false;
        for skin in doc.skins() {
            for j in skin.joints() {
                any_joint = true;
                let mut cur = Some(j.index());
                while let Some(c) = cur {
                    if keep[c] {
                        break;
                    }
                    keep[c] = true;
                    cur = self.parent[c];
                }
            }
        }
        if !any_joint {
            return Err(Error::NoSkin);
        }
        // Rigid meshes and animated helper nodes below the armature ride
        // along with it: keep them and the path up to a kept node.
        let mut animated = vec![false; n];
        for a in doc.animations() {
            for ch in a.channels() {
                animated[ch.target().node().index()] = true;
            }
        }
        let below_kept = |mut c: usize, keep: &[bool]| {
            while let Some(p) = self.parent[c] {
                if keep[p] {
                    return true;
                }
                c = p;
            }
            false
        };
        for node in doc.nodes() {
            let i = node.index();
            let rigid_mesh = node.mesh().is_some() && node.skin().is_none();
            if !keep[i] && (rigid_mesh || animated[i]) && below_kept(i, &keep) {
                let mut cur = Some(i);
                while let Some(c) = cur {
                    if keep[c] {
                        break;
                    }
                    keep[c] = true;
                    cur = self.parent[c];
                }
            }
        }
        // Depth-first from the roots, children in file order: parents
        // always precede children.
        let mut order = Vec::new();
        let mut stack: Vec<usize> = (0..n)
            .rev()
            .filter(|&i| self.parent[i].is_none() && keep[i])
            .collect();
        while let Some(i) = stack.pop() {
            order.push(i);
            stack.extend(self.children[i].iter().rev().filter(|&&c| keep[c]));
        }
        if order.len() > MAX_JOINTS {
            return Err(Error::GltfFormat(format!(
                "the skeleton would have {} joints, more than the limit of {MAX_JOINTS}",
                order.len()
            )));
        }
        let mut joint_of = vec![None; n];
        for (j, &node) in order.iter().enumerate() {
            joint_of[node] = Some(j as JointIndex);
        }
        Ok(Included { joint_of, order })
    }
}

fn node_transform(node: &gltf::Node) -> Result<Transform, Error> {
    let (t, r, s) = node.transform().decomposed();
    let x = Transform {
        translation: Vec3::from(t),
        rotation: Quat::from_array(r),
        scale: Vec3::from(s),
    };
    if !x.is_finite() || x.rotation.length_squared() < 1e-6 {
        return Err(node_err(
            node,
            "has a non-finite or degenerate transform (zero scale or NaN)",
        ));
    }
    Ok(Transform {
        rotation: crate::clip::renormalize(x.rotation),
        ..x
    })
}

fn build_skeleton(
    doc: &gltf::Document,
    nodes: &NodeTree,
    included: &Included,
) -> Result<Skeleton, Error> {
    let all: Vec<gltf::Node> = doc.nodes().collect();
    let mut used_names = std::collections::HashSet::new();
    let mut joints = Vec::with_capacity(included.order.len());
    for &i in &included.order {
        let node = &all[i];
        // Names must be unique: rig files refer to joints by name.
        let base = node
            .name()
            .filter(|n| !n.is_empty())
            .map(str::to_owned)
            .unwrap_or_else(|| format!("node{i}"));
        let name = if used_names.contains(&base) {
            format!("{base}#{i}")
        } else {
            base
        };
        used_names.insert(name.clone());
        joints.push(Joint {
            name,
            parent: nodes.parent[i].and_then(|p| included.joint_of[p]),
            rest: node_transform(node)?,
        });
    }
    Skeleton::new(joints)
}

fn read_skin(
    skin: &gltf::Skin,
    buffers: &Buffers,
    joint_of: &dyn Fn(usize) -> Option<JointIndex>,
) -> Result<Skin, Error> {
    let joints: Vec<JointIndex> = skin
        .joints()
        .map(|j| joint_of(j.index()).expect("skin joints are always included"))
        .collect();
    let inverse_bind = match skin.inverse_bind_matrices() {
        Some(acc) => {
            let m = read_f32(&acc, buffers, &[Dimensions::Mat4], "inverse bind matrices")?;
            if m.len() / 16 < joints.len() {
                return Err(Error::Accessor {
                    index: acc.index(),
                    name: acc.name().map(str::to_owned),
                    reason: format!(
                        "skin {} has {} joints but only {} inverse bind matrices",
                        skin.index(),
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
        name: skin.name().map(str::to_owned),
        joints,
        inverse_bind,
    })
}

fn read_clips(
    doc: &gltf::Document,
    buffers: &Buffers,
    skeleton: &Skeleton,
    joint_of: &dyn Fn(usize) -> Option<JointIndex>,
) -> Result<Vec<Clip>, Error> {
    let mut clips: Vec<Clip> = Vec::new();
    for anim in doc.animations() {
        let aerr = |reason: String| Error::Animation {
            index: anim.index(),
            name: anim.name().map(str::to_owned),
            reason,
        };
        let mut tracks = Vec::new();
        for (ci, ch) in anim.channels().enumerate() {
            let property = match ch.target().property() {
                gltf::animation::Property::Translation => Property::Translation,
                gltf::animation::Property::Rotation => Property::Rotation,
                gltf::animation::Property::Scale => Property::Scale,
                gltf::animation::Property::MorphTargetWeights => continue,
            };
            let Some(joint) = joint_of(ch.target().node().index()) else {
                continue;
            };
            let sampler = ch.sampler();
            let interpolation = match sampler.interpolation() {
                gltf::animation::Interpolation::Step => Interpolation::Step,
                gltf::animation::Interpolation::Linear => Interpolation::Linear,
                gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
            };
            let times = read_f32(
                &sampler.input(),
                buffers,
                &[Dimensions::Scalar],
                "animation input",
            )?;
            let dims = if property == Property::Rotation {
                Dimensions::Vec4
            } else {
                Dimensions::Vec3
            };
            let values = read_f32(&sampler.output(), buffers, &[dims], "animation output")?;
            let track = Track::new(joint, property, interpolation, times, values)
                .map_err(|e| aerr(format!("channel {ci}: {e}")))?;
            tracks.push(track);
        }
        if tracks.is_empty() {
            continue; // e.g. an animation of morph weights only
        }
        let base = anim
            .name()
            .filter(|n| !n.is_empty())
            .map(str::to_owned)
            .unwrap_or_else(|| format!("animation{}", anim.index()));
        let name = if clips.iter().any(|c| c.name == base) {
            format!("{base}#{}", anim.index())
        } else {
            base
        };
        clips.push(Clip::new(name, tracks, skeleton).map_err(|e| aerr(e.to_string()))?);
    }
    Ok(clips)
}

fn read_material(m: gltf::Material) -> Material {
    let pbr = m.pbr_metallic_roughness();
    Material {
        name: m.name().map(str::to_owned),
        base_color: pbr.base_color_factor(),
        base_color_texture: pbr
            .base_color_texture()
            .map(|t| t.texture().source().index()),
    }
}

fn read_images(
    doc: &gltf::Document,
    buffers: &Buffers,
    resolve: &mut dyn FnMut(&str) -> Option<Vec<u8>>,
) -> Result<Vec<Image>, Error> {
    let mut images = Vec::new();
    for img in doc.images() {
        let (bytes, mime) = match img.source() {
            gltf::image::Source::View { view, mime_type } => {
                let data = &buffers.data[view.buffer().index()];
                let end = view.offset().checked_add(view.length());
                let bytes = match end {
                    Some(end) if end <= data.len() => data[view.offset()..end].to_vec(),
                    _ => {
                        return Err(Error::Buffer {
                            index: view.buffer().index(),
                            reason: format!(
                                "image {} lies outside the buffer (view {})",
                                img.index(),
                                view.index()
                            ),
                        })
                    }
                };
                (bytes, mime_type.to_owned())
            }
            gltf::image::Source::Uri { uri, mime_type } => {
                let bytes = load_uri(uri, resolve).map_err(|reason| {
                    Error::GltfFormat(format!("image {}: {reason}", img.index()))
                })?;
                let mime = mime_type
                    .map(str::to_owned)
                    .or_else(|| sniff_image(&bytes).map(str::to_owned))
                    .unwrap_or_else(|| "application/octet-stream".to_owned());
                (bytes, mime)
            }
        };
        images.push(Image {
            name: img.name().map(str::to_owned),
            mime_type: mime,
            bytes,
        });
    }
    Ok(images)
}

fn sniff_image(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some("image/png")
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some("image/jpeg")
    } else {
        None
    }
}

fn read_meshes(
    doc: &gltf::Document,
    buffers: &Buffers,
    nodes: &NodeTree,
    skins: &[Skin],
    joint_of: &dyn Fn(usize) -> Option<JointIndex>,
) -> Result<Vec<Mesh>, Error> {
    let mut out = Vec::new();
    for node in doc.nodes() {
        let Some(mesh) = node.mesh() else { continue };
        let attachment = match (node.skin(), joint_of(node.index())) {
            (Some(s), _) => Attachment::Skin(s.index()),
            (None, Some(j)) => Attachment::Joint(j),
            (None, None) => Attachment::Static(world_matrix(doc, nodes, node.index())?),
        };
        for prim in mesh.primitives() {
            let merr = |reason: String| Error::Mesh {
                index: mesh.index(),
                name: mesh.name().map(str::to_owned),
                reason,
            };
            if let Some(m) =
                read_primitive(&prim, buffers, attachment, skins).map_err(|e| match e {
                    Error::Invalid(r) => merr(format!("primitive {}: {r}", prim.index())),
                    other => other,
                })?
            {
                out.push(Mesh {
                    name: mesh.name().map(str::to_owned),
                    ..m
                });
            }
        }
    }
    Ok(out)
}

fn world_matrix(doc: &gltf::Document, nodes: &NodeTree, mut i: usize) -> Result<Mat4, Error> {
    let all: Vec<gltf::Node> = doc.nodes().collect();
    let mut m = Mat4::IDENTITY;
    loop {
        let t = node_transform(&all[i])?;
        m = Mat4::from(t.to_affine()) * m;
        match nodes.parent[i] {
            Some(p) => i = p,
            None => return Ok(m),
        }
    }
}

/// One primitive → one [`Mesh`]; `None` for points and lines, which the
/// viewer does not draw.
fn read_primitive(
    prim: &gltf::Primitive,
    buffers: &Buffers,
    attachment: Attachment,
    skins: &[Skin],
) -> Result<Option<Mesh>, Error> {
    use gltf::mesh::{Mode, Semantic};
    let mode = prim.mode();
    if !matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    ) {
        return Ok(None);
    }
    let pos_acc = prim
        .get(&Semantic::Positions)
        .ok_or_else(|| Error::invalid("has no POSITION attribute"))?;
    let positions: Vec<Vec3> = read_f32(&pos_acc, buffers, &[Dimensions::Vec3], "POSITION")?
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
    let raw_indices: Vec<u32> = match prim.indices() {
        Some(acc) => read_u32(&acc, buffers, &[Dimensions::Scalar], "indices")?,
        None => (0..n as u32).collect(),
    };
    if let Some(bad) = raw_indices.iter().find(|&&i| i as usize >= n) {
        return Err(Error::invalid(format!(
            "index {bad} is out of range for {n} vertices"
        )));
    }
    let indices = triangulate(mode, &raw_indices);
    let normals = match prim.get(&Semantic::Normals) {
        Some(acc) => {
            let v: Vec<Vec3> = read_f32(&acc, buffers, &[Dimensions::Vec3], "NORMAL")?
                .chunks_exact(3)
                .map(|c| Vec3::from_slice(c).normalize_or(Vec3::Y))
                .collect();
            same_len("NORMAL", v.len())?;
            v
        }
        None => vertex_normals(&positions, &indices),
    };
    let uvs = match prim.get(&Semantic::TexCoords(0)) {
        Some(acc) => {
            let v: Vec<Vec2> = read_f32(&acc, buffers, &[Dimensions::Vec2], "TEXCOORD_0")?
                .chunks_exact(2)
                .map(Vec2::from_slice)
                .collect();
            same_len("TEXCOORD_0", v.len())?;
            v
        }
        None => Vec::new(),
    };
    let (joints, weights) = match attachment {
        Attachment::Skin(s) => read_skinning(prim, buffers, &skins[s], n)?,
        _ => (Vec::new(), Vec::new()),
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
        material: prim.material().index(),
    }))
}

fn read_skinning(
    prim: &gltf::Primitive,
    buffers: &Buffers,
    skin: &Skin,
    n: usize,
) -> Result<(Vec<[u16; 4]>, Vec<[f32; 4]>), Error> {
    use gltf::mesh::Semantic;
    let (Some(jacc), Some(wacc)) = (
        prim.get(&Semantic::Joints(0)),
        prim.get(&Semantic::Weights(0)),
    ) else {
        return Err(Error::invalid(
            "is on a skinned node but has no JOINTS_0/WEIGHTS_0",
        ));
    };
    let j = read_u32(&jacc, buffers, &[Dimensions::Vec4], "JOINTS_0")?;
    let w = read_f32(&wacc, buffers, &[Dimensions::Vec4], "WEIGHTS_0")?;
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

fn triangulate(mode: gltf::mesh::Mode, idx: &[u32]) -> Vec<u32> {
    use gltf::mesh::Mode;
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

//! Levels from glTF/GLB: every triangle primitive of every mesh node, in
//! world space (the node's transform times all its ancestors'), as one
//! [`TriMesh`].
//!
//! The `gltf` crate only parses the container and the JSON (without its
//! validation, which itself indexes unchecked). Its `Reader` trusts the
//! file and can panic on hostile offsets, so the few accessors a level
//! needs — float VEC3 positions and unsigned scalar indices — are read
//! here, with every index, offset, stride and count checked against the
//! bytes present before anything is read or allocated. (The importer's
//! accessor reader is private to `import`; a level needs so little of it
//! that a small reader here is simpler than widening that module.)
//!
//! Supported: GLB binary chunk and base64 data-URI buffers, node matrices
//! or TRS, triangle lists, strips and fans, with or without indices.
//! Points and lines are skipped. External buffer files, sparse accessors
//! and quantised (integer) positions are errors naming the culprit.

use super::TriMesh;
use crate::import::usize_of;
use crate::Error;
use base64::Engine;
use glam::{Mat4, Quat, Vec3};
use gltf::json::{
    self,
    accessor::{ComponentType, Type},
    mesh::{Mode, Semantic},
    validation::Checked,
};

/// Most elements one accessor may declare (as the importer).
const MAX_ELEMENTS: usize = 1 << 24;

impl TriMesh {
    /// Loads a self-contained glTF or GLB level (see the module docs).
    pub fn from_gltf(bytes: &[u8]) -> Result<TriMesh, Error> {
        crate::import::gltf::check_glb_header(bytes)?;
        let raw = gltf::Gltf::from_slice_without_validation(bytes)
            .map_err(|e| Error::GltfFormat(e.to_string()))?;
        let blob = raw.blob;
        let json = raw.document.into_json();
        let buffers = load_buffers(&json, blob.as_deref())?;
        let parent = parents(&json)?;
        let worlds = world_matrices(&json, &parent)?;
        let mut tris: Vec<[Vec3; 3]> = Vec::new();
        for (ni, node) in json.nodes.iter().enumerate() {
            let Some(mi) = node.mesh.map(|m| m.value()) else {
                continue;
            };
            let mesh = json.meshes.get(mi).ok_or_else(|| {
                node_err(
                    &json,
                    ni,
                    format!("uses mesh {mi}, but there are {}", json.meshes.len()),
                )
            })?;
            let world = worlds[ni];
            let merr = |reason: String| Error::Mesh {
                index: mi,
                name: mesh.name.clone(),
                reason,
            };
            for (pi, prim) in mesh.primitives.iter().enumerate() {
                let mode = match prim.mode {
                    Checked::Valid(
                        m @ (Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan),
                    ) => m,
                    Checked::Valid(_) => continue,
                    Checked::Invalid => {
                        return Err(merr(format!("primitive {pi} has an unknown mode")))
                    }
                };
                let pos = prim
                    .attributes
                    .get(&Checked::Valid(Semantic::Positions))
                    .ok_or_else(|| merr(format!("primitive {pi} has no POSITION")))?;
                let positions = read_positions(&json, &buffers, pos.value())?;
                let indices = match prim.indices {
                    Some(a) => read_indices(&json, &buffers, a.value())?,
                    None => (0..positions.len() as u32).collect(),
                };
                if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
                    return Err(merr(format!(
                        "primitive {pi} uses vertex {bad}, but POSITION has {}",
                        positions.len()
                    )));
                }
                let world_pos: Vec<Vec3> = positions
                    .iter()
                    .map(|&p| world.transform_point3(p))
                    .collect();
                if world_pos.iter().any(|p| !p.is_finite()) {
                    return Err(merr(format!(
                        "primitive {pi} has a vertex that is not finite in world space"
                    )));
                }
                let tri_count = match mode {
                    Mode::Triangles => indices.len() / 3,
                    _ => indices.len().saturating_sub(2),
                };
                if tris.len() + tri_count > super::MAX_TRIANGLES {
                    return Err(merr(format!(
                        "the level has more than {} triangles",
                        super::MAX_TRIANGLES
                    )));
                }
                let at = |i: u32| world_pos[i as usize];
                match mode {
                    Mode::TriangleStrip => {
                        for i in 2..indices.len() {
                            let (a, b, c) = (indices[i - 2], indices[i - 1], indices[i]);
                            tris.push(if i % 2 == 0 {
                                [at(a), at(b), at(c)]
                            } else {
                                [at(b), at(a), at(c)]
                            });
                        }
                    }
                    Mode::TriangleFan => {
                        for i in 2..indices.len() {
                            tris.push([at(indices[0]), at(indices[i - 1]), at(indices[i])]);
                        }
                    }
                    _ => {
                        for t in indices.chunks_exact(3) {
                            tris.push([at(t[0]), at(t[1]), at(t[2])]);
                        }
                    }
                }
            }
        }
        TriMesh::from_triangles(&tris)
    }
}

fn load_buffers(json: &json::Root, blob: Option<&[u8]>) -> Result<Vec<Vec<u8>>, Error> {
    let mut out = Vec::with_capacity(json.buffers.len().min(64));
    for (index, b) in json.buffers.iter().enumerate() {
        let berr = |reason: String| Error::Buffer { index, reason };
        let bytes = match &b.uri {
            None => blob
                .ok_or_else(|| berr("refers to the GLB binary chunk, but there is none".into()))?
                .to_vec(),
            Some(uri) => {
                let rest = uri.strip_prefix("data:").ok_or_else(|| {
                    berr(format!(
                        "external file '{uri}': levels must be self-contained (GLB or data URIs)"
                    ))
                })?;
                let (_, payload) = rest
                    .split_once(";base64,")
                    .ok_or_else(|| berr("data URI is not base64".into()))?;
                base64::engine::general_purpose::STANDARD
                    .decode(payload)
                    .map_err(|e| berr(format!("data URI is not valid base64: {e}")))?
            }
        };
        let declared = usize_of(b.byte_length.0);
        if bytes.len() < declared {
            return Err(berr(format!(
                "declares {declared} bytes but only {} are present",
                bytes.len()
            )));
        }
        out.push(bytes);
    }
    Ok(out)
}

fn node_err(json: &json::Root, index: usize, reason: impl Into<String>) -> Error {
    Error::Node {
        index,
        name: json.nodes.get(index).and_then(|n| n.name.clone()),
        reason: reason.into(),
    }
}

/// Each node's parent; errors for missing children and nodes with two
/// parents. Cycles are caught in [`world_matrices`].
fn parents(json: &json::Root) -> Result<Vec<Option<usize>>, Error> {
    let mut parent = vec![None; json.nodes.len()];
    for (i, n) in json.nodes.iter().enumerate() {
        for c in n.children.iter().flatten() {
            let c = c.value();
            if c >= json.nodes.len() {
                return Err(node_err(
                    json,
                    i,
                    format!("has child {c}, but there are {} nodes", json.nodes.len()),
                ));
            }
            if parent[c].is_some() || c == i {
                return Err(node_err(json, c, "has more than one parent"));
            }
            parent[c] = Some(i);
        }
    }
    Ok(parent)
}

fn local_matrix(json: &json::Root, i: usize) -> Result<Mat4, Error> {
    let n = &json.nodes[i];
    let m = match n.matrix {
        Some(m) => Mat4::from_cols_array(&m),
        None => Mat4::from_scale_rotation_translation(
            n.scale.map_or(Vec3::ONE, Vec3::from),
            n.rotation
                .map_or(Quat::IDENTITY, |r| Quat::from_array(r.0))
                .normalize(),
            n.translation.map_or(Vec3::ZERO, Vec3::from),
        ),
    };
    if !m.is_finite() {
        return Err(node_err(
            json,
            i,
            "has a non-finite transform (NaN, infinite, or a zero rotation)",
        ));
    }
    Ok(m)
}

/// Every node's world matrix (local times all ancestors'), each computed
/// once: O(nodes) even for deep chains. A chain longer than the node count
/// is a cycle.
fn world_matrices(json: &json::Root, parent: &[Option<usize>]) -> Result<Vec<Mat4>, Error> {
    let n = json.nodes.len();
    let mut world: Vec<Option<Mat4>> = vec![None; n];
    let mut chain = Vec::new();
    for start in 0..n {
        chain.clear();
        let mut at = Some(start);
        // Walk up to a computed ancestor or the root.
        while let Some(i) = at {
            if world[i].is_some() {
                break;
            }
            if chain.len() > n {
                return Err(node_err(
                    json,
                    start,
                    "is part of a cycle in the node hierarchy",
                ));
            }
            chain.push(i);
            at = parent[i];
        }
        let mut m = at.and_then(|i| world[i]).unwrap_or(Mat4::IDENTITY);
        for &i in chain.iter().rev() {
            m *= local_matrix(json, i)?;
            world[i] = Some(m);
        }
    }
    Ok(world
        .into_iter()
        .map(|m| m.unwrap_or(Mat4::IDENTITY))
        .collect())
}

/// An accessor's bytes, checked: (bytes of its view, offset, stride,
/// count, component type).
fn accessor_view<'a>(
    json: &json::Root,
    buffers: &'a [Vec<u8>],
    index: usize,
    ty_wanted: Type,
    what: &str,
) -> Result<(&'a [u8], usize, usize, usize, ComponentType), Error> {
    let err = |reason: String| Error::Accessor {
        index,
        name: json.accessors.get(index).and_then(|a| a.name.clone()),
        reason: format!("{what}: {reason}"),
    };
    let acc = json.accessors.get(index).ok_or_else(|| {
        err(format!(
            "no such accessor (there are {})",
            json.accessors.len()
        ))
    })?;
    if acc.sparse.is_some() {
        return Err(err("sparse accessors are not supported in levels".into()));
    }
    let (Checked::Valid(ct), Checked::Valid(ty)) = (&acc.component_type, &acc.type_) else {
        return Err(err("unknown component or element type".into()));
    };
    if *ty != ty_wanted {
        return Err(err(format!("must be {ty_wanted:?}, found {ty:?}")));
    }
    let ct = ct.0;
    let elem = ct.size() * ty.multiplicity();
    let count = usize_of(acc.count.0);
    if count > MAX_ELEMENTS {
        return Err(err(format!(
            "declares {count} elements, more than the limit of {MAX_ELEMENTS}"
        )));
    }
    let view_index = acc
        .buffer_view
        .ok_or_else(|| err("has no buffer view".into()))?
        .value();
    let view = json
        .buffer_views
        .get(view_index)
        .ok_or_else(|| err(format!("refers to missing buffer view {view_index}")))?;
    let buf = view.buffer.value();
    let data = buffers.get(buf).ok_or_else(|| {
        err(format!(
            "buffer view {view_index} refers to missing buffer {buf}"
        ))
    })?;
    let voff = usize_of(view.byte_offset.map_or(0, |o| o.0));
    let vlen = usize_of(view.byte_length.0);
    let bytes = match voff.checked_add(vlen) {
        Some(end) if end <= data.len() => &data[voff..end],
        _ => {
            return Err(err(format!(
                "buffer view {view_index} spans bytes {voff}..{} but buffer {buf} has {}",
                voff.saturating_add(vlen),
                data.len()
            )))
        }
    };
    let stride = view.byte_stride.map_or(elem, |s| s.0);
    if stride < elem {
        return Err(err(format!(
            "stride {stride} is smaller than the element size {elem}"
        )));
    }
    let offset = usize_of(acc.byte_offset.map_or(0, |o| o.0));
    if count > 0 {
        let needed = (count - 1)
            .checked_mul(stride)
            .and_then(|v| v.checked_add(offset))
            .and_then(|v| v.checked_add(elem));
        if !matches!(needed, Some(n) if n <= bytes.len()) {
            return Err(err(format!(
                "{count} elements of {elem} bytes (stride {stride}, offset {offset}) do not fit in a view of {} bytes",
                bytes.len()
            )));
        }
    }
    Ok((bytes, offset, stride, count, ct))
}

fn read_positions(
    json: &json::Root,
    buffers: &[Vec<u8>],
    index: usize,
) -> Result<Vec<Vec3>, Error> {
    let (bytes, offset, stride, count, ct) =
        accessor_view(json, buffers, index, Type::Vec3, "POSITION")?;
    if ct != ComponentType::F32 {
        return Err(Error::Accessor {
            index,
            name: json.accessors.get(index).and_then(|a| a.name.clone()),
            reason: format!(
                "POSITION must be float, found {ct:?} (quantised positions are not supported)"
            ),
        });
    }
    let f =
        |at: usize| f32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    Ok((0..count)
        .map(|e| {
            let b = offset + e * stride;
            Vec3::new(f(b), f(b + 4), f(b + 8))
        })
        .collect())
}

fn read_indices(json: &json::Root, buffers: &[Vec<u8>], index: usize) -> Result<Vec<u32>, Error> {
    let (bytes, offset, stride, count, ct) =
        accessor_view(json, buffers, index, Type::Scalar, "indices")?;
    let read: fn(&[u8]) -> u32 = match ct {
        ComponentType::U8 => |b| b[0] as u32,
        ComponentType::U16 => |b| u16::from_le_bytes([b[0], b[1]]) as u32,
        ComponentType::U32 => |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        other => {
            return Err(Error::Accessor {
                index,
                name: json.accessors.get(index).and_then(|a| a.name.clone()),
                reason: format!("indices must be unsigned integers, found {other:?}"),
            })
        }
    };
    Ok((0..count)
        .map(|e| read(&bytes[offset + e * stride..]))
        .collect())
}

//! `KHR_draco_mesh_compression`: primitives whose attributes and indices
//! are one Draco stream, decoded by the `draco-core` port.
//!
//! The primitive's accessors keep their declared types (the extension says
//! what each should hold once decoded); the decoded values are written in
//! those types into the [`Decoded`] buffer and the accessors pointed at
//! them, so the rest of the importer reads plain accessors.

use super::accessor::MAX_ELEMENTS;
use super::decoded::{view_bytes, Decoded};
use crate::Error;
use draco_core::{DataType, DecodeLimits, DecoderBuffer, MeshDecoder};
use gltf::json::{self, accessor::ComponentType, validation::Checked};
use serde_json::Value;
use std::borrow::Cow;

pub const NAME: &str = "KHR_draco_mesh_compression";

/// One accessor's decoded bytes, to be put in place.
struct Filled {
    accessor: usize,
    bytes: Vec<u8>,
}

/// Decodes every Draco-compressed primitive into `out` and points its
/// accessors at the decoded data.
pub fn decode_primitives(
    json: &mut json::Root,
    buffers: &[Cow<'_, [u8]>],
    out: &mut Decoded,
) -> Result<(), Error> {
    let mut filled = Vec::new();
    for (mi, mesh) in json.meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            let Some(ext) = prim.extensions.as_ref().and_then(|e| e.others.get(NAME)) else {
                continue;
            };
            let merr = |reason: String| Error::Mesh {
                index: mi,
                name: mesh.name.clone(),
                reason: format!("primitive {pi}: Draco: {reason}"),
            };
            decode_primitive(json, buffers, prim, ext, out.remaining(), &mut filled)
                .map_err(merr)?;
        }
    }
    for f in filled {
        let view = out.push(&f.bytes)?;
        json.buffer_views.push(view);
        let acc = &mut json.accessors[f.accessor];
        acc.buffer_view = Some(json::Index::new((json.buffer_views.len() - 1) as u32));
        acc.byte_offset = None;
        acc.sparse = None;
    }
    for prim in json.meshes.iter_mut().flat_map(|m| m.primitives.iter_mut()) {
        if let Some(e) = prim.extensions.as_mut() {
            e.others.remove(NAME);
        }
    }
    Ok(())
}

fn decode_primitive(
    json: &json::Root,
    buffers: &[Cow<'_, [u8]>],
    prim: &json::mesh::Primitive,
    ext: &Value,
    budget: usize,
    filled: &mut Vec<Filled>,
) -> Result<(), String> {
    let view = ext
        .get("bufferView")
        .and_then(Value::as_u64)
        .ok_or("the extension has no bufferView")?;
    let ids = ext
        .get("attributes")
        .and_then(Value::as_object)
        .ok_or("the extension has no attributes")?;
    let bytes = view_bytes(json, buffers, view as usize)?;
    let mesh = decode_stream(bytes, budget)?;
    for (semantic, id) in ids {
        let Some(&acc) = prim
            .attributes
            .iter()
            .find(|(s, _)| semantic_name(s).as_deref() == Some(semantic.as_str()))
            .map(|(_, a)| a)
        else {
            continue; // an attribute the primitive does not use
        };
        let id = id
            .as_u64()
            .ok_or(format!("attribute {semantic} has no id"))?;
        let attr = u32::try_from(id)
            .ok()
            .and_then(|id| mesh.attribute_by_unique_id(id))
            .ok_or(format!("the stream has no attribute {id} for {semantic}"))?;
        filled.push(fill_attribute(
            json,
            acc.value(),
            attr,
            mesh.num_points(),
            semantic,
        )?);
    }
    let indices = prim
        .indices
        .ok_or("a Draco primitive needs an indices accessor")?;
    let flat: Vec<f32> = mesh.faces().iter().flatten().map(|p| p.0 as f32).collect();
    let acc = accessor(json, indices.value())?;
    filled.push(Filled {
        accessor: indices.value(),
        bytes: encode(&flat, acc, "indices")?,
    });
    Ok(())
}

fn decode_stream(bytes: &[u8], budget: usize) -> Result<draco_core::Mesh, String> {
    let limits = DecodeLimits::default()
        .with_max_points(MAX_ELEMENTS as u64)
        .with_max_faces(MAX_ELEMENTS as u64)
        .with_max_decoded_bytes(budget as u64);
    let mut buffer = DecoderBuffer::new(bytes).with_limits(limits);
    let mut mesh = draco_core::Mesh::new();
    MeshDecoder::new()
        .decode(&mut buffer, &mut mesh)
        .map_err(|e| format!("the stream does not decode: {e}"))?;
    Ok(mesh)
}

fn semantic_name(s: &Checked<json::mesh::Semantic>) -> Option<String> {
    match s {
        Checked::Valid(s) => Some(s.to_string()),
        Checked::Invalid => None,
    }
}

fn accessor(json: &json::Root, index: usize) -> Result<&json::Accessor, String> {
    json.accessors
        .get(index)
        .ok_or(format!("accessor {index} does not exist"))
}

/// One attribute's values, converted to what its accessor declares.
fn fill_attribute(
    json: &json::Root,
    index: usize,
    attr: &draco_core::PointAttribute,
    points: usize,
    semantic: &str,
) -> Result<Filled, String> {
    let acc = accessor(json, index)?;
    let Checked::Valid(ty) = acc.type_ else {
        return Err(format!("{semantic}: unknown accessor type"));
    };
    let mut values = attr.read_f32s(points, ty.multiplicity());
    // A normalised integer stream holds fractions of its type's range.
    if attr.normalized() {
        let max = integer_max(attr.data_type());
        values.iter_mut().for_each(|v| *v /= max);
    }
    Ok(Filled {
        accessor: index,
        bytes: encode(&values, acc, semantic)?,
    })
}

fn integer_max(t: DataType) -> f32 {
    match t {
        DataType::Int8 => 127.0,
        DataType::Uint8 => 255.0,
        DataType::Int16 => 32767.0,
        DataType::Uint16 => 65535.0,
        DataType::Int32 => i32::MAX as f32,
        DataType::Uint32 => u32::MAX as f32,
        _ => 1.0,
    }
}

/// `values` in the accessor's component type (normalised integers scaled
/// to their range), little-endian; the count must be what it declares.
fn encode(values: &[f32], acc: &json::Accessor, what: &str) -> Result<Vec<u8>, String> {
    let (Checked::Valid(ct), Checked::Valid(ty)) = (&acc.component_type, &acc.type_) else {
        return Err(format!(
            "{what}: unknown accessor component or element type"
        ));
    };
    let count = acc.count.0 as usize;
    if values.len() != count.saturating_mul(ty.multiplicity()) {
        return Err(format!(
            "{what}: the stream decodes to {} elements but the accessor declares {count}",
            values.len() / ty.multiplicity().max(1)
        ));
    }
    let scale = |max: f32| if acc.normalized { max } else { 1.0 };
    let mut out = Vec::with_capacity(values.len() * ct.0.size());
    for &v in values {
        match ct.0 {
            ComponentType::F32 => out.extend_from_slice(&v.to_le_bytes()),
            ComponentType::U32 => {
                out.extend_from_slice(&((v * scale(u32::MAX as f32)).round() as u32).to_le_bytes())
            }
            ComponentType::U16 => {
                out.extend_from_slice(&((v * scale(65535.0)).round() as u16).to_le_bytes())
            }
            ComponentType::I16 => {
                out.extend_from_slice(&((v * scale(32767.0)).round() as i16).to_le_bytes())
            }
            ComponentType::U8 => out.push((v * scale(255.0)).round() as u8),
            ComponentType::I8 => out.push((v * scale(127.0)).round() as i8 as u8),
        }
    }
    Ok(out)
}

//! Bounds-checked reading of glTF accessors.
//!
//! The `gltf` crate's own reader trusts offsets and counts in the file; a
//! hostile file can make it slice out of range. Here every accessor is
//! checked against the bytes actually present before anything is read or
//! allocated, and failures name the accessor.

use crate::Error;
use gltf::accessor::{DataType, Dimensions};

/// Most elements one accessor may hold. Accessors backed by data are
/// bounded by the data anyway; this bounds the ones that are not (an
/// accessor without a buffer view is all zeros, of any declared count).
pub const MAX_ELEMENTS: usize = 1 << 24;

/// The loaded bytes of every buffer, indexed like the document's buffers.
pub struct Buffers<'a> {
    pub data: Vec<std::borrow::Cow<'a, [u8]>>,
}

fn err(acc: &gltf::Accessor, reason: impl Into<String>) -> Error {
    Error::Accessor {
        index: acc.index(),
        name: acc.name().map(str::to_owned),
        reason: reason.into(),
    }
}

fn dims_len(d: Dimensions) -> (usize, usize) {
    // (columns, rows): vectors are one column.
    match d {
        Dimensions::Scalar => (1, 1),
        Dimensions::Vec2 => (1, 2),
        Dimensions::Vec3 => (1, 3),
        Dimensions::Vec4 => (1, 4),
        Dimensions::Mat2 => (2, 2),
        Dimensions::Mat3 => (3, 3),
        Dimensions::Mat4 => (4, 4),
    }
}

fn comp_size(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

/// Layout of one element: matrix columns are padded to 4-byte boundaries
/// (glTF spec §3.6.2.4), which matters for byte and short matrices only.
struct Layout {
    columns: usize,
    rows: usize,
    comp: usize,
    column_stride: usize,
}

impl Layout {
    fn of(dt: DataType, dims: Dimensions) -> Self {
        let (columns, rows) = dims_len(dims);
        let comp = comp_size(dt);
        let column_stride = if columns > 1 {
            (rows * comp).div_ceil(4) * 4
        } else {
            rows * comp
        };
        Self {
            columns,
            rows,
            comp,
            column_stride,
        }
    }
    fn size(&self) -> usize {
        self.columns * self.column_stride
    }
    fn components(&self) -> usize {
        self.columns * self.rows
    }
}

/// Reads one component as f32, converting normalised integers per the
/// glTF spec (§3.11 "Animations", §3.7.2.1).
#[inline]
fn read_comp(bytes: &[u8], dt: DataType, normalized: bool) -> f32 {
    match dt {
        DataType::F32 => f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        DataType::U32 => {
            let v = u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
            if normalized {
                v as f32 / u32::MAX as f32
            } else {
                v as f32
            }
        }
        DataType::U16 => {
            let v = u16::from_le_bytes([bytes[0], bytes[1]]);
            if normalized {
                v as f32 / 65535.0
            } else {
                v as f32
            }
        }
        DataType::I16 => {
            let v = i16::from_le_bytes([bytes[0], bytes[1]]);
            if normalized {
                (v as f32 / 32767.0).max(-1.0)
            } else {
                v as f32
            }
        }
        DataType::U8 => {
            if normalized {
                bytes[0] as f32 / 255.0
            } else {
                bytes[0] as f32
            }
        }
        DataType::I8 => {
            let v = bytes[0] as i8;
            if normalized {
                (v as f32 / 127.0).max(-1.0)
            } else {
                v as f32
            }
        }
    }
}

/// The slice of buffer bytes a view covers, checked.
fn view_bytes<'b>(
    acc: &gltf::Accessor,
    view: &gltf::buffer::View,
    buffers: &'b Buffers,
) -> Result<&'b [u8], Error> {
    let buf_index = view.buffer().index();
    let data = buffers.data.get(buf_index).ok_or_else(|| {
        err(
            acc,
            format!(
                "buffer view {} refers to missing buffer {buf_index}",
                view.index()
            ),
        )
    })?;
    let end = view.offset().checked_add(view.length());
    match end {
        Some(end) if end <= data.len() => Ok(&data[view.offset()..end]),
        _ => Err(err(
            acc,
            format!(
                "buffer view {} spans bytes {}..{} but buffer {buf_index} has only {} bytes",
                view.index(),
                view.offset(),
                view.offset().saturating_add(view.length()),
                data.len()
            ),
        )),
    }
}

/// Reads `count` elements of `layout` starting at `offset` in `bytes`
/// with the given stride, appending every component as f32 to `out`.
#[allow(clippy::too_many_arguments)]
fn read_strided(
    acc: &gltf::Accessor,
    what: &str,
    bytes: &[u8],
    offset: usize,
    stride: usize,
    count: usize,
    layout: &Layout,
    dt: DataType,
    normalized: bool,
    out: &mut Vec<f32>,
) -> Result<(), Error> {
    if count == 0 {
        return Ok(());
    }
    let needed = (count - 1)
        .checked_mul(stride)
        .and_then(|v| v.checked_add(offset))
        .and_then(|v| v.checked_add(layout.size()));
    match needed {
        Some(n) if n <= bytes.len() => {}
        _ => {
            return Err(err(
                acc,
                format!(
                    "{what}: {count} elements of {} bytes (stride {stride}, offset {offset}) do not fit in {} bytes",
                    layout.size(),
                    bytes.len()
                ),
            ))
        }
    }
    out.reserve(count * layout.components());
    for e in 0..count {
        let base = offset + e * stride;
        for c in 0..layout.columns {
            for r in 0..layout.rows {
                let at = base + c * layout.column_stride + r * layout.comp;
                out.push(read_comp(&bytes[at..at + layout.comp], dt, normalized));
            }
        }
    }
    Ok(())
}

/// Reads an accessor as floats (normalised integers converted), flat,
/// `components` per element. `allowed` lists the dimensions the caller
/// accepts; anything else is an error naming the accessor.
pub fn read_f32(
    acc: &gltf::Accessor,
    buffers: &Buffers,
    allowed: &[Dimensions],
    what: &str,
) -> Result<Vec<f32>, Error> {
    let dims = acc.dimensions();
    if !allowed.contains(&dims) {
        return Err(err(
            acc,
            format!("{what} must be one of {allowed:?}, found {dims:?}"),
        ));
    }
    let dt = acc.data_type();
    let normalized = acc.normalized();
    if dt != DataType::F32 && !normalized && what_requires_float(what) {
        return Err(err(
            acc,
            format!("{what} must be float or normalised integers, found {dt:?}"),
        ));
    }
    let layout = Layout::of(dt, dims);
    let count = acc.count();
    if count > MAX_ELEMENTS {
        return Err(err(
            acc,
            format!("declares {count} elements, more than the limit of {MAX_ELEMENTS}"),
        ));
    }
    let mut out = Vec::new();
    match acc.view() {
        Some(view) => {
            let bytes = view_bytes(acc, &view, buffers)?;
            let stride = view.stride().unwrap_or(layout.size());
            if stride < layout.size() {
                return Err(err(
                    acc,
                    format!(
                        "buffer view {} stride {stride} is smaller than the element size {}",
                        view.index(),
                        layout.size()
                    ),
                ));
            }
            read_strided(
                acc,
                what,
                bytes,
                acc.offset(),
                stride,
                count,
                &layout,
                dt,
                normalized,
                &mut out,
            )?;
        }
        None => out.resize(count * layout.components(), 0.0),
    }
    if let Some(sparse) = acc.sparse() {
        apply_sparse(
            acc, buffers, &sparse, &layout, dt, normalized, count, &mut out,
        )?;
    }
    if let Some(i) = out.iter().position(|v| !v.is_finite()) {
        return Err(err(
            acc,
            format!(
                "{what}: element {} has a non-finite value",
                i / layout.components()
            ),
        ));
    }
    Ok(out)
}

/// Integer data (indices, joint slots) is read as f32 above for layout
/// reuse; f32 is exact for integers below 2^24, which covers every valid
/// vertex count we accept ([`MAX_ELEMENTS`]).
fn what_requires_float(what: &str) -> bool {
    !(what.contains("indices") || what.contains("JOINTS"))
}

#[allow(clippy::too_many_arguments)]
fn apply_sparse(
    acc: &gltf::Accessor,
    buffers: &Buffers,
    sparse: &gltf::accessor::sparse::Sparse,
    layout: &Layout,
    dt: DataType,
    normalized: bool,
    count: usize,
    out: &mut [f32],
) -> Result<(), Error> {
    use gltf::accessor::sparse::IndexType;
    let n = sparse.count();
    if n > count {
        return Err(err(
            acc,
            format!("sparse: {n} substitutions for an accessor of {count} elements"),
        ));
    }
    let indices = sparse.indices();
    let (idt, isize) = match indices.index_type() {
        IndexType::U8 => (DataType::U8, 1),
        IndexType::U16 => (DataType::U16, 2),
        IndexType::U32 => (DataType::U32, 4),
    };
    let ilayout = Layout::of(idt, Dimensions::Scalar);
    let mut idx = Vec::new();
    let ibytes = view_bytes(acc, &indices.view(), buffers)?;
    read_strided(
        acc,
        "sparse indices",
        ibytes,
        indices.offset(),
        isize,
        n,
        &ilayout,
        idt,
        false,
        &mut idx,
    )?;
    let values = sparse.values();
    let vbytes = view_bytes(acc, &values.view(), buffers)?;
    let mut vals = Vec::new();
    read_strided(
        acc,
        "sparse values",
        vbytes,
        values.offset(),
        layout.size(),
        n,
        layout,
        dt,
        normalized,
        &mut vals,
    )?;
    let k = layout.components();
    for (s, &i) in idx.iter().enumerate() {
        let i = i as usize;
        if i >= count {
            return Err(err(
                acc,
                format!("sparse index {s} is {i}, outside the accessor's {count} elements"),
            ));
        }
        out[i * k..(i + 1) * k].copy_from_slice(&vals[s * k..(s + 1) * k]);
    }
    Ok(())
}

/// Reads an integer accessor (indices, joint slots) as u32.
pub fn read_u32(
    acc: &gltf::Accessor,
    buffers: &Buffers,
    allowed: &[Dimensions],
    what: &str,
) -> Result<Vec<u32>, Error> {
    match acc.data_type() {
        DataType::U8 | DataType::U16 | DataType::U32 if !acc.normalized() => {}
        dt => {
            return Err(err(
                acc,
                format!(
                    "{what} must be unsigned integers, found {dt:?}{}",
                    if acc.normalized() {
                        " (normalised)"
                    } else {
                        ""
                    }
                ),
            ))
        }
    }
    let v = read_f32(acc, buffers, allowed, what)?;
    Ok(v.into_iter().map(|x| x as u32).collect())
}

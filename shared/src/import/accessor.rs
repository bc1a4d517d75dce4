//! Bounds-checked reading of glTF accessors, straight from the JSON.
//!
//! The `gltf` crate's reader and wrapper types trust that validation caught
//! everything and `unwrap` or slice freely; a hostile file can make them
//! panic. Here every index, offset, stride and count is checked against
//! what is actually present before anything is read or allocated, and each
//! failure names the accessor.

use crate::Error;
use gltf::json::{
    self,
    accessor::{ComponentType, Type},
    validation::Checked,
};

/// Most elements one accessor may hold. Accessors backed by data are
/// bounded by that data anyway; this bounds those that are not (a sparse
/// accessor without a buffer view is zeros, of any declared count).
pub const MAX_ELEMENTS: usize = 1 << 24;

/// The glTF JSON plus the loaded bytes of every buffer (indexed like
/// `json.buffers`).
pub struct Source<'a> {
    pub json: &'a json::Root,
    pub buffers: Vec<std::borrow::Cow<'a, [u8]>>,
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
    fn of(ct: ComponentType, ty: Type) -> Self {
        let (columns, rows) = match ty {
            Type::Scalar => (1, 1),
            Type::Vec2 => (1, 2),
            Type::Vec3 => (1, 3),
            Type::Vec4 => (1, 4),
            Type::Mat2 => (2, 2),
            Type::Mat3 => (3, 3),
            Type::Mat4 => (4, 4),
        };
        let comp = ct.size();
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

/// Reads one component as f32, converting normalised integers as the glTF
/// spec defines (§3.11, "Animations"; §3.7.2.1).
#[inline]
fn read_comp(b: &[u8], ct: ComponentType, normalized: bool) -> f32 {
    let (v, scale) = match ct {
        ComponentType::F32 => return f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        ComponentType::U32 => (
            u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
            u32::MAX as f32,
        ),
        ComponentType::U16 => (u16::from_le_bytes([b[0], b[1]]) as f32, 65535.0),
        ComponentType::I16 => (i16::from_le_bytes([b[0], b[1]]) as f32, 32767.0),
        ComponentType::U8 => (b[0] as f32, 255.0),
        ComponentType::I8 => (b[0] as i8 as f32, 127.0),
    };
    if normalized {
        (v / scale).max(-1.0)
    } else {
        v
    }
}

impl Source<'_> {
    fn err(&self, index: usize, reason: impl Into<String>) -> Error {
        Error::Accessor {
            index,
            name: self.json.accessors.get(index).and_then(|a| a.name.clone()),
            reason: reason.into(),
        }
    }

    /// The bytes a buffer view covers, checked.
    fn view_bytes(&self, acc: usize, view: usize) -> Result<(&[u8], Option<usize>), Error> {
        let v = self
            .json
            .buffer_views
            .get(view)
            .ok_or_else(|| self.err(acc, format!("refers to missing buffer view {view}")))?;
        let buf = v.buffer.value();
        let data = self.buffers.get(buf).ok_or_else(|| {
            self.err(
                acc,
                format!("buffer view {view} refers to missing buffer {buf}"),
            )
        })?;
        let offset = usize_of(v.byte_offset.map_or(0, |o| o.0));
        let len = usize_of(v.byte_length.0);
        match offset.checked_add(len) {
            Some(end) if end <= data.len() => Ok((&data[offset..end], v.byte_stride.map(|s| s.0))),
            _ => Err(self.err(
                acc,
                format!(
                    "buffer view {view} spans bytes {offset}..{} but buffer {buf} has {} bytes",
                    offset.saturating_add(len),
                    data.len()
                ),
            )),
        }
    }

    /// Reads an accessor as floats (normalised integers converted, other
    /// integers as their values), flat, `components` per element. `allowed`
    /// lists the element types the caller accepts.
    pub fn floats(&self, index: usize, allowed: &[Type], what: &str) -> Result<Vec<f32>, Error> {
        let acc = self
            .json
            .accessors
            .get(index)
            .ok_or_else(|| self.err(index, format!("{what}: no such accessor")))?;
        let (Checked::Valid(ct), Checked::Valid(ty)) = (&acc.component_type, &acc.type_) else {
            return Err(self.err(
                index,
                format!("{what}: unknown component type or element type"),
            ));
        };
        let (ct, ty) = (ct.0, *ty);
        if !allowed.contains(&ty) {
            return Err(self.err(
                index,
                format!("{what} must be one of {allowed:?}, found {ty:?}"),
            ));
        }
        let layout = Layout::of(ct, ty);
        let count = usize_of(acc.count.0);
        if count > MAX_ELEMENTS {
            return Err(self.err(
                index,
                format!("{what}: declares {count} elements, more than the limit of {MAX_ELEMENTS}"),
            ));
        }
        let mut out = Vec::new();
        match acc.buffer_view {
            Some(view) => {
                let (bytes, stride) = self.view_bytes(index, view.value())?;
                let stride = stride.unwrap_or(layout.size());
                if stride < layout.size() {
                    return Err(self.err(
                        index,
                        format!(
                            "{what}: buffer view stride {stride} is smaller than the element size {}",
                            layout.size()
                        ),
                    ));
                }
                let offset = usize_of(acc.byte_offset.map_or(0, |o| o.0));
                self.strided(
                    index,
                    what,
                    bytes,
                    offset,
                    stride,
                    count,
                    &layout,
                    ct,
                    acc.normalized,
                    &mut out,
                )?;
            }
            None => out.resize(count * layout.components(), 0.0),
        }
        if let Some(sparse) = &acc.sparse {
            self.sparse(index, sparse, &layout, ct, acc.normalized, count, &mut out)?;
        }
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(self.err(
                index,
                format!(
                    "{what}: element {} has a non-finite value",
                    i / layout.components()
                ),
            ));
        }
        Ok(out)
    }

    /// Reads an unsigned integer accessor (indices, joint slots) as u32.
    /// Values go through f32, exact below 2^24, which covers every vertex
    /// and joint count we accept ([`MAX_ELEMENTS`]); larger values stay
    /// larger and fail the caller's range checks.
    pub fn uints(&self, index: usize, allowed: &[Type], what: &str) -> Result<Vec<u32>, Error> {
        let acc = self
            .json
            .accessors
            .get(index)
            .ok_or_else(|| self.err(index, format!("{what}: no such accessor")))?;
        match &acc.component_type {
            Checked::Valid(ct)
                if matches!(
                    ct.0,
                    ComponentType::U8 | ComponentType::U16 | ComponentType::U32
                ) && !acc.normalized => {}
            other => {
                return Err(self.err(
                    index,
                    format!("{what} must be unsigned integers, found {other:?}"),
                ))
            }
        }
        Ok(self
            .floats(index, allowed, what)?
            .into_iter()
            .map(|x| x as u32)
            .collect())
    }

    #[allow(clippy::too_many_arguments)]
    fn strided(
        &self,
        index: usize,
        what: &str,
        bytes: &[u8],
        offset: usize,
        stride: usize,
        count: usize,
        layout: &Layout,
        ct: ComponentType,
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
        if !matches!(needed, Some(n) if n <= bytes.len()) {
            return Err(self.err(
                index,
                format!(
                    "{what}: {count} elements of {} bytes (stride {stride}, offset {offset}) do not fit in a view of {} bytes",
                    layout.size(),
                    bytes.len()
                ),
            ));
        }
        out.reserve(count * layout.components());
        for e in 0..count {
            let base = offset + e * stride;
            for c in 0..layout.columns {
                for r in 0..layout.rows {
                    let at = base + c * layout.column_stride + r * layout.comp;
                    out.push(read_comp(&bytes[at..at + layout.comp], ct, normalized));
                }
            }
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn sparse(
        &self,
        index: usize,
        sparse: &json::accessor::sparse::Sparse,
        layout: &Layout,
        ct: ComponentType,
        normalized: bool,
        count: usize,
        out: &mut [f32],
    ) -> Result<(), Error> {
        let n = usize_of(sparse.count.0);
        if n > count {
            return Err(self.err(
                index,
                format!("sparse: {n} substitutions for an accessor of {count} elements"),
            ));
        }
        let Checked::Valid(ict) = &sparse.indices.component_type else {
            return Err(self.err(index, "sparse: unknown index component type"));
        };
        let ict = ict.0;
        if !matches!(
            ict,
            ComponentType::U8 | ComponentType::U16 | ComponentType::U32
        ) {
            return Err(self.err(
                index,
                format!("sparse: indices must be unsigned, found {ict:?}"),
            ));
        }
        let ilayout = Layout::of(ict, Type::Scalar);
        let (ibytes, _) = self.view_bytes(index, sparse.indices.buffer_view.value())?;
        let mut idx = Vec::new();
        let ioff = usize_of(sparse.indices.byte_offset.0);
        self.strided(
            index,
            "sparse indices",
            ibytes,
            ioff,
            ict.size(),
            n,
            &ilayout,
            ict,
            false,
            &mut idx,
        )?;
        let (vbytes, _) = self.view_bytes(index, sparse.values.buffer_view.value())?;
        let mut vals = Vec::new();
        let voff = usize_of(sparse.values.byte_offset.0);
        self.strided(
            index,
            "sparse values",
            vbytes,
            voff,
            layout.size(),
            n,
            layout,
            ct,
            normalized,
            &mut vals,
        )?;
        let k = layout.components();
        for (s, &i) in idx.iter().enumerate() {
            let i = i as usize;
            if i >= count {
                return Err(self.err(
                    index,
                    format!("sparse index {s} is {i}, outside the accessor's {count} elements"),
                ));
            }
            out[i * k..(i + 1) * k].copy_from_slice(&vals[s * k..(s + 1) * k]);
        }
        Ok(())
    }
}

/// u64 from the file → usize, saturating (a saturated value then fails
/// every bounds check instead of wrapping into a small one).
pub fn usize_of(v: u64) -> usize {
    usize::try_from(v).unwrap_or(usize::MAX)
}

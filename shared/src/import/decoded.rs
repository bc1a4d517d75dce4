//! Where decompressed glTF data goes: one new buffer appended to the file.
//!
//! Decoders (meshopt views, Draco primitives) write their output here and
//! point the JSON at it, so after decompression the file is plain glTF and
//! everything downstream (validation, the accessor reader) is unchanged.

use super::accessor::usize_of;
use crate::Error;
use gltf::json::{self, validation::USize64, Index};
use std::borrow::Cow;

/// Most bytes all decoders of one file may produce together: generous for
/// a character (a few MB), small enough that a hostile file cannot take
/// the machine's memory.
pub const MAX_DECODED_BYTES: usize = 256 << 20;

/// The buffer being filled: its index once appended, and its bytes.
pub struct Decoded {
    index: usize,
    bytes: Vec<u8>,
    limit: usize,
}

impl Decoded {
    /// A new buffer that will sit after the file's own (and `used` bytes of
    /// the budget already spent by an earlier pass).
    pub fn new(json: &json::Root, used: usize) -> Self {
        Self {
            index: json.buffers.len(),
            bytes: Vec::new(),
            limit: MAX_DECODED_BYTES.saturating_sub(used),
        }
    }

    /// Budget left for the next decode.
    pub fn remaining(&self) -> usize {
        self.limit.saturating_sub(self.bytes.len())
    }

    /// Appends `data` (4-byte aligned, as accessors require) and returns a
    /// buffer view over it.
    pub fn push(&mut self, data: &[u8]) -> Result<json::buffer::View, Error> {
        let offset = self.bytes.len().div_ceil(4) * 4;
        if offset + data.len() > self.limit {
            return Err(Error::GltfFormat(format!(
                "decompressed data would exceed {} MiB",
                MAX_DECODED_BYTES >> 20
            )));
        }
        self.bytes.resize(offset, 0);
        self.bytes.extend_from_slice(data);
        Ok(json::buffer::View {
            buffer: Index::new(self.index as u32),
            byte_length: USize64(data.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: None,
            extensions: None,
            extras: Default::default(),
        })
    }

    /// Appends the buffer to the file (if anything was decoded); returns the
    /// bytes it took from the budget.
    pub fn finish(self, json: &mut json::Root, buffers: &mut Vec<Cow<'_, [u8]>>) -> usize {
        if self.bytes.is_empty() {
            return 0;
        }
        let len = self.bytes.len();
        json.buffers.push(json::Buffer {
            byte_length: USize64(len as u64),
            name: Some("decompressed".into()),
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
        buffers.push(Cow::Owned(self.bytes));
        len
    }
}

/// The bytes of buffer view `view`, bounds-checked.
pub fn view_bytes<'b>(
    json: &json::Root,
    buffers: &'b [Cow<'_, [u8]>],
    view: usize,
) -> Result<&'b [u8], String> {
    let v = json
        .buffer_views
        .get(view)
        .ok_or_else(|| format!("buffer view {view} does not exist"))?;
    slice(
        buffers,
        v.buffer.value(),
        v.byte_offset.map_or(0, |o| o.0),
        v.byte_length.0,
    )
    .map_err(|e| format!("buffer view {view}: {e}"))
}

/// `length` bytes at `offset` of buffer `buffer`, bounds-checked.
pub fn slice<'b>(
    buffers: &'b [Cow<'_, [u8]>],
    buffer: usize,
    offset: u64,
    length: u64,
) -> Result<&'b [u8], String> {
    let data = buffers
        .get(buffer)
        .ok_or_else(|| format!("refers to missing buffer {buffer}"))?;
    let (offset, length) = (usize_of(offset), usize_of(length));
    match offset.checked_add(length) {
        Some(end) if end <= data.len() => Ok(&data[offset..end]),
        _ => Err(format!(
            "bytes {offset}..{} lie outside buffer {buffer} ({} bytes)",
            offset.saturating_add(length),
            data.len()
        )),
    }
}

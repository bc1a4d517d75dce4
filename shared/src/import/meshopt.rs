//! `EXT_meshopt_compression` and `KHR_meshopt_compression`: buffer views
//! whose bytes are meshoptimizer streams (vertex attributes, including
//! animation keys, and indices), decoded by the `meshoptimizer-rs` port.
//!
//! Each compressed view is decoded into the [`Decoded`] buffer and pointed
//! at it; the view's own buffer is then a "fallback" with no data, which
//! [`is_fallback`] lets the buffer loader skip.

use super::decoded::{slice, Decoded};
use crate::Error;
use gltf::json;
use meshoptimizer_rs::{codec, Limits, Workspace};
use serde_json::{Map, Value};
use std::borrow::Cow;

/// The two names of the extension: `KHR_` also allows vertex codec
/// version 1 and the colour filter.
pub const NAMES: [&str; 2] = ["EXT_meshopt_compression", "KHR_meshopt_compression"];

/// What a compressed view's extension object says.
struct Stream {
    khr: bool,
    buffer: usize,
    offset: u64,
    length: u64,
    stride: usize,
    count: usize,
    mode: codec::Mode,
    filter: String,
}

/// A buffer that only stands in for data the meshopt streams decode to
/// (`"fallback": true`): it has no bytes of its own to load.
pub fn is_fallback(buffer: &json::Buffer) -> bool {
    let others = buffer.extensions.as_ref().map(|e| &e.others);
    NAMES.iter().any(|n| {
        others
            .and_then(|o| o.get(*n))
            .and_then(|e| e.get("fallback"))
            .and_then(Value::as_bool)
            .unwrap_or(false)
    })
}

/// Decodes every compressed buffer view of the file into `out` and points
/// the views at their decoded bytes.
pub fn decode_views(
    json: &mut json::Root,
    buffers: &[Cow<'_, [u8]>],
    out: &mut Decoded,
) -> Result<(), Error> {
    for (index, view) in json.buffer_views.iter_mut().enumerate() {
        let verr = |reason: String| Error::BufferView { index, reason };
        let Some(ext) = take_extension(view) else {
            continue;
        };
        let stream = parse(&ext).map_err(verr)?;
        if stream.count.checked_mul(stream.stride) != Some(usize_of(view.byte_length.0)) {
            return Err(verr(format!(
                "declares {} bytes but its meshopt stream decodes to {} elements of {} bytes",
                view.byte_length.0, stream.count, stream.stride
            )));
        }
        let source = slice(buffers, stream.buffer, stream.offset, stream.length)
            .map_err(|e| verr(format!("meshopt stream {e}")))?;
        let bytes = decode(&stream, source, out.remaining())
            .map_err(|e| verr(format!("meshopt stream does not decode: {e}")))?;
        let decoded = out.push(&bytes)?;
        view.buffer = decoded.buffer;
        view.byte_offset = decoded.byte_offset;
        view.byte_length = decoded.byte_length;
    }
    Ok(())
}

fn usize_of(v: u64) -> usize {
    super::accessor::usize_of(v)
}

/// Removes the meshopt extension object from a view, if it has one.
fn take_extension(view: &mut json::buffer::View) -> Option<(bool, Map<String, Value>)> {
    let others = &mut view.extensions.as_mut()?.others;
    NAMES.iter().find_map(|n| match others.remove(*n) {
        Some(Value::Object(o)) => Some((*n == NAMES[1], o)),
        Some(_) => Some((*n == NAMES[1], Map::new())),
        None => None,
    })
}

fn parse((khr, ext): &(bool, Map<String, Value>)) -> Result<Stream, String> {
    let int = |key: &str, default: Option<u64>| -> Result<u64, String> {
        match ext.get(key) {
            Some(v) => v
                .as_u64()
                .ok_or_else(|| format!("meshopt '{key}' is not a non-negative integer")),
            None => default.ok_or_else(|| format!("meshopt extension has no '{key}'")),
        }
    };
    let name = |key: &str, default: &str| match ext.get(key) {
        Some(Value::String(s)) => Ok(s.clone()),
        None => Ok(default.to_owned()),
        Some(_) => Err(format!("meshopt '{key}' is not a string")),
    };
    let mode = name("mode", "")?;
    Ok(Stream {
        khr: *khr,
        buffer: usize_of(int("buffer", None)?),
        offset: int("byteOffset", Some(0))?,
        length: int("byteLength", None)?,
        stride: usize_of(int("byteStride", None)?),
        count: usize_of(int("count", None)?),
        mode: codec::Mode::parse(&mode).map_err(|_| format!("unknown meshopt mode '{mode}'"))?,
        filter: name("filter", "NONE")?,
    })
}

/// One stream decoded, within `budget` bytes. `EXT_` streams go through
/// the crate's checked EXT path; `KHR_` ones through the raw codecs, which
/// also take vertex codec version 1 and the colour filter.
fn decode(s: &Stream, source: &[u8], budget: usize) -> Result<Vec<u8>, String> {
    let mut ws = Workspace::new(Limits {
        max_bytes: budget,
        ..Limits::default()
    });
    if s.mode != codec::Mode::Attributes && s.filter != "NONE" {
        return Err(format!("filter {} on an index stream", s.filter));
    }
    if !s.khr {
        let filter = codec::Filter::parse(&s.filter)
            .map_err(|_| format!("unknown meshopt filter '{}'", s.filter))?;
        let view = codec::BufferView::new(s.mode, filter, s.count, s.stride).map_err(show)?;
        return view.decode(source, &mut ws).map_err(show);
    }
    let mut data = match s.mode {
        codec::Mode::Attributes => codec::decode_vertex_buffer(s.count, s.stride, source, &mut ws),
        codec::Mode::Triangles => codec::decode_index_buffer(s.count, s.stride, source, &mut ws),
        codec::Mode::Indices => codec::decode_index_sequence(s.count, s.stride, source, &mut ws),
    }
    .map_err(show)?;
    let (count, stride) = (s.count, s.stride);
    match s.filter.as_str() {
        "NONE" => Ok(()),
        "OCTAHEDRAL" => codec::decode_filter_oct(&mut data, count, stride, &mut ws),
        "QUATERNION" => codec::decode_filter_quat(&mut data, count, stride, &mut ws),
        "EXPONENTIAL" => codec::decode_filter_exp(&mut data, count, stride, &mut ws),
        "COLOR" => codec::decode_filter_color(&mut data, count, stride, &mut ws),
        other => return Err(format!("unknown meshopt filter '{other}'")),
    }
    .map_err(show)?;
    Ok(data)
}

fn show(e: meshoptimizer_rs::Error) -> String {
    e.to_string()
}

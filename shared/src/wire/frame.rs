//! Frames: a header, one entry per character in the client's interest,
//! and the ids that left it. Writing ([`FrameWriter`], [`encode_entry`])
//! and reading ([`decode`]); docs/PROTOCOL.md has the byte layout.

use super::{
    bits::{leb_len, read_leb, write_leb, BitReader, BitWriter},
    delta::{read_body, write_body},
    layout::Layout,
    quantized::Quantized,
    VERSION,
};
use crate::Error;

/// Most character entries one frame may carry (and a decoder accepts).
/// A client's interest holds far fewer; the cap bounds what a garbled
/// count can make a decoder allocate.
pub const MAX_CHARACTERS: usize = 1024;

/// Most removed ids one frame may carry.
pub const MAX_REMOVED: usize = u16::MAX as usize;

/// Header flag: the frame has a baseline tick.
const FLAG_BASELINE: u8 = 1;

/// The smallest possible entry: a one-byte length, id and model and one
/// byte of body.
const MIN_ENTRY: usize = 4;

/// A frame's header.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Header {
    pub world: u32,
    pub tick: u64,
    /// The server's clock when the tick was simulated, microseconds.
    pub server_time_us: u64,
    /// The tick the delta entries refer to (one the client acknowledged);
    /// `None` when every entry is a keyframe. Always before `tick`.
    pub baseline: Option<u64>,
}

/// One decoded character entry.
#[derive(Clone, Debug, PartialEq)]
pub struct DecodedCharacter {
    pub id: u32,
    pub model: u32,
    /// Coded against the rest state rather than the baseline.
    pub keyframe: bool,
    pub q: Quantized,
}

/// A decoded frame. Reuse one with [`decode_into`] to keep the
/// allocations of its states from frame to frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DecodedFrame {
    pub header: Header,
    pub characters: Vec<DecodedCharacter>,
    /// Ids that left the client's interest or were deleted: drop them.
    pub removed: Vec<u32>,
    /// States of earlier frames kept for reuse.
    spare: Vec<Quantized>,
    /// Scratch for the duplicate-id check.
    ids: Vec<u32>,
}

/// Appends one character's entry (its length, id, model and body) to
/// `out`: coded against `baseline` when given and of the layout's shape,
/// otherwise as a keyframe. The bytes depend only on the arguments, so
/// one entry can be encoded once and copied into the frames of every
/// client that acknowledged the same tick ([`FrameWriter::raw_entry`]).
///
/// # Panics
/// If `q` does not fit `layout` (it was quantised for another model).
pub fn encode_entry(
    out: &mut Vec<u8>,
    id: u32,
    model: u32,
    q: &Quantized,
    layout: &Layout,
    baseline: Option<&Quantized>,
) {
    assert!(
        q.fits(layout),
        "character {id}: state does not fit the layout of model {model}"
    );
    let start = out.len();
    write_leb(out, id);
    write_leb(out, model);
    let (keyframe, base) = match baseline {
        Some(b) if b.fits(layout) => (false, b),
        _ => (true, layout.rest_state()),
    };
    let mut w = BitWriter::new(out);
    w.bit(keyframe);
    write_body(&mut w, q, base);
    w.finish();
    // The length goes in front of what was just written.
    let len = (out.len() - start) as u32;
    let prefix = leb_len(len);
    write_leb(out, len);
    out[start..].rotate_right(prefix);
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum WriterState {
    Idle,
    Open,
    Finished,
}

/// Builds frames in one reusable buffer: `begin`, any number of
/// `character` / `raw_entry` / `removed`, `finish`.
#[derive(Debug)]
pub struct FrameWriter {
    buf: Vec<u8>,
    removed: Vec<u32>,
    /// Where the character count goes.
    count_at: usize,
    count: usize,
    state: WriterState,
}

impl Default for FrameWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameWriter {
    pub fn new() -> Self {
        Self {
            buf: Vec::new(),
            removed: Vec::new(),
            count_at: 0,
            count: 0,
            state: WriterState::Idle,
        }
    }

    /// Starts a frame (dropping any frame in progress). The baseline tick,
    /// if any, must be before the tick: a decoder refuses the frame
    /// otherwise.
    pub fn begin(&mut self, h: &Header) {
        debug_assert!(
            h.baseline.is_none_or(|b| b < h.tick),
            "baseline not before tick"
        );
        self.buf.clear();
        self.removed.clear();
        self.buf.push(VERSION);
        self.buf.push(if h.baseline.is_some() {
            FLAG_BASELINE
        } else {
            0
        });
        self.buf.extend_from_slice(&h.world.to_le_bytes());
        self.buf.extend_from_slice(&h.tick.to_le_bytes());
        self.buf.extend_from_slice(&h.server_time_us.to_le_bytes());
        if let Some(b) = h.baseline {
            self.buf.extend_from_slice(&b.to_le_bytes());
        }
        self.count_at = self.buf.len();
        self.buf.extend_from_slice(&[0, 0]);
        self.count = 0;
        self.state = WriterState::Open;
    }

    fn open_slot(&self) -> Result<(), Error> {
        if self.state != WriterState::Open {
            return Err(Error::invalid("wire frame: begin() before adding to it"));
        }
        if self.count >= MAX_CHARACTERS {
            return Err(Error::invalid(format!(
                "wire frame full: at most {MAX_CHARACTERS} characters"
            )));
        }
        Ok(())
    }

    /// Adds a character's entry (see [`encode_entry`]). The baseline must
    /// be this character's state at the header's baseline tick as the
    /// client decoded it; without one (or without a baseline tick in the
    /// header) the entry is a keyframe. Err when the frame is not begun or
    /// is full.
    pub fn character(
        &mut self,
        id: u32,
        model: u32,
        q: &Quantized,
        layout: &Layout,
        baseline: Option<&Quantized>,
    ) -> Result<(), Error> {
        self.open_slot()?;
        let has_baseline = self.buf[1] & FLAG_BASELINE != 0;
        encode_entry(
            &mut self.buf,
            id,
            model,
            q,
            layout,
            baseline.filter(|_| has_baseline),
        );
        self.count += 1;
        Ok(())
    }

    /// Adds an entry encoded by [`encode_entry`]. Err when `entry` is not
    /// exactly one entry, or the frame is not begun or is full. A delta
    /// entry belongs only in a frame whose baseline tick is the one it was
    /// coded against.
    pub fn raw_entry(&mut self, entry: &[u8]) -> Result<(), Error> {
        self.open_slot()?;
        let mut pos = 0;
        let len = read_leb(entry, &mut pos, 0, "raw entry")? as usize;
        if pos + len != entry.len() || len < MIN_ENTRY - 1 {
            return Err(Error::invalid(format!(
                "raw entry of {} bytes says it has {len} after its length",
                entry.len()
            )));
        }
        read_leb(entry, &mut pos, 0, "raw entry id")?;
        read_leb(entry, &mut pos, 0, "raw entry model")?;
        let keyframe = entry.get(pos).is_some_and(|b| b & 1 == 1);
        if !keyframe && self.buf[1] & FLAG_BASELINE == 0 {
            return Err(Error::invalid(
                "a delta entry in a frame without a baseline tick",
            ));
        }
        self.buf.extend_from_slice(entry);
        self.count += 1;
        Ok(())
    }

    /// Lists `id` as removed (left the interest, or deleted).
    pub fn removed(&mut self, id: u32) -> Result<(), Error> {
        if self.state != WriterState::Open {
            return Err(Error::invalid("wire frame: begin() before adding to it"));
        }
        if self.removed.len() >= MAX_REMOVED {
            return Err(Error::invalid(format!(
                "wire frame full: at most {MAX_REMOVED} removed ids"
            )));
        }
        self.removed.push(id);
        Ok(())
    }

    /// Completes the frame and returns its bytes (valid until the next
    /// `begin`; calling `finish` again returns the same bytes). An empty
    /// slice if no frame was begun.
    pub fn finish(&mut self) -> &[u8] {
        if self.state == WriterState::Open {
            let n = (self.count as u16).to_le_bytes();
            self.buf[self.count_at..self.count_at + 2].copy_from_slice(&n);
            self.buf
                .extend_from_slice(&(self.removed.len() as u16).to_le_bytes());
            for &id in &self.removed {
                write_leb(&mut self.buf, id);
            }
            self.state = WriterState::Finished;
        }
        if self.state == WriterState::Idle {
            return &[];
        }
        &self.buf
    }
}

fn err(at: usize, reason: impl Into<String>) -> Error {
    Error::Wire {
        at,
        reason: reason.into(),
    }
}

/// A byte cursor over the frame for the fixed-size fields.
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn take<const N: usize>(&mut self, what: &str) -> Result<[u8; N], Error> {
        let end = self.pos.checked_add(N).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(err(
                self.pos,
                format!("truncated: {what} needs {N} bytes, {} left", self.left()),
            ));
        };
        let mut a = [0u8; N];
        a.copy_from_slice(&self.bytes[self.pos..end]);
        self.pos = end;
        Ok(a)
    }
    fn u16(&mut self, what: &str) -> Result<u16, Error> {
        Ok(u16::from_le_bytes(self.take(what)?))
    }
    fn u32(&mut self, what: &str) -> Result<u32, Error> {
        Ok(u32::from_le_bytes(self.take(what)?))
    }
    fn u64(&mut self, what: &str) -> Result<u64, Error> {
        Ok(u64::from_le_bytes(self.take(what)?))
    }
    fn leb(&mut self, what: &str) -> Result<u32, Error> {
        read_leb(self.bytes, &mut self.pos, 0, what)
    }
    fn left(&self) -> usize {
        self.bytes.len() - self.pos
    }
    /// A `u16` count of items of at least `min_bytes` each, refused
    /// beyond `cap` or beyond what the bytes left could hold, so that a
    /// garbled count never sizes an allocation.
    fn count(&mut self, what: &str, min_bytes: usize, cap: usize) -> Result<usize, Error> {
        let at = self.pos;
        let n = self.u16(what)? as usize;
        if n > cap {
            return Err(err(at, format!("{n} {what}, at most {cap} allowed")));
        }
        if n * min_bytes > self.left() {
            return Err(err(
                at,
                format!("{n} {what} cannot fit in the {} bytes left", self.left()),
            ));
        }
        Ok(n)
    }
}

fn read_header(c: &mut Cursor) -> Result<Header, Error> {
    let [version] = c.take::<1>("version")?;
    if version != VERSION {
        return Err(err(
            0,
            format!("wire version {version}, this decoder reads version {VERSION}"),
        ));
    }
    let [flags] = c.take::<1>("flags")?;
    if flags & !FLAG_BASELINE != 0 {
        return Err(err(1, format!("unknown header flags {flags:#04x}")));
    }
    let world = c.u32("world")?;
    let tick = c.u64("tick")?;
    let server_time_us = c.u64("server time")?;
    let baseline = if flags & FLAG_BASELINE != 0 {
        let at = c.pos;
        let b = c.u64("baseline tick")?;
        if b >= tick {
            return Err(err(
                at,
                format!("baseline tick {b} is not before tick {tick}"),
            ));
        }
        Some(b)
    } else {
        None
    };
    Ok(Header {
        world,
        tick,
        server_time_us,
        baseline,
    })
}

/// Reads only the header (e.g. to pick the baseline before decoding).
pub fn decode_header(bytes: &[u8]) -> Result<Header, Error> {
    read_header(&mut Cursor { bytes, pos: 0 })
}

/// Decodes a frame. `layout_of(model)` gives the layout of a model id;
/// `baseline_of(tick, id)` the state of character `id` the client decoded
/// at `tick` (the header's baseline: see [`super::Baselines`]). Any
/// malformed input — truncated, garbled, a count beyond what the bytes
/// can hold, another version, an unknown model, a missing baseline,
/// duplicate ids, trailing bytes — is an [`Error::Wire`] with the byte
/// offset, never a panic; allocation stays within a small multiple of
/// the input's size (times the layouts' sizes).
pub fn decode<'l, 'b>(
    bytes: &[u8],
    layout_of: &dyn Fn(u32) -> Option<&'l Layout>,
    baseline_of: &dyn Fn(u64, u32) -> Option<&'b Quantized>,
) -> Result<DecodedFrame, Error> {
    let mut out = DecodedFrame::default();
    decode_into(bytes, layout_of, baseline_of, &mut out)?;
    Ok(out)
}

/// [`decode`] into `out`, reusing its buffers. On error `out` holds
/// whatever was decoded before it (its header may be stale): do not use it.
pub fn decode_into<'l, 'b>(
    bytes: &[u8],
    layout_of: &dyn Fn(u32) -> Option<&'l Layout>,
    baseline_of: &dyn Fn(u64, u32) -> Option<&'b Quantized>,
    out: &mut DecodedFrame,
) -> Result<(), Error> {
    for c in out.characters.drain(..) {
        out.spare.push(c.q);
    }
    out.removed.clear();
    let mut c = Cursor { bytes, pos: 0 };
    let header = read_header(&mut c)?;
    out.header = header;
    let count_at = c.pos;
    let count = c.count("characters", MIN_ENTRY, MAX_CHARACTERS)?;
    out.characters.reserve(count);
    for index in 0..count {
        let entry_at = c.pos;
        let len = c.leb("entry length")? as usize;
        if len > c.left() {
            return Err(err(
                entry_at,
                format!("entry {index} is {len} bytes, only {} left", c.left()),
            ));
        }
        let body = &bytes[c.pos..c.pos + len];
        let body_at = c.pos;
        c.pos += len;
        let mut e = Cursor {
            bytes: body,
            pos: 0,
        };
        let at = |pos: usize| body_at + pos;
        let id = e.leb("character id").map_err(|x| shift(x, body_at))?;
        let model = e.leb("model id").map_err(|x| shift(x, body_at))?;
        let what = EntryName { index, id, model };
        let layout =
            layout_of(model).ok_or_else(|| err(at(0), format!("{what}: unknown model")))?;
        let mut r = BitReader::new(&body[e.pos..], at(e.pos), &what);
        let keyframe = r.bit()?;
        let base = if keyframe {
            layout.rest_state()
        } else {
            let Some(tick) = header.baseline else {
                return Err(r.error("delta entry in a frame without a baseline tick"));
            };
            let b = baseline_of(tick, id)
                .ok_or_else(|| r.error(format!("no baseline state at tick {tick}")))?;
            if !b.fits(layout) {
                return Err(r.error(format!(
                    "the baseline at tick {tick} is of another model's shape"
                )));
            }
            b
        };
        let mut q = out.spare.pop().unwrap_or_else(|| Quantized::rest(layout));
        read_body(&mut r, base, &mut q)?;
        r.finish()?;
        out.characters.push(DecodedCharacter {
            id,
            model,
            keyframe,
            q,
        });
    }
    let removed = c.count("removed ids", 1, MAX_REMOVED)?;
    out.removed.reserve(removed);
    for _ in 0..removed {
        out.removed.push(c.leb("removed id")?);
    }
    if c.left() > 0 {
        return Err(err(
            c.pos,
            format!("{} bytes after the frame's end", c.left()),
        ));
    }
    out.ids.clear();
    out.ids.extend(out.characters.iter().map(|c| c.id));
    out.ids.extend_from_slice(&out.removed);
    out.ids.sort_unstable();
    if let Some(w) = out.ids.windows(2).find(|w| w[0] == w[1]) {
        return Err(err(
            count_at,
            format!(
                "character {} is listed twice (entries and removed ids)",
                w[0]
            ),
        ));
    }
    Ok(())
}

/// Names an entry in error messages.
struct EntryName {
    index: usize,
    id: u32,
    model: u32,
}

impl std::fmt::Display for EntryName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "entry {} (character {}, model {})",
            self.index, self.id, self.model
        )
    }
}

/// An error from a sub-slice, with its offset made frame-relative.
fn shift(e: Error, by: usize) -> Error {
    match e {
        Error::Wire { at, reason } => Error::Wire {
            at: at + by,
            reason,
        },
        other => other,
    }
}

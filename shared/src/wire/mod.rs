//! The stream format: how the server sends character poses to its
//! clients, one binary frame per tick over a WebSocket, and the JSON
//! control messages beside them. The viewer (wasm) decodes with this same
//! code. `docs/PROTOCOL.md` specifies the bytes; this is the code.
//!
//! Per model both ends build a [`Layout`] from the same `Locomotion` and
//! compare its [`LayoutInfo`] (the server sends its own in the welcome
//! message). Per character and tick:
//!
//! ```text
//! server: Character ─capture─▶ CharacterFrame ─from_frame─▶ Quantized ─┐
//!            FrameWriter::character(id, model, &q, layout, baseline) ◀┘ ─▶ bytes
//! client: bytes ─decode(layout_of, baseline_of)─▶ DecodedFrame { Quantized… }
//!            ─Baselines::record─▶ ring · ─to_frame─▶ CharacterFrame ─write_pose─▶ Pose
//! ```
//!
//! [`Quantized`] is the integer state, and decoding reproduces the
//! encoder's `Quantized` exactly, so both ends hold the same baselines:
//! an entry is either a keyframe (coded against the layout's rest state)
//! or a delta against the state the client decoded at the header's
//! baseline tick, which the client acknowledged (`ack`). Rotations are
//! smallest-three at 10 bits (≤ 0.28°), the root's at 16; positions are
//! integers in a power-of-two `unit` of about 1/4096 leg length; nothing
//! on the wire is a float, so no NaN can arrive.
//!
//! The client's side, per frame:
//!
//! ```no_run
//! # use footfall::wire::*;
//! # fn f(bytes: &[u8], layout: &Layout, baselines: &mut Baselines,
//! #      pose: &mut footfall::Pose) -> Result<(), footfall::Error> {
//! let frame = decode(bytes, &|_model| Some(layout), &|tick, id| baselines.get(tick, id))?;
//! baselines.record(&frame);
//! let ack = ClientMessage::Ack { tick: frame.header.tick }.to_json(); // send it
//! for c in &frame.characters {
//!     let state = c.q.to_frame(layout);
//!     state.write_pose(pose); // and place it at state.root_position…
//! }
//! # Ok(()) }
//! ```
//!
//! Where this departs from the first sketch of the API: `Layout::new`
//! returns a `Result` (a degenerate leg length or more than 65535 joints,
//! legs or motions cannot be laid out) and its counts are `u16`;
//! `CharacterFrame::capture` takes only the `Character`;
//! `decode`'s baseline lookup takes the tick as well as the id
//! (`baseline_of(tick, id)`), so it can be `Baselines::get` directly;
//! `FrameWriter::character`, `raw_entry` and `removed` return a `Result`
//! (a frame not begun, or full at [`MAX_CHARACTERS`]).

mod baselines;
mod bits;
mod character;
mod delta;
mod frame;
mod layout;
mod messages;
mod normal;
mod quantized;
mod quat;
#[cfg(test)]
mod test_support;
#[cfg(test)]
mod tests;

pub use baselines::Baselines;
pub use character::{CharacterFrame, FootprintState, LegState};
pub use frame::{
    decode, decode_header, decode_into, encode_entry, DecodedCharacter, DecodedFrame, FrameWriter,
    Header, MAX_CHARACTERS, MAX_REMOVED,
};
pub use layout::{Layout, LayoutInfo, UNITS_PER_LEG};
pub use messages::{
    ClientMessage, ModelInfo, ServerMessage, MAX_CLIENT_MESSAGE, MAX_SERVER_MESSAGE,
};
pub use normal::NORMAL_BITS;
pub use quantized::{Quantized, WEIGHT_MAX};
pub use quat::{rotation_error, JOINT_BITS, ROOT_BITS};

/// The frame format's version, the first byte of every frame. A decoder
/// refuses any other.
pub const VERSION: u8 = 1;

//! BVH (Biovision Hierarchy) motion capture into a [`Model`]: our own
//! single-pass parser, no regex, no allocation sized by what the file
//! claims.
//!
//! # What is read
//!
//! ```text
//! HIERARCHY
//! ROOT Hips
//! {
//!     OFFSET 0 90 0
//!     CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
//!     JOINT LeftUpLeg
//!     {
//!         OFFSET 10 0 0
//!         CHANNELS 3 Zrotation Xrotation Yrotation
//!         End Site
//!         {
//!             OFFSET 0 -40 0
//!         }
//!     }
//! }
//! MOTION
//! Frames: 2
//! Frame Time: 0.0333333
//! 0 90 0 0 0 0 0 0 0
//! 1 90 0 5 0 0 10 0 0
//! ```
//!
//! - The hierarchy is tokenised by whitespace (spaces, tabs, LF, CRLF or a
//!   lone CR; a leading UTF-8 byte order mark is skipped). Keywords and
//!   channel names are case-insensitive. Several `ROOT`s are allowed.
//! - A joint's body is `OFFSET x y z`, then an optional `CHANNELS n name…`
//!   (any subset of the six channels, in any order, each at most once),
//!   then its children (`JOINT`, `End Site`) and `}`.
//! - A joint's name is the rest of its `ROOT`/`JOINT` line (up to a `{` on
//!   that line), so names with spaces survive; it must be UTF-8.
//! - `MOTION` is followed by `Frames: N` and `Frame Time: t` (the spacing
//!   around the colon is free: `Frame Time:0.03`, `Frames : 10`…), then
//!   exactly `N` lines with one value per declared channel, in hierarchy
//!   order. Blank lines are skipped anywhere.
//!
//! # Conventions
//!
//! - **Joints** keep file order, so parents precede children. An
//!   `End Site` becomes a leaf joint named `<parent name>_End` (a handy
//!   toe-tip or head-top marker).
//! - **Rest pose**: translation = `OFFSET × scale`, identity rotation, unit
//!   scale.
//! - **One clip** named [`BvhOptions::clip_name`], LINEAR interpolation,
//!   key `k` at `k × frame_time`, so the duration is
//!   `(N - 1) × frame_time`. Frames are numbered from 0 in messages, like
//!   the keys.
//! - **Rotation channels** give one rotation track per joint that has any:
//!   the product of the per-axis rotations in the order the channels are
//!   listed, angles in degrees. `Zrotation Xrotation Yrotation` means
//!   `Rz * Rx * Ry` (so, on column vectors, Y is applied first): the
//!   standard BVH reading.
//! - **Position channels** give one translation track per joint that has
//!   any: each listed component *replaces* the matching `OFFSET` component
//!   (absolute local translation, the usual convention for the root),
//!   times `scale`; unlisted components come from the `OFFSET`.
//!
//! # Errors
//!
//! Every problem in the file is an [`Error::Bvh`] with the 1-based line
//! and a reason naming it (a bad [`BvhOptions::scale`] is an
//! [`Error::Invalid`]). The parser never panics, whatever the bytes, and
//! never sizes an allocation by a count the file declares: `Frames:` is
//! checked against the lines actually present, and memory is reserved for
//! at most as many frames as the remaining bytes could hold.

use crate::{
    skeleton::{JointIndex, MAX_JOINTS},
    Clip, Error, Interpolation, Joint, Model, Property, Skeleton, Track, Transform,
};
use glam::{Quat, Vec3};

/// How to read a BVH file.
#[derive(Clone, Debug)]
pub struct BvhOptions {
    /// Multiplies every `OFFSET` and position channel. BVH is often in
    /// centimetres: use `0.01` to get metres. Must be finite and positive.
    pub scale: f32,
    /// Name of the one clip the motion becomes.
    pub clip_name: String,
}

impl Default for BvhOptions {
    fn default() -> Self {
        Self {
            scale: 1.0,
            clip_name: "motion".to_string(),
        }
    }
}

/// Parses a BVH file: its hierarchy becomes the skeleton and its motion one
/// clip (see the [module docs](self) for the conventions). The model has
/// no skins, meshes, materials or images.
pub fn import(text: &[u8], options: &BvhOptions) -> Result<Model, Error> {
    if !(options.scale.is_finite() && options.scale > 0.0) {
        return Err(Error::invalid(format!(
            "BVH scale must be a finite positive number, got {}",
            options.scale
        )));
    }
    let mut parser = Parser::new(text, options.scale);
    let motion_line = parser.hierarchy()?;
    let skeleton = Skeleton::new(std::mem::take(&mut parser.joints))
        .map_err(|e| bvh_err(motion_line, e.to_string()))?;
    let (tracks, frames_line) = parser.motion(motion_line)?;
    let clip = Clip::new(options.clip_name.clone(), tracks, &skeleton)
        .map_err(|e| bvh_err(frames_line, e.to_string()))?;
    Ok(Model {
        skeleton,
        clips: vec![clip],
        skins: Vec::new(),
        meshes: Vec::new(),
        materials: Vec::new(),
        images: Vec::new(),
        warnings: Vec::new(),
    })
}

fn bvh_err(line: usize, reason: impl Into<String>) -> Error {
    Error::Bvh {
        line,
        reason: reason.into(),
    }
}

/// A token for an error message: lossy UTF-8, cut to a readable length.
fn show(token: &[u8]) -> String {
    const MAX: usize = 40;
    let mut s = String::from_utf8_lossy(&token[..token.len().min(MAX)]).into_owned();
    if token.len() > MAX {
        s.push('…');
    }
    s
}

fn is(token: &[u8], keyword: &str) -> bool {
    token.eq_ignore_ascii_case(keyword.as_bytes())
}

/// Whitespace inside a line (line breaks are handled separately).
fn is_blank(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | 0x0b | 0x0c)
}

fn is_space(b: u8) -> bool {
    is_blank(b) || b == b'\n' || b == b'\r'
}

/// The whitespace-separated words of one line.
fn words(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|&b| is_blank(b)).filter(|w| !w.is_empty())
}

fn parse_f32(token: &[u8]) -> Option<f32> {
    short_decimal(token).or_else(|| std::str::from_utf8(token).ok()?.parse().ok())
}

/// Clinger's fast path for the usual mocap number (`-12.3456`): when the
/// digits, read as an integer `m`, are below 2^24 and there are at most 10
/// after the point, `m` and `10^k` are exact `f32`s and one IEEE division
/// rounds `m / 10^k` correctly, which is what `str::parse` gives. Anything
/// else (exponents, long mantissas, `inf`…) returns `None` and goes to
/// `str::parse`. Parsing frames is most of an import's time; this makes it
/// several times faster.
fn short_decimal(token: &[u8]) -> Option<f32> {
    const POW10: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];
    let (negative, digits) = match token.split_first()? {
        (b'-', rest) => (true, rest),
        (b'+', rest) => (false, rest),
        _ => (false, token),
    };
    let mut m: u32 = 0;
    let mut fraction: Option<usize> = None;
    let mut any = false;
    for &b in digits {
        match b {
            b'0'..=b'9' => {
                m = m * 10 + u32::from(b - b'0');
                if m >= 1 << 24 {
                    return None;
                }
                any = true;
                if let Some(f) = &mut fraction {
                    *f += 1;
                }
            }
            b'.' if fraction.is_none() => fraction = Some(0),
            _ => return None,
        }
    }
    if !any {
        return None;
    }
    let v = m as f32 / *POW10.get(fraction.unwrap_or(0))?;
    Some(if negative { -v } else { v })
}

fn parse_count<T: std::str::FromStr>(token: &[u8]) -> Option<T> {
    // Digits only: `FromStr` for integers would also take a leading '+'.
    if token.is_empty() || !token.iter().all(u8::is_ascii_digit) {
        return None;
    }
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// Words that structure the hierarchy: seen where a channel name was
/// expected, they mean the CHANNELS count is larger than the list.
fn is_keyword(token: &[u8]) -> bool {
    token == b"{"
        || token == b"}"
        || [
            "HIERARCHY",
            "ROOT",
            "JOINT",
            "End",
            "OFFSET",
            "CHANNELS",
            "MOTION",
        ]
        .iter()
        .any(|k| is(token, k))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Channel {
    XPosition,
    YPosition,
    ZPosition,
    XRotation,
    YRotation,
    ZRotation,
}

impl Channel {
    fn parse(token: &[u8]) -> Option<Self> {
        const ALL: [(&str, Channel); 6] = [
            ("Xposition", Channel::XPosition),
            ("Yposition", Channel::YPosition),
            ("Zposition", Channel::ZPosition),
            ("Xrotation", Channel::XRotation),
            ("Yrotation", Channel::YRotation),
            ("Zrotation", Channel::ZRotation),
        ];
        ALL.iter().find(|(n, _)| is(token, n)).map(|&(_, c)| c)
    }

    fn is_position(self) -> bool {
        matches!(
            self,
            Channel::XPosition | Channel::YPosition | Channel::ZPosition
        )
    }
}

#[derive(Clone, Copy)]
struct Tok<'a> {
    text: &'a [u8],
    line: usize,
}

/// Whitespace tokeniser that counts lines (LF, CRLF or a lone CR).
#[derive(Clone, Copy)]
struct Lexer<'a> {
    src: &'a [u8],
    pos: usize,
    /// Line of the byte at `pos`.
    line: usize,
    /// Line of the last token returned: where "unexpected end" points.
    last_line: usize,
}

impl<'a> Lexer<'a> {
    fn new(src: &'a [u8]) -> Self {
        let src = src.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(src);
        Self {
            src,
            pos: 0,
            line: 1,
            last_line: 1,
        }
    }

    fn skip_space(&mut self) {
        while let Some(&b) = self.src.get(self.pos) {
            match b {
                b'\n' => self.line += 1,
                b'\r' if self.src.get(self.pos + 1) != Some(&b'\n') => self.line += 1,
                _ if is_space(b) => {}
                _ => break,
            }
            self.pos += 1;
        }
    }

    fn next(&mut self) -> Option<Tok<'a>> {
        self.skip_space();
        let start = self.pos;
        while self.src.get(self.pos).is_some_and(|&b| !is_space(b)) {
            self.pos += 1;
        }
        if start == self.pos {
            return None;
        }
        self.last_line = self.line;
        Some(Tok {
            text: &self.src[start..self.pos],
            line: self.line,
        })
    }

    fn peek(&self) -> Option<Tok<'a>> {
        let mut ahead = *self;
        ahead.next()
    }

    /// The rest of the current line (without its terminator) and its line
    /// number; moves to the start of the next line. `None` at the end.
    fn rest_of_line(&mut self) -> Option<(&'a [u8], usize)> {
        let rest = self.src.get(self.pos..).filter(|r| !r.is_empty())?;
        let (len, terminator) = match rest.iter().position(|&b| b == b'\n' || b == b'\r') {
            Some(i) if rest[i] == b'\r' && rest.get(i + 1) == Some(&b'\n') => (i, 2),
            Some(i) => (i, 1),
            None => (rest.len(), 0),
        };
        let line = self.line;
        self.pos += len + terminator;
        if terminator > 0 {
            self.line += 1;
        }
        Some((&rest[..len], line))
    }
}

/// A joint with channels: where its values sit in a frame line and the
/// keys collected so far.
struct Animated {
    joint: JointIndex,
    /// Index of its first value in a frame.
    first: usize,
    channels: Vec<Channel>,
    /// `OFFSET × scale`: translation components no channel replaces.
    base: Vec3,
    has_translation: bool,
    has_rotation: bool,
    translations: Vec<f32>,
    rotations: Vec<f32>,
}

impl Animated {
    /// Appends one frame's keys from this joint's values (as many as it has
    /// channels). Fails when a position × scale overflows.
    fn push_frame(&mut self, values: &[f32], scale: f32) -> Result<(), String> {
        let mut t = self.base;
        let mut q = Quat::IDENTITY;
        for (&channel, &v) in self.channels.iter().zip(values) {
            match channel {
                Channel::XPosition => t.x = v * scale,
                Channel::YPosition => t.y = v * scale,
                Channel::ZPosition => t.z = v * scale,
                Channel::XRotation => q *= Quat::from_rotation_x(v.to_radians()),
                Channel::YRotation => q *= Quat::from_rotation_y(v.to_radians()),
                Channel::ZRotation => q *= Quat::from_rotation_z(v.to_radians()),
            }
        }
        if self.has_translation {
            if !t.is_finite() {
                return Err("non-finite value: a position channel × scale overflows".into());
            }
            self.translations.extend_from_slice(&t.to_array());
        }
        if self.has_rotation {
            self.rotations.extend_from_slice(&q.to_array());
        }
        Ok(())
    }
}

struct Parser<'a> {
    lx: Lexer<'a>,
    scale: f32,
    joints: Vec<Joint>,
    animated: Vec<Animated>,
    /// Values per frame line.
    channel_count: usize,
}

impl<'a> Parser<'a> {
    fn new(src: &'a [u8], scale: f32) -> Self {
        Self {
            lx: Lexer::new(src),
            scale,
            joints: Vec::new(),
            animated: Vec::new(),
            channel_count: 0,
        }
    }

    fn end_of_file(&self, expected: &str) -> Error {
        bvh_err(
            self.lx.last_line,
            format!("unexpected end of file: expected {expected}"),
        )
    }

    fn expect(&mut self, word: &str, shown: &str) -> Result<Tok<'a>, Error> {
        match self.lx.next() {
            Some(t) if is(t.text, word) => Ok(t),
            Some(t) => Err(bvh_err(
                t.line,
                format!("expected {shown}, found '{}'", show(t.text)),
            )),
            None => Err(self.end_of_file(shown)),
        }
    }

    fn number(&mut self, what: &str) -> Result<f32, Error> {
        let t = self
            .lx
            .next()
            .ok_or_else(|| self.end_of_file(&format!("a number after {what}")))?;
        let v = parse_f32(t.text).ok_or_else(|| {
            bvh_err(
                t.line,
                format!("expected a number after {what}, found '{}'", show(t.text)),
            )
        })?;
        if !v.is_finite() {
            return Err(bvh_err(
                t.line,
                format!("non-finite value '{}' in {what}", show(t.text)),
            ));
        }
        Ok(v)
    }

    fn joint_name(&self, j: JointIndex) -> &str {
        &self.joints[j as usize].name
    }

    /// Everything up to the end of the HIERARCHY: joints and channel
    /// layout. Returns the line of `MOTION`.
    fn hierarchy(&mut self) -> Result<usize, Error> {
        let first = self.lx.next().ok_or_else(|| bvh_err(1, "empty file"))?;
        if !is(first.text, "HIERARCHY") {
            return Err(bvh_err(
                first.line,
                format!("expected HIERARCHY, found '{}'", show(first.text)),
            ));
        }
        // Joints whose '{' is open, innermost last.
        let mut open: Vec<JointIndex> = Vec::new();
        loop {
            let Some(tok) = self.lx.next() else {
                let line = self.lx.last_line;
                return Err(match open.last() {
                    Some(&j) => bvh_err(
                        line,
                        format!(
                            "unexpected end of file: joint '{}' is not closed ({} unbalanced '{{')",
                            self.joint_name(j),
                            open.len()
                        ),
                    ),
                    None if self.joints.is_empty() => bvh_err(line, "no ROOT joint"),
                    None => bvh_err(line, "missing MOTION section"),
                });
            };
            let t = tok.text;
            if is(t, "ROOT") || is(t, "JOINT") {
                let root = is(t, "ROOT");
                match (root, open.last()) {
                    (true, Some(&j)) => {
                        return Err(bvh_err(
                            tok.line,
                            format!(
                                "ROOT inside joint '{}' (unbalanced braces: missing '}}'?)",
                                self.joint_name(j)
                            ),
                        ))
                    }
                    (false, None) => {
                        return Err(bvh_err(
                            tok.line,
                            "JOINT outside any ROOT (unbalanced braces: extra '}'?)",
                        ))
                    }
                    _ => {}
                }
                let name = self.name(tok)?;
                let (offset, offset_line) = self.offset()?;
                let index =
                    self.add_joint(name, open.last().copied(), offset, tok.line, offset_line)?;
                self.channels(index)?;
                open.push(index);
            } else if is(t, "End") {
                let Some(&parent) = open.last() else {
                    return Err(bvh_err(tok.line, "End Site outside any joint"));
                };
                self.expect("Site", "'Site' after 'End'")?;
                self.expect("{", "'{'")?;
                let (offset, offset_line) = self.offset()?;
                self.expect("}", "'}' closing the End Site")?;
                let name = format!("{}_End", self.joint_name(parent));
                self.add_joint(name, Some(parent), offset, tok.line, offset_line)?;
            } else if t == b"}" {
                if open.pop().is_none() {
                    return Err(bvh_err(tok.line, "unbalanced '}': no joint is open"));
                }
            } else if is(t, "MOTION") {
                if let Some(&j) = open.last() {
                    return Err(bvh_err(
                        tok.line,
                        format!(
                            "MOTION while joint '{}' is not closed ({} unbalanced '{{')",
                            self.joint_name(j),
                            open.len()
                        ),
                    ));
                }
                if self.joints.is_empty() {
                    return Err(bvh_err(tok.line, "no ROOT joint before MOTION"));
                }
                return Ok(tok.line);
            } else if Channel::parse(t).is_some() {
                return Err(bvh_err(
                    tok.line,
                    format!(
                        "channel name '{}' outside a CHANNELS list (CHANNELS count too small?)",
                        show(t)
                    ),
                ));
            } else if open.is_empty() {
                return Err(bvh_err(
                    tok.line,
                    format!("expected ROOT or MOTION, found '{}'", show(t)),
                ));
            } else {
                return Err(bvh_err(
                    tok.line,
                    format!("expected JOINT, End Site or '}}', found '{}'", show(t)),
                ));
            }
        }
    }

    /// The name after `ROOT`/`JOINT`: the rest of that line up to a `{`,
    /// which is then taken as the joint's opening brace. Without one, the
    /// next token must be `{`.
    fn name(&mut self, keyword: Tok<'a>) -> Result<String, Error> {
        let mut parts: Vec<&[u8]> = Vec::new();
        let mut brace = false;
        while let Some(t) = self.lx.peek().filter(|t| t.line == keyword.line) {
            self.lx.next();
            if t.text == b"{" {
                brace = true;
                break;
            }
            parts.push(t.text);
        }
        if parts.is_empty() {
            return Err(bvh_err(
                keyword.line,
                format!("joint name missing after {}", show(keyword.text)),
            ));
        }
        let name = String::from_utf8(parts.join(&b' '))
            .map_err(|_| bvh_err(keyword.line, "joint name is not valid UTF-8"))?;
        if !brace {
            self.expect("{", &format!("'{{' opening joint '{name}'"))?;
        }
        Ok(name)
    }

    fn offset(&mut self) -> Result<(Vec3, usize), Error> {
        let keyword = self.expect("OFFSET", "OFFSET")?;
        let mut v = [0.0; 3];
        for c in &mut v {
            *c = self.number("OFFSET")?;
        }
        Ok((Vec3::from_array(v), keyword.line))
    }

    fn add_joint(
        &mut self,
        name: String,
        parent: Option<JointIndex>,
        offset: Vec3,
        line: usize,
        offset_line: usize,
    ) -> Result<JointIndex, Error> {
        if self.joints.len() >= MAX_JOINTS {
            return Err(bvh_err(line, format!("more than {MAX_JOINTS} joints")));
        }
        let translation = offset * self.scale;
        if !translation.is_finite() {
            return Err(bvh_err(
                offset_line,
                "non-finite value: OFFSET × scale overflows",
            ));
        }
        self.joints.push(Joint {
            name,
            parent,
            rest: Transform::from_translation_rotation(translation, Quat::IDENTITY),
        });
        // At most MAX_JOINTS joints, which fits a JointIndex.
        Ok((self.joints.len() - 1) as JointIndex)
    }

    /// An optional `CHANNELS n name…` for `joint`.
    fn channels(&mut self, joint: JointIndex) -> Result<(), Error> {
        if !self.lx.peek().is_some_and(|t| is(t.text, "CHANNELS")) {
            return Ok(());
        }
        self.lx.next();
        let count = self
            .lx
            .next()
            .ok_or_else(|| self.end_of_file("a channel count after CHANNELS"))?;
        let n: usize = parse_count(count.text).ok_or_else(|| {
            bvh_err(
                count.line,
                format!(
                    "expected a channel count after CHANNELS, found '{}'",
                    show(count.text)
                ),
            )
        })?;
        if n > 6 {
            return Err(bvh_err(
                count.line,
                format!("CHANNELS {n}: a joint has at most 6 channels"),
            ));
        }
        let mut channels = Vec::with_capacity(n);
        for listed in 0..n {
            let Some(t) = self.lx.peek() else {
                return Err(bvh_err(
                    self.lx.last_line,
                    format!("unexpected end of file: CHANNELS says {n} but lists {listed}"),
                ));
            };
            match Channel::parse(t.text) {
                Some(c) if channels.contains(&c) => {
                    return Err(bvh_err(
                        t.line,
                        format!(
                            "channel '{}' listed twice for joint '{}'",
                            show(t.text),
                            self.joint_name(joint)
                        ),
                    ))
                }
                Some(c) => {
                    channels.push(c);
                    self.lx.next();
                }
                None if is_keyword(t.text) => {
                    return Err(bvh_err(
                        t.line,
                        format!(
                            "CHANNELS says {n} but lists {listed} channel names (found '{}')",
                            show(t.text)
                        ),
                    ))
                }
                None => {
                    return Err(bvh_err(
                        t.line,
                        format!("unknown channel name '{}'", show(t.text)),
                    ))
                }
            }
        }
        if n > 0 {
            let has_translation = channels.iter().any(|c| c.is_position());
            let has_rotation = channels.iter().any(|c| !c.is_position());
            self.animated.push(Animated {
                joint,
                first: self.channel_count,
                channels,
                base: self.joints[joint as usize].rest.translation,
                has_translation,
                has_rotation,
                translations: Vec::new(),
                rotations: Vec::new(),
            });
            self.channel_count += n;
        }
        Ok(())
    }

    /// A `Key:` label whose words and colon may be spaced or glued in any
    /// way (`Frame Time:`, `Frame Time :`, `FRAME TIME:0.03`, `Frames:10`).
    /// `key` is the label lowercased without spaces. Returns the value
    /// token and the line where the label starts.
    fn label(&mut self, key: &[u8], shown: &str) -> Result<(&'a [u8], usize), Error> {
        let first = self
            .lx
            .next()
            .ok_or_else(|| self.end_of_file(&format!("'{shown}'")))?;
        let mismatch = || {
            bvh_err(
                first.line,
                format!("expected '{shown}', found '{}'", show(first.text)),
            )
        };
        let mut label = Vec::new();
        let mut tok = first;
        loop {
            let (word, value) = match tok.text.iter().position(|&b| b == b':') {
                Some(i) => (&tok.text[..i], Some(&tok.text[i + 1..])),
                None => (tok.text, None),
            };
            label.extend(word.iter().map(u8::to_ascii_lowercase));
            if !key.starts_with(&label) {
                return Err(mismatch());
            }
            if let Some(value) = value {
                if label != key {
                    return Err(mismatch());
                }
                if !value.is_empty() {
                    return Ok((value, first.line));
                }
                let v = self
                    .lx
                    .next()
                    .ok_or_else(|| self.end_of_file(&format!("a value after '{shown}'")))?;
                return Ok((v.text, first.line));
            }
            tok = self
                .lx
                .next()
                .ok_or_else(|| self.end_of_file(&format!("'{shown}'")))?;
        }
    }

    /// The MOTION section (after its keyword): one track per animated
    /// property, and the line of `Frames:`.
    fn motion(&mut self, motion_line: usize) -> Result<(Vec<Track>, usize), Error> {
        let c = self.channel_count;
        if c == 0 {
            return Err(bvh_err(
                motion_line,
                "the hierarchy declares no channels: nothing to animate",
            ));
        }
        let (count, frames_line) = self.label(b"frames", "Frames:")?;
        let declared: u64 = parse_count(count).ok_or_else(|| {
            bvh_err(
                frames_line,
                format!(
                    "expected a frame count after 'Frames:', found '{}'",
                    show(count)
                ),
            )
        })?;
        if declared == 0 {
            return Err(bvh_err(frames_line, "no frames (Frames: 0)"));
        }
        let (time, time_line) = self.label(b"frametime", "Frame Time:")?;
        let frame_time = parse_f32(time).ok_or_else(|| {
            bvh_err(
                time_line,
                format!(
                    "expected a number after 'Frame Time:', found '{}'",
                    show(time)
                ),
            )
        })?;
        if !frame_time.is_finite() {
            return Err(bvh_err(
                time_line,
                format!("non-finite value '{}' as frame time", show(time)),
            ));
        }
        if frame_time <= 0.0 {
            return Err(bvh_err(
                time_line,
                format!("negative or zero frame time ({})", show(time)),
            ));
        }
        if let Some((rest, line)) = self.lx.rest_of_line() {
            if let Some(extra) = words(rest).next() {
                return Err(bvh_err(
                    line,
                    format!("unexpected '{}' after the frame time", show(extra)),
                ));
            }
        }

        // Every frame line holds at least `c` one-byte values and `c`
        // separators, which bounds how many frames the rest can hold: never
        // reserve for more, whatever `Frames:` says.
        let remaining = self.lx.src.len().saturating_sub(self.lx.pos);
        let capacity = usize::try_from(declared)
            .unwrap_or(usize::MAX)
            .min(remaining / (2 * c) + 1);
        let mut animated = std::mem::take(&mut self.animated);
        for a in &mut animated {
            if a.has_translation {
                a.translations.reserve_exact(capacity * 3);
            }
            if a.has_rotation {
                a.rotations.reserve_exact(capacity * 4);
            }
        }

        let mut frame = vec![0.0f32; c];
        let mut frames: u64 = 0;
        while let Some((text, line)) = self.lx.rest_of_line() {
            let mut values = words(text).peekable();
            if values.peek().is_none() {
                continue;
            }
            if frames == declared {
                let mut total = declared + 1;
                while let Some((text, _)) = self.lx.rest_of_line() {
                    if words(text).next().is_some() {
                        total += 1;
                    }
                }
                return Err(bvh_err(
                    line,
                    format!("Frames: says {declared} but file has {total} frame lines"),
                ));
            }
            let mut n = 0usize;
            for word in values {
                if let Some(slot) = frame.get_mut(n) {
                    let v = parse_f32(word).ok_or_else(|| {
                        bvh_err(
                            line,
                            format!("frame {frames}: expected a number, found '{}'", show(word)),
                        )
                    })?;
                    if !v.is_finite() {
                        return Err(bvh_err(
                            line,
                            format!("non-finite value '{}' in frame {frames}", show(word)),
                        ));
                    }
                    *slot = v;
                }
                n += 1;
            }
            if n != c {
                return Err(bvh_err(
                    line,
                    format!("frame {frames} has {n} values, expected {c}"),
                ));
            }
            for a in &mut animated {
                let values = frame.get(a.first..).unwrap_or_default();
                a.push_frame(values, self.scale)
                    .map_err(|reason| bvh_err(line, format!("frame {frames}: {reason}")))?;
            }
            frames += 1;
        }
        if frames < declared {
            return Err(bvh_err(
                frames_line,
                format!("Frames: says {declared} but file has {frames} frame lines"),
            ));
        }

        // `frames` counts lines of the input, so it fits a usize.
        let times: Vec<f32> = (0..frames as usize)
            .map(|k| k as f32 * frame_time)
            .collect();
        if !times.last().is_some_and(|t| t.is_finite()) {
            return Err(bvh_err(
                time_line,
                "frame time × frame count overflows (the clip would last forever)",
            ));
        }
        let mut tracks = Vec::new();
        for a in animated {
            let mut add = |property, values| -> Result<(), Error> {
                let track = Track::new(
                    a.joint,
                    property,
                    Interpolation::Linear,
                    times.clone(),
                    values,
                )
                .map_err(|e| bvh_err(frames_line, e.to_string()))?;
                tracks.push(track);
                Ok(())
            };
            if a.has_translation {
                add(Property::Translation, a.translations)?;
            }
            if a.has_rotation {
                add(Property::Rotation, a.rotations)?;
            }
        }
        Ok((tracks, frames_line))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Wrap;
    use glam::Mat3;

    fn parse(text: &str) -> Result<Model, Error> {
        import(text.as_bytes(), &BvhOptions::default())
    }

    fn line_of(result: Result<Model, Error>) -> (usize, String) {
        match result {
            Err(Error::Bvh { line, reason }) => (line, reason),
            other => panic!("expected a BVH error, got {other:?}"),
        }
    }

    /// One joint with the given channels and a single frame of values.
    fn one_joint(channels: &str, values: &str) -> String {
        let n = channels.split_whitespace().count();
        format!(
            "HIERARCHY\nROOT Hips\n{{\n  OFFSET 1 2 3\n  CHANNELS {n} {channels}\n}}\n\
             MOTION\nFrames: 1\nFrame Time: 0.5\n{values}\n"
        )
    }

    fn rotation_at(model: &Model, joint: usize, t: f32) -> Quat {
        let mut pose = model.skeleton.rest_pose();
        model.clips[0].sample(&model.skeleton, t, Wrap::Clamp, &mut pose);
        pose[joint].rotation
    }

    #[test]
    fn channel_order_is_the_multiplication_order() {
        // Rz(90) * Rx(90): X goes to Y (Rx keeps it, Rz turns it), Y goes
        // to Z (Rx turns it to Z, Rz keeps Z).
        let m = parse(&one_joint("Zrotation Xrotation", "90 90")).unwrap();
        let q = rotation_at(&m, 0, 0.0);
        assert!(
            (q * Vec3::X).abs_diff_eq(Vec3::Y, 1e-6),
            "{:?}",
            q * Vec3::X
        );
        assert!(
            (q * Vec3::Y).abs_diff_eq(Vec3::Z, 1e-6),
            "{:?}",
            q * Vec3::Y
        );
        // The other order is a different rotation: Rx(90) * Rz(90) sends X
        // to Z.
        let m = parse(&one_joint("Xrotation Zrotation", "90 90")).unwrap();
        let q = rotation_at(&m, 0, 0.0);
        assert!(
            (q * Vec3::X).abs_diff_eq(Vec3::Z, 1e-6),
            "{:?}",
            q * Vec3::X
        );
    }

    #[test]
    fn three_axis_rotation_matches_matrix_product() {
        let (z, x, y) = (30.0f32, -45.0f32, 60.0f32);
        let m = parse(&one_joint(
            "ZROTATION xrotation Yrotation",
            &format!("{z} {x} {y}"),
        ))
        .unwrap();
        let q = rotation_at(&m, 0, 0.0);
        let expected = Mat3::from_rotation_z(z.to_radians())
            * Mat3::from_rotation_x(x.to_radians())
            * Mat3::from_rotation_y(y.to_radians());
        let got = Mat3::from_quat(q);
        assert!(got.abs_diff_eq(expected, 1e-6), "{got:?} vs {expected:?}");
        // The root has no position channels: its translation is the offset.
        assert_eq!(m.clips[0].tracks().len(), 1);
        assert_eq!(
            m.skeleton.joint(0).rest.translation,
            Vec3::new(1.0, 2.0, 3.0)
        );
    }

    #[test]
    fn position_channels_replace_offset_components() {
        let m = parse(&one_joint("Yposition Xposition Zrotation", "10 20 0")).unwrap();
        let mut pose = m.skeleton.rest_pose();
        m.clips[0].sample(&m.skeleton, 0.0, Wrap::Clamp, &mut pose);
        // X and Y from the channels (in their listed order), Z from OFFSET.
        assert_eq!(pose[0].translation, Vec3::new(20.0, 10.0, 3.0));
        let translation = m.clips[0]
            .tracks()
            .iter()
            .find(|t| t.property() == Property::Translation)
            .unwrap();
        assert_eq!(translation.values(), &[20.0, 10.0, 3.0]);
    }

    #[test]
    fn end_site_is_a_leaf_named_after_its_parent() {
        let text = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Xrotation\n \
                    JOINT Left Leg\n {\n  OFFSET 1 0 0\n  End Site\n  {\n   OFFSET 0 -4.5 0.25\n  }\n }\n}\n\
                    MOTION\nFrames: 2\nFrame Time: 0.1\n0\n5\n";
        let m = parse(text).unwrap();
        let names: Vec<&str> = m
            .skeleton
            .joints()
            .iter()
            .map(|j| j.name.as_str())
            .collect();
        assert_eq!(names, ["Hips", "Left Leg", "Left Leg_End"]);
        assert_eq!(m.skeleton.parent(2), Some(1));
        assert_eq!(
            m.skeleton.joint(2).rest.translation,
            Vec3::new(0.0, -4.5, 0.25)
        );
        assert_eq!(m.skeleton.joint(2).rest.rotation, Quat::IDENTITY);
        assert_eq!(m.clips[0].name, "motion");
        assert!((m.clips[0].duration() - 0.1).abs() < 1e-7);
    }

    #[test]
    fn scale_applies_to_offsets_and_positions_not_angles() {
        let options = BvhOptions {
            scale: 0.01,
            clip_name: "walk".into(),
        };
        let text = one_joint("Xposition Yrotation", "250 90");
        let m = import(text.as_bytes(), &options).unwrap();
        assert_eq!(m.clips[0].name, "walk");
        let rest = m.skeleton.joint(0).rest.translation;
        assert_eq!(rest, Vec3::new(1.0 * 0.01, 2.0 * 0.01, 3.0 * 0.01));
        let mut pose = m.skeleton.rest_pose();
        m.clips[0].sample(&m.skeleton, 0.0, Wrap::Clamp, &mut pose);
        assert_eq!(pose[0].translation, Vec3::new(250.0 * 0.01, 0.02, 0.03));
        assert!((pose[0].rotation * Vec3::Z).abs_diff_eq(Vec3::X, 1e-6));
    }

    #[test]
    fn short_decimals_parse_like_std() {
        let std_parse = |t: &str| t.parse::<f32>().ok().map(f32::to_bits);
        let fast = |t: &str| short_decimal(t.as_bytes()).map(f32::to_bits);
        // Edge cases, including what the fast path must leave to std.
        for t in [
            "0",
            "-0",
            "+0",
            "-0.0",
            "5.",
            ".5",
            "-.5",
            "+.5",
            ".",
            "-",
            "+",
            "",
            "1.2.3",
            "16777215",
            "16777216",
            "1677721.5",
            "0.0000000001",
            "0.00000000001",
            "1e5",
            "1.5e-3",
            "inf",
            "-nan",
            "0x10",
            "1,5",
            "00000000000000000000001",
            "--1",
        ] {
            if let Some(bits) = fast(t) {
                assert_eq!(Some(bits), std_parse(t), "{t}");
            }
        }
        assert_eq!(fast("16777216"), None);
        assert_eq!(fast("1e5"), None);
        assert_eq!(fast("0.00000000001"), None);
        assert_eq!(fast("-12.3456"), std_parse("-12.3456"));
        // Many random short decimals: the fast path agrees bit for bit.
        let mut x: u64 = 0x2545_F491_4F6C_DD1D;
        let mut taken = 0;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let digits = (x % 16_777_216) as u32;
            let point = ((x >> 32) % 12) as usize;
            let mut t = digits.to_string();
            if point > 0 {
                while t.len() < point {
                    t.insert(0, '0');
                }
                t.insert(t.len() - point, '.');
            }
            if (x >> 40) & 1 == 1 {
                t.insert(0, '-');
            }
            if let Some(bits) = fast(&t) {
                taken += 1;
                assert_eq!(Some(bits), std_parse(&t), "{t}");
            }
        }
        assert!(taken > 150_000, "fast path taken only {taken} times");
        // And on what f32's Display writes, the round-trip format.
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f32::from_bits((x >> 32) as u32);
            if v.is_finite() {
                let t = format!("{v}");
                assert_eq!(
                    parse_f32(t.as_bytes()).map(f32::to_bits),
                    Some(v.to_bits()),
                    "{t}"
                );
            }
        }
    }

    #[test]
    fn bad_scale_is_rejected() {
        for scale in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            let options = BvhOptions {
                scale,
                ..BvhOptions::default()
            };
            let r = import(one_joint("Xrotation", "0").as_bytes(), &options);
            assert!(matches!(r, Err(Error::Invalid(_))), "{scale}: {r:?}");
        }
    }

    #[test]
    fn tolerant_formatting() {
        // CRLF, tabs, a BOM, blank lines, glued and spaced colons, trailing
        // blanks, brace on the name line, lowercase keywords.
        let text = "\u{feff}hierarchy\r\nRoot Hips {\r\n\tOFFSET\t0 0 0  \r\n\tchannels 2 Xposition zrotation\r\n\
                    \tEnd Site\r\n\t{\r\n\t\tOFFSET 0 1 0\r\n\t}\r\n}\r\n\r\nMOTION\r\nFrames :  3\r\n\
                    FRAME TIME:0.25 \r\n\r\n1 2\r\n\r\n3 4  \r\n5\t6\r\n\r\n";
        let m = parse(text).unwrap();
        assert_eq!(m.skeleton.len(), 2);
        assert_eq!(m.clips[0].tracks()[0].key_count(), 3);
        assert_eq!(m.clips[0].duration(), 0.5);
        // A lone CR ends a line too.
        let text =
            "HIERARCHY\rROOT A\r{\rOFFSET 0 0 0\rCHANNELS 1 Yrotation\r}\rMOTION\rFrames: 2\r\
                    Frame Time: 1\r1\r2\rjunk\r";
        let (line, reason) = line_of(parse(text));
        assert_eq!(line, 12, "{reason}");
    }

    #[test]
    fn errors_name_the_line() {
        let cases: [(&str, usize, &str); 12] = [
            ("", 1, "empty file"),
            ("HIERARCHY\nROOT\n{\n", 2, "joint name missing"),
            ("HIERARCHY\nROOT A\n{\nFOO 1 2 3\n", 4, "expected OFFSET, found 'FOO'"),
            (
                "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation\n}\n",
                6,
                "CHANNELS says 2 but lists 1",
            ),
            (
                "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Wrotation\n",
                5,
                "unknown channel name 'Wrotation'",
            ),
            ("HIERARCHY\nROOT A\n{\nOFFSET 0 nan 0\n", 4, "non-finite value"),
            ("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\n}\n}\n", 6, "unbalanced '}'"),
            (
                "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nMOTION\n",
                6,
                "not closed",
            ),
            (
                "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 0\n",
                8,
                "no frames",
            ),
            (
                "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: -0.1\n1\n",
                9,
                "negative or zero frame time",
            ),
            (
                "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation Yrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1 2\n1 2 3\n",
                11,
                "frame 1 has 3 values, expected 2",
            ),
            (
                "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n1\n2\n",
                8,
                "Frames: says 3 but file has 2 frame lines",
            ),
        ];
        for (text, line, reason) in cases {
            let (got_line, got_reason) = line_of(parse(text));
            assert!(
                got_line == line && got_reason.contains(reason),
                "{text:?}: got line {got_line} '{got_reason}', expected line {line} '{reason}'"
            );
        }
    }

    #[test]
    fn more_frame_lines_than_declared() {
        let text =
            "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\n\
                    Frame Time: 0.1\n1\n\n2\n3\n";
        let (line, reason) = line_of(parse(text));
        assert_eq!(line, 12);
        assert!(
            reason.contains("says 1 but file has 3 frame lines"),
            "{reason}"
        );
    }

    #[test]
    fn giant_declared_counts_do_not_allocate() {
        let text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\n\
                    Frames: 99999999999999\nFrame Time: 0.1\n1\n";
        let (line, reason) = line_of(parse(text));
        assert_eq!(line, 8);
        assert!(
            reason.contains("says 99999999999999 but file has 1"),
            "{reason}"
        );
        let text =
            "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 99999999999999999999999 Xrotation\n";
        assert_eq!(line_of(parse(text)).0, 5);
    }

    #[test]
    fn joint_limit() {
        let mut text = String::from("HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
        for i in 0..MAX_JOINTS {
            text.push_str(&format!("JOINT J{i}\n{{\nOFFSET 0 0 0\n}}\n"));
        }
        text.push_str("}\nMOTION\nFrames: 1\nFrame Time: 1\n0\n");
        let (line, reason) = line_of(parse(&text));
        // The root is joint 1; joint number MAX_JOINTS + 1 is the last JOINT.
        assert_eq!(line, 6 + 4 * (MAX_JOINTS - 1));
        assert!(reason.contains("more than 4096 joints"), "{reason}");
    }

    #[test]
    fn deep_nesting_does_not_recurse() {
        let depth = MAX_JOINTS - 1;
        let mut text = String::from("HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
        for i in 0..depth {
            text.push_str(&format!("JOINT J{i}\n{{\nOFFSET 0 1 0\n"));
        }
        text.push_str(&"}\n".repeat(depth + 1));
        text.push_str("MOTION\nFrames: 1\nFrame Time: 1\n0\n");
        let m = parse(&text).unwrap();
        assert_eq!(m.skeleton.len(), MAX_JOINTS);
        assert_eq!(m.skeleton.depth((MAX_JOINTS - 1) as JointIndex), depth);
    }
}

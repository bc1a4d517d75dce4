//! Animation clips: per-joint translation, rotation and scale tracks with the
//! three glTF interpolations, sampled into a caller-owned [`Pose`].
//!
//! Keys are stored flat (`times`, `values`) per track: sampling is a binary
//! search and a handful of multiply-adds, and touches no allocator.

use crate::{skeleton::JointIndex, Error, Pose, Skeleton};
use glam::{Quat, Vec3, Vec4};
use serde::{Deserialize, Serialize};

/// Which part of a joint's transform a track drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Property {
    Translation,
    Rotation,
    Scale,
}

impl Property {
    /// Floats per value: 3 for vectors, 4 for quaternions.
    pub fn components(self) -> usize {
        match self {
            Property::Rotation => 4,
            _ => 3,
        }
    }
}

/// glTF 2.0 interpolation modes (glTF spec §3.11, Appendix C).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    /// Holds each key until the next.
    Step,
    /// Lerp for vectors; shortest-path slerp for rotations.
    Linear,
    /// Cubic Hermite; every key stores `[in_tangent, value, out_tangent]`.
    CubicSpline,
}

/// How time outside `[0, duration]` maps into the clip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// Time modulo duration: cycles.
    Loop,
    /// Time clamped to `[0, duration]`: one-shots and poses.
    Clamp,
}

/// Keys for one property of one joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Track {
    joint: JointIndex,
    property: Property,
    interpolation: Interpolation,
    times: Vec<f32>,
    /// `components` floats per key, or three times that for cubic splines.
    values: Vec<f32>,
}

impl Track {
    /// Builds a track, checking key times (finite, non-negative, never
    /// decreasing) and the value count; rotations are normalised.
    pub fn new(
        joint: JointIndex,
        property: Property,
        interpolation: Interpolation,
        times: Vec<f32>,
        mut values: Vec<f32>,
    ) -> Result<Self, Error> {
        let what = || format!("track for joint {joint} {property:?}");
        if times.is_empty() {
            return Err(Error::invalid(format!("{} has no keys", what())));
        }
        if let Some(i) = times.iter().position(|t| !t.is_finite() || *t < 0.0) {
            return Err(Error::invalid(format!(
                "{} key {i} has time {}, which is not a finite non-negative number",
                what(),
                times[i]
            )));
        }
        if let Some(i) = times.windows(2).position(|w| w[1] < w[0]) {
            return Err(Error::invalid(format!(
                "{} key times decrease at key {}",
                what(),
                i + 1
            )));
        }
        let per_key = property.components()
            * if interpolation == Interpolation::CubicSpline {
                3
            } else {
                1
            };
        if values.len() != times.len() * per_key {
            return Err(Error::invalid(format!(
                "{} has {} keys but {} values (expected {})",
                what(),
                times.len(),
                values.len(),
                times.len() * per_key
            )));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(format!(
                "{} value {} is not finite",
                what(),
                i
            )));
        }
        if property == Property::Rotation {
            // Only the value quaternions are unit; cubic tangents are not.
            let stride = per_key;
            let offset = if interpolation == Interpolation::CubicSpline {
                4
            } else {
                0
            };
            for (k, key) in values.chunks_exact_mut(stride).enumerate() {
                let q = &mut key[offset..offset + 4];
                let len = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
                if len < 1e-6 {
                    return Err(Error::invalid(format!(
                        "{} key {k} is a zero quaternion",
                        what()
                    )));
                }
                // Leave unit quaternions bit-exact so that importing what we
                // exported reproduces it; fix only real drift.
                if (len - 1.0).abs() > UNIT_TOLERANCE {
                    q.iter_mut().for_each(|c| *c /= len);
                }
            }
        }
        Ok(Self {
            joint,
            property,
            interpolation,
            times,
            values,
        })
    }

    pub fn joint(&self) -> JointIndex {
        self.joint
    }
    pub fn property(&self) -> Property {
        self.property
    }
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }
    pub fn times(&self) -> &[f32] {
        &self.times
    }
    pub fn values(&self) -> &[f32] {
        &self.values
    }
    pub fn key_count(&self) -> usize {
        self.times.len()
    }
    pub fn end_time(&self) -> f32 {
        *self.times.last().expect("track has keys")
    }

    /// The segment `(k, u)` holding time `t`: keys `k` and `k + 1`, with
    /// `u` in `[0, 1)`; `u = 0` with `k` the first or last key outside the
    /// key range (glTF holds the end values).
    #[inline]
    fn segment(&self, t: f32) -> (usize, f32, f32) {
        let times = &self.times;
        let last = times.len() - 1;
        if t <= times[0] {
            return (0, 0.0, 0.0);
        }
        if t >= times[last] {
            return (last, 0.0, 0.0);
        }
        // First key strictly after t; t >= times[0] so this is >= 1.
        let next = times.partition_point(|&x| x <= t);
        let k = next - 1;
        let dt = times[next] - times[k];
        (k, (t - times[k]) / dt, dt)
    }

    /// The value at time `t` (already wrapped into the clip), as four
    /// floats (`w` unused for vectors).
    #[inline]
    pub fn sample(&self, t: f32) -> Vec4 {
        self.sample_segment(self.segment(t))
    }

    /// The value in segment `(k, u, dt)` of [`Track::segment`] (found
    /// for this track, or for another with the same key times).
    #[inline]
    fn sample_segment(&self, (k, u, dt): (usize, f32, f32)) -> Vec4 {
        let c = self.property.components();
        let read = |i: usize| -> Vec4 {
            let s = &self.values[i..i + c];
            if c == 4 {
                Vec4::new(s[0], s[1], s[2], s[3])
            } else {
                Vec4::new(s[0], s[1], s[2], 0.0)
            }
        };
        match self.interpolation {
            Interpolation::Step => read(k * c),
            Interpolation::Linear => {
                let a = read(k * c);
                if u == 0.0 {
                    return a;
                }
                let b = read((k + 1) * c);
                if self.property == Property::Rotation {
                    let (qa, qb) = (Quat::from_vec4(a), Quat::from_vec4(b));
                    Vec4::from(slerp_shortest(qa, qb, u))
                } else {
                    a.lerp(b, u)
                }
            }
            Interpolation::CubicSpline => {
                // Layout per key: in-tangent, value, out-tangent.
                let p0 = read(k * 3 * c + c);
                if u == 0.0 {
                    return p0;
                }
                let m0 = read(k * 3 * c + 2 * c) * dt;
                let p1 = read((k + 1) * 3 * c + c);
                let m1 = read((k + 1) * 3 * c) * dt;
                let (u2, u3) = (u * u, u * u * u);
                let v = p0 * (2.0 * u3 - 3.0 * u2 + 1.0)
                    + m0 * (u3 - 2.0 * u2 + u)
                    + p1 * (-2.0 * u3 + 3.0 * u2)
                    + m1 * (u3 - u2);
                if self.property == Property::Rotation {
                    v.normalize_or(Vec4::W)
                } else {
                    v
                }
            }
        }
    }
}

/// How far from 1 a quaternion's length may be before we renormalise it
/// (a few ulps of f32 rounding, far below anything visible).
const UNIT_TOLERANCE: f32 = 1e-5;

/// Normalises `q` unless it is already unit to within rounding, so that
/// already-normalised data passes through bit-exact.
pub(crate) fn renormalize(q: Quat) -> Quat {
    if (q.length() - 1.0).abs() > UNIT_TOLERANCE {
        q.normalize()
    } else {
        q
    }
}

/// Spherical interpolation along the shorter arc (`q` and `-q` are the same
/// rotation; glTF requires the short way).
#[inline]
pub fn slerp_shortest(a: Quat, b: Quat, u: f32) -> Quat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    let dot = a.dot(b).min(1.0);
    if dot > 0.9995 {
        // Nearly parallel: nlerp is exact to float precision and avoids
        // dividing by a tiny sine.
        return Quat::from_vec4(Vec4::from(a).lerp(Vec4::from(b), u)).normalize();
    }
    let theta = dot.acos();
    let s = theta.sin();
    let wa = ((1.0 - u) * theta).sin() / s;
    let wb = (u * theta).sin() / s;
    Quat::from_vec4(Vec4::from(a) * wa + Vec4::from(b) * wb).normalize()
}

/// A named animation: tracks plus a duration (the last key time of any
/// track).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Clip {
    pub name: String,
    duration: f32,
    tracks: Vec<Track>,
    /// Per track: its key times are those of the track before it, so
    /// sampling reuses that track's segment instead of searching again
    /// (glTF exporters and the demo builder key every channel of a clip
    /// at the same instants). Derived from `tracks` by [`Clip::new`];
    /// not serialised (nothing deserialises a clip without it, and
    /// without it each track only searches on its own).
    #[serde(skip)]
    shares_times: Vec<bool>,
}

impl Clip {
    /// Builds a clip for `skeleton`: every track must name a joint of it,
    /// and no joint may have two tracks for the same property.
    pub fn new(
        name: impl Into<String>,
        tracks: Vec<Track>,
        skeleton: &Skeleton,
    ) -> Result<Self, Error> {
        let name = name.into();
        let mut seen = std::collections::HashSet::new();
        for t in &tracks {
            if t.joint as usize >= skeleton.len() {
                return Err(Error::invalid(format!(
                    "clip '{name}': track targets joint {} but the skeleton has {}",
                    t.joint,
                    skeleton.len()
                )));
            }
            if !seen.insert((t.joint, t.property)) {
                return Err(Error::invalid(format!(
                    "clip '{name}': joint '{}' has two {:?} tracks",
                    skeleton.joint(t.joint).name,
                    t.property
                )));
            }
        }
        let duration = tracks.iter().map(Track::end_time).fold(0.0, f32::max);
        let shares_times = (0..tracks.len())
            .map(|i| i > 0 && tracks[i].times == tracks[i - 1].times)
            .collect();
        Ok(Self {
            name,
            duration,
            tracks,
            shares_times,
        })
    }

    pub fn duration(&self) -> f32 {
        self.duration
    }

    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// Number of animated channels (tracks).
    pub fn channel_count(&self) -> usize {
        self.tracks.len()
    }

    /// Maps a time into `[0, duration]` per `wrap`.
    #[inline]
    pub fn wrap_time(&self, t: f32, wrap: Wrap) -> f32 {
        if self.duration <= 0.0 || !t.is_finite() {
            return 0.0;
        }
        match wrap {
            Wrap::Clamp => t.clamp(0.0, self.duration),
            Wrap::Loop => {
                let r = t.rem_euclid(self.duration);
                // rem_euclid can round up to exactly `duration` for tiny
                // negative inputs; keep the result in [0, duration).
                if r >= self.duration {
                    0.0
                } else {
                    r
                }
            }
        }
    }

    /// Writes the animated channels at time `t` into `pose`; joints and
    /// properties without a track keep what `pose` held (call
    /// [`Pose::set_rest`] first for a clean sample).
    pub fn sample_into(&self, t: f32, wrap: Wrap, pose: &mut Pose) {
        let t = self.wrap_time(t, wrap);
        let locals = pose.locals_mut();
        let mut segment = (0, 0.0, 0.0);
        for (i, track) in self.tracks.iter().enumerate() {
            if !self.shares_times.get(i).copied().unwrap_or(false) {
                segment = track.segment(t);
            }
            let v = track.sample_segment(segment);
            let x = &mut locals[track.joint as usize];
            match track.property {
                Property::Translation => x.translation = v.truncate(),
                Property::Rotation => x.rotation = Quat::from_vec4(v),
                Property::Scale => x.scale = Vec3::new(v.x, v.y, v.z),
            }
        }
    }

    /// Rest pose with this clip sampled over it.
    pub fn sample(&self, skeleton: &Skeleton, t: f32, wrap: Wrap, pose: &mut Pose) {
        pose.set_rest(skeleton);
        self.sample_into(t, wrap, pose);
    }

    /// Times of every key of every track, sorted and deduplicated (useful
    /// to export or compare at key instants).
    pub fn key_times(&self) -> Vec<f32> {
        let mut all: Vec<f32> = self
            .tracks
            .iter()
            .flat_map(|t| t.times.iter().copied())
            .collect();
        all.sort_by(f32::total_cmp);
        all.dedup();
        all
    }
}

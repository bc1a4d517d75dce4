//! A clip's true loop. Exported cycles rarely close exactly: the last key
//! is dropped (the clip ends a frame short of its start), duplicated (the
//! pose holds for a frame at the seam), or the timeline is offset (it
//! starts late, or runs a frame past the loop). Each leaves the last pose
//! about one frame of the clip's own motion from the first.
//!
//! So a clip loops when its end differs from its start by no more than
//! [`LOOP_FRAMES`] frames' worth of its own motion (the largest distance
//! any joint moves in one key interval): a threshold relative to how fast
//! the clip moves, since a fixed distance refuses a brisk run with a
//! dropped key and accepts a slow action that ends elsewhere. Its loop is
//! found from the poses alone: still keys at either end are trimmed, then
//! the whole frames the motion needs across the gap from the last pose to
//! the first are added to the span (or, for a clip that runs past its
//! loop, taken from it). Played over that period ([`closed`]), the clip's end
//! joins its start with no pop.

use crate::Property;
use crate::{
    clip::{Interpolation, Track},
    pose::model_space,
    Clip, Error, Model, Wrap,
};
use glam::{Affine3A, Vec3, Vec4};
use serde::{Deserialize, Serialize};

/// A cycle's last pose may differ from its first by this many frames of
/// its own motion.
pub const LOOP_FRAMES: f32 = 2.0;

/// A seam within this fraction of a frame's motion is the animator's
/// loop as made: the clip is played as it is.
const CLEAN: f32 = 0.25;

/// Keys this close (× the character's size) are the same pose: a hold.
const HOLD: f32 = 1e-5;

/// A seam is missed by at most this many frames either way.
const MAX_MISSED: i32 = 2;

/// Where a clip's loop lies in its own timeline, seconds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoopSpan {
    /// The loop's first pose.
    pub start_s: f32,
    /// The last moving key: the clip after it only holds.
    pub end_s: f32,
    /// The cycle's duration: `end_s - start_s` plus the bridge back to
    /// the first pose (a dropped key) or less the overlap past it.
    pub period_s: f32,
}

/// What [`find`] measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seam {
    pub span: LoopSpan,
    /// True when the clip loops as authored: it starts at 0, ends at its
    /// duration, and its seam is clean (within [`CLEAN`] of a frame).
    pub as_authored: bool,
    /// Largest model-space distance of any joint between the last and
    /// first pose, the body's drift taken out.
    pub gap_m: f32,
    /// Largest distance any joint moves in one key interval.
    pub frame_motion_m: f32,
    /// The body's horizontal drift per period (root motion).
    pub drift: Vec3,
}

/// Model-space joint positions of a clip, sampled clamped.
struct Poser<'a> {
    model: &'a Model,
    clip: &'a Clip,
    pose: crate::Pose,
    ms: Vec<Affine3A>,
}

impl Poser<'_> {
    fn at(&mut self, t: f32) -> Vec<Vec3> {
        let sk = &self.model.skeleton;
        self.clip.sample(sk, t, Wrap::Clamp, &mut self.pose);
        model_space(sk, self.pose.locals(), &mut self.ms);
        self.ms.iter().map(|m| m.translation.into()).collect()
    }
}

/// Largest distance between matching points of `b` and `a` moved by `shift`.
fn distance(a: &[Vec3], b: &[Vec3], shift: Vec3) -> f32 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (*q - *p - shift).length())
        .fold(0.0, f32::max)
}

fn flat(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// Finds `clip`'s loop. `body` is the joint whose horizontal drift is root
/// motion; `size` the character's size (leg length) for the hold test.
pub fn find(model: &Model, clip: &Clip, body: usize, size: f32) -> Seam {
    let duration = clip.duration();
    let mut p = Poser {
        model,
        clip,
        pose: model.skeleton.rest_pose(),
        ms: vec![Affine3A::IDENTITY; model.skeleton.len()],
    };
    let keys = clip.key_times();
    let frame = key_spacing(clip);
    let (t0, t1) = moving_span(&mut p, &keys, HOLD * size.max(f32::MIN_POSITIVE));
    let (t0, t1) = if t1 > t0 { (t0, t1) } else { (0.0, duration) };
    let span = t1 - t0;
    let first = p.at(t0);
    let last = p.at(t1);
    let d = flat(last[body] - first[body]);
    let rate = if span > 0.0 { d / span } else { Vec3::ZERO };
    let gap_m = distance(&first, &last, d);
    let frame_motion_m = frame_motion(&mut p, t0, t1, frame, rate);
    let authored = t0 == 0.0 && t1 == duration;
    let mut seam = Seam {
        span: LoopSpan {
            start_s: t0,
            end_s: t1,
            period_s: span,
        },
        as_authored: authored,
        gap_m,
        frame_motion_m,
        drift: d,
    };
    if span <= 0.0 || frame <= 0.0 || (authored && gap_m <= CLEAN * frame_motion_m) {
        return seam;
    }
    if gap_m > LOOP_FRAMES * frame_motion_m || frame_motion_m <= 0.0 {
        // Not a loop, or a still pose: read as authored, whole (a
        // one-shot's holds and ends are part of it).
        let d = flat(p.at(duration)[body] - p.at(0.0)[body]);
        return Seam {
            span: LoopSpan {
                start_s: 0.0,
                end_s: duration,
                period_s: duration,
            },
            as_authored: true,
            drift: d,
            ..seam
        };
    }
    seam.span.period_s = span + missed_frames(&mut p, t0, t1, frame, rate) as f32 * frame;
    seam.as_authored = false;
    seam.drift = rate * seam.span.period_s;
    seam
}

/// Whole frames to add to the span `[t0, t1]` for the period (negative:
/// to cut from it), at most [`MAX_MISSED`]: keys lie on a frame grid, so
/// a seam is missed by whole frames. A clip `k` frames short has a gap
/// from its last pose to its first that moves like the `k` frames on
/// either side of it, their mean displacement (second-order exact); a
/// clip `k` frames past its loop has its last pose that far beyond the
/// first, the gap running back. The count whose prediction matches the
/// gap best, summed over every joint, is the one.
fn missed_frames(p: &mut Poser, t0: f32, t1: f32, frame: f32, rate: Vec3) -> i32 {
    let span = t1 - t0;
    if span < 4.0 * MAX_MISSED as f32 * frame {
        return 0;
    }
    let (first, last) = (p.at(t0), p.at(t1));
    // The drift over the span is already in `last`.
    let gap: Vec<Vec3> = first
        .iter()
        .zip(&last)
        .map(|(f, l)| *f + rate * span - *l)
        .collect();
    let misfit = |predicted: &dyn Fn(usize) -> Vec3| -> f32 {
        (0..gap.len())
            .map(|j| (gap[j] - predicted(j)).length_squared())
            .sum()
    };
    let mut best = (misfit(&|_| Vec3::ZERO), 0);
    for k in 1..=MAX_MISSED {
        let h = k as f32 * frame;
        let (before_end, after_start) = (p.at(t1 - h), p.at(t0 + h));
        let step: Vec<Vec3> = (0..gap.len())
            .map(|j| 0.5 * ((last[j] - before_end[j]) + (after_start[j] - first[j])) - rate * h)
            .collect();
        for sense in [1, -1] {
            let m = misfit(&|j| step[j] * sense as f32);
            if m < best.0 {
                best = (m, sense * k);
            }
        }
    }
    best.1
}

/// The first and last key times between which the pose changes: up to
/// [`MAX_MISSED`] keys before the first change or after the last are
/// holds.
fn moving_span(p: &mut Poser, keys: &[f32], hold: f32) -> (f32, f32) {
    if keys.len() < 2 {
        return (0.0, 0.0);
    }
    let still = |p: &mut Poser, a: f32, b: f32| {
        let (x, y) = (p.at(a), p.at(b));
        distance(&x, &y, Vec3::ZERO) <= hold
    };
    // A seam is missed by a frame or two: longer holds are the clip's.
    let most = MAX_MISSED as usize;
    let mut i = 0;
    while i < most && i + 1 < keys.len() && still(p, keys[i], keys[i + 1]) {
        i += 1;
    }
    let mut j = keys.len() - 1;
    while keys.len() - 1 - j < most && j > i + 1 && still(p, keys[j - 1], keys[j]) {
        j -= 1;
    }
    // Before its first key a clip holds that key.
    let start = if i == 0 && keys[0] <= 0.0 {
        0.0
    } else {
        keys[i]
    };
    (start, keys[j])
}

/// The largest distance any joint moves (drift `rate` taken out) in one
/// `frame` over `[t0, t1]`.
fn frame_motion(p: &mut Poser, t0: f32, t1: f32, frame: f32, rate: Vec3) -> f32 {
    if frame <= 0.0 || t1 <= t0 {
        return 0.0;
    }
    let count = ((t1 - t0) / frame).ceil().min(1e5) as usize;
    let mut previous = p.at(t0);
    let mut largest = 0.0f32;
    for k in 1..=count {
        let t = (t0 + k as f32 * frame).min(t1);
        let here = p.at(t);
        largest = largest.max(distance(&previous, &here, rate * frame));
        previous = here;
    }
    largest
}

/// Median spacing of consecutive keys over all tracks, seconds (0 for a
/// single pose): the clip's frame.
pub fn key_spacing(clip: &Clip) -> f32 {
    let mut gaps: Vec<f32> = clip
        .tracks()
        .iter()
        .flat_map(|t| t.times().windows(2).map(|w| w[1] - w[0]))
        .filter(|g| *g > 0.0)
        .collect();
    if gaps.is_empty() {
        return 0.0;
    }
    let mid = gaps.len() / 2;
    *gaps.select_nth_unstable_by(mid, f32::total_cmp).1
}

/// The clip played over its loop: time 0 is the loop's start, the
/// duration its period, and every track ends on the value it starts with,
/// so looped playback runs from the last frame into the first as from
/// any frame into the next. Keys after the loop's end (holds, or the
/// overlap past the period) are dropped.
///
/// `travel` is the root motion over the loop (model space, as analysed):
/// a translation track that carries it ends on its start plus that travel
/// instead, so the root keeps moving through the last frame as through
/// any other, and the solver, taking the travel off, plays it in place.
pub fn closed(
    clip: &Clip,
    span: &LoopSpan,
    travel: Vec3,
    skeleton: &crate::Skeleton,
) -> Result<Clip, Error> {
    let LoopSpan {
        start_s: t0,
        end_s: t1,
        period_s: period,
    } = *span;
    let ordered = period > 0.0 && t1 >= t0 && t0 >= 0.0;
    if !ordered || !period.is_finite() || !t1.is_finite() {
        return Err(Error::invalid(format!(
            "clip '{}': loop from {t0} s to {t1} s with period {period} s",
            clip.name
        )));
    }
    let cut = t1.min(t0 + period);
    let rest = skeleton.rest_pose();
    let mut world = vec![glam::Affine3A::IDENTITY; skeleton.len()];
    crate::pose::model_space(skeleton, rest.locals(), &mut world);
    let tracks = clip
        .tracks()
        .iter()
        .map(|tr| {
            let local = skeleton.parent(tr.joint()).map_or(travel, |p| {
                world[p as usize].inverse().transform_vector3(travel)
            });
            let carries = tr.property() == Property::Translation
                && local.length() > 0.0
                && (tr.sample(cut) - tr.sample(t0)).truncate().dot(local)
                    > 0.5 * local.length_squared();
            closed_track(
                tr,
                t0,
                cut,
                period,
                if carries { local } else { Vec3::ZERO },
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    Clip::new(clip.name.clone(), tracks, skeleton)
}

/// One track of [`closed`]: its value at `t0`, its keys inside
/// `(t0, cut)` moved to start at 0, and its value at `t0` (plus `travel`)
/// again at `period`.
fn closed_track(tr: &Track, t0: f32, cut: f32, period: f32, travel: Vec3) -> Result<Track, Error> {
    let c = tr.property().components();
    let cubic = tr.interpolation() == Interpolation::CubicSpline;
    let stride = if cubic { 3 * c } else { c };
    let start = tr.sample(t0);
    let end_key = |v: Vec4| -> Vec<f32> {
        let v = &v.to_array()[..c];
        if cubic {
            // Flat tangents on the keys the loop adds.
            [vec![0.0; c], v.to_vec(), vec![0.0; c]].concat()
        } else {
            v.to_vec()
        }
    };
    let mut times = vec![0.0];
    let mut values = end_key(start);
    for (k, &t) in tr.times().iter().enumerate() {
        if t > t0 && t <= cut && t - t0 < period {
            times.push(t - t0);
            values.extend_from_slice(&tr.values()[k * stride..(k + 1) * stride]);
        }
    }
    times.push(period);
    values.extend(end_key(start + travel.extend(0.0)));
    Track::new(tr.joint(), tr.property(), tr.interpolation(), times, values)
}

//! Locomotion found in a long take (ours; SPEC §2 analyses authored
//! loops): motion capture records start, walk, run and stop in one clip.
//!
//! The take is sampled at [`RATE`]; where the body travels steadily, the
//! best loop is the whole number of strides whose end pose and velocity
//! match its start most closely (poses compared relative to the body, so
//! the travel does not count); where the body stands still, that stretch
//! is a standing pose. Each is cut out as a clip of its own (named after
//! the take and its time range) and analysed like an authored one: the
//! analysis decides whether it really loops.

use crate::{clip::Wrap, Clip, Error, Interpolation, Model, Rig, Track};
use glam::{Affine3A, Vec3};

/// Samples per second the take is read at.
pub const RATE: f32 = 60.0;
/// Shortest and longest loop considered, seconds: half a stride of a fast
/// run to two strides of a slow walk.
const PERIOD_S: (f32, f32) = (0.4, 2.5);
/// A take is at least this many of the longest loop: shorter clips are
/// clips, not takes.
const TAKE_LOOPS: f32 = 1.5;
/// Body speeds, in leg lengths per second: below `STILL` it stands;
/// above `MOVING` it travels.
const STILL: f32 = 0.08;
const MOVING: f32 = 0.25;
/// A still stretch stands when the hips are at least this share of their
/// height in the rest pose (kneeling, sitting or lying is not standing).
const UPRIGHT: f32 = 0.8;
/// Shortest stretch kept, seconds.
const MIN_STRETCH_S: f32 = 0.5;
/// Two loops are different gaits when their speeds differ by this share.
const DISTINCT_SPEED: f32 = 0.25;
/// Most loops taken from one take.
const MAX_LOOPS: usize = 4;
/// A velocity mismatch counts as the distance it covers in this long.
const VELOCITY_WEIGHT_S: f32 = 0.1;
/// Of the periods that match a start about as well as the best (within
/// this share), the shortest: one stride, not two.
const NEAR_BEST: f32 = 1.0;

/// A stretch of a take worth a clip of its own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub start_s: f32,
    pub end_s: f32,
    /// True for a loop of locomotion, false for a standing stretch.
    pub travels: bool,
    /// How fast the body travelled over it in the take (model units per
    /// second): what a loop's analysed speed must agree with.
    pub body_speed: f32,
}

/// How far a loop's analysed speed may be from its body's travel in the
/// take (a share of the latter) before it is not taken as a gait.
pub const SPEED_AGREEMENT: f32 = 0.25;

/// Why a loop cut from a take is not a gait after all, if it is not: the
/// feet and the body must agree on the speed.
pub fn disagreement(seg: &Segment, native_speed: f32) -> Option<String> {
    let gap = (native_speed - seg.body_speed).abs();
    (seg.travels && gap > SPEED_AGREEMENT * seg.body_speed).then(|| {
        format!(
            "its feet say {native_speed:.3} per second but the body travels {:.3} per second \
             in the take",
            seg.body_speed
        )
    })
}

/// Whether `clip` is long enough to be a take rather than a loop.
pub fn is_take(clip: &Clip) -> bool {
    clip.duration() >= TAKE_LOOPS * PERIOD_S.1
}

/// The loops and standing stretches of a take.
pub fn find(model: &Model, clip: &Clip, rig: &Rig) -> Vec<Segment> {
    let frames = Frames::sample(model, clip, rig);
    let speed = frames.speeds();
    let mut out = Vec::new();
    for (a, b) in stretches(&speed, |v| v > MOVING * frames.leg) {
        let mut chosen: Vec<(usize, usize, f32)> = Vec::new();
        for (s, p) in frames.best_loops(a, b) {
            let v = frames.mean_speed(s, s + p);
            let distinct = chosen.iter().all(|&(cs, cp, cv)| {
                (s + p <= cs || s >= cs + cp) && (v - cv).abs() > DISTINCT_SPEED * cv
            });
            if distinct && chosen.len() < MAX_LOOPS {
                chosen.push((s, p, v));
            }
        }
        out.extend(chosen.into_iter().map(|(s, p, v)| Segment {
            start_s: s as f32 / RATE,
            end_s: (s + p) as f32 / RATE,
            travels: true,
            body_speed: v,
        }));
    }
    let upright = |&(a, b): &(usize, usize)| {
        let mean = frames.hip_height[a..b].iter().sum::<f32>() / (b - a) as f32;
        mean >= UPRIGHT * frames.rest_hip_height
    };
    if let Some((a, b)) = stretches(&speed, |v| v < STILL * frames.leg)
        .into_iter()
        .filter(upright)
        .max_by_key(|(a, b)| b - a)
    {
        out.push(Segment {
            start_s: a as f32 / RATE,
            end_s: b as f32 / RATE,
            travels: false,
            body_speed: frames.mean_speed(a, b - 1),
        });
    }
    out.sort_by(|x, y| x.start_s.total_cmp(&y.start_s));
    out
}

/// Runs of frames (at least [`MIN_STRETCH_S`] long) where `keep` holds.
fn stretches(speed: &[f32], keep: impl Fn(f32) -> bool) -> Vec<(usize, usize)> {
    let min = (MIN_STRETCH_S * RATE) as usize;
    let mut out = Vec::new();
    let mut start = None;
    for (i, &v) in speed.iter().chain([&f32::NAN]).enumerate() {
        match (keep(v), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if i - s >= min {
                    out.push((s, i));
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// The take sampled: per frame, the body's position and every foot's
/// ankle and toe relative to it, turned to the body's heading (so a loop on
/// a curved path still matches itself). The feet decide where a stride
/// repeats: half a stride later the body looks much the same, the feet
/// swapped.
struct Frames {
    body: Vec<Vec3>,
    joints: Vec<Vec<Vec3>>,
    /// The hips' mean height over the rig's ground, per frame and at rest.
    hip_height: Vec<f32>,
    rest_hip_height: f32,
    /// Mean leg length at the take's first frame.
    leg: f32,
}

impl Frames {
    fn sample(model: &Model, clip: &Clip, rig: &Rig) -> Self {
        let sk = &model.skeleton;
        let n = (clip.duration() * RATE) as usize + 1;
        let mut pose = sk.rest_pose();
        let mut world = vec![Affine3A::IDENTITY; sk.len()];
        let (mut body, mut joints) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut hip_height = Vec::with_capacity(n);
        let hips_y = |world: &[Affine3A]| {
            let y: f32 = rig
                .legs
                .iter()
                .map(|l| world[l.hip as usize].translation.y)
                .sum();
            y / rig.legs.len().max(1) as f32 - rig.ground_height
        };
        crate::pose::model_space(sk, pose.locals(), &mut world);
        let rest_hip_height = hips_y(&world);
        let mut leg = 0.0;
        for i in 0..n {
            clip.sample(
                sk,
                (i as f32 / RATE).min(clip.duration()),
                Wrap::Clamp,
                &mut pose,
            );
            crate::pose::model_space(sk, pose.locals(), &mut world);
            let at = |j: u16| Vec3::from(world[j as usize].translation);
            if i == 0 {
                leg = rig.mean_leg_length(at);
            }
            let hips =
                rig.legs.iter().map(|l| at(l.hip)).sum::<Vec3>() / rig.legs.len().max(1) as f32;
            let centre = hips.with_y(0.0);
            // A body-fixed horizontal direction: the first hip from the
            // hips' centre.
            let side = rig
                .legs
                .first()
                .map_or(Vec3::X, |l| (at(l.hip) - hips).with_y(0.0));
            let turn = glam::Quat::from_rotation_y(side.z.atan2(side.x));
            let feet = rig.legs.iter().flat_map(|l| [l.ankle, l.toe]);
            joints.push(feet.map(|j| turn * (at(j) - centre)).collect());
            body.push(centre);
            hip_height.push(hips_y(&world));
        }
        Self {
            body,
            joints,
            hip_height,
            rest_hip_height,
            leg: leg.max(1e-6),
        }
    }

    /// Horizontal body speed per frame, over a quarter-second window.
    fn speeds(&self) -> Vec<f32> {
        let h = (RATE / 8.0) as usize;
        let n = self.body.len();
        (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(h), (i + h).min(n - 1));
                if b == a {
                    0.0
                } else {
                    self.body[a].distance(self.body[b]) * RATE / (b - a) as f32
                }
            })
            .collect()
    }

    /// Mean horizontal body speed from frame `a` to frame `b` (inclusive).
    fn mean_speed(&self, a: usize, b: usize) -> f32 {
        let b = b.min(self.body.len() - 1);
        self.body[a.min(b)].distance(self.body[b]) * RATE / b.saturating_sub(a).max(1) as f32
    }

    /// Candidate loops `(start, period)` in frames within `a..b`, best
    /// first: per start, the period whose end pose and velocity match its
    /// start's most closely.
    fn best_loops(&self, a: usize, b: usize) -> Vec<(usize, usize)> {
        let (pmin, pmax) = ((PERIOD_S.0 * RATE) as usize, (PERIOD_S.1 * RATE) as usize);
        let mut scored = Vec::new();
        for s in (a..b).step_by(2) {
            let costs: Vec<(f32, usize)> = (pmin..=pmax)
                .filter(|p| s + p + 1 < b)
                .map(|p| (self.mismatch(s, s + p), p))
                .collect();
            let Some(least) = costs.iter().map(|c| c.0).min_by(f32::total_cmp) else {
                continue;
            };
            if let Some(&(cost, p)) = costs.iter().find(|c| c.0 <= NEAR_BEST * least + 1e-6) {
                scored.push((cost, s, p));
            }
        }
        scored.sort_by(|x, y| x.0.total_cmp(&y.0));
        scored.into_iter().map(|(_, s, p)| (s, p)).collect()
    }

    /// How far the pose and body velocity at frame `j` are from frame
    /// `i`'s, in leg lengths.
    fn mismatch(&self, i: usize, j: usize) -> f32 {
        let pose = self.joints[i]
            .iter()
            .zip(&self.joints[j])
            .map(|(x, y)| x.distance_squared(*y))
            .sum::<f32>()
            / self.joints[i].len().max(1) as f32;
        let vel = |k: usize| self.body[k + 1] - self.body[k];
        let dv = (vel(i) - vel(j)).length() * RATE * VELOCITY_WEIGHT_S;
        (pose.sqrt() + dv) / self.leg
    }
}

/// Segment `seg` of `take` as a clip of its own: every track resampled at
/// [`RATE`] from its start, named after the take and the time range.
pub fn cut(take: &Clip, seg: &Segment, model: &Model) -> Result<Clip, Error> {
    let n = ((seg.end_s - seg.start_s) * RATE).round().max(1.0) as usize;
    let times: Vec<f32> = (0..=n).map(|k| k as f32 / RATE).collect();
    let tracks = take
        .tracks()
        .iter()
        .map(|tr| {
            let values = times
                .iter()
                .flat_map(|&t| {
                    let v = tr.sample(seg.start_s + t).to_array();
                    v.into_iter()
                        .take(tr.property().components())
                        .collect::<Vec<_>>()
                })
                .collect();
            Track::new(
                tr.joint(),
                tr.property(),
                Interpolation::Linear,
                times.clone(),
                values,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let name = format!("{} {:.2}–{:.2} s", take.name, seg.start_s, seg.end_s);
    Clip::new(name, tracks, &model.skeleton)
}

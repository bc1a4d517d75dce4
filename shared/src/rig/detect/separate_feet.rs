//! Step 6 of detection: a foot driven as a separate IK effector (it hangs
//! off the armature root, not off the shin) is paired with the chain that
//! carries it, in one of two ways:
//!
//! - **a tip that follows it**: a joint at least two segments below another
//!   limb's root whose origin stays nearest the foot's joints (mean over the
//!   samples, at most [`TRACK_DISTANCE`] × `H`): the leg is that chain, with
//!   the foot as ankle;
//! - **a shin that ends at it**: when the limb ends with a bone that has no
//!   joint at its far end (the shin is the rig's last leg bone), the
//!   foot rides at a fixed place in that last joint's frame (at most
//!   [`RIDE_DEVIATION`] × `H` away from it on average), beyond it as seen
//!   from its parent: the leg is hip..=that joint, then the foot itself.
//!
//! An IK solver keeps its effector exactly where the chain ends, so riding
//! is the test; "beyond" rejects a foot keyed at a fixed offset beside a
//! limb that merely swings with it.

use super::{Foot, Found, Survey, Verdict, TRACK_DISTANCE};
use crate::skeleton::JointIndex;
use glam::{Affine3A, Vec3};
use std::fmt::Write;

/// Largest mean distance (× `H`) by which a separate foot strays from one
/// place in the frame of the last joint of the limb that carries it. An IK
/// solver that reaches keeps the foot there exactly; a foot merely near a
/// limb moves about in its frame by much more.
pub const RIDE_DEVIATION: f32 = 0.02;

/// Least mean cosine between a limb's last bone (parent to last joint) and
/// the way on from its last joint to the foot it carries: the foot
/// continues the limb (a knee bent by 70° still passes), it does not sit
/// beside it.
pub const RIDE_ALONG: f32 = 0.3;

/// How a chain carries a separate foot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Carried {
    /// The joint's origin follows the foot: the chain ends at it.
    Tip,
    /// The joint is the limb's last, and its bone's far end (no joint)
    /// carries the foot: the chain ends with the foot.
    End,
}

/// A pairing of a separate foot with the chain that carries it.
struct Carrier {
    foot: usize,
    limb: usize,
    tip: JointIndex,
    /// How far the foot strays from where the chain holds it (model units).
    distance: f32,
    by: Carried,
}

/// Which feet and limbs are spoken for, and why a foot was refused.
struct Pairing {
    foot_done: Vec<bool>,
    limb_taken: Vec<bool>,
    refused: Vec<Option<String>>,
}

impl Survey<'_> {
    /// Pairs each too-short foot with the chain that carries it (see the
    /// module docs), replacing that limb's own leg unless that touches the
    /// ground more often. A limb that carries a foot loses its own short
    /// foot too: its shin came near the ground only because the foot did.
    pub(super) fn attach_separate_feet(
        &self,
        roots: &[JointIndex],
        legs: &mut Vec<(usize, f32, Found)>,
        short: Vec<Foot>,
        verdicts: &mut Vec<Verdict>,
    ) {
        let limit = TRACK_DISTANCE * self.motion.height;
        let mut carriers = Vec::new();
        let mut nearest: Vec<Option<(JointIndex, f32)>> = Vec::with_capacity(short.len());
        for (i, foot) in short.iter().enumerate() {
            let (found, near) = self.carriers(roots, i, foot);
            nearest.push(near);
            carriers.extend(found);
        }
        carriers.sort_by(|a, b| a.distance.total_cmp(&b.distance).then(a.foot.cmp(&b.foot)));
        let mut state = Pairing {
            foot_done: vec![false; short.len()],
            limb_taken: vec![false; roots.len()],
            refused: vec![None; short.len()],
        };
        for c in &carriers {
            self.take(c, roots, &short, legs, verdicts, &mut state);
        }
        for (i, foot) in short.iter().enumerate() {
            if state.foot_done[i] {
                continue;
            }
            verdicts.push(Verdict {
                limb: foot.limb,
                text: self.unpaired_reason(foot, nearest[i], state.refused[i].take(), limit),
                blocking: true,
            });
        }
        legs.sort_by_key(|(limb, _, _)| *limb);
    }

    /// Gives foot `c.foot` the chain of limb `c.limb` unless either is
    /// taken already or the limb keeps a foot of its own that touches the
    /// ground more often.
    fn take(
        &self,
        c: &Carrier,
        roots: &[JointIndex],
        short: &[Foot],
        legs: &mut Vec<(usize, f32, Found)>,
        verdicts: &mut Vec<Verdict>,
        state: &mut Pairing,
    ) {
        if state.foot_done[c.foot] || state.limb_taken[c.limb] {
            return;
        }
        let foot = &short[c.foot];
        let Some(mut chain) = self.model.skeleton.chain(roots[c.limb], c.tip) else {
            return;
        };
        if c.by == Carried::End {
            chain.push(foot.ankle);
        }
        let own = legs.iter().position(|(l, _, _)| *l == c.limb);
        let mut text = format!(
            "its chain carries the separate foot {}",
            self.name(foot.ankle)
        );
        let mut replaced = None;
        if let Some(k) = own {
            if legs[k].1 > foot.contact {
                state.refused[c.foot] = Some(format!(
                    "{} follows it but its limb has a foot of its own, {}",
                    self.name(c.tip),
                    self.name(legs[k].2.ankle)
                ));
                return;
            }
            replaced = Some(legs.remove(k).2.ankle);
        }
        for (k, other) in short.iter().enumerate() {
            if other.limb == c.limb && !state.foot_done[k] {
                state.foot_done[k] = true;
                replaced = Some(other.ankle);
            }
        }
        if let Some(r) = replaced {
            let _ = write!(
                text,
                " (its own lowest joint {} only follows that foot)",
                self.name(r)
            );
        }
        verdicts.retain(|v| v.limb != c.limb);
        verdicts.push(Verdict {
            limb: c.limb,
            text,
            blocking: false,
        });
        state.foot_done[c.foot] = true;
        state.limb_taken[c.limb] = true;
        legs.push((
            foot.limb,
            foot.contact,
            Found {
                chain: self.strip_fixed_head(chain),
                chain_tip: c.tip,
                ankle: foot.ankle,
            },
        ));
    }

    fn unpaired_reason(
        &self,
        foot: &Foot,
        nearest: Option<(JointIndex, f32)>,
        refused: Option<String>,
        limit: f32,
    ) -> String {
        let sk = &self.model.skeleton;
        let root = self.limb_root(foot.ankle);
        let segments = sk.depth(foot.ankle).saturating_sub(sk.depth(root)) + 1;
        let parent = sk.parent(root).map_or("-", |p| self.name(p));
        let why = match (refused, nearest) {
            (Some(r), _) => r,
            (None, Some((t, d))) => format!(
                "no chain's tip follows it: the nearest, {}, stays {d:.3} away on average (at most {limit:.3})",
                self.name(t)
            ),
            (None, None) => "no other limb has a chain of two segments to carry it".to_string(),
        };
        format!(
            "foot {} hangs only {segments} segment{} below the body joint {parent} (a leg needs two from hip to ankle), and {why}",
            self.name(foot.ankle),
            if segments == 1 { "" } else { "s" }
        )
    }

    fn limb_root(&self, j: JointIndex) -> JointIndex {
        self.limb_of[j as usize].unwrap_or(j)
    }

    /// The chains of the other limbs that may carry foot `i` (a tip within
    /// [`TRACK_DISTANCE`] × `H`, else a last joint it rides), and the
    /// nearest tip of all for messages.
    fn carriers(
        &self,
        roots: &[JointIndex],
        i: usize,
        foot: &Foot,
    ) -> (Vec<Carrier>, Option<(JointIndex, f32)>) {
        let sk = &self.model.skeleton;
        let limit = TRACK_DISTANCE * self.motion.height;
        let foot_joints = self.foot_joints(foot.ankle);
        let mut out = Vec::new();
        let mut nearest: Option<(JointIndex, f32)> = None;
        for (limb, &root) in roots.iter().enumerate() {
            if limb == foot.limb {
                continue;
            }
            let root_depth = sk.depth(root);
            let mut best: Option<(JointIndex, f32)> = None;
            for t in self.members(root) {
                if sk.depth(t) < root_depth + 2 {
                    continue;
                }
                let d = self.mean_distance(t, &foot_joints);
                if best.is_none_or(|(_, b)| d < b) {
                    best = Some((t, d));
                }
            }
            if let Some((t, d)) = best {
                if nearest.is_none_or(|(_, n)| d < n) {
                    nearest = Some((t, d));
                }
                if d <= limit {
                    out.push(Carrier {
                        foot: i,
                        limb,
                        tip: t,
                        distance: d,
                        by: Carried::Tip,
                    });
                    continue;
                }
            }
            out.extend(self.ridden_end(root, foot.ankle).map(|(t, d)| Carrier {
                foot: i,
                limb,
                tip: t,
                distance: d,
                by: Carried::End,
            }));
        }
        (out, nearest)
    }

    /// The last joint of the limb at `root` (a joint below the root with no
    /// children) that `foot` rides beyond, and how far the foot strays
    /// from its place in that joint's frame (see the module docs).
    fn ridden_end(&self, root: JointIndex, foot: JointIndex) -> Option<(JointIndex, f32)> {
        let sk = &self.model.skeleton;
        let limit = RIDE_DEVIATION * self.motion.height;
        self.members(root)
            .filter(|&t| t != root && sk.children(t).next().is_none())
            .filter_map(|t| {
                let (stray, along) = self.ride(t, foot)?;
                (stray <= limit && along >= RIDE_ALONG).then_some((t, stray))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// How `foot` rides in the frame of `t`: the clip-weighted mean
    /// distance (model units) between the foot and its mean place in that
    /// frame, and the mean cosine between the bone into `t` and the way
    /// on from `t` to the foot. `None` when `t` has no parent.
    fn ride(&self, t: JointIndex, foot: JointIndex) -> Option<(f32, f32)> {
        let sk = &self.model.skeleton;
        let parent = sk.parent(t)?;
        let mut pose = sk.rest_pose();
        let mut mats = vec![Affine3A::IDENTITY; sk.len()];
        let weighted = || {
            let samples = self.motion.samples.iter().enumerate();
            samples
                .filter(|(_, s)| s.weight > 0.0)
                .map(|(k, s)| (k, s.weight))
        };
        let mut place = Vec3::ZERO;
        let mut total = 0.0f32;
        for (s, w) in weighted() {
            self.matrices(s, &mut pose, &mut mats);
            let local = mats[t as usize]
                .inverse()
                .transform_point3(self.motion.position(s, foot));
            place += w * local;
            total += w;
        }
        if total.is_nan() || total <= 0.0 {
            return None;
        }
        place /= total;
        let (mut stray, mut along) = (0.0f32, 0.0f32);
        for (s, w) in weighted() {
            self.matrices(s, &mut pose, &mut mats);
            let (pt, pf) = (self.motion.position(s, t), self.motion.position(s, foot));
            stray += w * mats[t as usize].transform_point3(place).distance(pf);
            let bone = (pt - self.motion.position(s, parent)).normalize_or_zero();
            along += w * bone.dot((pf - pt).normalize_or_zero());
        }
        let (stray, along) = (stray / total, along / total);
        (stray.is_finite() && along.is_finite()).then_some((stray, along))
    }

    /// Clip-weighted mean over samples of the distance from `t` to the
    /// nearest of `joints`.
    fn mean_distance(&self, t: JointIndex, joints: &[JointIndex]) -> f32 {
        let mut sum = 0.0f32;
        for (s, sample) in self.motion.samples.iter().enumerate() {
            if sample.weight == 0.0 {
                continue;
            }
            let p = self.motion.position(s, t);
            let d = joints
                .iter()
                .map(|&f| p.distance(self.motion.position(s, f)))
                .fold(f32::INFINITY, f32::min);
            sum += sample.weight * d;
        }
        sum
    }
}

//! Finding the legs of an unknown model from its geometry and motion, so
//! nobody has to drag bones into slots (the original product's way).
//! Joint names never decide what is a leg (an arm named "leg" that never
//! reaches the ground is not one): they only name the legs (step 8) and
//! appear in messages.
//!
//! # Algorithm
//!
//! 1. **Sample** every clip at [`DetectOptions::samples_per_clip`] evenly
//!    spaced times (each clip weighs the same, however long), plus the
//!    rest pose. Per sample and joint keep the model-space position and
//!    the joint's **reach**: the lowest point of its own geometry (its
//!    skinned vertices by dominant weight, or its rigid meshes), or, for a
//!    joint without geometry, its origin.
//! 2. **Ground** = the median over samples of the lowest reach; **height**
//!    `H` = the highest mean joint height above it. Every threshold below
//!    is a fraction of `H`, so centimetre files (Fox) and metre files work
//!    alike. Once the body is known (step 3) both are measured again from
//!    the limbs alone, so a root joint left at the origin does not count
//!    as the floor.
//! 3. **Body**: a joint *branches* when at least two of its children carry
//!    sizeable subtrees (reaching at least [`SIZEABLE_BRANCH`] × `H` from
//!    it; toes, fingers and mesh helper nodes are smaller; in a model with
//!    geometry, a subtree that owns none, such as a pole target, does not
//!    count). Branching joints and their ancestors are the body; every
//!    other joint belongs to the **limb** hanging from the body joint
//!    above it. A limb's root is its hip (thigh, upper arm, coxa).
//! 4. **Contact**: a limb joint touches the ground in a sample when its
//!    reach is within [`DetectOptions::contact_band`] × `H` of the ground
//!    (geometry touches it), or [`DetectOptions::joint_band`] × `H` for a
//!    joint without geometry (a joint sits inside the foot, above the
//!    floor). Its contact fraction is the clip-weighted share of samples in
//!    which it does. Joints that touch in at least
//!    [`DetectOptions::min_contact`] of the samples and at least
//!    [`RELATIVE_CONTACT`] × the best joint's fraction are foot joints:
//!    a hand put down while sitting or dying in one clip of fourteen
//!    (RobotExpressive) stays far below. In a model with meshes, only
//!    joints with geometry at or below them can be foot joints: a bare
//!    control bone is not a foot.
//! 5. **Foot and ankle**: a limb with foot joints has one foot; its ankle
//!    is their lowest common ancestor (the heel and toe joints meet
//!    there). Without geometry a joint is a point: a lone contact joint
//!    with nothing bending below it, whose parent stands within
//!    [`POINT_TOE_ANKLE`] × the leg's length of the ground, is a toe and
//!    that parent the ankle (else it is a point foot, an insect's tip).
//!    The leg is hip..=ankle. A leading joint that never moves in
//!    any clip is a fixed offset (CMU's `LHipJoint`), not a hip: it is
//!    dropped while three joints remain.
//! 6. **Separate feet**: a foot fewer than two segments below the body
//!    (RobotExpressive's `FootL` hangs off the armature root) is an IK
//!    effector. It takes the chain of another limb that carries it: one
//!    whose tip, at least two segments below its root, stays nearest to
//!    the foot's joints (mean distance over the samples, at most
//!    [`TRACK_DISTANCE`] × `H`), the leg being that chain with the foot as
//!    ankle; else one whose last joint (a shin with no joint at its end)
//!    the foot rides at a fixed place beyond, the leg being that chain and
//!    then the foot (`detect/separate_feet.rs`). If that limb had a foot
//!    of its own that touches the ground no more often, the separate foot
//!    replaces it (the shin's tip was near the ground only because the
//!    foot is); one that touches more often keeps its limb. Pole targets
//!    and other helpers never touch the ground, so they are no feet.
//! 7. **Toe**: the ankle's child that moves relative to it and has foot
//!    joints at or below it, reaching lowest on average; else the ankle.
//!    Markers and foot size come from [`markers`] at the sample where the
//!    foot stands flat on the floor: touching it, with its sole most level
//!    (without a mesh: a clip sample where it touches, pitched most nearly
//!    as at rest).
//! 8. **Names**: sides come from the bones' own side words (`Left`,
//!    `.L`, `_r`, …, see [`side_words`](super::side_words)) when every leg
//!    has them and they split evenly, else from geometry in the facing
//!    frame (forward: where the feet point at rest; left: up × forward,
//!    +X for glTF's +Z-facing character); rows likewise from the hips'
//!    row words (`Front`, `Hind`, …) else front to back. Legs are paired
//!    left/right front to back and named `left`/`right`,
//!    `front_*`/`hind_*`, `front_*`/`mid_*`/`hind_*`, or
//!    `leg{k}_left`/`leg{k}_right` (`leg{k}` unpaired), in that order
//!    (`detect/arrange.rs`).
//! 9. **Ground height** (SPEC §0) = the clip-weighted median over samples
//!    of the lowest heel or toe-tip marker: the floor the feet stand on.
//!    SPEC's "lowest marker over all cycles" is the same on clean data,
//!    but real cycles sink feet through the floor for a few frames (see
//!    `Survey::ground_height`).
//!
//! Detection needs at least two legs: one leg is almost always a missed
//! one, so it is an error (a one-legged character can still be rigged
//! with a [`RigFile`](super::RigFile)). Every error lists the chains
//! considered and why each was or was not taken.

use super::markers::{self, FootJoints, FootMarkers, Skinning, MAX_FOOT_JOINTS};
use super::{Leg, Rig};
use crate::{pose, skeleton::JointIndex, Error, Model, Pose, Wrap};
use glam::{Affine3A, Vec3};
use std::fmt::Write;

mod arrange;
mod separate_feet;

pub use arrange::FACING_AGREEMENT;
pub use separate_feet::{RIDE_ALONG, RIDE_DEVIATION};

/// Most legs a rig may have (detected or from a file).
pub const MAX_LEGS: usize = 64;

/// A child subtree at least this far (× `H`) from its parent makes the
/// parent a branch point. Legs, spines, heads and tails are far longer;
/// a human toe is ~3 %, RobotExpressive's thigh mesh node ~10 %.
pub const SIZEABLE_BRANCH: f32 = 0.15;

/// A foot joint's contact fraction must also reach this share of the best
/// one's.
pub const RELATIVE_CONTACT: f32 = 0.4;

/// Largest mean distance (× `H`) between a separate foot and the tip of
/// the chain that carries it. RobotExpressive's shin tip stays 4–8 % from
/// its foot (its idle clips do not move the legs with the feet); the next
/// nearest joint, the knee, is at ~15 %.
pub const TRACK_DISTANCE: f32 = 0.1;

/// A later sample replaces an earlier one as the reference pose only if
/// its sole is more level by this fraction of the foot's length (1 % is
/// half a degree): among equally flat poses the first wins, which is the
/// rest pose when that stands flat.
pub const LEVEL_MARGIN: f32 = 0.01;

/// A foot within this distance (× `H`) of the feet's mean x is in the
/// middle, neither left nor right.
pub const CENTRE_BAND: f32 = 0.02;

/// A joint whose local rotation never turns more than this (radians) and
/// whose translation never shifts more than [`STILL_SHIFT`] × `H` does not
/// move.
const STILL_ANGLE: f32 = 1.0 * std::f32::consts::PI / 180.0;
const STILL_SHIFT: f32 = 0.002;

/// Without geometry, a lone contact joint's parent standing at most this
/// fraction of the leg's length above the ground is its ankle (step 5 of
/// the module docs): ankles stand a tenth to a quarter of a leg up, an
/// insect's tibia joint over half.
pub const POINT_TOE_ANKLE: f32 = 0.4;

/// Foot pitches (radians) this close count as equal when choosing a
/// mesh-less foot's reference sample.
const PITCH_MARGIN: f32 = 1.0 * std::f32::consts::PI / 180.0;

/// Most joint-samples kept in memory (each a position and a reach: 16 MB).
/// Long clip lists on big skeletons get fewer samples per clip, down to
/// [`MIN_SAMPLES_PER_CLIP`], then an evenly spaced subset of the clips.
const MAX_JOINT_SAMPLES: usize = 1 << 20;

/// Fewest samples per clip when memory is tight.
pub const MIN_SAMPLES_PER_CLIP: usize = 4;

/// Most samples per clip accepted in [`DetectOptions`].
pub const MAX_SAMPLES_PER_CLIP: usize = 1024;

/// Most chains an error message lists.
const MAX_LISTED: usize = 16;

/// Knobs of [`detect_with`]; the defaults are what [`detect`] and
/// [`RigFile::resolve`](super::RigFile::resolve) use.
#[derive(Clone, Debug, PartialEq)]
pub struct DetectOptions {
    /// Samples per clip (default 48; the original product sampled cycles
    /// at 50 per loop).
    pub samples_per_clip: usize,
    /// Contact band above the ground, as a fraction of the character's
    /// height (default 0.025). Soles and paw pads touch the ground; the
    /// lowest geometry of a shin or a dog's wrist stays ≥ 3.5 % above.
    pub contact_band: f32,
    /// Contact band for joints without geometry (motion capture), as a
    /// fraction of the character's height (default 0.08). A human ankle
    /// stands ~5 % of the height above its toe tips, a dog's paw joint 4 %
    /// above the floor; knees, hocks and wrists are at 17 % or more.
    pub joint_band: f32,
    /// Clip-weighted fraction of samples a foot joint must touch the
    /// ground in (default 0.2: a running foot is down ~30 % of its cycle,
    /// standing feet always).
    pub min_contact: f32,
}

impl Default for DetectOptions {
    fn default() -> Self {
        Self {
            samples_per_clip: 48,
            contact_band: 0.025,
            joint_band: 0.08,
            min_contact: 0.2,
        }
    }
}

impl DetectOptions {
    /// Checks every field; each error names the field and its range.
    pub fn validate(&self) -> Result<(), Error> {
        if !(MIN_SAMPLES_PER_CLIP..=MAX_SAMPLES_PER_CLIP).contains(&self.samples_per_clip) {
            return Err(Error::invalid(format!(
                "detect option samples_per_clip is {}; it must be in {MIN_SAMPLES_PER_CLIP}..={MAX_SAMPLES_PER_CLIP}",
                self.samples_per_clip
            )));
        }
        for (field, v) in [
            ("contact_band", self.contact_band),
            ("joint_band", self.joint_band),
        ] {
            if !(v > 0.0 && v <= 0.5) {
                return Err(Error::invalid(format!(
                    "detect option {field} is {v}; it must be in (0, 0.5] (a fraction of the character's height)"
                )));
            }
        }
        if !(self.min_contact > 0.0 && self.min_contact <= 1.0) {
            return Err(Error::invalid(format!(
                "detect option min_contact is {}; it must be in (0, 1]",
                self.min_contact
            )));
        }
        Ok(())
    }
}

/// Detects the legs with the default options (see the module docs).
pub fn detect(model: &Model) -> Result<Rig, Error> {
    detect_with(model, &DetectOptions::default())
}

/// Detects the legs (see the module docs).
///
/// Fails with [`Error::Invalid`] when the options are invalid, the model
/// is degenerate (no height, clips for another skeleton), or detection
/// cannot decide: fewer than two legs, a foot without a chain to carry
/// it, more than [`MAX_LEGS`]. The message lists every chain considered.
pub fn detect_with(model: &Model, options: &DetectOptions) -> Result<Rig, Error> {
    options.validate()?;
    let survey = Survey::new(model, options)?;
    let found = survey.find_legs()?;
    let mut placed = Vec::with_capacity(found.len());
    for f in found {
        let toe = survey.toe_for(f.ankle);
        let m = survey.foot_markers(f.ankle, toe, &f.chain)?;
        placed.push(Placed {
            position: survey.mean_position(f.ankle),
            leg: Leg {
                name: String::new(),
                hip: f.chain[0],
                chain_tip: f.chain_tip,
                chain: f.chain,
                ankle: f.ankle,
                toe,
                heel_offset: m.heel_offset,
                toe_tip_offset: m.toe_tip_offset,
                foot_length: m.foot_length,
                foot_width: m.foot_width,
            },
        });
    }
    let rest = rest_matrices(model);
    let legs: Vec<Leg> = placed.iter().map(|p| p.leg.clone()).collect();
    let facing = arrange::facing(&legs, &rest);
    let legs = arrange::arrange(placed, survey.height(), facing, &model.skeleton);
    let ground_height = survey.ground_height(&legs);
    Ok(Rig {
        legs,
        ground_height,
        groups: Vec::new(),
    })
}

/// One sampled instant: a clip time, or the rest pose.
#[derive(Clone, Copy, Debug)]
struct Sample {
    clip: Option<usize>,
    time: f32,
    /// Share in clip-weighted means (the rest pose weighs nothing when
    /// there are clips).
    weight: f32,
}

/// The sampled motion of every joint.
struct Motion {
    joints: usize,
    samples: Vec<Sample>,
    /// Sample-major: `positions[s * joints + j]`.
    positions: Vec<Vec3>,
    reach: Vec<f32>,
    /// Vertices each joint owns (the same in every sample).
    own_count: Vec<u32>,
    /// Lowest reach over all samples, per joint.
    lowest: Vec<f32>,
    /// Clip-weighted mean reach, per joint.
    mean_reach: Vec<f32>,
    moves: Vec<bool>,
    ground: f32,
    height: f32,
}

/// The samples to take: the rest pose, then `per_clip` per clip, within
/// [`MAX_JOINT_SAMPLES`].
fn plan(model: &Model, per_clip: usize) -> Vec<Sample> {
    let joints = model.skeleton.len().max(1);
    let budget = (MAX_JOINT_SAMPLES / joints).saturating_sub(1);
    let clips = model.clips.len();
    let mut samples = vec![Sample {
        clip: None,
        time: 0.0,
        weight: if clips == 0 { 1.0 } else { 0.0 },
    }];
    if clips == 0 {
        return samples;
    }
    let per_clip = per_clip
        .min(budget / clips)
        .max(MIN_SAMPLES_PER_CLIP)
        .min(budget.max(1));
    let used = (budget / per_clip).clamp(1, clips);
    let weight = 1.0 / (used * per_clip) as f32;
    for u in 0..used {
        let c = u * clips / used;
        let duration = model.clips[c].duration();
        for k in 0..per_clip {
            samples.push(Sample {
                clip: Some(c),
                time: duration * k as f32 / per_clip as f32,
                weight,
            });
        }
    }
    samples
}

/// Poses `pose` at a sample.
fn pose_at(model: &Model, sample: &Sample, pose: &mut Pose) {
    match sample.clip.and_then(|c| model.clips.get(c)) {
        Some(clip) => clip.sample(&model.skeleton, sample.time, Wrap::Loop, pose),
        None => pose.set_rest(&model.skeleton),
    }
}

/// Clips built for another skeleton would index past its joints.
fn check_clips(model: &Model) -> Result<(), Error> {
    let n = model.skeleton.len();
    for clip in &model.clips {
        if let Some(t) = clip.tracks().iter().find(|t| t.joint() as usize >= n) {
            return Err(Error::invalid(format!(
                "clip '{}' animates joint {} but the skeleton has {n} joints",
                clip.name,
                t.joint()
            )));
        }
    }
    Ok(())
}

/// How many vertices each joint owns (by dominant weight, or as a rigid
/// mesh): a joint's reach is its geometry's if it owns any, else its
/// origin's.
fn geometry_owners(model: &Model, rest: &[Affine3A]) -> Vec<u32> {
    let mut owns = vec![0u32; model.skeleton.len()];
    let mut skinning = Skinning::new(model);
    skinning.update(model, rest);
    skinning.for_each_vertex(model, rest, |j, _| {
        if let Some(o) = owns.get_mut(j as usize) {
            *o = o.saturating_add(1);
        }
    });
    owns
}

/// Model-space matrices of the skeleton's rest pose.
fn rest_matrices(model: &Model) -> Vec<Affine3A> {
    let sk = &model.skeleton;
    let mut m = vec![Affine3A::IDENTITY; sk.len()];
    pose::model_space(sk, sk.rest_pose().locals(), &mut m);
    m
}

/// Median of a non-empty list (upper median for even lengths).
fn median(values: &mut [f32]) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f32::total_cmp);
    *m
}

/// The value where the cumulative weight reaches half the total (values
/// sorted ascending, ties by order); `None` when empty.
fn weighted_median(values: &mut [(f32, f32)]) -> Option<f32> {
    values.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f32 = values.iter().map(|v| v.1).sum();
    let mut acc = 0.0;
    for &(v, w) in values.iter() {
        acc += w;
        if acc >= 0.5 * total {
            return Some(v);
        }
    }
    values.last().map(|v| v.0)
}

impl Motion {
    fn new(model: &Model, per_clip: usize) -> Result<Self, Error> {
        check_clips(model)?;
        let sk = &model.skeleton;
        let n = sk.len();
        let samples = plan(model, per_clip);
        let owns = geometry_owners(model, &rest_matrices(model));
        let mut positions = Vec::with_capacity(samples.len() * n);
        let mut reach = Vec::with_capacity(samples.len() * n);
        let mut pose = sk.rest_pose();
        let mut mats = vec![Affine3A::IDENTITY; n];
        let mut skinning = Skinning::new(model);
        let mut own_low = vec![f32::INFINITY; n];
        let mut still = Stillness::new(n);
        for sample in &samples {
            pose_at(model, sample, &mut pose);
            pose::model_space(sk, pose.locals(), &mut mats);
            skinning.update(model, &mats);
            own_low.fill(f32::INFINITY);
            skinning.for_each_vertex(model, &mats, |j, p| {
                if let Some(low) = own_low.get_mut(j as usize) {
                    *low = low.min(p.y);
                }
            });
            for (i, m) in mats.iter().enumerate() {
                let y = m.translation.y;
                let r = if owns[i] > 0 { y.min(own_low[i]) } else { y };
                positions.push(Vec3::from(m.translation));
                reach.push(r);
            }
            if sample.clip.is_some() {
                still.observe(&pose);
            }
        }
        let mut motion = Self {
            joints: n,
            samples,
            positions,
            reach,
            own_count: owns,
            lowest: Vec::new(),
            mean_reach: Vec::new(),
            moves: Vec::new(),
            ground: 0.0,
            height: 0.0,
        };
        motion.summarise();
        motion.set_level(|_| true)?;
        motion.moves = still.moves(motion.height * STILL_SHIFT);
        Ok(motion)
    }

    /// Per-joint lowest and mean reach.
    fn summarise(&mut self) {
        let n = self.joints;
        let mut mean_reach = vec![0.0f32; n];
        let mut lowest = vec![f32::INFINITY; n];
        for (s, sample) in self.samples.iter().enumerate() {
            for j in 0..n {
                let k = s * n + j;
                mean_reach[j] += sample.weight * self.reach[k];
                lowest[j] = lowest[j].min(self.reach[k]);
            }
        }
        self.lowest = lowest;
        self.mean_reach = mean_reach;
    }

    /// Ground = median over samples of the lowest reach among the joints
    /// `counts` accepts; height = highest mean joint height above it.
    fn set_level(&mut self, counts: impl Fn(usize) -> bool) -> Result<(), Error> {
        let n = self.joints;
        let mut lowest: Vec<f32> = (0..self.samples.len())
            .map(|s| {
                self.reach[s * n..(s + 1) * n]
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| counts(*j))
                    .map(|(_, &r)| r)
                    .fold(f32::INFINITY, f32::min)
            })
            .collect();
        let ground = median(&mut lowest);
        let mut mean_y = vec![0.0f32; n];
        for (s, sample) in self.samples.iter().enumerate() {
            for (j, y) in mean_y.iter_mut().enumerate() {
                *y += sample.weight * self.positions[s * n + j].y;
            }
        }
        let top = mean_y.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let height = top - ground;
        if !(height.is_finite() && ground.is_finite() && height > 0.0) {
            return Err(Error::invalid(
                "cannot detect legs: the character has no height (no joint stays above its lowest point)",
            ));
        }
        self.ground = ground;
        self.height = height;
        Ok(())
    }

    fn position(&self, s: usize, j: JointIndex) -> Vec3 {
        self.positions[s * self.joints + j as usize]
    }

    fn reach(&self, s: usize, j: JointIndex) -> f32 {
        self.reach[s * self.joints + j as usize]
    }
}

/// Tracks how far each joint's local transform strays from its first
/// sampled value.
struct Stillness {
    first: Vec<crate::Transform>,
    seen: bool,
    /// Smallest |cos(half angle)| seen: 1 = never turned.
    min_dot: Vec<f32>,
    max_shift: Vec<f32>,
}

impl Stillness {
    fn new(n: usize) -> Self {
        Self {
            first: Vec::with_capacity(n),
            seen: false,
            min_dot: vec![1.0; n],
            max_shift: vec![0.0; n],
        }
    }

    fn observe(&mut self, pose: &Pose) {
        if !self.seen {
            self.first.extend_from_slice(pose.locals());
            self.seen = true;
            return;
        }
        for (i, (a, b)) in self.first.iter().zip(pose.locals()).enumerate() {
            self.min_dot[i] = self.min_dot[i].min(a.rotation.dot(b.rotation).abs());
            self.max_shift[i] = self.max_shift[i].max(a.translation.distance(b.translation));
        }
    }

    fn moves(&self, shift: f32) -> Vec<bool> {
        let dot = (0.5 * STILL_ANGLE).cos();
        self.min_dot
            .iter()
            .zip(&self.max_shift)
            .map(|(&d, &s)| d < dot || s > shift)
            .collect()
    }
}

/// The sampled motion plus what detection derives from it: body, limbs,
/// contact. Shared with [`RigFile::resolve`](super::RigFile::resolve) so
/// that derived values equal detection's exactly.
pub(crate) struct Survey<'a> {
    model: &'a Model,
    motion: Motion,
    rest: Vec<Vec3>,
    /// Limb root of each non-body joint.
    limb_of: Vec<Option<JointIndex>>,
    contact: Vec<f32>,
    /// Whether a joint may be a foot joint: not body, and with geometry at
    /// or below it when the model has any.
    eligible: Vec<bool>,
    /// Contact fraction a foot joint needs.
    needed: f32,
    /// Contact band of each joint, absolute.
    bands: Vec<f32>,
    /// Contact band of geometry, absolute.
    geometry_band: f32,
}

/// A leg found by [`Survey::find_legs`], before markers and names.
struct Found {
    chain: Vec<JointIndex>,
    chain_tip: JointIndex,
    ankle: JointIndex,
}

/// A leg with its mean foot position, for naming.
struct Placed {
    leg: Leg,
    position: Vec3,
}

/// What became of one limb, for messages.
struct Verdict {
    limb: usize,
    text: String,
    /// A foot that no leg could take: detection cannot decide.
    blocking: bool,
}

/// A limb's foot: the lowest common ancestor of its contact joints.
struct Foot {
    limb: usize,
    ankle: JointIndex,
    /// Best contact fraction in the limb.
    contact: f32,
}

impl<'a> Survey<'a> {
    pub(crate) fn new(model: &'a Model, options: &DetectOptions) -> Result<Self, Error> {
        options.validate()?;
        let mut motion = Motion::new(model, options.samples_per_clip)?;
        let sk = &model.skeleton;
        let n = sk.len();
        let rest: Vec<Vec3> = rest_matrices(model)
            .iter()
            .map(|m| Vec3::from(m.translation))
            .collect();
        let body = body_joints(
            sk,
            &rest,
            SIZEABLE_BRANCH * motion.height,
            &motion.own_count,
        );
        // The floor is where the limbs end, not a root joint left at the
        // origin (Fox, RobotExpressive, the built-ins have one): with no
        // mesh the feet joints stand above it.
        if body.iter().any(|b| !b) {
            motion.set_level(|j| !body[j])?;
        }
        let mut limb_of = vec![None; n];
        for (i, j) in sk.joints().iter().enumerate() {
            if body[i] {
                continue;
            }
            limb_of[i] = match j.parent {
                Some(p) if !body[p as usize] => limb_of[p as usize],
                _ => Some(i as JointIndex),
            };
        }
        let band = options.contact_band * motion.height;
        let joint_band = options.joint_band * motion.height;
        let bands: Vec<f32> = motion
            .own_count
            .iter()
            .map(|&c| if c > 0 { band } else { joint_band })
            .collect();
        let mut contact = vec![0.0f32; n];
        for (s, sample) in motion.samples.iter().enumerate() {
            for (j, c) in contact.iter_mut().enumerate() {
                if motion.reach(s, j as JointIndex) - motion.ground <= bands[j] {
                    *c += sample.weight;
                }
            }
        }
        let eligible = eligible_feet(sk, &body, &motion.own_count);
        let best = (0..n)
            .filter(|&j| eligible[j])
            .map(|j| contact[j])
            .fold(0.0f32, f32::max);
        let needed = options.min_contact.max(RELATIVE_CONTACT * best);
        Ok(Self {
            model,
            motion,
            rest,
            limb_of,
            contact,
            eligible,
            needed,
            bands,
            geometry_band: band,
        })
    }

    pub(crate) fn height(&self) -> f32 {
        self.motion.height
    }

    fn is_foot_joint(&self, j: JointIndex) -> bool {
        let c = self.contact[j as usize];
        self.eligible[j as usize] && c > 0.0 && c >= self.needed
    }

    fn name(&self, j: JointIndex) -> &str {
        &self.model.skeleton.joint(j).name
    }

    /// Limb roots (hips) in joint order.
    fn limb_roots(&self) -> Vec<JointIndex> {
        (0..self.model.skeleton.len())
            .filter(|&j| self.limb_of[j] == Some(j as JointIndex))
            .map(|j| j as JointIndex)
            .collect()
    }

    /// The joint that comes nearest to being a foot, for messages: most
    /// contact, then lowest reach.
    fn representative(&self, root: JointIndex) -> JointIndex {
        let mut best = root;
        for j in self.members(root) {
            let key = |k: JointIndex| (self.contact[k as usize], -self.motion.lowest[k as usize]);
            let (a, b) = (key(j), key(best));
            if a.0 > b.0 || (a.0 == b.0 && a.1 > b.1) {
                best = j;
            }
        }
        best
    }

    fn members(&self, root: JointIndex) -> impl Iterator<Item = JointIndex> + '_ {
        (root as usize..self.model.skeleton.len())
            .filter(move |&j| self.limb_of[j] == Some(root))
            .map(|j| j as JointIndex)
    }

    /// The limb's foot, if any of its joints touch the ground enough.
    fn foot_of(&self, limb: usize, root: JointIndex) -> Option<Foot> {
        let sk = &self.model.skeleton;
        let mut ankle: Option<JointIndex> = None;
        let mut contact = 0.0f32;
        for j in self.members(root).filter(|&j| self.is_foot_joint(j)) {
            contact = contact.max(self.contact[j as usize]);
            ankle = Some(match ankle {
                None => j,
                Some(a) => common_ancestor(sk, a, j).unwrap_or(root),
            });
        }
        ankle.map(|ankle| Foot {
            limb,
            ankle: self.ankle_above_point_toe(root, ankle),
            contact,
        })
    }

    /// Without geometry a joint is a point: a lone contact joint with
    /// nothing bending below it whose parent stands low (within
    /// [`POINT_TOE_ANKLE`] × the leg's length of the ground while it
    /// touches) is the toe of a foot whose ankle is that parent, not a
    /// point foot: an insect's tibia joint stands far higher over its tip.
    fn ankle_above_point_toe(&self, root: JointIndex, ankle: JointIndex) -> JointIndex {
        let sk = &self.model.skeleton;
        let m = &self.motion;
        let meshless = m.own_count.iter().all(|&c| c == 0);
        let Some(parent) = sk.parent(ankle) else {
            return ankle;
        };
        let long_enough = sk.chain(root, parent).is_some_and(|c| c.len() >= 3);
        if !meshless || !long_enough || self.toe_for(ankle) != ankle {
            return ankle;
        }
        let leg: f32 = sk
            .chain(root, ankle)
            .unwrap_or_default()
            .windows(2)
            .map(|w| self.rest[w[0] as usize].distance(self.rest[w[1] as usize]))
            .sum();
        let (mut sum, mut weight) = (0.0f32, 0.0f32);
        for (s, sample) in m.samples.iter().enumerate() {
            if sample.weight > 0.0 && m.reach(s, ankle) - m.ground <= self.bands[ankle as usize] {
                sum += sample.weight * (m.position(s, parent).y - m.ground);
                weight += sample.weight;
            }
        }
        if weight > 0.0 && sum / weight <= POINT_TOE_ANKLE * leg {
            parent
        } else {
            ankle
        }
    }

    /// Legs from limbs (steps 3–6 of the module docs).
    fn find_legs(&self) -> Result<Vec<Found>, Error> {
        let sk = &self.model.skeleton;
        let roots = self.limb_roots();
        let mut verdicts: Vec<Verdict> = Vec::new();
        let mut legs: Vec<(usize, f32, Found)> = Vec::new();
        let mut short: Vec<Foot> = Vec::new();
        for (limb, &root) in roots.iter().enumerate() {
            let Some(foot) = self.foot_of(limb, root) else {
                verdicts.push(Verdict {
                    limb,
                    text: self.no_contact_reason(root),
                    blocking: false,
                });
                continue;
            };
            if sk.parent(root).is_none() {
                verdicts.push(Verdict {
                    limb,
                    text: format!(
                        "foot {} has no body above it: the skeleton never branches into two sizeable parts",
                        self.name(foot.ankle)
                    ),
                    blocking: true,
                });
                continue;
            }
            match sk.chain(root, foot.ankle) {
                Some(chain) if chain.len() >= 3 => legs.push((
                    limb,
                    foot.contact,
                    Found {
                        chain: self.strip_fixed_head(chain),
                        chain_tip: foot.ankle,
                        ankle: foot.ankle,
                    },
                )),
                _ => short.push(foot),
            }
        }
        self.attach_separate_feet(&roots, &mut legs, short, &mut verdicts);
        for (limb, _, f) in &legs {
            let text = if f.chain_tip == f.ankle {
                format!("a leg, {} to {}", self.name(f.chain[0]), self.name(f.ankle))
            } else {
                format!(
                    "a leg, {} to {}, with {} as a separate foot",
                    self.name(f.chain[0]),
                    self.name(f.chain_tip),
                    self.name(f.ankle)
                )
            };
            verdicts.push(Verdict {
                limb: *limb,
                text,
                blocking: false,
            });
        }
        verdicts.sort_by_key(|v| v.limb);
        self.judge(&roots, verdicts, legs)
    }

    /// The error, or the legs, once every limb has a verdict.
    fn judge(
        &self,
        roots: &[JointIndex],
        verdicts: Vec<Verdict>,
        legs: Vec<(usize, f32, Found)>,
    ) -> Result<Vec<Found>, Error> {
        let unpaired = verdicts.iter().filter(|v| v.blocking).count();
        let problem = if roots.is_empty() {
            Some(
                "the skeleton has no limbs (no joint branches into two sizeable parts)".to_string(),
            )
        } else if unpaired > 0 {
            Some(format!(
                "{unpaired} foot/feet could not be attached to a leg chain"
            ))
        } else if legs.len() < 2 {
            Some(format!(
                "found {} leg{}; detection needs at least two (a one-legged character needs a rig file)",
                legs.len(),
                if legs.len() == 1 { "" } else { "s" }
            ))
        } else if legs.len() > MAX_LEGS {
            Some(format!(
                "found {} legs, more than the limit of {MAX_LEGS}",
                legs.len()
            ))
        } else {
            None
        };
        if let Some(problem) = problem {
            return Err(Error::invalid(format!(
                "cannot detect the legs: {problem}; {}. Write a rig file to set the legs by hand",
                self.list(roots, &verdicts)
            )));
        }
        Ok(legs.into_iter().map(|(_, _, f)| f).collect())
    }

    /// "considered N chains: a → b (reason), …".
    fn list(&self, roots: &[JointIndex], verdicts: &[Verdict]) -> String {
        let mut s = format!(
            "considered {} chain{}",
            roots.len(),
            if roots.len() == 1 { "" } else { "s" }
        );
        for (i, v) in verdicts.iter().enumerate() {
            if i == MAX_LISTED {
                let _ = write!(s, ", and {} more", verdicts.len() - MAX_LISTED);
                break;
            }
            let root = roots[v.limb];
            let end = markers::toe_end(&self.model.skeleton, root);
            let label = if end == root {
                self.name(root).to_string()
            } else {
                format!("{} → {}", self.name(root), self.name(end))
            };
            let _ = write!(s, "{} {label} ({})", if i == 0 { ":" } else { "," }, v.text);
        }
        s
    }

    /// Why a limb has no foot: how close to the ground it comes, how often.
    fn no_contact_reason(&self, root: JointIndex) -> String {
        let rep = self.representative(root);
        let fraction = self.contact[rep as usize];
        let band = self.bands[rep as usize];
        if fraction == 0.0 {
            format!(
                "never within {band:.3} of the ground ({:.1} % of the character's height): its lowest joint, {}, comes no closer than {:.3}",
                100.0 * band / self.motion.height,
                self.name(rep),
                self.motion.lowest[rep as usize] - self.motion.ground
            )
        } else {
            format!(
                "within {band:.3} of the ground in only {:.0} % of the samples (at best, {}); a foot needs {:.0} %",
                100.0 * fraction,
                self.name(rep),
                100.0 * self.needed
            )
        }
    }

    /// Drops leading joints that never move while a later one does (fixed
    /// offset bones above the real hip), keeping at least three joints.
    fn strip_fixed_head(&self, mut chain: Vec<JointIndex>) -> Vec<JointIndex> {
        let moves = |j: &JointIndex| self.motion.moves[*j as usize];
        while chain.len() > 3 && !moves(&chain[0]) && chain[1..].iter().any(moves) {
            chain.remove(0);
        }
        chain
    }

    /// The ankle and the joints below it, at most [`MAX_FOOT_JOINTS`].
    fn foot_joints(&self, ankle: JointIndex) -> Vec<JointIndex> {
        markers::subtree(&self.model.skeleton, ankle)
            .iter()
            .enumerate()
            .filter(|(_, &inside)| inside)
            .map(|(j, _)| j as JointIndex)
            .take(MAX_FOOT_JOINTS)
            .collect()
    }

    /// Step 7: the ankle's child that bends, has foot joints at or below
    /// it and reaches lowest on average; else the ankle.
    pub(crate) fn toe_for(&self, ankle: JointIndex) -> JointIndex {
        let sk = &self.model.skeleton;
        let mut best: Option<(f32, JointIndex)> = None;
        for c in sk.children(ankle) {
            if !self.motion.moves[c as usize] {
                continue;
            }
            let below = markers::subtree(sk, c);
            let touches = below
                .iter()
                .enumerate()
                .any(|(j, &b)| b && self.is_foot_joint(j as JointIndex));
            let r = self.motion.mean_reach[c as usize];
            if touches && best.is_none_or(|(b, _)| r < b) {
                best = Some((r, c));
            }
        }
        best.map_or(ankle, |(_, c)| c)
    }

    /// The sample where the foot stands flat on the floor (the first of
    /// equals; the rest pose is sample 0). With geometry: among the samples
    /// where the foot's lowest vertex is within the contact band of the
    /// ground (all samples if it never is), the one whose sole is most
    /// level (see [`sole_tilt`]). "Where the foot is lowest" would not do:
    /// Fox's Run sinks its paws 2–4 cm through the floor, tilted. Without
    /// geometry: the clip sample where the foot's joints are collectively
    /// lowest (the rest pose counts only without clips: a BVH's rest pose
    /// hangs from the hips at the origin, its feet far below the floor).
    fn reference_sample(&self, ankle: JointIndex, toe: JointIndex) -> usize {
        let m = &self.motion;
        let sk = &self.model.skeleton;
        let inside = markers::subtree(sk, ankle);
        let has_geometry = (0..m.joints).any(|j| inside[j] && m.own_count[j] > 0);
        if has_geometry {
            if let Some(s) = self.flattest_sample(&inside, ankle, markers::toe_end(sk, toe)) {
                return s;
            }
        }
        self.joint_reference_sample(ankle, markers::toe_end(sk, toe))
    }

    /// Without geometry: the clip sample where the foot touches the ground
    /// (its lowest joint within its band; any sample if it never does)
    /// pitched most nearly as at rest (ankle to the toe's end), where
    /// skeletons stand their feet flat; among those within
    /// [`PITCH_MARGIN`] of each other, where its joints are collectively
    /// lowest (a point foot has no pitch). The rest pose itself is not a
    /// candidate while there are clips: a BVH's rest pose hangs from hips
    /// at the origin, its feet far below the floor.
    fn joint_reference_sample(&self, ankle: JointIndex, end: JointIndex) -> usize {
        let m = &self.motion;
        let joints = self.foot_joints(ankle);
        let pitch = |s: usize| {
            let v = m.position(s, end) - m.position(s, ankle);
            v.y.atan2(v.with_y(0.0).length())
        };
        let touching = |s: usize| {
            joints
                .iter()
                .any(|&j| m.reach(s, j) - m.ground <= self.bands[j as usize])
        };
        let rest = pitch(0);
        let weighted = |s: &usize| m.samples[*s].weight > 0.0;
        let any_touch = (0..m.samples.len()).filter(weighted).any(touching);
        let height = |s: usize| joints.iter().map(|&j| m.position(s, j).y).sum::<f32>();
        // (pitch off rest, joints' summed height, sample)
        let mut best: Option<(f32, f32, usize)> = None;
        for s in (0..m.samples.len()).filter(weighted) {
            if any_touch && !touching(s) {
                continue;
            }
            let (off, h) = ((pitch(s) - rest).abs(), height(s));
            let better = best.is_none_or(|(b, bh, _)| {
                off < b - PITCH_MARGIN || (off <= b + PITCH_MARGIN && h < bh)
            });
            if better {
                best = Some((off, h, s));
            }
        }
        best.map_or(0, |(_, _, s)| s)
    }

    /// See [`Survey::reference_sample`]; `None` when the foot owns no
    /// vertices after all.
    fn flattest_sample(
        &self,
        inside: &[bool],
        ankle: JointIndex,
        end: JointIndex,
    ) -> Option<usize> {
        let sk = &self.model.skeleton;
        let mut pose = sk.rest_pose();
        let mut mats = vec![Affine3A::IDENTITY; sk.len()];
        let mut skinning = Skinning::new(self.model);
        let mut verts: Vec<Vec3> = Vec::new();
        // (touching, tilt, sample): touching samples first, then level.
        let mut best: Option<(bool, f32, usize)> = None;
        for s in 0..self.motion.samples.len() {
            self.matrices(s, &mut pose, &mut mats);
            skinning.update(self.model, &mats);
            verts.clear();
            skinning.for_each_vertex_of(self.model, &mats, inside, |p| verts.push(p));
            let along = self.motion.position(s, end) - self.motion.position(s, ankle);
            let Some(sole) = sole_tilt(&verts, along) else {
                continue;
            };
            let touching = (sole.lowest - self.motion.ground).abs() <= self.geometry_band;
            let (tilt, margin) = (sole.tilt, LEVEL_MARGIN * sole.length);
            let better = match best {
                None => true,
                Some((t, b, _)) => (touching && !t) || (touching == t && tilt < b - margin),
            };
            if better {
                best = Some((touching, tilt, s));
            }
        }
        best.map(|(_, _, s)| s)
    }

    /// Model-space matrices at sample `s`.
    fn matrices(&self, s: usize, pose: &mut Pose, out: &mut [Affine3A]) {
        if let Some(sample) = self.motion.samples.get(s) {
            pose_at(self.model, sample, pose);
            pose::model_space(&self.model.skeleton, pose.locals(), out);
        }
    }

    /// Markers and foot size of a leg, measured at its reference sample.
    pub(crate) fn foot_markers(
        &self,
        ankle: JointIndex,
        toe: JointIndex,
        chain: &[JointIndex],
    ) -> Result<FootMarkers, Error> {
        let sk = &self.model.skeleton;
        let mut pose = sk.rest_pose();
        let mut mats = vec![Affine3A::IDENTITY; sk.len()];
        self.matrices(self.reference_sample(ankle, toe), &mut pose, &mut mats);
        let leg_length = chain
            .windows(2)
            .map(|w| self.rest[w[0] as usize].distance(self.rest[w[1] as usize]))
            .sum();
        markers::measure(
            self.model,
            &mats,
            FootJoints {
                ankle,
                toe,
                leg_length,
            },
            self.motion.ground,
        )
    }

    /// Clip-weighted mean position of a joint.
    fn mean_position(&self, j: JointIndex) -> Vec3 {
        self.motion
            .samples
            .iter()
            .enumerate()
            .map(|(s, sample)| sample.weight * self.motion.position(s, j))
            .sum()
    }

    /// SPEC §0's floor height, made robust: the clip-weighted median over
    /// samples of the lowest heel or toe-tip marker. SPEC's "lowest over
    /// all cycles" equals it when feet stand on a flat floor (the
    /// built-ins: within 4 mm), but real cycles push feet through the
    /// floor for a few frames (RobotExpressive's Running by 6 % of its
    /// height, Fox's Run by 7 %), which would put the floor there.
    pub(crate) fn ground_height(&self, legs: &[Leg]) -> f32 {
        let sk = &self.model.skeleton;
        let mut pose = sk.rest_pose();
        let mut mats = vec![Affine3A::IDENTITY; sk.len()];
        let mut lows = Vec::with_capacity(self.motion.samples.len());
        for (s, sample) in self.motion.samples.iter().enumerate() {
            if sample.weight == 0.0 {
                continue;
            }
            self.matrices(s, &mut pose, &mut mats);
            let mut lowest = f32::INFINITY;
            for leg in legs {
                let heel = mats[leg.ankle as usize].transform_point3(leg.heel_offset);
                let tip = mats[leg.toe as usize].transform_point3(leg.toe_tip_offset);
                lowest = lowest.min(heel.y).min(tip.y);
            }
            if lowest.is_finite() {
                lows.push((lowest, sample.weight));
            }
        }
        weighted_median(&mut lows).unwrap_or(self.motion.ground)
    }
}

/// A foot's sole at one sample, for choosing the reference pose.
struct Sole {
    /// Height of the lowest vertex.
    lowest: f32,
    /// Rear-to-front plus left-to-right height difference (see
    /// [`sole_tilt`]).
    tilt: f32,
    /// Extent along the foot.
    length: f32,
}

/// How far a foot's sole is from level: the lowest vertex of its rear
/// third against that of its front third (along the horizontal part of
/// `along`, +Z if that is too short), plus its left half against its right
/// half. `None` without vertices.
fn sole_tilt(verts: &[Vec3], along: Vec3) -> Option<Sole> {
    let h = along.with_y(0.0);
    let forward = if h.length() > 1e-6 {
        h.normalize_or(Vec3::Z)
    } else {
        Vec3::Z
    };
    let across = Vec3::Y.cross(forward);
    let range = |axis: Vec3| {
        verts
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
                let u = p.dot(axis);
                (lo.min(u), hi.max(u))
            })
    };
    let lowest_where = |keep: &dyn Fn(&Vec3) -> bool| {
        verts
            .iter()
            .filter(|p| keep(p))
            .map(|p| p.y)
            .fold(f32::INFINITY, f32::min)
    };
    let (u0, u1) = range(forward);
    let (w0, w1) = range(across);
    if !(u0.is_finite() && w0.is_finite()) {
        return None;
    }
    let third = (u1 - u0) / 3.0;
    let mid = 0.5 * (w0 + w1);
    let rear = lowest_where(&|p| p.dot(forward) <= u0 + third);
    let front = lowest_where(&|p| p.dot(forward) >= u1 - third);
    let left = lowest_where(&|p| p.dot(across) <= mid);
    let right = lowest_where(&|p| p.dot(across) >= mid);
    Some(Sole {
        lowest: lowest_where(&|_| true),
        tilt: (rear - front).abs() + (left - right).abs(),
        length: u1 - u0,
    })
}

/// Joints that branch into at least two sizeable subtrees, and their
/// ancestors (step 3 of the module docs).
/// In a model with geometry only subtrees that own some count: a helper
/// node (a knee's pole target, an IK control) is no limb however far it
/// reaches.
fn body_joints(sk: &crate::Skeleton, rest: &[Vec3], sizeable: f32, owns: &[u32]) -> Vec<bool> {
    let n = sk.len();
    let below = geometry_below(sk, owns);
    let any = below.iter().any(|&b| b);
    // extent[c]: how far c's subtree reaches from c's parent.
    let mut extent = vec![0.0f32; n];
    for d in 0..n {
        let mut child = d as JointIndex;
        while let Some(p) = sk.parent(child) {
            let e = rest[d].distance(rest[p as usize]);
            extent[child as usize] = extent[child as usize].max(e);
            child = p;
        }
    }
    let mut big_children = vec![0u32; n];
    for (c, j) in sk.joints().iter().enumerate() {
        if let Some(p) = j.parent {
            if extent[c] >= sizeable && (!any || below[c]) {
                big_children[p as usize] += 1;
            }
        }
    }
    let mut body: Vec<bool> = big_children.iter().map(|&k| k >= 2).collect();
    for j in (0..n).rev() {
        if body[j] {
            if let Some(p) = sk.parent(j as JointIndex) {
                body[p as usize] = true;
            }
        }
    }
    body
}

/// Limb joints that may be feet: with geometry at or below them when the
/// model has any geometry at all.
fn eligible_feet(sk: &crate::Skeleton, body: &[bool], owns: &[u32]) -> Vec<bool> {
    let below = geometry_below(sk, owns);
    let any = below.iter().any(|&b| b);
    (0..sk.len())
        .map(|j| !body[j] && (!any || below[j]))
        .collect()
}

/// Whether each joint or one below it owns geometry.
fn geometry_below(sk: &crate::Skeleton, owns: &[u32]) -> Vec<bool> {
    let mut below: Vec<bool> = owns.iter().map(|&c| c > 0).collect();
    for j in (0..sk.len()).rev() {
        if below[j] {
            if let Some(p) = sk.parent(j as JointIndex) {
                below[p as usize] = true;
            }
        }
    }
    below
}

/// Lowest common ancestor of two joints, `None` in different trees.
fn common_ancestor(sk: &crate::Skeleton, a: JointIndex, b: JointIndex) -> Option<JointIndex> {
    let (mut a, mut b) = (a, b);
    let (mut da, mut db) = (sk.depth(a), sk.depth(b));
    while da > db {
        a = sk.parent(a)?;
        da -= 1;
    }
    while db > da {
        b = sk.parent(b)?;
        db -= 1;
    }
    while a != b {
        a = sk.parent(a)?;
        b = sk.parent(b)?;
    }
    Some(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_are_validated() {
        assert!(DetectOptions::default().validate().is_ok());
        for bad in [
            DetectOptions {
                samples_per_clip: 1,
                ..Default::default()
            },
            DetectOptions {
                contact_band: f32::NAN,
                ..Default::default()
            },
            DetectOptions {
                min_contact: 0.0,
                ..Default::default()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }

    #[test]
    fn medians_pick_the_middle() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut []), 0.0);
        let mut w = [(5.0, 0.1), (1.0, 0.2), (2.0, 0.1), (9.0, 0.6)];
        assert_eq!(weighted_median(&mut w), Some(9.0));
        let mut w = [(5.0, 0.3), (1.0, 0.3), (2.0, 0.3)];
        assert_eq!(weighted_median(&mut w), Some(2.0));
        assert_eq!(weighted_median(&mut []), None);
    }
}

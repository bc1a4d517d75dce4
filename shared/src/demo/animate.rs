//! The frame loop: pose a character at every key of a loop (body first,
//! then each leg from its foot path), bake LINEAR tracks, and report the
//! clip's [`GaitTruth`].
//!
//! Keys are generated per *cycle key* `c` (0..n), the clip's key `k` being
//! `c - shift`: the phase shift only renumbers keys, so the shifted clip is
//! the same motion started elsewhere, and the jitter noise, drawn per cycle
//! key, is the same too. Key `n` repeats key 0 so every loop closes exactly.

use super::gait::{cycle_keys, Contact, FootPath, FootPose, StepShape};
use super::leg::LegRig;
use super::noise::{self, Jitter};
use super::solve::{Poser, Unreachable};
use super::{DemoOptions, GaitKind, GaitTruth, LegTiming};
use crate::{skeleton::JointIndex, Clip, Error, Interpolation, Property, Skeleton, Track};
use glam::Vec3;

/// A clip and its truth.
pub(super) struct Generated {
    pub clip: Clip,
    pub truth: GaitTruth,
}

/// What the loop needs to know about a character.
pub(super) struct Character<'a> {
    pub name: &'static str,
    pub skeleton: &'a Skeleton,
    pub legs: &'a [LegRig],
    /// The root joint: it gets the root-motion translation track.
    pub root: JointIndex,
    /// The joint whose translation carries the body's bob and sway; it
    /// always gets a translation track.
    pub body: JointIndex,
    pub options: &'a DemoOptions,
}

/// One leg's part in a cycle.
#[derive(Clone, Copy, Debug)]
pub(super) struct LegGait {
    /// Cycle phase of this leg's heel strike (rounded to a key).
    pub offset: f32,
    pub contact: Contact,
    pub shape: StepShape,
    /// Lateral position of the ankle while planted.
    pub x: f32,
    /// Forward position of the ankle at mid-stance (flat), relative to the
    /// character origin; places the stance under the hip.
    pub center_z: f32,
}

/// A walk or run loop.
pub(super) struct CycleSpec<'a> {
    pub name: &'a str,
    /// Natural period; the clip's is this rounded to whole keys.
    pub period_s: f32,
    pub speed_mps: f32,
    /// Same order as the character's legs.
    pub legs: Vec<LegGait>,
}

/// The phase shift in whole keys of an `n`-key loop.
fn shift_keys(options: &DemoOptions, n: u32) -> u32 {
    ((options.phase_shift.rem_euclid(1.0) * n as f32).round() as u32) % n
}

fn unreachable(ch: &Character, clip: &str, leg: &LegRig, key: u32, e: Unreachable) -> Error {
    Error::invalid(format!(
        "demo '{}' clip '{clip}': leg '{}' cannot reach its foot target at cycle key {key} \
         (hip to ankle {:.4} m, reach {:.4}..{:.4} m); the demo's proportions are inconsistent",
        ch.name, leg.name, e.distance, e.min, e.max
    ))
}

/// Generates a walk or run cycle. `body` poses everything but the legs for
/// a cycle phase in [0, 1) (0 = the first leg's heel strike).
pub(super) fn cycle(
    ch: &Character,
    spec: &CycleSpec,
    body: impl Fn(&mut Poser, f32),
) -> Result<Generated, Error> {
    if spec.legs.len() != ch.legs.len() {
        return Err(Error::invalid(format!(
            "demo '{}' clip '{}': {} leg gaits for {} legs",
            ch.name,
            spec.name,
            spec.legs.len(),
            ch.legs.len()
        )));
    }
    let n = cycle_keys(spec.name, spec.period_s, ch.options.fps)?;
    let duration = n as f32 / ch.options.fps;
    let stride = spec.speed_mps * duration;
    let mut plans = Vec::with_capacity(spec.legs.len());
    for (rig, g) in ch.legs.iter().zip(&spec.legs) {
        let keyed = g.contact.on_keys(n, spec.name)?;
        let offset = ((g.offset.rem_euclid(1.0) * n as f32).round() as u32) % n;
        let path = FootPath::new(
            rig.geometry,
            g.shape,
            keyed.fractions(),
            stride,
            (g.x, g.center_z),
        );
        plans.push((offset, keyed, path));
    }
    let jitter = Jitter::new(ch.options.seed, ch.options.jitter_m);
    let clip = bake(ch, spec.name, n, spec.speed_mps, |poser, key| {
        body(poser, key as f32 / n as f32);
        for (i, (rig, (offset, _, path))) in ch.legs.iter().zip(&plans).enumerate() {
            let u = ((key + n - offset) % n) as f32 / n as f32;
            let mut foot = path.at(u);
            foot.ankle += jitter.offset(noise::stream(&[ch.name, spec.name], i), key);
            rig.pose(poser, &foot)
                .map_err(|e| unreachable(ch, spec.name, rig, key, e))?;
        }
        Ok(())
    })?;
    // A cycle key happens at clip fraction (key - shift) / n.
    let shift = shift_keys(ch.options, n);
    let at = |key: u32| ((key % n + n - shift) % n) as f32 / n as f32;
    let legs = plans
        .iter()
        .map(|(offset, k, _)| LegTiming {
            heel_strike: at(*offset),
            toe_strike: at(offset + k.toe_strike),
            heel_lift: at(offset + k.heel_lift),
            toe_lift: at(offset + k.toe_lift),
        })
        .collect();
    Ok(Generated {
        truth: GaitTruth {
            clip: spec.name.into(),
            kind: GaitKind::Cycle,
            duration_s: clip.duration(),
            speed_mps: spec.speed_mps,
            direction: Vec3::Z,
            legs,
        },
        clip,
    })
}

/// Generates a standing loop of about `period_s`: every foot stays planted
/// flat with its heel marker at `heels[leg]`, while `body` moves the rest.
pub(super) fn idle(
    ch: &Character,
    name: &str,
    period_s: f32,
    heels: &[Vec3],
    body: impl Fn(&mut Poser, f32),
) -> Result<Generated, Error> {
    if heels.len() != ch.legs.len() {
        return Err(Error::invalid(format!(
            "demo '{}' clip '{name}': {} stances for {} legs",
            ch.name,
            heels.len(),
            ch.legs.len()
        )));
    }
    let n = cycle_keys(name, period_s, ch.options.fps)?;
    let jitter = Jitter::new(ch.options.seed, ch.options.jitter_m);
    let clip = bake(ch, name, n, 0.0, |poser, key| {
        body(poser, key as f32 / n as f32);
        for (i, (rig, heel)) in ch.legs.iter().zip(heels).enumerate() {
            let mut foot = FootPose::planted(&rig.geometry, *heel);
            foot.ankle += jitter.offset(noise::stream(&[ch.name, name], i), key);
            rig.pose(poser, &foot)
                .map_err(|e| unreachable(ch, name, rig, key, e))?;
        }
        Ok(())
    })?;
    Ok(Generated {
        truth: GaitTruth {
            clip: name.into(),
            kind: GaitKind::Grounded,
            duration_s: clip.duration(),
            speed_mps: 0.0,
            direction: Vec3::ZERO,
            legs: Vec::new(),
        },
        clip,
    })
}

/// Poses keys `0..n` with `pose_key(poser, cycle_key)` and bakes the clip:
/// a LINEAR rotation track for every joint but the root, a translation
/// track for the body joint, and, with root motion, one for the root
/// carrying `speed * t` along +Z.
fn bake(
    ch: &Character,
    name: &str,
    n: u32,
    speed: f32,
    mut pose_key: impl FnMut(&mut Poser, u32) -> Result<(), Error>,
) -> Result<Clip, Error> {
    let (sk, fps) = (ch.skeleton, ch.options.fps);
    let shift = shift_keys(ch.options, n);
    let mut poser = Poser::new(sk);
    let mut frames = Vec::with_capacity(n as usize + 1);
    for k in 0..n {
        poser.reset();
        pose_key(&mut poser, (k + shift) % n)?;
        frames.push(poser.locals().to_vec());
    }
    frames.push(frames[0].clone());
    let times: Vec<f32> = (0..=n).map(|k| k as f32 / fps).collect();
    let linear = |joint: JointIndex, property, values| {
        Track::new(
            joint,
            property,
            Interpolation::Linear,
            times.clone(),
            values,
        )
    };
    let mut tracks = Vec::with_capacity(sk.len() + 1);
    for j in 0..sk.len() as JointIndex {
        if j == ch.root {
            continue;
        }
        let values = frames
            .iter()
            .flat_map(|f| {
                // Demo rotations stay well under 180°, so w > 0 already;
                // the canonical sign keeps neighbouring keys on one
                // hemisphere and the last key bit-equal to the first.
                let q = f[j as usize].rotation;
                let q = if q.w < 0.0 { -q } else { q };
                q.to_array()
            })
            .collect();
        tracks.push(linear(j, Property::Rotation, values)?);
    }
    let body = frames
        .iter()
        .flat_map(|f| f[ch.body as usize].translation.to_array())
        .collect();
    tracks.push(linear(ch.body, Property::Translation, body)?);
    if ch.options.root_motion {
        let rest = sk.joint(ch.root).rest.translation;
        let travel = times
            .iter()
            .flat_map(|t| (rest + Vec3::Z * (speed * t)).to_array())
            .collect();
        tracks.push(linear(ch.root, Property::Translation, travel)?);
    }
    Clip::new(name, tracks, sk)
}

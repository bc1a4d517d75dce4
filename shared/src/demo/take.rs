//! A motion-capture-like take made of a built-in's clips: each part
//! played for its time, one after another, at 60 keys a second, the
//! root's travel carried on across the loops and the joins (build the
//! character with `root_motion` for cycles that travel). Ground truth for
//! finding the locomotion in a take ([`crate::analysis::take`]).

use crate::{clip::Wrap, Clip, Error, Interpolation, Model, Property, Track, Transform};
use glam::Vec3;

/// Keys per second of the take.
const RATE: f32 = 60.0;

/// `parts` (clip name, seconds) of `model` as one clip named `name`.
pub fn take(model: &Model, name: &str, parts: &[(&str, f32)]) -> Result<Clip, Error> {
    let sk = &model.skeleton;
    let roots: Vec<usize> = (0..sk.len())
        .filter(|&j| sk.joints()[j].parent.is_none())
        .collect();
    let mut keys: Vec<Vec<Transform>> = Vec::new();
    let mut carry = vec![Vec3::ZERO; roots.len()];
    for &(clip_name, seconds) in parts {
        let clip = model
            .clip(clip_name)
            .ok_or_else(|| Error::invalid(format!("no clip named '{clip_name}'")))?;
        let travel: Vec<Vec3> = roots.iter().map(|&r| loop_travel(model, clip, r)).collect();
        let start = keys.len();
        let mut pose = sk.rest_pose();
        for k in 0..(seconds * RATE) as usize {
            // Wrapping restarts a root-motion clip's travel: add a loop's
            // worth per wrap (computed once, so both agree on the wraps).
            let loops = (k as f32 / RATE / clip.duration().max(1e-6)).floor();
            clip.sample(
                sk,
                k as f32 / RATE - loops * clip.duration(),
                Wrap::Clamp,
                &mut pose,
            );
            let mut locals = pose.locals().to_vec();
            for (i, &r) in roots.iter().enumerate() {
                locals[r].translation += carry[i] + travel[i] * loops;
            }
            keys.push(locals);
        }
        // The next part starts where this one's roots ended.
        if let (Some(first), Some(last)) = (keys.get(start), keys.last()) {
            for (i, &r) in roots.iter().enumerate() {
                carry[i] += (last[r].translation - first[r].translation).with_y(0.0);
            }
        }
    }
    tracks_of(model, name, &keys)
}

/// The horizontal travel of root joint `root` over one loop of `clip`.
fn loop_travel(model: &Model, clip: &Clip, root: usize) -> Vec3 {
    let sk = &model.skeleton;
    let mut pose = sk.rest_pose();
    clip.sample(sk, 0.0, Wrap::Clamp, &mut pose);
    let a = pose.locals()[root].translation;
    clip.sample(sk, clip.duration(), Wrap::Clamp, &mut pose);
    (pose.locals()[root].translation - a).with_y(0.0)
}

fn tracks_of(model: &Model, name: &str, keys: &[Vec<Transform>]) -> Result<Clip, Error> {
    let times: Vec<f32> = (0..keys.len()).map(|k| k as f32 / RATE).collect();
    let mut tracks = Vec::new();
    for j in 0..model.skeleton.len() {
        let track = |p, f: fn(&Transform) -> Vec<f32>| {
            let values = keys.iter().flat_map(|k| f(&k[j])).collect();
            Track::new(j as u16, p, Interpolation::Linear, times.clone(), values)
        };
        tracks.push(track(Property::Translation, |x| {
            x.translation.to_array().to_vec()
        })?);
        tracks.push(track(Property::Rotation, |x| {
            x.rotation.to_array().to_vec()
        })?);
    }
    Clip::new(name, tracks, &model.skeleton)
}

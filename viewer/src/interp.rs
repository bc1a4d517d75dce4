//! Streamed characters are drawn a little in the past, between the two
//! server frames around the render time, so that they move smoothly
//! whatever the jitter of the network: a [`Clock`] that runs at the
//! server's tick rate a few ticks behind the newest frame, and per
//! character a short [`Track`] of states to interpolate between.

use footfall::wire::CharacterFrame;
use std::collections::{BTreeMap, VecDeque};

/// How far behind the newest frame the render time runs, in ticks
/// (100 ms at 60 Hz): a frame may come late by this much before a
/// character stalls.
pub const DELAY_TICKS: f64 = 6.0;

/// States kept per character (well over the delay).
const KEEP: usize = 24;

/// The render time, in server ticks (fractional).
#[derive(Clone, Copy, Debug, Default)]
pub struct Clock {
    now: Option<f64>,
}

impl Clock {
    /// Advances by `dt` seconds at `tick_hz`, steered gently (±10 %)
    /// towards `newest − DELAY_TICKS`; a gap of more than a second (a
    /// stall, a reconnect) jumps. Never runs past the newest tick.
    pub fn advance(&mut self, dt: f64, tick_hz: f64, newest: u64) -> f64 {
        let target = newest as f64 - DELAY_TICKS;
        let t = match self.now {
            Some(t) if (t - target).abs() < tick_hz => {
                let steer = ((target - t) * 0.05).clamp(-0.1, 0.1);
                t + dt * tick_hz * (1.0 + steer)
            }
            _ => target,
        };
        let t = t.min(newest as f64);
        self.now = Some(t);
        t
    }

    pub fn now(&self) -> Option<f64> {
        self.now
    }
}

/// One character's recent states, oldest first.
#[derive(Clone, Debug)]
pub struct Track {
    pub model: u32,
    states: VecDeque<(u64, CharacterFrame)>,
}

impl Track {
    pub fn new(model: u32) -> Self {
        Self {
            model,
            states: VecDeque::with_capacity(KEEP),
        }
    }

    /// Adds the state at `tick` (ignored if not newer than the last);
    /// returns the state it no longer needs (the oldest, or `state` itself
    /// if ignored) so its buffers can be reused.
    pub fn push(&mut self, tick: u64, state: CharacterFrame) -> Option<CharacterFrame> {
        if self.states.back().is_some_and(|(t, _)| *t >= tick) {
            return Some(state);
        }
        let old = if self.states.len() == KEEP {
            self.states.pop_front().map(|s| s.1)
        } else {
            None
        };
        self.states.push_back((tick, state));
        old
    }

    pub fn newest(&self) -> Option<&CharacterFrame> {
        self.states.back().map(|s| &s.1)
    }

    /// The state at render time `t` into `out`: interpolated between the
    /// two states around it, or the nearest one before the first or after
    /// the last. False if the track is empty.
    pub fn sample(&self, t: f64, out: &mut CharacterFrame) -> bool {
        let Some(last) = self.states.back() else {
            return false;
        };
        let i = self.states.partition_point(|(tick, _)| (*tick as f64) <= t);
        if i == 0 {
            copy(&self.states[0].1, out);
        } else if i == self.states.len() {
            copy(&last.1, out);
        } else {
            let (t0, a) = &self.states[i - 1];
            let (t1, b) = &self.states[i];
            let s = ((t - *t0 as f64) / (*t1 - *t0) as f64) as f32;
            lerp(a, b, s, out);
        }
        true
    }
}

/// `a` to `b` at `s` in [0, 1]: positions and translations linearly,
/// rotations by shortest-path slerp; the discrete parts (leg phases,
/// footprints) and the clock-like fields from the nearer one.
pub fn lerp(a: &CharacterFrame, b: &CharacterFrame, s: f32, out: &mut CharacterFrame) {
    copy(if s < 0.5 { a } else { b }, out);
    out.root_position = a.root_position.lerp(b.root_position, s);
    out.root_orientation = a.root_orientation.slerp(b.root_orientation, s);
    for ((o, x), y) in out.rotations.iter_mut().zip(&a.rotations).zip(&b.rotations) {
        *o = x.slerp(*y, s);
    }
    for ((o, x), y) in out
        .translations
        .iter_mut()
        .zip(&a.translations)
        .zip(&b.translations)
    {
        *o = x.lerp(*y, s);
    }
}

/// `src` into `dst`, reusing `dst`'s buffers (a derived `clone_from`
/// would allocate fresh ones: this runs per character per frame).
pub fn copy(src: &CharacterFrame, dst: &mut CharacterFrame) {
    dst.root_position = src.root_position;
    dst.root_orientation = src.root_orientation;
    dst.rotations.clone_from(&src.rotations);
    dst.translations.clone_from(&src.translations);
    dst.phase = src.phase;
    dst.cycle_duration = src.cycle_duration;
    dst.weights.clone_from(&src.weights);
    dst.legs.clone_from(&src.legs);
}

/// Every streamed character's track.
#[derive(Default)]
pub struct Tracks {
    pub tracks: BTreeMap<u32, Track>,
    pub newest_tick: Option<u64>,
    /// States the tracks let go of, for the decoder to fill again: a
    /// steady stream then allocates nothing per frame.
    pub spare: Vec<CharacterFrame>,
}

impl Tracks {
    pub fn push(&mut self, tick: u64, id: u32, model: u32, state: CharacterFrame) {
        let t = self.tracks.entry(id).or_insert_with(|| Track::new(model));
        if t.model != model {
            *t = Track::new(model);
        }
        if let Some(old) = t.push(tick, state) {
            self.spare.push(old);
        }
        self.newest_tick = Some(self.newest_tick.map_or(tick, |n| n.max(tick)));
    }

    pub fn remove(&mut self, id: u32) {
        self.tracks.remove(&id);
    }

    pub fn clear(&mut self) {
        self.tracks.clear();
        self.newest_tick = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};

    fn at(x: f32, yaw: f32) -> CharacterFrame {
        CharacterFrame {
            root_position: Vec3::new(x, 0.0, 0.0),
            root_orientation: Quat::from_rotation_y(yaw),
            rotations: vec![Quat::from_rotation_x(yaw)],
            translations: vec![Vec3::splat(x)],
            ..Default::default()
        }
    }

    #[test]
    fn samples_between_frames_and_holds_at_the_ends() {
        let mut t = Track::new(0);
        t.push(10, at(0.0, 0.0));
        t.push(12, at(2.0, 1.0));
        t.push(12, at(9.0, 0.0)); // not newer: ignored
        let mut out = CharacterFrame::default();
        assert!(t.sample(11.0, &mut out));
        assert!((out.root_position.x - 1.0).abs() < 1e-6);
        assert!(
            out.root_orientation
                .angle_between(Quat::from_rotation_y(0.5))
                < 1e-5
        );
        assert!(out.rotations[0].angle_between(Quat::from_rotation_x(0.5)) < 1e-5);
        assert!((out.translations[0] - Vec3::splat(1.0)).length() < 1e-6);
        t.sample(5.0, &mut out);
        assert_eq!(out.root_position.x, 0.0);
        t.sample(50.0, &mut out);
        assert_eq!(out.root_position.x, 2.0);
        assert!(!Track::new(0).sample(1.0, &mut out));
    }

    /// `copy` leaves nothing of the old state behind, whatever the sizes.
    #[test]
    fn copy_is_a_full_copy() {
        let mut dst = at(5.0, 2.0);
        dst.rotations.extend([Quat::IDENTITY; 3]);
        dst.weights = vec![1.0; 4];
        let src = at(1.0, 0.5);
        copy(&src, &mut dst);
        assert_eq!(dst, src);
    }

    #[test]
    fn the_clock_runs_behind_the_newest_tick_and_catches_up_gently() {
        let mut c = Clock::default();
        assert_eq!(c.advance(0.0, 60.0, 100), 100.0 - DELAY_TICKS);
        // Frames arriving on time: the clock keeps its distance.
        let mut newest = 100;
        for _ in 0..600 {
            newest += 1;
            c.advance(1.0 / 60.0, 60.0, newest);
        }
        // Measured just after a tick arrived and the clock then moved one
        // tick on: the delay less the tick it just advanced.
        let lag = newest as f64 - c.now().unwrap();
        assert!((lag - (DELAY_TICKS - 1.0)).abs() < 0.5, "lag {lag}");
        // A stall: the clock stops at the newest tick, never beyond.
        for _ in 0..30 {
            assert!(c.advance(1.0 / 60.0, 60.0, newest) <= newest as f64);
        }
        // A jump of minutes (a reconnect) is taken at once.
        assert_eq!(c.advance(0.016, 60.0, 100_000), 100_000.0 - DELAY_TICKS);
    }
}

//! The measurements of `footfall eval`, taken from the posed model after
//! each tick, never from what the solver says it did.
//!
//! Lengths are reported in millimetres *at a 0.9 m leg*
//! ([`crate::params::REFERENCE_LEG_LENGTH`]): a model's lengths are scaled
//! by `0.9 / leg length` first, so a fox authored 40 units tall and a
//! human in metres are held to the same bar, relative to their size.

use crate::{
    analysis::footbase,
    params::REFERENCE_LEG_LENGTH,
    solver::{Character, LegPhase, Locomotion},
    terrain::{Ground, Ray},
};
use glam::{Quat, Vec3};

use super::driver::UpField;

/// One row of results.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// Mean horizontal path length of the foot base over each planted
    /// phase.
    pub skate_mm: f32,
    /// Deepest heel or toe tip below the surface, at any time.
    pub penetration_mm: f32,
    /// Mean height of a planted foot base above the surface.
    pub float_mm: f32,
    /// RMS angle between every joint's solved and raw local rotation (the
    /// body's orientation counted as one more joint); only on flat ground
    /// at native speed.
    pub fidelity_deg: Option<f32>,
    /// Largest per-tick rotation change of any joint beyond the raw
    /// clips' own largest for that joint.
    pub pop_deg: f32,
    /// Ticks in which some leg could not reach its target, percent.
    pub reach_fail_pct: f32,
    /// Mean microseconds per character tick (0 when not timed).
    pub solve_us: f32,
    /// Planted phases measured, and ticks.
    pub planted_phases: usize,
    pub ticks: usize,
    /// Where the deepest penetration happened, to find what caused it.
    #[serde(skip)]
    pub deepest_at: Option<Where>,
    /// Where the longest planted slide happened.
    #[serde(skip)]
    pub skate_at: Option<Where>,
    /// The joint with the largest pop (the skeleton's length = the body)
    /// and the tick its largest change happened.
    #[serde(skip)]
    pub pop_at: Option<(usize, usize)>,
}

/// A tick (counted over all runs), a leg, and which point of the foot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Where {
    pub tick: usize,
    pub leg: usize,
    pub toe: bool,
    pub phase: LegPhase,
    pub cycle: f32,
    pub amount_mm: f32,
}

/// Accumulates [`Metrics`] over the ticks of one or more runs.
#[derive(Clone, Debug)]
pub struct Meter {
    mm: f32,
    fidelity: bool,
    legs: Vec<LegTrack>,
    skate_sum: f64,
    phases: usize,
    deepest: f32,
    float_sum: f64,
    float_n: usize,
    fid_sum: f64,
    fid_n: usize,
    /// Per joint (+ the body): previous solved and raw rotations, largest
    /// change of each.
    prev: Vec<(Quat, Quat)>,
    max_solved: Vec<f32>,
    /// Tick of each joint's largest solved change.
    max_solved_at: Vec<usize>,
    max_raw: Vec<f32>,
    has_prev: bool,
    fail_ticks: usize,
    ticks: usize,
    seconds: f64,
    deepest_at: Option<Where>,
    skate_max: f32,
    skate_at: Option<Where>,
}

#[derive(Clone, Copy, Debug, Default)]
struct LegTrack {
    /// While planted: last base position and the path length so far.
    planted: Option<(Vec3, f32)>,
}

impl Meter {
    /// A meter for characters of `loco`; `fidelity` when the scenario is
    /// one where the raw clip is the right answer.
    pub fn new(loco: &Locomotion, fidelity: bool) -> Self {
        let n = loco.model.skeleton.len() + 1;
        Self {
            mm: 1000.0 * REFERENCE_LEG_LENGTH / loco.leg_length.max(1e-6),
            fidelity,
            legs: vec![LegTrack::default(); loco.rig.legs.len()],
            skate_sum: 0.0,
            phases: 0,
            deepest: 0.0,
            float_sum: 0.0,
            float_n: 0,
            fid_sum: 0.0,
            fid_n: 0,
            prev: vec![(Quat::IDENTITY, Quat::IDENTITY); n],
            max_solved: vec![0.0; n],
            max_solved_at: vec![0; n],
            max_raw: vec![0.0; n],
            has_prev: false,
            fail_ticks: 0,
            ticks: 0,
            seconds: 0.0,
            deepest_at: None,
            skate_max: 0.0,
            skate_at: None,
        }
    }

    /// Starts a new run: the next tick has no previous one.
    pub fn restart(&mut self) {
        self.close_phases();
        self.has_prev = false;
    }

    fn close_phases(&mut self) {
        for t in &mut self.legs {
            if let Some((_, travel)) = t.planted.take() {
                self.skate_sum += travel as f64;
                self.phases += 1;
            }
        }
    }

    /// Measures `ch` after a tick that took `seconds`. `raw_orientation`
    /// is the orientation the game asked for (the body's departure from
    /// it counts against fidelity).
    pub fn record(
        &mut self,
        loco: &Locomotion,
        ch: &Character,
        raw_orientation: Quat,
        ground: &dyn Ground,
        up_field: UpField,
        seconds: f64,
    ) {
        self.ticks += 1;
        self.seconds += seconds;
        let l = loco.leg_length;
        let surface = |p: Vec3, up: Vec3| -> Option<f32> {
            let ray = Ray::new(p + up * 2.0 * l, -up, 4.0 * l);
            ground.raycast(&ray).map(|h| (p - h.point).dot(up))
        };
        let world = |v: Vec3| ch.root_position + ch.root_orientation * v;
        let mut failed = false;
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            let view = &ch.legs[i];
            failed |= view.reach_failed;
            let ms = &ch.model_space;
            let heel = world(ms.get(leg.ankle as usize).transform_point3(leg.heel_offset));
            let toe = world(
                ms.get(leg.toe as usize)
                    .transform_point3(leg.toe_tip_offset),
            );
            let up = up_field.at(heel);
            // How deep a point is inside the ground: below the surface
            // along up, but no deeper than the way out sideways (a toe
            // that touches a crate's front face is that far into it, not
            // as deep as the crate is tall).
            let depth = |p: Vec3| -> Option<f32> {
                let h = surface(p, up)?;
                if h >= 0.0 {
                    return Some(h);
                }
                let side = up.any_orthonormal_vector();
                let other = up.cross(side);
                let out = [side, -side, other, -other]
                    .into_iter()
                    .filter_map(|d| ground.raycast(&Ray::new(p, d, -h)).map(|hit| hit.distance))
                    .fold(-h, f32::min);
                Some(-out)
            };
            for (k, p) in [heel, toe].into_iter().enumerate() {
                if let Some(h) = depth(p) {
                    if -h > self.deepest {
                        self.deepest = -h;
                        self.deepest_at = Some(Where {
                            tick: self.ticks,
                            leg: i,
                            toe: k == 1,
                            phase: view.phase,
                            cycle: view.cycle,
                            amount_mm: -h * self.mm,
                        });
                    }
                }
            }
            let track = &mut self.legs[i];
            if view.phase == LegPhase::Planted {
                // The foot base (SPEC 2.6) with the stance foot vector
                // turned as the solved foot is turned from the raw one.
                let rot = crate::math::rotation_of;
                let turn = ch.root_orientation
                    * rot(ms.get(leg.ankle as usize))
                    * rot(ch.animated_space().get(leg.ankle as usize)).inverse();
                let foot = turn * ch.stance_foot(i);
                let k = crate::analysis::AnalysisOptions::default().balance_sharpness;
                // Which end is down is the animator's call: the balance of
                // the raw clip's foot (SPEC 2.5, heights in its own frame),
                // so on a slope a foot tilted to the ground is not read as
                // rolling onto its heel.
                let raw = ch.animated_space();
                let heel_a = raw
                    .get(leg.ankle as usize)
                    .transform_point3(leg.heel_offset);
                let toe_a = raw
                    .get(leg.toe as usize)
                    .transform_point3(leg.toe_tip_offset);
                let b = footbase::balance(heel_a, toe_a, leg.foot_length, k);
                let base = footbase::base(heel, toe, foot, b);
                if let Some(h) = surface(base, up) {
                    self.float_sum += h.max(0.0) as f64;
                    self.float_n += 1;
                }
                let travel = match track.planted {
                    Some((last, sum)) => {
                        let d = base - last;
                        sum + (d - up * d.dot(up)).length()
                    }
                    None => 0.0,
                };
                track.planted = Some((base, travel));
                if travel > self.skate_max {
                    self.skate_max = travel;
                    self.skate_at = Some(Where {
                        tick: self.ticks,
                        leg: i,
                        toe: b > 0.5,
                        phase: view.phase,
                        cycle: view.cycle,
                        amount_mm: travel * self.mm,
                    });
                }
            } else if let Some((_, travel)) = track.planted.take() {
                self.skate_sum += travel as f64;
                self.phases += 1;
            }
        }
        if failed {
            self.fail_ticks += 1;
        }

        // Rotations: every joint's local rotation, and the body.
        let solved = ch.pose.locals();
        let raw = ch.animated().locals();
        let n = solved.len();
        for j in 0..=n {
            let (s, r) = if j < n {
                (solved[j].rotation, raw[j].rotation)
            } else {
                (ch.root_orientation, raw_orientation)
            };
            if self.fidelity {
                let a = s.angle_between(r);
                self.fid_sum += (a * a) as f64;
                self.fid_n += 1;
            }
            if self.has_prev {
                let (ps, pr) = self.prev[j];
                let change = s.angle_between(ps);
                if change > self.max_solved[j] {
                    self.max_solved[j] = change;
                    self.max_solved_at[j] = self.ticks;
                }
                self.max_raw[j] = self.max_raw[j].max(r.angle_between(pr));
            }
            self.prev[j] = (s, r);
        }
        self.has_prev = true;
    }

    /// The results so far.
    pub fn finish(&mut self) -> Metrics {
        self.close_phases();
        let (pop, pop_joint) = self
            .max_solved
            .iter()
            .zip(&self.max_raw)
            .map(|(s, r)| (s - r).max(0.0))
            .enumerate()
            .fold((0.0f32, None), |(best, at), (j, p)| {
                if p > best {
                    (p, Some(j))
                } else {
                    (best, at)
                }
            });
        Metrics {
            skate_mm: (self.skate_sum / self.phases.max(1) as f64) as f32 * self.mm,
            penetration_mm: self.deepest.max(0.0) * self.mm,
            float_mm: (self.float_sum / self.float_n.max(1) as f64) as f32 * self.mm,
            fidelity_deg: self
                .fidelity
                .then(|| ((self.fid_sum / self.fid_n.max(1) as f64).sqrt() as f32).to_degrees()),
            pop_deg: pop.to_degrees(),
            reach_fail_pct: 100.0 * self.fail_ticks as f32 / self.ticks.max(1) as f32,
            solve_us: (self.seconds * 1e6 / self.ticks.max(1) as f64) as f32,
            planted_phases: self.phases,
            ticks: self.ticks,
            deepest_at: self.deepest_at,
            skate_at: self.skate_at,
            pop_at: pop_joint.map(|j| (j, self.max_solved_at[j])),
        }
    }
}

/// Limits a run should stay within: the acceptance bars the project holds
/// the solver to (lengths in mm at a 0.9 m leg, like [`Metrics`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bars {
    pub skate_mm: f32,
    pub penetration_mm: f32,
    pub float_mm: f32,
    /// Checked only where fidelity applies (flat ground, native speed).
    pub fidelity_deg: f32,
    pub reach_fail_pct: f32,
}

impl Default for Bars {
    fn default() -> Self {
        Self {
            skate_mm: 1.0,
            penetration_mm: 5.0,
            float_mm: 5.0,
            fidelity_deg: 1.0,
            reach_fail_pct: 1.0,
        }
    }
}

impl Metrics {
    /// What exceeds `bars`, one line each ("skate 1.234 mm > 1"); empty
    /// when every bar is met. A value that is not a number never passes.
    pub fn violations(&self, bars: &Bars) -> Vec<String> {
        let within = |x: f32, bar: f32| x.partial_cmp(&bar).is_some_and(|o| o.is_le());
        let mut out = Vec::new();
        let mut check = |what: &str, x: f32, bar: f32, unit: &str| {
            if !within(x, bar) {
                out.push(format!("{what} {x:.3}{unit} > {bar}"));
            }
        };
        check("skate", self.skate_mm, bars.skate_mm, " mm");
        check(
            "penetration",
            self.penetration_mm,
            bars.penetration_mm,
            " mm",
        );
        check("float", self.float_mm, bars.float_mm, " mm");
        if let Some(f) = self.fidelity_deg {
            check("fidelity", f, bars.fidelity_deg, "°");
        }
        check(
            "reach failures",
            self.reach_fail_pct,
            bars.reach_fail_pct,
            " %",
        );
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics() -> Metrics {
        Metrics {
            skate_mm: 0.5,
            penetration_mm: 1.0,
            float_mm: 0.0,
            fidelity_deg: Some(0.3),
            pop_deg: 40.0,
            reach_fail_pct: 0.0,
            solve_us: 0.0,
            planted_phases: 10,
            ticks: 100,
            deepest_at: None,
            skate_at: None,
            pop_at: None,
        }
    }

    #[test]
    fn bars_name_what_exceeds_them_and_nan_never_passes() {
        let bars = Bars::default();
        assert!(metrics().violations(&bars).is_empty());
        let m = Metrics {
            skate_mm: 1.5,
            fidelity_deg: Some(f32::NAN),
            ..metrics()
        };
        let v = m.violations(&bars);
        assert_eq!(v.len(), 2, "{v:?}");
        assert!(v[0].starts_with("skate 1.500 mm > 1"), "{v:?}");
        assert!(v[1].starts_with("fidelity"), "{v:?}");
        // Fidelity only counts where it applies.
        let m = Metrics {
            fidelity_deg: None,
            ..metrics()
        };
        assert!(m.violations(&bars).is_empty());
    }
}

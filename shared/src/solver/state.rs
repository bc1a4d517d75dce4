//! One character's state between ticks, and what a tick produces.

use super::{blend_pose::BlendScratch, locomotion::Locomotion};
use crate::{blend::WeightSmoother, footstep::Footprint, Error, ModelSpace, Pose};
use glam::{Quat, Vec3};

/// What the game tells the solver each tick (SPEC 4.9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Input {
    /// Root position, world space: the point on the ground under the
    /// character.
    pub position: Vec3,
    /// Character space (+Y up, +Z forward) → world. Up may be any
    /// direction (a small planet).
    pub orientation: Quat,
    /// World velocity, m/s.
    pub velocity: Vec3,
    /// Turning rate about the character's up, rad/s (positive = left).
    pub angular_speed: f32,
    /// Seconds since the last tick.
    pub dt: f32,
}

impl Input {
    /// The input for a game that only has the character's transform:
    /// velocity and turning rate inferred from where it was `dt` seconds
    /// ago (`previous`) and where it is now. The turning rate is the turn
    /// about the current up; a change of up (walking round a planet) is
    /// not turning.
    pub fn from_transforms(previous: (Vec3, Quat), current: (Vec3, Quat), dt: f32) -> Self {
        let (p0, q0) = previous;
        let (p1, q1) = current;
        let (velocity, angular_speed) = if dt > 0.0 && dt.is_finite() {
            let up = (q1 * Vec3::Y).normalize_or(Vec3::Y);
            // Heading change about up: the forward axes projected on the
            // plane across up.
            let flat = |v: Vec3| (v - up * v.dot(up)).normalize_or_zero();
            let (f0, f1) = (flat(q0 * Vec3::Z), flat(q1 * Vec3::Z));
            let turn = if f0 == Vec3::ZERO || f1 == Vec3::ZERO {
                0.0
            } else {
                f0.cross(f1).dot(up).atan2(f0.dot(f1))
            };
            ((p1 - p0) / dt, turn / dt)
        } else {
            (Vec3::ZERO, 0.0)
        };
        Self {
            position: p1,
            orientation: q1,
            velocity,
            angular_speed,
            dt,
        }
    }
}

/// Where in its step a leg is (SPEC 4: from the key times).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegPhase {
    Planted,
    Lifting,
    Flight,
    Landing,
}

/// One leg after a tick: what the viewer draws and eval measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegView {
    pub phase: LegPhase,
    /// Leg cycle time from stance, `[0, 1)`.
    pub cycle: f32,
    /// Progress through the flight, 0 at liftoff to 1 at strike (0 when
    /// not in flight).
    pub progress: f32,
    /// The footprint the foot stands on (or last stood on), world space.
    pub footprint: Footprint,
    /// Where the foot is going (the predicted next footprint in flight).
    pub next: Footprint,
    /// Where the foot left from in this flight.
    pub previous: Footprint,
    /// The foot base's target this tick, world space.
    pub base_target: Vec3,
    /// The IK could not reach the target this tick.
    pub reach_failed: bool,
    /// Parked (SPEC 4.6): standing still although its cycle runs, because
    /// its next step would be too small.
    pub parked: bool,
}

/// One character: owned by the world, mutated only by [`super::tick`].
#[derive(Clone, Debug)]
pub struct Character {
    /// The solved pose (local transforms), written every tick.
    pub pose: Pose,
    /// Model-space (character-space) matrices of `pose`.
    pub model_space: ModelSpace,
    /// Where the model is placed this tick: character space → world,
    /// including any hip lowering.
    pub root_position: Vec3,
    pub root_orientation: Quat,
    /// Blend weights per motion (smoothed), see `Locomotion::motions`.
    pub weights: Vec<f32>,
    pub legs: Vec<LegView>,
    /// Shared normalised cycle time.
    pub phase: f32,
    pub cycle_duration: f32,
    pub(super) idle_time: f32,
    /// The game's weight per motion group (`Locomotion::motions.groups()`).
    pub(super) group_weights: Vec<f32>,
    pub(super) target: Vec<f32>,
    pub(super) smoother: WeightSmoother,
    pub(super) scratch: BlendScratch,
    pub(super) animated: Pose,
    pub(super) animated_space: ModelSpace,
    pub(super) chain_rot: Vec<Quat>,
    pub(super) chain_pos: Vec<Vec3>,
    /// Chain joint rotations (model space) as animated.
    pub(super) chain_ori: Vec<Quat>,
    /// Chain joint positions after the IK turns.
    pub(super) chain_new: Vec<Vec3>,
    /// Scratch for lifting a swinging foot out of the clip's floor
    /// (`floor_lift`): the chain's joints and the foot's ends, and each
    /// step's turns.
    pub(super) lift_points: Vec<Vec3>,
    pub(super) lift_turns: Vec<Vec3>,
    /// Per leg, this tick's blended heel → toe vector at stance.
    pub(super) leg_foot: Vec<Vec3>,
    /// Per leg: its length along the chain in this tick's animated pose.
    pub(super) chain_length: Vec<f32>,
    /// Per leg: its foot's ankle, heel and toe tip in this tick's animated
    /// pose.
    pub(super) foot_ends: Vec<super::foot_base::FootEnds>,
    /// Per leg (only two-segment legs use it), the side its knee bends to
    /// (kept between ticks: a knee the clip bends backwards turns round
    /// over a few).
    pub(super) knee_side: Vec<crate::ik::KneeSide>,
    /// Per leg, this tick's foot turn to the ground and ankle goal (world).
    pub(super) foot_turn: Vec<Quat>,
    pub(super) ankle_goal: Vec<Vec3>,
    /// Per leg, this tick's turn of the animated foot about its ankle out
    /// of the clip's floor (character space, [`crate::ik::foot_pitch`]).
    pub(super) foot_pitch: Vec<Quat>,
    /// Per leg, the footprint the body hugs and leans by.
    pub(super) feet: Vec<Vec3>,
    pub(super) lean: crate::body::Lean,
    /// Per leg: parked, but its needed step has grown (SPEC 4.6).
    pub(super) wants_step: Vec<bool>,
    /// Per leg: the cycle time its current step left the ground (the
    /// liftoff, or later for a step begun when un-parking mid-swing).
    pub(super) step_start: Vec<f32>,
    /// Per leg: let go of its footprint before its liftoff, because the
    /// leg could not reach it while the foot rolled off (see `footprints`).
    pub(super) released: Vec<bool>,
    /// Per leg, this tick: it may let go of its footprint early if its
    /// leg cannot reach it (rolling off, or planted behind the body).
    pub(super) may_let_go: Vec<bool>,
    /// Per leg: some weight was on a cycle last tick.
    pub(super) cycling: Vec<bool>,
    pub(super) last_velocity: Vec3,
    /// The ground's rise per unit of travel under the feet, last tick.
    pub(super) climb: f32,
    /// Hip lowering of the last tick (SPEC 4.5), along -up.
    pub(super) lowering: f32,
    pub(super) started: bool,
}

impl Character {
    /// The game's weights of the motion groups (SPEC 1: walking,
    /// sneaking, limping… as the asset's `Locomotion::motions.groups()`
    /// lists them), any scale; all weight starts on the first group. The
    /// blend fades to a change over the blend smoothing time, on one clock,
    /// so the feet stay in step. Fails when `weights` has not one entry
    /// per group or one is negative or not finite.
    pub fn set_group_weights(&mut self, weights: &[f32]) -> Result<(), Error> {
        if weights.len() != self.group_weights.len() {
            return Err(Error::invalid(format!(
                "{} group weights for {} motion groups",
                weights.len(),
                self.group_weights.len()
            )));
        }
        if let Some(w) = weights.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
            return Err(Error::invalid(format!(
                "a motion group weight must be finite and not negative, got {w}"
            )));
        }
        self.group_weights.copy_from_slice(weights);
        Ok(())
    }

    /// The motion groups' weights as last set.
    pub fn group_weights(&self) -> &[f32] {
        &self.group_weights
    }

    /// This tick's blended clips before grounding and IK: the pose the
    /// animator made, which `pose` departs from only where the terrain
    /// demands it (eval's fidelity compares the two; a viewer can show
    /// both).
    pub fn animated(&self) -> &Pose {
        &self.animated
    }

    /// How far (along -up, metres) this tick lowered the hips so every
    /// leg reaches its target (SPEC 4.5): zero when all reach as animated.
    pub fn hip_lowering(&self) -> f32 {
        self.lowering
    }

    /// Leg `leg`'s heel → toe vector at stance, blended over this tick's
    /// cycles (character space): what the foot base (SPEC 2.6) is measured
    /// with. Zero for a leg index out of range.
    pub fn stance_foot(&self, leg: usize) -> Vec3 {
        self.leg_foot.get(leg).copied().unwrap_or(Vec3::ZERO)
    }

    /// Model space of [`Character::animated`] (character space), with a
    /// swinging foot the clip dips under its own floor lifted out of it
    /// by its leg, as the solve starts from it (`solver::floor_lift`).
    pub fn animated_space(&self) -> &ModelSpace {
        &self.animated_space
    }

    /// A character of asset `loco`, standing (all weight on the grounded
    /// pose). Allocates its buffers here, once.
    pub fn new(loco: &Locomotion) -> Result<Self, Error> {
        let sk = &loco.model.skeleton;
        let n = loco.motions.len();
        let mut initial = vec![0.0; n];
        let g = loco.motions.grounded().unwrap_or(0);
        initial[g] = 1.0;
        let smoother = WeightSmoother::new(&initial, loco.params.blend_smoothing)?;
        let longest = loco
            .rig
            .legs
            .iter()
            .map(|l| l.chain.len())
            .max()
            .unwrap_or(0);
        let empty = Footprint {
            heel: Vec3::ZERO,
            toe: Vec3::ZERO,
            normal: Vec3::Y,
            orientation: Quat::IDENTITY,
        };
        Ok(Self {
            pose: sk.rest_pose(),
            model_space: ModelSpace::new(sk),
            root_position: Vec3::ZERO,
            root_orientation: Quat::IDENTITY,
            weights: initial.clone(),
            legs: vec![
                LegView {
                    phase: LegPhase::Planted,
                    cycle: 0.0,
                    progress: 0.0,
                    footprint: empty,
                    next: empty,
                    previous: empty,
                    base_target: Vec3::ZERO,
                    reach_failed: false,
                    parked: false,
                };
                loco.rig.legs.len()
            ],
            phase: 0.0,
            cycle_duration: 1.0,
            idle_time: 0.0,
            group_weights: (0..loco.motions.groups().len())
                .map(|g| if g == 0 { 1.0 } else { 0.0 })
                .collect(),
            target: initial,
            smoother,
            scratch: BlendScratch::new(loco),
            animated: sk.rest_pose(),
            animated_space: ModelSpace::new(sk),
            chain_rot: vec![Quat::IDENTITY; longest],
            chain_pos: vec![Vec3::ZERO; longest],
            chain_ori: vec![Quat::IDENTITY; longest],
            chain_new: vec![Vec3::ZERO; longest],
            lift_points: vec![Vec3::ZERO; longest + 2],
            lift_turns: vec![Vec3::ZERO; super::floor_lift::STEPS * longest],
            leg_foot: vec![Vec3::Z; loco.rig.legs.len()],
            chain_length: vec![0.0; loco.rig.legs.len()],
            foot_ends: vec![Default::default(); loco.rig.legs.len()],
            knee_side: vec![Default::default(); loco.rig.legs.len()],
            feet: vec![Vec3::ZERO; loco.rig.legs.len()],
            foot_turn: vec![Quat::IDENTITY; loco.rig.legs.len()],
            foot_pitch: vec![Quat::IDENTITY; loco.rig.legs.len()],
            ankle_goal: vec![Vec3::ZERO; loco.rig.legs.len()],
            lean: crate::body::Lean::default(),
            wants_step: vec![false; loco.rig.legs.len()],
            step_start: vec![0.0; loco.rig.legs.len()],
            released: vec![false; loco.rig.legs.len()],
            may_let_go: vec![false; loco.rig.legs.len()],
            cycling: vec![false; loco.rig.legs.len()],
            last_velocity: Vec3::ZERO,
            climb: 0.0,
            lowering: 0.0,
            started: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_from_successive_transforms() {
        let q0 = Quat::from_rotation_y(0.3);
        let q1 = Quat::from_rotation_y(0.35);
        let i = Input::from_transforms(
            (Vec3::new(1.0, 0.0, 2.0), q0),
            (Vec3::new(1.1, 0.0, 2.2), q1),
            0.1,
        );
        assert!((i.velocity - Vec3::new(1.0, 0.0, 2.0)).length() < 1e-5);
        // Turning left (positive about +Y) at 0.5 rad/s.
        assert!((i.angular_speed - 0.5).abs() < 1e-4, "{}", i.angular_speed);
        assert_eq!(
            (i.position, i.orientation, i.dt),
            (Vec3::new(1.1, 0.0, 2.2), q1, 0.1)
        );
        // Up tilting over a planet is not a turn.
        let tilt = Quat::from_rotation_x(0.05);
        let i = Input::from_transforms((Vec3::ZERO, Quat::IDENTITY), (Vec3::Z, tilt), 0.1);
        assert!(i.angular_speed.abs() < 1e-4, "{}", i.angular_speed);
        // No time: nothing inferred.
        let i = Input::from_transforms((Vec3::ZERO, q0), (Vec3::X, q1), 0.0);
        assert_eq!((i.velocity, i.angular_speed), (Vec3::ZERO, 0.0));
    }
}

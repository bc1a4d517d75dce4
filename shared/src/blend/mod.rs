//! Blending: SPEC §3, one concept per file.
//!
//! - [`interpolate`] (3.1): weights from the character's velocity by polar
//!   gradient band interpolation over the cycles' native velocities, the
//!   grounded pose at the origin.
//! - [`cycle_rules`] (3.2, defaults of 4.8): the run-time cycle duration
//!   and distance from the blended native timing, stretched to the actual
//!   speed and shortened for turning and accelerating.
//! - [`sync`] (3.3): a phase offset per cycle so that every leg's stance
//!   comes at one shared time, whichever foot each clip starts on.
//! - [`smoothing`] (3.4): weights follow their target with a time
//!   constant, frame-rate independently; cycle times are averaged on the
//!   circle.
//! - [`motion_set`]: a motion group's clips (cycles, optionally played
//!   backwards as SPEC 2.11 allows, and the grounded pose) as blend
//!   samples, tying the above together.
//!
//! Set-up (`new`) allocates; the per-tick calls (`weights`, `update`,
//! `cycle_duration`, `native_cycle`) write into caller-owned buffers and
//! allocate nothing. Nothing here panics on bad numbers: every function
//! documents what a NaN turns into.

pub mod cycle_rules;
pub mod interpolate;
pub mod motion_set;
pub mod smoothing;
pub mod sync;

pub use cycle_rules::{CycleRules, Motion, NativeCycle, RunCycle};
pub use interpolate::PolarGradientBands;
pub use motion_set::{BlendMotion, GroupSpec, MotionGroup, MotionSet, DEFAULT_GROUP};
pub use smoothing::{
    approach, smooth_cyclic, weighted_cyclic_mean, WeightSmoother, DEFAULT_BLEND_SMOOTHING_S,
};
pub use sync::{phase_offsets, shared_stance_time};

//! The per-character run-time solver (SPEC §4): [`Locomotion`] is the
//! shared, read-only setup of one character asset; [`Character`] is one
//! character's state; [`tick`] runs the steps in SPEC order and is the
//! only place that knows that order.

mod blend_pose;
mod cadence;
mod floor_lift;
mod foot_base;
mod foot_target;
mod footprints;
mod frame;
mod gait;
mod leg_ik;
mod locomotion;
mod posture;
mod reach;
mod state;
mod tick;

pub use foot_target::flight_path;
pub use locomotion::Locomotion;
pub use state::{Character, Input, LegPhase, LegView};
pub use tick::{animate, tick};

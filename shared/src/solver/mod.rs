//! The per-character run-time solver (SPEC §4): [`Locomotion`] is the
//! shared, read-only setup of one character asset; [`Character`] is one
//! character's state; [`tick`] runs the steps in SPEC order and is the
//! only place that knows that order.

mod blend_pose;
mod locomotion;
mod state;
mod tick;

pub use locomotion::Locomotion;
pub use state::{Character, Input, LegPhase, LegView};
pub use tick::{animate, flight_path, tick};

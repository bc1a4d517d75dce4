//! Inverse kinematics for legs (SPEC 4.5): bend a leg so its ankle meets
//! the target the footstep and step-path stages chose, keeping the
//! animator's pose as far as possible.

pub mod chain;
pub mod two_bone;

pub use chain::{solve_chain, ChainSolution};
pub use two_bone::{solve_two_bone, TwoBone, TwoBoneSolution};

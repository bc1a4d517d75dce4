//! Inverse kinematics for legs (SPEC 4.5): bend a leg so its ankle meets
//! the target the footstep and step-path stages chose, keeping the
//! animator's pose as far as possible.

pub mod caps;
pub mod chain;
pub mod foot_pitch;
pub mod hips;
pub mod lift;
pub mod two_bone;

pub use caps::{cap_displacement, cap_rotation};
pub use chain::{solve_chain, ChainSolution};
pub use foot_pitch::pitch_out_of_floor;
pub use hips::{hip_lowering, Reach};
pub use lift::least_turn_lift;
pub use two_bone::{solve_two_bone, solve_two_bone_sided, KneeSide, TwoBone, TwoBoneSolution};

//! Footsteps (SPEC 4.1–4.2, 4.6): where each foot will land next, and
//! planting it on the ground.

pub mod ground;
pub mod predict;

pub use ground::{ground_footprint, Footprint, Grounding, GroundingParams, LegReach};
pub use predict::{predict_footprint, Motion, Prediction};

//! # footfall-viewer
//!
//! What the browser viewer draws, prepared without touching WebGL so it can
//! be tested natively: interleaved vertex buffers for imported meshes and
//! the per-frame skinning palette (joint model matrix × inverse bind).

pub mod skinning;
pub mod vertex;

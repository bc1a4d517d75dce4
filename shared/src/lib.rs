//! # footfall
//!
//! Semi-procedural locomotion after Johansen (2009): analyse a few in-place
//! walk/run cycles offline, then at run time blend them by velocity, plant
//! every footprint on the real terrain and bend the legs with IK.
//!
//! This crate holds every algorithm and no I/O: it compiles to native and to
//! `wasm32-unknown-unknown`, and everything in it is deterministic.
//!
//! Modules follow the method (see `SPEC.md` beside the project):
//! - offline: [`skeleton`], [`pose`], [`clip`] (joints, local/model
//!   transforms, keyframe sampling); [`import`] (glTF/GLB, BVH) and
//!   [`export`] (GLB); [`rig`] (legs, detected from geometry or read from
//!   a rig file); [`analysis`] (SPEC §2, the cycle analysis of every clip);
//!   [`demo`] (built-in characters whose gaits we generate, with their
//!   ground truth); [`inspect`].
//! - run time: [`blend`] (SPEC §3), [`footstep`] (4.1–4.2), [`step_path`]
//!   (4.3), [`ik`] (4.4–4.5), [`body`] (4.7), [`params`] (4.8), on the
//!   [`terrain`] they stand on.
//! - around the solver: [`world`] (terrain presets, controllers, movers:
//!   the game the server and the browser both run).
//! - [`wire`]: the stream format the server sends poses in and the viewer
//!   decodes (quantisation, keyframes and deltas, control messages).
//! - [`math`]: cyclic time and projections.

pub mod analysis;
pub mod bake;
pub mod blend;
pub mod body;
pub mod clip;
pub mod demo;
mod error;
pub mod eval;
pub mod export;
pub mod footstep;
pub mod ik;
pub mod image;
pub mod import;
pub mod inspect;
pub mod math;
pub mod model;
pub mod params;
pub mod pose;
pub mod rig;
pub mod skeleton;
pub mod solver;
pub mod step_path;
pub mod terrain;
mod transform;
pub mod units;
pub mod wire;
pub mod world;

pub use clip::{Clip, Interpolation, Property, Track, Wrap};
pub use error::Error;
pub use model::{Attachment, Image, Material, Mesh, Model, Skin};
pub use pose::{model_space, ModelSpace, Pose};
pub use rig::{Leg, Rig};
pub use skeleton::{Joint, JointIndex, Skeleton};
pub use transform::Transform;

//! # footfall-viewer
//!
//! The browser viewer: it draws a world the server streams (or one it runs
//! itself with `?offline`) with WebGL2. Everything but the browser glue is
//! plain Rust, tested natively: the protocol client ([`stream`]), the
//! interpolation of streamed characters ([`interp`]), model assets
//! ([`assets`]), what to draw per frame ([`scene`]), the terrain's
//! triangles ([`ground`]), the footprint debug view ([`markers`]), the
//! network panel's figures ([`netstats`]), the orbit camera ([`camera`]),
//! keyboard and gamepad steering ([`controls`]), the in-browser world
//! ([`offline`]), the other debug views ([`views`]: flight paths
//! [`flight`], the blend graph [`blendgraph`], the cycle graph [`cycles`]),
//! dropped models and their analysis plots ([`upload`]),
//! and the GPU-side data ([`vertex`], [`skinning`]). The wasm entry point
//! and WebGL live in `web` (wasm32 only).

pub mod assets;
pub mod blendgraph;
pub mod camera;
pub mod controls;
pub mod cycles;
pub mod flight;
pub mod ground;
pub mod interp;
pub mod markers;
pub mod netstats;
pub mod offline;
pub mod own;
pub mod replay;
pub mod scene;
pub mod skinning;
pub mod stream;
pub mod upload;
pub mod vertex;
pub mod views;

#[cfg(target_arch = "wasm32")]
mod web;

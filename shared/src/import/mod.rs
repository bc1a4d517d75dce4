//! Files into a [`Model`](crate::Model): glTF 2.0 / GLB (with the `gltf`
//! crate) and BVH motion capture (our own parser).
//!
//! Importers never trust sizes in the file: every count is checked against
//! the bytes actually present before anything is allocated, and every
//! failure is a typed [`Error`](crate::Error) naming the culprit.

mod accessor;
pub(crate) use accessor::usize_of;
pub mod bvh;
mod decoded;
mod draco;
pub mod extensions;
pub mod gltf;
mod meshopt;

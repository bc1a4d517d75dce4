//! The library's one error type. Every variant says what was wrong and
//! where (which accessor, node, line…), so a user can fix their file.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// The file is not glTF/GLB at all, or its JSON or binary container is
    /// malformed (the gltf crate's message is kept).
    #[error("not a valid glTF/GLB file: {0}")]
    GltfFormat(String),
    /// The glTF is well-formed but an accessor cannot be read.
    #[error("glTF accessor {index}{name}: {reason}", name = fmt_name(.name))]
    Accessor {
        index: usize,
        name: Option<String>,
        reason: String,
    },
    /// A node's content is unusable (non-finite transform, bad hierarchy…).
    #[error("glTF node {index}{name}: {reason}", name = fmt_name(.name))]
    Node {
        index: usize,
        name: Option<String>,
        reason: String,
    },
    /// A buffer is missing, short, or refers to data we cannot load.
    #[error("glTF buffer {index}: {reason}")]
    Buffer { index: usize, reason: String },
    /// A buffer view is inconsistent, or its compressed stream does not
    /// decode.
    #[error("glTF buffer view {index}: {reason}")]
    BufferView { index: usize, reason: String },
    /// The file requires a glTF extension that changes what its skeleton,
    /// clips or data mean, and Footfall does not implement it.
    #[error("the file requires the glTF extension {0}, which Footfall does not support")]
    UnsupportedExtension(String),
    /// An embedded image cannot be decoded.
    #[error("image {index}: {reason}")]
    Image { index: usize, reason: String },
    /// An animation channel or sampler is inconsistent.
    #[error("glTF animation {index}{name}: {reason}", name = fmt_name(.name))]
    Animation {
        index: usize,
        name: Option<String>,
        reason: String,
    },
    /// A mesh primitive is inconsistent (attribute lengths, joint indices…).
    #[error("glTF mesh {index}{name}: {reason}", name = fmt_name(.name))]
    Mesh {
        index: usize,
        name: Option<String>,
        reason: String,
    },
    /// The file has no skin: nothing to animate as a character.
    #[error("the file has no skin (no skeleton to animate)")]
    NoSkin,
    /// The file has no animation that drives the skeleton.
    #[error("the file has no animation that drives its skeleton")]
    NoAnimation,
    /// A BVH file is malformed; `line` is 1-based.
    #[error("BVH line {line}: {reason}")]
    Bvh { line: usize, reason: String },
    /// A wire frame or control message (`wire`) is malformed; `at` is the
    /// byte offset in it where decoding stopped.
    #[error("wire data, byte {at}: {reason}")]
    Wire { at: usize, reason: String },
    /// Data handed to the library breaks an invariant.
    #[error("{0}")]
    Invalid(String),
}

fn fmt_name(name: &Option<String>) -> String {
    match name {
        Some(n) => format!(" ('{n}')"),
        None => String::new(),
    }
}

impl Error {
    pub(crate) fn invalid(msg: impl Into<String>) -> Self {
        Error::Invalid(msg.into())
    }
}

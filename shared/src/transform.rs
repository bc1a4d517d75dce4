//! A joint's local transform: translation, rotation, scale (glTF's TRS).

use glam::{Affine3A, Mat3A, Quat, Vec3, Vec3A};
use serde::{Deserialize, Serialize};

/// Translation, rotation and (possibly non-uniform) scale, applied as
/// `T * R * S` like a glTF node.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    pub fn from_translation_rotation(translation: Vec3, rotation: Quat) -> Self {
        Self {
            translation,
            rotation,
            scale: Vec3::ONE,
        }
    }

    /// The affine matrix `T * R * S`.
    #[inline]
    pub fn to_affine(&self) -> Affine3A {
        // Built directly rather than through `from_scale_rotation_translation`
        // to keep this inner-loop function branch-free.
        let m = Mat3A::from_quat(self.rotation);
        Affine3A {
            matrix3: Mat3A::from_cols(
                m.x_axis * self.scale.x,
                m.y_axis * self.scale.y,
                m.z_axis * self.scale.z,
            ),
            translation: Vec3A::from(self.translation),
        }
    }

    /// Decomposes an affine matrix. Exact for matrices built from TRS with
    /// positive scale; shear is lost.
    pub fn from_affine(m: &Affine3A) -> Self {
        let (scale, rotation, translation) = m.to_scale_rotation_translation();
        Self {
            translation,
            rotation: rotation.normalize(),
            scale,
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.translation.is_finite() && self.rotation.is_finite() && self.scale.is_finite()
    }
}

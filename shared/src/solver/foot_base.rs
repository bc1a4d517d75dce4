//! The animated foot at run time: its ankle, heel and toe tip, taken once
//! per tick from the animated pose, and its foot base (SPEC 2.6), the
//! point of the clip's foot that the analysis found standing still
//! through the roll.

use crate::{Leg, ModelSpace};
use glam::{Quat, Vec3};

/// The animated foot's ankle, heel and toe tip (character space). Every
/// stage of a tick reads them; [`tick`](super::tick) takes them once, after
/// the animated pose.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct FootEnds {
    pub(super) ankle: Vec3,
    pub(super) heel: Vec3,
    pub(super) toe: Vec3,
}

impl FootEnds {
    /// `leg`'s foot in the pose `ms`.
    #[inline]
    pub(super) fn of(ms: &ModelSpace, leg: &Leg) -> Self {
        let ankle = ms.get(leg.ankle as usize);
        Self {
            ankle: ankle.transform_point3(Vec3::ZERO),
            heel: ankle.transform_point3(leg.heel_offset),
            toe: ms
                .get(leg.toe as usize)
                .transform_point3(leg.toe_tip_offset),
        }
    }

    /// The point `p` of the foot turned by `pitch` about the ankle.
    #[inline]
    pub(super) fn turned(&self, pitch: Quat, p: Vec3) -> Vec3 {
        self.ankle + pitch * (p - self.ankle)
    }
}

/// The animated foot base (SPEC 2.6) in character space: the heel while
/// the heel is down, the toe shifted back by the stance foot vector while
/// the toe is, so it stays put through the roll as the analysis found.
/// `foot` is the blended heel → toe vector at stance (character space).
#[inline]
pub(super) fn animated_base(ends: &FootEnds, leg: &Leg, foot: Vec3) -> Vec3 {
    base_of(ends, leg, foot, |p| p)
}

/// [`animated_base`] of the foot turned by `pitch` about its ankle (the
/// balance stays the clip's).
#[inline]
pub(super) fn pitched_base(ends: &FootEnds, leg: &Leg, foot: Vec3, pitch: Quat) -> Vec3 {
    base_of(ends, leg, foot, |p| ends.turned(pitch, p))
}

/// The base of the animated foot with its ends moved by `turn`, weighed
/// by the balance of the ends as animated.
#[inline]
fn base_of(ends: &FootEnds, leg: &Leg, foot: Vec3, turn: impl Fn(Vec3) -> Vec3) -> Vec3 {
    let k = crate::analysis::AnalysisOptions::default().balance_sharpness;
    let b = crate::analysis::footbase::balance(ends.heel, ends.toe, leg.foot_length, k);
    crate::analysis::footbase::base(turn(ends.heel), turn(ends.toe), foot, b)
}

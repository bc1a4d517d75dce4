//! The animated foot base at run time (SPEC 2.6): the point of the clip's
//! foot that the analysis found standing still through the roll.

use glam::{Quat, Vec3};

/// The animated foot base (SPEC 2.6) in character space: the heel while
/// the heel is down, the toe shifted back by the stance foot vector while
/// the toe is, so it stays put through the roll as the analysis found.
/// `foot` is the blended heel → toe vector at stance (character space).
pub(super) fn animated_base(ms: &crate::ModelSpace, leg: &crate::Leg, foot: Vec3) -> Vec3 {
    base_of(ms, leg, foot, |p| p)
}

/// [`animated_base`] of the foot turned by `pitch` about its `ankle`
/// (the balance stays the clip's).
pub(super) fn pitched_base(
    ms: &crate::ModelSpace,
    leg: &crate::Leg,
    foot: Vec3,
    ankle: Vec3,
    pitch: Quat,
) -> Vec3 {
    base_of(ms, leg, foot, |p| ankle + pitch * (p - ankle))
}

/// The base of the animated foot with its ends moved by `turn`, weighed
/// by the balance of the ends as animated.
fn base_of(
    ms: &crate::ModelSpace,
    leg: &crate::Leg,
    foot: Vec3,
    turn: impl Fn(Vec3) -> Vec3,
) -> Vec3 {
    let heel = ms.get(leg.ankle as usize).transform_point3(leg.heel_offset);
    let toe = ms
        .get(leg.toe as usize)
        .transform_point3(leg.toe_tip_offset);
    let k = crate::analysis::AnalysisOptions::default().balance_sharpness;
    let b = crate::analysis::footbase::balance(heel, toe, leg.foot_length, k);
    crate::analysis::footbase::base(turn(heel), turn(toe), foot, b)
}

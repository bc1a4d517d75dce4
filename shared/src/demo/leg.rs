//! One leg of a demo character: its joints, how its chain is solved, its
//! foot geometry, and the [`LegTruth`] reported for it.

use super::gait::{FootGeometry, FootPose};
use super::solve::{Poser, TwoBone, Unreachable};
use super::LegTruth;
use crate::{skeleton::JointIndex, Error};
use glam::{Quat, Vec3};

/// How a leg's joints are found from a foot target.
#[derive(Clone, Debug)]
enum Chain {
    /// Two-bone solve of thigh and shin for the ankle; the foot and toe
    /// segments then take the roll's rotations. The biped's legs.
    Limb(TwoBone),
    /// Three segments to the ankle (the paw joint): the lowest one (the
    /// metatarsus, or metacarpus on a front leg) is set to the animated
    /// [`FootPose::lean`] angle hanging from the planted paw, which gives
    /// the hock (wrist); the upper two segments are solved for that.
    Digitigrade {
        ik: TwoBone,
        hock: JointIndex,
        hock_rest: Quat,
        /// Hock → ankle at rest, model space.
        metatarsus: Vec3,
    },
    /// An insect leg: the coxa yaws about the body's up axis towards the
    /// foot, then femur and tibia bend in that vertical plane, knee up.
    Insect {
        coxa: JointIndex,
        /// Horizontal unit direction from the coxa to the foot at rest, in
        /// the coxa's parent space: the yaw is measured from it.
        rest_dir: Vec3,
        rest_local: Quat,
        ik: TwoBone,
    },
}

/// A leg, ready to be posed from a [`FootPose`].
#[derive(Clone, Debug)]
pub(super) struct LegRig {
    pub name: String,
    pub hip: JointIndex,
    pub ankle: JointIndex,
    /// Equals `ankle` for point feet.
    pub toe: JointIndex,
    pub geometry: FootGeometry,
    chain: Chain,
    /// Where limb knees (elbows) point, character space.
    pole: Vec3,
    ankle_rest: Quat,
    toe_rest: Quat,
    foot_length: f32,
    foot_width: f32,
}

/// Model-space marker positions in the rest pose.
#[derive(Clone, Copy, Debug)]
pub(super) struct Markers {
    pub heel: Vec3,
    pub tip: Vec3,
}

/// Signed angle about +Y that turns horizontal direction `from` towards the
/// horizontal part of `to`.
fn yaw_between(from: Vec3, to: Vec3) -> f32 {
    (from.z * to.x - from.x * to.z).atan2(from.x * to.x + from.z * to.z)
}

impl LegRig {
    /// A limb `[hip, knee, ankle, toe]` whose knee points towards `pole`.
    /// The markers must lie on the ground (y = 0) in the rest pose: the
    /// gait paths assume the rest foot stands flat.
    pub(super) fn limb(
        rest: &Poser,
        name: &str,
        [hip, knee, ankle, toe]: [JointIndex; 4],
        markers: Markers,
        pole: Vec3,
        foot_width: f32,
    ) -> Result<Self, Error> {
        let ik = TwoBone::new(rest, hip, knee, ankle, pole)?;
        Self::with_foot(
            rest,
            name,
            [hip, ankle, toe],
            Chain::Limb(ik),
            markers,
            pole,
            foot_width,
        )
    }

    /// A digitigrade leg `[hip, knee, hock, ankle, toe]`: the knee (stifle
    /// or elbow) points towards `pole`.
    pub(super) fn digitigrade(
        rest: &Poser,
        name: &str,
        [hip, knee, hock, ankle, toe]: [JointIndex; 5],
        markers: Markers,
        pole: Vec3,
        foot_width: f32,
    ) -> Result<Self, Error> {
        let ik = TwoBone::new(rest, hip, knee, hock, pole)?;
        let (hock_pos, hock_rest) = rest.model(hock);
        let chain = Chain::Digitigrade {
            ik,
            hock,
            hock_rest,
            metatarsus: rest.model(ankle).0 - hock_pos,
        };
        Self::with_foot(
            rest,
            name,
            [hip, ankle, toe],
            chain,
            markers,
            pole,
            foot_width,
        )
    }

    fn with_foot(
        rest: &Poser,
        name: &str,
        [hip, ankle, toe]: [JointIndex; 3],
        chain: Chain,
        markers: Markers,
        pole: Vec3,
        foot_width: f32,
    ) -> Result<Self, Error> {
        let (ankle_pos, ankle_rest) = rest.model(ankle);
        let (toe_pos, toe_rest) = rest.model(toe);
        let geometry = FootGeometry {
            heel: markers.heel - ankle_pos,
            toe: toe_pos - ankle_pos,
            tip: markers.tip - toe_pos,
        };
        if markers.heel.y.abs() > 1e-5 || markers.tip.y.abs() > 1e-5 {
            return Err(Error::invalid(format!(
                "demo leg '{name}': rest markers {} and {} are not on the ground",
                markers.heel, markers.tip
            )));
        }
        let foot_length = (markers.tip - markers.heel).with_y(0.0).length();
        Ok(Self {
            name: name.into(),
            hip,
            ankle,
            toe,
            geometry,
            chain,
            pole,
            ankle_rest,
            toe_rest,
            foot_length,
            foot_width,
        })
    }

    /// An insect leg `[coxa, femur, tibia, tip]` with a point foot: a pad
    /// of side `pad` under the tip joint, whose bottom centre is the marker.
    pub(super) fn insect(
        rest: &Poser,
        name: &str,
        [coxa, femur, tibia, tip]: [JointIndex; 4],
        pad: f32,
    ) -> Result<Self, Error> {
        let sk = rest.skeleton();
        let (coxa_pos, _) = rest.model(coxa);
        let (tip_pos, tip_rest) = rest.model(tip);
        let parent = rest.parent_rotation(coxa);
        let rest_dir = (parent.inverse() * (tip_pos - coxa_pos))
            .with_y(0.0)
            .normalize_or_zero();
        if rest_dir == Vec3::ZERO || sk.parent(femur) != Some(coxa) {
            return Err(Error::invalid(format!(
                "demo leg '{name}': coxa must be the femur's parent and not above the foot"
            )));
        }
        let ik = TwoBone::new(rest, femur, tibia, tip, Vec3::Y)?;
        let drop = Vec3::new(0.0, -tip_pos.y, 0.0);
        Ok(Self {
            name: name.into(),
            hip: coxa,
            ankle: tip,
            toe: tip,
            geometry: FootGeometry {
                heel: drop,
                toe: Vec3::ZERO,
                tip: drop,
            },
            chain: Chain::Insect {
                coxa,
                rest_dir,
                rest_local: sk.joint(coxa).rest.rotation,
                ik,
            },
            pole: Vec3::Y,
            ankle_rest: tip_rest,
            toe_rest: tip_rest,
            foot_length: pad,
            foot_width: pad,
        })
    }

    /// Poses the leg's joints so the foot is at `foot`; the body above must
    /// already be posed.
    pub(super) fn pose(&self, poser: &mut Poser, foot: &FootPose) -> Result<(), Unreachable> {
        match &self.chain {
            Chain::Limb(ik) => ik.solve(poser, foot.ankle, self.pole)?,
            Chain::Digitigrade {
                ik,
                hock,
                hock_rest,
                metatarsus,
            } => {
                let lean = Quat::from_rotation_x(foot.lean);
                ik.solve(poser, foot.ankle - lean * *metatarsus, self.pole)?;
                poser.set_model_rotation(*hock, lean * *hock_rest);
            }
            Chain::Insect {
                coxa,
                rest_dir,
                rest_local,
                ik,
            } => {
                let (coxa_pos, _) = poser.model(*coxa);
                let parent = poser.parent_rotation(*coxa);
                let to_foot = parent.inverse() * (foot.ankle - coxa_pos);
                let yaw = yaw_between(*rest_dir, to_foot);
                poser.set_rotation(*coxa, Quat::from_rotation_y(yaw) * *rest_local);
                ik.solve(poser, foot.ankle, parent * self.pole)?;
            }
        }
        poser.set_model_rotation(self.ankle, foot.foot * self.ankle_rest);
        if self.toe != self.ankle {
            poser.set_model_rotation(self.toe, foot.toe * self.toe_rest);
        }
        Ok(())
    }

    /// The leg as reported in [`Demo::legs`](super::Demo::legs).
    pub(super) fn truth(&self, rest: &Poser) -> LegTruth {
        let sk = rest.skeleton();
        let name = |j: JointIndex| sk.joint(j).name.clone();
        LegTruth {
            name: self.name.clone(),
            hip: name(self.hip),
            ankle: name(self.ankle),
            toe: name(self.toe),
            heel_offset: self.ankle_rest.inverse() * self.geometry.heel,
            toe_tip_offset: self.toe_rest.inverse() * self.geometry.tip,
            foot_length: self.foot_length,
            foot_width: self.foot_width,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_between_turns_from_onto_to() {
        for (from, to) in [
            (Vec3::X, Vec3::new(0.3, -0.2, 0.8)),
            (Vec3::new(-0.6, 0.0, 0.8), Vec3::new(-1.0, 0.5, -0.2)),
        ] {
            let turned = Quat::from_rotation_y(yaw_between(from, to)) * from;
            let want = to.with_y(0.0).normalize();
            assert!((turned - want).length() < 1e-5, "{turned} vs {want}");
        }
    }
}

//! Which length unit a file is in: the factor from its units to metres,
//! chosen so the figure's legs have a plausible size, and why.
//!
//! Sizes are told by the legs at rest (the mean length along the detected
//! chains, hip to ankle), because every legged character has them and
//! rigs are scale-covariant: the legs detected in any unit are the same
//! joints. BVH has no unit convention, so it is read in whichever common
//! mocap unit puts the legs nearest a typical leg; glTF says metres, so it
//! is taken at its word unless its legs are implausible in metres and
//! centimetres written as metres make them plausible.

use crate::{pose::model_space, Error, Model, Rig};
use glam::Affine3A;
use serde::{Deserialize, Serialize};

/// The factor from a file's length unit to metres, and why it was chosen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Units {
    /// Metres per file unit.
    pub factor: f32,
    /// One sentence: the measured size and the unit it implies.
    pub reason: String,
    /// True when the importer already scaled the model by `factor` (BVH),
    /// false when the model is still in file units (glTF): the report's
    /// metre figures apply the factor only then.
    pub applied: bool,
}

impl Units {
    /// What the report multiplies the model's lengths by to get metres.
    pub fn to_metres(&self) -> f32 {
        if self.applied {
            1.0
        } else {
            self.factor
        }
    }

    /// A factor the user gave (`--bvh-scale`), applied by the importer.
    pub fn given(factor: f32, option: &str) -> Self {
        Self {
            factor,
            reason: format!("{factor} m per unit, given by {option}"),
            applied: true,
        }
    }
}

/// A typical adult human leg, hip to ankle, metres: what BVH units aim for.
pub const TARGET_LEG_M: f32 = 0.9;

/// Leg lengths a legged character plausibly has, metres: from a small
/// animal's to a giant mech's.
pub const PLAUSIBLE_LEG_M: (f32, f32) = (0.1, 10.0);

/// The units BVH files are written in, metres per unit, with their names.
pub const BVH_UNITS: [(f32, &str); 5] = [
    (1.0, "metres"),
    (0.01, "centimetres"),
    (0.0254, "inches"),
    (0.0254 / 0.45, "CMU mocap units (0.0254/0.45 m)"),
    (0.001, "millimetres"),
];

/// Mean leg length of `rig` at rest, in the model's units: the sum of the
/// joint-to-joint distances along each chain.
pub fn leg_length(model: &Model, rig: &Rig) -> Result<f32, Error> {
    if rig.legs.is_empty() {
        return Err(Error::invalid("the rig has no legs to measure"));
    }
    let skeleton = &model.skeleton;
    let mut world = vec![Affine3A::IDENTITY; skeleton.len()];
    model_space(skeleton, skeleton.rest_pose().locals(), &mut world);
    let mut total = 0.0;
    for leg in &rig.legs {
        let at = |j: u16| world.get(j as usize).map(|m| m.translation);
        let points: Option<Vec<_>> = leg.chain.iter().map(|&j| at(j)).collect();
        let points = points
            .ok_or_else(|| Error::invalid(format!("leg '{}': joint out of range", leg.name)))?;
        total += points.windows(2).map(|w| w[0].distance(w[1])).sum::<f32>();
    }
    let mean = total / rig.legs.len() as f32;
    if !(mean.is_finite() && mean > 0.0) {
        return Err(Error::invalid(format!(
            "the legs have no usable length at rest ({mean})"
        )));
    }
    Ok(mean)
}

/// BVH: the unit in [`BVH_UNITS`] that puts the legs nearest
/// [`TARGET_LEG_M`] (by ratio, so a unit too big and one too small are
/// judged alike); the nearest of those in the plausible range when any is.
pub fn for_bvh(model: &Model, rig: &Rig) -> Result<Units, Error> {
    Ok(bvh_unit(leg_length(model, rig)?))
}

/// The BVH rule of [`for_bvh`] on a measured leg length in file units.
pub fn bvh_unit(legs: f32) -> Units {
    let miss = |f: f32| (legs * f / TARGET_LEG_M).ln().abs();
    let plausible = |f: f32| in_range(legs * f);
    let key = |f: f32| (!plausible(f), miss(f));
    let best = BVH_UNITS
        .iter()
        .copied()
        .min_by(|a, b| {
            key(a.0)
                .partial_cmp(&key(b.0))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .unwrap_or(BVH_UNITS[0]);
    let (factor, name) = best;
    let caveat = if plausible(factor) {
        ""
    } else {
        " (no common unit makes them plausible; the nearest)"
    };
    Units {
        factor,
        reason: format!(
            "legs {legs:.3} units long: {name}, legs {:.2} m{caveat}",
            legs * factor
        ),
        applied: true,
    }
}

/// glTF (and the built-ins): metres, as the format says, unless the legs
/// are implausibly long in metres and centimetres make them plausible (a
/// file modelled in centimetres and exported unscaled). A scaled armature
/// node is part of model space already, so it needs no factor.
pub fn for_gltf(model: &Model, rig: &Rig) -> Result<Units, Error> {
    Ok(gltf_unit(leg_length(model, rig)?))
}

/// The glTF rule of [`for_gltf`] on a measured leg length in file units.
pub fn gltf_unit(legs: f32) -> Units {
    let (factor, reason) = if legs > PLAUSIBLE_LEG_M.1 && in_range(legs * 0.01) {
        (
            0.01,
            format!(
                "legs {legs:.1} units long, too long for metres: centimetres written as metres, legs {:.2} m",
                legs * 0.01
            ),
        )
    } else if in_range(legs) {
        (1.0, format!("legs {legs:.3} m long: metres, as glTF says"))
    } else {
        (
            1.0,
            format!(
                "legs {legs:.3} m long, implausible, but no unit fixes it: metres, as glTF says"
            ),
        )
    };
    Units {
        factor,
        reason,
        applied: false,
    }
}

fn in_range(m: f32) -> bool {
    (PLAUSIBLE_LEG_M.0..=PLAUSIBLE_LEG_M.1).contains(&m)
}

/// Imports a BVH file in metres: at `given` metres per unit when the user
/// says so, otherwise at the unit [`for_bvh`] finds. The legs are detected
/// on the file as written (detection does not depend on scale), then the
/// file is read again at the chosen factor, so every length the importer
/// makes (offsets, positions) is scaled exactly as an explicit scale would.
pub fn import_bvh(
    text: &[u8],
    clip_name: &str,
    given: Option<f32>,
) -> Result<(Model, Units), Error> {
    let options = |scale: f32| crate::import::bvh::BvhOptions {
        scale,
        clip_name: clip_name.to_owned(),
    };
    if let Some(scale) = given {
        let model = crate::import::bvh::import(text, &options(scale))?;
        return Ok((model, Units::given(scale, "--bvh-scale")));
    }
    let raw = crate::import::bvh::import(text, &options(1.0))?;
    // A file without legs (a hand, a prop) cannot say its size: as written.
    let units = match crate::rig::detect::detect(&raw) {
        Ok(rig) => for_bvh(&raw, &rig)?,
        Err(e) => Units {
            factor: 1.0,
            reason: format!("no legs to measure ({e}): taken as metres"),
            applied: true,
        },
    };
    if units.factor == 1.0 {
        return Ok((raw, units));
    }
    let model = crate::import::bvh::import(text, &options(units.factor))?;
    Ok((model, units))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bvh_legs_pick_the_unit_nearest_a_typical_leg() {
        let cmu = 0.0254 / 0.45;
        for (legs, factor) in [
            (0.9, 1.0),
            (90.0, 0.01),
            (35.0, 0.0254),
            (16.0, cmu),
            (900.0, 0.001),
        ] {
            let u = bvh_unit(legs);
            assert_eq!(u.factor, factor, "{legs}: {}", u.reason);
            assert!(u.applied && !u.reason.contains("nearest"), "{legs}");
        }
        // No unit makes a leg of a million units plausible: the nearest
        // one is taken and the reason says so.
        let u = bvh_unit(1e6);
        assert_eq!(u.factor, 0.001);
        assert!(u.reason.contains("no common unit"), "{}", u.reason);
    }

    #[test]
    fn gltf_is_metres_unless_centimetres_make_it_plausible() {
        for (legs, factor) in [
            (0.3, 1.0),
            (4.9, 1.0),
            (10.0, 1.0),
            (47.5, 0.01),
            (900.0, 0.01),
        ] {
            let u = gltf_unit(legs);
            assert_eq!(u.factor, factor, "{legs}: {}", u.reason);
            assert!(!u.applied);
            assert_eq!(u.to_metres(), factor);
        }
        // Too long even in centimetres: left as the file says.
        let u = gltf_unit(5000.0);
        assert_eq!(u.factor, 1.0);
        assert!(u.reason.contains("implausible"), "{}", u.reason);
    }
}

//! Per model: how its characters are laid out on the wire. The server and
//! the viewer each build it from their own copy of the same `Locomotion`,
//! and compare [`LayoutInfo`]s (sent in the welcome message) before
//! decoding anything, since nothing in a frame says how many joints,
//! legs or motions a model has.

use super::quantized::Quantized;
use crate::{solver::Locomotion, Error, Skeleton};
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// Position quanta per leg length: `unit` is the power of two nearest
/// `leg_length / UNITS_PER_LEG` (0.22 mm at a 0.9 m leg; errors are at
/// most half of it).
pub const UNITS_PER_LEG: f32 = 4096.0;

/// What [`Layout`] needs from a model, in the form the welcome message
/// carries so a client can check its own layout against the server's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayoutInfo {
    pub joints: u16,
    pub legs: u16,
    pub motions: u16,
    /// Position quantum, model units (a power of two).
    pub unit: f32,
    /// FNV-1a of everything else the decoder relies on: the joints' names,
    /// parents and rest transforms (bit for bit), legs, motions and unit.
    /// A `u32` so that JavaScript reads it exactly too.
    pub fingerprint: u32,
}

/// How one model's characters are quantised and laid out.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub joints: u16,
    pub legs: u16,
    pub motions: u16,
    /// Position quantum in model units (a power of two, so quantising is
    /// an exact scaling and both ends agree on it bit for bit): the root,
    /// the footprints.
    pub unit: f32,
    /// Rest local translations: a joint at rest costs nothing to send.
    rest: Vec<Vec3>,
    rest_rotations: Vec<Quat>,
    /// Per joint, the quantum of its local translation: `unit` divided by
    /// its parent's rest scale in model space (rounded to a power of two),
    /// so that a joint under an armature scaled by 0.01 still moves in
    /// model-space steps of `unit`.
    quanta: Vec<f32>,
    /// The state keyframes are coded against (rest pose, root at the
    /// origin): see `Quantized::rest`.
    rest_state: Quantized,
    fingerprint: u32,
}

/// The power of two nearest `x` (finite, > 0): read from the float's
/// exponent and mantissa rather than `log2`, so that every platform
/// rounds the same way.
fn nearest_power_of_two(x: f32) -> f32 {
    let bits = x.to_bits();
    let exponent = ((bits >> 23) & 0xff) as i32 - 127;
    let mantissa = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let e = exponent + (mantissa >= std::f32::consts::SQRT_2) as i32;
    f32::from_bits(((e.clamp(-126, 127) + 127) as u32) << 23)
}

/// Smallest and largest `unit` accepted (2^-60 and 2^60 model units).
const UNIT_RANGE: (f32, f32) = (8.673_617e-19, 1.152_921_5e18);

/// 32-bit FNV-1a.
struct Fnv(u32);

impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 = (self.0 ^ x as u32).wrapping_mul(0x0100_0193);
        }
    }
    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }
    fn floats(&mut self, v: &[f32]) {
        for x in v {
            self.u32(x.to_bits());
        }
    }
}

impl Layout {
    /// The layout of `loco`'s characters: its skeleton, legs and motions,
    /// positions in steps of about 1/4096 of its leg length.
    pub fn new(loco: &Locomotion) -> Result<Self, Error> {
        Self::from_parts(
            &loco.model.skeleton,
            loco.rig.legs.len(),
            loco.motions.len(),
            loco.leg_length / UNITS_PER_LEG,
        )
    }

    /// A layout from its parts (`unit` is rounded to the nearest power of
    /// two). Fails when a count exceeds `u16` or `unit` is not a positive
    /// number within 2^±60.
    pub fn from_parts(
        skeleton: &Skeleton,
        legs: usize,
        motions: usize,
        unit: f32,
    ) -> Result<Self, Error> {
        let count = |n: usize, what: &str| {
            u16::try_from(n).map_err(|_| {
                Error::invalid(format!("{n} {what}: the wire format carries at most 65535"))
            })
        };
        let (joints, legs, motions) = (
            count(skeleton.len(), "joints")?,
            count(legs, "legs")?,
            count(motions, "motions")?,
        );
        if !(unit.is_finite() && unit >= UNIT_RANGE.0 && unit <= UNIT_RANGE.1) {
            return Err(Error::invalid(format!(
                "wire position unit {unit} is not a positive number between 2^-60 and 2^60 (leg length degenerate?)"
            )));
        }
        let unit = nearest_power_of_two(unit);
        let mut ms = crate::ModelSpace::new(skeleton);
        ms.compute(skeleton, &skeleton.rest_pose());
        let quanta = skeleton
            .joints()
            .iter()
            .map(|j| {
                let scale = j.parent.map_or(1.0, |p| {
                    let m = ms.get(p as usize).matrix3;
                    m.x_axis
                        .length()
                        .max(m.y_axis.length())
                        .max(m.z_axis.length())
                });
                if scale.is_finite() && scale > 1e-30 {
                    nearest_power_of_two((unit / scale).clamp(UNIT_RANGE.0, UNIT_RANGE.1))
                } else {
                    unit
                }
            })
            .collect();
        let rest: Vec<Vec3> = skeleton
            .joints()
            .iter()
            .map(|j| j.rest.translation)
            .collect();
        let rest_rotations: Vec<Quat> = skeleton.joints().iter().map(|j| j.rest.rotation).collect();
        let mut h = Fnv(0x811c_9dc5);
        h.u32(super::VERSION as u32);
        h.u32(joints as u32);
        h.u32(legs as u32);
        h.u32(motions as u32);
        h.u32(unit.to_bits());
        for j in skeleton.joints() {
            h.bytes(j.name.as_bytes());
            h.bytes(&[0]);
            h.u32(j.parent.map_or(u32::MAX, |p| p as u32));
            h.floats(&j.rest.translation.to_array());
            h.floats(&j.rest.rotation.to_array());
            h.floats(&j.rest.scale.to_array());
        }
        let rest_state = Quantized::rest_of(&rest_rotations, legs as usize, motions as usize);
        Ok(Self {
            joints,
            legs,
            motions,
            unit,
            rest,
            rest_rotations,
            quanta,
            rest_state,
            fingerprint: h.0,
        })
    }

    /// Rest local translation of every joint.
    pub fn rest_translations(&self) -> &[Vec3] {
        &self.rest
    }

    /// Rest local rotation of every joint.
    pub fn rest_rotations(&self) -> &[Quat] {
        &self.rest_rotations
    }

    /// The quantum of joint `j`'s local translation (its parent's units).
    pub fn translation_quantum(&self, j: usize) -> f32 {
        self.quanta.get(j).copied().unwrap_or(self.unit)
    }

    pub(crate) fn rest_state(&self) -> &Quantized {
        &self.rest_state
    }

    pub fn info(&self) -> LayoutInfo {
        LayoutInfo {
            joints: self.joints,
            legs: self.legs,
            motions: self.motions,
            unit: self.unit,
            fingerprint: self.fingerprint,
        }
    }

    /// Ok when `info` (the server's, from the welcome message) describes
    /// this layout; otherwise says what differs, so a client with another
    /// version of the model refuses to decode rather than show garbage.
    pub fn check(&self, info: &LayoutInfo) -> Result<(), Error> {
        let mine = self.info();
        if mine == *info {
            return Ok(());
        }
        let fields = [
            ("joints", mine.joints as f64, info.joints as f64),
            ("legs", mine.legs as f64, info.legs as f64),
            ("motions", mine.motions as f64, info.motions as f64),
            ("unit", mine.unit as f64, info.unit as f64),
        ];
        let mut diffs: Vec<String> = fields
            .iter()
            .filter(|(_, a, b)| a != b)
            .map(|(what, a, b)| format!("{what} {a} here, {b} there"))
            .collect();
        if diffs.is_empty() {
            diffs.push(format!(
                "fingerprint {:08x} here, {:08x} there (joint names, parents or rest transforms differ)",
                mine.fingerprint, info.fingerprint
            ));
        }
        Err(Error::invalid(format!(
            "the model's wire layout differs from the server's: {}",
            diffs.join("; ")
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::test_support::skeleton;

    #[test]
    fn unit_is_a_power_of_two_and_quanta_follow_the_parent_scale() {
        for (x, p) in [
            (1.0, 1.0),
            (1.4, 1.0),
            (1.5, 2.0),
            (0.3, 0.25),
            (3e-4, 1.0 / 4096.0),
        ] {
            assert_eq!(nearest_power_of_two(x), p, "{x}");
        }
        let l = Layout::from_parts(&skeleton(0.01), 2, 3, 0.9 / 4096.0).unwrap();
        assert_eq!(l.unit, 1.0 / 4096.0);
        assert_eq!((l.joints, l.legs, l.motions), (6, 2, 3));
        assert_eq!(l.translation_quantum(0), l.unit);
        // Under the 0.01 armature: 100× finer locals, rounded to 128×.
        assert_eq!(l.translation_quantum(1), l.unit * 128.0);
        assert_eq!(l.translation_quantum(2), l.unit * 128.0);
    }

    #[test]
    fn bad_parts_are_refused() {
        let sk = skeleton(1.0);
        for unit in [0.0, -1.0, f32::NAN, f32::INFINITY, 1e-30] {
            assert!(Layout::from_parts(&sk, 2, 3, unit).is_err(), "{unit}");
        }
        let e = Layout::from_parts(&sk, 70_000, 3, 1.0).unwrap_err();
        assert!(e.to_string().contains("70000 legs"), "{e}");
    }

    #[test]
    fn check_names_what_differs() {
        let a = Layout::from_parts(&skeleton(1.0), 2, 3, 0.001).unwrap();
        assert!(a.check(&a.info()).is_ok());
        let b = Layout::from_parts(&skeleton(1.0), 2, 4, 0.001).unwrap();
        let e = a.check(&b.info()).unwrap_err().to_string();
        assert!(e.contains("motions 3 here, 4 there"), "{e}");
        // Same counts, other rest pose: only the fingerprint tells.
        let c = Layout::from_parts(&skeleton(0.5), 2, 3, 0.001).unwrap();
        let e = a.check(&c.info()).unwrap_err().to_string();
        assert!(e.contains("fingerprint"), "{e}");
        // The info survives JSON exactly.
        let json = serde_json::to_string(&a.info()).unwrap();
        assert_eq!(serde_json::from_str::<LayoutInfo>(&json).unwrap(), a.info());
    }
}

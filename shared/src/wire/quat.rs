//! Rotations on the wire: "smallest three" quantisation and its delta
//! code.
//!
//! A unit quaternion's largest component (by magnitude) is at least ½, so
//! the other three lie in `[-1/√2, 1/√2]`. Sending which component was
//! dropped (2 bits) and the three others at `bits` bits each, with the sign
//! chosen so the dropped one is positive (q and -q are the same rotation),
//! loses nothing but the rounding. With `bits` = 10 each sent component is
//! off by at most `e = √2 / 1022 / 2` = 6.9e-4. The dropped one, rebuilt as
//! `√(1 - Σx²)`, is off by at most `|x|·√3e / w ≤ (√3/2)·√3e / ½ = 3e`
//! (it is at least ½, the others together at most √3/2), so the decoded
//! quaternion is within a 4-D distance of `√(3e² + 9e²)` = 2.4e-3 and the
//! rotation within twice that angle: 4.8e-3 rad = 0.28°. The tests
//! measure the worst case over random and adversarial rotations.

use super::bits::{bit_length, unzigzag, zigzag, BitReader, BitWriter};
use crate::Error;
use glam::{DQuat, Quat};
use std::f32::consts::FRAC_1_SQRT_2;

/// Bits per component for joint rotations: the 0.5° bar with margin
/// (worst case 0.28°, see the module docs; 9 bits would be 0.56°).
pub const JOINT_BITS: u32 = 10;

/// Bits per component for the root's orientation: it places the whole
/// character, so an error there moves every vertex (16 bits: 0.002°, under
/// a tenth of a millimetre at ten leg lengths).
pub const ROOT_BITS: u32 = 16;

/// A quantised rotation: the index of the dropped (largest) component in
/// `[x, y, z, w]` order and the other three, in that order, as integers in
/// `[0, 2^bits)` standing for `[-1/√2, 1/√2]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Smallest3 {
    pub index: u8,
    pub c: [u16; 3],
}

/// The integer standing for 1/√2: `2^bits - 2`, even, so that 0 is
/// exactly `steps / 2` and an identity rotation (or any zero component)
/// comes back exact. (`2^bits - 1` stays a valid value, a hair beyond.)
fn steps(bits: u32) -> f32 {
    ((1u32 << bits) - 2) as f32
}

/// Quantises `q` with `bits` (≤ 16) per component. A quaternion that is
/// not finite or has no length is taken as the identity.
pub fn quantize(q: Quat, bits: u32) -> Smallest3 {
    debug_assert!((1..=16).contains(&bits));
    let q = if q.is_finite() && q.length_squared() > 1e-12 {
        q.normalize()
    } else {
        Quat::IDENTITY
    };
    let a = q.to_array();
    let mut index = 0;
    for k in 1..4 {
        if a[k].abs() > a[index].abs() {
            index = k;
        }
    }
    let sign = if a[index] < 0.0 { -1.0 } else { 1.0 };
    let max = steps(bits);
    let mut c = [0u16; 3];
    for (slot, k) in c.iter_mut().zip((0..4).filter(|&k| k != index)) {
        let u = (a[k] * sign + FRAC_1_SQRT_2) / (2.0 * FRAC_1_SQRT_2) * max;
        *slot = u.round().clamp(0.0, max) as u16;
    }
    Smallest3 {
        index: index as u8,
        c,
    }
}

/// The rotation `s` stands for (unit; the dropped component is rebuilt
/// from the other three, non-negative).
pub fn dequantize(s: Smallest3, bits: u32) -> Quat {
    let max = steps(bits);
    let mut a = [0.0f32; 4];
    let mut sum = 0.0;
    let index = (s.index & 3) as usize;
    for (&c, k) in s.c.iter().zip((0..4).filter(|&k| k != index)) {
        let x = c as f32 / max * (2.0 * FRAC_1_SQRT_2) - FRAC_1_SQRT_2;
        a[k] = x;
        sum += x * x;
    }
    a[index] = (1.0 - sum).max(0.0).sqrt();
    Quat::from_array(a).normalize()
}

/// The angle of the rotation taking `a` to `b`, radians, computed in f64
/// from the chord so that it stays accurate near zero (`2·acos(|a·b|)` in
/// f32 is noisy by ~0.04° there).
pub fn rotation_error(a: Quat, b: Quat) -> f64 {
    let (a, b) = (a.as_dquat().normalize(), b.as_dquat().normalize());
    let b = if a.dot(b) < 0.0 { -b } else { b };
    let d: DQuat = a - b;
    let s: DQuat = a + b;
    4.0 * d.length().atan2(s.length())
}

/// How one rotation is coded against a baseline rotation.
///
/// `0` unchanged · `10` + `class_bits`-bit class `m - 1` + three zigzag
/// component differences of `m` bits each (same dropped component, every
/// difference fits `m ≤ 2^class_bits` bits) · `11` + 2-bit index + three
/// components of `bits` bits (anything else, e.g. when the largest
/// component changed). One width per rotation rather than per component:
/// a joint turning about any axis moves all three components alike.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RotationCode {
    pub bits: u32,
    pub class_bits: u32,
}

/// Joints: widths 1–8 bits per component difference (±128 steps, 0.18
/// rad of a component at 60 Hz, faster than any limb turns in a tick).
pub(crate) const JOINT_CODE: RotationCode = RotationCode {
    bits: JOINT_BITS,
    class_bits: 3,
};

/// Root: widths 1–16 bits.
pub(crate) const ROOT_CODE: RotationCode = RotationCode {
    bits: ROOT_BITS,
    class_bits: 4,
};

impl RotationCode {
    pub fn write(&self, w: &mut BitWriter, q: Smallest3, base: Smallest3) {
        if q == base {
            w.bit(false);
            return;
        }
        w.bit(true);
        if q.index == base.index {
            let z = [0, 1, 2].map(|j| zigzag(q.c[j] as i32 - base.c[j] as i32));
            let width = bit_length(z.into_iter().max().unwrap_or(0) as u64).max(1);
            if width <= 1 << self.class_bits {
                w.bit(false);
                w.bits((width - 1) as u64, self.class_bits);
                for z in z {
                    w.bits(z as u64, width);
                }
                return;
            }
        }
        w.bit(true);
        w.bits(q.index as u64, 2);
        for c in q.c {
            w.bits(c as u64, self.bits);
        }
    }

    pub fn read(&self, r: &mut BitReader, base: Smallest3) -> Result<Smallest3, Error> {
        if !r.bit()? {
            return Ok(base);
        }
        if !r.bit()? {
            let width = r.bits_u32(self.class_bits)? + 1;
            let max = (1i32 << self.bits) - 1;
            let mut c = base.c;
            for slot in &mut c {
                let v = *slot as i32 + unzigzag(r.bits_u32(width)?);
                if !(0..=max).contains(&v) {
                    return Err(r.error(format!(
                        "rotation component {v} outside 0..={max} after its delta"
                    )));
                }
                *slot = v as u16;
            }
            return Ok(Smallest3 {
                index: base.index,
                c,
            });
        }
        let index = r.bits(2)? as u8;
        let mut c = [0u16; 3];
        for slot in &mut c {
            *slot = r.bits(self.bits)? as u16;
        }
        Ok(Smallest3 { index, c })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::test_support::Rng;
    use glam::Vec3;

    fn worst(bits: u32, quats: impl Iterator<Item = Quat>) -> f64 {
        let mut worst = 0.0f64;
        for q in quats {
            for q in [q, -q] {
                let back = dequantize(quantize(q, bits), bits);
                worst = worst.max(rotation_error(q, back));
            }
        }
        worst.to_degrees()
    }

    #[test]
    fn joint_rotations_stay_within_half_a_degree() {
        let mut rng = Rng(1);
        let random = worst(JOINT_BITS, (0..200_000).map(|_| rng.quat()));
        // Adversarial: two or more components tied for the largest (the
        // dropped one is then smallest, ½, where rebuilding it is least
        // accurate), and axis rotations sweeping every angle.
        let mut special = Vec::new();
        for k in 0..=2000 {
            let t = k as f32 / 2000.0 * std::f32::consts::PI;
            for axis in [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE.normalize()] {
                special.push(Quat::from_axis_angle(axis, 2.0 * t));
            }
            let (s, c) = t.sin_cos();
            special.push(Quat::from_xyzw(0.5 * c, 0.5 * s, 0.5, 0.5).normalize());
            special.push(Quat::from_xyzw(0.5, 0.5 + 1e-3 * c, 0.5 - 1e-3 * s, 0.5).normalize());
        }
        let adversarial = worst(JOINT_BITS, special.into_iter());
        eprintln!(
            "smallest three, 10 bits: worst {random:.4}° random, {adversarial:.4}° adversarial"
        );
        assert!(random < 0.30, "random: {random}°");
        assert!(adversarial < 0.30, "adversarial: {adversarial}°");
        // And 9 bits would not do: the bound is tight enough to matter.
        let mut rng = Rng(2);
        assert!(worst(9, (0..50_000).map(|_| rng.quat())) > 0.35);
    }

    #[test]
    fn root_rotations_are_much_finer() {
        let mut rng = Rng(3);
        let w = worst(ROOT_BITS, (0..50_000).map(|_| rng.quat()));
        assert!(w < 0.005, "{w}°");
    }

    #[test]
    fn the_sign_and_index_are_canonical() {
        let q = Quat::from_rotation_y(0.3);
        assert_eq!(quantize(q, 10), quantize(-q, 10));
        assert_eq!(quantize(q, 10).index, 3);
        assert_eq!(quantize(Quat::from_rotation_x(3.0), 10).index, 0);
        // Garbage in: the identity.
        let id = quantize(Quat::IDENTITY, 10);
        assert_eq!(quantize(Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0), 10), id);
        assert_eq!(quantize(Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), 10), id);
        // Zero components are exact: the identity and the rest pose's
        // single-axis turns come back without error.
        assert_eq!(dequantize(id, 10), Quat::IDENTITY);
        let half_turn = Quat::from_xyzw(0.0, 1.0, 0.0, 0.0);
        assert_eq!(dequantize(quantize(half_turn, 16), 16), half_turn);
    }

    #[test]
    fn rotation_error_is_accurate_near_zero() {
        let a = Quat::from_rotation_z(0.1);
        let b = Quat::from_rotation_z(0.1 + 1e-5);
        assert!((rotation_error(a, b) - 1e-5).abs() < 1e-7);
        assert!((rotation_error(a, -b) - 1e-5).abs() < 1e-7);
    }

    fn round_trip(code: RotationCode, pairs: &[(Smallest3, Smallest3)]) -> usize {
        let mut buf = Vec::new();
        let mut w = BitWriter::new(&mut buf);
        for &(q, base) in pairs {
            code.write(&mut w, q, base);
        }
        w.finish();
        let mut r = BitReader::new(&buf, 0, &"test");
        for &(q, base) in pairs {
            assert_eq!(code.read(&mut r, base).unwrap(), q);
        }
        r.finish().unwrap();
        buf.len()
    }

    #[test]
    fn deltas_round_trip_and_small_changes_are_small() {
        let mut rng = Rng(5);
        let mut pairs = Vec::new();
        for _ in 0..2000 {
            let a = rng.quat();
            let turn = Quat::from_axis_angle(Vec3::Y, (rng.unit() - 0.5) * 0.4);
            pairs.push((quantize(a * turn, 10), quantize(a, 10)));
            pairs.push((quantize(a, 10), quantize(a, 10)));
            pairs.push((quantize(a, 10), quantize(rng.quat(), 10)));
        }
        // Extremes: full range differences and every index change.
        let lo = Smallest3 {
            index: 2,
            c: [0, 0, 0],
        };
        let hi = Smallest3 {
            index: 2,
            c: [1023, 1023, 1023],
        };
        pairs.push((lo, hi));
        pairs.push((hi, lo));
        pairs.push((Smallest3 { index: 0, ..hi }, hi));
        round_trip(JOINT_CODE, &pairs);
        let root: Vec<_> = (0..500)
            .map(|_| {
                let a = rng.quat();
                (
                    quantize(a * Quat::from_rotation_y(0.004), 16),
                    quantize(a, 16),
                )
            })
            .collect();
        round_trip(ROOT_CODE, &root);
        // One step in one component: 1 + 1 + 3 + 3·2 bits.
        let base = quantize(Quat::from_rotation_x(0.2), 10);
        let mut q = base;
        q.c[0] += 1;
        assert_eq!(round_trip(JOINT_CODE, &[(q, base); 8]), 11);
        assert_eq!(round_trip(JOINT_CODE, &[(base, base); 8]), 1);
    }

    #[test]
    fn a_delta_out_of_range_is_an_error() {
        // Base component 1023, delta +1: "10", class 0 (width 1)... the
        // smallest positive step needs width 2 (zigzag(1) = 2).
        let base = Smallest3 {
            index: 3,
            c: [1023, 0, 0],
        };
        let mut buf = Vec::new();
        let mut w = BitWriter::new(&mut buf);
        w.bit(true);
        w.bit(false);
        w.bits(1, 3); // width 2
        w.bits(2, 2); // +1
        w.bits(0, 2);
        w.bits(0, 2);
        w.finish();
        let mut r = BitReader::new(&buf, 0, &"test");
        let e = JOINT_CODE.read(&mut r, base).unwrap_err().to_string();
        assert!(e.contains("outside"), "{e}");
    }
}

//! An entry's body: one character's [`Quantized`] state coded as the
//! difference from a base state. The base is the acknowledged baseline
//! for a delta entry and the layout's rest state for a keyframe, so there
//! is one code for both and a keyframe is simply a delta against rest.
//!
//! Sections, in order (docs/PROTOCOL.md has the bit-level table):
//! root position, root orientation, phase, cycle duration, weights, joint
//! rotations, joint translations, legs. Each field that did not change
//! costs one bit (or less: a whole unchanged list costs one bit).

use super::{
    bits::{unzigzag, zigzag, BitReader, BitWriter},
    quantized::{Quantized, QuantizedFootprint, QuantizedLeg, WEIGHT_MAX},
    quat::{JOINT_CODE, ROOT_CODE},
};
use crate::Error;

/// Exp-Golomb orders, each near the bit length of the field's typical
/// change per tick at 60 Hz (measured on the biped and RobotExpressive,
/// see `tests/wire_bandwidth.rs`; docs/PROTOCOL.md lists them).
/// Root position per axis: a walk moves ~100 units (23 mm) a tick.
const K_ROOT: u32 = 5;
/// Phase: a 1 s cycle advances 1092 steps a tick.
const K_PHASE: u32 = 9;
const K_DURATION: u32 = 2;
const K_WEIGHT: u32 = 3;
/// Joint translation offsets (the hips' bob).
const K_TRANSLATION: u32 = 4;
/// Leg cycle: its advance minus the shared phase's advance (equal while
/// the blend holds still).
const K_CYCLE: u32 = 0;
/// Footprint heel and heel → toe changes (a re-predicted target moves a
/// few units, a landing replaces the footprint with the target).
const K_FOOT: u32 = 3;
/// Joint index gaps and counts of the translation list.
const K_INDEX: u32 = 0;

fn write_i32(w: &mut BitWriter, v: i32, base: i32, k: u32) {
    w.exp_golomb(zigzag(v.wrapping_sub(base)), k);
}

fn read_i32(r: &mut BitReader, base: i32, k: u32) -> Result<i32, Error> {
    Ok(base.wrapping_add(unzigzag(r.exp_golomb(k)?)))
}

fn write_vec(w: &mut BitWriter, v: [i32; 3], base: [i32; 3], k: u32) {
    for a in 0..3 {
        write_i32(w, v[a], base[a], k);
    }
}

fn read_vec(r: &mut BitReader, base: [i32; 3], k: u32) -> Result<[i32; 3], Error> {
    Ok([
        read_i32(r, base[0], k)?,
        read_i32(r, base[1], k)?,
        read_i32(r, base[2], k)?,
    ])
}

/// A cyclic 16-bit field (phases): the difference is taken modulo 2^16
/// as the shorter way round.
fn cyclic_diff(v: u16, base: u16) -> i32 {
    v.wrapping_sub(base) as i16 as i32
}

fn read_cyclic_diff(r: &mut BitReader, k: u32, what: &str) -> Result<u16, Error> {
    let z = r.exp_golomb(k)?;
    if z > u16::MAX as u32 {
        return Err(r.error(format!("{what} difference {z} exceeds 16 bits")));
    }
    Ok(unzigzag(z) as u16)
}

/// `0` unchanged · `1` + exp-Golomb zigzag difference (modulo 2^16).
fn write_u16_field(w: &mut BitWriter, v: u16, base: u16, k: u32) {
    w.bit(v != base);
    if v != base {
        w.exp_golomb(zigzag(cyclic_diff(v, base)), k);
    }
}

fn read_u16_field(r: &mut BitReader, base: u16, k: u32, what: &str) -> Result<u16, Error> {
    if !r.bit()? {
        return Ok(base);
    }
    Ok(base.wrapping_add(read_cyclic_diff(r, k, what)?))
}

fn write_footprint(w: &mut BitWriter, f: &QuantizedFootprint, base: &QuantizedFootprint) {
    write_vec(w, f.heel, base.heel, K_FOOT);
    // The toe as seen from the heel: it keeps that offset while the heel
    // moves, so only turning the foot costs bits here.
    let rel = |f: &QuantizedFootprint| [0, 1, 2].map(|a| f.toe[a].wrapping_sub(f.heel[a]));
    write_vec(w, rel(f), rel(base), K_FOOT);
    w.bit(f.normal != base.normal);
    if f.normal != base.normal {
        w.bits(f.normal[0] as u64, super::normal::NORMAL_BITS);
        w.bits(f.normal[1] as u64, super::normal::NORMAL_BITS);
    }
}

fn read_footprint(
    r: &mut BitReader,
    base: &QuantizedFootprint,
) -> Result<QuantizedFootprint, Error> {
    let heel = read_vec(r, base.heel, K_FOOT)?;
    let base_rel = [0, 1, 2].map(|a| base.toe[a].wrapping_sub(base.heel[a]));
    let rel = read_vec(r, base_rel, K_FOOT)?;
    let toe = [0, 1, 2].map(|a| heel[a].wrapping_add(rel[a]));
    let normal = if r.bit()? {
        [
            r.bits(super::normal::NORMAL_BITS)? as u16,
            r.bits(super::normal::NORMAL_BITS)? as u16,
        ]
    } else {
        base.normal
    };
    Ok(QuantizedFootprint { heel, toe, normal })
}

/// Phase `0` unchanged · `1` + 2 bits; the cycle as its advance beyond the
/// shared phase's; the next footprint `0` unchanged · `1` + difference;
/// the footprint `0` unchanged · `10` the (new) next footprint (a
/// landing) · `11` + difference.
fn write_leg(w: &mut BitWriter, l: &QuantizedLeg, base: &QuantizedLeg, phase_advance: i32) {
    w.bit(l.phase != base.phase);
    if l.phase != base.phase {
        w.bits(l.phase as u64, 2);
    }
    let extra = (cyclic_diff(l.cycle, base.cycle) - phase_advance) as i16 as i32;
    w.exp_golomb(zigzag(extra), K_CYCLE);
    w.bit(l.next != base.next);
    if l.next != base.next {
        write_footprint(w, &l.next, &base.next);
    }
    if l.footprint == base.footprint {
        w.bit(false);
    } else if l.footprint == l.next {
        w.bits(0b01, 2);
    } else {
        w.bits(0b11, 2);
        write_footprint(w, &l.footprint, &base.footprint);
    }
}

fn read_leg(
    r: &mut BitReader,
    base: &QuantizedLeg,
    phase_advance: i32,
) -> Result<QuantizedLeg, Error> {
    let phase = if r.bit()? {
        r.bits(2)? as u8
    } else {
        base.phase
    };
    let extra = read_cyclic_diff(r, K_CYCLE, "leg cycle")?;
    let cycle = base
        .cycle
        .wrapping_add(phase_advance as u16)
        .wrapping_add(extra);
    let next = if r.bit()? {
        read_footprint(r, &base.next)?
    } else {
        base.next
    };
    let footprint = if !r.bit()? {
        base.footprint
    } else if !r.bit()? {
        next
    } else {
        read_footprint(r, &base.footprint)?
    };
    Ok(QuantizedLeg {
        phase,
        cycle,
        footprint,
        next,
    })
}

/// Writes `q` as its difference from `base` (same sizes).
pub(crate) fn write_body(w: &mut BitWriter, q: &Quantized, base: &Quantized) {
    w.bit(q.root_position != base.root_position);
    if q.root_position != base.root_position {
        write_vec(w, q.root_position, base.root_position, K_ROOT);
    }
    ROOT_CODE.write(w, q.root_orientation, base.root_orientation);
    write_u16_field(w, q.phase, base.phase, K_PHASE);
    write_u16_field(w, q.cycle_duration, base.cycle_duration, K_DURATION);

    w.bit(q.weights != base.weights);
    if q.weights != base.weights {
        for (&v, &b) in q.weights.iter().zip(&base.weights) {
            w.bit(v != b);
            if v != b {
                w.exp_golomb(zigzag(v as i32 - b as i32), K_WEIGHT);
            }
        }
    }

    w.bit(q.rotations != base.rotations);
    if q.rotations != base.rotations {
        for (&v, &b) in q.rotations.iter().zip(&base.rotations) {
            JOINT_CODE.write(w, v, b);
        }
    }

    // Few joints move away from their rest translation (the hips, a
    // separately driven foot), so the changed ones are listed by index
    // gaps instead of a bit per joint.
    let changed = || {
        q.translations
            .iter()
            .zip(&base.translations)
            .enumerate()
            .filter(|(_, (v, b))| v != b)
    };
    w.exp_golomb(changed().count() as u32, K_INDEX);
    let mut next = 0;
    for (j, (&v, &b)) in changed() {
        w.exp_golomb((j - next) as u32, K_INDEX);
        write_vec(w, v, b, K_TRANSLATION);
        next = j + 1;
    }

    let advance = cyclic_diff(q.phase, base.phase);
    for (l, b) in q.legs.iter().zip(&base.legs) {
        write_leg(w, l, b, advance);
    }
}

/// Reads a body written against `base` into `out` (which takes `base`'s
/// sizes; its buffers are reused).
pub(crate) fn read_body(
    r: &mut BitReader,
    base: &Quantized,
    out: &mut Quantized,
) -> Result<(), Error> {
    out.clone_from(base);
    if r.bit()? {
        out.root_position = read_vec(r, base.root_position, K_ROOT)?;
    }
    out.root_orientation = ROOT_CODE.read(r, base.root_orientation)?;
    out.phase = read_u16_field(r, base.phase, K_PHASE, "phase")?;
    out.cycle_duration = read_u16_field(r, base.cycle_duration, K_DURATION, "cycle duration")?;

    if r.bit()? {
        for (v, &b) in out.weights.iter_mut().zip(&base.weights) {
            if r.bit()? {
                let x = b as i64 + unzigzag(r.exp_golomb(K_WEIGHT)?) as i64;
                if !(0..=WEIGHT_MAX as i64).contains(&x) {
                    return Err(r.error(format!("weight {x} outside 0..={WEIGHT_MAX}")));
                }
                *v = x as u16;
            }
        }
    }

    if r.bit()? {
        for (v, &b) in out.rotations.iter_mut().zip(&base.rotations) {
            *v = JOINT_CODE.read(r, b)?;
        }
    }

    let n = out.translations.len();
    let count = r.exp_golomb(K_INDEX)? as usize;
    if count > n {
        return Err(r.error(format!(
            "{count} translations changed, the model has {n} joints"
        )));
    }
    let mut next = 0usize;
    for _ in 0..count {
        let j = next.saturating_add(r.exp_golomb(K_INDEX)? as usize);
        if j >= n {
            return Err(r.error(format!(
                "translation of joint {j}, the model has {n} joints"
            )));
        }
        out.translations[j] = read_vec(r, base.translations[j], K_TRANSLATION)?;
        next = j + 1;
    }

    let advance = cyclic_diff(out.phase, base.phase);
    for (l, b) in out.legs.iter_mut().zip(&base.legs) {
        *l = read_leg(r, b, advance)?;
    }
    Ok(())
}

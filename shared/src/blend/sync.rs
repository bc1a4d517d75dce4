//! SPEC 3.3: synchronising cycles that may start on different feet.
//!
//! All cycles play at one shared normalised time `t`; cycle `c` shows its
//! clip at `cyclic(t + offset_c)`. Leg `l`'s stance then happens at shared
//! time `stance_cl − offset_c`, and the offsets are chosen so that those
//! agree across cycles for every leg.
//!
//! # Method
//!
//! Each stance time is a unit vector `z_cl = e^{2πi·stance_cl}` on the
//! circle. Shifting a clip by its offset turns all its vectors together.
//! The offsets maximise how well the turned vectors of every leg agree,
//! `Σ_l |Σ_c z_cl e^{−2πi·offset_c}|²` (the squared mean resultant
//! lengths, the circular version of least squares). Coordinate ascent
//! solves it: in turn, each cycle's offset is set to the best one against
//! the other cycles' current vectors, which has a closed form, the angle
//! of `Σ_l z_cl · conj(R_l)` where `R_l` is the sum of the others' turned
//! vectors of leg `l` ("pull each clip's vectors towards the others'").
//! Every step can only improve the agreement, so sweeps repeat until no
//! offset moves by more than 10⁻⁷ cycle (or 200 sweeps). The start is each
//! cycle aligned to the first one alone, and at the end offsets are taken
//! relative to the first cycle, whose offset is 0. Everything is in a
//! fixed order: the result is deterministic.
//!
//! Legs correspond by index; a cycle with fewer legs is aligned on the
//! legs it has.

use crate::math::cyclic;
use crate::Error;
use std::f32::consts::TAU;

/// Convergence: no offset moved more than this (cycle fraction).
const TOLERANCE: f64 = 1.0e-7;
const MAX_SWEEPS: usize = 200;

/// `(cos, sin)` of a cycle time.
fn unit(t: f64) -> (f64, f64) {
    let a = t * std::f64::consts::TAU;
    (a.cos(), a.sin())
}

/// The phase offset of every cycle, in [0, 1), the first cycle's being 0
/// (see the module docs). `stance_times[c][l]` is leg `l`'s stance time in
/// cycle `c`, as a fraction of that cycle. Fails with [`Error::Invalid`]
/// on a stance time that is not finite. No cycles → no offsets.
pub fn phase_offsets<S: AsRef<[f32]>>(stance_times: &[S]) -> Result<Vec<f32>, Error> {
    for (c, times) in stance_times.iter().enumerate() {
        if let Some(l) = times.as_ref().iter().position(|t| !t.is_finite()) {
            return Err(Error::invalid(format!(
                "cycle {c}: stance time of leg {l} is {}; it must be finite",
                times.as_ref()[l]
            )));
        }
    }
    let n = stance_times.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    // Work in f64: sums of many unit vectors, and a tight tolerance.
    let z: Vec<Vec<(f64, f64)>> = stance_times
        .iter()
        .map(|ts| ts.as_ref().iter().map(|t| unit(*t as f64)).collect())
        .collect();
    let legs = z.iter().map(Vec::len).max().unwrap_or(0);

    // Start: every cycle aligned to the first one alone.
    let mut offsets: Vec<f64> = (0..n).map(|c| best_offset(&z[c], &z[0], None)).collect();
    offsets[0] = 0.0;

    let mut sums = vec![(0.0f64, 0.0f64); legs];
    for _ in 0..MAX_SWEEPS {
        let mut moved: f64 = 0.0;
        for c in 0..n {
            // R_l: the other cycles' vectors of leg l, turned by their offsets.
            for (l, sum) in sums.iter_mut().enumerate() {
                *sum = (0.0, 0.0);
                for (k, zk) in z.iter().enumerate() {
                    if k == c || l >= zk.len() {
                        continue;
                    }
                    let (x, y) = turn(zk[l], -offsets[k]);
                    sum.0 += x;
                    sum.1 += y;
                }
            }
            let new = best_offset(&z[c], &sums, Some(offsets[c]));
            let d = (new - offsets[c]).rem_euclid(1.0);
            moved = moved.max(d.min(1.0 - d));
            offsets[c] = new;
        }
        if moved <= TOLERANCE {
            break;
        }
    }
    let first = offsets[0];
    Ok(offsets
        .iter()
        .map(|o| {
            // Rounding to f32 may land on 1.0; `cyclic` folds it to 0.
            let r = (o - first).rem_euclid(1.0) as f32;
            cyclic(r)
        })
        .collect())
}

/// Rotates `v` by cycle fraction `t`.
fn turn(v: (f64, f64), t: f64) -> (f64, f64) {
    let (c, s) = unit(t);
    (v.0 * c - v.1 * s, v.0 * s + v.1 * c)
}

/// The offset that turns the vectors `z` (by `−offset`) best onto the
/// references `r`: the angle of `Σ z_l · conj(r_l)`. When that sum
/// vanishes (nothing to align on) the `fallback` (or 0) is kept.
fn best_offset(z: &[(f64, f64)], r: &[(f64, f64)], fallback: Option<f64>) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (a, b) in z.iter().zip(r) {
        // a · conj(b)
        re += a.0 * b.0 + a.1 * b.1;
        im += a.1 * b.0 - a.0 * b.1;
    }
    if re.hypot(im) < 1.0e-9 {
        return fallback.unwrap_or(0.0);
    }
    (im.atan2(re) / std::f64::consts::TAU).rem_euclid(1.0)
}

/// Leg `l`'s stance time on the shared clock, averaged on the circle over
/// the cycles with the given weights: `stance_cl − offset_c` per cycle.
/// `None` when the weighted vectors cancel out or no cycle has the leg.
pub fn shared_stance_time<S: AsRef<[f32]>>(
    stance_times: &[S],
    offsets: &[f32],
    weights: &[f32],
    leg: usize,
) -> Option<f32> {
    let (mut x, mut y) = (0.0f32, 0.0f32);
    for ((times, o), w) in stance_times.iter().zip(offsets).zip(weights) {
        if let Some(t) = times.as_ref().get(leg) {
            let w = if w.is_finite() { w.max(0.0) } else { 0.0 };
            let a = (t - o) * TAU;
            x += w * a.cos();
            y += w * a.sin();
        }
    }
    let length = x.hypot(y);
    if length.is_nan() || length <= 1.0e-6 {
        return None;
    }
    Some(cyclic(y.atan2(x) / TAU))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cdist(a: f32, b: f32) -> f32 {
        let d = cyclic(a - b);
        d.min(1.0 - d)
    }

    #[test]
    fn the_other_foot_is_half_a_cycle_off() {
        let a = [0.1, 0.6];
        let b = [0.6, 0.1];
        let o = phase_offsets(&[a, b]).unwrap();
        assert_eq!(o[0], 0.0);
        assert!(cdist(o[1], 0.5) < 1e-5, "{o:?}");
        // Any constant shift.
        let c = [cyclic(0.1 + 0.37), cyclic(0.6 + 0.37)];
        let o = phase_offsets(&[a, c]).unwrap();
        assert!(cdist(o[1], 0.37) < 1e-5, "{o:?}");
        // After the shift, corresponding legs stand at the same time.
        for l in 0..2 {
            assert!(cdist(a[l] - o[0], c[l] - o[1]) < 1e-5);
        }
    }

    #[test]
    fn noisy_cycles_align_within_the_noise() {
        // Four legs; three cycles shifted by 0, 0.25, 0.8 with noise of up
        // to ±0.02 cycle on every stance time.
        let base = [0.05, 0.55, 0.3, 0.8];
        let shifts = [0.0, 0.25, 0.8];
        let noise = [
            [0.01, -0.02, 0.015, 0.0],
            [-0.015, 0.02, -0.01, 0.005],
            [0.02, 0.0, -0.02, 0.01],
        ];
        let cycles: Vec<Vec<f32>> = (0..3)
            .map(|c| {
                (0..4)
                    .map(|l| cyclic(base[l] + shifts[c] + noise[c][l]))
                    .collect()
            })
            .collect();
        let o = phase_offsets(&cycles).unwrap();
        for c in 0..3 {
            assert!((0.0..1.0).contains(&o[c]), "{o:?}");
            assert!(cdist(o[c], shifts[c]) < 0.02, "{o:?}");
            for l in 0..4 {
                let mean = shared_stance_time(&cycles, &o, &[1.0; 3], l).unwrap();
                assert!(cdist(cycles[c][l] - o[c], mean) < 0.03, "cycle {c} leg {l}");
            }
        }
        // Deterministic: bit-identical on a second run.
        assert_eq!(o, phase_offsets(&cycles).unwrap());
    }

    #[test]
    fn offsets_are_the_least_squares_optimum() {
        // The agreement can only get worse when any offset is nudged.
        let cycles = [
            vec![0.0, 0.5, 0.25],
            vec![0.52, 0.03, 0.71],
            vec![0.2, 0.66, 0.48],
        ];
        let o = phase_offsets(&cycles).unwrap();
        let agreement = |o: &[f32]| -> f32 {
            (0..3)
                .map(|l| {
                    let (mut x, mut y) = (0.0f32, 0.0f32);
                    for (c, cyc) in cycles.iter().enumerate() {
                        let a = (cyc[l] - o[c]) * TAU;
                        x += a.cos();
                        y += a.sin();
                    }
                    x * x + y * y
                })
                .sum()
        };
        let best = agreement(&o);
        for c in 0..3 {
            for d in [-0.01, 0.01] {
                let mut p = o.clone();
                p[c] += d;
                assert!(agreement(&p) < best, "nudging {c} by {d} improved");
            }
        }
    }

    #[test]
    fn degenerate_inputs() {
        assert_eq!(phase_offsets(&[[0.3, 0.8]]).unwrap(), vec![0.0]);
        assert!(phase_offsets::<[f32; 1]>(&[]).unwrap().is_empty());
        // A cycle without legs has nothing to align on.
        let o = phase_offsets(&[vec![0.2], vec![]]).unwrap();
        assert_eq!(o, vec![0.0, 0.0]);
        // Fewer legs: aligned on the shared ones.
        let o = phase_offsets(&[vec![0.2, 0.7, 0.4], vec![0.5]]).unwrap();
        assert!(cdist(o[1], 0.3) < 1e-5, "{o:?}");
        assert!(phase_offsets(&[[0.1], [f32::NAN]]).is_err());
        assert_eq!(
            shared_stance_time(&[[0.0], [0.5]], &[0.0, 0.0], &[1.0, 1.0], 0),
            None
        );
        assert_eq!(shared_stance_time(&[[0.0]], &[0.0], &[1.0], 3), None);
    }
}

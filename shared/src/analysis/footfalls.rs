//! Whether the feet step like a gait rather than jump: the test a clip
//! whose every leg lifts and lands must also pass to be a cycle.
//!
//! In every gait some legs are out of phase with the others (a biped's
//! feet half a cycle apart, a quadruped's pairs a quarter or half); when
//! every foot rises and falls in step with every other, the clip is a
//! jump, a hop or a kick of both feet, however far it travels. Heights
//! alone are read (the lower of each foot's heel and toe-tip markers),
//! not the key times: those assume a gait and come out as noise for a
//! jump. (Counting each leg's flights by height does not work: real runs
//! dip a swinging toe through the floor mid-swing.)

use super::sampling::LegCurves;

/// Two feet rise and fall together when their height curves line up
/// best within this fraction of a cycle of each other. A gait's legs
/// alternate (a quarter cycle apart at least); a jump's feet leave and
/// land within a few frames.
const IN_STEP: f32 = 0.2;

/// At most this many points per curve for the phase comparison: phases
/// to a hundredth of a cycle, and the work bounded for long clips.
const PHASE_POINTS: usize = 200;

/// Why the feet do not step like a gait, or `None` when they do.
pub fn not_a_gait(curves: &[LegCurves]) -> Option<String> {
    let heights: Vec<Vec<f32>> = curves.iter().map(lower_end).collect();
    if heights.len() < 2 {
        return None;
    }
    let mut widest = 0.0f32;
    for i in 0..heights.len() {
        for j in i + 1..heights.len() {
            match phase_lag(&heights[i], &heights[j]) {
                Some(lag) => widest = widest.max(lag),
                None => return None,
            }
        }
    }
    (widest < IN_STEP).then(|| {
        format!(
            "every foot rises and falls together (within {widest:.2} of a cycle of the others): a jump or hop, not a gait"
        )
    })
}

/// The lower of the heel and toe-tip heights, per sample.
fn lower_end(c: &LegCurves) -> Vec<f32> {
    c.heel
        .iter()
        .zip(&c.toe)
        .map(|(h, t)| h.y.min(t.y))
        .collect()
}

/// The cyclic shift (fraction of a cycle, 0 to 0.5) at which two height
/// curves of one loop line up best (greatest correlation); `None` when
/// either is flat.
pub fn phase_lag(a: &[f32], b: &[f32]) -> Option<f32> {
    let a = centred(a)?;
    let b = centred(b)?;
    let n = a.len().min(b.len());
    if n == 0 {
        return None;
    }
    let correlation = |k: usize| (0..n).map(|t| a[t] * b[(t + k) % n]).sum::<f32>();
    let best = (0..n)
        .map(|k| (k, correlation(k)))
        .fold((0, f32::MIN), |m, c| if c.1 > m.1 { c } else { m })
        .0;
    let f = best as f32 / n as f32;
    Some(f.min(1.0 - f))
}

/// The curve resampled to at most [`PHASE_POINTS`] points, mean removed;
/// `None` when it does not vary.
fn centred(h: &[f32]) -> Option<Vec<f32>> {
    let m = h.len().min(PHASE_POINTS);
    if m == 0 {
        return None;
    }
    let v: Vec<f32> = (0..m).map(|i| h[i * h.len() / m]).collect();
    let mean = v.iter().sum::<f32>() / m as f32;
    let v: Vec<f32> = v.iter().map(|y| y - mean).collect();
    let energy: f32 = v.iter().map(|y| y * y).sum();
    (energy > 0.0 && energy.is_finite()).then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave(n: usize, shift: f32) -> Vec<f32> {
        (0..n)
            .map(|i| {
                let u = i as f32 / n as f32 + shift;
                (std::f32::consts::TAU * u).sin().max(0.0)
            })
            .collect()
    }

    #[test]
    fn alternating_feet_are_half_a_cycle_apart() {
        let lag = phase_lag(&wave(300, 0.0), &wave(300, 0.5)).unwrap();
        assert!((lag - 0.5).abs() < 0.01, "{lag}");
        let lag = phase_lag(&wave(300, 0.0), &wave(300, 0.02)).unwrap();
        assert!(lag < 0.03, "{lag}");
        assert_eq!(phase_lag(&wave(300, 0.0), &[1.0; 300]), None);
    }
}

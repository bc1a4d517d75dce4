//! SPEC 2.7: when each end of the foot lifts and strikes, where the
//! planted base stops moving linearly, and the combined key times.
//!
//! Everything here works on sample indices of one loop (cyclic) and
//! returns cycle fractions relative to the stance sample.

use super::AnalysisOptions;
use glam::Vec3;

/// Combined key times, cycle fractions from stance (stance = 0), in cycle
/// order `0 <= lift <= liftoff <= strike <= land <= 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyTimes {
    pub lift: f32,
    pub liftoff: f32,
    pub strike: f32,
    pub land: f32,
    pub postlift: f32,
    pub preland: f32,
    /// End of the planted base's linear motion (C1), from stance.
    pub linear_end: f32,
    /// Start of it (C2), as a time before stance in `[0, 1]` from the
    /// next stance, like `strike`.
    pub linear_start: f32,
}

/// The sizes the searches measure against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scales {
    /// The larger of the heel's and toe's height extent over the cycle.
    pub range: f32,
    /// The character's leg length.
    pub leg_length: f32,
    /// The clip's key spacing, in samples.
    pub samples_per_key: f32,
}

/// Why key times could not be found.
#[derive(Clone, Debug, PartialEq)]
pub enum KeyTimeError {
    /// Neither heel nor toe ever comes down to the ground.
    NeverGrounded,
    /// The foot never leaves the ground (a grounded pose, not a cycle).
    NeverLifts,
}

/// Markers must rise at least this many leg lengths for a step.
const MIN_STEP_HEIGHT: f32 = 0.04;

/// See [`corner_or_exit`]: a bend at less than this fraction of the way
/// from stance to the band exit is the bottom of a touch-and-go contact.
const TOUCH_AND_GO: f32 = 0.5;

#[inline]
fn at(h: &[f32], i: isize) -> f32 {
    let n = h.len() as isize;
    h[i.rem_euclid(n) as usize]
}

/// Searches from `stance` forwards (`dir = 1`) or backwards (`dir = -1`)
/// for the sample of greatest upward bend of the height curve (second
/// difference over `spread` samples, normalised by `atan(d / range)`),
/// stopping once the height passes `threshold`. Returns the offset in
/// samples, refined to a fraction of a sample by a parabola through the
/// bend at the best sample and its neighbours, or `None` if the height
/// never passes the threshold.
fn bend_search(
    h: &[f32],
    stance: usize,
    dir: isize,
    spread: usize,
    range: f32,
    threshold: f32,
) -> Option<f32> {
    let n = h.len();
    let s = spread as isize;
    let bend = |k: isize| {
        let i = stance as isize + dir * k;
        at(h, i + dir * s) - 2.0 * at(h, i) + at(h, i - dir * s)
    };
    let mut best = (f32::MIN, 0usize);
    for k in 0..n {
        let i = stance as isize + dir * k as isize;
        let y = at(h, i);
        if y > threshold {
            if best.0 == f32::MIN {
                return Some(k as f32);
            }
            let k = best.1 as isize;
            let (a, b, c) = (bend(k - 1), bend(k), bend(k + 1));
            let curvature = a - 2.0 * b + c;
            let delta = if curvature < 0.0 {
                (0.5 * (a - c) / curvature).clamp(-0.5, 0.5)
            } else {
                0.0
            };
            return Some((k as f32 + delta).max(0.0));
        }
        // Only where the curve rises ahead in the search direction: a bend
        // behind us (the other end of the planted phase, when stance sits
        // near it) is not this lift or strike.
        let ahead = at(h, i + dir * s);
        if ahead - y > 0.01 * range {
            let score = (bend(k as isize) / range).atan();
            if score > best.0 {
                best = (score, k);
            }
        }
    }
    None
}

/// Offset (samples from stance, forwards or backwards) where the base's
/// velocity first differs from its stance velocity by more than
/// `tolerance` of it (SPEC: the end/start of linear motion).
///
/// The velocity at each step looks back along the search over `spread`
/// samples: it smooths capture noise and can only notice a change once it
/// has happened, so this limit never cuts a lift or strike that the bend
/// search placed correctly; it only caps them where the base visibly
/// stopped moving linearly first.
fn linear_end(base: &[Vec3], stance: usize, dir: isize, spread: usize, tolerance: f32) -> usize {
    let n = base.len() as isize;
    let s = spread.max(1) as isize;
    let get = |i: isize| base[i.rem_euclid(n) as usize];
    let vel = |i: isize| {
        let d = (get(i) - get(i - dir * s)) * dir as f32 / s as f32;
        Vec3::new(d.x, 0.0, d.z)
    };
    let st = stance as isize;
    // Stance velocity from a window centred on stance.
    let v0 = {
        let d = (get(st + s) - get(st - s)) / (2 * s) as f32;
        Vec3::new(d.x, 0.0, d.z)
    };
    let limit = tolerance * v0.length();
    for k in 1..n {
        if (vel(st + dir * k) - v0).length() > limit {
            return k as usize;
        }
    }
    n as usize
}

/// Offset in samples from `stance` (forwards or backwards) of the last
/// sample before the height first passes `band`: where the marker leaves
/// its contact band.
fn band_exit(h: &[f32], stance: usize, dir: isize, band: f32) -> f32 {
    let n = h.len();
    (1..n)
        .find(|&k| at(h, stance as isize + dir * k as isize) > band)
        .map_or(0.0, |k| (k - 1) as f32)
}

/// A bend found less than half way from stance to where the marker
/// leaves its contact band, and more than one bend spread before it, is
/// not the corner of a lift: the marker has no resting phase there, only
/// the bottom of a V or U that it passes through (a paw touching down and
/// pushing off in one motion, a marker that sinks through the floor and
/// rises again), whose greatest upward bend is its lowest point, which
/// would put lift and land on the stance sample. Such a marker is down
/// for as long as it stays in its band. A real corner (a flat that ends
/// in a rise) lies within a spread of the exit, however near stance.
fn corner_or_exit(bend: f32, exit: f32, spread: usize) -> f32 {
    if bend < TOUCH_AND_GO * exit && exit - bend > spread as f32 {
        exit
    } else {
        bend
    }
}

/// One marker's height curve with its lowest height: a marker that never
/// comes near the ground (a heel in a tiptoe run) takes no part.
struct Marker<'a> {
    h: &'a [f32],
    min: f32,
    noise: f32,
}

/// Cyclic centred moving average over `width` samples.
fn smooth(h: &[f32], width: usize) -> Vec<f32> {
    if width <= 1 {
        return h.to_vec();
    }
    let n = h.len() as isize;
    let half = (width / 2) as isize;
    let count = (2 * half + 1) as f32;
    (0..n)
        .map(|i| {
            (-half..=half)
                .map(|d| h[(i + d).rem_euclid(n) as usize])
                .sum::<f32>()
                / count
        })
        .collect()
}

/// A robust estimate of the noise on a height curve: the median absolute
/// second difference (a clean curve is piecewise smooth, so its second
/// differences are near zero almost everywhere).
fn noise_level(h: &[f32]) -> f32 {
    let n = h.len() as isize;
    let mut d: Vec<f32> = (0..n)
        .map(|i| (at(h, i + 1) - 2.0 * at(h, i) + at(h, i - 1)).abs())
        .collect();
    if d.is_empty() {
        return 0.0;
    }
    let mid = d.len() / 2;
    *d.select_nth_unstable_by(mid, f32::total_cmp).1
}

/// The key times of one leg from its heel and toe heights, base positions
/// and stance sample.
pub fn key_times(
    heel_h: &[f32],
    toe_h: &[f32],
    base: &[Vec3],
    stance: usize,
    scales: &Scales,
    options: &AnalysisOptions,
) -> Result<KeyTimes, KeyTimeError> {
    let Scales {
        range,
        leg_length,
        samples_per_key,
    } = *scales;
    let n = heel_h.len();
    // A foot whose markers rise less than this never really leaves the
    // ground: idle sway and capture noise, not steps.
    if range < MIN_STEP_HEIGHT * leg_length {
        let lowest = heel_h.iter().chain(toe_h).copied().fold(f32::MAX, f32::min);
        return Err(if lowest > MIN_STEP_HEIGHT * leg_length {
            KeyTimeError::NeverGrounded
        } else {
            KeyTimeError::NeverLifts
        });
    }
    let nf = n as f32;
    let range = range.max(1e-6);
    // Bends are measured over at least one key interval: between keys the
    // curve is the interpolator's, and its small wiggles are not lifts.
    let spread = ((options.bend_spread * nf / 200.0)
        .max(samples_per_key)
        .round() as usize)
        .clamp(1, n / 8 + 1);
    let lowest = |h: &[f32]| h.iter().copied().fold(f32::MAX, f32::min);
    // Smooth over a key interval: per-key capture noise averages out, and
    // a moving average leaves a corner where it was.
    let width = (samples_per_key.round() as usize).clamp(1, n / 16 + 1);
    let smoothed: Vec<Vec<f32>> = [heel_h, toe_h]
        .into_iter()
        .map(|h| smooth(h, width))
        .collect();
    let markers: Vec<Marker> = smoothed
        .iter()
        .map(|h| Marker {
            h,
            min: lowest(h),
            noise: noise_level(h),
        })
        .collect();
    let ground = markers.iter().map(|m| m.min).fold(f32::MAX, f32::min);
    // Heights are above the clips' floor: a foot whose lowest point stays
    // well above it never stands on anything.
    if ground > MIN_STEP_HEIGHT * leg_length + 0.25 * range {
        return Err(KeyTimeError::NeverGrounded);
    }
    // A marker that never gets within a quarter of the range of the lowest
    // point is not a contact point.
    let contact: Vec<&Marker> = markers
        .iter()
        .filter(|m| m.min <= ground + 0.25 * range)
        .collect();
    if contact.is_empty() {
        return Err(KeyTimeError::NeverGrounded);
    }
    let mut fwd = Vec::new();
    let mut back = Vec::new();
    for m in &contact {
        // Above where the marker stands at stance by a tenth of the range,
        // and well above what noise alone reaches. (Not above its lowest
        // point: a toe that dips below the floor as the heel rises, as in
        // many game clips, would stand "above the threshold" all stance.)
        //
        // The tenth is capped at `contact_height` leg lengths: a run's
        // heel kicks up past the knee (RobotExpressive's Running: a range
        // of 1.15 leg lengths), and a tenth of that would count a foot
        // still 0.11 leg lengths up, decelerating in the air before it
        // touches, as down: the bend search then finds that deceleration
        // instead of the contact, and land came 0.044 cycle early.
        let level = m.min.max(m.h[stance]);
        let height = (options.lift_height * range)
            .min(options.contact_height * leg_length)
            .max(4.0 * m.noise);
        let threshold = level + height;
        let f = bend_search(m.h, stance, 1, spread, range, threshold);
        let b = bend_search(m.h, stance, -1, spread, range, threshold);
        // Where the marker leaves (forwards) and enters (backwards) its
        // contact band: within that height of where it stands at
        // stance, or of the floor if it sinks through it there (real
        // cycles press feet through the floor; below it a marker is on
        // the ground whatever its own lowest point).
        let band = level.max(0.0) + height;
        let out_fwd = band_exit(m.h, stance, 1, band);
        let out_back = band_exit(m.h, stance, -1, band);
        match (f, b) {
            (Some(f), Some(b)) => {
                fwd.push(corner_or_exit(f, out_fwd, spread));
                back.push(corner_or_exit(b, out_back, spread));
            }
            _ => return Err(KeyTimeError::NeverLifts),
        }
    }
    let c1 = linear_end(base, stance, 1, spread, options.linear_tolerance);
    let c2 = linear_end(base, stance, -1, spread, options.linear_tolerance);

    let to_f = |k: f32| k / nf;
    let (c1, c2) = (c1 as f32, c2 as f32);
    let min = |v: &[f32]| v.iter().copied().fold(f32::MAX, f32::min);
    let max = |v: &[f32]| v.iter().copied().fold(0.0, f32::max);
    // A foot that has stopped moving with the ground has begun to leave
    // it, whatever its height: the Fox's Walk drags each front paw
    // forward along the floor, 0.15 leg lengths ahead of the ground's
    // motion, for a tenth of a cycle before it rises. (Lift is never
    // after liftoff, which the linear motion already bounds.)
    let lift = to_f(min(&fwd).min(c1));
    let liftoff = to_f(max(&fwd).min(c1)).max(lift);
    // Backwards offsets: the larger reaches earlier in the cycle.
    let strike = 1.0 - to_f(max(&back).min(c2));
    let land = (1.0 - to_f(min(&back))).max(strike);
    let strike = strike.max(liftoff);
    let e = options.min_roll;
    Ok(KeyTimes {
        lift,
        liftoff,
        strike,
        land,
        postlift: liftoff.max(lift + e).min(land),
        preland: strike.min(land - e).max(lift),
        linear_end: to_f(c1).min(0.5),
        linear_start: 1.0 - to_f(c2).min(0.5),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scales(range: f32) -> Scales {
        Scales {
            range,
            leg_length: 1.0,
            samples_per_key: 1.0,
        }
    }

    /// A foot flat on the ground except a sine-shaped swing between
    /// samples `a` and `b`.
    fn swing(n: usize, a: usize, b: usize) -> Vec<f32> {
        (0..n)
            .map(|i| {
                if i > a && i < b {
                    0.1 * (std::f32::consts::PI * (i - a) as f32 / (b - a) as f32).sin()
                } else {
                    0.0
                }
            })
            .collect()
    }

    #[test]
    fn corners_of_a_swing_are_lift_and_strike() {
        let n = 200;
        let h = swing(n, 80, 160);
        // The base moves back at 1 unit/sample while planted, forward in swing.
        let base: Vec<Vec3> = (0..n)
            .map(|i| {
                // Back 120 while planted (samples 160..200 and 0..80),
                // forward 120 in the swing: a closed loop.
                let z = if i <= 80 {
                    -(i as f32)
                } else if i < 160 {
                    -80.0 + 120.0 * (i - 80) as f32 / 80.0
                } else {
                    40.0 - (i as f32 - 160.0)
                };
                Vec3::new(0.0, 0.0, z)
            })
            .collect();
        let stance = 20;
        let k = key_times(
            &h,
            &h,
            &base,
            stance,
            &scales(0.1),
            &AnalysisOptions::default(),
        )
        .unwrap();
        assert!((k.lift - 60.0 / 200.0).abs() <= 1.0 / 200.0, "{k:?}");
        assert!((k.strike - 140.0 / 200.0).abs() <= 1.0 / 200.0, "{k:?}");
        assert!(k.lift <= k.liftoff && k.liftoff <= k.strike && k.strike <= k.land);
        assert!(k.postlift >= k.lift + 0.2 - 1e-6 || k.postlift == k.land);
    }

    #[test]
    fn a_foot_dragged_forward_before_it_rises_has_begun_to_lift() {
        // As `corners_of_a_swing_are_lift_and_strike`, but the foot stops
        // moving back with the ground at sample 60 and slides forward
        // flat on the floor until it rises at 80 (the Fox's Walk drags
        // its front paws so). Its lift is where its motion left the
        // ground's, 40 samples after stance, not where it rose (60).
        let n = 200;
        let h = swing(n, 80, 160);
        let base: Vec<Vec3> = (0..n)
            .map(|i| {
                let z = if i <= 60 {
                    -(i as f32)
                } else if i <= 80 {
                    -60.0 + (i - 60) as f32
                } else if i < 160 {
                    -40.0 + 80.0 * (i - 80) as f32 / 80.0
                } else {
                    40.0 - (i as f32 - 160.0)
                };
                Vec3::new(0.0, 0.0, z)
            })
            .collect();
        let k = key_times(&h, &h, &base, 20, &scales(0.1), &AnalysisOptions::default()).unwrap();
        assert!(k.lift < 45.0 / 200.0 && k.lift > 38.0 / 200.0, "{k:?}");
        assert!(k.lift <= k.liftoff && k.liftoff <= k.strike && k.strike <= k.land);
    }

    #[test]
    fn a_touch_and_go_contact_is_planted_while_in_its_band() {
        // A V-shaped contact with no resting phase, pressed 2 cm through
        // the floor at its bottom (sample 100), rising to 10 cm 40
        // samples either side: its greatest bend is its bottom, which must
        // not become both lift and land. It is in its band (a tenth of the
        // 12 cm range above the floor) for 10 samples either side.
        let n = 200;
        let h: Vec<f32> = (0..n)
            .map(|i| -0.02 + 0.12 * ((i as f32 - 100.0).abs() / 40.0).min(1.0))
            .collect();
        let base: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(0.0, 0.0, -(i as f32 - 100.0)))
            .collect();
        let k = key_times(
            &h,
            &h,
            &base,
            100,
            &scales(0.12),
            &AnalysisOptions::default(),
        )
        .unwrap();
        assert!((k.lift - 10.0 / 200.0).abs() <= 1.0 / 200.0, "{k:?}");
        assert!((k.land - 190.0 / 200.0).abs() <= 1.0 / 200.0, "{k:?}");
    }

    #[test]
    fn a_foot_slowing_in_the_air_lands_where_it_touches() {
        // A run's high swing (range one leg length): planted on samples
        // 180..300 (wrapping), up to 1.0 at 140, down fast to 0.08 at
        // 170, then slowly to the floor at 180. The corner at 170, where
        // the foot slows 8 % of a leg up, bends more than the touch at
        // 180; it lies within a tenth of the range of the floor, so only
        // the contact height keeps the search off it.
        let n = 200;
        let h: Vec<f32> = (0..n)
            .map(|i| match i {
                0..=100 | 180.. => 0.0,
                101..=140 => (i - 100) as f32 / 40.0,
                141..=170 => 1.0 - 0.92 * (i - 140) as f32 / 30.0,
                _ => 0.08 * (180 - i) as f32 / 10.0,
            })
            .collect();
        let base: Vec<Vec3> = (0..n)
            .map(|i| {
                let z = match i {
                    0..=100 => 20.0 - i as f32,
                    101..=179 => -80.0 + 120.0 * (i - 100) as f32 / 80.0,
                    _ => 40.0 - (i as f32 - 180.0),
                };
                Vec3::new(0.0, 0.0, z)
            })
            .collect();
        let stance = 50;
        let options = AnalysisOptions::default();
        let k = key_times(&h, &h, &base, stance, &scales(1.0), &options).unwrap();
        assert!((k.land - 130.0 / 200.0).abs() <= 1.0 / 200.0, "{k:?}");
        // Counting a tenth of the range as down finds the slowing instead
        // (at 0.60, held back to 0.64 by where the base's planted motion
        // starts).
        let loose = AnalysisOptions {
            contact_height: 1.0,
            ..options
        };
        let k = key_times(&h, &h, &base, stance, &scales(1.0), &loose).unwrap();
        assert!(k.land < 130.0 / 200.0 - 0.005, "{k:?}");
    }

    #[test]
    fn flat_foot_never_lifts() {
        let h = vec![0.0; 100];
        let base = vec![Vec3::ZERO; 100];
        assert_eq!(
            key_times(&h, &h, &base, 0, &scales(0.0), &AnalysisOptions::default()),
            Err(KeyTimeError::NeverLifts)
        );
    }
}

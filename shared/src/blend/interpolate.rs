//! SPEC 3.1: blend weights from a velocity by **polar gradient band
//! interpolation** (Johansen 2009; Unity's Mecanim calls its version of it
//! "gradient band interpolation" in polar coordinates).
//!
//! # Samples
//!
//! Every sample is a point in velocity space, a [`Vec3`] in character
//! space: x (sideways) and z (forwards) are the ground-plane velocity in
//! m/s. Ground locomotion has no vertical velocity, so **y is free for a
//! third axis**, typically the angular velocity times a length so that all
//! three axes are speeds. The method itself only uses angles between
//! vectors and their lengths, so it works the same in two or three
//! dimensions. The grounded pose is the origin.
//!
//! # The method, top to bottom
//!
//! For a query `q` and every sample `i`, and every other sample `j`, the
//! query is measured against the *band* from `i` to `j` in a polar space:
//!
//! - first axis: angle × multiplier (2 between two moving samples, 1 when
//!   one of them is the origin, where the angle is taken from the query);
//! - second axis: magnitude divided by the pair's mean magnitude.
//!
//! With `v_ij` the band from `i` to `j` and `v_iq` from `i` to the query,
//! the pair's value is `1 − (v_ij · v_iq) / |v_ij|²`: 1 at `i`, 0 at `j`,
//! linear in between, constant across the band. The weight of `i` is the
//! minimum of its pair values (and of 1), zero if any is negative; the
//! weights are then normalised to sum 1.
//!
//! Measuring angles instead of positions makes directions interpolate
//! around the circle: between "forwards at 1 m/s" and "left at 1 m/s" the
//! query "diagonal at 1 m/s" gets half of each, not a slower blend that
//! cuts through the middle.
//!
//! # The query's angle along a band, on the whole circle
//!
//! Johansen's angle of the query along the band `i → j` is the signed angle
//! from `i` towards `j`. On the circle that angle has to jump somewhere
//! (from +π to −π at the direction opposite `i`), so the weights jump
//! there unless other samples happen to cover the jump, and it is
//! undefined when `i` and `j` are opposite. We use
//! `φ = (θ_ij + d_i − d_j) / 2`, where `d_i`, `d_j` are the unsigned angles
//! from the query to `i` and `j` and `θ_ij` the angle between them. On the
//! short arc from `i` to `j` this *is* the signed angle (`d_i + d_j =
//! θ_ij`); beyond `j` it stays at `θ_ij`, behind `i` it stays at 0, and on
//! the far side it folds back continuously. So each pair's value is the
//! original's wherever the query lies on the short arc between the two
//! samples, the weights are continuous in the query's direction for any
//! set of samples, no rotation axis is needed (opposite samples just work)
//! and the method is the same in any dimension.
//!
//! # Degenerate input
//!
//! - Identical samples share their weight equally (the pair between them
//!   carries no information and is skipped).
//! - A query that is not finite gets all weight on the slowest sample (the
//!   grounded pose when there is one; the first among equals).
//! - A query faster than every sample is shortened to the fastest
//!   sample's speed, direction kept: beyond it the weights stay put. The
//!   run time stretches the blended cycle to the actual speed (SPEC 3.2),
//!   so the blend need not extrapolate, and extrapolating the magnitude
//!   axis would let a fast sample in another direction take over from the
//!   sample whose direction the query has (with "left at 1 m/s" and
//!   "forwards at 3.5 m/s", a query far out to the left would end up on
//!   forwards). No arithmetic can overflow either.
//! - Should every value come out zero (no sample set here does that, but
//!   the formula does not exclude it), all weight goes to the nearest
//!   sample.

use crate::Error;
use glam::Vec3;

/// Largest accepted sample component, m/s: keeps every product finite.
const MAX_SAMPLE: f32 = 1.0e6;
/// Queries up to this component size are measured exactly as the samples
/// are (so a query equal to a sample gives bit-identical angles); larger
/// ones are scaled down first so their squares cannot overflow.
const PLAIN_QUERY: f32 = 1.0e18;
/// Smaller ones likewise, or their squares would vanish.
const TINY_QUERY: f32 = 1.0e-18;
/// Below this fraction of the fastest sample's speed a sample is the
/// origin, and two samples closer than it are the same.
const SAME: f32 = 1.0e-6;

/// The angle multiplier between two moving samples (SPEC 3.1).
const ANGLE_MULTIPLIER: f32 = 2.0;

/// What a pair of samples is, with what its band needs precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Pair {
    /// The same sample twice: no band.
    Same,
    /// Both moving: the band is fixed.
    Moving {
        /// Angle between the two directions, radians.
        theta: f32,
        /// 1 / mean magnitude of the pair.
        inv_mean: f32,
        /// `|s_i|` and `|s_j|` over the mean magnitude.
        m_i: f32,
        m_j: f32,
        /// `|v_ij|²`.
        band_sq: f32,
    },
    /// `i` is the origin, `j` moves: the band's angle is the query's angle
    /// to `j`, so it is built per query.
    FromOrigin { inv_mean: f32 },
    /// `i` moves, `j` is the origin.
    ToOrigin { inv_mean: f32 },
}

/// Polar gradient band interpolation over a fixed set of velocity samples.
///
/// Set-up precomputes every ordered pair; [`weights`](Self::weights) then
/// costs O(n²) and allocates nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct PolarGradientBands {
    samples: Vec<Vec3>,
    /// Unit direction of every sample (zero for the origin).
    directions: Vec<Vec3>,
    /// `|s_i|`.
    magnitudes: Vec<f32>,
    /// `pairs[i * n + j]`; the diagonal is [`Pair::Same`].
    pairs: Vec<Pair>,
    /// Speed of the fastest sample.
    max_magnitude: f32,
}

/// Unsigned angle between two unit (or zero) vectors, radians in [0, π].
/// `atan2` is accurate near 0 and π where `acos` is not; zero vectors give
/// 0 instead of NaN.
#[inline]
fn angle(a: Vec3, b: Vec3) -> f32 {
    a.cross(b).length().atan2(a.dot(b))
}

impl PolarGradientBands {
    /// Prepares the interpolation. Fails with [`Error::Invalid`] when there
    /// are no samples or a sample is not finite or beyond ±10⁶ m/s.
    pub fn new(samples: &[Vec3]) -> Result<Self, Error> {
        if samples.is_empty() {
            return Err(Error::invalid(
                "blend interpolation needs at least one sample",
            ));
        }
        for (i, s) in samples.iter().enumerate() {
            if !s.is_finite() || s.abs().max_element() > MAX_SAMPLE {
                return Err(Error::invalid(format!(
                    "blend sample {i} is {s}; every component must be finite and within ±{MAX_SAMPLE} m/s"
                )));
            }
        }
        let magnitudes: Vec<f32> = samples.iter().map(|s| s.length()).collect();
        let max_magnitude = magnitudes.iter().copied().fold(0.0, f32::max);
        let same = SAME * max_magnitude;
        let is_origin = |k: usize| magnitudes[k] <= same;
        let directions: Vec<Vec3> = samples
            .iter()
            .enumerate()
            .map(|(k, s)| {
                if is_origin(k) {
                    Vec3::ZERO
                } else {
                    *s / magnitudes[k]
                }
            })
            .collect();

        let n = samples.len();
        let mut pairs = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                let pair = if i == j
                    || (samples[i] - samples[j]).length() <= same
                    || (is_origin(i) && is_origin(j))
                {
                    Pair::Same
                } else if is_origin(i) {
                    Pair::FromOrigin {
                        inv_mean: 2.0 / magnitudes[j],
                    }
                } else if is_origin(j) {
                    Pair::ToOrigin {
                        inv_mean: 2.0 / magnitudes[i],
                    }
                } else {
                    let theta = angle(directions[i], directions[j]);
                    let inv_mean = 2.0 / (magnitudes[i] + magnitudes[j]);
                    let m_i = magnitudes[i] * inv_mean;
                    let m_j = magnitudes[j] * inv_mean;
                    let a = ANGLE_MULTIPLIER * theta;
                    let band_sq = a * a + (m_j - m_i) * (m_j - m_i);
                    if band_sq > 0.0 {
                        Pair::Moving {
                            theta,
                            inv_mean,
                            m_i,
                            m_j,
                            band_sq,
                        }
                    } else {
                        Pair::Same
                    }
                };
                pairs.push(pair);
            }
        }
        Ok(Self {
            samples: samples.to_vec(),
            directions,
            magnitudes,
            pairs,
            max_magnitude,
        })
    }

    /// Number of samples (the length `weights` expects).
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Always false: construction needs a sample.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The samples as given.
    pub fn samples(&self) -> &[Vec3] {
        &self.samples
    }

    /// Writes one weight per sample into `out` (same order as the
    /// samples): each in [0, 1], summing to 1. See the module docs for the
    /// fallbacks on degenerate queries. Fails only when `out.len()` is not
    /// the number of samples (then `out` is left untouched).
    pub fn weights(&self, query: Vec3, out: &mut [f32]) -> Result<(), Error> {
        let n = self.samples.len();
        if out.len() != n {
            return Err(Error::invalid(format!(
                "blend weights: the output has {} slots for {n} samples",
                out.len()
            )));
        }
        if !query.is_finite() {
            self.all_on(self.slowest(), out);
            return Ok(());
        }
        let (q_dir, q_mag) = self.bounded(query);

        let mut total = 0.0;
        for (i, w) in out.iter_mut().enumerate() {
            let d_i = angle(q_dir, self.directions[i]);
            let mut value: f32 = 1.0;
            for j in 0..n {
                let v = match self.pairs[i * n + j] {
                    Pair::Same => continue,
                    Pair::Moving {
                        theta,
                        inv_mean,
                        m_i,
                        m_j,
                        band_sq,
                    } => {
                        let d_j = angle(q_dir, self.directions[j]);
                        // The query's angle along the band (module docs).
                        let phi = (0.5 * (theta + d_i - d_j)).clamp(0.0, theta);
                        let m_q = q_mag * inv_mean;
                        let band = (ANGLE_MULTIPLIER * theta, m_j - m_i);
                        let to_q = (ANGLE_MULTIPLIER * phi, m_q - m_i);
                        1.0 - (band.0 * to_q.0 + band.1 * to_q.1) / band_sq
                    }
                    Pair::FromOrigin { inv_mean } => {
                        // Band (ψ, 2) from the origin, query at (0, m_q):
                        // ψ is the query's angle to j, multiplier 1.
                        let psi = angle(q_dir, self.directions[j]);
                        let m_q = q_mag * inv_mean;
                        1.0 - 2.0 * m_q / (psi * psi + 4.0)
                    }
                    Pair::ToOrigin { inv_mean } => {
                        // Band (ψ, −2) from i, query at (ψ, m_q − 2): ψ is
                        // the query's angle to i. The two origin cases
                        // always sum to 1.
                        let m_q = q_mag * inv_mean;
                        let band_sq = d_i * d_i + 4.0;
                        1.0 - (d_i * d_i - 2.0 * (m_q - 2.0)) / band_sq
                    }
                };
                if v < value {
                    value = v;
                }
                if value <= 0.0 {
                    break;
                }
            }
            *w = value.max(0.0);
            total += *w;
        }

        if total > 0.0 && total.is_finite() {
            for w in out.iter_mut() {
                *w /= total;
            }
        } else {
            self.all_on(self.nearest(q_dir * q_mag), out);
        }
        Ok(())
    }

    /// The finite `query` as a unit direction (zero for the zero query) and
    /// a magnitude no larger than the fastest sample's.
    fn bounded(&self, query: Vec3) -> (Vec3, f32) {
        let largest = query.abs().max_element();
        if largest == 0.0 {
            return (Vec3::ZERO, 0.0);
        }
        let (dir, mag) = if (TINY_QUERY..=PLAIN_QUERY).contains(&largest) {
            let mag = query.length();
            (query / mag, mag)
        } else {
            let scaled = query / largest;
            let len = scaled.length();
            (scaled / len, largest * len)
        };
        (dir, mag.min(self.max_magnitude))
    }

    /// Index of the slowest sample (first among equals).
    fn slowest(&self) -> usize {
        let mut best = 0;
        for (k, m) in self.magnitudes.iter().enumerate() {
            if *m < self.magnitudes[best] {
                best = k;
            }
        }
        best
    }

    /// Index of the sample nearest to `q` (first among equals).
    fn nearest(&self, q: Vec3) -> usize {
        let mut best = 0;
        let mut best_d = f32::INFINITY;
        for (k, s) in self.samples.iter().enumerate() {
            let d = s.distance_squared(q);
            if d < best_d {
                best = k;
                best_d = d;
            }
        }
        best
    }

    fn all_on(&self, k: usize, out: &mut [f32]) {
        for (i, w) in out.iter_mut().enumerate() {
            *w = if i == k { 1.0 } else { 0.0 };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const F: Vec3 = Vec3::new(0.0, 0.0, 1.0);
    const B: Vec3 = Vec3::new(0.0, 0.0, -1.0);
    const L: Vec3 = Vec3::new(1.0, 0.0, 0.0);
    const R: Vec3 = Vec3::new(-1.0, 0.0, 0.0);

    fn weights(bands: &PolarGradientBands, q: Vec3) -> Vec<f32> {
        let mut w = vec![f32::NAN; bands.len()];
        bands.weights(q, &mut w).unwrap();
        w
    }

    fn on_circle(angle: f32, radius: f32) -> Vec3 {
        Vec3::new(angle.sin(), 0.0, angle.cos()) * radius
    }

    /// Sample sets that cover different shapes: all round, with the
    /// origin, all on one line (a biped with backwards cycles), and all in
    /// one half-plane (where the original signed angle jumps).
    fn sets() -> Vec<Vec<Vec3>> {
        vec![
            vec![F, B, L, R],
            vec![Vec3::ZERO, F, B, L, R, F * 3.0, L * 2.5],
            vec![Vec3::ZERO, F * 1.4, F * 3.5, B * 1.4, B * 3.5],
            vec![F, L],
            vec![Vec3::ZERO, F, L * 2.0],
            vec![F * 1.3],
        ]
    }

    fn check_partition(w: &[f32], what: &str) {
        let sum: f32 = w.iter().sum();
        assert!((sum - 1.0).abs() < 1e-5, "{what}: sum {sum} of {w:?}");
        assert!(w.iter().all(|x| (0.0..=1.0).contains(x)), "{what}: {w:?}");
    }

    #[test]
    fn weights_are_a_partition_of_unity_everywhere() {
        for set in sets() {
            let bands = PolarGradientBands::new(&set).unwrap();
            for k in 0..72 {
                for r in [0.0, 0.05, 0.5, 1.0, 1.7, 4.0, 100.0] {
                    let a = k as f32 * 5.0f32.to_radians();
                    let q = on_circle(a, r) + Vec3::Y * (k % 3) as f32 * 0.1;
                    check_partition(&weights(&bands, q), &format!("{set:?} at {q}"));
                }
            }
        }
    }

    #[test]
    fn exact_at_samples() {
        for set in sets() {
            let bands = PolarGradientBands::new(&set).unwrap();
            for (k, s) in set.iter().enumerate() {
                let w = weights(&bands, *s);
                for (i, x) in w.iter().enumerate() {
                    let want = if i == k { 1.0 } else { 0.0 };
                    assert!((x - want).abs() < 1e-6, "{set:?} at sample {k}: {w:?}");
                }
            }
        }
    }

    #[test]
    fn continuous_round_the_circle() {
        for set in sets() {
            let bands = PolarGradientBands::new(&set).unwrap();
            for r in [0.3, 1.0, 1.4, 2.45, 6.0] {
                let mut prev = weights(&bands, on_circle(0.0, r));
                let steps = (std::f32::consts::TAU / 1e-3) as usize + 1;
                let mut worst: f32 = 0.0;
                for k in 1..=steps {
                    let w = weights(&bands, on_circle(k as f32 * 1e-3, r));
                    for (a, b) in w.iter().zip(&prev) {
                        worst = worst.max((a - b).abs());
                    }
                    prev = w;
                }
                assert!(worst < 5e-3, "{set:?} radius {r}: a step of {worst}");
            }
        }
    }

    #[test]
    fn continuous_in_speed() {
        for set in sets() {
            let bands = PolarGradientBands::new(&set).unwrap();
            for a in [0.0f32, 0.4, 1.0, 2.0, 3.0, 4.5] {
                let mut prev = weights(&bands, Vec3::ZERO);
                let mut worst: f32 = 0.0;
                for k in 1..=5000 {
                    let w = weights(&bands, on_circle(a, k as f32 * 1e-3));
                    if k > 1 {
                        for (x, y) in w.iter().zip(&prev) {
                            worst = worst.max((x - y).abs());
                        }
                    }
                    prev = w;
                }
                assert!(worst < 5e-3, "{set:?} angle {a}: a step of {worst}");
            }
        }
    }

    #[test]
    fn diagonal_between_forward_and_left_is_half_each() {
        let bands = PolarGradientBands::new(&[F, B, L, R]).unwrap();
        let w = weights(&bands, on_circle(45f32.to_radians(), 1.0));
        assert!(
            (w[0] - 0.5).abs() < 1e-5 && (w[2] - 0.5).abs() < 1e-5,
            "{w:?}"
        );
        assert!(w[1].abs() < 1e-6 && w[3].abs() < 1e-6, "{w:?}");
        // 30° round from forward: two thirds forward, one third left.
        let w = weights(&bands, on_circle(30f32.to_radians(), 1.0));
        assert!((w[0] - 2.0 / 3.0).abs() < 1e-5, "{w:?}");
        assert!((w[2] - 1.0 / 3.0).abs() < 1e-5, "{w:?}");
    }

    #[test]
    fn half_speed_is_half_grounded() {
        let bands = PolarGradientBands::new(&[Vec3::ZERO, F, B, L, R]).unwrap();
        let w = weights(&bands, F * 0.5);
        assert!(
            (w[0] - 0.5).abs() < 1e-5 && (w[1] - 0.5).abs() < 1e-5,
            "{w:?}"
        );
        let w = weights(&bands, Vec3::ZERO);
        assert!((w[0] - 1.0).abs() < 1e-6, "{w:?}");
        // Between two speeds along one direction: linear in speed.
        let bands = PolarGradientBands::new(&[Vec3::ZERO, F * 1.4, F * 3.5]).unwrap();
        let w = weights(&bands, F * 2.45);
        assert!(
            (w[1] - 0.5).abs() < 1e-5 && (w[2] - 0.5).abs() < 1e-5,
            "{w:?}"
        );
    }

    #[test]
    fn opposite_samples_split_the_side_evenly() {
        let bands = PolarGradientBands::new(&[F, B]).unwrap();
        for q in [L, R, L * 3.0] {
            let w = weights(&bands, q);
            assert!((w[0] - 0.5).abs() < 1e-5, "{q}: {w:?}");
        }
    }

    #[test]
    fn far_queries_go_to_the_nearest_direction() {
        let bands = PolarGradientBands::new(&[Vec3::ZERO, F, F * 3.5, L]).unwrap();
        let w = weights(&bands, on_circle(0.1, 1.0e4));
        assert!(w[2] > 0.9, "{w:?}");
        // Far out to the left: mostly the left sample (hand-worked: 8/9
        // against 1/9 for forwards at 3.5 m/s), however far.
        let near = weights(&bands, L * 3.5);
        assert!((near[3] - 0.889).abs() < 2e-3, "{near:?}");
        for k in [10.0, 1.0e4, 1.0e30] {
            let w = weights(&bands, L * k);
            for (a, b) in w.iter().zip(&near) {
                assert!((a - b).abs() < 1e-6, "{k}: {w:?} vs {near:?}");
            }
        }
        let w = weights(&bands, Vec3::new(f32::MAX, 0.0, f32::MAX));
        check_partition(&w, "huge");
    }

    #[test]
    fn non_finite_queries_go_to_the_slowest_sample() {
        let bands = PolarGradientBands::new(&[F, Vec3::ZERO, L]).unwrap();
        for q in [
            Vec3::NAN,
            Vec3::new(f32::INFINITY, 0.0, 0.0),
            Vec3::new(0.0, f32::NEG_INFINITY, 1.0),
        ] {
            assert_eq!(weights(&bands, q), vec![0.0, 1.0, 0.0]);
        }
        let bands = PolarGradientBands::new(&[F * 2.0, L]).unwrap();
        assert_eq!(weights(&bands, Vec3::NAN), vec![0.0, 1.0]);
    }

    #[test]
    fn duplicates_share_their_weight() {
        let bands = PolarGradientBands::new(&[Vec3::ZERO, F, F, Vec3::ZERO]).unwrap();
        let w = weights(&bands, F);
        assert!(
            (w[1] - 0.5).abs() < 1e-6 && (w[2] - 0.5).abs() < 1e-6,
            "{w:?}"
        );
        let w = weights(&bands, Vec3::ZERO);
        assert!(
            (w[0] - 0.5).abs() < 1e-6 && (w[3] - 0.5).abs() < 1e-6,
            "{w:?}"
        );
        let w = weights(&bands, F * 0.25);
        check_partition(&w, "between duplicates");
        let bands = PolarGradientBands::new(&[Vec3::ZERO; 3]).unwrap();
        let w = weights(&bands, F);
        assert!(w.iter().all(|x| (x - 1.0 / 3.0).abs() < 1e-6), "{w:?}");
    }

    #[test]
    fn one_sample_takes_everything() {
        let bands = PolarGradientBands::new(&[L]).unwrap();
        for q in [Vec3::ZERO, F, L * 9.0, Vec3::NAN] {
            assert_eq!(weights(&bands, q), vec![1.0]);
        }
    }

    #[test]
    fn random_sets_and_queries_never_break() {
        // A fixed linear congruential sequence: deterministic "random".
        let mut state = 0x2545_f491_u32;
        let mut next = move || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 24) as f32
        };
        let extremes = [
            0.0,
            1.0e-30,
            -1.0e-7,
            1.0e6,
            -1.0e6,
            f32::MAX,
            f32::MIN_POSITIVE,
        ];
        for _ in 0..200 {
            let n = 1 + (next() * 7.0) as usize;
            let set: Vec<Vec3> = (0..n)
                .map(|_| {
                    let mut v = Vec3::new(next() - 0.5, 0.0, next() - 0.5) * 8.0;
                    if next() < 0.3 {
                        v.y = next() - 0.5;
                    }
                    if next() < 0.15 {
                        v = Vec3::ZERO;
                    }
                    v
                })
                .collect();
            let bands = PolarGradientBands::new(&set).unwrap();
            for k in 0..40 {
                let q = if k < extremes.len() {
                    Vec3::new(extremes[k], 0.0, -extremes[(k + 3) % extremes.len()])
                } else {
                    Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 20.0
                };
                check_partition(&weights(&bands, q), &format!("{set:?} at {q}"));
            }
            for q in [
                Vec3::X * 1.0e-30,
                Vec3::splat(1.0e-40),
                Vec3::splat(-f32::MAX),
            ] {
                check_partition(&weights(&bands, q), &format!("{set:?} at {q}"));
            }
        }
        // A tiny query keeps its direction (its square would underflow):
        // atan(1/3) = 18.43° round from forwards towards left.
        let bands = PolarGradientBands::new(&[F, L]).unwrap();
        let w = weights(&bands, Vec3::new(1.0, 0.0, 3.0) * 1.0e-30);
        let left = (1.0f32 / 3.0).atan() / std::f32::consts::FRAC_PI_2;
        assert!(
            (w[0] - (1.0 - left)).abs() < 1e-5 && (w[1] - left).abs() < 1e-5,
            "{w:?}"
        );
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(PolarGradientBands::new(&[]).is_err());
        assert!(PolarGradientBands::new(&[F, Vec3::new(f32::NAN, 0.0, 0.0)]).is_err());
        assert!(PolarGradientBands::new(&[F, Vec3::splat(2.0e6)]).is_err());
        let bands = PolarGradientBands::new(&[F, L]).unwrap();
        let mut short = [7.0];
        assert!(bands.weights(F, &mut short).is_err());
        assert_eq!(short, [7.0]);
    }
}

//! Contact timing and foot trajectories, shared by every demo gait.
//!
//! A leg's cycle is counted from its heel strike (`u = 0`) and runs:
//! heel strike → (the foot rotates down about the heel) → toe strike →
//! flat → heel lift → (the foot rotates about the toe joint, toe segment
//! flat) → toe lift → swing → next heel strike. For an in-place cycle the
//! part of the foot that touches the ground slides backwards at exactly the
//! gait speed (`stride` per cycle), which is the truth the analysis must
//! recover.
//!
//! Two properties matter to the analysis and are built in on purpose:
//! - every contact instant lies on a key ([`Contact::on_keys`]), so the
//!   LINEAR-keyed clip has its corners exactly where the truth says;
//! - the marker heights have a corner at every lift and strike: the roll
//!   angle rises linearly from 0 and the swing height is `∝ sin(π s)`, so
//!   "the moment the foot leaves" is a well-defined instant.

use crate::Error;
use glam::{Quat, Vec3};
use std::f32::consts::PI;

/// Fewest keys a cycle may have: a key per contact phase and a few for the
/// swing. A guard: at [`MIN_FPS`](super::MIN_FPS) the shortest demo cycle,
/// the dog's 0.42 s trot, already has 8.
const MIN_CYCLE_KEYS: u32 = 8;

/// Fewest keys in a swing, so it has an inside (a key strictly between
/// lift and strike) and a recognisable arc.
const MIN_SWING_KEYS: u32 = 3;

/// Keys in a loop of about `period_s` at `fps`: the period rounded to a
/// whole number of keys, so the loop closes exactly on a key.
pub(super) fn cycle_keys(clip: &str, period_s: f32, fps: f32) -> Result<u32, Error> {
    let n = (period_s * fps).round();
    if n < MIN_CYCLE_KEYS as f32 {
        return Err(Error::invalid(format!(
            "demo clip '{clip}' lasts {period_s} s, only {n} keys at {fps} fps; \
             at least {MIN_CYCLE_KEYS} are needed (use fps >= {})",
            (MIN_CYCLE_KEYS as f32 / period_s).ceil()
        )));
    }
    // Bounded by MAX_FPS times the longest demo clip: a few thousand.
    Ok(n as u32)
}

/// A leg's contact events after its heel strike, as fractions of the cycle:
/// `0 <= toe_strike < heel_lift <= toe_lift < 1`. `toe_strike == 0` is a
/// flat landing; `heel_lift == toe_lift` is no roll at lift-off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Contact {
    pub toe_strike: f32,
    pub heel_lift: f32,
    pub toe_lift: f32,
}

/// [`Contact`] in whole keys of an `n`-key cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct KeyedContact {
    pub n: u32,
    pub toe_strike: u32,
    pub heel_lift: u32,
    pub toe_lift: u32,
}

impl Contact {
    /// Moves every event to the nearest key of an `n`-key cycle, keeping a
    /// roll that exists at least one key long, at least one key flat, and
    /// a swing of at least [`MIN_SWING_KEYS`].
    pub(super) fn on_keys(&self, n: u32, clip: &str) -> Result<KeyedContact, Error> {
        let key = |x: f32| (x * n as f32).round() as u32;
        let toe_strike = if self.toe_strike > 0.0 {
            key(self.toe_strike).max(1)
        } else {
            0
        };
        let heel_lift = key(self.heel_lift).max(toe_strike + 1);
        let toe_lift = if self.toe_lift > self.heel_lift {
            key(self.toe_lift).max(heel_lift + 1)
        } else {
            heel_lift
        };
        if toe_lift + MIN_SWING_KEYS > n {
            return Err(Error::invalid(format!(
                "demo clip '{clip}': {n} keys per cycle are too few for its contact phases; \
                 raise fps"
            )));
        }
        Ok(KeyedContact {
            n,
            toe_strike,
            heel_lift,
            toe_lift,
        })
    }
}

impl KeyedContact {
    /// The events as exact fractions of the cycle.
    pub(super) fn fractions(&self) -> Contact {
        let n = self.n as f32;
        Contact {
            toe_strike: self.toe_strike as f32 / n,
            heel_lift: self.heel_lift as f32 / n,
            toe_lift: self.toe_lift as f32 / n,
        }
    }
}

/// A foot's rigid geometry: model-space vectors in the rest pose, where the
/// foot stands flat on the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct FootGeometry {
    /// Ankle joint → heel marker.
    pub heel: Vec3,
    /// Ankle joint → toe joint (zero for point feet).
    pub toe: Vec3,
    /// Toe joint → toe-tip marker.
    pub tip: Vec3,
}

/// How a step looks, independent of its timing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct StepShape {
    /// Toes-up pitch at heel strike, radians (0 for a flat landing).
    pub strike_pitch: f32,
    /// Heel-up pitch at toe lift, radians (0 when there is no roll).
    pub lift_pitch: f32,
    /// Extra ankle height at mid-swing, metres.
    pub height: f32,
    /// Fraction of the stance's backward velocity the foot still has when
    /// the swing starts and again when it ends: 0 stops it dead (robotic),
    /// 1 matches the ground speed (the foot keeps sliding back a little
    /// before it swings forward, as real feet do).
    pub carry: f32,
    /// Digitigrade legs only: how far the segment above the ankle (the
    /// metatarsus) rotates forward over the planted paw during stance,
    /// radians, like an inverted pendulum; it swings back during the swing.
    pub lean_sweep: f32,
    /// Digitigrade legs only: extra forward tilt of that segment at
    /// mid-swing (the paw trails, folded), radians.
    pub lean_flex: f32,
}

/// A foot at one instant: the ankle target, and the model-space rotations
/// (relative to the rest pose) of the foot and toe segments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct FootPose {
    pub ankle: Vec3,
    pub foot: Quat,
    pub toe: Quat,
    /// Forward tilt (about +X, radians, relative to rest) of the segment
    /// above the ankle; only digitigrade legs use it. It moves no marker.
    pub lean: f32,
}

impl FootPose {
    /// Standing flat with the heel marker at `heel`.
    pub(super) fn planted(geometry: &FootGeometry, heel: Vec3) -> Self {
        Self {
            ankle: heel - geometry.heel,
            foot: Quat::IDENTITY,
            toe: Quat::IDENTITY,
            lean: 0.0,
        }
    }

    #[cfg(test)]
    pub(super) fn heel(&self, g: &FootGeometry) -> Vec3 {
        self.ankle + self.foot * g.heel
    }

    #[cfg(test)]
    pub(super) fn toe_joint(&self, g: &FootGeometry) -> Vec3 {
        self.ankle + self.foot * g.toe
    }

    #[cfg(test)]
    pub(super) fn tip(&self, g: &FootGeometry) -> Vec3 {
        self.toe_joint(g) + self.toe * g.tip
    }
}

/// Rotation that pitches a segment toes-up by `pitch` radians (about the
/// character's X axis; negative = heel up).
fn pitch(pitch: f32) -> Quat {
    Quat::from_rotation_x(-pitch)
}

fn smoothstep(s: f32) -> f32 {
    s * s * (3.0 - 2.0 * s)
}

/// Cubic Hermite from `a` to `b` with the same tangent `m` at both ends.
fn hermite(a: f32, b: f32, m: f32, s: f32) -> f32 {
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * a
        + (s3 - 2.0 * s2 + s) * m
        + (-2.0 * s3 + 3.0 * s2) * b
        + (s3 - s2) * m
}

/// One leg's foot over its in-place cycle, in character space.
#[derive(Clone, Copy, Debug)]
pub(super) struct FootPath {
    geometry: FootGeometry,
    shape: StepShape,
    contact: Contact,
    /// Ground the planted foot slides back per cycle: speed × period.
    stride: f32,
    /// Heel marker at heel strike (on the ground).
    strike_heel: Vec3,
}

impl FootPath {
    /// A path whose planted ankle, at mid-stance and flat, would be at
    /// `(x, ·, center_z)`. A roll of zero length (flat landing, no lift
    /// roll) forces the matching pitch to zero, keeping the path
    /// continuous.
    pub(super) fn new(
        geometry: FootGeometry,
        mut shape: StepShape,
        contact: Contact,
        stride: f32,
        (x, center_z): (f32, f32),
    ) -> Self {
        if contact.toe_strike <= 0.0 {
            shape.strike_pitch = 0.0;
        }
        if contact.toe_lift <= contact.heel_lift {
            shape.lift_pitch = 0.0;
        }
        let strike_z = center_z + stride * contact.toe_lift / 2.0 + geometry.heel.z;
        Self {
            geometry,
            shape,
            contact,
            stride,
            strike_heel: Vec3::new(x, 0.0, strike_z),
        }
    }

    /// The foot at leg-cycle fraction `u` (0 = heel strike; wraps).
    pub(super) fn at(&self, u: f32) -> FootPose {
        let u = u.rem_euclid(1.0);
        FootPose {
            lean: self.lean(u),
            ..self.foot(u)
        }
    }

    fn foot(&self, u: f32) -> FootPose {
        let (c, s) = (&self.contact, &self.shape);
        if u < c.toe_strike {
            self.heel_pivot(u, s.strike_pitch * (1.0 - u / c.toe_strike))
        } else if u < c.heel_lift {
            self.heel_pivot(u, 0.0)
        } else if u < c.toe_lift {
            let roll = (u - c.heel_lift) / (c.toe_lift - c.heel_lift);
            self.toe_pivot(u, -s.lift_pitch * roll)
        } else {
            self.swing((u - c.toe_lift) / (1.0 - c.toe_lift))
        }
    }

    /// Tilt of the segment above the ankle: sweeps forward linearly over
    /// the stance, eases back over the swing.
    fn lean(&self, u: f32) -> f32 {
        let (c, s) = (&self.contact, &self.shape);
        if u < c.toe_lift {
            s.lean_sweep * (u / c.toe_lift - 0.5)
        } else {
            let t = (u - c.toe_lift) / (1.0 - c.toe_lift);
            s.lean_sweep * (0.5 - smoothstep(t)) + s.lean_flex * (PI * t).sin()
        }
    }

    /// Heel on the ground sliding back, foot pitched toes-up by `p`, toe
    /// segment in line with the foot.
    fn heel_pivot(&self, u: f32, p: f32) -> FootPose {
        let heel = self.strike_heel - Vec3::Z * (self.stride * u);
        let foot = pitch(p);
        FootPose {
            ankle: heel - foot * self.geometry.heel,
            foot,
            toe: foot,
            lean: 0.0,
        }
    }

    /// Toe joint fixed to the ground (sliding back), foot pitched by `p`
    /// about it, toe segment flat so the toe tip stays down.
    fn toe_pivot(&self, u: f32, p: f32) -> FootPose {
        let g = &self.geometry;
        let toe_joint = self.strike_heel - Vec3::Z * (self.stride * u) - g.heel + g.toe;
        let foot = pitch(p);
        FootPose {
            ankle: toe_joint - foot * g.toe,
            foot,
            toe: Quat::IDENTITY,
            lean: 0.0,
        }
    }

    /// Swing progress `t` in [0, 1]: the ankle travels from its lift-off
    /// place to the next strike's along a Hermite curve (starting and ending
    /// with `carry` of the ground speed) plus `height · sin(π t)`; the foot
    /// pitch eases from heel-up to toes-up and the toe straightens.
    fn swing(&self, t: f32) -> FootPose {
        let (c, s) = (&self.contact, &self.shape);
        let from = self.toe_pivot(c.toe_lift, -s.lift_pitch).ankle;
        let to = self.heel_pivot(0.0, s.strike_pitch).ankle;
        let ease = smoothstep(t);
        // Tangent in swing-progress units: velocity × swing duration.
        let m = -s.carry * self.stride * (1.0 - c.toe_lift);
        let ankle = Vec3::new(
            from.x + (to.x - from.x) * ease,
            from.y + (to.y - from.y) * ease + s.height * (PI * t).sin(),
            hermite(from.z, to.z, m, t),
        );
        let foot_pitch = -s.lift_pitch + (s.strike_pitch + s.lift_pitch) * ease;
        let toe_bend = s.lift_pitch * (1.0 - ease);
        FootPose {
            ankle,
            foot: pitch(foot_pitch),
            toe: pitch(foot_pitch + toe_bend),
            lean: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A biped-like foot: ankle 8 cm up, heel 6 cm behind, ball 13 cm ahead.
    const FOOT: FootGeometry = FootGeometry {
        heel: Vec3::new(0.0, -0.08, -0.06),
        toe: Vec3::new(0.0, -0.055, 0.13),
        tip: Vec3::new(0.0, -0.025, 0.07),
    };
    const SHAPE: StepShape = StepShape {
        strike_pitch: 0.3,
        lift_pitch: 0.6,
        height: 0.07,
        carry: 0.5,
        lean_sweep: 0.4,
        lean_flex: 0.2,
    };
    const CONTACT: Contact = Contact {
        toe_strike: 0.1,
        heel_lift: 0.4,
        toe_lift: 0.6,
    };

    fn path() -> FootPath {
        FootPath::new(FOOT, SHAPE, CONTACT, 1.5, (0.1, 0.0))
    }

    fn samples(from: f32, to: f32) -> impl Iterator<Item = f32> {
        (0..=200).map(move |i| from + (to - from) * i as f32 / 200.0)
    }

    #[test]
    fn flat_stance_slides_back_at_stride_per_cycle() {
        let p = path();
        let h0 = p.at(CONTACT.toe_strike).heel(&FOOT);
        for u in samples(CONTACT.toe_strike, CONTACT.heel_lift - 1e-4) {
            let f = p.at(u);
            for m in [f.heel(&FOOT), f.tip(&FOOT)] {
                assert!(m.y.abs() < 1e-6, "u {u}: {m}");
            }
            let want = h0.z - 1.5 * (u - CONTACT.toe_strike);
            assert!((f.heel(&FOOT).z - want).abs() < 1e-5);
            assert!((f.heel(&FOOT).x - 0.1).abs() < 1e-6);
        }
    }

    #[test]
    fn rolls_pivot_on_the_right_point() {
        let p = path();
        // Heel strike → toe strike: the heel slides on the ground, toes up.
        for u in samples(0.0, CONTACT.toe_strike - 1e-3) {
            let f = p.at(u);
            assert!(f.heel(&FOOT).y.abs() < 1e-6);
            assert!((f.heel(&FOOT).z - p.strike_heel.z + 1.5 * u).abs() < 1e-5);
            assert!(f.tip(&FOOT).y > 0.0);
        }
        // Heel lift → toe lift: the toe joint slides, the toe tip stays down.
        let t0 = p.at(CONTACT.heel_lift).toe_joint(&FOOT);
        for u in samples(CONTACT.heel_lift + 1e-3, CONTACT.toe_lift - 1e-4) {
            let f = p.at(u);
            assert!(f.tip(&FOOT).y.abs() < 1e-6);
            let tj = f.toe_joint(&FOOT);
            assert!((tj.z - (t0.z - 1.5 * (u - CONTACT.heel_lift))).abs() < 1e-5);
            assert!((tj.y - t0.y).abs() < 1e-6);
            assert!(f.heel(&FOOT).y > 0.0);
        }
    }

    #[test]
    fn path_is_continuous_at_every_event() {
        let p = path();
        for e in [0.0, CONTACT.toe_strike, CONTACT.heel_lift, CONTACT.toe_lift] {
            let (a, b) = (p.at(e - 1e-5), p.at(e + 1e-5));
            assert!((a.ankle - b.ankle).length() < 1e-3, "at {e}");
            assert!(a.foot.angle_between(b.foot) < 1e-3, "at {e}");
            assert!(a.toe.angle_between(b.toe) < 1e-3, "at {e}");
            assert!((a.lean - b.lean).abs() < 1e-3, "at {e}");
        }
    }

    #[test]
    fn swing_clears_the_ground_and_leaves_with_a_corner() {
        let p = path();
        let swing = 1.0 - CONTACT.toe_lift;
        for u in samples(CONTACT.toe_lift + 1e-3, 1.0 - 1e-3) {
            let f = p.at(u);
            assert!(f.heel(&FOOT).y > 0.0 && f.tip(&FOOT).y > 0.0, "u {u}");
        }
        let mid = p.at(CONTACT.toe_lift + swing / 2.0);
        assert!(mid.heel(&FOOT).y.min(mid.tip(&FOOT).y) > 0.03);
        // Right after each event the leaving marker rises at a finite rate:
        // a corner, not a tangential take-off. Height per cycle fraction.
        let d = 1e-3;
        let rate = |y: f32| y / d;
        assert!(rate(p.at(CONTACT.toe_lift + d).tip(&FOOT).y) > 0.2);
        assert!(rate(p.at(CONTACT.heel_lift + d).heel(&FOOT).y) > 0.2);
        assert!(rate(p.at(1.0 - d).heel(&FOOT).y) > 0.2);
        assert!(rate(p.at(CONTACT.toe_strike - d).tip(&FOOT).y) > 0.2);
    }

    #[test]
    fn point_feet_have_no_roll() {
        let point = FootGeometry {
            heel: Vec3::new(0.0, -0.01, 0.0),
            toe: Vec3::ZERO,
            tip: Vec3::new(0.0, -0.01, 0.0),
        };
        let c = Contact {
            toe_strike: 0.0,
            heel_lift: 0.5,
            toe_lift: 0.5,
        };
        let p = FootPath::new(point, SHAPE, c, 0.3, (0.2, 0.0));
        for u in samples(0.0, 0.5 - 1e-4) {
            let f = p.at(u);
            assert_eq!(f.foot, Quat::IDENTITY);
            assert!(f.heel(&point).y.abs() < 1e-6);
        }
        assert!(p.at(0.75).heel(&point).y > 0.05);
    }

    #[test]
    fn events_snap_to_keys() {
        let k = CONTACT.on_keys(30, "walk").expect("enough keys");
        assert_eq!((k.toe_strike, k.heel_lift, k.toe_lift), (3, 12, 18));
        assert_eq!(k.fractions().heel_lift, 12.0 / 30.0);
        // Too short a roll still gets a key; too few keys is an error.
        let short = Contact {
            toe_strike: 0.01,
            ..CONTACT
        };
        assert_eq!(short.on_keys(30, "x").map(|k| k.toe_strike), Ok(1));
        assert!(CONTACT.on_keys(4, "x").is_err());
        assert!(cycle_keys("x", 0.2, 30.0).is_err());
        assert_eq!(cycle_keys("x", 1.1, 24.0), Ok(26));
    }
}

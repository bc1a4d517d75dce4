//! The integer state of one character: what actually travels. Server and
//! client hold the same `Quantized` values bit for bit (decoding an entry
//! reproduces the encoder's input exactly), which is what lets either side
//! code the next frame as a difference against an acknowledged one.

use super::{
    character::{CharacterFrame, FootprintState, LegState},
    layout::Layout,
    normal::{dequantize_normal, quantize_normal},
    quat::{dequantize, quantize, Smallest3, JOINT_BITS, ROOT_BITS},
};
use crate::{math::cyclic, solver::LegPhase};
use glam::{Quat, Vec3};

/// Weight steps: 12 bits over `[0, 1]`.
pub const WEIGHT_MAX: u16 = 4095;

/// Phase steps per cycle (16 bits).
const PHASE_STEPS: f32 = 65536.0;

/// Cycle durations travel in milliseconds (`u16`: up to 65.5 s).
const DURATION_STEPS_PER_S: f32 = 1000.0;

/// A footprint in position units (world) and an octahedral normal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) struct QuantizedFootprint {
    pub heel: [i32; 3],
    pub toe: [i32; 3],
    pub normal: [u16; 2],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) struct QuantizedLeg {
    /// `LegPhase` as 0 planted, 1 lifting, 2 flight, 3 landing.
    pub phase: u8,
    pub cycle: u16,
    pub footprint: QuantizedFootprint,
    pub next: QuantizedFootprint,
}

/// The quantised state of one character (see the module docs). Built by
/// [`Quantized::from_frame`] or by decoding, both of which keep every
/// field in its range; its sizes are its layout's.
#[derive(PartialEq, Eq, Debug)]
pub struct Quantized {
    /// World position of the model origin in `layout.unit`s.
    pub(crate) root_position: [i32; 3],
    pub(crate) root_orientation: Smallest3,
    /// `phase · 2^16`.
    pub(crate) phase: u16,
    /// Milliseconds.
    pub(crate) cycle_duration: u16,
    /// `weight · 4095`.
    pub(crate) weights: Vec<u16>,
    pub(crate) rotations: Vec<Smallest3>,
    /// Offsets from the rest translation in the joint's quantum.
    pub(crate) translations: Vec<[i32; 3]>,
    pub(crate) legs: Vec<QuantizedLeg>,
}

/// By hand so that `clone_from` reuses the buffers (the derive would
/// allocate new ones): baselines and decoding copy states every tick.
impl Clone for Quantized {
    fn clone(&self) -> Self {
        Self {
            root_position: self.root_position,
            root_orientation: self.root_orientation,
            phase: self.phase,
            cycle_duration: self.cycle_duration,
            weights: self.weights.clone(),
            rotations: self.rotations.clone(),
            translations: self.translations.clone(),
            legs: self.legs.clone(),
        }
    }

    fn clone_from(&mut self, other: &Self) {
        self.root_position = other.root_position;
        self.root_orientation = other.root_orientation;
        self.phase = other.phase;
        self.cycle_duration = other.cycle_duration;
        self.weights.clone_from(&other.weights);
        self.rotations.clone_from(&other.rotations);
        self.translations.clone_from(&other.translations);
        self.legs.clone_from(&other.legs);
    }
}

fn units(x: f32, unit: f32) -> i32 {
    // `as` saturates and maps NaN to 0: a position beyond ±2^31 units
    // (±470 km at a 0.9 m leg) is clamped, never wrapped.
    (x / unit).round() as i32
}

fn units3(v: Vec3, unit: f32) -> [i32; 3] {
    [units(v.x, unit), units(v.y, unit), units(v.z, unit)]
}

fn from_units3(v: [i32; 3], unit: f32) -> Vec3 {
    Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32) * unit
}

fn cycle_steps(t: f32) -> u16 {
    if t.is_finite() {
        ((cyclic(t) * PHASE_STEPS).round() as u32 & 0xffff) as u16
    } else {
        0
    }
}

fn leg_phase_code(p: LegPhase) -> u8 {
    match p {
        LegPhase::Planted => 0,
        LegPhase::Lifting => 1,
        LegPhase::Flight => 2,
        LegPhase::Landing => 3,
    }
}

fn leg_phase_of(code: u8) -> LegPhase {
    match code & 3 {
        0 => LegPhase::Planted,
        1 => LegPhase::Lifting,
        2 => LegPhase::Flight,
        _ => LegPhase::Landing,
    }
}

fn quantize_footprint(f: &FootprintState, unit: f32) -> QuantizedFootprint {
    QuantizedFootprint {
        heel: units3(f.heel, unit),
        toe: units3(f.toe, unit),
        normal: quantize_normal(f.normal),
    }
}

fn dequantize_footprint(f: &QuantizedFootprint, unit: f32) -> FootprintState {
    FootprintState {
        heel: from_units3(f.heel, unit),
        toe: from_units3(f.toe, unit),
        normal: dequantize_normal(f.normal),
    }
}

impl Quantized {
    /// The rest state of `layout`: rest pose, root at the origin with no
    /// turn, every weight 0, phases 0, a 1 s cycle, footprints at the
    /// origin facing up. Keyframes are coded as differences from it, so a
    /// joint near its rest pose is cheap even in a keyframe.
    pub fn rest(layout: &Layout) -> Self {
        layout.rest_state().clone()
    }

    pub(crate) fn rest_of(rest_rotations: &[Quat], legs: usize, motions: usize) -> Self {
        let normal = quantize_normal(Vec3::Y);
        let footprint = QuantizedFootprint {
            normal,
            ..Default::default()
        };
        Self {
            root_position: [0; 3],
            root_orientation: quantize(Quat::IDENTITY, ROOT_BITS),
            phase: 0,
            cycle_duration: DURATION_STEPS_PER_S as u16,
            weights: vec![0; motions],
            rotations: rest_rotations
                .iter()
                .map(|&q| quantize(q, JOINT_BITS))
                .collect(),
            translations: vec![[0; 3]; rest_rotations.len()],
            legs: vec![
                QuantizedLeg {
                    phase: 0,
                    cycle: 0,
                    footprint,
                    next: footprint,
                };
                legs
            ],
        }
    }

    /// Whether this state has `layout`'s sizes (a baseline of another
    /// model, e.g. for a character id reused, does not).
    pub fn fits(&self, layout: &Layout) -> bool {
        self.rotations.len() == layout.joints as usize
            && self.translations.len() == layout.joints as usize
            && self.weights.len() == layout.motions as usize
            && self.legs.len() == layout.legs as usize
    }

    /// Quantises `f` for `layout`. Entries of `f` beyond the layout's
    /// sizes are ignored, missing ones are taken at rest; non-finite
    /// values become the rest or zero value of their field.
    pub fn from_frame(f: &CharacterFrame, layout: &Layout) -> Self {
        let mut q = Self::rest(layout);
        q.from_frame_into(f, layout);
        q
    }

    /// [`Quantized::from_frame`] into `self`, reusing its buffers.
    pub fn from_frame_into(&mut self, f: &CharacterFrame, layout: &Layout) {
        let unit = layout.unit;
        let n = layout.joints as usize;
        self.root_position = units3(f.root_position, unit);
        self.root_orientation = quantize(f.root_orientation, ROOT_BITS);
        self.phase = cycle_steps(f.phase);
        self.cycle_duration = if f.cycle_duration.is_finite() {
            (f.cycle_duration * DURATION_STEPS_PER_S)
                .round()
                .clamp(1.0, u16::MAX as f32) as u16
        } else {
            DURATION_STEPS_PER_S as u16
        };
        self.weights.clear();
        self.weights.extend((0..layout.motions as usize).map(|m| {
            let w = f.weights.get(m).copied().unwrap_or(0.0);
            // NaN clamps to NaN and casts to 0.
            (w.clamp(0.0, 1.0) * WEIGHT_MAX as f32).round() as u16
        }));
        self.rotations.clear();
        self.rotations.extend((0..n).map(|j| {
            let q = f
                .rotations
                .get(j)
                .copied()
                .unwrap_or(layout.rest_rotations()[j]);
            quantize(q, JOINT_BITS)
        }));
        self.translations.clear();
        self.translations.extend((0..n).map(|j| {
            let rest = layout.rest_translations()[j];
            let t = f.translations.get(j).copied().unwrap_or(rest);
            units3(t - rest, layout.translation_quantum(j))
        }));
        self.legs.clear();
        self.legs.extend((0..layout.legs as usize).map(|l| {
            let s = f.legs.get(l).unwrap_or(&LegState::REST);
            QuantizedLeg {
                phase: leg_phase_code(s.phase),
                cycle: cycle_steps(s.cycle),
                footprint: quantize_footprint(&s.footprint, unit),
                next: quantize_footprint(&s.next, unit),
            }
        }));
    }

    /// The floats this state stands for. Rotations are within 0.28° of
    /// what was quantised, positions within half a unit, translations
    /// within half their quantum, exactly at rest when they were.
    ///
    /// # Panics
    /// If this state does not [fit](Quantized::fits) `layout`.
    pub fn to_frame(&self, layout: &Layout) -> CharacterFrame {
        let mut f = CharacterFrame::default();
        self.to_frame_into(layout, &mut f);
        f
    }

    /// [`Quantized::to_frame`] into `out`, reusing its buffers.
    pub fn to_frame_into(&self, layout: &Layout, out: &mut CharacterFrame) {
        assert!(
            self.fits(layout),
            "a quantised state dequantised with another model's layout"
        );
        let unit = layout.unit;
        out.root_position = from_units3(self.root_position, unit);
        out.root_orientation = dequantize(self.root_orientation, ROOT_BITS);
        out.phase = self.phase as f32 / PHASE_STEPS;
        out.cycle_duration = self.cycle_duration as f32 / DURATION_STEPS_PER_S;
        out.weights.clear();
        out.weights
            .extend(self.weights.iter().map(|&w| w as f32 / WEIGHT_MAX as f32));
        out.rotations.clear();
        out.rotations
            .extend(self.rotations.iter().map(|&s| dequantize(s, JOINT_BITS)));
        out.translations.clear();
        out.translations
            .extend(self.translations.iter().enumerate().map(|(j, &o)| {
                let rest = layout.rest_translations()[j];
                if o == [0; 3] {
                    rest
                } else {
                    rest + from_units3(o, layout.translation_quantum(j))
                }
            }));
        out.legs.clear();
        out.legs.extend(self.legs.iter().map(|l| LegState {
            phase: leg_phase_of(l.phase),
            cycle: l.cycle as f32 / PHASE_STEPS,
            footprint: dequantize_footprint(&l.footprint, unit),
            next: dequantize_footprint(&l.next, unit),
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{quat::rotation_error, test_support};

    #[test]
    fn quantising_bounds_every_error() {
        let layout = test_support::layout();
        let mut rng = test_support::Rng(21);
        for _ in 0..200 {
            let f = test_support::random_frame(&layout, &mut rng);
            let q = Quantized::from_frame(&f, &layout);
            assert!(q.fits(&layout));
            let back = q.to_frame(&layout);
            let half = layout.unit * 0.5 + 1e-6 * f.root_position.abs().max_element();
            assert!((back.root_position - f.root_position).abs().max_element() <= half);
            assert!(rotation_error(back.root_orientation, f.root_orientation).to_degrees() < 0.005);
            for (a, b) in back.rotations.iter().zip(&f.rotations) {
                assert!(rotation_error(*a, *b).to_degrees() < 0.3);
            }
            for (j, (a, b)) in back.translations.iter().zip(&f.translations).enumerate() {
                let half = layout.translation_quantum(j) * 0.5 + 1e-5;
                assert!((*a - *b).abs().max_element() <= half, "{a} {b}");
            }
            assert!((back.phase - f.phase).abs() <= 0.5 / 65536.0 + 1e-7);
            assert!((back.cycle_duration - f.cycle_duration).abs() <= 0.0005 + 1e-6);
            for (a, b) in back.weights.iter().zip(&f.weights) {
                assert!((a - b).abs() <= 0.5 / 4095.0 + 1e-7);
            }
            for (a, b) in back.legs.iter().zip(&f.legs) {
                assert_eq!(a.phase, b.phase);
                let near = |x: Vec3, y: Vec3| (x - y).abs().max_element() <= half;
                assert!(near(a.footprint.heel, b.footprint.heel));
                assert!(near(a.next.toe, b.next.toe));
                assert!(a.footprint.normal.angle_between(b.footprint.normal) < 0.002);
            }
        }
    }

    #[test]
    fn rest_translations_come_back_exactly_and_garbage_is_tamed() {
        let layout = test_support::layout();
        let mut f = Quantized::rest(&layout).to_frame(&layout);
        assert_eq!(f.translations, layout.rest_translations());
        f.root_position = Vec3::new(f32::NAN, f32::INFINITY, -1e30);
        f.rotations[1] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
        f.weights[0] = f32::NAN;
        f.weights[1] = 7.0;
        f.phase = f32::NAN;
        f.cycle_duration = f32::INFINITY;
        let q = Quantized::from_frame(&f, &layout);
        assert_eq!(q.root_position, [0, i32::MAX, i32::MIN]);
        assert_eq!(q.rotations[1], quantize(Quat::IDENTITY, JOINT_BITS));
        assert_eq!(&q.weights[..2], &[0, WEIGHT_MAX]);
        assert_eq!((q.phase, q.cycle_duration), (0, 1000));
        let back = q.to_frame(&layout);
        assert!(back.root_position.is_finite());
        // Missing entries are rest.
        let short = CharacterFrame::default();
        let q = Quantized::from_frame(&short, &layout);
        assert_eq!(q, Quantized::rest(&layout));
    }
}

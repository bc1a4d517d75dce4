//! Any bytes into the wire decoder, two ways:
//! 1. as a frame, decoded against a small fixed layout (model 0) with a
//!    baseline for every character: Ok or Err, never a panic;
//! 2. as the floats (NaN, infinities and all) of two character states: the
//!    second, coded as a delta against the first and as a keyframe, must
//!    decode to exactly its quantised self; the frame with the input
//!    xored over it must then decode or fail cleanly — garbling that
//!    reaches deep into valid entries, which random bytes rarely do.

#![no_main]

use footfall::{
    solver::LegPhase,
    wire::{
        decode, CharacterFrame, FootprintState, FrameWriter, Header, Layout, LegState, Quantized,
    },
    Joint, Skeleton, Transform,
};
use glam::{Quat, Vec3};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

/// An armature scaled by 0.01 (as Blender exports), hips and two legs.
fn layout() -> &'static Layout {
    static L: OnceLock<Layout> = OnceLock::new();
    L.get_or_init(|| {
        let j = |name: &str, parent: Option<u16>, y: f32, s: f32| Joint {
            name: name.into(),
            parent,
            rest: Transform {
                translation: Vec3::new(0.0, y, 0.0),
                rotation: Quat::from_rotation_y(0.3),
                scale: Vec3::splat(s),
            },
        };
        let sk = Skeleton::new(vec![
            j("armature", None, 0.0, 0.01),
            j("hips", Some(0), 100.0, 1.0),
            j("leg.l", Some(1), -50.0, 1.0),
            j("leg.r", Some(1), -50.0, 1.0),
            j("foot.l", Some(2), -40.0, 1.0),
        ])
        .expect("skeleton");
        Layout::from_parts(&sk, 2, 3, 0.9 / 4096.0).expect("layout")
    })
}

/// Floats read from the input, four bytes each, then zeros.
struct Floats<'a>(&'a [u8]);

impl Floats<'_> {
    fn f(&mut self) -> f32 {
        let (head, rest) = self.0.split_at(self.0.len().min(4));
        self.0 = rest;
        let mut b = [0u8; 4];
        b[..head.len()].copy_from_slice(head);
        f32::from_le_bytes(b)
    }
    fn v(&mut self) -> Vec3 {
        Vec3::new(self.f(), self.f(), self.f())
    }
    fn q(&mut self) -> Quat {
        Quat::from_xyzw(self.f(), self.f(), self.f(), self.f())
    }
    fn footprint(&mut self) -> FootprintState {
        FootprintState {
            heel: self.v(),
            toe: self.v(),
            normal: self.v(),
        }
    }
    fn frame(&mut self, l: &Layout) -> CharacterFrame {
        let n = l.joints as usize;
        let phases = [
            LegPhase::Planted,
            LegPhase::Lifting,
            LegPhase::Flight,
            LegPhase::Landing,
        ];
        CharacterFrame {
            root_position: self.v(),
            root_orientation: self.q(),
            rotations: (0..n).map(|_| self.q()).collect(),
            translations: (0..n).map(|_| self.v()).collect(),
            phase: self.f(),
            cycle_duration: self.f(),
            weights: (0..l.motions).map(|_| self.f()).collect(),
            legs: (0..l.legs)
                .map(|_| LegState {
                    phase: phases[(self.f().to_bits() % 4) as usize],
                    cycle: self.f(),
                    footprint: self.footprint(),
                    next: self.footprint(),
                })
                .collect(),
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let l = layout();
    let rest = Quantized::rest(l);
    let _ = decode(data, &|m| (m == 0).then_some(l), &|_, _| Some(&rest));

    let mut floats = Floats(data);
    let base = Quantized::from_frame(&floats.frame(l), l);
    let q = Quantized::from_frame(&floats.frame(l), l);
    let mut w = FrameWriter::new();
    for baseline in [Some(&base), None] {
        w.begin(&Header {
            world: 1,
            tick: 2,
            server_time_us: 3,
            baseline: baseline.map(|_| 1),
        });
        w.character(7, 0, &q, l, baseline).expect("one entry fits");
        w.removed(9).expect("one removed id fits");
        let bytes = w.finish().to_vec();
        let f = decode(&bytes, &|m| (m == 0).then_some(l), &|_, _| Some(&base))
            .expect("a frame we wrote decodes");
        assert_eq!(f.characters[0].q, q, "decoded state differs");
        let mut garbled = bytes;
        for (b, x) in garbled.iter_mut().zip(data) {
            *b ^= x;
        }
        let _ = decode(&garbled, &|m| (m == 0).then_some(l), &|_, _| Some(&base));
    }
});

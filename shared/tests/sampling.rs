//! Clip sampling against hand-computed values, and model space against a
//! naive reference.

use footfall::{
    model_space, Clip, Interpolation, Joint, Property, Skeleton, Track, Transform, Wrap,
};
use glam::{Affine3A, Mat4, Quat, Vec3};

fn one_joint() -> Skeleton {
    Skeleton::new(vec![Joint {
        name: "j".into(),
        parent: None,
        rest: Transform::IDENTITY,
    }])
    .unwrap()
}

fn clip_of(track: Track) -> (Skeleton, Clip) {
    let s = one_joint();
    let c = Clip::new("c", vec![track], &s).unwrap();
    (s, c)
}

fn translation_at(clip: &Clip, s: &Skeleton, t: f32, wrap: Wrap) -> Vec3 {
    let mut p = s.rest_pose();
    clip.sample(s, t, wrap, &mut p);
    p[0].translation
}

fn approx(a: Vec3, b: Vec3) {
    assert!((a - b).length() < 1e-5, "{a} != {b}");
}

#[test]
fn step_holds_each_key() {
    let track = Track::new(
        0,
        Property::Translation,
        Interpolation::Step,
        vec![0.0, 1.0, 2.0],
        vec![0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 20.0, 0.0, 0.0],
    )
    .unwrap();
    let (s, c) = clip_of(track);
    for (t, x) in [
        (0.0, 0.0),
        (0.5, 0.0),
        (0.999, 0.0),
        (1.0, 10.0),
        (1.99, 10.0),
        (2.0, 20.0),
    ] {
        approx(
            translation_at(&c, &s, t, Wrap::Clamp),
            Vec3::new(x, 0.0, 0.0),
        );
    }
}

#[test]
fn linear_vectors_lerp() {
    let track = Track::new(
        0,
        Property::Translation,
        Interpolation::Linear,
        vec![0.0, 1.0, 3.0],
        vec![0.0, 0.0, 0.0, 10.0, 20.0, 0.0, 30.0, 20.0, -4.0],
    )
    .unwrap();
    let (s, c) = clip_of(track);
    approx(
        translation_at(&c, &s, 0.25, Wrap::Clamp),
        Vec3::new(2.5, 5.0, 0.0),
    );
    // Second segment is 2 s long: t = 2 is its midpoint.
    approx(
        translation_at(&c, &s, 2.0, Wrap::Clamp),
        Vec3::new(20.0, 20.0, -2.0),
    );
    approx(
        translation_at(&c, &s, 3.0, Wrap::Clamp),
        Vec3::new(30.0, 20.0, -4.0),
    );
}

#[test]
fn linear_rotation_takes_the_short_way() {
    // Key 1 is a 90° turn about Y written with the opposite sign: q and
    // -q are the same rotation, and the halfway pose must be 45°, not 135°.
    let q1 = -Quat::from_rotation_y(90f32.to_radians());
    let track = Track::new(
        0,
        Property::Rotation,
        Interpolation::Linear,
        vec![0.0, 1.0],
        [Quat::IDENTITY.to_array(), q1.to_array()].concat(),
    )
    .unwrap();
    let (s, c) = clip_of(track);
    let mut p = s.rest_pose();
    c.sample(&s, 0.5, Wrap::Clamp, &mut p);
    let half = 22.5f32.to_radians();
    let expect = Quat::from_xyzw(0.0, half.sin(), 0.0, half.cos());
    assert!(
        p[0].rotation.dot(expect).abs() > 1.0 - 1e-6,
        "{:?}",
        p[0].rotation
    );
    // A quarter of the way: 22.5° about Y.
    c.sample(&s, 0.25, Wrap::Clamp, &mut p);
    let angle = p[0].rotation.angle_between(Quat::IDENTITY).to_degrees();
    assert!((angle - 22.5).abs() < 1e-3, "{angle}");
}

#[test]
fn cubic_spline_is_hermite_with_tangents_scaled_by_key_spacing() {
    // x: p0 = 1 with out-tangent 0.5/s at t=0; p1 = 3 with in-tangent -1/s
    // at t=2. At the midpoint (u = 0.5, dt = 2):
    // 0.5*1 + 0.125*(2*0.5) + 0.5*3 - 0.125*(2*-1) = 2.375.
    let values = vec![
        // key 0: in, value, out
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.5, 0.0, 0.0, //
        // key 1: in, value, out
        -1.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    let track = Track::new(
        0,
        Property::Translation,
        Interpolation::CubicSpline,
        vec![0.0, 2.0],
        values,
    )
    .unwrap();
    let (s, c) = clip_of(track);
    approx(
        translation_at(&c, &s, 1.0, Wrap::Clamp),
        Vec3::new(2.375, 0.0, 0.0),
    );
    // u = 0.25: h00 = 0.84375, h10 = 0.140625, h01 = 0.15625, h11 = -0.046875
    // 0.84375 + 0.140625*1 + 0.15625*3 - 0.046875*(-2) = 1.546875
    approx(
        translation_at(&c, &s, 0.5, Wrap::Clamp),
        Vec3::new(1.546875, 0.0, 0.0),
    );
    approx(
        translation_at(&c, &s, 0.0, Wrap::Clamp),
        Vec3::new(1.0, 0.0, 0.0),
    );
    approx(
        translation_at(&c, &s, 2.0, Wrap::Clamp),
        Vec3::new(3.0, 0.0, 0.0),
    );
}

#[test]
fn cubic_spline_rotations_are_normalised() {
    let a = Quat::IDENTITY.to_array();
    let b = Quat::from_rotation_x(1.0).to_array();
    let z = [0.0; 4];
    let values = [z, a, z, z, b, z].concat();
    let track = Track::new(
        0,
        Property::Rotation,
        Interpolation::CubicSpline,
        vec![0.0, 1.0],
        values,
    )
    .unwrap();
    let (s, c) = clip_of(track);
    let mut p = s.rest_pose();
    c.sample(&s, 0.3, Wrap::Clamp, &mut p);
    assert!((p[0].rotation.length() - 1.0).abs() < 1e-6);
}

#[test]
fn looping_wraps_and_clamping_holds() {
    let track = Track::new(
        0,
        Property::Translation,
        Interpolation::Linear,
        vec![0.0, 2.0],
        vec![0.0, 0.0, 0.0, 2.0, 0.0, 0.0],
    )
    .unwrap();
    let (s, c) = clip_of(track);
    assert_eq!(c.duration(), 2.0);
    approx(
        translation_at(&c, &s, 2.5, Wrap::Loop),
        Vec3::new(0.5, 0.0, 0.0),
    );
    approx(
        translation_at(&c, &s, 7.5, Wrap::Loop),
        Vec3::new(1.5, 0.0, 0.0),
    );
    approx(
        translation_at(&c, &s, -0.5, Wrap::Loop),
        Vec3::new(1.5, 0.0, 0.0),
    );
    approx(
        translation_at(&c, &s, 2.5, Wrap::Clamp),
        Vec3::new(2.0, 0.0, 0.0),
    );
    approx(
        translation_at(&c, &s, -1.0, Wrap::Clamp),
        Vec3::new(0.0, 0.0, 0.0),
    );
    // Non-finite time samples the start instead of poisoning the pose.
    approx(translation_at(&c, &s, f32::NAN, Wrap::Loop), Vec3::ZERO);
}

#[test]
fn untracked_joints_keep_rest() {
    let s = Skeleton::new(vec![
        Joint {
            name: "a".into(),
            parent: None,
            rest: Transform::IDENTITY,
        },
        Joint {
            name: "b".into(),
            parent: Some(0),
            rest: Transform::from_translation_rotation(Vec3::Y, Quat::from_rotation_z(0.3)),
        },
    ])
    .unwrap();
    let t = Track::new(
        0,
        Property::Scale,
        Interpolation::Linear,
        vec![0.0, 1.0],
        vec![1.0; 6],
    )
    .unwrap();
    let c = Clip::new("c", vec![t], &s).unwrap();
    let mut p = s.rest_pose();
    p[1].translation = Vec3::splat(99.0);
    c.sample(&s, 0.5, Wrap::Loop, &mut p);
    assert_eq!(p[1], s.joint(1).rest);
}

#[test]
fn tracks_reject_bad_keys() {
    let bad = |times: Vec<f32>, values: Vec<f32>| {
        Track::new(
            0,
            Property::Translation,
            Interpolation::Linear,
            times,
            values,
        )
        .is_err()
    };
    assert!(bad(vec![], vec![]));
    assert!(bad(vec![0.0, 1.0], vec![0.0; 3]), "too few values");
    assert!(bad(vec![1.0, 0.5], vec![0.0; 6]), "decreasing times");
    assert!(bad(vec![0.0, f32::NAN], vec![0.0; 6]), "NaN time");
    assert!(
        bad(vec![0.0, 1.0], vec![0.0, 0.0, f32::INFINITY, 0.0, 0.0, 0.0]),
        "inf value"
    );
    assert!(
        Track::new(
            0,
            Property::Rotation,
            Interpolation::Linear,
            vec![0.0],
            vec![0.0; 4]
        )
        .is_err(),
        "zero quaternion"
    );
    let s = one_joint();
    let t = Track::new(
        3,
        Property::Translation,
        Interpolation::Step,
        vec![0.0],
        vec![0.0; 3],
    )
    .unwrap();
    assert!(Clip::new("c", vec![t], &s).is_err(), "joint out of range");
}

/// A small deterministic generator (xorshift64*), so the test is
/// reproducible without a dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.next()
    }
}

#[test]
fn model_space_matches_a_naive_recursive_reference() {
    let mut rng = Rng(0x9E3779B97F4A7C15);
    let mut joints = Vec::new();
    for i in 0..50 {
        let parent = if i == 0 {
            None
        } else {
            Some((rng.next() * i as f32) as u16)
        };
        let axis = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        )
        .normalize_or(Vec3::Y);
        joints.push(Joint {
            name: format!("j{i}"),
            parent,
            rest: Transform {
                translation: Vec3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ),
                rotation: Quat::from_axis_angle(axis, rng.range(-3.0, 3.0)),
                scale: Vec3::new(
                    rng.range(0.5, 1.5),
                    rng.range(0.5, 1.5),
                    rng.range(0.5, 1.5),
                ),
            },
        });
    }
    let s = Skeleton::new(joints).unwrap();
    let pose = s.rest_pose();
    let mut out = vec![Affine3A::IDENTITY; s.len()];
    model_space(&s, pose.locals(), &mut out);

    // Reference: walk up to the root for every joint, in f64-free plain
    // Mat4 products built by glam's own constructor.
    fn naive(s: &Skeleton, i: u16) -> Mat4 {
        let j = s.joint(i);
        let local = Mat4::from_scale_rotation_translation(
            j.rest.scale,
            j.rest.rotation,
            j.rest.translation,
        );
        match j.parent {
            Some(p) => naive(s, p) * local,
            None => local,
        }
    }
    for (i, m) in out.iter().enumerate() {
        let a = Mat4::from(*m);
        let b = naive(&s, i as u16);
        let scale = b
            .abs()
            .to_cols_array()
            .iter()
            .fold(1.0f32, |m, v| m.max(*v));
        for (x, y) in a.to_cols_array().iter().zip(b.to_cols_array()) {
            assert!((x - y).abs() <= 1e-5 * scale, "joint {i}: {a} vs {b}");
        }
    }
}

#[test]
fn skeleton_rejects_children_before_parents() {
    let j = |p| Joint {
        name: "x".into(),
        parent: p,
        rest: Transform::IDENTITY,
    };
    assert!(Skeleton::new(vec![j(None), j(Some(2)), j(Some(0))]).is_err());
    assert!(Skeleton::new(vec![j(Some(0))]).is_err());
    assert!(Skeleton::new(vec![]).is_err());
}

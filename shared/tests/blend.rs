//! SPEC §3 on the built-in biped: its analysed idle, walk (1.4 m/s) and run
//! (3.5 m/s), blended by velocity, backwards too, synchronised and timed.

use footfall::{
    analysis::{self, ClipAnalysis, ClipKind},
    blend::{
        shared_stance_time, CycleRules, Motion, MotionSet, WeightSmoother,
        DEFAULT_BLEND_SMOOTHING_S,
    },
    demo::{self, DemoOptions},
    math::cyclic,
};
use glam::Vec3;

fn biped(options: &DemoOptions) -> Vec<ClipAnalysis> {
    let d = demo::build("biped", options).unwrap();
    let rig = d.truth_rig().unwrap();
    analysis::analyse_all(&d.model, &rig, &Default::default()).unwrap()
}

/// Index in the set of the motion playing clip `name`.
fn find(set: &MotionSet, analyses: &[ClipAnalysis], name: &str, reversed: bool) -> usize {
    set.motions()
        .iter()
        .position(|m| analyses[m.clip].name == name && m.reversed == reversed)
        .unwrap_or_else(|| panic!("no motion {name} (reversed {reversed})"))
}

fn weights(set: &MotionSet, v: Vec3) -> Vec<f32> {
    let mut w = vec![f32::NAN; set.len()];
    set.weights(v, &[1.0], &mut w).unwrap();
    let sum: f32 = w.iter().sum();
    assert!((sum - 1.0).abs() < 1e-5, "{v}: {w:?}");
    w
}

fn cdist(a: f32, b: f32) -> f32 {
    let d = cyclic(a - b);
    d.min(1.0 - d)
}

#[test]
fn biped_weights_follow_the_velocity() {
    let a = biped(&Default::default());
    let set = MotionSet::new(&a, true).unwrap();
    // walk, run, walk backwards, run backwards, idle.
    assert_eq!(set.len(), 5, "{:?}", set.motions());
    let idle = set.grounded().expect("grounded pose");
    assert_eq!(a[set.motions()[idle].clip].kind, ClipKind::Grounded);
    let walk = find(&set, &a, "walk", false);
    let run = find(&set, &a, "run", false);
    let back_walk = find(&set, &a, "walk", true);
    let back_run = find(&set, &a, "run", true);
    assert_eq!(
        set.motions()[back_walk].velocity,
        -set.motions()[walk].velocity
    );

    // Exactly at the analysed walk velocity: all walk.
    let w = weights(&set, set.motions()[walk].velocity);
    assert!((w[walk] - 1.0).abs() < 1e-5, "{w:?}");
    // At the generator's 1.4 m/s (the analysis is within 2 %): nearly all.
    let w = weights(&set, Vec3::Z * 1.4);
    assert!(w[walk] > 0.95, "{w:?}");
    // Half way between walk and run: a blend of the two only.
    let w = weights(&set, Vec3::Z * 2.45);
    assert!(w[walk] > 0.3 && w[run] > 0.3, "{w:?}");
    assert!(w[walk] + w[run] > 0.999, "{w:?}");
    // Standing: the idle.
    let w = weights(&set, Vec3::ZERO);
    assert!((w[idle] - 1.0).abs() < 1e-6, "{w:?}");
    // Walking backwards: the walk played in reverse.
    let w = weights(&set, Vec3::Z * -1.4);
    assert!(w[back_walk] > 0.95, "{w:?}");
    let w = weights(&set, Vec3::Z * -3.5);
    assert!(w[back_run] > 0.95, "{w:?}");
    // A vertical component is ignored; NaN goes to the idle.
    assert_eq!(
        weights(&set, Vec3::new(0.0, 5.0, 1.4)),
        weights(&set, Vec3::Z * 1.4)
    );
    let w = weights(&set, Vec3::NAN);
    assert_eq!(w[idle], 1.0);
    // Sideways at walking speed: shared between forwards and backwards
    // walking (no sideways clip), and smoothly so round the circle.
    let w = weights(&set, Vec3::X * 1.4);
    assert!((w[walk] - w[back_walk]).abs() < 1e-4, "{w:?}");

    // Each leg's stance on the shared clock: the walk's own at the walk
    // velocity, nothing when only the idle has weight.
    let w = weights(&set, set.motions()[walk].velocity);
    for l in 0..2 {
        let m = &set.motions()[walk];
        let got = set.leg_stance_time(&w, l).unwrap();
        assert!(cdist(got, m.stance_times[l] - m.phase_offset) < 1e-5);
    }
    assert_eq!(set.leg_stance_time(&weights(&set, Vec3::ZERO), 0), None);
    assert_eq!(set.leg_stance_time(&w, 7), None);

    // Forwards only: no reversed motions.
    let fwd = MotionSet::new(&a, false).unwrap();
    assert_eq!(fwd.len(), 3);
    assert!(fwd.motions().iter().all(|m| !m.reversed));
}

#[test]
fn biped_cycle_timing_matches_the_clips() {
    let a = biped(&Default::default());
    let set = MotionSet::new(&a, true).unwrap();
    let walk = find(&set, &a, "walk", false);
    let rules = CycleRules::default();
    let at = |v: f32| Motion {
        speed_mps: v,
        ..Default::default()
    };
    // At the walk's own velocity the cycle is the walk clip.
    let w = weights(&set, set.motions()[walk].velocity);
    let native = set.native_cycle(&w);
    let d = rules.cycle_duration(native, at(set.motions()[walk].speed_mps));
    assert!((d - set.motions()[walk].duration_s).abs() < 1e-4, "{d}");
    assert_eq!(set.motions()[walk].duration_s, a[walk_clip(&a)].duration_s);
    // Half speed of a walk-idle blend: the idle's share is left out, so
    // the stride stays the walk's and the cycle lasts twice as long (capped).
    let w = weights(&set, set.motions()[walk].velocity * 0.5);
    let native = set.native_cycle(&w);
    assert!((native.speed_mps - set.motions()[walk].speed_mps).abs() < 1e-4);
    let r = rules.run_cycle(native, at(set.motions()[walk].speed_mps * 0.5));
    let want = (2.0 * set.motions()[walk].duration_s).min(rules.max_step_duration);
    assert!((r.duration_s - want).abs() < 1e-4, "{r:?}");
}

fn walk_clip(a: &[ClipAnalysis]) -> usize {
    a.iter().position(|c| c.name == "walk").unwrap()
}

#[test]
fn cycles_starting_on_the_other_foot_get_half_a_cycle_offset() {
    let plain = biped(&Default::default());
    let shifted = biped(&DemoOptions {
        phase_shift: 0.5,
        ..Default::default()
    });
    let both = [
        plain[walk_clip(&plain)].clone(),
        shifted[walk_clip(&shifted)].clone(),
    ];
    let set = MotionSet::new(&both, false).unwrap();
    let m = set.motions();
    assert_eq!(m[0].phase_offset, 0.0);
    assert!(cdist(m[1].phase_offset, 0.5) < 0.02, "{m:?}");
    // After the offsets every leg stands at the same shared time.
    for l in 0..m[0].stance_times.len() {
        let s0 = m[0].stance_times[l] - m[0].phase_offset;
        let s1 = m[1].stance_times[l] - m[1].phase_offset;
        assert!(cdist(s0, s1) < 0.02, "leg {l}: {s0} vs {s1}");
    }
    // Walk, run and both reversed: each leg's stance at one shared time.
    let set = MotionSet::new(&plain, true).unwrap();
    let cycles: Vec<_> = set
        .motions()
        .iter()
        .filter(|m| m.kind == ClipKind::Cycle)
        .collect();
    assert_eq!(cycles.len(), 4);
    let stance: Vec<&[f32]> = cycles.iter().map(|m| m.stance_times.as_slice()).collect();
    let offsets: Vec<f32> = cycles.iter().map(|m| m.phase_offset).collect();
    for l in 0..2 {
        let mean = shared_stance_time(&stance, &offsets, &[1.0; 4], l).unwrap();
        for m in &cycles {
            let s = m.stance_times[l] - m.phase_offset;
            assert!(cdist(s, mean) < 0.03, "leg {l}: {s} vs {mean}: {m:?}");
        }
    }
}

#[test]
fn smoothed_weights_move_from_idle_to_walk() {
    let a = biped(&Default::default());
    let set = MotionSet::new(&a, true).unwrap();
    let idle = set.grounded().unwrap();
    let walk = find(&set, &a, "walk", false);
    let mut target = vec![0.0; set.len()];
    set.weights(Vec3::ZERO, &[1.0], &mut target).unwrap();
    let mut s = WeightSmoother::new(&target, DEFAULT_BLEND_SMOOTHING_S).unwrap();
    set.weights(set.motions()[walk].velocity, &[1.0], &mut target)
        .unwrap();
    for _ in 0..12 {
        assert!(s.update(&target, 1.0 / 60.0));
    }
    // 0.2 s = one time constant: 1 − 1/e of the way.
    let k = 1.0 - (-1.0f32).exp();
    assert!((s.weights()[walk] - k).abs() < 1e-4, "{:?}", s.weights());
    assert!(
        (s.weights()[idle] - (1.0 - k)).abs() < 1e-4,
        "{:?}",
        s.weights()
    );
}

#[test]
fn a_set_needs_a_cycle() {
    let a = biped(&Default::default());
    let idle_only: Vec<ClipAnalysis> = a
        .iter()
        .filter(|c| c.kind == ClipKind::Grounded)
        .cloned()
        .collect();
    assert!(!idle_only.is_empty());
    assert!(MotionSet::new(&idle_only, true).is_err());
    assert!(MotionSet::new(&[], false).is_err());
}

fn group(name: &str, clips: &[&str]) -> footfall::blend::GroupSpec {
    footfall::blend::GroupSpec {
        name: name.into(),
        clips: clips.iter().map(|c| c.to_string()).collect(),
    }
}

#[test]
fn motion_groups_weigh_their_styles_and_blend_inside_each_by_velocity() {
    let a = biped(&DemoOptions::default());
    let specs = [
        group("walking", &["walk", "idle"]),
        group("running", &["run", "idle"]),
    ];
    let set = MotionSet::grouped(&a, &specs, true).unwrap();
    let g = set.groups();
    assert_eq!(g.len(), 2);
    assert_eq!(
        (g[0].name.as_str(), g[1].name.as_str()),
        ("walking", "running")
    );
    // Each group: its cycle forwards, backwards, then its grounded pose,
    // laid out one group after the other.
    assert_eq!((g[0].range.clone(), g[1].range.clone()), (0..3, 3..6));
    assert_eq!((g[0].grounded, g[1].grounded), (Some(2), Some(5)));
    assert_eq!(set.group("running"), Some(1));
    for m in &set.motions()[g[1].range.clone()] {
        assert_eq!(m.group, 1);
    }
    // A group alone is exactly that group as the only one.
    let walking = MotionSet::grouped(&a, &specs[..1], true).unwrap();
    let mut w = vec![f32::NAN; set.len()];
    let mut alone = vec![f32::NAN; walking.len()];
    for v in [
        Vec3::ZERO,
        Vec3::Z * 0.7,
        Vec3::Z * 1.4,
        Vec3::X * 0.5,
        -Vec3::Z,
    ] {
        set.weights(v, &[1.0, 0.0], &mut w).unwrap();
        walking.weights(v, &[1.0], &mut alone).unwrap();
        assert_eq!(&w[..3], &alone[..], "{v}");
        assert!(w[3..].iter().all(|&x| x == 0.0), "{w:?}");
    }
    // Half and half: each group carries half, blended by velocity inside.
    set.weights(Vec3::Z * 1.4, &[2.0, 2.0], &mut w).unwrap();
    let (a0, a1): (f32, f32) = (w[..3].iter().sum(), w[3..].iter().sum());
    assert!((a0 - 0.5).abs() < 1e-5 && (a1 - 0.5).abs() < 1e-5, "{w:?}");
    // All zero, negative or NaN: the first group alone.
    for bad in [[0.0, 0.0], [-1.0, 0.0], [f32::NAN, f32::NAN]] {
        set.weights(Vec3::Z, &bad, &mut w).unwrap();
        assert!(
            (w[..3].iter().sum::<f32>() - 1.0).abs() < 1e-5,
            "{bad:?}: {w:?}"
        );
    }
    // One clock: the run's cycle is synchronised with the walk's.
    let plain = MotionSet::new(&a, true).unwrap();
    let offset = |s: &MotionSet, clip: &str| {
        s.motions()
            .iter()
            .find(|m| a[m.clip].name == clip && !m.reversed)
            .unwrap()
            .phase_offset
    };
    assert!(
        (offset(&set, "run")
            - offset(&set, "walk")
            - (offset(&plain, "run") - offset(&plain, "walk")))
        .abs()
            < 1e-4
    );
}

#[test]
fn bad_motion_groups_are_refused_with_the_reason() {
    let a = biped(&DemoOptions::default());
    let cases = [
        (vec![group("x", &["walk", "hop"])], "no clip named 'hop'"),
        (vec![group("x", &["idle"])], "no walk or run cycle"),
        (
            vec![group("x", &["walk", "idle", "idle"])],
            "two grounded clips",
        ),
        (
            vec![group("x", &["walk"]), group("x", &["run"])],
            "two motion groups are named 'x'",
        ),
    ];
    for (specs, want) in cases {
        let e = MotionSet::grouped(&a, &specs, true)
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{specs:?}: {e}");
    }
    // No groups: the one default group, as MotionSet::new.
    let set = MotionSet::grouped(&a, &[], true).unwrap();
    assert_eq!(set, MotionSet::new(&a, true).unwrap());
    assert_eq!(set.groups()[0].name, footfall::blend::DEFAULT_GROUP);
}

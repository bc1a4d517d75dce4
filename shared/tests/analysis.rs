//! Analysis accuracy against the built-in generator's ground truth
//! (SPEC §2), under root motion, capture noise, the other starting foot
//! and every common key rate.

use footfall::{
    analysis::{self, AnalysisOptions, ClipAnalysis, ClipKind},
    demo::{self, Demo, DemoOptions, GaitKind, GaitTruth},
    math::{cyclic, cyclic_forward},
    rig::Rig,
    Clip, Property, Track, Wrap,
};

/// The rig as the generator built it, so these tests measure the
/// analysis alone (detection has its own tests).
fn truth_rig(d: &Demo) -> Rig {
    d.truth_rig().expect("truth rig")
}

/// Cyclic distance between two cycle times.
fn cdist(a: f32, b: f32) -> f32 {
    let d = cyclic(a - b);
    d.min(1.0 - d)
}

struct Bars {
    time: f32,
    speed_rel: f32,
    direction_deg: f32,
}

const BARS: Bars = Bars {
    time: 0.02,
    speed_rel: 0.02,
    direction_deg: 2.0,
};

fn check_cycle(a: &ClipAnalysis, truth: &GaitTruth, what: &str) {
    assert_eq!(a.kind, ClipKind::Cycle, "{what}: {:?}", a.reason);
    let speed_err = (a.native_speed_mps - truth.speed_mps).abs() / truth.speed_mps;
    assert!(
        speed_err <= BARS.speed_rel,
        "{what}: native speed {} vs truth {} ({:.2} %)",
        a.native_speed_mps,
        truth.speed_mps,
        speed_err * 100.0
    );
    let angle = a
        .cycle_direction
        .angle_between(truth.direction)
        .to_degrees();
    assert!(
        angle <= BARS.direction_deg,
        "{what}: direction {} is {angle}° off",
        a.cycle_direction
    );
    for (i, (leg, t)) in a.legs.iter().zip(&truth.legs).enumerate() {
        let stance = leg.stance_time;
        let abs = |rel: f32| cyclic(rel + stance);
        // Which end lifts first / strikes first, as seen from stance.
        let (lift, liftoff) =
            if cyclic_forward(stance, t.heel_lift) <= cyclic_forward(stance, t.toe_lift) {
                (t.heel_lift, t.toe_lift)
            } else {
                (t.toe_lift, t.heel_lift)
            };
        let (strike, land) =
            if cyclic_forward(t.heel_strike, stance) >= cyclic_forward(t.toe_strike, stance) {
                (t.heel_strike, t.toe_strike)
            } else {
                (t.toe_strike, t.heel_strike)
            };
        for (name, got, want) in [
            ("lift", abs(leg.lift_time), lift),
            ("liftoff", abs(leg.liftoff_time), liftoff),
            ("strike", abs(leg.strike_time), strike),
            ("land", abs(leg.land_time), land),
        ] {
            assert!(
                cdist(got, want) <= BARS.time,
                "{what} leg {i}: {name} at {got:.4}, truth {want:.4} (off by {:.4} cycle)",
                cdist(got, want)
            );
        }
        assert!(
            leg.lift_time <= leg.liftoff_time
                && leg.liftoff_time <= leg.strike_time
                && leg.strike_time <= leg.land_time
                && leg.lift_time <= leg.postlift_time
                && leg.preland_time <= leg.land_time,
            "{what} leg {i}: key times out of cycle order: {leg:?}"
        );
    }
}

fn run(name: &str, options: &DemoOptions, what: &str) {
    let d = demo::build(name, options).unwrap();
    let rig = truth_rig(&d);
    for truth in &d.gaits {
        let clip = d.model.clip(&truth.clip).unwrap();
        let a = analysis::analyse(&d.model, clip, &rig, &AnalysisOptions::default()).unwrap();
        let what = format!("{name} {} ({what})", truth.clip);
        match truth.kind {
            GaitKind::Cycle => check_cycle(&a, truth, &what),
            GaitKind::Grounded => assert_eq!(a.kind, ClipKind::Grounded, "{what}: {:?}", a.reason),
        }
    }
}

#[test]
fn in_place_cycles_match_the_truth() {
    for name in demo::NAMES {
        run(name, &DemoOptions::default(), "in place");
    }
}

#[test]
fn root_motion_cycles_match_the_truth() {
    for name in demo::NAMES {
        run(
            name,
            &DemoOptions {
                root_motion: true,
                ..Default::default()
            },
            "root motion",
        );
    }
}

#[test]
fn noisy_cycles_match_the_truth() {
    for name in demo::NAMES {
        for seed in [1, 2, 3] {
            run(
                name,
                &DemoOptions {
                    jitter_m: 0.002,
                    seed,
                    ..Default::default()
                },
                &format!("±2 mm noise, seed {seed}"),
            );
        }
    }
}

#[test]
fn cycles_started_on_the_other_foot_match_the_truth() {
    for name in demo::NAMES {
        run(
            name,
            &DemoOptions {
                phase_shift: 0.5,
                ..Default::default()
            },
            "other foot",
        );
    }
}

#[test]
fn every_key_rate_matches_the_truth() {
    for name in demo::NAMES {
        for fps in [24.0, 30.0, 60.0, 120.0] {
            run(
                name,
                &DemoOptions {
                    fps,
                    ..Default::default()
                },
                &format!("{fps} fps"),
            );
        }
    }
}

#[test]
fn backwards_analysis_mirrors_the_forward_one() {
    let d = demo::build("biped", &Default::default()).unwrap();
    let rig = truth_rig(&d);
    let clip = d.model.clip("walk").unwrap();
    let a = analysis::analyse(&d.model, clip, &rig, &AnalysisOptions::default()).unwrap();
    let b = analysis::cycle::reversed(&a);
    assert!(b.reversed);
    assert!((b.cycle_direction + a.cycle_direction).length() < 1e-6);
    assert_eq!(b.native_speed_mps, a.native_speed_mps);
    for (fa, fb) in a.legs.iter().zip(&b.legs) {
        // Forward lift is backward land, mirrored.
        assert!((fb.land_time - (1.0 - fa.lift_time)).abs() < 1e-6);
        assert!((fb.strike_time - (1.0 - fa.liftoff_time)).abs() < 1e-6);
        assert!(
            fb.lift_time <= fb.liftoff_time
                && fb.liftoff_time <= fb.strike_time
                && fb.strike_time <= fb.land_time
        );
        // The step shape runs 1 → 0 backwards where it ran 0 → 1.
        let n = fa.trajectory.len();
        for k in 1..n {
            assert!((fb.trajectory[k].z - (1.0 - fa.trajectory[n - k].z)).abs() < 1e-5);
        }
    }
    // Twice reversed is the original.
    let c = analysis::cycle::reversed(&b);
    for (x, y) in c.legs.iter().zip(&a.legs) {
        for (p, q) in [
            (x.lift_time, y.lift_time),
            (x.liftoff_time, y.liftoff_time),
            (x.strike_time, y.strike_time),
            (x.land_time, y.land_time),
            (x.stance_time, y.stance_time),
        ] {
            assert!((p - q).abs() < 1e-5, "{p} vs {q}");
        }
        assert_eq!(x.cycle_direction, y.cycle_direction);
        for (p, q) in x.trajectory.iter().zip(&y.trajectory) {
            assert!((*p - *q).length() < 1e-5);
        }
    }
}

#[test]
fn step_shape_runs_from_zero_to_one_in_flight() {
    let d = demo::build("biped", &Default::default()).unwrap();
    let rig = truth_rig(&d);
    let a = analysis::analyse(
        &d.model,
        d.model.clip("walk").unwrap(),
        &rig,
        &AnalysisOptions::default(),
    )
    .unwrap();
    for leg in &a.legs {
        let n = leg.trajectory.len();
        let at = |t: f32| leg.trajectory[((t * n as f32).round() as usize) % n];
        // Planted: stays at z ≈ 0 (before liftoff) and ≈ 1 (after land).
        assert!(at(0.0).z.abs() < 0.03, "{:?}", at(0.0));
        assert!(at(leg.lift_time * 0.5).z.abs() < 0.03);
        assert!((at((leg.land_time + 1.0) * 0.5).z - 1.0).abs() < 0.03);
        // Mid flight: off the ground, part-way.
        let mid = at((leg.liftoff_time + leg.strike_time) * 0.5);
        assert!(mid.y > 0.02 && mid.z > 0.2 && mid.z < 0.8, "{mid:?}");
    }
}

#[test]
fn steady_built_in_cycles_need_almost_no_surge() {
    // The built-in gaits move each planted foot back at exactly the
    // ground speed: the body's surge (analysis::surge) has nothing to
    // carry along the ground beyond sampling noise. Up and down, their
    // runs press the feet up to 0.0045 leg lengths into the floor as they
    // take the weight, and the surge carries the body that far.
    for name in demo::NAMES {
        let d = demo::build(name, &DemoOptions::default()).unwrap();
        let rig = truth_rig(&d);
        let leg = footfall::solver::Locomotion::analyse(
            std::sync::Arc::new(d.model.clone()),
            rig.clone(),
            &Default::default(),
        )
        .unwrap()
        .leg_length;
        for truth in d.gaits.iter().filter(|g| g.kind == GaitKind::Cycle) {
            let clip = d.model.clip(&truth.clip).unwrap();
            let a = analysis::analyse(&d.model, clip, &rig, &AnalysisOptions::default()).unwrap();
            let largest =
                |f: fn(glam::Vec3) -> f32| a.surge.iter().map(|v| f(*v)).fold(0.0, f32::max);
            let along = largest(|v| v.with_y(0.0).length());
            let up = largest(|v| v.y.abs());
            println!(
                "{name} {}: surge {:.5} along, {:.5} up, legs",
                truth.clip,
                along / leg,
                up / leg
            );
            assert!(along < 0.002 * leg, "{name} {}: {along}", truth.clip);
            assert!(up < 0.006 * leg, "{name} {}: {up}", truth.clip);
        }
    }
}

/// How an exporter may miss a loop's seam by a frame.
#[derive(Clone, Copy, Debug)]
enum Miss {
    /// The closing key (equal to the first) is left out: the clip ends a
    /// frame short of its start.
    Dropped,
    /// The closing key is written twice: the pose holds a frame.
    Duplicated,
    /// Every key a frame late: the clip holds its first pose for a frame.
    Shifted,
    /// One key past the closing one: the clip runs a frame into the next
    /// loop.
    Overlap,
}

const MISSES: [Miss; 4] = [
    Miss::Dropped,
    Miss::Duplicated,
    Miss::Shifted,
    Miss::Overlap,
];

/// `clip` (a built-in loop: keys a frame apart, the last equal to the
/// first) exported with its seam missed as `miss` says.
fn missed(clip: &Clip, skeleton: &footfall::Skeleton, miss: Miss) -> Clip {
    let tracks = clip
        .tracks()
        .iter()
        .map(|t| {
            let c = t.property().components();
            let mut times = t.times().to_vec();
            let mut values = t.values().to_vec();
            let n = times.len();
            let frame = times[1] - times[0];
            let key = |k: usize| values[k * c..(k + 1) * c].to_vec();
            match miss {
                Miss::Dropped => {
                    times.pop();
                    values.truncate((n - 1) * c);
                }
                Miss::Duplicated => {
                    times.push(times[n - 1] + frame);
                    values.extend(key(n - 1));
                }
                Miss::Shifted => times.iter_mut().for_each(|x| *x += frame),
                Miss::Overlap => {
                    // The next loop's second key: a translation keeps
                    // travelling (root motion), a rotation repeats.
                    let mut next = key(1);
                    if t.property() == Property::Translation {
                        for (i, v) in next.iter_mut().enumerate() {
                            *v += values[(n - 1) * c + i] - values[i];
                        }
                    }
                    times.push(times[n - 1] + frame);
                    values.extend(next);
                }
            }
            Track::new(t.joint(), t.property(), t.interpolation(), times, values).unwrap()
        })
        .collect();
    Clip::new(clip.name.clone(), tracks, skeleton).unwrap()
}

/// Every built-in's gaits with their seams missed each way.
fn each_missed(options: &DemoOptions, mut f: impl FnMut(&str, &Demo, &GaitTruth, Miss, Clip)) {
    for name in demo::NAMES {
        let d = demo::build(name, options).unwrap();
        for truth in d.gaits.iter().filter(|g| g.kind == GaitKind::Cycle) {
            let clip = d.model.clip(&truth.clip).unwrap();
            for miss in MISSES {
                f(name, &d, truth, miss, missed(clip, &d.model.skeleton, miss));
            }
        }
    }
}

/// Analyses every built-in gait with its seam missed each way in
/// `misses` and checks it against the truth (issue 3's bars), its period
/// within a hundredth of the truth's.
fn check_missed(options: &DemoOptions, misses: &[Miss]) {
    each_missed(options, |name, d, truth, miss, clip| {
        if !misses
            .iter()
            .any(|m| std::mem::discriminant(m) == std::mem::discriminant(&miss))
        {
            return;
        }
        let rig = truth_rig(d);
        let a = analysis::analyse(&d.model, &clip, &rig, &AnalysisOptions::default()).unwrap();
        let what = format!(
            "{name} {} {miss:?} ({} fps, root motion {})",
            truth.clip, options.fps, options.root_motion
        );
        check_cycle(&a, truth, &what);
        let span = a.seam.expect("a missed seam is not the clip as authored");
        assert!(
            (span.period_s - truth.duration_s).abs() <= 0.01 * truth.duration_s,
            "{what}: period {} s, truth {} s",
            span.period_s,
            truth.duration_s
        );
    });
}

#[test]
fn cycles_missing_their_seam_by_a_frame_match_the_truth() {
    // A held, offset or overlapping seam at every key rate; a dropped
    // key where the clip has the keys to tell one frame's motion from
    // two (the quadruped's run at 30 fps, 13 keys a cycle, turns so
    // sharply at its seam that its dropped key reads as two frames).
    for fps in [24.0, 30.0, 60.0] {
        for root_motion in [false, true] {
            let options = DemoOptions {
                fps,
                root_motion,
                ..Default::default()
            };
            check_missed(&options, &[Miss::Duplicated, Miss::Shifted, Miss::Overlap]);
            if fps >= 60.0 {
                check_missed(&options, &[Miss::Dropped]);
            }
        }
    }
}

#[test]
fn a_dropped_key_at_the_default_key_rate_still_loops() {
    // At 30 fps every built-in gait with its last key dropped is still a
    // cycle, its period within a frame of the truth.
    each_missed(&DemoOptions::default(), |name, d, truth, miss, clip| {
        if !matches!(miss, Miss::Dropped) {
            return;
        }
        let a =
            analysis::analyse(&d.model, &clip, &truth_rig(d), &AnalysisOptions::default()).unwrap();
        assert_eq!(
            a.kind,
            ClipKind::Cycle,
            "{name} {}: {:?}",
            truth.clip,
            a.reason
        );
        let period = a.seam.unwrap().period_s;
        assert!(
            (period - truth.duration_s).abs() <= 1.01 / 30.0,
            "{name} {}: period {period} s, truth {} s",
            truth.clip,
            truth.duration_s
        );
    });
}

#[test]
fn a_clip_that_ends_far_from_its_start_does_not_loop() {
    // The same walks cut a quarter of the way short: their last pose is
    // many frames of their motion from their first.
    let d = demo::build("biped", &DemoOptions::default()).unwrap();
    let clip = d.model.clip("walk").unwrap();
    let tracks = clip
        .tracks()
        .iter()
        .map(|t| {
            let keep = t.times().len() * 3 / 4;
            let c = t.property().components();
            Track::new(
                t.joint(),
                t.property(),
                t.interpolation(),
                t.times()[..keep].to_vec(),
                t.values()[..keep * c].to_vec(),
            )
            .unwrap()
        })
        .collect();
    let cut = Clip::new("walk", tracks, &d.model.skeleton).unwrap();
    let a = analysis::analyse(&d.model, &cut, &truth_rig(&d), &AnalysisOptions::default()).unwrap();
    assert_eq!(a.kind, ClipKind::Other);
    let reason = a.reason.unwrap();
    assert!(
        reason.contains("does not loop") && reason.contains("frames' worth"),
        "{reason}"
    );
}

/// Largest distance any joint moves between consecutive samples `step`
/// seconds apart over one loop of `clip` played looped: (across the seam,
/// anywhere else).
fn seam_and_ordinary_steps(clip: &Clip, skeleton: &footfall::Skeleton, step: f32) -> (f32, f32) {
    let m = (clip.duration() / step).round() as usize;
    let mut pose = skeleton.rest_pose();
    let mut ms = vec![glam::Affine3A::IDENTITY; skeleton.len()];
    let mut at = |k: usize| -> Vec<glam::Vec3> {
        clip.sample(
            skeleton,
            k as f32 * clip.duration() / m as f32,
            Wrap::Loop,
            &mut pose,
        );
        footfall::model_space(skeleton, pose.locals(), &mut ms);
        ms.iter().map(|x| x.translation.into()).collect()
    };
    let first = at(0);
    let mut previous = first.clone();
    let mut ordinary = 0.0f32;
    let mut seam = 0.0;
    for k in 1..=m {
        // Sample m is time `duration`, which the loop wraps to the start.
        let here = if k == m { first.clone() } else { at(k) };
        let largest = previous
            .iter()
            .zip(&here)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f32::max);
        if k == m {
            seam = largest;
        } else {
            ordinary = ordinary.max(largest);
        }
        previous = here;
    }
    (seam, ordinary)
}

#[test]
fn a_missed_seam_is_closed_for_playback() {
    each_missed(&DemoOptions::default(), |name, d, truth, miss, clip| {
        let mut model = d.model.clone();
        let i = model
            .clips
            .iter()
            .position(|c| c.name == truth.clip)
            .unwrap();
        model.clips[i] = clip.clone();
        let loco = footfall::solver::Locomotion::analyse(
            std::sync::Arc::new(model),
            truth_rig(d),
            &Default::default(),
        )
        .unwrap();
        let sk = &loco.model.skeleton;
        let played = &loco.model.clips[i];
        let frame = clip.tracks()[0].times()[1] - clip.tracks()[0].times()[0];
        // Eight samples a frame: a pop of a frame's motion stands out.
        let (seam, ordinary) = seam_and_ordinary_steps(played, sk, frame / 8.0);
        let what = format!("{name} {} {miss:?}", truth.clip);
        println!("{what}: seam step {seam:.5} m, ordinary up to {ordinary:.5} m");
        assert!(seam <= 1.05 * ordinary, "{what}: {seam} vs {ordinary}");
        // Over its loop (a frame long for the dropped key the quadruped's
        // run turns too sharply at to read; see above).
        assert!(
            (played.duration() - truth.duration_s).abs() <= 1.01 * frame,
            "{what}: played over {} s",
            played.duration()
        );
        // As exported, a clip that ends short or runs past its loop pops.
        if matches!(miss, Miss::Dropped | Miss::Overlap) {
            let (raw, ordinary) = seam_and_ordinary_steps(&clip, sk, frame / 8.0);
            assert!(
                raw > 2.0 * ordinary,
                "{what}: as exported {raw} vs {ordinary}"
            );
        }
    });
}

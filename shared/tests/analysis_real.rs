//! Analysis of the real files in ../shared/data, with the legs detected.
//!
//! How the pinned values were checked: `footfall analyze FILE --svg DIR`
//! plots every leg's heel, toe-tip and base curves with the key times; we
//! looked at the Walk/Run/Walking/Running plots and checked that each
//! leg's planted phase (the base moving back in a straight line near the
//! floor) lies between strike and liftoff, and that the native speeds are
//! plausible for the models' sizes (the fox is ~100 units from nose to
//! tail, so its walk is ~1.4 body lengths per second and its run ~2.3; the
//! robot's hips are 1.55 m up and it walks ~4.8 m per 0.96 s cycle; all
//! four fox legs and both robot legs agree on the distance within ~20 %,
//! and no leg's planted phase crosses its swing). Tolerances are wide enough for
//! legitimate changes to the detection or analysis, narrow enough to
//! catch a broken one.

mod common;

use footfall::{
    analysis::{self, AnalysisOptions, ClipAnalysis, ClipKind},
    import::gltf::import_slice,
    math::cyclic,
    rig::detect::detect,
    Model, Rig,
};
use glam::Vec3;

fn load(file: &str) -> (Model, Rig) {
    let m = import_slice(&common::read_data(file)).unwrap();
    let rig = detect(&m).expect("legs detected");
    (m, rig)
}

fn analyse(m: &Model, rig: &Rig, clip: &str) -> ClipAnalysis {
    analysis::analyse(m, m.clip(clip).unwrap(), rig, &AnalysisOptions::default()).unwrap()
}

/// The common bars: a cycle, travelling forward (+Z) within 10°, every
/// leg's key times in cycle order.
fn assert_forward_cycle(a: &ClipAnalysis) {
    assert_eq!(a.kind, ClipKind::Cycle, "{}: {:?}", a.name, a.reason);
    assert!(a.native_speed_mps > 0.0);
    let angle = a.cycle_direction.angle_between(Vec3::Z).to_degrees();
    assert!(
        angle < 10.0,
        "{}: direction {} is {angle}° off forward",
        a.name,
        a.cycle_direction
    );
    for (i, l) in a.legs.iter().enumerate() {
        assert!(
            0.0 <= l.lift_time
                && l.lift_time <= l.liftoff_time
                && l.liftoff_time <= l.strike_time
                && l.strike_time <= l.land_time
                && l.land_time <= 1.0
                && l.lift_time <= l.postlift_time
                && l.preland_time <= l.land_time,
            "{} leg {i}: {l:?}",
            a.name
        );
    }
}

fn within(value: f32, expect: f32, rel: f32, what: &str) {
    assert!(
        (value - expect).abs() <= rel * expect,
        "{what}: {value}, expected {expect} ± {} %",
        rel * 100.0
    );
}

/// The planted phase `[land, lift]` (both ends of the foot down), as a
/// cycle fraction.
fn planted(l: &analysis::LegCycle) -> f32 {
    l.lift_time + (1.0 - l.land_time)
}

/// Every leg's planted phase is at least `min` of the cycle.
fn assert_planted(a: &ClipAnalysis, rig: &Rig, min: f32) {
    for (l, leg) in a.legs.iter().zip(&rig.legs) {
        assert!(
            planted(l) >= min,
            "{} {}: planted only {:.3} of the cycle (land {:.3}, lift {:.3})",
            a.name,
            leg.name,
            planted(l),
            l.land_time,
            l.lift_time
        );
    }
}

/// Every leg's cycle distance is within `rel` of the legs' mean.
fn assert_distances_agree(a: &ClipAnalysis, rel: f32) {
    let d: Vec<f32> = a.legs.iter().map(|l| l.cycle_distance).collect();
    let mean = d.iter().sum::<f32>() / d.len() as f32;
    for x in &d {
        assert!(
            (x - mean).abs() <= rel * mean,
            "{}: leg distances {d:?} spread more than {} % about {mean}",
            a.name,
            rel * 100.0
        );
    }
}

#[test]
fn fox_walk_and_run() {
    let (m, rig) = load("Fox.glb");
    let walk = analyse(&m, &rig, "Walk");
    let run = analyse(&m, &rig, "Run");
    assert_forward_cycle(&walk);
    assert_forward_cycle(&run);
    within(walk.native_speed_mps, 138.0, 0.15, "Fox Walk native speed");
    within(run.native_speed_mps, 227.0, 0.2, "Fox Run native speed");
    assert!(
        run.native_speed_mps > 1.3 * walk.native_speed_mps,
        "the run is faster"
    );
    // A walk footfall sequence: the four stance times spread over the
    // cycle, no two legs within 0.1 cycle of each other.
    let mut stances: Vec<f32> = walk.legs.iter().map(|l| l.stance_time).collect();
    stances.sort_by(f32::total_cmp);
    for i in 0..4 {
        let gap = cyclic(stances[(i + 1) % 4] - stances[i]);
        assert!(gap > 0.1, "stance times {stances:?} bunch together");
    }
    // Diagonal legs alternate: left-front and right-front half a cycle apart ± 0.15.
    let by = |n: &str| walk.legs[rig.legs.iter().position(|l| l.name == n).unwrap()].stance_time;
    let fronts = cyclic(by("front_left") - by("front_right"));
    assert!((fronts - 0.5).abs() < 0.15, "front legs {fronts} apart");
    let hinds = cyclic(by("hind_left") - by("hind_right"));
    assert!((hinds - 0.5).abs() < 0.15, "hind legs {hinds} apart");
    // The paws touch down and push off in one motion, some pressed
    // through the floor (V-shaped height curves with no resting phase):
    // each is still planted for a real part of the cycle, not for the one
    // sample at the bottom of its V. Walk: 0.22–0.32 (hind_right 0.155).
    // Run: the paws roll without resting (front_left's wrist is down
    // from 0.06 of a cycle before its stance to 0.04 after, its tip from
    // 0.035 to 0.125 after), so both ends are within the contact height
    // of where they stand for 0.056 (front_left) to 0.125 of the cycle;
    // the bug this guards against gives one sample, 0.004.
    assert_planted(&walk, &rig, 0.15);
    assert_planted(&run, &rig, 0.04);
    // The walk's paws slide back at nearly one speed: the legs agree on
    // the distance. (The run's do not, ±70 %: its paws skate at speeds
    // from 30 to 540 units per cycle; see `analysis::cycle::ground_motion`.)
    assert_distances_agree(&walk, 0.1);
    // Survey (looking around on the spot) is the fox's grounded pose.
    assert_eq!(analyse(&m, &rig, "Survey").kind, ClipKind::Grounded);
}

#[test]
fn robot_walking_and_running() {
    let (m, rig) = load("RobotExpressive.glb");
    let walk = analyse(&m, &rig, "Walking");
    let run = analyse(&m, &rig, "Running");
    assert_forward_cycle(&walk);
    assert_forward_cycle(&run);
    within(
        walk.native_speed_mps,
        5.06,
        0.1,
        "Robot Walking native speed",
    );
    within(
        run.native_speed_mps,
        6.65,
        0.1,
        "Robot Running native speed",
    );
    for a in [&walk, &run] {
        assert_distances_agree(a, 0.1);
    }
    assert_planted(&walk, &rig, 0.15);
    // The two feet alternate.
    let d = cyclic(walk.legs[0].stance_time - walk.legs[1].stance_time);
    assert!((d - 0.5).abs() < 0.1, "feet {d} apart");
    // Idle-like clips are grounded; actions are reported, not forced
    // into cycles.
    for c in ["Idle", "Yes", "No"] {
        assert_eq!(analyse(&m, &rig, c).kind, ClipKind::Grounded, "{c}");
    }
    for c in [
        "Jump", "Wave", "Dance", "Death", "Sitting", "ThumbsUp", "Punch",
    ] {
        let a = analyse(&m, &rig, c);
        assert_eq!(a.kind, ClipKind::Other, "{c}");
        assert!(a.reason.is_some(), "{c} says why");
    }
}

/// A leg's full contact (land → lift) of `n` samples: each sample's
/// offset from stance and its index.
fn full_contact(
    l: &footfall::analysis::LegCycle,
    n: usize,
) -> impl Iterator<Item = (isize, usize)> {
    let st = (l.stance_time * n as f32).round() as isize;
    let first = ((l.land_time - 1.0) * n as f32).ceil() as isize;
    let last = (l.lift_time * n as f32).floor() as isize;
    (first..=last).map(move |j| (j, (st + j).rem_euclid(n as isize) as usize))
}

/// Each leg's RMS departure (× leg length) of its base from steady motion
/// with the ground over its full contact (land → lift), with the body's
/// surge added `sign` times (0: as analysed, -1: as the clip has it).
fn planted_unsteadiness(a: &ClipAnalysis, sign: f32, leg_length: f32) -> Vec<f32> {
    let n = a.samples;
    let g = -a.cycle_direction * a.cycle_distance_m / n as f32;
    a.legs
        .iter()
        .zip(&a.curves)
        .map(|(l, c)| {
            let r: Vec<Vec3> = full_contact(l, n)
                .map(|(j, i)| {
                    let p = c.base[i] + a.surge.get(i).copied().unwrap_or(Vec3::ZERO) * sign;
                    Vec3::new(p.x, 0.0, p.z) - g * j as f32
                })
                .collect();
            let mean = r.iter().sum::<Vec3>() / r.len() as f32;
            (r.iter().map(|v| (*v - mean).length_squared()).sum::<f32>() / r.len() as f32).sqrt()
                / leg_length
        })
        .collect()
}

/// How far the planted feet stand off the floor: per leg, the mean over
/// its contact (land to lift) of its lower end's height, the curves
/// carried by `1 + sign` times the surge (`a.curves` are carried once:
/// -1 undoes it); the mean of the legs' magnitudes.
fn off_the_floor(a: &ClipAnalysis, sign: f32) -> f32 {
    let n = a.samples;
    let per_leg: Vec<f32> = a
        .legs
        .iter()
        .zip(&a.curves)
        .map(|(l, c)| {
            let h: Vec<f32> = full_contact(l, n)
                .map(|(_, i)| {
                    let lift = a.surge.get(i).map_or(0.0, |v| v.y) * sign;
                    c.heel[i].y.min(c.toe[i].y) + lift
                })
                .collect();
            (h.iter().sum::<f32>() / h.len() as f32).abs()
        })
        .collect();
    per_leg.iter().sum::<f32>() / per_leg.len() as f32
}

/// Calls `f(file, clip, rig, leg length, analysis)` for both files' walk
/// and run cycles.
fn each_cycle(mut f: impl FnMut(&str, &str, &Rig, f32, ClipAnalysis)) {
    for (file, clips) in [
        ("Fox.glb", ["Walk", "Run"]),
        ("RobotExpressive.glb", ["Walking", "Running"]),
    ] {
        let (m, rig) = load(file);
        let loco = footfall::solver::Locomotion::analyse(
            std::sync::Arc::new(m.clone()),
            rig.clone(),
            &Default::default(),
        )
        .unwrap();
        for clip in clips {
            f(file, clip, &rig, loco.leg_length, analyse(&m, &rig, clip));
        }
    }
}

#[test]
fn the_bodys_surge_steadies_every_planted_foot() {
    // Both files' cycles have feet that slide back unevenly while planted
    // (RobotExpressive's Walking: its left foot at 0.15–1.4 times the
    // ground speed). The surge carries the body so they move steadily.
    each_cycle(|file, clip, _, leg_length, a| {
        assert_eq!(a.surge.len(), a.samples, "{file} {clip}");
        let largest = a.surge.iter().map(|v| v.length()).fold(0.0, f32::max);
        assert!(largest > 0.01 * leg_length, "{file} {clip}: {largest}");
        assert!(
            largest <= 0.25 * leg_length + 1e-4,
            "{file} {clip}: {largest}"
        );
        // Centred along the ground; up and down it stands the feet on
        // the floor, so it is not.
        let mean = a.surge.iter().sum::<Vec3>() / a.samples as f32;
        assert!(
            mean.with_y(0.0).length() < 1e-4 * leg_length,
            "{file} {clip}: {mean}"
        );
        assert!(a.surge.iter().all(|v| v.is_finite()));
        let before = off_the_floor(&a, -1.0) / leg_length;
        let after = off_the_floor(&a, 0.0) / leg_length;
        println!("{file} {clip}: planted feet off the floor {before:.4} -> {after:.4} legs");
        // Walks: 0.005–0.011 leg lengths to under 0.001; the Fox's Run
        // 0.037 to 0.006; RobotExpressive's Running, whose contacts are
        // a few samples of a foot still coming down, 0.012 to 0.010.
        assert!(after < 0.9 * before, "{file} {clip}: {before} -> {after}");
        let before = planted_unsteadiness(&a, -1.0, leg_length);
        let after = planted_unsteadiness(&a, 0.0, leg_length);
        for (i, (b, f)) in before.iter().zip(&after).enumerate() {
            // Every leg steadier; the worst by at least a third.
            assert!(f < b, "{file} {clip} leg {i}: {b} -> {f}");
        }
        let worst = |v: &[f32]| v.iter().copied().fold(0.0, f32::max);
        assert!(
            worst(&after) < 0.67 * worst(&before),
            "{file} {clip}: {before:?} -> {after:?}"
        );
    });
}

#[test]
fn every_foot_is_down_at_its_land_time() {
    // Land is when the foot is fully down. RobotExpressive's Running
    // brings its left foot down fast, slows it 0.06 leg lengths up and
    // only then sets it down; the tenth of its 1.15-leg height range that
    // the key-time search once counted as "down" put land at that slowing,
    // with the base still 0.059 leg lengths up (and the Fox's Walk 0.034).
    // Now every leg of both files is within 0.02 of its stance height.
    each_cycle(|file, clip, rig, leg_length, a| {
        let n = a.samples as f32;
        for ((l, c), leg) in a.legs.iter().zip(&a.curves).zip(&rig.legs) {
            let at = |t: f32| ((l.stance_time + t) * n).round().rem_euclid(n) as usize;
            let stance = c.base[at(0.0)].y.max(0.0);
            let up = (c.base[at(l.land_time)].y - stance) / leg_length;
            assert!(
                    up < 0.02,
                    "{file} {clip} {}: the base is {up:.3} leg lengths above its stance height at land ({:.3})",
                    leg.name,
                    l.land_time
                );
        }
    });
}

#[test]
fn each_clip_is_read_from_its_own_floor() {
    // The Fox's Run presses its planted paws through the floor its Walk
    // stands on; read from that floor, its paws counted as down long
    // after they began to rise. Each clip's floor is measured and its
    // markers read from it (`analysis::floor`).
    each_cycle(|file, clip, _, leg_length, a| {
        let floor = a.floor_m / leg_length;
        println!("{file} {clip}: floor {floor:.4} legs");
        match (file, clip) {
            ("Fox.glb", "Run") => assert!((-0.06..-0.03).contains(&floor), "{floor}"),
            ("Fox.glb", "Walk") => assert!(floor.abs() < 0.01, "{floor}"),
            _ => assert!(floor.abs() < 0.03, "{file} {clip}: {floor}"),
        }
        // Read from it (the surge's part taken back out), the contacts
        // stand around zero.
        let mut h: Vec<f32> = a
            .legs
            .iter()
            .zip(&a.curves)
            .flat_map(|(l, c)| {
                full_contact(l, a.samples)
                    .map(|(_, i)| c.heel[i].y.min(c.toe[i].y) - a.surge.get(i).map_or(0.0, |v| v.y))
            })
            .collect();
        h.sort_by(f32::total_cmp);
        let median = h[h.len() / 2] / leg_length;
        println!("{file} {clip}: contacts' median {median:.4} legs");
        assert!(median.abs() < 0.01, "{file} {clip}: {median}");
    });
}

#[test]
fn a_paw_dragged_forward_along_the_floor_has_begun_to_lift() {
    // The Fox's Walk drags each front paw forward along its floor before
    // it rises: by the height-based lift (0.167 of the cycle after
    // stance) the left paw's base was 0.148 leg lengths ahead of where
    // moving with the ground would have put it, and the solver, holding
    // it planted that long, stretched the leg back to its footprint and
    // lowered the hips for it. The lift is now where the base's motion
    // leaves the ground's: at the lifts, the four bases (as the surge
    // carries them) are 0.049, -0.026, -0.005 and -0.017 leg lengths off
    // it.
    each_cycle(|file, clip, _, leg_length, a| {
        if (file, clip) != ("Fox.glb", "Walk") {
            return;
        }
        let n = a.samples;
        let g = -a.cycle_direction * a.cycle_distance_m / n as f32;
        for (i, (l, c)) in a.legs.iter().zip(&a.curves).enumerate() {
            let st = (l.stance_time * n as f32).round() as usize % n;
            let j = (l.lift_time * n as f32).round() as usize;
            let ahead = (c.base[(st + j) % n] - c.base[st] - g * j as f32).dot(a.cycle_direction)
                / leg_length;
            println!(
                "{file} {clip} leg {i}: lift {:.3}, base {ahead:.4} legs ahead",
                l.lift_time
            );
            assert!(
                ahead.abs() < 0.07,
                "{file} {clip} leg {i}: {ahead} legs ahead at lift"
            );
        }
    });
}

/// A model from ../shared/data, its external buffers read beside it.
fn load_with_buffers(file: &str) -> (Model, Rig) {
    let path = common::data_path(file);
    let dir = path.parent().unwrap().to_path_buf();
    let m = footfall::import::gltf::import(&common::read_data(file), &mut |uri| {
        std::fs::read(dir.join(uri)).ok()
    })
    .unwrap();
    let rig = detect(&m).expect("legs detected");
    (m, rig)
}

/// The clip whose name ends with `suffix` (exporters prefix the rig's).
fn clip_named<'a>(m: &'a Model, suffix: &str) -> &'a footfall::Clip {
    let found: Vec<_> = m
        .clips
        .iter()
        .filter(|c| c.name == suffix || c.name.ends_with(&format!("|{suffix}")))
        .collect();
    assert_eq!(found.len(), 1, "clip {suffix}");
    found[0]
}

/// A file's clips by what they must be: gaits, clips that are not
/// cycles, and of those the jumps.
type Expected<'a> = (&'a str, &'a [&'a str], &'a [&'a str], &'a [&'a str]);

#[test]
fn jumps_are_not_cycles_and_every_gait_is() {
    let cases: [Expected; 5] = [
        (
            "KayKit_Med_MovementBasic.glb",
            &[
                "Walking_A",
                "Walking_B",
                "Walking_C",
                "Running_A",
                "Running_B",
            ],
            &[
                "Jump_Full_Long",
                "Jump_Full_Short",
                "Jump_Idle",
                "Jump_Start",
                "Jump_Land",
            ],
            &["Jump_Full_Long", "Jump_Full_Short"],
        ),
        (
            "KayKit_Med_MovementAdvanced.glb",
            &[
                "Running_Strafe_Left",
                "Running_Strafe_Right",
                "Walking_Backwards",
                "Running_HoldingBow",
                "Running_HoldingRifle",
                "Sneaking",
                "Crouching",
            ],
            &[
                "Dodge_Forward",
                "Dodge_Backward",
                "Dodge_Left",
                "Dodge_Right",
            ],
            &[],
        ),
        (
            "UAL1/AnimationLibrary_Godot_Standard.gltf",
            &[
                "Walk_Loop",
                "Walk_Formal_Loop",
                "Jog_Fwd_Loop",
                "Sprint_Loop",
                "Crouch_Fwd_Loop",
            ],
            &[
                "Jump_Start",
                "Jump_Loop",
                "Jump_Land",
                "Crouch_Idle_Loop",
                "Swim_Idle_Loop",
                "Swim_Fwd_Loop",
                "Roll",
                "Death01",
            ],
            &["Swim_Idle_Loop", "Roll"],
        ),
        (
            "Leela.glb",
            &["Walk", "Run"],
            &["Jump", "Death", "Kick"],
            &["Jump"],
        ),
        (
            "RobotExpressive.glb",
            &["Walking", "Running"],
            &["Jump", "WalkJump", "Death"],
            &["Jump", "WalkJump"],
        ),
    ];
    for (file, gaits, others, jumps) in cases {
        let (m, rig) = load_with_buffers(file);
        let analyse = |name: &str| {
            analysis::analyse(&m, clip_named(&m, name), &rig, &AnalysisOptions::default()).unwrap()
        };
        for name in gaits {
            let a = analyse(name);
            assert_eq!(a.kind, ClipKind::Cycle, "{file} {name}: {:?}", a.reason);
            assert!(a.native_speed_mps > 0.0, "{file} {name}");
        }
        for name in others {
            let a = analyse(name);
            assert_ne!(a.kind, ClipKind::Cycle, "{file} {name}");
            if a.kind == ClipKind::Other {
                assert!(a.reason.is_some(), "{file} {name} says why");
            }
        }
        for name in jumps {
            let reason = analyse(name).reason.unwrap_or_default();
            assert!(
                reason.contains("rises and falls together"),
                "{file} {name}: {reason}"
            );
        }
    }
}

#[test]
fn strafes_go_sideways_and_the_backwards_walk_backwards() {
    let (m, rig) = load("KayKit_Med_MovementAdvanced.glb");
    let direction = |name: &str| {
        analysis::analyse(&m, clip_named(&m, name), &rig, &AnalysisOptions::default())
            .unwrap()
            .cycle_direction
    };
    // The character faces +Z: its left is +X.
    let left = direction("Running_Strafe_Left");
    let right = direction("Running_Strafe_Right");
    let back = direction("Walking_Backwards");
    assert!(left.x > 0.8, "{left}");
    assert!(right.x < -0.8, "{right}");
    assert!(back.z < -0.95, "{back}");
}

#[test]
fn a_real_loop_that_holds_its_first_key_is_played_without_the_hold() {
    // KayKit's gaits hold their first key for a frame before moving: the
    // loop starts after the hold and lasts a frame less, and the clip the
    // solver plays is keyed over that loop, its end running into its start
    // like any frame into the next.
    let (m, rig) = load("KayKit_Med_MovementBasic.glb");
    let loco = footfall::solver::Locomotion::analyse(
        std::sync::Arc::new(m.clone()),
        rig,
        &Default::default(),
    )
    .unwrap();
    let sk = &m.skeleton;
    let mut checked = 0;
    for (motion, played) in loco.motions.motions().iter().zip(&loco.played) {
        if motion.kind != ClipKind::Cycle || motion.reversed {
            continue;
        }
        let raw = &m.clips[motion.clip];
        let clip = &loco.model.clips[motion.clip];
        let span = played.seam.expect("the held key is trimmed");
        let frame = analysis::seam::key_spacing(raw);
        assert!(span.start_s > 0.5 * frame, "{}: {span:?}", raw.name);
        assert!((clip.duration() - played.duration_s).abs() < 1e-6);
        assert!(
            (raw.duration() - clip.duration() - frame).abs() < 0.01 * frame,
            "{}: {} s played of {} s, frame {frame}",
            raw.name,
            clip.duration(),
            raw.duration()
        );
        // Eight samples a frame over the played loop.
        let steps = (clip.duration() / frame * 8.0).round() as usize;
        let mut pose = sk.rest_pose();
        let mut ms = vec![glam::Affine3A::IDENTITY; sk.len()];
        let mut at = |k: usize| -> Vec<Vec3> {
            let t = clip.duration() * k as f32 / steps as f32;
            clip.sample(sk, t, footfall::Wrap::Loop, &mut pose);
            footfall::model_space(sk, pose.locals(), &mut ms);
            ms.iter().map(|x| x.translation.into()).collect()
        };
        let step = |a: &[Vec3], b: &[Vec3]| {
            a.iter()
                .zip(b)
                .map(|(p, q)| p.distance(*q))
                .fold(0.0, f32::max)
        };
        let poses: Vec<Vec<Vec3>> = (0..steps).map(&mut at).collect();
        let ordinary = poses
            .windows(2)
            .map(|w| step(&w[0], &w[1]))
            .fold(0.0, f32::max);
        let seam = step(&poses[steps - 1], &poses[0]);
        assert!(
            seam <= 1.05 * ordinary,
            "{}: {seam} vs {ordinary}",
            raw.name
        );
        checked += 1;
    }
    assert!(checked >= 4, "{checked} gaits");
}

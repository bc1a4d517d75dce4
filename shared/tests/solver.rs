//! The solver end to end on the built-in characters: planted feet stay
//! put, stand on the ground, and the pose stays finite.

use footfall::{
    analysis::{self, AnalysisOptions},
    demo,
    params::Params,
    solver::{tick, Character, Input, LegPhase, Locomotion},
    terrain::{Ground, Plane, Ray},
};
use glam::{Quat, Vec3};
use std::sync::Arc;

fn setup(name: &str) -> (Locomotion, demo::Demo) {
    setup_with(name, &Params::default())
}

fn setup_with(name: &str, params: &Params) -> (Locomotion, demo::Demo) {
    let d = demo::build(name, &Default::default()).unwrap();
    let rig = d.truth_rig().unwrap();
    let analyses = analysis::analyse_all(&d.model, &rig, &AnalysisOptions::default()).unwrap();
    let loco = Locomotion::new(Arc::new(d.model.clone()), rig, analyses, params).unwrap();
    (loco, d)
}

/// World position of each leg's solved foot base (heel marker while the
/// heel is down, as the footprint defines it).
fn heel_world(loco: &Locomotion, ch: &Character, leg: usize) -> Vec3 {
    let l = &loco.rig.legs[leg];
    let local = ch
        .model_space
        .get(l.ankle as usize)
        .transform_point3(l.heel_offset);
    ch.root_position + ch.root_orientation * local
}

struct Stats {
    skate: f32,
    deepest: f32,
    planted_samples: usize,
    /// Mean body up axis over the measured ticks.
    body_up: Vec3,
}

/// Tick `k` of a game walking its character straight along +Z at `speed`
/// with the root kept on `ground`.
fn walking(ground: &dyn Ground, speed: f32, k: usize, dt: f32) -> Input {
    let z = speed * k as f32 * dt;
    let y = ground
        .raycast(&Ray::new(Vec3::new(0.0, 100.0, z), Vec3::NEG_Y, 200.0))
        .map_or(0.0, |h| h.point.y);
    Input {
        position: Vec3::new(0.0, y, z),
        orientation: Quat::IDENTITY,
        velocity: Vec3::new(0.0, 0.0, speed),
        angular_speed: 0.0,
        dt,
    }
}

/// Walks straight along +Z at `speed` for `seconds` on `ground`, and
/// measures how far each heel slides while its leg is planted (from the
/// moment it plants) and how deep it goes below the ground.
fn walk(name: &str, speed: f32, seconds: f32, ground: &dyn Ground) -> Stats {
    walk_with(name, &Params::default(), speed, seconds, ground)
}

fn walk_with(name: &str, params: &Params, speed: f32, seconds: f32, ground: &dyn Ground) -> Stats {
    let (loco, _) = setup_with(name, params);
    let mut ch = Character::new(&loco).unwrap();
    let dt = 1.0 / 60.0;
    let mut planted_at: Vec<Option<Vec3>> = vec![None; loco.rig.legs.len()];
    let mut stats = Stats {
        skate: 0.0,
        deepest: 0.0,
        planted_samples: 0,
        body_up: Vec3::ZERO,
    };
    let steps = (seconds / dt) as usize;
    for k in 0..steps {
        tick(&loco, &mut ch, &walking(ground, speed, k, dt), ground);
        assert!(
            ch.model_space.matrices().iter().all(|m| m.is_finite()),
            "tick {k}: non-finite pose"
        );
        // Skip the first second: the blend starts from the idle.
        if k < 60 {
            continue;
        }
        stats.body_up += ch.root_orientation * Vec3::Y;
        for (l, start) in planted_at.iter_mut().enumerate() {
            let heel = heel_world(&loco, &ch, l);
            if ch.legs[l].phase == LegPhase::Planted {
                let start = *start.get_or_insert(heel);
                let slide = Vec3::new(heel.x - start.x, 0.0, heel.z - start.z).length();
                stats.skate = stats.skate.max(slide);
                stats.planted_samples += 1;
                if let Some(g) = ground.raycast(&Ray::new(heel + Vec3::Y * 2.0, Vec3::NEG_Y, 4.0)) {
                    stats.deepest = stats.deepest.max(g.point.y - heel.y);
                }
            } else {
                *start = None;
            }
        }
    }
    stats.body_up = stats.body_up.normalize_or_zero();
    stats
}

#[test]
fn biped_walk_on_flat_ground_keeps_planted_feet_still() {
    let floor = Plane::horizontal(0.0).unwrap();
    let s = walk("biped", 1.4, 6.0, &floor);
    assert!(
        s.planted_samples > 100,
        "{} planted samples",
        s.planted_samples
    );
    assert!(s.skate < 0.002, "planted heel slid {:.4} m", s.skate);
    assert!(s.deepest < 0.005, "heel {:.4} m under the floor", s.deepest);
}

#[test]
fn deterministic() {
    let floor = Plane::horizontal(0.0).unwrap();
    let (loco, _) = setup("quadruped");
    let run = || {
        let mut ch = Character::new(&loco).unwrap();
        for k in 0..120 {
            let input = Input {
                position: Vec3::new(0.0, 0.0, k as f32 / 60.0),
                orientation: Quat::from_rotation_y(0.01 * k as f32),
                velocity: Vec3::new(0.0, 0.0, 1.0),
                angular_speed: 0.6,
                dt: 1.0 / 60.0,
            };
            tick(&loco, &mut ch, &input, &floor);
        }
        ch.pose.clone()
    };
    assert_eq!(run(), run());
}

#[test]
fn biped_walk_and_run_up_a_slope_keep_planted_feet_on_it() {
    let slope = footfall::terrain::shapes::slope(10.0, 6.0, 40.0).unwrap();
    for speed in [1.4, 3.5] {
        let s = walk("biped", speed, 6.0, &slope);
        assert!(
            s.planted_samples > 50,
            "{speed}: {} planted samples",
            s.planted_samples
        );
        assert!(
            s.skate < 0.002,
            "{speed}: planted heel slid {:.4} m",
            s.skate
        );
        assert!(
            s.deepest < 0.005,
            "{speed}: heel {:.4} m under the slope",
            s.deepest
        );
    }
}

#[test]
fn quadruped_and_hexapod_keep_planted_feet_still() {
    let floor = Plane::horizontal(0.0).unwrap();
    for (name, speed) in [
        ("quadruped", 1.0),
        ("quadruped", 2.5),
        ("hexapod", 0.3),
        ("hexapod", 0.7),
    ] {
        let s = walk(name, speed, 6.0, &floor);
        assert!(
            s.planted_samples > 100,
            "{name} {speed}: {} planted samples",
            s.planted_samples
        );
        assert!(
            s.skate < 0.002,
            "{name} {speed}: planted foot slid {:.4} m",
            s.skate
        );
        assert!(
            s.deepest < 0.005,
            "{name} {speed}: foot {:.4} m under the floor",
            s.deepest
        );
    }
}

#[test]
fn a_quadruped_hugging_the_ground_pitches_with_the_slope() {
    let slope = footfall::terrain::shapes::slope(15.0, 6.0, 40.0).unwrap();
    let params = Params {
        ground_hug_z: Some(1.0),
        ..Params::default()
    };
    let s = walk_with("quadruped", &params, 1.0, 6.0, &slope);
    let normal = Vec3::new(0.0, 15f32.to_radians().cos(), -15f32.to_radians().sin());
    let off = s.body_up.angle_between(normal).to_degrees();
    assert!(
        off < 2.0,
        "body up {} is {off:.2}° off the slope's normal",
        s.body_up
    );
    assert!(
        s.skate < 0.002 && s.deepest < 0.005,
        "skate {:.4} deep {:.4}",
        s.skate,
        s.deepest
    );
    // Without hugging the body stays upright apart from the climb lean.
    let upright = walk_with(
        "quadruped",
        &Params {
            ground_hug_z: Some(0.0),
            ..Params::default()
        },
        1.0,
        6.0,
        &slope,
    );
    let lean = upright.body_up.angle_between(Vec3::Y).to_degrees();
    let expect = 0.5 * 15f32.to_radians().tan().atan().to_degrees();
    assert!(
        (lean - expect).abs() < 1.5,
        "climb lean {lean:.2}°, expected about {expect:.2}°"
    );
}

/// Walk, stop, walk on: once stopped the feet stay on their footprints
/// (no stepping on the spot, the planted foot never moves), and the legs
/// step again when the character moves off.
#[test]
fn stop_and_go_parks_and_unparks_the_legs() {
    let floor = Plane::horizontal(0.0).unwrap();
    for name in ["biped", "quadruped", "hexapod"] {
        let (loco, _) = setup(name);
        let mut ch = Character::new(&loco).unwrap();
        let dt = 1.0 / 60.0;
        let speed = 1.0;
        let mut z = 0.0f32;
        let mut stopped_prints: Option<Vec<Vec3>> = None;
        let (mut steps_after, mut max_slide) = (0, 0.0f32);
        let mut planted_at: Vec<Option<Vec3>> = vec![None; loco.rig.legs.len()];
        for k in 0..(10 * 60) {
            let t = k as f32 * dt;
            let v = if (3.0..7.0).contains(&t) { 0.0 } else { speed };
            let input = Input {
                position: Vec3::new(0.0, 0.0, z),
                orientation: Quat::IDENTITY,
                velocity: Vec3::new(0.0, 0.0, v),
                angular_speed: 0.0,
                dt,
            };
            tick(&loco, &mut ch, &input, &floor);
            z += v * dt;
            if (5.0..7.0).contains(&t) {
                // Settled: nothing in the air, footprints fixed.
                for l in &ch.legs {
                    assert!(
                        !matches!(l.phase, LegPhase::Flight),
                        "{name} t={t:.2}: a leg in flight while stopped"
                    );
                }
                let prints: Vec<Vec3> = ch.legs.iter().map(|l| l.footprint.heel).collect();
                match &stopped_prints {
                    None => stopped_prints = Some(prints),
                    Some(p) => assert_eq!(
                        p, &prints,
                        "{name} t={t:.2}: footprints moved while stopped"
                    ),
                }
            }
            if t > 8.0 && ch.legs.iter().any(|l| l.phase == LegPhase::Flight) {
                steps_after += 1;
            }
            for (l, start) in planted_at.iter_mut().enumerate() {
                let heel = heel_world(&loco, &ch, l);
                if ch.legs[l].phase == LegPhase::Planted && k > 60 {
                    let s0 = *start.get_or_insert(heel);
                    let d = Vec3::new(heel.x - s0.x, 0.0, heel.z - s0.z).length();
                    max_slide = max_slide.max(d);
                } else {
                    *start = None;
                }
            }
        }
        assert!(
            steps_after > 10,
            "{name}: the legs did not step again after the stop"
        );
        assert!(
            max_slide < 0.002,
            "{name}: a planted foot slid {max_slide:.4} m"
        );
    }
}

/// What a viewer draws: a leg in flight has a step path from the
/// footprint it left to the one ahead, which passes through this tick's
/// target; a planted leg has none.
#[test]
fn flight_paths_run_between_the_footprints() {
    let floor = Plane::horizontal(0.0).unwrap();
    let (loco, _) = setup("biped");
    let mut ch = Character::new(&loco).unwrap();
    let mut path = [Vec3::ZERO; 17];
    let mut drawn = 0;
    for k in 0..240 {
        let input = Input {
            position: Vec3::new(0.0, 0.0, 1.4 * k as f32 / 60.0),
            orientation: Quat::IDENTITY,
            velocity: Vec3::new(0.0, 0.0, 1.4),
            angular_speed: 0.0,
            dt: 1.0 / 60.0,
        };
        tick(&loco, &mut ch, &input, &floor);
        for l in 0..loco.rig.legs.len() {
            let v = ch.legs[l];
            let has = footfall::solver::flight_path(&loco, &ch, l, &mut path);
            assert_eq!(has, v.phase == LegPhase::Flight);
            if !has {
                continue;
            }
            drawn += 1;
            assert!(
                (path[0] - v.previous.heel).length() < 0.03,
                "{:?} vs {:?}",
                path[0],
                v.previous.heel
            );
            assert!(
                (path[16] - v.next.heel).length() < 0.03,
                "{:?} vs {:?}",
                path[16],
                v.next.heel
            );
            // The foot rises on the way.
            assert!(path[8].y > 0.02, "{:?}", path[8]);
        }
    }
    assert!(drawn > 50, "{drawn}");
    assert!(!footfall::solver::flight_path(&loco, &ch, 99, &mut path));
}

#[test]
fn fading_from_one_motion_group_to_another_keeps_the_feet_planted() {
    let d = demo::build("biped", &Default::default()).unwrap();
    let rig = d.truth_rig().unwrap();
    let analyses = analysis::analyse_all(&d.model, &rig, &AnalysisOptions::default()).unwrap();
    let spec = |name: &str, clips: [&str; 2]| footfall::blend::GroupSpec {
        name: name.into(),
        clips: clips.iter().map(|c| c.to_string()).collect(),
    };
    let groups = [
        spec("walking", ["walk", "idle"]),
        spec("running", ["run", "idle"]),
    ];
    let loco = Locomotion::grouped(
        Arc::new(d.model.clone()),
        rig,
        analyses,
        &Params::default(),
        &groups,
    )
    .unwrap();
    let mut ch = Character::new(&loco).unwrap();
    assert_eq!(ch.group_weights(), &[1.0, 0.0]);
    assert!(ch.set_group_weights(&[1.0]).is_err());
    assert!(ch.set_group_weights(&[1.0, f32::NAN]).is_err());
    assert!(ch.set_group_weights(&[-1.0, 1.0]).is_err());
    let floor = Plane::horizontal(0.0).unwrap();
    let (dt, speed) = (1.0 / 60.0, 2.0);
    let running = loco.motions.groups()[1].range.clone();
    let mut planted_at: Vec<Option<Vec3>> = vec![None; loco.rig.legs.len()];
    let (mut skate, mut walking_duration) = (0.0f32, 0.0);
    for k in 0..360 {
        if k == 150 {
            walking_duration = ch.cycle_duration;
            ch.set_group_weights(&[0.0, 3.0]).unwrap();
        }
        let input = Input {
            position: Vec3::new(0.0, 0.0, speed * k as f32 * dt),
            orientation: Quat::IDENTITY,
            velocity: Vec3::new(0.0, 0.0, speed),
            angular_speed: 0.0,
            dt,
        };
        tick(&loco, &mut ch, &input, &floor);
        let share: f32 = ch.weights[running.clone()].iter().sum();
        if k < 150 {
            assert!(share < 1e-6, "tick {k}: the running group has {share}");
        }
        if k < 60 {
            continue;
        }
        for (l, start) in planted_at.iter_mut().enumerate() {
            let heel = heel_world(&loco, &ch, l);
            if ch.legs[l].phase == LegPhase::Planted {
                let s = *start.get_or_insert(heel);
                skate = skate.max(Vec3::new(heel.x - s.x, 0.0, heel.z - s.z).length());
            } else {
                *start = None;
            }
        }
    }
    let share: f32 = ch.weights[running].iter().sum();
    println!(
        "cycle {walking_duration:.3} s walking → {:.3} s running at {speed} m/s; skate {skate:.5} m",
        ch.cycle_duration
    );
    assert!(share > 0.99, "after 3.5 s the running group has {share}");
    // The run's longer strides at the same speed: a slower cadence.
    assert!(
        ch.cycle_duration > walking_duration * 1.2,
        "cycle {walking_duration} → {}",
        ch.cycle_duration
    );
    assert!(
        skate < 0.002,
        "a planted heel slid {skate:.4} m through the fade"
    );
}

#[test]
fn the_cadence_does_not_depend_on_which_way_world_up_points() {
    // The same walk on level ground and on a plane whose up is tilted 70°
    // from world +Y (the side of a planet): the character's frame is the
    // same, so the cycle duration must be too. (The duration rules once
    // read the world vectors' horizontal part, so on a planet's side most
    // of the speed went missing and the strides grew.)
    let (loco, _) = setup("biped");
    let tilt = Quat::from_rotation_x(70f32.to_radians());
    let mut durations = Vec::new();
    for turn in [Quat::IDENTITY, tilt] {
        let up = turn * Vec3::Y;
        let ground = Plane::new(Vec3::ZERO, up).unwrap();
        let mut ch = Character::new(&loco).unwrap();
        let dt = 1.0 / 60.0;
        let speed = 1.2;
        let mut last = f32::NAN;
        for i in 0..120 {
            let position = turn * Vec3::new(0.0, 0.0, speed * dt * i as f32);
            let input = Input {
                position,
                orientation: turn,
                velocity: turn * Vec3::Z * speed,
                angular_speed: 0.3,
                dt,
            };
            tick(&loco, &mut ch, &input, &ground);
            last = ch.cycle_duration;
        }
        durations.push(last);
    }
    assert!(durations[0].is_finite() && durations[0] > 0.0);
    assert!(
        (durations[0] - durations[1]).abs() < 1e-4 * durations[0],
        "{durations:?}"
    );
}

#[test]
fn a_foot_held_back_by_the_ik_cap_stays_out_of_the_ground() {
    // With a tiny max IK displacement every foot on a 20° slope is held
    // back towards its animated place (carried to the footprint's level),
    // far from where the ground wants it. Held back, a foot rolling onto
    // its toe used to be pulled with its toe into the slope; the capped
    // target now keeps both ends out of it, as the uncapped goal is kept.
    let params = Params {
        max_ik_adjustment: 0.02,
        ..Params::default()
    };
    let (loco, _) = setup_with("biped", &params);
    let slope = footfall::terrain::shapes::slope(20.0, 6.0, 40.0).unwrap();
    let mut ch = Character::new(&loco).unwrap();
    let dt = 1.0 / 60.0;
    let (mut deepest, mut capped) = (0.0f32, 0usize);
    for k in 0..360 {
        tick(&loco, &mut ch, &walking(&slope, 1.4, k, dt), &slope);
        for (l, leg) in loco.rig.legs.iter().enumerate() {
            capped += ch.legs[l].reach_failed as usize;
            let ms = &ch.model_space;
            let world = |p: Vec3| ch.root_position + ch.root_orientation * p;
            let heel = world(ms.get(leg.ankle as usize).transform_point3(leg.heel_offset));
            let toe = world(
                ms.get(leg.toe as usize)
                    .transform_point3(leg.toe_tip_offset),
            );
            for p in [heel, toe] {
                if let Some(g) = slope.raycast(&Ray::new(p + Vec3::Y * 2.0, Vec3::NEG_Y, 4.0)) {
                    deepest = deepest.max(g.point.y - p.y);
                }
            }
        }
    }
    assert!(capped > 100, "the cap held {capped} leg ticks back");
    assert!(
        deepest < 0.002,
        "a foot end {deepest:.4} m inside the slope"
    );
}

#[test]
fn the_cadence_rises_up_a_steep_slope_but_not_down_one() {
    // Up 35° the biped cannot climb a level stride's height per cycle, so
    // it steps quicker; down the same slope it keeps its level cadence
    // (the front foot reaches down, the hips follow).
    let (loco, _) = setup("biped");
    let speed = 1.4;
    let cadence = |angle: f32| {
        let slope = footfall::terrain::shapes::slope(angle, 6.0, 60.0).unwrap();
        let mut ch = Character::new(&loco).unwrap();
        let dt = 1.0 / 60.0;
        let mut sum = 0.0;
        for k in 0..300 {
            tick(&loco, &mut ch, &walking(&slope, speed, k, dt), &slope);
            if k >= 240 {
                sum += ch.cycle_duration;
            }
        }
        sum / 60.0
    };
    let (level, up, down) = (cadence(0.0), cadence(35.0), cadence(-35.0));
    assert!(up < 0.9 * level, "up {up} vs level {level}");
    assert!(
        (down - level).abs() < 1e-3 * level,
        "down {down} vs level {level}"
    );
}

#[test]
fn the_body_does_not_jump_when_a_foot_lands_a_step_higher() {
    // The climb the body leans into is read off the footprints, which
    // change level at once as a foot lands on the next tread. Leaning
    // turns the body about its hips, moving the root under them; a lean
    // that followed the footprints at once would jerk the whole body
    // back or forth by a hand's width in one tick at every step.
    let (loco, _) = setup("biped");
    let l = loco.leg_length;
    let stairs = footfall::terrain::shapes::stairs(0.2 * l, 0.35 * l, 40, 6.0).unwrap();
    let mut ch = Character::new(&loco).unwrap();
    let dt = 1.0 / 60.0;
    let speed = 1.2;
    let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
    let (mut last, mut largest, mut leaned) = (None::<Vec3>, 0.0f32, 0.0f32);
    for k in 0..400 {
        let input = walking(&stairs, speed, k, dt);
        tick(&loco, &mut ch, &input, &stairs);
        // Where the body stands against where the game put it.
        let offset = flat(ch.root_position - input.position);
        if let Some(last) = last {
            largest = largest.max(offset.distance(last));
        }
        last = Some(offset);
        leaned = leaned.max((ch.root_orientation * Vec3::Y).angle_between(Vec3::Y));
    }
    assert!(
        leaned.to_degrees() > 5.0,
        "it leans into the climb: {leaned}"
    );
    assert!(
        // 0.045 leg lengths when the lean followed the footprints at
        // once; 0.009 following the smoothed climb.
        largest < 0.015 * l,
        "the body moved {:.3} leg lengths against the game's position in one tick",
        largest / l
    );
}

#[test]
fn the_ankle_stands_where_the_rig_puts_it_along_the_foot() {
    // The built-in biped's heel marker is 0.06 behind its ankle and its toe
    // tip 0.20 ahead (demo::biped's HEEL, BALL + TIP), both on the sole:
    // the ankle stands 0.06 / 0.26 of the way from heel to toe, the point
    // a crest's slope must be under for the foot to lie on it.
    let (loco, _) = setup("biped");
    assert_eq!(loco.ankle_along_foot.len(), 2);
    for a in &loco.ankle_along_foot {
        assert!((a - 0.06 / 0.26).abs() < 1e-3, "{a}");
    }
}

//! `footfall eval`'s bars on the real models in ../shared/data (Fox and
//! RobotExpressive), with their legs detected as a user's would be.
//!
//! The cells in `OUT_OF_REACH` cannot meet every bar: the scenario is
//! physically out of reach for the model, and a test here shows why with
//! numbers (RobotExpressive's foot is 0.81 leg lengths long: going up
//! treads 0.35 leg lengths deep it can rest flat only on its toe end, the
//! heel over the tread below, which the float measures:
//! `robot_expressives_foot_is_too_long_to_stand_flat_on_the_stairs`). As
//! in `eval.rs`, the list can only shrink:
//! `real_models_meet_the_bars_where_they_can` fails once a listed cell
//! passes.

mod common;

use footfall::{
    eval::{evaluate, Bars, Metrics, Mode, ScenarioName},
    import,
    params::Params,
    rig::detect::detect,
    solver::Locomotion,
};
use std::sync::Arc;

const MODELS: [&str; 2] = ["Fox.glb", "RobotExpressive.glb"];

const OUT_OF_REACH: &[(&str, &str)] = &[("RobotExpressive.glb", "stairs_up")];

fn setup(file: &str) -> Locomotion {
    let bytes = common::read_data(file);
    let model = import::gltf::import(&bytes, &mut |_| None).unwrap();
    let rig = detect(&model).unwrap();
    Locomotion::analyse(Arc::new(model), rig, &Params::default()).unwrap()
}

fn meets(m: &Metrics) -> bool {
    m.violations(&Bars::default()).is_empty()
}

#[test]
fn real_models_meet_the_bars_where_they_can() {
    let mut failures = Vec::new();
    let mut not_yet_met = Vec::new();
    for file in MODELS {
        let loco = setup(file);
        for s in ScenarioName::ALL {
            let m = evaluate(&loco, s, Mode::Solver, &mut || 0.0).unwrap();
            assert!(m.ticks > 200 && m.planted_phases > 4, "{file} {s}: {m:?}");
            let listed = OUT_OF_REACH.contains(&(file, s.as_str()));
            match (meets(&m), listed) {
                (false, false) => failures.push(format!("{file} {s}: {m:?}")),
                (true, true) => not_yet_met.push(format!("{file} {s}")),
                _ => {}
            }
            // Whatever the bars say, the solver never does worse than the
            // raw clips at keeping planted feet still.
            let raw = evaluate(&loco, s, Mode::Baseline, &mut || 0.0).unwrap();
            assert!(
                m.skate_mm < raw.skate_mm,
                "{file} {s}: skate {} vs raw {}",
                m.skate_mm,
                raw.skate_mm
            );
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        not_yet_met.is_empty(),
        "these meet the bars now, take them off OUT_OF_REACH: {}",
        not_yet_met.join(", ")
    );
}

/// Runs every run of `scenario` on `loco`, calling `each` after every
/// tick with the character and its legs' views the tick before (`None` on
/// a run's first tick).
fn drive(
    loco: &Locomotion,
    scenario: ScenarioName,
    mut each: impl FnMut(&footfall::solver::Character, &[Option<footfall::solver::LegView>]),
) {
    use footfall::{
        eval::{build, Driver, Scale, DT},
        solver::{tick, Character},
    };
    let scale = Scale::of(loco).unwrap();
    for run in &build(scenario, &scale).unwrap() {
        let mut ch = Character::new(loco).unwrap();
        let mut driver = Driver::new(&run.script, run.ground.as_ref(), run.up);
        let mut input = driver.input(DT);
        let mut last = vec![None; loco.rig.legs.len()];
        loop {
            tick(loco, &mut ch, &input, run.ground.as_ref());
            each(&ch, &last);
            for (before, now) in last.iter_mut().zip(&ch.legs) {
                *before = Some(*now);
            }
            if driver.finished() {
                break;
            }
            input = driver.step(DT);
        }
    }
}

/// How far (degrees) joint `j`'s local rotation is from the clip's.
fn off_the_clip_deg(ch: &footfall::solver::Character, j: u16) -> f64 {
    let j = j as usize;
    ch.pose.locals()[j]
        .rotation
        .angle_between(ch.animated().locals()[j].rotation)
        .to_degrees() as f64
}

/// How straight the clip holds `leg` this tick: its hip → chain tip
/// distance over the chain's length (1 straight).
fn animated_extension(ch: &footfall::solver::Character, leg: &footfall::Leg) -> f32 {
    let ms = ch.animated_space();
    let p = |j: u16| ms.get(j as usize).transform_point3(glam::Vec3::ZERO);
    let full: f32 = leg
        .chain
        .windows(2)
        .map(|w| p(w[0]).distance(p(w[1])))
        .sum();
    p(leg.chain[0]).distance(p(leg.chain[leg.chain.len() - 1])) / full
}

/// Leg `leg`'s heel and toe tip in the pose `ms` (character space).
fn foot_ends(ms: &footfall::ModelSpace, leg: &footfall::Leg) -> [glam::Vec3; 2] {
    [
        ms.get(leg.ankle as usize).transform_point3(leg.heel_offset),
        ms.get(leg.toe as usize)
            .transform_point3(leg.toe_tip_offset),
    ]
}

/// RobotExpressive's Walking clip: the scenarios walk on it alone once
/// started.
fn walking(loco: &Locomotion) -> &footfall::analysis::ClipAnalysis {
    loco.played
        .iter()
        .find(|a| a.name == "Walking")
        .expect("RobotExpressive has a Walking clip")
}

#[test]
fn a_rolling_foot_the_leg_cannot_reach_lets_go() {
    // RobotExpressive climbing 20°: its trailing foot, still rolling off
    // its footprint (the clip's push-off lasts a quarter of the cycle),
    // falls out of reach as the straight-legged body climbs on. It lets go
    // the tick the IK cap would hold it back and swings from its
    // footprint, instead of failing to reach (dragged) until its liftoff:
    // 5 ticks in a row in session 5, 1 (the tick it let go after) since.
    use footfall::solver::LegPhase;
    let loco = setup("RobotExpressive.glb");
    let legs = loco.rig.legs.len();
    let mut failed_rolling = 0usize;
    // Per leg: the cycle times at which it went from rolling to flying,
    // and how far its target moved then.
    let mut lets_go: Vec<Vec<(f32, f32)>> = vec![Vec::new(); legs];
    drive(&loco, ScenarioName::SlopeUp20, |ch, last| {
        for (l, (v, before)) in ch.legs.iter().zip(last).enumerate() {
            if v.phase == LegPhase::Lifting && v.reach_failed {
                failed_rolling += 1;
            }
            if let Some(b) = before.filter(|b| b.phase == LegPhase::Lifting) {
                if v.phase == LegPhase::Flight {
                    let jump = (v.base_target - b.base_target).length() / loco.leg_length;
                    lets_go[l].push((v.cycle, jump));
                }
            }
        }
    });
    assert_eq!(failed_rolling, 0, "rolling feet failed to reach");
    // The walk's own liftoff; a foot let go takes off earlier.
    let walking = walking(&loco);
    let mut early = 0;
    for (l, times) in lets_go.iter().enumerate() {
        let liftoff = walking.legs[l].liftoff_time;
        for &(cycle, jump) in times.iter().filter(|t| t.0 < liftoff - 0.01) {
            early += 1;
            // The swing starts where the foot stood (the step shape's
            // first tick's travel, not a jump).
            assert!(jump < 0.1, "leg {l} at {cycle}: jumped {jump} leg lengths");
        }
    }
    assert!(
        early > 0,
        "no foot let go early: the scenario no longer strains the push-off"
    );
}

#[test]
fn a_planted_foot_the_body_walks_out_of_reach_of_lets_go() {
    // RobotExpressive up stairs and up 35°: its 2-leg-length strides
    // carry the body out of a trailing foot's reach before the clip lifts
    // it. The foot lets go (swings from its footprint) instead of being
    // dragged behind until its lift (8 dragged ticks over the two runs
    // before; on the stairs one of them skated the foot 14 mm).
    use footfall::solver::LegPhase;
    let loco = setup("RobotExpressive.glb");
    let walking = walking(&loco);
    let (mut dragged, mut let_go) = (0usize, 0usize);
    for scenario in [ScenarioName::StairsUp, ScenarioName::SlopeUp35] {
        drive(&loco, scenario, |ch, last| {
            for (l, (v, before)) in ch.legs.iter().zip(last).enumerate() {
                // Planted behind the body: after its stance, before the
                // walk lifts it.
                let behind = v.cycle < walking.legs[l].lift_time;
                if v.phase == LegPhase::Planted && behind && v.reach_failed {
                    dragged += 1;
                }
                // In the air before the walk lifts it: let go.
                if let Some(b) = before.filter(|b| b.phase == LegPhase::Planted) {
                    if v.phase == LegPhase::Flight && behind {
                        let_go += 1;
                        let jump = (v.base_target - b.base_target).length() / loco.leg_length;
                        assert!(
                            jump < 0.1,
                            "{scenario:?} leg {l}: jumped {jump} leg lengths"
                        );
                    }
                }
            }
        });
    }
    assert_eq!(dragged, 0, "planted feet dragged behind the body");
    assert!(
        let_go > 0,
        "no planted foot let go: the scenarios no longer strain the stride"
    );
}

#[test]
fn a_toe_under_the_clips_floor_is_turned_out_of_it_not_lifted() {
    // RobotExpressive's Walking swings its toe up to a tenth of a leg
    // under its own floor early in each swing. Lifting the foot out bends
    // its nearly straight knee by tens of degrees (21.5° RMS over those
    // ticks when only lifting was done); turning the foot about its ankle
    // (6° on average) takes the toe out and leaves the knee within 6.4°.
    use footfall::solver::LegPhase;
    let loco = setup("RobotExpressive.glb");
    let l = loco.leg_length;
    let floor = loco.rig.ground_height;
    let (mut knee_sq, mut foot_sum, mut n) = (0.0f64, 0.0f64, 0usize);
    let mut lowest = f32::INFINITY;
    drive(&loco, ScenarioName::FlatNative, |ch, _| {
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            if ch.legs[i].phase != LegPhase::Flight || ch.legs[i].progress < 0.05 {
                continue;
            }
            let toe = |ms: &footfall::ModelSpace| foot_ends(ms, leg)[1];
            if toe(ch.animated_space()).y - floor > -0.03 * l {
                continue;
            }
            let dev = |j: u16| {
                ch.pose.locals()[j as usize]
                    .rotation
                    .angle_between(ch.animated().locals()[j as usize].rotation)
                    .to_degrees() as f64
            };
            knee_sq += dev(leg.chain[1]).powi(2);
            foot_sum += dev(leg.ankle);
            n += 1;
            let world = ch.root_position + ch.root_orientation * toe(&ch.model_space);
            lowest = lowest.min(world.y / l);
        }
    });
    assert!(n > 20, "only {n} ticks with the toe under the floor");
    let knee = (knee_sq / n as f64).sqrt();
    let foot = foot_sum / n as f64;
    assert!(knee < 15.0, "knee RMS {knee:.2} deg over {n} ticks");
    assert!(foot > 2.0, "foot turned by {foot:.2} deg on average");
    assert!(lowest > -0.002, "toe {lowest} leg lengths under the ground");
}

#[test]
fn down_ten_stairs_in_one_stride_the_swinging_leg_does_not_fold_shut() {
    // RobotExpressive strides two leg lengths, down ten stairs a step. On
    // the line between its footprints the swinging foot stayed high while
    // the body walked on down under it: it rose to the hips (its ankle
    // 0.07 leg lengths from the hip), and the folded knee, with no plane
    // left to keep, turned by up to 135° in a tick. It now follows its
    // animation down as far as the ground under it lets it (0.47 from the
    // hip at the closest; pop 40°).
    use footfall::solver::LegPhase;
    let loco = setup("RobotExpressive.glb");
    let l = loco.leg_length;
    let mut closest = f32::INFINITY;
    drive(&loco, ScenarioName::StairsDown, |ch, _| {
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            if ch.legs[i].phase != LegPhase::Flight {
                continue;
            }
            let at = |j: u16| {
                ch.model_space
                    .get(j as usize)
                    .transform_point3(glam::Vec3::ZERO)
            };
            closest = closest.min(at(leg.ankle).distance(at(leg.hip)) / l);
        }
    });
    assert!(
        closest > 0.3,
        "swing ankle {closest} leg lengths from the hip"
    );
    let m = evaluate(&loco, ScenarioName::StairsDown, Mode::Solver, &mut || 0.0).unwrap();
    assert!(m.pop_deg < 60.0, "{m:?}");
}

#[test]
fn a_foot_that_touches_down_short_of_its_footprint_slides_onto_it() {
    // The fox's Run puts a front paw down 0.07 of a stride (a third of a
    // leg) short of where it stands at stance, and slides it on. Its
    // footprint is where it stands; the paw jumped there in the tick it
    // touched down, out of the leg's reach, and the body dropped by a third
    // of a leg to let it. It now slides on over the landing, as the clip's
    // paw does, and is planted (still) from the moment it is fully down.
    use footfall::solver::LegPhase;
    let loco = setup("Fox.glb");
    let l = loco.leg_length;
    let (mut jump, mut landings) = (0.0f32, 0usize);
    drive(&loco, ScenarioName::FlatNative, |ch, last| {
        for (now, before) in ch.legs.iter().zip(last) {
            let Some(before) = before else { continue };
            if now.phase == LegPhase::Landing {
                landings += usize::from(before.phase == LegPhase::Flight);
                jump = jump.max(now.base_target.distance(before.base_target) / l);
            }
        }
    });
    // (At the run's speed a paw covers up to 0.12 leg lengths a tick as it
    // comes down; the jump added 0.29 to that: 0.41.)
    assert!(landings > 20, "{landings} landings");
    assert!(
        jump < 0.2,
        "the foot moved {jump} leg lengths in one landing tick"
    );
}

#[test]
fn a_knee_the_clip_bends_backwards_is_solved_bent_backwards() {
    // RobotExpressive's Walking bends each knee backwards past straight,
    // by up to 26°, through most of its late stance. Solved towards the
    // pole (forwards) as it was, the knee was off the clip by twice that
    // (52° at worst; 39.4° RMS over the 45 ticks it is bent backwards by
    // more than 0.05 leg), the largest single part of the clip's fidelity
    // figure. The knee now turns round to the clip's side: bent backwards
    // in all 45, 7.2° RMS.
    let loco = setup("RobotExpressive.glb");
    let l = loco.leg_length;
    let (mut back, mut followed, mut knee_sq) = (0usize, 0usize, 0.0f64);
    drive(&loco, ScenarioName::FlatNative, |ch, _| {
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            // The knee's offset from the hip → ankle line, along the
            // rig's knee direction (+ forwards).
            let offset = |ms: &footfall::ModelSpace| {
                let p = |j: u16| ms.get(j as usize).transform_point3(glam::Vec3::ZERO);
                let (h, k, a) = (p(leg.chain[0]), p(leg.chain[1]), p(leg.chain[2]));
                let line = (a - h).normalize();
                let off = (k - h) - line * (k - h).dot(line);
                off.dot(loco.knee_directions[i]) / l
            };
            if offset(ch.animated_space()) > -0.05 {
                continue;
            }
            back += 1;
            if offset(&ch.model_space) < 0.0 {
                followed += 1;
            }
            knee_sq += off_the_clip_deg(ch, leg.chain[1]).powi(2);
        }
    });
    assert!(back > 20, "only {back} ticks with a knee bent backwards");
    let share = followed as f64 / back as f64;
    let knee = (knee_sq / back as f64).sqrt();
    assert!(share > 0.8, "{followed} of {back} ticks bent backwards too");
    assert!(knee < 10.0, "knee RMS {knee:.2} deg over {back} ticks");
}

#[test]
fn a_toe_pushed_under_the_floor_as_the_foot_rolls_off_is_turned_out_and_stays_put() {
    // RobotExpressive's Walking rolls each foot off about a point behind
    // its toe tip, pushing the tip up to 0.08 leg under its floor. Raising
    // the foot out of the floor bent the nearly straight knee (23.5° RMS
    // over the 76 rolling ticks with the tip 0.03 leg or more under); the
    // foot is turned out of it instead (12.7° with the turn faded out by
    // liftoff, 9.1° with a share of it kept through liftoff; 9.25° since
    // the analysis's contact band moved the key times), and set on
    // its footprint by the turned base, so the tip it
    // rolls on neither sinks, nor floats, nor slides (turned about the
    // ankle and set by the clip's base, it floated 0.04 leg up and 0.04
    // forward). Since the body's surge stands each foot on its own floor,
    // the carried tip goes at most 0.027 leg under it: over the 9 rolling
    // ticks with it 0.01 leg or more under, the knee is 2.0° off.
    use footfall::solver::LegPhase;
    let loco = setup("RobotExpressive.glb");
    let l = loco.leg_length;
    let floor = loco.rig.ground_height;
    let (mut knee_sq, mut n) = (0.0f64, 0usize);
    let (mut lowest, mut highest, mut slide) = (f32::INFINITY, f32::NEG_INFINITY, 0.0f32);
    let mut start: Vec<Option<glam::Vec3>> = vec![None; loco.rig.legs.len()];
    drive(&loco, ScenarioName::FlatNative, |ch, _| {
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            let toe = |ms: &footfall::ModelSpace| foot_ends(ms, leg)[1];
            if ch.legs[i].phase != LegPhase::Lifting {
                start[i] = None;
                continue;
            }
            let world = ch.root_position + ch.root_orientation * toe(&ch.model_space);
            let first = *start[i].get_or_insert(world);
            slide = slide.max(glam::Vec2::new(world.x - first.x, world.z - first.z).length() / l);
            if toe(ch.animated_space()).y - floor > -0.01 * l {
                continue;
            }
            knee_sq += off_the_clip_deg(ch, leg.chain[1]).powi(2);
            n += 1;
            lowest = lowest.min(world.y / l);
            highest = highest.max(world.y / l);
        }
    });
    assert!(n > 5, "only {n} rolling ticks with the toe under the floor");
    let knee = (knee_sq / n as f64).sqrt();
    assert!(knee < 6.0, "knee RMS {knee:.2} deg over {n} ticks");
    assert!(lowest > -0.002, "toe {lowest} leg lengths under the ground");
    assert!(highest < 0.005, "toe {highest} leg lengths over the ground");
    assert!(slide < 0.01, "toe slid {slide} leg lengths while rolling");
}

#[test]
fn the_feet_leave_the_ground_turned_part_way_out_of_the_floor() {
    // RobotExpressive's Walking pushes its toe tips under its floor from
    // mid-roll well into the swing. The foot's turn out of the floor faded
    // out by liftoff and in again after it, so round liftoff the toe's
    // depth raised the whole foot and bent the nearly straight knee
    // instead. Part of the turn is kept through liftoff (the roll's turn
    // fades to it and the swing's grows from it): over the four ticks
    // either side of each liftoff the knee's RMS departure from the clip
    // went from 11.7° to 9.1°, and the solver's turn of the foot changes
    // in a tick there about as much as before (at most 13.1° → 13.6°).
    // (Since the analysis's contact band moved the key times: 8.95°, and
    // at most 9.1°.)
    use footfall::solver::LegPhase;
    let loco = setup("RobotExpressive.glb");
    let legs = loco.rig.legs.len();
    const SIDE: usize = 4;
    let mut rolling: Vec<Vec<(f64, f64)>> = vec![Vec::new(); legs];
    let mut flying: Vec<Option<usize>> = vec![None; legs];
    let mut prev: Vec<Option<glam::Quat>> = vec![None; legs];
    let (mut knee_sq, mut n, mut turn_max) = (0.0f64, 0usize, 0.0f64);
    drive(&loco, ScenarioName::FlatNative, |ch, last| {
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            // The solver's turn of the foot: its rotation off the clip's.
            let a = leg.ankle as usize;
            let off = ch.animated().locals()[a].rotation.inverse() * ch.pose.locals()[a].rotation;
            let turned = match (last[i], prev[i]) {
                (Some(_), Some(p)) => p.angle_between(off).to_degrees() as f64,
                _ => 0.0,
            };
            prev[i] = Some(off);
            let knee = off_the_clip_deg(ch, leg.chain[1]);
            match ch.legs[i].phase {
                LegPhase::Lifting => {
                    flying[i] = None;
                    rolling[i].push((knee, turned));
                    let len = rolling[i].len();
                    if len > SIDE {
                        rolling[i].drain(..len - SIDE);
                    }
                }
                LegPhase::Flight => {
                    let k = flying[i].get_or_insert_with(|| {
                        for &(knee, turned) in &rolling[i] {
                            knee_sq += knee * knee;
                            turn_max = turn_max.max(turned);
                            n += 1;
                        }
                        rolling[i].clear();
                        0
                    });
                    if *k < SIDE {
                        knee_sq += knee * knee;
                        turn_max = turn_max.max(turned);
                        n += 1;
                        *k += 1;
                    }
                }
                _ => {
                    rolling[i].clear();
                    flying[i] = Some(SIDE);
                }
            }
        }
    });
    assert!(n > 40, "only {n} ticks round liftoffs");
    let knee = (knee_sq / n as f64).sqrt();
    assert!(
        knee < 10.0,
        "knee RMS {knee:.2} deg over {n} ticks round liftoff"
    );
    assert!(
        turn_max < 14.5,
        "the foot's turn changed {turn_max:.1} deg in a tick round liftoff"
    );
}

#[test]
fn a_swing_the_clip_holds_nearly_straight_keeps_the_clips_knee() {
    // RobotExpressive's Walking reaches its swinging leg forward to 0.998
    // of its length and more before the strike. The swing's tuck (a swing
    // out of reach is held to 0.994 of the leg's length, so a locked leg
    // does not point at its target) bent that knee by up to 12° more than
    // the clip does; a swing the clip holds straighter than the tuck keeps
    // the clip's extension. Over the 63 ticks of the second half of a
    // flight with the animated leg past 0.994 of its length, the knee's
    // RMS departure from the clip went from 10.0° to 5.9° (what was left:
    // the two-bone solve's own reserve, 0.999 of the length, and the hips
    // lowered for the other leg). Since the body's surge stands each foot
    // on its own floor (the body lowered 0.017 leg while the left foot
    // stands), 7.7°, and 10.9° with the tuck as it was; with the reserve
    // no longer asked of a leg the clip holds straighter, 7.3°.
    use footfall::solver::LegPhase;
    let loco = setup("RobotExpressive.glb");
    let (mut knee_sq, mut n) = (0.0f64, 0usize);
    drive(&loco, ScenarioName::FlatNative, |ch, _| {
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            if ch.legs[i].phase != LegPhase::Flight || ch.legs[i].progress < 0.5 {
                continue;
            }
            if animated_extension(ch, leg) < 0.994 {
                continue;
            }
            knee_sq += off_the_clip_deg(ch, leg.chain[1]).powi(2);
            n += 1;
        }
    });
    assert!(n > 10, "only {n} flight ticks with a nearly straight leg");
    let knee = (knee_sq / n as f64).sqrt();
    assert!(knee < 9.0, "knee RMS {knee:.2} deg over {n} ticks");
}

#[test]
fn a_swing_the_clip_brings_down_to_its_floor_is_not_lifted_off_it() {
    // The flight's least clearance over the ground (a hundredth of a leg
    // at mid-swing) is for ground the animator did not see; it is never
    // more than the clearance the clip gives the foot over its own floor.
    // RobotExpressive's Walking brought its heel down to the floor a fifth
    // of a flight before the strike, and lifted to the margin there its
    // ankle rose 0.0068 leg above the clip's; since the body's surge
    // carries it to its feet's own floor, that heel skims 0.02 over it.
    // The Fox's paws skim theirs: over the 51 ticks from 0.7 to 0.95 of a
    // flight with a paw within 0.01 leg of its floor, the solved wrist is
    // at most 0.0005 leg over the clip's (0.0079 lifted to the margin).
    use footfall::solver::LegPhase;
    let loco = setup("Fox.glb");
    let l = loco.leg_length;
    let floor = loco.rig.ground_height;
    let (mut n, mut highest) = (0usize, 0.0f32);
    let up = glam::Vec3::Y;
    drive(&loco, ScenarioName::FlatNative, |ch, _| {
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            let view = &ch.legs[i];
            if view.phase != LegPhase::Flight || !(0.7..0.95).contains(&view.progress) {
                continue;
            }
            let ms = ch.animated_space();
            let [heel, toe] = foot_ends(ms, leg);
            if heel.y.min(toe.y) - floor > 0.01 * l {
                continue;
            }
            n += 1;
            // The solved ankle over the clip's, in the body's frame.
            let ankle = |ms: &footfall::ModelSpace| {
                ms.get(leg.ankle as usize)
                    .transform_point3(glam::Vec3::ZERO)
            };
            // (Above the ground, against the clip's above its floor: the
            // body may be lowered, which the swing's path does not follow.)
            let world = ch.root_position + ch.root_orientation * ankle(&ch.model_space);
            highest = highest.max((world.dot(up) - (ankle(ms).y - floor)) / l);
        }
    });
    assert!(n > 10, "only {n} flight ticks with the foot near its floor");
    assert!(
        highest < 0.002,
        "the swinging ankle rose {highest} leg lengths over the clip's"
    );
}

#[test]
fn a_swinging_paw_sways_sideways_as_the_clips_does() {
    // The step shape keeps the clip's sideways sway of the foot (SPEC
    // 2.10), and the flight path adds it in the step's frame. It was added
    // mirrored: the Fox's Run swings its front paws out and back in by a
    // tenth of a leg, so the solved paw went the other way, up to 0.137
    // leg lengths off the clip's. Straight ahead on flat ground, once the
    // first steps from standing are done (half a second), the swinging
    // feet now follow the clip's sideways (within 0.006 leg).
    use footfall::{eval::DT, solver::LegPhase};
    let loco = setup("Fox.glb");
    let l = loco.leg_length;
    let (mut n, mut widest, mut ticks) = (0usize, 0.0f32, 0usize);
    drive(&loco, ScenarioName::FlatNative, |ch, last| {
        // A run's first tick has no previous one.
        ticks = if last[0].is_none() { 0 } else { ticks + 1 };
        if (ticks as f32) * DT < 0.5 {
            return;
        }
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            if ch.legs[i].phase != LegPhase::Flight {
                continue;
            }
            let ankle = |ms: &footfall::ModelSpace| {
                ms.get(leg.ankle as usize)
                    .transform_point3(glam::Vec3::ZERO)
            };
            let side = ankle(&ch.model_space).x - ankle(ch.animated_space()).x;
            widest = widest.max(side.abs() / l);
            n += 1;
        }
    });
    assert!(n > 100, "only {n} flight ticks");
    assert!(
        widest < 0.01,
        "a swinging ankle {widest} leg lengths to the side of the clip's"
    );
}

#[test]
fn a_paw_curled_under_the_floor_in_the_swing_is_lifted_by_the_whole_leg() {
    // The Fox's Walk curls its front paws' toes up to 0.04 leg lengths
    // under its floor early in the swing, the paw hanging nearly straight
    // down from the wrist. Turned out of the floor about the wrist alone
    // (and raised at the elbow for what the turn could not do), the leg
    // went far off the clip there; lifted by every joint of the leg in
    // proportion to its lever (`ik::lift`), much less, and the paw is
    // still out of the ground. Over the 109 flight ticks with the clip's
    // paw more than 0.01 leg under its floor: the leg's joints' (shoulder
    // to wrist) RMS departure from the clip 12.6° → 6.4°.
    use footfall::solver::LegPhase;
    let loco = setup("Fox.glb");
    let l = loco.leg_length;
    let floor = loco.rig.ground_height;
    let sk = &loco.model.skeleton;
    let mut clip = footfall::ModelSpace::new(sk);
    let (mut sq, mut joints, mut n, mut deepest) = (0.0f64, 0usize, 0usize, 0.0f32);
    drive(&loco, ScenarioName::FlatNative, |ch, _| {
        clip.compute(sk, ch.animated());
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            if ch.legs[i].phase != LegPhase::Flight || leg.separate_foot() {
                continue;
            }
            let [heel, toe] = foot_ends(&clip, leg);
            if heel.y.min(toe.y) - floor > -0.01 * l {
                continue;
            }
            n += 1;
            for &j in &leg.chain {
                sq += off_the_clip_deg(ch, j).powi(2);
                joints += 1;
            }
            // Both ends over the ground (flat, at height 0).
            let world = |p: glam::Vec3| ch.root_position + ch.root_orientation * p;
            for p in foot_ends(&ch.model_space, leg) {
                deepest = deepest.max(-world(p).y / l);
            }
        }
    });
    assert!(n > 20, "only {n} flight ticks with a paw under the floor");
    let rms = (sq / joints as f64).sqrt();
    assert!(rms < 9.0, "leg RMS {rms:.2} deg over {n} ticks");
    assert!(
        deepest < 0.002,
        "a paw {deepest} leg lengths under the ground"
    );
}

#[test]
fn a_foot_the_clip_plants_off_the_floor_is_put_on_it_by_the_body() {
    // RobotExpressive's Walking plants its left foot 0.017 leg lengths
    // over the floor and its right 0.005 under it (medians over their
    // contacts). The IK pushed the one down and pulled the other up for
    // the whole of each stance; the body's surge now carries the body
    // down and up instead. At each stance the carried foot stands within
    // 0.002 leg lengths of the floor (was 0.0169 for the left); over the
    // planted ticks of flat_native the legs' chain joints' RMS off the
    // clip went from 4.41° to 3.23° (the rest is the feet's slide, held
    // still).
    use footfall::solver::LegPhase;
    let loco = setup("RobotExpressive.glb");
    let walking = walking(&loco);
    let l = loco.leg_length;
    // The analysis: at each leg's stance the body's offset stands the
    // foot on the floor.
    for (k, c) in walking.legs.iter().zip(&walking.curves) {
        let n = c.heel.len();
        let i = (k.stance_time * n as f32).round() as usize % n;
        let u = i as f32 / n as f32;
        let lowest = c.heel[i].y.min(c.toe[i].y);
        let s = footfall::analysis::surge::at(&walking.surge, u);
        assert!(
            lowest.abs() < 0.003 * l,
            "stance foot {:.4} leg lengths off the floor (offset {:.4})",
            lowest / l,
            s.y / l
        );
    }
    let (mut sq, mut n) = (0.0f64, 0usize);
    drive(&loco, ScenarioName::FlatNative, |ch, _| {
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            if ch.legs[i].phase != LegPhase::Planted {
                continue;
            }
            for &j in &leg.chain {
                sq += off_the_clip_deg(ch, j).powi(2);
                n += 1;
            }
        }
    });
    assert!(n > 100, "only {n} planted joint-ticks");
    let rms = (sq / n as f64).sqrt();
    assert!(
        rms < 3.8,
        "planted chain RMS {rms:.2} deg over {n} joint-ticks"
    );
}

#[test]
fn every_real_swing_leaves_its_footprint_and_lands_where_it_was_heading() {
    // As `eval::every_swing_leaves_its_footprint_and_lands_where_it_was_heading`
    // on the built-ins, at the other end of the step: less weight on a
    // cycle that strikes late carried the Fox's blended strike back past a
    // hind paw's clock as it swept from its Walk to its Run; the clock
    // never crossed it, the paw landed on the footprint it had left (4.5
    // leg lengths behind its hip) and the body dropped half a leg
    // (speed_sweep: skate 0.90 mm, reach failures 1.25 %).
    for file in MODELS {
        let loco = setup(file);
        for scenario in [ScenarioName::SpeedSweep, ScenarioName::StopAndGo] {
            let (takeoffs, landings) = common::steps_join_up(&loco, scenario, file);
            assert!(takeoffs > 10 && landings > 10, "{file} {scenario}");
        }
    }
}

#[test]
fn a_leg_the_clip_holds_straight_is_neither_bent_nor_lowered_for() {
    // The Fox's Walk swings its front legs at 0.9999 of their length, and
    // RobotExpressive's Walking reaches its swinging leg out as straight.
    // Held to 0.999 (the reserve that keeps a solved knee off straight),
    // each such leg pulled the hips down a little through its swing, and
    // near straight the knee bends fast for little length: over the
    // ticks with an animated leg past 0.999, its knee was 6.70° (Fox) and
    // 7.69° (RobotExpressive) RMS off the clip; the hips were lowered more
    // than a thousandth of a leg on 134 of the Fox's 674 ticks and 271 of
    // RobotExpressive's 692. A leg may now reach as far as it is
    // animated: 5.43° and 7.08°; 53 and 167 ticks.
    for (file, knee_bound, lowered_bound) in
        [("Fox.glb", 6.0, 80), ("RobotExpressive.glb", 7.4, 210)]
    {
        let loco = setup(file);
        let (mut knee_sq, mut n) = (0.0f64, 0usize);
        let (mut lowered, mut ticks) = (0usize, 0usize);
        drive(&loco, ScenarioName::FlatNative, |ch, _| {
            ticks += 1;
            if ch.hip_lowering() > 1e-3 * loco.leg_length {
                lowered += 1;
            }
            for leg in &loco.rig.legs {
                if animated_extension(ch, leg) >= 0.999 {
                    knee_sq += off_the_clip_deg(ch, leg.chain[1]).powi(2);
                    n += 1;
                }
            }
        });
        assert!(n > 50, "{file}: only {n} ticks with a straight leg");
        let knee = (knee_sq / n as f64).sqrt();
        assert!(
            knee < knee_bound,
            "{file}: knee RMS {knee:.2} deg over {n} leg-ticks"
        );
        assert!(
            lowered < lowered_bound,
            "{file}: hips lowered on {lowered} of {ticks} ticks"
        );
    }
}

#[test]
fn robot_expressives_foot_is_too_long_to_stand_flat_on_the_stairs() {
    // Why RobotExpressive's stairs_up is in OUT_OF_REACH. The treads are
    // 0.35 leg lengths deep and rise 0.2 (the scenario's stairs, like a
    // human's); its foot is 0.81 leg lengths long, 2.3 treads. Flat on a
    // tread with its toe short of the next riser, the heel hangs two
    // rises (0.4 leg) over the tread below, and the foot base (between
    // heel and toe, the measure of float) with it. Only a foot pitched
    // some 30° toe-up along the nosings would have its base on a
    // surface, and the clip plants it flat. Every other bar is met there.
    use footfall::{
        eval::{build, Scale},
        solver::LegPhase,
        terrain::Ray,
    };
    let loco = setup("RobotExpressive.glb");
    let l = loco.leg_length;
    let (rise, tread) = (0.2 * l, 0.35 * l);
    for leg in &loco.rig.legs {
        assert!(
            leg.foot_length > 2.0 * tread,
            "foot {:.2} leg lengths",
            leg.foot_length / l
        );
    }
    let m = evaluate(&loco, ScenarioName::StairsUp, Mode::Solver, &mut || 0.0).unwrap();
    let v = m.violations(&Bars::default());
    assert!(
        v.len() == 1 && v[0].starts_with("float"),
        "only the float is over its bar: {v:?}"
    );
    let runs = build(ScenarioName::StairsUp, &Scale::of(&loco).unwrap()).unwrap();
    assert_eq!(runs.len(), 1);
    let ground = runs[0].ground.as_ref();
    let above = |p: glam::Vec3| {
        ground
            .raycast(&Ray::new(
                p + glam::Vec3::Y * 2.0 * l,
                -glam::Vec3::Y,
                4.0 * l,
            ))
            .map(|hit| p.y - hit.point.y)
            .unwrap()
    };
    let (mut overhangs, mut planted) = (0usize, 0usize);
    drive(&loco, ScenarioName::StairsUp, |ch, _| {
        for (i, leg) in loco.rig.legs.iter().enumerate() {
            if ch.legs[i].phase != LegPhase::Planted {
                continue;
            }
            planted += 1;
            let [heel, toe] =
                foot_ends(&ch.model_space, leg).map(|p| ch.root_position + ch.root_orientation * p);
            let (heel_up, toe_up) = (above(heel), above(toe));
            if heel_up < 0.5 * rise {
                continue;
            }
            // A heel hanging over a lower tread: the foot stands on its
            // toe end, flat, as far over the tread below as whole rises.
            overhangs += 1;
            let pitch = ((toe - heel).y / toe.distance(heel)).asin().to_degrees();
            let rises = heel_up / rise;
            assert!(
                toe_up.abs() < 0.002 * l && pitch.abs() < 3.0 && (rises - rises.round()).abs() < 0.15,
                "leg {i}: toe {:.4} leg over its tread, pitch {pitch:.1}°, heel {rises:.2} rises up",
                toe_up / l
            );
        }
    });
    assert!(
        overhangs >= 10 && overhangs * 10 > planted,
        "{overhangs} of {planted} planted leg-ticks overhang"
    );
}

#[test]
fn a_leg_swung_a_hair_past_straight_is_bent_on_the_clips_side() {
    // The Fox's Walk swings its front legs forward 1-2° past straight
    // (the elbow the other way to the stance's). Solved a hair shorter,
    // the elbow went through straight to the pole's side: of the
    // leg-ticks with a leg held past 0.999 of its length, the knee bent
    // to the clip's side on 45 of the Fox's 121 and 51 of
    // RobotExpressive's 78. A knee past straight is now followed however
    // little it is (while the fold stays within the margin): 112 and 72.
    for file in MODELS {
        let loco = setup(file);
        let (mut same, mut n) = (0usize, 0usize);
        drive(&loco, ScenarioName::FlatNative, |ch, _| {
            for leg in &loco.rig.legs {
                if animated_extension(ch, leg) < 0.999 {
                    continue;
                }
                let off = |ms: &footfall::ModelSpace| {
                    let p = |j: u16| ms.get(j as usize).transform_point3(glam::Vec3::ZERO);
                    let (h, k, a) = (
                        p(leg.chain[0]),
                        p(leg.chain[1]),
                        p(leg.chain[leg.chain.len() - 1]),
                    );
                    let line = (a - h).normalize();
                    (k - h) - line * (k - h).dot(line)
                };
                let (raw, solved) = (off(ch.animated_space()), off(&ch.model_space));
                if raw.length() < 1e-4 * loco.leg_length {
                    continue;
                }
                n += 1;
                if raw.dot(solved) > 0.0 {
                    same += 1;
                }
            }
        });
        assert!(n > 50, "{file}: only {n} leg-ticks past 0.999");
        assert!(
            same * 100 >= 85 * n,
            "{file}: the knee on the clip's side on {same} of {n} leg-ticks"
        );
    }
}

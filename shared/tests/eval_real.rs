//! `footfall eval`'s bars on the real models in ../shared/data (Fox and
//! RobotExpressive), with their legs detected as a user's would be.
//!
//! The cells in `NOT_YET` do not meet every bar yet; the closing note of
//! issue 4 gives their figures and why. In short: fidelity on flat ground
//! is held back by the clips themselves (the Fox's four paws slide back at
//! speeds that differ by up to ±20 % even after the body's surge, and its
//! Run lands a hind paw at 0.95 of its stride and slides on, so planting
//! them all takes IK and, at touch-down, hip lowering; RobotExpressive's
//! raw clips put a toe up to 151 mm under their own floor as it rolls
//! off, and its legs are straight at strike, so the few centimetres that
//! lift it out bend the knee by tens of degrees),
//! and RobotExpressive walks 2-leg-length steps on straight legs with a
//! foot 0.81 leg lengths long: on treads 0.35 leg lengths deep, or up
//! 20–35° slopes within the default IK displacement cap, some foot cannot
//! be placed. As in `eval.rs`, the list can only shrink:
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

const NOT_YET: &[(&str, &str)] = &[
    ("Fox.glb", "flat_native"),
    ("RobotExpressive.glb", "flat_native"),
    ("RobotExpressive.glb", "slope_up_20"),
    ("RobotExpressive.glb", "slope_up_35"),
    ("RobotExpressive.glb", "stairs_up"),
    ("RobotExpressive.glb", "stairs_down"),
];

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
            let listed = NOT_YET.contains(&(file, s.as_str()));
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
        "these meet the bars now, take them off NOT_YET: {}",
        not_yet_met.join(", ")
    );
}

#[test]
fn a_rolling_foot_the_leg_cannot_reach_lets_go() {
    // RobotExpressive climbing 20°: its trailing foot, still rolling off
    // its footprint (the clip's push-off lasts a quarter of the cycle),
    // falls out of reach as the straight-legged body climbs on. It lets go
    // the tick after it first fails and swings from its footprint, instead
    // of failing to reach (dragged) until its liftoff: 5 ticks in a row
    // before.
    use footfall::{
        eval::{build, Driver, Scale, DT},
        solver::{tick, Character, LegPhase},
    };
    let loco = setup("RobotExpressive.glb");
    let scale = Scale::of(&loco).unwrap();
    let runs = build(ScenarioName::SlopeUp20, &scale).unwrap();
    let legs = loco.rig.legs.len();
    let (mut failing, mut longest, mut failed) = (vec![0usize; legs], 0usize, 0usize);
    let (mut largest_jump, mut released) = (0.0f32, 0usize);
    for run in &runs {
        let mut ch = Character::new(&loco).unwrap();
        let mut driver = Driver::new(&run.script, run.ground.as_ref(), run.up);
        let mut input = driver.input(DT);
        let mut last: Vec<Option<(LegPhase, glam::Vec3, bool)>> = vec![None; legs];
        loop {
            tick(&loco, &mut ch, &input, run.ground.as_ref());
            for l in 0..legs {
                let v = &ch.legs[l];
                if v.phase == LegPhase::Lifting && v.reach_failed {
                    failed += 1;
                    failing[l] += 1;
                    longest = longest.max(failing[l]);
                } else {
                    failing[l] = 0;
                }
                // Let go (failing while it rolled off, in flight now): the
                // swing starts where the foot stood.
                if let Some((LegPhase::Lifting, target, true)) = last[l] {
                    if v.phase == LegPhase::Flight {
                        released += 1;
                        let jump = (v.base_target - target).length() / loco.leg_length;
                        largest_jump = largest_jump.max(jump);
                    }
                }
                last[l] = Some((v.phase, v.base_target, v.reach_failed));
            }
            if driver.finished() {
                break;
            }
            input = driver.step(DT);
        }
    }
    assert!(failed > 0, "the scenario no longer strains the push-off");
    assert!(released > 0, "no foot let go");
    assert!(
        longest <= 1,
        "a rolling foot failed {longest} ticks in a row"
    );
    // The swing starts where the foot stood (the step shape's first
    // tick's travel, not a jump).
    assert!(largest_jump < 0.1, "{largest_jump} leg lengths");
}

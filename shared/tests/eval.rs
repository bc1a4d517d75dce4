//! `footfall eval`'s acceptance bars (issue 4) on the built-in characters:
//! skate ≤ 1 mm, penetration ≤ 5 mm, float ≤ 5 mm in every scenario,
//! fidelity ≤ 1° on flat_native, reach failures ≤ 1 %, and a clear gain
//! over the raw clips.
//!
//! The cells in `NOT_YET` do not meet the bars yet (see the issue's
//! closing note for their figures). They are listed, not skipped
//! silently: `not_yet_is_still_not_met` fails as soon as one of them
//! passes, so the list only ever shrinks.

mod common;

use footfall::{
    demo,
    eval::{evaluate, Bars, Metrics, Mode, ScenarioName},
    params::Params,
    rig::detect::detect,
    solver::Locomotion,
};
use std::sync::Arc;

const NOT_YET: &[(&str, &str)] = &[];

fn setup(name: &str) -> Locomotion {
    let model = demo::build(name, &Default::default()).unwrap().model;
    // The legs as a user's model gets them: detected, not the demo truth.
    let rig = detect(&model).unwrap();
    Locomotion::analyse(Arc::new(model), rig, &Params::default()).unwrap()
}

fn run(loco: &Locomotion, s: ScenarioName, mode: Mode) -> Metrics {
    evaluate(loco, s, mode, &mut || 0.0).unwrap()
}

/// What is wrong with `m` by the bars, if anything.
fn violations(m: &Metrics) -> Vec<String> {
    m.violations(&Bars::default())
}

#[test]
fn built_ins_meet_the_bars() {
    let mut failures = Vec::new();
    for name in demo::NAMES {
        let loco = setup(name);
        for s in ScenarioName::ALL {
            if NOT_YET.contains(&(name, s.as_str())) {
                continue;
            }
            let m = run(&loco, s, Mode::Solver);
            assert!(m.ticks > 200 && m.planted_phases > 4, "{name} {s}: {m:?}");
            let v = violations(&m);
            if !v.is_empty() {
                failures.push(format!("{name} {s}: {}", v.join(", ")));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn not_yet_is_still_not_met() {
    for &(name, s) in NOT_YET {
        let loco = setup(name);
        let m = run(&loco, ScenarioName::parse(s).unwrap(), Mode::Solver);
        assert!(
            !violations(&m).is_empty(),
            "{name} {s} meets the bars now: take it off NOT_YET ({m:?})"
        );
    }
}

#[test]
fn the_solver_beats_the_raw_clips() {
    for name in demo::NAMES {
        let loco = setup(name);
        for s in [
            ScenarioName::FlatNative,
            ScenarioName::Circle,
            ScenarioName::SlopeUp20,
            ScenarioName::Planet,
        ] {
            let solved = run(&loco, s, Mode::Solver);
            let raw = run(&loco, s, Mode::Baseline);
            assert!(
                solved.skate_mm * 5.0 < raw.skate_mm,
                "{name} {s}: skate {} vs raw {}",
                solved.skate_mm,
                raw.skate_mm
            );
            // Within the bar, or no deeper than the clips themselves go.
            assert!(
                solved.penetration_mm <= raw.penetration_mm.max(5.0),
                "{name} {s}: penetration {} vs raw {}",
                solved.penetration_mm,
                raw.penetration_mm
            );
            // The baseline is the clips themselves.
            assert_eq!(raw.pop_deg, 0.0);
            if let Some(f) = raw.fidelity_deg {
                assert!(f < 0.05, "{name}: raw fidelity {f}");
            }
        }
    }
}

#[test]
fn eval_is_deterministic() {
    let loco = setup("quadruped");
    let a = run(&loco, ScenarioName::Rough, Mode::Solver);
    let b = run(&loco, ScenarioName::Rough, Mode::Solver);
    assert_eq!(a, b);
}

#[test]
fn every_swing_leaves_its_footprint_and_lands_where_it_was_heading() {
    // Speeding up and slowing down moves the blended key times: more weight
    // on a cycle that lifts earlier carried the liftoff back past a leg's
    // clock, which then never crossed it, and the swing started from the
    // footprint before (a stride back: the quadruped's body dropped half a
    // leg in one tick, a 74° pop). Whatever the blend does, a foot that
    // leaves the ground swings from where it stood, and one that comes
    // down lands where it was heading.
    for name in ["biped", "quadruped", "hexapod"] {
        let loco = setup(name);
        for scenario in [ScenarioName::SpeedSweep, ScenarioName::StopAndGo] {
            let (takeoffs, landings) = common::steps_join_up(&loco, scenario, name);
            assert!(takeoffs > 10 && landings > 10, "{name} {scenario}");
        }
    }
}

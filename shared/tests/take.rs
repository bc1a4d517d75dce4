//! Locomotion found in long takes (issue 22, line 6): a take generated
//! from the built-ins (stand, walk, run, stop, with root motion) yields
//! cycles at the generator's speeds and a standing stretch; the CMU
//! start-walk-stop take yields a walk cycle whose speed and duration
//! agree with what its root path and foot contacts say.

mod common;

use footfall::{
    analysis::{self, take, AnalysisOptions, ClipKind},
    demo::{self, DemoOptions},
    import::{self, bvh::BvhOptions},
    rig::detect::detect,
    Model,
};

#[test]
fn a_generated_take_yields_the_generators_cycles_and_a_standing_stretch() {
    for name in ["biped", "quadruped"] {
        let options = DemoOptions {
            root_motion: true,
            fps: 60.0,
            ..Default::default()
        };
        let d = demo::build(name, &options).unwrap();
        let truth = |clip: &str| d.gaits.iter().find(|g| g.clip == clip).unwrap().speed_mps;
        let (walk, run) = (truth("walk"), truth("run"));
        let parts = [("idle", 2.0), ("walk", 5.0), ("run", 5.0), ("idle", 2.0)];
        let clip = demo::take::take(&d.model, "take", &parts).unwrap();
        let mut model = Model {
            clips: vec![clip],
            ..d.model.clone()
        };
        let rig = detect(&model).unwrap();
        assert!(take::is_take(&model.clips[0]));
        let analyses =
            analysis::analyse_model(&mut model, &rig, &AnalysisOptions::default()).unwrap();
        for a in &analyses {
            println!(
                "{name}: {} {:?} {:.3} m/s {:?}",
                a.name, a.kind, a.native_speed_mps, a.reason
            );
        }
        let cycles: Vec<f32> = analyses
            .iter()
            .filter(|a| a.kind == ClipKind::Cycle)
            .map(|a| a.native_speed_mps)
            .collect();
        for (gait, speed) in [("walk", walk), ("run", run)] {
            let best = cycles
                .iter()
                .map(|v| (v - speed).abs() / speed)
                .fold(f32::INFINITY, f32::min);
            assert!(
                best < 0.05,
                "{name}: no cycle within 5 % of the {gait}'s {speed} m/s: {cycles:?}"
            );
        }
        for v in &cycles {
            let near = [walk, run].iter().any(|s| (v - s).abs() < 0.05 * s);
            assert!(
                near,
                "{name}: a cycle at {v} m/s is neither the walk nor the run"
            );
        }
        assert!(
            analyses
                .iter()
                .any(|a| a.kind == ClipKind::Grounded && a.derived.is_none()),
            "{name}: no standing stretch"
        );
        assert!(
            analyses.iter().skip(1).all(|a| a.name.starts_with("take ")),
            "cut clips are named after the take"
        );
    }
}

/// The CMU take: the loops found in it are cycles only where the feet and
/// the body's travel agree on the speed; any other loop is refused saying
/// both (no cycle whose speed the root path contradicts reaches the solver).
#[test]
fn the_cmu_takes_loops_are_gaits_only_where_the_body_agrees() {
    let bytes = common::read_data("cmu_131_02_start_walk_stop.bvh");
    let mut model = import::bvh::import(&bytes, &BvhOptions::default()).unwrap();
    let rig = detect(&model).unwrap();
    let take = model.clips[0].clone();
    assert!(take::is_take(&take));
    let segments = take::find(&model, &take, &rig);
    assert!(
        segments.iter().filter(|s| s.travels).count() >= 1,
        "{segments:?}"
    );
    let analyses = analysis::analyse_model(&mut model, &rig, &AnalysisOptions::default()).unwrap();
    for (seg, a) in segments.iter().zip(&analyses[1..]) {
        println!(
            "{} {:?} {:.3}/s, body {:.3}/s: {:?}",
            a.name, a.kind, a.native_speed_mps, seg.body_speed, a.reason
        );
        assert!(
            (seg.end_s - seg.start_s - a.duration_s).abs() < 0.1,
            "{}",
            a.name
        );
        if seg.travels && a.kind == ClipKind::Cycle {
            let gap = (a.native_speed_mps - seg.body_speed).abs() / seg.body_speed;
            assert!(gap <= take::SPEED_AGREEMENT, "{}: {gap}", a.name);
        }
        if let Some(why) = a
            .reason
            .as_deref()
            .filter(|r| r.contains("the body travels"))
        {
            assert!(why.contains(&format!("{:.3}", seg.body_speed)), "{why}");
        }
    }
}

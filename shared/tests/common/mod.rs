//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The real third-party assets live beside the checkout in `../shared/data`
/// (never copied into the repository). `FOOTFALL_DATA` overrides.
pub fn data_path(file: &str) -> PathBuf {
    let dir = std::env::var_os("FOOTFALL_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data"));
    let p = dir.join(file);
    assert!(
        p.exists(),
        "test asset {} is missing: the project expects ../shared/data beside the checkout (or set FOOTFALL_DATA)",
        p.display()
    );
    p
}

pub fn read_data(file: &str) -> Vec<u8> {
    std::fs::read(data_path(file)).expect("read test asset")
}

/// Drives every run of `scenario` on `loco` and checks that each step
/// joins up: a foot that leaves the ground swings from the footprint it
/// stood on, and one that comes down (not parked) lands on the footprint
/// it was heading for. Returns (takeoffs, landings).
pub fn steps_join_up(
    loco: &footfall::solver::Locomotion,
    scenario: footfall::eval::ScenarioName,
    label: &str,
) -> (usize, usize) {
    use footfall::{
        eval::{build, Driver, Scale, DT},
        solver::{tick, Character, LegPhase, LegView},
    };
    let scale = Scale::of(loco).unwrap();
    let (mut takeoffs, mut landings) = (0usize, 0usize);
    for r in &build(scenario, &scale).unwrap() {
        let mut ch = Character::new(loco).unwrap();
        let mut driver = Driver::new(&r.script, r.ground.as_ref(), r.up);
        let mut input = driver.input(DT);
        let mut last = None::<Vec<LegView>>;
        loop {
            tick(loco, &mut ch, &input, r.ground.as_ref());
            for (l, (before, now)) in last.iter().flatten().zip(&ch.legs).enumerate() {
                let air = |v: &LegView| v.phase == LegPhase::Flight;
                if !air(before) && air(now) {
                    takeoffs += 1;
                    assert_eq!(
                        now.previous, before.footprint,
                        "{label} {scenario}: leg {l} swings from elsewhere"
                    );
                }
                if air(before) && !air(now) && !now.parked {
                    landings += 1;
                    assert_eq!(
                        now.footprint.heel, before.next.heel,
                        "{label} {scenario}: leg {l} lands elsewhere"
                    );
                }
            }
            last = Some(ch.legs.clone());
            if driver.finished() {
                break;
            }
            input = driver.step(DT);
        }
    }
    (takeoffs, landings)
}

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

/// Splits a GLB into its JSON value and binary chunk.
pub fn split(glb: &[u8]) -> (serde_json::Value, Vec<u8>) {
    let jlen = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let json: serde_json::Value = serde_json::from_slice(&glb[20..20 + jlen]).unwrap();
    let rest = &glb[20 + jlen..];
    let blen = u32::from_le_bytes(rest[0..4].try_into().unwrap()) as usize;
    (json, rest[8..8 + blen].to_vec())
}

/// Packs JSON and binary chunk back into a GLB.
pub fn pack(json: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(json).unwrap();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while b.len() % 4 != 0 {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}

pub fn edited(file: &str, edit: impl FnOnce(&mut serde_json::Value, &mut Vec<u8>)) -> Vec<u8> {
    let (mut json, mut bin) = split(&read_data(file));
    edit(&mut json, &mut bin);
    pack(&json, &bin)
}

/// The angle between two rotations in degrees, accurate near zero (where
/// `2 acos |a·b|` loses everything to f32 rounding) and for quaternions a
/// little off unit length, as dequantised keys are.
pub fn rotation_gap_deg(a: glam::Quat, b: glam::Quat) -> f32 {
    let d = a.normalize().inverse() * b.normalize();
    (2.0 * d.xyz().length().atan2(d.w.abs())).to_degrees()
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

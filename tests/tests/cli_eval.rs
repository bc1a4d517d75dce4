//! `footfall eval` through the real binary: the JSON contract, baseline
//! rows, a real model, and errors.

use footfall_tests::{data_path, footfall, footfall_ok};
use serde_json::Value;

fn eval_json(args: &[&str]) -> Value {
    let mut a = vec!["eval", "--json"];
    a.extend_from_slice(args);
    serde_json::from_str(&footfall_ok(&a)).expect("valid JSON")
}

#[test]
fn json_rows_with_baseline() {
    let v = eval_json(&[
        "--model",
        "biped",
        "--scenario",
        "flat_native",
        "--scenario",
        "planet",
        "--baseline",
    ]);
    let rows = v["results"].as_array().expect("results");
    assert_eq!(rows.len(), 4, "{rows:?}");
    for r in rows {
        assert_eq!(r["character"], "biped");
        for k in [
            "skate_mm",
            "penetration_mm",
            "float_mm",
            "pop_deg",
            "reach_fail_pct",
            "solve_us",
        ] {
            let x = r[k].as_f64().unwrap_or_else(|| panic!("{k} in {r}"));
            assert!(x.is_finite() && x >= 0.0, "{k} = {x}");
        }
        assert!(["footfall", "none"].contains(&r["solver"].as_str().unwrap()));
        match r["scenario"].as_str().unwrap() {
            "flat_native" => assert!(r["fidelity_deg"].as_f64().is_some()),
            "planet" => assert!(r["fidelity_deg"].is_null()),
            other => panic!("unexpected scenario {other}"),
        }
    }
    // The solver's own rows beat the raw clips on skating, side by side.
    let skate = |scenario: &str, solver: &str| {
        rows.iter()
            .find(|r| r["scenario"] == scenario && r["solver"] == solver)
            .unwrap()["skate_mm"]
            .as_f64()
            .unwrap()
    };
    assert!(skate("planet", "footfall") * 5.0 < skate("planet", "none"));
    assert!(skate("flat_native", "footfall") <= 1.0);
}

#[test]
fn runs_on_a_real_model() {
    let fox = data_path("Fox.glb");
    let v = eval_json(&[
        "--model",
        fox.to_str().unwrap(),
        "--scenario",
        "flat_native",
    ]);
    let rows = v["results"].as_array().unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0]["character"], "Fox");
    assert!(rows[0]["leg_length"].as_f64().unwrap() > 0.0);
}

#[test]
fn unknown_scenario_is_a_clear_error() {
    let out = footfall(&["eval", "--scenario", "moonwalk"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("moonwalk") && err.contains("stairs_up"),
        "{err}"
    );
}

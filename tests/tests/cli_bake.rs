//! `footfall bake` through the real binary: every eval scenario bakes to a
//! file our importer reads back, bad names and numbers get clear errors,
//! and the Khronos glTF validator finds nothing wrong with a baked file of
//! each built-in character (and of real third-party models, compressed
//! ones among them).

use footfall::{eval::ScenarioName, import::gltf::import_slice, Attachment};
use footfall_tests::{data_path, footfall, scratch_dir, workspace_root};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Bakes and returns the file's path, asserting success.
fn bake(dir: &Path, file: &str, args: &[&str]) -> PathBuf {
    let out = dir.join(file);
    let mut a = vec!["bake"];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let run = footfall(&a);
    assert!(
        run.status.success(),
        "footfall {a:?} failed:\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(String::from_utf8_lossy(&run.stderr).contains("wrote"));
    out
}

/// Runs `footfall bake ARGS --out …` expecting failure; returns stderr and
/// checks nothing was written.
fn bake_fails(dir: &Path, args: &[&str]) -> String {
    let out = dir.join("refused.glb");
    let mut a = vec!["bake"];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let run = footfall(&a);
    let err = String::from_utf8_lossy(&run.stderr).into_owned();
    assert!(!run.status.success(), "footfall {a:?} should fail");
    assert!(!out.exists(), "footfall {a:?} wrote a file anyway");
    err
}

#[test]
fn every_scenario_bakes_and_reads_back() {
    let dir = scratch_dir("bake-scenarios");
    for s in ScenarioName::ALL {
        let name = s.as_str();
        let path = bake(
            &dir,
            &format!("{name}.glb"),
            &[
                "--model",
                "biped",
                "--scenario",
                name,
                "--seconds",
                "1.5",
                "--fps",
                "30",
            ],
        );
        let model = import_slice(&std::fs::read(&path).unwrap()).expect("imports");
        assert_eq!(model.clips.len(), 1, "{name}");
        let clip = &model.clips[0];
        assert_eq!(clip.name, name);
        assert_eq!(clip.duration(), 1.5, "{name}");
        assert!(
            clip.tracks().iter().all(|t| t.key_count() == 46),
            "{name}: 1.5 s at 30 fps"
        );
        let terrain = model
            .meshes
            .iter()
            .find(|m| m.name.as_deref() == Some("terrain"))
            .unwrap_or_else(|| panic!("{name}: no terrain mesh"));
        assert!(matches!(terrain.attachment, Attachment::Static(_)));
        assert!(terrain.indices.len() >= 6, "{name}");
        let terrain_material = terrain.material.expect("terrain has a material");
        assert_eq!(
            model.materials[terrain_material].name.as_deref(),
            Some("terrain")
        );
        assert!(
            model
                .meshes
                .iter()
                .filter(|m| m.material == Some(terrain_material))
                .count()
                == 1,
            "{name}: the terrain's material is its own"
        );
    }
}

#[test]
fn unknown_scenarios_and_models_are_named() {
    let dir = scratch_dir("bake-names");
    let err = bake_fails(&dir, &["--model", "biped", "--scenario", "moonwalk"]);
    assert!(err.contains("unknown scenario 'moonwalk'"), "{err}");
    for s in ScenarioName::ALL {
        assert!(err.contains(s.as_str()), "{s} is not listed: {err}");
    }
    let err = bake_fails(&dir, &["--model", "centipede", "--scenario", "planet"]);
    assert!(
        err.contains("centipede") && err.contains("biped, quadruped, hexapod"),
        "{err}"
    );
    let err = bake_fails(&dir, &["--model", "biped"]);
    assert!(err.contains("--scenario"), "{err}");
}

#[test]
fn bad_frame_rates_and_lengths_are_refused() {
    let dir = scratch_dir("bake-numbers");
    let fps = "the frame rate must be a whole number of frames per second from 1 to 240";
    let secs = "the length must be a finite number of seconds above 0";
    for (flag, value, message) in [
        ("--fps", "0", fps),
        ("--fps", "-30", fps),
        ("--fps", "NaN", fps),
        ("--fps", "inf", fps),
        ("--fps", "29.97", fps),
        ("--fps", "1000000", fps),
        ("--seconds", "0", secs),
        ("--seconds", "-2", secs),
        ("--seconds", "nan", secs),
        ("--seconds", "inf", secs),
        ("--seconds", "1e300", secs),
        ("--fps", "fast", "invalid value 'fast' for '--fps"),
        ("--seconds", "", "invalid value '' for '--seconds"),
    ] {
        let err = bake_fails(
            &dir,
            &["--model", "biped", "--scenario", "stairs_up", flag, value],
        );
        assert!(err.contains(message), "{flag} {value}: {err}");
        if message != fps && message != secs {
            continue;
        }
        // The message repeats what was given (as a number).
        let shown = value.parse::<f64>().unwrap().to_string();
        assert!(err.contains(&shown), "{flag} {value}: {err}");
    }
    // Longer than the scenario: refused with the scenario's length.
    let err = bake_fails(
        &dir,
        &[
            "--model",
            "biped",
            "--scenario",
            "stairs_up",
            "--seconds",
            "500",
        ],
    );
    assert!(
        err.contains("scenario stairs_up lasts") && err.contains("500"),
        "{err}"
    );
}

/// The validator under `tests/validator`, installed from its lock file if
/// it is not there yet (`./scripts/test` installs it first). `None` (after
/// a loud message) only when node or npm are missing on this machine.
fn validator() -> Option<PathBuf> {
    let dir = workspace_root().join("tests/validator");
    let found = |tool: &str| {
        Command::new(tool)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !found("node") || !found("npm") {
        eprintln!(
            "\n\n*** SKIPPED: the Khronos glTF validator needs node and npm, which this machine \
             lacks. Install Node.js (20 or later) and run ./scripts/test again. ***\n\n"
        );
        return None;
    }
    if !dir.join("node_modules/gltf-validator").exists() {
        let status = Command::new("npm")
            .args(["ci", "--no-audit", "--no-fund", "--prefix"])
            .arg(&dir)
            .status()
            .expect("run npm ci");
        assert!(status.success(), "npm ci in {} failed", dir.display());
    }
    Some(dir.join("validate.mjs"))
}

#[test]
fn baked_files_pass_the_khronos_validator() {
    let Some(script) = validator() else {
        return;
    };
    let dir = scratch_dir("bake-validate");
    let mut files = Vec::new();
    for c in ["biped", "quadruped", "hexapod"] {
        // Whole scenarios over each kind of ground: meshes (stairs), a
        // heightfield, a sphere, and two runs in one animation.
        for s in ["stairs_up", "rough", "planet", "flat_native"] {
            files.push(bake(
                &dir,
                &format!("{c}-{s}.glb"),
                &["--model", c, "--scenario", s],
            ));
        }
    }
    files.push(bake(
        &dir,
        "biped-crates-24fps.glb",
        &["--model", "biped", "--scenario", "crates", "--fps", "24"],
    ));
    let fox = data_path("Fox.glb");
    files.push(bake(
        &dir,
        "fox-slope.glb",
        &[
            "--model",
            fox.to_str().unwrap(),
            "--scenario",
            "slope_up_20",
            "--seconds",
            "4",
        ],
    ));
    // Compressed models in (meshopt, KTX2 texture): plain glTF out, the
    // texture written as PNG.
    for (model, name) in [
        (
            "quaternius_Mech_Leela.basisu_quantized.glb",
            "leela-ktx2.glb",
        ),
        ("quaternius_UAL1_Standard.meshopt.glb", "ual1-meshopt.glb"),
    ] {
        let path = data_path(model);
        let args = [
            "--model",
            path.to_str().unwrap(),
            "--scenario",
            "flat_native",
            "--seconds",
            "2",
        ];
        files.push(bake(&dir, name, &args));
    }
    let out = Command::new("node")
        .arg(&script)
        .args(&files)
        .output()
        .expect("run the validator");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let reports: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON report per line"))
        .collect();
    assert_eq!(
        reports.len(),
        files.len(),
        "validator output:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for r in &reports {
        eprintln!(
            "{}: {} errors, {} warnings, {} infos, {} hints (gltf-validator {})",
            r["file"], r["errors"], r["warnings"], r["infos"], r["hints"], r["validator"]
        );
        assert_eq!(r["errors"], 0, "{r:#}");
        // Ours are clean beyond errors too (Fox's own meshes are Fox's).
        if !r["file"].as_str().unwrap().contains("fox") {
            assert_eq!(r["warnings"], 0, "{r:#}");
        }
    }
    assert!(out.status.success());
}

//! `footfall eval [--model FILE.glb] [--rig RIG.json] [--scenario NAME]...
//! [--json] [--baseline]`: the scripted scenarios of `footfall::eval` on
//! each built-in character (or one model), as a table or JSON.

use crate::load;
use anyhow::Context;
use footfall::{
    demo,
    eval::{evaluate, Metrics, Mode, ScenarioName},
    params::Params,
    solver::Locomotion,
};
use serde::Serialize;
use std::{path::PathBuf, sync::Arc, time::Instant};

#[derive(clap::Args)]
pub struct Args {
    /// Evaluate this model (.glb/.gltf/.bvh or a built-in name) instead of
    /// every built-in character.
    #[arg(long, value_name = "FILE.glb")]
    pub model: Option<String>,
    /// Use this rig file instead of detecting the legs.
    #[arg(long, value_name = "RIG.json")]
    pub rig: Option<PathBuf>,
    /// Solver parameters (SPEC 4.8) as JSON; missing fields keep their defaults.
    #[arg(long, value_name = "PARAMS.json")]
    pub params: Option<PathBuf>,
    /// Run only these scenarios (repeatable); all by default.
    #[arg(long = "scenario", value_name = "NAME")]
    pub scenarios: Vec<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Add rows for the raw clips without the solver (`"solver": "none"`).
    #[arg(long)]
    pub baseline: bool,
    /// Metres per BVH unit; detected from the legs' size when not given.
    #[arg(long)]
    pub bvh_scale: Option<f32>,
}

#[derive(Serialize)]
struct Row {
    character: String,
    scenario: &'static str,
    solver: &'static str,
    skate_mm: f32,
    penetration_mm: f32,
    float_mm: f32,
    fidelity_deg: Option<f32>,
    pop_deg: f32,
    reach_fail_pct: f32,
    solve_us: f32,
    /// Mean leg length in model units: millimetres are scaled by 0.9 / this.
    leg_length: f32,
    planted_phases: usize,
    ticks: usize,
}

#[derive(Serialize)]
struct Output {
    /// Lengths are millimetres at a 0.9 m leg (scaled by 0.9 / leg_length).
    units: &'static str,
    results: Vec<Row>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let scenarios = if args.scenarios.is_empty() {
        ScenarioName::ALL.to_vec()
    } else {
        args.scenarios
            .iter()
            .map(|s| ScenarioName::parse(s))
            .collect::<Result<Vec<_>, _>>()?
    };
    let params = match &args.params {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            Params::from_json(&text).with_context(|| format!("parameters {}", path.display()))?
        }
        None => Params::default(),
    };
    let names: Vec<String> = match &args.model {
        Some(m) => vec![m.clone()],
        None => demo::NAMES.iter().map(|s| s.to_string()).collect(),
    };
    let clock = Instant::now();
    let mut now = || clock.elapsed().as_secs_f64();
    let mut rows = Vec::new();
    for name in &names {
        let model = load::model(name, args.bvh_scale)?;
        let rig = load::rig(&model, args.rig.as_deref())?;
        let character = load::display_name(name);
        let loco = Locomotion::analyse(Arc::new(model), rig, &params)
            .with_context(|| format!("setting up '{character}'"))?;
        for &s in &scenarios {
            let modes: &[Mode] = if args.baseline {
                &[Mode::Solver, Mode::Baseline]
            } else {
                &[Mode::Solver]
            };
            for &mode in modes {
                let m = evaluate(&loco, s, mode, &mut now)
                    .with_context(|| format!("{character}: scenario {s}"))?;
                rows.push(row(&character, s, mode, &m, loco.leg_length));
                if !args.json {
                    print_row(rows.last().expect("just pushed"));
                }
            }
        }
    }
    if args.json {
        let out = Output {
            units: "mm at a 0.9 m leg",
            results: rows,
        };
        println!("{}", serde_json::to_string_pretty(&out)?);
    }
    Ok(())
}

fn row(character: &str, s: ScenarioName, mode: Mode, m: &Metrics, leg: f32) -> Row {
    Row {
        character: character.to_owned(),
        scenario: s.as_str(),
        solver: mode.as_str(),
        skate_mm: m.skate_mm,
        penetration_mm: m.penetration_mm,
        float_mm: m.float_mm,
        fidelity_deg: m.fidelity_deg,
        pop_deg: m.pop_deg,
        reach_fail_pct: m.reach_fail_pct,
        solve_us: m.solve_us,
        leg_length: leg,
        planted_phases: m.planted_phases,
        ticks: m.ticks,
    }
}

fn print_row(r: &Row) {
    static HEADER: std::sync::Once = std::sync::Once::new();
    HEADER.call_once(|| {
        println!("lengths in mm at a 0.9 m leg");
        println!(
            "{:<18} {:<14} {:<8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>8}",
            "character",
            "scenario",
            "solver",
            "skate",
            "penetr.",
            "float",
            "fidel°",
            "pop°",
            "reach%",
            "µs"
        );
    });
    let fid = r
        .fidelity_deg
        .map_or_else(|| "-".to_owned(), |f| format!("{f:.3}"));
    println!(
        "{:<18} {:<14} {:<8} {:>8.3} {:>8.3} {:>8.3} {:>8} {:>8.2} {:>7.2} {:>8.1}",
        r.character,
        r.scenario,
        r.solver,
        r.skate_mm,
        r.penetration_mm,
        r.float_mm,
        fid,
        r.pop_deg,
        r.reach_fail_pct,
        r.solve_us
    );
}

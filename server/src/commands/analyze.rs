//! `footfall analyze FILE [--json] [--rig RIG.json] [--write-rig OUT.json]
//! [--svg DIR] [--clip NAME]... [--extract OUT.glb]`

use crate::load;
use anyhow::{bail, Context};
use footfall::{
    analysis::{self, plot, report::Report, AnalysisOptions},
    rig::RigFile,
};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// A .glb/.gltf or .bvh file, or a built-in character.
    pub model: String,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Use this rig file instead of detecting the legs.
    #[arg(long, value_name = "RIG.json")]
    pub rig: Option<PathBuf>,
    /// Write the rig used (detected or given) as a rig file.
    #[arg(long, value_name = "OUT.json")]
    pub write_rig: Option<PathBuf>,
    /// Write one SVG plot per clip into this directory.
    #[arg(long, value_name = "DIR")]
    pub svg: Option<PathBuf>,
    /// Analyse only these clips (repeatable).
    #[arg(long = "clip", value_name = "NAME")]
    pub clips: Vec<String>,
    /// Write the loops and standing stretches found in the file's takes
    /// (long clips that do not loop) as a model with those clips.
    #[arg(long, value_name = "OUT.glb")]
    pub extract: Option<PathBuf>,
    /// Metres per BVH unit; detected from the legs' size when not given.
    #[arg(long)]
    pub bvh_scale: Option<f32>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (model, bvh_units) = load::model_with_units(&args.model, args.bvh_scale)?;
    let rig = load::rig(&model, args.rig.as_deref())?;
    let units = load::units(&model, &rig, bvh_units)?;
    if let Some(out) = &args.write_rig {
        let file = RigFile::from_rig(&rig, &model.skeleton);
        std::fs::write(out, file.to_json_pretty())
            .with_context(|| format!("writing {}", out.display()))?;
    }
    let clips: Vec<&footfall::Clip> = if args.clips.is_empty() {
        model.clips.iter().collect()
    } else {
        let mut v = Vec::new();
        for name in &args.clips {
            match model.clip(name) {
                Some(c) => v.push(c),
                None => bail!(
                    "no clip named '{name}'; the clips are: {}",
                    model
                        .clips
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            }
        }
        v
    };
    let options = AnalysisOptions::default();
    let mut analyses = clips
        .iter()
        .map(|c| {
            analysis::analyse(&model, c, &rig, &options)
                .with_context(|| format!("analysing clip '{}'", c.name))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    // What every set-up adds: the loops cut out of takes, and the standing
    // pose a model without one gets.
    if args.clips.is_empty() {
        let cut =
            analysis::takes(&model, &rig, &analyses, &options).context("reading the takes")?;
        if let Some(out) = &args.extract {
            extract(&model, &cut, out)?;
        }
        analyses.extend(cut.into_iter().map(|(_, a)| a));
        let derived = analysis::standing::derive(&model, &rig, &analyses, &options)
            .context("deriving a standing pose")?;
        analyses.extend(derived.map(|(_, a)| a));
    } else if args.extract.is_some() {
        bail!("--extract reads every clip's takes: leave out --clip");
    }
    if let Some(dir) = &args.svg {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for a in &analyses {
            let path = dir.join(format!("{}.svg", file_stem(&a.name)));
            std::fs::write(&path, plot::svg(a, &rig))
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    let report = Report::new(&model, &rig, &analyses, &units)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_text(&report);
    }
    Ok(())
}

/// The report as tables: warnings (to stderr), units, legs, one per clip.
fn print_text(report: &Report) {
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    println!(
        "units: {} m per unit ({})",
        report.units.factor, report.units.reason
    );
    println!("legs:");
    for l in &report.legs {
        println!(
            "  {:<12} hip {:<20} ankle {:<20} toe {:<20} leg {:.3} m, foot {:.3} × {:.3} m{}",
            l.name,
            l.hip,
            l.ankle,
            l.toe,
            l.leg_length_m,
            l.foot_length_m,
            l.foot_width_m,
            if l.separate_foot {
                " (separate foot effector)"
            } else {
                ""
            }
        );
    }
    println!("ground height {:.4} m\n", report.ground_height_m);
    for c in &report.clips {
        println!("{}", c.to_text());
    }
}

/// The clips cut out of takes that loop or stand, as a model of their own.
fn extract(
    model: &footfall::Model,
    cut: &[(footfall::Clip, analysis::ClipAnalysis)],
    out: &std::path::Path,
) -> anyhow::Result<()> {
    use footfall::analysis::ClipKind;
    let clips: Vec<footfall::Clip> = cut
        .iter()
        .filter(|(_, a)| a.kind != ClipKind::Other)
        .map(|(c, _)| c.clone())
        .collect();
    if clips.is_empty() {
        bail!("no loop or standing stretch found in the file's takes: nothing to extract");
    }
    let extracted = footfall::Model {
        clips,
        ..model.clone()
    };
    let glb = footfall::export::to_glb(&extracted).context("writing the extracted clips")?;
    std::fs::write(out, glb).with_context(|| format!("writing {}", out.display()))?;
    eprintln!("wrote {} ({} clips)", out.display(), extracted.clips.len());
    Ok(())
}

/// A clip name as a file name: letters, digits, `-` and `_` kept.
fn file_stem(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "clip".into()
    } else {
        s
    }
}

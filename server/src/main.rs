//! `footfall`: the command line and the server.

mod commands;
mod load;
mod serve;
mod sim;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "footfall",
    version,
    about = "Semi-procedural locomotion: analyse walk/run cycles, ground them on any terrain"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a model's joint tree, skins, clips and meshes.
    Inspect {
        /// A .glb/.gltf or .bvh file, or a built-in character (biped, quadruped, hexapod).
        model: String,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Metres per BVH unit (0.01 for centimetres).
        /// Detected from the legs' size when not given.
        #[arg(long)]
        bvh_scale: Option<f32>,
    },
    /// Analyse every walk/run cycle of a model: legs, key times, native speed (SPEC §2).
    Analyze(commands::analyze::Args),
    /// Run the scripted scenarios and measure skating, penetration, fidelity and cost.
    Eval(commands::eval::Args),
    /// Run one eval scenario and write it as a GLB: character, solved animation, terrain.
    Bake(commands::bake::Args),
    /// Serve the demo world, the viewer and the HTTP/WebSocket API.
    Serve(serve::Args),
    /// Write a built-in demo character with its clips and meshes as GLB.
    ExportDemo {
        /// biped, quadruped or hexapod.
        name: String,
        /// Output .glb path.
        out: PathBuf,
        /// Key rate of the generated clips.
        #[arg(long, default_value_t = 30.0)]
        fps: f32,
    },
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    if let Err(e) = serve::config::apply(&args) {
        eprintln!("error: {e:#}");
        return ExitCode::FAILURE;
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect {
            model,
            json,
            bvh_scale,
        } => commands::inspect::run(&model, json, bvh_scale),
        Command::Analyze(args) => commands::analyze::run(args),
        Command::Eval(args) => commands::eval::run(args),
        Command::Bake(args) => commands::bake::run(args),
        Command::Serve(args) => serve::run(args),
        Command::ExportDemo { name, out, fps } => commands::export_demo::run(&name, &out, fps),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

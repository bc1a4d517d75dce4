//! `footfall eval`: scripted scenarios that drive a character over
//! terrain and measure how well its feet stay grounded (skating,
//! penetration, floating), how faithful the pose stays to the clips, and
//! what a tick costs. The same run with the solver switched off (the raw
//! clips played at the same speeds, the root on the terrain) is the
//! baseline.
//!
//! Pure and deterministic like the rest of the crate: the caller passes a
//! clock (`now`) when it wants `solve_us`, since the library has none.

mod driver;
mod metrics;
mod scenario;

pub use driver::{Command, Driver, Script, UpField};
pub use metrics::{Bars, Meter, Metrics, Where};
pub use scenario::{build, Run, Scale, ScenarioName};

use crate::{
    solver::{animate, tick, Character, Locomotion},
    Error,
};

/// The solver's fixed tick in the scenarios, seconds (a 60 Hz game).
pub const DT: f32 = 1.0 / 60.0;

/// What runs between the game and the pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The full solver ([`tick`]).
    Solver,
    /// The raw clips at the same speeds, model placed at the root
    /// ([`animate`]): the baseline.
    Baseline,
}

impl Mode {
    /// The `"solver"` field of a JSON row.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Solver => "footfall",
            Mode::Baseline => "none",
        }
    }
}

/// Runs scenario `name` for the character `loco` and measures it. `now`
/// returns seconds on any monotonic clock (return 0 to skip timing).
pub fn evaluate(
    loco: &Locomotion,
    name: ScenarioName,
    mode: Mode,
    now: &mut dyn FnMut() -> f64,
) -> Result<Metrics, Error> {
    let scale = Scale::of(loco)?;
    let runs = build(name, &scale)?;
    let mut meter = Meter::new(loco, name == ScenarioName::FlatNative);
    for run in &runs {
        let mut ch = Character::new(loco)?;
        let mut driver = Driver::new(&run.script, run.ground.as_ref(), run.up);
        meter.restart();
        let mut input = driver.input(DT);
        loop {
            let t0 = now();
            match mode {
                Mode::Solver => tick(loco, &mut ch, &input, run.ground.as_ref()),
                Mode::Baseline => animate(loco, &mut ch, &input),
            }
            let spent = now() - t0;
            meter.record(
                loco,
                &ch,
                input.orientation,
                run.ground.as_ref(),
                run.up,
                spent,
            );
            if driver.finished() {
                break;
            }
            input = driver.step(DT);
        }
    }
    Ok(meter.finish())
}

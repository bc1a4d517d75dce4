//! Running a scenario as `footfall eval` runs it (the same runs, the same
//! driver, a fresh character per run) and keeping the solved pose of
//! every frame.

use super::Options;
use crate::{
    eval::{build, Driver, Run, Scale},
    solver::{tick, Character, Locomotion},
    terrain::Aabb,
    Error, Transform,
};
use glam::{Quat, Vec3};

/// How far around the root's path the terrain is drawn, in leg lengths:
/// a foot lands at most about a leg from the root, and a little ground
/// beyond it shows where the character is.
pub const REGION_MARGIN: f32 = 3.0;

/// One sampled instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Seconds from the start of the animation.
    pub time: f32,
    /// Which of the scenario's runs it belongs to (eval starts a fresh
    /// character for each; only `flat_native` has more than one).
    pub run: usize,
    /// Where the solver placed the model: character space → world.
    pub root_position: Vec3,
    pub root_orientation: Quat,
    /// The solved local transform of every joint.
    pub pose: Vec<Transform>,
}

/// A scenario's frames and the runs they came from.
pub struct Recording {
    pub frames: Vec<Frame>,
    /// The scenario's runs (ground, up, script) as eval builds them.
    pub runs: Vec<Run>,
    /// Around every root position, grown by [`REGION_MARGIN`] leg lengths:
    /// the part of the ground worth drawing.
    pub region: Aabb,
    /// How long the scenario's scripts last, seconds (about what
    /// `Options::seconds` may ask for at most).
    pub scenario_seconds: f32,
}

/// Frames of `seconds` at `fps`: one at 0 and one per frame interval up
/// to the last whole one.
fn frames_in(seconds: f32, fps: u32) -> usize {
    (seconds as f64 * fps as f64 + 1e-6).floor().max(0.0) as usize + 1
}

/// Runs `options.scenario` for the character `loco`, ticking the solver at
/// [`Options::tick`] and keeping every frame's pose.
///
/// Each run ends as eval ends it: at the first frame at or after the end
/// of its script (at 60 fps these are eval's ticks, one for one). Runs
/// follow each other in time, one frame interval apart.
pub fn record(loco: &Locomotion, options: &Options) -> Result<Recording, Error> {
    let scale = Scale::of(loco)?;
    let runs = build(options.scenario, &scale)?;
    let fps = options.fps;
    let scenario_seconds: f32 = runs.iter().map(|r| r.script.duration()).sum();
    let limit = options.seconds.map_or(usize::MAX, |s| frames_in(s, fps));
    let (dt, per_frame) = options.tick();
    let mut frames: Vec<Frame> = Vec::new();
    'runs: for (r, run) in runs.iter().enumerate() {
        let mut ch = Character::new(loco)?;
        let mut driver = Driver::new(&run.script, run.ground.as_ref(), run.up);
        let mut input = driver.input(dt);
        for k in 0.. {
            tick(loco, &mut ch, &input, run.ground.as_ref());
            if k % per_frame == 0 {
                if frames.len() == limit {
                    break 'runs;
                }
                frames.push(Frame {
                    time: (frames.len() as f64 / fps as f64) as f32,
                    run: r,
                    root_position: ch.root_position,
                    root_orientation: ch.root_orientation,
                    pose: ch.pose.locals().to_vec(),
                });
                if driver.finished() {
                    break;
                }
            }
            input = driver.step(dt);
        }
    }
    if let Some(s) = options.seconds {
        if frames.len() < limit {
            return Err(Error::invalid(format!(
                "scenario {} lasts {scenario_seconds:.3} s; the length must be at most that, got {s}",
                options.scenario
            )));
        }
    }
    let margin = Vec3::splat(REGION_MARGIN * loco.leg_length);
    let path = frames.iter().fold(Aabb::EMPTY, |mut b, f| {
        b.grow(f.root_position);
        b
    });
    Ok(Recording {
        frames,
        runs,
        region: Aabb::new(path.min - margin, path.max + margin),
        scenario_seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_include_both_ends() {
        assert_eq!(frames_in(1.0, 60), 61);
        assert_eq!(frames_in(0.01, 60), 1);
        assert_eq!(frames_in(2.5, 24), 61);
        assert_eq!(frames_in(0.1, 30), 4);
    }
}

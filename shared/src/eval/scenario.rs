//! The scripted scenarios of `footfall eval`: a ground, which way is up on
//! it, and what the game asks the character to do, all at the model's
//! scale (lengths in leg lengths, speeds from the cycles' native speeds).

use super::driver::{Command, Script, UpField};
use crate::{
    analysis::ClipKind,
    solver::Locomotion,
    terrain::{shapes, Aabb, Ground, Heightfield, Plane},
    Error,
};
use glam::{Quat, Vec3};
use std::f32::consts::TAU;

/// Every scenario, in the order `footfall eval` runs them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ScenarioName {
    /// Straight on flat ground, each cycle at its native speed.
    FlatNative,
    /// Straight on flat ground, 0.25× the slowest to 2× the fastest
    /// native speed.
    SpeedSweep,
    /// Walking backwards (the cycles played in reverse).
    Backward,
    /// Walking sideways, left then right.
    Strafe,
    /// A full circle of radius 2 leg lengths.
    Circle,
    /// Walk, stop, stand, walk, stop.
    StopAndGo,
    SlopeUp20,
    SlopeDown20,
    SlopeUp35,
    /// Stairs of rise 0.2 and tread 0.35 leg lengths.
    StairsUp,
    StairsDown,
    /// A random heightfield of amplitude 0.2 leg lengths.
    Rough,
    /// Boxes up to 0.4 leg lengths high to step onto and off.
    Crates,
    /// Round a sphere of radius 20 leg lengths.
    Planet,
}

impl ScenarioName {
    pub const ALL: [ScenarioName; 14] = [
        Self::FlatNative,
        Self::SpeedSweep,
        Self::Backward,
        Self::Strafe,
        Self::Circle,
        Self::StopAndGo,
        Self::SlopeUp20,
        Self::SlopeDown20,
        Self::SlopeUp35,
        Self::StairsUp,
        Self::StairsDown,
        Self::Rough,
        Self::Crates,
        Self::Planet,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Self::FlatNative => "flat_native",
            Self::SpeedSweep => "speed_sweep",
            Self::Backward => "backward",
            Self::Strafe => "strafe",
            Self::Circle => "circle",
            Self::StopAndGo => "stop_and_go",
            Self::SlopeUp20 => "slope_up_20",
            Self::SlopeDown20 => "slope_down_20",
            Self::SlopeUp35 => "slope_up_35",
            Self::StairsUp => "stairs_up",
            Self::StairsDown => "stairs_down",
            Self::Rough => "rough",
            Self::Crates => "crates",
            Self::Planet => "planet",
        }
    }

    /// Parses a scenario name as `as_str` prints it.
    pub fn parse(name: &str) -> Result<Self, Error> {
        Self::ALL
            .into_iter()
            .find(|s| s.as_str() == name)
            .ok_or_else(|| {
                Error::invalid(format!(
                    "unknown scenario '{name}'; the scenarios are: {}",
                    Self::ALL.map(|s| s.as_str()).join(", ")
                ))
            })
    }
}

impl std::fmt::Display for ScenarioName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The sizes a scenario is built at, from the character.
#[derive(Clone, Debug, PartialEq)]
pub struct Scale {
    /// Mean leg length (model units).
    pub leg: f32,
    /// Native velocities (character space) of the forward cycles, slowest
    /// first, with their clip durations.
    pub cycles: Vec<(Vec3, f32)>,
}

impl Scale {
    /// Fails when the character has no forward cycle to walk with.
    pub fn of(loco: &Locomotion) -> Result<Self, Error> {
        let mut cycles: Vec<(Vec3, f32)> = loco
            .motions
            .motions()
            .iter()
            .filter(|m| m.kind == ClipKind::Cycle && !m.reversed && m.speed_mps > 0.0)
            .map(|m| (m.velocity, m.duration_s))
            .collect();
        cycles.sort_by(|a, b| a.0.length().total_cmp(&b.0.length()));
        if cycles.is_empty() || loco.leg_length.is_nan() || loco.leg_length <= 0.0 {
            return Err(Error::invalid(
                "the character has no walk or run cycle to evaluate",
            ));
        }
        Ok(Self {
            leg: loco.leg_length,
            cycles,
        })
    }

    /// The slowest cycle's speed: every scenario but the speed tests walks
    /// at it.
    pub fn walk_speed(&self) -> f32 {
        self.cycles[0].0.length()
    }
}

/// One scripted run: a fresh character on `ground`, driven by `script`.
pub struct Run {
    pub ground: Box<dyn Ground>,
    pub up: UpField,
    pub script: Script,
}

/// Shortest and longest run, seconds.
const MIN_RUN: f32 = 4.0;
const MAX_RUN: f32 = 40.0;

fn time_for(distance: f32, speed: f32) -> f32 {
    (distance / speed.max(1e-6)).clamp(MIN_RUN, MAX_RUN)
}

fn straight(speed: f32, seconds: f32) -> Vec<Command> {
    vec![Command::hold(Vec3::Z * speed, 0.0, seconds)]
}

/// The runs of scenario `name` at `scale` (several for `flat_native`,
/// one per cycle; one otherwise).
pub fn build(name: ScenarioName, scale: &Scale) -> Result<Vec<Run>, Error> {
    let l = scale.leg;
    let v = scale.walk_speed();
    let flat = || -> Result<Box<dyn Ground>, Error> { Ok(Box::new(Plane::horizontal(0.0)?)) };
    let start = Script::new(Vec3::ZERO, Quat::IDENTITY, l);
    let one = |ground: Box<dyn Ground>, script: Script| {
        Ok(vec![Run {
            ground,
            up: UpField::Fixed(Vec3::Y),
            script,
        }])
    };
    match name {
        ScenarioName::FlatNative => scale
            .cycles
            .iter()
            .map(|&(velocity, duration)| {
                Ok(Run {
                    ground: flat()?,
                    up: UpField::Fixed(Vec3::Y),
                    script: start
                        .clone()
                        .with(vec![Command::hold(
                            velocity,
                            0.0,
                            (6.0 * duration).max(MIN_RUN),
                        )])
                        .flying(),
                })
            })
            .collect(),
        ScenarioName::SpeedSweep => {
            let slow = 0.25 * scale.walk_speed();
            let fast = 2.0 * scale.cycles.last().map_or(v, |c| c.0.length());
            one(
                flat()?,
                start.with(vec![
                    Command::hold(Vec3::Z * slow, 0.0, 2.0),
                    Command::ramp(Vec3::Z * fast, 0.0, 12.0),
                    Command::hold(Vec3::Z * fast, 0.0, 2.0),
                ]),
            )
        }
        ScenarioName::Backward => one(flat()?, start.with(straight(-v, 8.0))),
        ScenarioName::Strafe => one(
            flat()?,
            start.with(vec![
                Command::hold(Vec3::X * v, 0.0, 5.0),
                Command::hold(Vec3::NEG_X * v, 0.0, 5.0),
            ]),
        ),
        ScenarioName::Circle => {
            let radius = 2.0 * l;
            let lap = TAU * radius / v;
            one(
                flat()?,
                start.with(vec![Command::hold(Vec3::Z * v, v / radius, lap + 1.0)]),
            )
        }
        ScenarioName::StopAndGo => one(
            flat()?,
            start.with(vec![
                Command::hold(Vec3::ZERO, 0.0, 1.0),
                Command::hold(Vec3::Z * v, 0.0, 3.0),
                Command::hold(Vec3::ZERO, 0.0, 2.5),
                Command::hold(Vec3::Z * v, 0.0, 3.0),
                Command::hold(Vec3::ZERO, 0.0, 2.5),
            ]),
        ),
        ScenarioName::SlopeUp20 | ScenarioName::SlopeDown20 | ScenarioName::SlopeUp35 => {
            let angle = match name {
                ScenarioName::SlopeUp20 => 20.0,
                ScenarioName::SlopeDown20 => -20.0,
                _ => 35.0,
            };
            // Run-in of 3 leg lengths (z < 0), the incline over 12, then
            // the flat top (the slope builder makes the top as long as
            // the incline).
            let incline = 12.0 * l;
            let ground = shapes::slope(angle, 8.0 * l, incline)?;
            let from = Vec3::new(0.0, 0.0, -3.0 * l);
            let distance = incline / angle.to_radians().cos() + 5.0 * l;
            one(
                Box::new(ground),
                Script::new(from, Quat::IDENTITY, l).with(straight(v, time_for(distance, v))),
            )
        }
        ScenarioName::StairsUp | ScenarioName::StairsDown => {
            let (rise, tread, steps) = (0.2 * l, 0.35 * l, 10usize);
            let top = steps as f32 * tread;
            let distance = top + 7.0 * l;
            let seconds = time_for(distance, v);
            // The landing at the top runs on past where the walk up ends
            // (a fast walker covers more than `distance` in the shortest
            // run), so the walk never steps off its far end, 2 leg lengths
            // down: these are stairs, not a cliff.
            let landing = (6.0 * l).max(v * seconds - 3.0 * l - top + 4.0 * l);
            let half = 3.0 * l;
            let mut blocks: Vec<Aabb> = (1..=steps)
                .map(|k| {
                    let z0 = (k - 1) as f32 * tread;
                    Aabb::new(
                        Vec3::new(-half, 0.0, z0),
                        Vec3::new(half, k as f32 * rise, z0 + tread),
                    )
                })
                .collect();
            blocks.push(Aabb::new(
                Vec3::new(-half, 0.0, top),
                Vec3::new(half, steps as f32 * rise, top + landing),
            ));
            let ground = shapes::boxes(top + landing + 8.0 * l, &blocks)?;
            let script = if name == ScenarioName::StairsUp {
                Script::new(Vec3::new(0.0, 0.0, -3.0 * l), Quat::IDENTITY, l)
            } else {
                Script::new(
                    Vec3::new(0.0, steps as f32 * rise, top + 4.0 * l),
                    Quat::from_rotation_y(std::f32::consts::PI),
                    l,
                )
            };
            one(Box::new(ground), script.with(straight(v, seconds)))
        }
        ScenarioName::Rough => {
            let cell = 0.25 * l;
            let ground = Heightfield::rough(7, 160, cell, 0.2 * l)?;
            // Start near one edge and cross the field with a gentle turn.
            let from = Vec3::new(-4.0 * l, 0.0, -12.0 * l);
            let distance = 24.0 * l;
            one(
                Box::new(ground),
                Script::new(from, Quat::IDENTITY, l).with(vec![Command::hold(
                    Vec3::Z * v,
                    v / (40.0 * l),
                    time_for(distance, v),
                )]),
            )
        }
        ScenarioName::Crates => {
            // A row of crates across the path, each long enough to step
            // onto, walk on and step off: heights 0.1–0.4 leg lengths,
            // lengths 1.5–3, gaps of 1–2.
            let half = 2.0 * l;
            let layout = [
                (0.25, 2.0, 1.5),
                (0.40, 3.0, 2.0),
                (0.10, 1.5, 1.0),
                (0.30, 2.5, 1.5),
                (0.40, 1.5, 0.0),
                (0.20, 2.0, 2.0),
            ];
            let mut z = 2.0 * l;
            let mut crates = Vec::new();
            for (h, len, gap) in layout {
                crates.push(Aabb::new(
                    Vec3::new(-half, 0.0, z),
                    Vec3::new(half, h * l, z + len * l),
                ));
                z += (len + gap) * l;
            }
            let ground = shapes::boxes(z + 8.0 * l, &crates)?;
            let distance = z + 3.0 * l;
            one(
                Box::new(ground),
                Script::new(Vec3::ZERO, Quat::IDENTITY, l).with(straight(v, time_for(distance, v))),
            )
        }
        ScenarioName::Planet => {
            let radius = 20.0 * l;
            let centre = Vec3::new(0.0, -radius, 0.0);
            let ground = shapes::sphere(centre, radius)?;
            let distance = 30.0 * l;
            Ok(vec![Run {
                ground: Box::new(ground),
                up: UpField::Radial(centre),
                script: start.with(vec![Command::hold(
                    Vec3::Z * v,
                    v / (12.0 * l),
                    time_for(distance, v),
                )]),
            }])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fast_walker_goes_up_the_stairs_and_stays_on_the_landing() {
        // RobotExpressive walks 4.3 leg lengths a second: the shortest run
        // (4 s) takes it 17 leg lengths, further than the stairs and a
        // 6-leg landing reach; it must end on the landing, not 2 leg
        // lengths down off its far end. Going down, it ends on the floor.
        use crate::eval::{Driver, DT};
        let l = 1.0;
        for speed in [1.0, 4.3] {
            let scale = Scale {
                leg: l,
                cycles: vec![(Vec3::Z * speed, 1.0)],
            };
            for (name, end_height) in [
                (ScenarioName::StairsUp, 10.0 * 0.2 * l),
                (ScenarioName::StairsDown, 0.0),
            ] {
                let runs = build(name, &scale).unwrap();
                let run = &runs[0];
                let mut d = Driver::new(&run.script, run.ground.as_ref(), run.up);
                let mut input = d.input(DT);
                let mut lowest_after_top = f32::INFINITY;
                let mut reached_top = false;
                while !d.finished() {
                    input = d.step(DT);
                    reached_top |= input.position.y > 10.0 * 0.2 * l - 1e-3;
                    if reached_top && name == ScenarioName::StairsUp {
                        lowest_after_top = lowest_after_top.min(input.position.y);
                    }
                }
                assert!(
                    (input.position.y - end_height).abs() < 0.05 * l,
                    "{name:?} at {speed}: ends at height {}",
                    input.position.y
                );
                if name == ScenarioName::StairsUp {
                    assert!(reached_top, "{speed}: never reached the landing");
                    assert!(
                        lowest_after_top > end_height - 0.05 * l,
                        "{speed}: fell to {lowest_after_top} after the top"
                    );
                }
            }
        }
    }

    #[test]
    fn names_round_trip() {
        for s in ScenarioName::ALL {
            assert_eq!(ScenarioName::parse(s.as_str()).unwrap(), s);
        }
        let e = ScenarioName::parse("moonwalk").unwrap_err().to_string();
        assert!(e.contains("moonwalk") && e.contains("stairs_up"), "{e}");
    }
}

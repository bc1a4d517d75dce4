//! What a bake is asked for, checked before anything runs: a scenario by
//! name, a frame rate and an optional length.

use crate::{eval::ScenarioName, Error};

/// The frame rate a bake samples at unless told otherwise (the eval's
/// own tick rate, so each frame is one eval tick).
pub const DEFAULT_FPS: u32 = 60;

/// The highest frame rate: above it a file only grows (40 s of a
/// 100-joint character at 240 fps is already some 30 MB of keys, and the
/// solver ticks at the frame rate) with nothing more a display could show.
pub const MAX_FPS: u32 = 240;

/// A bake request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    pub scenario: ScenarioName,
    /// Frames per second of the animation.
    pub fps: u32,
    /// Bake only the first this many seconds (the whole scenario when
    /// `None`); at most the scenario's length, checked when it runs.
    pub seconds: Option<f32>,
}

impl Options {
    /// Checks and converts what a user typed: the scenario name (an
    /// unknown one lists the valid ones), a frame rate that must be a whole
    /// number from 1 to [`MAX_FPS`], and seconds that must be a finite
    /// number above zero. NaN, infinities, zero and negatives are refused
    /// with the value in the message.
    pub fn new(scenario: &str, fps: f64, seconds: Option<f64>) -> Result<Self, Error> {
        let scenario = ScenarioName::parse(scenario)?;
        if !(fps.is_finite() && fps.fract() == 0.0 && (1.0..=MAX_FPS as f64).contains(&fps)) {
            return Err(Error::invalid(format!(
                "the frame rate must be a whole number of frames per second from 1 to {MAX_FPS}, \
                 got {fps}"
            )));
        }
        let seconds = match seconds {
            None => None,
            Some(s) if s.is_finite() && s > 0.0 && s <= f32::MAX as f64 => Some(s as f32),
            Some(s) => {
                return Err(Error::invalid(format!(
                    "the length must be a finite number of seconds above 0, got {s}"
                )))
            }
        };
        Ok(Self {
            scenario,
            fps: fps as u32,
            seconds,
        })
    }

    /// The solver's tick: `ticks_per_frame` ticks of `dt` seconds per
    /// frame, the fewest that keep the solver at 60 Hz or faster (the rate
    /// its parameters are tuned for and eval runs at). At 60 fps (or 30,
    /// 20, …) that is eval's own tick exactly, so the baked motion is the
    /// one `footfall eval` measures; every frame is a solved pose, never an
    /// interpolation between two.
    pub fn tick(&self) -> (f32, usize) {
        let per_frame = 60u32.div_ceil(self.fps).max(1);
        (1.0 / (self.fps * per_frame) as f32, per_frame as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_checked_with_clear_messages() {
        let o = Options::new("stairs_up", 24.0, Some(3.0)).unwrap();
        assert_eq!(
            (o.scenario, o.fps, o.seconds),
            (ScenarioName::StairsUp, 24, Some(3.0))
        );
        assert_eq!(o.tick(), (1.0 / 72.0, 3));
        let o = Options::new("planet", 60.0, None).unwrap();
        assert_eq!(o.tick(), (crate::eval::DT, 1));
        assert_eq!(
            Options::new("planet", 30.0, None).unwrap().tick(),
            (crate::eval::DT, 2)
        );
        assert_eq!(
            Options::new("planet", 240.0, None).unwrap().tick(),
            (1.0 / 240.0, 1)
        );
        for fps in [0.0, -1.0, 2.5, f64::NAN, f64::INFINITY, 241.0, 1e12] {
            let e = Options::new("planet", fps, None).unwrap_err().to_string();
            assert!(
                e.contains("frame rate") && e.contains(&fps.to_string()),
                "{e}"
            );
        }
        for s in [0.0, -2.0, f64::NAN, f64::NEG_INFINITY, f64::INFINITY, 1e300] {
            let e = Options::new("planet", 60.0, Some(s))
                .unwrap_err()
                .to_string();
            assert!(e.contains("seconds") && e.contains(&s.to_string()), "{e}");
        }
        let e = Options::new("moonwalk", 60.0, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("moonwalk") && e.contains("flat_native") && e.contains("planet"));
    }
}

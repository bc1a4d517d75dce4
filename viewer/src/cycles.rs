//! The cycle-graph debug view: each leg's cycle time and whether it is
//! planted, sampled every frame into a ring covering the last seconds,
//! drawn by the page as one scrolling strip per leg.

use footfall::{solver::LegPhase, wire::LegState};

/// Seconds of history kept and drawn.
pub const SECONDS: f64 = 4.0;

/// Samples kept per leg (enough for 60 frames a second over
/// [`SECONDS`], and then some).
pub const CAPACITY: usize = 320;

/// One leg at one moment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Seconds (the page's clock).
    pub time: f64,
    pub cycle: f32,
    /// On the ground (planted), or lifting, in flight, landing.
    pub planted: bool,
}

/// The history of one character's legs.
#[derive(Clone, Debug, Default)]
pub struct History {
    /// Whose (a change of character starts over).
    pub character: Option<u32>,
    /// Per leg, a ring of samples.
    legs: Vec<Vec<Sample>>,
    /// Where the next sample goes, and how many are held.
    next: usize,
    len: usize,
}

impl History {
    /// Records `legs` of `character` at `time`; a different character, a
    /// different number of legs or a clock that went back starts over.
    pub fn push(&mut self, character: u32, time: f64, legs: &[LegState]) {
        let restart = self.character != Some(character)
            || self.legs.len() != legs.len()
            || self.newest().is_some_and(|t| time < t);
        if restart {
            self.character = Some(character);
            self.legs = vec![Vec::with_capacity(CAPACITY); legs.len()];
            self.next = 0;
            self.len = 0;
        }
        for (ring, l) in self.legs.iter_mut().zip(legs) {
            let s = Sample {
                time,
                cycle: l.cycle,
                planted: l.phase == LegPhase::Planted,
            };
            if ring.len() < CAPACITY {
                ring.push(s);
            } else {
                ring[self.next] = s;
            }
        }
        self.next = (self.next + 1) % CAPACITY;
        self.len = (self.len + 1).min(CAPACITY);
    }

    pub fn clear(&mut self) {
        *self = Self::default();
    }

    pub fn legs(&self) -> usize {
        self.legs.len()
    }

    /// Samples held per leg.
    pub fn len(&self) -> usize {
        if self.legs.is_empty() {
            0
        } else {
            self.len
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn newest(&self) -> Option<f64> {
        let ring = self.legs.first()?;
        let i = (self.next + CAPACITY - 1) % CAPACITY;
        ring.get(i.min(ring.len().checked_sub(1)?)).map(|s| s.time)
    }

    /// Leg `leg`'s samples of the last [`SECONDS`], oldest first.
    pub fn samples(&self, leg: usize) -> impl Iterator<Item = Sample> + '_ {
        let ring = self.legs.get(leg).map_or(&[][..], |r| &r[..]);
        let start = if ring.len() < CAPACITY { 0 } else { self.next };
        let newest = self.newest().unwrap_or(0.0);
        (0..ring.len())
            .map(move |k| ring[(start + k) % ring.len().max(1)])
            .filter(move |s| newest - s.time <= SECONDS)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg(cycle: f32, phase: LegPhase) -> LegState {
        LegState {
            cycle,
            phase,
            ..LegState::REST
        }
    }

    #[test]
    fn the_ring_keeps_the_last_seconds_oldest_first() {
        let mut h = History::default();
        assert!(h.is_empty());
        for i in 0..1000u32 {
            let t = i as f64 / 60.0;
            let c = (i % 60) as f32 / 60.0;
            h.push(
                7,
                t,
                &[
                    leg(c, LegPhase::Planted),
                    leg((c + 0.5) % 1.0, LegPhase::Flight),
                ],
            );
        }
        assert_eq!(h.legs(), 2);
        assert_eq!(h.len(), CAPACITY);
        let s: Vec<_> = h.samples(0).collect();
        // 4 s at 60 a second, inclusive of both ends.
        assert_eq!(s.len(), 241);
        assert!(s.windows(2).all(|w| w[0].time < w[1].time), "oldest first");
        assert_eq!(s.last().unwrap().time, 999.0 / 60.0);
        assert!(s.iter().all(|s| s.planted));
        assert!(h.samples(1).all(|s| !s.planted));
        assert_eq!(
            h.samples(1).last().unwrap().cycle,
            (39.0 / 60.0 + 0.5) % 1.0
        );
        assert_eq!(h.samples(5).count(), 0);
        // Another character starts over.
        h.push(8, 20.0, &[leg(0.1, LegPhase::Planted)]);
        assert_eq!((h.legs(), h.len(), h.character), (1, 1, Some(8)));
        // So does a clock that went back.
        h.push(8, 1.0, &[leg(0.2, LegPhase::Planted)]);
        assert_eq!(h.len(), 1);
        assert_eq!(h.samples(0).next().unwrap().cycle, 0.2);
    }
}

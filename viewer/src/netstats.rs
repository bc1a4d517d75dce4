//! The network panel's figures: frames and bytes per second over the last
//! second, the round trip, and how far behind the newest frame the
//! characters are drawn.

use std::collections::VecDeque;

/// The window the rates are averaged over, ms.
const WINDOW_MS: f64 = 1000.0;

#[derive(Default)]
pub struct NetStats {
    /// (arrival, bytes) of the frames of the last window.
    frames: VecDeque<(f64, usize)>,
    /// The last measured round trip, ms.
    pub rtt_ms: Option<f64>,
    /// The interpolation delay, ms.
    pub delay_ms: Option<f64>,
}

impl NetStats {
    pub fn frame(&mut self, now: f64, bytes: usize) {
        self.frames.push_back((now, bytes));
        self.trim(now);
    }

    fn trim(&mut self, now: f64) {
        while self.frames.front().is_some_and(|f| now - f.0 > WINDOW_MS) {
            self.frames.pop_front();
        }
    }

    /// (frames/s, bytes/s) over the last window.
    pub fn rates(&mut self, now: f64) -> (f64, f64) {
        self.trim(now);
        let s = WINDOW_MS / 1000.0;
        let bytes: usize = self.frames.iter().map(|f| f.1).sum();
        (self.frames.len() as f64 / s, bytes as f64 / s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_cover_the_last_second_only() {
        let mut n = NetStats::default();
        for i in 0..120 {
            n.frame(i as f64 * 1000.0 / 60.0, 100);
        }
        let (fps, bps) = n.rates(119.0 * 1000.0 / 60.0);
        assert!((fps - 60.0).abs() <= 1.0, "{fps}");
        assert!((bps - 6000.0).abs() <= 100.0, "{bps}");
        assert_eq!(n.rates(10_000.0), (0.0, 0.0));
    }
}

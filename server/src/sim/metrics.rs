//! What the server counts, exported as Prometheus text at `GET /metrics`
//! with the `prometheus-client` crate (the Prometheus project's own Rust
//! client: the text format, escaping and histogram buckets are its job,
//! not ours).

use prometheus_client::{
    encoding::text::encode,
    metrics::{counter::Counter, gauge::Gauge, histogram::Histogram},
    registry::Registry,
};

/// All counters; cheap to clone (each metric is an `Arc` inside).
#[derive(Clone)]
pub struct Metrics {
    registry: std::sync::Arc<Registry>,
    pub tick_seconds: Histogram,
    pub ticks: Counter,
    pub ticks_overrun: Counter,
    pub ticks_shed: Counter,
    pub characters: Gauge,
    pub worlds: Gauge,
    pub connections: Gauge,
    pub frames_sent: Counter,
    pub bytes_sent: Counter,
    pub frames_dropped: Counter,
    pub client_errors: Counter,
}

impl Default for Metrics {
    fn default() -> Self {
        Self::new()
    }
}

impl Metrics {
    pub fn new() -> Self {
        let mut r = Registry::with_prefix("footfall");
        // 50 µs .. 0.1 s, finest where a 60 Hz tick lives (≤ 16.7 ms), so
        // p50/p99 read off the buckets are within a fraction of a ms.
        let tick_seconds = Histogram::new([
            0.00005, 0.0001, 0.00025, 0.0005, 0.00075, 0.001, 0.0015, 0.002, 0.003, 0.004, 0.005,
            0.006, 0.008, 0.010, 0.0125, 0.0167, 0.020, 0.033, 0.05, 0.1,
        ]);
        r.register(
            "tick_duration_seconds",
            "Time to step one world by one tick (move, solve, snapshot)",
            tick_seconds.clone(),
        );
        let mut counter = |name: &str, help: &str| {
            let c = Counter::default();
            r.register(name, help, c.clone());
            c
        };
        let ticks = counter("ticks", "World ticks stepped");
        let ticks_overrun = counter(
            "ticks_overrun",
            "Ticks that took longer than the tick period",
        );
        let ticks_shed = counter(
            "ticks_shed",
            "Ticks skipped because a world fell too far behind real time",
        );
        let frames_sent = counter("frames_sent", "Stream frames sent");
        let bytes_sent = counter("bytes_sent", "Stream frame bytes sent");
        let frames_dropped = counter(
            "frames_dropped",
            "Frames a slow client missed (its bounded queue was full)",
        );
        let client_errors = counter(
            "client_errors",
            "Malformed, oversized or unauthorised client messages",
        );
        let mut gauge = |name: &str, help: &str| {
            let g = Gauge::default();
            r.register(name, help, g.clone());
            g
        };
        let characters = gauge("characters", "Characters in all worlds");
        let worlds = gauge("worlds", "Worlds running");
        let connections = gauge("connections", "Open stream connections");
        Self {
            registry: std::sync::Arc::new(r),
            tick_seconds,
            ticks,
            ticks_overrun,
            ticks_shed,
            characters,
            worlds,
            connections,
            frames_sent,
            bytes_sent,
            frames_dropped,
            client_errors,
        }
    }

    /// The Prometheus text exposition.
    pub fn render(&self) -> String {
        let mut out = String::new();
        // Writing into a String cannot fail.
        let _ = encode(&mut out, &self.registry);
        out
    }
}

//! Load: 1,000 characters in one world at 60 Hz with 50 stream clients on
//! loopback, for `FOOTFALL_LOAD_SECONDS` (default 60). Each client
//! subscribes to the characters around one spot (about fifty of them),
//! decodes every frame with the library's decoder into a reused buffer
//! (as a real client does: no allocation per frame) and acknowledges it.
//!
//! Asserted: every client kept receiving to the end (no gap over ten
//! seconds, and a tenth of the ticks at least: liveness, not a rate), every frame decoded, and the
//! server's memory grew less than 10 % from the start of the measured
//! period to its end. Reported (printed, not asserted — timings on a
//! shared 2-core machine are the machine's): tick p50/p99 from the
//! server's histogram, overruns, shed ticks, frames dropped, bytes per
//! character per tick as received.
//!
//! It needs an optimised server, so the normal (debug) test run skips it
//! and `scripts/test` runs it on its own in release:
//! `cargo test --release -p footfall-tests --test load -- --ignored --nocapture`

use footfall::wire::ClientMessage;
use footfall_tests::{cpu_seconds, http, metric, stream::Client, Server};
use serde_json::json;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

const CHARACTERS: usize = 1000;
/// Spacing of the characters' grid, metres: 1,000 over ~63 × 63 m.
const SPACING: f32 = 2.0;
const RADIUS: f32 = 8.0;

/// Quantile `q` of the tick histogram between two scrapes, linearly
/// interpolated within its bucket (seconds).
fn quantile(before: &str, after: &str, q: f64) -> f64 {
    let buckets = |text: &str| -> Vec<(f64, f64)> {
        text.lines()
            .filter(|l| l.starts_with("footfall_tick_duration_seconds_bucket{le=\""))
            .filter_map(|l| {
                let le = l.split('"').nth(1)?;
                let le = if le == "+Inf" {
                    f64::INFINITY
                } else {
                    le.parse().ok()?
                };
                Some((le, l.rsplit(' ').next()?.parse().ok()?))
            })
            .collect()
    };
    let (a, b) = (buckets(before), buckets(after));
    let counts: Vec<(f64, f64)> = b
        .iter()
        .map(|&(le, n)| (le, n - a.iter().find(|x| x.0 == le).map_or(0.0, |x| x.1)))
        .collect();
    let total = counts.last().map_or(0.0, |c| c.1);
    let want = q * total;
    let mut lo = (0.0, 0.0);
    for &(le, n) in &counts {
        if n >= want {
            if !le.is_finite() {
                return lo.0;
            }
            let f = if n > lo.1 {
                (want - lo.1) / (n - lo.1)
            } else {
                1.0
            };
            return lo.0 + f * (le - lo.0);
        }
        lo = (le, n);
    }
    f64::NAN
}

#[test]
#[ignore = "load test: scripts/test runs it in release (see the module doc)"]
fn a_thousand_characters_fifty_clients() {
    let seconds: f64 = std::env::var("FOOTFALL_LOAD_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let clients_n: usize = std::env::var("FOOTFALL_LOAD_CLIENTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(50);
    let s = Server::start(&["--demo", "false"]);
    let world = s.create_world(json!({"kind": "demo"}));
    let side = (CHARACTERS as f32).sqrt().ceil() as usize;
    let half = side as f32 * SPACING * 0.5;
    // Which built-ins, round robin (FOOTFALL_LOAD_MODELS=biped for a crowd
    // of humanoids; the default mixes in the four- and six-legged ones,
    // which cost two to three times as much to solve).
    let models_env =
        std::env::var("FOOTFALL_LOAD_MODELS").unwrap_or_else(|_| "biped,quadruped,hexapod".into());
    let models: Vec<&str> = models_env.split(',').map(str::trim).collect();
    for i in 0..CHARACTERS {
        let (x, z) = (
            (i % side) as f32 * SPACING - half,
            (i / side) as f32 * SPACING - half,
        );
        let mut r = http()
            .post(format!("{}/api/v1/worlds/{world}/characters", s.url))
            .send_json(json!({
                "model": models[i % models.len()], "position": [x, 0, z],
                "controller": "wander", "radius": 3.0, "seed": i
            }))
            .unwrap();
        assert_eq!(
            r.status().as_u16(),
            201,
            "{}",
            r.body_mut().read_to_string().unwrap()
        );
    }
    let stop = Arc::new(AtomicBool::new(false));
    let mut clients = Vec::new();
    for k in 0..clients_n {
        let url = s.url.clone();
        let stop = stop.clone();
        clients.push(std::thread::spawn(move || {
            let mut c = Client::connect(&url, world);
            // Spots spread over the grid.
            let (x, z) = (
                ((k * 7) % 10) as f32 / 10.0 * 2.0 * half - half + 3.0,
                ((k * 3) % 10) as f32 / 10.0 * 2.0 * half - half + 3.0,
            );
            c.send(&ClientMessage::Subscribe {
                centre: [x, 0.0, z],
                radius: RADIUS,
            });
            let mut last = Instant::now();
            let mut worst_gap = Duration::ZERO;
            let (mut entries, mut frames, mut bytes) = (0usize, 0usize, 0usize);
            while !stop.load(Ordering::Relaxed) {
                let before = c.bytes;
                match c.read_reusing() {
                    Some(Some(f)) => {
                        entries += f.characters.len();
                        let now = Instant::now();
                        worst_gap = worst_gap.max(now - last);
                        last = now;
                        frames += 1;
                        bytes += c.bytes - before;
                    }
                    Some(None) => {}
                    None => panic!("client {k}: the stream closed"),
                }
            }
            (frames, entries, bytes, worst_gap)
        }));
    }
    // Warm up, then measure.
    std::thread::sleep(Duration::from_secs(5));
    let m0 = s.metrics();
    let rss0 = s.rss_bytes().expect("server RSS");
    let cpu0 = (
        s.cpu_seconds().unwrap_or(0.0),
        cpu_seconds("/proc/self/stat").unwrap_or(0.0),
    );
    let t0 = Instant::now();
    let mut rss_peak = rss0;
    while t0.elapsed().as_secs_f64() < seconds {
        std::thread::sleep(Duration::from_secs(1));
        rss_peak = rss_peak.max(s.rss_bytes().unwrap_or(0));
    }
    let m1 = s.metrics();
    let rss1 = s.rss_bytes().expect("server RSS");
    let cpu1 = (
        s.cpu_seconds().unwrap_or(0.0),
        cpu_seconds("/proc/self/stat").unwrap_or(0.0),
    );
    stop.store(true, Ordering::Relaxed);
    let results: Vec<_> = clients
        .into_iter()
        .map(|c| c.join().expect("client"))
        .collect();
    let elapsed = t0.elapsed().as_secs_f64() + 5.0;
    let ticks = metric(&m1, "footfall_ticks_total") - metric(&m0, "footfall_ticks_total");
    let d = |n: &str| metric(&m1, n) - metric(&m0, n);
    let (frames, entries, bytes): (usize, usize, usize) = results
        .iter()
        .fold((0, 0, 0), |a, r| (a.0 + r.0, a.1 + r.1, a.2 + r.2));
    let worst_gap = results.iter().map(|r| r.3).max().unwrap_or_default();
    println!(
        "load: {CHARACTERS} characters ({models_env}), {clients_n} clients, {seconds} s measured\n\
         tick p50 {:.2} ms, p99 {:.2} ms ({ticks} ticks, {:.1} Hz)\n\
         overruns {}, shed {}, frames dropped {}\n\
         frames received {frames} ({:.1} per client per s), {:.1} characters per frame, \
         {:.1} bytes per character per tick (header included)\n\
         worst gap between frames of any client {:?}\n\
         server RSS {:.1} MB at start, {:.1} MB at end, peak {:.1} MB ({:+.1} %)\n\
         CPU over the measured period: server {:.0} %, the 50 clients (this process) {:.0} % \
         (of one core; the machine has {})",
        quantile(&m0, &m1, 0.5) * 1e3,
        quantile(&m0, &m1, 0.99) * 1e3,
        ticks / seconds,
        d("footfall_ticks_overrun_total"),
        d("footfall_ticks_shed_total"),
        d("footfall_frames_dropped_total"),
        frames as f64 / clients_n.max(1) as f64 / elapsed,
        entries as f64 / frames.max(1) as f64,
        bytes as f64 / entries.max(1) as f64,
        worst_gap,
        rss0 as f64 / 1e6,
        rss1 as f64 / 1e6,
        rss_peak as f64 / 1e6,
        (rss1 as f64 / rss0 as f64 - 1.0) * 100.0,
        (cpu1.0 - cpu0.0) / seconds * 100.0,
        (cpu1.1 - cpu0.1) / seconds * 100.0,
        std::thread::available_parallelism().map_or(0, |n| n.get()),
    );
    for (k, r) in results.iter().enumerate() {
        // Kept receiving: frames all along (a lax liveness bound, not a
        // rate claim: the rate is what the report above says).
        assert!(
            r.0 as f64 > 0.1 * 60.0 * seconds,
            "client {k} received only {} frames in {seconds} s",
            r.0
        );
        assert!(
            r.3 < Duration::from_secs(2),
            "client {k} waited {:?} for a frame",
            r.3
        );
        assert!(r.1 > 0, "client {k} saw no characters");
    }
    assert!(
        (rss1 as f64) < 1.10 * rss0 as f64,
        "server memory grew from {rss0} to {rss1} bytes"
    );
}

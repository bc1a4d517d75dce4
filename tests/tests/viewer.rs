//! The viewer in a real browser: headless Chromium (software WebGL2,
//! SwiftShader) driven through chromedriver. Online: the real server
//! serves the built viewer, the page connects to world 1's stream, spawns
//! the visitor's character, and W walks it in the server's own state.
//! Offline: the same files from a bare static file host (no API at all),
//! `?offline` runs the world in the page and W walks it there. Each takes
//! a screenshot (kept under the target dir, path printed) that must not
//! be blank.
//!
//! Needs `viewer/dist` (`./scripts/build-viewer`) and chromium +
//! chromium-driver (`./scripts/test` installs both); without them these
//! tests fail, they do not skip.

use fantoccini::{
    actions::{InputSource, KeyAction, KeyActions},
    Client, ClientBuilder,
};
use footfall_tests::{data_path, http, scratch_dir, workspace_root, Server};
use serde_json::{json, Value};
use std::{
    io::{BufRead, BufReader, Write},
    net::{TcpListener, TcpStream},
    os::unix::process::CommandExt,
    path::{Path, PathBuf},
    process::{Child, Command, Stdio},
    sync::{
        atomic::{AtomicUsize, Ordering},
        Arc, Mutex,
    },
    time::{Duration, Instant},
};

/// Two browsers at once on a 2-core machine only slow each other down.
static ONE_BROWSER: Mutex<()> = Mutex::new(());

/// Pixel luminance variance (0–255 scale) a drawn frame must exceed: a
/// blank or single-colour page is ~0, the sky over a gridded floor with
/// characters is in the hundreds.
const MIN_VARIANCE: f64 = 100.0;

/// How far a second of W must move the visitor's character, metres. A
/// character left alone does not move at all; walking, the biped covers
/// ~1.3 m a second, but a page starved of CPU (the offline world steps at
/// most 5 ticks an animation frame) may simulate only part of that second.
const MIN_WALK: f64 = 0.1;

fn viewer_dist() -> PathBuf {
    let dist = workspace_root().join("viewer/dist");
    assert!(
        dist.join("index.html").exists() && dist.join("footfall_viewer_bg.wasm").exists(),
        "the viewer is not built in {}: run ./scripts/build-viewer (./scripts/test does)",
        dist.display()
    );
    dist
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port()
}

/// `chromedriver` on a free port, killed when dropped.
struct Driver {
    child: Child,
    url: String,
}

impl Driver {
    fn start() -> Driver {
        let bin = std::env::var("CHROMEDRIVER").unwrap_or_else(|_| "/usr/bin/chromedriver".into());
        assert!(
            Path::new(&bin).exists(),
            "{bin} is missing: install chromium and chromium-driver (apt-get install chromium chromium-driver; ./scripts/test does)"
        );
        let port = free_port();
        // Its own process group, which the browsers it starts join: a
        // failed test (a panic before the session is closed) still takes
        // its browser down with it.
        let child = Command::new(&bin)
            .arg(format!("--port={port}"))
            .process_group(0)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start chromedriver");
        let url = format!("http://127.0.0.1:{port}");
        let deadline = Instant::now() + Duration::from_secs(20);
        while http().get(format!("{url}/status")).call().is_err() {
            assert!(
                Instant::now() < deadline,
                "chromedriver did not start on {url}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        Driver { child, url }
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-TERM", "--", &format!("-{}", self.child.id())])
            .status();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A headless Chromium session with the flags ../shared/TOOLCHAIN.md
/// found to work here (software WebGL2, no background traffic).
async fn browser(driver: &Driver, profile: &Path) -> Client {
    browser_sized(driver, profile, (800, 600)).await
}

/// [`browser`] with its window `size` (pixels).
async fn browser_sized(driver: &Driver, profile: &Path, size: (u32, u32)) -> Client {
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    let caps = json!({
        "browserName": "chrome",
        "goog:chromeOptions": {
            "binary": chromium,
            "args": [
                "--headless", "--no-sandbox", "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--disable-breakpad", "--disable-crash-reporter",
                format!("--window-size={},{}", size.0, size.1),
                format!("--user-data-dir={}", profile.display()),
            ],
        },
    });
    let Value::Object(caps) = caps else {
        unreachable!()
    };
    ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
        .capabilities(caps)
        .connect(&driver.url)
        .await
        .expect("a chromedriver session")
}

/// The page's `window.footfall`.
async fn state(c: &Client) -> Value {
    c.execute("return window.footfall || null;", vec![])
        .await
        .expect("read window.footfall")
}

/// Polls `window.footfall` until `ok` holds; panics with the last state
/// after `seconds`.
async fn wait_for(c: &Client, what: &str, seconds: u64, ok: impl Fn(&Value) -> bool) -> Value {
    let deadline = Instant::now() + Duration::from_secs(seconds);
    loop {
        let s = state(c).await;
        if ok(&s) {
            return s;
        }
        assert!(
            Instant::now() < deadline,
            "timed out after {seconds} s waiting for {what}; window.footfall = {s}"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

fn drawing(s: &Value) -> bool {
    s["webgl2"] == true
        && s["connected"] == true
        && s["framesDrawn"].as_f64().unwrap_or(0.0) >= 60.0
}

/// Holds W for one second.
async fn hold_w(c: &Client) {
    let keys = KeyActions::new("keyboard".into())
        .then(KeyAction::Down { value: 'w' })
        .then(KeyAction::Pause {
            duration: Duration::from_secs(1),
        })
        .then(KeyAction::Up { value: 'w' });
    c.perform_actions(keys).await.expect("press W");
}

/// Saves the screenshot, checks it is not blank, returns its path.
async fn screenshot(c: &Client, name: &str) -> PathBuf {
    let bytes = c.screenshot().await.expect("a screenshot");
    let path = scratch_dir(&format!("viewer-{name}")).join("screenshot.png");
    std::fs::write(&path, &bytes).expect("write the screenshot");
    let decoder = png::Decoder::new(std::io::Cursor::new(&bytes));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut buf).expect("PNG pixels");
    let channels = info.color_type.samples();
    assert!(
        channels >= 3,
        "unexpected PNG colour type {:?}",
        info.color_type
    );
    let lum: Vec<f64> = buf[..info.buffer_size()]
        .chunks_exact(channels)
        .map(|p| 0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64)
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64;
    println!(
        "{name}: screenshot {} ({}×{}, luminance mean {mean:.1}, variance {var:.1})",
        path.display(),
        info.width,
        info.height
    );
    assert!(
        var > MIN_VARIANCE,
        "the {name} screenshot looks blank: luminance variance {var:.1} (see {})",
        path.display()
    );
    path
}

fn horizontal(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn xyz(v: &Value) -> [f64; 3] {
    let p = |i: usize| {
        v[i].as_f64()
            .unwrap_or_else(|| panic!("not a position: {v}"))
    };
    [p(0), p(1), p(2)]
}

/// Character `id`'s position in world 1 as the server has it.
fn server_position(server: &Server, id: u64) -> [f64; 3] {
    let list = server_character_list(server);
    let c = list
        .iter()
        .find(|c| c["id"].as_u64() == Some(id))
        .unwrap_or_else(|| panic!("character {id} is not in world 1: {list:?}"));
    assert_eq!(c["controller"], "player");
    xyz(&c["position"])
}

/// The real server serving the built viewer, with its own data dir.
fn viewer_server(tag: &str) -> Server {
    let dist = viewer_dist();
    let data = scratch_dir(&format!("viewer-{tag}-data"));
    Server::start(&[
        "--viewer-dir",
        dist.to_str().expect("a UTF-8 path"),
        "--data-dir",
        data.to_str().expect("a UTF-8 path"),
    ])
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("a tokio runtime")
}

#[test]
fn the_streamed_world_is_drawn_and_w_walks_the_visitors_character_on_the_server() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let server = viewer_server("online");
    let driver = Driver::start();
    let profile = scratch_dir("viewer-online-profile");
    runtime().block_on(async {
        let c = browser(&driver, &profile).await;
        c.goto(&format!("{}/", server.url)).await.expect("load the page");
        let s = wait_for(&c, "WebGL2, the stream and 60 frames", 120, |s| {
            drawing(s) && s["ownCharacter"].is_u64() && s["ownPosition"].is_array()
        })
        .await;
        println!("online: {s}");
        assert!(s["error"].is_null(), "the page shows an error: {s}");
        assert!(s["characters"].as_u64().unwrap_or(0) >= 2, "{s}");
        let id = s["ownCharacter"].as_u64().unwrap();
        let before = server_position(&server, id);
        hold_w(&c).await;
        tokio::time::sleep(Duration::from_millis(300)).await;
        let after = server_position(&server, id);
        let moved = horizontal(before, after);
        println!("online: W for 1 s moved character {id} {moved:.2} m on the server ({before:?} → {after:?})");
        assert!(moved > MIN_WALK, "W for a second moved the character only {moved:.3} m");
        let s = state(&c).await;
        assert!(s["error"].is_null(), "the page shows an error: {s}");
        screenshot(&c, "online").await;
        c.close().await.expect("close the browser");
    });
}

/// How far a reconciliation may move the visitor's predicted character
/// (the issue's bar), metres.
const MAX_CORRECTION: f64 = 0.02;

#[test]
fn the_visitors_character_is_predicted_through_100_ms_of_latency_each_way() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let server = viewer_server("predict");
    // The page talks to the server only through the proxy: its files, its
    // HTTP requests and its socket all arrive 100 ms late both ways.
    let far = footfall_tests::delaying_proxy(&server.url, Duration::from_millis(100));
    let driver = Driver::start();
    let profile = scratch_dir("viewer-predict-profile");
    runtime().block_on(async {
        let c = browser(&driver, &profile).await;
        c.goto(&format!("{far}/")).await.expect("load the page");
        let s = wait_for(&c, "the prediction to start", 180, |s| {
            drawing(s)
                && s["prediction"]["corrections"].as_f64().unwrap_or(0.0) >= 1.0
                && s["net"]["rttMs"].is_number()
        })
        .await;
        let rtt = s["net"]["rttMs"].as_f64().unwrap();
        assert!(rtt >= 190.0, "the proxy's latency is not in effect: round trip {rtt} ms");
        let id = s["ownCharacter"].as_u64().unwrap();
        let before = server_position(&server, id);
        hold_w(&c).await;
        // The moves reach the server 100 ms later; its echoes come back
        // 100 ms after that.
        tokio::time::sleep(Duration::from_millis(1500)).await;
        let after = server_position(&server, id);
        let moved = horizontal(before, after);
        let s = state(&c).await;
        let p = &s["prediction"];
        println!("predict: round trip {rtt:.0} ms; W for 1 s moved character {id} {moved:.2} m on the server; prediction {p}");
        assert!(s["error"].is_null(), "the page shows an error: {s}");
        assert!(moved > MIN_WALK, "W for a second moved the character only {moved:.3} m");
        // The character answered W on the next frame drawn, not a round
        // trip later.
        assert!(p["lastResponse"].is_u64(), "W never moved the predicted character: {p}");
        assert!(
            p["maxResponse"].as_u64().unwrap() <= 1,
            "the prediction answered a key only after {} frames: {p}",
            p["maxResponse"]
        );
        // And the server agreed: reconciliations barely moved it.
        let shift = p["maxShift"].as_f64().unwrap();
        let error = p["maxError"].as_f64().unwrap();
        assert!(p["corrections"].as_f64().unwrap() >= 30.0, "{p}");
        assert!(shift < MAX_CORRECTION, "a correction moved the character {shift} m: {p}");
        assert!(error < MAX_CORRECTION, "the prediction was {error} m off the server: {p}");
        screenshot(&c, "predict").await;
        c.close().await.expect("close the browser");
    });
}

/// A minimal static file host for `dir` (GET only), the kind a browser
/// demo would be put on: no API behind it.
fn static_host(dir: PathBuf) -> String {
    host(move |stream| serve_file(stream, &dir))
}

/// Serves each connection to a fresh loopback port with `handle`, on its
/// own thread; returns the base URL.
fn host(handle: impl Fn(TcpStream) + Send + Sync + 'static) -> String {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let url = format!("http://{}", listener.local_addr().expect("address"));
    let handle = Arc::new(handle);
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            let handle = handle.clone();
            std::thread::spawn(move || handle(stream));
        }
    });
    url
}

fn serve_file(mut stream: TcpStream, dir: &Path) {
    let mut line = String::new();
    let mut reader = BufReader::new(stream.try_clone().expect("clone the stream"));
    if reader.read_line(&mut line).is_err() {
        return;
    }
    // Skip the headers.
    let mut h = String::new();
    while reader.read_line(&mut h).is_ok_and(|n| n > 2) {
        h.clear();
    }
    let path = line.split_whitespace().nth(1).unwrap_or("/");
    let path = path.split('?').next().unwrap_or("/");
    let name = if path == "/" {
        "index.html"
    } else {
        path.trim_start_matches('/')
    };
    let file = (!name.contains(".."))
        .then(|| std::fs::read(dir.join(name)).ok())
        .flatten();
    let (status, body, kind) = match file {
        Some(b) => {
            let kind = match name.rsplit('.').next() {
                Some("html") => "text/html",
                Some("js") => "text/javascript",
                Some("wasm") => "application/wasm",
                _ => "application/octet-stream",
            };
            ("200 OK", b, kind)
        }
        None => ("404 Not Found", b"not found".to_vec(), "text/plain"),
    };
    let _ = write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(&body);
}

#[test]
fn offline_runs_the_world_in_the_page_from_a_static_host_and_w_walks() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let host = static_host(viewer_dist());
    let driver = Driver::start();
    let profile = scratch_dir("viewer-offline-profile");
    runtime().block_on(async {
        let c = browser(&driver, &profile).await;
        c.goto(&format!("{host}/?offline"))
            .await
            .expect("load the page");
        let s = wait_for(&c, "WebGL2, the offline world and 60 frames", 120, |s| {
            drawing(s) && s["ownPosition"].is_array()
        })
        .await;
        println!("offline: {s}");
        assert_eq!(s["mode"], "offline");
        assert!(s["error"].is_null(), "the page shows an error: {s}");
        assert!(s["characters"].as_u64().unwrap_or(0) >= 2, "{s}");
        let before = xyz(&s["ownPosition"]);
        let tick_before = s["tick"].as_f64().unwrap_or(0.0);
        hold_w(&c).await;
        let s = state(&c).await;
        let after = xyz(&s["ownPosition"]);
        let moved = horizontal(before, after);
        let ticks = s["tick"].as_f64().unwrap_or(0.0) - tick_before;
        println!("offline: W for 1 s moved the character {moved:.2} m in the page ({ticks} ticks)");
        assert!(
            moved > MIN_WALK,
            "W for a second moved the character only {moved:.3} m"
        );
        assert!(s["error"].is_null(), "the page shows an error: {s}");
        screenshot(&c, "offline").await;
        // A gamepad with its left stick pushed up walks the character
        // like W (the page reads navigator.getGamepads() every frame).
        c.execute(
            "navigator.getGamepads = () => [null, { connected: true, axes: [0, -1, 0, 0] }]; return true;",
            vec![],
        )
        .await
        .expect("plug in a gamepad");
        let s = wait_for(&c, "the gamepad seen", 20, |s| s["gamepad"] == true).await;
        let before = xyz(&s["ownPosition"]);
        tokio::time::sleep(Duration::from_secs(1)).await;
        c.execute("navigator.getGamepads = () => []; return true;", vec![])
            .await
            .expect("unplug the gamepad");
        let s = wait_for(&c, "the gamepad gone", 20, |s| s["gamepad"] == false).await;
        let moved = horizontal(before, xyz(&s["ownPosition"]));
        println!("offline: the stick up for 1 s moved the character {moved:.2} m");
        assert!(moved > MIN_WALK, "the stick moved the character only {moved:.3} m");
        // Dropping a model needs the server: said in words.
        drop_file(&c, "Fox.glb", b"glTF").await;
        let s = wait_for(&c, "the offline drop refused", 20, |s| {
            s["upload"]["stage"] == "error"
        })
        .await;
        let message = s["upload"]["message"].as_str().unwrap_or("");
        println!("offline drop: {message}");
        assert!(message.contains("needs the server"), "{message}");
        c.close().await.expect("close the browser");
    });
}

/// A broken server: the viewer's files, a spawn that succeeds, and a
/// stream that sends a good welcome and then garbage — on odd connections
/// a truncated binary frame, on even ones a cut-off JSON message. Returns
/// the URL and the count of stream connections.
fn broken_stream_host(dir: PathBuf) -> (String, Arc<AtomicUsize>) {
    let layout = footfall::wire::Layout::new(&footfall::world::demo::builtin("biped").unwrap())
        .unwrap()
        .info();
    let welcome = footfall::wire::ServerMessage::Welcome {
        version: footfall::wire::VERSION,
        world: 1,
        tick: 1,
        tick_hz: 60.0,
        terrain: footfall::world::TerrainSpec::Flat,
        models: vec![footfall::wire::ModelInfo {
            model: 0,
            name: "biped".into(),
            layout,
        }],
    }
    .to_json();
    let connections = Arc::new(AtomicUsize::new(0));
    let count = connections.clone();
    let url = host(move |mut stream| {
        let mut head = [0u8; 64];
        let n = stream.peek(&mut head).unwrap_or(0);
        let head = String::from_utf8_lossy(&head[..n]).into_owned();
        if head.starts_with("GET /api/v1/worlds/1/stream") {
            let k = count.fetch_add(1, Ordering::SeqCst) + 1;
            let Ok(mut ws) = tungstenite::accept(stream) else {
                return;
            };
            use tungstenite::Message;
            let _ = ws.send(Message::text(welcome.clone()));
            let bad = if k % 2 == 1 {
                // A header cut in the middle of the world id.
                Message::binary(vec![1u8, 0, 1, 0])
            } else {
                Message::text(r#"{"type":"models","models":[{"model":"#)
            };
            let _ = ws.send(bad);
            while ws.read().is_ok() {}
        } else if head.starts_with("POST /api/v1/worlds/1/characters") {
            let mut reader = BufReader::new(stream.try_clone().expect("clone the stream"));
            let (mut line, mut length) = (String::new(), 0usize);
            while reader.read_line(&mut line).is_ok_and(|n| n > 2) {
                if let Some(v) = line.to_ascii_lowercase().strip_prefix("content-length:") {
                    length = v.trim().parse().unwrap_or(0);
                }
                line.clear();
            }
            let mut body = vec![0; length];
            let _ = std::io::Read::read_exact(&mut reader, &mut body);
            let answer = r#"{"id":99,"control_token":"t","model":"biped","controller":"player"}"#;
            let _ = write!(
                stream,
                "HTTP/1.1 201 Created\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{answer}",
                answer.len()
            );
        } else {
            serve_file(stream, &dir);
        }
    });
    (url, connections)
}

#[test]
fn bad_data_from_the_socket_is_shown_and_the_page_reconnects_without_freezing() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let (url, connections) = broken_stream_host(viewer_dist());
    let driver = Driver::start();
    let profile = scratch_dir("viewer-broken-profile");
    runtime().block_on(async {
        let c = browser(&driver, &profile).await;
        c.goto(&format!("{url}/")).await.expect("load the page");
        let s = wait_for(&c, "three connections to the broken stream", 60, |s| {
            s["reconnects"].as_u64().unwrap_or(0) >= 3
        })
        .await;
        println!("broken stream: {s}");
        let error = s["error"].as_str().unwrap_or_default().to_owned();
        assert!(
            error.contains("reconnecting") && error.contains("bad"),
            "the page should say what went wrong: {s}"
        );
        let shown = c
            .execute(
                "return document.getElementById('status').textContent;",
                vec![],
            )
            .await
            .expect("the status line");
        println!("broken stream: the page says {shown}");
        assert!(
            shown.as_str().is_some_and(|t| t.contains("reconnecting")),
            "{shown}"
        );
        // Still drawing: the frame loop did not stop.
        let before = s["framesDrawn"].as_f64().unwrap_or(0.0);
        tokio::time::sleep(Duration::from_secs(1)).await;
        let after = state(&c).await["framesDrawn"].as_f64().unwrap_or(0.0);
        assert!(
            after > before + 5.0,
            "the page froze: {before} → {after} frames"
        );
        let n = connections.load(Ordering::SeqCst);
        assert!(n >= 3, "the page connected {n} times");
        c.close().await.expect("close the browser");
    });
}

/// The acceptance figure for the viewer's per-frame cost: 200 streamed
/// characters (the demo world's and the visitor's, plus wanderers of all
/// three built-ins), the wasm work of a frame — network events, decoding,
/// interpolation, posing, the bone rows, the draw calls — averaged from
/// the page's running totals, and printed (the 4 ms target is reported, not asserted).
///
/// Ignored by default: on the shared 2-core machine the server simulating
/// 200 characters, SwiftShader drawing them and the page all compete for
/// the CPU, so the figure measures the machine's load as much as the
/// viewer. Run it on a quiet machine:
/// `cargo test -p footfall-tests --test viewer -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement: run on a quiet machine (see the doc comment)"]
fn two_hundred_streamed_characters_wasm_cost_a_frame() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let server = viewer_server("crowd");
    let have = server_characters(&server);
    let models = ["biped", "quadruped", "hexapod"];
    for i in have..199 {
        let (x, z) = ((i % 14) as f32 * 2.0 - 13.0, (i / 14) as f32 * 2.0 - 13.0);
        let r = http()
            .post(format!("{}/api/v1/worlds/1/characters", server.url))
            .send_json(json!({
                "model": models[i % 3],
                "position": [x, 0.0, z],
                "controller": "wander",
                "radius": 2.0,
            }))
            .expect("spawn a wanderer");
        assert_eq!(r.status().as_u16(), 201);
    }
    let driver = Driver::start();
    let profile = scratch_dir("viewer-crowd-profile");
    runtime().block_on(async {
        // A small window: the software renderer's pixel work competes with
        // the page for this machine's two cores, and it is not what is
        // measured here.
        let c = browser_sized(&driver, &profile, (320, 240)).await;
        c.goto(&format!("{}/", server.url)).await.expect("load the page");
        let s = wait_for(&c, "200 streamed characters drawn", 120, |s| {
            s["webgl2"] == true
                && s["connected"] == true
                && s["characters"].as_u64().unwrap_or(0) >= 200
        })
        .await;
        assert!(s["error"].is_null(), "the page shows an error: {s}");
        // Averages over five seconds of the full crowd, from the page's
        // running totals (the first frames also set the models up).
        tokio::time::sleep(Duration::from_secs(2)).await;
        let a = state(&c).await;
        let t = Instant::now();
        tokio::time::sleep(Duration::from_secs(5)).await;
        let b = state(&c).await;
        let d = |k: &str| b["totals"][k].as_f64().unwrap_or(0.0) - a["totals"][k].as_f64().unwrap_or(0.0);
        let frames = b["framesDrawn"].as_f64().unwrap_or(0.0) - a["framesDrawn"].as_f64().unwrap_or(0.0);
        assert!(frames >= 3.0, "only {frames} frames drawn in 5 s: {b}");
        let (ms, update, draw) = (d("workMs") / frames, d("updateMs") / frames, d("drawMs") / frames);
        let upload = d("uploadMs") / frames;
        let decode = d("decodeMs") / d("framesDecoded").max(1.0);
        let fps = frames / t.elapsed().as_secs_f64();
        println!(
            "crowd: {} characters, mean over {frames} frames: per-frame work (the issue's list) {:.2} ms = update {update:.2} ms \
             (network, decoding — {decode:.2} ms a decoded frame —, interpolation, predicting our own, posing, bone rows) \
             + bone upload {upload:.2} ms; then draw calls {:.2} ms (all wasm work {ms:.2} ms); {fps:.1} frames/s drawn in headless \
             software WebGL; {b}",
            b["characters"],
            update + upload,
            draw - upload
        );
        screenshot(&c, "crowd").await;
        // A figure to report against the 4 ms target, not a pass/fail bar:
        // timings depend on the machine (see the doc comment).
        assert!(update.is_finite() && update > 0.0, "no update time measured: {b}");
        c.close().await.expect("close the browser");
    });
}

/// The viewer's per-frame work for 200 streamed characters, in the page's
/// own wasm, without a server, a socket or a crowd to draw competing for
/// the two cores: `window.footfallBench` records 200 wanderers (the
/// built-ins on the demo ground) as the server streams them, then times
/// the page's per-frame steps on each recorded frame — decode against the
/// previous tick, interpolate, predict our own character, pose into bone
/// rows (viewer/src/replay.rs; natively: `cargo bench -p footfall-viewer`).
/// The bone texture upload is timed in the live crowd measurement above.
/// A measurement, reported; the assertions are only that it ran.
#[test]
fn the_crowd_per_frame_work_is_measured_in_the_pages_wasm() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let host = static_host(viewer_dist());
    let driver = Driver::start();
    let profile = scratch_dir("viewer-bench-profile");
    runtime().block_on(async {
        let c = browser_sized(&driver, &profile, (320, 240)).await;
        c.goto(&format!("{host}/?offline"))
            .await
            .expect("load the page");
        wait_for(&c, "the page to draw", 120, drawing).await;
        let r = c
            .execute(
                "return window.footfallBench(arguments[0], arguments[1], arguments[2]);",
                vec![json!(200), json!(300), json!(60)],
            )
            .await
            .expect("the benchmark runs");
        println!(
            "bench: the page's per-frame work for {} streamed characters in wasm over {} frames: mean {:.2} ms, p50 {:.2}, p95 {:.2}, max {:.2} ({} bone floats a frame); {r}",
            r["characters"], r["frames"], r["meanMs"].as_f64().unwrap_or(f64::NAN),
            r["p50Ms"].as_f64().unwrap_or(f64::NAN), r["p95Ms"].as_f64().unwrap_or(f64::NAN),
            r["maxMs"].as_f64().unwrap_or(f64::NAN), r["boneFloats"]
        );
        assert_eq!(r["characters"].as_u64(), Some(201), "{r}");
        assert_eq!(r["frames"].as_u64(), Some(240), "{r}");
        let mean = r["meanMs"].as_f64().unwrap_or(f64::NAN);
        assert!(mean.is_finite() && mean > 0.0, "{r}");
        c.close().await.expect("close the browser");
    });
}

/// World 1's characters as the server lists them.
fn server_character_list(server: &Server) -> Vec<Value> {
    let v: Value = http()
        .get(format!("{}/api/v1/worlds/1", server.url))
        .call()
        .expect("GET /api/v1/worlds/1")
        .body_mut()
        .read_json()
        .expect("JSON");
    v["character_list"].as_array().cloned().unwrap_or_default()
}

fn server_characters(server: &Server) -> usize {
    server_character_list(server).len()
}

/// Presses and releases `key` once.
async fn press(c: &Client, key: char) {
    let keys = KeyActions::new("keyboard".into())
        .then(KeyAction::Down { value: key })
        .then(KeyAction::Up { value: key });
    c.perform_actions(keys).await.expect("press a key");
}

/// Drops a file named `name` holding `bytes` on the page, as dragging it
/// from a file manager does: a File in a DataTransfer on a `drop` event.
async fn drop_file(c: &Client, name: &str, bytes: &[u8]) {
    let script = r#"
        const [bytes, name] = arguments;
        const file = new File([new Uint8Array(bytes)], name, { type: "model/gltf-binary" });
        const dt = new DataTransfer();
        dt.items.add(file);
        const target = document.getElementById("view");
        target.dispatchEvent(new DragEvent("dragover", { dataTransfer: dt, bubbles: true, cancelable: true }));
        target.dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true, cancelable: true }));
        return true;
    "#;
    c.execute(script, vec![json!(bytes), json!(name)])
        .await
        .expect("dispatch the drop");
}

/// Whether the page has an element matching `selector`.
async fn has(c: &Client, selector: &str) -> bool {
    c.execute(
        "return document.querySelector(arguments[0]) !== null;",
        vec![json!(selector)],
    )
    .await
    .expect("query the page")
        == true
}

/// The debug views, each toggled by its key, draw (window.footfall
/// counts what each drew); then Fox.glb dropped on the page is uploaded,
/// its clips plotted and a wanderer of it walks in the server's world;
/// and a file of random bytes named bad.glb is refused in words while the
/// page keeps drawing.
#[test]
fn debug_views_toggle_by_key_and_a_dropped_glb_is_uploaded_plotted_and_spawned() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let server = viewer_server("debug");
    let driver = Driver::start();
    let profile = scratch_dir("viewer-debug-profile");
    let fox = std::fs::read(data_path("Fox.glb")).expect("read Fox.glb");
    runtime().block_on(async {
        let c = browser(&driver, &profile).await;
        c.goto(&format!("{}/", server.url)).await.expect("load the page");
        let s = wait_for(&c, "the stream drawn", 120, |s| {
            drawing(s) && s["ownCharacter"].is_u64()
        })
        .await;
        for name in ["flight", "blend", "cycles", "plot"] {
            assert_eq!(s["views"][name], false, "{name} is on at the start: {s}");
        }
        // P flight paths, B blend graph, C leg cycles, I clip plot.
        for key in ['p', 'b', 'c', 'i'] {
            press(&c, key).await;
        }
        let s = wait_for(&c, "every debug view on and drawing", 60, |s| {
            let d = &s["drawn"];
            ["flight", "blend", "cycles", "plot"]
                .iter()
                .all(|v| s["views"][v] == true)
                && d["flightMarkers"].as_u64().unwrap_or(0) > 0
                && d["blendDots"].as_u64().unwrap_or(0) >= 3
                && d["cycleSamples"].as_u64().unwrap_or(0) > 30
                && d["plotClips"].as_u64().unwrap_or(0) >= 1
                && s["plotClip"].is_string()
        })
        .await;
        println!("debug views: drawn {} (plot of {} / {})", s["drawn"], s["plotModel"], s["plotClip"]);
        assert!(has(&c, "#plot svg").await, "no plot <svg> in the panel");
        assert!(has(&c, "input[data-view=flight]:checked").await, "the panel's checkbox did not follow the key");
        assert!(s["error"].is_null(), "the page shows an error: {s}");
        screenshot(&c, "debug-views").await;
        // The same key turns a view off again.
        press(&c, 'b').await;
        wait_for(&c, "the blend graph off", 20, |s| {
            s["views"]["blend"] == false && s["drawn"]["blendDots"] == 0
        })
        .await;

        // Fox.glb dropped on the page.
        let before = server_characters(&server);
        drop_file(&c, "Fox.glb", &fox).await;
        let s = wait_for(&c, "the fox uploaded and spawned", 120, |s| {
            matches!(s["upload"]["stage"].as_str(), Some("done") | Some("error"))
        })
        .await;
        println!("drop Fox.glb: {}", s["upload"]);
        assert_eq!(s["upload"]["stage"], "done", "{s}");
        let model = s["upload"]["model"].as_str().expect("a model id").to_owned();
        let character = s["upload"]["character"].as_u64().expect("a character id");
        let list = server_character_list(&server);
        let fox_character = list
            .iter()
            .find(|c| c["id"].as_u64() == Some(character))
            .unwrap_or_else(|| panic!("character {character} is not in world 1: {list:?}"));
        assert_eq!(fox_character["model"], model.as_str());
        assert_eq!(fox_character["controller"], "wander");
        assert_eq!(server_characters(&server), before + 1);
        let s = wait_for(&c, "the fox's clips plotted", 60, |s| {
            s["plotModel"] == model.as_str() && s["drawn"]["plotClips"].as_u64().unwrap_or(0) >= 2
        })
        .await;
        println!("fox plot: {} clips, showing {}", s["drawn"]["plotClips"], s["plotClip"]);
        assert!(has(&c, "#plot svg").await, "no plot <svg> for the fox");
        let shown: Value = c
            .execute("return document.querySelector('#plot svg text').textContent;", vec![])
            .await
            .expect("the plot's title");
        assert!(
            shown.as_str().unwrap_or("").contains(s["plotClip"].as_str().unwrap_or("?")),
            "the plot's title {shown} names another clip than {}",
            s["plotClip"]
        );
        // Choosing another clip in the <select> plots it.
        let other: Value = c
            .execute(
                "const s = document.getElementById('clip'); s.selectedIndex = s.options.length - 1; \
                 s.dispatchEvent(new Event('change')); return s.value;",
                vec![],
            )
            .await
            .expect("choose a clip");
        wait_for(&c, "the chosen clip plotted", 20, |s| s["plotClip"] == other).await;
        // The fox is drawn: the stream brought it and the page loaded it,
        // with its glTF base colour texture (the built-ins have none, so a
        // textured mesh in the frame is the fox's).
        let s = wait_for(&c, "the fox drawn with its texture", 60, |s| {
            s["characters"].as_u64().unwrap_or(0) as usize > before
                && s["error"].is_null()
                && s["texturedMeshes"].as_u64().unwrap_or(0) >= 1
        })
        .await;
        println!("fox drawn: {} textured meshes in the frame", s["texturedMeshes"]);

        // A bad drop: random bytes named bad.glb.
        let mut x: u32 = 0x1234_5678;
        let junk: Vec<u8> = (0..4096)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                x as u8
            })
            .collect();
        drop_file(&c, "bad.glb", &junk).await;
        let s = wait_for(&c, "the bad drop refused", 30, |s| {
            s["upload"]["file"] == "bad.glb" && s["upload"]["stage"] == "error"
        })
        .await;
        let message = s["upload"]["message"].as_str().unwrap_or("").to_owned();
        println!("drop bad.glb: {message}");
        assert!(message.contains("bad.glb") && message.contains("GLB"), "{message}");
        let shown: Value = c
            .execute("return document.getElementById('drop').textContent;", vec![])
            .await
            .expect("the drop line");
        assert_eq!(shown.as_str(), Some(message.as_str()), "the page does not show it");
        let drawn = s["framesDrawn"].as_f64().unwrap_or(0.0);
        wait_for(&c, "the page still drawing", 20, |s| {
            s["framesDrawn"].as_f64().unwrap_or(0.0) > drawn + 30.0 && s["connected"] == true
        })
        .await;
        assert_eq!(server_characters(&server), before + 1, "the bad drop spawned something");
        c.close().await.expect("close the browser");
    });
}

/// Compressed models dropped on the page: the meshopt UAL1 and the Leelas
/// with WebP (+ meshopt) and KTX2 textures are uploaded, decoded by the
/// page's own importer, spawned as wanderers that walk on the server, and
/// drawn; the Leelas' textures reach the GPU (WebP decoded by the browser,
/// KTX2 transcoded in the page) and are sampled in the frame.
#[test]
fn compressed_models_dropped_on_the_page_walk_and_are_drawn_textured() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let server = viewer_server("compressed");
    let driver = Driver::start();
    let profile = scratch_dir("viewer-compressed-profile");
    let files = [
        "quaternius_UAL1_Standard.meshopt.glb",
        "quaternius_Mech_Leela.webp_meshopt.glb",
        "quaternius_Mech_Leela.basisu_quantized.glb",
    ];
    runtime().block_on(async {
        let c = browser(&driver, &profile).await;
        c.goto(&format!("{}/", server.url))
            .await
            .expect("load the page");
        wait_for(&c, "the stream drawn", 120, |s| {
            drawing(s) && s["ownCharacter"].is_u64()
        })
        .await;
        let mut spawned = Vec::new();
        for file in files {
            let bytes = std::fs::read(data_path(file)).expect("read the model");
            drop_file(&c, file, &bytes).await;
            let s = wait_for(&c, "the dropped model spawned", 240, |s| {
                s["upload"]["file"] == file
                    && matches!(s["upload"]["stage"].as_str(), Some("done") | Some("error"))
            })
            .await;
            println!("drop {file}: {}", s["upload"]);
            assert_eq!(s["upload"]["stage"], "done", "{file}: {s}");
            spawned.push(s["upload"]["character"].as_u64().expect("a character id"));
        }
        let s = wait_for(
            &c,
            "both Leela textures on the GPU and one sampled",
            120,
            |s| {
                s["texturesLoaded"]["byBrowser"].as_u64().unwrap_or(0) >= 1
                    && s["texturesLoaded"]["inPage"].as_u64().unwrap_or(0) >= 1
                    && s["texturedMeshes"].as_u64().unwrap_or(0) >= 1
                    && s["error"].is_null()
            },
        )
        .await;
        println!(
            "textures loaded {}, textured meshes in the frame {}",
            s["texturesLoaded"], s["texturedMeshes"]
        );
        screenshot(&c, "compressed").await;
        // Each dropped model walks: its wanderer moves on the server.
        let at = |id: u64| {
            let list = server_character_list(&server);
            let c = list.iter().find(|c| c["id"].as_u64() == Some(id)).cloned();
            xyz(&c.unwrap_or_else(|| panic!("character {id} is gone: {list:?}"))["position"])
        };
        // Wanderers stop now and then (a 5 m mech also turns slowly at the
        // wander speed): sum each one's path over 20 s. Any steady travel
        // shows the solver drives it; a model that does not load or pose
        // stands where it spawned.
        let mut last: Vec<[f64; 3]> = spawned.iter().map(|&id| at(id)).collect();
        let mut walked = vec![0.0f64; spawned.len()];
        for _ in 0..40 {
            tokio::time::sleep(std::time::Duration::from_millis(500)).await;
            for (k, &id) in spawned.iter().enumerate() {
                let now = at(id);
                walked[k] += horizontal(last[k], now);
                last[k] = now;
            }
        }
        for (id, m) in spawned.iter().zip(&walked) {
            println!("character {id} walked {m:.2} m in 20 s");
            assert!(*m > 0.1, "character {id} did not walk: {m} m in 20 s");
        }
        c.close().await.expect("close the browser");
    });
}

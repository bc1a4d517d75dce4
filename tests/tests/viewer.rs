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
use footfall_tests::{http, scratch_dir, workspace_root, Server};
use serde_json::{json, Value};
use std::{
    io::{BufRead, BufReader, Write},
    net::{TcpListener, TcpStream},
    path::{Path, PathBuf},
    process::{Child, Command, Stdio},
    sync::Mutex,
    time::{Duration, Instant},
};

/// Two browsers at once on a 2-core machine only slow each other down.
static ONE_BROWSER: Mutex<()> = Mutex::new(());

/// Pixel luminance variance (0–255 scale) a drawn frame must exceed: a
/// blank or single-colour page is ~0, the sky over a gridded floor with
/// characters is in the hundreds.
const MIN_VARIANCE: f64 = 100.0;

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
        let child = Command::new(&bin)
            .arg(format!("--port={port}"))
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
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A headless Chromium session with the flags ../shared/TOOLCHAIN.md
/// found to work here (software WebGL2, no background traffic).
async fn browser(driver: &Driver, profile: &Path) -> Client {
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    let caps = json!({
        "browserName": "chrome",
        "goog:chromeOptions": {
            "binary": chromium,
            "args": [
                "--headless", "--no-sandbox", "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--window-size=800,600",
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
    let v: Value = http()
        .get(format!("{}/api/v1/worlds/1", server.url))
        .call()
        .expect("GET /api/v1/worlds/1")
        .body_mut()
        .read_json()
        .expect("JSON");
    let c = v["character_list"]
        .as_array()
        .expect("a character list")
        .iter()
        .find(|c| c["id"].as_u64() == Some(id))
        .unwrap_or_else(|| panic!("character {id} is not in world 1: {v}"));
    assert_eq!(c["controller"], "player");
    xyz(&c["position"])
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
    let dist = viewer_dist();
    let data = scratch_dir("viewer-online-data");
    let server = Server::start(&[
        "--viewer-dir",
        dist.to_str().expect("a UTF-8 path"),
        "--data-dir",
        data.to_str().expect("a UTF-8 path"),
    ]);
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
        assert!(moved > 0.3, "W for a second moved the character only {moved:.3} m");
        let s = state(&c).await;
        assert!(s["error"].is_null(), "the page shows an error: {s}");
        screenshot(&c, "online").await;
        c.close().await.expect("close the browser");
    });
}

/// A minimal static file host for `dir` (GET only), the kind a browser
/// demo would be put on: no API behind it.
fn static_host(dir: PathBuf) -> String {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let url = format!("http://{}", listener.local_addr().expect("address"));
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            let dir = dir.clone();
            std::thread::spawn(move || serve_file(stream, &dir));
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
            moved > 0.3,
            "W for a second moved the character only {moved:.3} m"
        );
        assert!(s["error"].is_null(), "the page shows an error: {s}");
        screenshot(&c, "offline").await;
        c.close().await.expect("close the browser");
    });
}

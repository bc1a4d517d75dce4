//! Helpers for the end-to-end tests: the real `footfall` binary, the real
//! assets in `../shared/data`, scratch directories.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The workspace root (this crate lives in `tests/`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// The real assets beside the checkout (`../shared/data`, or
/// `FOOTFALL_DATA`). Panics with a clear message when missing: these tests
/// are meant to run on the real files, not to skip.
pub fn data_path(file: &str) -> PathBuf {
    let dir = std::env::var_os("FOOTFALL_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("../shared/data"));
    let p = dir.join(file);
    assert!(
        p.exists(),
        "test asset {} is missing (expected ../shared/data beside the checkout, or FOOTFALL_DATA)",
        p.display()
    );
    p
}

/// Path of the `footfall` binary, built once per test process with the
/// same cargo and profile that built the tests.
pub fn footfall_bin() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        // target/<profile>/deps/<test> → target/<profile>
        let exe = std::env::current_exe().expect("current exe");
        let profile_dir = exe
            .parent()
            .and_then(Path::parent)
            .expect("target/<profile>/deps");
        let target_dir = profile_dir.parent().expect("target dir");
        let mut cmd = Command::new(cargo);
        cmd.current_dir(workspace_root())
            .args([
                "build",
                "--quiet",
                "-p",
                "footfall-server",
                "--bin",
                "footfall",
            ])
            .arg("--target-dir")
            .arg(target_dir);
        if profile_dir.file_name().is_some_and(|n| n == "release") {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("run cargo build");
        assert!(status.success(), "building the footfall binary failed");
        let bin = profile_dir.join(format!("footfall{}", std::env::consts::EXE_SUFFIX));
        assert!(bin.exists(), "{} not built", bin.display());
        bin
    })
}

/// Runs `footfall ARGS…` and returns its output.
pub fn footfall(args: &[&str]) -> Output {
    Command::new(footfall_bin())
        .args(args)
        .output()
        .expect("run footfall")
}

/// Runs `footfall ARGS…`, asserts success, returns stdout.
pub fn footfall_ok(args: &[&str]) -> String {
    let out = footfall(args);
    assert!(
        out.status.success(),
        "footfall {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

/// A fresh scratch directory under the target dir, removed and recreated.
pub fn scratch_dir(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("current exe");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>")
        .join("e2e-scratch")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

/// A real `footfall serve` on an ephemeral loopback port, killed when
/// dropped.
pub struct Server {
    child: std::process::Child,
    /// `http://127.0.0.1:PORT`
    pub url: String,
}

impl Server {
    /// Starts `footfall serve --addr 127.0.0.1:0 EXTRA…` and waits for the
    /// address it prints on its first line.
    pub fn start(extra: &[&str]) -> Server {
        use std::io::{BufRead, BufReader};
        let mut child = Command::new(footfall_bin())
            .args(["serve", "--addr", "127.0.0.1:0"])
            .args(extra)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("start footfall serve");
        let stdout = child.stdout.take().expect("piped stdout");
        let mut line = String::new();
        BufReader::new(stdout)
            .read_line(&mut line)
            .expect("read the server's first line");
        let url = line
            .trim()
            .rsplit(' ')
            .next()
            .filter(|u| u.starts_with("http://"))
            .unwrap_or_else(|| panic!("unexpected first line from the server: {line:?}"))
            .to_owned();
        Server { child, url }
    }

    /// The server's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The server's resident memory, bytes (Linux: /proc/PID/status).
    pub fn rss_bytes(&self) -> Option<u64> {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.pid())).ok()?;
        let kb: u64 = status
            .lines()
            .find(|l| l.starts_with("VmRSS:"))?
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()?;
        Some(kb * 1024)
    }

    /// CPU time the server has used so far, seconds (user + system).
    pub fn cpu_seconds(&self) -> Option<f64> {
        cpu_seconds(&format!("/proc/{}/stat", self.pid()))
    }

    /// Whether the process is still running.
    pub fn alive(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Server {
    /// `POST /api/v1/worlds` with `terrain` (e.g. `{"kind": "flat"}`),
    /// asserting it was created; returns the world's id.
    pub fn create_world(&self, terrain: serde_json::Value) -> u32 {
        let mut r = http()
            .post(format!("{}/api/v1/worlds", self.url))
            .send_json(serde_json::json!({ "terrain": terrain }))
            .expect("POST /api/v1/worlds");
        assert_eq!(r.status().as_u16(), 201);
        let v: serde_json::Value = r.body_mut().read_json().expect("JSON");
        v["id"].as_u64().expect("a world id") as u32
    }

    /// The Prometheus text of `GET /metrics`.
    pub fn metrics(&self) -> String {
        http()
            .get(format!("{}/metrics", self.url))
            .call()
            .expect("GET /metrics")
            .body_mut()
            .read_to_string()
            .expect("text")
    }
}

/// User + system CPU seconds of the process whose `stat` file is `path`
/// (Linux; clock ticks assumed 100 Hz, the kernel's USER_HZ).
pub fn cpu_seconds(path: &str) -> Option<f64> {
    let stat = std::fs::read_to_string(path).ok()?;
    // Fields after the command name (which may hold spaces) in parens.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// The value of the unlabelled sample `name` in Prometheus text (NaN when
/// absent).
pub fn metric(text: &str, name: &str) -> f64 {
    text.lines()
        .find(|l| l.starts_with(name) && l[name.len()..].starts_with(' '))
        .and_then(|l| l.rsplit(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

/// A blocking HTTP client that hands back 4xx/5xx responses instead of
/// turning them into errors (the tests check statuses and bodies).
pub fn http() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .build()
        .into()
}

/// A real WebSocket client of a world's stream, decoding frames with the
/// library's own decoder as the viewer does. Layouts are built from the
/// built-in models on this side and checked against the server's.
pub mod stream {
    use footfall::wire::{self, Baselines, ClientMessage, DecodedFrame, Layout, ServerMessage};
    use std::collections::HashMap;
    use std::net::TcpStream;
    use std::time::Duration;
    use tungstenite::{stream::MaybeTlsStream, Message, WebSocket};

    pub struct Client {
        pub socket: WebSocket<MaybeTlsStream<TcpStream>>,
        pub layouts: HashMap<u32, Layout>,
        pub baselines: Baselines,
        /// Text messages received (welcome, errors), in order.
        pub texts: Vec<ServerMessage>,
        /// Frames decoded, and bytes received in them.
        pub frames: usize,
        pub bytes: usize,
        /// Send an ack after each frame.
        pub ack: bool,
        /// The frame [`Client::read_reusing`] decodes into.
        scratch: DecodedFrame,
    }

    /// The layout of a built-in model, checked against the server's.
    fn layout_for(name: &str, info: &wire::LayoutInfo) -> Layout {
        let loco = footfall::world::demo::builtin(name).expect("a built-in model");
        let layout = Layout::new(&loco).expect("a layout");
        layout
            .check(info)
            .expect("the server's layout matches ours");
        layout
    }

    impl Client {
        /// Connects to `ws://HOST/api/v1/worlds/{world}/stream` and reads the
        /// welcome.
        pub fn connect(http_url: &str, world: u32) -> Client {
            Self::connect_with(http_url, world, None)
        }

        /// [`Client::connect`] with the socket's receive buffer fixed at
        /// `receive_buffer` bytes (no autotuning up to tens of megabytes):
        /// a client that stops reading then pushes back on the server
        /// within seconds, as a slow one on a real network would.
        pub fn connect_with(http_url: &str, world: u32, receive_buffer: Option<usize>) -> Client {
            let url = format!(
                "{}/api/v1/worlds/{world}/stream",
                http_url.replace("http://", "ws://")
            );
            let addr: std::net::SocketAddr = http_url
                .trim_start_matches("http://")
                .parse()
                .expect("http://IP:PORT");
            let sock = socket2::Socket::new(
                socket2::Domain::for_address(addr),
                socket2::Type::STREAM,
                None,
            )
            .expect("socket");
            if let Some(n) = receive_buffer {
                sock.set_recv_buffer_size(n).expect("SO_RCVBUF");
            }
            sock.connect(&addr.into()).expect("connect");
            let tcp: TcpStream = sock.into();
            tcp.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
            let (socket, _) = tungstenite::client(url.as_str(), MaybeTlsStream::Plain(tcp))
                .expect("websocket handshake");
            let mut c = Client {
                socket,
                layouts: HashMap::new(),
                baselines: Baselines::new(64),
                texts: Vec::new(),
                frames: 0,
                bytes: 0,
                ack: true,
                scratch: DecodedFrame::default(),
            };
            match c.read().expect("a first message") {
                Got::Text => {}
                Got::Frame(_) => panic!("the first message must be the welcome"),
            }
            c
        }

        pub fn send(&mut self, m: &ClientMessage) {
            self.socket
                .send(Message::Text(m.to_json().into()))
                .expect("send");
        }

        pub fn send_raw(&mut self, m: Message) -> Result<(), tungstenite::Error> {
            self.socket.send(m)
        }

        /// Reads one message; `None` when the socket closed.
        pub fn read(&mut self) -> Option<Got> {
            loop {
                let msg = match self.socket.read() {
                    Ok(m) => m,
                    Err(_) => return None,
                };
                match msg {
                    Message::Text(t) => {
                        let m = ServerMessage::parse(t.as_str()).expect("a valid server message");
                        self.learn(&m);
                        self.texts.push(m);
                        return Some(Got::Text);
                    }
                    Message::Binary(b) => {
                        let frame = self.decode(&b).expect("a valid frame");
                        self.frames += 1;
                        self.bytes += b.len();
                        if self.ack {
                            self.send(&ClientMessage::Ack {
                                tick: frame.header.tick,
                            });
                        }
                        return Some(Got::Frame(frame));
                    }
                    Message::Close(_) => return None,
                    _ => continue,
                }
            }
        }

        /// [`Client::read`] as a real client reads: each frame decoded into
        /// the same buffer (no allocation per frame once warm), acknowledged,
        /// and returned by reference; `Some(None)` for a text message.
        pub fn read_reusing(&mut self) -> Option<Option<&DecodedFrame>> {
            loop {
                let msg = self.socket.read().ok()?;
                match msg {
                    Message::Text(t) => {
                        let m = ServerMessage::parse(t.as_str()).expect("a valid server message");
                        self.learn(&m);
                        self.texts.push(m);
                        return Some(None);
                    }
                    Message::Binary(b) => {
                        let layouts = &self.layouts;
                        let base = &self.baselines;
                        wire::decode_into(
                            &b,
                            &|m| layouts.get(&m),
                            &|t, id| base.get(t, id),
                            &mut self.scratch,
                        )
                        .expect("a valid frame");
                        self.baselines.record(&self.scratch);
                        self.frames += 1;
                        self.bytes += b.len();
                        if self.ack {
                            let tick = self.scratch.header.tick;
                            self.send(&ClientMessage::Ack { tick });
                        }
                        return Some(Some(&self.scratch));
                    }
                    Message::Close(_) => return None,
                    _ => continue,
                }
            }
        }

        fn learn(&mut self, m: &ServerMessage) {
            let models = match m {
                ServerMessage::Welcome { models, .. } => models,
                ServerMessage::Models { models } => models,
                _ => return,
            };
            for info in models {
                self.layouts
                    .entry(info.model)
                    .or_insert_with(|| layout_for(&info.name, &info.layout));
            }
        }

        pub fn decode(&mut self, bytes: &[u8]) -> Result<DecodedFrame, footfall::Error> {
            let layouts = &self.layouts;
            let base = &self.baselines;
            let frame = wire::decode(bytes, &|m| layouts.get(&m), &|t, id| base.get(t, id))?;
            self.baselines.record(&frame);
            Ok(frame)
        }

        /// Reads frames until `ticks` simulation ticks have passed since
        /// the first one read (by the frames' tick numbers, so a slow
        /// machine waits longer rather than seeing less), calling `each`
        /// on every one.
        pub fn for_ticks(&mut self, ticks: u64, mut each: impl FnMut(&DecodedFrame)) {
            let mut first = None;
            loop {
                match self.read() {
                    Some(Got::Frame(f)) => {
                        each(&f);
                        let start = *first.get_or_insert(f.header.tick);
                        if f.header.tick >= start + ticks {
                            return;
                        }
                    }
                    Some(Got::Text) => {}
                    None => panic!("the stream closed"),
                }
            }
        }

        /// Reads frames until one of tick `tick` or later, and returns it.
        pub fn until_tick(&mut self, tick: u64) -> DecodedFrame {
            loop {
                match self.read() {
                    Some(Got::Frame(f)) if f.header.tick >= tick => return f,
                    Some(_) => {}
                    None => panic!("the stream closed"),
                }
            }
        }

        /// The next text message, skipping frames (at most `max` messages).
        pub fn next_text(&mut self, max: usize) -> Option<ServerMessage> {
            for _ in 0..max {
                match self.read()? {
                    Got::Text => return self.texts.last().cloned(),
                    Got::Frame(_) => {}
                }
            }
            None
        }
    }

    pub enum Got {
        Text,
        Frame(DecodedFrame),
    }
}

/// A TCP proxy on a loopback port that forwards every connection to
/// `upstream` (`http://IP:PORT`) with `delay` added in each direction:
/// a real network's latency between a browser and the server, for the
/// real page and the real server on either side. Bytes keep their order;
/// each chunk is held until `delay` after it arrived. Returns
/// `http://127.0.0.1:PORT`. Runs until the test process ends.
pub fn delaying_proxy(upstream: &str, delay: std::time::Duration) -> String {
    use std::net::{TcpListener, TcpStream};
    let target: std::net::SocketAddr = upstream
        .trim_start_matches("http://")
        .parse()
        .expect("http://IP:PORT");
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind the proxy");
    let url = format!("http://{}", listener.local_addr().expect("an address"));
    std::thread::spawn(move || {
        for client in listener.incoming() {
            let Ok(client) = client else { continue };
            let Ok(server) = TcpStream::connect(target) else {
                continue;
            };
            let _ = client.set_nodelay(true);
            let _ = server.set_nodelay(true);
            let (c2, s2) = match (client.try_clone(), server.try_clone()) {
                (Ok(c), Ok(s)) => (c, s),
                _ => continue,
            };
            pump(client, server, delay);
            pump(s2, c2, delay);
        }
    });
    url
}

/// Copies `from` to `to`, each chunk `delay` late (a reader thread stamps
/// chunks, a writer thread releases them when due).
fn pump(mut from: std::net::TcpStream, mut to: std::net::TcpStream, delay: std::time::Duration) {
    use std::io::{Read, Write};
    use std::time::Instant;
    let (tx, rx) = std::sync::mpsc::channel::<(Instant, Vec<u8>)>();
    std::thread::spawn(move || {
        let mut buf = vec![0u8; 64 * 1024];
        loop {
            match from.read(&mut buf) {
                Ok(0) | Err(_) => return,
                Ok(n) => {
                    if tx
                        .send((Instant::now() + delay, buf[..n].to_vec()))
                        .is_err()
                    {
                        return;
                    }
                }
            }
        }
    });
    std::thread::spawn(move || {
        while let Ok((due, bytes)) = rx.recv() {
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
            if to.write_all(&bytes).is_err() {
                break;
            }
        }
        let _ = to.shutdown(std::net::Shutdown::Write);
    });
}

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

/// A blocking HTTP client that hands back 4xx/5xx responses instead of
/// turning them into errors (the tests check statuses and bodies).
pub fn http() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .build()
        .into()
}

//! `--config FILE` (or `FOOTFALL_CONFIG`): `footfall serve`'s options from
//! a JSON file. Its values become the options' environment variables
//! (`"tick_hz": 30` → `FOOTFALL_TICK_HZ=30`) unless those are set
//! already, before the command line is parsed, so clap resolves every
//! option the same way: flag, then environment, then file, then default.

use anyhow::{bail, Context};
use std::path::PathBuf;

/// The options a config file may set (`serve::Args`' fields).
const KEYS: &[&str] = &[
    "addr",
    "max_upload_mb",
    "analyze_timeout_s",
    "analyze_concurrency",
    "data_dir",
    "tick_hz",
    "demo",
    "viewer_dir",
];

/// Reads the config file named by `--config` in `args` (or
/// `FOOTFALL_CONFIG`) into the environment. Call before parsing, while
/// the process has one thread.
pub fn apply(args: &[String]) -> anyhow::Result<()> {
    if args.get(1).map(String::as_str) != Some("serve") {
        return Ok(());
    }
    let from_args = args
        .windows(2)
        .find(|w| w[0] == "--config")
        .map(|w| w[1].clone())
        .or_else(|| {
            args.iter()
                .find_map(|a| a.strip_prefix("--config=").map(str::to_owned))
        });
    let Some(path) = from_args
        .or_else(|| std::env::var("FOOTFALL_CONFIG").ok())
        .map(PathBuf::from)
    else {
        return Ok(());
    };
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("reading the config file {}", path.display()))?;
    let map: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text)
        .with_context(|| format!("config file {} must be a JSON object", path.display()))?;
    for (key, value) in map {
        if !KEYS.contains(&key.as_str()) {
            bail!(
                "config file {}: unknown option '{key}' (known: {})",
                path.display(),
                KEYS.join(", ")
            );
        }
        let text = match value {
            serde_json::Value::String(s) => s,
            serde_json::Value::Number(n) => n.to_string(),
            serde_json::Value::Bool(b) => b.to_string(),
            other => bail!(
                "config file {}: option '{key}' must be a string, number or boolean, got {other}",
                path.display()
            ),
        };
        let var = format!("FOOTFALL_{}", key.to_ascii_uppercase());
        if std::env::var_os(&var).is_none() {
            std::env::set_var(var, text);
        }
    }
    Ok(())
}

//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The real third-party assets live beside the checkout in `../shared/data`
/// (never copied into the repository). `FOOTFALL_DATA` overrides.
pub fn data_path(file: &str) -> PathBuf {
    let dir = std::env::var_os("FOOTFALL_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data"));
    let p = dir.join(file);
    assert!(
        p.exists(),
        "test asset {} is missing: the project expects ../shared/data beside the checkout (or set FOOTFALL_DATA)",
        p.display()
    );
    p
}

pub fn read_data(file: &str) -> Vec<u8> {
    std::fs::read(data_path(file)).expect("read test asset")
}

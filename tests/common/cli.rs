//! Fixtures of the command-line tests.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// A calibration of the bundled session by `glovemap calibrate`, written
/// into `dir` (`cal.json`).
pub fn calibration(dir: &Path) -> PathBuf {
    let out = dir.join("cal.json");
    let st = Command::new(env!("CARGO_BIN_EXE_glovemap"))
        .args(["calibrate", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(st.success());
    out
}

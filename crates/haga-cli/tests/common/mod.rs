//! What the CLI integration tests share: the binary, a walking model, a short test sequence.

#![allow(clippy::unwrap_used, dead_code)] // tests may panic; not every test uses everything

use assert_cmd::Command;
use std::path::Path;

/// The `haga` binary.
pub fn haga() -> Command {
    Command::cargo_bin("haga").unwrap()
}

/// Learns the walking model from 07_01 into `path`.
pub fn learn_walk(path: &Path) {
    haga()
        .args(["learn", "--asf", "07.asf", "--amc", "07_01.amc", "--out"])
        .arg(path)
        .assert()
        .success();
}

/// Renders 10 frames of 07_02 (frames 1–40, every 4th = 30 Hz, side view) at `noise` into
/// `dir` with the independent renderer.
pub fn render_walk(dir: &Path, noise: u8) {
    haga()
        .args([
            "render",
            "--asf",
            "07.asf",
            "--amc",
            "07_02.amc",
            "--frames",
            "1..40",
            "--every",
            "4",
            "--noise",
        ])
        .arg(noise.to_string())
        .arg("--out")
        .arg(dir)
        .assert()
        .success();
}

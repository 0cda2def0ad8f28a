//! The viewer's frame times in a real window: `glovemap view --bench-frames`
//! with the session played at 100 samples a second (the pose changes every
//! frame, as under a 100 Hz live stream), without and with the workspace
//! clouds, and attached to a live 100 Hz stream (`glovemap glove-feed`).
//! Prints one JSON line per case (interval, CPU work and, where the device has
//! timestamp queries, the GPU time of the 3D view and of egui's pass, p50 /
//! p90 / p99 ms, and the adapter). Needs a display: run under `xvfb-run -a cargo bench --bench viewer`.
//! A benchmark, not a test: it measures, it asserts nothing.

use std::process::Command;

fn main() {
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        eprintln!("viewer bench: no display (run under xvfb-run -a); skipped");
        return;
    }
    let exe = env!("CARGO_BIN_EXE_glovemap");
    // The live case: a glove stand-in sends the bundled session's samples at
    // 100 frames a second, and the viewer draws the newest one each frame.
    let live = "udp://127.0.0.1:9431";
    for (name, extra) in [
        ("no cloud", vec![]),
        ("two clouds (Figs. 5 and 7)", vec!["--workspaces"]),
        (
            "two clouds, live 100 Hz stream",
            vec!["--workspaces", "--live", live],
        ),
    ] {
        let feed = extra.contains(&"--live").then(|| {
            Command::new(exe)
                .args(["glove-feed", "--to", live, "--count", "100000"])
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
        });
        let out = Command::new(exe)
            .args(["view", "--bench-frames", "300"])
            .args(&extra)
            .output();
        if let Some(Ok(mut f)) = feed {
            let _ = f.kill();
            let _ = f.wait();
        }
        match out {
            Ok(o) if o.status.success() => {
                let json = String::from_utf8_lossy(&o.stdout);
                println!("viewer 1280x720, {name}: {}", json.trim());
            }
            Ok(o) => eprintln!(
                "viewer bench ({name}) failed: {}",
                String::from_utf8_lossy(&o.stderr)
            ),
            Err(e) => eprintln!("viewer bench ({name}): {e}"),
        }
    }
}

//! The `glovemap` command line: a thin edge over the library.

use std::process::ExitCode;

mod cli;

fn main() -> ExitCode {
    quiet_device_select();
    match cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is_stdout_closed() => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("glovemap: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// Mesa's Vulkan device-select layer connects to a Wayland display to order
/// the GPUs and, where there is no session (SSH, CI, Xvfb), prints "error:
/// XDG_RUNTIME_DIR is invalid or not set" on every adapter request: harmless,
/// but it reads as a failure. Without a session the layer has nothing to
/// choose by, so it is switched off (unless `NODEVICE_SELECT` is set). Done
/// first, while the process has one thread.
fn quiet_device_select() {
    let unset = |k: &str| std::env::var_os(k).is_none_or(|v| v.is_empty());
    if unset("XDG_RUNTIME_DIR") && std::env::var_os("NODEVICE_SELECT").is_none() {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

//! Tests that need a graphics adapter or a display skip, with a message that
//! says what is missing, on a machine without them; `GLOVEMAP_REQUIRE_GPU=1`
//! (set by `.ci/run`) makes them fail there instead, so CI always runs them.

/// Whether GPU and display tests must run (`GLOVEMAP_REQUIRE_GPU=1`).
pub fn required() -> bool {
    std::env::var("GLOVEMAP_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

/// Skips (None, with a message) or, under `GLOVEMAP_REQUIRE_GPU=1`, fails.
pub fn skip<T>(why: &str) -> Option<T> {
    assert!(
        !required(),
        "{why}; GLOVEMAP_REQUIRE_GPU=1 says this machine must run the GPU and display tests"
    );
    // Straight to the terminal: the test harness captures eprintln! of
    // passing tests, and a skip must be seen.
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {}: {why} (install Mesa and Xvfb, see the README's prerequisites; \
         GLOVEMAP_REQUIRE_GPU=1 fails instead)",
        std::thread::current().name().unwrap_or("a test")
    );
    None
}

/// A headless adapter, or a skip.
pub fn gpu() -> Option<glovemap::render::Gpu> {
    match glovemap::render::Gpu::headless() {
        Ok(g) => {
            eprintln!("adapter: {}", g.describe());
            Some(g)
        }
        Err(_) => skip("no graphics adapter"),
    }
}

/// Whether there is an adapter (the check behind [`gpu`]), or a skip.
pub fn adapter() -> Option<()> {
    gpu().map(|_| ())
}

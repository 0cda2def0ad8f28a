//! The `glovemap` command line: a thin edge over the library.

use std::process::ExitCode;

mod cli;

fn main() -> ExitCode {
    match cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("glovemap: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

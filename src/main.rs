//! The `glovemap` command line: a thin edge over the library.

use std::process::ExitCode;

mod cli;
mod cli_calib;
mod cli_render;
mod cli_stream;
mod cli_view;

fn main() -> ExitCode {
    match cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("glovemap: error: {e:#}");
            ExitCode::from(cli::exit_code(&e))
        }
    }
}

//! The `rotorsweep` binary: parse, run, and print the error chain on failure.

use std::process::ExitCode;

fn main() -> ExitCode {
    match rotorsweep::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err}");
            for cause in err.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}

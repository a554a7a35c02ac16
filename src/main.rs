//! The `rotorsweep` binary: parse, run, and print the error chain on failure.

use std::process::ExitCode;

fn main() -> ExitCode {
    if let Some(missing) = missing_cpu_features() {
        eprintln!(
            "error: this build of rotorsweep needs the CPU feature {missing} (it is built for \
             x86-64-v3 by .cargo/config.toml); rebuild for this CPU with \
             RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release"
        );
        return ExitCode::FAILURE;
    }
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

/// The first CPU feature the build was compiled to use that this CPU lacks (a clear message
/// instead of an illegal-instruction crash).
fn missing_cpu_features() -> Option<&'static str> {
    #[cfg(target_arch = "x86_64")]
    {
        if cfg!(target_feature = "avx2") && !std::arch::is_x86_feature_detected!("avx2") {
            return Some("avx2");
        }
        if cfg!(target_feature = "fma") && !std::arch::is_x86_feature_detected!("fma") {
            return Some("fma");
        }
    }
    None
}

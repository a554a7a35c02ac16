//! The `rotorsweep` binary: parse, run, and print the error chain on failure.

use std::process::ExitCode;

fn main() -> ExitCode {
    if let Some(missing) = missing_cpu_features() {
        rotorsweep::say!(
            "error: this build of rotorsweep needs the CPU feature {missing} (it is built for \
             x86-64-v3 by .cargo/config.toml); rebuild for this CPU with \
             RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release"
        );
        return ExitCode::FAILURE;
    }
    quiet_gpu_runtime_dir();
    match rotorsweep::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            rotorsweep::say!("error: {err}");
            for cause in err.chain().skip(1) {
                rotorsweep::say!("  caused by: {cause}");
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

/// Mesa's Wayland probe (lavapipe, llvmpipe) prints `error: XDG_RUNTIME_DIR is invalid or not
/// set in the environment.` when the variable is unset or not an absolute path, which reads
/// like a failure of the run. Before any GPU instance exists, point it at a private runtime
/// directory (`$TMPDIR/rotorsweep-runtime-UID`, mode 0700, owned by this user). A directory
/// that cannot be made private is left alone: then the line appears, harmlessly.
fn quiet_gpu_runtime_dir() {
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
        let valid = std::env::var_os("XDG_RUNTIME_DIR")
            .map(std::path::PathBuf::from)
            .is_some_and(|p| p.is_absolute() && p.is_dir());
        if valid {
            return;
        }
        let Ok(uid) = std::fs::metadata("/proc/self").map(|m| m.uid()) else {
            return;
        };
        let dir = std::env::temp_dir().join(format!("rotorsweep-runtime-{uid}"));
        let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        let private = std::fs::symlink_metadata(&dir)
            .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.permissions().mode() & 0o077 == 0);
        if private {
            // SAFETY: called first thing in `main`, before any other thread exists, so no
            // other thread can read the environment concurrently.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}

//! Helpers shared by the integration tests.

use rotorsweep::model::Params;
use std::path::Path;
use std::process::{Command, Output};

/// `paper_printed` with the given support stiffness.
pub fn params_kt(kt: f64) -> Params {
    let mut p = Params::default();
    p.set_f64("kt", kt).unwrap();
    p
}

/// Relative difference |a − b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Runs the `rotorsweep` binary.
pub fn rotorsweep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rotorsweep"))
        .args(args)
        .output()
        .expect("the binary runs")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A fresh temporary directory (removed on drop).
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary directory")
}

/// Writes `contents` to `dir/name` and returns the path, for command-line arguments.
pub fn write_file(dir: &Path, name: &str, contents: impl AsRef<[u8]>) -> String {
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path_str(&path).to_string()
}

/// A small no-rub sweep, 4 speeds × 2 support stiffnesses, that every path handles in a
/// second: what the tests sweep when the spec itself is not the subject.
pub const SMALL: &str = r#"
preset = "paper_printed"
[axes]
speed = [500.0, 900.0, 1300.0, 1700.0]
kt = [2.5e6, 2.5e7]
kr = [0.0]
[integration]
steps_per_rev = 256
transient_revs = 40
sampled_revs = 30
"#;

/// Runs `rotorsweep sweep ARGS` with the environment `env` added (and no fault injection
/// inherited from the test's own environment).
pub fn run_sweep(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rotorsweep"));
    cmd.arg("sweep").args(args).env_remove("ROTORSWEEP_FAULT");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("the binary runs")
}

/// Writes `spec` to `dir/name.toml` and sweeps it into `dir/name` with `backend` flags;
/// the run must succeed.
pub fn sweep(dir: &Path, name: &str, spec: &str, backend: &[&str]) -> std::path::PathBuf {
    let path = write_file(dir, &format!("{name}.toml"), spec);
    let out = dir.join(name);
    let mut args = vec![path.as_str(), "--out", path_str(&out)];
    args.extend_from_slice(backend);
    let o = run_sweep(&args, &[]);
    assert!(o.status.success(), "{name}: {}", stderr(&o));
    out
}

pub fn path_str(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Least-squares slope of log(y) against log(x).
pub fn log_log_slope(x: &[f64], y: &[f64]) -> f64 {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

/// The GPU APIs the tests must cover (`ROTORSWEEP_REQUIRE_GPU`, as scripts/test.sh sets it).
pub fn required_gpus() -> Vec<String> {
    std::env::var("ROTORSWEEP_REQUIRE_GPU")
        .unwrap_or_default()
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

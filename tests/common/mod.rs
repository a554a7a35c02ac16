//! Helpers shared by the integration tests: running the binary and its sweeps, reading
//! tables by column name, copying directories, asserting refusals, and the GPU policy
//! ([`gpu`]).

pub mod gpu;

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

/// The `rotorsweep` binary as a command, with no fault injected from the environment.
pub fn command() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rotorsweep"));
    cmd.env_remove("ROTORSWEEP_FAULT");
    cmd
}

/// Runs the `rotorsweep` binary.
pub fn rotorsweep(args: &[&str]) -> Output {
    command().args(args).output().expect("the binary runs")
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
    let mut cmd = command();
    cmd.arg("sweep").args(args);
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

pub use gpu::{gpu_backends, gpu_cli_apis, gpu_contexts};

/// A CSV file of a results directory read by column name, with the `csv` crate (not the
/// product's own reader, which is what the tests check).
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn read(path: &Path) -> Csv {
        let mut reader = csv::Reader::from_path(path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let header = reader.headers().unwrap().iter().map(String::from).collect();
        let rows = reader
            .records()
            .map(|r| r.unwrap().iter().map(String::from).collect())
            .collect();
        Csv { header, rows }
    }

    /// The index of column `name` (panics naming it when absent).
    pub fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }

    /// The cells of column `name`.
    pub fn column(&self, name: &str) -> Vec<&str> {
        let c = self.col(name);
        self.rows.iter().map(|r| r[c].as_str()).collect()
    }

    /// The numbers of column `name` (NaN for an empty cell).
    pub fn numbers(&self, name: &str) -> Vec<f64> {
        self.column(name)
            .into_iter()
            .map(|v| {
                if v.is_empty() {
                    f64::NAN
                } else {
                    v.parse().unwrap()
                }
            })
            .collect()
    }

    /// The cell of row `k` in column `name`.
    pub fn cell(&self, k: usize, name: &str) -> &str {
        &self.rows[k][self.col(name)]
    }

    /// Every row as named cells.
    pub fn records(&self) -> Vec<std::collections::HashMap<String, String>> {
        self.rows
            .iter()
            .map(|r| self.header.iter().cloned().zip(r.iter().cloned()).collect())
            .collect()
    }
}

/// Replaces cell `column` of data row `row` of the CSV file `path` by `edit(old)` (a
/// tampered results file).
pub fn edit_cell(path: &Path, row: usize, column: &str, edit: impl Fn(&str) -> String) {
    let mut table = Csv::read(path);
    let c = table.col(column);
    table.rows[row][c] = edit(&table.rows[row][c]);
    let mut text = table.header.join(",") + "\n";
    for r in &table.rows {
        text += &(r.join(",") + "\n");
    }
    std::fs::write(path, text).unwrap();
}

/// Replaces the `index`-th f32 value of the NPY file `path` by `edit(old)`.
pub fn edit_npy_f32(path: &Path, index: usize, edit: impl Fn(f32) -> f32) {
    let mut bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let header = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let at = 10 + header + 4 * index;
    let v = f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
    bytes[at..at + 4].copy_from_slice(&edit(v).to_le_bytes());
    std::fs::write(path, bytes).unwrap();
}

/// Copies `from` into `to` (created), subdirectories (`.partial`, `plots`) included.
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let kind = e.file_type().unwrap();
        if kind.is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else if kind.is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// A refusal: a clean non-zero exit (1, or 2 for a flag the parser refuses; no panic, no
/// signal), an `error: ` message that names `needle`.
pub fn assert_refused(o: &Output, needle: &str, what: &str) {
    let err = stderr(o);
    assert!(
        !o.status.success(),
        "{what}: succeeded, expected a refusal naming {needle:?}"
    );
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "{what}: exit {:?}: {err}",
        o.status.code()
    );
    assert!(!err.contains("panicked"), "{what} panicked: {err}");
    assert!(
        err.lines().any(|l| l.starts_with("error: ")),
        "{what}: no error line in {err}"
    );
    assert!(
        err.contains(needle),
        "{what}: message {err:?} does not name {needle:?}"
    );
}

/// The batches (`.bin` part files) persisted so far in the parts directory `parts`
/// (`DIR/.partial/shard-IIII-of-NNNN`); 0 while it does not exist.
pub fn persisted_parts(parts: &Path) -> usize {
    std::fs::read_dir(parts)
        .map(|d| {
            d.filter(|e| {
                e.as_ref()
                    .unwrap()
                    .path()
                    .extension()
                    .is_some_and(|x| x == "bin")
            })
            .count()
        })
        .unwrap_or(0)
}

/// The first TOML example of docs/model-file.md (the Jeffcott model).
pub fn model_file_example() -> String {
    let doc = std::fs::read_to_string("docs/model-file.md").unwrap();
    let after = doc.split("```toml\n").nth(1).expect("a ```toml block");
    after.split("```").next().unwrap().to_string()
}

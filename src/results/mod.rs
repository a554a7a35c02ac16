//! The results directory of a sweep: `manifest.json`, `instances.csv`, `poincare.npy` and
//! the other tables and arrays ([`columns`] defines every file's columns and units), streamed
//! by [`writer`], read back checked by [`reader`] (every table through [`table`]), and the
//! shard and part files of a run in progress ([`shard`]).

pub mod columns;
mod curves;
pub mod manifest;
pub mod reader;
pub mod shard;
pub mod table;
pub mod writer;

pub use reader::Results;
pub use writer::ResultsWriter;

/// File names inside a results directory.
pub const MANIFEST: &str = "manifest.json";
pub const INSTANCES: &str = "instances.csv";
pub const POINCARE: &str = "poincare.npy";
pub const SERIES: &str = "series.npy";
/// The stator (casing) acceleration at the series samples (`outputs.casing_acceleration`).
pub const CASING: &str = "casing.npy";
/// Starts recorded (initial offsets, samples, continuations).
pub const INITIAL: &str = "initial.npy";
pub const ATTRACTORS: &str = "attractors.csv";
/// With starts and λ: each parameter point's escapes from chaos and their rate
/// (analysis::escape), and the survival curve of its at-risk starts.
pub const ESCAPES: &str = "escapes.csv";
pub const SURVIVAL: &str = "survival.csv";
pub const HYSTERESIS: &str = "hysteresis.csv";
/// Ramps: one row per instance and speed bin (analysis::runup).
pub const RUNUP: &str = "runup.csv";
/// What is derived from a results directory and replaced or removed with it: the figures
/// (`plot`), the ledger of `verify`, the page of `report`.
pub const PLOTS: &str = "plots";
pub const VERIFY_JSON: &str = "verify.json";
pub const REPORT_HTML: &str = "report.html";
pub const DERIVED: [&str; 3] = [PLOTS, VERIFY_JSON, REPORT_HTML];
/// Critical speeds and separation margins (analysis::criticals), of ramps and of
/// constant-speed amplitude–speed curves.
pub const CRITICALS: &str = "criticals.csv";

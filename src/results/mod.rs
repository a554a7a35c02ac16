//! The results directory of a sweep: `manifest.json`, `instances.csv`, `poincare.npy`,
//! `series.npy`. Written once, read by `verify` (and `plot`) without recomputing.

pub mod manifest;
pub mod reader;
pub mod shard;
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
pub const HYSTERESIS: &str = "hysteresis.csv";
/// Ramps: one row per instance and speed bin (analysis::runup).
pub const RUNUP: &str = "runup.csv";

/// Columns of initial.npy: the 32 scaled states at the start (u in µm, w = du/dτ in µm/rad,
/// in the order of model.md §1), then the cage and rotor angles in turns.
pub const INITIAL_COLUMNS: [&str; 34] = [
    "u_xrp",
    "u_yrp",
    "u_xrR",
    "u_yrR",
    "u_xrL",
    "u_yrL",
    "u_xwR",
    "u_ywR",
    "u_xwL",
    "u_ywL",
    "u_xbR",
    "u_ybR",
    "u_xbL",
    "u_ybL",
    "u_xc",
    "u_yc",
    "w_xrp",
    "w_yrp",
    "w_xrR",
    "w_yrR",
    "w_xrL",
    "w_yrL",
    "w_xwR",
    "w_ywR",
    "w_xwL",
    "w_ywL",
    "w_xbR",
    "w_ybR",
    "w_xbL",
    "w_ybL",
    "w_xc",
    "w_yc",
    "cage_turns",
    "rotor_turns",
];

/// Columns of the Poincaré array (last axis of poincare.npy).
pub const POINCARE_COLUMNS: [&str; 4] = ["x_um", "y_um", "vx_mm_s", "vy_mm_s"];
/// Columns of the series array (last axis of series.npy).
pub const SERIES_COLUMNS: [&str; 2] = ["x_um", "y_um"];
/// Columns of casing.npy: the stator acceleration [m/s²].
pub const CASING_COLUMNS: [&str; 2] = ["ax_m_s2", "ay_m_s2"];

/// The observable columns of instances.csv after the axis columns.
pub const OBSERVABLE_COLUMNS: [&str; 10] = [
    "status",
    "p2p_x_um",
    "p2p_y_um",
    "r_max_um",
    "rub_fraction",
    "max_rub_force_n",
    "fail_rev",
    "lyapunov_per_rev",
    "poincare_clusters",
    "class",
];

/// Orders whose amplitude instances.csv reports when the series is stored: 0.5X, 1X, 2X,
/// 3X, then the ball-passage order BN and 2·BN (appended per sweep).
pub const FIXED_ORDERS: [(&str, f64); 4] = [("0.5x", 0.5), ("1x", 1.0), ("2x", 2.0), ("3x", 3.0)];
/// Strongest lines of the disk x spectrum listed per instance.
pub const LISTED_LINES: usize = 3;

//! One run-up or coast-down (docs/model.md §10), on the RKF45 f64 reference or the RK4 twin
//! of `instance`, order-tracked with the sweep's own definitions (analysis::runup), and its
//! files: runup.csv, series.csv (t, ω, disk x, y) and summary.json.

use super::{default_steps_per_rev, sample_decimation};
use crate::analysis::runup::{self, RUNUP_COLUMNS, Summary};
use crate::instance::reference::reference_instance;
use crate::instance::twin::integrate_instance;
use crate::instance::{InstanceResult, InstanceSetup};
use crate::io::{format_number, human_bytes, write_atomic, write_json_atomic};
use crate::model::modal::rk4_step_limit;
use crate::model::phase::MAX_STEPS_PER_REV;
use crate::model::ramp::{MAX_RAMP_STEPS, Ramp};
use crate::model::{Params, static_equilibrium};
use crate::plan::RampSpec;
use crate::plan::stability::{GuardSite, StabilityCase, guard, ramp_revolutions};
use crate::vocab::{Column, Integration, Precision, header, long_name_map, unit_map};
use anyhow::{Result, bail};
use std::f64::consts::TAU;
use std::path::Path;

/// The columns of a ramp run's series.csv: time and speed, the disk's deviation from static.
pub const RAMP_SERIES_CSV: [Column; 4] = [
    Column::new("t_s", "s"),
    Column::new("speed_rad_s", "rad/s"),
    Column::new("x_um", "µm"),
    Column::new("y_um", "µm"),
];

/// The integrator of a ramp run.
#[derive(Clone, Copy, Debug)]
pub enum RampMethod {
    /// Adaptive RKF45 in f64 at this relative (and absolute) tolerance.
    Rkf45 {
        rtol: f64,
    },
    Rk4 {
        precision: Precision,
    },
}

/// What to run: the ramp, its settling at the start speed, the steps and samples.
#[derive(Clone, Copy, Debug)]
pub struct RampConfig {
    pub spec: RampSpec,
    pub rate: f64,
    pub transient_revs: u32,
    /// RK4 steps per revolution [default: h ≤ 10 µs at the fastest speed].
    pub steps_per_rev: Option<u32>,
    /// Series samples per revolution (rounded so that it divides the steps).
    pub samples_per_rev: u32,
    pub method: RampMethod,
}

/// A ramp run checked and ready: its ramp, speed bins, steps and the instance.
pub struct PreparedRamp {
    pub ramp: Ramp,
    pub edges: Vec<f64>,
    pub integration: Integration,
    pub setup: InstanceSetup,
    pub method: RampMethod,
}

/// A finished ramp run.
pub struct RampRun {
    pub prepared: PreparedRamp,
    pub result: InstanceResult,
    pub bins: Vec<runup::Bin>,
    pub summary: Summary,
    /// The integrator in words, for the report.
    pub method: String,
    pub elapsed_s: f64,
}

impl RampConfig {
    /// Checks the ramp and sets it up for `p`: the ramp and its bins (spec's rules), the
    /// steps (accuracy at the fastest speed, the stability guard at the slowest), the ramp
    /// bound, the samples and the memory the series takes.
    pub fn prepare(&self, p: &Params) -> Result<PreparedRamp> {
        let edges = self
            .spec
            .edges_named(["--ramp-from", "--ramp-to", "--bin-width"])?;
        let ramp = self.spec.ramp(self.rate, "--ramp-rate")?;
        let eq = static_equilibrium(p)?;
        let fastest = ramp.from.max(ramp.to);
        let slowest = ramp.from.min(ramp.to).min(ramp.end_speed());
        let n = match self.steps_per_rev {
            Some(n) if !(1..=MAX_STEPS_PER_REV).contains(&n) => {
                bail!("--steps-per-rev {n}: must be between 1 and {MAX_STEPS_PER_REV}")
            }
            Some(n) => n,
            None => default_steps_per_rev(fastest),
        };
        if let RampMethod::Rk4 { .. } = self.method {
            let case = StabilityCase::single(slowest, rk4_step_limit(p, &eq)?);
            guard(&[case], n, GuardSite::SimulateRamp)?;
        }
        let revs = ramp.revolutions();
        let Some(sampled_revs) = ramp_revolutions(revs, self.transient_revs, n) else {
            bail!(
                "--ramp-rate {}: the ramp takes {revs} revolutions, more than the {MAX_RAMP_STEPS} steps a ramp may take at {n} per revolution: ramp faster",
                self.rate
            );
        };
        if self.samples_per_rev < 4 {
            bail!(
                "--samples-per-rev {}: must be at least 4",
                self.samples_per_rev
            );
        }
        let per_rev = n / sample_decimation(n, self.samples_per_rev);
        let held = revs * per_rev as u64 * 2 * 8;
        let available = crate::io::available_memory().unwrap_or(8 << 30);
        if held > available / 2 {
            bail!(
                "--samples-per-rev {}: the ramp's {revs} revolutions hold about {} of series in memory, {} is available: lower --samples-per-rev",
                self.samples_per_rev,
                human_bytes(held),
                human_bytes(available)
            );
        }
        let integration = Integration {
            steps_per_rev: n,
            transient_revs: self.transient_revs,
            sampled_revs,
            series_per_rev: per_rev,
            lyapunov: false,
            states: false,
            ramp_bins: edges.len() as u32 - 1,
            casing: false,
            settle: false,
        };
        let setup = InstanceSetup::new(p, &eq, ramp.from, n).with_ramp(ramp, p.mrp * p.e, &edges);
        Ok(PreparedRamp {
            ramp,
            edges,
            integration,
            setup,
            method: self.method,
        })
    }
}

/// Runs a prepared ramp of `p` and order-tracks it.
pub fn run_ramp(p: &Params, prepared: PreparedRamp) -> RampRun {
    let integ = &prepared.integration;
    let start = std::time::Instant::now();
    let (result, method) = match prepared.method {
        RampMethod::Rkf45 { rtol } => (
            reference_instance(&prepared.setup, p, integ, rtol),
            format!("rkf45 (rtol {rtol:e})"),
        ),
        RampMethod::Rk4 { precision } => (
            match precision {
                Precision::F64 => integrate_instance::<f64>(&prepared.setup, integ, 0.0),
                Precision::F32 => integrate_instance::<f32>(&prepared.setup, integ, 0.0),
            },
            format!(
                "rk4 {precision:?}, {} steps per revolution",
                integ.steps_per_rev
            ),
        ),
    };
    let elapsed_s = start.elapsed().as_secs_f64();
    let starts = runup::bin_starts(&prepared.ramp, &prepared.edges);
    let bins = runup::bins(&prepared.ramp, &starts, &result.bins);
    let summary = runup::summary(&bins);
    RampRun {
        prepared,
        result,
        bins,
        summary,
        method,
        elapsed_s,
    }
}

/// Writes a ramp run's runup.csv, series.csv and summary.json into `dir` (which exists),
/// each atomically.
pub fn write_ramp(run: &RampRun, p: &Params, preset: &str, dir: &Path) -> Result<()> {
    let ramp = &run.prepared.ramp;
    let integ = &run.prepared.integration;
    let mut table = header(&RUNUP_COLUMNS) + "\n";
    for b in &run.bins {
        table += &(b.csv_row(0) + "\n");
    }
    write_atomic(&dir.join("runup.csv"), table.as_bytes())?;
    let per_rev = integ.series_per_rev;
    let mut series = header(&RAMP_SERIES_CSV) + "\n";
    for (j, s) in run.result.series.iter().enumerate() {
        let phi = TAU * (j + 1) as f64 / per_rev as f64;
        series += &format!(
            "{},{},{},{}\n",
            format_number(ramp.time_at(phi)),
            format_number(ramp.speed_at(phi)),
            format_number(s[0]),
            format_number(s[1])
        );
    }
    write_atomic(&dir.join("series.csv"), series.as_bytes())?;
    let summary = &run.summary;
    let edges = &run.prepared.edges;
    let report = serde_json::json!({
        "program_version": env!("CARGO_PKG_VERSION"),
        "ramp": ramp,
        "method": run.method,
        "steps_per_rev": integ.steps_per_rev,
        "transient_revs": integ.transient_revs,
        "revolutions": ramp.revolutions(),
        "bin_width_rad_s": (edges[1] - edges[0]).abs(),
        "status": run.result.status.name(),
        "peak_p2p_x_um": summary.peak_p2p_x,
        "peak_speed_rad_s": summary.peak_speed,
        "peak_amp_1x_um": summary.peak_amp_1x,
        "rub_onset_speed_rad_s": summary.rub_onset_speed,
        "rub_end_speed_rad_s": summary.rub_end_speed,
        "series_samples_per_rev": per_rev,
        "elapsed_s": run.elapsed_s,
        "units": {
            "runup.csv": unit_map(&RUNUP_COLUMNS),
            "series.csv": unit_map(&RAMP_SERIES_CSV),
        },
        "long_names": {
            "runup.csv": long_name_map(&RUNUP_COLUMNS),
            "series.csv": long_name_map(&RAMP_SERIES_CSV),
        },
        "preset": preset,
        "params": p,
    });
    write_json_atomic(&dir.join("summary.json"), &report)
}

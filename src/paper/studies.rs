//! What every study of the paper shares: a sweep planned to pass the stability guard, a
//! reference simulation, resonance peaks and the formatting of measured numbers.

use crate::integrate::rkf45::Rkf45Options;
use crate::model::Params;
use crate::plan::{Plan, SweepSpec};
use crate::results::Results;
use crate::runner::run_sweep;
use crate::simulate::{Method, Run, RunConfig, simulate};
use crate::sweep::Backend;
use anyhow::{Context, Result};
use std::path::Path;

/// The plan of `spec` with steps_per_rev raised, where the RK4 stability guard needs it, to
/// the smallest multiple of 32 that passes it (a multiple of the series decimation too).
pub fn stable_plan(mut spec: SweepSpec) -> Result<Plan> {
    let needed = Plan::reopen(spec.clone())?.min_stable_steps_per_rev()?;
    let n = &mut spec.integration.steps_per_rev;
    if needed > *n as u64 {
        let step = if spec.outputs.series {
            spec.outputs.series_samples_per_rev.max(32)
        } else {
            32
        } as u64;
        *n = u32::try_from(needed.div_ceil(step) * step).context("steps per revolution")?;
    }
    Plan::new(spec)
}

/// Runs a sweep given as TOML text into `dir` (planned to pass the stability guard) and
/// reads it back, with a label of the integration it used.
pub(super) fn sweep(
    spec: &str,
    dir: &Path,
    backend: &mut dyn Backend,
) -> Result<(Results, String)> {
    let spec: SweepSpec = toml::from_str(spec).context("internal sweep spec")?;
    let plan = stable_plan(spec)?;
    crate::io::create_output_dir(dir)?;
    run_sweep(&plan, backend, dir, false)?;
    let label = format!(
        "RK4 {}, {} steps/rev, {} + {} revs",
        backend.info().precision.name(),
        plan.integration.steps_per_rev,
        plan.integration.transient_revs,
        plan.integration.sampled_revs
    );
    Ok((Results::open(dir)?, label))
}

/// The label of the RKF45 runs of `simulate_into`.
pub(super) fn rkf45_label() -> String {
    let o = Rkf45Options::default();
    format!("RKF45 f64, rtol {:e}, atol {:e}", o.rtol, o.atol)
}

pub(super) fn simulate_into(
    p: &Params,
    speed: f64,
    t_end: f64,
    steady: f64,
    dir: &Path,
) -> Result<Run> {
    let run = simulate(
        p,
        &RunConfig {
            speed,
            t_end,
            steady_from: steady,
            method: Method::Rkf45(Rkf45Options::default()),
            samples_per_rev: 128,
        },
    )?;
    crate::io::create_output_dir(dir)?;
    crate::simulate::write_outputs(&run, p, "paper", 0.0, dir)?;
    Ok(run)
}

/// Local maxima of a curve that stand out: at least 25 % of the largest value and 20 % above
/// the lower of the valleys on either side.
pub fn resonance_peaks(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let top = y
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let mut peaks = Vec::new();
    for i in 1..y.len().saturating_sub(1) {
        if !(y[i] > y[i - 1] && y[i] >= y[i + 1] && y[i] >= 0.25 * top) {
            continue;
        }
        let left = y[..i].iter().copied().fold(f64::INFINITY, f64::min);
        let right = y[i + 1..].iter().copied().fold(f64::INFINITY, f64::min);
        let valley = left.max(right);
        if y[i] >= 1.2 * valley {
            peaks.push((x[i], y[i]));
        }
    }
    peaks
}

pub(super) fn col(r: &Results, name: &str) -> Result<Vec<f64>> {
    let c = r.column(name)?;
    Ok((0..r.instances.rows.len()).map(|k| r.value(k, c)).collect())
}

pub(super) fn fmt_peaks(p: &[(f64, f64)]) -> String {
    if p.is_empty() {
        return "none".into();
    }
    p.iter()
        .map(|(s, a)| format!("{s:.0} rad/s ({a:.1} µm)"))
        .collect::<Vec<_>>()
        .join(", ")
}

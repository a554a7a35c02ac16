//! What a `simulate` run must satisfy before it runs, each refusal naming the flag: its time
//! span against the integer clock and its steady window, its samples, the integrator's
//! settings, the RK4 stability guard (plan::stability, the sweeps' own), and the memory and
//! disk its series takes.

use super::{Method, RunConfig, footprint, recorded_samples_per_rev, revolutions};
use crate::io::human_bytes;
use crate::model::modal::rk4_step_limit;
use crate::model::phase::MAX_STEPS_PER_REV;
use crate::model::{Params, static_equilibrium};
use crate::plan::stability::{GuardSite, StabilityCase, guard};
use anyhow::{Context, Result, bail};
use std::f64::consts::TAU;
use std::path::Path;

impl RunConfig {
    /// Refuses a run that cannot be integrated as asked (see the module docs);
    /// `steps_given`: the RK4 steps per revolution came from `--steps-per-rev`.
    pub fn check(&self, p: &Params, steps_given: bool) -> Result<()> {
        let (speed, t_end) = (self.speed, self.t_end);
        let rev_s = TAU / speed;
        revolutions(speed, t_end).context("--t-end")?;
        if t_end < rev_s {
            bail!(
                "--t-end {t_end} s is shorter than one revolution ({rev_s:.4e} s at {speed} rad/s)"
            );
        }
        let steady_from = self.steady_from;
        if !steady_from.is_finite() || steady_from < 0.0 || steady_from >= t_end - rev_s {
            bail!(
                "--steady-from {steady_from} s: must be >= 0 and leave at least one revolution ({rev_s:.4e} s) before --t-end {t_end} s"
            );
        }
        if self.samples_per_rev < 4 {
            bail!(
                "--samples-per-rev {}: must be at least 4",
                self.samples_per_rev
            );
        }
        match &self.method {
            Method::Rkf45(o) => {
                if !(o.rtol > 0.0 && o.rtol < 0.1) {
                    bail!("--rtol {}: must be in (0, 0.1)", o.rtol);
                }
                if !(o.atol.is_finite() && o.atol > 0.0) {
                    bail!("--atol = {}: must be a finite number > 0", o.atol);
                }
            }
            Method::Rk4 { steps_per_rev, .. } => {
                let n = *steps_per_rev;
                if !(1..=MAX_STEPS_PER_REV).contains(&n) {
                    bail!(
                        "--steps-per-rev {n}: must be between 1 and {MAX_STEPS_PER_REV} (the integer phase clock)"
                    );
                }
                let limit = rk4_step_limit(p, &static_equilibrium(p)?)?;
                guard(
                    &[StabilityCase::single(speed, limit)],
                    n,
                    GuardSite::Simulate { given: steps_given },
                )?;
            }
        }
        Ok(())
    }
}

/// Refuses a run whose series would not fit in half the available memory (it is held, then
/// written) or on the disk of `out`, naming the estimate.
pub fn check_footprint(config: &RunConfig, out: &Path) -> Result<()> {
    let (speed, t_end) = (config.speed, config.t_end);
    let (memory, disk) = footprint(config);
    let available = crate::io::available_memory().unwrap_or(8 << 30);
    if memory > available / 2 {
        bail!(
            "--t-end {t_end} s at {speed} rad/s with {} samples per revolution holds about {} of series in memory (and writes about {}); {} is available: shorten --t-end or lower --samples-per-rev",
            recorded_samples_per_rev(config),
            human_bytes(memory),
            human_bytes(disk),
            human_bytes(available)
        );
    }
    let probe = std::iter::successors(Some(out), |d| d.parent())
        .find(|d| d.exists())
        .unwrap_or(Path::new("."));
    if let Some(free) = crate::io::available_disk(probe)
        && disk > free
    {
        bail!(
            "--t-end {t_end} s with {} samples per revolution writes about {} into {}, {} is free: shorten --t-end, lower --samples-per-rev or choose another --out",
            recorded_samples_per_rev(config),
            human_bytes(disk),
            out.display(),
            human_bytes(free)
        );
    }
    Ok(())
}

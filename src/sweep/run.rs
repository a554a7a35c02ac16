//! Runs a plan on a backend, batch by batch, into a results directory.

use super::batch::{Backend, Batch, InstanceSetup};
use super::spec::Plan;
use crate::io::write_atomic;
use crate::model::rhs::Balls;
use crate::results::manifest::{Manifest, StatusCounts};
use crate::results::{MANIFEST, ResultsWriter};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;

/// The instances of grid indices `range`, ready for a backend.
pub fn setups(plan: &Plan, range: std::ops::Range<u64>) -> Result<Vec<InstanceSetup>> {
    let n = plan.integration.steps_per_rev;
    range
        .into_par_iter()
        .map(|g| {
            let (p, speed) = plan.instance(g);
            let eq = plan.equilibrium(g, &p)?;
            Ok(InstanceSetup::new(&p, &eq, speed, n))
        })
        .collect()
}

/// A batch of grid indices `range`.
pub fn batch(plan: &Plan, range: std::ops::Range<u64>) -> Result<Batch> {
    Ok(Batch {
        instances: setups(plan, range)?,
        integration: plan.integration,
        balls: Balls::new(plan.base.nb),
    })
}

fn progress_bar(total: u64, show: bool) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% {msg} ETA {eta}",
        )
        .expect("static template"),
    );
    bar
}

/// Integrates every instance of `plan` on `backend` in batches as large as it takes, and
/// writes `dir` (which must exist and be empty).
pub fn run_sweep(
    plan: &Plan,
    backend: &mut dyn Backend,
    dir: &Path,
    show_progress: bool,
) -> Result<Manifest> {
    let batch_size = backend.max_batch(&plan.integration).max(1);
    let start = Instant::now();
    let info = backend.info();
    let mut writer = ResultsWriter::create(plan, dir, info.precision)?;
    let steps = plan.integration.steps();
    let bar = progress_bar(plan.count * steps, show_progress);
    let (mut setup_s, mut integrate_s, mut write_s) = (0.0, 0.0, 0.0);
    let mut first = 0u64;
    let mut done_steps = 0u64;
    while first < plan.count {
        let last = (first + batch_size as u64).min(plan.count);
        let t = Instant::now();
        let batch = batch(plan, first..last)?;
        setup_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let results = backend
            .run_batch(&batch, &mut |s| {
                done_steps += s;
                bar.set_position(done_steps);
                bar.set_message(format!(
                    "{:.2e} inst-steps/s",
                    done_steps as f64 / start.elapsed().as_secs_f64()
                ));
            })
            .with_context(|| {
                format!(
                    "sweep stopped in instances {first}..{last} of {} on {}",
                    plan.count, info.name
                )
            })?;
        integrate_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        writer.write(first, &results)?;
        write_s += t.elapsed().as_secs_f64();
        first = last;
    }
    bar.finish_and_clear();
    let t = Instant::now();
    let counts = writer.finish()?;
    let mut manifest = Manifest::new(plan, info);
    manifest.status_counts = StatusCounts {
        ok: counts[0],
        nonfinite: counts[1],
        diverged: counts[2],
    };
    write_s += t.elapsed().as_secs_f64();
    manifest.timings.setup_s = setup_s;
    manifest.timings.integrate_s = integrate_s;
    manifest.timings.write_s = write_s;
    manifest.timings.total_s = start.elapsed().as_secs_f64();
    manifest.timings.inst_steps_per_s = (plan.count * steps) as f64 / integrate_s.max(1e-9);
    write_atomic(
        &dir.join(MANIFEST),
        serde_json::to_string_pretty(&manifest)?.as_bytes(),
    )?;
    Ok(manifest)
}

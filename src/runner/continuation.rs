//! A continuation (docs/model.md §11) run on a backend: its chains walk the continuation
//! axis value by value, each value starting where the previous one ended.

use super::parts::PartWriter;
use super::progress::progress_bar;
use crate::instance::setup::carry;
use crate::instance::{InstanceResult, InstanceSetup, StateRecord};
use crate::model::rhs::{Balls, NQ};
use crate::plan::Plan;
use crate::sweep::{Backend, Batch};
use anyhow::{Context, Result};

/// A continuation (docs/model.md §11): every chain (a combination of the other axes and a
/// branch) walks the continuation axis value by value, each value starting from the end
/// of the previous one (its first from the static equilibrium or its initial offset; after
/// a failed value, from there again). The chains run side by side, as many per batch as
/// the backend takes; the values of a chain run in sequence.
/// Runs the whole continuation of `plan` (its chains' values depend on each other:
/// computed together, then persisted in parts of `batch_size` through `writer`).
pub(super) fn run_into_parts(
    plan: &Plan,
    backend: &mut dyn Backend,
    writer: &PartWriter,
    batch_size: u64,
    progress: bool,
) -> Result<()> {
    let bar = progress_bar(plan.count * plan.integration.steps(), progress);
    let mut done_steps = 0u64;
    let name = backend.info().name;
    let results = run_continuation(plan, backend, batch_size as usize, &mut |s| {
        done_steps += s;
        bar.set_position(done_steps);
    })
    .with_context(|| {
        format!(
            "the continuation stopped on {name}: rerun the same command with --resume to start it again"
        )
    })?;
    bar.finish_and_clear();
    let total = plan.count;
    let mut k0 = 0;
    while k0 < total {
        let k1 = (k0 + batch_size).min(total);
        let records: Vec<(u64, &InstanceResult)> =
            (k0..k1).map(|g| (g, &results[g as usize])).collect();
        writer.write(k0..k1, &records)?;
        k0 = k1;
    }
    Ok(())
}

fn run_continuation(
    plan: &Plan,
    backend: &mut dyn Backend,
    batch_size: usize,
    progress: &mut dyn FnMut(u64),
) -> Result<Vec<InstanceResult>> {
    let chains = plan.chains();
    let mut results: Vec<Option<InstanceResult>> = vec![None; plan.count as usize];
    for group in chains.chunks(batch_size.max(1)) {
        // The end of each chain's previous value, its static reference and speed.
        let mut carried: Vec<Option<(StateRecord, [f64; NQ], f64)>> = vec![None; group.len()];
        for k in 0..group[0].len() {
            let mut instances = Vec::with_capacity(group.len());
            let mut references = Vec::with_capacity(group.len());
            for (c, chain) in group.iter().enumerate() {
                let g = chain[k];
                let (p, speed) = plan.instance(g);
                let eq = plan.equilibrium(g, &p)?;
                let fresh = InstanceSetup::new(&p, &eq, speed, plan.integration.steps_per_rev);
                instances.push(match &carried[c] {
                    Some((end, reference, prev_speed)) => {
                        let (state, cage) = carry(end, (reference, *prev_speed), (&eq.q, speed));
                        fresh.with_start(state, cage)
                    }
                    None => fresh.with_offset(plan.start_offset(g)),
                });
                references.push((eq.q, speed));
            }
            let batch = Batch {
                instances,
                integration: plan.integration,
                balls: Balls::new(plan.base.nb),
            };
            let out = backend.run_batch(&batch, progress)?;
            for (c, r) in out.into_iter().enumerate() {
                carried[c] = match (&r.start, r.status) {
                    (Some(rec), crate::vocab::Status::Ok) => {
                        Some(((**rec).clone(), references[c].0, references[c].1))
                    }
                    _ => None,
                };
                results[group[c][k] as usize] = Some(r);
            }
        }
    }
    Ok(results
        .into_iter()
        .map(|r| r.expect("every instance lies on one chain"))
        .collect())
}

//! A continuation (docs/model.md §11) run on a backend: its chains walk the continuation
//! axis value by value, each value starting where the previous one ended.

use crate::instance::setup::carry;
use crate::instance::{InstanceResult, InstanceSetup, StateRecord};
use crate::model::rhs::{Balls, NQ};
use crate::spec::Plan;
use crate::sweep::{Backend, Batch};
use anyhow::Result;

/// A continuation (docs/model.md §11): every chain (a combination of the other axes and a
/// branch) walks the continuation axis value by value, each value starting from the end
/// of the previous one (its first from the static equilibrium or its initial offset; after
/// a failed value, from there again). The chains run side by side, as many per batch as
/// the backend takes; the values of a chain run in sequence.
pub(super) fn run_continuation(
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

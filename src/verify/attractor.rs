//! With starts: the reference lands on the attractor the sweep put the instance on (the
//! attractor's first member stands for it, as in the grouping itself); with λ: the sweep's
//! and the twin's exponents on the same side of the chaos threshold.

use super::ledger::Ledger;
use super::observables::Observables;
use super::tolerances::Tolerances;
use crate::analysis::attractors::Features;
use crate::analysis::classify::{Class, LAMBDA_CHAOS, classify, positions};
use crate::instance::InstanceResult;
use crate::results::Results;
use crate::vocab::Status;
use anyhow::{Context, Result};

/// The reference's attractor against the stored one of instance `row`.
pub(super) fn same_attractor(
    ledger: &mut Ledger,
    results: &Results,
    row: usize,
    reference: (&InstanceResult, &Observables),
    lambda_twin: f64,
    speed: f64,
) -> Result<()> {
    let (run, observed) = reference;
    let attractor = results.cell(row, "attractor")?;
    let block = results.plan.point_block() as usize;
    let first = row - row % block;
    let column = results.column("attractor")?;
    let representative = (first..first + block)
        .find(|&k| results.instances.rows[k][column] == attractor)
        .context("the attractor has a member")?;
    let features_of = |k: usize, points: &[[f64; 4]]| -> Result<Features> {
        let class = Class::parse(results.cell(k, "class")?).unwrap_or(Class::Diverged);
        let value = |name: &str| -> Result<f64> { Ok(results.value(k, results.column(name)?)) };
        Ok(Features::new(
            class,
            value("lyapunov_per_rev")?,
            [value("p2p_x_um")?, value("p2p_y_um")?],
            points,
            speed,
        ))
    };
    let stored_points: Vec<[f64; 4]> = results
        .poincare_of(representative)
        .into_iter()
        .take_while(|q| !q[0].is_nan())
        .collect();
    let theirs = features_of(representative, &stored_points)?;
    // Only what the sweep computed: without λ its kinds come from the Poincaré points alone,
    // and so do the reference's (the twin's λ would make a torus regular that the sweep
    // could only call unresolved).
    let lambda = if results.plan.integration.lyapunov {
        lambda_twin
    } else {
        f64::NAN
    };
    let (_, ref_class) = classify(
        run.status != Status::Ok,
        &positions(&run.poincare),
        observed.p2p_x,
        Some(lambda).filter(|l| l.is_finite()),
    );
    let ours = Features::new(
        ref_class,
        lambda,
        [observed.p2p_x, observed.p2p_y],
        &observed.points,
        speed,
    );
    ledger.push(
        &format!("attractor {attractor} (its first member, instance {representative})"),
        "reference",
        if ours.same(&theirs) { 0.0 } else { 1.0 },
        0.0,
    );
    Ok(())
}

/// The sweep's λ against the twin's: on the same side of the chaos threshold, or within
/// `t.lambda_abs` of each other.
pub(super) fn same_lambda(ledger: &mut Ledger, t: &Tolerances, stored: f64, twin: f64) {
    let same_side = (stored > LAMBDA_CHAOS) == (twin > LAMBDA_CHAOS);
    ledger.push(
        &format!("lyapunov_per_rev ({stored:+.3} sweep, {twin:+.3} twin)"),
        "twin",
        if same_side {
            0.0
        } else {
            (stored - twin).abs()
        },
        t.lambda_abs,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::TOLERANCES;

    #[test]
    fn exponents_agree_on_the_same_side_of_the_threshold_or_close() {
        let ok = |stored: f64, twin: f64| {
            let mut l = Ledger(Vec::new());
            same_lambda(&mut l, &TOLERANCES, stored, twin);
            l.0[0].ok
        };
        assert!(ok(0.3, 0.05), "both chaotic, far apart");
        assert!(ok(-0.5, 0.01), "both below the threshold");
        assert!(ok(0.03, 0.01), "across it, within 0.03");
        assert!(!ok(0.06, 0.01), "across it, 0.05 apart");
        assert!(!ok(-0.02, 0.03), "0.05 apart across it");
        assert!(!ok(0.01, 0.045));
        assert!(ok(0.021, 0.02), "0.02 is not chaotic; 0.001 apart");
        assert!(
            !ok(0.02, 0.06),
            "0.02 is not chaotic: across it, 0.04 apart"
        );
    }
}

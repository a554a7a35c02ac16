//! With starts: the reference lands on the attractor the sweep put the instance on (the
//! attractor's representative, its founder, stands for it, as in the grouping itself:
//! analysis::attractors, with the same window regime for a late escape); with λ: the
//! sweep's and the twin's exponents on the same side of the chaos threshold.

use super::ledger::Ledger;
use super::observables::Observables;
use super::tolerances::Tolerances;
use crate::analysis::attractors::{Features, Kind, Response, Role};
use crate::analysis::classify::{Class, LAMBDA_CHAOS, classify, positions};
use crate::instance::InstanceResult;
use crate::results::Results;
use crate::results::writer::start_record;
use crate::vocab::Status;
use anyhow::{Context, Result};

/// The reference's attractor against the stored one of instance `row`: the reference run
/// and its observables, and the f64 twin's run (its λ and chaos windows).
pub(super) fn same_attractor(
    ledger: &mut Ledger,
    results: &Results,
    row: usize,
    reference: (&InstanceResult, &Observables),
    twin: (&InstanceResult, f64),
    speed: f64,
) -> Result<()> {
    let (run, observed) = reference;
    let (twin_run, lambda_twin) = twin;
    let attractor = results.cell(row, "attractor")?;
    let table = results
        .attractors
        .as_ref()
        .context("a sweep with starts has attractors.csv")?;
    let block = results.plan.point_block() as usize;
    // The point's attractors: (id, representative, kind), in founding order.
    let mut founders = Vec::new();
    for k in 0..table.rows.len() {
        let rep: usize = table
            .cell(k, "representative")?
            .parse()
            .context("attractors.csv: a representative is a grid index")?;
        if rep / block == row / block {
            let kind = Kind::parse(table.cell(k, "kind")?).context("attractors.csv: a kind")?;
            founders.push((table.cell(k, "attractor")?.to_string(), rep, kind));
        }
    }
    founders.sort_by_key(|f| f.1);
    let features_of = |k: usize, kind: Kind| -> Result<Features> {
        let class = Class::parse(results.cell(k, "class")?).unwrap_or(Class::Diverged);
        let value = |name: &str| -> Result<f64> { Ok(results.value(k, results.column(name)?)) };
        let points: Vec<[f64; 4]> = results
            .poincare_of(k)
            .into_iter()
            .take_while(|q| !q[0].is_nan())
            .collect();
        let mut f = Features::new(
            class,
            value("lyapunov_per_rev")?,
            [value("p2p_x_um")?, value("p2p_y_um")?],
            &points,
            speed,
        );
        if kind == Kind::Unsettled {
            f.kind = Kind::Unsettled;
        }
        Ok(f)
    };
    let (_, representative, kind) = founders
        .iter()
        .find(|f| f.0 == attractor)
        .with_context(|| format!("attractors.csv has no attractor {attractor} at this point"))?
        .clone();
    let theirs = features_of(representative, kind)?;
    // Only what the sweep computed: without λ its kinds come from the Poincaré points alone,
    // and so do the reference's (the twin's λ would make a torus regular that the sweep
    // could only call unresolved).
    let plan = &results.plan;
    let lambda = if plan.integration.lyapunov {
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
    let features = Features::new(
        ref_class,
        lambda,
        [observed.p2p_x, observed.p2p_y],
        &observed.points,
        speed,
    );
    // The reference's window regime from the twin's chaos windows, over the same window.
    let ours = match plan.escapes() {
        None => Response::steady(features),
        Some(o) => {
            let regime = start_record(twin_run, plan.integration.sampled_revs).regime(&o);
            Response::new(features, regime, &observed.points, &twin_run.lyap_growth)
        }
    };
    let kinds: Vec<Kind> = founders.iter().map(|f| f.2).collect();
    let founder = |i: usize| features_of(founders[i].1, founders[i].2);
    let same = on_stored(&ours, kind, &theirs, &kinds, founder)?;
    ledger.push(
        &format!(
            "attractor {attractor} (its representative, instance {representative}{})",
            if ours.late_escape() {
                "; a late escape, by its window's part after the escape"
            } else {
                ""
            }
        ),
        "reference",
        if same { 0.0 } else { 1.0 },
        0.0,
    );
    Ok(())
}

/// Whether the reference's response `ours` is on the stored attractor of kind `kind`, whose
/// representative has the features `theirs`. An unsettled attractor is matched by the
/// reference being unsettled too: unsettled itself, or joining none of the point's regular
/// attractors (the founders of kind `Regular` among `kinds`, the point's attractors in
/// founding order, whose features `founder(i)` reads only then).
fn on_stored(
    ours: &Response,
    kind: Kind,
    theirs: &Features,
    kinds: &[Kind],
    founder: impl Fn(usize) -> Result<Features>,
) -> Result<bool> {
    Ok(match (kind, &ours.role) {
        (Kind::Unsettled, Role::Steady) => ours.features.kind == Kind::Unsettled,
        (Kind::Unsettled, _) => {
            let regular = (0..kinds.len())
                .filter(|&i| kinds[i] == Kind::Regular)
                .map(founder)
                .collect::<Result<Vec<Features>>>()?;
            ours.first_joined(&regular).is_none()
        }
        _ => ours.joins(theirs),
    })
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
        assert!(!ok(0.06, 0.02), "nor is the twin's 0.02");
    }

    /// Features of `kind` whose Poincaré points all sit at x [µm].
    fn at(kind: Kind, x: f64) -> Features {
        let points = vec![[x, 0.0, 0.0, 0.0]; 8];
        let mut f = Features::new(Class::Periodic(1), -0.1, [100.0, 100.0], &points, 1000.0);
        f.kind = kind;
        f
    }

    #[test]
    fn an_unsettled_attractor_is_matched_by_a_reference_that_settles_on_no_regular_one() {
        let (unsettled, regular, chaotic) = (Kind::Unsettled, Kind::Regular, Kind::Chaotic);
        // The point's attractors: a regular one at x = 10, a chaotic one at x = 50 (its
        // features as a regular response, so that only its kind keeps it out), the
        // unsettled one.
        let founders = [at(regular, 10.0), at(regular, 50.0), at(unsettled, 30.0)];
        let kinds = [regular, chaotic, unsettled];
        let founder = |i: usize| Ok(founders[i].clone());
        let check =
            |ours: &Response| on_stored(ours, unsettled, &founders[2], &kinds, founder).unwrap();
        // A steady reference: by its own kind.
        assert!(check(&Response::steady(at(unsettled, 30.0))));
        assert!(
            !check(&Response::steady(at(regular, 70.0))),
            "regular, joining nothing"
        );
        // One whose window is not one regime: by the regular attractors it joins.
        let drifting = |x: f64| Response {
            features: at(regular, x),
            role: Role::Intermittent,
        };
        assert!(!check(&drifting(10.0)), "on the regular attractor");
        assert!(
            check(&drifting(50.0)),
            "the chaotic founder is not a regular one"
        );
        assert!(check(&drifting(70.0)), "on none");
        // Any other attractor: by joining its representative.
        let stored = |ours: &Response, theirs: &Features| {
            on_stored(ours, regular, theirs, &kinds, founder).unwrap()
        };
        assert!(stored(&Response::steady(at(regular, 10.0)), &founders[0]));
        assert!(!stored(&Response::steady(at(regular, 70.0)), &founders[0]));
    }
}

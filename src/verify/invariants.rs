//! Chaotic (reference λ ≥ 0) and sensitive responses compared by invariants: p2p and r max,
//! the rub fraction and force, the mean and spread of the Poincaré points, each within its
//! stated bound or — where the response itself scatters more — within `window_scatter`
//! times the difference between its values over the two halves of the reference's window.

use super::ledger::Ledger;
use super::observables::{Observables, statistics};
use super::tolerances::Tolerances;

/// The invariants of the sweep and the twin against the reference's, with bounds from
/// `t` and the reference's two half windows `halves`; `scale` is the response scale [µm].
pub(super) fn compare(
    ledger: &mut Ledger,
    t: &Tolerances,
    (stored, twin, reference): (&Observables, &Observables, &Observables),
    halves: (&Observables, &Observables),
    scale: f64,
) {
    let (h1, h2) = halves;
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(t.abs_um);
    let bound = |floor: f64, scatter: f64| floor.max(t.window_scatter * scatter);
    let force_rel = |a: f64, b: f64| (a - b).abs() / a.max(b).max(1e-9);
    let b = reference;
    let bounds = [
        bound(t.chaotic_p2p_rel, rel(h1.p2p_x, h2.p2p_x)),
        bound(t.chaotic_p2p_rel, rel(h1.p2p_y, h2.p2p_y)),
        bound(t.chaotic_p2p_rel, rel(h1.r_max, h2.r_max)),
        bound(
            t.chaotic_rub_fraction_abs,
            (h1.rub_fraction - h2.rub_fraction).abs(),
        ),
        bound(t.chaotic_force_rel, force_rel(h1.force_max, h2.force_max)),
        bound(
            t.chaotic_stat_rel,
            statistics(&h1.points, &h2.points) / scale,
        ),
    ];
    for (a, label) in [(stored, ""), (twin, " (twin)")] {
        let w = |what: &str| format!("{what}{label}");
        ledger.push(
            &w("p2p_x_um"),
            "reference",
            rel(a.p2p_x, b.p2p_x),
            bounds[0],
        );
        ledger.push(
            &w("p2p_y_um"),
            "reference",
            rel(a.p2p_y, b.p2p_y),
            bounds[1],
        );
        ledger.push(
            &w("r_max_um"),
            "reference",
            rel(a.r_max, b.r_max),
            bounds[2],
        );
        ledger.push(
            &w("rub_fraction"),
            "reference",
            (a.rub_fraction - b.rub_fraction).abs(),
            bounds[3],
        );
        ledger.push(
            &w("max_rub_force_n"),
            "reference",
            force_rel(a.force_max, b.force_max),
            bounds[4],
        );
        ledger.push(
            &w("poincare.npy (mean, spread)"),
            "reference",
            statistics(&a.points, &b.points) / scale,
            bounds[5],
        );
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::TOLERANCES;

    /// Poincaré points of mean (m, m) and spread s in x and y.
    fn points(m: f64, s: f64) -> Vec<[f64; 4]> {
        (0..40)
            .map(|k| {
                let d = if k % 2 == 0 { s } else { -s };
                [m + d, m - d, 0.0, 0.0]
            })
            .collect()
    }

    fn obs(p2p: f64, rub: f64, force: f64, mean: f64) -> Observables {
        Observables {
            p2p_x: p2p,
            p2p_y: p2p,
            r_max: p2p / 2.0,
            rub_fraction: rub,
            force_max: force,
            points: points(mean, 2.0),
        }
    }

    /// The failed comparisons of the sweep (also the twin) against `reference` with the
    /// reference's halves `h1`, `h2`, at scale 10 µm.
    fn failed(
        stored: &Observables,
        reference: &Observables,
        h: (&Observables, &Observables),
    ) -> Vec<String> {
        let mut l = Ledger(Vec::new());
        compare(&mut l, &TOLERANCES, (stored, reference, reference), h, 10.0);
        assert_eq!(l.0.len(), 12);
        l.0.iter()
            .filter(|c| !c.ok)
            .map(|c| c.what.clone())
            .collect()
    }

    #[test]
    fn each_invariant_has_its_stated_bound() {
        let r = obs(20.0, 0.3, 100.0, 1.0);
        let steady = (&r, &r);
        // The stated bounds: p2p and r max 10 %, rub fraction 0.05, force 25 %, the
        // statistics 5 % of the scale (0.5 µm).
        assert!(failed(&obs(21.9, 0.349, 124.0, 1.49), &r, steady).is_empty());
        assert!(failed(&obs(18.1, 0.251, 100.0, 0.51), &r, steady).is_empty());
        let f = failed(&obs(22.1, 0.3, 100.0, 1.0), &r, steady);
        assert_eq!(f, ["p2p_x_um", "p2p_y_um", "r_max_um"]);
        assert_eq!(
            failed(&obs(20.0, 0.36, 100.0, 1.0), &r, steady),
            ["rub_fraction"]
        );
        // The force relative to the larger of the two: 100 against 134 is 25.4 %.
        assert_eq!(
            failed(&obs(20.0, 0.3, 134.0, 1.0), &r, steady),
            ["max_rub_force_n"]
        );
        assert_eq!(
            failed(&obs(20.0, 0.3, 100.0, 1.6), &r, steady),
            ["poincare.npy (mean, spread)"]
        );
        // The spread too.
        let mut wide = obs(20.0, 0.3, 100.0, 1.0);
        wide.points = points(1.0, 2.6);
        assert_eq!(failed(&wide, &r, steady), ["poincare.npy (mean, spread)"]);
        // The twin is compared too, named as such.
        let mut l = Ledger(Vec::new());
        let far = obs(30.0, 0.3, 100.0, 1.0);
        compare(&mut l, &TOLERANCES, (&r, &far, &r), steady, 10.0);
        let f: Vec<&str> =
            l.0.iter()
                .filter(|c| !c.ok)
                .map(|c| c.what.as_str())
                .collect();
        assert_eq!(f, ["p2p_x_um (twin)", "p2p_y_um (twin)", "r_max_um (twin)"]);
    }

    #[test]
    fn a_response_that_scatters_more_widens_its_bounds() {
        let r = obs(20.0, 0.3, 100.0, 1.0);
        // Halves whose p2p differ by 20 %: the p2p bound becomes 2 × 20 % = 40 %.
        let (h1, h2) = (obs(18.0, 0.1, 60.0, 0.0), obs(22.5, 0.25, 100.0, 2.0));
        let s = obs(27.0, 0.55, 180.0, 4.5);
        // p2p: |27 − 20|/20 = 35 % < 2·|18 − 22.5|/22.5 = 40 %; rub 0.25 < 2·0.15; force
        // 44 % < 2·40 %; mean 3.5 µm < 2·2 µm.
        assert!(
            failed(&s, &r, (&h1, &h2)).is_empty(),
            "{:?}",
            failed(&s, &r, (&h1, &h2))
        );
        let s = obs(29.5, 0.61, 100.0, 5.1);
        assert_eq!(
            failed(&s, &r, (&h1, &h2)),
            [
                "p2p_x_um",
                "p2p_y_um",
                "r_max_um",
                "rub_fraction",
                "poincare.npy (mean, spread)"
            ]
        );
    }
}

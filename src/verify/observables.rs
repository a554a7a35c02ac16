//! The observables `verify` compares, in the units of instances.csv — of a stored row, of a
//! re-run, of part of the reference's window — and the distances between them.

use crate::analysis::classify::repeats_with_period;
use crate::analysis::observe::{Extremes, RubContact, section_point};
use crate::instance::InstanceResult;
use crate::instance::observer::RevolutionObservables;
use crate::vocab::Integration;

/// The observables of a row or a re-run, in the units of instances.csv.
pub(super) struct Observables {
    pub p2p_x: f64,
    pub p2p_y: f64,
    pub r_max: f64,
    pub rub_fraction: f64,
    pub force_max: f64,
    /// Poincaré points (x, y µm; vx, vy mm/s).
    pub points: Vec<[f64; 4]>,
}

impl Observables {
    /// A run's observables at `speed`.
    pub fn of(r: &InstanceResult, integ: &Integration, speed: f64) -> Self {
        let (p2p_x, p2p_y) = r.p2p();
        Observables {
            p2p_x,
            p2p_y,
            r_max: r.extremes.r_max,
            rub_fraction: r.contact.steps as f64 / integ.sampled_steps() as f64,
            force_max: r.contact.force_max,
            points: r
                .poincare
                .iter()
                .map(|&q| section_point(q, speed))
                .collect(),
        }
    }

    /// The observables of revolutions `revs` of the sampled window alone.
    pub fn of_revolutions(
        per_rev: &[RevolutionObservables],
        points: &[[f64; 4]],
        revs: std::ops::Range<usize>,
        steps_per_rev: u32,
        speed: f64,
    ) -> Self {
        let mut e = Extremes::new();
        let mut contact = RubContact::<f64>::new();
        for (x, r) in &per_rev[revs.clone()] {
            e.record(x.x_min, x.y_min, x.r_max);
            e.record(x.x_max, x.y_max, x.r_max);
            contact.steps += r.steps;
            contact.force_max = contact.force_max.max(r.force_max);
        }
        Observables {
            p2p_x: e.x_max - e.x_min,
            p2p_y: e.y_max - e.y_min,
            r_max: e.r_max,
            rub_fraction: contact.steps as f64 / (revs.len() as f64 * steps_per_rev as f64),
            force_max: contact.force_max,
            points: points[revs]
                .iter()
                .map(|&q| section_point(q, speed))
                .collect(),
        }
    }
}

/// The shortest period (in revolutions) with which the last half of `points` repeats within
/// `tol` (absolute, µm).
pub fn period(points: &[[f64; 2]], tol: f64, max_period: usize) -> Option<usize> {
    let last_half = &points[points.len() / 2..];
    (1..=max_period).find(|&n| repeats_with_period(last_half, n, tol))
}

fn mean_spread(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// The largest difference of matching Poincaré points in columns `first` and `first + 1`
/// (x, y or vx, vy) relative to `scale` (a missing or NaN point counts as infinite).
pub(super) fn pointwise(a: &[[f64; 4]], b: &[[f64; 4]], first: usize, scale: f64) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    let differences = a
        .iter()
        .zip(b)
        .flat_map(|(p, q)| [first, first + 1].map(|k| (p[k] - q[k]).abs() / scale));
    largest(differences)
}

/// The largest of `values`, infinite when any is NaN (`f64::max` would skip it).
fn largest(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(
        0.0,
        |m: f64, d| {
            if d.is_nan() { f64::INFINITY } else { m.max(d) }
        },
    )
}

/// The largest difference [µm] of the mean and spread of the Poincaré x and y.
pub(super) fn statistics(a: &[[f64; 4]], b: &[[f64; 4]]) -> f64 {
    let stat = |pts: &[[f64; 4]], axis: usize| {
        mean_spread(&pts.iter().map(|q| q[axis]).collect::<Vec<_>>())
    };
    largest((0..2).flat_map(|axis| {
        let ((ma, sa), (mb, sb)) = (stat(a, axis), stat(b, axis));
        [(ma - mb).abs(), (sa - sb).abs()]
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rev(x: (f64, f64), y: (f64, f64), r: f64, steps: u64, force: f64) -> RevolutionObservables {
        let mut e = Extremes::new();
        e.record(x.0, y.0, r);
        e.record(x.1, y.1, r);
        (
            e,
            RubContact {
                steps,
                force_max: force,
            },
        )
    }

    #[test]
    fn part_of_a_window_has_its_own_observables() {
        let per_rev = [
            rev((-1.0, 1.0), (-2.0, 2.0), 3.0, 10, 5.0),
            rev((-4.0, 0.0), (-1.0, 3.0), 6.0, 0, 0.0),
            rev((0.0, 2.0), (-5.0, 0.0), 2.0, 30, 9.0),
        ];
        let points = [
            [1.0, 2.0, 0.5, -0.5],
            [3.0, 4.0, 1.0, 1.0],
            [5.0, 6.0, 2.0, 0.0],
        ];
        // Revolutions 1..3 at 2000 rad/s, N = 20.
        let o = Observables::of_revolutions(&per_rev, &points, 1..3, 20, 2000.0);
        assert_eq!((o.p2p_x, o.p2p_y, o.r_max), (6.0, 8.0, 6.0));
        assert_eq!((o.rub_fraction, o.force_max), (0.75, 9.0));
        // w [µm/rad] · 2000 rad/s = mm/s · 2.
        assert_eq!(o.points, vec![[3.0, 4.0, 2.0, 2.0], [5.0, 6.0, 4.0, 0.0]]);
        let all = Observables::of_revolutions(&per_rev, &points, 0..3, 20, 2000.0);
        assert_eq!((all.p2p_x, all.p2p_y, all.r_max), (6.0, 8.0, 6.0));
        assert!((all.rub_fraction - 40.0 / 60.0).abs() < 1e-15);
    }

    #[test]
    fn the_period_is_the_shortest_repeat_of_the_last_half() {
        // A transient, then period 3 over the last half.
        let mut p: Vec<[f64; 2]> = (0..10).map(|k| [k as f64 * 7.0, 0.0]).collect();
        p.extend((0..10).map(|k| [(k % 3) as f64, 1.0]));
        assert_eq!(period(&p, 1e-9, 16), Some(3));
        assert_eq!(period(&p, 1e-9, 2), None);
        // Within the tolerance, a period 3 with a wobble is period 3.
        p[15][0] += 0.05;
        assert_eq!(period(&p, 0.1, 16), Some(3));
        assert_eq!(period(&p, 0.01, 5), None);
        let fixed = [[2.0, 2.0]; 8];
        assert_eq!(period(&fixed, 0.0, 16), Some(1));
    }

    #[test]
    fn pointwise_is_the_largest_difference_over_the_scale() {
        let a = [[0.0, 0.0, 1.0, 1.0], [1.0, 1.0, 2.0, 2.0]];
        let mut b = a;
        b[1][1] = 1.4;
        b[0][3] = 1.6;
        assert!((pointwise(&a, &b, 0, 2.0) - 0.2).abs() < 1e-12);
        assert!((pointwise(&a, &b, 2, 2.0) - 0.3).abs() < 1e-12);
        b[0][0] = -0.5;
        assert!((pointwise(&a, &b, 0, 2.0) - 0.25).abs() < 1e-12);
        assert_eq!(pointwise(&a, &b[..1], 0, 2.0), f64::INFINITY);
        // A NaN in one coordinate of one point is never passed over.
        b[1][0] = f64::NAN;
        assert_eq!(pointwise(&a, &b, 0, 2.0), f64::INFINITY);
        assert!((pointwise(&a, &b, 2, 2.0) - 0.3).abs() < 1e-12);
    }

    #[test]
    fn statistics_compare_the_mean_and_the_spread() {
        let pts = |m: f64, s: f64, axis: usize| -> Vec<[f64; 4]> {
            (0..10)
                .map(|k| {
                    let mut q = [0.0; 4];
                    q[axis] = m + if k % 2 == 0 { s } else { -s };
                    q
                })
                .collect()
        };
        assert!((statistics(&pts(1.0, 2.0, 0), &pts(1.5, 2.0, 0)) - 0.5).abs() < 1e-12);
        assert!((statistics(&pts(1.0, 2.0, 1), &pts(1.0, 2.7, 1)) - 0.7).abs() < 1e-12);
        // The velocities are not among them.
        assert_eq!(statistics(&pts(1.0, 2.0, 2), &pts(9.0, 5.0, 2)), 0.0);
        // A NaN in one coordinate is never passed over.
        let mut nan = pts(1.0, 2.0, 0);
        nan[3][0] = f64::NAN;
        assert_eq!(statistics(&nan, &pts(1.0, 2.0, 0)), f64::INFINITY);
        assert_eq!(statistics(&pts(1.0, 2.0, 1), &nan), f64::INFINITY);
        assert_eq!(mean_spread(&[1.0, 3.0]), (2.0, 1.0));
    }
}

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
    a.iter().zip(b).fold(0.0, |m: f64, (p, q)| {
        let d = (p[first] - q[first])
            .abs()
            .max((p[first + 1] - q[first + 1]).abs())
            / scale;
        if d.is_nan() { f64::INFINITY } else { m.max(d) }
    })
}

/// The largest difference [µm] of the mean and spread of the Poincaré x and y.
pub(super) fn statistics(a: &[[f64; 4]], b: &[[f64; 4]]) -> f64 {
    let stat = |pts: &[[f64; 4]], axis: usize| {
        mean_spread(&pts.iter().map(|q| q[axis]).collect::<Vec<_>>())
    };
    let mut dev = 0.0f64;
    for axis in 0..2 {
        let (ma, sa) = stat(a, axis);
        let (mb, sb) = stat(b, axis);
        dev = dev.max((ma - mb).abs()).max((sa - sb).abs());
    }
    if dev.is_nan() { f64::INFINITY } else { dev }
}

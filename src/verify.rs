//! Cross-checking a finished sweep against the CPU: the adaptive RKF45 f64 reference and the
//! fixed-step RK4 f64 twin, on chosen instances (the `verify` command).

use crate::analysis::classify::{positions, repeats_with_period};
use crate::integrate::rkf45::{self, Rkf45Options, SolveStatus};
use crate::model::rhs::{NQ, NY, dof, rub_gap};
use crate::results::Results;
use crate::simulate::Precision;
use crate::sweep::batch::lyapunov_d0_um;
use crate::sweep::cpu::integrate_instance;
use crate::sweep::{InstanceResult, InstanceSetup, Integration, Status};
use anyhow::{Context, Result};
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use std::f64::consts::TAU;

/// Tolerances of the comparison (stated in the README and in verify.json).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Tolerances {
    /// Poincaré points repeating within this fraction of p2p with a period ≤ `max_period`
    /// revolutions make a response periodic.
    pub periodic_repeat: f64,
    pub max_period: usize,
    /// Periodic: relative p2p difference.
    pub p2p_rel: f64,
    /// Periodic: Poincaré x, y difference relative to p2p (plus `abs_um`).
    pub poincare_rel: f64,
    pub abs_um: f64,
    /// Quasi-periodic: relative p2p difference.
    pub invariant_p2p_rel: f64,
    /// Chaotic (λ > 0.02/rev in the sweep or the twin): relative p2p difference (p2p is an
    /// extreme of a chaotic trajectory, the noisiest invariant).
    pub chaotic_p2p_rel: f64,
    /// Quasi-periodic or chaotic: difference of the Poincaré mean and spread relative to p2p.
    pub invariant_stat_rel: f64,
    /// Lyapunov exponents (sweep against the f64 twin) agree when on the same side of the
    /// chaos threshold 0.02/rev, or within this much of each other.
    pub lambda_abs: f64,
}

pub const TOLERANCES: Tolerances = Tolerances {
    periodic_repeat: 0.01,
    max_period: 16,
    p2p_rel: 2e-3,
    poincare_rel: 2e-3,
    abs_um: 1e-3,
    invariant_p2p_rel: 0.05,
    chaotic_p2p_rel: 0.10,
    invariant_stat_rel: 0.05,
    lambda_abs: 0.03,
};

/// How the reference response behaves over its sampled revolutions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Regime {
    /// Poincaré points repeat with period n.
    Periodic(usize),
    /// No short period: quasi-periodic or chaotic (compared by invariants).
    NonPeriodic,
    /// The reference diverged or went non-finite.
    Failed,
}

/// The verdict on one instance.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    pub index: u64,
    pub speed_rad_s: f64,
    pub kt: f64,
    pub kr: f64,
    pub regime: Regime,
    pub stored_status: Status,
    pub p2p_x_stored: f64,
    pub p2p_x_reference: f64,
    pub p2p_x_twin: f64,
    /// Largest Lyapunov exponent per revolution: the sweep's and the f64 twin's (NaN when
    /// the sweep did not compute it).
    pub lambda_stored: f64,
    pub lambda_twin: f64,
    /// Periodic: largest Poincaré (x, y) difference stored − reference relative to p2p.
    /// Otherwise: largest difference of Poincaré mean and spread relative to p2p.
    pub deviation: f64,
    pub agrees: bool,
    pub reason: String,
}

/// Observables of one instance integrated by adaptive RKF45 in f64, sampled at the same N
/// points per revolution as the fixed-step backends.
pub fn reference_instance(
    setup: &InstanceSetup,
    params: &crate::model::Params,
    integ: &Integration,
    rtol: f64,
) -> InstanceResult {
    let c = &setup.coeffs;
    let n = integ.steps_per_rev as usize;
    let total = integ.total_revs() as usize;
    let outputs: Vec<f64> = (0..=total * n).map(|k| TAU * k as f64 / n as f64).collect();
    let mut r = InstanceResult::start(integ);
    let every = integ.series_every() as usize;
    let transient = integ.transient_revs as usize;
    let mut y = [0.0; NY];
    let options = Rkf45Options {
        rtol,
        atol: rtol,
        ..Rkf45Options::default()
    };
    let (status, _) = rkf45::solve(params, c, &mut y, &outputs, &options, |k, _, y| {
        if k == 0 || (k - 1) / n < transient {
            return;
        }
        r.x_min = r.x_min.min(y[dof::XRP]);
        r.x_max = r.x_max.max(y[dof::XRP]);
        r.y_min = r.y_min.min(y[dof::YRP]);
        r.y_max = r.y_max.max(y[dof::YRP]);
        let (gx, gy) = rub_gap(c, y);
        let rr = (gx * gx + gy * gy).sqrt();
        r.r_max = r.r_max.max(rr);
        if rr > c.delta && c.kr > 0.0 {
            r.contact_steps += 1;
            r.force_max = r.force_max.max(c.kr * (rr - c.delta));
        }
        let step = (k - 1) % n + 1;
        if every != 0 && step.is_multiple_of(every) {
            r.series.push([y[dof::XRP], y[dof::YRP]]);
        }
        if step == n {
            r.poincare
                .push([y[dof::XRP], y[dof::YRP], y[NQ + dof::XRP], y[NQ + dof::YRP]]);
        }
    });
    r.status = match status {
        SolveStatus::Ok => Status::Ok,
        SolveStatus::Diverged => Status::Diverged,
        _ => Status::Nonfinite,
    };
    r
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

/// The instances `verify` checks: the grid corners, then seeded random ones, `samples` in all.
/// With `among`, only those indices (e.g. every instance of one class), seeded at random.
pub fn choose_instances(
    shape: &[usize],
    count: u64,
    samples: usize,
    seed: u64,
    among: Option<&[u64]>,
) -> Vec<u64> {
    if let Some(pool) = among {
        let mut pool = pool.to_vec();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        // Partial Fisher–Yates: the first `samples` of a seeded shuffle, in index order.
        let n = samples.min(pool.len());
        for k in 0..n {
            let j = rng.random_range(k..pool.len());
            pool.swap(k, j);
        }
        pool.truncate(n);
        pool.sort();
        return pool;
    }
    let mut chosen: Vec<u64> = Vec::new();
    for mask in 0..(1u64 << shape.len().min(20)) {
        let g = shape.iter().enumerate().fold(0u64, |g, (k, &n)| {
            let i = if mask >> k & 1 == 1 { n - 1 } else { 0 };
            g * n as u64 + i as u64
        });
        if !chosen.contains(&g) {
            chosen.push(g);
        }
    }
    chosen.truncate(samples);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let wanted = samples.min(count as usize);
    while chosen.len() < wanted {
        let g = rng.random_range(0..count);
        if !chosen.contains(&g) {
            chosen.push(g);
        }
    }
    chosen
}

/// Checks instance `g` of `results` against the CPU reference and twin.
pub fn check_instance(results: &Results, g: u64) -> Result<Check> {
    let plan = &results.plan;
    let integ = plan.integration;
    let (p, speed) = plan.instance(g);
    let eq = plan.equilibrium(g, &p)?;
    let setup = InstanceSetup::new(&p, &eq, speed, integ.steps_per_rev);
    let reference = reference_instance(&setup, &p, &integ, 1e-10);
    let twin = integrate_instance::<f64>(&setup, &integ, lyapunov_d0_um(Precision::F64));
    let row = g as usize;
    let status_col = results.column("status")?;
    let status_text = &results.rows[row][status_col];
    let stored_status = Status::parse(status_text).with_context(|| {
        format!("instances.csv, index {g}: status {status_text:?} is not ok, nonfinite or diverged")
    })?;
    let p2p_stored = results.value(row, results.column("p2p_x_um")?);
    let p2p_y_stored = results.value(row, results.column("p2p_y_um")?);
    let p2p_ref = reference.x_max - reference.x_min;
    let p2p_y_ref = reference.y_max - reference.y_min;
    let mut check = Check {
        index: g,
        speed_rad_s: speed,
        kt: p.kt_rh,
        kr: p.kr,
        regime: Regime::Failed,
        stored_status,
        p2p_x_stored: p2p_stored,
        p2p_x_reference: p2p_ref,
        p2p_x_twin: twin.x_max - twin.x_min,
        lambda_stored: results.value(row, results.column("lyapunov_per_rev")?),
        lambda_twin: twin.lyapunov_per_rev(),
        deviation: f64::NAN,
        agrees: false,
        reason: String::new(),
    };
    let t = TOLERANCES;
    if reference.status != Status::Ok || stored_status != Status::Ok {
        check.agrees = reference.status != Status::Ok && stored_status != Status::Ok;
        check.reason = format!(
            "reference {}, sweep {}",
            reference.status.name(),
            stored_status.name()
        );
        return Ok(check);
    }
    let stored = positions(&results.poincare_of(row));
    let refpts = positions(&reference.poincare);
    let scale = p2p_ref.max(p2p_y_ref).max(t.abs_um);
    check.regime = match period(&refpts, t.periodic_repeat * scale, t.max_period) {
        Some(n) => Regime::Periodic(n),
        None => Regime::NonPeriodic,
    };
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(t.abs_um);
    match check.regime {
        Regime::Periodic(_) => {
            let dev = stored
                .iter()
                .zip(&refpts)
                .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
                .fold(0.0, f64::max);
            check.deviation = dev / scale;
            let p2p_ok =
                rel(p2p_stored, p2p_ref) <= t.p2p_rel && rel(p2p_y_stored, p2p_y_ref) <= t.p2p_rel;
            let points_ok = dev <= t.poincare_rel * scale + t.abs_um;
            check.agrees = p2p_ok && points_ok;
            check.reason = format!(
                "p2p x {:.2e}, y {:.2e} relative; Poincaré {:.2e} of p2p",
                rel(p2p_stored, p2p_ref),
                rel(p2p_y_stored, p2p_y_ref),
                check.deviation
            );
        }
        _ => {
            let stat = |pts: &[[f64; 2]], axis: usize| {
                mean_spread(&pts.iter().map(|q| q[axis]).collect::<Vec<_>>())
            };
            let mut dev = 0.0f64;
            for axis in 0..2 {
                let (ms, ss) = stat(&stored, axis);
                let (mr, sr) = stat(&refpts, axis);
                dev = dev.max((ms - mr).abs()).max((ss - sr).abs());
            }
            check.deviation = dev / scale;
            let chaos = crate::analysis::classify::LAMBDA_CHAOS;
            let chaotic = check.lambda_stored > chaos || check.lambda_twin > chaos;
            let bound = if chaotic {
                t.chaotic_p2p_rel
            } else {
                t.invariant_p2p_rel
            };
            let p2p_ok = rel(p2p_stored, p2p_ref) <= bound && rel(p2p_y_stored, p2p_y_ref) <= bound;
            check.agrees = p2p_ok && check.deviation <= t.invariant_stat_rel;
            check.reason = format!(
                "invariants: p2p x {:.2e}, y {:.2e} relative; Poincaré mean/spread {:.2e} of p2p",
                rel(p2p_stored, p2p_ref),
                rel(p2p_y_stored, p2p_y_ref),
                check.deviation
            );
        }
    }
    if integ.lyapunov && check.agrees {
        let (ls, lt) = (check.lambda_stored, check.lambda_twin);
        let chaos = crate::analysis::classify::LAMBDA_CHAOS;
        let lambda_ok = ((ls > chaos) == (lt > chaos)) || (ls - lt).abs() <= t.lambda_abs;
        check.agrees = lambda_ok;
        check
            .reason
            .push_str(&format!("; λ {ls:+.3} sweep, {lt:+.3} twin"));
    }
    Ok(check)
}

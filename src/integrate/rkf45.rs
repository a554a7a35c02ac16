//! Adaptive Runge–Kutta–Fehlberg 4(5) in f64: the reference integrator.
//!
//! Works on the scaled deviation equations with continuous scaled time τ = ω t, lands
//! exactly on every requested output time, and returns a status with statistics instead of
//! failing mid-loop.

use super::tableau::{RKF45, Tableau, combine, stages};
use crate::model::phase::phase_at_tau;
use crate::model::ramp::{Drive, RampCoeffs};
use crate::model::rhs::{rhs, rhs_ramp};
use crate::model::{Coeffs, NY, Params};
use crate::vocab::Status;
use serde::Serialize;
use std::ops::ControlFlow;

/// Tolerances and limits of an adaptive solve.
#[derive(Clone, Debug, Serialize)]
pub struct Rkf45Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance in scaled units (µm for u, µm/rad for w).
    pub atol: f64,
    /// Largest step in scaled time [rad].
    pub max_step: f64,
    /// Largest number of attempted steps before giving up.
    pub max_steps: u64,
}

impl Default for Rkf45Options {
    fn default() -> Self {
        Rkf45Options {
            rtol: 1e-9,
            atol: 1e-9,
            max_step: 0.1,
            max_steps: 50_000_000,
        }
    }
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SolveStatus {
    Ok,
    /// A state became NaN or infinite.
    Nonfinite,
    /// A deviation exceeded the divergence bound.
    Diverged,
    /// The step size fell below rounding level or the step budget ran out.
    StepFailure,
}

impl SolveStatus {
    /// The instance status of a solve that stopped here (a step failure has no finite state).
    pub fn instance_status(self) -> Status {
        match self {
            SolveStatus::Ok => Status::Ok,
            SolveStatus::Diverged => Status::Diverged,
            SolveStatus::Nonfinite | SolveStatus::StepFailure => Status::Nonfinite,
        }
    }

    /// A stop by the divergence rule.
    pub fn from_failure(status: Status) -> SolveStatus {
        match status {
            Status::Ok => SolveStatus::Ok,
            Status::Nonfinite => SolveStatus::Nonfinite,
            Status::Diverged => SolveStatus::Diverged,
        }
    }
}

/// Counts of an adaptive solve.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SolveStats {
    pub accepted: u64,
    pub rejected: u64,
    pub rhs_evals: u64,
    /// Smallest and largest accepted steps [scaled time].
    pub min_step: f64,
    pub max_step: f64,
}

/// Step-size controller (standard, Hairer–Nørsett–Wanner II.4): accept when the scaled error
/// norm `err ≤ 1`; propose `h·clamp(0.9·err^(−1/(q+1)), 0.2, 5)` with q the lower order.
#[derive(Clone, Copy, Debug)]
pub struct Controller {
    exponent: f64,
}

impl Controller {
    pub fn for_tableau<const S: usize>(tab: &Tableau<S>) -> Self {
        Controller {
            exponent: 1.0 / (tab.order_embedded.min(tab.order) as f64 + 1.0),
        }
    }
    pub fn accept(&self, err: f64) -> bool {
        err <= 1.0
    }
    pub fn propose(&self, h: f64, err: f64) -> f64 {
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-self.exponent)).clamp(0.2, 5.0)
        };
        h * factor
    }
}

/// RMS of the error scaled by `atol + rtol·max(|y|, |y_new|)`.
fn error_norm(err: &[f64], y: &[f64], y_new: &[f64], o: &Rkf45Options) -> f64 {
    let n = y.len();
    let sum: f64 = (0..n)
        .map(|i| {
            let scale = o.atol + o.rtol * y[i].abs().max(y_new[i].abs());
            (err[i] / scale).powi(2)
        })
        .sum();
    (sum / n as f64).sqrt()
}

/// A speed ramp that begins at scaled time (shaft angle) `start` [rad]: from there the
/// solve integrates in the shaft angle under the ramp's drive (docs/model.md §10,
/// [`crate::model::ramp`]); before it, at the constant start speed.
#[derive(Clone, Copy, Debug)]
pub struct RampFrom {
    pub coeffs: RampCoeffs<f64>,
    pub start: f64,
}

/// Integrates the scaled equations of the hand-written model from `y` at τ = `outputs[0]`
/// through every τ in `outputs` (increasing), calling `emit(index, τ, y)` exactly at each;
/// `emit` stops the solve by breaking with a status (the caller's divergence rule,
/// [`crate::vocab::failure`]). With `ramp`, τ is the shaft angle and the speed follows the
/// ramp past its start.
pub fn solve(
    p: &Params,
    coeffs: &Coeffs<f64>,
    ramp: Option<&RampFrom>,
    y: &mut [f64; NY],
    outputs: &[f64],
    options: &Rkf45Options,
    mut emit: impl FnMut(usize, f64, &[f64; NY]) -> ControlFlow<SolveStatus>,
) -> (SolveStatus, SolveStats) {
    let state = |y: &[f64]| -> [f64; NY] { y.try_into().expect("the model's 32 states") };
    let f = |at: f64, yi: &[f64], dy: &mut [f64]| {
        let phase = phase_at_tau(p, at);
        let dy: &mut [f64; NY] = dy.try_into().expect("the model's 32 rates");
        match ramp {
            Some(r) if at >= r.start => {
                let drive = Drive::at(&r.coeffs, at - r.start, phase.rotor_cos, phase.rotor_sin);
                rhs_ramp(coeffs, &phase, &drive, &state(yi), dy);
            }
            _ => rhs(coeffs, &phase, &state(yi), dy),
        }
    };
    solve_system(f, y, outputs, options, |i, tau, y| emit(i, tau, &state(y)))
}

/// Integrates dy/dτ = `f(τ, y, dy)` (any system, any length) from `y` at τ = `outputs[0]`
/// through every τ in `outputs` (increasing), calling `emit(index, τ, y)` exactly at each;
/// `emit` stops the solve by breaking with a status.
pub fn solve_system(
    mut f: impl FnMut(f64, &[f64], &mut [f64]),
    y: &mut [f64],
    outputs: &[f64],
    options: &Rkf45Options,
    mut emit: impl FnMut(usize, f64, &[f64]) -> ControlFlow<SolveStatus>,
) -> (SolveStatus, SolveStats) {
    let controller = Controller::for_tableau(&RKF45);
    let mut stats = SolveStats {
        min_step: f64::INFINITY,
        ..SolveStats::default()
    };
    let Some(&start) = outputs.first() else {
        return (SolveStatus::Ok, stats);
    };
    let mut tau = start;
    if let ControlFlow::Break(status) = emit(0, tau, y) {
        return (status, stats);
    }
    let mut h = (options.max_step * 0.01).max(1e-6);
    let n = y.len();
    let mut k: [Vec<f64>; 6] = std::array::from_fn(|_| vec![0.0; n]);
    let (mut yi, mut y_new, mut y_low, mut diff) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for (index, &target) in outputs.iter().enumerate().skip(1) {
        while tau < target {
            if stats.accepted + stats.rejected >= options.max_steps {
                return (SolveStatus::StepFailure, stats);
            }
            let remaining = target - tau;
            // A leftover at rounding level of τ counts as arrived (the steps before summed to
            // the target up to the last bits of τ).
            if remaining <= tau.abs().max(1.0) * 1e-13 {
                tau = target;
                break;
            }
            // Land exactly on the output time: a step within 0.1 % short of it is stretched,
            // so no sliver of an interval is left for a later step (a sliver below rounding
            // level would stall the solve).
            let landing = h * (1.0 + 1e-3) >= remaining;
            let h_try = if landing {
                remaining
            } else {
                h.min(options.max_step)
            };
            if h_try <= tau.abs().max(1.0) * 1e-14 {
                return (SolveStatus::StepFailure, stats);
            }
            stages(&RKF45, h_try, y, &mut k, &mut yi, |i, yi, dy| {
                f(tau + RKF45.c[i] * h_try, yi, dy)
            });
            stats.rhs_evals += 6;
            combine(&RKF45.b, h_try, y, &k, &mut y_new);
            combine(&RKF45.b_embedded, h_try, y, &k, &mut y_low);
            for ((d, hi), lo) in diff.iter_mut().zip(&y_new).zip(&y_low) {
                *d = hi - lo;
            }
            let err = error_norm(&diff, y, &y_new, options);
            if !err.is_finite() {
                if y_new.iter().any(|v| !v.is_finite()) && h_try < 1e-9 {
                    y.copy_from_slice(&y_new);
                    return (SolveStatus::Nonfinite, stats);
                }
                stats.rejected += 1;
                h = h_try * 0.2;
                continue;
            }
            let proposal = controller.propose(h_try, err);
            if controller.accept(err) {
                stats.accepted += 1;
                stats.min_step = stats.min_step.min(h_try);
                stats.max_step = stats.max_step.max(h_try);
                tau = if landing { target } else { tau + h_try };
                y.copy_from_slice(&y_new);
                // After a shortened landing step keep the step the controller had.
                h = if landing { h.max(proposal) } else { proposal };
            } else {
                stats.rejected += 1;
                h = proposal;
            }
        }
        if let ControlFlow::Break(status) = emit(index, tau, y) {
            return (status, stats);
        }
    }
    (SolveStatus::Ok, stats)
}

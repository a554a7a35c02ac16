//! The reference: one instance integrated by adaptive RKF45 in f64 (continuous phases,
//! library trigonometry), output at fixed points of each revolution and observed there by
//! the same [`Observe`]r hooks, in the same order, as the twin (docs/model.md §8.2):
//! `verify` samples it at the sweep's N points per revolution with the sweep's observables,
//! `simulate` at its own samples with its own.

use super::observer::{Observe, RevolutionEnd, RevolutionObservables, StepView, SweepObserver};
use super::result::InstanceResult;
use super::setup::InstanceSetup;
use crate::analysis::observe::{disk, rub_distance};
use crate::integrate::rkf45::{self, RampFrom, Rkf45Options, SolveStats, SolveStatus};
use crate::model::Params;
use crate::model::ramp::{Drive, RampCoeffs};
use crate::model::rhs::{NQ, NY, stator_force};
use crate::vocab::{DIVERGE_UM, Integration, failure};
use std::f64::consts::TAU;
use std::ops::ControlFlow;

/// Where the reference stops to be observed: `per_rev` points a revolution, `count` in all
/// after the start (the last revolution may be a part of one).
#[derive(Clone, Copy, Debug)]
pub struct Sampling {
    pub per_rev: u32,
    pub count: usize,
}

/// How a reference run ended.
pub struct Solved {
    pub status: SolveStatus,
    pub stats: SolveStats,
    /// The state where it stopped.
    pub end: [f64; NY],
}

/// Integrates `setup` from its start with `params` (their cage phase is where the run
/// starts) through `sampling`, observing each point past `transient_revs` revolutions and
/// applying the divergence rule at each revolution's end. A ramp (`setup.ramp`) starts
/// after the transient, as the backends run it.
pub fn run<O: Observe<f64>>(
    setup: &InstanceSetup,
    params: &Params,
    transient_revs: u32,
    sampling: Sampling,
    options: &Rkf45Options,
    observer: &mut O,
) -> Solved {
    let c = &setup.coeffs;
    let n = sampling.per_rev as usize;
    let transient = transient_revs as usize;
    let ramp = setup.ramp.as_ref().map(|_| RampFrom {
        coeffs: RampCoeffs::from_packed(&c.ramp),
        start: TAU * transient as f64,
    });
    let outputs: Vec<f64> = (0..=sampling.count)
        .map(|k| TAU * k as f64 / n as f64)
        .collect();
    let mut y = setup.initial;
    let running = [true];
    let mut failed = false;
    let mut reached = 0;
    let (status, stats) = rkf45::solve(
        params,
        c,
        ramp.as_ref(),
        &mut y,
        &outputs,
        options,
        |k, tau, y| {
            if k == 0 {
                return ControlFlow::Continue(());
            }
            reached = k;
            let (rev, step) = ((k - 1) / n, (k - 1) % n);
            if step == 0 {
                observer.begin_revolution(rev as u32, &running);
            }
            if rev >= transient {
                let rotor = TAU * k as f64 / n as f64;
                let (cos, sin) = (rotor.cos(), rotor.sin());
                let rate = ramp
                    .as_ref()
                    .map_or(1.0, |r| Drive::at(&r.coeffs, tau - r.start, cos, sin).k);
                let casing = || {
                    let (fx, fy) = stator_force(c, y, rate);
                    (fx * c.inv_mass[7], fy * c.inv_mass[7])
                };
                let view = StepView {
                    rev: rev as u32,
                    step: step as u32,
                    y,
                    angle: tau,
                    node: disk(y),
                    rub: rub_distance(c, y),
                    casing: &casing,
                    rotor: (cos, sin),
                    rate,
                    driven: ramp.is_some(),
                };
                observer.step(&view, &running);
            }
            if step + 1 == n {
                let end = match failure(y[..NQ].iter().copied(), DIVERGE_UM) {
                    Some(status) => RevolutionEnd::Failed(status),
                    None if k == sampling.count => RevolutionEnd::Last,
                    None => RevolutionEnd::Continues,
                };
                observer.end_revolution(0, rev as u32, y, end);
                if let RevolutionEnd::Failed(status) = end {
                    failed = true;
                    return ControlFlow::Break(SolveStatus::from_failure(status));
                }
            }
            ControlFlow::Continue(())
        },
    );
    if status != SolveStatus::Ok && !failed {
        // The solver gave up (step size or budget): the run stops in the revolution it had
        // reached.
        let rev = reached / n;
        observer.end_revolution(
            0,
            rev as u32,
            &y,
            RevolutionEnd::Failed(status.instance_status()),
        );
    }
    Solved {
        status,
        stats,
        end: y,
    }
}

/// Observables of one instance integrated by adaptive RKF45 in f64, sampled at the same N
/// points per revolution as the fixed-step backends, with the same observables
/// (analysis::observe) and the same divergence rule at every revolution's end.
pub fn reference_instance(
    setup: &InstanceSetup,
    params: &Params,
    integ: &Integration,
    rtol: f64,
) -> InstanceResult {
    reference_with_revolutions(setup, params, integ, rtol).0
}

/// [`reference_instance`], with the observables of each sampled revolution alone (for the
/// finite-window scatter of the invariants).
pub fn reference_with_revolutions(
    setup: &InstanceSetup,
    params: &Params,
    integ: &Integration,
    rtol: f64,
) -> (InstanceResult, Vec<RevolutionObservables>) {
    // The continuous cage phase from where the instance's clock starts.
    let mut params = params.clone();
    params.cage_phase0 = setup.clock.cage0 as f64 / 4294967296.0 * TAU;
    let options = Rkf45Options {
        rtol,
        atol: rtol,
        ..Rkf45Options::default()
    };
    let n = integ.steps_per_rev;
    let sampling = Sampling {
        per_rev: n,
        count: setup.total_revs(integ) as usize * n as usize,
    };
    let mut observer = SweepObserver::<f64>::new(&[setup], integ).with_revolutions();
    let solved = run(
        setup,
        &params,
        integ.transient_revs,
        sampling,
        &options,
        &mut observer,
    );
    observer.finish_with_revolutions(&solved.end)
}

#[cfg(test)]
mod tests;

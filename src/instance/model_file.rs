//! A model file's run at one constant speed through the f64 reference (adaptive RKF45 on
//! the deviation form of `rotor::scaled`, continuous angles, library trigonometry), from its
//! static equilibrium at rest, sampled at fixed points of each revolution.
//!
//! The deviation scale and the divergence bound are the paper rotor's (L = 1 µm, 1 mm of
//! deviation, `vocab::DIVERGE_UM`) until they are derived per model.

use crate::integrate::rkf45::{Rkf45Options, SolveStats, SolveStatus, solve_system};
use crate::rotor::Rotor;
use crate::rotor::element::Kind;
use crate::rotor::forces::cage_ratio;
use crate::rotor::scaled::{Angles, Scaled, Scaling, rhs};
use crate::rotor::statics::statics;
use crate::vocab::{DIVERGE_UM, failure};
use std::f64::consts::TAU;
use std::ops::ControlFlow;

/// L [m per unit u] of the deviation form.
pub const LENGTH: f64 = 1e-6;

/// What a run records.
#[derive(Clone, Debug)]
pub struct ModelRun {
    pub status: SolveStatus,
    pub stats: SolveStats,
    /// The displacements q [m] at each sample (every coordinate, in node order), the first
    /// at the start.
    pub q: Vec<Vec<f64>>,
}

/// Integrates `rotor` at `speed` [rad/s] for `revs` revolutions from its statics at rest,
/// recording q `per_rev` times a revolution; the divergence rule at each revolution's end.
pub fn reference(
    rotor: &Rotor,
    speed: f64,
    revs: u32,
    per_rev: u32,
    options: &Rkf45Options,
) -> Result<ModelRun, String> {
    let st = statics(rotor)?;
    let scaled = Scaled::new(rotor, speed, &Scaling::deviation(speed, LENGTH, &st));
    let n = rotor.n_coords();
    // θ1 = ratio·φ + phase of each ball bearing; in the deviation form φ = τ.
    let cages: Vec<[f64; 2]> = rotor
        .of_kind(Kind::BallBearing)
        .map(|b| [cage_ratio(b), b.value("cage_phase_deg").to_radians()])
        .collect();
    let mut angles = vec![[0.0; 2]; cages.len()];
    let mut f = vec![0.0; n];
    let system = |tau: f64, y: &[f64], dy: &mut [f64]| {
        for (a, [ratio, phase]) in angles.iter_mut().zip(&cages) {
            let theta = ratio * tau + phase;
            *a = [theta.cos(), theta.sin()];
        }
        let at = Angles {
            rotor: [tau.cos(), tau.sin()],
            cages: &angles,
        };
        rhs(&scaled, &at, y, dy, &mut f);
    };
    let outputs: Vec<f64> = (0..=revs * per_rev)
        .map(|k| TAU * k as f64 / per_rev as f64)
        .collect();
    let mut y = vec![0.0; 2 * n];
    let mut q = Vec::with_capacity(outputs.len());
    let (status, stats) = solve_system(system, &mut y, &outputs, options, |k, _, y| {
        q.push((0..n).map(|i| st.q[i] + LENGTH * y[i]).collect());
        match k % per_rev as usize {
            0 => match failure(y[..n].iter().copied(), DIVERGE_UM) {
                Some(s) => ControlFlow::Break(SolveStatus::from_failure(s)),
                None => ControlFlow::Continue(()),
            },
            _ => ControlFlow::Continue(()),
        }
    });
    Ok(ModelRun { status, stats, q })
}

//! A model file's run at one constant speed, from its static equilibrium at rest, sampled at
//! fixed points of each revolution: through the f64 reference (adaptive RKF45 on the
//! deviation form of `rotor::scaled`, continuous angles, library trigonometry) or through
//! fixed-step RK4 in f64 or f32 with the shaft and cage angles from the integer clock, as the
//! twin of the hand-written model computes them (docs/model.md §8.3).
//!
//! Each model runs in its own deviation scale L (`rotor::scaled::deviation_length`, 1 µm for
//! the paper's rotor), so the divergence bound `vocab::DIVERGE_UM` (1000 units of u) is
//! 1000·L, and the reference's absolute tolerance is in units of L.

use crate::integrate::rk4::RK4_STAGE_HALF_STEPS;
use crate::integrate::rkf45::{Rkf45Options, SolveStats, SolveStatus, solve_system};
use crate::integrate::tableau::{RK4, low_storage_step_slice};
use crate::model::Real;
use crate::model::phase::{MAX_STEPS_PER_REV, PhaseClock, RotorTable};
use crate::rotor::Rotor;
use crate::rotor::element::Kind;
use crate::rotor::forces::cage_ratio;
use crate::rotor::scaled::{Angles, Scaled, Scaling, deviation_length, rhs};
use crate::rotor::statics::statics;
use crate::vocab::{DIVERGE_UM, failure};
use std::f64::consts::TAU;
use std::ops::ControlFlow;

/// What a run records.
#[derive(Clone, Debug)]
pub struct ModelRun {
    pub status: SolveStatus,
    /// The adaptive solve's counts (the reference only).
    pub stats: Option<SolveStats>,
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
    if per_rev == 0 {
        return Err("no samples a revolution".into());
    }
    let st = statics(rotor)?;
    let length = deviation_length(rotor);
    let scaled = Scaled::new(rotor, speed, &Scaling::deviation(speed, length, &st));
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
        q.push((0..n).map(|i| st.q[i] + length * y[i]).collect());
        match (k % per_rev as usize, diverged(&y[..n])) {
            (0, Some(status)) => ControlFlow::Break(status),
            _ => ControlFlow::Continue(()),
        }
    });
    Ok(ModelRun {
        status,
        stats: Some(stats),
        q,
    })
}

/// The divergence rule on the deviations u = y[..n], as a solve's status.
fn diverged<T: Into<f64> + Copy>(u: &[T]) -> Option<SolveStatus> {
    failure(u.iter().map(|&v| v.into()), DIVERGE_UM).map(SolveStatus::from_failure)
}

/// Integrates `rotor` at `speed` [rad/s] for `revs` revolutions by RK4 in `T` at
/// `steps_per_rev` steps, from its statics at rest, recording q `per_rev` times a revolution
/// (a divisor of the steps); the divergence rule at each revolution's end.
pub fn twin<T: Real + Into<f64>>(
    rotor: &Rotor,
    speed: f64,
    revs: u32,
    steps_per_rev: u32,
    per_rev: u32,
) -> Result<ModelRun, String> {
    if !(1..=MAX_STEPS_PER_REV).contains(&steps_per_rev) {
        return Err(format!(
            "steps per revolution {steps_per_rev} outside 1..={MAX_STEPS_PER_REV}"
        ));
    }
    if per_rev == 0 || !steps_per_rev.is_multiple_of(per_rev) {
        return Err(format!(
            "{per_rev} samples a revolution do not divide {steps_per_rev} steps"
        ));
    }
    let st = statics(rotor)?;
    let length = deviation_length(rotor);
    let scaled: Scaled<T> =
        Scaled::new(rotor, speed, &Scaling::deviation(speed, length, &st)).cast();
    let n = rotor.n_coords();
    // The shaft angle from its table and each cage from its own integer clock (a clock
    // that does not turn gives the shaft angles when there is no bearing).
    let shaft = PhaseClock::of_cage(0.0, 0.0, steps_per_rev);
    let cages: Vec<PhaseClock> = rotor
        .of_kind(Kind::BallBearing)
        .map(|b| {
            let phase = b.value("cage_phase_deg").to_radians();
            PhaseClock::of_cage(cage_ratio(b), phase, steps_per_rev)
        })
        .collect();
    let table = RotorTable::new(steps_per_rev).cast::<T>();
    let shaft_half = shaft.half_steps::<T>();
    let cage_half: Vec<_> = cages.iter().map(|c| c.half_steps::<T>()).collect();
    let h = T::from_f64(TAU / steps_per_rev as f64);
    let mut y = vec![T::zero(); 2 * n];
    let (mut yi, mut k, mut acc, mut f) = (y.clone(), y.clone(), y.clone(), vec![T::zero(); n]);
    let mut stage_cages = [(); 3].map(|_| vec![[T::zero(); 2]; cages.len()]);
    let record = |y: &[T]| -> Vec<f64> {
        (0..n)
            .map(|i| st.q[i] + length * Into::<f64>::into(y[i]))
            .collect()
    };
    let mut q = vec![record(&y)];
    let every = steps_per_rev / per_rev;
    for rev in 0..revs {
        for step in 0..steps_per_rev {
            let rotor_at = shaft.stage_phases(&table, &shaft_half, rev, step);
            for (j, (clock, half)) in cages.iter().zip(&cage_half).enumerate() {
                let phases = clock.stage_phases(&table, half, rev, step);
                for (s, ph) in phases.iter().enumerate() {
                    stage_cages[s][j] = [ph.cage_cos, ph.cage_sin];
                }
            }
            low_storage_step_slice(&RK4, h, &mut y, [&mut yi, &mut k, &mut acc], |i, yi, dy| {
                let s = RK4_STAGE_HALF_STEPS[i] as usize;
                let angles = Angles {
                    rotor: [rotor_at[s].rotor_cos, rotor_at[s].rotor_sin],
                    cages: &stage_cages[s],
                };
                rhs(&scaled, &angles, yi, dy, &mut f);
            });
            if (step + 1).is_multiple_of(every) {
                q.push(record(&y));
            }
        }
        if let Some(status) = diverged(&y[..n]) {
            return Ok(ModelRun {
                status,
                stats: None,
                q,
            });
        }
    }
    Ok(ModelRun {
        status: SolveStatus::Ok,
        stats: None,
        q,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotor::file::parse;
    use crate::rotor::file::tests::JEFFCOTT;

    #[test]
    fn a_run_refuses_steps_and_samples_it_cannot_take() {
        let r = parse(JEFFCOTT).unwrap();
        let twin64 = |steps, per_rev| twin::<f64>(&r, 100.0, 1, steps, per_rev).unwrap_err();
        assert!(twin64(0, 1).contains("steps per revolution 0 outside 1..=32767"));
        assert!(twin64(MAX_STEPS_PER_REV + 1, 1).contains("32768 outside"));
        assert!(twin64(64, 0).contains("0 samples a revolution do not divide 64 steps"));
        assert!(twin64(64, 48).contains("48 samples a revolution do not divide 64 steps"));
        assert_eq!(twin::<f64>(&r, 100.0, 1, 64, 16).unwrap().q.len(), 17);
        assert_eq!(
            twin::<f64>(&r, 100.0, 1, MAX_STEPS_PER_REV, 1)
                .unwrap()
                .q
                .len(),
            2
        );
        let o = Rkf45Options::default();
        assert!(
            reference(&r, 100.0, 1, 0, &o)
                .unwrap_err()
                .contains("no samples")
        );
        assert_eq!(reference(&r, 100.0, 2, 3, &o).unwrap().q.len(), 7);
    }

    #[test]
    fn a_run_that_leaves_the_divergence_bound_stops_at_that_revolutions_end() {
        // A cross-coupled shaft stiffness (kxy = −kyx = 1e5 N/m) against c = 200 N s/m on
        // 10 kg at ωn = 316 rad/s whirls unstably at ≈ kxy/(2·m·ωn) − c/(2m) ≈ 5.8/s: from
        // the imbalance's µm it leaves the bound, 1000·L = 10 mm (L = 10 µm from the rub's
        // 100 µm clearance), after some twenty-five revolutions at 100 rad/s.
        let mut r = parse(JEFFCOTT).unwrap();
        r.set("shaft.kxy", 1e5).unwrap();
        r.set("shaft.kyx", -1e5).unwrap();
        r.set("rub.kr", 0.0).unwrap();
        let run = twin::<f64>(&r, 100.0, 50, 256, 1).unwrap();
        assert_eq!(run.status, SolveStatus::Diverged);
        let stopped = run.q.len() - 1;
        assert!((1..50).contains(&stopped), "{stopped} revolutions");
        let largest = |q: &[f64]| q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (last, before) = (largest(&run.q[stopped]), largest(&run.q[stopped - 1]));
        let bound = DIVERGE_UM * deviation_length(&r);
        assert_eq!(bound, 1e-2);
        assert!(last > bound && before <= bound, "{before} then {last} m");
        let o = Rkf45Options::default();
        let rkf = reference(&r, 100.0, 50, 1, &o).unwrap();
        assert_eq!(rkf.status, SolveStatus::Diverged);
        assert_eq!(rkf.q.len(), run.q.len());
    }
}

//! The tolerances of `verify`, in one place (quoted in the README and in verify.json), and
//! how they scale: by RK4's truncation at the step, by rounding in the run's precision, by
//! how the run accumulates errors (slow decay, transient amplification).

use crate::vocab::Precision;
use serde::Serialize;

/// Tolerances of the comparison, in one place (quoted in the README and in verify.json).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Tolerances {
    /// RKF45 relative (and absolute, µm) tolerance of the reference.
    pub reference_rtol: f64,
    /// Stable responses, sweep against the f64 twin (the same RK4 at the same N, differing
    /// only by rounding): difference relative to the response scale, in f32 and in f64.
    /// f32 rounding gives ≈ 1e-6 of p2p on attracting orbits (docs/model.md §8.3).
    pub rounding_f32: f64,
    pub rounding_f64: f64,
    /// Stable responses, f64 twin against the RKF45 reference: RK4's truncation error at the
    /// step h = 2π/(ωN), `truncation_at_10us · (h / 10 µs)²` relative to the response scale:
    /// about three times the upper envelope of docs/model.md §8.2 (order ≈ 2 in h, 2–3e-5 of
    /// p2p at 10 µs). The error is set by h, not by N: the stiff modes have fixed time scales.
    pub truncation_at_10us: f64,
    /// An orbit that decays slowly (|λ| small) accumulates the errors of ≈ 1/|λ|
    /// revolutions: both tolerances grow by max(1, `decay_lambda`/|λ|) (docs/model.md §8.2's
    /// runs decay at ≈ 0.05/rev), at most `max_slow_decay`-fold.
    pub decay_lambda: f64,
    pub max_slow_decay: f64,
    /// A transient that amplifies perturbations (transient chaos before a stable orbit)
    /// amplifies the rounding and truncation errors alike: both tolerances are multiplied
    /// by A, the largest growth of the twin's Benettin perturbation over any stretch of the
    /// run, transient included (A = 1 when every perturbation decays). Where the scaled
    /// tolerance passes `pointwise_limit` the trajectories have separated: the response is
    /// compared by invariants (regime `sensitive`).
    pub pointwise_limit: f64,
    /// Absolute floor [µm] of every position difference (and of the response scale).
    pub abs_um: f64,
    /// Chaotic or sensitive: each invariant agrees within these stated bounds — relative p2p
    /// and r max (extremes of a chaotic trajectory, the noisiest invariants); the Poincaré
    /// mean and spread relative to the response scale; the rub contact fraction
    /// (absolute); the largest rub force (relative) — or, where the response itself
    /// scatters more, within `window_scatter` times the difference between its values over
    /// the two halves of the reference's sampled window (an intermittent response).
    pub window_scatter: f64,
    pub chaotic_p2p_rel: f64,
    pub chaotic_stat_rel: f64,
    pub chaotic_rub_fraction_abs: f64,
    pub chaotic_force_rel: f64,
    /// Lyapunov exponents (sweep against the f64 twin) agree when on the same side of the
    /// chaos threshold 0.02/rev, or within this much of each other (±0.01–0.02/rev
    /// finite-window scatter, docs/model.md §11).
    pub lambda_abs: f64,
    /// Reporting only: Poincaré points repeating within this fraction of p2p with a period
    /// of at most `max_period` revolutions label the regime `P<n>`.
    pub periodic_repeat: f64,
    pub max_period: usize,
}

/// The paper rotor's |λ|max at its printed values with the rub engaged [rad/s] (`rotorsweep
/// modal`): the time scale at which `truncation_at_10us` was fitted.
pub const PAPER_LAMBDA_MAX: f64 = 7574.0;

pub const TOLERANCES: Tolerances = Tolerances {
    reference_rtol: 1e-10,
    rounding_f32: 1e-4,
    rounding_f64: 1e-9,
    truncation_at_10us: 1e-4,
    decay_lambda: 0.05,
    max_slow_decay: 20.0,
    pointwise_limit: 0.01,
    abs_um: 1e-3,
    window_scatter: 2.0,
    chaotic_p2p_rel: 0.10,
    chaotic_stat_rel: 0.05,
    chaotic_rub_fraction_abs: 0.05,
    chaotic_force_rel: 0.25,
    lambda_abs: 0.03,
    periodic_repeat: 0.01,
    max_period: 16,
};

impl Tolerances {
    /// RK4's truncation tolerance relative to the response scale at the step `h` [s].
    pub fn truncation(&self, h: f64) -> f64 {
        self.truncation_at_10us * (h / 10e-6).powi(2)
    }

    /// [`Tolerances::truncation`] of a model file whose stiffest linearised eigenvalue (its
    /// RK4 guard's |λ|max) is `lambda_max` [rad/s]: its step measured in the paper rotor's
    /// time scale, h·|λ|max / [`PAPER_LAMBDA_MAX`], as RK4's error is a function of h·λ.
    pub fn truncation_of_model(&self, h: f64, lambda_max: f64) -> f64 {
        self.truncation(h * lambda_max / PAPER_LAMBDA_MAX)
    }

    /// The factor by which errors accumulate in a response decaying at λ per revolution
    /// (λ < 0) after a transient that amplified perturbations at most `amplification`-fold.
    pub fn accumulation(&self, lambda: f64, amplification: f64) -> f64 {
        let slow = (self.decay_lambda / lambda.abs().max(1e-12)).clamp(1.0, self.max_slow_decay);
        slow * amplification.max(1.0)
    }

    /// The rounding tolerance of a sweep run in `precision`.
    pub fn rounding(&self, precision: Precision) -> f64 {
        match precision {
            Precision::F32 => self.rounding_f32,
            Precision::F64 => self.rounding_f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncation_grows_with_the_square_of_the_step() {
        let t = TOLERANCES;
        assert!((t.truncation(10e-6) - 1e-4).abs() < 1e-18);
        assert!((t.truncation(20e-6) - 4e-4).abs() < 1e-18);
        assert!((t.truncation(5e-6) - 2.5e-5).abs() < 1e-18);
        // A model ten times less stiff than the paper's rotor: a ten times longer step
        // errs as much.
        let lambda = PAPER_LAMBDA_MAX / 10.0;
        assert!((t.truncation_of_model(100e-6, lambda) - 1e-4).abs() < 1e-18);
        assert!((t.truncation_of_model(10e-6, PAPER_LAMBDA_MAX) - 1e-4).abs() < 1e-18);
    }

    #[test]
    fn errors_accumulate_over_slow_decay_and_transient_amplification() {
        let t = TOLERANCES;
        // Decaying faster than 0.05/rev: no growth; slower: 0.05/|λ|, at most 20-fold.
        assert_eq!(t.accumulation(-0.1, 1.0), 1.0);
        assert!((t.accumulation(-0.01, 1.0) - 5.0).abs() < 1e-12);
        assert!((t.accumulation(0.01, 1.0) - 5.0).abs() < 1e-12);
        assert_eq!(t.accumulation(-1e-4, 1.0), 20.0);
        assert_eq!(t.accumulation(0.0, 1.0), 20.0);
        // Times the amplification, never less than 1.
        assert!((t.accumulation(-0.01, 3.0) - 15.0).abs() < 1e-12);
        assert_eq!(t.accumulation(-0.1, 0.5), 1.0);
        assert_eq!(t.rounding(Precision::F32), 1e-4);
        assert_eq!(t.rounding(Precision::F64), 1e-9);
    }
}

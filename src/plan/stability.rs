//! The RK4 stability guard (docs/model.md §8.1), defined once for sweeps, `simulate` and
//! the ramp simulate: with N steps per revolution the step 2π/(ωN) is largest at the
//! slowest speed, and |λ|max grows with every stiffness.

use crate::io::{ceil_sig, sig};
use crate::model::modal::StepLimit;
use crate::model::phase::MAX_STEPS_PER_REV;
use crate::model::ramp::MAX_RAMP_STEPS;
use crate::model::{Params, RubReference};
use anyhow::{Result, bail};
use std::f64::consts::TAU;

/// The most steps one instance integrates: the kernel counts global steps in a u32.
pub const MAX_STEPS_PER_INSTANCE: u64 = u32::MAX as u64;

/// Parameters that do not change the static equilibrium nor its modes (docs/model.md §4:
/// the equilibrium has no imbalance and no rub; with the geometric rub reference the rub
/// touches at rest, so kr counts then).
pub fn dynamic_only(key: &str, p: &Params) -> bool {
    matches!(key, "e" | "f" | "delta") || (key == "kr" && p.rub_reference == RubReference::Static)
}

/// The worst case of one structure for the RK4 stability guard
/// (`Plan::stability_cases`, plan/worst_case.rs).
#[derive(Clone, Debug)]
pub struct StabilityCase {
    /// The slowest speed of the grid [rad/s].
    pub speed: f64,
    /// The structural axis values (and the largest kr, f), e.g. `kt = 2.5e9, kr = 1.25e8`.
    pub structure: String,
    pub limit: StepLimit,
}

impl StabilityCase {
    /// One run's case: `speed` its slowest speed, `limit` its structure's.
    pub fn single(speed: f64, limit: StepLimit) -> Self {
        StabilityCase {
            speed,
            structure: String::new(),
            limit,
        }
    }
}

/// Where the guard checks a step, for the words of its refusal.
#[derive(Clone, Copy, Debug)]
pub enum GuardSite {
    /// A sweep's `integration.steps_per_rev` (with `[ramp]`: the ramp's slowest speed).
    Sweep { ramp: bool },
    /// `simulate --method rk4` at one speed; `given`: `--steps-per-rev` was set, else its
    /// default is refused.
    Simulate { given: bool },
    /// `simulate --ramp-from …` at the slowest speed of its ramp.
    SimulateRamp,
}

/// The RK4 stability guard (docs/model.md §8.1), the one rule of every fixed-step path: with
/// N steps per revolution the step 2π/(ωN) must stay below 2.83/|λ|max at every case's
/// slowest speed. Refuses the worst case that does not, naming its speed, structure, step and
/// limit, and the smallest N that passes every case — or, when no N up to
/// [`MAX_STEPS_PER_REV`] does, the slowest speed that can pass.
pub fn guard(cases: &[StabilityCase], n: u32, site: GuardSite) -> Result<()> {
    let step = |speed: f64| TAU / (speed * n as f64);
    let Some(worst) = cases
        .iter()
        .filter(|c| step(c.speed) > c.limit.max_step)
        .max_by(|a, b| {
            (step(a.speed) / a.limit.max_step).total_cmp(&(step(b.speed) / b.limit.max_step))
        })
    else {
        return Ok(());
    };
    let needed = cases
        .iter()
        .map(|c| c.limit.min_steps_per_rev(c.speed))
        .max()
        .unwrap_or(0);
    let slowest_passing = sig(ceil_sig(worst.limit.min_speed(MAX_STEPS_PER_REV), 5), 6);
    let (key, flag, what, beyond) = match site {
        GuardSite::Sweep { ramp } => (
            format!("integration.steps_per_rev = {n}"),
            "steps_per_rev",
            if ramp {
                "the ramp (ramp.from, ramp.to)"
            } else {
                "the grid"
            },
            format!(
                "raise the slowest speed of {} to ≥ {slowest_passing} rad/s",
                if ramp { "[ramp]" } else { "[axes]" }
            ),
        ),
        GuardSite::Simulate { given } => (
            if given {
                format!("--steps-per-rev {n}")
            } else {
                format!("the default steps per revolution {n}")
            },
            "--steps-per-rev",
            "the run",
            format!("below {slowest_passing} rad/s use --method rkf45"),
        ),
        GuardSite::SimulateRamp => (
            format!("--steps-per-rev {n}"),
            "--steps-per-rev",
            "the ramp",
            format!(
                "ramp no slower than {slowest_passing} rad/s (--ramp-from, --ramp-to), or use --method rkf45"
            ),
        ),
    };
    let advice = if needed <= MAX_STEPS_PER_REV as u64 {
        format!("use {flag} ≥ {needed}")
    } else {
        format!("no {flag} up to the largest, {MAX_STEPS_PER_REV}, passes: {beyond}")
    };
    let structure = if worst.structure.is_empty() {
        String::new()
    } else {
        format!(" with {}", worst.structure)
    };
    bail!(
        "{key}: at {} rad/s, the slowest speed of {what},{structure} the step {} µs is above the RK4 stability limit {} µs (2.83/|λ|max, |λ|max = {} rad/s); {advice}",
        sig(worst.speed, 5),
        sig(step(worst.speed) * 1e6, 4),
        sig(worst.limit.max_step * 1e6, 4),
        sig(worst.limit.lambda_max, 5)
    )
}

/// The ramp bound, the one rule of every ramp: whole revolutions of `revs` at N steps each
/// (after `transient_revs`) must fit the instance's step counter and the ramp's half-step
/// counter ([`MAX_STEPS_PER_INSTANCE`], [`MAX_RAMP_STEPS`]). Returns the revolutions as a u32.
pub fn ramp_revolutions(revs: u64, transient_revs: u32, n: u32) -> Option<u32> {
    u32::try_from(revs).ok().filter(|&r| {
        (r as u64 + transient_revs as u64) * n as u64 <= MAX_STEPS_PER_INSTANCE
            && r as u64 * n as u64 <= MAX_RAMP_STEPS
    })
}

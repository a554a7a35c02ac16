//! The RK4 stability guard (docs/model.md §8.1), defined once for sweeps, `simulate` and
//! the ramp simulate: with N steps per revolution the step 2π/(ωN) is largest at the
//! slowest speed, and |λ|max grows with every stiffness.

use super::Plan;
use super::axes::{Axis, AxisKind};
use super::plan::MAX_STEPS_PER_INSTANCE;
use super::plan::dynamic_only;
use crate::io::{ceil_sig, sig};
use crate::model::modal::{StepLimit, rk4_step_limit};
use crate::model::phase::MAX_STEPS_PER_REV;
use crate::model::ramp::{MAX_RAMP_STEPS, Ramp};
use anyhow::{Result, bail};
use rayon::prelude::*;
use std::f64::consts::TAU;

impl Plan {
    /// The slowest speed of the grid [rad/s]: of its speed axis, or of its ramp (a ramp's
    /// step dt = Δφ/ω is largest where it runs slowest).
    pub fn slowest_speed(&self) -> f64 {
        if let Some(r) = &self.spec.ramp {
            // A coast-down's last whole revolution ends just below `to`, the faster the
            // further.
            return self.ramp_rates().iter().fold(r.from.min(r.to), |w, &rate| {
                w.min(
                    Ramp {
                        rate,
                        ..self.ramp(0).expect("a ramp")
                    }
                    .end_speed(),
                )
            });
        }
        self.axes
            .iter()
            .find(|a| matches!(a.kind, AxisKind::Speed { .. }))
            .map(|a| {
                (0..a.values.len())
                    .map(|i| a.si(i))
                    .fold(f64::INFINITY, f64::min)
            })
            .expect("validated: a speed axis or a ramp")
    }

    /// The worst case of every structure for the RK4 stability guard (docs/model.md §8.1): with N
    /// steps per revolution the step 2π/(ωN) is largest at the slowest speed, and |λ|max
    /// grows with the stiffnesses: the structural parameters through the static equilibrium,
    /// the rub stiffness kr (and its friction coupling f) when the disk touches. So each
    /// distinct structure is checked at the slowest speed of the grid with the largest kr
    /// and f of the grid; if these pass, every instance of the structure passes.
    pub fn stability_cases(&self) -> Result<Vec<StabilityCase>> {
        let slowest = self.slowest_speed();
        // At every non-structural parameter axis, the index of its largest value (kr and f
        // decide; e and δ do not enter the linearisation).
        let worst_index = |a: &Axis| {
            (0..a.values.len())
                .max_by(|&i, &j| a.values[i].total_cmp(&a.values[j]))
                .unwrap_or(0)
        };
        let structural: Vec<usize> = (0..self.axes.len())
            .filter(|&k| match &self.axes[k].kind {
                AxisKind::Param(key) => !dynamic_only(key, &self.base),
                _ => false,
            })
            .collect();
        let combos: u64 = structural
            .iter()
            .map(|&k| self.axes[k].values.len() as u64)
            .product();
        (0..combos)
            .into_par_iter()
            .map(|c| {
                let mut coords: Vec<usize> = self.axes.iter().map(worst_index).collect();
                let mut rest = c;
                for &k in structural.iter().rev() {
                    let n = self.axes[k].values.len() as u64;
                    coords[k] = (rest % n) as usize;
                    rest /= n;
                }
                let g = coords
                    .iter()
                    .zip(&self.axes)
                    .fold(0u64, |g, (&i, a)| g * a.values.len() as u64 + i as u64);
                let (p, _) = self.instance(g);
                let eq = self.equilibrium(g, &p)?;
                let structure = structural
                    .iter()
                    .map(|&k| {
                        let value = self.axes[k].values[coords[k]];
                        format!("{} = {}", self.axes[k].name, sig(value, 5))
                    })
                    .chain(
                        self.axes
                            .iter()
                            .zip(&coords)
                            .filter(|(a, _)| {
                                matches!(&a.kind, AxisKind::Param(k) if k == "kr" || k == "f")
                                    && dynamic_only(&a.name, &self.base)
                            })
                            .map(|(a, &i)| format!("{} = {}", a.name, sig(a.values[i], 5))),
                    )
                    .collect::<Vec<_>>()
                    .join(", ");
                Ok(StabilityCase {
                    speed: slowest,
                    structure,
                    limit: rk4_step_limit(&p, &eq),
                })
            })
            .collect()
    }

    /// The smallest steps per revolution with which every instance passes the RK4 stability
    /// guard (it may exceed [`MAX_STEPS_PER_REV`]).
    pub fn min_stable_steps_per_rev(&self) -> Result<u64> {
        Ok(self
            .stability_cases()?
            .iter()
            .map(|c| c.limit.min_steps_per_rev(c.speed))
            .max()
            .unwrap_or(0))
    }

    /// Refuses the sweep if any instance's step 2π/(ωN) is above its RK4 stability limit
    /// ([`guard`] over every structure's worst case).
    pub(super) fn check_stability(&self) -> Result<()> {
        let site = GuardSite::Sweep {
            ramp: self.spec.ramp.is_some(),
        };
        guard(
            &self.stability_cases()?,
            self.integration.steps_per_rev,
            site,
        )
    }
}

/// The worst case of one structure for the RK4 stability guard ([`Plan::stability_cases`]).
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
            "the grid",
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

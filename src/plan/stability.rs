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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::modal::RK4_STABILITY_RADIUS;
    use crate::model::static_equilibrium;

    fn case(speed: f64, max_step: f64, structure: &str) -> StabilityCase {
        StabilityCase {
            speed,
            structure: structure.into(),
            limit: StepLimit {
                lambda_max: RK4_STABILITY_RADIUS / max_step,
                max_step,
            },
        }
    }

    const SWEEP: GuardSite = GuardSite::Sweep { ramp: false };

    #[test]
    fn a_step_at_the_limit_passes_and_the_next_float_beyond_it_is_refused() {
        let (n, speed) = (64, 100.0);
        let step = TAU / (speed * n as f64);
        assert!(guard(&[case(speed, step, "")], n, SWEEP).is_ok());
        let e = guard(&[case(speed, step.next_down(), "")], n, SWEEP).unwrap_err();
        assert!(e.to_string().contains("at 100 rad/s"), "{e}");
    }

    #[test]
    fn the_refusal_names_the_case_furthest_beyond_its_limit() {
        // At 100 rad/s the step is 2.5 times its limit, at 400 rad/s 3.5 times: the second is
        // named, in either order. (Its step, and its step times its limit, are the smaller.)
        let n = 64;
        let step = |speed: f64| TAU / (speed * n as f64);
        let a = case(100.0, step(100.0) / 2.5, "kt = 1");
        let b = case(400.0, step(400.0) / 3.5, "kt = 2");
        for cases in [[a.clone(), b.clone()], [b, a]] {
            let e = guard(&cases, n, SWEEP).unwrap_err().to_string();
            assert!(
                e.contains("at 400 rad/s") && e.contains("with kt = 2"),
                "{e}"
            );
            // 3.5 times 64 steps, within the clock's range: the advice is a step count.
            assert!(e.contains("use steps_per_rev ≥ 22"), "{e}");
        }
    }

    #[test]
    fn the_dynamic_only_keys_leave_the_static_equilibrium_where_it_was() {
        // docs/model.md §4: the equilibrium has no imbalance and no rub, so e, f, δ and kr
        // never move it, and every structural value does. From the geometric reference the
        // rub is engaged at rest (δ = 0.1 µm here, below the disk's sag): kr then stiffens
        // the linearisation's step limit and is not dynamic only.
        use crate::model::modal::rk4_step_limit;
        let moved = |p: &Params, key: &str| {
            let mut q = p.clone();
            let v = q.get_f64(key).unwrap();
            q.set_f64(key, v * 1.5 + 1e-6).unwrap();
            static_equilibrium(&q).unwrap().q != static_equilibrium(p).unwrap().q
        };
        let p = Params::preset("paper_printed").unwrap();
        let mut geometric = p.clone();
        geometric.rub_reference = RubReference::Geometric;
        geometric.set_f64("delta", 1e-7).unwrap();
        for key in ["e", "f", "delta"] {
            for p in [&p, &geometric] {
                assert!(dynamic_only(key, p) && !moved(p, key), "{key}");
            }
        }
        assert!(dynamic_only("kr", &p) && !moved(&p, "kr"));
        assert!(!dynamic_only("kr", &geometric));
        let limit = |p: &Params| rk4_step_limit(p, &static_equilibrium(p).unwrap()).unwrap();
        let mut stiffer = geometric.clone();
        stiffer.set_f64("kr", geometric.kr * 10.0).unwrap();
        assert!(limit(&stiffer).lambda_max > limit(&geometric).lambda_max);
        assert!(!dynamic_only("kt", &p) && moved(&p, "kt"));
    }

    #[test]
    fn a_ramp_fits_both_counters_up_to_their_last_step() {
        // The half-step counter: at most u32::MAX / 2 ramp steps, one revolution a step.
        let ramp = MAX_RAMP_STEPS;
        assert_eq!(ramp_revolutions(ramp, 0, 1), Some(ramp as u32));
        assert_eq!(ramp_revolutions(ramp + 1, 0, 1), None);
        // At 2 steps a revolution, half as many revolutions.
        let half = MAX_RAMP_STEPS / 2;
        assert_eq!(ramp_revolutions(half, 0, 2), Some(half as u32));
        assert_eq!(ramp_revolutions(half + 1, 0, 2), None);
        // The instance's counter: transient and ramp at most u32::MAX steps (2 a
        // revolution, after a transient long enough that the ramp's own 2·r stays within
        // its counter).
        let (t, n) = (1_500_000_000u32, 2u32);
        let r = MAX_STEPS_PER_INSTANCE / n as u64 - t as u64;
        assert!(r * n as u64 <= MAX_RAMP_STEPS);
        assert_eq!(ramp_revolutions(r, t, n), Some(r as u32));
        assert_eq!(ramp_revolutions(r + 1, t, n), None);
        assert_eq!(ramp_revolutions(u32::MAX as u64 + 1, 0, 1), None);
    }
}

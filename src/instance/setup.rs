//! An instance ready to integrate: its deviation-form coefficients, its integer clock and
//! the state it starts from — the static equilibrium, an initial offset, a recorded start or
//! a continuation's carried state — and, for ramps, where its speed bins begin.

use super::StateRecord;
use crate::model::phase::PhaseClock;
use crate::model::ramp::{Ramp, RampCoeffs};
use crate::model::rhs::{NQ, NY, dof};
use crate::model::{Coeffs, Equilibrium, Params};
use crate::plan::Plan;
use crate::vocab::Integration;
use anyhow::Result;
use rayon::prelude::*;

/// One instance, ready to integrate: deviation-form coefficients, its clock, and the state
/// it starts from.
#[derive(Clone, Debug)]
pub struct InstanceSetup {
    pub speed: f64,
    pub coeffs: Coeffs<f64>,
    /// The integer clock; its `cage0` is the cage phase at the start.
    pub clock: PhaseClock,
    /// The scaled state at the start (deviation from static, µm and µm/rad): zero from
    /// the static equilibrium.
    pub initial: [f64; NY],
    /// A speed ramp after the transient revolutions (settled at its start speed).
    pub ramp: Option<RampSetup>,
}

/// An instance's ramp: its revolutions and where its speed bins begin.
#[derive(Clone, Debug, PartialEq)]
pub struct RampSetup {
    pub ramp: Ramp,
    /// Whole revolutions of the ramp.
    pub revs: u32,
    /// The ramp revolution at which each speed bin begins, and the end (bins + 1): bin b
    /// holds revolutions `bin_starts[b] .. bin_starts[b + 1]`.
    pub bin_starts: Vec<u32>,
}

impl InstanceSetup {
    /// The instance of `p` at `speed` [rad/s], from its static equilibrium `eq`.
    pub fn new(p: &Params, eq: &Equilibrium, speed: f64, steps_per_rev: u32) -> Self {
        InstanceSetup {
            speed,
            coeffs: crate::model::deviation_coeffs(p, eq, speed),
            clock: PhaseClock::new(p, steps_per_rev),
            initial: [0.0; NY],
            ramp: None,
        }
    }

    /// Grid index `g` of `plan`: from its static equilibrium, offset by its initial offset
    /// (offset axes or an `[initial]` sample), or under its ramp.
    pub fn of_plan(plan: &Plan, g: u64) -> Result<Self> {
        let (p, speed) = plan.instance(g);
        let eq = plan.equilibrium(g, &p)?;
        let setup = InstanceSetup::new(&p, &eq, speed, plan.integration.steps_per_rev);
        if let (Some(ramp), Some(edges)) = (plan.ramp(g), &plan.ramp_edges) {
            return Ok(setup.with_ramp(ramp, p.mrp * p.e, edges));
        }
        Ok(if plan.has_starts() {
            setup.with_offset(plan.start_offset(g))
        } else {
            setup
        })
    }

    /// Grid index `g` of `plan` from exactly where a finished sweep started it: its
    /// recorded start (all 32 states and the cage phase), or the static equilibrium.
    pub fn recorded(plan: &Plan, g: u64, start: Option<([f64; NY], u32)>) -> Result<Self> {
        let (p, speed) = plan.instance(g);
        let eq = plan.equilibrium(g, &p)?;
        let setup = InstanceSetup::new(&p, &eq, speed, plan.integration.steps_per_rev);
        Ok(match start {
            Some((state, cage)) => setup.with_start(state, cage),
            None => setup,
        })
    }

    /// The same instance (set up at the ramp's start speed) under `ramp` after its
    /// transient, its observables order-tracked in bins of speed with these `edges` [rad/s]
    /// (in the ramp's direction).
    pub fn with_ramp(mut self, ramp: Ramp, me: f64, edges: &[f64]) -> Self {
        let r = RampCoeffs::new(&ramp, me);
        self.coeffs.ramp = [r.w0_sq, r.two_alpha, r.inv_rate, r.alpha, r.me];
        let revs = ramp.revolutions() as u32;
        let bin_starts = crate::analysis::runup::bin_starts(&ramp, edges);
        self.ramp = Some(RampSetup {
            ramp,
            revs,
            bin_starts,
        });
        self
    }

    /// The revolutions this instance integrates (its transient, then its ramp or window).
    pub fn total_revs(&self, integration: &Integration) -> u32 {
        match &self.ramp {
            Some(r) => integration.transient_revs + r.revs,
            None => integration.total_revs(),
        }
    }

    /// The same instance started with the disk offset from its static equilibrium by
    /// `offset` = (x, y [µm], vx, vy [mm/s]): w = v/(L ω) in the deviation form.
    pub fn with_offset(mut self, offset: [f64; 4]) -> Self {
        let to_rate = 1e3 / self.speed; // mm/s → µm/s, then per rad at ω
        self.initial[dof::XRP] = offset[0];
        self.initial[dof::YRP] = offset[1];
        self.initial[NQ + dof::XRP] = offset[2] * to_rate;
        self.initial[NQ + dof::YRP] = offset[3] * to_rate;
        self
    }

    /// The same instance started from `state` (scaled, as this instance's deviation form)
    /// with the cage at `cage` (fixed-point turns).
    pub fn with_start(mut self, state: [f64; NY], cage: u32) -> Self {
        self.initial = state;
        self.clock.cage0 = cage;
        self
    }
}

/// The instances of grid indices `indices` of `plan`, ready for a backend.
pub fn of_plan(plan: &Plan, indices: &[u64]) -> Result<Vec<InstanceSetup>> {
    indices
        .par_iter()
        .map(|&g| InstanceSetup::of_plan(plan, g))
        .collect()
}

/// The start of a continuation's next value from where the previous one ended
/// (docs/model.md §11): the same physical positions and velocities re-expressed in the next
/// instance's deviation form (u about its static equilibrium `next.0`, w = du/dτ at its speed
/// `next.1`), the cage phase carried over (the rotor angle is 0 at every revolution's end).
pub fn carry(
    end: &StateRecord,
    prev: (&[f64; NQ], f64),
    next: (&[f64; NQ], f64),
) -> ([f64; NY], u32) {
    let (prev_ref, prev_speed) = prev;
    let (next_ref, next_speed) = next;
    let length = 1e-6; // the deviation form's unit, 1 µm (docs/model.md §8.3)
    let state = std::array::from_fn(|i| {
        if i < NQ {
            end.end[i] + (prev_ref[i] - next_ref[i]) / length
        } else {
            end.end[i] * prev_speed / next_speed
        }
    });
    (state, end.end_cage)
}

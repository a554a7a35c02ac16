//! Fixed-step RK4 with the phases from integer counters (docs/model.md §8.3): the CPU twin of
//! the GPU kernel (`shaders/rk4.wgsl`).

use super::tableau::{RK4, low_storage_step};

const _: () = assert!(RK4.is_subdiagonal());
use crate::model::phase::{HalfSteps, RotorTable};
use crate::model::ramp::Drive;
use crate::model::rhs::{rhs, rhs_ramp};
use crate::model::{Coeffs, NY, Phase, PhaseClock, Real};

/// Twice each RK4 stage time c_i, as half steps: the stage phases sit on the integer clock.
pub const RK4_STAGE_HALF_STEPS: [u32; 4] = [0, 1, 1, 2];

/// A fixed-step RK4 integrator of the scaled equations at `N` steps per revolution.
#[derive(Clone, Debug)]
pub struct Rk4<T> {
    pub coeffs: Coeffs<T>,
    pub clock: PhaseClock,
    /// Step in scaled time, 2π/N.
    pub h: T,
    pub rotor: RotorTable<T>,
    pub half: HalfSteps<T>,
}

impl<T: Real> Rk4<T> {
    pub fn new(coeffs: Coeffs<T>, clock: PhaseClock) -> Self {
        let h = T::from_f64(std::f64::consts::TAU / clock.steps_per_rev as f64);
        Rk4 {
            coeffs,
            clock,
            h,
            rotor: RotorTable::new(clock.steps_per_rev).cast(),
            half: clock.half_steps(),
        }
    }

    /// Advances `y` by step `step` (0 ≤ step < N) of revolution `rev`.
    #[inline(always)]
    pub fn step(&self, rev: u32, step: u32, y: &mut [T; NY]) {
        let phases = self.clock.stage_phases(&self.rotor, &self.half, rev, step);
        self.advance(&phases, y);
    }

    /// Advances `y` by one step whose three stage phases are `phases` (for lanes of
    /// instances, each lane's from its own clock).
    #[inline(always)]
    pub fn advance(&self, phases: &[Phase<T>; 3], y: &mut [T; NY]) {
        low_storage_step(&RK4, self.h, y, |i, yi| {
            let mut dy = [T::zero(); NY];
            rhs(
                &self.coeffs,
                &phases[RK4_STAGE_HALF_STEPS[i] as usize],
                yi,
                &mut dy,
            );
            dy
        });
    }

    /// Advances `y` by one step of a speed ramp: stage i under `drives` of its stage time
    /// (docs/model.md §10, `rhs_ramp`).
    #[inline(always)]
    pub fn advance_ramp(&self, phases: &[Phase<T>; 3], drives: &[Drive<T>; 3], y: &mut [T; NY]) {
        low_storage_step(&RK4, self.h, y, |i, yi| {
            let mut dy = [T::zero(); NY];
            let s = RK4_STAGE_HALF_STEPS[i] as usize;
            rhs_ramp(&self.coeffs, &phases[s], &drives[s], yi, &mut dy);
            dy
        });
    }
}

//! The observables of the sampled revolutions, each rule defined once: the disk extremes
//! (whose differences are the peak-to-peak amplitudes), the largest disk − stator distance
//! from the rub centre, the steps in rub contact and the largest rub force (docs/model.md §2.2).
//!
//! Every path records them with these functions after each step of a sampled revolution:
//! the CPU twin ([`crate::sweep::cpu`], the extremes across SIMD lanes), the RKF45
//! reference of `verify` (at the same N points per revolution), `simulate` (at its output
//! samples of the steady window). The kernel (`shaders/rk4.wgsl`, `integrate`) mirrors
//! [`Extremes::record`] and [`RubContact::record`] line for line.

use crate::model::rhs::{NQ, dof, rub_gap};
use crate::model::{Coeffs, NY, Real};
use crate::vocab::Column;

/// The columns of a Poincaré point of the disk in physical units ([`section_point`]).
pub const POINCARE_COLUMNS: [Column; 4] = [
    Column::new("x_um", "µm"),
    Column::new("y_um", "µm"),
    Column::new("vx_mm_s", "mm/s"),
    Column::new("vy_mm_s", "mm/s"),
];

/// The state indices of the hand-written model's Poincaré section: the disk's (u_x, u_y,
/// w_x, w_y).
pub const DISK_SECTION: [usize; 4] = [dof::XRP, dof::YRP, NQ + dof::XRP, NQ + dof::YRP];

/// The disk's once-per-revolution point of a scaled state: (u_x, u_y, w_x, w_y).
pub fn disk_section(y: &[f64]) -> [f64; 4] {
    DISK_SECTION.map(|j| y[j])
}

/// A scaled Poincaré point (u_x, u_y [µm], w_x, w_y [µm/rad]) in physical units at speed ω:
/// x, y [µm], vx, vy [mm/s] (v = w·L·ω, docs/model.md §8.3).
pub fn section_point(q: [f64; 4], speed: f64) -> [f64; 4] {
    let vel = speed * 1e-3; // w [µm/rad] · ω [rad/s] → µm/s → mm/s
    [q[0], q[1], q[2] * vel, q[3] * vel]
}

/// Smallest and largest disk x, y [µm] and largest rub distance r [µm] seen so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extremes<T> {
    pub x_min: T,
    pub x_max: T,
    pub y_min: T,
    pub y_max: T,
    pub r_max: T,
}

impl<T: Real> Extremes<T> {
    /// Before any sample: ±∞ for the extremes (any sample replaces them), 0 for r max.
    pub fn new() -> Self {
        Extremes {
            x_min: T::from_f64(f64::INFINITY),
            x_max: T::from_f64(f64::NEG_INFINITY),
            y_min: T::from_f64(f64::INFINITY),
            y_max: T::from_f64(f64::NEG_INFINITY),
            r_max: T::zero(),
        }
    }

    /// One sample: disk deviation (x, y) and rub distance r.
    #[inline(always)]
    pub fn record(&mut self, x: T, y: T, r: T) {
        self.x_min = self.x_min.min(x);
        self.x_max = self.x_max.max(x);
        self.y_min = self.y_min.min(y);
        self.y_max = self.y_max.max(y);
        self.r_max = self.r_max.max(r);
    }

    /// The same extremes in another number type (lane `i` of a SIMD pack, or f64).
    pub fn map<U>(self, f: impl Fn(T) -> U) -> Extremes<U> {
        Extremes {
            x_min: f(self.x_min),
            x_max: f(self.x_max),
            y_min: f(self.y_min),
            y_max: f(self.y_max),
            r_max: f(self.r_max),
        }
    }
}

impl<T: Real> Default for Extremes<T> {
    fn default() -> Self {
        Extremes::new()
    }
}

/// The distance r [µm] of disk − stator from the rub centre (docs/model.md §2.2).
#[inline(always)]
pub fn rub_distance<T: Real>(c: &Coeffs<T>, y: &[T; NY]) -> T {
    let (gx, gy) = rub_gap(c, y);
    (gx * gx + gy * gy).sqrt()
}

/// The disk deviation (x, y) [µm] of a scaled state.
#[inline(always)]
pub fn disk<T: Copy>(y: &[T; NY]) -> (T, T) {
    (y[dof::XRP], y[dof::YRP])
}

/// Rub contact of one instance: the samples in contact and the largest normal force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RubContact<T> {
    pub steps: u64,
    /// Largest normal force kr(r − δ) [N] (0 before any contact).
    pub force_max: T,
}

impl<T: Real + PartialOrd> RubContact<T> {
    pub fn new() -> Self {
        RubContact {
            steps: 0,
            force_max: T::zero(),
        }
    }

    /// One sample at rub distance `r` with clearance `delta` and rub stiffness `kr` (in the
    /// units of [`Coeffs`]): in contact when r > δ and the rub is on (kr > 0).
    #[inline(always)]
    pub fn record(&mut self, r: T, delta: T, kr: T) {
        if r > delta && kr > T::zero() {
            self.steps += 1;
            self.force_max = self.force_max.max(kr * (r - delta));
        }
    }
}

impl<T: Real + PartialOrd> Default for RubContact<T> {
    fn default() -> Self {
        RubContact::new()
    }
}

/// The rub normal force at distance r, kr(r − δ)⁺ [N] (docs/model.md §2.2), for series output.
pub fn rub_normal_force(r: f64, delta: f64, kr: f64) -> f64 {
    kr * (r - delta).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Params, Scaling};

    #[test]
    fn the_section_is_the_disk_in_physical_units() {
        let mut y = [0.0; NY];
        y[dof::XRP] = 1.5;
        y[dof::YRP] = -2.0;
        y[NQ + dof::XRP] = 0.25;
        y[NQ + dof::YRP] = -4.0;
        y[dof::XC] = 99.0; // not the disk
        let q = disk_section(&y);
        assert_eq!(q, [1.5, -2.0, 0.25, -4.0]);
        assert_eq!(disk(&y), (1.5, -2.0));
        // w [µm/rad] at 2000 rad/s: 0.25 µm/rad · 2000 rad/s = 500 µm/s = 0.5 mm/s.
        assert_eq!(section_point(q, 2000.0), [1.5, -2.0, 0.5, -8.0]);
    }

    #[test]
    fn the_extremes_take_every_sample() {
        let mut e = Extremes::<f64>::new();
        for (x, y, r) in [(1.0, -1.0, 2.0), (-3.0, 5.0, 1.0), (2.0, 0.0, 4.0)] {
            e.record(x, y, r);
        }
        let expected = Extremes {
            x_min: -3.0,
            x_max: 2.0,
            y_min: -1.0,
            y_max: 5.0,
            r_max: 4.0,
        };
        assert_eq!(e, expected);
        assert_eq!(e.map(|v| v * 2.0).x_min, -6.0);
        assert_eq!(Extremes::<f64>::default(), Extremes::new());
    }

    #[test]
    fn the_rub_distance_is_the_length_of_the_gap() {
        let p = Params {
            kr: 1e7,
            ..Params::default()
        };
        let c = Coeffs::new(&p, 0.0, &Scaling::si([1e-6, 0.0]));
        let mut y = [0.0; NY];
        y[dof::XRP] = 4e-6;
        y[dof::YRP] = 4e-6;
        // gap (4 − 1, 4) µm: r = 5 µm.
        assert!((rub_distance(&c, &y) - 5e-6).abs() < 1e-18);
    }

    #[test]
    fn contact_counts_samples_past_the_clearance_with_the_rub_on() {
        let mut c = RubContact::<f64>::new();
        assert_eq!(c, RubContact::default());
        // δ = 2, kr = 10: r = 1 and r = 2 are not contact, r = 3 and 2.5 are.
        for r in [1.0, 3.0, 2.0, 2.5] {
            c.record(r, 2.0, 10.0);
        }
        assert_eq!(c.steps, 2);
        assert_eq!(c.force_max, 10.0);
        let mut off = RubContact::<f64>::new();
        off.record(5.0, 2.0, 0.0);
        assert_eq!((off.steps, off.force_max), (0, 0.0));
        assert_eq!(rub_normal_force(3.0, 2.0, 10.0), 10.0);
        assert_eq!(rub_normal_force(1.0, 2.0, 10.0), 0.0);
        assert_eq!(rub_normal_force(2.5, 2.0, 4.0), 2.0);
    }
}

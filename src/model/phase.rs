//! Shaft and cage angles from integer counters (docs/model.md §8.3, finding 1).
//!
//! Absolute time is never carried in floating point. A fixed-step integrator counts
//! revolutions and half steps within the revolution; the angles follow from integers:
//!
//! * rotor angle `π·j/N` at half step `j` of `N` steps per revolution, from a table of the
//!   2N + 1 values (the same every revolution);
//! * cage angle as a 32-bit fixed-point fraction of a turn,
//!   `ψ = ψ0 + rev·Δψ_rev + j·Δψ_half (mod 2³²)`: wrapping integer arithmetic, identical on
//!   the CPU and in WGSL.
//!
//! The cage (cos, sin) come from a polynomial on the reduced angle, not from builtins:
//! f64 transcendentals are wrong on lavapipe (wgpu-notes.md), and the CPU twin must compute
//! exactly what the shader computes. Keep in sync with `shaders/phase.wgsl`.

use super::params::Params;
use super::real::Real;
use super::rhs::Phase;

/// Taylor coefficients of sin r / r and cos r in r², accurate to < 1 ulp of f64 on |r| ≤ π/4.
const SIN_COEFFS: [f64; 9] = [
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362880.0,
    -1.0 / 39916800.0,
    1.0 / 6227020800.0,
    -1.0 / 1307674368000.0,
    1.0 / 355687428096000.0,
];
const COS_COEFFS: [f64; 10] = [
    1.0,
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40320.0,
    -1.0 / 3628800.0,
    1.0 / 479001600.0,
    -1.0 / 87178291200.0,
    1.0 / 20922789888000.0,
    -1.0 / 6402373705728000.0,
];

/// (cos, sin) of `quadrant·π/2 + r` for |r| ≤ π/4, without transcendental functions.
#[inline(always)]
pub fn sincos_quadrant<T: Real>(quadrant: u32, r: T) -> (T, T) {
    let (c, s) = sincos_small(r);
    match quadrant & 3 {
        0 => (c, s),
        1 => (-s, c),
        2 => (-c, -s),
        _ => (s, -c),
    }
}

/// (cos r, sin r) for |r| ≤ π/4: the Taylor polynomials of [`sincos_quadrant`].
#[inline(always)]
pub fn sincos_small<T: Real>(r: T) -> (T, T) {
    let r2 = r * r;
    let mut s = T::from_f64(SIN_COEFFS[SIN_COEFFS.len() - 1]);
    for k in (0..SIN_COEFFS.len() - 1).rev() {
        s = s * r2 + T::from_f64(SIN_COEFFS[k]);
    }
    let s = s * r;
    let mut c = T::from_f64(COS_COEFFS[COS_COEFFS.len() - 1]);
    for k in (0..COS_COEFFS.len() - 1).rev() {
        c = c * r2 + T::from_f64(COS_COEFFS[k]);
    }
    (c, s)
}

/// 2π / 2³²: radians per unit of the fixed-point cage phase.
pub const RAD_PER_FIXED: f64 = std::f64::consts::TAU / 4294967296.0;

/// A fraction of a turn as a 32-bit fixed-point number (rounded, modulo one turn).
fn turns_to_fixed(turns: f64) -> u32 {
    (turns_to_fixed48(turns) >> 16) as u32
}

/// A fraction of a turn in 48-bit fixed point, modulo one turn.
fn turns_to_fixed48(turns: f64) -> u64 {
    let frac = turns - turns.floor();
    (frac * 281474976710656.0).round() as u64 & 0xffff_ffff_ffff
}

/// An angle increment in 48-bit fixed point, split into the high 32 and low 16 bits, so
/// that `count·increment` is exact to 2⁻³² turn in u32 arithmetic for every u32 count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixedIncrement {
    pub high: u32,
    pub low16: u32,
}

impl FixedIncrement {
    fn new(turns: f64) -> Self {
        let p = turns_to_fixed48(turns);
        FixedIncrement {
            high: (p >> 16) as u32,
            low16: (p & 0xffff) as u32,
        }
    }

    /// `count · increment` in 32-bit fixed point (wrapping): ⌊count·(high·2¹⁶ + low16)/2¹⁶⌋
    /// mod 2³², exact for every u32 count. The low part is split at 2¹⁶ so that no product
    /// overflows: count·low16 = c_hi·low16·2¹⁶ + c_lo·low16 with c_lo·low16 < 2³². For
    /// count < 2¹⁶ (c_hi = 0) this is count·high + (count·low16 ≫ 16).
    #[inline(always)]
    pub fn times(&self, count: u32) -> u32 {
        let (c_hi, c_lo) = (count >> 16, count & 0xffff);
        count
            .wrapping_mul(self.high)
            .wrapping_add(c_hi.wrapping_mul(self.low16))
            .wrapping_add(c_lo.wrapping_mul(self.low16) >> 16)
    }
}

/// The most steps per revolution: half-step indices 0 … 2N stay below 2¹⁶ (the rotor table
/// and the half-step counter), so N ≤ 32767.
pub const MAX_STEPS_PER_REV: u32 = (1 << 15) - 1;
/// The most revolutions a clock counts (a u32 revolution counter; [`FixedIncrement::times`]
/// is exact for all of them). The cage increment itself is rounded to 2⁻⁴⁸ turn, so after
/// R revolutions the cage angle is within R·2⁻⁴⁸ turn of the exact one (3e-9 rad at 10⁵).
pub const MAX_REVOLUTIONS: u64 = u32::MAX as u64;

/// The integer clock of a fixed-step integrator: `N` steps per revolution.
/// Keep in sync with `struct Clock` in `shaders/phase.wgsl`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PhaseClock {
    /// Steps per revolution N.
    pub steps_per_rev: u32,
    /// Cage phase at t = 0 (θ0/2π), fixed point.
    pub cage0: u32,
    /// Cage advance per revolution, frac(Ri/(Ro+Ri)).
    pub cage_per_rev: FixedIncrement,
    /// Cage advance per half step, frac(Ri/(Ro+Ri)/(2N)).
    pub cage_per_half: FixedIncrement,
}

impl PhaseClock {
    /// The clock of `p` at `steps_per_rev` (1 ..= [`MAX_STEPS_PER_REV`]: every caller
    /// validates it first and refuses other values with a message).
    pub fn new(p: &Params, steps_per_rev: u32) -> Self {
        Self::of_cage(p.cage_ratio(), p.cage_phase0, steps_per_rev)
    }

    /// The clock of a cage turning at `ratio` times the shaft from `phase0` [rad].
    pub fn of_cage(ratio: f64, phase0: f64, steps_per_rev: u32) -> Self {
        assert!(
            (1..=MAX_STEPS_PER_REV).contains(&steps_per_rev),
            "steps per revolution must be in 1..={MAX_STEPS_PER_REV} (validated by the caller)"
        );
        PhaseClock {
            steps_per_rev,
            cage0: turns_to_fixed(phase0 / std::f64::consts::TAU),
            cage_per_rev: FixedIncrement::new(ratio),
            cage_per_half: FixedIncrement::new(ratio / (2.0 * steps_per_rev as f64)),
        }
    }

    /// The phase at half step `half` (0 ≤ half ≤ 2N) of revolution `rev`.
    #[inline(always)]
    pub fn phase<T: Real>(&self, rotor: &RotorTable<T>, rev: u32, half: u32) -> Phase<T> {
        let (cage_cos, cage_sin) = cage_sincos(self.cage_fixed(rev, half));
        Phase {
            rotor_cos: rotor.cos[half as usize],
            rotor_sin: rotor.sin[half as usize],
            cage_cos,
            cage_sin,
        }
    }

    /// The phases at the three distinct RK4 stage times of step `step` of revolution `rev`
    /// (half steps 2·step, 2·step + 1, 2·step + 2). At 2·step the rotor angle comes from the
    /// table and the cage angle from the integers; the other two rotate them by the exact
    /// half-step increments, so nothing accumulates from one step to the next.
    #[inline(always)]
    pub fn stage_phases<T: Real>(
        &self,
        rotor: &RotorTable<T>,
        half: &HalfSteps<T>,
        rev: u32,
        step: u32,
    ) -> [Phase<T>; 3] {
        let cage = cage_sincos(self.cage_fixed(rev, 2 * step));
        stage_phases_from(rotor, half, step, cage)
    }

    /// The rotation of the cage angle by one half step.
    pub fn cage_half_step<T: Real>(&self) -> Rotation<T> {
        let increment = self.cage_per_half;
        Rotation::by((increment.high as f64 + increment.low16 as f64 / 65536.0) * RAD_PER_FIXED)
    }

    /// The half-step rotations of the rotor (π/N) and of the cage.
    pub fn half_steps<T: Real>(&self) -> HalfSteps<T> {
        HalfSteps {
            rotor: Rotation::by(std::f64::consts::PI / self.steps_per_rev as f64),
            cage: self.cage_half_step(),
        }
    }

    /// The cage phase as a fixed-point fraction of a turn (any rev, half ≤ 2N < 2¹⁶).
    #[inline(always)]
    pub fn cage_fixed(&self, rev: u32, half: u32) -> u32 {
        self.cage0
            .wrapping_add(self.cage_per_rev.times(rev))
            .wrapping_add(self.cage_per_half.times(half))
    }
}

/// The three RK4 stage phases of step `step` from the cage angle (cos, sin) at its start:
/// the rotor angle from the table, both rotated by the exact half-step increments.
#[inline(always)]
pub fn stage_phases_from<T: Real>(
    rotor: &RotorTable<T>,
    half: &HalfSteps<T>,
    step: u32,
    (c0, s0): (T, T),
) -> [Phase<T>; 3] {
    let h = 2 * step as usize;
    let (c1, s1) = half.cage.rotate(c0, s0);
    let (c2, s2) = half.cage.rotate(c1, s1);
    let (r0, q0) = (rotor.cos[h], rotor.sin[h]);
    let (r1, q1) = half.rotor.rotate(r0, q0);
    let (r2, q2) = half.rotor.rotate(r1, q1);
    let phase = |rotor_cos, rotor_sin, cage_cos, cage_sin| Phase {
        rotor_cos,
        rotor_sin,
        cage_cos,
        cage_sin,
    };
    [
        phase(r0, q0, c0, s0),
        phase(r1, q1, c1, s1),
        phase(r2, q2, c2, s2),
    ]
}

/// A rotation by a fixed angle, as (cos, sin): the half-step advance of the rotor or cage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rotation<T> {
    pub cos: T,
    pub sin: T,
}

/// The rotor and cage rotations by one half step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfSteps<T> {
    pub rotor: Rotation<T>,
    pub cage: Rotation<T>,
}

impl<T: Real> Rotation<T> {
    /// The rotation by `angle` [rad].
    pub fn by(angle: f64) -> Self {
        Rotation {
            cos: T::from_f64(angle.cos()),
            sin: T::from_f64(angle.sin()),
        }
    }

    /// (cos, sin) of the angle after the rotation.
    #[inline(always)]
    pub fn rotate(&self, c: T, s: T) -> (T, T) {
        (c * self.cos - s * self.sin, s * self.cos + c * self.sin)
    }
}

/// The rotor angle πj/N at every half step j = 0 … 2N of a revolution, as (cos, sin): the
/// same for every revolution, computed once in f64 and shared by all instances.
/// Keep in sync with the `rotor` buffer of `shaders/common.wgsl`.
#[derive(Clone, Debug, PartialEq)]
pub struct RotorTable<T> {
    pub cos: Vec<T>,
    pub sin: Vec<T>,
}

impl RotorTable<f64> {
    pub fn new(steps_per_rev: u32) -> Self {
        let angle = |j: u32| std::f64::consts::PI * j as f64 / steps_per_rev as f64;
        RotorTable {
            cos: (0..=2 * steps_per_rev).map(|j| angle(j).cos()).collect(),
            sin: (0..=2 * steps_per_rev).map(|j| angle(j).sin()).collect(),
        }
    }
}

impl<T: Real> RotorTable<T> {
    pub fn cast<U: Real>(&self) -> RotorTable<U>
    where
        T: Into<f64>,
    {
        RotorTable {
            cos: self.cos.iter().map(|&x| U::from_f64(x.into())).collect(),
            sin: self.sin.iter().map(|&x| U::from_f64(x.into())).collect(),
        }
    }
}

/// (cos, sin) of a fixed-point cage angle: quadrant by the top bits, residual exact in i32.
#[inline(always)]
fn cage_sincos<T: Real>(psi: u32) -> (T, T) {
    let (quadrant, residual) = split_fixed(psi);
    sincos_quadrant(quadrant, residual_radians(residual))
}

/// A fixed-point angle as the nearest quadrant and the residual from it (|residual| ≤ 2²⁹).
#[inline(always)]
pub fn split_fixed(psi: u32) -> (u32, i32) {
    let quadrant = psi.wrapping_add(1 << 29) >> 30;
    (quadrant, psi.wrapping_sub(quadrant << 30) as i32)
}

/// The residual of [`split_fixed`] in radians, rounded as every path rounds it.
#[inline(always)]
pub fn residual_radians<T: Real>(residual: i32) -> T {
    T::from_f64(residual as f64) * T::from_f64(RAD_PER_FIXED)
}

/// The phase at continuous scaled time τ = ω t (rotor angle τ, cage θ0 + τ·Ri/(Ro+Ri)).
pub fn phase_at_tau(p: &Params, tau: f64) -> Phase<f64> {
    let rotor = tau.rem_euclid(std::f64::consts::TAU);
    let cage = (p.cage_phase0 + tau * p.cage_ratio()).rem_euclid(std::f64::consts::TAU);
    Phase::from_angles(rotor, cage)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_sincos_matches_std() {
        for i in 0..=2000 {
            let r = -std::f64::consts::FRAC_PI_4 + i as f64 * std::f64::consts::FRAC_PI_2 / 2000.0;
            for q in 0..4u32 {
                let a = q as f64 * std::f64::consts::FRAC_PI_2 + r;
                let (c, s) = sincos_quadrant(q, r);
                assert!((c - a.cos()).abs() < 1e-15, "cos {a}");
                assert!((s - a.sin()).abs() < 1e-15, "sin {a}");
                let (c32, s32) = sincos_quadrant(q, r as f32);
                assert!((c32 as f64 - a.cos()).abs() < 3e-7);
                assert!((s32 as f64 - a.sin()).abs() < 3e-7);
            }
        }
    }

    #[test]
    fn fixed_increments_are_exact_for_every_count() {
        // times(count) = ⌊count · inc48 / 2¹⁶⌋ mod 2³², computed here in u128.
        for turns in [0.3855769230769231, 0.9999999, 1.2345e-5, 0.5] {
            let inc = FixedIncrement::new(turns);
            let inc48 = ((inc.high as u128) << 16) | inc.low16 as u128;
            for count in [
                0u32,
                1,
                65_535,
                65_536,
                65_537,
                131_071,
                1 << 20,
                123_456_789,
                u32::MAX - 1,
                u32::MAX,
            ] {
                let exact = ((count as u128 * inc48) >> 16) as u32;
                assert_eq!(inc.times(count), exact, "turns {turns}, count {count}");
            }
        }
    }

    #[test]
    fn counter_phase_matches_continuous_phase() {
        let p = Params {
            cage_phase0: 0.3,
            ..Params::default()
        };
        let clock = PhaseClock::new(&p, 300);
        let table = RotorTable::new(300);
        for (rev, half) in [
            (0, 0),
            (0, 1),
            (0, 299),
            (0, 600),
            (7, 123),
            (999, 451),
            (65000, 599),
            // Past 2¹⁶ revolutions (the old u32 products overflowed there).
            (65536, 0),
            (70_000, 17),
            (1_000_003, 555),
        ] {
            let tau = std::f64::consts::TAU * (rev as f64 + half as f64 / 600.0);
            let exact = phase_at_tau(&p, tau);
            let got: Phase<f64> = clock.phase(&table, rev, half);
            for (a, b) in [
                (got.rotor_cos, exact.rotor_cos),
                (got.rotor_sin, exact.rotor_sin),
                (got.cage_cos, exact.cage_cos),
                (got.cage_sin, exact.cage_sin),
            ] {
                // Fixed-point truncation (2 × 2^-32 turn), the per-revolution increment's
                // rounding to 2^-49 turn times the revolutions, and the f64 reference's own
                // rounding of τ.
                let bound = 4.0 * std::f64::consts::TAU / 4294967296.0
                    + (rev as f64 + 1.0) * std::f64::consts::TAU / 2f64.powi(49)
                    + 4.0 * f64::EPSILON * tau;
                assert!((a - b).abs() < bound, "rev {rev} half {half}: {a} vs {b}");
            }
        }
    }
}

//! Speed ramps: run-up and coast-down (docs/model.md §10).
//!
//! ω(t) = ω0 + α t, the shaft angle φ = ω0 t + α t²/2, the cage following at its kinematic
//! ratio, and the imbalance force m e (ω² cos φ + α sin φ, ω² sin φ − α cos φ).
//!
//! A ramp is integrated in the shaft angle, not in time: a fixed step Δφ = 2π/N (N steps per
//! revolution, as at constant speed), so the rotor and cage angles come from the same integer
//! clock as at constant speed — exact in f32 over the whole ramp, nothing accumulated — and
//! time follows from the angle in closed form, t(φ) = (ω(φ) − ω0)/α with
//! ω(φ) = √(ω0² + 2αφ). The time step dt = Δφ/ω is then largest at the slowest speed of the
//! ramp, where the RK4 stability guard checks it; every revolution of the ramp has N steps,
//! the accuracy per revolution of a constant-speed run with N steps.
//!
//! In the deviation form the coefficients are scaled at a reference rate ωr (the start
//! speed), the state is w = du/dφ, and with k = ω/ωr:
//! du/dφ = w, dw/dφ = F(u, k·w)·inv_mass/k² − (α/ω²)·w (because d/dt = ω d/dφ and
//! du/dt = ω w): [`Drive`] carries k, 1/k², α/ω² and the imbalance force per RK4 stage.

use super::real::Real;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The most RK4 steps a ramp may take: the backends count its half steps (2 per step, for
/// the shaft angle of ω(φ)) in a u32, as the constant-speed clock counts its steps.
pub const MAX_RAMP_STEPS: u64 = (u32::MAX / 2) as u64;

/// A linear speed ramp from `from` to `to` at |dω/dt| = `rate` [rad/s, rad/s²].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ramp {
    pub from: f64,
    pub to: f64,
    pub rate: f64,
}

impl Ramp {
    /// α [rad/s²]: positive on a run-up, negative on a coast-down.
    pub fn alpha(&self) -> f64 {
        if self.to >= self.from {
            self.rate
        } else {
            -self.rate
        }
    }

    /// The ramp's duration [s].
    pub fn duration(&self) -> f64 {
        (self.to - self.from).abs() / self.rate
    }

    /// The shaft angle the ramp sweeps [rad]: (to² − from²)/(2α).
    pub fn angle(&self) -> f64 {
        (self.to * self.to - self.from * self.from) / (2.0 * self.alpha())
    }

    /// The whole revolutions the ramp takes (its last one ends at or just past `to`).
    pub fn revolutions(&self) -> u64 {
        (self.angle() / TAU).ceil() as u64
    }

    /// ω [rad/s] at the end of the ramp's last whole revolution (at or just past `to`:
    /// the integration runs whole revolutions).
    pub fn end_speed(&self) -> f64 {
        let w2 = self.from * self.from + 2.0 * self.alpha() * self.revolutions() as f64 * TAU;
        w2.max(0.0).sqrt()
    }

    /// ω [rad/s] at shaft angle φ [rad] from the ramp's start: the drive's own speed
    /// ([`Drive::at`]), which runs on past `to` in the part of the last whole revolution
    /// beyond it (labels that stopped at `to` there named a speed the run did not have).
    pub fn speed_at(&self, phi: f64) -> f64 {
        let w2 = self.from * self.from + 2.0 * self.alpha() * phi;
        w2.max(0.0).sqrt()
    }

    /// The time [s] at shaft angle φ from the ramp's start.
    pub fn time_at(&self, phi: f64) -> f64 {
        (self.speed_at(phi) - self.from) / self.alpha()
    }

    /// The shaft angle [rad] at which the ramp passes speed ω.
    pub fn angle_at_speed(&self, speed: f64) -> f64 {
        (speed * speed - self.from * self.from) / (2.0 * self.alpha())
    }

    /// The closed form φ(t) = ω0 t + α t²/2 [rad].
    pub fn angle_at_time(&self, t: f64) -> f64 {
        self.from * t + 0.5 * self.alpha() * t * t
    }
}

/// The per-instance constants of a ramp in the deviation form, as the kernel takes them:
/// ω0², 2α, 1/ωr, α, m e (see [`Drive::at`]). At constant speed (or before a ramp starts)
/// the drive is the constant one of [`Drive::steady`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RampCoeffs<T> {
    pub w0_sq: T,
    pub two_alpha: T,
    pub inv_rate: T,
    pub alpha: T,
    /// m e [kg m]: the imbalance force is m e (ω² cos φ + α sin φ, ω² sin φ − α cos φ).
    pub me: T,
}

impl<T: Copy> RampCoeffs<T> {
    /// From the five constants as `Coeffs::ramp` packs them (the kernel's order).
    pub fn from_packed(r: &[T; 5]) -> Self {
        RampCoeffs {
            w0_sq: r[0],
            two_alpha: r[1],
            inv_rate: r[2],
            alpha: r[3],
            me: r[4],
        }
    }
}

impl RampCoeffs<f64> {
    /// The ramp's constants for a rotor of imbalance `me` [kg m], scaled at ωr = its start.
    pub fn new(ramp: &Ramp, me: f64) -> Self {
        RampCoeffs {
            w0_sq: ramp.from * ramp.from,
            two_alpha: 2.0 * ramp.alpha(),
            inv_rate: 1.0 / ramp.from,
            alpha: ramp.alpha(),
            me,
        }
    }
}

/// The drive at one RK4 stage: the rate ratio k = ω/ωr and the factors the right-hand side
/// needs (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive<T> {
    pub k: T,
    pub inv_k2: T,
    /// α/ω² [per rad]: the term −(α/ω²)·w of dw/dφ.
    pub drag: T,
    /// The imbalance force on the disk (x, y) [N].
    pub imbalance: (T, T),
}

impl<T: Real> Drive<T> {
    /// The drive at shaft angle `phi` [rad] from the ramp's start, with the rotor at
    /// (cos φ, sin φ): ω² = ω0² + 2αφ, k = ω/ωr (docs/model.md §10).
    #[inline(always)]
    pub fn at(r: &RampCoeffs<T>, phi: T, cos: T, sin: T) -> Self {
        let w2 = (r.w0_sq + r.two_alpha * phi).max(T::zero());
        let w = w2.sqrt();
        let k = w * r.inv_rate;
        Drive {
            k,
            inv_k2: T::from_f64(1.0) / (k * k),
            drag: r.alpha / w2,
            imbalance: (
                r.me * (w2 * cos + r.alpha * sin),
                r.me * (w2 * sin - r.alpha * cos),
            ),
        }
    }
}

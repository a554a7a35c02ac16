//! Stable responses (reference λ < 0, periodic or quasi-periodic) compared point by point:
//! the sweep against the f64 twin at rounding level, the twin against the RKF45 reference
//! at RK4's truncation level, the sweep against the reference at their sum (docs/model.md
//! §8.2, §8.3), every tolerance scaled by how the run accumulates errors.

use super::ledger::Ledger;
use super::observables::{Observables, pointwise};

/// The three runs' observables and the scales of the comparison.
pub(super) struct Pointwise<'a> {
    pub stored: &'a Observables,
    pub twin: &'a Observables,
    pub reference: &'a Observables,
    /// The response scale [µm] and the velocity of a 1X motion of it [mm/s].
    pub scale: f64,
    pub velocity_scale: f64,
    /// The scaled rounding and truncation tolerances (relative to the scale).
    pub rounding: f64,
    pub truncation: f64,
    pub steps_per_rev: u32,
    /// The rub stiffness [N/µm] (the force of a distance tolerance).
    pub kr: f64,
}

impl Pointwise<'_> {
    /// Every observable, pair by pair, into `ledger`.
    pub fn compare(&self, ledger: &mut Ledger) {
        let n = self.steps_per_rev as f64;
        let scale = self.scale;
        for (a, b, against, tol) in [
            (self.stored, self.twin, "twin", self.rounding),
            (self.twin, self.reference, "reference", self.truncation),
            (
                self.stored,
                self.reference,
                "reference",
                self.rounding + self.truncation,
            ),
        ] {
            let label = |what: &str| {
                if std::ptr::eq(a, self.stored) {
                    what.to_string()
                } else {
                    format!("{what} (twin)")
                }
            };
            let pos = |d: f64| d / scale;
            ledger.push(
                &label("p2p_x_um"),
                against,
                pos((a.p2p_x - b.p2p_x).abs()),
                tol,
            );
            ledger.push(
                &label("p2p_y_um"),
                against,
                pos((a.p2p_y - b.p2p_y).abs()),
                tol,
            );
            ledger.push(
                &label("r_max_um"),
                against,
                pos((a.r_max - b.r_max).abs()),
                tol,
            );
            // A distance error ε moves the contact boundary by ≈ ε/p2p of a revolution at
            // each crossing (two per revolution), plus one step of quantisation each.
            ledger.push(
                &label("rub_fraction"),
                against,
                (a.rub_fraction - b.rub_fraction).abs(),
                2.0 * tol + 2.0 / n,
            );
            // The force of the distance tolerance: kr [N/µm] · tol · scale.
            ledger.push(
                &label("max_rub_force_n"),
                against,
                (a.force_max - b.force_max).abs() / (self.kr * scale).max(1e-12),
                tol,
            );
            ledger.push(
                &label("poincare.npy x, y"),
                against,
                pointwise(&a.points, &b.points, 0, scale),
                tol,
            );
            ledger.push(
                &label("poincare.npy vx, vy"),
                against,
                pointwise(&a.points, &b.points, 2, self.velocity_scale),
                tol,
            );
        }
    }
}

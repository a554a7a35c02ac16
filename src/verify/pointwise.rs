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

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(p2p_x: f64) -> Observables {
        Observables {
            p2p_x,
            p2p_y: 8.0,
            r_max: 6.0,
            rub_fraction: 0.25,
            force_max: 40.0,
            points: vec![[1.0, 2.0, 3.0, 4.0]; 5],
        }
    }

    /// The comparisons that failed, by name and against.
    fn failed(stored: &Observables, twin: &Observables, reference: &Observables) -> Vec<String> {
        let mut l = Ledger(Vec::new());
        // Scale 10 µm, velocity scale 20 mm/s, rounding 1e-4, truncation 1e-3, N = 100,
        // kr 5 N/µm.
        Pointwise {
            stored,
            twin,
            reference,
            scale: 10.0,
            velocity_scale: 20.0,
            rounding: 1e-4,
            truncation: 1e-3,
            steps_per_rev: 100,
            kr: 5.0,
        }
        .compare(&mut l);
        assert_eq!(l.0.len(), 21, "seven observables, three pairs");
        l.0.iter()
            .filter(|c| !c.ok)
            .map(|c| format!("{} {}", c.what, c.against))
            .collect()
    }

    #[test]
    fn each_pair_is_held_to_its_own_tolerance() {
        let r = obs(10.0);
        assert!(failed(&r.clone_obs(), &r.clone_obs(), &r).is_empty());
        // The sweep off the twin by 0.9 and 1.1 × rounding·scale (1e-3 µm); the reference
        // is the twin's, so the sweep-against-reference bound (1.1e-2 µm) holds.
        assert!(failed(&obs(10.0009), &obs(10.0), &obs(10.0)).is_empty());
        assert_eq!(
            failed(&obs(10.0011), &obs(10.0), &obs(10.0)),
            ["p2p_x_um twin"]
        );
        // The twin off the reference: truncation (1e-2 µm), and the sweep with it: the sum.
        assert!(failed(&obs(10.009), &obs(10.009), &obs(10.0)).is_empty());
        assert_eq!(
            failed(&obs(10.0105), &obs(10.0105), &obs(10.0)),
            ["p2p_x_um (twin) reference"]
        );
        assert_eq!(
            failed(&obs(10.0115), &obs(10.0115), &obs(10.0)),
            ["p2p_x_um (twin) reference", "p2p_x_um reference"]
        );
    }

    #[test]
    fn every_observable_is_compared() {
        type Edit = fn(&mut Observables);
        // Each edit just beyond the sweep-against-twin bound (rounding 1e-4 of its scale).
        let edits: [(&str, Edit); 7] = [
            ("p2p_x_um twin", |o| o.p2p_x += 2e-3),
            ("p2p_y_um twin", |o| o.p2p_y -= 2e-3),
            ("r_max_um twin", |o| o.r_max += 2e-3),
            // 2·1e-4 + 2/N = 0.0202.
            ("rub_fraction twin", |o| o.rub_fraction += 0.0203),
            // kr·scale·rounding = 5e-3 N.
            ("max_rub_force_n twin", |o| o.force_max += 6e-3),
            ("poincare.npy x, y twin", |o| o.points[3][1] += 2e-3),
            // velocity scale 20 mm/s: 2e-3 mm/s is the bound.
            ("poincare.npy vx, vy twin", |o| o.points[0][2] -= 3e-3),
        ];
        for (name, edit) in edits {
            let mut s = obs(10.0);
            edit(&mut s);
            let f = failed(&s, &obs(10.0), &obs(10.0));
            assert!(f.contains(&name.to_string()), "{name}: {f:?}");
            assert_eq!(f.len(), 1, "{name}: only against the twin: {f:?}");
        }
        // Just inside the rub-fraction and force bounds.
        let mut s = obs(10.0);
        s.rub_fraction += 0.0201;
        s.force_max += 4e-3;
        s.points[0][2] -= 1.9e-3;
        assert!(failed(&s, &obs(10.0), &obs(10.0)).is_empty());
    }

    impl Observables {
        fn clone_obs(&self) -> Observables {
            Observables {
                points: self.points.clone(),
                ..*self
            }
        }
    }
}

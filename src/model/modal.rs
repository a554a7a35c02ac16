//! Linearised modes at the static equilibrium and the RK4 step limit (docs/model.md §5, §8.1).

use super::equilibrium::{Equilibrium, state_jacobian};
use super::params::Params;
use super::rhs::{BODY_NAMES, Coeffs, NQ, NY, Scaling, body_masses, rub_centre_for};
use anyhow::{Context, Result, bail};
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::Serialize;

/// RK4's stability boundary on the imaginary axis (docs/model.md §8.1).
pub const RK4_STABILITY_RADIUS: f64 = 2.83;

/// Disk share at or above which a mode counts as one "with disk participation".
pub const DISK_MODE_THRESHOLD: f64 = 0.05;

/// The direction a mode moves in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    X,
    Y,
}

/// One mode: an eigenvalue λ of the state Jacobian with Im λ ≥ 0.
#[derive(Clone, Debug, Serialize)]
pub struct Mode {
    pub re: f64,
    pub im: f64,
    /// Natural frequency |λ| [rad/s].
    pub omega_n: f64,
    /// Damping ratio −Re λ / |λ|.
    pub zeta: f64,
    /// Horizontal or vertical (x and y decouple at cage phase 0 under gravity).
    pub direction: Direction,
    /// |disk amplitude| / largest coordinate amplitude in the mode's direction.
    pub disk_share: f64,
    /// The body with the largest amplitude.
    pub dominant_body: &'static str,
}

/// The modal table of one parameter set.
#[derive(Clone, Debug, Serialize)]
pub struct Modal {
    /// Every mode, by increasing natural frequency.
    pub modes: Vec<Mode>,
    /// The largest |λ| of the Jacobian [rad/s].
    pub lambda_max: f64,
    /// RK4 stability step 2.83/|λ|max [s].
    pub rk4_max_step: f64,
}

impl Modal {
    /// The modes with disk participation ≥ [`DISK_MODE_THRESHOLD`].
    pub fn disk_modes(&self) -> impl Iterator<Item = &Mode> {
        self.modes
            .iter()
            .filter(|m| m.disk_share >= DISK_MODE_THRESHOLD)
    }
}

/// The 32 × 32 state Jacobian of the SI equations at `y` (exact, from forward-mode duals).
pub fn state_matrix(p: &Params, eq: &Equilibrium, speed: f64, y: &[f64; NY]) -> DMatrix<f64> {
    let scaling = Scaling::si(rub_centre_for(p, eq.rub_centre));
    let coeffs = Coeffs::new(p, speed, &scaling);
    let phase = super::phase::phase_at_tau(p, 0.0);
    let (_, jac) = state_jacobian(&coeffs, &phase, y);
    let masses = body_masses(p);
    let mut a = DMatrix::zeros(NY, NY);
    for i in 0..NQ {
        a[(i, NQ + i)] = 1.0;
        for j in 0..NY {
            a[(NQ + i, j)] = jac[(i, j)] / masses[i / 2];
        }
    }
    a
}

/// The step limit of fixed-step RK4 for one parameter set (docs/model.md §8.1): the rule every
/// fixed-step run is checked against before it runs (sweeps, `simulate --method rk4`,
/// `modal`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StepLimit {
    /// The largest |λ| [rad/s] (see [`rk4_step_limit`]).
    pub lambda_max: f64,
    /// RK4's stable step 2.83/|λ|max [s].
    pub max_step: f64,
}

impl StepLimit {
    /// The smallest steps per revolution that keep RK4 stable at `speed` [rad/s] (a u64:
    /// at very low speeds it exceeds every representable count).
    pub fn min_steps_per_rev(&self, speed: f64) -> u64 {
        (std::f64::consts::TAU / (speed * self.max_step))
            .ceil()
            .min(u64::MAX as f64) as u64
    }

    /// RK4's step limit for the state matrix `a`: its largest |λ| and 2.83/|λ|max (no limit
    /// when every eigenvalue is zero).
    pub fn of_state_matrix(a: &DMatrix<f64>) -> Result<StepLimit> {
        let lambda_max = eigenvalues(a)?.iter().fold(0.0f64, |m, l| m.max(l.norm()));
        Ok(StepLimit {
            lambda_max,
            // |λ|max ≥ +0, so 2.83/+0 is the +∞ of no limit.
            max_step: RK4_STABILITY_RADIUS / lambda_max,
        })
    }

    /// The slowest speed [rad/s] at which `steps_per_rev` steps per revolution are stable.
    pub fn min_speed(&self, steps_per_rev: u32) -> f64 {
        std::f64::consts::TAU / (steps_per_rev as f64 * self.max_step)
    }
}

/// The QR iterations the eigen-analysis may take before it is called non-convergent (a
/// well-posed 64 × 64 state matrix takes a few hundred; nalgebra's default is unbounded, and
/// a matrix of parameters at the edge of f64, e.g. f = 1e308, never converged).
const MAX_SCHUR_ITERATIONS: usize = 100_000;

/// The eigenvalues of a state matrix, refused when it is not finite or its QR iteration does
/// not converge, naming what to check.
fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex64>> {
    if a.iter().any(|v| !v.is_finite()) {
        bail!(
            "the parameters give a non-finite stiffness, damping or mass ratio: a value is beyond any physical range"
        );
    }
    let schur = nalgebra::linalg::Schur::try_new(a.clone(), f64::EPSILON, MAX_SCHUR_ITERATIONS)
        .context(
            "the modal analysis did not converge: the parameters are beyond any physical range",
        )?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

/// The RK4 stability limit of `p` about its static equilibrium `eq` (docs/model.md §8.1):
/// 2.83/|λ|max of the state Jacobian with the Hertz tangent stiffness of the loaded balls
/// and, when the rub is on (kr > 0), the rub engaged. The rub's tangent stiffness is kr
/// along the contact normal and kr(1 − δ/r) < kr across it, with the friction coupling
/// s·f·kr, so it is taken at its stiffest, deep contact: P = −kr·[[1, −sf], [sf, 1]]·d on the
/// disk and −P on the stator (docs/model.md §2.2). The largest step is then safe whether or not
/// an orbit touches.
pub fn rk4_step_limit(p: &Params, eq: &Equilibrium) -> Result<StepLimit> {
    let mut y = [0.0; NY];
    y[..NQ].copy_from_slice(&eq.q);
    let mut a = state_matrix(p, eq, 0.0, &y);
    if p.kr > 0.0 {
        let sf = p.friction_sign as f64 * p.f;
        let coupling = [[1.0, -sf], [sf, 1.0]];
        let (disk, stator) = (super::rhs::dof::XRP, super::rhs::dof::XC);
        // ∂P/∂q_disk = −kr·A, ∂P/∂q_stator = +kr·A; the stator feels −P.
        for (row, row_sign, mass) in [(disk, 1.0, p.mrp), (stator, -1.0, p.mc)] {
            for (col, col_sign) in [(disk, -1.0), (stator, 1.0)] {
                for i in 0..2 {
                    for j in 0..2 {
                        a[(NQ + row + i, col + j)] +=
                            row_sign * col_sign * p.kr * coupling[i][j] / mass;
                    }
                }
            }
        }
    }
    StepLimit::of_state_matrix(&a)
}

/// Modes of the Jacobian at the static equilibrium, with the Hertz tangent stiffness of the
/// loaded balls and (if in contact) the rub stiffness (docs/model.md §5, §8.1).
pub fn modal_analysis(p: &Params, eq: &Equilibrium) -> Result<Modal> {
    let mut y = [0.0; NY];
    y[..NQ].copy_from_slice(&eq.q);
    let a = state_matrix(p, eq, 0.0, &y);
    let eigenvalues = eigenvalues(&a)?;
    let lambda_max = eigenvalues.iter().fold(0.0f64, |m, l| m.max(l.norm()));
    let mut modes: Vec<Mode> = eigenvalues
        .iter()
        .filter(|l| l.im >= 0.0)
        .map(|&l| describe_mode(&a, l))
        .collect();
    modes.sort_by(|a, b| a.omega_n.total_cmp(&b.omega_n));
    Ok(Modal {
        modes,
        lambda_max,
        rk4_max_step: if lambda_max > 0.0 {
            RK4_STABILITY_RADIUS / lambda_max
        } else {
            f64::INFINITY
        },
    })
}

/// The eigenvector of λ by inverse iteration, and what it says about the mode.
fn describe_mode(a: &DMatrix<f64>, lambda: Complex64) -> Mode {
    let n = a.nrows();
    let shift = lambda * (1.0 + 1e-9) + Complex64::new(1e-9, 1e-9);
    let shifted = DMatrix::from_fn(n, n, |i, j| {
        Complex64::new(a[(i, j)], 0.0)
            - if i == j {
                shift
            } else {
                Complex64::new(0.0, 0.0)
            }
    });
    let lu = shifted.lu();
    let mut v = nalgebra::DVector::from_element(n, Complex64::new(1.0, 0.3));
    for _ in 0..3 {
        if let Some(next) = lu.solve(&v) {
            let scale = next.iter().fold(0.0f64, |m, z| m.max(z.norm()));
            v = next / Complex64::new(scale.max(f64::MIN_POSITIVE), 0.0);
        }
    }
    let amp: Vec<f64> = (0..NQ).map(|i| v[i].norm()).collect();
    let energy = |parity: usize| -> f64 { (parity..NQ).step_by(2).map(|i| amp[i] * amp[i]).sum() };
    let (direction, parity) = if energy(0) >= energy(1) {
        (Direction::X, 0)
    } else {
        (Direction::Y, 1)
    };
    let largest = (parity..NQ)
        .step_by(2)
        .max_by(|&i, &j| amp[i].total_cmp(&amp[j]))
        .expect("16 coordinates");
    let omega_n = lambda.norm();
    Mode {
        re: lambda.re,
        im: lambda.im,
        omega_n,
        zeta: if omega_n > 0.0 {
            -lambda.re / omega_n
        } else {
            0.0
        },
        direction,
        disk_share: if amp[largest] > 0.0 {
            amp[parity] / amp[largest]
        } else {
            0.0
        },
        dominant_body: BODY_NAMES[largest / 2],
    }
}

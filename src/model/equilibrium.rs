//! Static equilibrium under gravity and the rub reference centre (docs/model.md §4).

use super::params::Params;
use super::real::{DUAL_DIM, Dual};
use super::rhs::{Coeffs, NQ, NY, Phase, Scaling, dof, forces};
use nalgebra::{DMatrix, DVector};

/// The static equilibrium: gravity, springs and the Hertz contacts in balance, no imbalance,
/// no rub.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    /// Absolute coordinates [m] at the cage phase `cage_phase0` (the origin of deviations).
    pub q: [f64; NQ],
    /// Static disk − stator offset [m], averaged over one ball pass (8 cage phases).
    pub rub_centre: [f64; 2],
    /// Newton iterations of the phase-`cage_phase0` solve.
    pub iterations: usize,
}

/// How many cage phases over one ball pitch the rub reference centre averages (docs/model.md §4).
pub const RUB_CENTRE_PHASES: usize = 8;

#[derive(Debug, thiserror::Error)]
#[error(
    "static equilibrium did not converge at cage angle {cage_angle:.4} rad (residual {residual:.3e} N after {iterations} Newton iterations)"
)]
pub struct EquilibriumError {
    pub cage_angle: f64,
    pub residual: f64,
    pub iterations: usize,
}

/// Static equilibrium of `p` (docs/model.md §4). With gravity off the system rests at the origin:
/// every ball has δ = −r0 < 0, so every force vanishes there.
pub fn static_equilibrium(p: &Params) -> Result<Equilibrium, EquilibriumError> {
    if !p.gravity {
        return Ok(Equilibrium {
            q: [0.0; NQ],
            rub_centre: [0.0, 0.0],
            iterations: 0,
        });
    }
    let statics = Params {
        e: 0.0,
        kr: 0.0,
        ..p.clone()
    };
    let coeffs = Coeffs::new(&statics, 0.0, &Scaling::si([0.0, 0.0]));
    let pitch = std::f64::consts::TAU / p.nb as f64;
    // No starting point (a singular or non-finite structure): no equilibrium, said as such.
    let mut guess = linear_guess(&coeffs, p).ok_or(EquilibriumError {
        cage_angle: p.cage_phase0,
        residual: f64::INFINITY,
        iterations: 0,
    })?;
    let mut first = None;
    let mut centre = [0.0; 2];
    for k in 0..RUB_CENTRE_PHASES {
        let cage = p.cage_phase0 + pitch * k as f64 / RUB_CENTRE_PHASES as f64;
        let (q, iterations) = newton(&coeffs, cage, guess)?;
        centre[0] += (q[dof::XRP] - q[dof::XC]) / RUB_CENTRE_PHASES as f64;
        centre[1] += (q[dof::YRP] - q[dof::YC]) / RUB_CENTRE_PHASES as f64;
        first.get_or_insert((q, iterations));
        guess = q;
    }
    let (q, iterations) = first.expect("at least one phase");
    Ok(Equilibrium {
        q,
        rub_centre: centre,
        iterations,
    })
}

/// Forces and their exact Jacobian ∂F/∂q (forward-mode duals) at zero velocity.
pub fn forces_and_stiffness(
    coeffs: &Coeffs<f64>,
    phase: &Phase<f64>,
    q: &[f64; NQ],
) -> ([f64; NQ], DMatrix<f64>) {
    let (f, jac) = state_jacobian(coeffs, phase, &pad_state(q));
    let mut k = DMatrix::zeros(NQ, NQ);
    for i in 0..NQ {
        for j in 0..NQ {
            k[(i, j)] = jac[(i, j)];
        }
    }
    (f, k)
}

fn pad_state(q: &[f64; NQ]) -> [f64; NY] {
    let mut y = [0.0; NY];
    y[..NQ].copy_from_slice(q);
    y
}

/// Forces at state `y` and their Jacobian ∂F/∂y (16 × 32).
pub fn state_jacobian(
    coeffs: &Coeffs<f64>,
    phase: &Phase<f64>,
    y: &[f64; NY],
) -> ([f64; NQ], DMatrix<f64>) {
    let c: Coeffs<Dual> = coeffs.cast();
    let ph = phase.cast(Dual::constant);
    let yd: [Dual; NY] = std::array::from_fn(|i| Dual::variable(y[i], i));
    let f = forces(&c, &ph, &yd);
    let mut jac = DMatrix::zeros(NQ, DUAL_DIM);
    for i in 0..NQ {
        for j in 0..DUAL_DIM {
            jac[(i, j)] = f[i].grad[j];
        }
    }
    (f.map(|d| d.value), jac)
}

/// A starting point for Newton: the bearings replaced by linear springs of the secant
/// stiffness of a typical load, with their clearance closed at the bottom.
fn linear_guess(coeffs: &Coeffs<f64>, p: &Params) -> Option<[f64; NQ]> {
    const BEARING_SECANT: f64 = 4e7; // ≈ 200 N over ≈ 5 µm Hertz deformation
    let linear = Coeffs {
        hertz: 0.0,
        ..*coeffs
    };
    let phase = Phase::from_angles(0.0, 0.0);
    let (f0, k) = forces_and_stiffness(&linear, &phase, &[0.0; NQ]);
    let mut stiffness = -k;
    let mut load = DVector::from_iterator(NQ, f0.iter().map(|f| -f));
    for (inner, outer) in [(dof::XRR, dof::XWR), (dof::XRL, dof::XWL)] {
        for axis in 0..2 {
            let (i, o) = (inner + axis, outer + axis);
            stiffness[(i, i)] += BEARING_SECANT;
            stiffness[(o, o)] += BEARING_SECANT;
            stiffness[(i, o)] -= BEARING_SECANT;
            stiffness[(o, i)] -= BEARING_SECANT;
        }
        // The spring is slack until the inner race has dropped by r0.
        load[inner + 1] += BEARING_SECANT * p.r0;
        load[outer + 1] -= BEARING_SECANT * p.r0;
    }
    // Parameters at the edge of f64 (a stiffness of 1e300) leave it singular or non-finite.
    let q = (stiffness.iter().chain(load.iter()).all(|v| v.is_finite()))
        .then(|| stiffness.lu().solve(&-load))
        .flatten()
        .filter(|q| q.iter().all(|v| v.is_finite()))?;
    Some(std::array::from_fn(|i| q[i]))
}

/// Damped Newton on F(q) = 0 at one cage angle.
fn newton(
    coeffs: &Coeffs<f64>,
    cage_angle: f64,
    q: [f64; NQ],
) -> Result<([f64; NQ], usize), EquilibriumError> {
    let phase = Phase::from_angles(0.0, cage_angle);
    // Converged when the force residual is at rounding level of the weights.
    let scale = coeffs.bias.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let eval = |q: &[f64]| {
        let q: [f64; NQ] = q.try_into().expect("NQ coordinates");
        let (f, k) = forces_and_stiffness(coeffs, &phase, &q);
        (f.to_vec(), k)
    };
    match damped_newton(q.to_vec(), 1e-11 * scale, eval) {
        Ok((q, iterations)) => Ok((q.try_into().expect("NQ coordinates"), iterations)),
        Err(residual) => Err(EquilibriumError {
            cage_angle,
            residual,
            iterations: NEWTON_MAX_ITER,
        }),
    }
}

/// The most Newton iterations of [`damped_newton`].
pub const NEWTON_MAX_ITER: usize = 100;

/// Damped Newton on F(q) = 0 from `q`, `eval` giving F and ∂F/∂q: the full step, halved
/// (at most 40 times) until the largest |F| falls; stopped when no step lowers it, when
/// ∂F/∂q is singular, or after [`NEWTON_MAX_ITER`] iterations. Converged when the largest
/// |F| ≤ `tolerance`: the root and its iterations; else the residual it stopped at.
pub fn damped_newton(
    mut q: Vec<f64>,
    tolerance: f64,
    eval: impl Fn(&[f64]) -> (Vec<f64>, DMatrix<f64>),
) -> Result<(Vec<f64>, usize), f64> {
    let norm = |f: &[f64]| f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (mut f, mut k) = eval(&q);
    for iteration in 0..NEWTON_MAX_ITER {
        if norm(&f) <= tolerance {
            return Ok((q, iteration));
        }
        let rhs = DVector::from_iterator(q.len(), f.iter().map(|x| -x));
        let Some(step) = k.clone().lu().solve(&rhs) else {
            break;
        };
        // Backtrack until the residual decreases.
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let trial: Vec<f64> = q
                .iter()
                .zip(step.iter())
                .map(|(a, s)| a + alpha * s)
                .collect();
            let (ft, kt) = eval(&trial);
            if norm(&ft) < norm(&f) {
                (q, f, k) = (trial, ft, kt);
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    if norm(&f) <= tolerance {
        return Ok((q, NEWTON_MAX_ITER));
    }
    Err(norm(&f))
}

/// The static equilibrium in the units of docs/model.md §4 (µm), for reports.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StaticSummary {
    pub disk_x_um: f64,
    pub disk_y_um: f64,
    pub stator_y_um: f64,
    pub disk_minus_stator_y_um: f64,
    /// Inner − outer race, right and left bearing, vertical.
    pub race_offset_right_y_um: f64,
    pub race_offset_left_y_um: f64,
    /// Rub reference centre (disk − stator, averaged over one ball pass).
    pub rub_centre_x_um: f64,
    pub rub_centre_y_um: f64,
}

impl Equilibrium {
    pub fn summary(&self) -> StaticSummary {
        let q = &self.q;
        let um = 1e6;
        StaticSummary {
            disk_x_um: q[dof::XRP] * um,
            disk_y_um: q[dof::YRP] * um,
            stator_y_um: q[dof::YC] * um,
            disk_minus_stator_y_um: (q[dof::YRP] - q[dof::YC]) * um,
            race_offset_right_y_um: (q[dof::YRR] - q[dof::YWR]) * um,
            race_offset_left_y_um: (q[dof::YRL] - q[dof::YWL]) * um,
            rub_centre_x_um: self.rub_centre[0] * um,
            rub_centre_y_um: self.rub_centre[1] * um,
        }
    }
}

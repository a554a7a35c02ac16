//! Benettin's method for the largest Lyapunov exponent (model.md §6.2).

use crate::model::Real;
use crate::vocab::Precision;

/// The twin's perturbation of the disk x [µm] in each precision: 1e-8 m in f32 (≥ 1e3 ulps
/// at the amplitudes met), 1e-9 m in f64 (model.md §6.2, §8.3).
pub fn d0_um(precision: Precision) -> f64 {
    match precision {
        Precision::F32 => 1e-2,
        Precision::F64 => 1e-3,
    }
}

/// Renormalises the twin `z` of the reference `y` back to distance `d0` and returns the
/// growth d/d0 over the last interval (Euclidean distance over all states):
/// z ← y + (d0/d)(z − y). The mean of ln(d/d0) over the intervals is the largest Lyapunov
/// exponent per interval. The kernel's `distance_between` and renormalisation mirror this.
pub fn renormalise<T: Real, const N: usize>(y: &[T; N], z: &mut [T; N], d0: T) -> T {
    let mut s = T::zero();
    for (a, b) in y.iter().zip(z.iter()) {
        let d = *b - *a;
        s += d * d;
    }
    let d = s.sqrt();
    let scale = d0 / d;
    for (zi, yi) in z.iter_mut().zip(y) {
        *zi = *yi + scale * (*zi - *yi);
    }
    d / d0
}

/// The exponent per interval from the recorded growths (NaN when empty or not finite).
pub fn exponent(growth: &[f64]) -> f64 {
    if growth.is_empty() {
        return f64::NAN;
    }
    growth.iter().map(|g| g.ln()).sum::<f64>() / growth.len() as f64
}

//! Benettin's method for the largest Lyapunov exponent (docs/model.md §6.2).

use crate::model::Real;
use crate::vocab::Precision;

/// The twin's perturbation of the disk x [µm] in each precision: 1e-8 m in f32 (≥ 1e3 ulps
/// at the amplitudes met), 1e-9 m in f64 (docs/model.md §6.2, §8.3).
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
pub fn renormalise<T: Real>(y: &[T], z: &mut [T], d0: T) -> T {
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

/// The largest growth of a perturbation over any stretch of consecutive intervals,
/// exp(max over s ≤ k of Σ_{s..k} ln gᵢ), at least 1: how much the run amplified errors
/// made anywhere along it (1 when every interval shrinks them).
pub fn largest_amplification(growth: &[f64]) -> f64 {
    let (mut best, mut run) = (0.0f64, 0.0f64);
    for g in growth {
        if g.is_nan() {
            return f64::INFINITY;
        }
        run = (run + g.ln()).max(0.0);
        best = best.max(run);
    }
    best.exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_perturbation_is_ten_nm_in_f32_and_one_nm_in_f64() {
        assert_eq!(d0_um(Precision::F32), 1e-2);
        assert_eq!(d0_um(Precision::F64), 1e-3);
    }

    #[test]
    fn renormalising_returns_the_growth_and_keeps_the_direction() {
        // z − y = (3, 4, 0) · 1e-3: d = 5e-3, d0 = 1e-3, growth 5, direction kept.
        let y = [1.0, -2.0, 0.5];
        let mut z = [1.003, -1.996, 0.5];
        let g = renormalise(&y, &mut z, 1e-3);
        assert!((g - 5.0).abs() < 1e-9, "{g}");
        let d: Vec<f64> = z.iter().zip(&y).map(|(a, b)| a - b).collect();
        assert!((d[0] - 0.6e-3).abs() < 1e-12, "{d:?}");
        assert!((d[1] - 0.8e-3).abs() < 1e-12, "{d:?}");
        assert!(d[2].abs() < 1e-15);
        // A shrinking twin is pushed back out: growth below 1.
        let mut z = [1.0 + 1e-4, -2.0, 0.5];
        assert!((renormalise(&y, &mut z, 1e-3) - 0.1).abs() < 1e-9);
        assert!((z[0] - y[0] - 1e-3).abs() < 1e-12);
    }

    #[test]
    fn the_exponent_is_the_mean_log_growth() {
        assert!((exponent(&[2.0, 8.0]) - (16f64.ln() / 2.0)).abs() < 1e-12);
        assert!((exponent(&[0.5, 0.5, 0.5]) - 0.5f64.ln()).abs() < 1e-12);
        assert!(exponent(&[]).is_nan());
    }
    #[test]
    fn the_largest_amplification_is_the_best_stretch() {
        use super::largest_amplification as a;
        assert_eq!(a(&[0.5, 0.9, 0.1]), 1.0);
        assert!((a(&[0.5, 2.0, 3.0, 0.1, 4.0]) - 6.0).abs() < 1e-12);
        assert!((a(&[2.0, 0.25, 8.0, 0.5]) - 8.0).abs() < 1e-12);
        assert_eq!(a(&[1.5, f64::NAN]), f64::INFINITY);
        assert_eq!(a(&[]), 1.0);
    }
}

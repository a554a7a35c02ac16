//! Poincaré clusters and the classification of a response (docs/model.md §6.2).

use serde::Serialize;

/// λ above this (per revolution) is chaos; the finite-window noise of λ is ±0.01/rev over
/// 150 revolutions (docs/model.md §6.2).
pub const LAMBDA_CHAOS: f64 = 0.02;
/// Poincaré cluster tolerance, as a fraction of the x peak-to-peak (docs/model.md §6.2).
pub const CLUSTER_TOLERANCE: f64 = 0.01;
/// Cluster counting stops here.
pub const CLUSTER_CAP: usize = 64;
/// The longest period reported as `P<n>`.
pub const MAX_PERIOD: usize = 32;

/// Distinct clusters among once-per-revolution points (x, y), greedily: a point joins the
/// first cluster whose seed is within `tol` in both coordinates, else seeds a new one.
/// Counting stops at `cap`.
pub fn poincare_clusters(points: &[[f64; 2]], tol: f64, cap: usize) -> usize {
    let mut seeds: Vec<[f64; 2]> = Vec::new();
    for p in points {
        let near = seeds
            .iter()
            .any(|s| (s[0] - p[0]).abs() <= tol && (s[1] - p[1]).abs() <= tol);
        if !near {
            seeds.push(*p);
            if seeds.len() >= cap {
                break;
            }
        }
    }
    seeds.len()
}

/// Whether the sequence repeats with period `n` within `tol`: p[k + n] ≈ p[k] for all k.
pub fn repeats_with_period(points: &[[f64; 2]], n: usize, tol: f64) -> bool {
    n > 0
        && points.len() > n
        && (0..points.len() - n).all(|k| {
            (points[k][0] - points[k + n][0]).abs() <= tol
                && (points[k][1] - points[k + n][1]).abs() <= tol
        })
}

/// The class of a response.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Class {
    /// Periodic with n Poincaré clusters visited in turn.
    Periodic(usize),
    /// Bounded, not chaotic (λ ≤ 0.02/rev), no short period: a torus (the ball passage
    /// alone makes one, BN being irrational); or λ in the marginal band |λ| ≤ 0.02/rev.
    QuasiPeriodic,
    /// λ > 0.02 per revolution.
    Chaotic,
    /// No short period and no Lyapunov exponent computed: quasi-periodic or chaotic.
    NonPeriodic,
    /// The instance diverged or went non-finite.
    Diverged,
}

impl Class {
    pub fn name(&self) -> String {
        match self {
            Class::Periodic(n) => format!("P{n}"),
            Class::QuasiPeriodic => "quasi-periodic".into(),
            Class::Chaotic => "chaotic".into(),
            Class::NonPeriodic => "non-periodic".into(),
            Class::Diverged => "diverged".into(),
        }
    }

    /// The class a name gives (its `name()`), or None for any other text.
    pub fn parse(name: &str) -> Option<Class> {
        Some(match name {
            "quasi-periodic" => Class::QuasiPeriodic,
            "chaotic" => Class::Chaotic,
            "non-periodic" => Class::NonPeriodic,
            "diverged" => Class::Diverged,
            // Only the periods the classifier reports: P1 … P[`MAX_PERIOD`].
            p => Class::Periodic(
                p.strip_prefix('P')?
                    .parse()
                    .ok()
                    .filter(|n| (1..=MAX_PERIOD).contains(n))?,
            ),
        })
    }
}

/// The cluster tolerance of a response with disk x peak-to-peak `p2p_x` (µm).
fn cluster_tolerance(p2p_x: f64) -> f64 {
    CLUSTER_TOLERANCE * p2p_x.max(1e-9)
}

/// Poincaré clusters of `points` at the classifier's tolerance and cap.
pub fn cluster_count(points: &[[f64; 2]], p2p_x: f64) -> usize {
    poincare_clusters(points, cluster_tolerance(p2p_x), CLUSTER_CAP)
}

/// The disk (x, y) of Poincaré points (x, y, ẋ, ẏ).
pub fn positions(poincare: &[[f64; 4]]) -> Vec<[f64; 2]> {
    poincare.iter().map(|q| [q[0], q[1]]).collect()
}

/// Classifies a response from its Poincaré points (x, y in µm), its x peak-to-peak and its
/// largest Lyapunov exponent per revolution, if computed and finite (docs/model.md §6.2): λ decides
/// chaos, because a cluster count cannot separate chaos from the ball-passage torus.
/// λ > 0.02 is chaotic; |λ| ≤ 0.02 is the marginal band, quasi-periodic whatever the section
/// looks like; a periodic P<n> needs λ < −0.02 (when λ was computed) and n clusters visited
/// in turn with period n.
pub fn classify(
    failed: bool,
    points: &[[f64; 2]],
    p2p_x: f64,
    lambda: Option<f64>,
) -> (usize, Class) {
    if failed || points.is_empty() {
        return (0, Class::Diverged);
    }
    let tol = cluster_tolerance(p2p_x);
    let clusters = poincare_clusters(points, tol, CLUSTER_CAP);
    let class = match lambda {
        Some(l) if l > LAMBDA_CHAOS => Class::Chaotic,
        Some(l) if l >= -LAMBDA_CHAOS => Class::QuasiPeriodic,
        _ if clusters <= MAX_PERIOD && repeats_with_period(points, clusters, tol) => {
            Class::Periodic(clusters)
        }
        Some(_) => Class::QuasiPeriodic,
        None => Class::NonPeriodic,
    };
    (clusters, class)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A period-`n` sequence: n points on a circle of radius 10, visited in turn.
    fn cycle(n: usize, revs: usize) -> Vec<[f64; 2]> {
        (0..revs)
            .map(|k| {
                let a = std::f64::consts::TAU * (k % n) as f64 / n as f64;
                [10.0 * a.cos(), 10.0 * a.sin()]
            })
            .collect()
    }

    #[test]
    fn clusters_join_within_the_tolerance_in_both_coordinates() {
        let p = [
            [0.0, 0.0],
            [0.1, -0.1],
            [0.3, 0.0],
            [0.0, 0.3],
            [0.29, 0.29],
        ];
        // 0.2: the second joins the first; the third and fourth seed their own; the last
        // is within 0.2 of neither the first (0.29 away) nor the others in both.
        assert_eq!(poincare_clusters(&p, 0.2, 64), 4);
        assert_eq!(poincare_clusters(&p, 0.1, 64), 4);
        assert_eq!(poincare_clusters(&p, 0.3, 64), 1);
        assert_eq!(poincare_clusters(&p, 0.09, 64), 5);
        // The cap stops the count.
        assert_eq!(poincare_clusters(&p, 0.09, 3), 3);
        assert_eq!(poincare_clusters(&[], 0.1, 64), 0);
    }

    #[test]
    fn a_period_repeats_at_its_length_only() {
        let p = cycle(3, 30);
        assert!(repeats_with_period(&p, 3, 1e-9));
        assert!(repeats_with_period(&p, 6, 1e-9));
        assert!(!repeats_with_period(&p, 2, 1e-9));
        assert!(!repeats_with_period(&p, 1, 1e-9));
        assert!(!repeats_with_period(&p, 0, 1e-9));
        // Not enough points to see one period repeat.
        assert!(!repeats_with_period(&p[..3], 3, 1e-9));
        assert!(repeats_with_period(&p[..4], 3, 1e-9));
        // One coordinate off by more than the tolerance breaks it, in x and in y.
        let mut q = p.clone();
        q[20][0] += 0.5;
        assert!(!repeats_with_period(&q, 3, 0.4));
        assert!(repeats_with_period(&q, 3, 0.6));
        let mut q = p;
        q[20][1] -= 0.5;
        assert!(!repeats_with_period(&q, 3, 0.4));
    }

    #[test]
    fn names_round_trip() {
        for c in [
            Class::Periodic(1),
            Class::Periodic(12),
            Class::QuasiPeriodic,
            Class::Chaotic,
            Class::NonPeriodic,
            Class::Diverged,
        ] {
            assert_eq!(Class::parse(&c.name()), Some(c));
        }
        assert_eq!(Class::Periodic(3).name(), "P3");
        assert_eq!(Class::QuasiPeriodic.name(), "quasi-periodic");
        assert_eq!(Class::parse("Px"), None);
        assert_eq!(Class::parse("P32"), Some(Class::Periodic(32)));
        assert_eq!(Class::parse("P0"), None);
        assert_eq!(Class::parse("P33"), None);
        assert_eq!(Class::parse("torus"), None);
    }

    #[test]
    fn the_tolerance_is_a_hundredth_of_p2p_with_a_floor() {
        assert!((cluster_tolerance(50.0) - 0.5).abs() < 1e-15);
        assert!((cluster_tolerance(0.0) - 1e-11).abs() < 1e-24);
        // Points 0.4 apart: one cluster at p2p 50 (tolerance 0.5), two at p2p 30 (0.3).
        let p = [[0.0, 0.0], [0.4, 0.0]];
        assert_eq!(cluster_count(&p, 50.0), 1);
        assert_eq!(cluster_count(&p, 30.0), 2);
        assert_eq!(
            positions(&[[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]]),
            vec![[1.0, 2.0], [5.0, 6.0]]
        );
    }

    #[test]
    fn lambda_decides_chaos_and_the_section_the_period() {
        let p2 = cycle(2, 40);
        let p2p = 20.0;
        assert_eq!(
            classify(false, &p2, p2p, Some(-0.1)),
            (2, Class::Periodic(2))
        );
        assert_eq!(classify(false, &p2, p2p, None), (2, Class::Periodic(2)));
        // λ above the threshold is chaos, whatever the section; the marginal band is a
        // torus; both ends of the band.
        assert_eq!(classify(false, &p2, p2p, Some(0.03)).1, Class::Chaotic);
        assert_eq!(
            classify(false, &p2, p2p, Some(0.02)).1,
            Class::QuasiPeriodic
        );
        assert_eq!(
            classify(false, &p2, p2p, Some(-0.02)).1,
            Class::QuasiPeriodic
        );
        assert_eq!(
            classify(false, &p2, p2p, Some(-0.021)).1,
            Class::Periodic(2)
        );
        // A section that never repeats: a torus with λ, non-periodic without.
        // (The golden angle: no n ≤ 40 brings a point back within the tolerance.)
        let spread: Vec<[f64; 2]> = (0..40)
            .map(|k| {
                let a = k as f64 * 2.399963;
                [10.0 * a.cos(), 10.0 * a.sin()]
            })
            .collect();
        let (n, c) = classify(false, &spread, p2p, Some(-0.1));
        assert_eq!(c, Class::QuasiPeriodic);
        assert!(n > MAX_PERIOD, "{n}");
        assert_eq!(classify(false, &spread, p2p, None).1, Class::NonPeriodic);
        // More clusters than the longest reported period, though periodic: not P<n>.
        let long = cycle(MAX_PERIOD + 1, 4 * (MAX_PERIOD + 1));
        assert_eq!(classify(false, &long, p2p, None).1, Class::NonPeriodic);
        let longest = cycle(MAX_PERIOD, 4 * MAX_PERIOD);
        assert_eq!(
            classify(false, &longest, p2p, None).1,
            Class::Periodic(MAX_PERIOD)
        );
        // Failed, or nothing sampled.
        assert_eq!(classify(true, &p2, p2p, Some(-0.1)), (0, Class::Diverged));
        assert_eq!(classify(false, &[], p2p, Some(-0.1)), (0, Class::Diverged));
    }
}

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

    pub fn parse(name: &str) -> Option<Class> {
        Some(match name {
            "quasi-periodic" => Class::QuasiPeriodic,
            "chaotic" => Class::Chaotic,
            "non-periodic" => Class::NonPeriodic,
            "diverged" => Class::Diverged,
            p => Class::Periodic(p.strip_prefix('P')?.parse().ok()?),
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

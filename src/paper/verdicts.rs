//! The verdict of each claim, as a function of measured numbers only (unit-tested below to
//! give each of `agrees`, `partly` and `disagrees`).

use super::claims::Verdict::{self, Agrees, Disagrees, Partly};
use crate::analysis::classify::Class;

/// The VC line is the strongest (rank 0), among the three strongest, or absent/weaker.
pub fn vc_dominates(vc_rank: Option<usize>) -> Verdict {
    match vc_rank {
        Some(0) => Agrees,
        Some(r) if r < 3 => Partly,
        _ => Disagrees,
    }
}

/// `found` of `wanted` expected features are present.
pub fn harmonics_present(found: usize, wanted: usize) -> Verdict {
    if found >= wanted && wanted > 0 {
        Agrees
    } else if found > 0 {
        Partly
    } else {
        Disagrees
    }
}

/// "Periodic": a P-n class agrees; a regular torus (quasi-periodic or marginal, which
/// looks periodic) partly; chaos or divergence disagrees.
pub fn periodic(class: Class) -> Verdict {
    match class {
        Class::Periodic(_) => Agrees,
        Class::QuasiPeriodic | Class::NonPeriodic => Partly,
        Class::Chaotic | Class::Diverged => Disagrees,
    }
}

/// A line that should vanish without the bearing load: below 1 % of its loaded amplitude
/// agrees, below 10 % partly.
pub fn vanishes_without_load(without: f64, with: f64) -> Verdict {
    if without < 0.01 * with {
        Agrees
    } else if without < 0.1 * with {
        Partly
    } else {
        Disagrees
    }
}

/// Every value within `tight` of `target` agrees; some within `loose` partly.
pub fn near(values: &[f64], target: f64, tight: f64, loose: f64) -> Verdict {
    let within = |tol: f64| move |w: &f64| (w - target).abs() <= tol;
    if !values.is_empty() && values.iter().all(within(tight)) {
        Agrees
    } else if values.iter().any(within(loose)) {
        Partly
    } else {
        Disagrees
    }
}

/// One peak per curve (`single`) at `target` ± `tol`: both agree, one of the two partly.
pub fn single_peak_near(single: bool, peaks: &[f64], target: f64, tol: f64) -> Verdict {
    let placed = !peaks.is_empty() && peaks.iter().all(|w| (w - target).abs() <= tol);
    match (single, placed) {
        (true, true) => Agrees,
        (false, false) => Disagrees,
        _ => Partly,
    }
}

/// `a` much lower than `b` (below `ratio`·b) agrees; lower at all partly.
pub fn lower(a: f64, b: f64, ratio: f64) -> Verdict {
    if a < ratio * b {
        Agrees
    } else if a < b {
        Partly
    } else {
        Disagrees
    }
}

/// Rubbing speeds that show 2X/3X (at least half of them) but hardly a fractional line
/// (at most a quarter) agree; some multiples partly; none, or no rubbing, disagrees.
pub fn multiples_not_fractional(rubbing: usize, multiples: usize, fractional: usize) -> Verdict {
    if rubbing == 0 || multiples == 0 {
        Disagrees
    } else if multiples * 2 >= rubbing && fractional * 4 <= rubbing {
        Agrees
    } else {
        Partly
    }
}

/// Fractional lines at half or more of the rubbing speeds agree; at some partly.
pub fn fractional_above(rubbing: usize, fractional: usize) -> Verdict {
    if fractional == 0 {
        Disagrees
    } else if fractional * 2 >= rubbing.max(1) {
        Agrees
    } else {
        Partly
    }
}

/// (harmonic speeds, chaotic speeds) of the flexible support against the rigid one:
/// fewer harmonics and no more chaos agree; one of the two partly.
pub fn fewer(flexible: (usize, usize), rigid: (usize, usize)) -> Verdict {
    let (h, c) = (flexible.0 < rigid.0, flexible.1 <= rigid.1);
    if h && c {
        Agrees
    } else if flexible.0 <= rigid.0 || c {
        Partly
    } else {
        Disagrees
    }
}

/// Chaotic and harmonic speed counts at low, middle and high kr: chaos rising with kr
/// (strictly at the top) and no fewer harmonics at the top agree; the top at least as
/// chaotic and harmonic as the bottom partly.
pub fn more_with_kr(chaotic: [usize; 3], harmonic: [usize; 3]) -> Verdict {
    let [lo, mid, hi] = chaotic;
    if hi > mid && mid >= lo && harmonic[2] >= harmonic[0] {
        Agrees
    } else if hi >= lo && harmonic[2] >= harmonic[0] {
        Partly
    } else {
        Disagrees
    }
}

/// Without rub: no chaos and at most half as many speeds with 2X/3X or fractional lines
/// as the same structure with rub agrees (the rub harmonics are what rub adds); no chaos
/// and fewer partly.
pub fn clean_without_rub(chaotic: usize, harmonic: usize, harmonic_with_rub: usize) -> Verdict {
    if chaotic == 0 && harmonic * 2 <= harmonic_with_rub {
        Agrees
    } else if chaotic == 0 && harmonic < harmonic_with_rub {
        Partly
    } else {
        Disagrees
    }
}

/// Chaos exactly at the claimed point (with the default friction sign) agrees; chaos
/// nearby or with the other sign partly.
pub fn chaos_at(at_point: bool, nearby: bool) -> Verdict {
    if at_point {
        Agrees
    } else if nearby {
        Partly
    } else {
        Disagrees
    }
}

/// What many starts found of a claimed chaos (analysis::escape).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChaosSeen {
    /// A chaotic group no start left over the run.
    Attractor,
    /// Starts chaotic past the first revolutions that left for another attractor.
    Transient,
    /// No start chaotic past the first revolutions.
    Absent,
}

/// Chaos as an attractor for some friction sign agrees; chaos only as a transient the
/// starts leave partly; no chaos disagrees.
pub fn chaos_from_starts(signs: &[ChaosSeen]) -> Verdict {
    if signs.contains(&ChaosSeen::Attractor) {
        Agrees
    } else if signs.contains(&ChaosSeen::Transient) {
        Partly
    } else {
        Disagrees
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_verdict_takes_each_value() {
        use ChaosSeen::{Absent, Attractor, Transient};
        assert_eq!(
            [
                chaos_from_starts(&[Transient, Attractor]),
                chaos_from_starts(&[Absent, Transient]),
                chaos_from_starts(&[Absent, Absent]),
                chaos_from_starts(&[]),
            ],
            [Agrees, Partly, Disagrees, Disagrees]
        );
        assert_eq!(
            [
                vc_dominates(Some(0)),
                vc_dominates(Some(2)),
                vc_dominates(None)
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(vc_dominates(Some(3)), Disagrees);
        assert_eq!(
            [
                harmonics_present(2, 2),
                harmonics_present(1, 2),
                harmonics_present(0, 2)
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(
            [
                periodic(Class::Periodic(1)),
                periodic(Class::QuasiPeriodic),
                periodic(Class::Chaotic)
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(periodic(Class::Diverged), Disagrees);
        assert_eq!(
            [
                vanishes_without_load(0.005, 1.0),
                vanishes_without_load(0.05, 1.0),
                vanishes_without_load(0.5, 1.0)
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(
            [
                near(&[2450.0, 2600.0], 2500.0, 250.0, 400.0),
                near(&[2450.0, 2850.0], 2500.0, 250.0, 400.0),
                near(&[1800.0], 2500.0, 250.0, 400.0)
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(near(&[], 2500.0, 250.0, 400.0), Disagrees);
        assert_eq!(
            [
                single_peak_near(true, &[1020.0, 980.0], 1000.0, 150.0),
                single_peak_near(false, &[1020.0], 1000.0, 150.0),
                single_peak_near(false, &[1400.0], 1000.0, 150.0)
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(single_peak_near(true, &[1400.0], 1000.0, 150.0), Partly);
        assert_eq!(
            [
                lower(1.0, 2.0, 0.8),
                lower(1.9, 2.0, 0.8),
                lower(2.5, 2.0, 0.8)
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(
            [
                multiples_not_fractional(10, 6, 1),
                multiples_not_fractional(10, 2, 1),
                multiples_not_fractional(10, 0, 0)
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(multiples_not_fractional(10, 8, 5), Partly);
        assert_eq!(multiples_not_fractional(0, 0, 0), Disagrees);
        assert_eq!(
            [
                fractional_above(10, 6),
                fractional_above(10, 2),
                fractional_above(10, 0)
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(
            [
                fewer((1, 0), (5, 2)),
                fewer((5, 0), (5, 2)),
                fewer((6, 3), (5, 2))
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(
            [
                more_with_kr([0, 1, 4], [1, 2, 3]),
                more_with_kr([1, 1, 1], [1, 2, 3]),
                more_with_kr([3, 1, 0], [1, 2, 3])
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(
            [
                clean_without_rub(0, 3, 20),
                clean_without_rub(0, 15, 20),
                clean_without_rub(0, 20, 20)
            ],
            [Agrees, Partly, Disagrees]
        );
        assert_eq!(clean_without_rub(1, 0, 20), Disagrees);
        assert_eq!(
            [
                chaos_at(true, false),
                chaos_at(false, true),
                chaos_at(false, false)
            ],
            [Agrees, Partly, Disagrees]
        );
    }
}

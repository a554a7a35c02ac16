//! Transient chaos told apart from a chaotic attractor (docs/model.md §11.1).
//!
//! A chaotic response after a finite transient may sit on a chaotic saddle that
//! trajectories leave after a random, exponentially distributed time. So each instance with
//! λ records, over its whole run (transient and sampled window), the end of the last
//! [`CHAOS_WINDOW`]-revolution window whose Lyapunov growth was chaotic (the window's λ
//! above [`LAMBDA_CHAOS`]): `chaotic_until_rev` (0 when no window was). The windows are
//! counted from the run's start, kept in the run's precision by the CPU twin
//! ([`ChaosWindows`]) and, line for line, by the kernel (`shaders/rk4.wgsl`, after the
//! renormalisation).
//!
//! At a parameter point with starts, a start **escaped** when it ended on a non-chaotic
//! attractor (a regular, unsettled or failed response) although one of its windows ending
//! after [`ESCAPE_FROM_REV`] was chaotic, and none in the second half of its sampled window
//! (it stayed regular for at least half its window); its escape time is that window's end (a
//! resolution of one window). Left out, neither escaped nor stayed: a marginal response
//! (|λ| ≤ 0.02/rev), and a non-chaotic one with a chaotic window in the second half of its
//! sampled window (intermittent: its kind is the window's average, not a settled state). The chaotic starts that never left are still in the chaotic
//! set when their run ends: censored there. With k escapes and a total exposure S (Σ over
//! the population of the revolutions spent in the chaotic set after `ESCAPE_FROM_REV`), the
//! escape rate of an exponential survival P(n) = e^(−κ n) is the maximum-likelihood
//! κ = k / S, with the exact 90 % interval of a Poisson count over that exposure:
//! [χ²₀.₀₅(2k) / 2S, χ²₀.₉₅(2k + 2) / 2S]. A chaotic group of a point with escapes is
//! `transient` (with κ and the mean lifetime 1/κ); without, it is chaotic "over N
//! revolutions, no escape among M starts" — κ below the interval's upper end, never a
//! proof of an attractor. Escapes are counted per parameter point: which of several chaotic
//! groups an escaped start came from is not recorded.
//!
//! Why after [`ESCAPE_FROM_REV`]: any start, also one in the basin of a torus that coexists
//! with a chaotic attractor, begins with a few chaotic-looking windows while it leaves the
//! random start; the settle rule waits as long (`SETTLE_MIN_REVS`) for the same reason.

use super::attractors::Kind;
use super::classify::LAMBDA_CHAOS;
use super::settle::{SETTLE_MIN_REVS, SETTLE_WINDOW};
use crate::model::Real;
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// Revolutions of one chaos window: the settle rule's statistics window.
pub const CHAOS_WINDOW: u32 = SETTLE_WINDOW;
/// Windows ending at or before this revolution do not count towards an escape.
pub const ESCAPE_FROM_REV: u32 = 2 * SETTLE_MIN_REVS;
/// The confidence of the escape rate's interval.
pub const ESCAPE_CONFIDENCE: f64 = 0.90;

/// A window is chaotic when its growths' product exceeds e^(λ_c W): λ over the window above
/// [`LAMBDA_CHAOS`], compared without a logarithm (the kernel's f64 log is unreliable on
/// some adapters).
pub fn chaotic_window_growth() -> f64 {
    (LAMBDA_CHAOS * CHAOS_WINDOW as f64).exp()
}

/// One instance's chaos windows, in the run's precision.
#[derive(Clone, Copy, Debug)]
pub struct ChaosWindows<T> {
    /// The product of the current window's growths.
    growth: T,
    /// The end of the last chaotic window (0: none yet).
    pub chaotic_until: u32,
}

impl<T: Real> Default for ChaosWindows<T> {
    fn default() -> Self {
        ChaosWindows {
            growth: T::from_f64(1.0),
            chaotic_until: 0,
        }
    }
}

impl<T: Real + PartialOrd> ChaosWindows<T> {
    /// After revolution `rev`'s renormalisation, with its growth `g` = d/d0.
    pub fn end_revolution(&mut self, rev: u32, g: T) {
        self.growth = self.growth * g;
        if (rev + 1).is_multiple_of(CHAOS_WINDOW) {
            if self.growth > T::from_f64(chaotic_window_growth()) {
                self.chaotic_until = rev + 1;
            }
            self.growth = T::from_f64(1.0);
        }
    }
}

/// What the run says of one start, for the escape count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartRecord {
    /// Whether it ended in a chaotic group (still in the chaotic set).
    pub chaotic_at_end: bool,
    /// The end of its last chaotic window (0: none).
    pub chaotic_until: u32,
    /// The revolution its sampled window began at (`settled_rev`).
    pub window_start: u32,
    /// The revolutions it ran (its transient and window, or up to its failure).
    pub revs: u32,
}

impl StartRecord {
    /// A start that ended in a group of `kind` (a chaotic group, `transient` or not, is
    /// [`Kind::Chaotic`]), its last chaotic window ending at `chaotic_until`, its sampled
    /// window from `window_start`, after `revs` revolutions.
    pub fn new(kind: Kind, chaotic_until: u32, window_start: u32, revs: u32) -> Self {
        StartRecord {
            chaotic_at_end: kind == Kind::Chaotic,
            // A marginal response neither escaped nor stayed.
            chaotic_until: if kind == Kind::Marginal {
                0
            } else {
                chaotic_until
            },
            window_start,
            revs,
        }
    }

    /// Whether it left the chaotic set (module docs): regular from the end of its last
    /// chaotic window through at least the second half of its sampled window.
    fn escaped(&self) -> bool {
        let half = self.window_start + self.revs.saturating_sub(self.window_start) / 2;
        !self.chaotic_at_end && self.chaotic_until > ESCAPE_FROM_REV && self.chaotic_until <= half
    }
}

/// The revolutions an instance ran: its sampled window's end (it began at `window_start`),
/// or through the revolution it failed in.
pub fn revs_run(window_start: u32, sampled_revs: u32, fail_rev: Option<u32>) -> u32 {
    match fail_rev {
        Some(fail) => fail.saturating_add(1),
        None => window_start + sampled_revs,
    }
}

/// The escape rate of one parameter point's chaotic starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Escape {
    /// Starts that left the chaotic set during the run.
    pub escapes: usize,
    /// Starts in the chaotic set after `ESCAPE_FROM_REV`: the escaped and the surviving.
    pub population: usize,
    /// Revolutions spent in the chaotic set after `ESCAPE_FROM_REV`, summed.
    pub exposure: f64,
    /// κ = k / S [1/rev] and its interval.
    pub rate: f64,
    pub lo: f64,
    pub hi: f64,
}

impl Escape {
    /// Whether the chaotic set is transient: some start left it.
    pub fn transient(&self) -> bool {
        self.escapes > 0
    }

    /// The mean lifetime 1/κ [rev] (∞ without an escape).
    pub fn lifetime(&self) -> f64 {
        1.0 / self.rate
    }
}

/// The escape rate at a point (module docs); `None` when no start was chaotic after
/// `ESCAPE_FROM_REV` (nothing to measure).
pub fn escape(starts: &[StartRecord]) -> Option<Escape> {
    let mut escapes = 0;
    let mut population = 0;
    let mut exposure = 0.0;
    for s in starts {
        let end = if s.chaotic_at_end {
            s.revs
        } else if s.escaped() {
            escapes += 1;
            s.chaotic_until
        } else {
            continue;
        };
        if end <= ESCAPE_FROM_REV {
            continue;
        }
        population += 1;
        exposure += (end - ESCAPE_FROM_REV) as f64;
    }
    if population == 0 {
        return None;
    }
    let tail = (1.0 - ESCAPE_CONFIDENCE) / 2.0;
    let quantile = |p: f64, dof: f64| {
        ChiSquared::new(dof)
            .expect("positive degrees of freedom")
            .inverse_cdf(p)
    };
    let k = escapes as f64;
    Some(Escape {
        escapes,
        population,
        exposure,
        rate: k / exposure,
        lo: if escapes == 0 {
            0.0
        } else {
            quantile(tail, 2.0 * k) / (2.0 * exposure)
        },
        hi: quantile(1.0 - tail, 2.0 * k + 2.0) / (2.0 * exposure),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chaotic(revs: u32) -> StartRecord {
        StartRecord::new(Kind::Chaotic, revs, revs - 150, revs)
    }

    /// Left the chaos at `at`, then regular through a window from 850 to 1000.
    fn escaped(at: u32) -> StartRecord {
        StartRecord::new(Kind::Regular, at, 850, 1000)
    }

    #[test]
    fn a_window_is_chaotic_above_the_threshold_and_counts_from_the_start() {
        let mut w = ChaosWindows::<f64>::default();
        // λ = 0.03/rev for 25 revolutions: chaotic; the window ends at revolution 25.
        for rev in 0..25 {
            w.end_revolution(rev, 0.03f64.exp());
        }
        assert_eq!(w.chaotic_until, 25);
        // λ = 0.01/rev: not chaotic, the last chaotic window stays the first.
        for rev in 25..50 {
            w.end_revolution(rev, 0.01f64.exp());
        }
        assert_eq!(w.chaotic_until, 25);
        // A window that straddles: 24 revolutions at 0.03, one at −1 → λ ≈ −0.011.
        for rev in 50..74 {
            w.end_revolution(rev, 0.03f64.exp());
        }
        w.end_revolution(74, (-1.0f64).exp());
        assert_eq!(w.chaotic_until, 25);
        // Just above and just below e^(0.02·25) over one window.
        let per_rev = |lambda: f64| (lambda).exp();
        for rev in 75..100 {
            w.end_revolution(rev, per_rev(0.0201));
        }
        assert_eq!(w.chaotic_until, 100);
        for rev in 100..125 {
            w.end_revolution(rev, per_rev(0.0199));
        }
        assert_eq!(w.chaotic_until, 100);
        // Exactly at the threshold is not chaotic (λ > 0.02/rev, as classify.rs's rule).
        w.end_revolution(125, chaotic_window_growth());
        for rev in 126..150 {
            w.end_revolution(rev, 1.0);
        }
        assert_eq!(w.chaotic_until, 100);
    }

    #[test]
    fn the_escape_rate_is_escapes_over_exposure_with_the_poisson_interval() {
        // 4 escapes at 200, 300, 400, 600 revolutions; 2 starts chaotic to the end (1000);
        // one start that was never chaotic after ESCAPE_FROM_REV, one that never was.
        let f = ESCAPE_FROM_REV as f64;
        let starts = [
            escaped(200),
            escaped(300),
            escaped(400),
            escaped(600),
            chaotic(1000),
            chaotic(1000),
            escaped(ESCAPE_FROM_REV),
            escaped(0),
        ];
        let e = escape(&starts).unwrap();
        // Left out: a regular response with a chaotic window in the second half of its
        // sampled window (850–1000: after 925; intermittent), and a marginal one.
        let mut more = starts.to_vec();
        more.push(StartRecord::new(Kind::Regular, 950, 850, 1000));
        more.push(StartRecord::new(Kind::Marginal, 600, 850, 1000));
        assert_eq!(escape(&more), Some(e));
        // A window ending in the first half of the sampled window still counts, up to its
        // middle.
        more.push(StartRecord::new(Kind::Unsettled, 925, 850, 1000));
        assert_eq!(escape(&more).unwrap().escapes, 5);
        more.push(StartRecord::new(Kind::Unsettled, 926, 850, 1000));
        assert_eq!(escape(&more).unwrap().escapes, 5);
        let exposure = (200.0 - f) + (300.0 - f) + (400.0 - f) + (600.0 - f) + 2.0 * (1000.0 - f);
        assert_eq!((e.escapes, e.population), (4, 6));
        assert_eq!(e.exposure, exposure);
        assert!((e.rate - 4.0 / exposure).abs() < 1e-15);
        // χ² quantiles from tables: χ²₀.₀₅(8) = 2.7326, χ²₀.₉₅(10) = 18.307.
        assert!((e.lo * 2.0 * exposure - 2.7326).abs() < 1e-3, "{}", e.lo);
        assert!((e.hi * 2.0 * exposure - 18.307).abs() < 1e-3, "{}", e.hi);
        assert!(e.transient());
        assert!((e.lifetime() - exposure / 4.0).abs() < 1e-9);
    }

    #[test]
    fn an_instance_ran_to_its_window_end_or_through_its_failure() {
        assert_eq!(revs_run(80, 24, None), 104);
        assert_eq!(revs_run(300, 150, Some(7)), 8);
        assert_eq!(revs_run(300, 150, Some(u32::MAX)), u32::MAX);
    }

    #[test]
    fn an_escape_needs_a_chaotic_window_past_revolution_100() {
        // docs/model.md §11.2: windows ending at 25, 50, 75 or 100 revolutions are the
        // start's own transient; from 125 on they count.
        for (at, counts) in [
            (25, false),
            (75, false),
            (100, false),
            (125, true),
            (850, true),
        ] {
            let e = escape(&[escaped(at), chaotic(1000)]).unwrap();
            assert_eq!(e.escapes == 1, counts, "last chaotic window at {at}");
        }
    }

    #[test]
    fn without_an_escape_the_rate_is_bounded_not_zero_and_nothing_chaotic_measures_nothing() {
        let e = escape(&[chaotic(1000), chaotic(1000), escaped(ESCAPE_FROM_REV)]).unwrap();
        let exposure = 2.0 * (1000 - ESCAPE_FROM_REV) as f64;
        assert!(!e.transient());
        assert_eq!((e.rate, e.lo), (0.0, 0.0));
        // χ²₀.₉₅(2) = −2 ln 0.05 = 5.9915.
        assert!((e.hi * 2.0 * exposure - 5.9915).abs() < 1e-3, "{}", e.hi);
        assert!(e.lifetime().is_infinite());
        assert_eq!(escape(&[escaped(ESCAPE_FROM_REV), escaped(0)]), None);
        // A chaotic start whose run ended before ESCAPE_FROM_REV (it failed) adds nothing.
        let failed = StartRecord::new(Kind::Chaotic, 25, 300, 30);
        assert_eq!(escape(&[failed]), None);
    }
}

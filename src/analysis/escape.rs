//! Transient chaos told apart from a chaotic attractor, and its escape rate as a survival
//! analysis (docs/model.md §11.1–11.2).
//!
//! A chaotic response after a finite transient may sit on a chaotic saddle that
//! trajectories leave after a random, exponentially distributed time. So each instance with
//! λ records, over its whole run (transient and sampled window), the end of its last chaos
//! spell, in [`CHAOS_WINDOW`]-revolution windows of the Lyapunov growth, each chaotic (its λ
//! above [`LAMBDA_CHAOS`]), regular (below −[`LAMBDA_CHAOS`]) or neither: a spell begins
//! with two chaotic windows at most [`SPELL_GAP`] windows apart, goes on through every
//! window that is not regular — and through one regular window between two that are not —
//! and ends with its last window that is not regular: `chaotic_until_rev` (0 when there was
//! none). One chaotic window alone is not chaos: the 25-revolution λ of a regular attractor
//! scatters, and on the torus at 1047.6 rad/s, kr 6.8e7 (mean λ −0.075/rev) one window in a
//! few hundred reaches +0.025, 900 revolutions after its start reached the torus. Nor does
//! a window below the chaotic threshold end a spell: a chaotic set's window λ scatters too
//! (±0.06 about +0.09/rev at 1047.6 rad/s, ±0.04 about +0.06 at 1015.9 rad/s, kr 4.06e7),
//! below +0.02 one window in six to ten; a spell that such a dip ended would count a start
//! still chaotic near its run's end as an escape (with one dip bridged but the spell
//! continued only on chaotic windows, two of 24 starts on the chaotic attractor at 1015.9
//! rad/s "escaped" at revolution 375 of 450, and the coverage test measured +5 % on κ
//! without the bridge). The windows are
//! counted from the run's start, kept in the run's precision by the CPU twin
//! ([`ChaosWindows`]) and, line for line, by the kernel (`shaders/rk4.wgsl`, after the
//! renormalisation). A start's **escape time** is its `chaotic_until_rev`: it left the
//! chaotic set within the window that ends there (a resolution of one window).
//!
//! The escape rate of a parameter point's starts is a survival analysis over one
//! [`Observation`] of them, the same for every start, whatever its run's length:
//!
//! * **left truncation** at [`ESCAPE_FROM_REV`]: the at-risk set is every start still
//!   chaotic then (escape time past it) — every start leaves its random initial state
//!   through a few chaotic-looking windows, also in the basin of a torus;
//! * **administrative censoring** at `until`, the run's end less the decision lag (the
//!   longer of half the sampled window and [`MIN_DECISION_LAG`]), on the window grid: an
//!   escape counts only if it is at or before `until` — the start then stayed out of chaos for at
//!   least the lag, so an intermittent lull is not an escape — and every start's exposure
//!   ends at its escape or at `until`, whichever is first. A start whose run ended earlier
//!   (it settled) is censored at its own run's end less the lag; one that failed left the
//!   chaotic set for good at its escape time, decided by the failure itself;
//! * the escape times are known to a window: the likelihood of an exponential survival
//!   e^(−κn) is that of a per-window escape probability h = 1 − e^(−κW),
//!   h^k (1 − h)^(n − k) for k escapes over n windows at risk, so the maximum-likelihood
//!   rate is κ = −ln(1 − k/n)/W, and its [`ESCAPE_CONFIDENCE`] interval is the exact
//!   (Clopper–Pearson) interval of h, mapped to κ. Because the escape need not be
//!   exponential, the survival curve itself (Kaplan–Meier, window by window) is kept too.
//!
//! A chaotic group of a point with escapes is `transient` (with κ and the mean lifetime
//! 1/κ); without, it is chaotic "over N revolutions, no escape among M starts" — κ below the
//! interval's upper end, never a proof of an attractor. Escapes are counted per parameter
//! point: which of several chaotic groups an escaped start came from is not recorded.
//!
//! A start that escaped inside its own sampled window, or less than the lag before it began
//! (a **late escape**: its escape time at or before its decision point), is not an attractor
//! of its own: its window holds the approach to its attractor (a larger p2p, a weaker λ).
//! attractors.rs counts it in the basin that the part of its window after the decision
//! point (its last lag revolutions) matches ([`WindowRegime`]).

use super::classify::LAMBDA_CHAOS;
use super::settle::{SETTLE_MIN_REVS, SETTLE_WINDOW};
use crate::model::Real;
use statrs::distribution::{Beta, ContinuousCDF};

/// Revolutions of one chaos window: the settle rule's statistics window.
pub const CHAOS_WINDOW: u32 = SETTLE_WINDOW;
/// Escapes at or before this revolution do not count (left truncation).
pub const ESCAPE_FROM_REV: u32 = 2 * SETTLE_MIN_REVS;
/// The shortest decision lag: two windows out of chaos.
pub const MIN_DECISION_LAG: u32 = 2 * CHAOS_WINDOW;
/// Windows of a chaos spell are at most this many windows apart (one regular window
/// between them), and so are the two chaotic windows that begin it.
pub const SPELL_GAP: u32 = 2;
/// The confidence of the escape rate's interval.
pub const ESCAPE_CONFIDENCE: f64 = 0.90;

/// A window is chaotic when its growths' product exceeds e^(λ_c W): λ over the window above
/// [`LAMBDA_CHAOS`], compared without a logarithm (the kernel's f64 log is unreliable on
/// some adapters).
pub fn chaotic_window_growth() -> f64 {
    (LAMBDA_CHAOS * CHAOS_WINDOW as f64).exp()
}

/// A window is regular when its growths' product is below e^(−λ_c W): λ over the window below
/// −[`LAMBDA_CHAOS`].
pub fn regular_window_growth() -> f64 {
    (-LAMBDA_CHAOS * CHAOS_WINDOW as f64).exp()
}

/// One instance's chaos windows, in the run's precision.
#[derive(Clone, Copy, Debug)]
pub struct ChaosWindows<T> {
    /// The product of the current window's growths.
    growth: T,
    /// The end of the last chaotic window (0: none yet).
    last_chaotic_window: u32,
    /// The end of the last chaos spell (0: none yet).
    pub chaotic_until: u32,
}

impl<T: Real> Default for ChaosWindows<T> {
    fn default() -> Self {
        ChaosWindows {
            growth: T::from_f64(1.0),
            last_chaotic_window: 0,
            chaotic_until: 0,
        }
    }
}

impl<T: Real + PartialOrd> ChaosWindows<T> {
    /// After revolution `rev`'s renormalisation, with its growth `g` = d/d0.
    pub fn end_revolution(&mut self, rev: u32, g: T) {
        self.growth = self.growth * g;
        if (rev + 1).is_multiple_of(CHAOS_WINDOW) {
            let end = rev + 1;
            let chaotic = self.growth > T::from_f64(chaotic_window_growth());
            let regular = self.growth < T::from_f64(regular_window_growth());
            let near = |last: u32| last > 0 && end - last <= SPELL_GAP * CHAOS_WINDOW;
            // A spell begins with two chaotic windows at most a gap apart, and goes on
            // through every window that is not regular, within the gap of its last one.
            if (chaotic && near(self.last_chaotic_window)) || (!regular && near(self.chaotic_until))
            {
                self.chaotic_until = end;
            }
            if chaotic {
                self.last_chaotic_window = end;
            }
            self.growth = T::from_f64(1.0);
        }
    }
}

/// The last window end at or before `rev`.
fn window_floor(rev: u32) -> u32 {
    rev / CHAOS_WINDOW * CHAOS_WINDOW
}

/// The stretch of revolutions over which a sweep's starts are observed for escapes (module
/// docs): the same for every start of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Observation {
    /// Escapes count after this revolution (left truncation).
    pub from: u32,
    /// Escapes count up to this revolution (administrative censoring); a window end.
    pub until: u32,
    /// Revolutions a start must have stayed out of chaos for its escape to be decided.
    pub lag: u32,
}

impl Observation {
    /// The observation of runs of `transient_revs` + `sampled_revs` revolutions.
    pub fn of(transient_revs: u32, sampled_revs: u32) -> Observation {
        let lag = (sampled_revs / 2).max(MIN_DECISION_LAG);
        let end = transient_revs.saturating_add(sampled_revs);
        Observation {
            from: ESCAPE_FROM_REV,
            until: window_floor(end.saturating_sub(lag)),
            lag,
        }
    }

    /// Whether any escape can be counted: `until` after `from`.
    pub fn measures(&self) -> bool {
        self.until > self.from
    }
}

/// What the run says of one start, for the escape count and the grouping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StartRecord {
    /// The end of its last chaotic window (0: none): its escape time.
    pub chaotic_until: u32,
    /// The revolution its sampled window began at (`settled_rev`).
    pub window_start: u32,
    /// The revolutions it ran (its transient and window, or up to its failure).
    pub revs: u32,
    /// Whether it failed (diverged or went non-finite).
    pub failed: bool,
}

/// What the observation says of one start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fate {
    /// Not chaotic after `from`, or not observed past it.
    Outside,
    /// Left the chaotic set at this revolution (a window end), decided.
    Escaped(u32),
    /// Still chaotic, as far as can be decided, at this revolution.
    Censored(u32),
}

/// Where a start's sampled window stands against its escape (attractors.rs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WindowRegime {
    /// No chaotic window inside it (or it failed): its whole window is one regime.
    Steady,
    /// It escaped inside its window, at or before its decision point, or less than the lag
    /// before the window began: the window's revolutions from `decided_from` on (relative
    /// to the window's start), after the escape, decide its basin.
    LateEscape { decided_from: u32 },
    /// A chaotic window ends after its decision point: still in the chaotic set, or back in
    /// it, as far as this window can tell.
    ChaosLate,
}

impl StartRecord {
    /// A start that ran `revs` revolutions from a sampled window that began at
    /// `window_start`, its last chaotic window ending at `chaotic_until`.
    pub fn new(chaotic_until: u32, window_start: u32, revs: u32, failed: bool) -> Self {
        StartRecord {
            chaotic_until,
            window_start,
            revs,
            failed,
        }
    }

    /// Up to which revolution its escape can be decided: the observation's `until`, or for
    /// a run that ended earlier without failing (it settled) its own end less the lag.
    pub fn decided_until(&self, o: &Observation) -> u32 {
        if self.failed {
            o.until
        } else {
            o.until.min(window_floor(self.revs.saturating_sub(o.lag)))
        }
    }

    /// Its fate in the observation `o` (module docs).
    pub fn fate(&self, o: &Observation) -> Fate {
        let decided = self.decided_until(o);
        if self.chaotic_until <= o.from || decided <= o.from {
            Fate::Outside
        } else if self.chaotic_until <= decided {
            Fate::Escaped(self.chaotic_until)
        } else {
            Fate::Censored(decided)
        }
    }

    /// Its window's regime (module docs), for the grouping: steady when its last chaos
    /// spell ended at least the lag before its window began (its window then holds no
    /// approach to its attractor either).
    pub fn regime(&self, o: &Observation) -> WindowRegime {
        let approached = self.chaotic_until == 0
            || self.chaotic_until <= self.window_start.saturating_sub(o.lag);
        if self.failed || approached {
            WindowRegime::Steady
        } else if self.chaotic_until <= self.decided_until(o) {
            let decided_from = self.revs.saturating_sub(o.lag).max(self.window_start);
            WindowRegime::LateEscape {
                decided_from: decided_from - self.window_start,
            }
        } else {
            WindowRegime::ChaosLate
        }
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

/// One window end of the survival curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurvivalPoint {
    /// The window end [rev].
    pub rev: u32,
    /// Starts still chaotic and observed after `rev`.
    pub chaotic: usize,
    /// Starts that escaped in the window ending at `rev`.
    pub escaped: usize,
    /// The Kaplan–Meier survival: the fraction of the at-risk set still chaotic after `rev`.
    pub survival: f64,
}

/// The escape rate of one parameter point's starts over an observation.
#[derive(Clone, Debug, PartialEq)]
pub struct Escape {
    pub observation: Observation,
    /// Starts still chaotic at `from`.
    pub at_risk: usize,
    /// Decided escapes, at or before `until`.
    pub escapes: usize,
    /// Windows spent in the chaotic set by the at-risk set between `from` and `until`,
    /// the window of each escape included (a part of a window counts whole).
    pub windows: u64,
    /// κ [1/rev] and its interval (`hi` infinite when every start escaped within its first
    /// window: κ is then only bounded below).
    pub rate: f64,
    pub lo: f64,
    pub hi: f64,
    /// The survival curve, from `from` to `until`.
    pub curve: Vec<SurvivalPoint>,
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

    /// Revolutions spent in the chaotic set by the at-risk set (`windows` × W).
    pub fn exposure_revs(&self) -> f64 {
        self.windows as f64 * CHAOS_WINDOW as f64
    }
}

/// The rate κ [1/rev] of a per-window escape probability `h`.
fn rate_of(h: f64) -> f64 {
    -(-h).ln_1p() / CHAOS_WINDOW as f64
}

/// The escape rate of `starts` over `o` (module docs); `None` when no start is at risk.
pub fn escape(starts: &[StartRecord], o: &Observation) -> Option<Escape> {
    let fates: Vec<Fate> = starts.iter().map(|s| s.fate(o)).collect();
    // Each at-risk start's last revolution under observation, and whether it escaped then.
    let ends: Vec<(u32, bool)> = fates
        .iter()
        .filter_map(|f| match *f {
            Fate::Outside => None,
            Fate::Escaped(at) => Some((at, true)),
            Fate::Censored(at) => Some((at, false)),
        })
        .collect();
    if ends.is_empty() {
        return None;
    }
    let escapes = ends.iter().filter(|e| e.1).count();
    let windows: u64 = ends
        .iter()
        .map(|&(end, _)| (end - o.from).div_ceil(CHAOS_WINDOW) as u64)
        .sum();
    let (k, n) = (escapes as f64, windows as f64);
    let tail = (1.0 - ESCAPE_CONFIDENCE) / 2.0;
    let beta = |a: f64, b: f64, p: f64| {
        Beta::new(a, b)
            .expect("positive shape parameters")
            .inverse_cdf(p)
    };
    let h_lo = if escapes == 0 {
        0.0
    } else {
        beta(k, n - k + 1.0, tail)
    };
    let h_hi = if escapes as u64 == windows {
        1.0
    } else {
        beta(k + 1.0, n - k, 1.0 - tail)
    };
    // The Kaplan–Meier curve, window by window: n_j starts at risk entering the window
    // ending at j (escaped at j or observed past it), d_j escaping in it.
    let mut curve = Vec::new();
    let mut survival = 1.0;
    let mut rev = o.from;
    while rev <= o.until {
        let entering = ends.iter().filter(|e| e.0 >= rev).count();
        let escaped = if rev == o.from {
            0
        } else {
            ends.iter().filter(|e| e.1 && e.0 == rev).count()
        };
        if entering > 0 {
            survival *= 1.0 - escaped as f64 / entering as f64;
        }
        curve.push(SurvivalPoint {
            rev,
            chaotic: entering - escaped,
            escaped,
            survival,
        });
        rev += CHAOS_WINDOW;
    }
    Some(Escape {
        observation: *o,
        at_risk: ends.len(),
        escapes,
        windows,
        rate: rate_of(k / n),
        lo: rate_of(h_lo),
        hi: rate_of(h_hi),
        curve,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chaos_spell_begins_with_two_chaotic_windows_and_ends_with_its_last_not_regular_one() {
        let mut w = ChaosWindows::<f64>::default();
        let window = |w: &mut ChaosWindows<f64>, end: u32, lambda: f64| {
            for rev in end - 25..end {
                w.end_revolution(rev, lambda.exp());
            }
        };
        // λ = 0.03/rev over the first window: chaotic, but alone — not yet chaos.
        window(&mut w, 25, 0.03);
        assert_eq!(w.chaotic_until, 0);
        // A second: a spell until the end of the second window.
        window(&mut w, 50, 0.03);
        assert_eq!(w.chaotic_until, 50);
        // Windows neither chaotic nor regular (λ 0.01, −0.019) go on with it.
        window(&mut w, 75, 0.01);
        window(&mut w, 100, -0.019);
        assert_eq!(w.chaotic_until, 100);
        // One regular window (λ −0.05) inside it, then one that is not: bridged.
        window(&mut w, 125, -0.05);
        assert_eq!(w.chaotic_until, 100);
        window(&mut w, 150, 0.0);
        assert_eq!(w.chaotic_until, 150);
        // Two regular windows end it at 150; a lone chaotic window later (a regular
        // attractor's scatter) begins nothing, nor does a window that is not regular.
        window(&mut w, 175, -0.1);
        window(&mut w, 200, -0.1);
        window(&mut w, 225, 0.05);
        window(&mut w, 250, 0.0);
        window(&mut w, 275, -0.1);
        assert_eq!(w.chaotic_until, 150);
        // Two chaotic windows in a row begin a spell again.
        window(&mut w, 300, 0.05);
        assert_eq!(w.chaotic_until, 150, "225 is two windows before 300");
        window(&mut w, 325, 0.05);
        assert_eq!(w.chaotic_until, 325);
        // A window that straddles: 24 revolutions at −0.03 and one at −1 → λ ≈ −0.069,
        // regular; with another regular one the spell ended at 325.
        for rev in 325..349 {
            w.end_revolution(rev, (-0.03f64).exp());
        }
        w.end_revolution(349, (-1.0f64).exp());
        window(&mut w, 375, -0.1);
        assert_eq!(w.chaotic_until, 325, "two regular windows");
        // Just above +0.02/rev twice; then exactly e^(−0.02·25): not regular, so it goes on.
        window(&mut w, 400, 0.0201);
        window(&mut w, 425, 0.0201);
        assert_eq!(w.chaotic_until, 425);
        w.end_revolution(425, regular_window_growth());
        for rev in 426..450 {
            w.end_revolution(rev, 1.0);
        }
        assert_eq!(w.chaotic_until, 450, "exactly at −0.02/rev is not regular");
        // Exactly at +0.02/rev is not chaotic (λ > 0.02/rev, as classify.rs's rule): it
        // begins no spell.
        window(&mut w, 475, -0.1);
        window(&mut w, 500, -0.1);
        for end in [525, 550] {
            w.end_revolution(end - 25, chaotic_window_growth());
            for rev in end - 24..end {
                w.end_revolution(rev, 1.0);
            }
        }
        assert_eq!(w.chaotic_until, 450);
        assert_eq!(w.last_chaotic_window, 425);
    }

    #[test]
    fn the_observation_runs_from_revolution_100_to_the_run_end_less_the_lag_on_the_grid() {
        let of = |t, w| {
            let o = Observation::of(t, w);
            (o.from, o.until, o.lag)
        };
        // Half the window, 75 revolutions: 100 + 150 − 75.
        assert_eq!(of(100, 150), (100, 175, 75));
        assert_eq!(of(300, 150), (300 - 200, 375, 75));
        assert_eq!(of(1000, 150), (100, 1075, 75));
        // 110 + 150 − 75 = 185, down to the window end 175.
        assert_eq!(of(110, 150), (100, 175, 75));
        // A short window: two windows of lag at least.
        assert_eq!(of(300, 40), (100, 275, 50));
        assert_eq!(of(300, 101), (100, 350, 50));
        assert_eq!(of(300, 102), (100, 350, 51));
        // Nothing to observe: the run ends before an escape past 100 can be decided.
        assert!(!Observation::of(0, 150).measures());
        // 49 + 150 − 75 = 124: down to 100; from 50 on the first window after 100 counts.
        assert!(!Observation::of(49, 150).measures());
        assert!(Observation::of(50, 150).measures());
        assert_eq!(Observation::of(u32::MAX, 150).until % CHAOS_WINDOW, 0);
    }

    /// A start of a 300 + 150 revolution run (not settled) whose last chaotic window ended
    /// at `until`.
    fn run(until: u32) -> StartRecord {
        StartRecord::new(until, 300, 450, false)
    }

    #[test]
    fn a_start_escapes_when_its_chaos_ended_after_100_and_by_the_decision_point() {
        let o = Observation::of(300, 150);
        assert_eq!(o.until, 375);
        for (until, fate) in [
            (0, Fate::Outside),
            (75, Fate::Outside),
            (100, Fate::Outside),
            (125, Fate::Escaped(125)),
            (300, Fate::Escaped(300)),
            (375, Fate::Escaped(375)),
            (400, Fate::Censored(375)),
            (450, Fate::Censored(375)),
        ] {
            assert_eq!(run(until).fate(&o), fate, "chaotic until {until}");
        }
        // A start that settled at 150 ran to 300: decided up to 300 − 75 = 225.
        let settled = |until| StartRecord::new(until, 150, 300, false);
        assert_eq!(settled(125).fate(&o), Fate::Escaped(125));
        assert_eq!(settled(225).fate(&o), Fate::Escaped(225));
        assert_eq!(settled(250).fate(&o), Fate::Censored(225));
        // One that failed at revolution 200 left for good: decided by the failure, up to
        // the observation's end.
        let failed = |until| StartRecord::new(until, 300, 201, true);
        assert_eq!(failed(200).fate(&o), Fate::Escaped(200));
        assert_eq!(failed(100).fate(&o), Fate::Outside);
        assert_eq!(
            StartRecord::new(425, 300, 440, true).fate(&o),
            Fate::Censored(375)
        );
        // Observed only up to revolution 100 (a run that settled early and short): outside.
        let short = StartRecord::new(150, 50, 175, false);
        assert_eq!(short.decided_until(&o), 100);
        assert_eq!(short.fate(&o), Fate::Outside);
    }

    #[test]
    fn a_window_is_steady_a_late_escape_or_chaotic_late() {
        let o = Observation::of(300, 150);
        use WindowRegime::*;
        for (until, regime) in [
            (0, Steady),
            (225, Steady),
            // Escaped less than the lag (75) before the window began at 300: its window
            // holds the approach.
            (250, LateEscape { decided_from: 75 }),
            (300, LateEscape { decided_from: 75 }),
            // Escaped inside the window, by its decision point (450 − 75 = 375): its last
            // 75 revolutions, from 75 on in the window, decide its basin.
            (325, LateEscape { decided_from: 75 }),
            (375, LateEscape { decided_from: 75 }),
            (400, ChaosLate),
            (450, ChaosLate),
        ] {
            assert_eq!(run(until).regime(&o), regime, "chaotic until {until}");
        }
        // A failed start's window is its failure.
        assert_eq!(StartRecord::new(425, 300, 440, true).regime(&o), Steady);
        // A settled window from 150 to 300: decided from 225, its 75th revolution.
        assert_eq!(
            StartRecord::new(200, 150, 300, false).regime(&o),
            LateEscape { decided_from: 75 }
        );
        assert_eq!(StartRecord::new(75, 150, 300, false).regime(&o), Steady);
        assert_eq!(
            StartRecord::new(100, 150, 300, false).regime(&o),
            LateEscape { decided_from: 75 }
        );
        // A window that began before the lag had passed: any chaos spell is too recent.
        assert_eq!(
            StartRecord::new(50, 50, 200, false).regime(&Observation::of(50, 150)),
            LateEscape { decided_from: 75 }
        );
        // The window of a short transient (50 + 150): an escape at 75 is inside it, though
        // too early to count as an escape.
        let early = Observation::of(50, 150);
        let start = StartRecord::new(75, 50, 200, false);
        assert_eq!(start.regime(&early), LateEscape { decided_from: 75 });
        assert_eq!(start.fate(&early), Fate::Outside);
    }

    #[test]
    fn the_rate_is_the_grouped_exponential_maximum_likelihood_with_its_exact_interval() {
        let o = Observation {
            from: 100,
            until: 200,
            lag: 75,
        };
        // Escapes at 125, 150 and 200 (1, 2 and 4 windows at risk); two censored at 200
        // (4 windows each); one never chaotic after 100: k = 3 over n = 15 windows.
        let starts = [run(125), run(150), run(200), run(250), run(450), run(100)];
        let e = escape(&starts, &o).unwrap();
        assert_eq!((e.at_risk, e.escapes, e.windows), (5, 3, 15));
        assert_eq!(e.exposure_revs(), 375.0);
        // κ = −ln(1 − 3/15)/25; the Clopper–Pearson bounds of h from scipy:
        // beta.ppf(0.05, 3, 13) = 0.0568469, beta.ppf(0.95, 4, 12) = 0.4397844.
        assert!((e.rate - 0.008925742052568388).abs() < 1e-15, "{}", e.rate);
        assert!((e.lo - 0.002341064838989664).abs() < 1e-9, "{}", e.lo);
        assert!((e.hi - 0.023177345342979133).abs() < 1e-9, "{}", e.hi);
        assert!(e.transient());
        assert!((e.lifetime() * e.rate - 1.0).abs() < 1e-12);
        // The Kaplan–Meier curve: 5 at risk; one escape of 5 at 125, one of 4 at 150, none
        // at 175, one of 3 at 200.
        let curve: Vec<(u32, usize, usize)> = e
            .curve
            .iter()
            .map(|p| (p.rev, p.chaotic, p.escaped))
            .collect();
        assert_eq!(
            curve,
            [
                (100, 5, 0),
                (125, 4, 1),
                (150, 3, 1),
                (175, 3, 0),
                (200, 2, 1)
            ]
        );
        let survival: Vec<f64> = e.curve.iter().map(|p| p.survival).collect();
        let expected = [1.0, 0.8, 0.6, 0.6, 0.4];
        for (s, x) in survival.iter().zip(expected) {
            assert!((s - x).abs() < 1e-15, "{survival:?}");
        }
    }

    #[test]
    fn kaplan_meier_keeps_a_start_censored_early_only_while_it_is_observed() {
        let o = Observation {
            from: 100,
            until: 200,
            lag: 75,
        };
        // A settled start decided up to 150 (window 75–225), still chaotic then; two
        // starts escaping at 175 and 200 from full runs.
        let starts = [StartRecord::new(200, 75, 225, false), run(175), run(200)];
        let e = escape(&starts, &o).unwrap();
        assert_eq!(starts[0].fate(&o), Fate::Censored(150));
        let curve: Vec<(u32, usize, usize)> = e
            .curve
            .iter()
            .map(|p| (p.rev, p.chaotic, p.escaped))
            .collect();
        // After 150 only two are observed: one escapes of 2 at 175, one of 1 at 200.
        assert_eq!(
            curve,
            [
                (100, 3, 0),
                (125, 3, 0),
                (150, 3, 0),
                (175, 1, 1),
                (200, 0, 1)
            ]
        );
        assert!((e.curve[3].survival - 0.5).abs() < 1e-15);
        assert_eq!(e.curve[4].survival, 0.0);
        // Windows at risk: 2 (to 150) + 3 + 4.
        assert_eq!((e.escapes, e.windows), (2, 9));
    }

    #[test]
    fn without_an_escape_the_rate_is_bounded_and_every_window_escaping_only_bounded_below() {
        let o = Observation::of(300, 150);
        // Two starts chaotic to the end: 11 windows each (100 → 375).
        let e = escape(&[run(450), run(450), run(50)], &o).unwrap();
        assert_eq!((e.at_risk, e.escapes, e.windows), (2, 0, 22));
        assert!(!e.transient());
        assert_eq!((e.rate, e.lo), (0.0, 0.0));
        // Clopper–Pearson with no escape: h < 1 − 0.05^(1/n), κ < −ln 0.05 / (n W) — the
        // bound χ²₀.₉₅(2)/2S of a Poisson count with none seen.
        assert!(
            (e.hi - (-(0.05f64.ln())) / (22.0 * 25.0)).abs() < 1e-12,
            "{}",
            e.hi
        );
        assert!(e.lifetime().is_infinite());
        // Every start escaping in its first window: κ is bounded below only.
        let e = escape(&[run(125), run(125)], &o).unwrap();
        assert_eq!((e.escapes, e.windows), (2, 2));
        assert!(e.rate.is_infinite() && e.hi.is_infinite());
        // beta.ppf(0.05, 2, 1) = √0.05.
        assert!((e.lo - rate_of(0.05f64.sqrt())).abs() < 1e-12, "{}", e.lo);
        // Nothing chaotic after 100: nothing to measure; and no start at all.
        assert_eq!(escape(&[run(100), run(0)], &o), None);
        assert_eq!(escape(&[], &o), None);
        // An escape time off the window grid (a damaged file) still counts a whole window.
        let e = escape(&[run(110)], &o).unwrap();
        assert_eq!((e.escapes, e.windows), (1, 1));
    }

    #[test]
    fn an_instance_ran_to_its_window_end_or_through_its_failure() {
        assert_eq!(revs_run(80, 24, None), 104);
        assert_eq!(revs_run(300, 150, Some(7)), 8);
        assert_eq!(revs_run(300, 150, Some(u32::MAX)), u32::MAX);
    }
}

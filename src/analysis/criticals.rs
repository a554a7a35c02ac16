//! Critical speeds and their separation margins from an amplitude–speed curve, as API 684
//! (2nd ed., 2005, §2.5.3; the rules of API 617 8th ed., 2014, §2.6.2.10–11 and of API 610)
//! states them: each resonance peak, its half-power points, its amplification factor, and —
//! given an operating range — the separation margin it requires and the one it has. Defined
//! once, for the writer (criticals.csv), the Bode figure and the report.
//!
//! * A **peak** is a point of the curve that is the largest of its own half-power band: from
//!   it, walking to either side until the amplitude falls below 0.707 of the peak's, no point
//!   is higher (a bump on the flank of a larger peak is not a peak of its own). Points below
//!   [`MIN_PEAK_FRACTION`] of the curve's largest amplitude are not resonances but noise.
//! * **Half-power points** N1 < Nc < N2: where the amplitude crosses 0.707 (1/√2) of the
//!   peak, linearly interpolated between the two points that straddle it.
//! * **Amplification factor** AF = Nc / (N2 − N1).
//! * **Separation margin required** (API 617 §2.6.2.10): none where AF < 2.5 (critically
//!   damped); for a critical below the operating range SM = min(16, 17·(1 − 1/(AF − 1.5))) %
//!   of the minimum operating speed, above it SM = min(26, 10 + 17·(1 − 1/(AF − 1.5))) % of
//!   the maximum continuous speed.
//! * **Separation margin actual**: 100·(N_min − Nc)/N_min below the range,
//!   100·(Nc − N_max)/N_max above it; inside the range the (negative) distance to the nearer
//!   end, as a percentage of that end.
//!
//! A peak whose band runs past an end of the curve (a ramp that starts or stops on the
//! flank of a resonance) or that has no half-power crossing at all (too flat) gets no AF and
//! no verdict: it is reported as such ([`Band`]), never guessed.

/// The half-power ratio 1/√2 ≈ 0.707 of API 684's half-power bandwidth method.
pub const HALF_POWER: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// Below this AF a resonance is critically damped: no separation margin is required.
pub const AF_CRITICALLY_DAMPED: f64 = 2.5;
/// A peak below this fraction of the curve's largest amplitude is not reported.
pub const MIN_PEAK_FRACTION: f64 = 0.1;

/// Whether a peak's half-power band lies within the curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Band {
    /// Both half-power points found: AF and margins follow.
    Complete,
    /// The band runs past the lower (N1) or the upper (N2) end of the curve.
    PastLowEnd,
    PastHighEnd,
    /// No half-power crossing on either side: too flat to tell.
    Flat,
}

impl Band {
    /// Its name in criticals.csv's `band` column.
    pub fn name(self) -> &'static str {
        match self {
            Band::Complete => "complete",
            Band::PastLowEnd => "past_low_end",
            Band::PastHighEnd => "past_high_end",
            Band::Flat => "flat",
        }
    }
}

/// One resonance peak of a curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Critical {
    /// The peak's speed Nc [the curve's speed unit], amplitude and phase (NaN when the
    /// curve has none) at the point of largest amplitude.
    pub speed: f64,
    pub amp: f64,
    pub phase: f64,
    /// Half-power points (NaN where the band runs past the curve).
    pub n1: f64,
    pub n2: f64,
    pub band: Band,
}

impl Critical {
    /// AF = Nc / (N2 − N1), with a complete band.
    pub fn amplification(&self) -> Option<f64> {
        (self.band == Band::Complete).then(|| self.speed / (self.n2 - self.n1))
    }

    /// The separation margin against the operating range `(lo, hi)` (same unit as the
    /// speeds): required (with a complete band) and actual, in percent, and whether the
    /// actual margin meets the required one.
    pub fn margin(&self, range: (f64, f64)) -> Margin {
        let (lo, hi) = range;
        let actual = separation(self.speed, range);
        let required = self
            .amplification()
            .map(|af| required_margin(af, self.speed < lo));
        let required = if self.speed >= lo && self.speed <= hi {
            // Inside the range: only a critically damped mode may be there.
            self.amplification().map(|af| {
                if af < AF_CRITICALLY_DAMPED {
                    0.0
                } else {
                    f64::INFINITY
                }
            })
        } else {
            required
        };
        Margin {
            required,
            actual,
            passes: required.map(|r| actual >= r || r == 0.0),
        }
    }
}

/// A critical's separation margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margin {
    /// Required [%]: 0 for a critically damped mode, ∞ for a lightly damped one inside the
    /// range (no margin suffices); `None` without an AF.
    pub required: Option<f64>,
    /// Actual [%]: negative inside the range.
    pub actual: f64,
    /// `None` without an AF.
    pub passes: Option<bool>,
}

/// The required separation margin [%] of a mode with amplification factor `af` below
/// (`below`) or above the operating range (API 617 §2.6.2.10, API 684 §2.5.3).
pub fn required_margin(af: f64, below: bool) -> f64 {
    if af < AF_CRITICALLY_DAMPED {
        return 0.0;
    }
    let shape = 17.0 * (1.0 - 1.0 / (af - 1.5));
    if below {
        shape.min(16.0)
    } else {
        (10.0 + shape).min(26.0)
    }
}

/// The actual separation [%] of a critical at `nc` from the operating range `(lo, hi)`:
/// relative to the minimum operating speed below it, (lo − nc)/lo; to the maximum above it,
/// (nc − hi)/hi; negative inside it, the distance to the nearer end. One expression gives
/// all three: below the range (nc − lo)/lo is the negative one of the two, above it
/// (hi − nc)/hi, inside both are positive.
pub fn separation(nc: f64, (lo, hi): (f64, f64)) -> f64 {
    -100.0 * ((nc - lo) / lo).min((hi - nc) / hi)
}

/// The resonance peaks of the curve `amp(speed)` (any order of speeds; points with a NaN
/// speed or amplitude are left out), in increasing speed; `phase` gives each point's phase
/// (or is empty).
pub fn criticals(speed: &[f64], amp: &[f64], phase: &[f64]) -> Vec<Critical> {
    let mut points: Vec<(f64, f64, f64)> = (0..speed.len().min(amp.len()))
        .filter(|&i| speed[i].is_finite() && amp[i].is_finite())
        .map(|i| (speed[i], amp[i], phase.get(i).copied().unwrap_or(f64::NAN)))
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let largest = points.iter().map(|p| p.1).fold(0.0, f64::max);
    let mut out = Vec::new();
    for i in 0..points.len() {
        let (s, a, ph) = points[i];
        if a <= 0.0 || a < MIN_PEAK_FRACTION * largest {
            continue;
        }
        // A plateau's first point only; a point no higher than its left neighbour is not
        // the peak.
        if i > 0 && points[i - 1].1 >= a {
            continue;
        }
        let half = HALF_POWER * a;
        let low = crossing(&points, i, half, a, false);
        let high = crossing(&points, i, half, a, true);
        let (Some(low), Some(high)) = (low, high) else {
            continue; // a higher point within the band: the flank of another peak
        };
        let band = match (low.is_finite(), high.is_finite()) {
            (true, true) => Band::Complete,
            (false, true) => Band::PastLowEnd,
            (true, false) => Band::PastHighEnd,
            (false, false) => Band::Flat,
        };
        out.push(Critical {
            speed: s,
            amp: a,
            phase: ph,
            n1: low,
            n2: high,
            band,
        });
    }
    out
}

/// From point `i` (amplitude `peak`) towards higher (`up`) or lower speeds: the speed where
/// the amplitude first falls below `half`, interpolated linearly; NaN if the curve ends
/// first; `None` if a point higher than the peak comes first (not a peak of its own).
fn crossing(points: &[(f64, f64, f64)], i: usize, half: f64, peak: f64, up: bool) -> Option<f64> {
    let mut j = i;
    loop {
        let next = if up {
            (j + 1 < points.len()).then(|| j + 1)
        } else {
            j.checked_sub(1)
        };
        let Some(k) = next else {
            return Some(f64::NAN);
        };
        let (sk, ak, _) = points[k];
        if ak > peak {
            return None;
        }
        if ak < half {
            let (sj, aj, _) = points[j];
            return Some(sj + (half - aj) * (sk - sj) / (ak - aj));
        }
        j = k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A single-degree-of-freedom resonance |H| = 1/√((1 − r²)² + (2ζr)²), r = ω/ωn: its
    /// half-power bandwidth is 2ζωn to first order, so AF ≈ 1/(2ζ) (API 684's Q).
    fn sdof(omega_n: f64, zeta: f64, speeds: &[f64]) -> Vec<f64> {
        speeds
            .iter()
            .map(|&w| {
                let r = w / omega_n;
                1.0 / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt()
            })
            .collect()
    }

    #[test]
    fn a_single_resonance_has_the_amplification_factor_of_its_damping() {
        let speeds: Vec<f64> = (0..=2000).map(|k| 500.0 + k as f64 * 0.5).collect();
        for zeta in [0.02, 0.05, 0.1] {
            let amps = sdof(1000.0, zeta, &speeds);
            let found = criticals(&speeds, &amps, &[]);
            assert_eq!(found.len(), 1, "ζ = {zeta}: {found:?}");
            let c = found[0];
            assert_eq!(c.band, Band::Complete);
            // The peak of |H| is at ωn√(1 − 2ζ²).
            let peak = 1000.0 * (1.0 - 2.0 * zeta * zeta).sqrt();
            assert!((c.speed - peak).abs() <= 0.5, "{} against {peak}", c.speed);
            let af = c.amplification().unwrap();
            let q = 1.0 / (2.0 * zeta);
            assert!(
                (af - q).abs() / q < 0.03,
                "ζ = {zeta}: AF {af} against Q {q}"
            );
            assert!(c.phase.is_nan());
        }
    }

    #[test]
    fn the_required_margin_follows_the_af_rule_and_its_caps() {
        // AF < 2.5: none; AF = 2.5: 17·(1 − 1/1) = 0 below, 10 above.
        assert_eq!(required_margin(2.4, true), 0.0);
        assert_eq!(required_margin(2.5, true), 0.0);
        assert_eq!(required_margin(2.5, false), 10.0);
        // AF = 3.5: 17·(1 − 1/2) = 8.5 below, 18.5 above.
        assert!((required_margin(3.5, true) - 8.5).abs() < 1e-12);
        assert!((required_margin(3.5, false) - 18.5).abs() < 1e-12);
        // Large AF: the caps, 16 below and 26 above.
        assert_eq!(required_margin(100.0, true), 16.0);
        assert_eq!(required_margin(100.0, false), 26.0);
        // The cap is where 17·(1 − 1/(AF − 1.5)) = 16: AF = 18.5.
        assert!(required_margin(18.4, true) < 16.0);
        assert_eq!(required_margin(18.6, true), 16.0);
    }

    #[test]
    fn the_actual_margin_is_relative_to_the_nearer_end_of_the_range() {
        let range = (1000.0, 1500.0);
        assert!((separation(900.0, range) - 10.0).abs() < 1e-12);
        assert!((separation(1800.0, range) - 20.0).abs() < 1e-12);
        assert!((separation(1050.0, range) + 5.0).abs() < 1e-12);
        assert!((separation(1425.0, range) + 5.0).abs() < 1e-12);
        // A peak at 900 with AF 3.5 needs 8.5 %: it has 10 %, passes; at 950 it has 5 %.
        let c = |speed: f64| Critical {
            speed,
            amp: 1.0,
            phase: f64::NAN,
            n1: speed - speed / 7.0,
            n2: speed + speed / 7.0,
            band: Band::Complete,
        };
        let m = c(900.0).margin(range);
        assert!((m.required.unwrap() - 8.5).abs() < 1e-9 && m.passes == Some(true));
        assert_eq!(c(950.0).margin(range).passes, Some(false));
        // Inside the range a lightly damped mode fails whatever its distance.
        let inside = c(1200.0).margin(range);
        assert_eq!(inside.passes, Some(false));
        assert_eq!(inside.required, Some(f64::INFINITY));
        // Inside the range a critically damped mode (AF < 2.5) passes: AF 2.0 (band ±250)
        // needs nothing; at exactly AF 2.5 (band ±200) the mode is no longer critically
        // damped and fails.
        let damped = |half_band: f64| Critical {
            n1: 1000.0 - half_band,
            n2: 1000.0 + half_band,
            ..c(1000.0)
        };
        let af2 = damped(250.0).margin((900.0, 1100.0));
        assert_eq!((af2.required, af2.passes), (Some(0.0), Some(true)));
        let af25 = damped(200.0).margin((900.0, 1100.0));
        assert_eq!(damped(200.0).amplification(), Some(2.5));
        assert_eq!(
            (af25.required, af25.passes),
            (Some(f64::INFINITY), Some(false))
        );
        // Without a band there is no verdict.
        let mut open = c(900.0);
        open.band = Band::PastLowEnd;
        assert_eq!(open.margin(range).passes, None);
    }

    #[test]
    fn a_bump_below_a_tenth_of_the_largest_peak_and_points_without_values_are_not_peaks() {
        let speeds: Vec<f64> = (1..=9).map(|k| 100.0 * k as f64).collect();
        let curve = |bump: f64| vec![0.1, bump, 0.1, 1.0, 5.0, 10.0, 5.0, 1.0, 0.1];
        // A bump of 5 % of the largest peak, with a band of its own, is left out …
        let small = criticals(&speeds, &curve(0.5), &[]);
        assert_eq!(small.len(), 1);
        assert_eq!(small[0].speed, 600.0);
        // … one of exactly 10 % is kept.
        let tenth = criticals(&speeds, &curve(1.0), &[]);
        let at: Vec<f64> = tenth.iter().map(|c| c.speed).collect();
        assert_eq!(at, [200.0, 600.0]);
        assert_eq!(tenth[0].band, Band::Complete);
        // A failed point (NaN amplitude, or NaN speed) is not part of the curve: the peak
        // and its band are those of the curve without it.
        let mut with_gaps = speeds.clone();
        let mut amps = curve(0.1);
        with_gaps.extend([650.0, f64::NAN]);
        amps.extend([f64::NAN, 3.0]);
        let key = |c: &Critical| (c.speed, c.amp, c.n1, c.n2, c.band);
        let gapped = criticals(&with_gaps, &amps, &[]);
        let whole = criticals(&speeds, &curve(0.1), &[]);
        assert_eq!(
            gapped.iter().map(key).collect::<Vec<_>>(),
            whole.iter().map(key).collect::<Vec<_>>()
        );
        assert_eq!(gapped.len(), 1);
        assert!(gapped[0].n2.is_finite());
    }

    #[test]
    fn a_peak_at_the_curves_end_or_on_a_flank_is_reported_as_such() {
        // The curve starts at 980, within the resonance's band (ωn 1000, ζ 0.05: about
        // 950–1050): the peak's lower half-power point lies before the curve.
        let late: Vec<f64> = (0..=300).map(|k| 980.0 + k as f64).collect();
        let amps = sdof(1000.0, 0.05, &late);
        let found = criticals(&late, &amps, &[]);
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].band, Band::PastLowEnd);
        assert!(found[0].n1.is_nan() && found[0].n2 > found[0].speed);
        assert_eq!(found[0].amplification(), None);
        let names = [
            Band::Complete,
            Band::PastLowEnd,
            Band::PastHighEnd,
            Band::Flat,
        ]
        .map(Band::name);
        assert_eq!(names, ["complete", "past_low_end", "past_high_end", "flat"]);
        // The same curve from 900 holds its whole band.
        let speeds: Vec<f64> = (0..=400).map(|k| 900.0 + k as f64).collect();
        let amps = sdof(1000.0, 0.05, &speeds);
        let found = criticals(&speeds, &amps, &[]);
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].band, Band::Complete);
        // Two resonances, and a bump on the first one's flank that is no peak: 1000 and
        // 1250, each its own band; the bump at 1060 lies within the first one's band.
        let mut two: Vec<f64> = sdof(1000.0, 0.02, &speeds)
            .iter()
            .zip(sdof(1250.0, 0.02, &speeds))
            .map(|(a, b)| a + b)
            .collect();
        two[160] *= 1.1; // 1060 rad/s, above its neighbours
        let found = criticals(&speeds, &two, &[]);
        let at: Vec<f64> = found.iter().map(|c| c.speed).collect();
        assert_eq!(found.len(), 2, "{at:?}");
        assert!(
            (at[0] - 1000.0).abs() <= 1.0 && (at[1] - 1250.0).abs() <= 1.0,
            "{at:?}"
        );
        // A flat curve: one peak at the plateau's start, no crossing.
        let flat = criticals(&[1.0, 2.0, 3.0], &[1.0, 1.0, 0.9], &[]);
        assert_eq!(flat.len(), 1);
        assert_eq!(flat[0].band, Band::Flat);
        // Half-power points interpolated: the triangle 0 → 1 → 0 over 0..2 is at 0.707 at
        // speeds 0.707 and 2 − 0.707.
        let tri = criticals(&[0.0, 1.0, 2.0], &[0.0, 1.0, 0.0], &[5.0, 6.0, 7.0]);
        assert!((tri[0].n1 - HALF_POWER).abs() < 1e-12);
        assert!((tri[0].n2 - (2.0 - HALF_POWER)).abs() < 1e-12);
        assert_eq!(tri[0].phase, 6.0);
        // Slopes other than ±1: 0 → 2 over 0..1, 2 → 0 over 1..3: the half-power level √2 is
        // crossed at √2/2 on the way up and at 3 − √2 on the way down.
        let lop = criticals(&[0.0, 1.0, 3.0], &[0.0, 2.0, 0.0], &[]);
        assert!(
            (lop[0].n1 - 2f64.sqrt() / 2.0).abs() < 1e-12,
            "{}",
            lop[0].n1
        );
        assert!(
            (lop[0].n2 - (3.0 - 2f64.sqrt())).abs() < 1e-12,
            "{}",
            lop[0].n2
        );
    }
}

//! One-sided amplitude spectra (Hann window) and their peak lists.

use rustfft::{FftPlanner, num_complex::Complex};
use serde::{Deserialize, Serialize};

/// A one-sided amplitude spectrum of a uniformly sampled signal.
#[derive(Clone, Debug)]
pub struct Spectrum {
    /// Bin spacing [Hz].
    pub resolution_hz: f64,
    /// Amplitude per bin (same unit as the signal); bin k is at k·resolution_hz.
    pub amplitude: Vec<f64>,
}

/// One spectral line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// Frequency [Hz], refined by parabolic interpolation between bins.
    pub freq_hz: f64,
    /// Frequency in orders of the rotation frequency (1 = 1X).
    pub order: f64,
    /// Amplitude of the peak bin.
    pub amp_um: f64,
}

/// The Hann-windowed one-sided amplitude spectrum of `signal` sampled every `dt` seconds.
/// The mean is removed first; a sine of amplitude A at a bin centre reads A.
pub fn amplitude_spectrum(signal: &[f64], dt: f64) -> Spectrum {
    let n = signal.len();
    if n < 4 {
        return Spectrum {
            resolution_hz: 0.0,
            amplitude: Vec::new(),
        };
    }
    let mean = signal.iter().sum::<f64>() / n as f64;
    let window: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n as f64).cos())
        .collect();
    let gain: f64 = window.iter().sum();
    let mut buffer: Vec<Complex<f64>> = signal
        .iter()
        .zip(&window)
        .map(|(x, w)| Complex::new((x - mean) * w, 0.0))
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buffer);
    let amplitude = buffer[..n / 2 + 1]
        .iter()
        .enumerate()
        .map(|(k, z)| {
            let one_sided = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                1.0
            } else {
                2.0
            };
            one_sided * z.norm() / gain
        })
        .collect();
    Spectrum {
        resolution_hz: 1.0 / (n as f64 * dt),
        amplitude,
    }
}

impl Spectrum {
    /// Local maxima above `floor` × the largest bin, strongest first, at most `max_peaks`.
    /// `rotation_hz` converts frequencies to orders.
    pub fn peaks(&self, rotation_hz: f64, floor: f64, max_peaks: usize) -> Vec<Peak> {
        let a = &self.amplitude;
        if a.len() < 3 {
            return Vec::new();
        }
        let top = a[1..].iter().fold(0.0f64, |m, &x| m.max(x));
        let mut peaks: Vec<Peak> = (1..a.len() - 1)
            // Amplitudes are ≥ 0, so a bin above its left neighbour is above zero.
            .filter(|&k| a[k] > a[k - 1] && a[k] >= a[k + 1] && a[k] > floor * top)
            .map(|k| {
                // Parabolic interpolation of the peak position on the amplitude.
                let (l, c, r) = (a[k - 1], a[k], a[k + 1]);
                let denom = l - 2.0 * c + r;
                let shift = if denom != 0.0 {
                    0.5 * (l - r) / denom
                } else {
                    0.0
                };
                let freq_hz = (k as f64 + shift.clamp(-0.5, 0.5)) * self.resolution_hz;
                Peak {
                    freq_hz,
                    order: freq_hz / rotation_hz,
                    amp_um: c,
                }
            })
            .collect();
        peaks.sort_by(|x, y| y.amp_um.total_cmp(&x.amp_um));
        peaks.truncate(max_peaks);
        peaks
    }

    /// The largest amplitude within `±tolerance_hz` of `freq_hz` (0 if outside the band).
    pub fn amplitude_near(&self, freq_hz: f64, tolerance_hz: f64) -> f64 {
        if self.resolution_hz <= 0.0 {
            return 0.0;
        }
        let lo = ((freq_hz - tolerance_hz) / self.resolution_hz)
            .floor()
            .max(0.0) as usize;
        let hi = ((freq_hz + tolerance_hz) / self.resolution_hz).ceil() as usize;
        self.amplitude
            .iter()
            .take(hi + 1)
            .skip(lo)
            .fold(0.0, |m, &x| m.max(x))
    }
}

/// The strongest lines of a disk series sampled `samples_per_rev` times per revolution, in
/// orders of the rotation frequency, and the amplitudes at chosen orders.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrderLines {
    /// (order, amplitude µm) of the strongest lines, strongest first.
    pub strongest: Vec<(f64, f64)>,
    /// Amplitude [µm] within one bin of each requested order.
    pub at_orders: Vec<f64>,
}

/// Order analysis of one series (Hann window, mean removed).
pub fn order_lines(
    series: &[f64],
    samples_per_rev: u32,
    orders: &[f64],
    strongest: usize,
) -> OrderLines {
    // With dt = 1/samples_per_rev revolutions, frequencies come out in orders directly.
    let s = amplitude_spectrum(series, 1.0 / samples_per_rev as f64);
    let peaks = s.peaks(1.0, PEAK_FLOOR, strongest);
    OrderLines {
        strongest: peaks.iter().map(|p| (p.order, p.amp_um)).collect(),
        at_orders: orders
            .iter()
            .map(|&o| s.amplitude_near(o, s.resolution_hz))
            .collect(),
    }
}

/// Lines below this fraction of the strongest are not listed.
pub const PEAK_FLOOR: f64 = 1e-3;

/// The full spectrum of an orbit: the Hann-windowed spectrum of the complex signal
/// z = x + i·y (means removed), split into forward and backward whirl. A component
/// A·e^{+iΩt} whirls forward — in the x → y sense, the rotor's spin (docs/model.md §1) — and
/// reads A in `forward` at Ω; one A·e^{−iΩt} whirls backward and reads A in `backward`. An
/// orbit x = a cos Ωt, y = b sin Ωt is (a+b)/2 forward and (a−b)/2 backward; a straight line
/// is half of its amplitude each way.
#[derive(Clone, Debug)]
pub struct FullSpectrum {
    /// Bin spacing [Hz] (orders when sampled per revolution).
    pub resolution_hz: f64,
    /// Amplitude of the forward component at bin k (k·resolution), k = 0 … n/2.
    pub forward: Vec<f64>,
    /// Amplitude of the backward component at bin k (−k·resolution), k = 0 … n/2.
    pub backward: Vec<f64>,
}

/// [`FullSpectrum`] of the orbit (`x`, `y`) sampled every `dt`.
pub fn full_spectrum(x: &[f64], y: &[f64], dt: f64) -> FullSpectrum {
    let n = x.len().min(y.len());
    if n < 4 {
        return FullSpectrum {
            resolution_hz: 0.0,
            forward: Vec::new(),
            backward: Vec::new(),
        };
    }
    let mean = |s: &[f64]| s[..n].iter().sum::<f64>() / n as f64;
    let (mx, my) = (mean(x), mean(y));
    let window: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n as f64).cos())
        .collect();
    let gain: f64 = window.iter().sum();
    let mut buffer: Vec<Complex<f64>> = (0..n)
        .map(|i| Complex::new((x[i] - mx) * window[i], (y[i] - my) * window[i]))
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buffer);
    let half = n / 2;
    // Bin k holds e^{+2πikj/n}, bin n − k e^{−2πikj/n}.
    let forward = (0..=half).map(|k| buffer[k].norm() / gain).collect();
    let backward = (0..=half)
        .map(|k| buffer[(n - k) % n].norm() / gain)
        .collect();
    FullSpectrum {
        resolution_hz: 1.0 / (n as f64 * dt),
        forward,
        backward,
    }
}

impl FullSpectrum {
    /// The largest forward and backward amplitudes within one bin of `freq` (0 outside).
    pub fn near(&self, freq: f64) -> (f64, f64) {
        if self.resolution_hz <= 0.0 {
            return (0.0, 0.0);
        }
        let k = freq / self.resolution_hz;
        let (lo, hi) = (
            (k - 1.0).floor().max(0.0) as usize,
            (k + 1.0).ceil() as usize,
        );
        let top = |a: &[f64]| {
            a.iter()
                .take(hi + 1)
                .skip(lo)
                .fold(0.0f64, |m, &v| m.max(v))
        };
        (top(&self.forward), top(&self.backward))
    }

    /// The strongest forward and backward lines (DC excluded): what [`whirl`] judges.
    pub fn strongest(&self) -> (f64, f64) {
        let top = |a: &[f64]| a.iter().skip(1).fold(0.0f64, |m, &v| m.max(v));
        (top(&self.forward), top(&self.backward))
    }
}

/// The whirl direction of a response.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Whirl {
    Forward,
    Backward,
    /// Neither component dominates: a nearly straight-line orbit.
    Mixed,
}

impl Whirl {
    /// Its name in instances.csv's and runup.csv's `whirl` column.
    pub fn name(self) -> &'static str {
        match self {
            Whirl::Forward => "forward",
            Whirl::Backward => "backward",
            Whirl::Mixed => "mixed",
        }
    }
}

/// A component dominates when it is this many times the other.
pub const WHIRL_DOMINANCE: f64 = 1.25;

/// The whirl of a response by its dominant component: `forward` and `backward` amplitudes
/// (of the 1X, or of the strongest lines); `None` when both are zero or either is NaN.
pub fn whirl(forward: f64, backward: f64) -> Option<Whirl> {
    if forward.is_nan() || backward.is_nan() || (forward <= 0.0 && backward <= 0.0) {
        return None;
    }
    Some(if forward > WHIRL_DOMINANCE * backward {
        Whirl::Forward
    } else if backward > WHIRL_DOMINANCE * forward {
        Whirl::Backward
    } else {
        Whirl::Mixed
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// `n` samples at `dt` of a + Σ A sin(2π f t + p).
    fn signal(n: usize, dt: f64, mean: f64, lines: &[(f64, f64, f64)]) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                mean + lines
                    .iter()
                    .map(|(a, f, p)| a * (TAU * f * t + p).sin())
                    .sum::<f64>()
            })
            .collect()
    }

    #[test]
    fn a_sine_at_a_bin_centre_reads_its_amplitude_and_hann_leaks_half_beside_it() {
        // 256 samples at 1 ms: 3.90625 Hz bins; 50 Hz is not a bin centre, 62.5 Hz is bin 16.
        let (n, dt) = (256, 1e-3);
        let s = amplitude_spectrum(&signal(n, dt, 4.0, &[(3.0, 62.5, 0.7)]), dt);
        assert!((s.resolution_hz - 3.90625).abs() < 1e-12);
        assert_eq!(s.amplitude.len(), n / 2 + 1);
        assert!((s.amplitude[16] - 3.0).abs() < 1e-9, "{}", s.amplitude[16]);
        assert!((s.amplitude[15] - 1.5).abs() < 1e-9);
        assert!((s.amplitude[17] - 1.5).abs() < 1e-9);
        // The mean is removed: nothing at DC, nothing far from the line.
        assert!(s.amplitude[0] < 1e-9, "{}", s.amplitude[0]);
        assert!(s.amplitude[40] < 1e-9);
    }

    /// `revs` revolutions of `spr` samples of x = a cos(kφ + p), y = b sin(kφ + p), plus an
    /// offset: an ellipse whirling forward (b > 0) or backward (b < 0) at order k.
    fn ellipse(a: f64, b: f64, k: f64, spr: usize, revs: usize) -> (Vec<f64>, Vec<f64>) {
        (0..spr * revs)
            .map(|i| {
                let phi = TAU * i as f64 / spr as f64;
                (
                    3.0 + a * (k * phi + 0.3).cos(),
                    -1.0 + b * (k * phi + 0.3).sin(),
                )
            })
            .unzip()
    }

    #[test]
    fn the_full_spectrum_tells_forward_backward_and_elliptical_whirl_apart() {
        let (spr, revs) = (32, 16);
        let dt = 1.0 / spr as f64; // frequencies in orders
        // A forward circle of 10 µm at 1X: 10 forward, nothing backward.
        let (x, y) = ellipse(10.0, 10.0, 1.0, spr, revs);
        let s = full_spectrum(&x, &y, dt);
        let (f, b) = s.near(1.0);
        assert!((f - 10.0).abs() < 1e-9 && b < 1e-9, "{f} {b}");
        assert_eq!(whirl(f, b), Some(Whirl::Forward));
        // A backward circle at 1X.
        let (x, y) = ellipse(10.0, -10.0, 1.0, spr, revs);
        let (f, b) = full_spectrum(&x, &y, dt).near(1.0);
        assert!(f < 1e-9 && (b - 10.0).abs() < 1e-9, "{f} {b}");
        assert_eq!(whirl(f, b), Some(Whirl::Backward));
        // An ellipse a = 12, b = 4: (a+b)/2 = 8 forward, (a−b)/2 = 4 backward (ratio 2).
        let (x, y) = ellipse(12.0, 4.0, 1.0, spr, revs);
        let (f, b) = full_spectrum(&x, &y, dt).near(1.0);
        assert!((f - 8.0).abs() < 1e-9 && (b - 4.0).abs() < 1e-9, "{f} {b}");
        assert_eq!(whirl(f, b), Some(Whirl::Forward));
        // A straight line (b = 0): half each way, mixed; a 2X backward ellipse sits at 2.
        let (x, y) = ellipse(6.0, 0.0, 1.0, spr, revs);
        let (f, b) = full_spectrum(&x, &y, dt).near(1.0);
        assert!((f - 3.0).abs() < 1e-9 && (b - 3.0).abs() < 1e-9);
        assert_eq!(whirl(f, b), Some(Whirl::Mixed));
        let (x, y) = ellipse(4.0, -2.0, 2.0, spr, revs);
        let s = full_spectrum(&x, &y, dt);
        assert!(
            (s.backward[2 * revs] - 3.0).abs() < 1e-9 && (s.forward[2 * revs] - 1.0).abs() < 1e-9
        );
        assert_eq!(s.strongest(), (s.forward[2 * revs], s.backward[2 * revs]));
        // The dominance threshold, both ways, and nothing to judge.
        assert_eq!(whirl(1.26, 1.0), Some(Whirl::Forward));
        assert_eq!(whirl(1.24, 1.0), Some(Whirl::Mixed));
        // Exactly 1.25 times the other is not yet dominant, either way.
        assert_eq!(whirl(1.25, 1.0), Some(Whirl::Mixed));
        assert_eq!(whirl(1.0, 1.25), Some(Whirl::Mixed));
        assert_eq!(whirl(1.0, 1.26), Some(Whirl::Backward));
        assert_eq!(whirl(0.0, 0.0), None);
        let names = [Whirl::Forward, Whirl::Backward, Whirl::Mixed].map(Whirl::name);
        assert_eq!(names, ["forward", "backward", "mixed"]);
        assert_eq!(whirl(f64::NAN, 1.0), None);
    }

    #[test]
    fn the_full_spectrum_is_hann_windowed_and_needs_four_samples() {
        // A forward circle of 1 µm at 10.5 bins of a 256-sample record, between two bins:
        // Hann reads 8/(3π) of it in the nearest bins (its scalloping loss) and keeps the
        // leakage below 1e-4 of it 20 bins away, and below 1e-3 in the backward half away
        // from DC (the removed mean, 0.03 of a non-integer number of turns, sits in bins
        // 0 and ±1; an unwindowed or inverted-window record leaks 1e-2 there).
        let n = 256;
        let (x, y): (Vec<f64>, Vec<f64>) = (0..n)
            .map(|i| {
                let phi = TAU * 10.5 * i as f64 / n as f64;
                (phi.cos(), phi.sin())
            })
            .unzip();
        let s = full_spectrum(&x, &y, 1.0 / n as f64);
        let scalloped = 8.0 / (3.0 * std::f64::consts::PI);
        assert!(
            (s.forward[10] - scalloped).abs() < 1e-3,
            "{}",
            s.forward[10]
        );
        assert!(s.forward[30..].iter().all(|&a| a < 1e-4));
        let leak = s.backward[3..].iter().fold(0.0f64, |m, &a| m.max(a));
        assert!(leak < 1e-3, "{leak}");
        // Three samples are too few to judge; four give bins 0, 1 and 2.
        assert!(full_spectrum(&x[..3], &y[..3], 1.0).forward.is_empty());
        assert!(full_spectrum(&x[..2], &y[..2], 1.0).forward.is_empty());
        assert_eq!(full_spectrum(&x[..4], &y[..4], 1.0).forward.len(), 3);
    }

    #[test]
    fn the_nyquist_and_dc_bins_are_not_doubled() {
        // cos at Nyquist (±1 alternating) of amplitude 2: the Hann gain halves nothing there
        // but the one-sided doubling must not apply.
        let n = 64;
        let x: Vec<f64> = (0..n)
            .map(|i| if i % 2 == 0 { 2.0 } else { -2.0 })
            .collect();
        let s = amplitude_spectrum(&x, 1.0);
        assert!(
            (s.amplitude[n / 2] - 2.0).abs() < 1e-9,
            "{}",
            s.amplitude[n / 2]
        );
        // An odd length has no Nyquist bin: the last bin is doubled like the others.
        let (m, dt) = (65, 1.0 / 65.0);
        let s = amplitude_spectrum(&signal(m, dt, 0.0, &[(1.0, 10.0, 0.0)]), dt);
        assert_eq!(s.amplitude.len(), m / 2 + 1);
        assert!((s.amplitude[10] - 1.0).abs() < 1e-9);
        assert!((s.resolution_hz - 1.0).abs() < 1e-12);
        // Too short to analyse; four samples are the shortest record (DC, one bin,
        // Nyquist): ±1 alternating reads 1 at Nyquist, as the long record reads 2 for ±2.
        assert!(
            amplitude_spectrum(&[1.0, 2.0, 3.0], 1.0)
                .amplitude
                .is_empty()
        );
        let four = amplitude_spectrum(&[1.0, -1.0, 1.0, -1.0], 1.0);
        assert_eq!(four.amplitude.len(), 3);
        assert!(
            (four.amplitude[2] - 1.0).abs() < 1e-12,
            "{:?}",
            four.amplitude
        );
    }

    #[test]
    fn peaks_are_strongest_first_refined_between_bins_and_floored() {
        let (n, dt) = (512, 1e-3);
        // 1.953125 Hz bins; a strong line off a bin centre and two weak ones.
        let x = signal(
            n,
            dt,
            0.0,
            &[(5.0, 100.3, 0.0), (1.0, 250.0, 1.0), (0.004, 400.0, 0.0)],
        );
        let s = amplitude_spectrum(&x, dt);
        let p = s.peaks(50.0, 1e-2, 8);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(
            (p[0].freq_hz - 100.3).abs() < 0.2 * s.resolution_hz,
            "{p:?}"
        );
        assert!((p[0].order - p[0].freq_hz / 50.0).abs() < 1e-12);
        assert!(
            (p[1].freq_hz - 250.0).abs() < 0.2 * s.resolution_hz,
            "{p:?}"
        );
        assert!(p[0].amp_um > p[1].amp_um);
        assert!((p[1].amp_um - 1.0).abs() < 0.05);
        // A lower floor lets the weak line in; the cap keeps the strongest.
        assert_eq!(s.peaks(50.0, 1e-4, 8).len(), 3);
        assert_eq!(s.peaks(50.0, 1e-4, 1), vec![p[0].clone()]);
        // A flat spectrum has no peaks.
        let flat = Spectrum {
            resolution_hz: 1.0,
            amplitude: vec![0.0; 10],
        };
        assert!(flat.peaks(1.0, 0.0, 4).is_empty());
        // Three bins are the fewest with a peak (DC, the line, Nyquist): at bin 1, parabola
        // through (0.5, 2, 1): shift 0.5·(0.5 − 1)/(0.5 − 4 + 1) = 0.1 bin. Fewer have none.
        let three = |amplitude: Vec<f64>| Spectrum {
            resolution_hz: 10.0,
            amplitude,
        };
        let p = three(vec![0.5, 2.0, 1.0]).peaks(10.0, 0.0, 4);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(
            (p[0].freq_hz - 11.0).abs() < 1e-12 && p[0].amp_um == 2.0,
            "{p:?}"
        );
        assert!(three(vec![0.5, 2.0]).peaks(10.0, 0.0, 4).is_empty());
        assert!(three(Vec::new()).peaks(10.0, 0.0, 4).is_empty());
        // A plateau is one peak, at its first bin; a line exactly at the floor is out.
        let plateau = three(vec![1.0, 2.0, 2.0, 1.0]).peaks(10.0, 0.0, 4);
        assert_eq!(plateau.len(), 1, "{plateau:?}");
        assert_eq!(plateau[0].amp_um, 2.0);
        let at_floor = three(vec![0.0, 2.0, 0.0, 1.0, 0.0]).peaks(10.0, 0.5, 4);
        assert_eq!(at_floor.len(), 1, "{at_floor:?}");
        assert_eq!(
            three(vec![0.0, 2.0, 0.0, 1.0, 0.0])
                .peaks(10.0, 0.499, 4)
                .len(),
            2
        );
    }

    #[test]
    fn amplitude_near_takes_the_largest_bin_in_the_band() {
        let s = Spectrum {
            resolution_hz: 2.0,
            amplitude: vec![9.0, 1.0, 4.0, 2.0, 3.0, 8.0],
        };
        // 6 ± 2 Hz: bins 2..=4.
        assert_eq!(s.amplitude_near(6.0, 2.0), 4.0);
        // 7 ± 1 Hz: bins 3..=4.
        assert_eq!(s.amplitude_near(7.0, 1.0), 3.0);
        // The band is widened to whole bins: 2 ± 0.5 Hz reaches bins 0..=2, 2 ± 0 bin 1.
        assert_eq!(s.amplitude_near(2.0, 0.5), 9.0);
        assert_eq!(s.amplitude_near(2.0, 0.0), 1.0);
        assert_eq!(s.amplitude_near(100.0, 1.0), 0.0);
        let empty = Spectrum {
            resolution_hz: 0.0,
            amplitude: Vec::new(),
        };
        assert_eq!(empty.amplitude_near(1.0, 1.0), 0.0);
    }

    #[test]
    fn order_lines_come_out_in_orders() {
        // 64 samples a revolution over 16 revolutions: 1X of 20 µm and 0.5X of 6 µm.
        let per_rev = 64;
        let dt = 1.0 / per_rev as f64;
        let x = signal(16 * per_rev, dt, 3.0, &[(20.0, 1.0, 0.2), (6.0, 0.5, 0.0)]);
        let o = order_lines(&x, per_rev as u32, &[1.0, 0.5, 2.0], 3);
        assert_eq!(o.strongest.len(), 2, "{o:?}");
        assert!((o.strongest[0].0 - 1.0).abs() < 1e-9 && (o.strongest[0].1 - 20.0).abs() < 1e-9);
        assert!((o.strongest[1].0 - 0.5).abs() < 1e-9 && (o.strongest[1].1 - 6.0).abs() < 1e-9);
        assert!((o.at_orders[0] - 20.0).abs() < 1e-9);
        assert!((o.at_orders[1] - 6.0).abs() < 1e-9);
        assert!(o.at_orders[2] < 1e-9);
    }
}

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
            .filter(|&k| a[k] > a[k - 1] && a[k] >= a[k + 1] && a[k] > floor * top && a[k] > 0.0)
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

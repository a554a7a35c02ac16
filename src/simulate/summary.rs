//! A run's steady window: its amplitudes, spectra and rub statistics (the sweeps'
//! observables, analysis::observe, over the window's samples), and the files `simulate`
//! writes.

use super::Run;
use crate::analysis::observe::{Extremes, POINCARE_COLUMNS, RubContact};
use crate::analysis::spectrum::PEAK_FLOOR;
use crate::analysis::{Peak, Spectrum, amplitude_spectrum};
use crate::model::Params;
use crate::vocab::{Column, long_name_map, unit_map};
use serde::Serialize;
use std::f64::consts::TAU;

/// The columns of series.csv: disk and stator deviations from static, the rub distance from
/// its centre and the rub normal force, at every output sample.
pub const SERIES_CSV: [Column; 7] = [
    Column::new("t_s", "s"),
    Column::new("x_um", "µm"),
    Column::new("y_um", "µm"),
    Column::new("xc_um", "µm"),
    Column::new("yc_um", "µm"),
    Column::new("r_um", "µm"),
    Column::new("rub_force_n", "N"),
];
/// The columns of spectrum.csv: one-sided Hann amplitude spectra of the steady window.
pub const SPECTRUM_CSV: [Column; 4] = [
    Column::new("freq_hz", "Hz"),
    Column::new("order", ""),
    Column::new("amp_x_um", "µm"),
    Column::new("amp_y_um", "µm"),
];

/// What the summary reports about the steady window.
#[derive(Clone, Debug, Serialize)]
pub struct SteadySummary {
    pub p2p_x_um: f64,
    pub p2p_y_um: f64,
    pub peaks_x: Vec<Peak>,
    pub peaks_y: Vec<Peak>,
    pub rub_contact_fraction: f64,
    pub max_rub_force_n: f64,
    pub r_max_um: f64,
    pub samples_in_window: usize,
    pub spectrum_resolution_hz: f64,
}

/// Lines reported per spectrum.
pub const MAX_PEAKS: usize = 16;

impl Run {
    /// Index of the first sample inside the steady window.
    pub fn steady_start(&self) -> usize {
        let t0 = self.config.steady_from - 1e-9 * self.sample_dt;
        self.series.t_s.partition_point(|&t| t < t0)
    }

    /// Amplitudes, spectra and rub statistics over the steady window.
    pub fn steady_summary(&self) -> SteadySummary {
        self.summary_with(&self.steady_spectra())
    }

    /// Amplitude spectra of disk x and y over the steady window.
    pub fn steady_spectra(&self) -> [Spectrum; 2] {
        let from = self.steady_start();
        let s = &self.series;
        [&s.x_um, &s.y_um].map(|v| amplitude_spectrum(&v[from.min(v.len())..], self.sample_dt))
    }

    /// [`Run::steady_summary`] with the window's spectra already computed.
    fn summary_with(&self, [spectrum_x, spectrum_y]: &[Spectrum; 2]) -> SteadySummary {
        let s = &self.series;
        let from = self.steady_start();
        let window = |v: &Vec<f64>| v[from.min(v.len())..].to_vec();
        let (x, y, r) = (window(&s.x_um), window(&s.y_um), window(&s.r_um));
        let rotation_hz = self.config.speed / TAU;
        // The observables of the sweeps (analysis::observe), over the window's samples.
        let (delta, kr) = (self.coeffs.delta, self.coeffs.kr);
        let mut extremes = Extremes::new();
        let mut contact = RubContact::new();
        for k in 0..x.len() {
            extremes.record(x[k], y[k], r[k]);
            contact.record(r[k], delta, kr);
        }
        let p2p = |lo: f64, hi: f64| if x.is_empty() { 0.0 } else { hi - lo };
        SteadySummary {
            p2p_x_um: p2p(extremes.x_min, extremes.x_max),
            p2p_y_um: p2p(extremes.y_min, extremes.y_max),
            peaks_x: spectrum_x.peaks(rotation_hz, PEAK_FLOOR, MAX_PEAKS),
            peaks_y: spectrum_y.peaks(rotation_hz, PEAK_FLOOR, MAX_PEAKS),
            rub_contact_fraction: if x.is_empty() {
                0.0
            } else {
                contact.steps as f64 / x.len() as f64
            },
            max_rub_force_n: contact.force_max,
            r_max_um: extremes.r_max,
            samples_in_window: x.len(),
            spectrum_resolution_hz: spectrum_x.resolution_hz,
        }
    }
}

/// Writes a run's files into `dir` (which exists): series.csv, spectrum.csv, poincare.csv,
/// summary.json, each atomically; returns the steady summary it wrote.
pub fn write_outputs(
    run: &Run,
    p: &Params,
    preset: &str,
    wall_s: f64,
    dir: &std::path::Path,
) -> anyhow::Result<SteadySummary> {
    use crate::io::{csv_columns, write_atomic, write_json_atomic};
    use serde_json::json;
    let spectra = run.steady_spectra();
    let summary = run.summary_with(&spectra);
    let s = &run.series;
    write_atomic(
        &dir.join("series.csv"),
        csv_columns(
            &SERIES_CSV,
            &[
                &s.t_s,
                &s.x_um,
                &s.y_um,
                &s.xc_um,
                &s.yc_um,
                &s.r_um,
                &s.rub_force_n,
            ],
        )
        .as_bytes(),
    )?;
    let [sx, sy] = &spectra;
    let speed = run.config.speed;
    let rotation_hz = speed / TAU;
    let freq: Vec<f64> = (0..sx.amplitude.len())
        .map(|k| k as f64 * sx.resolution_hz)
        .collect();
    let order: Vec<f64> = freq.iter().map(|f| f / rotation_hz).collect();
    write_atomic(
        &dir.join("spectrum.csv"),
        csv_columns(
            &SPECTRUM_CSV,
            &[&freq, &order, &sx.amplitude, &sy.amplitude],
        )
        .as_bytes(),
    )?;
    let column = |i: usize| -> Vec<f64> { run.poincare.iter().map(|pt| pt[i]).collect() };
    write_atomic(
        &dir.join("poincare.csv"),
        csv_columns(
            &POINCARE_COLUMNS,
            &[&column(0), &column(1), &column(2), &column(3)],
        )
        .as_bytes(),
    )?;
    let st = run.equilibrium.summary();
    let report = json!({
        "program_version": env!("CARGO_PKG_VERSION"),
        "status": run.status,
        "speed_rad_s": speed,
        "rpm": speed * 60.0 / TAU,
        "rotation_hz": rotation_hz,
        "ball_pass_hz": p.ball_pass_order() * rotation_hz,
        "ball_pass_order": p.ball_pass_order(),
        "t_end_s": run.config.t_end,
        "steady_from_s": run.config.steady_from,
        "sample_dt_s": run.sample_dt,
        "samples_in_window": summary.samples_in_window,
        "spectrum_resolution_hz": summary.spectrum_resolution_hz,
        "p2p_x_um": summary.p2p_x_um,
        "p2p_y_um": summary.p2p_y_um,
        "peaks_x": summary.peaks_x,
        "peaks_y": summary.peaks_y,
        "rub_contact_fraction": summary.rub_contact_fraction,
        "max_rub_force_n": summary.max_rub_force_n,
        "r_max_um": summary.r_max_um,
        "poincare_points": run.poincare.len(),
        "static_disk_y_um": st.disk_y_um,
        "static_equilibrium": st,
        "integrator": run.stats,
        "units": {
            "series.csv": unit_map(&SERIES_CSV),
            "spectrum.csv": unit_map(&SPECTRUM_CSV),
            "poincare.csv": unit_map(&POINCARE_COLUMNS),
        },
        "long_names": {
            "series.csv": long_name_map(&SERIES_CSV),
            "spectrum.csv": long_name_map(&SPECTRUM_CSV),
            "poincare.csv": long_name_map(&POINCARE_COLUMNS),
        },
        "wall_time_s": wall_s,
        "preset": preset,
        "params": p,
    });
    write_json_atomic(&dir.join("summary.json"), &report)?;
    Ok(summary)
}

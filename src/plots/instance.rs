//! One instance's figure — waveform, spectrum and Poincaré map (paper Figs. 3, 4, 7) — of a
//! sweep's instance or of a `simulate` directory, and a `simulate` directory's other figures.

use super::draw::{self, Curve, Figure, Panel};
use super::grid::Grid;
use super::sweeps::order_markers;
use super::{Kind, MAX_ORDER, TABLE_LIMIT, runup};
use crate::analysis::amplitude_spectrum;
use crate::analysis::spectrum::{full_spectrum, whirl};
use crate::results::table::Table;
use anyhow::{Context, Result, bail};
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

/// The data of one instance's figure: series in seconds, spectrum, Poincaré points.
pub struct InstanceData {
    pub title: String,
    pub t_s: Vec<f64>,
    pub x_um: Vec<f64>,
    pub y_um: Vec<f64>,
    pub sample_dt: f64,
    pub rotation_hz: f64,
    pub ball_pass_order: f64,
    pub poincare: Vec<[f64; 2]>,
}

/// Waveform, spectrum and Poincaré map side by side.
pub fn instance_figure(d: &InstanceData, stem: &Path) -> Result<Vec<PathBuf>> {
    let sx = amplitude_spectrum(&d.x_um, d.sample_dt);
    let sy = amplitude_spectrum(&d.y_um, d.sample_dt);
    // Up to 6X, or past 3·BN when the ball passage is strong at low speed.
    let max_hz = MAX_ORDER.max(3.3 * d.ball_pass_order) * d.rotation_hz;
    let spectrum = |s: &crate::analysis::Spectrum| -> Vec<(f64, f64)> {
        s.amplitude
            .iter()
            .enumerate()
            .map(|(k, &a)| (k as f64 * s.resolution_hz, a))
            .filter(|p| p.0 <= max_hz)
            .collect()
    };
    let markers = order_markers(d.ball_pass_order)
        .into_iter()
        .map(|(o, l)| (o * d.rotation_hz, l))
        .collect();
    let figure_panels = [
        Panel {
            title: "time waveform".into(),
            x_label: "time [s]".into(),
            y_label: "displacement from static [µm]".into(),
            curves: vec![
                Curve {
                    label: "x".into(),
                    points: d.t_s.iter().copied().zip(d.x_um.iter().copied()).collect(),
                },
                Curve {
                    label: "y".into(),
                    points: d.t_s.iter().copied().zip(d.y_um.iter().copied()).collect(),
                },
            ],
            scatter: false,
            stacked: false,
            shaded: vec![],
            markers: vec![],
        },
        Panel {
            title: "amplitude spectrum (Hann)".into(),
            x_label: "frequency [Hz]".into(),
            y_label: "amplitude [µm]".into(),
            curves: vec![
                Curve {
                    label: "x".into(),
                    points: spectrum(&sx),
                },
                Curve {
                    label: "y".into(),
                    points: spectrum(&sy),
                },
            ],
            scatter: false,
            stacked: false,
            shaded: vec![],
            markers,
        },
        Panel {
            title: "Poincaré map (once per revolution)".into(),
            x_label: "x [µm]".into(),
            y_label: "y [µm]".into(),
            curves: vec![Curve {
                label: String::new(),
                points: d.poincare.iter().map(|p| (p[0], p[1])).collect(),
            }],
            scatter: true,
            stacked: false,
            shaded: vec![],
            markers: vec![],
        },
    ];
    draw::render(stem, Figure::Panels(&d.title, &figure_panels))
}

/// The full spectrum of an instance's orbit (spectrum::full_spectrum of x + i·y), over
/// −MAX_ORDER…+MAX_ORDER orders: forward whirl to the right, backward to the left, with the
/// forward and backward 1X and the whirl of the strongest lines in the title.
pub fn full_spectrum_figure(d: &InstanceData, stem: &Path) -> Result<Vec<PathBuf>> {
    let s = full_spectrum(&d.x_um, &d.y_um, d.sample_dt);
    let lines: Vec<(f64, f64)> = super::sweeps::signed_lines(&s)
        .into_iter()
        .map(|(f, a)| (f / d.rotation_hz, a))
        .filter(|p| p.0.abs() <= MAX_ORDER)
        .collect();
    // DC (no whirl) is drawn with neither side.
    let side = |forward: bool| -> Vec<(f64, f64)> {
        lines
            .iter()
            .copied()
            .filter(|p| if forward { p.0 > 0.0 } else { p.0 < 0.0 })
            .collect()
    };
    let (fwd, bwd) = s.near(d.rotation_hz);
    let (top_f, top_b) = s.strongest();
    let verdict = whirl(top_f, top_b).map_or("—", |w| w.name());
    let markers = draw::both_ways(
        &order_markers(d.ball_pass_order)
            .into_iter()
            .filter(|(o, _)| *o <= MAX_ORDER)
            .collect::<Vec<_>>(),
    );
    let panel = Panel {
        title: format!(
            "full spectrum of x + i·y: 1X forward {fwd:.3} µm, backward {bwd:.3} µm; whirl {verdict}"
        ),
        x_label: "order (negative: backward whirl, against the rotation)".into(),
        y_label: "amplitude [µm]".into(),
        curves: vec![
            Curve {
                label: "forward".into(),
                points: side(true),
            },
            Curve {
                label: "backward".into(),
                points: side(false),
            },
        ],
        scatter: false,
        stacked: false,
        shaded: vec![],
        markers,
    };
    draw::render(stem, Figure::Panels(&d.title, &[panel]))
}

/// The instance figure of a `rotorsweep simulate` directory (series.csv, poincare.csv,
/// summary.json), over its steady window.
pub fn plot_simulation(dir: &Path, kinds: &[Kind]) -> Result<Vec<PathBuf>> {
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("summary.json"))
            .with_context(|| format!("{} has no summary.json", dir.display()))?,
    )
    .with_context(|| format!("{}/summary.json is not a simulate summary", dir.display()))?;
    let number = |k: &str| {
        summary[k]
            .as_f64()
            .with_context(|| format!("{}/summary.json lacks {k}", dir.display()))
    };
    if summary.get("ramp").is_some() {
        let plots = dir.join(crate::results::PLOTS);
        std::fs::create_dir_all(&plots)?;
        return runup::simulation_ramp(dir, &plots, kinds);
    }
    let steady = number("steady_from_s")?;
    let series = Table::read(&dir.join("series.csv"), TABLE_LIMIT)?;
    let (t, x, y) = (
        series.numbers("t_s")?,
        series.numbers("x_um")?,
        series.numbers("y_um")?,
    );
    let steady_rows: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= steady - 1e-12).collect();
    let section = Table::read(&dir.join("poincare.csv"), TABLE_LIMIT)?;
    let (px, py) = (section.numbers("x_um")?, section.numbers("y_um")?);
    let poincare = (0..px.len()).map(|k| [px[k], py[k]]).collect();
    let plots = dir.join(crate::results::PLOTS);
    std::fs::create_dir_all(&plots)?;
    let params = &summary["params"];
    let data = InstanceData {
        title: format!(
            "{:.1} rad/s ({:.0} rpm), kt {:e}, kr {:e} N/m, gravity {}, friction sign {}",
            number("speed_rad_s")?,
            number("rpm")?,
            params["ktRH"].as_f64().unwrap_or(f64::NAN),
            params["kr"].as_f64().unwrap_or(f64::NAN),
            if params["gravity"].as_bool().unwrap_or(true) {
                "on"
            } else {
                "off"
            },
            params["friction_sign"]
        ),
        t_s: steady_rows.iter().map(|&k| t[k]).collect(),
        x_um: steady_rows.iter().map(|&k| x[k]).collect(),
        y_um: steady_rows.iter().map(|&k| y[k]).collect(),
        sample_dt: number("sample_dt_s")?,
        rotation_hz: number("rotation_hz")?,
        ball_pass_order: number("ball_pass_order")?,
        poincare,
    };
    let mut files = Vec::new();
    if kinds.contains(&Kind::Instance) {
        files.extend(instance_figure(&data, &plots.join("instance"))?);
    }
    if kinds.contains(&Kind::Fullspectrum) {
        files.extend(full_spectrum_figure(&data, &plots.join("fullspectrum"))?);
    }
    if kinds.contains(&Kind::Orbit) {
        let p: crate::model::Params = serde_json::from_value(params.clone())
            .with_context(|| format!("{}/summary.json: its params do not parse", dir.display()))?;
        let speed = number("speed_rad_s")?;
        let per_rev = (TAU / speed / data.sample_dt).round().max(1.0) as usize;
        files.extend(runup::simulation_orbit(
            &plots, &data.x_um, &data.y_um, per_rev, &p, speed,
        )?);
    }
    Ok(files)
}

pub(super) fn instance(g: &Grid, dir: &Path, index: usize) -> Result<Vec<PathBuf>> {
    let data = instance_data(g, index)?;
    instance_figure(&data, &dir.join(format!("instance_{index}")))
}

/// One instance's full spectrum figure (`--kind fullspectrum`); refused for an instance
/// that failed, whose series stops where it diverged (its 1X would read 0 µm where
/// instances.csv says nan).
pub(super) fn full(g: &Grid, dir: &Path, index: usize) -> Result<Vec<PathBuf>> {
    if let Ok(status) = g.r.cell(index, "status")
        && status != crate::vocab::Status::Ok.name()
    {
        let at = g.r.cell(index, "fail_rev").unwrap_or("");
        bail!(
            "--kind fullspectrum --instance {index}: the instance {} at revolution {at} (instances.csv status {status}); it has no steady window to take a full spectrum of",
            if status == "diverged" {
                "diverged"
            } else {
                "went non-finite"
            }
        );
    }
    let data = instance_data(g, index)?;
    full_spectrum_figure(&data, &dir.join(format!("fullspectrum_{index}")))
}

/// The series, spectrum inputs and section of instance `index` of a sweep.
fn instance_data(g: &Grid, index: usize) -> Result<InstanceData> {
    let r = g.r;
    if index as u64 >= r.plan.count {
        bail!(
            "--instance {index}: the sweep has {} instances (0..{})",
            r.plan.count,
            r.plan.count - 1
        );
    }
    let integ = r.plan.integration;
    let series = r
        .series_of(index)
        .context("instance: the sweep stored no series (set [outputs] series = true)")?;
    let speed = r.plan.speed(index as u64);
    let rev_s = TAU / speed;
    let dt = rev_s / integ.series_per_rev as f64;
    // The instance's own window: it began at its settled_rev (transient_revs unless it
    // settled earlier).
    let window_start: f64 = match r.cell(index, "settled_rev") {
        Ok("") | Err(_) => integ.transient_revs as f64,
        Ok(cell) => cell.parse().with_context(|| {
            format!("instances.csv, index {index}: settled_rev {cell:?} is not a revolution")
        })?,
    };
    let t0 = window_start * rev_s;
    let data = InstanceData {
        title: format!(
            "Instance {index}: {} — {}, window from revolution {window_start}",
            r.plan.describe(index as u64),
            r.cell(index, "class").unwrap_or("")
        ),
        t_s: (0..series.len())
            .map(|k| t0 + (k + 1) as f64 * dt)
            .collect(),
        x_um: series.iter().map(|s| s[0]).collect(),
        y_um: series.iter().map(|s| s[1]).collect(),
        sample_dt: dt,
        rotation_hz: speed / TAU,
        ball_pass_order: r.plan.ball_pass_order(),
        poincare: crate::analysis::classify::positions(&r.poincare_of(index)),
    };
    Ok(data)
}

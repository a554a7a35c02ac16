//! The figures of a sweep over parameters: amplitude–speed curves, cascades, bifurcation
//! diagrams (with a continuation's branches and jumps) and class / λ maps.

use super::draw::{self, Cascade, Curve, Figure, Map, Panel};
use super::grid::{Grid, axis_label, map_axis};
use super::multistability::start_axes;
use super::{MAX_CURVES, MAX_FIGURES, MAX_ORDER, short};
use crate::analysis::amplitude_spectrum;
use crate::plan::AxisKind;
use crate::results::Results;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// The shaft zone boundaries of ISO 7919-3 (analysis::zones) as curves over `speeds`
/// [rad/s], drawn at x = `x_of(speed)` and scaled by `scale` (1 for peak-to-peak, ½ for a
/// 1X amplitude): the zone band of an amplitude figure.
pub(super) fn zone_curves(speeds: &[f64], x_of: impl Fn(f64) -> f64, scale: f64) -> Vec<Curve> {
    let (lo, hi) = speeds
        .iter()
        .filter(|s| s.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| {
            (a.min(s), b.max(s))
        });
    if !(lo.is_finite() && hi > lo) {
        return Vec::new();
    }
    let at: Vec<f64> = (0..=64).map(|k| lo + (hi - lo) * k as f64 / 64.0).collect();
    ["A/B", "B/C", "C/D"]
        .iter()
        .enumerate()
        .map(|(z, name)| Curve {
            label: format!("ISO 7919-3 zone {name}"),
            points: at
                .iter()
                .map(|&w| {
                    (
                        x_of(w),
                        scale * crate::analysis::zones::shaft_boundaries(w)[z],
                    )
                })
                .collect(),
        })
        .collect()
}

pub(super) fn amplitude(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
    let sp = g.speed_axis()?;
    let speed = &g.r.plan.axes[sp];
    let (cx, cy) = (g.column("p2p_x_um")?, g.column("p2p_y_um")?);
    let combos = g.spread(&[sp], MAX_CURVES, "amplitude curves");
    let curves = |col: usize| -> Vec<Curve> {
        combos
            .iter()
            .map(|c| Curve {
                label: g.label(c, &[sp]),
                points: (0..speed.values.len())
                    .map(|i| {
                        let mut at = c.clone();
                        at[sp] = i;
                        (speed.values[i], g.r.value(g.index(&at), col))
                    })
                    .collect(),
            })
            .collect()
    };
    let unit = if speed.name == "speed_rpm" {
        "rev/min"
    } else {
        "rad/s"
    };
    let x_label = format!("rotor speed [{unit}]");
    // With [assessment]: the shaft zones' boundaries (S_p-p against speed).
    let to_rad_s = if speed.name == "speed_rpm" {
        std::f64::consts::TAU / 60.0
    } else {
        1.0
    };
    let zones = if g.r.plan.assessment.is_some() {
        let rad_s: Vec<f64> = speed.values.iter().map(|v| v * to_rad_s).collect();
        zone_curves(&rad_s, |w| w / to_rad_s, 1.0)
    } else {
        Vec::new()
    };
    let with_zones = |mut c: Vec<Curve>| {
        c.extend(zones.iter().cloned());
        c
    };
    let figure_panels = [
        Panel {
            title: "disk x, horizontal".into(),
            x_label: x_label.clone(),
            y_label: "peak-to-peak [µm]".into(),
            curves: with_zones(curves(cx)),
            scatter: false,
            stacked: false,
            shaded: vec![],
            markers: vec![],
        },
        Panel {
            title: "disk y, vertical".into(),
            x_label,
            y_label: "peak-to-peak [µm]".into(),
            curves: with_zones(curves(cy)),
            scatter: false,
            stacked: false,
            shaded: vec![],
            markers: vec![],
        },
    ];
    let title = "Vibration amplitude against rotor speed (steady state, deviation from static)";
    draw::render(
        &dir.join("amplitude"),
        Figure::Panels(title, &figure_panels),
    )
}

/// The full spectrum of a stored disk series (x + i·y), in signed orders (negative:
/// backward whirl), increasing.
pub(super) fn series_full_spectrum(
    series: &[[f64; 2]],
    samples_per_rev: u32,
) -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = series.iter().map(|s| s[0]).collect();
    let y: Vec<f64> = series.iter().map(|s| s[1]).collect();
    let s = crate::analysis::spectrum::full_spectrum(&x, &y, 1.0 / samples_per_rev as f64);
    signed_lines(&s).into_iter().unzip()
}

/// The lines of a full spectrum at signed frequencies (backward whirl negative, DC once),
/// increasing: what the full-spectrum figures draw.
pub(super) fn signed_lines(s: &crate::analysis::spectrum::FullSpectrum) -> Vec<(f64, f64)> {
    let mut lines: Vec<(f64, f64)> = s
        .backward
        .iter()
        .enumerate()
        .skip(1)
        .map(|(k, &a)| (-(k as f64) * s.resolution_hz, a))
        .chain(
            s.forward
                .iter()
                .enumerate()
                .map(|(k, &a)| (k as f64 * s.resolution_hz, a)),
        )
        .collect();
    lines.sort_by(|a, b| a.0.total_cmp(&b.0));
    lines
}

/// The amplitude figure as panels, one per value of axis `panel` (as the paper's Fig. 5 has
/// one per support stiffness): in each, the disk x p2p against speed, one curve per value of
/// the other axes, with the panel's value in its title.
pub(super) fn amplitude_panels(
    g: &Grid,
    dir: &Path,
    panel: usize,
    stem: &str,
) -> Result<Vec<PathBuf>> {
    let sp = g.speed_axis()?;
    let speed = &g.r.plan.axes[sp];
    let axis = &g.r.plan.axes[panel];
    let cx = g.column("p2p_x_um")?;
    let panels: Vec<Panel> = (0..axis.values.len())
        .map(|v| {
            let curves = g
                .spread(&[sp, panel], MAX_CURVES, "amplitude curves")
                .iter()
                .map(|c| {
                    let mut at = c.clone();
                    at[panel] = v;
                    Curve {
                        label: g.label(c, &[sp, panel]),
                        points: (0..speed.values.len())
                            .map(|i| {
                                at[sp] = i;
                                (speed.values[i], g.r.value(g.index(&at), cx))
                            })
                            .collect(),
                    }
                })
                .collect();
            Panel {
                title: format!("{} = {}", axis.name, short(axis.values[v])),
                x_label: "rotor speed [rad/s]".into(),
                y_label: "disk x peak-to-peak [µm]".into(),
                curves,
                scatter: false,
                stacked: false,
                shaded: vec![],
                markers: vec![],
            }
        })
        .collect();
    let title = format!(
        "Vibration amplitude against rotor speed, one panel per {} (steady state)",
        axis.name
    );
    draw::render(&dir.join(stem), Figure::Panels(&title, &panels))
}

/// The disk x spectrum of a stored series, in orders.
pub(super) fn series_spectrum(
    series: &[[f64; 2]],
    samples_per_rev: u32,
    axis: usize,
) -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = series.iter().map(|s| s[axis]).collect();
    let s = amplitude_spectrum(&x, 1.0 / samples_per_rev as f64);
    let orders = (0..s.amplitude.len())
        .map(|k| k as f64 * s.resolution_hz)
        .collect();
    (orders, s.amplitude)
}

/// The orders marked on spectra: 0.5X … 3X, and BN, 2BN of a rotor with a ball bearing
/// (`bn` NaN without one).
pub(super) fn order_markers(bn: f64) -> Vec<(f64, String)> {
    let mut markers = vec![
        (0.5, "0.5X".into()),
        (1.0, "1X".into()),
        (2.0, "2X".into()),
        (3.0, "3X".into()),
    ];
    if bn.is_finite() {
        markers.extend([(bn, "BN".into()), (2.0 * bn, "2BN".into())]);
    }
    markers
}

pub(super) fn cascade(g: &Grid, dir: &Path, full: bool) -> Result<Vec<PathBuf>> {
    let spr = g.r.plan.integration.series_per_rev;
    if spr == 0 {
        bail!("cascade: the sweep stored no series (set [outputs] series = true)");
    }
    let sp = g.speed_axis()?;
    let speed = &g.r.plan.axes[sp];
    let status = g.column("status")?;
    let mut files = Vec::new();
    for c in &g.spread(&[sp], MAX_FIGURES, "cascade figures") {
        let spectra = (0..speed.values.len())
            .filter_map(|i| {
                let mut at = c.clone();
                at[sp] = i;
                let k = g.index(&at);
                if g.r.instances.rows[k][status] != "ok" {
                    return None;
                }
                let series = g.r.series_of(k)?;
                let (orders, amps) = if full {
                    series_full_spectrum(&series, spr)
                } else {
                    series_spectrum(&series, spr, 0)
                };
                Some((speed.si(i), orders, amps))
            })
            .collect();
        let what = if full {
            "Full-spectrum cascade of the disk orbit (x + i·y)"
        } else {
            "Cascade of the disk x response"
        };
        let figure = Cascade {
            title: g.titled(what, c, &[sp]),
            spectra,
            max_order: MAX_ORDER,
            markers: order_markers(g.r.plan.ball_pass_order()),
            hz: false,
            full,
        };
        let stem = if full { "cascade_full" } else { "cascade" };
        files.extend(draw::render(
            &dir.join(format!("{stem}{}", g.slug(c, &[sp]))),
            Figure::Cascade(&figure),
        )?);
    }
    Ok(files)
}

pub(super) fn bifurcation(g: &Grid, dir: &Path, axis: usize) -> Result<Vec<PathBuf>> {
    let a = &g.r.plan.axes[axis];
    // With a continuation the two branches are overlaid (the branch axis is not a figure
    // of its own) and its jumps marked.
    let branch =
        g.r.plan
            .axes
            .iter()
            .position(|x| x.kind == AxisKind::Branch);
    // Every start of a point (offsets, samples) lands in one cloud; branches apart.
    let mut free = start_axes(g);
    free.push(axis);
    let jumps = hysteresis_rows(g.r)?;
    let mut files = Vec::new();
    for c in &g.spread(&free, MAX_FIGURES, "bifurcation figures") {
        let branches: Vec<(usize, String)> = match branch {
            Some(b) => g.r.plan.axes[b]
                .values
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    (
                        i,
                        format!("{} branch", if *v == 0.0 { "up" } else { "down" }),
                    )
                })
                .collect(),
            None => vec![(0, String::new())],
        };
        let mut curves = Vec::new();
        let block = g.r.plan.point_block() as usize;
        let branches_n = branch.map_or(1, |b| g.shape[b]);
        for (bi, label) in branches {
            let mut points = Vec::new();
            for i in 0..a.values.len() {
                let mut at = c.clone();
                at[axis] = i;
                let first = g.index(&at);
                // The starts of the point with this branch (the branch axis is the last).
                for k in (first..first + block).filter(|k| (k - first) % branches_n == bi) {
                    for q in g.r.poincare_of(k) {
                        points.push((a.values[i], q[0]));
                    }
                }
            }
            curves.push(Curve { label, points });
        }
        let label = g.label(c, &free);
        let markers = jumps
            .iter()
            .filter(|(others, _, _)| *others == label)
            .flat_map(|(_, from, to)| [(*from, "jump".to_string()), (*to, String::new())])
            .collect();
        let panel = [Panel {
            title: label,
            x_label: axis_label(g.r, axis, false),
            y_label: "Poincaré x of the disk [µm]".into(),
            curves,
            scatter: true,
            stacked: false,
            shaded: vec![],
            markers,
        }];
        let title = if branch.is_some() {
            "Bifurcation diagram: once-per-revolution disk x, continuation up and down (jumps marked)"
        } else {
            "Bifurcation diagram: once-per-revolution disk x"
        };
        files.extend(draw::render(
            &dir.join(format!("bifurcation{}", g.slug(c, &free))),
            Figure::Panels(title, &panel),
        )?);
    }
    Ok(files)
}

/// The jumps of hysteresis.csv: (the other axes' label as [`Grid::label`] writes it, from,
/// to), empty without a continuation.
fn hysteresis_rows(r: &Results) -> Result<Vec<(String, f64, f64)>> {
    let Some(table) = &r.hysteresis else {
        return Ok(Vec::new());
    };
    let walked = crate::results::columns::axis_column(
        &r.plan.axes[r
            .plan
            .continuation
            .context("hysteresis.csv without a continuation")?]
        .name,
    );
    let from = table.column(&format!("from_{walked}"))?;
    let to = table.column(&format!("to_{walked}"))?;
    Ok((0..table.rows.len())
        .map(|k| {
            // The other axes, labelled by their names as Grid::label writes them.
            let label = table.header[..from]
                .iter()
                .enumerate()
                .filter_map(|(c, column)| {
                    r.plan
                        .axes
                        .iter()
                        .find(|a| crate::results::columns::axis_column(&a.name) == *column)
                        .filter(|a| a.values.len() > 1)
                        .map(|a| format!("{}={}", a.name, short(table.value(k, c))))
                })
                .collect::<Vec<_>>()
                .join(", ");
            (label, table.value(k, from), table.value(k, to))
        })
        .collect())
}

pub(super) fn map(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
    let free: Vec<usize> = (0..g.shape.len())
        .filter(|&k| g.shape[k] > 1 && g.r.plan.axes[k].kind.is_parameter())
        .take(2)
        .collect();
    if free.len() < 2 {
        bail!("map: needs two swept axes with more than one value");
    }
    let (ax, ay) = (free[0], free[1]);
    let (cc, cl) = (g.column("class")?, g.column("lyapunov_per_rev")?);
    let (x, x_label) = map_axis(g.r, ax);
    let (y, y_label) = map_axis(g.r, ay);
    let mut files = Vec::new();
    for c in &g.spread(&free, MAX_FIGURES, "map figures") {
        let refined = g.column("refined").ok();
        let mut classes = Vec::new();
        let mut lambda = Vec::new();
        let mut filled = Vec::new();
        for j in 0..y.len() {
            for i in 0..x.len() {
                let mut at = c.clone();
                at[ax] = i;
                at[ay] = j;
                let k = g.index(&at);
                classes.push(g.r.instances.rows[k][cc].clone());
                lambda.push(g.r.value(k, cl));
                filled.push(refined.is_some_and(|r| g.r.instances.rows[k][r] == "filled"));
            }
        }
        let figure = Map {
            title: g.titled("Chaos map", c, &free),
            x_label: x_label.clone(),
            y_label: y_label.clone(),
            x: x.clone(),
            y: y.clone(),
            classes,
            lambda,
            filled,
        };
        files.extend(draw::render(
            &dir.join(format!("map{}", g.slug(c, &free))),
            Figure::Map(&figure),
        )?);
    }
    Ok(files)
}

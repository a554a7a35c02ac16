//! Figures from a results directory (or a `simulate` directory), without recomputing the
//! dynamics: amplitude–speed curves, cascades, bifurcation diagrams, chaos maps, and the
//! waveform/spectrum/Poincaré view of one instance. PNG and SVG, in `DIR/plots/`.

pub mod draw;
mod runup;

use crate::analysis::amplitude_spectrum;
use crate::results::Results;
use crate::results::table::Table;
use crate::spec::AxisKind;
use anyhow::{Context, Result, bail};
use draw::{Cascade, Curve, Figure, Map, Panel};
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

/// The figure kinds of `rotorsweep plot --kind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    /// Peak-to-peak against speed, one curve per value of the other axes (paper Fig. 5).
    Amplitude,
    /// Spectra against speed, a waterfall (paper Figs. 6 and 10); needs the series.
    Cascade,
    /// Poincaré x against the speed (or another swept axis).
    Bifurcation,
    /// Class and Lyapunov exponent over two swept axes.
    Map,
    /// One instance: waveform, spectrum and Poincaré map (paper Figs. 3, 4, 7).
    Instance,
    /// The attractor each start reaches, over its initial offsets, per parameter point.
    Basins,
    /// Basin fractions of the attractors (largest first, stacked) against the first axis.
    Fractions,
    /// The number of coexisting attractors over two parameter axes.
    Multistability,
    /// A ramp's waterfall of the disk x against speed, in orders and in Hz; needs the series.
    Runup,
    /// A ramp's 1X amplitude and phase against speed, one curve per ramp rate.
    Bode,
    /// A ramp's 1X vector against speed.
    Polar,
    /// x–y orbits at chosen speeds (`--speeds`), with the rub clearance; needs the series.
    Orbit,
}

/// At most this many figures per kind (one per combination of the other axes).
const MAX_FIGURES: usize = 8;
/// The largest table of a `simulate` directory read [bytes].
const TABLE_LIMIT: u64 = 4 << 30;
/// At most this many curves in one amplitude figure.
const MAX_CURVES: usize = 12;
/// Orders shown in spectra and cascades.
const MAX_ORDER: f64 = 6.0;

fn short(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&x.abs()) {
        format!("{}", (x * 1e4).round() / 1e4)
    } else {
        format!("{x:.3e}")
            .replace(".000e", "e")
            .replace("00e", "e")
            .replace("0e", "e")
    }
}

/// The grid of a results directory, for grouping instances.
struct Grid<'a> {
    r: &'a Results,
    shape: Vec<usize>,
}

impl<'a> Grid<'a> {
    fn new(r: &'a Results) -> Self {
        Grid {
            r,
            shape: r.plan.axes.iter().map(|a| a.values.len()).collect(),
        }
    }
    /// The speed axis (none in a ramp sweep).
    fn speed_axis(&self) -> Result<usize> {
        self.r
            .plan
            .axes
            .iter()
            .position(|a| matches!(a.kind, AxisKind::Speed { .. }))
            .context("a ramp sweep has no speed axis: its figures are runup, bode, polar and orbit")
    }
    fn index(&self, coords: &[usize]) -> usize {
        coords
            .iter()
            .zip(&self.shape)
            .fold(0, |g, (&i, &n)| g * n + i)
    }
    /// Every combination of the axes other than `free` (coordinates with `free` at 0).
    fn combinations(&self, free: &[usize]) -> Vec<Vec<usize>> {
        let mut out = vec![vec![0usize; self.shape.len()]];
        for (k, &n) in self.shape.iter().enumerate() {
            if free.contains(&k) {
                continue;
            }
            out = out
                .into_iter()
                .flat_map(|c| {
                    (0..n).map(move |i| {
                        let mut c = c.clone();
                        c[k] = i;
                        c
                    })
                })
                .collect();
        }
        out
    }
    /// "kt=2.5e6, kr=0" for the fixed axes of a combination.
    fn label(&self, coords: &[usize], free: &[usize]) -> String {
        self.r
            .plan
            .axes
            .iter()
            .enumerate()
            .filter(|(k, a)| !free.contains(k) && a.values.len() > 1)
            .map(|(k, a)| format!("{}={}", a.name, short(a.values[coords[k]])))
            .collect::<Vec<_>>()
            .join(", ")
    }
    /// `title`, with the fixed axes' values in parentheses when there are any.
    fn titled(&self, title: &str, coords: &[usize], free: &[usize]) -> String {
        let label = self.label(coords, free);
        if label.is_empty() {
            title.to_string()
        } else {
            format!("{title} ({label})")
        }
    }
    fn slug(&self, coords: &[usize], free: &[usize]) -> String {
        // No dots: the slug ends a file stem (a dot would start the extension).
        let l = self
            .label(coords, free)
            .replace(", ", "_")
            .replace('.', "p");
        if l.is_empty() {
            String::new()
        } else {
            format!("_{l}")
        }
    }
    fn column(&self, name: &str) -> Result<usize> {
        self.r.column(name)
    }
}

/// Evenly chosen items, at most `n`.
fn thin<T: Clone>(items: &[T], n: usize) -> Vec<T> {
    if items.len() <= n {
        return items.to_vec();
    }
    (0..n)
        .map(|k| items[k * (items.len() - 1) / (n - 1)].clone())
        .collect()
}

fn amplitude(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
    let sp = g.speed_axis()?;
    let speed = &g.r.plan.axes[sp];
    let (cx, cy) = (g.column("p2p_x_um")?, g.column("p2p_y_um")?);
    let combos = thin(&g.combinations(&[sp]), MAX_CURVES);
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
    let figure_panels = [
        Panel {
            title: "disk x, horizontal".into(),
            x_label: x_label.clone(),
            y_label: "peak-to-peak [µm]".into(),
            curves: curves(cx),
            scatter: false,
            stacked: false,
            markers: vec![],
        },
        Panel {
            title: "disk y, vertical".into(),
            x_label,
            y_label: "peak-to-peak [µm]".into(),
            curves: curves(cy),
            scatter: false,
            stacked: false,
            markers: vec![],
        },
    ];
    let title = "Vibration amplitude against rotor speed (steady state, deviation from static)";
    draw::render(
        &dir.join("amplitude"),
        Figure::Panels(title, &figure_panels),
    )
}

/// The disk x spectrum of a stored series, in orders.
fn series_spectrum(series: &[[f64; 2]], samples_per_rev: u32, axis: usize) -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = series.iter().map(|s| s[axis]).collect();
    let s = amplitude_spectrum(&x, 1.0 / samples_per_rev as f64);
    let orders = (0..s.amplitude.len())
        .map(|k| k as f64 * s.resolution_hz)
        .collect();
    (orders, s.amplitude)
}

fn order_markers(bn: f64) -> Vec<(f64, String)> {
    vec![
        (0.5, "0.5X".into()),
        (1.0, "1X".into()),
        (2.0, "2X".into()),
        (3.0, "3X".into()),
        (bn, "BN".into()),
        (2.0 * bn, "2BN".into()),
    ]
}

fn cascade(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
    let spr = g.r.plan.integration.series_per_rev;
    if spr == 0 {
        bail!("cascade: the sweep stored no series (set [outputs] series = true)");
    }
    let sp = g.speed_axis()?;
    let speed = &g.r.plan.axes[sp];
    let status = g.column("status")?;
    let mut files = Vec::new();
    for c in g.combinations(&[sp]).iter().take(MAX_FIGURES) {
        let spectra = (0..speed.values.len())
            .filter_map(|i| {
                let mut at = c.clone();
                at[sp] = i;
                let k = g.index(&at);
                if g.r.instances.rows[k][status] != "ok" {
                    return None;
                }
                let series = g.r.series_of(k)?;
                let (orders, amps) = series_spectrum(&series, spr, 0);
                Some((speed.si(i), orders, amps))
            })
            .collect();
        let figure = Cascade {
            title: g.titled("Cascade of the disk x response", c, &[sp]),
            spectra,
            max_order: MAX_ORDER,
            markers: order_markers(g.r.plan.base.ball_pass_order()),
            hz: false,
        };
        files.extend(draw::render(
            &dir.join(format!("cascade{}", g.slug(c, &[sp]))),
            Figure::Cascade(&figure),
        )?);
    }
    Ok(files)
}

fn bifurcation(g: &Grid, dir: &Path, axis: usize) -> Result<Vec<PathBuf>> {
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
    for c in g.combinations(&free).iter().take(MAX_FIGURES) {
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
    let from = table.column("from")?;
    let to = table.column("to")?;
    Ok((0..table.rows.len())
        .map(|k| {
            let label = table.header[..from]
                .iter()
                .enumerate()
                .filter(|(_, name)| {
                    r.plan
                        .axes
                        .iter()
                        .any(|a| a.name == **name && a.values.len() > 1)
                })
                .map(|(c, name)| format!("{name}={}", short(table.value(k, c))))
                .collect::<Vec<_>>()
                .join(", ");
            (label, table.value(k, from), table.value(k, to))
        })
        .collect())
}

/// The axes of the starts (offsets, samples, branches) and of the parameter point.
fn start_axes(g: &Grid) -> Vec<usize> {
    (0..g.shape.len())
        .filter(|&k| !g.r.plan.axes[k].kind.is_parameter())
        .collect()
}

/// `--kind basins`: per parameter point, the initial offsets of its starts (the first two
/// offset axes, or x0, y0 of random samples) coloured by the attractor each reached.
fn basins(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
    let starts = start_axes(g);
    let offsets: Vec<usize> = starts
        .iter()
        .copied()
        .filter(|&k| matches!(g.r.plan.axes[k].kind, AxisKind::Initial(_)) && g.shape[k] > 1)
        .collect();
    let (xc, yc) = match offsets.as_slice() {
        [a, b, ..] => (
            g.r.plan.axes[*a].name.clone(),
            g.r.plan.axes[*b].name.clone(),
        ),
        _ => ("x0_um".to_string(), "y0_um".to_string()),
    };
    let (cx, cy, ca, cc) = (
        g.column(&xc)?,
        g.column(&yc)?,
        g.column("attractor")?,
        g.column("class")?,
    );
    let mut files = Vec::new();
    for c in g.combinations(&starts).iter().take(MAX_FIGURES) {
        let first = g.index(c);
        let block = g.r.plan.point_block() as usize;
        let mut curves: Vec<Curve> = Vec::new();
        for k in first..first + block {
            let a: usize = g.r.instances.rows[k][ca].parse().unwrap_or(0);
            while curves.len() <= a {
                curves.push(Curve {
                    label: String::new(),
                    points: Vec::new(),
                });
            }
            if curves[a].label.is_empty() {
                curves[a].label = format!("attractor {a}: {}", g.r.instances.rows[k][cc]);
            }
            curves[a].points.push((g.r.value(k, cx), g.r.value(k, cy)));
        }
        for curve in &mut curves {
            let share = curve.points.len() as f64 / block as f64;
            curve.label = format!("{} ({:.0} %)", curve.label, 100.0 * share);
        }
        let panel = [Panel {
            title: g.label(c, &starts),
            x_label: format!("{xc} (start)"),
            y_label: format!("{yc} (start)"),
            curves,
            scatter: true,
            stacked: false,
            markers: vec![],
        }];
        files.extend(draw::render(
            &dir.join(format!("basins{}", g.slug(c, &starts))),
            Figure::Panels(
                "Basins of attraction: the attractor each start reaches",
                &panel,
            ),
        )?);
    }
    Ok(files)
}

/// One row of attractors.csv: its basin fraction and kind.
#[derive(Clone)]
struct Basin {
    fraction: f64,
    kind: String,
}

/// The attractors.csv rows of every parameter point (by attractor id), keyed by the grid
/// index of the point's first instance.
fn attractor_fractions(r: &Results) -> Result<std::collections::HashMap<usize, Vec<Basin>>> {
    let table = r
        .attractors
        .as_ref()
        .context("the sweep has no attractors.csv (it has no starts)")?;
    let (rep, frac, kind) = (
        table.column("representative")?,
        table.column("fraction")?,
        table.column("kind")?,
    );
    let block = r.plan.point_block() as usize;
    let mut out: std::collections::HashMap<usize, Vec<Basin>> = Default::default();
    for row in &table.rows {
        let g: usize = row[rep].parse().context("attractors.csv representative")?;
        out.entry(g - g % block).or_default().push(Basin {
            fraction: row[frac].parse().unwrap_or(f64::NAN),
            kind: row[kind].to_string(),
        });
    }
    Ok(out)
}

/// `--kind fractions`: the basin fractions of the attractors (largest first, stacked)
/// against the first swept parameter axis.
fn fractions(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
    let axis = (0..g.shape.len())
        .find(|&k| g.r.plan.axes[k].kind.is_parameter() && g.shape[k] > 1)
        .context("fractions: no swept parameter axis")?;
    let a = &g.r.plan.axes[axis];
    let by_point = attractor_fractions(g.r)?;
    let mut free = start_axes(g);
    free.push(axis);
    let mut files = Vec::new();
    for c in g.combinations(&free).iter().take(MAX_FIGURES) {
        let most = (0..a.values.len())
            .map(|i| {
                let mut at = c.clone();
                at[axis] = i;
                by_point.get(&g.index(&at)).map_or(0, Vec::len)
            })
            .max()
            .unwrap_or(0);
        let curves = (0..most)
            .map(|rank| Curve {
                label: if rank == 0 {
                    "largest basin".into()
                } else {
                    format!("+ basin {}", rank + 1)
                },
                points: (0..a.values.len())
                    .map(|i| {
                        let mut at = c.clone();
                        at[axis] = i;
                        let shares = by_point.get(&g.index(&at)).cloned().unwrap_or_default();
                        (
                            a.values[i],
                            shares.iter().take(rank + 1).map(|s| s.fraction).sum(),
                        )
                    })
                    .collect(),
            })
            .collect();
        let panel = [Panel {
            title: g.label(c, &free),
            x_label: axis_label(g.r, axis, false),
            y_label: "cumulative basin fraction".into(),
            curves,
            scatter: false,
            stacked: true,
            markers: vec![],
        }];
        files.extend(draw::render(
            &dir.join(format!("fractions{}", g.slug(c, &free))),
            Figure::Panels(
                "Basin fractions of the coexisting attractors (largest first)",
                &panel,
            ),
        )?);
    }
    Ok(files)
}

/// The attractor counts the multistability map tells apart (the last: that many or more).
const MOST_COUNTED: usize = 5;

/// `--kind multistability`: how many attractors coexist at each point of the first two
/// swept parameter axes; a point where some start had not settled (analysis::attractors)
/// is marked as such, not counted.
fn multistability(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
    let params: Vec<usize> = (0..g.shape.len())
        .filter(|&k| g.r.plan.axes[k].kind.is_parameter() && g.shape[k] > 1)
        .take(2)
        .collect();
    let [ax, ay] = params[..] else {
        bail!("multistability: needs two swept parameter axes");
    };
    let by_point = attractor_fractions(g.r)?;
    let (x, x_label) = map_axis(g.r, ax);
    let (y, y_label) = map_axis(g.r, ay);
    let mut free = start_axes(g);
    free.extend([ax, ay]);
    let mut files = Vec::new();
    for c in g.combinations(&free).iter().take(MAX_FIGURES) {
        let mut category = Vec::new();
        for j in 0..y.len() {
            for i in 0..x.len() {
                let mut at = c.clone();
                at[ax] = i;
                at[ay] = j;
                let basins = by_point.get(&g.index(&at)).map_or(&[][..], Vec::as_slice);
                category.push(if basins.iter().any(|b| b.kind == "unsettled") {
                    MOST_COUNTED
                } else {
                    basins.len().clamp(1, MOST_COUNTED) - 1
                });
            }
        }
        let figure = draw::Cells {
            title: g.titled("Coexisting attractors", c, &free),
            x_label: x_label.clone(),
            y_label: y_label.clone(),
            x: x.clone(),
            y: y.clone(),
            category,
            legend: (1..=MOST_COUNTED)
                .map(|n| match n {
                    1 => "1 attractor".to_string(),
                    MOST_COUNTED => format!("≥ {n} attractors"),
                    n => format!("{n} attractors"),
                })
                .chain(["not settled (raise transient_revs)".to_string()])
                .collect(),
        };
        files.extend(draw::render(
            &dir.join(format!("multistability{}", g.slug(c, &free))),
            Figure::Cells(&figure),
        )?);
    }
    Ok(files)
}

/// "name [unit]" of axis `k`, its unit as the manifest records it.
fn axis_label(r: &Results, k: usize, log10: bool) -> String {
    let name = &r.plan.axes[k].name;
    let unit = r.manifest.axes.get(k).map_or("", |a| a.unit.as_str());
    let scale = if log10 { "log10 " } else { "" };
    if unit.is_empty() {
        format!("{scale}{name}")
    } else {
        format!("{scale}{name} [{unit}]")
    }
}

/// Values and label of map axis `k`; log10 when the values are geometrically spaced.
fn map_axis(r: &Results, k: usize) -> (Vec<f64>, String) {
    let values = &r.plan.axes[k].values;
    let geometric = values.len() > 2 && values.iter().all(|&v| v > 0.0) && {
        let r = values[1] / values[0];
        r > 1.0 + 1e-9
            && values
                .windows(2)
                .all(|w| ((w[1] / w[0]) / r - 1.0).abs() < 1e-6)
    };
    if geometric {
        (
            values.iter().map(|v| v.log10()).collect(),
            axis_label(r, k, true),
        )
    } else {
        (values.to_vec(), axis_label(r, k, false))
    }
}

fn map(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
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
    for c in g.combinations(&free).iter().take(MAX_FIGURES) {
        let mut classes = Vec::new();
        let mut lambda = Vec::new();
        for j in 0..y.len() {
            for i in 0..x.len() {
                let mut at = c.clone();
                at[ax] = i;
                at[ay] = j;
                let k = g.index(&at);
                classes.push(g.r.instances.rows[k][cc].clone());
                lambda.push(g.r.value(k, cl));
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
        };
        files.extend(draw::render(
            &dir.join(format!("map{}", g.slug(c, &free))),
            Figure::Map(&figure),
        )?);
    }
    Ok(files)
}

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
            markers: vec![],
        },
    ];
    draw::render(stem, Figure::Panels(&d.title, &figure_panels))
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
        let plots = dir.join("plots");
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
    let plots = dir.join("plots");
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

fn instance(g: &Grid, dir: &Path, index: usize) -> Result<Vec<PathBuf>> {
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
    let (p, speed) = r.plan.instance(index as u64);
    let rev_s = TAU / speed;
    let dt = rev_s / integ.series_per_rev as f64;
    let t0 = integ.transient_revs as f64 * rev_s;
    let data = InstanceData {
        title: format!(
            "Instance {index}: speed {:.1} rad/s, kt {:e}, kr {:e} N/m — {}",
            speed,
            p.kt_rh,
            p.kr,
            r.cell(index, "class").unwrap_or("")
        ),
        t_s: (0..series.len())
            .map(|k| t0 + (k + 1) as f64 * dt)
            .collect(),
        x_um: series.iter().map(|s| s[0]).collect(),
        y_um: series.iter().map(|s| s[1]).collect(),
        sample_dt: dt,
        rotation_hz: speed / TAU,
        ball_pass_order: p.ball_pass_order(),
        poincare: crate::analysis::classify::positions(&r.poincare_of(index)),
    };
    instance_figure(&data, &dir.join(format!("instance_{index}")))
}

/// The kinds that fit a sweep's axes and outputs.
pub fn fitting_kinds(r: &Results) -> Vec<Kind> {
    let g = Grid::new(r);
    let has_series = r.plan.integration.series_per_rev > 0;
    let Ok(speed_axis) = g.speed_axis() else {
        let mut kinds = vec![Kind::Bode, Kind::Polar];
        if has_series {
            kinds.extend([Kind::Runup, Kind::Orbit]);
        }
        return kinds;
    };
    let speed_n = g.shape[speed_axis];
    let swept = (0..g.shape.len())
        .filter(|&k| g.shape[k] > 1 && r.plan.axes[k].kind.is_parameter())
        .count();
    let mut kinds = Vec::new();
    if speed_n > 1 {
        kinds.push(Kind::Amplitude);
        kinds.push(Kind::Bifurcation);
        if has_series {
            kinds.push(Kind::Cascade);
        }
    }
    if swept >= 2 {
        kinds.push(Kind::Map);
    }
    if has_series {
        kinds.push(Kind::Instance);
    }
    if r.plan.has_starts() && r.plan.continuation.is_none() {
        kinds.push(Kind::Basins);
        let swept: Vec<usize> = (0..g.shape.len())
            .filter(|&k| r.plan.axes[k].kind.is_parameter() && g.shape[k] > 1)
            .collect();
        if !swept.is_empty() {
            kinds.push(Kind::Fractions);
        }
        if swept.len() >= 2 {
            kinds.push(Kind::Multistability);
        }
    }
    kinds
}

/// Draws `kinds` (default: those that fit) into `DIR/plots/`; returns the files written.
pub fn plot_results(
    r: &Results,
    kinds: &[Kind],
    instance_index: Option<usize>,
    speeds: &[f64],
) -> Result<Vec<PathBuf>> {
    let dir = r.dir.join("plots");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let g = Grid::new(r);
    let mut files = Vec::new();
    for kind in kinds {
        files.extend(match kind {
            Kind::Amplitude => amplitude(&g, &dir)?,
            Kind::Cascade => cascade(&g, &dir)?,
            Kind::Bifurcation => {
                let axis = match r.plan.continuation {
                    Some(k) => k,
                    None if g.speed_axis().is_ok_and(|s| g.shape[s] > 1) => g.speed_axis()?,
                    None => (0..g.shape.len()).find(|&k| g.shape[k] > 1).unwrap_or(0),
                };
                bifurcation(&g, &dir, axis)?
            }
            Kind::Map => map(&g, &dir)?,
            Kind::Instance => instance(&g, &dir, instance_index.unwrap_or(0))?,
            Kind::Basins | Kind::Fractions | Kind::Multistability if !r.plan.has_starts() => {
                bail!("{kind:?}: needs a sweep of starts ([initial] or initial-offset axes)")
            }
            Kind::Basins => basins(&g, &dir)?,
            Kind::Fractions => fractions(&g, &dir)?,
            Kind::Multistability => multistability(&g, &dir)?,
            Kind::Runup => runup::waterfall(&g, &dir, instance_index)?,
            Kind::Bode => runup::bode_or_polar(&g, &dir, false)?,
            Kind::Polar => runup::bode_or_polar(&g, &dir, true)?,
            Kind::Orbit => runup::orbits(&g, &dir, instance_index, speeds)?,
        });
    }
    Ok(files)
}

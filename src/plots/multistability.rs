//! The figures of starts and attractors: basins over the initial offsets, basin fractions
//! along an axis, and the number of coexisting attractors over two axes.

use super::MAX_FIGURES;
use super::draw::{self, Curve, Figure, Panel};
use super::grid::{Grid, axis_label, map_axis};
use crate::plan::AxisKind;
use crate::results::Results;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// The axes of the starts (offsets, samples, branches) and of the parameter point.
pub(super) fn start_axes(g: &Grid) -> Vec<usize> {
    (0..g.shape.len())
        .filter(|&k| !g.r.plan.axes[k].kind.is_parameter())
        .collect()
}

/// `--kind basins`: per parameter point, the initial offsets of its starts (the first two
/// offset axes, or x0, y0 of random samples) coloured by the attractor each reached.
pub(super) fn basins(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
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
    for c in &g.spread(&starts, MAX_FIGURES, "basins figures") {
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
            shaded: vec![],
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

/// `--kind survival`: the Kaplan–Meier survival of each point's starts still chaotic after
/// revolution 100 (survival.csv), against revolution on a log scale, and the exponential
/// of the fitted escape rate (escapes.csv); the points with escapes first, at most
/// `MAX_CURVES / 2` of them spread over the others.
pub(super) fn survival(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
    let r = g.r;
    let (Some(escapes), Some(curve)) = (&r.escapes, &r.survival) else {
        bail!("survival: the sweep has no escapes.csv and survival.csv (starts with λ)");
    };
    let params = crate::results::columns::parameters(&r.plan);
    let n = params.len();
    let (at_risk, escaped, rate) = (
        escapes.column("at_risk")?,
        escapes.column("escapes")?,
        escapes.column("escape_rate_per_rev")?,
    );
    let count = |row: &[String], k: usize| row[k].parse::<usize>().unwrap_or(0);
    // Transient points first, then those whose chaos no start left.
    let mut points: Vec<&Vec<String>> = escapes
        .rows
        .iter()
        .filter(|r| count(r, escaped) > 0)
        .collect();
    points.extend(
        escapes
            .rows
            .iter()
            .filter(|r| count(r, at_risk) > 0 && count(r, escaped) == 0),
    );
    let total = points.len();
    let points = super::grid::thin(&points, super::MAX_CURVES / 2);
    if points.len() < total {
        crate::say!("note: survival: {} of {total} points drawn", points.len());
    }
    let (rev, surv, fitted) = (
        curve.column("rev")?,
        curve.column("survival")?,
        curve.column("survival_fitted")?,
    );
    let mut curves = Vec::new();
    for point in points {
        let name = params
            .iter()
            .zip(point.iter())
            .map(|(c, v)| format!("{} {v}", c.name))
            .collect::<Vec<_>>()
            .join(", ");
        let rows: Vec<&Vec<String>> = curve.rows.iter().filter(|c| c[..n] == point[..n]).collect();
        let log = |k: usize| -> Vec<(f64, f64)> {
            rows.iter()
                .filter_map(|c| {
                    let (x, y) = (c[rev].parse::<f64>().ok()?, c[k].parse::<f64>().ok()?);
                    (y > 0.0).then(|| (x, y.log10()))
                })
                .collect()
        };
        curves.push(Curve {
            label: format!(
                "{name}: {} of {} at risk escaped",
                point[escaped], point[at_risk]
            ),
            points: log(surv),
        });
        let kappa = point[rate]
            .parse::<f64>()
            .map_or("-".to_string(), |k| format!("{k:.2e}"));
        curves.push(Curve {
            label: format!("  exponential, κ = {kappa}/rev"),
            points: log(fitted),
        });
    }
    let panel = [Panel {
        title: "Starts still chaotic (Kaplan–Meier) and the fitted exponential".into(),
        x_label: "revolution".into(),
        y_label: "log₁₀ of the fraction still chaotic".into(),
        curves,
        scatter: false,
        stacked: false,
        shaded: vec![],
        markers: vec![],
    }];
    draw::render(
        &dir.join("survival"),
        Figure::Panels("Escape from chaos: survival of the chaotic starts", &panel),
    )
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
pub(super) fn fractions(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
    let axis = (0..g.shape.len())
        .find(|&k| g.r.plan.axes[k].kind.is_parameter() && g.shape[k] > 1)
        .context("fractions: no swept parameter axis")?;
    let a = &g.r.plan.axes[axis];
    let by_point = attractor_fractions(g.r)?;
    let mut free = start_axes(g);
    free.push(axis);
    let mut files = Vec::new();
    for c in &g.spread(&free, MAX_FIGURES, "fractions figures") {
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
            shaded: vec![],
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
/// is marked as such, not counted, and so is one whose chaos its starts left during the run
/// (kind `transient`, analysis::escape): transient chaos, not a coexisting attractor.
pub(super) fn multistability(g: &Grid, dir: &Path) -> Result<Vec<PathBuf>> {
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
    for c in &g.spread(&free, MAX_FIGURES, "multistability figures") {
        let mut category = Vec::new();
        for j in 0..y.len() {
            for i in 0..x.len() {
                let mut at = c.clone();
                at[ax] = i;
                at[ay] = j;
                let basins = by_point.get(&g.index(&at)).map_or(&[][..], Vec::as_slice);
                category.push(if basins.iter().any(|b| b.kind == "unsettled") {
                    MOST_COUNTED
                } else if basins.iter().any(|b| b.kind == "transient") {
                    MOST_COUNTED + 1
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
                .chain([
                    "not settled (raise transient_revs)".to_string(),
                    "transient chaos (starts escaped)".to_string(),
                ])
                .collect(),
        };
        files.extend(draw::render(
            &dir.join(format!("multistability{}", g.slug(c, &free))),
            Figure::Cells(&figure),
        )?);
    }
    Ok(files)
}

//! The grid of a results directory as the figures walk it: its axes, the combinations of
//! the axes a figure does not draw, their labels and file names.

use super::short;
use crate::plan::AxisKind;
use crate::results::Results;
use anyhow::{Context, Result};

/// The grid of a results directory, for grouping instances.
pub(super) struct Grid<'a> {
    pub r: &'a Results,
    pub shape: Vec<usize>,
}

impl<'a> Grid<'a> {
    pub fn new(r: &'a Results) -> Self {
        Grid {
            r,
            shape: r.plan.axes.iter().map(|a| a.values.len()).collect(),
        }
    }
    /// The speed axis (none in a ramp sweep).
    pub fn speed_axis(&self) -> Result<usize> {
        self.r
            .plan
            .axes
            .iter()
            .position(|a| matches!(a.kind, AxisKind::Speed { .. }))
            .context("a ramp sweep has no speed axis: its figures are runup, bode, polar and orbit")
    }
    pub fn index(&self, coords: &[usize]) -> usize {
        coords
            .iter()
            .zip(&self.shape)
            .fold(0, |g, (&i, &n)| g * n + i)
    }
    /// Every combination of the axes other than `free` (coordinates with `free` at 0).
    pub fn combinations(&self, free: &[usize]) -> Vec<Vec<usize>> {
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
    pub fn label(&self, coords: &[usize], free: &[usize]) -> String {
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
    pub fn titled(&self, title: &str, coords: &[usize], free: &[usize]) -> String {
        let label = self.label(coords, free);
        if label.is_empty() {
            title.to_string()
        } else {
            format!("{title} ({label})")
        }
    }
    pub fn slug(&self, coords: &[usize], free: &[usize]) -> String {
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
    pub fn column(&self, name: &str) -> Result<usize> {
        self.r.column(name)
    }
}

/// Evenly chosen items, at most `n`.
pub(super) fn thin<T: Clone>(items: &[T], n: usize) -> Vec<T> {
    if items.len() <= n {
        return items.to_vec();
    }
    (0..n)
        .map(|k| items[k * (items.len() - 1) / (n - 1)].clone())
        .collect()
}

impl Grid<'_> {
    /// The combinations of the axes other than `free` that a kind draws, one figure (or
    /// curve) each: all of them, or `max` spread evenly over them — the first and the last
    /// included — and then a note on standard error says which were drawn of how many.
    pub fn spread(&self, free: &[usize], max: usize, what: &str) -> Vec<Vec<usize>> {
        let all = self.combinations(free);
        let chosen = thin(&all, max);
        if chosen.len() < all.len() {
            let labels: Vec<String> = chosen.iter().map(|c| self.label(c, free)).collect();
            crate::say!(
                "note: {what}: {} of {} drawn, spread over the other axes: {}",
                chosen.len(),
                all.len(),
                labels.join("; ")
            );
        }
        chosen
    }
}

/// "name [unit]" of axis `k`, its unit as the manifest records it.
pub(super) fn axis_label(r: &Results, k: usize, log10: bool) -> String {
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
pub(super) fn map_axis(r: &Results, k: usize) -> (Vec<f64>, String) {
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

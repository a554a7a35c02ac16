//! Figures from a results directory (or a `simulate` directory), without recomputing the
//! dynamics, PNG and SVG in `DIR/plots/`: the kinds and which fit a sweep (here), the sweep
//! figures — amplitude–speed curves, cascades, bifurcation diagrams, class / λ maps
//! ([`sweeps`]) —, the figures of starts and attractors ([`multistability`]), the run-up
//! figures ([`runup`]), one instance's view ([`instance`]), all drawn by [`draw`] over the
//! [`grid`] of the results.

mod applies;
pub mod draw;
mod grid;
mod instance;
mod multistability;
mod runup;
mod sweeps;

pub use applies::{Holding, kind_name};
pub use instance::{InstanceData, instance_figure, plot_simulation};

use crate::results::Results;
use anyhow::{Context, Result};
use grid::Grid;
use std::path::PathBuf;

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
    /// The survival of each transient point's chaotic starts against revolution (log
    /// scale), with the fitted exponential; needs starts and λ.
    Survival,
    /// A ramp's waterfall of the disk x against speed, in orders and in Hz; needs the series.
    Runup,
    /// A ramp's 1X amplitude and phase against speed, one curve per ramp rate.
    Bode,
    /// A ramp's 1X vector against speed.
    Polar,
    /// x–y orbits at chosen speeds (`--speeds`), with the rub clearance; needs the series.
    Orbit,
    /// One instance's full spectrum: forward whirl at +orders, backward at −orders, from
    /// x + i·y (rub diagnosis); needs the series.
    Fullspectrum,
    /// A ramp's interference (Campbell) view: the order lines 0.5X, 1X, 2X, 3X, BN over
    /// speed and frequency, the disk modes of `modal`, and the critical speeds measured.
    Campbell,
}

/// At most this many figures per kind (one per combination of the other axes).
pub(crate) const MAX_FIGURES: usize = 8;
/// The largest table of a `simulate` directory read [bytes].
pub(crate) const TABLE_LIMIT: u64 = 4 << 30;
/// At most this many curves in one amplitude figure.
pub(crate) const MAX_CURVES: usize = 12;
/// Orders shown in spectra and cascades.
pub(crate) const MAX_ORDER: f64 = 6.0;

pub(crate) fn short(x: f64) -> String {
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

/// The kinds `plot` draws by default: those that fit the sweep's axes and outputs
/// ([`applies`]'s table).
pub fn fitting_kinds(r: &Results) -> Vec<Kind> {
    applies::defaults(r)
}

/// The amplitude figure of `r` with one panel per value of the axis named `panel_axis`
/// (the paper's Fig. 5: one per support stiffness), written as `DIR/plots/STEM.{png,svg}`.
pub fn amplitude_panels(r: &Results, panel_axis: &str, stem: &str) -> Result<Vec<PathBuf>> {
    let g = Grid::new(r);
    let panel = r
        .plan
        .axes
        .iter()
        .position(|a| a.name == panel_axis)
        .with_context(|| format!("no axis {panel_axis} to draw panels of"))?;
    let dir = r.dir.join(crate::results::PLOTS);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    sweeps::amplitude_panels(&g, &dir, panel, stem)
}

/// Draws `kinds` (default: those that fit) into `DIR/plots/`; returns the files written.
pub fn plot_results(
    r: &Results,
    kinds: &[Kind],
    instance_index: Option<usize>,
    speeds: &[f64],
) -> Result<Vec<PathBuf>> {
    plot_results_as(r, kinds, instance_index, speeds, false)
}

/// [`plot_results`], the cascade and the run-up waterfall as full spectra (forward and
/// backward whirl) when `full` (`plot --full`).
pub fn plot_results_as(
    r: &Results,
    kinds: &[Kind],
    instance_index: Option<usize>,
    speeds: &[f64],
    full: bool,
) -> Result<Vec<PathBuf>> {
    plot_results_into(
        r,
        &r.dir.join(crate::results::PLOTS),
        kinds,
        instance_index,
        speeds,
        full,
    )
}

/// [`plot_results_as`] into `dir` instead of `DIR/plots/` (a report of a directory it may
/// not write to).
pub fn plot_results_into(
    r: &Results,
    dir: &std::path::Path,
    kinds: &[Kind],
    instance_index: Option<usize>,
    speeds: &[f64],
    full: bool,
) -> Result<Vec<PathBuf>> {
    applies::check(r, kinds, instance_index, speeds)?;
    let dir = dir.to_path_buf();
    let created = !dir.exists();
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut files = Vec::new();
    let drawn = draw_kinds(r, &dir, kinds, instance_index, speeds, full, &mut files);
    if drawn.is_err() {
        // Nothing half-drawn stays: this call's figures, and the folder if it made it.
        for f in &files {
            let _ = std::fs::remove_file(f);
        }
        if created {
            let _ = std::fs::remove_dir(&dir);
        }
    }
    drawn.map(|()| files)
}

fn draw_kinds(
    r: &Results,
    dir: &std::path::Path,
    kinds: &[Kind],
    instance_index: Option<usize>,
    speeds: &[f64],
    full: bool,
    files: &mut Vec<PathBuf>,
) -> Result<()> {
    let g = Grid::new(r);
    for kind in kinds {
        files.extend(match kind {
            Kind::Amplitude => sweeps::amplitude(&g, dir)?,
            Kind::Cascade => sweeps::cascade(&g, dir, full)?,
            Kind::Bifurcation => {
                let axes = &r.plan.axes;
                let axis = match r.plan.continuation {
                    Some(k) => k,
                    None if g.speed_axis().is_ok_and(|s| g.shape[s] > 1) => g.speed_axis()?,
                    None => (0..g.shape.len())
                        .find(|&k| g.shape[k] > 1 && axes[k].kind.is_parameter())
                        .context(
                            "bifurcation: needs a swept parameter axis (speed or a parameter with more than one value); the starts of one point are drawn by --kind basins",
                        )?,
                };
                sweeps::bifurcation(&g, dir, axis)?
            }
            Kind::Map => sweeps::map(&g, dir)?,
            Kind::Instance => instance::instance(&g, dir, instance_index.unwrap_or(0))?,
            Kind::Basins => multistability::basins(&g, dir)?,
            Kind::Fractions => multistability::fractions(&g, dir)?,
            Kind::Multistability => multistability::multistability(&g, dir)?,
            Kind::Survival => multistability::survival(&g, dir)?,
            Kind::Runup => runup::waterfall(&g, dir, instance_index, full)?,
            Kind::Bode => runup::bode_or_polar(&g, dir, false)?,
            Kind::Polar => runup::bode_or_polar(&g, dir, true)?,
            Kind::Orbit => runup::orbits(&g, dir, instance_index, speeds)?,
            Kind::Fullspectrum => instance::full(&g, dir, instance_index.unwrap_or(0))?,
            Kind::Campbell => runup::campbell(&g, dir, instance_index)?,
        });
    }
    Ok(())
}

//! The sweep spec as written in `SPEC.toml` (the README's *The spec*), and its validation:
//! [`axes`] parses `[axes]`, [`grid`] turns a spec into a [`Plan`] (what each grid index
//! means), [`stability`] holds the RK4 stability guard (docs/model.md §8.1) and the ramp
//! bound that sweeps and `simulate` share, and `worst_case.rs` checks every structure's
//! worst case with it before a plan is accepted (`Plan::new`).

pub mod assessment;
pub mod axes;
pub mod grid;
mod model_plan;
pub mod refine;
pub mod stability;
mod worst_case;

pub use assessment::{Assessment, AssessmentSpec};
pub use axes::{Axis, AxisKind, MAX_OFFSET_UM, Offset};
pub use grid::Plan;
pub use refine::{Refine, RefineOn, RefineSpec};

use crate::io::sig;
use crate::model::ramp::Ramp;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

/// A sweep as written in `SPEC.toml` (documented in the README).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Parameter preset the overrides apply to: of the paper's rotor (`paper_printed` when
    /// left out), or of the model file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// The rotor swept: a model file (docs/model-file.md), by its path or inline; left out,
    /// the paper's rotor as written by hand (docs/model.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelSpec>,
    /// Parameter overrides, keys as `rotorsweep params` prints them (with a model file: its
    /// dotted names and aliases).
    #[serde(default)]
    pub params: toml::Table,
    /// The grid axes, in order (the first varies slowest). Left out, the sweep is told what
    /// axis it needs (rather than "missing field").
    #[serde(default)]
    pub axes: toml::Table,
    #[serde(default)]
    pub integration: IntegrationSpec,
    #[serde(default)]
    pub outputs: OutputSpec,
    /// Random initial states per parameter point (multistability).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<InitialSpec>,
    /// Natural-parameter continuation along one axis, up and/or down (hysteresis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuation: Option<ContinuationSpec>,
    /// A speed ramp (run-up or coast-down) instead of a speed axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp: Option<RampSpec>,
    /// Adaptive refinement of a map over two axes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refine: Option<RefineSpec>,
    /// What the results are assessed against (critical speeds' margins).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub assessment: Option<AssessmentSpec>,
}

/// `model = "rotor.toml"` (a path, relative to the spec's directory) or `[model]` (the model
/// file's tables inline). A spec read from a file holds its model inline from then on, so
/// that the results directory keeps the model it ran and its hash covers it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum ModelSpec {
    File(String),
    Inline(toml::Table),
}

/// `[ramp]`: ω from `from` to `to` at |dω/dt| = `rate` (a `ramp_rate` axis may vary it),
/// order-tracked in speed bins of `bin_width` rad/s.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RampSpec {
    pub from: f64,
    pub to: f64,
    #[serde(default)]
    pub rate: Option<f64>,
    /// Width of the order-tracking speed bins [rad/s] (default: 1/100 of the span).
    #[serde(default)]
    pub bin_width: Option<f64>,
}

/// The most speed bins of a ramp.
pub const MAX_RAMP_BINS: u32 = 10_000;

impl RampSpec {
    /// The speed-bin edges [rad/s] from `from` to `to`, `bin_width` apart (the last bin
    /// ends at `to`); refuses speeds and widths that give no ramp or too many bins.
    pub fn edges(&self) -> Result<Vec<f64>> {
        self.edges_named(["ramp.from", "ramp.to", "ramp.bin_width"])
    }

    /// [`RampSpec::edges`], naming the three values as the user gave them (`names`: from,
    /// to, bin width; `simulate` takes them as flags).
    pub fn edges_named(&self, names: [&str; 3]) -> Result<Vec<f64>> {
        let [from_key, to_key, width_key] = names;
        for (name, v) in [(from_key, self.from), (to_key, self.to)] {
            if !(v.is_finite() && v > 0.0) {
                bail!("{name} = {v}: a speed must be a finite number > 0 rad/s");
            }
        }
        if self.from == self.to {
            bail!(
                "{from_key} = {to_key} = {}: a ramp needs two speeds",
                self.from
            );
        }
        let span = (self.to - self.from).abs();
        let width = self.bin_width.unwrap_or(span / 100.0);
        if !(width.is_finite() && width > 0.0) {
            bail!("{width_key} = {width}: must be a finite number > 0 rad/s");
        }
        let bins = (span / width).ceil();
        if bins > MAX_RAMP_BINS as f64 {
            bail!("{width_key} = {width}: {bins} bins over the ramp, at most {MAX_RAMP_BINS}");
        }
        let bins = bins as usize;
        let dir = (self.to - self.from).signum();
        Ok((0..=bins)
            .map(|b| {
                if b == bins {
                    self.to
                } else {
                    self.from + dir * width * b as f64
                }
            })
            .collect())
    }

    /// The ramp at `rate` [rad/s²], given as `key` (`ramp.rate`, `axes.ramp_rate[i]`,
    /// `--ramp-rate`): refuses a rate that is not a positive number, a ramp of fewer than
    /// [`MIN_RAMP_REVS`] revolutions (its last whole revolution, which runs past `to`, would
    /// be a large part of it; the fastest rate that works is named), and a coast-down whose
    /// last whole revolution would end below half of `to`.
    pub fn ramp(&self, rate: f64, key: &str) -> Result<Ramp> {
        if !(rate.is_finite() && rate > 0.0) {
            bail!("{key} = {rate}: must be a finite number > 0 rad/s²");
        }
        let ramp = Ramp {
            from: self.from,
            to: self.to,
            rate,
        };
        let revs = ramp.angle() / std::f64::consts::TAU;
        if revs < MIN_RAMP_REVS {
            let fastest = (self.to * self.to - self.from * self.from).abs()
                / (2.0 * std::f64::consts::TAU * MIN_RAMP_REVS);
            bail!(
                "{key} = {rate}: the ramp {} → {} rad/s takes {} revolutions at this rate, fewer than the {MIN_RAMP_REVS} a ramp needs; the fastest rate that works is {} rad/s²",
                self.from,
                self.to,
                sig(revs, 3),
                sig(fastest, 4)
            );
        }
        if ramp.end_speed() < 0.5 * self.to {
            bail!(
                "ramp.to = {}: at {rate} rad/s² ({key}) the last whole revolution of the coast-down ends at {} rad/s, below half of `to`: raise ramp.to or lower the rate",
                self.to,
                sig(ramp.end_speed(), 4)
            );
        }
        Ok(ramp)
    }
}

/// The fewest revolutions a ramp may take: the integration runs whole revolutions, so the
/// last one runs past `to` by up to a revolution's change of speed (labelled as it runs).
pub const MIN_RAMP_REVS: f64 = 4.0;

/// `[initial]`: random initial offsets of the disk from the static equilibrium, `samples`
/// per parameter point, uniform in a box, from a seeded generator.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    pub samples: u32,
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Half-width of the box of disk displacement offsets [µm].
    #[serde(default = "default_disk_um")]
    pub disk_um: f64,
    /// Half-width of the box of disk velocity offsets [mm/s].
    #[serde(default = "default_disk_mm_s")]
    pub disk_mm_s: f64,
}

fn default_seed() -> u64 {
    1
}
fn default_disk_um() -> f64 {
    100.0
}
fn default_disk_mm_s() -> f64 {
    200.0
}

/// `[continuation]`: which axis is walked in sequence, and which way.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContinuationSpec {
    pub axis: String,
    #[serde(default = "default_direction")]
    pub direction: String,
}

fn default_direction() -> String {
    "both".into()
}

/// A branch of a continuation: the axis walked from its first value to its last (`up`) or
/// back (`down`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Branch {
    Up,
    Down,
}

impl Branch {
    pub fn name(self) -> &'static str {
        match self {
            Branch::Up => "up",
            Branch::Down => "down",
        }
    }
}

/// The paper's preset a spec without one sweeps.
pub const DEFAULT_PRESET: &str = "paper_printed";

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct IntegrationSpec {
    pub steps_per_rev: u32,
    /// The longest transient: with `settle = "auto"` a regular response starts its sampled
    /// window as soon as it has settled (docs/model.md §6.3).
    pub transient_revs: u32,
    pub sampled_revs: u32,
    pub settle: SettleSpec,
}

/// `[integration] settle`: whether settled instances leave the transient early.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SettleSpec {
    /// A regular response that has settled starts its sampled window at once
    /// (analysis/settle.rs).
    #[default]
    Auto,
    /// Every instance runs its whole transient.
    Off,
}

crate::named_enum!(SettleSpec { Auto = "auto", Off = "off" });

impl Default for IntegrationSpec {
    fn default() -> Self {
        IntegrationSpec {
            steps_per_rev: 256,
            transient_revs: 100,
            sampled_revs: 150,
            settle: SettleSpec::Auto,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSpec {
    /// Decimated disk x/y series (for spectra) in `series.npy`.
    pub series: bool,
    /// Series samples per revolution (must divide steps_per_rev).
    pub series_samples_per_rev: u32,
    /// Largest Lyapunov exponent per instance (a perturbed twin: doubles the cost).
    pub lyapunov: bool,
    /// Draw the plots that fit the axes after the sweep.
    pub plots: bool,
    /// With the series: the stator (casing) acceleration x, y [m/s²] at each series sample
    /// (`casing.npy`), what a casing accelerometer measures. Not serialized when off, so
    /// the sweep hash of a spec without it is unchanged.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub casing_acceleration: bool,
    /// The node whose motion the observables are (a model file; default: its first node).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub node: Option<String>,
    /// The rub element whose contact the rub columns are (a model file; default: its first).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rub: Option<String>,
    /// The node whose acceleration `casing_acceleration` records (a model file; default:
    /// the observed node).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub casing_node: Option<String>,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            series: false,
            series_samples_per_rev: 32,
            lyapunov: false,
            plots: true,
            casing_acceleration: false,
            node: None,
            rub: None,
            casing_node: None,
        }
    }
}

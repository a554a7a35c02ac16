//! The sweep spec (TOML) and its validation into a [`Plan`].

use super::batch::Integration;
use crate::io::{ceil_sig, sig};
use crate::model::modal::{StepLimit, rk4_step_limit};
use crate::model::phase::MAX_STEPS_PER_REV;
use crate::model::ramp::{MAX_RAMP_STEPS, Ramp};
use crate::model::{Equilibrium, Params, RubReference, static_equilibrium};
use anyhow::{Context, Result, bail};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::f64::consts::TAU;
use std::path::Path;
use std::sync::Arc;

/// A sweep as written in `SPEC.toml` (documented in the README).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Parameter preset the overrides apply to.
    #[serde(default = "default_preset")]
    pub preset: String,
    /// Parameter overrides, keys as `rotorsweep params` prints them.
    #[serde(default)]
    pub params: toml::Table,
    /// The grid axes, in order (the first varies slowest).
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
        for (name, v) in [("ramp.from", self.from), ("ramp.to", self.to)] {
            if !(v.is_finite() && v > 0.0) {
                bail!("{name} = {v}: a speed must be a finite number > 0 rad/s");
            }
        }
        if self.from == self.to {
            bail!(
                "ramp.from = ramp.to = {}: a ramp needs two speeds",
                self.from
            );
        }
        let span = (self.to - self.from).abs();
        let width = self.bin_width.unwrap_or(span / 100.0);
        if !(width.is_finite() && width > 0.0) {
            bail!("ramp.bin_width = {width}: must be a finite number > 0 rad/s");
        }
        let bins = (span / width).ceil();
        if bins > MAX_RAMP_BINS as f64 {
            bail!("ramp.bin_width = {width}: {bins} bins over the ramp, at most {MAX_RAMP_BINS}");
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

    /// The ramp at `rate` [rad/s²]: refuses a rate that is not a positive number and a
    /// coast-down whose last whole revolution would end below half of `to`.
    pub fn ramp(&self, rate: f64) -> Result<Ramp> {
        if !(rate.is_finite() && rate > 0.0) {
            bail!("ramp rate {rate}: must be a finite number > 0 rad/s²");
        }
        let ramp = Ramp {
            from: self.from,
            to: self.to,
            rate,
        };
        if ramp.end_speed() < 0.5 * self.to {
            bail!(
                "ramp.to = {}: at {rate} rad/s² the last whole revolution of the coast-down ends at {} rad/s, below half of `to`: raise ramp.to or lower the rate",
                self.to,
                sig(ramp.end_speed(), 4)
            );
        }
        Ok(ramp)
    }
}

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

/// The initial offsets of the disk from its static equilibrium an axis can vary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Offset {
    /// `x0_um`, `y0_um` [µm].
    X,
    Y,
    /// `vx0_mm_s`, `vy0_mm_s` [mm/s].
    Vx,
    Vy,
}

impl Offset {
    pub const KEYS: [(&str, Offset); 4] = [
        ("x0_um", Offset::X),
        ("y0_um", Offset::Y),
        ("vx0_mm_s", Offset::Vx),
        ("vy0_mm_s", Offset::Vy),
    ];
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The largest initial displacement accepted [µm]: below the divergence bound.
pub const MAX_OFFSET_UM: f64 = 500.0;

fn default_preset() -> String {
    "paper_printed".into()
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct IntegrationSpec {
    pub steps_per_rev: u32,
    pub transient_revs: u32,
    pub sampled_revs: u32,
}

impl Default for IntegrationSpec {
    fn default() -> Self {
        IntegrationSpec {
            steps_per_rev: 256,
            transient_revs: 100,
            sampled_revs: 150,
        }
    }
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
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
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            series: false,
            series_samples_per_rev: 32,
            lyapunov: false,
            plots: true,
            casing_acceleration: false,
        }
    }
}

/// What an axis varies.
#[derive(Clone, Debug, PartialEq)]
pub enum AxisKind {
    /// Rotor speed; values in rad/s (`speed`) or rev/min (`speed_rpm`) as written.
    Speed { rpm: bool },
    /// A real-valued model parameter (or group key).
    Param(String),
    /// An initial offset of the disk (`x0_um`, `y0_um`, `vx0_mm_s`, `vy0_mm_s`).
    Initial(Offset),
    /// The random initial state of `[initial]` (`sample`, values 0 … samples − 1).
    Sample,
    /// The branch of a continuation (`branch`: 0 up, 1 down).
    Branch,
    /// The rate |dω/dt| of a `[ramp]` (`ramp_rate`, rad/s²).
    RampRate,
}

impl AxisKind {
    /// Whether the axis varies the parameter point (speed or a parameter), rather than the
    /// start within one point (initial offsets, samples, branches).
    pub fn is_parameter(&self) -> bool {
        matches!(
            self,
            AxisKind::Speed { .. } | AxisKind::Param(_) | AxisKind::RampRate
        )
    }
}

/// One grid axis with its values in the spec's units.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The key as written in `[axes]`.
    pub name: String,
    pub kind: AxisKind,
    pub values: Vec<f64>,
}

impl Axis {
    /// The value in SI units (rad/s for speed).
    pub fn si(&self, i: usize) -> f64 {
        match self.kind {
            AxisKind::Speed { rpm: true } => self.values[i] * TAU / 60.0,
            _ => self.values[i],
        }
    }
}

/// Largest grid accepted (one instance costs ~100 bytes of results even without arrays).
pub const MAX_INSTANCES: u64 = 1 << 32;
/// The largest spec file read (a spec with long axis lists stays far below).
pub const SPEC_LIMIT: u64 = 64 << 20;
/// The fewest steps per revolution a sweep takes (fewer cannot resolve a revolution).
pub const MIN_STEPS_PER_REV: u32 = 8;
/// The most steps one instance integrates: the kernel counts global steps in a u32.
pub const MAX_STEPS_PER_INSTANCE: u64 = u32::MAX as u64;

/// A validated sweep: the base parameters, the axes, the integration settings.
#[derive(Clone, Debug)]
pub struct Plan {
    pub spec: SweepSpec,
    pub base: Params,
    pub axes: Vec<Axis>,
    pub integration: Integration,
    pub count: u64,
    /// The continuation: the index of the axis walked in sequence (the branches are the
    /// `branch` axis).
    pub continuation: Option<usize>,
    /// A ramp sweep: its speed-bin edges [rad/s], from the start speed to the end one.
    pub ramp_edges: Option<Vec<f64>>,
    /// Static equilibria by the values of the axes they depend on.
    statics: Arc<std::sync::Mutex<HashMap<Vec<u64>, Arc<Equilibrium>>>>,
}

/// Parameters that do not change the static equilibrium nor its modes (model.md §4: the
/// equilibrium has no imbalance and no rub; with the geometric rub reference the rub
/// touches at rest, so kr counts then).
fn dynamic_only(key: &str, p: &Params) -> bool {
    matches!(key, "e" | "f" | "delta") || (key == "kr" && p.rub_reference == RubReference::Static)
}

impl Plan {
    /// Reads and validates a spec file.
    pub fn from_file(path: &Path) -> Result<Plan> {
        let text = crate::io::read_text_limited(path, SPEC_LIMIT, "sweep spec")?;
        let spec: SweepSpec = toml::from_str(&text)
            .with_context(|| format!("{} is not a valid sweep spec", path.display()))?;
        Plan::new(spec).with_context(|| format!("in sweep spec {}", path.display()))
    }

    /// Validates a spec: parameters, axes, integration; refuses a step above the RK4
    /// stability limit of the modal analysis. Nothing runs before this passes.
    pub fn new(spec: SweepSpec) -> Result<Plan> {
        let plan = Plan::reopen(spec)?;
        plan.check_stability()?;
        Ok(plan)
    }

    /// The plan of a sweep that has run (its spec read back from the results): the same
    /// validation as [`Plan::new`] without the stability check, which passed before it ran
    /// and costs an eigen-analysis per structure.
    pub fn reopen(spec: SweepSpec) -> Result<Plan> {
        let mut base = Params::preset(&spec.preset)?;
        base.apply_table(&spec.params).context("in [params]")?;
        base.validate().context("in [params]")?;
        let mut axes = parse_axes(&spec.axes, &spec.params, &base, spec.ramp.is_some())?;
        if let Some(init) = &spec.initial {
            if axes.iter().any(|a| matches!(a.kind, AxisKind::Initial(_))) {
                bail!(
                    "[initial] and initial-offset axes (x0_um, …) together: give a grid of offsets or random samples, not both"
                );
            }
            if !(1..=1_000_000).contains(&init.samples) {
                bail!(
                    "initial.samples = {}: must be between 1 and 1000000",
                    init.samples
                );
            }
            if !(init.disk_um.is_finite() && (0.0..=MAX_OFFSET_UM).contains(&init.disk_um)) {
                bail!(
                    "initial.disk_um = {}: must be between 0 and {MAX_OFFSET_UM} µm",
                    init.disk_um
                );
            }
            if !(init.disk_mm_s.is_finite() && init.disk_mm_s >= 0.0) {
                bail!(
                    "initial.disk_mm_s = {}: must be a finite number ≥ 0",
                    init.disk_mm_s
                );
            }
            axes.push(Axis {
                name: "sample".into(),
                kind: AxisKind::Sample,
                values: (0..init.samples).map(f64::from).collect(),
            });
        }
        let continuation = match &spec.continuation {
            None => None,
            Some(c) => {
                let Some(k) = axes.iter().position(|a| a.name == c.axis) else {
                    bail!(
                        "continuation.axis = {:?}: not an axis of [axes] ({})",
                        c.axis,
                        axes.iter()
                            .filter(|a| a.kind.is_parameter())
                            .map(|a| a.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    );
                };
                if !axes[k].kind.is_parameter() {
                    bail!(
                        "continuation.axis = {:?}: continue along speed or a parameter, not an initial offset",
                        c.axis
                    );
                }
                if axes[k].values.len() < 2 {
                    bail!(
                        "continuation.axis = {:?}: the axis needs at least two values to walk",
                        c.axis
                    );
                }
                let branches: Vec<f64> = match c.direction.as_str() {
                    "up" => vec![0.0],
                    "down" => vec![1.0],
                    "both" => vec![0.0, 1.0],
                    other => bail!(
                        "continuation.direction = {other:?}: expected \"up\", \"down\" or \"both\""
                    ),
                };
                axes.push(Axis {
                    name: "branch".into(),
                    kind: AxisKind::Branch,
                    values: branches,
                });
                Some(k)
            }
        };
        let count = axes
            .iter()
            .try_fold(1u64, |n, a| n.checked_mul(a.values.len() as u64))
            .filter(|&n| n <= MAX_INSTANCES);
        let Some(count) = count else {
            let sizes: Vec<String> = axes.iter().map(|a| a.values.len().to_string()).collect();
            bail!(
                "[axes]: the grid {} has more than {MAX_INSTANCES} instances; split it into several sweeps",
                sizes.join(" × ")
            );
        };
        let i = &spec.integration;
        if !(MIN_STEPS_PER_REV..=MAX_STEPS_PER_REV).contains(&i.steps_per_rev) {
            bail!(
                "integration.steps_per_rev = {}: must be between {MIN_STEPS_PER_REV} and {MAX_STEPS_PER_REV}",
                i.steps_per_rev
            );
        }
        if i.sampled_revs == 0 {
            bail!("integration.sampled_revs = 0: at least one revolution must be sampled");
        }
        let total = i.transient_revs as u64 + i.sampled_revs as u64;
        if total * i.steps_per_rev as u64 > MAX_STEPS_PER_INSTANCE {
            bail!(
                "integration: (transient_revs + sampled_revs) × steps_per_rev = {total} × {} is more than {MAX_STEPS_PER_INSTANCE} steps per instance (at most {} revolutions at this steps_per_rev)",
                i.steps_per_rev,
                MAX_STEPS_PER_INSTANCE / i.steps_per_rev as u64
            );
        }
        let o = &spec.outputs;
        if o.casing_acceleration && !o.series {
            bail!(
                "outputs.casing_acceleration = true needs outputs.series = true (it is sampled with the series)"
            );
        }
        let series_per_rev = if o.series {
            let s = o.series_samples_per_rev;
            if s == 0 || !i.steps_per_rev.is_multiple_of(s) {
                bail!(
                    "outputs.series_samples_per_rev = {s}: must divide integration.steps_per_rev = {}",
                    i.steps_per_rev
                );
            }
            s
        } else {
            0
        };
        let starts = spec.initial.is_some()
            || continuation.is_some()
            || axes.iter().any(|a| matches!(a.kind, AxisKind::Initial(_)));
        // A ramp: its rate from [ramp] or the ramp_rate axis, its bins, its longest run.
        let (ramp_edges, sampled_revs) = match &spec.ramp {
            None => (None, i.sampled_revs),
            Some(r) => {
                if starts || o.lyapunov {
                    bail!(
                        "[ramp] with [initial], [continuation], offset axes or outputs.lyapunov: a ramp runs from the static equilibrium, without a Lyapunov twin"
                    );
                }
                let edges = r.edges()?;
                let rates: Vec<f64> =
                    match (r.rate, axes.iter().find(|a| a.kind == AxisKind::RampRate)) {
                        (Some(_), Some(_)) => {
                            bail!("ramp.rate and a ramp_rate axis together: give one")
                        }
                        (None, None) => bail!("[ramp] needs rate (rad/s²) or a ramp_rate axis"),
                        (Some(rate), None) => vec![rate],
                        (None, Some(a)) => a.values.clone(),
                    };
                for &rate in &rates {
                    r.ramp(rate)?;
                }
                let slowest_rate = rates.iter().copied().fold(f64::INFINITY, f64::min);
                let longest = Ramp {
                    from: r.from,
                    to: r.to,
                    rate: slowest_rate,
                }
                .revolutions();
                let revs = u32::try_from(longest).ok().filter(|&n| {
                    (n as u64 + i.transient_revs as u64) * i.steps_per_rev as u64
                        <= MAX_STEPS_PER_INSTANCE
                        && n as u64 * i.steps_per_rev as u64 <= MAX_RAMP_STEPS
                });
                let Some(revs) = revs else {
                    bail!(
                        "[ramp]: at {slowest_rate} rad/s² the ramp takes {longest} revolutions, {} steps at steps_per_rev = {}, more than the {MAX_RAMP_STEPS} a ramp may take: ramp faster or take fewer steps per revolution",
                        longest.saturating_mul(i.steps_per_rev as u64),
                        i.steps_per_rev
                    );
                };
                (Some(edges), revs)
            }
        };
        let integration = Integration {
            steps_per_rev: i.steps_per_rev,
            transient_revs: i.transient_revs,
            sampled_revs,
            series_per_rev,
            lyapunov: o.lyapunov,
            states: starts,
            ramp_bins: ramp_edges.as_ref().map_or(0, |e| e.len() as u32 - 1),
            casing: o.casing_acceleration,
        };
        Ok(Plan {
            spec,
            base,
            axes,
            integration,
            count,
            continuation,
            ramp_edges,
            statics: Default::default(),
        })
    }

    /// Axis indices of grid index `g` (C order: the last axis varies fastest).
    pub fn coords(&self, mut g: u64) -> Vec<usize> {
        let mut c = vec![0; self.axes.len()];
        for (k, axis) in self.axes.iter().enumerate().rev() {
            let n = axis.values.len() as u64;
            c[k] = (g % n) as usize;
            g /= n;
        }
        c
    }

    /// The grid index of axis indices `coords`.
    pub fn index_of(&self, coords: &[usize]) -> u64 {
        coords
            .iter()
            .zip(&self.axes)
            .fold(0u64, |g, (&i, a)| g * a.values.len() as u64 + i as u64)
    }

    /// The rates of a ramp sweep [rad/s²]: its `ramp.rate` or the `ramp_rate` axis values.
    pub fn ramp_rates(&self) -> Vec<f64> {
        match (
            self.spec.ramp.and_then(|r| r.rate),
            self.axes.iter().find(|a| a.kind == AxisKind::RampRate),
        ) {
            (Some(rate), _) => vec![rate],
            (None, Some(a)) => a.values.clone(),
            (None, None) => Vec::new(),
        }
    }

    /// The ramp of grid index `g` (ramp sweeps).
    pub fn ramp(&self, g: u64) -> Option<Ramp> {
        let r = self.spec.ramp?;
        let rate = match r.rate {
            Some(rate) => rate,
            None => {
                let k = self
                    .axes
                    .iter()
                    .position(|a| a.kind == AxisKind::RampRate)?;
                self.axes[k].values[self.coords(g)[k]]
            }
        };
        Some(Ramp {
            from: r.from,
            to: r.to,
            rate,
        })
    }

    /// The parameters and the speed [rad/s] of grid index `g` (a ramp's start speed: its
    /// transient settles there and its deviation form is scaled at it).
    pub fn instance(&self, g: u64) -> (Params, f64) {
        let mut p = self.base.clone();
        let mut speed = self.spec.ramp.map_or(f64::NAN, |r| r.from);
        for (axis, &i) in self.axes.iter().zip(&self.coords(g)) {
            match &axis.kind {
                AxisKind::Speed { .. } => speed = axis.si(i),
                AxisKind::Param(key) => p.set_f64(key, axis.values[i]).expect("validated key"),
                _ => {}
            }
        }
        (p, speed)
    }

    /// Whether the instances record their start and end states (initial offsets, samples,
    /// continuation).
    pub fn has_starts(&self) -> bool {
        self.integration.states
    }

    /// The initial offset of the disk of grid index `g` from its static equilibrium:
    /// x, y [µm] and vx, vy [mm/s], from the offset axes or the `[initial]` sample (uniform
    /// in the box, from a generator seeded by the seed and the parameter point, so that
    /// neither shards nor batches change it).
    pub fn start_offset(&self, g: u64) -> [f64; 4] {
        use rand::{RngExt, SeedableRng};
        let mut offset = [0.0; 4];
        let coords = self.coords(g);
        for (axis, &i) in self.axes.iter().zip(&coords) {
            match axis.kind {
                AxisKind::Initial(o) => offset[o.index()] = axis.values[i],
                AxisKind::Sample => {
                    let init = self
                        .spec
                        .initial
                        .expect("a sample axis comes from [initial]");
                    let point = g / self.point_block();
                    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
                        init.seed ^ point.wrapping_mul(0x9E37_79B9_7F4A_7C15),
                    );
                    for _ in 0..=i {
                        for (k, half) in
                            [init.disk_um, init.disk_um, init.disk_mm_s, init.disk_mm_s]
                                .into_iter()
                                .enumerate()
                        {
                            offset[k] = if half > 0.0 {
                                rng.random_range(-half..=half)
                            } else {
                                0.0
                            };
                        }
                    }
                }
                _ => {}
            }
        }
        offset
    }

    /// The branch of grid index `g` (continuation sweeps).
    pub fn branch(&self, g: u64) -> Option<Branch> {
        let k = self.axes.iter().position(|a| a.kind == AxisKind::Branch)?;
        let v = self.axes[k].values[self.coords(g)[k]];
        Some(if v == 0.0 { Branch::Up } else { Branch::Down })
    }

    /// The number of consecutive grid indices that share one parameter point (the axes of
    /// starts — offsets, samples, branches — vary fastest).
    pub fn point_block(&self) -> u64 {
        self.axes
            .iter()
            .filter(|a| !a.kind.is_parameter())
            .map(|a| a.values.len() as u64)
            .product()
    }

    /// The chains of a continuation: for every combination of the other axes and every
    /// branch, the grid indices along the continuation axis in walk order (up: first to
    /// last value; down: last to first).
    pub fn chains(&self) -> Vec<Vec<u64>> {
        let Some(k) = self.continuation else {
            return Vec::new();
        };
        let n = self.axes[k].values.len();
        let mut chains = Vec::new();
        for g in 0..self.count {
            let coords = self.coords(g);
            if coords[k] != 0 {
                continue;
            }
            let branch = self.branch(g).expect("a continuation has a branch axis");
            let walk: Vec<usize> = match branch {
                Branch::Up => (0..n).collect(),
                Branch::Down => (0..n).rev().collect(),
            };
            chains.push(
                walk.into_iter()
                    .map(|i| {
                        let mut c = coords.clone();
                        c[k] = i;
                        self.index_of(&c)
                    })
                    .collect(),
            );
        }
        chains
    }

    /// The values of the axes the static equilibrium depends on, as a cache key.
    fn static_key(&self, g: u64) -> Vec<u64> {
        self.axes
            .iter()
            .zip(&self.coords(g))
            .filter(|(a, _)| match &a.kind {
                AxisKind::Param(key) => !dynamic_only(key, &self.base),
                _ => false,
            })
            .map(|(a, &i)| a.values[i].to_bits())
            .collect()
    }

    /// The static equilibrium of grid index `g` (computed once per distinct structure).
    pub fn equilibrium(&self, g: u64, p: &Params) -> Result<Arc<Equilibrium>> {
        let key = self.static_key(g);
        if let Some(eq) = self.statics.lock().expect("cache").get(&key) {
            return Ok(eq.clone());
        }
        let eq = Arc::new(static_equilibrium(p)?);
        self.statics.lock().expect("cache").insert(key, eq.clone());
        Ok(eq)
    }

    /// The slowest speed of the grid [rad/s]: of its speed axis, or of its ramp (a ramp's
    /// step dt = Δφ/ω is largest where it runs slowest).
    pub fn slowest_speed(&self) -> f64 {
        if let Some(r) = &self.spec.ramp {
            // A coast-down's last whole revolution ends just below `to`, the faster the
            // further.
            return self.ramp_rates().iter().fold(r.from.min(r.to), |w, &rate| {
                w.min(
                    Ramp {
                        rate,
                        ..self.ramp(0).expect("a ramp")
                    }
                    .end_speed(),
                )
            });
        }
        self.axes
            .iter()
            .find(|a| matches!(a.kind, AxisKind::Speed { .. }))
            .map(|a| {
                (0..a.values.len())
                    .map(|i| a.si(i))
                    .fold(f64::INFINITY, f64::min)
            })
            .expect("validated: a speed axis or a ramp")
    }

    /// The worst case of every structure for the RK4 stability guard (model.md §8.1): with N
    /// steps per revolution the step 2π/(ωN) is largest at the slowest speed, and |λ|max
    /// grows with the stiffnesses: the structural parameters through the static equilibrium,
    /// the rub stiffness kr (and its friction coupling f) when the disk touches. So each
    /// distinct structure is checked at the slowest speed of the grid with the largest kr
    /// and f of the grid; if these pass, every instance of the structure passes.
    pub fn stability_cases(&self) -> Result<Vec<StabilityCase>> {
        let slowest = self.slowest_speed();
        // At every non-structural parameter axis, the index of its largest value (kr and f
        // decide; e and δ do not enter the linearisation).
        let worst_index = |a: &Axis| {
            (0..a.values.len())
                .max_by(|&i, &j| a.values[i].total_cmp(&a.values[j]))
                .unwrap_or(0)
        };
        let structural: Vec<usize> = (0..self.axes.len())
            .filter(|&k| match &self.axes[k].kind {
                AxisKind::Param(key) => !dynamic_only(key, &self.base),
                _ => false,
            })
            .collect();
        let combos: u64 = structural
            .iter()
            .map(|&k| self.axes[k].values.len() as u64)
            .product();
        (0..combos)
            .into_par_iter()
            .map(|c| {
                let mut coords: Vec<usize> = self.axes.iter().map(worst_index).collect();
                let mut rest = c;
                for &k in structural.iter().rev() {
                    let n = self.axes[k].values.len() as u64;
                    coords[k] = (rest % n) as usize;
                    rest /= n;
                }
                let g = coords
                    .iter()
                    .zip(&self.axes)
                    .fold(0u64, |g, (&i, a)| g * a.values.len() as u64 + i as u64);
                let (p, _) = self.instance(g);
                let eq = self.equilibrium(g, &p)?;
                let structure = structural
                    .iter()
                    .map(|&k| {
                        let value = self.axes[k].values[coords[k]];
                        format!("{} = {}", self.axes[k].name, sig(value, 5))
                    })
                    .chain(
                        self.axes
                            .iter()
                            .zip(&coords)
                            .filter(|(a, _)| {
                                matches!(&a.kind, AxisKind::Param(k) if k == "kr" || k == "f")
                                    && dynamic_only(&a.name, &self.base)
                            })
                            .map(|(a, &i)| format!("{} = {}", a.name, sig(a.values[i], 5))),
                    )
                    .collect::<Vec<_>>()
                    .join(", ");
                Ok(StabilityCase {
                    speed: slowest,
                    structure,
                    limit: rk4_step_limit(&p, &eq),
                })
            })
            .collect()
    }

    /// The smallest steps per revolution with which every instance passes the RK4 stability
    /// guard (it may exceed [`MAX_STEPS_PER_REV`]).
    pub fn min_stable_steps_per_rev(&self) -> Result<u64> {
        Ok(self
            .stability_cases()?
            .iter()
            .map(|c| c.limit.min_steps_per_rev(c.speed))
            .max()
            .unwrap_or(0))
    }

    /// Refuses the sweep if any instance's step 2π/(ωN) is above its RK4 stability limit,
    /// naming the worst structure and speed, the limit, and the smallest steps_per_rev that
    /// passes (or, beyond the largest N, the slowest speed that can pass).
    fn check_stability(&self) -> Result<()> {
        let cases = self.stability_cases()?;
        let n = self.integration.steps_per_rev;
        let step = |speed: f64| TAU / (speed * n as f64);
        let Some(worst) = cases
            .iter()
            .filter(|c| step(c.speed) > c.limit.max_step)
            .max_by(|a, b| {
                (step(a.speed) / a.limit.max_step).total_cmp(&(step(b.speed) / b.limit.max_step))
            })
        else {
            return Ok(());
        };
        let needed = cases
            .iter()
            .map(|c| c.limit.min_steps_per_rev(c.speed))
            .max()
            .unwrap_or(0);
        let advice = if needed <= MAX_STEPS_PER_REV as u64 {
            format!("use steps_per_rev ≥ {needed}")
        } else {
            format!(
                "no steps_per_rev up to the largest, {MAX_STEPS_PER_REV}, passes: raise the slowest speed of {} to ≥ {} rad/s",
                if self.spec.ramp.is_some() {
                    "[ramp]"
                } else {
                    "[axes]"
                },
                sig(ceil_sig(worst.limit.min_speed(MAX_STEPS_PER_REV), 5), 6)
            )
        };
        bail!(
            "integration.steps_per_rev = {n}: at {} rad/s, the slowest speed of the grid, with {} the step {} µs is above the RK4 stability limit {} µs (2.83/|λ|max, |λ|max = {} rad/s); {advice}",
            sig(worst.speed, 5),
            if worst.structure.is_empty() {
                "the base parameters".to_string()
            } else {
                worst.structure.clone()
            },
            sig(step(worst.speed) * 1e6, 4),
            sig(worst.limit.max_step * 1e6, 4),
            sig(worst.limit.lambda_max, 5)
        )
    }

    /// The names of the parameter axes other than kt and kr (extra columns of instances.csv).
    pub fn extra_param_axes(&self) -> Vec<&Axis> {
        self.axes
            .iter()
            .filter(|a| matches!(&a.kind, AxisKind::Param(k) if k != "kt" && k != "kr"))
            .collect()
    }
}

/// The worst case of one structure for the RK4 stability guard ([`Plan::stability_cases`]).
#[derive(Clone, Debug)]
pub struct StabilityCase {
    /// The slowest speed of the grid [rad/s].
    pub speed: f64,
    /// The structural axis values (and the largest kr, f), e.g. `kt = 2.5e9, kr = 1.25e8`.
    pub structure: String,
    pub limit: StepLimit,
}

/// One axis value list from `[axes]`: a list, `{start, stop, num, scale}`, or a number.
fn axis_values(name: &str, value: &toml::Value) -> Result<Vec<f64>> {
    let number = |v: &toml::Value, what: &str| -> Result<f64> {
        let x = match v {
            toml::Value::Float(x) => *x,
            toml::Value::Integer(i) => *i as f64,
            other => bail!("axes.{name}{what}: expected a number, got {other}"),
        };
        if !x.is_finite() {
            bail!("axes.{name}{what} = {x}: must be finite");
        }
        Ok(x)
    };
    let values = match value {
        toml::Value::Array(items) => {
            if items.is_empty() {
                bail!("axes.{name} = []: an axis needs at least one value");
            }
            items
                .iter()
                .enumerate()
                .map(|(i, v)| number(v, &format!("[{i}]")))
                .collect::<Result<Vec<f64>>>()?
        }
        toml::Value::Table(t) => {
            for key in t.keys() {
                if !["start", "stop", "num", "scale"].contains(&key.as_str()) {
                    bail!("axes.{name}.{key}: unknown key (a range has start, stop, num, scale)");
                }
            }
            let get = |k: &str| {
                t.get(k)
                    .with_context(|| format!("axes.{name}: a range needs `{k}`"))
            };
            let start = number(get("start")?, ".start")?;
            let stop = number(get("stop")?, ".stop")?;
            let num = get("num")?
                .as_integer()
                .with_context(|| format!("axes.{name}.num: expected an integer"))?;
            if num < 1 {
                bail!("axes.{name}.num = {num}: an axis needs at least one value");
            }
            if num as u64 > MAX_INSTANCES {
                bail!("axes.{name}.num = {num}: more than {MAX_INSTANCES} values");
            }
            let scale = match t.get("scale") {
                None => "linear",
                Some(toml::Value::String(s)) => s.as_str(),
                Some(other) => bail!("axes.{name}.scale = {other}: expected \"linear\" or \"log\""),
            };
            let n = num as usize;
            let frac = |i: usize| {
                if n == 1 {
                    0.0
                } else {
                    i as f64 / (n - 1) as f64
                }
            };
            match scale {
                "linear" => (0..n).map(|i| start + (stop - start) * frac(i)).collect(),
                "log" => {
                    if start <= 0.0 || stop <= 0.0 {
                        bail!(
                            "axes.{name}: a log range needs start and stop > 0 (got {start}, {stop})"
                        );
                    }
                    let (a, b) = (start.ln(), stop.ln());
                    (0..n).map(|i| (a + (b - a) * frac(i)).exp()).collect()
                }
                other => bail!("axes.{name}.scale = \"{other}\": expected \"linear\" or \"log\""),
            }
        }
        v @ (toml::Value::Float(_) | toml::Value::Integer(_)) => vec![number(v, "")?],
        other => bail!("axes.{name} = {other}: expected a list, a range table or a number"),
    };
    Ok(values)
}

fn parse_axes(
    table: &toml::Table,
    params: &toml::Table,
    base: &Params,
    ramp: bool,
) -> Result<Vec<Axis>> {
    if table.is_empty() && !ramp {
        bail!("[axes] is empty: give at least a speed axis (speed = [..] or speed_rpm = [..])");
    }
    let mut axes: Vec<Axis> = Vec::new();
    for (name, value) in table {
        let kind = match name.as_str() {
            "speed" => AxisKind::Speed { rpm: false },
            "speed_rpm" => AxisKind::Speed { rpm: true },
            "ramp_rate" if ramp => AxisKind::RampRate,
            "ramp_rate" => bail!("[axes]: `ramp_rate` varies the rate of a [ramp]: add one"),
            key if Params::is_numeric_key(key) => AxisKind::Param(key.to_string()),
            key if Offset::KEYS.iter().any(|(k, _)| *k == key) => AxisKind::Initial(
                Offset::KEYS
                    .iter()
                    .find(|(k, _)| *k == key)
                    .expect("listed")
                    .1,
            ),
            key => {
                let hint = if Params::known_keys().contains(&key) {
                    " (not a real-valued parameter, so it cannot be swept)".to_string()
                } else {
                    format!(
                        " (axes are speed, speed_rpm, an initial offset x0_um, y0_um, vx0_mm_s, vy0_mm_s, or a real-valued parameter: {})",
                        Params::known_keys()
                            .into_iter()
                            .filter(|k| Params::is_numeric_key(k))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                };
                bail!("[axes]: unknown axis `{key}`{hint}");
            }
        };
        let values = axis_values(name, value)?;
        match &kind {
            AxisKind::RampRate => {}
            AxisKind::Speed { .. } => {
                if ramp {
                    bail!(
                        "[axes].{name} with [ramp]: the ramp sets the speed (vary its rate with a ramp_rate axis)"
                    );
                }
                if axes
                    .iter()
                    .any(|a| matches!(a.kind, AxisKind::Speed { .. }))
                {
                    bail!("[axes]: give one of `speed` and `speed_rpm`, not both");
                }
                if let Some(bad) = values.iter().find(|&&v| v <= 0.0) {
                    bail!("axes.{name}: speed {bad} must be > 0");
                }
            }
            AxisKind::Param(key) => {
                if let Some(p) = params.keys().find(|p| Params::keys_overlap(p, key)) {
                    bail!(
                        "[params].{p} and [axes].{key} set the same parameter: give it in one of them"
                    );
                }
                for other in &axes {
                    if let AxisKind::Param(k) = &other.kind
                        && Params::keys_overlap(k, key)
                    {
                        bail!("[axes]: `{key}` and `{k}` set the same parameter");
                    }
                }
                for &v in &values {
                    let mut p = base.clone();
                    p.set_f64(key, v)?;
                    p.validate()
                        .with_context(|| format!("axes.{name}: value {v}"))?;
                }
            }
            AxisKind::Initial(o) => {
                let limit = match o {
                    Offset::X | Offset::Y => MAX_OFFSET_UM,
                    Offset::Vx | Offset::Vy => 1e6,
                };
                if let Some(bad) = values.iter().find(|v| v.abs() > limit) {
                    bail!("axes.{name} = {bad}: an initial offset must be within ±{limit}");
                }
            }
            _ => unreachable!("[axes] names speed, parameters and offsets only"),
        }
        if kind.is_parameter()
            && let Some(first) = axes.iter().find(|a| matches!(a.kind, AxisKind::Initial(_)))
        {
            bail!(
                "[axes]: `{name}` comes after the initial offset `{}`: list the offsets last (the instances of one parameter point are then consecutive)",
                first.name
            );
        }
        axes.push(Axis {
            name: name.clone(),
            kind,
            values,
        });
    }
    if !ramp
        && !axes
            .iter()
            .any(|a| matches!(a.kind, AxisKind::Speed { .. }))
    {
        bail!("[axes]: no speed axis (add speed = [..] in rad/s, or speed_rpm = [..])");
    }
    Ok(axes)
}

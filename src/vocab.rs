//! The shared vocabulary of every layer: precision, how an instance ended, the integration
//! settings of a fixed-step run, and the divergence rule. Plain data, no command-line
//! derives; everything else depends on this module, and it depends on nothing of the crate.

use serde::{Deserialize, Serialize};

/// Floating-point precision of a fixed-step run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    F32,
    F64,
}

impl Precision {
    /// `f32` or `f64`, as the command line and the manifests spell it.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }

    /// The precision [`Precision::name`] calls `name`.
    pub fn parse(name: &str) -> Option<Precision> {
        [Precision::F32, Precision::F64]
            .into_iter()
            .find(|p| p.name() == name)
    }
}

/// How an instance ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Ok,
    /// A coordinate became NaN or infinite.
    Nonfinite,
    /// A deviation exceeded 1 mm (docs/model.md §9.6).
    Diverged,
}

impl Status {
    pub const ALL: [Status; 3] = [Status::Ok, Status::Nonfinite, Status::Diverged];

    pub fn from_code(code: u32) -> Status {
        match code {
            0 => Status::Ok,
            1 => Status::Nonfinite,
            _ => Status::Diverged,
        }
    }
    pub fn code(self) -> u32 {
        match self {
            Status::Ok => 0,
            Status::Nonfinite => 1,
            Status::Diverged => 2,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Nonfinite => "nonfinite",
            Status::Diverged => "diverged",
        }
    }
    /// The status that [`Status::name`] calls `name`.
    pub fn parse(name: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// A deviation |u_i| beyond this many µm (1 mm) counts as divergence (docs/model.md §8, §9.6).
pub const DIVERGE_UM: f64 = 1000.0;

/// Beyond this multiple of the divergence bound a deviation counts as non-finite: the state
/// has left every physical scale and its next step may overflow.
pub const NONFINITE_FACTOR: f64 = 1e30;

/// The divergence rule, defined once (docs/model.md §9.6): `None` while every position deviation
/// (µm) is finite and within `bound`; `Nonfinite` if one is NaN or beyond
/// [`NONFINITE_FACTOR`]·`bound`; otherwise `Diverged` if one is beyond `bound`. Every path
/// checks it on the 16 positions at the end of each revolution: the CPU twin, the RKF45
/// reference, `simulate`, and the kernel's `failure` (shaders/rk4.wgsl), which mirrors it.
pub fn failure(positions: impl IntoIterator<Item = f64>, bound: f64) -> Option<Status> {
    let mut status = None;
    for v in positions {
        if v.is_nan() || v.abs() > bound * NONFINITE_FACTOR {
            return Some(Status::Nonfinite);
        }
        if v.abs() > bound {
            status = Some(Status::Diverged);
        }
    }
    status
}

/// A column of a results table or array: its name and unit (empty for a count, a ratio or
/// a label), recorded in the manifest so that readers never guess units from names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column {
    pub name: &'static str,
    pub unit: &'static str,
}

impl Column {
    pub const fn new(name: &'static str, unit: &'static str) -> Self {
        Column { name, unit }
    }
}

/// The names of `columns`, joined as a CSV header.
pub fn header(columns: &[Column]) -> String {
    columns.iter().map(|c| c.name).collect::<Vec<_>>().join(",")
}

/// Each column's unit by its name (what manifests and summaries record).
pub fn unit_map(columns: &[Column]) -> std::collections::BTreeMap<String, String> {
    columns
        .iter()
        .map(|c| (c.name.to_string(), c.unit.to_string()))
        .collect()
}

/// Integration settings shared by every instance of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Integration {
    /// RK4 steps per revolution N.
    pub steps_per_rev: u32,
    /// Revolutions integrated before observables accumulate.
    pub transient_revs: u32,
    /// Revolutions observed.
    pub sampled_revs: u32,
    /// Decimated disk x/y samples per sampled revolution (0: no series).
    pub series_per_rev: u32,
    /// Largest Lyapunov exponent by a perturbed twin (doubles the cost).
    #[serde(default)]
    pub lyapunov: bool,
    /// Record each instance's start and end state (all 32 states and the cage phase):
    /// initial-condition sweeps and continuations.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub states: bool,
    /// Speed ramps: the speed bins each instance's observables are order-tracked in (0: a
    /// constant-speed sweep). A ramp has no Poincaré section (its revolutions differ), its
    /// transient is a settling at the start speed, and `sampled_revs` is the longest ramp.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ramp_bins: u32,
    /// With the series: the stator (casing) acceleration at each series sample too.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub casing: bool,
    /// Settled instances start their sampled window early (analysis/settle.rs):
    /// `transient_revs` is then the longest transient.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub settle: bool,
}

/// Settings added after 0.2's first results are left out when off, so the manifests (and
/// their digests) of earlier runs read back unchanged.
fn is_zero(n: &u32) -> bool {
    *n == 0
}

impl Integration {
    pub fn total_revs(&self) -> u32 {
        self.transient_revs + self.sampled_revs
    }
    /// Steps between series samples (0 when off).
    /// Reals per series sample on the device: the disk x, y, and the stator's scaled
    /// acceleration x, y with `casing`.
    pub fn series_values(&self) -> usize {
        if self.casing { 4 } else { 2 }
    }
    pub fn series_every(&self) -> u32 {
        self.steps_per_rev
            .checked_div(self.series_per_rev)
            .unwrap_or(0)
    }
    /// Series samples per instance.
    pub fn series_len(&self) -> usize {
        self.sampled_revs as usize * self.series_per_rev as usize
    }
    /// Lyapunov growth factors per instance (one per sampled revolution when computed).
    pub fn growth_len(&self) -> usize {
        if self.lyapunov {
            self.sampled_revs as usize
        } else {
            0
        }
    }
    /// RK4 steps per instance.
    pub fn steps(&self) -> u64 {
        self.total_revs() as u64 * self.steps_per_rev as u64
    }
    /// Once-per-revolution Poincaré points per instance (none on a ramp).
    pub fn poincare_len(&self) -> usize {
        if self.ramp_bins > 0 {
            0
        } else {
            self.sampled_revs as usize
        }
    }
    /// Sampled steps per instance (the denominator of the rub contact fraction).
    pub fn sampled_steps(&self) -> u64 {
        self.sampled_revs as u64 * self.steps_per_rev as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_divergence_rule_separates_its_three_outcomes() {
        assert_eq!(failure([0.0, -999.0, 1000.0], DIVERGE_UM), None);
        assert_eq!(failure([0.0, 1000.5], DIVERGE_UM), Some(Status::Diverged));
        assert_eq!(failure([-2e3, 0.0], DIVERGE_UM), Some(Status::Diverged));
        assert_eq!(
            failure([0.0, f64::NAN], DIVERGE_UM),
            Some(Status::Nonfinite)
        );
        assert_eq!(
            failure([2e3, f64::NEG_INFINITY], DIVERGE_UM),
            Some(Status::Nonfinite)
        );
        assert_eq!(failure([1e34, 0.0], DIVERGE_UM), Some(Status::Nonfinite));
        // Non-finite wins wherever it stands.
        assert_eq!(failure([1e34, 2e3], DIVERGE_UM), Some(Status::Nonfinite));
    }

    #[test]
    fn names_round_trip() {
        for s in Status::ALL {
            assert_eq!(Status::parse(s.name()), Some(s));
            assert_eq!(Status::from_code(s.code()), s);
        }
        for p in [Precision::F32, Precision::F64] {
            assert_eq!(Precision::parse(p.name()), Some(p));
        }
        assert_eq!(Precision::parse("f16"), None);
    }
}

//! The shared vocabulary of every layer: precision, how an instance ended, the integration
//! settings of a fixed-step run, and the divergence rule. Plain data, no command-line
//! derives; everything else depends on this module, and it depends on nothing of the crate.

use serde::{Deserialize, Serialize};

/// A spec's unit enum written by its name only (`settle = "auto"`): deserialized from a
/// string — never from a table such as `{ auto = {} }`, which serde's externally tagged
/// form would take for the variant — and serialized as that name; a name it does not know
/// is refused listing those it does.
#[macro_export]
macro_rules! named_enum {
    ($ty:ident { $($variant:ident = $name:literal),+ $(,)? }) => {
        impl $ty {
            /// The spec's name of the value.
            pub fn spec_name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }
        impl serde::Serialize for $ty {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.spec_name())
            }
        }
        impl<'de> serde::Deserialize<'de> for $ty {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let text = <String as serde::Deserialize>::deserialize(d)?;
                match text.as_str() {
                    $($name => Ok($ty::$variant),)+
                    other => Err(<D::Error as serde::de::Error>::custom(format!(
                        "{other:?} is not one of: {}",
                        [$($name),+].join(", ")
                    ))),
                }
            }
        }
    };
}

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
/// reference, `simulate`, and the kernel's `failure` (shaders/hand.wgsl), which mirrors it.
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
    /// Whether the state after step `step` (from 0) of a sampled revolution is a series
    /// sample.
    pub fn series_sample(&self, step: u32) -> bool {
        let every = self.series_every();
        every != 0 && (step + 1).is_multiple_of(every)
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

/// The long name (CF `long_name`) of a results column, by its name in any file: what the
/// manifest and the summaries record beside the units, so that the Python face labels every
/// variable without guessing. `None` for a name this does not know (a swept model
/// parameter: its caller names it). The orders and listed lines are read off the name.
pub fn long_name(column: &str) -> Option<String> {
    let fixed = match column {
        "index" => "grid index of the instance",
        "speed_rad_s" => "rotor speed",
        "kt" => "support stiffness",
        "kr" => "rub stiffness",
        "ramp_from_rad_s" => "ramp start speed",
        "ramp_to_rad_s" => "ramp end speed",
        "ramp_rate_rad_s2" => "ramp rate (angular acceleration)",
        "status" => "status of the run",
        "p2p_x_um" => "peak-to-peak disk displacement, x",
        "p2p_y_um" => "peak-to-peak disk displacement, y",
        "r_max_um" => "largest radial disk-to-stator distance",
        "rub_fraction" => "fraction of the samples in rub contact",
        "max_rub_force_n" => "largest normal rub force",
        "fail_rev" => "revolution at which the run failed",
        "settled_rev" => "revolution at which the sampled window began",
        "chaotic_until_rev" => "last revolution the response was chaotic",
        "lyapunov_per_rev" => "largest Lyapunov exponent",
        "poincare_clusters" => "number of Poincaré point clusters",
        "class" => "response class",
        "refined" => "whether the cell was computed or filled",
        "filled_from" => "grid index a filled cell copies",
        "peak_p2p_x_um" => "largest peak-to-peak disk displacement x over the ramp",
        "peak_speed_rad_s" => "speed of the largest 1X amplitude",
        "peak_amp_1x_um" => "largest 1X amplitude over the ramp",
        "rub_onset_speed_rad_s" => "speed at which rub begins",
        "rub_end_speed_rad_s" => "speed at which rub ends",
        "x0_um" => "initial disk offset, x",
        "y0_um" => "initial disk offset, y",
        "vx0_mm_s" => "initial disk velocity offset, x",
        "vy0_mm_s" => "initial disk velocity offset, y",
        "branch" => "continuation branch",
        "attractor" => "attractor the start reached",
        "count" => "number of starts that reached the attractor",
        "fraction" => "basin fraction",
        "representative" => "grid index of a member",
        "kind" => "attractor or long transient",
        "late_escape" => "whether the start left chaos inside its sampled window",
        "escape_rate_per_rev" => "escape rate from chaos (exponential maximum likelihood)",
        "escape_rate_lo" => "escape rate, lower end of its 90 % interval",
        "escape_rate_hi" => "escape rate, upper end of its 90 % interval",
        "lifetime_revs" => "mean lifetime of the chaotic transient",
        "from_rev" => "revolution after which escapes count",
        "until_rev" => "revolution up to which escapes are decided",
        "at_risk" => "starts still chaotic at from_rev",
        "escapes" => "starts that left chaos by until_rev",
        "censored" => "starts still chaotic when their escape could last be decided",
        "windows_at_risk" => "chaos windows spent chaotic by the at-risk starts",
        "rev" => "revolution (a chaos window's end)",
        "chaotic" => "starts still chaotic after the revolution",
        "escaped" => "starts that left chaos in the window ending at the revolution",
        "survival" => "Kaplan-Meier fraction of the at-risk starts still chaotic",
        "survival_fitted" => "survival of the fitted exponential",
        "fwd_1x_um" => "forward-whirl 1X amplitude (full spectrum)",
        "bwd_1x_um" => "backward-whirl 1X amplitude (full spectrum)",
        "whirl" => "whirl direction of the strongest lines",
        "zone_shaft" => "shaft vibration zone (ISO 7919-3 / 20816)",
        "zone_casing" => "casing vibration zone (ISO 10816-3 / 20816-3)",
        "up_p2p_x_um" => "peak-to-peak disk x on the up branch",
        "down_p2p_x_um" => "peak-to-peak disk x on the down branch",
        "up_class" => "response class on the up branch",
        "down_class" => "response class on the down branch",
        "peak" => "resonance peak number",
        "amp_um" => "peak amplitude",
        "phase_deg" => "phase lag at the peak",
        "n1_rad_s" => "lower half-power speed N1",
        "n2_rad_s" => "upper half-power speed N2",
        "af" => "amplification factor",
        "sm_required_pct" => "required separation margin (API 684)",
        "sm_actual_pct" => "actual separation margin",
        "passes" => "separation margin verdict",
        "band" => "half-power band status",
        "amplitude" => "what the peak amplitude is",
        "t_s" => "time",
        "amp_1x_um" => "1X amplitude of the disk x",
        "phase_1x_deg" => "1X phase lag behind the imbalance",
        "x_um" => "disk displacement from static, x",
        "y_um" => "disk displacement from static, y",
        "vx_mm_s" => "disk velocity, x",
        "vy_mm_s" => "disk velocity, y",
        "xc_um" => "stator displacement from static, x",
        "yc_um" => "stator displacement from static, y",
        "r_um" => "radial disk-to-stator distance",
        "rub_force_n" => "normal rub force",
        "ax_m_s2" => "casing acceleration, x",
        "ay_m_s2" => "casing acceleration, y",
        "freq_hz" => "frequency",
        "order" => "order (frequency over rotor speed)",
        "amp_x_um" => "spectral amplitude of the disk x",
        "amp_y_um" => "spectral amplitude of the disk y",
        "cage_turns" => "cage angle",
        "rotor_turns" => "rotor angle",
        _ => "",
    };
    if !fixed.is_empty() {
        return Some(fixed.to_string());
    }
    for (suffix, what) in [("_order", "order"), ("_amp_um", "amplitude")] {
        if let Some(k) = column
            .strip_prefix("line")
            .and_then(|r| r.strip_suffix(suffix))
        {
            return Some(format!(
                "{what} of the {} strongest line of the disk x",
                ordinal(k)?
            ));
        }
    }
    // hysteresis.csv: the run of the walked axis where the branches differ.
    for (prefix, end) in [("from_", "first"), ("to_", "last")] {
        if let Some(axis) = column.strip_prefix(prefix) {
            let name = long_name(axis).unwrap_or_else(|| axis.replace('_', " "));
            return Some(format!("{name}: {end} value where the branches differ"));
        }
    }
    if let Some(o) = column
        .strip_prefix("amp_")
        .and_then(|r| r.strip_suffix("_um"))
    {
        return Some(format!("{} amplitude of the disk x", o.to_uppercase()));
    }
    if let Some((kind, body)) = column.split_once('_')
        && matches!(kind, "u" | "w")
        && body.len() >= 2
    {
        let what = if kind == "u" {
            "displacement"
        } else {
            "velocity"
        };
        return Some(format!("scaled {what} {body} at the start"));
    }
    None
}

/// "1" → "first", up to the third (the listed lines).
fn ordinal(k: &str) -> Option<&'static str> {
    match k {
        "1" => Some("first"),
        "2" => Some("second"),
        "3" => Some("third"),
        _ => None,
    }
}

/// Each column's long name by its name, [`long_name`]'s or the column's own name.
pub fn long_name_map(columns: &[Column]) -> std::collections::BTreeMap<String, String> {
    columns
        .iter()
        .map(|c| {
            let name = long_name(c.name).unwrap_or_else(|| c.name.to_string());
            (c.name.to_string(), name)
        })
        .collect()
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

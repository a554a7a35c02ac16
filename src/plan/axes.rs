//! `[axes]`: what each axis varies and its values, parsed and checked value by value.

use crate::model::Params;
use crate::rotor::Rotor;
use anyhow::{Context, Result, bail};
use std::f64::consts::TAU;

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
/// The largest initial velocity offset accepted [mm/s] (1 km/s: far beyond any response, and
/// small enough that every quantity derived from it stays finite).
pub const MAX_OFFSET_MM_S: f64 = 1e6;

/// What an axis varies.
#[derive(Clone, Debug, PartialEq)]
pub enum AxisKind {
    /// Rotor speed; values in rad/s (`speed`) or rev/min (`speed_rpm`) as written.
    Speed { rpm: bool },
    /// A real-valued parameter of the paper's rotor (or group key).
    Param(String),
    /// A numeric field of a model file (its dotted name or an alias), with its unit.
    Field { key: String, unit: &'static str },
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
            AxisKind::Speed { .. }
                | AxisKind::Param(_)
                | AxisKind::Field { .. }
                | AxisKind::RampRate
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
    /// The unit of the axis's values as written in the spec.
    pub fn unit(&self) -> &'static str {
        match &self.kind {
            AxisKind::Speed { rpm: false } => "rad/s",
            AxisKind::Speed { rpm: true } => "rev/min",
            AxisKind::Param(key) => Params::unit(key).unwrap_or(""),
            AxisKind::Field { unit, .. } => unit,
            AxisKind::Initial(Offset::X | Offset::Y) => "µm",
            AxisKind::Initial(Offset::Vx | Offset::Vy) => "mm/s",
            AxisKind::Sample | AxisKind::Branch => "",
            AxisKind::RampRate => "rad/s^2",
        }
    }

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
/// The most values of one range axis: far beyond any map (16.7 million, 128 MiB of values),
/// and checked before the values are made (2^32 of them were 32 GiB, and aborted).
pub const MAX_AXIS_VALUES: u64 = 1 << 24;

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
            if num as u64 > MAX_AXIS_VALUES {
                bail!(
                    "axes.{name}.num = {num}: more than the {MAX_AXIS_VALUES} values an axis may have"
                );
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

/// What the parameter axes of a spec vary: the paper's rotor, or a model file's.
#[derive(Clone, Copy)]
pub(super) enum Space<'a> {
    Paper(&'a Params),
    File(&'a Rotor),
}

impl Space<'_> {
    /// The kind of the parameter axis `key`, if it names one.
    fn parameter(self, key: &str) -> Option<AxisKind> {
        match self {
            Space::Paper(_) => Params::is_numeric_key(key).then(|| AxisKind::Param(key.into())),
            Space::File(rotor) => rotor.unit(key).ok().map(|unit| AxisKind::Field {
                key: key.into(),
                unit,
            }),
        }
    }

    /// Why `key` is no axis, with the axes there are.
    fn unknown(self, key: &str) -> String {
        match self {
            Space::Paper(_) if Params::known_keys().contains(&key) => {
                " (not a real-valued parameter, so it cannot be swept)".to_string()
            }
            Space::Paper(_) => format!(
                " (axes are speed, speed_rpm, an initial offset x0_um, y0_um, vx0_mm_s, vy0_mm_s, or a real-valued parameter: {})",
                Params::known_keys()
                    .into_iter()
                    .filter(|k| Params::is_numeric_key(k))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Space::File(rotor) => format!(
                " ({}; the other axes are speed and speed_rpm)",
                rotor.unit(key).err().unwrap_or_default()
            ),
        }
    }

    /// Whether keys `a` and `b` set a parameter in common.
    fn overlap(self, a: &str, b: &str) -> bool {
        match self {
            Space::Paper(_) => Params::keys_overlap(a, b),
            Space::File(rotor) => match (rotor.resolve(a), rotor.resolve(b)) {
                (Ok(ta), Ok(tb)) => ta.iter().any(|t| tb.contains(t)),
                _ => false,
            },
        }
    }

    /// Refuses a value of `key` its parameter does not take.
    fn check(self, name: &str, key: &str, v: f64) -> Result<()> {
        match self {
            Space::Paper(base) => {
                let mut p = base.clone();
                p.set_f64(key, v)?;
                p.validate()
                    .with_context(|| format!("axes.{name}: value {v}"))?;
            }
            Space::File(rotor) => {
                let mut r = rotor.clone();
                r.set(key, v)
                    .map_err(|e| anyhow::anyhow!("axes.{name}: {e}"))?;
            }
        }
        Ok(())
    }
}

pub(super) fn parse_axes(
    table: &toml::Table,
    params: &toml::Table,
    space: Space,
    ramp: bool,
) -> Result<Vec<Axis>> {
    if table.is_empty() && !ramp {
        bail!("[axes] is empty: give at least a speed axis (speed = [..] or speed_rpm = [..])");
    }
    if table.is_empty() {
        bail!(
            "[axes] is empty: a ramp sweep needs at least one axis (its rates, ramp_rate = [..], or a parameter such as kr = [..])"
        );
    }
    let mut axes: Vec<Axis> = Vec::new();
    for (name, value) in table {
        let kind = match name.as_str() {
            "speed" => AxisKind::Speed { rpm: false },
            "speed_rpm" => AxisKind::Speed { rpm: true },
            "ramp_rate" if ramp => AxisKind::RampRate,
            "ramp_rate" => bail!("[axes]: `ramp_rate` varies the rate of a [ramp]: add one"),
            key if space.parameter(key).is_some() => space.parameter(key).expect("a parameter"),
            key if matches!(space, Space::Paper(_))
                && Offset::KEYS.iter().any(|(k, _)| *k == key) =>
            {
                AxisKind::Initial(
                    Offset::KEYS
                        .iter()
                        .find(|(k, _)| *k == key)
                        .expect("listed")
                        .1,
                )
            }
            key => {
                let hint = space.unknown(key);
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
            AxisKind::Param(key) | AxisKind::Field { key, .. } => {
                if let Some(p) = params.keys().find(|p| space.overlap(p, key)) {
                    bail!(
                        "[params].{p} and [axes].{key} set the same parameter: give it in one of them"
                    );
                }
                for other in &axes {
                    if let AxisKind::Param(k) | AxisKind::Field { key: k, .. } = &other.kind
                        && space.overlap(k, key)
                    {
                        bail!("[axes]: `{key}` and `{k}` set the same parameter");
                    }
                }
                for &v in &values {
                    space.check(name, key, v)?;
                }
            }
            AxisKind::Initial(o) => {
                let limit = match o {
                    Offset::X | Offset::Y => MAX_OFFSET_UM,
                    Offset::Vx | Offset::Vy => MAX_OFFSET_MM_S,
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

//! Model parameters (docs/model.md §3), presets (§5b), reading, overriding and validation.
//!
//! Everything is SI. The keys are the paper's symbols (`mrp`, `ktRH`, `kfLV`, `Cb`, …), as
//! `rotorsweep params` prints them; a group key (`kt`, `ct`, `kf`, `cf`, `kc`, `cc`, `mr`,
//! `mw`, `mb`) sets every member of its group at once.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// Where the rub clearance δ is measured from (docs/model.md §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RubReference {
    /// From the static equilibrium of disk − stator, averaged over one ball pass (default).
    Static,
    /// From the geometric axis, as the printed eq. 3 literally says.
    Geometric,
}

/// The full parameter set of the model, SI units (docs/model.md §3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Rotor mass at the disk [kg].
    pub mrp: f64,
    /// Rotor mass at the right bearing (inner race) [kg].
    #[serde(rename = "mrR")]
    pub mr_r: f64,
    #[serde(rename = "mrL")]
    pub mr_l: f64,
    /// Outer-race mass, right; not in the paper, chosen 2 kg (docs/model.md §3) [kg].
    #[serde(rename = "mwR")]
    pub mw_r: f64,
    #[serde(rename = "mwL")]
    pub mw_l: f64,
    /// Bearing-housing mass [kg].
    #[serde(rename = "mbR")]
    pub mb_r: f64,
    #[serde(rename = "mbL")]
    pub mb_l: f64,
    /// Stator (casing) mass [kg].
    pub mc: f64,
    /// Stiffness of each half shaft [N/m].
    pub k: f64,
    /// Absolute damping of the disk [N s/m].
    pub c: f64,
    /// Absolute damping of each rotor-at-bearing station [N s/m].
    pub crb: f64,
    /// Flexible-support stiffness, outer race − housing [N/m].
    #[serde(rename = "ktRH")]
    pub kt_rh: f64,
    #[serde(rename = "ktRV")]
    pub kt_rv: f64,
    #[serde(rename = "ktLH")]
    pub kt_lh: f64,
    #[serde(rename = "ktLV")]
    pub kt_lv: f64,
    /// Squeeze-film damping, outer race − housing [N s/m].
    #[serde(rename = "ctRH")]
    pub ct_rh: f64,
    #[serde(rename = "ctRV")]
    pub ct_rv: f64,
    #[serde(rename = "ctLH")]
    pub ct_lh: f64,
    #[serde(rename = "ctLV")]
    pub ct_lv: f64,
    /// Housing − stator stiffness [N/m] (printed 7.5e6; 7.5e8 in `paper_fig5`).
    #[serde(rename = "kfRH")]
    pub kf_rh: f64,
    #[serde(rename = "kfRV")]
    pub kf_rv: f64,
    #[serde(rename = "kfLH")]
    pub kf_lh: f64,
    #[serde(rename = "kfLV")]
    pub kf_lv: f64,
    /// Housing − stator damping [N s/m].
    #[serde(rename = "cfRH")]
    pub cf_rh: f64,
    #[serde(rename = "cfRV")]
    pub cf_rv: f64,
    #[serde(rename = "cfLH")]
    pub cf_lh: f64,
    #[serde(rename = "cfLV")]
    pub cf_lv: f64,
    /// Stator − foundation stiffness [N/m].
    #[serde(rename = "kcH")]
    pub kc_h: f64,
    #[serde(rename = "kcV")]
    pub kc_v: f64,
    /// Stator − foundation damping [N s/m].
    #[serde(rename = "ccH")]
    pub cc_h: f64,
    #[serde(rename = "ccV")]
    pub cc_v: f64,
    /// Rub contact stiffness [N/m]; 0 switches the rub off.
    pub kr: f64,
    /// Rub clearance δ [m].
    pub delta: f64,
    /// Rub friction coefficient; not in the paper, chosen 0.1 (docs/model.md §3).
    pub f: f64,
    /// Mass eccentricity [m].
    pub e: f64,
    /// Hertz contact constant [N/m^1.5].
    #[serde(rename = "Cb")]
    pub cb: f64,
    /// Radial bearing clearance [m].
    pub r0: f64,
    /// Number of balls.
    #[serde(rename = "Nb")]
    pub nb: u32,
    /// Outer-race radius [m] (only Ri/(Ro+Ri) matters).
    #[serde(rename = "Ro")]
    pub ro: f64,
    /// Inner-race radius [m].
    #[serde(rename = "Ri")]
    pub ri: f64,
    /// Gravitational acceleration [m/s²].
    pub g: f64,
    /// Cage angle of ball 1 at t = 0 [rad].
    pub cage_phase0: f64,
    /// Gravity on or off (off: bearings unloaded at rest, rub reference at the origin).
    pub gravity: bool,
    /// Where the rub clearance is measured from.
    pub rub_reference: RubReference,
    /// Friction sign s: +1 physical (CCW spin), −1 as printed in eq. 3 (docs/model.md §2.2).
    pub friction_sign: i32,
}

impl Default for Params {
    /// `paper_printed`: every value as printed, with mw = 2 kg, f = 0.1, s = +1, static rub
    /// reference (docs/model.md §3, §5b).
    fn default() -> Self {
        Params {
            mrp: 32.1,
            mr_r: 4.0,
            mr_l: 4.0,
            mw_r: 2.0,
            mw_l: 2.0,
            mb_r: 20.0,
            mb_l: 20.0,
            mc: 50.0,
            k: 2.5e7,
            c: 2100.0,
            crb: 1050.0,
            kt_rh: 2.5e6,
            kt_rv: 2.5e6,
            kt_lh: 2.5e6,
            kt_lv: 2.5e6,
            ct_rh: 1050.0,
            ct_rv: 1050.0,
            ct_lh: 1050.0,
            ct_lv: 1050.0,
            kf_rh: 7.5e6,
            kf_rv: 7.5e6,
            kf_lh: 7.5e6,
            kf_lv: 7.5e6,
            cf_rh: 2100.0,
            cf_rv: 2100.0,
            cf_lh: 2100.0,
            cf_lv: 2100.0,
            kc_h: 2.5e9,
            kc_v: 2.5e9,
            cc_h: 2100.0,
            cc_v: 2100.0,
            kr: 2.5e7,
            delta: 1.0e-5,
            f: 0.1,
            e: 1.0e-5,
            cb: 13.34e9,
            r0: 5.0e-6,
            nb: 8,
            ro: 63.9e-3,
            ri: 40.1e-3,
            g: 9.81,
            cage_phase0: 0.0,
            gravity: true,
            rub_reference: RubReference::Static,
            friction_sign: 1,
        }
    }
}

/// A parameter error: names the key and the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("unknown parameter key `{key}`{hint}")]
    UnknownKey { key: String, hint: String },
    #[error("parameter `{key}` = {value}: {reason}")]
    BadValue {
        key: String,
        value: String,
        reason: String,
    },
    #[error("unknown preset `{name}` (known presets: {known})")]
    UnknownPreset { name: String, known: String },
    #[error("`{first}` and `{second}` set the same parameter: give one of them")]
    Conflict { first: String, second: String },
}

impl ParamError {
    /// The error with a group member's key named as it was given: `kt = 0` is refused as
    /// "`kt` = 0: must be > 0 (it sets ktRH, …)", not by a key the user never wrote.
    pub fn as_given<'a>(self, given: impl IntoIterator<Item = &'a String>) -> ParamError {
        let given: Vec<&str> = given.into_iter().map(String::as_str).collect();
        match self {
            ParamError::BadValue { key, value, reason } if !given.contains(&key.as_str()) => {
                match GROUP_KEYS
                    .iter()
                    .find(|(g, members)| members.contains(&key.as_str()) && given.contains(g))
                {
                    Some((g, members)) => ParamError::BadValue {
                        key: g.to_string(),
                        value,
                        reason: format!("{reason} (it sets {})", members.join(", ")),
                    },
                    None => ParamError::BadValue { key, value, reason },
                }
            }
            other => other,
        }
    }
}

fn bad(key: &str, value: impl fmt::Display, reason: impl Into<String>) -> ParamError {
    ParamError::BadValue {
        key: key.to_string(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// Group keys: one name for a set of identical members (`kt` sets all four support springs).
pub const GROUP_KEYS: &[(&str, &[&str])] = &[
    ("kt", &["ktRH", "ktRV", "ktLH", "ktLV"]),
    ("ct", &["ctRH", "ctRV", "ctLH", "ctLV"]),
    ("kf", &["kfRH", "kfRV", "kfLH", "kfLV"]),
    ("cf", &["cfRH", "cfRV", "cfLH", "cfLV"]),
    ("kc", &["kcH", "kcV"]),
    ("cc", &["ccH", "ccV"]),
    ("mr", &["mrR", "mrL"]),
    ("mw", &["mwR", "mwL"]),
    ("mb", &["mbR", "mbL"]),
];

/// How a numeric key is validated.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Rule {
    Positive,
    NonNegative,
    Finite,
}

/// Every real-valued key, with its validation rule and its SI unit (docs/model.md §3).
const NUMERIC_KEYS: &[(&str, Rule, &str)] = &[
    ("mrp", Rule::Positive, "kg"),
    ("mrR", Rule::Positive, "kg"),
    ("mrL", Rule::Positive, "kg"),
    ("mwR", Rule::Positive, "kg"),
    ("mwL", Rule::Positive, "kg"),
    ("mbR", Rule::Positive, "kg"),
    ("mbL", Rule::Positive, "kg"),
    ("mc", Rule::Positive, "kg"),
    ("k", Rule::Positive, "N/m"),
    ("c", Rule::NonNegative, "N s/m"),
    ("crb", Rule::NonNegative, "N s/m"),
    ("ktRH", Rule::Positive, "N/m"),
    ("ktRV", Rule::Positive, "N/m"),
    ("ktLH", Rule::Positive, "N/m"),
    ("ktLV", Rule::Positive, "N/m"),
    ("ctRH", Rule::NonNegative, "N s/m"),
    ("ctRV", Rule::NonNegative, "N s/m"),
    ("ctLH", Rule::NonNegative, "N s/m"),
    ("ctLV", Rule::NonNegative, "N s/m"),
    ("kfRH", Rule::Positive, "N/m"),
    ("kfRV", Rule::Positive, "N/m"),
    ("kfLH", Rule::Positive, "N/m"),
    ("kfLV", Rule::Positive, "N/m"),
    ("cfRH", Rule::NonNegative, "N s/m"),
    ("cfRV", Rule::NonNegative, "N s/m"),
    ("cfLH", Rule::NonNegative, "N s/m"),
    ("cfLV", Rule::NonNegative, "N s/m"),
    ("kcH", Rule::Positive, "N/m"),
    ("kcV", Rule::Positive, "N/m"),
    ("ccH", Rule::NonNegative, "N s/m"),
    ("ccV", Rule::NonNegative, "N s/m"),
    // kr = 0 is the paper's "no rub" case (Table 2, Fig. 6a).
    ("kr", Rule::NonNegative, "N/m"),
    ("delta", Rule::NonNegative, "m"),
    ("f", Rule::NonNegative, ""),
    ("e", Rule::NonNegative, "m"),
    ("Cb", Rule::Positive, "N/m^1.5"),
    ("r0", Rule::NonNegative, "m"),
    ("Ro", Rule::Positive, "m"),
    ("Ri", Rule::Positive, "m"),
    ("g", Rule::NonNegative, "m/s^2"),
    ("cage_phase0", Rule::Finite, "rad"),
];

/// The largest ball count the kernels accept (their ball loop is bounded by it).
pub const MAX_BALLS: u32 = 64;

macro_rules! numeric_field {
    ($params:expr, $key:expr, $($ref:tt)+) => {
        match $key {
            "mrp" => Some($($ref)+ $params.mrp),
            "mrR" => Some($($ref)+ $params.mr_r),
            "mrL" => Some($($ref)+ $params.mr_l),
            "mwR" => Some($($ref)+ $params.mw_r),
            "mwL" => Some($($ref)+ $params.mw_l),
            "mbR" => Some($($ref)+ $params.mb_r),
            "mbL" => Some($($ref)+ $params.mb_l),
            "mc" => Some($($ref)+ $params.mc),
            "k" => Some($($ref)+ $params.k),
            "c" => Some($($ref)+ $params.c),
            "crb" => Some($($ref)+ $params.crb),
            "ktRH" => Some($($ref)+ $params.kt_rh),
            "ktRV" => Some($($ref)+ $params.kt_rv),
            "ktLH" => Some($($ref)+ $params.kt_lh),
            "ktLV" => Some($($ref)+ $params.kt_lv),
            "ctRH" => Some($($ref)+ $params.ct_rh),
            "ctRV" => Some($($ref)+ $params.ct_rv),
            "ctLH" => Some($($ref)+ $params.ct_lh),
            "ctLV" => Some($($ref)+ $params.ct_lv),
            "kfRH" => Some($($ref)+ $params.kf_rh),
            "kfRV" => Some($($ref)+ $params.kf_rv),
            "kfLH" => Some($($ref)+ $params.kf_lh),
            "kfLV" => Some($($ref)+ $params.kf_lv),
            "cfRH" => Some($($ref)+ $params.cf_rh),
            "cfRV" => Some($($ref)+ $params.cf_rv),
            "cfLH" => Some($($ref)+ $params.cf_lh),
            "cfLV" => Some($($ref)+ $params.cf_lv),
            "kcH" => Some($($ref)+ $params.kc_h),
            "kcV" => Some($($ref)+ $params.kc_v),
            "ccH" => Some($($ref)+ $params.cc_h),
            "ccV" => Some($($ref)+ $params.cc_v),
            "kr" => Some($($ref)+ $params.kr),
            "delta" => Some($($ref)+ $params.delta),
            "f" => Some($($ref)+ $params.f),
            "e" => Some($($ref)+ $params.e),
            "Cb" => Some($($ref)+ $params.cb),
            "r0" => Some($($ref)+ $params.r0),
            "Ro" => Some($($ref)+ $params.ro),
            "Ri" => Some($($ref)+ $params.ri),
            "g" => Some($($ref)+ $params.g),
            "cage_phase0" => Some($($ref)+ $params.cage_phase0),
            _ => None,
        }
    };
}

/// The names of the presets (docs/model.md §5b).
pub const PRESETS: &[&str] = &[
    "paper_printed",
    "paper_fig5",
    "paper_literal_friction",
    "fig6a",
    "fig6b",
    "fig6c",
    "fig6d",
    "fig6e",
    "fig6f",
];

impl Params {
    /// A named preset (docs/model.md §5b). The Table 2 conditions set kt and kr of `paper_printed`.
    pub fn preset(name: &str) -> Result<Params, ParamError> {
        let mut p = Params::default();
        let table2 = |p: &mut Params, kt: f64, kr: f64| {
            p.set_f64("kt", kt).expect("kt is a key");
            p.kr = kr;
        };
        match name {
            "paper_printed" => {}
            "paper_fig5" => p.set_f64("kf", 7.5e8).expect("kf is a key"),
            "paper_literal_friction" => p.friction_sign = -1,
            "fig6a" => table2(&mut p, 2.5e7, 0.0),
            "fig6b" => table2(&mut p, 2.5e7, 2.5e7),
            "fig6c" => table2(&mut p, 2.5e6, 2.5e7),
            "fig6d" => table2(&mut p, 2.5e8, 2.5e7),
            "fig6e" => table2(&mut p, 2.5e7, 1.25e8),
            "fig6f" => table2(&mut p, 2.5e7, 5e6),
            _ => {
                return Err(ParamError::UnknownPreset {
                    name: name.to_string(),
                    known: PRESETS.join(", "),
                });
            }
        }
        Ok(p)
    }

    /// Every key `set` accepts: the real-valued keys, the group keys and the option keys.
    pub fn known_keys() -> Vec<&'static str> {
        let mut keys: Vec<&str> = NUMERIC_KEYS.iter().map(|(k, _, _)| *k).collect();
        keys.extend(GROUP_KEYS.iter().map(|(k, _)| *k));
        keys.extend(["Nb", "gravity", "rub_reference", "friction_sign"]);
        keys
    }

    /// Whether `key` names a real-valued parameter (or group) that a sweep axis can vary.
    /// The SI unit of a real-valued key (a group key: its members'), empty for a ratio.
    pub fn unit(key: &str) -> Option<&'static str> {
        let member = GROUP_KEYS
            .iter()
            .find(|(g, _)| *g == key)
            .map_or(key, |(_, members)| members[0]);
        NUMERIC_KEYS
            .iter()
            .find(|(k, _, _)| *k == member)
            .map(|(_, _, unit)| *unit)
    }

    pub fn is_numeric_key(key: &str) -> bool {
        NUMERIC_KEYS.iter().any(|(k, _, _)| *k == key) || GROUP_KEYS.iter().any(|(k, _)| *k == key)
    }

    fn unknown(key: &str) -> ParamError {
        let known = Params::known_keys();
        let close: Vec<&str> = known
            .iter()
            .copied()
            .filter(|k| k.eq_ignore_ascii_case(key))
            .collect();
        let hint = if close.is_empty() {
            format!(" (known keys: {})", known.join(", "))
        } else {
            format!(" (did you mean `{}`?)", close.join("`, `"))
        };
        ParamError::UnknownKey {
            key: key.to_string(),
            hint,
        }
    }

    /// The real-valued field behind a (non-group) key.
    fn numeric_mut(&mut self, key: &str) -> Option<&mut f64> {
        numeric_field!(self, key, &mut)
    }

    fn numeric(&self, key: &str) -> Option<f64> {
        numeric_field!(self, key, &).copied()
    }

    /// The value of a real-valued key; a group key reads its first member.
    pub fn get_f64(&self, key: &str) -> Result<f64, ParamError> {
        let member = GROUP_KEYS
            .iter()
            .find(|(g, _)| *g == key)
            .map_or(key, |(_, m)| m[0]);
        self.numeric(member).ok_or_else(|| Params::unknown(key))
    }

    /// Sets a real-valued key (or every member of a group key). Not validated here.
    pub fn set_f64(&mut self, key: &str, value: f64) -> Result<(), ParamError> {
        if let Some((_, members)) = GROUP_KEYS.iter().find(|(g, _)| *g == key) {
            for m in *members {
                *self.numeric_mut(m).expect("group members are keys") = value;
            }
            return Ok(());
        }
        match self.numeric_mut(key) {
            Some(v) => {
                *v = value;
                Ok(())
            }
            None => Err(Params::unknown(key)),
        }
    }

    /// Sets any key from a TOML value (as read from a parameter file).
    pub fn set_value(&mut self, key: &str, value: &toml::Value) -> Result<(), ParamError> {
        let shown = value.to_string();
        match key {
            "Nb" => {
                let n = value
                    .as_integer()
                    .ok_or_else(|| bad(key, &shown, "must be an integer"))?;
                if n < 1 || n > MAX_BALLS as i64 {
                    return Err(bad(key, n, format!("must be between 1 and {MAX_BALLS}")));
                }
                self.nb = n as u32;
            }
            "gravity" => {
                self.gravity = match value {
                    toml::Value::Boolean(b) => *b,
                    toml::Value::String(s) => parse_switch(key, s)?,
                    _ => return Err(bad(key, &shown, "must be true/false (or on/off)")),
                }
            }
            "rub_reference" => {
                let s = value
                    .as_str()
                    .ok_or_else(|| bad(key, &shown, "must be \"static\" or \"geometric\""))?;
                self.rub_reference = parse_rub_reference(s)?;
            }
            "friction_sign" => {
                let s = value
                    .as_integer()
                    .or_else(|| {
                        value
                            .as_float()
                            .filter(|x| x.fract() == 0.0)
                            .map(|x| x as i64)
                    })
                    .ok_or_else(|| bad(key, &shown, "must be +1 or -1"))?;
                if s != 1 && s != -1 {
                    return Err(bad(key, s, "must be +1 or -1"));
                }
                self.friction_sign = s as i32;
            }
            _ => {
                if !Params::is_numeric_key(key) {
                    return Err(Params::unknown(key));
                }
                let x = match value {
                    toml::Value::Float(x) => *x,
                    toml::Value::Integer(i) => *i as f64,
                    _ => return Err(bad(key, &shown, "must be a number")),
                };
                self.set_f64(key, x)?;
            }
        }
        Ok(())
    }

    /// Sets a key from a command-line string (`--set KEY=VALUE`).
    pub fn set_str(&mut self, key: &str, text: &str) -> Result<(), ParamError> {
        let text = text.trim();
        let value = match key {
            "gravity" => toml::Value::Boolean(parse_switch(key, text)?),
            "rub_reference" => toml::Value::String(text.to_string()),
            "Nb" | "friction_sign" => toml::Value::Integer(
                text.trim_start_matches('+')
                    .parse()
                    .map_err(|_| bad(key, text, "must be an integer"))?,
            ),
            _ if Params::is_numeric_key(key) => toml::Value::Float(
                text.parse()
                    .map_err(|_| bad(key, text, "must be a number"))?,
            ),
            _ => return Err(Params::unknown(key)),
        };
        self.set_value(key, &value)
    }

    /// Whether two keys set a common parameter: equal, or a group key and one of its
    /// members (`kt` and `ktRH`).
    pub fn keys_overlap(a: &str, b: &str) -> bool {
        fn members(k: &str) -> Vec<&str> {
            GROUP_KEYS
                .iter()
                .find(|(g, _)| *g == k)
                .map_or_else(|| vec![k], |(_, m)| m.to_vec())
        }
        let (ma, mb) = (members(a), members(b));
        ma.iter().any(|x| mb.contains(x))
    }

    /// Refuses a set of keys given together (one table, one command line) in which two set
    /// the same parameter: their order would decide the value, and a TOML table has none.
    pub fn check_distinct<'a>(keys: impl IntoIterator<Item = &'a str>) -> Result<(), ParamError> {
        let keys: Vec<&str> = keys.into_iter().collect();
        for (i, a) in keys.iter().enumerate() {
            if let Some(b) = keys[..i].iter().find(|b| Params::keys_overlap(a, b)) {
                return Err(ParamError::Conflict {
                    first: b.to_string(),
                    second: a.to_string(),
                });
            }
        }
        Ok(())
    }

    /// Applies every key of a TOML table on top of `self`; refuses a group key together
    /// with one of its members.
    pub fn apply_table(&mut self, table: &toml::Table) -> Result<(), ParamError> {
        Params::check_distinct(table.keys().map(String::as_str))?;
        for (key, value) in table {
            self.set_value(key, value)?;
        }
        Ok(())
    }

    /// Reads a parameter file (TOML, or JSON by extension `.json`) as overrides of `self`.
    pub fn apply_file(&mut self, path: &Path) -> anyhow::Result<()> {
        use anyhow::Context;
        let text = crate::io::read_text_limited(path, 1 << 20, "parameter file")?;
        let table: toml::Table = if path.extension().is_some_and(|e| e == "json") {
            serde_json::from_str(&text)
                .with_context(|| format!("{} is not a JSON object of parameters", path.display()))?
        } else {
            crate::io::parse_toml(&text)
                .with_context(|| format!("{} is not valid TOML", path.display()))?
        };
        self.apply_table(&table)
            .with_context(|| format!("in parameter file {}", path.display()))?;
        Ok(())
    }

    /// Checks every value before anything runs (docs/model.md §3): positive masses and
    /// stiffnesses, non-negative damping and clearances, finite values, 1 ≤ Nb ≤ 64.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (key, rule, _) in NUMERIC_KEYS {
            let v = self.numeric(key).expect("listed keys exist");
            if !v.is_finite() {
                return Err(bad(key, v, "must be finite"));
            }
            match rule {
                Rule::Positive if v <= 0.0 => return Err(bad(key, v, "must be > 0")),
                Rule::NonNegative if v < 0.0 => return Err(bad(key, v, "must be >= 0")),
                _ => {}
            }
        }
        if self.nb < 1 || self.nb > MAX_BALLS {
            return Err(bad(
                "Nb",
                self.nb,
                format!("must be between 1 and {MAX_BALLS}"),
            ));
        }
        if self.friction_sign != 1 && self.friction_sign != -1 {
            return Err(bad("friction_sign", self.friction_sign, "must be +1 or -1"));
        }
        Ok(())
    }

    /// The full parameter set as TOML that `--params` reads back.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("parameters serialise")
    }

    /// Cage-to-shaft speed ratio Ri/(Ro+Ri) (seed eq. for ω_cage, docs/model.md §2.1).
    pub fn cage_ratio(&self) -> f64 {
        self.ri / (self.ro + self.ri)
    }

    /// Ball-passage order BN = Nb·Ri/(Ro+Ri) (docs/model.md §2.1).
    pub fn ball_pass_order(&self) -> f64 {
        self.nb as f64 * self.cage_ratio()
    }
}

fn parse_switch(key: &str, s: &str) -> Result<bool, ParamError> {
    match s.to_ascii_lowercase().as_str() {
        "on" | "true" | "yes" | "1" => Ok(true),
        "off" | "false" | "no" | "0" => Ok(false),
        _ => Err(bad(key, s, "must be on/off (or true/false)")),
    }
}

fn parse_rub_reference(s: &str) -> Result<RubReference, ParamError> {
    match s {
        "static" => Ok(RubReference::Static),
        "geometric" => Ok(RubReference::Geometric),
        _ => Err(bad(
            "rub_reference",
            format!("\"{s}\""),
            "must be \"static\" or \"geometric\"",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_group_value_is_named_by_the_group_key_as_given() {
        let mut p = Params::preset("paper_printed").unwrap();
        let table: toml::Table = toml::from_str("kt = 0.0").unwrap();
        p.apply_table(&table).unwrap();
        let e = p.validate().unwrap_err().as_given(table.keys()).to_string();
        assert_eq!(
            e,
            "parameter `kt` = 0: must be > 0 (it sets ktRH, ktRV, ktLH, ktLV)"
        );
        // A member given by its own name keeps it.
        let mut p = Params::preset("paper_printed").unwrap();
        let table: toml::Table = toml::from_str("ktLV = 0.0").unwrap();
        p.apply_table(&table).unwrap();
        let e = p.validate().unwrap_err().as_given(table.keys()).to_string();
        assert_eq!(e, "parameter `ktLV` = 0: must be > 0");
    }

    #[test]
    fn every_serialised_number_is_a_settable_key() {
        let table: toml::Table = toml::from_str(&Params::default().to_toml()).unwrap();
        for (key, value) in &table {
            if value.is_float() {
                assert!(
                    NUMERIC_KEYS.iter().any(|(k, _, _)| k == key),
                    "{key} missing from NUMERIC_KEYS"
                );
            }
        }
        assert_eq!(
            table.values().filter(|v| v.is_float()).count(),
            NUMERIC_KEYS.len()
        );
    }

    #[test]
    fn toml_round_trip_is_exact() {
        let p = Params::preset("fig6e").unwrap();
        let back: Params = toml::from_str(&p.to_toml()).unwrap();
        assert_eq!(p, back);
    }
}

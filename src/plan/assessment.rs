//! `[assessment]`: what an engineer assesses a run against — the operating range that the
//! critical speeds' separation margins are measured from (analysis::criticals, API 684), and
//! the machine group and support whose casing vibration zones apply (analysis::zones).

use crate::analysis::zones::Group;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

/// `[assessment]` as written in the spec.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AssessmentSpec {
    /// The operating range [rad/s]: minimum operating and maximum continuous speed (a list
    /// as written, so that a third value is refused rather than dropped).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub operating_range: Option<Vec<f64>>,
    /// The same in r/min (one of the two).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub operating_range_rpm: Option<Vec<f64>>,
    /// ISO 10816-3 / 20816-3 machine group of the casing zones: 1 (above 300 kW) or 2
    /// (15–300 kW).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub machine_group: Option<u32>,
    /// The support of the casing zones: "rigid" or "flexible" (default rigid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<String>,
}

/// A validated `[assessment]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Assessment {
    /// Minimum operating and maximum continuous speed [rad/s].
    pub operating_range: Option<(f64, f64)>,
    /// The casing zones' machine group and whether the support is rigid; `None` without
    /// `machine_group`.
    pub casing: Option<(Group, bool)>,
}

/// rad/s per r/min.
pub const RAD_S_PER_RPM: f64 = std::f64::consts::TAU / 60.0;

impl AssessmentSpec {
    /// Refuses a range that is not two finite speeds > 0 in increasing order, or given
    /// both in rad/s and in r/min, naming the key.
    pub fn validate(&self) -> Result<Assessment> {
        let range = match (&self.operating_range, &self.operating_range_rpm) {
            (Some(_), Some(_)) => {
                bail!("[assessment] operating_range and operating_range_rpm: give the range once")
            }
            (Some(r), None) => Some(("assessment.operating_range", r, 1.0)),
            (None, Some(r)) => Some(("assessment.operating_range_rpm", r, RAD_S_PER_RPM)),
            (None, None) => None,
        };
        let operating_range = match range {
            None => None,
            Some((key, values, _)) if values.len() != 2 => bail!(
                "{key} holds {} speeds: give two, the minimum operating and the maximum continuous speed",
                values.len()
            ),
            Some((key, values, scale)) => {
                let (lo, hi) = (values[0], values[1]);
                if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
                    bail!(
                        "{key} = [{lo}, {hi}]: the minimum operating and the maximum continuous speed, finite, > 0 and in increasing order"
                    );
                }
                Some((lo * scale, hi * scale))
            }
        };
        let rigid = match self.support.as_deref() {
            None | Some("rigid") => true,
            Some("flexible") => false,
            Some(other) => bail!(
                "assessment.support = {other:?}: \"rigid\" or \"flexible\" (ISO 10816-3 / 20816-3)"
            ),
        };
        let casing = match self.machine_group {
            None if self.support.is_some() => bail!(
                "assessment.support without assessment.machine_group: the casing zones need the group (1 or 2)"
            ),
            None => None,
            Some(1) => Some((Group::One, rigid)),
            Some(2) => Some((Group::Two, rigid)),
            Some(g) => bail!(
                "assessment.machine_group = {g}: 1 (above 300 kW) or 2 (15–300 kW), ISO 10816-3 / 20816-3"
            ),
        };
        Ok(Assessment {
            operating_range,
            casing,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_range_is_read_in_rad_s_or_rpm_and_bad_ones_are_refused_by_name() {
        let a = AssessmentSpec {
            operating_range_rpm: Some(vec![6000.0, 12000.0]),
            ..Default::default()
        };
        // 6000 r/min is 100 revolutions a second: 200π rad/s.
        let (lo, hi) = a.validate().unwrap().operating_range.unwrap();
        let pi = std::f64::consts::PI;
        assert!((lo - 200.0 * pi).abs() < 1e-9 && (hi - 400.0 * pi).abs() < 1e-9);
        for (spec, key) in [
            (
                AssessmentSpec {
                    operating_range: Some(vec![2000.0, 1000.0]),
                    ..Default::default()
                },
                "assessment.operating_range =",
            ),
            (
                AssessmentSpec {
                    operating_range_rpm: Some(vec![0.0, 1000.0]),
                    ..Default::default()
                },
                "assessment.operating_range_rpm",
            ),
            (
                AssessmentSpec {
                    operating_range: Some(vec![1.0, 2.0]),
                    operating_range_rpm: Some(vec![1.0, 2.0]),
                    ..Default::default()
                },
                "give the range once",
            ),
            (
                AssessmentSpec {
                    operating_range: Some(vec![1400.0, 1500.0, 1600.0]),
                    ..Default::default()
                },
                "assessment.operating_range holds 3 speeds: give two",
            ),
            (
                AssessmentSpec {
                    operating_range_rpm: Some(vec![1400.0]),
                    ..Default::default()
                },
                "assessment.operating_range_rpm holds 1 speeds: give two",
            ),
            (
                AssessmentSpec {
                    machine_group: Some(3),
                    ..Default::default()
                },
                "assessment.machine_group = 3",
            ),
            (
                AssessmentSpec {
                    machine_group: Some(1),
                    support: Some("soft".into()),
                    ..Default::default()
                },
                "assessment.support = \"soft\"",
            ),
            (
                AssessmentSpec {
                    support: Some("rigid".into()),
                    ..Default::default()
                },
                "without assessment.machine_group",
            ),
        ] {
            let e = spec.validate().unwrap_err().to_string();
            assert!(e.contains(key), "{e}");
        }
        assert_eq!(
            AssessmentSpec::default().validate().unwrap(),
            Assessment {
                operating_range: None,
                casing: None
            }
        );
        let flexible = AssessmentSpec {
            machine_group: Some(2),
            support: Some("flexible".into()),
            ..Default::default()
        };
        assert_eq!(
            flexible.validate().unwrap().casing,
            Some((Group::Two, false))
        );
    }
}

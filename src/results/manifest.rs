//! `manifest.json`: what was run, how, and where the arrays are.

use crate::sweep::spec::{Plan, SweepSpec};
use crate::sweep::{BackendInfo, Integration};
use crate::vocab::Precision;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct AxisRecord {
    pub name: String,
    pub unit: String,
    pub values: Vec<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ArrayRecord {
    pub file: String,
    pub shape: Vec<u64>,
    /// numpy dtype string: `<f4` or `<f8`.
    pub dtype: String,
    /// Meaning of the last axis.
    pub columns: Vec<String>,
    /// Series only: samples per revolution (dt = 2π/(ω·samples_per_rev)).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub samples_per_rev: Option<u32>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Files {
    pub instances: String,
    pub poincare: ArrayRecord,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub series: Option<ArrayRecord>,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct StatusCounts {
    pub ok: u64,
    pub nonfinite: u64,
    pub diverged: u64,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Timings {
    /// Validation, static equilibria and coefficients.
    pub setup_s: f64,
    /// Integration on the backend.
    pub integrate_s: f64,
    /// Writing the files.
    pub write_s: f64,
    pub total_s: f64,
    /// Instance-steps per second of integration.
    pub inst_steps_per_s: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    pub program: String,
    pub program_version: String,
    /// The spec as run (preset, params, axes, integration, outputs).
    pub spec: SweepSpec,
    pub instance_count: u64,
    /// Axis lengths, first axis slowest: instances.csv rows and array rows are in this
    /// C order, so `poincare.reshape(*grid_shape, sampled_revs, 4)` works.
    pub grid_shape: Vec<usize>,
    pub axes: Vec<AxisRecord>,
    pub integration: Integration,
    pub precision: Precision,
    pub backend: BackendInfo,
    pub files: Files,
    pub status_counts: StatusCounts,
    pub timings: Timings,
}

fn dtype(p: Precision) -> String {
    match p {
        Precision::F32 => "<f4".into(),
        Precision::F64 => "<f8".into(),
    }
}

impl Manifest {
    pub fn new(plan: &Plan, backend: BackendInfo) -> Self {
        let integ = plan.integration;
        let precision = backend.precision;
        Manifest {
            program: "rotorsweep".into(),
            program_version: env!("CARGO_PKG_VERSION").into(),
            spec: plan.spec.clone(),
            instance_count: plan.count,
            grid_shape: plan.axes.iter().map(|a| a.values.len()).collect(),
            axes: plan
                .axes
                .iter()
                .map(|a| AxisRecord {
                    name: a.name.clone(),
                    unit: match a.name.as_str() {
                        "speed" => "rad/s",
                        "speed_rpm" => "rev/min",
                        _ => "SI",
                    }
                    .into(),
                    values: a.values.clone(),
                })
                .collect(),
            integration: integ,
            precision,
            backend,
            files: Files {
                instances: super::INSTANCES.into(),
                poincare: ArrayRecord {
                    file: super::POINCARE.into(),
                    shape: vec![plan.count, integ.sampled_revs as u64, 4],
                    dtype: dtype(precision),
                    columns: super::POINCARE_COLUMNS
                        .iter()
                        .map(|s| s.to_string())
                        .collect(),
                    samples_per_rev: None,
                },
                series: (integ.series_per_rev > 0).then(|| ArrayRecord {
                    file: super::SERIES.into(),
                    shape: vec![plan.count, integ.series_len() as u64, 2],
                    dtype: dtype(precision),
                    columns: super::SERIES_COLUMNS
                        .iter()
                        .map(|s| s.to_string())
                        .collect(),
                    samples_per_rev: Some(integ.series_per_rev),
                }),
            },
            status_counts: StatusCounts::default(),
            timings: Timings::default(),
        }
    }
}

//! Reading a finished results directory back.

use super::manifest::Manifest;
use super::{INSTANCES, MANIFEST};
use crate::sweep::spec::Plan;
use anyhow::{Context, Result, bail};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A results directory, loaded.
pub struct Results {
    pub dir: PathBuf,
    pub manifest: Manifest,
    /// The plan rebuilt from the manifest's spec.
    pub plan: Plan,
    pub header: Vec<String>,
    /// instances.csv rows as strings, in grid order.
    pub rows: Vec<Vec<String>>,
    /// poincare.npy, flattened (instance, revolution, 4), as f64.
    pub poincare: Vec<f64>,
    /// series.npy, flattened (instance, sample, 2), when present.
    pub series: Option<Vec<f64>>,
}

fn read_npy(path: &Path) -> Result<(Vec<u64>, Vec<f64>)> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let npy = npyz::NpyFile::new(&bytes[..])
        .with_context(|| format!("{} is not an NPY file", path.display()))?;
    let shape = npy.shape().to_vec();
    let damaged = || format!("{} is truncated or damaged", path.display());
    let data = match npy.dtype() {
        npyz::DType::Plain(t) if t.to_string() == "<f4" => npy
            .into_vec::<f32>()
            .with_context(damaged)?
            .into_iter()
            .map(f64::from)
            .collect(),
        npyz::DType::Plain(t) if t.to_string() == "<f8" => {
            npy.into_vec::<f64>().with_context(damaged)?
        }
        other => bail!("{}: unexpected dtype {other:?}", path.display()),
    };
    Ok((shape, data))
}

impl Results {
    pub fn open(dir: &Path) -> Result<Results> {
        if !dir.is_dir() {
            bail!("{} is not a results directory", dir.display());
        }
        let manifest_path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&manifest_path).with_context(|| {
            format!(
                "{} has no {MANIFEST}: not a finished rotorsweep sweep",
                dir.display()
            )
        })?;
        let manifest: Manifest = serde_json::from_str(&text)
            .with_context(|| format!("{} is not a rotorsweep manifest", manifest_path.display()))?;
        let plan = Plan::reopen(manifest.spec.clone()).with_context(|| {
            format!("the spec in {} does not validate", manifest_path.display())
        })?;
        if plan.count != manifest.instance_count {
            bail!(
                "{}: instance_count {} does not match its spec ({})",
                manifest_path.display(),
                manifest.instance_count,
                plan.count
            );
        }
        let csv_path = dir.join(INSTANCES);
        let csv = std::fs::read_to_string(&csv_path)
            .with_context(|| format!("cannot read {}", csv_path.display()))?;
        let mut lines = csv.lines();
        let header: Vec<String> = lines
            .next()
            .with_context(|| format!("{} is empty", csv_path.display()))?
            .split(',')
            .map(str::to_string)
            .collect();
        let rows: Vec<Vec<String>> = lines
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        if rows.len() as u64 != plan.count || rows.iter().any(|r| r.len() != header.len()) {
            bail!(
                "{}: expected {} rows of {} columns (truncated or foreign file)",
                csv_path.display(),
                plan.count,
                header.len()
            );
        }
        let (shape, poincare) = read_npy(&dir.join(&manifest.files.poincare.file))?;
        if shape != manifest.files.poincare.shape {
            bail!(
                "{}: shape {shape:?} does not match the manifest",
                manifest.files.poincare.file
            );
        }
        let series = match &manifest.files.series {
            Some(rec) => {
                let (shape, data) = read_npy(&dir.join(&rec.file))?;
                if shape != rec.shape {
                    bail!("{}: shape {shape:?} does not match the manifest", rec.file);
                }
                Some(data)
            }
            None => None,
        };
        Ok(Results {
            dir: dir.to_path_buf(),
            manifest,
            plan,
            header,
            rows,
            poincare,
            series,
        })
    }

    /// Column index by name.
    pub fn column(&self, name: &str) -> Result<usize> {
        self.header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("instances.csv has no column {name}"))
    }

    /// A numeric cell (NaN for an empty or `nan` cell).
    pub fn value(&self, row: usize, column: usize) -> f64 {
        self.rows[row][column].parse().unwrap_or(f64::NAN)
    }

    /// The Poincaré points of instance `g`: (x µm, y µm, vx mm/s, vy mm/s) per revolution.
    pub fn poincare_of(&self, g: usize) -> Vec<[f64; 4]> {
        let n = self.plan.integration.sampled_revs as usize;
        self.poincare[4 * n * g..4 * n * (g + 1)]
            .chunks(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect()
    }

    /// The series of instance `g`, when stored.
    pub fn series_of(&self, g: usize) -> Option<Vec<[f64; 2]>> {
        let n = self.plan.integration.series_len();
        self.series.as_ref().map(|s| {
            s[2 * n * g..2 * n * (g + 1)]
                .chunks(2)
                .map(|c| [c[0], c[1]])
                .collect()
        })
    }

    /// Row fields by column name, for one instance.
    pub fn row_map(&self, g: usize) -> HashMap<&str, &str> {
        self.header
            .iter()
            .map(String::as_str)
            .zip(self.rows[g].iter().map(String::as_str))
            .collect()
    }
}

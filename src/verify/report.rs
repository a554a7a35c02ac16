//! A whole `verify` of a results directory: which instances (the grid corners then seeded
//! random ones, or one class, or a list), their checks on all cores, and `verify.json`.

use super::{Check, TOLERANCES, check_instance, choose_instances};
use crate::analysis::classify::{Class, MAX_PERIOD};
use crate::io::write_json_atomic;
use crate::results::Results;
use anyhow::{Result, bail};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Which instances to check.
#[derive(Clone, Debug)]
pub enum Selection {
    /// `samples` of them: the grid corners, then seeded random ones — among the instances of
    /// `class` when one is given.
    Sample {
        samples: usize,
        seed: u64,
        class: Option<String>,
    },
    /// Exactly these grid indices.
    Instances(Vec<u64>),
}

/// What a `verify` found.
pub struct Report {
    /// The directory's own problems (edits, checksum mismatches): they fail the verify.
    pub problems: Vec<String>,
    pub checks: Vec<Check>,
    pub passed: bool,
    /// Where verify.json was written.
    pub file: PathBuf,
    /// The instances the directory holds, and what ran it.
    pub instance_count: u64,
    pub backend: String,
    pub precision: String,
}

/// The grid indices `selection` picks in `results`, refusing an empty class or an index
/// outside the grid.
pub fn select(results: &Results, selection: &Selection) -> Result<Vec<u64>> {
    let m = &results.manifest;
    match selection {
        Selection::Instances(list) => {
            if let Some(&g) = list.iter().find(|&&g| g >= m.instance_count) {
                bail!(
                    "--instances {g}: the grid has {} instances (0..{})",
                    m.instance_count,
                    m.instance_count - 1
                );
            }
            if let Some((g, from)) = list.iter().find_map(|&g| filled_from(results, g)) {
                bail!(
                    "--instances {g}: a refined map filled it from instance {from}, not computed: verify {from}"
                );
            }
            Ok(list.clone())
        }
        Selection::Sample {
            samples,
            seed,
            class,
        } => {
            if *samples == 0 {
                bail!("--samples 0: check at least one instance");
            }
            // A refined map: only its computed rows (a filled row is a copy).
            let refined = results.plan.refine.is_some();
            let computed = |k: usize| !refined || filled_from(results, k as u64).is_none();
            let pool = match class {
                Some(class) => {
                    if Class::parse(class).is_none() {
                        bail!(
                            "--class {class}: not a class (P1 … P{MAX_PERIOD}, quasi-periodic, chaotic, non-periodic, diverged)"
                        );
                    }
                    let Ok(c) = results.column("class") else {
                        bail!(
                            "--class {class}: {} holds a ramp sweep, whose instances have no class (its bins are compared one by one): verify it without --class",
                            results.dir.display()
                        );
                    };
                    let rows = &results.instances.rows;
                    let pool: Vec<u64> = (0..rows.len())
                        .filter(|&k| rows[k][c] == *class && computed(k))
                        .map(|k| k as u64)
                        .collect();
                    if pool.is_empty() {
                        bail!(
                            "--class {class}: no instance of that class in {}{}",
                            results.dir.display(),
                            if refined {
                                " (computed: a refined map's filled rows are copies)"
                            } else {
                                ""
                            }
                        );
                    }
                    Some(pool)
                }
                None if refined => Some(
                    (0..results.instances.rows.len())
                        .filter(|&k| computed(k))
                        .map(|k| k as u64)
                        .collect(),
                ),
                None => None,
            };
            Ok(choose_instances(
                &m.grid_shape,
                m.instance_count,
                *samples,
                *seed,
                pool.as_deref(),
            ))
        }
    }
}

/// Verifies `dir`: structural damage refused, edits and checksum mismatches reported (and
/// failing), the selected instances checked, `DIR/verify.json` written. `announce` is told
/// the directory's problems and the instances about to be checked, before the checks run.
pub fn verify_directory(
    dir: &Path,
    selection: &Selection,
    announce: impl FnOnce(&[String], &[u64], &Results),
) -> Result<Report> {
    let (results, problems) = Results::load(dir)?;
    let chosen = select(&results, selection)?;
    announce(&problems, &chosen, &results);
    let checks: Vec<Check> = chosen
        .par_iter()
        .map(|&g| check_instance(&results, g))
        .collect::<Result<_>>()?;
    let passed = checks.iter().all(|c| c.agrees) && problems.is_empty();
    let (seed, samples, class) = match selection {
        Selection::Sample {
            samples,
            seed,
            class,
        } => (Some(*seed), Some(*samples), class.clone()),
        Selection::Instances(_) => (None, None, None),
    };
    let report = serde_json::json!({
        "program_version": env!("CARGO_PKG_VERSION"),
        "seed": seed,
        "samples": samples,
        "class": class,
        "tolerances": TOLERANCES,
        "passed": passed,
        "problems": problems,
        "checks": checks,
    });
    let file = dir.join(crate::results::VERIFY_JSON);
    write_json_atomic(&file, &report)?;
    let m = &results.manifest;
    Ok(Report {
        problems,
        checks,
        passed,
        file,
        instance_count: m.instance_count,
        backend: m.backend.name.clone(),
        precision: format!("{:?}", m.precision),
    })
}

/// The instance a refined map's row `g` was filled from (`None`: computed, or no refinement).
fn filled_from(results: &Results, g: u64) -> Option<(u64, u64)> {
    let c = results.column("filled_from").ok()?;
    let cell = &results.instances.rows.get(g as usize)?[c];
    cell.parse().ok().map(|from| (g, from))
}

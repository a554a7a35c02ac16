//! `sweep.json`: what a directory's sweep is while it runs (and, sharded, after) — its spec,
//! hash, shard count, precision and run id — written before the first batch and checked on
//! every later run.

use super::lock::DirGuard;
use crate::io::{read_text_limited, write_json_atomic};
use crate::plan::{Plan, SweepSpec};
use crate::results::shard::sweep_hash;
use crate::vocab::Precision;
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::Path;

/// `sweep.json`: what a directory's sweep is while it runs (and, sharded, after).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SweepFile {
    pub hash: String,
    pub shards: u64,
    pub precision: Precision,
    pub program_version: String,
    /// Unique per run that created this file; the manifest of its commit carries the same,
    /// which tells a finished sweep from one still replacing an earlier one.
    #[serde(default)]
    pub run_id: String,
    /// Files of an earlier sweep in the directory that this run replaces (`--force`):
    /// removed when it commits, not before.
    #[serde(default)]
    pub replaces: Vec<String>,
    pub spec: SweepSpec,
}

pub const SWEEP_FILE: &str = "sweep.json";
/// The largest sweep.json read (a spec with long axis lists).
const SWEEP_FILE_LIMIT: u64 = 256 << 20;

/// A run id: unique enough for one directory (time, process, host).
pub(super) fn new_run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let host = fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    format!("{nanos:x}-{}-{}", std::process::id(), host.trim())
}

/// Reads `DIR/sweep.json` and checks it: the hash is recomputed from the stored spec and
/// precision, never trusted as written.
pub fn read_sweep_file(dir: &Path) -> Result<SweepFile> {
    let path = dir.join(SWEEP_FILE);
    if !path.is_file() {
        bail!(
            "{} has no {SWEEP_FILE}: not the directory of a sharded rotorsweep sweep",
            dir.display()
        );
    }
    let text = read_text_limited(&path, SWEEP_FILE_LIMIT, "sweep file")?;
    let file: SweepFile = serde_json::from_str(&text)
        .with_context(|| format!("{} is damaged: not a sweep file", path.display()))?;
    if file.program_version != env!("CARGO_PKG_VERSION") {
        bail!(
            "{} was written by rotorsweep {}, this is {}: finish that sweep with its version",
            path.display(),
            file.program_version,
            env!("CARGO_PKG_VERSION")
        );
    }
    let hash = sweep_hash(&file.spec, file.precision);
    if hash != file.hash {
        bail!(
            "{} was edited or damaged: its spec hashes to {}…, it records {}…",
            path.display(),
            &hash[..12],
            &file.hash[..12.min(file.hash.len())]
        );
    }
    if file.shards == 0 {
        bail!("{} was edited or damaged: 0 shards", path.display());
    }
    Ok(file)
}

/// Writes `sweep.json` for a new run of `plan` (replacing any there: the caller decided),
/// listing the earlier sweep's files it replaces.
pub fn start_sweep(
    _guard: &DirGuard,
    dir: &Path,
    plan: &Plan,
    shards: u64,
    precision: Precision,
    replaces: Vec<String>,
) -> Result<SweepFile> {
    let file = SweepFile {
        hash: sweep_hash(&plan.spec, precision),
        shards,
        precision,
        program_version: env!("CARGO_PKG_VERSION").into(),
        run_id: new_run_id(),
        replaces,
        spec: plan.spec.clone(),
    };
    write_json_atomic(&dir.join(SWEEP_FILE), &file)?;
    Ok(file)
}

/// The sweep.json of a sharded sweep: the one there when it describes this sweep, or a new
/// one. Shards of one job array may start at once: each writes the same sweep atomically
/// and then every one adopts the file that won.
pub fn join_sharded_sweep(
    guard: &DirGuard,
    dir: &Path,
    plan: &Plan,
    shards: u64,
    precision: Precision,
) -> Result<SweepFile> {
    let hash = sweep_hash(&plan.spec, precision);
    if !dir.join(SWEEP_FILE).exists() {
        start_sweep(guard, dir, plan, shards, precision, Vec::new())?;
    }
    let file = read_sweep_file(dir)?;
    if file.hash != hash || file.shards != shards {
        bail!(
            "{} holds another sweep (hash {}…, {} shards; this one {}…, {shards} shards, precision {}): use another --out",
            dir.display(),
            &file.hash[..12],
            file.shards,
            &hash[..12],
            precision.name()
        );
    }
    Ok(file)
}

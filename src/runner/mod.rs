//! Running a plan on a backend into a results directory: shard by shard (a strided partition of
//! the grid), batch by batch with every finished batch persisted (so a killed run resumes),
//! then merged into the files a single process writes.
//!
//! Directory layout while running: `sweep.json` (the sweep and its hash),
//! `.partial/shard-I-of-N/part-K.bin` (finished batches), `shard-I-of-N.bin` (finished
//! shards). After the merge: `manifest.json`, `instances.csv`, `poincare.npy`, `series.npy`.

use crate::io::{write_atomic, write_json_atomic};
use crate::model::rhs::Balls;
use crate::results::manifest::{Manifest, StatusCounts};
use crate::results::shard::{ShardHeader, ShardReader, copy_records, encode_file, sweep_hash};
use crate::results::{MANIFEST, ResultsWriter};
use crate::sweep::spec::{Plan, SweepSpec};
use crate::sweep::{Backend, BackendInfo, Batch, InstanceResult, InstanceSetup, Integration};
use crate::vocab::Precision;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Shard I of N: the grid indices g with g mod N = I.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    pub const SINGLE: Shard = Shard { index: 0, count: 1 };

    /// How many grid indices of `total` this shard owns.
    pub fn len(&self, total: u64) -> u64 {
        if self.index >= total {
            0
        } else {
            (total - self.index).div_ceil(self.count)
        }
    }

    /// The grid index at position k of this shard.
    pub fn grid(&self, k: u64) -> u64 {
        self.index + k * self.count
    }

    pub fn file_name(&self) -> String {
        format!("shard-{:04}-of-{:04}.bin", self.index, self.count)
    }
}

/// `sweep.json`: what a sharded directory holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SweepFile {
    pub hash: String,
    pub shards: u64,
    pub precision: Precision,
    pub program_version: String,
    pub spec: SweepSpec,
}

pub const SWEEP_FILE: &str = "sweep.json";
const PARTIAL: &str = ".partial";

fn partial_dir(dir: &Path, shard: Shard) -> PathBuf {
    dir.join(PARTIAL)
        .join(shard.file_name().trim_end_matches(".bin"))
}

/// Reads `DIR/sweep.json`.
pub fn read_sweep_file(dir: &Path) -> Result<SweepFile> {
    let path = dir.join(SWEEP_FILE);
    let text = fs::read_to_string(&path).with_context(|| {
        format!(
            "{} has no {SWEEP_FILE}: not the directory of a sharded rotorsweep sweep",
            dir.display()
        )
    })?;
    serde_json::from_str(&text).with_context(|| format!("{} is damaged", path.display()))
}

/// The instances of grid indices `indices`, ready for a backend.
pub fn setups(plan: &Plan, indices: &[u64]) -> Result<Vec<InstanceSetup>> {
    let n = plan.integration.steps_per_rev;
    indices
        .par_iter()
        .map(|&g| {
            let (p, speed) = plan.instance(g);
            let eq = plan.equilibrium(g, &p)?;
            Ok(InstanceSetup::new(&p, &eq, speed, n))
        })
        .collect()
}

/// A batch of grid indices.
pub fn batch(plan: &Plan, indices: &[u64]) -> Result<Batch> {
    Ok(Batch {
        instances: setups(plan, indices)?,
        integration: plan.integration,
        balls: Balls::new(plan.base.nb),
    })
}

fn progress_bar(total: u64, show: bool) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% {msg} ETA {eta}",
        )
        .expect("static template"),
    );
    bar
}

/// How a shard run treats earlier results in the directory.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunOptions {
    /// Continue from the batches an interrupted run persisted.
    pub resume: bool,
    /// Recompute a shard that is already complete (or partly done).
    pub force: bool,
    /// Cap on the instances per batch (default: what the backend takes).
    pub batch_size: Option<usize>,
    pub progress: bool,
}

/// What a shard run did.
#[derive(Clone, Debug)]
pub enum ShardOutcome {
    /// Computed (`resumed` instances came from earlier batches).
    Done {
        computed: u64,
        resumed: u64,
        seconds: f64,
    },
    /// The shard file existed and `force` was off.
    AlreadyComplete,
}

/// Writes `sweep.json`, or checks that the one there describes the same sweep.
pub fn prepare_dir(
    dir: &Path,
    plan: &Plan,
    shards: u64,
    precision: Precision,
) -> Result<SweepFile> {
    let file = SweepFile {
        hash: sweep_hash(&plan.spec, precision),
        shards,
        precision,
        program_version: env!("CARGO_PKG_VERSION").into(),
        spec: plan.spec.clone(),
    };
    if dir.join(SWEEP_FILE).exists() {
        let old = read_sweep_file(dir)?;
        if old.hash != file.hash || old.shards != shards {
            bail!(
                "{} holds another sweep (hash {}…, {} shards; this one {}…, {shards} shards, precision {:?}): use another --out",
                dir.display(),
                &old.hash[..12],
                old.shards,
                &file.hash[..12],
                precision
            );
        }
        return Ok(old);
    }
    write_json_atomic(&dir.join(SWEEP_FILE), &file)?;
    Ok(file)
}

/// The position ranges [first, first + count) of the parts already in `parts`.
fn finished_parts(parts: &Path, hash: &str) -> Result<Vec<(u64, u64, PathBuf)>> {
    let mut found = Vec::new();
    let Ok(entries) = fs::read_dir(parts) else {
        return Ok(found);
    };
    for entry in entries {
        let path = entry?.path();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !(name.starts_with("part-") && name.ends_with(".bin")) {
            continue; // temporary files of a write that was cut short
        }
        let reader = ShardReader::open(&path)
            .with_context(|| format!("a persisted batch is unreadable: {}", path.display()))?;
        if reader.header.hash != hash {
            bail!("{} belongs to another sweep", path.display());
        }
        found.push((reader.header.first, reader.header.count, path));
    }
    found.sort();
    Ok(found)
}

/// Runs one shard into `dir` (which holds `sweep.json`): batch by batch, each persisted as it
/// finishes; when all are done they are joined into `shard-I-of-N.bin`.
pub fn run_shard(
    plan: &Plan,
    backend: &mut dyn Backend,
    dir: &Path,
    shard: Shard,
    options: RunOptions,
) -> Result<ShardOutcome> {
    let start = Instant::now();
    let info = backend.info();
    let hash = sweep_hash(&plan.spec, info.precision);
    let shard_path = dir.join(shard.file_name());
    let parts = partial_dir(dir, shard);
    if options.force {
        let _ = fs::remove_file(&shard_path);
        let _ = fs::remove_dir_all(&parts);
    } else if shard_path.exists() {
        ShardReader::open(&shard_path)?; // complete and readable, or an error
        return Ok(ShardOutcome::AlreadyComplete);
    }
    let done = finished_parts(&parts, &hash)?;
    if !done.is_empty() && !options.resume {
        bail!(
            "{} has results of an interrupted run of shard {}/{} ({} batches): rerun with --resume to continue it, or --force to start over",
            dir.display(),
            shard.index,
            shard.count,
            done.len()
        );
    }
    fs::create_dir_all(&parts).with_context(|| format!("cannot create {}", parts.display()))?;
    let total = shard.len(plan.count);
    // Positions not covered by a finished part, in order.
    let mut todo: Vec<(u64, u64)> = Vec::new();
    let mut at = 0u64;
    for (first, count, _) in &done {
        if *first > at {
            todo.push((at, *first));
        }
        at = at.max(first + count);
    }
    if at < total {
        todo.push((at, total));
    }
    let resumed = total - todo.iter().map(|(a, b)| b - a).sum::<u64>();
    let batch_size = options
        .batch_size
        .unwrap_or(usize::MAX)
        .min(backend.max_batch(&plan.integration))
        .max(1) as u64;
    let steps = plan.integration.steps();
    let bar = progress_bar((total - resumed) * steps, options.progress);
    let mut done_steps = 0u64;
    let mut computed = 0u64;
    for (from, to) in todo {
        let mut k0 = from;
        while k0 < to {
            let k1 = (k0 + batch_size).min(to);
            let indices: Vec<u64> = (k0..k1).map(|k| shard.grid(k)).collect();
            let b = batch(plan, &indices)?;
            let results = backend
                .run_batch(&b, &mut |s| {
                    done_steps += s;
                    bar.set_position(done_steps);
                    bar.set_message(format!(
                        "{:.2e} inst-steps/s",
                        done_steps as f64 / start.elapsed().as_secs_f64()
                    ));
                })
                .with_context(|| {
                    format!(
                        "shard {}/{} stopped in instances {}..{} on {}; the finished batches are kept in {}: rerun the same command with --resume (on this or another --backend) to continue",
                        shard.index,
                        shard.count,
                        indices[0],
                        indices[indices.len() - 1],
                        info.name,
                        dir.display()
                    )
                })?;
            let header = shard_header(&hash, shard, k0..k1, plan.integration, &info);
            let records: Vec<(u64, &InstanceResult)> =
                indices.iter().copied().zip(&results).collect();
            write_atomic(
                &parts.join(format!("part-{k0:012}.bin")),
                &encode_file(&header, &records)?,
            )?;
            computed += k1 - k0;
            k0 = k1;
        }
    }
    bar.finish_and_clear();
    join_parts(
        &parts,
        &shard_path,
        shard,
        total,
        &hash,
        &info,
        plan.integration,
    )?;
    let _ = fs::remove_dir_all(&parts);
    let _ = fs::remove_dir(dir.join(PARTIAL)); // only when no other shard is running
    Ok(ShardOutcome::Done {
        computed,
        resumed,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The header of the records at `positions` of `shard`'s index list.
fn shard_header(
    hash: &str,
    shard: Shard,
    positions: std::ops::Range<u64>,
    integration: Integration,
    info: &BackendInfo,
) -> ShardHeader {
    ShardHeader {
        hash: hash.into(),
        program_version: env!("CARGO_PKG_VERSION").into(),
        shard: shard.index,
        shards: shard.count,
        first: positions.start,
        count: positions.end - positions.start,
        integration,
        precision: info.precision,
        backend: info.clone(),
    }
}

/// Joins the parts of a shard, in order, into its shard file (temporary name, fsync, rename).
fn join_parts(
    parts: &Path,
    shard_path: &Path,
    shard: Shard,
    total: u64,
    hash: &str,
    info: &BackendInfo,
    integration: Integration,
) -> Result<()> {
    let found = finished_parts(parts, hash)?;
    let mut at = 0;
    for (first, count, path) in &found {
        if *first != at {
            bail!(
                "{}: the batches of shard {} do not tile it",
                path.display(),
                shard.index
            );
        }
        at += count;
    }
    if at != total {
        bail!(
            "shard {}/{} is incomplete: {at} of {total} instances",
            shard.index,
            shard.count
        );
    }
    let header = shard_header(hash, shard, 0..total, integration, info);
    let tmp = shard_path.with_extension("bin.partial");
    {
        let mut out = std::io::BufWriter::new(
            fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?,
        );
        out.write_all(&encode_file(&header, &[])?)?;
        for (_, _, path) in &found {
            copy_records(&mut ShardReader::open(path)?, &mut out)?;
        }
        out.flush()?;
        out.get_ref().sync_all()?;
    }
    fs::rename(&tmp, shard_path)?;
    Ok(())
}

/// The shard indices whose shard file is absent (the files are the truth).
pub fn missing(dir: &Path) -> Result<Vec<u64>> {
    Ok(absent_shards(dir, read_sweep_file(dir)?.shards))
}

/// Shard indices as a comma list, the form `sbatch --array=` takes.
pub fn array_list(indices: &[u64]) -> String {
    indices
        .iter()
        .map(u64::to_string)
        .collect::<Vec<_>>()
        .join(",")
}

/// The indices among `count` shards whose shard file is not in `dir`.
fn absent_shards(dir: &Path, count: u64) -> Vec<u64> {
    (0..count)
        .filter(|&index| !dir.join(Shard { index, count }.file_name()).is_file())
        .collect()
}

/// Merges every shard of `dir` into instances.csv, the arrays and manifest.json, exactly as
/// a single process writes them. Refuses missing shards, foreign hashes and any grid index
/// absent or repeated.
pub fn merge(dir: &Path) -> Result<Manifest> {
    merge_with(dir, |_| {})
}

/// [`merge`], with `edit` applied to the manifest before it is written.
fn merge_with(dir: &Path, edit: impl FnOnce(&mut Manifest)) -> Result<Manifest> {
    let start = Instant::now();
    let sweep = read_sweep_file(dir)?;
    let plan =
        Plan::reopen(sweep.spec.clone()).context("the spec in sweep.json does not validate")?;
    let absent = absent_shards(dir, sweep.shards);
    if !absent.is_empty() {
        let list = array_list(&absent);
        bail!(
            "cannot merge {}: shards {list} of {} are missing (resubmit them: sbatch --array={list} …)",
            dir.display(),
            sweep.shards,
        );
    }
    let mut readers = Vec::new();
    for i in 0..sweep.shards {
        let shard = Shard {
            index: i,
            count: sweep.shards,
        };
        let r = ShardReader::open(&dir.join(shard.file_name()))?;
        if r.header.hash != sweep.hash {
            bail!(
                "{}: hash {}… does not match sweep.json ({}…): it belongs to another sweep or program version",
                shard.file_name(),
                &r.header.hash[..12.min(r.header.hash.len())],
                &sweep.hash[..12]
            );
        }
        if r.header.shard != i
            || r.header.shards != sweep.shards
            || r.header.count != shard.len(plan.count)
        {
            bail!(
                "{}: header does not match its name or the grid",
                shard.file_name()
            );
        }
        readers.push(r);
    }
    let backend = readers[0].header.backend.clone();
    let mut writer = ResultsWriter::create(&plan, dir, sweep.precision)?;
    const CHUNK: u64 = 1024;
    let mut g = 0u64;
    while g < plan.count {
        let end = (g + CHUNK).min(plan.count);
        let mut chunk = Vec::with_capacity((end - g) as usize);
        for expected in g..end {
            let reader = &mut readers[(expected % sweep.shards) as usize];
            let (found, result) = reader
                .next_record()?
                .with_context(|| format!("instance {expected} is missing from its shard"))?;
            if found != expected {
                bail!("instance {expected} expected, {found} found");
            }
            chunk.push(result);
        }
        writer.write(g, &chunk)?;
        g = end;
    }
    let counts = writer.finish()?;
    let mut manifest = Manifest::new(&plan, backend);
    manifest.status_counts = StatusCounts {
        ok: counts[0],
        nonfinite: counts[1],
        diverged: counts[2],
    };
    manifest.timings.write_s = start.elapsed().as_secs_f64();
    edit(&mut manifest);
    write_json_atomic(&dir.join(MANIFEST), &manifest)?;
    Ok(manifest)
}

/// One process, one shard: runs the whole plan into `dir`, merges, and leaves only the
/// merged files (what `paper` and the tests use).
pub fn run_sweep(
    plan: &Plan,
    backend: &mut dyn Backend,
    dir: &Path,
    progress: bool,
) -> Result<Manifest> {
    let precision = backend.info().precision;
    prepare_dir(dir, plan, 1, precision)?;
    let outcome = run_shard(
        plan,
        backend,
        dir,
        Shard::SINGLE,
        RunOptions {
            progress,
            ..RunOptions::default()
        },
    )?;
    let timing = match outcome {
        ShardOutcome::Done {
            seconds, computed, ..
        } => Some((computed, seconds)),
        _ => None,
    };
    finish_single_run(dir, plan, timing)
}

/// Instance-steps per second of `computed` instances of `plan` integrated in `seconds`.
pub fn inst_steps_per_s(plan: &Plan, computed: u64, seconds: f64) -> f64 {
    (computed * plan.integration.steps()) as f64 / seconds.max(1e-9)
}

/// Merges a single-process run, with its integration timing (instances computed, seconds)
/// in the manifest, and removes the shard bookkeeping.
pub fn finish_single_run(dir: &Path, plan: &Plan, timing: Option<(u64, f64)>) -> Result<Manifest> {
    let manifest = merge_with(dir, |m| {
        if let Some((computed, seconds)) = timing {
            m.timings.integrate_s = seconds;
            m.timings.total_s = seconds + m.timings.write_s;
            m.timings.inst_steps_per_s = inst_steps_per_s(plan, computed, seconds);
        }
    })?;
    finish_single(dir)?;
    Ok(manifest)
}

/// Removes the shard bookkeeping of a single-process run once it is merged.
pub fn finish_single(dir: &Path) -> Result<()> {
    let _ = fs::remove_file(dir.join(Shard::SINGLE.file_name()));
    let _ = fs::remove_file(dir.join(SWEEP_FILE));
    let _ = fs::remove_dir_all(dir.join(PARTIAL));
    Ok(())
}

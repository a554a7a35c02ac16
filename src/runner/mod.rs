//! Running a plan on a backend into a results directory: shard by shard (a strided partition
//! of the grid), batch by batch with every finished batch persisted (so a killed run
//! resumes), then committed into the files a single process writes.
//!
//! Directory layout while running: `sweep.json` (the sweep, its hash and run id),
//! `.partial/shard-I-of-N/part-K.bin` (finished batches), `shard-I-of-N.bin` (finished
//! shards), the lock files (`lock`). After the commit: `manifest.json`, `instances.csv`,
//! `poincare.npy`, `series.npy`. Every file is complete or absent (temporary name, fsync,
//! rename), every shard and part file carries its checksum, and what a directory holds is
//! read and judged (`state`) before anything in it is changed.

pub mod commit;
pub mod lock;
pub mod state;

pub use commit::{finish_single_run, merge, tidy_single};
pub use lock::DirGuard;

use crate::io::{read_text_limited, write_atomic, write_json_atomic};
use crate::model::rhs::Balls;
use crate::model::rhs::{NQ, NY};
use crate::results::shard::{ShardHeader, ShardReader, ShardWriter, encode_file, sweep_hash};
use crate::sweep::batch::StateRecord;
use crate::spec::{Plan, SweepSpec};
use crate::sweep::{Backend, BackendInfo, Batch, InstanceResult, InstanceSetup, Integration};
use crate::vocab::Precision;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fs;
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
const PARTIAL: &str = ".partial";
/// The largest sweep.json read (a spec with long axis lists).
const SWEEP_FILE_LIMIT: u64 = 256 << 20;

fn partial_dir(dir: &Path, shard: Shard) -> PathBuf {
    dir.join(PARTIAL)
        .join(shard.file_name().trim_end_matches(".bin"))
}

/// A run id: unique enough for one directory (time, process, host).
fn new_run_id() -> String {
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

/// The instance of grid index `g`, from its static equilibrium offset by its initial
/// offset (if the sweep has any).
pub fn setup(plan: &Plan, g: u64) -> Result<InstanceSetup> {
    let (p, speed) = plan.instance(g);
    let eq = plan.equilibrium(g, &p)?;
    let setup = InstanceSetup::new(&p, &eq, speed, plan.integration.steps_per_rev);
    if let (Some(ramp), Some(edges)) = (plan.ramp(g), &plan.ramp_edges) {
        return Ok(setup.with_ramp(ramp, p.mrp * p.e, edges));
    }
    Ok(if plan.has_starts() {
        setup.with_offset(plan.start_offset(g))
    } else {
        setup
    })
}

/// The instances of grid indices `indices`, ready for a backend.
pub fn setups(plan: &Plan, indices: &[u64]) -> Result<Vec<InstanceSetup>> {
    indices.par_iter().map(|&g| setup(plan, g)).collect()
}

/// The start of the next value of a continuation from where the previous one ended:
/// the same physical positions and velocities re-expressed in the next instance's
/// deviation form (u about its static equilibrium, w = du/dτ at its speed), the cage phase
/// carried over (the rotor angle is 0 at every revolution's end).
pub fn carry(
    end: &StateRecord,
    prev: (&[f64; NQ], f64),
    next: (&[f64; NQ], f64),
) -> ([f64; NY], u32) {
    let (prev_ref, prev_speed) = prev;
    let (next_ref, next_speed) = next;
    let length = 1e-6; // the deviation form's unit, 1 µm (model.md §8.3)
    let state = std::array::from_fn(|i| {
        if i < NQ {
            end.end[i] + (prev_ref[i] - next_ref[i]) / length
        } else {
            end.end[i] * prev_speed / next_speed
        }
    });
    (state, end.end_cage)
}

/// A continuation (model.md §11): every chain (a combination of the other axes and a
/// branch) walks the continuation axis value by value, each value starting from the end
/// of the previous one (its first from the static equilibrium or its initial offset; after
/// a failed value, from there again). The chains run side by side, as many per batch as
/// the backend takes; the values of a chain run in sequence.
fn run_continuation(
    plan: &Plan,
    backend: &mut dyn Backend,
    batch_size: usize,
    progress: &mut dyn FnMut(u64),
) -> Result<Vec<InstanceResult>> {
    let chains = plan.chains();
    let mut results: Vec<Option<InstanceResult>> = vec![None; plan.count as usize];
    for group in chains.chunks(batch_size.max(1)) {
        // The end of each chain's previous value, its static reference and speed.
        let mut carried: Vec<Option<(StateRecord, [f64; NQ], f64)>> = vec![None; group.len()];
        for k in 0..group[0].len() {
            let mut instances = Vec::with_capacity(group.len());
            let mut references = Vec::with_capacity(group.len());
            for (c, chain) in group.iter().enumerate() {
                let g = chain[k];
                let (p, speed) = plan.instance(g);
                let eq = plan.equilibrium(g, &p)?;
                let fresh = InstanceSetup::new(&p, &eq, speed, plan.integration.steps_per_rev);
                instances.push(match &carried[c] {
                    Some((end, reference, prev_speed)) => {
                        let (state, cage) = carry(end, (reference, *prev_speed), (&eq.q, speed));
                        fresh.with_start(state, cage)
                    }
                    None => fresh.with_offset(plan.start_offset(g)),
                });
                references.push((eq.q, speed));
            }
            let batch = Batch {
                instances,
                integration: plan.integration,
                balls: Balls::new(plan.base.nb),
            };
            let out = backend.run_batch(&batch, progress)?;
            for (c, r) in out.into_iter().enumerate() {
                carried[c] = match (&r.start, r.status) {
                    (Some(rec), crate::vocab::Status::Ok) => {
                        Some(((**rec).clone(), references[c].0, references[c].1))
                    }
                    _ => None,
                };
                results[group[c][k] as usize] = Some(r);
            }
        }
    }
    Ok(results
        .into_iter()
        .map(|r| r.expect("every instance lies on one chain"))
        .collect())
}

/// A batch of grid indices.
pub fn batch(plan: &Plan, indices: &[u64]) -> Result<Batch> {
    Ok(Batch {
        instances: setups(plan, indices)?,
        integration: plan.integration,
        balls: Balls::new(plan.base.nb),
    })
}

/// Progress as plain lines on stderr, about one a second (`ROTORSWEEP_PROGRESS=lines`: for
/// a caller that reads stderr through a pipe, such as the Python package in a notebook).
#[derive(Debug, Default)]
struct ProgressLines {
    line: std::sync::Mutex<String>,
    /// The last line printed (a redraw of the same state prints nothing).
    last: std::sync::Mutex<String>,
}

impl indicatif::TermLike for ProgressLines {
    fn width(&self) -> u16 {
        80
    }
    fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn write_line(&self, s: &str) -> std::io::Result<()> {
        self.write_str(s)
    }
    fn write_str(&self, s: &str) -> std::io::Result<()> {
        self.line.lock().expect("progress line").push_str(s);
        Ok(())
    }
    fn clear_line(&self) -> std::io::Result<()> {
        Ok(())
    }
    fn flush(&self) -> std::io::Result<()> {
        let mut line = self.line.lock().expect("progress line");
        let mut last = self.last.lock().expect("progress line");
        let text = line.trim();
        if !text.is_empty() && text != last.as_str() {
            eprintln!("{text}");
            *last = text.to_string();
        }
        line.clear();
        Ok(())
    }
}

fn progress_bar(total: u64, show: bool) -> ProgressBar {
    if std::env::var("ROTORSWEEP_PROGRESS").is_ok_and(|v| v == "lines") {
        let target =
            indicatif::ProgressDrawTarget::term_like_with_hz(Box::new(ProgressLines::default()), 1);
        let bar = ProgressBar::with_draw_target(Some(total), target);
        bar.set_style(
            ProgressStyle::with_template(
                "rotorsweep: {percent:>3}% of the instance-steps, {elapsed} elapsed, ETA {eta}",
            )
            .expect("static template"),
        );
        return bar;
    }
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

/// The position ranges [first, first + count) of the parts already in `parts`, each
/// checked (checksum, sweep hash) as it is found.
fn finished_parts(parts: &Path, hash: &str) -> Result<Vec<(u64, u64, PathBuf)>> {
    let mut found = Vec::new();
    let Ok(entries) = fs::read_dir(parts) else {
        return Ok(found);
    };
    for entry in entries {
        let path = entry
            .with_context(|| format!("cannot list {}", parts.display()))?
            .path();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !(name.starts_with("part-") && name.ends_with(".bin")) {
            continue; // temporary files of a write that was cut short
        }
        let reader = ShardReader::open(&path).with_context(|| {
            format!(
                "a persisted batch is unreadable: remove {} to recompute its instances",
                path.display()
            )
        })?;
        if reader.header.hash != hash {
            bail!("{} belongs to another sweep", path.display());
        }
        found.push((reader.header.first, reader.header.count, path));
    }
    found.sort();
    Ok(found)
}

/// Runs one shard into `dir` (which holds this sweep's `sweep.json`): batch by batch, each
/// persisted as it finishes; when all are done they are joined into `shard-I-of-N.bin`.
/// With `force`, this shard's earlier batches are discarded; its earlier shard file stays
/// until the new one replaces it.
pub fn run_shard(
    _guard: &DirGuard,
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
        crate::io::remove_dir_all(&parts)?;
    } else if shard_path.exists() {
        let reader = ShardReader::open(&shard_path)?; // complete and readable, or an error
        if reader.header.hash != hash {
            bail!("{} belongs to another sweep", shard_path.display());
        }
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
    let mut continued = 0;
    if plan.continuation.is_some() && !todo.is_empty() {
        if shard.count > 1 {
            bail!(
                "a continuation runs in one process (its chains walk the axis in sequence): drop --shards"
            );
        }
        // The chains' values depend on each other: computed together, then persisted.
        let bar = progress_bar(plan.count * plan.integration.steps(), options.progress);
        let mut done_steps = 0u64;
        let results = run_continuation(plan, backend, batch_size as usize, &mut |s| {
            done_steps += s;
            bar.set_position(done_steps);
        })
        .with_context(|| format!("the continuation stopped on {}: rerun the same command with --resume to start it again", info.name))?;
        bar.finish_and_clear();
        let mut k0 = 0;
        while k0 < total {
            let k1 = (k0 + batch_size).min(total);
            let header = shard_header(&hash, shard, k0..k1, plan.integration, &info);
            let records: Vec<(u64, &InstanceResult)> =
                (k0..k1).map(|g| (g, &results[g as usize])).collect();
            write_atomic(
                &parts.join(format!("part-{k0:012}.bin")),
                &encode_file(&header, &records)?,
            )?;
            k0 = k1;
        }
        todo.clear();
        continued = total;
    }
    let steps = plan.integration.steps();
    let bar = progress_bar((total - resumed) * steps, options.progress);
    let mut done_steps = 0u64;
    let mut computed = continued;
    let keep = |what: String| {
        format!(
            "{what}; the finished batches are kept in {}: rerun the same command with --resume (on this or another --backend) to continue",
            dir.display()
        )
    };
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
                    keep(format!(
                        "shard {}/{} stopped in instances {}..{} on {}",
                        shard.index,
                        shard.count,
                        indices[0],
                        indices[indices.len() - 1],
                        info.name
                    ))
                })?;
            let header = shard_header(&hash, shard, k0..k1, plan.integration, &info);
            let records: Vec<(u64, &InstanceResult)> =
                indices.iter().copied().zip(&results).collect();
            write_atomic(
                &parts.join(format!("part-{k0:012}.bin")),
                &encode_file(&header, &records)?,
            )
            .with_context(|| keep("a finished batch could not be stored".into()))?;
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
    )
    .with_context(|| {
        keep(format!(
            "shard {}/{} could not be assembled",
            shard.index, shard.count
        ))
    })?;
    crate::io::remove_dir_all(&parts)?;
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
    let mut out = ShardWriter::create(&tmp, &header)?;
    for (_, _, path) in &found {
        out.copy_records(&mut ShardReader::open(path)?)?;
    }
    out.finish()?;
    crate::io::rename(&tmp, shard_path)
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

/// One process, one shard, into a directory the caller holds and judged empty: runs the
/// whole plan into `dir`, commits, and leaves only the final files (what `paper`, `bench`
/// and the tests use).
pub fn run_sweep(
    plan: &Plan,
    backend: &mut dyn Backend,
    dir: &Path,
    progress: bool,
) -> Result<crate::results::manifest::Manifest> {
    let guard = DirGuard::exclusive(dir)?;
    let precision = backend.info().precision;
    start_sweep(&guard, dir, plan, 1, precision, Vec::new())?;
    let outcome = run_shard(
        &guard,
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
    finish_single_run(&guard, dir, plan, timing)
}

/// Instance-steps per second of `computed` instances of `plan` integrated in `seconds`.
pub fn inst_steps_per_s(plan: &Plan, computed: u64, seconds: f64) -> f64 {
    (computed * plan.integration.steps()) as f64 / seconds.max(1e-9)
}

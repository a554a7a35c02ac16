//! Committing a sweep: its shards merged into the final files, in an order that a kill at
//! any step leaves resumable (model: every step either leaves the earlier state or moves to
//! one `--resume` recognises).
//!
//! 1. the shards are opened (checksums, hashes, grid coverage) and read, in grid order
//!    (each instance where its shard's [`Partition`] stored it), into the final files under temporary names, each fsynced;
//! 2. an earlier manifest.json is removed (from here the directory is unfinished);
//! 3. the temporary files are renamed into place;
//! 4. manifest.json is written (atomically), recording the run id and every file's checksum;
//! 5. the files of a replaced earlier sweep that the new one does not rewrite are removed;
//! 6. (single run) the bookkeeping goes: `.partial`, the shard file, sweep.json last.

use super::lock::DirGuard;
use super::partition::{Partition, locate};
use super::{PARTIAL, SWEEP_FILE, Shard, SweepFile, absent_shards, array_list, read_sweep_file};
use crate::io::{remove_dir_all, remove_file, rename, write_json_atomic};
use crate::plan::Plan;
use crate::results::manifest::Manifest;
use crate::results::shard::ShardReader;
use crate::results::{MANIFEST, ResultsWriter};
use anyhow::{Context, Result, bail};
use std::path::Path;
use std::time::Instant;

/// Merges every shard of `dir` into instances.csv, the arrays and manifest.json, exactly as
/// a single process writes them. Refuses missing or running shards, foreign hashes,
/// damaged files and any grid index absent or repeated.
pub fn merge(dir: &Path) -> Result<Manifest> {
    let sweep = read_sweep_file(dir).or_else(|e| {
        // Shards that have taken their lock but not yet written sweep.json are starting.
        let starting = DirGuard::any_running_shards(dir);
        if starting.is_empty() {
            Err(e)
        } else {
            bail!(
                "cannot merge {}: shards are still running: {}",
                dir.display(),
                starting.join(", ")
            )
        }
    })?;
    let running = DirGuard::running_shards(dir, sweep.shards);
    if !running.is_empty() {
        let list: Vec<String> = running
            .iter()
            .map(|(i, who)| format!("{i} ({who})"))
            .collect();
        bail!(
            "cannot merge {}: shards are still running: {}",
            dir.display(),
            list.join(", ")
        );
    }
    let guard = DirGuard::exclusive(dir)?;
    commit(&guard, dir, &sweep, |_| {})
}

/// Commits a single-process run (its one shard complete), with its integration timing
/// (instance-steps integrated, seconds) in the manifest, and removes the shard bookkeeping.
pub fn finish_single_run(
    guard: &DirGuard,
    dir: &Path,
    timing: Option<(u64, f64)>,
) -> Result<Manifest> {
    let sweep = read_sweep_file(dir)?;
    let manifest = commit(guard, dir, &sweep, |m| {
        if let Some((steps, seconds)) = timing {
            m.timings.integrate_s = seconds;
            m.timings.total_s = seconds + m.timings.write_s;
            m.timings.inst_steps_per_s = super::inst_steps_per_s(steps, seconds);
        }
    })?;
    tidy_single(guard, dir)?;
    Ok(manifest)
}

/// The bookkeeping of a committed single-process run: the replaced files still present,
/// then `.partial`, the shard file, and sweep.json last (a kill in between is tidied by the
/// next `--resume`).
pub fn tidy_single(_guard: &DirGuard, dir: &Path) -> Result<()> {
    if let Ok(sweep) = read_sweep_file(dir) {
        remove_replaced(dir, &sweep)?;
    }
    remove_dir_all(&dir.join(PARTIAL))?;
    // Temporary files of earlier runs killed mid-write (never anything else).
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))? {
        let name = entry?.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && (name.contains(".tmp-") || name.ends_with(".partial")) {
            remove_file(&dir.join(&name))?;
        }
    }
    remove_file(&dir.join(Shard::SINGLE.file_name()))?;
    remove_file(&dir.join(SWEEP_FILE))
}

/// The files of a replaced sweep that the committed one did not rewrite.
fn remove_replaced(dir: &Path, sweep: &SweepFile) -> Result<()> {
    let kept: Vec<String> = match crate::results::reader::read_manifest(dir) {
        Ok(m) => m
            .described_files()
            .iter()
            .map(|(n, _)| n.to_string())
            .chain([MANIFEST.to_string()])
            .collect(),
        Err(_) => return Ok(()), // not committed yet: nothing may be removed
    };
    for name in &sweep.replaces {
        if kept.contains(name) || name.contains('/') || name.starts_with('.') {
            continue;
        }
        let path = dir.join(name);
        if path.is_dir() {
            remove_dir_all(&path)?;
        } else {
            remove_file(&path)?;
        }
    }
    Ok(())
}

fn commit(
    _guard: &DirGuard,
    dir: &Path,
    sweep: &SweepFile,
    edit: impl FnOnce(&mut Manifest),
) -> Result<Manifest> {
    let start = Instant::now();
    let plan =
        Plan::reopen(sweep.spec.clone()).context("the spec in sweep.json does not validate")?;
    let absent = absent_shards(dir, sweep.shards);
    if !absent.is_empty() && sweep.shards == 1 {
        return Err(super::state::unfinished_single_run(dir)
            .context(format!("cannot merge {}", dir.display())));
    }
    if !absent.is_empty() {
        let list = array_list(&absent);
        bail!(
            "cannot merge {}: shards {list} of {} are missing (resubmit them: sbatch --array={list} …)",
            dir.display(),
            sweep.shards,
        );
    }
    let mut readers = Vec::new();
    for (i, partition) in (0..sweep.shards).zip(Partition::all(&plan, sweep.shards)) {
        let shard = Shard {
            index: i,
            count: sweep.shards,
        };
        let path = dir.join(shard.file_name());
        let r = ShardReader::open(&path, partition.grid_at())?;
        if r.header.hash != sweep.hash {
            bail!(
                "{}: hash {}… does not match sweep.json ({}…): it belongs to another sweep or program version",
                path.display(),
                &r.header.hash[..12.min(r.header.hash.len())],
                &sweep.hash[..12]
            );
        }
        if r.header.shard != i
            || r.header.shards != sweep.shards
            || r.header.count != partition.owned()
        {
            bail!(
                "{}: header does not match its name or the grid",
                path.display()
            );
        }
        readers.push(r);
    }
    let backend = readers[0].header.backend.clone();
    // 1. The final files under temporary names.
    let mut writer = ResultsWriter::create(&plan, dir, sweep.precision)?;
    const CHUNK: u64 = 1024;
    let mut g = 0u64;
    while g < plan.count {
        let end = (g + CHUNK).min(plan.count);
        let mut chunk = Vec::with_capacity((end - g) as usize);
        for expected in g..end {
            let (shard, position) = locate(&plan, sweep.shards, expected);
            let reader = &mut readers[shard as usize];
            reader.seek_position(position)?;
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
    let (staged, counts) = writer.stage()?;
    // 2. From here the directory holds no finished sweep until step 4.
    remove_file(&dir.join(MANIFEST))?;
    // 3. Into place.
    let mut manifest = Manifest::new(&plan, backend);
    for file in &staged {
        rename(&file.temporary, &dir.join(file.name))?;
        manifest.set_checksum(file.name, &file.sha256);
    }
    // 4. The manifest that makes it a finished sweep.
    manifest.run_id = sweep.run_id.clone();
    manifest.status_counts = counts;
    manifest.timings.write_s = start.elapsed().as_secs_f64();
    edit(&mut manifest);
    manifest.seal();
    write_json_atomic(&dir.join(MANIFEST), &manifest)?;
    // 5. What the replaced sweep left that this one did not rewrite.
    remove_replaced(dir, sweep)?;
    Ok(manifest)
}

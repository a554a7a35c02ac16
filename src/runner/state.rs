//! What a results directory holds, read without changing anything, and what a `sweep`
//! command may do with it: every check runs before any file is touched.

use super::lock::{DIR_LOCK, DirGuard};
use super::{PARTIAL, SWEEP_FILE, Shard, SweepFile, read_sweep_file};
use crate::results::manifest::Manifest;
use crate::results::reader::read_manifest;
use crate::results::{INSTANCES, MANIFEST, POINCARE, SERIES};
use anyhow::{Result, bail};
use std::path::Path;

/// What a directory holds.
#[derive(Debug)]
pub enum DirState {
    /// Absent, or only lock and temporary files of rotorsweep.
    Empty,
    /// Files rotorsweep did not write (a few named).
    Foreign(Vec<String>),
    /// A committed sweep: its manifest (with its sweep.json when sharded, or when a killed
    /// single run left its bookkeeping).
    Finished {
        manifest: Box<Manifest>,
        sweep: Option<SweepFile>,
    },
    /// A sweep that has not committed (in progress, killed, or replacing an earlier one).
    Running(SweepFile),
}

/// Names of rotorsweep's bookkeeping and temporary files (never results, never foreign).
fn is_bookkeeping(name: &str) -> bool {
    name == DIR_LOCK
        || (name.starts_with(".rotorsweep-shard-") && name.ends_with(".lock"))
        || (name.starts_with('.') && (name.contains(".tmp-") || name.ends_with(".partial")))
        || name == PARTIAL
}

/// Files a sweep writes or leaves (results, bookkeeping, derived).
fn is_sweep_file(name: &str) -> bool {
    [MANIFEST, INSTANCES, POINCARE, SERIES, SWEEP_FILE].contains(&name)
        || crate::results::DERIVED.contains(&name)
        || (name.starts_with("shard-") && name.ends_with(".bin"))
        || name.ends_with(".bin.partial")
}

/// Reads what `dir` holds; a damaged sweep.json or manifest is an error naming it.
pub fn inspect(dir: &Path) -> Result<DirState> {
    if !dir.exists() {
        return Ok(DirState::Empty);
    }
    let mut foreign = Vec::new();
    let mut ours = false;
    for entry in std::fs::read_dir(dir)? {
        let name = entry?.file_name().to_string_lossy().into_owned();
        if is_bookkeeping(&name) {
            continue;
        }
        if is_sweep_file(&name) {
            ours = true;
        } else {
            foreign.push(name);
        }
    }
    let manifest = dir.join(MANIFEST).is_file();
    let sweep = dir.join(SWEEP_FILE).is_file();
    match (manifest, sweep) {
        (false, false) if !ours && foreign.is_empty() => Ok(DirState::Empty),
        (false, false) => {
            foreign.sort();
            if ours {
                foreign.insert(0, "result files without a manifest.json".into());
            }
            foreign.truncate(6);
            Ok(DirState::Foreign(foreign))
        }
        (true, false) => Ok(DirState::Finished {
            manifest: Box::new(read_manifest(dir)?),
            sweep: None,
        }),
        (false, true) => Ok(DirState::Running(read_sweep_file(dir)?)),
        (true, true) => {
            let sweep = read_sweep_file(dir)?;
            let manifest = read_manifest(dir)?;
            if manifest.run_id == sweep.run_id {
                Ok(DirState::Finished {
                    manifest: Box::new(manifest),
                    sweep: Some(sweep),
                })
            } else {
                Ok(DirState::Running(sweep))
            }
        }
    }
}

/// What a `sweep` command asks of a directory.
#[derive(Clone, Copy, Debug)]
pub struct Request<'a> {
    /// `None` for a single-process run.
    pub shard: Option<Shard>,
    pub resume: bool,
    pub force: bool,
    /// The hash of the sweep asked for, its spec and precision (to name what differs from
    /// the one in the directory).
    pub hash: &'a str,
    pub spec: &'a crate::plan::SweepSpec,
    pub precision: crate::vocab::Precision,
}

/// What makes the sweep in a directory (its spec, precision and program version) another
/// than the one asked for, in words: the precision, the program version, or the spec's
/// keys that differ (at most three named).
pub fn difference(
    spec: &crate::plan::SweepSpec,
    precision: crate::vocab::Precision,
    version: &str,
    req: &Request,
) -> String {
    if precision != req.precision {
        return format!(
            "it was run in {}, this run asks for {}",
            precision.name(),
            req.precision.name()
        );
    }
    let there = serde_json::to_value(spec).unwrap_or_default();
    let asked = serde_json::to_value(req.spec).unwrap_or_default();
    let mut keys = Vec::new();
    differing_keys(&there, &asked, String::new(), &mut keys);
    if keys.is_empty() {
        if version != env!("CARGO_PKG_VERSION") {
            return format!(
                "it was written by rotorsweep {version}, this is {}",
                env!("CARGO_PKG_VERSION")
            );
        }
        return "its spec differs".into();
    }
    let more = keys.len().saturating_sub(3);
    keys.truncate(3);
    format!(
        "its spec differs in {}{}",
        keys.join(", "),
        if more > 0 {
            format!(" and {more} more")
        } else {
            String::new()
        }
    )
}

/// The dotted keys at which two JSON values differ (a table's keys in turn, else the value).
fn differing_keys(a: &serde_json::Value, b: &serde_json::Value, at: String, out: &mut Vec<String>) {
    use serde_json::Value::Object;
    match (a, b) {
        (Object(x), Object(y)) => {
            let mut names: Vec<&String> = x.keys().chain(y.keys()).collect();
            names.sort();
            names.dedup();
            for k in names {
                let path = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                match (x.get(k), y.get(k)) {
                    (Some(p), Some(q)) => differing_keys(p, q, path, out),
                    _ => out.push(path),
                }
            }
        }
        _ if a != b => out.push(if at.is_empty() { "the spec".into() } else { at }),
        _ => {}
    }
}

/// What the command does, decided before anything is changed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Action {
    /// A new sweep: write sweep.json listing the earlier sweep's files it replaces (removed
    /// only when the new one commits).
    Start { replaces: Vec<String> },
    /// Continue the run in the directory (its batches, its shard file, its commit).
    Continue,
    /// The sweep is committed already: finish its bookkeeping, nothing to compute.
    Complete,
    /// A sharded run joins (or starts) the sweep.json there.
    RunShard,
}

/// The files of a committed sweep a new one replaces: its results, its derived files and
/// (sharded) its shard files. Only names: removed at the new commit, if not rewritten.
fn files_of(manifest: &Manifest, sweep: Option<&SweepFile>) -> Vec<String> {
    let mut names: Vec<String> = manifest
        .described_files()
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    names.extend(crate::results::DERIVED.map(String::from));
    if let Some(s) = sweep {
        names.extend((0..s.shards).map(|index| {
            Shard {
                index,
                count: s.shards,
            }
            .file_name()
        }));
        names.extend(s.replaces.iter().cloned());
    }
    names.sort();
    names.dedup();
    names
}

/// Decides what a `sweep` command does with what `dir` holds, or refuses, saying why and
/// what would work instead. Nothing has been changed when it refuses.
pub fn decide(dir: &Path, state: &DirState, req: &Request) -> Result<Action> {
    let d = dir.display();
    let short = |h: &str| h[..12.min(h.len())].to_string();
    match (req.shard, state) {
        (None, DirState::Foreign(names)) => bail!(
            "output directory {d} is not empty ({}): choose another --out",
            names.join(", ")
        ),
        (None, DirState::Empty) => {
            if req.resume {
                bail!("--resume: {d} holds no earlier run to continue");
            }
            Ok(Action::Start {
                replaces: Vec::new(),
            })
        }
        (None, DirState::Finished { manifest, sweep }) => {
            let sharded = sweep.as_ref().is_some_and(|s| s.shards > 1);
            if req.force {
                if let Some(s) = sweep.as_ref().filter(|s| s.shards > 1) {
                    let running = DirGuard::running_shards(dir, s.shards);
                    if !running.is_empty() {
                        bail!(
                            "{d}: shards of its sweep are running; --force would replace their results under them"
                        );
                    }
                }
                return Ok(Action::Start {
                    replaces: files_of(manifest, sweep.as_ref()),
                });
            }
            if req.resume && !sharded && manifest.sweep_hash == req.hash {
                return Ok(Action::Complete);
            }
            if sharded {
                bail!(
                    "{d} holds a finished sharded sweep ({} shards, merged): choose another --out, or --force to replace it",
                    sweep.as_ref().map_or(0, |s| s.shards)
                );
            }
            if req.resume && manifest.sweep_hash != req.hash {
                bail!(
                    "--resume: {d} already holds a finished sweep, another one ({}): nothing of this sweep to continue; choose another --out (or --force to replace it)",
                    difference(
                        &manifest.spec,
                        manifest.precision,
                        &manifest.program_version,
                        req
                    )
                );
            }
            bail!(
                "{d} already holds a finished sweep{}: choose another --out (or --force to recompute it)",
                if sweep.is_some() {
                    " (the bookkeeping of a killed run remains: --resume tidies it)"
                } else {
                    ""
                }
            )
        }
        (None, DirState::Running(s)) => {
            if s.shards > 1 {
                bail!(
                    "{d} holds an unfinished sharded sweep ({} shards): run its shards with --shards {}, merge them, or choose another --out",
                    s.shards,
                    s.shards
                );
            }
            if req.force {
                return Ok(Action::Start {
                    replaces: s.replaces.clone(),
                });
            }
            if s.hash != req.hash {
                bail!(
                    "{d} holds an interrupted run of another sweep ({}; hash {}…, this one {}…): --force to start over, or choose another --out",
                    difference(&s.spec, s.precision, &s.program_version, req),
                    short(&s.hash),
                    short(req.hash)
                );
            }
            if req.resume {
                return Ok(Action::Continue);
            }
            bail!(
                "output directory {d} is not empty (an interrupted run of this spec): rerun with --resume to continue it, --force to start over, or choose another --out"
            )
        }
        (Some(shard), DirState::Finished { sweep, .. }) => match sweep {
            Some(s) if s.shards == shard.count && s.hash == req.hash => Ok(Action::RunShard),
            Some(s) if s.shards > 1 => bail!(
                "{d} holds another sharded sweep (hash {}…, {} shards; this one {}…, {} shards): use another --out",
                short(&s.hash),
                s.shards,
                short(req.hash),
                shard.count
            ),
            _ => bail!(
                "{d} holds a finished single-process sweep: a sharded run cannot share it; use another --out"
            ),
        },
        (Some(shard), DirState::Running(s)) => {
            if s.shards == shard.count && s.hash == req.hash {
                Ok(Action::RunShard)
            } else if s.shards == 1 {
                bail!(
                    "{d} holds an unfinished single-process sweep: a sharded run cannot share it; use another --out"
                )
            } else {
                bail!(
                    "{d} holds another sweep (hash {}…, {} shards; this one {}…, {} shards): use another --out",
                    short(&s.hash),
                    s.shards,
                    short(req.hash),
                    shard.count
                )
            }
        }
        // Sharded runs share a directory with files of their own (logs of a job array).
        (Some(_), DirState::Empty | DirState::Foreign(_)) => Ok(Action::RunShard),
    }
}

/// Why a directory without a manifest is not a results directory yet (None: it is one, or
/// holds no sweep at all — the reader says so): a run still going
/// (naming it), an unfinished single-process run (→ `--resume`), unmerged shards
/// (→ `missing`, `merge`), or no sweep at all.
pub fn unfinished(dir: &Path) -> Option<anyhow::Error> {
    if dir.join(MANIFEST).is_file() || !dir.is_dir() {
        return None;
    }
    let d = dir.display();
    if let Err(running) = DirGuard::refuse_if_held(dir, false) {
        return Some(running);
    }
    Some(match read_sweep_file(dir) {
        Ok(s) if s.shards == 1 => unfinished_single_run(dir),
        Ok(s) => anyhow::anyhow!(
            "{d} holds the shards of a sweep ({} shards), not yet merged: `rotorsweep missing {d}` lists those to run, then `rotorsweep merge {d}`",
            s.shards
        ),
        Err(_) => return None,
    })
}

/// An interrupted single-process run, sent to its fix (one message for `merge`, `missing`,
/// `plot` and `verify`).
pub fn unfinished_single_run(dir: &Path) -> anyhow::Error {
    anyhow::anyhow!(
        "{} holds an unfinished single-process run (interrupted), not shards: rerun its `rotorsweep sweep` command with --resume to finish it",
        dir.display()
    )
}

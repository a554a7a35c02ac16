//! One writer per results directory: advisory file locks (flock), held for the whole run.
//!
//! `DIR/.rotorsweep.lock` is taken exclusively by a single-process run and by `merge`, and
//! shared by every shard of a sharded sweep, each of which also holds its own
//! `DIR/.rotorsweep-shard-I-of-N.lock` exclusively: the shards of a job array run side by
//! side, while a second single run, a merge or a run of another kind is refused at once,
//! naming the holder. The kernel releases a lock when its process dies, so a killed run
//! leaves no stale lock behind: `--resume` takes it again. The lock files stay (removing
//! a lock file another process may be opening would let two processes lock two files).

use anyhow::{Context, Result, bail};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

pub const DIR_LOCK: &str = ".rotorsweep.lock";

/// The lock file of shard `index` of `count`.
pub fn shard_lock_name(index: u64, count: u64) -> String {
    format!(".rotorsweep-shard-{index:04}-of-{count:04}.lock")
}

/// Held locks; dropping the guard releases them.
#[derive(Debug)]
pub struct DirGuard {
    _files: Vec<File>,
    pub dir: PathBuf,
}

fn open(path: &Path) -> Result<File> {
    OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .with_context(|| format!("cannot open the lock file {}", path.display()))
}

/// Who holds a lock, as the holder wrote it (pid, host, start, command).
fn holder(path: &Path) -> String {
    let mut text = String::new();
    let _ = File::open(path).and_then(|mut f| f.read_to_string(&mut text));
    let text = text.trim();
    if text.is_empty() {
        "another rotorsweep process".into()
    } else {
        text.to_string()
    }
}

/// Writes who holds the lock into it (for the message of the one refused).
fn sign(file: &mut File) {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    let command: Vec<String> = std::env::args().collect();
    let started = humantime::format_rfc3339_seconds(std::time::SystemTime::now());
    let _ = file.set_len(0);
    let _ = file.rewind();
    let _ = write!(
        file,
        "pid {} on {} since {started}: {}",
        std::process::id(),
        host.trim(),
        command.join(" ")
    );
    let _ = file.flush();
}

fn refused(path: &Path, what: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "{} is in use: running ({}; {what}); wait for it to finish",
        path.parent().unwrap_or(path).display(),
        holder(path)
    )
}

impl DirGuard {
    /// The whole directory, for a single-process run or a merge.
    pub fn exclusive(dir: &Path) -> Result<DirGuard> {
        let path = dir.join(DIR_LOCK);
        let mut file = open(&path)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                return Err(refused(&path, "a run or the shards of a sweep hold it"));
            }
            Err(TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("cannot lock {}", path.display()));
            }
        }
        sign(&mut file);
        Ok(DirGuard {
            _files: vec![file],
            dir: dir.to_path_buf(),
        })
    }

    /// Refuses at once when another process holds `dir`'s lock in a way this run could not
    /// share (`shard`: a shard shares it with other shards). Taken before the directory is
    /// judged: a holder that has locked but not yet written its sweep.json is "in use",
    /// not "empty". Creates nothing; the probe's lock is released on return.
    pub fn refuse_if_held(dir: &Path, shard: bool) -> Result<()> {
        let path = dir.join(DIR_LOCK);
        let Ok(file) = File::open(&path) else {
            return Ok(());
        };
        let probe = if shard {
            file.try_lock_shared()
        } else {
            file.try_lock()
        };
        match probe {
            Err(TryLockError::WouldBlock) if shard => {
                Err(refused(&path, "a single-process run or a merge holds it"))
            }
            Err(TryLockError::WouldBlock) => {
                Err(refused(&path, "a run or the shards of a sweep hold it"))
            }
            _ => Ok(()),
        }
    }

    /// One shard of a sharded sweep: the directory shared, the shard's own lock exclusive.
    pub fn shard(dir: &Path, index: u64, count: u64) -> Result<DirGuard> {
        let path = dir.join(DIR_LOCK);
        let shared = open(&path)?;
        match shared.try_lock_shared() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                return Err(refused(&path, "a single-process run or a merge holds it"));
            }
            Err(TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("cannot lock {}", path.display()));
            }
        }
        let own = dir.join(shard_lock_name(index, count));
        let mut file = open(&own)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                bail!(
                    "shard {index}/{count} of {} is already running ({}): one process per shard",
                    dir.display(),
                    holder(&own)
                );
            }
            Err(TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("cannot lock {}", own.display()));
            }
        }
        sign(&mut file);
        Ok(DirGuard {
            _files: vec![shared, file],
            dir: dir.to_path_buf(),
        })
    }

    /// Every shard lock in `dir` held by a running process right now, whatever the shard
    /// count (a shard that has taken its lock but not yet written sweep.json is running).
    pub fn any_running_shards(dir: &Path) -> Vec<String> {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return Vec::new();
        };
        let mut running: Vec<String> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.file_name().is_some_and(|n| {
                    let n = n.to_string_lossy();
                    n.starts_with(".rotorsweep-shard-") && n.ends_with(".lock")
                })
            })
            .filter(|p| {
                File::open(p)
                    .is_ok_and(|f| matches!(f.try_lock_shared(), Err(TryLockError::WouldBlock)))
            })
            .map(|p| holder(&p))
            .collect();
        running.sort();
        running
    }

    /// The shards among `count` whose lock is held by a running process right now.
    pub fn running_shards(dir: &Path, count: u64) -> Vec<(u64, String)> {
        (0..count)
            .filter_map(|index| {
                let path = dir.join(shard_lock_name(index, count));
                let file = File::open(&path).ok()?;
                match file.try_lock_shared() {
                    Err(TryLockError::WouldBlock) => Some((index, holder(&path))),
                    _ => None,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn in_use(r: Result<()>) -> bool {
        r.is_err_and(|e| e.to_string().contains("is in use"))
    }

    #[test]
    fn a_held_lock_is_refused_before_the_directory_is_judged() {
        let dir = std::env::temp_dir().join(format!("rotorsweep-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // No lock file yet: nothing to refuse, and the probe creates none.
        assert!(DirGuard::refuse_if_held(&dir, false).is_ok());
        assert!(!dir.join(DIR_LOCK).exists());
        {
            let _single = DirGuard::exclusive(&dir).unwrap();
            assert!(in_use(DirGuard::refuse_if_held(&dir, false)));
            assert!(in_use(DirGuard::refuse_if_held(&dir, true)));
        }
        // Released (the holder gone): free for either kind again.
        assert!(DirGuard::refuse_if_held(&dir, false).is_ok());
        {
            let _shard = DirGuard::shard(&dir, 0, 2).unwrap();
            assert!(
                DirGuard::refuse_if_held(&dir, true).is_ok(),
                "shards share it"
            );
            assert!(in_use(DirGuard::refuse_if_held(&dir, false)));
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

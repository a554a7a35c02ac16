//! Output files that are complete or absent: write to a temporary name, fsync, rename.

use anyhow::{Context, Result, bail};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically (temporary file in the same directory, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temporary_name(path);
    let result = (|| -> Result<()> {
        let mut file =
            File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        file.write_all(bytes)
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        file.sync_all()
            .with_context(|| format!("cannot sync {}", tmp.display()))?;
        fs::rename(&tmp, path)
            .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Writes `value` as pretty-printed JSON to `path` atomically ([`write_atomic`]).
pub fn write_json_atomic(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    write_atomic(path, serde_json::to_string_pretty(value)?.as_bytes())
}

/// `DIR/.NAME.tmp-PID`: hidden, in the same directory so the rename is atomic.
fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Creates the output directory (and parents). Refuses a path that is a file.
pub fn create_output_dir(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        bail!(
            "output path {} exists and is not a directory",
            dir.display()
        );
    }
    fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    // Probe writability now, before any work is done.
    let probe = dir.join(format!(".rotorsweep-probe-{}", std::process::id()));
    File::create(&probe)
        .with_context(|| format!("output directory {} is not writable", dir.display()))?;
    let _ = fs::remove_file(probe);
    Ok(())
}

/// Checks, without creating anything, that `dir` could be created and written.
pub fn check_output_path(dir: &Path) -> Result<()> {
    if dir.exists() {
        if !dir.is_dir() {
            bail!(
                "output path {} exists and is not a directory",
                dir.display()
            );
        }
        let meta = fs::metadata(dir)?;
        if meta.permissions().readonly() {
            bail!("output directory {} is not writable", dir.display());
        }
        return Ok(());
    }
    // The nearest existing ancestor must be a directory.
    let mut ancestor = dir.parent();
    while let Some(a) = ancestor {
        if a.as_os_str().is_empty() || a.exists() {
            if !a.as_os_str().is_empty() && !a.is_dir() {
                bail!(
                    "cannot create output directory {}: {} is not a directory",
                    dir.display(),
                    a.display()
                );
            }
            return Ok(());
        }
        ancestor = a.parent();
    }
    Ok(())
}

/// Formats a CSV of named f64 columns (equal lengths), `%.9e`-style with full precision.
pub fn csv_columns(header: &[&str], columns: &[&[f64]]) -> String {
    let rows = columns.first().map_or(0, |c| c.len());
    let mut out = String::with_capacity(rows * columns.len() * 18 + 64);
    out.push_str(&header.join(","));
    out.push('\n');
    for r in 0..rows {
        for (i, c) in columns.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            out.push_str(&format_number(c[r]));
        }
        out.push('\n');
    }
    out
}

/// Shortest representation that round-trips an f64 (Rust's `Display`), `nan`/`inf` spelled
/// as numpy and pandas read them.
pub fn format_number(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else if x == 0.0 || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

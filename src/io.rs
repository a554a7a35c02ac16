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

/// The memory the system can give a new process [bytes] (`MemAvailable` of /proc/meminfo),
/// when known.
pub fn available_memory() -> Option<u64> {
    let text = fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// A byte count for messages: `1.5 GiB`, `320 MiB`, `12 KiB`.
pub fn human_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.1} GiB", b / (1u64 << 30) as f64)
    } else if b >= (1u64 << 20) as f64 {
        format!("{:.0} MiB", b / (1u64 << 20) as f64)
    } else {
        format!("{:.0} KiB", (b / 1024.0).ceil())
    }
}

/// `x` to `digits` significant digits for messages: `2.5e8`, `75.4`, `1.2346e-5` (never
/// the hundreds of digits `{:.0}` gives a huge number).
pub fn sig(x: f64, digits: usize) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let exponent = x.abs().log10().floor() as i32;
    if (-3..6).contains(&exponent) {
        let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
        let text = format!("{x:.decimals$}");
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text
        }
    } else {
        let text = format!("{x:.prec$e}", prec = digits.saturating_sub(1));
        let (mantissa, exp) = text.split_once('e').expect("exponent form");
        let mantissa = if mantissa.contains('.') {
            mantissa.trim_end_matches('0').trim_end_matches('.')
        } else {
            mantissa
        };
        format!("{mantissa}e{exp}")
    }
}

/// `x` > 0 rounded up to `digits` significant digits: a bound quoted in a message that
/// must itself pass ("raise the speed to ≥ …").
pub fn ceil_sig(x: f64, digits: i32) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let unit = 10f64.powi(x.log10().floor() as i32 - (digits - 1));
    (x / unit).ceil() * unit
}

#[cfg(test)]
mod tests {
    use super::{ceil_sig, sig};

    #[test]
    fn bounds_round_up() {
        assert_eq!(ceil_sig(2.542871, 5), 2.5429);
        assert!(ceil_sig(2.54287, 5) >= 2.54287);
        assert_eq!(ceil_sig(1234.0, 2), 1300.0);
    }

    #[test]
    fn significant_digits_stay_short() {
        assert_eq!(sig(2.499999999999998e8, 4), "2.5e8");
        assert_eq!(sig(75.39, 3), "75.4");
        assert_eq!(sig(37529.3, 5), "37529");
        assert_eq!(sig(1e300, 4), "1e300");
        assert_eq!(sig(-0.000123456, 3), "-1.23e-4");
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(sig(100.0, 4), "100");
    }
}

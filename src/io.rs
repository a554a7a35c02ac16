//! Output files that are complete or absent: write to a temporary name, fsync, rename.
//! Every file operation of the results paths goes through the functions here, so each
//! names its path on failure and each is a fault point for the kill-and-resume tests.
//! And the lines a command writes to the terminal ([`say!`], [`show!`]), which a closed
//! pipe silences but never stops.

use anyhow::{Context, Result, bail};
use std::fs::{self, File};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Where a line goes: standard output (what a caller may pipe into another program) or
/// standard error (messages and progress).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    Out = 0,
    Err = 1,
}

/// Whether each stream's reader went away.
static CLOSED: [AtomicBool; 2] = [AtomicBool::new(false), AtomicBool::new(false)];

/// Writes `text` (and a newline) to `stream`, never panicking: once a write fails — a closed
/// pipe, the reader gone (`| head`) — the stream stays silent for the rest of the process and
/// the work goes on. Every line a command prints goes through here ([`say!`], [`show!`]:
/// `println!` would panic, killing a running sweep, at its next progress line).
pub fn write_to(stream: Stream, text: std::fmt::Arguments, newline: bool) {
    let closed = &CLOSED[stream as usize];
    if closed.load(Ordering::Relaxed) {
        return;
    }
    fn write(w: &mut impl Write, text: std::fmt::Arguments, newline: bool) -> std::io::Result<()> {
        w.write_fmt(text)?;
        if newline {
            w.write_all(b"\n")?;
        }
        w.flush()
    }
    let written = match stream {
        Stream::Out => write(&mut std::io::stdout().lock(), text, newline),
        Stream::Err => write(&mut std::io::stderr().lock(), text, newline),
    };
    if written.is_err() {
        closed.store(true, Ordering::Relaxed);
    }
}

/// A line to standard error ([`write_to`]): a message, a warning, progress.
#[macro_export]
macro_rules! say {
    () => {
        $crate::io::write_to($crate::io::Stream::Err, format_args!(""), true)
    };
    ($($arg:tt)*) => {
        $crate::io::write_to($crate::io::Stream::Err, format_args!($($arg)*), true)
    };
}

/// A line to standard output ([`write_to`]): what a command reports as its result.
#[macro_export]
macro_rules! show {
    () => {
        $crate::io::write_to($crate::io::Stream::Out, format_args!(""), true)
    };
    ($($arg:tt)*) => {
        $crate::io::write_to($crate::io::Stream::Out, format_args!($($arg)*), true)
    };
}

/// A fault injected at the N-th file operation of a process (`ROTORSWEEP_FAULT`), for the
/// tests that kill a run at every step of its writes and resume it:
/// `kill@N` aborts the process (no cleanup, as SIGKILL), `enospc@N` fails that operation
/// with "No space left on device", `trace` prints every operation with its number,
/// `free=BYTES` and `memory=BYTES` report at most that much free disk and available memory
/// (the refusals of a run that would not fit).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fault {
    Kill(u64),
    NoSpace(u64),
    Trace,
    Free(u64),
    Memory(u64),
}

fn fault() -> Option<Fault> {
    static FAULT: OnceLock<Option<Fault>> = OnceLock::new();
    *FAULT.get_or_init(|| {
        let text = std::env::var("ROTORSWEEP_FAULT").ok()?;
        let at = |prefix: &str| text.strip_prefix(prefix).and_then(|n| n.parse().ok());
        if text == "trace" {
            Some(Fault::Trace)
        } else if let Some(n) = at("kill@") {
            Some(Fault::Kill(n))
        } else if let Some(n) = at("free=") {
            Some(Fault::Free(n))
        } else if let Some(n) = at("memory=") {
            Some(Fault::Memory(n))
        } else {
            at("enospc@").map(Fault::NoSpace)
        }
    })
}

/// Counts one file operation and applies the injected fault, if any, to it.
fn fault_point(what: &str, path: &Path) -> std::io::Result<()> {
    static COUNT: AtomicU64 = AtomicU64::new(0);
    let Some(f) = fault() else {
        return Ok(());
    };
    let n = COUNT.fetch_add(1, Ordering::SeqCst) + 1;
    match f {
        Fault::Trace => crate::say!("fault point {n}: {what} {}", path.display()),
        Fault::Kill(k) if k == n => std::process::abort(),
        Fault::NoSpace(k) if k == n => {
            // ENOSPC, as the kernel reports a full disk (Linux: 28).
            return Err(std::io::Error::from_raw_os_error(28));
        }
        _ => {}
    }
    Ok(())
}

/// Creates (truncates) `path` for writing.
pub fn create(path: &Path) -> Result<File> {
    fault_point("create", path)
        .and_then(|_| File::create(path))
        .with_context(|| format!("cannot create {}", path.display()))
}

/// Flushes `file` (at `path`) to the disk.
pub fn sync(file: &File, path: &Path) -> Result<()> {
    fault_point("sync", path)
        .and_then(|_| file.sync_all())
        .with_context(|| format!("cannot write {} to the disk", path.display()))
}

/// Renames `from` to `to` (replacing `to`), atomically.
pub fn rename(from: &Path, to: &Path) -> Result<()> {
    fault_point("rename", to)
        .and_then(|_| fs::rename(from, to))
        .with_context(|| format!("cannot rename {} to {}", from.display(), to.display()))
}

/// Removes the file `path`; a file already absent is fine.
pub fn remove_file(path: &Path) -> Result<()> {
    fault_point("remove", path)
        .and_then(|_| match fs::remove_file(path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            other => other,
        })
        .with_context(|| format!("cannot remove {}", path.display()))
}

/// Removes the directory `path` and everything in it; one already absent is fine.
pub fn remove_dir_all(path: &Path) -> Result<()> {
    fault_point("remove", path)
        .and_then(|_| match fs::remove_dir_all(path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            other => other,
        })
        .with_context(|| format!("cannot remove {}", path.display()))
}

/// Writes `bytes` to `path` atomically (temporary file in the same directory, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temporary_name(path);
    let result = (|| -> Result<()> {
        let mut file = create(&tmp)?;
        fault_point("write", &tmp)
            .and_then(|_| file.write_all(bytes))
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        sync(&file, &tmp)?;
        rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Reads a file the program is given (a spec, a parameter file, a results file), refusing
/// one larger than `limit` bytes. The limit is kept by reading at most `limit + 1` bytes,
/// not by asking the length: a device (`/dev/zero`), a pipe or a file still growing has no
/// length to ask.
pub fn read_limited(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>> {
    let file =
        File::open(path).with_context(|| format!("cannot read {what} {}", path.display()))?;
    read_to_limit(file, limit, path, what)
}

/// What is left of `file` (opened from `path`), refused past `limit` bytes.
fn read_to_limit(file: File, limit: u64, path: &Path, what: &str) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .with_context(|| format!("cannot read {what} {}", path.display()))?;
    if bytes.len() as u64 > limit {
        bail!(
            "{what} {} is larger than the {} such a file may be",
            path.display(),
            human_bytes(limit)
        );
    }
    Ok(bytes)
}

/// The content of `path`, a regular file of a results or paper directory, refused when it is
/// anything else (a FIFO, a device, a directory: opened without blocking, then checked on
/// the open handle, so that a file swapped for a FIFO in between cannot block) or larger
/// than `limit` bytes.
pub fn read_regular(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>> {
    let cannot = || format!("cannot read {what} {}", path.display());
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).with_context(cannot)?;
    let kind = file.metadata().with_context(cannot)?.file_type();
    if !kind.is_file() {
        bail!("{what} {} is not a regular file", path.display());
    }
    read_to_limit(file, limit, path, what)
}

/// A deserializer's message in a spec author's words: the Rust types it names (`u32`,
/// `i128`, `f64`, a `map`) as the values a spec holds ("a whole number from 0 to
/// 4294967295", "a table"). Any other message is kept as it is.
pub fn plain_words(message: &str) -> String {
    let expected = |t: &str| -> String {
        let range = |lo: &str, hi: &str| format!("a whole number from {lo} to {hi}");
        match t.trim() {
            "u8" => range("0", "255"),
            "u16" => range("0", "65535"),
            "u32" => range("0", "4294967295"),
            "u64" | "usize" => range("0", "18446744073709551615"),
            "i32" => range("-2147483648", "2147483647"),
            "i64" | "isize" => range("-9223372036854775808", "9223372036854775807"),
            "f32" | "f64" => "a number".into(),
            "a string" | "string" => "text in quotes".into(),
            "a boolean" => "true or false".into(),
            "a sequence" | "sequence" => "a list [ … ]".into(),
            other if other.starts_with("struct ") || other.starts_with("a map") => "a table".into(),
            other => other.to_string(),
        }
    };
    let found = |what: &str| -> String {
        let what = what.trim();
        if let (Some(a), Some(b)) = (what.find('`'), what.rfind('`'))
            && b > a
        {
            return what[a + 1..b].to_string();
        }
        match what {
            "map" => "a table".into(),
            "sequence" => "a list".into(),
            other => other.to_string(),
        }
    };
    for (prefix, verb) in [("invalid type: ", "where"), ("invalid value: ", "is not")] {
        if let Some((what, wanted)) = message
            .strip_prefix(prefix)
            .and_then(|rest| rest.rsplit_once(", expected "))
        {
            return if verb == "where" {
                format!("{} where {} was expected", found(what), expected(wanted))
            } else {
                format!("{} is not {}", found(what), expected(wanted))
            };
        }
    }
    if message == "wanted string or table" {
        return "text in quotes or a table was expected".into();
    }
    message.to_string()
}

/// Parses TOML `text`. A syntax error is reported as "line L, column C: message" with at
/// most 80 characters of its line (the parser's own report quotes the whole line, however
/// long: a 64 MiB one-line file would fill the terminal).
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        let message = plain_words(e.message().trim());
        let Some(span) = e.span() else {
            return anyhow::anyhow!(message);
        };
        let mut at = span.start.min(text.len());
        while !text.is_char_boundary(at) {
            at -= 1;
        }
        let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
        let end = text[at..].find('\n').map_or(text.len(), |i| at + i);
        let line = text[..at].matches('\n').count() + 1;
        let column = text[start..at].chars().count() + 1;
        let chars: Vec<char> = text[start..end].chars().collect();
        let from = (column - 1).saturating_sub(40);
        let to = (column - 1 + 40).min(chars.len());
        let mut snippet: String = chars[from..to]
            .iter()
            .collect::<String>()
            .escape_debug()
            .to_string();
        if from > 0 {
            snippet.insert(0, '…');
        }
        if to < chars.len() {
            snippet.push('…');
        }
        anyhow::anyhow!("line {line}, column {column}: {message}: `{snippet}`")
    })
}

/// [`read_limited`] as UTF-8 text.
pub fn read_text_limited(path: &Path, limit: u64, what: &str) -> Result<String> {
    let bytes = if path == Path::new("-") {
        // `-`: standard input, as every Unix tool reads it.
        let mut bytes = Vec::new();
        std::io::stdin()
            .lock()
            .take(limit.saturating_add(1))
            .read_to_end(&mut bytes)
            .with_context(|| format!("cannot read {what} from standard input"))?;
        if bytes.len() as u64 > limit {
            bail!(
                "{what} on standard input is larger than the {} such a file may be",
                human_bytes(limit)
            );
        }
        bytes
    } else {
        read_limited(path, limit, what)?
    };
    String::from_utf8(bytes).with_context(|| format!("{what} {} is not UTF-8 text", path.display()))
}

/// The disk space left to a new file in `dir` [bytes], when known.
pub fn available_disk(dir: &Path) -> Option<u64> {
    let free = fs4::available_space(dir).ok();
    match fault() {
        Some(Fault::Free(injected)) => Some(free.map_or(injected, |f| f.min(injected))),
        _ => free,
    }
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
pub fn csv_columns(header: &[crate::vocab::Column], columns: &[&[f64]]) -> String {
    let rows = columns.first().map_or(0, |c| c.len());
    let mut out = String::with_capacity(rows * columns.len() * 18 + 64);
    out.push_str(&crate::vocab::header(header));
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
    match fault() {
        Some(Fault::Memory(injected)) => Some(injected.min(kib * 1024)),
        _ => Some(kib * 1024),
    }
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

//! Shard and part files: the per-instance results of a set of grid indices, as written by
//! one shard of a sweep (and, while it runs, by each finished batch so that a killed run
//! resumes).
//!
//! Layout: a first line `ROTORSWEEP-SHARD 1`, a JSON header line ([`ShardHeader`]), then
//! fixed-size little-endian records in increasing grid index (see [`RecordLayout`]). Every
//! value is stored in f64 (the f32 values of an f32 run convert exactly), so a merged result
//! is exactly what one process would have written.

use crate::analysis::observe::{Extremes, RubContact};
use crate::sweep::spec::SweepSpec;
use crate::sweep::{BackendInfo, InstanceResult, Integration, Status};
use crate::vocab::Precision;
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;

const MAGIC: &str = "ROTORSWEEP-SHARD 1";

/// The hash that ties shards to one sweep: the spec (grid, parameters, integration and
/// outputs), the precision and the program version.
pub fn sweep_hash(spec: &SweepSpec, precision: Precision) -> String {
    let canonical = serde_json::json!({
        "spec": spec,
        "precision": precision,
        "program_version": env!("CARGO_PKG_VERSION"),
        "format": MAGIC,
    });
    let digest = Sha256::digest(canonical.to_string().as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// The header of a shard or part file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShardHeader {
    pub hash: String,
    pub program_version: String,
    /// Shard I of N: the file holds grid indices g ≡ I (mod N)…
    pub shard: u64,
    pub shards: u64,
    /// …at positions `first..first + count` of that list (g = shard + k·shards).
    pub first: u64,
    pub count: u64,
    pub integration: Integration,
    pub precision: Precision,
    pub backend: BackendInfo,
}

/// Sizes of a record for a sweep's integration settings.
#[derive(Clone, Copy, Debug)]
pub struct RecordLayout {
    sampled: usize,
    series: usize,
    growth: usize,
}

impl RecordLayout {
    pub fn new(integ: &Integration) -> Self {
        RecordLayout {
            sampled: integ.sampled_revs as usize,
            series: integ.series_len(),
            growth: integ.growth_len(),
        }
    }

    /// g (u64), 6 u32 (status, fail rev, fail step, Poincaré/series/growth counts),
    /// contact steps (u64), 6 observables, then the arrays, in f64.
    pub fn bytes(&self) -> usize {
        8 + 24 + 8 + 8 * (6 + 4 * self.sampled + 2 * self.series + self.growth)
    }

    pub fn encode(&self, g: u64, r: &InstanceResult, out: &mut Vec<u8>) {
        let start = out.len();
        out.extend_from_slice(&g.to_le_bytes());
        for v in [
            r.status.code(),
            r.fail_rev,
            r.fail_step,
            r.poincare.len() as u32,
            r.series.len() as u32,
            r.lyap_growth.len() as u32,
        ] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&r.contact.steps.to_le_bytes());
        let mut put = |x: f64| out.extend_from_slice(&x.to_le_bytes());
        let e = &r.extremes;
        for x in [
            e.x_min,
            e.x_max,
            e.y_min,
            e.y_max,
            e.r_max,
            r.contact.force_max,
        ] {
            put(x);
        }
        for k in 0..self.sampled {
            let q = r.poincare.get(k).copied().unwrap_or([f64::NAN; 4]);
            q.into_iter().for_each(&mut put);
        }
        for k in 0..self.series {
            let s = r.series.get(k).copied().unwrap_or([f64::NAN; 2]);
            s.into_iter().for_each(&mut put);
        }
        for k in 0..self.growth {
            put(r.lyap_growth.get(k).copied().unwrap_or(f64::NAN));
        }
        debug_assert_eq!(out.len() - start, self.bytes());
    }

    pub fn decode(&self, b: &[u8]) -> Result<(u64, InstanceResult)> {
        if b.len() != self.bytes() {
            bail!("record of {} bytes, expected {}", b.len(), self.bytes());
        }
        let u64_at = |i: usize| u64::from_le_bytes(b[i..i + 8].try_into().expect("8 bytes"));
        let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().expect("4 bytes"));
        let f64_at =
            |k: usize| f64::from_le_bytes(b[40 + 8 * k..48 + 8 * k].try_into().expect("8 bytes"));
        let g = u64_at(0);
        let code = u32_at(8);
        if code > 2 {
            bail!("record of instance {g}: bad status {code}");
        }
        let (np, ns, ngr) = (
            u32_at(20) as usize,
            u32_at(24) as usize,
            u32_at(28) as usize,
        );
        if np > self.sampled || ns > self.series || ngr > self.growth {
            bail!("record of instance {g}: counts beyond the layout");
        }
        let obs: Vec<f64> = (0..6).map(f64_at).collect();
        let p0 = 6;
        let s0 = p0 + 4 * self.sampled;
        let g0 = s0 + 2 * self.series;
        Ok((
            g,
            InstanceResult {
                status: Status::from_code(code),
                fail_rev: u32_at(12),
                fail_step: u32_at(16),
                extremes: Extremes {
                    x_min: obs[0],
                    x_max: obs[1],
                    y_min: obs[2],
                    y_max: obs[3],
                    r_max: obs[4],
                },
                contact: RubContact {
                    steps: u64_at(32),
                    force_max: obs[5],
                },
                poincare: (0..np)
                    .map(|k| std::array::from_fn(|j| f64_at(p0 + 4 * k + j)))
                    .collect(),
                series: (0..ns)
                    .map(|k| std::array::from_fn(|j| f64_at(s0 + 2 * k + j)))
                    .collect(),
                lyap_growth: (0..ngr).map(|k| f64_at(g0 + k)).collect(),
            },
        ))
    }
}

/// The bytes of a part or shard file.
pub fn encode_file(header: &ShardHeader, records: &[(u64, &InstanceResult)]) -> Result<Vec<u8>> {
    let layout = RecordLayout::new(&header.integration);
    let mut out = format!("{MAGIC}\n{}\n", serde_json::to_string(header)?).into_bytes();
    out.reserve(records.len() * layout.bytes());
    for (g, r) in records {
        layout.encode(*g, r, &mut out);
    }
    Ok(out)
}

/// A shard or part file opened for reading its records in order.
pub struct ShardReader {
    pub header: ShardHeader,
    layout: RecordLayout,
    reader: BufReader<std::fs::File>,
    left: u64,
    path: std::path::PathBuf,
}

impl ShardReader {
    pub fn open(path: &Path) -> Result<Self> {
        let file =
            std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
        let len = file.metadata()?.len();
        let mut reader = BufReader::new(file);
        let mut line = String::new();
        reader.read_line(&mut line)?;
        if line.trim_end() != MAGIC {
            bail!("{} is not a rotorsweep shard file", path.display());
        }
        let mut json = String::new();
        reader.read_line(&mut json)?;
        let header: ShardHeader = serde_json::from_str(&json)
            .with_context(|| format!("{}: unreadable shard header", path.display()))?;
        let layout = RecordLayout::new(&header.integration);
        let body = len - (line.len() + json.len()) as u64;
        if body != header.count * layout.bytes() as u64 {
            bail!(
                "{} is truncated or damaged: {body} bytes of records, expected {} × {}",
                path.display(),
                header.count,
                layout.bytes()
            );
        }
        Ok(ShardReader {
            left: header.count,
            header,
            layout,
            reader,
            path: path.to_path_buf(),
        })
    }

    /// The next record, checked to be the grid index expected at its position.
    pub fn next_record(&mut self) -> Result<Option<(u64, InstanceResult)>> {
        if self.left == 0 {
            return Ok(None);
        }
        let mut buf = vec![0u8; self.layout.bytes()];
        self.reader
            .read_exact(&mut buf)
            .with_context(|| format!("reading {}", self.path.display()))?;
        let position = self.header.first + (self.header.count - self.left);
        self.left -= 1;
        let (g, r) = self.layout.decode(&buf)?;
        let expected = self.header.shard + position * self.header.shards;
        if g != expected {
            bail!(
                "{}: record {position} holds instance {g}, expected {expected}",
                self.path.display()
            );
        }
        Ok(Some((g, r)))
    }
}

/// Appends the records of `from` (already opened) to `out`.
pub fn copy_records(from: &mut ShardReader, out: &mut impl Write) -> Result<u64> {
    let mut n = 0;
    let mut buf = Vec::with_capacity(from.layout.bytes());
    while let Some((g, r)) = from.next_record()? {
        buf.clear();
        from.layout.encode(g, &r, &mut buf);
        out.write_all(&buf)?;
        n += 1;
    }
    Ok(n)
}

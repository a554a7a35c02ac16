//! `rotorsweep bench`: instance-steps per second of the full model on one backend, at
//! several instance counts and precisions, and optionally the time of a whole sweep (what
//! `scripts/gpu-bench.sh` records on a machine with a GPU).

use super::DeviceArgs;
use crate::backends::open;
use crate::bench::{Measurement, integration, measure};
use crate::io::write_json_atomic;
use crate::plan::Plan;
use crate::runner::run_sweep;
use crate::vocab::Precision;
use anyhow::{Context, Result, bail};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Instance counts to measure (comma list; 1e5 style accepted).
    #[arg(long, default_value = "4096", value_name = "N,N,…")]
    pub instances: String,
    /// Precisions to measure (comma list); f64 is skipped, with a note, where the adapter
    /// has no SHADER_F64.
    #[arg(long, default_value = "f32,f64", value_name = "f32,f64")]
    pub precisions: String,
    /// Revolutions before observing and observed (256 steps each).
    #[arg(long, default_value_t = 4, value_name = "N")]
    pub transient_revs: u32,
    #[arg(long, default_value_t = 4, value_name = "N")]
    pub sampled_revs: u32,
    /// Also run this sweep spec end to end (into a scratch directory, removed after) and
    /// record its time.
    #[arg(long, value_name = "SPEC")]
    pub map: Option<PathBuf>,
    /// With --map: run it with `settle = "off"` and `"auto"` one after the other on the
    /// same backend, and compare time, instance-steps, classes and (with starts)
    /// attractor counts (README, Settling).
    #[arg(long, requires = "map")]
    pub settle_compare: bool,
    /// Write the results as one JSON file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    #[command(flatten)]
    pub device: DeviceArgs,
}

/// A comma list of counts, each an integer or a float such as 1e5.
fn counts(text: &str) -> Result<Vec<usize>> {
    text.split(',')
        .map(|item| {
            let x: f64 = item
                .trim()
                .parse()
                .with_context(|| format!("--instances {item:?}: not a number"))?;
            if !((1.0..=1e8).contains(&x) && x.fract() == 0.0) {
                bail!("--instances {item}: must be a whole number from 1 to 1e8");
            }
            Ok(x as usize)
        })
        .collect()
}

pub fn run(args: BenchArgs) -> Result<()> {
    let counts = counts(&args.instances)?;
    let precisions: Vec<Precision> = args
        .precisions
        .split(',')
        .map(|p| {
            Precision::parse(p.trim())
                .with_context(|| format!("--precisions {p:?}: expected f32 or f64"))
        })
        .collect::<Result<_>>()?;
    if args.transient_revs + args.sampled_revs == 0 || args.sampled_revs == 0 {
        bail!("--sampled-revs 0: at least one revolution must be sampled");
    }
    let integ = integration(args.transient_revs, args.sampled_revs);
    let mut measurements: Vec<Measurement> = Vec::new();
    let mut notes: Vec<String> = Vec::new();
    let mut map = serde_json::Value::Null;
    for (k, &precision) in precisions.iter().enumerate() {
        let mut opened = match open(&args.device.options(precision)) {
            Ok(o) => o,
            Err(e) if precision == Precision::F64 && format!("{e:#}").contains("SHADER_F64") => {
                notes.push(format!("f64 not measured: {e:#}"));
                eprintln!("bench: f64 skipped ({e:#})");
                continue;
            }
            Err(e) => return Err(e),
        };
        eprintln!("bench: {}", opened.note);
        for &count in &counts {
            let m = measure(opened.backend.as_mut(), count, integ)?;
            println!(
                "throughput backend={} precision={} instances={} steps={} batches={} seconds={:.3} inst_steps_per_s={:.4e}",
                m.backend,
                m.precision,
                m.instances,
                m.steps_per_instance,
                m.batches,
                m.seconds,
                m.inst_steps_per_s
            );
            measurements.push(m);
        }
        if let (Some(spec), 0, true) = (&args.map, k, args.settle_compare) {
            let plan = Plan::from_file(spec)?;
            map = settle_compare(&plan, opened.backend.as_mut(), spec)?;
        } else if let (Some(spec), 0) = (&args.map, k) {
            let plan = Plan::from_file(spec)?;
            let manifest = in_scratch(&plan, opened.backend.as_mut(), "map", |m, _| Ok(m))?;
            let t = &manifest.timings;
            println!(
                "sweep {}: {} instances in {:.2} s ({:.3e} instance-steps/s) on {}",
                spec.display(),
                manifest.instance_count,
                t.total_s,
                t.inst_steps_per_s,
                manifest.backend.name
            );
            map = serde_json::json!({
                "spec": spec.display().to_string(),
                "instances": manifest.instance_count,
                "grid_shape": manifest.grid_shape,
                "backend": manifest.backend.name,
                "precision": manifest.precision,
                "integrate_s": t.integrate_s,
                "total_s": t.total_s,
                "inst_steps_per_s": t.inst_steps_per_s,
                "status_counts": manifest.status_counts,
            });
        }
    }
    if let Some(path) = &args.json {
        let report = serde_json::json!({
            "program_version": env!("CARGO_PKG_VERSION"),
            "cpus": std::thread::available_parallelism().map_or(1, |n| n.get()),
            "workload": "speed 500–2500 rad/s × kt {2.5e6, 2.5e7} × kr {0, 2.5e7, 1.25e8}, 256 steps/rev",
            "integration": integ,
            "throughput": measurements,
            "sweep": map,
            "notes": notes,
        });
        write_json_atomic(path, &report)?;
        eprintln!("bench: wrote {}", path.display());
    }
    Ok(())
}

/// Runs `plan` into a scratch directory (removed after, whatever happens) and reads what
/// `read` wants of it: the manifest and the directory.
fn in_scratch<R>(
    plan: &Plan,
    backend: &mut dyn crate::sweep::Backend,
    tag: &str,
    read: impl FnOnce(crate::results::manifest::Manifest, &std::path::Path) -> Result<R>,
) -> Result<R> {
    let scratch =
        std::env::temp_dir().join(format!("rotorsweep-bench-{}-{tag}", std::process::id()));
    crate::io::create_output_dir(&scratch)?;
    let result = run_sweep(plan, backend, &scratch, false).and_then(|m| read(m, &scratch));
    let _ = std::fs::remove_dir_all(&scratch);
    result
}

/// What one run of `--settle-compare` gave.
struct SettleRun {
    integrate_s: f64,
    inst_steps: f64,
    /// instances.csv's classes, in grid order.
    classes: Vec<String>,
    /// With starts: each parameter point's attractor classes (sorted), by its axis values.
    points: std::collections::BTreeMap<Vec<String>, Vec<String>>,
}

fn settle_run(
    dir: &std::path::Path,
    manifest: &crate::results::manifest::Manifest,
) -> Result<SettleRun> {
    use crate::results::table::Table;
    let t = &manifest.timings;
    let limit = 1 << 34;
    let instances = Table::read(&dir.join("instances.csv"), limit)?;
    let class = instances.column("class")?;
    let mut points = std::collections::BTreeMap::new();
    let path = dir.join("attractors.csv");
    if path.exists() {
        let table = Table::read(&path, limit)?;
        let (at, class) = (table.column("attractor")?, table.column("class")?);
        for row in &table.rows {
            points
                .entry(row[..at].to_vec())
                .or_insert_with(Vec::new)
                .push(row[class].clone());
        }
        for classes in points.values_mut() {
            classes.sort();
        }
    }
    Ok(SettleRun {
        integrate_s: t.integrate_s,
        inst_steps: t.inst_steps_per_s * t.integrate_s,
        classes: instances.rows.iter().map(|r| r[class].clone()).collect(),
        points,
    })
}

/// `bench --map SPEC --settle-compare`: the spec with settling off, then on, on one backend.
fn settle_compare(
    plan: &Plan,
    backend: &mut dyn crate::sweep::Backend,
    spec: &std::path::Path,
) -> Result<serde_json::Value> {
    use crate::plan::SettleSpec;
    let mut run = |settle: SettleSpec, tag: &str| {
        in_scratch(&plan.with_settle(settle), backend, tag, |m, dir| {
            settle_run(dir, &m)
        })
    };
    let off = run(SettleSpec::Off, "off")?;
    let auto = run(SettleSpec::Auto, "auto")?;
    let same = off
        .classes
        .iter()
        .zip(&auto.classes)
        .filter(|(a, b)| a == b)
        .count();
    let points_same = off
        .points
        .iter()
        .filter(|(k, v)| auto.points.get(*k) == Some(v))
        .count();
    let n = off.classes.len().max(1);
    println!(
        "settle {}: off {:.2} s, {:.3e} instance-steps; auto {:.2} s, {:.3e} instance-steps; time auto/off {:.3}, steps auto/off {:.3}; classes the same {same} of {n} ({:.1} %){}",
        spec.display(),
        off.integrate_s,
        off.inst_steps,
        auto.integrate_s,
        auto.inst_steps,
        auto.integrate_s / off.integrate_s.max(1e-9),
        auto.inst_steps / off.inst_steps.max(1.0),
        100.0 * same as f64 / n as f64,
        if off.points.is_empty() {
            String::new()
        } else {
            format!(
                "; points with the same attractor classes {points_same} of {}",
                off.points.len()
            )
        }
    );
    Ok(serde_json::json!({
        "spec": spec.display().to_string(),
        "off": {"integrate_s": off.integrate_s, "inst_steps": off.inst_steps},
        "auto": {"integrate_s": auto.integrate_s, "inst_steps": auto.inst_steps},
        "classes_same": same,
        "instances": n,
        "points_same": points_same,
        "points": off.points.len(),
    }))
}

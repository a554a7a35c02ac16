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
    /// With --map (a spec with [refine]): run it uniform (without [refine]) and refined one
    /// after the other on the same backend, and compare time, instance-steps, the share of
    /// instances computed and the classes of the filled grid (README, Refined maps).
    #[arg(long, requires = "map", conflicts_with = "settle_compare")]
    pub refine_compare: bool,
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
    // The map, read and checked before anything runs: what cannot be compared is refused
    // now, not after the throughput measurements and both runs.
    let map_plan = args.map.as_deref().map(Plan::from_file).transpose()?;
    if let (Some(plan), Some(spec)) = (&map_plan, &args.map) {
        let compare = if args.settle_compare {
            Some("--settle-compare")
        } else if args.refine_compare {
            Some("--refine-compare")
        } else {
            None
        };
        if let Some(flag) = compare.filter(|_| plan.integration.ramp_bins > 0) {
            bail!(
                "{flag}: {} is a ramp sweep, whose instances have no class to compare (and never settle); give a constant-speed spec",
                spec.display()
            );
        }
        if args.refine_compare && plan.refine.is_none() {
            bail!("--refine-compare: {} has no [refine]", spec.display());
        }
    }
    let mut measurements: Vec<Measurement> = Vec::new();
    let mut notes: Vec<String> = Vec::new();
    let mut map = serde_json::Value::Null;
    for (k, &precision) in precisions.iter().enumerate() {
        let mut opened = match open(&args.device.options(precision)) {
            Ok(o) => o,
            Err(e) if precision == Precision::F64 && format!("{e:#}").contains("SHADER_F64") => {
                notes.push(format!("f64 not measured: {e:#}"));
                crate::say!("bench: f64 skipped ({e:#})");
                continue;
            }
            Err(e) => return Err(e),
        };
        crate::say!("bench: {}", opened.note);
        for &count in &counts {
            let m = measure(opened.backend.as_mut(), count, integ)?;
            crate::show!(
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
        if let (Some(spec), Some(plan), 0, true) = (&args.map, &map_plan, k, args.settle_compare) {
            use crate::plan::SettleSpec;
            let runs = [
                ("off", plan.with_settle(SettleSpec::Off)),
                ("auto", plan.with_settle(SettleSpec::Auto)),
            ];
            map = two_ways(opened.backend.as_mut(), spec, "settle", runs)?;
        } else if let (Some(spec), Some(plan), 0, true) =
            (&args.map, &map_plan, k, args.refine_compare)
        {
            let runs = [
                ("uniform", plan.without_refine()),
                ("refined", plan.clone()),
            ];
            map = two_ways(opened.backend.as_mut(), spec, "refine", runs)?;
        } else if let (Some(spec), Some(plan), 0) = (&args.map, &map_plan, k) {
            let manifest = in_scratch(plan, opened.backend.as_mut(), "map", |m, _| Ok(m))?;
            let t = &manifest.timings;
            crate::show!(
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
        crate::say!("bench: wrote {}", path.display());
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

/// What one run of `--settle-compare` or `--refine-compare` gave.
struct Run {
    integrate_s: f64,
    inst_steps: f64,
    /// instances.csv's classes, in grid order.
    classes: Vec<String>,
    /// With starts: each parameter point's attractor classes (sorted), by its axis values.
    points: std::collections::BTreeMap<Vec<String>, Vec<String>>,
    /// The rows computed (a refined map's filled ones not).
    computed: usize,
}

fn read_run(dir: &std::path::Path, manifest: &crate::results::manifest::Manifest) -> Result<Run> {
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
    let computed = match instances.column("refined") {
        Ok(c) => instances.rows.iter().filter(|r| r[c] == "computed").count(),
        Err(_) => instances.rows.len(),
    };
    Ok(Run {
        integrate_s: t.integrate_s,
        inst_steps: t.inst_steps_per_s * t.integrate_s,
        classes: instances.rows.iter().map(|r| r[class].clone()).collect(),
        points,
        computed,
    })
}

/// `bench --map SPEC --settle-compare` or `--refine-compare`: the spec two ways (`runs`, the
/// baseline first), one after the other on one backend; `what` names the comparison.
fn two_ways(
    backend: &mut dyn crate::sweep::Backend,
    spec: &std::path::Path,
    what: &str,
    runs: [(&str, Plan); 2],
) -> Result<serde_json::Value> {
    let [(a_name, a_plan), (b_name, b_plan)] = runs;
    let a = in_scratch(&a_plan, backend, a_name, |m, dir| read_run(dir, &m))?;
    let b = in_scratch(&b_plan, backend, b_name, |m, dir| read_run(dir, &m))?;
    let same = a
        .classes
        .iter()
        .zip(&b.classes)
        .filter(|(x, y)| x == y)
        .count();
    let points_same = a
        .points
        .iter()
        .filter(|(k, v)| b.points.get(*k) == Some(v))
        .count();
    let n = a.classes.len().max(1);
    crate::show!(
        "{what} {}: {a_name} {:.2} s, {:.3e} instance-steps; {b_name} {:.2} s, {:.3e} instance-steps; time {b_name}/{a_name} {:.3}, steps {b_name}/{a_name} {:.3}; classes the same {same} of {n} ({:.1} %){}{}",
        spec.display(),
        a.integrate_s,
        a.inst_steps,
        b.integrate_s,
        b.inst_steps,
        b.integrate_s / a.integrate_s.max(1e-9),
        b.inst_steps / a.inst_steps.max(1.0),
        100.0 * same as f64 / n as f64,
        if a.points.is_empty() {
            String::new()
        } else {
            format!(
                "; points with the same attractor classes {points_same} of {}",
                a.points.len()
            )
        },
        if a.computed.min(b.computed) < n {
            format!(
                "; computed: {a_name} {} and {b_name} {} of {n} instances",
                a.computed, b.computed
            )
        } else {
            String::new()
        }
    );
    Ok(serde_json::json!({
        "spec": spec.display().to_string(),
        a_name: {"integrate_s": a.integrate_s, "inst_steps": a.inst_steps, "computed": a.computed},
        b_name: {"integrate_s": b.integrate_s, "inst_steps": b.inst_steps, "computed": b.computed},
        "classes_same": same,
        "instances": n,
        "points_same": points_same,
        "points": a.points.len(),
    }))
}

//! `rotorsweep simulate --ramp-from … --ramp-to … --ramp-rate …`: one run-up or
//! coast-down (model.md §10), on the RKF45 f64 reference or the RK4 twin, order-tracked
//! with the sweep's own definitions (`analysis::runup`): runup.csv, series.csv (t, ω, disk
//! x, y) and summary.json.

use super::simulate::{MethodName, SimulateArgs, positive};
use crate::analysis::runup::{self, RUNUP_COLUMNS};
use crate::instance::InstanceSetup;
use crate::instance::twin::integrate_instance;
use crate::io::{
    create_output_dir, format_number, human_bytes, sig, write_atomic, write_json_atomic,
};
use crate::model::modal::rk4_step_limit;
use crate::model::phase::MAX_STEPS_PER_REV;
use crate::model::ramp::MAX_RAMP_STEPS;
use crate::model::static_equilibrium;
use crate::simulate::{default_steps_per_rev, sample_decimation};
use crate::spec::RampSpec;
use crate::spec::plan::MAX_STEPS_PER_INSTANCE;
use crate::vocab::Integration;
use crate::vocab::Precision;
use anyhow::{Context, Result, bail};
use std::f64::consts::TAU;

pub fn run(args: &SimulateArgs) -> Result<()> {
    let spec = RampSpec {
        from: args.ramp_from.context("--ramp-from")?,
        to: args
            .ramp_to
            .context("--ramp-to is required with --ramp-from")?,
        rate: args.ramp_rate,
        bin_width: args.bin_width,
    };
    let rate = positive(
        "--ramp-rate",
        args.ramp_rate.context("--ramp-rate is required")?,
    )?;
    let edges = spec.edges()?;
    let ramp = spec.ramp(rate)?;
    let p = args.model.build(args.kt, args.kr)?;
    let eq = static_equilibrium(&p)?;
    // Accuracy at the fastest speed (h ≤ 10 µs there), stability at the slowest.
    let fastest = ramp.from.max(ramp.to);
    let slowest = ramp.from.min(ramp.to).min(ramp.end_speed());
    let n = match args.steps_per_rev {
        Some(n) if !(1..=MAX_STEPS_PER_REV).contains(&n) => {
            bail!("--steps-per-rev {n}: must be between 1 and {MAX_STEPS_PER_REV}")
        }
        Some(n) => n,
        None => default_steps_per_rev(fastest),
    };
    if args.method == MethodName::Rk4 {
        let limit = rk4_step_limit(&p, &eq);
        let step = TAU / (slowest * n as f64);
        if step > limit.max_step {
            bail!(
                "--steps-per-rev {n}: at {} rad/s, the slowest speed of the ramp, the step {} µs is above the RK4 stability limit {} µs; use --steps-per-rev {} or more",
                sig(slowest, 5),
                sig(step * 1e6, 4),
                sig(limit.max_step * 1e6, 4),
                limit.min_steps_per_rev(slowest)
            );
        }
    }
    let revs = ramp.revolutions();
    if (revs + args.transient_revs as u64) * n as u64 > MAX_STEPS_PER_INSTANCE
        || revs * n as u64 > MAX_RAMP_STEPS
    {
        bail!(
            "--ramp-rate {rate}: the ramp takes {revs} revolutions, more than the {MAX_RAMP_STEPS} steps a ramp may take at {n} per revolution: ramp faster"
        );
    }
    if args.samples_per_rev < 4 {
        bail!(
            "--samples-per-rev {}: must be at least 4",
            args.samples_per_rev
        );
    }
    let per_rev = n / sample_decimation(n, args.samples_per_rev);
    let held = revs * per_rev as u64 * 2 * 8;
    let available = crate::io::available_memory().unwrap_or(8 << 30);
    if held > available / 2 {
        bail!(
            "--samples-per-rev {}: the ramp's {revs} revolutions hold about {} of series in memory, {} is available: lower --samples-per-rev",
            args.samples_per_rev,
            human_bytes(held),
            human_bytes(available)
        );
    }
    crate::io::check_output_path(&args.out)?;
    let integ = Integration {
        steps_per_rev: n,
        transient_revs: args.transient_revs,
        sampled_revs: revs as u32,
        series_per_rev: per_rev,
        lyapunov: false,
        states: false,
        ramp_bins: edges.len() as u32 - 1,
        casing: false,
    };
    let setup = InstanceSetup::new(&p, &eq, ramp.from, n).with_ramp(ramp, p.mrp * p.e, &edges);
    let start = std::time::Instant::now();
    let (result, method) = match args.method {
        MethodName::Rkf45 => (
            crate::instance::reference::reference_instance(&setup, &p, &integ, args.rtol),
            format!("rkf45 (rtol {:e})", args.rtol),
        ),
        MethodName::Rk4 => (
            match args.precision {
                Precision::F64 => integrate_instance::<f64>(&setup, &integ, 0.0),
                Precision::F32 => integrate_instance::<f32>(&setup, &integ, 0.0),
            },
            format!("rk4 {:?}, {n} steps per revolution", args.precision),
        ),
    };
    let elapsed = start.elapsed().as_secs_f64();
    let starts = runup::bin_starts(&ramp, &edges);
    let bins = runup::bins(&ramp, &starts, &result.bins);
    let summary = runup::summary(&bins);
    create_output_dir(&args.out)?;
    let mut table = RUNUP_COLUMNS.join(",") + "\n";
    for b in &bins {
        table += &(b.csv_row(0) + "\n");
    }
    write_atomic(&args.out.join("runup.csv"), table.as_bytes())?;
    let mut series = String::from("t_s,speed_rad_s,x_um,y_um\n");
    for (j, s) in result.series.iter().enumerate() {
        let phi = TAU * (j + 1) as f64 / per_rev as f64;
        series += &format!(
            "{},{},{},{}\n",
            format_number(ramp.time_at(phi)),
            format_number(ramp.speed_at(phi)),
            format_number(s[0]),
            format_number(s[1])
        );
    }
    write_atomic(&args.out.join("series.csv"), series.as_bytes())?;
    let report = serde_json::json!({
        "program_version": env!("CARGO_PKG_VERSION"),
        "ramp": ramp,
        "method": method,
        "steps_per_rev": n,
        "transient_revs": args.transient_revs,
        "revolutions": revs,
        "bin_width_rad_s": (edges[1] - edges[0]).abs(),
        "status": result.status.name(),
        "peak_p2p_x_um": summary.peak_p2p_x,
        "peak_speed_rad_s": summary.peak_speed,
        "peak_amp_1x_um": summary.peak_amp_1x,
        "rub_onset_speed_rad_s": summary.rub_onset_speed,
        "rub_end_speed_rad_s": summary.rub_end_speed,
        "series_samples_per_rev": per_rev,
        "elapsed_s": elapsed,
        "preset": args.model.preset,
        "params": p,
    });
    write_json_atomic(&args.out.join("summary.json"), &report)?;
    let rub = if summary.rub_onset_speed.is_nan() {
        "no rub".to_string()
    } else {
        format!(
            "rubs from {} to {} rad/s",
            sig(summary.rub_onset_speed, 5),
            sig(summary.rub_end_speed, 5)
        )
    };
    println!(
        "{method}: ramp {} → {} rad/s at {rate} rad/s² ({revs} revolutions) in {elapsed:.2} s: status {}; 1X peak {} µm at {} rad/s; {rub}",
        ramp.from,
        ramp.to,
        result.status.name(),
        sig(summary.peak_amp_1x, 5),
        sig(summary.peak_speed, 5)
    );
    println!("wrote {}", args.out.display());
    Ok(())
}

//! `rotorsweep simulate --ramp-from … --ramp-to … --ramp-rate …`: one run-up or coast-down
//! (simulate::ramp), on the same flags as `simulate`.

use super::simulate::{MethodName, SimulateArgs, positive};
use crate::io::{create_output_dir, sig};
use crate::plan::RampSpec;
use crate::simulate::ramp::{RampConfig, RampMethod, run_ramp, write_ramp};
use anyhow::{Context, Result};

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
    let p = args.model.build(args.kt, args.kr)?;
    let config = RampConfig {
        spec,
        rate,
        transient_revs: args.transient_revs,
        steps_per_rev: args.steps_per_rev,
        samples_per_rev: args.samples_per_rev,
        method: match args.method {
            MethodName::Rkf45 => RampMethod::Rkf45 { rtol: args.rtol },
            MethodName::Rk4 => RampMethod::Rk4 {
                precision: args.precision,
            },
        },
    };
    let prepared = config.prepare(&p)?;
    crate::io::check_output_path(&args.out)?;
    let run = run_ramp(&p, prepared);
    create_output_dir(&args.out)?;
    write_ramp(&run, &p, &args.model.preset, &args.out)?;
    let (ramp, summary) = (&run.prepared.ramp, &run.summary);
    let rub = if summary.rub_onset_speed.is_nan() {
        "no rub".to_string()
    } else {
        format!(
            "rubs from {} to {} rad/s",
            sig(summary.rub_onset_speed, 5),
            sig(summary.rub_end_speed, 5)
        )
    };
    crate::show!(
        "{}: ramp {} → {} rad/s at {rate} rad/s² ({} revolutions) in {:.2} s: status {}; 1X peak {} µm at {} rad/s; {rub}",
        run.method,
        ramp.from,
        ramp.to,
        ramp.revolutions(),
        run.elapsed_s,
        run.result.status.name(),
        sig(summary.peak_amp_1x, 5),
        sig(summary.peak_speed, 5)
    );
    crate::show!("wrote {}", args.out.display());
    Ok(())
}

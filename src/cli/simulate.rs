//! `rotorsweep simulate`: one run, its series, spectrum, Poincaré points and summary.

use super::model_args::ModelArgs;
use super::precision_parser;
use crate::integrate::rkf45::{Rkf45Options, SolveStatus};
use crate::io::{check_output_path, create_output_dir};
use crate::simulate::check::check_footprint;
use crate::simulate::{Method, RunConfig, default_steps_per_rev, simulate, write_outputs};
use crate::vocab::Precision;
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use std::f64::consts::TAU;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodName {
    /// Adaptive Runge–Kutta–Fehlberg 4(5), f64 (the reference).
    Rkf45,
    /// Fixed-step RK4 with integer phases (the CPU twin of the GPU kernel).
    Rk4,
}

#[derive(Args, Debug)]
#[command(group = clap::ArgGroup::new("rotor_speed").required(true).args(["speed", "rpm", "ramp_from"]))]
pub struct SimulateArgs {
    /// Rotor speed ω [rad/s].
    #[arg(long, value_name = "RAD_S")]
    pub speed: Option<f64>,
    /// Rotor speed [rev/min].
    #[arg(long, value_name = "RPM")]
    pub rpm: Option<f64>,
    /// Support stiffness kt [N/m] (all four ktRH … ktLV).
    #[arg(long, value_name = "N_M")]
    pub kt: Option<f64>,
    /// Rub stiffness kr [N/m] (0: no rub).
    #[arg(long, value_name = "N_M")]
    pub kr: Option<f64>,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Integrator.
    #[arg(long, value_enum, default_value = "rkf45")]
    pub method: MethodName,
    /// RK4 steps per revolution [default: max(256, ceil(2π/(ω·10 µs)))].
    #[arg(long, value_name = "N")]
    pub steps_per_rev: Option<u32>,
    /// RK4 precision.
    #[arg(long, default_value = "f64", value_parser = precision_parser())]
    pub precision: Precision,
    /// RKF45 relative tolerance.
    #[arg(long, default_value_t = 1e-9, value_name = "R")]
    pub rtol: f64,
    /// RKF45 absolute tolerance, in µm (positions) and µm/rad (rates).
    #[arg(long, default_value_t = 1e-9, value_name = "A")]
    pub atol: f64,
    /// Simulated time [s], starting from the static equilibrium (constant speed).
    #[arg(long, value_name = "S", required_unless_present = "ramp_from")]
    pub t_end: Option<f64>,
    /// A speed ramp instead of one speed: ω at its start [rad/s] (after a settling of
    /// --transient-revs revolutions there). Writes runup.csv, series.csv, summary.json.
    #[arg(long, value_name = "RAD_S", requires_all = ["ramp_to", "ramp_rate"], conflicts_with_all = ["speed", "rpm", "t_end", "steady_from"])]
    pub ramp_from: Option<f64>,
    /// ω at the ramp's end [rad/s] (below --ramp-from: a coast-down).
    #[arg(long, value_name = "RAD_S", requires = "ramp_from")]
    pub ramp_to: Option<f64>,
    /// |dω/dt| of the ramp [rad/s²].
    #[arg(long, value_name = "RAD_S2", requires = "ramp_from")]
    pub ramp_rate: Option<f64>,
    /// Width of the ramp's order-tracking speed bins [rad/s] [default: 1/100 of the span].
    #[arg(long, value_name = "RAD_S", requires = "ramp_from")]
    pub bin_width: Option<f64>,
    /// Revolutions at the ramp's start speed before it starts.
    #[arg(long, default_value_t = 50, value_name = "N", requires = "ramp_from")]
    pub transient_revs: u32,
    /// Start of the steady window the summary analyses [s] [default: t_end / 4].
    #[arg(long, value_name = "S")]
    pub steady_from: Option<f64>,
    /// Output samples per revolution (RK4: rounded so that it divides the steps).
    #[arg(long, default_value_t = 128, value_name = "N")]
    pub samples_per_rev: u32,
    /// Output directory (created): series.csv, spectrum.csv, poincare.csv, summary.json.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

pub(super) fn positive(name: &str, x: f64) -> Result<f64> {
    if !x.is_finite() || x <= 0.0 {
        bail!("{name} = {x}: must be a finite number > 0");
    }
    Ok(x)
}

pub fn run(args: SimulateArgs) -> Result<()> {
    let speed = match (args.speed, args.rpm) {
        (Some(s), _) => positive("--speed", s)?,
        (None, Some(rpm)) => positive("--rpm", rpm)? * TAU / 60.0,
        (None, None) => bail!("give --speed, --rpm or --ramp-from"),
    };
    let p = args.model.build(args.kt, args.kr)?;
    let t_end = positive(
        "--t-end",
        args.t_end.context("--t-end is required at one speed")?,
    )?;
    let steady_from = args.steady_from.unwrap_or(0.25 * t_end);
    let method = match args.method {
        MethodName::Rkf45 => Method::Rkf45(Rkf45Options {
            rtol: args.rtol,
            atol: args.atol,
            ..Rkf45Options::default()
        }),
        MethodName::Rk4 => Method::Rk4 {
            steps_per_rev: args
                .steps_per_rev
                .unwrap_or_else(|| default_steps_per_rev(speed)),
            precision: args.precision,
        },
    };
    let config = RunConfig {
        speed,
        t_end,
        steady_from,
        method,
        samples_per_rev: args.samples_per_rev,
    };
    config.check(&p, args.steps_per_rev.is_some())?;
    check_output_path(&args.out)?;
    check_footprint(&config, &args.out)?;
    let start = std::time::Instant::now();
    let run = simulate(&p, &config)?;
    let elapsed = start.elapsed().as_secs_f64();
    create_output_dir(&args.out)?;
    let summary = write_outputs(&run, &p, &args.model.preset, elapsed, &args.out)?;
    crate::show!(
        "{} at {speed:.3} rad/s ({:.1} rpm), {t_end} s in {elapsed:.2} s: status {:?}",
        match config.method {
            Method::Rkf45(_) => "rkf45",
            Method::Rk4 { .. } => "rk4",
        },
        speed * 60.0 / TAU,
        run.status
    );
    crate::show!(
        "steady window from {steady_from} s: p2p x {:.4} µm, y {:.4} µm; rub contact {:.1} %, max rub force {:.3} N",
        summary.p2p_x_um,
        summary.p2p_y_um,
        100.0 * summary.rub_contact_fraction,
        summary.max_rub_force_n
    );
    for (axis, peaks) in [("x", &summary.peaks_x), ("y", &summary.peaks_y)] {
        let lines: Vec<String> = peaks
            .iter()
            .take(5)
            .map(|pk| {
                format!(
                    "{:.2} Hz ({:.3}X) {:.3} µm",
                    pk.freq_hz, pk.order, pk.amp_um
                )
            })
            .collect();
        crate::show!("  strongest {axis} lines: {}", lines.join(", "));
    }
    crate::show!("wrote {}", args.out.display());
    if run.status != SolveStatus::Ok {
        crate::say!(
            "warning: the run stopped early (status {:?}); the files hold what was computed",
            run.status
        );
    }
    Ok(())
}

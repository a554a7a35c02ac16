//! `rotorsweep plot`: figures from a results (or simulate) directory, without recomputing.

use crate::plots::{Kind, fitting_kinds, plot_results_as, plot_simulation};
use crate::results::Results;
use anyhow::{Result, bail};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// A results directory of `rotorsweep sweep` (or the output of `rotorsweep simulate`).
    pub dir: PathBuf,
    /// Figure kind (default: every kind that fits the sweep's axes and outputs).
    #[arg(long, value_enum)]
    pub kind: Option<Kind>,
    /// The instance of `--kind instance` (grid index, default 0); of `runup` and `orbit`,
    /// the one instance to draw (default: the first of each ramp rate).
    #[arg(long, value_name = "I")]
    pub instance: Option<usize>,
    /// Speeds of `--kind orbit` [rad/s], comma-separated (default: five over the ramp or
    /// the speed axis; a constant-speed sweep takes the nearest on its speed axis).
    #[arg(long, value_name = "W,...", value_delimiter = ',')]
    pub speeds: Vec<f64>,
    /// Draw the cascade and the run-up waterfall as full spectra of the orbit x + i·y:
    /// forward whirl at positive orders, backward at negative (rub diagnosis).
    #[arg(long)]
    pub full: bool,
}

pub fn run(args: PlotArgs) -> Result<()> {
    if args.dir.join("summary.json").is_file() && !args.dir.join("manifest.json").exists() {
        // One run: instance and orbit at one speed, bode and polar for a ramp.
        let ramp = args.dir.join("runup.csv").is_file();
        let fitting = if ramp {
            vec![Kind::Bode, Kind::Polar]
        } else {
            vec![Kind::Instance, Kind::Orbit, Kind::Fullspectrum]
        };
        if let Some(k) = args.kind.filter(|k| !fitting.contains(k)) {
            let mut names: Vec<String> = fitting
                .iter()
                .map(|k| format!("--kind {}", format!("{k:?}").to_lowercase()))
                .collect();
            let last = names.pop().unwrap_or_default();
            bail!(
                "--kind {}: {} holds one {}: only {} apply",
                format!("{k:?}").to_lowercase(),
                args.dir.display(),
                if ramp { "ramp" } else { "run at one speed" },
                if names.is_empty() {
                    last
                } else {
                    format!("{} and {last}", names.join(", "))
                }
            );
        }
        // One run: no instance to choose, and its orbit is at its one speed (a ramp's
        // figures are bode and polar).
        if let Some(i) = args.instance {
            bail!(
                "--instance {i}: {} holds one run; --instance chooses among a sweep's instances",
                args.dir.display()
            );
        }
        if let Some(w) = args.speeds.first() {
            bail!(
                "--speeds {w}: {} holds one {}; --speeds chooses the orbits of a sweep or a ramp sweep",
                args.dir.display(),
                if ramp {
                    "ramp"
                } else {
                    "run at one speed (its orbit is drawn there)"
                }
            );
        }
        let kinds = args.kind.map_or(fitting, |k| vec![k]);
        for f in plot_simulation(&args.dir, &kinds)? {
            crate::show!("wrote {}", f.display());
        }
        return Ok(());
    }
    if let Some(unfinished) = crate::runner::state::unfinished(&args.dir) {
        return Err(unfinished);
    }
    let results = Results::open(&args.dir)?;
    let kinds = match args.kind {
        Some(k) => vec![k],
        None => fitting_kinds(&results),
    };
    if kinds.is_empty() {
        bail!(
            "no figure fits this sweep (one speed, one value per axis, no series): store the series ([outputs] series = true) for its instance view and orbits"
        );
    }
    if args.full
        && !kinds
            .iter()
            .any(|k| matches!(k, Kind::Cascade | Kind::Runup))
    {
        bail!(
            "--full: draws the cascade or the run-up waterfall in full-spectrum form; this sweep draws neither (--kind cascade or --kind runup, with the series)"
        );
    }
    for f in plot_results_as(&results, &kinds, args.instance, &args.speeds, args.full)? {
        crate::show!("wrote {}", f.display());
    }
    Ok(())
}

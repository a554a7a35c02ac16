//! `rotorsweep plot`: figures from a results (or simulate) directory, without recomputing.

use crate::plots::{Kind, fitting_kinds, plot_results, plot_simulation};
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
    /// The instance of `--kind instance` (grid index, default 0).
    #[arg(long, value_name = "I")]
    pub instance: Option<usize>,
}

pub fn run(args: PlotArgs) -> Result<()> {
    if args.dir.join("summary.json").is_file() && !args.dir.join("manifest.json").exists() {
        if matches!(args.kind, Some(k) if k != Kind::Instance) {
            bail!(
                "{} holds one run: only --kind instance applies",
                args.dir.display()
            );
        }
        for f in plot_simulation(&args.dir)? {
            println!("wrote {}", f.display());
        }
        return Ok(());
    }
    let results = Results::open(&args.dir)?;
    let kinds = match args.kind {
        Some(k) => vec![k],
        None => fitting_kinds(&results),
    };
    if kinds.is_empty() {
        bail!("no figure fits this sweep (one speed, one value per axis, no series)");
    }
    for f in plot_results(&results, &kinds, args.instance)? {
        println!("wrote {}", f.display());
    }
    Ok(())
}

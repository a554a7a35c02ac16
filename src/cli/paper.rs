//! `rotorsweep paper`: the paper's studies, figures and claims table.

use super::BackendArgs;
use crate::backends::open;
use crate::paper::{Verdict, figures, run as run_paper};
use anyhow::{Result, bail};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct PaperArgs {
    /// Output directory: one subdirectory per study, claims.md and claims.json. An earlier
    /// `paper` output there is replaced; any other non-empty directory is refused.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Coarser grids (well under a minute on a software adapter).
    #[arg(long)]
    pub quick: bool,
    #[command(flatten)]
    pub backend: BackendArgs,
}

pub fn run(args: PaperArgs) -> Result<()> {
    crate::io::check_output_path(&args.out)?;
    if args.out.is_dir() && std::fs::read_dir(&args.out)?.next().is_some() {
        if args.out.join("claims.json").is_file() {
            crate::say!(
                "replacing the earlier paper output in {}",
                args.out.display()
            );
            std::fs::remove_dir_all(&args.out)?;
        } else {
            bail!(
                "output directory {} is not empty and holds no earlier `paper` output: choose another --out",
                args.out.display()
            );
        }
    }
    let mut opened = open(&args.backend.options())?;
    crate::say!(
        "rotorsweep paper{}: {}",
        if args.quick { " --quick" } else { "" },
        opened.note
    );
    crate::io::create_output_dir(&args.out)?;
    let claims = run_paper(&args.out, args.quick, opened.backend.as_mut())?;
    let count = |v: Verdict| claims.iter().filter(|c| c.verdict == v).count();
    crate::show!(
        "{} claims: {} agree, {} partly, {} disagree; {} figure files; wrote {}",
        claims.len(),
        count(Verdict::Agrees),
        count(Verdict::Partly),
        count(Verdict::Disagrees),
        figures(&args.out).len(),
        args.out.join("claims.md").display()
    );
    Ok(())
}

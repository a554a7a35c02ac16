//! `rotorsweep sweep`: a spec over a grid, on the GPU or the CPU, into a results directory.

use super::BackendArgs;
use crate::backends::open;
use crate::plan::Plan;
use crate::results::manifest::StatusCounts;
use crate::runner::protocol::{self, SweepOutcome, SweepRequest};
use crate::runner::{Shard, array_list, inst_steps_per_s, merge, missing};
use anyhow::{Result, bail};
use clap::Args;
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// The sweep spec (TOML; see the README and examples/).
    pub spec: PathBuf,
    /// Output directory (created). A single run needs it empty (or --resume); the shards of
    /// one sweep share it.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Split the grid into N shards (strided: shard I owns g mod N = I); this process runs
    /// one of them and writes DIR/shard-I-of-N.bin. N is never inferred.
    #[arg(long, value_name = "N")]
    pub shards: Option<u64>,
    /// The shard to run; default SLURM_ARRAY_TASK_ID, then JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Continue an interrupted run from the batches it persisted.
    #[arg(long)]
    pub resume: bool,
    /// Recompute a shard that is already complete (or partly done).
    #[arg(long)]
    pub force: bool,
    /// At most this many instances per batch (default: what the backend's memory allows).
    #[arg(long, value_name = "N")]
    pub batch_size: Option<usize>,
    /// Store finished instances at least about every S seconds of work (default 30): a
    /// batch is sized to that much at the rate measured so far, whatever --batch-size.
    #[arg(long, value_name = "S")]
    pub checkpoint_secs: Option<f64>,
    #[command(flatten)]
    pub backend: BackendArgs,
}

/// The shard this process runs: `--shard I/N`, else I from the scheduler's environment with
/// N from `--shards`; without either, the whole grid.
fn shard_of(args: &SweepArgs) -> Result<Option<Shard>> {
    let parse = |what: &str, v: &str| -> Result<u64> {
        v.trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("{what} = {v:?}: expected a non-negative integer"))
    };
    let (index, count) = match (&args.shard, args.shards) {
        (None, None) => return Ok(None),
        (Some(text), shards) => {
            let Some((i, n)) = text.split_once('/') else {
                bail!("--shard {text:?}: expected I/N, e.g. --shard 3/16");
            };
            let (i, n) = (parse("--shard I", i)?, parse("--shard N", n)?);
            if let Some(s) = shards.filter(|&s| s != n) {
                bail!("--shard {text} and --shards {s} disagree on N");
            }
            (i, n)
        }
        (None, Some(n)) => {
            let i = match (
                std::env::var("SLURM_ARRAY_TASK_ID"),
                std::env::var("JOB_COMPLETION_INDEX"),
            ) {
                (Ok(v), _) => parse("SLURM_ARRAY_TASK_ID", &v)?,
                (_, Ok(v)) => parse("JOB_COMPLETION_INDEX", &v)?,
                _ => bail!(
                    "--shards {n}: which shard? give --shard I/{n}, or run as a Slurm array task (SLURM_ARRAY_TASK_ID) or a Kubernetes indexed job (JOB_COMPLETION_INDEX); for PBS, LSF or SGE pass --shard (their indices may be 1-based)"
                ),
            };
            (i, n)
        }
    };
    if count == 0 {
        bail!("--shards 0: need at least one shard");
    }
    if index >= count {
        bail!(
            "shard index {index} is not below the shard count {count} (indices run 0..{}; a 1-based array index?)",
            count - 1
        );
    }
    Ok(Some(Shard { index, count }))
}

/// A ramp fast enough that some of its speed bins own no revolution gets those bins as NaN
/// rows: said before it runs, with the bin width that would fill them.
fn warn_of_empty_bins(plan: &Plan) {
    let (Some(spec), Some(edges)) = (plan.spec.ramp.as_ref(), plan.ramp_edges.as_ref()) else {
        return;
    };
    for rate in plan.ramp_rates() {
        let ramp = crate::model::ramp::Ramp {
            from: spec.from,
            to: spec.to,
            rate,
        };
        let (empty, width) = crate::analysis::runup::empty_bins(&ramp, edges);
        if empty > 0 {
            crate::say!(
                "warning: at {rate} rad/s² {empty} of the {} speed bins own no revolution and stay empty (NaN) in runup.csv; ramp.bin_width ≥ {} rad/s gives every bin one",
                edges.len() - 1,
                crate::io::sig(width, 3)
            );
        }
    }
}

pub fn run(args: SweepArgs) -> Result<()> {
    let plan = Plan::from_file(&args.spec)?;
    let shard = shard_of(&args)?;
    warn_of_empty_bins(&plan);
    // Ctrl-C, SIGTERM (a Slurm time limit sends it before SIGKILL) and SIGHUP: what
    // finished is on disk batch by batch, each batch about CHECKPOINT_SECS of work (a kill
    // loses only the batch in flight); say what was kept and how to continue, and exit as
    // the shell's own SIGINT would (130).
    let out = args.out.display().to_string();
    let _ = ctrlc::set_handler(move || {
        let (kept, owned) = crate::runner::stop_keeping();
        crate::say!("\n{}", interrupted_note(kept, owned, &out));
        std::process::exit(130);
    });
    let request = SweepRequest {
        plan: &plan,
        dir: &args.out,
        shard,
        resume: args.resume,
        force: args.force,
        batch_size: args.batch_size,
        checkpoint_secs: args.checkpoint_secs,
        precision: args.backend.precision,
        progress: std::io::stderr().is_terminal(),
    };
    let outcome = protocol::sweep(&request, || {
        let options = args.backend.options();
        let opened = open(&options)?;
        crate::say!(
            "rotorsweep sweep: {} instances ({}), {} steps each{}; {}",
            plan.count,
            plan.axes
                .iter()
                .map(|a| format!("{} {}", a.name, a.values.len()))
                .collect::<Vec<_>>()
                .join(" × "),
            plan.integration.steps(),
            match shard {
                Some(s) => format!(
                    "; shard {}/{} ({} instances)",
                    s.index,
                    s.count,
                    s.len(plan.count)
                ),
                None => String::new(),
            },
            opened.note
        );
        Ok(opened.backend)
    })?;
    let this = shard.unwrap_or(Shard::SINGLE);
    let resumed_note = |resumed: u64, computed: u64| {
        if resumed > 0 {
            crate::say!(
                "resumed: {resumed} instances from the earlier run, {computed} computed now"
            );
        }
    };
    match outcome {
        SweepOutcome::AlreadyFinished => crate::say!(
            "{} already holds this sweep, finished: nothing to resume",
            args.out.display()
        ),
        SweepOutcome::ShardAlreadyComplete => crate::say!(
            "shard {}/{} is already complete in {} (skipped; --force recomputes it)",
            this.index,
            this.count,
            args.out.display()
        ),
        SweepOutcome::ShardDone {
            computed,
            steps,
            resumed,
            seconds,
        } => {
            resumed_note(resumed, computed);
            crate::say!(
                "shard {}/{} done in {seconds:.2} s ({:.3e} instance-steps/s); `rotorsweep missing {dir}` lists the shards still to run, `rotorsweep merge {dir}` joins them",
                this.index,
                this.count,
                inst_steps_per_s(steps, seconds),
                dir = args.out.display()
            );
        }
        SweepOutcome::Finished {
            manifest,
            computed,
            steps,
            resumed,
            seconds,
        } => {
            resumed_note(resumed, computed);
            if plan.spec.outputs.plots {
                draw_plots(&args.out);
            }
            let c = &manifest.status_counts;
            crate::say!(
                "done in {seconds:.2} s ({:.3e} instance-steps/s): {} ok, {} diverged, {} non-finite{}; wrote {}",
                inst_steps_per_s(steps, seconds),
                c.ok,
                c.diverged,
                c.nonfinite,
                settled_note(&plan.integration, c),
                args.out.display()
            );
        }
    }
    Ok(())
}

/// What an interrupted run says it kept: the instances stored in `out` of those it owns.
fn interrupted_note(kept: u64, owned: u64, out: &str) -> String {
    if kept == 0 {
        format!(
            "interrupted: no instance had finished yet (finished ones are stored about every {:.0} s of work), so {out} keeps only the run's description; rerun the same command with --resume to continue (from the start)",
            crate::runner::CHECKPOINT_SECS
        )
    } else {
        format!(
            "interrupted: {kept} of {owned} instances are kept in {out}; rerun the same command with --resume to continue from them"
        )
    }
}

/// How many instances settled early (`settle = "auto"`, docs/model.md §6.3), and without λ
/// why a torus never does: only an exactly periodic response can settle without the
/// contraction λ gives.
pub fn settled_note(integ: &crate::vocab::Integration, c: &StatusCounts) -> String {
    if !integ.settle || integ.ramp_bins > 0 {
        return String::new();
    }
    let total = c.ok + c.diverged + c.nonfinite;
    let why = if integ.lyapunov {
        ""
    } else {
        " (settling needs lyapunov = true for tori)"
    };
    format!(", {} of {total} settled early{why}", c.settled)
}

/// Draws the plots that fit; a failure here loses nothing computed.
pub fn draw_plots(dir: &std::path::Path) {
    let drawn = crate::results::Results::open(dir).and_then(|r| {
        let kinds = crate::plots::fitting_kinds(&r);
        crate::plots::plot_results(&r, &kinds, None, &[])
    });
    match drawn {
        Ok(files) => crate::say!(
            "plots: {} files in {}",
            files.len(),
            dir.join(crate::results::PLOTS).display()
        ),
        Err(e) => crate::say!(
            "warning: plots not drawn ({e:#}); the results are complete, try `rotorsweep plot`"
        ),
    }
}

#[derive(Args, Debug)]
pub struct MissingArgs {
    /// The directory of a sharded sweep.
    pub dir: PathBuf,
}

/// `rotorsweep missing DIR`: the absent shard indices as a comma list (nothing when complete).
pub fn missing_command(args: MissingArgs) -> Result<()> {
    let absent = missing(&args.dir)?;
    if !absent.is_empty() {
        crate::show!("{}", array_list(&absent));
    }
    Ok(())
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The directory of a sharded sweep whose shards are all complete.
    pub dir: PathBuf,
    /// Do not draw the plots after merging.
    #[arg(long)]
    pub no_plots: bool,
}

/// `rotorsweep merge DIR`: joins the shards into the files a single process writes.
pub fn merge_command(args: MergeArgs) -> Result<()> {
    let manifest = merge(&args.dir)?;
    let c = &manifest.status_counts;
    crate::say!(
        "merged {} instances: {} ok, {} diverged, {} non-finite; wrote {}",
        manifest.instance_count,
        c.ok,
        c.diverged,
        c.nonfinite,
        args.dir.display()
    );
    if manifest.spec.outputs.plots && !args.no_plots {
        draw_plots(&args.dir);
    }
    Ok(())
}

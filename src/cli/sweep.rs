//! `rotorsweep sweep`: a spec over a grid, on the GPU or the CPU, into a results directory.

use super::{backend_parser, precision_parser};
use crate::backends::{BackendChoice, BackendOptions, open};
use crate::io::human_bytes;
use crate::results::shard::sweep_hash;
use crate::runner::state::{Action, Request, decide, inspect};
use crate::runner::{
    DirGuard, RunOptions, Shard, ShardOutcome, array_list, finish_single_run, inst_steps_per_s,
    join_sharded_sweep, merge, missing, run_shard, start_sweep, tidy_single,
};
use crate::spec::Plan;
use crate::vocab::Precision;
use anyhow::{Context, Result, bail};
use clap::Args;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Backend flags shared by `sweep` and the benches.
#[derive(Args, Debug, Clone)]
pub struct BackendArgs {
    /// Where to integrate: a GPU adapter when there is one (auto), a GPU (gpu), or the CPU.
    #[arg(long, default_value = "auto", value_parser = backend_parser())]
    pub backend: BackendChoice,
    /// Floating-point precision of the integration.
    #[arg(long, default_value = "f32", value_parser = precision_parser())]
    pub precision: Precision,
    /// GPU adapter: an index from `rotorsweep info`, a PCI bus id, or part of its name.
    #[arg(long, value_name = "INDEX|NAME")]
    pub adapter: Option<String>,
    /// GPU API: vulkan, gl, metal, dx12 (comma list; default: all, or WGPU_BACKEND).
    #[arg(long, value_name = "API")]
    pub gpu_backend: Option<String>,
    /// CPU backend threads (default: SLURM_CPUS_PER_TASK, else every core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

impl BackendArgs {
    pub fn options(&self) -> BackendOptions {
        BackendOptions {
            choice: self.backend,
            precision: self.precision,
            adapter: self.adapter.clone(),
            gpu_backend: self.gpu_backend.clone(),
            threads: self.threads,
        }
    }
}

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

pub fn run(args: SweepArgs) -> Result<()> {
    let plan = Plan::from_file(&args.spec)?;
    let shard = shard_of(&args)?;
    if let Some(s) = shard
        && s.count > plan.count
    {
        bail!(
            "--shards {}: more shards than the {} instances of the grid (use at most {})",
            s.count,
            plan.count,
            plan.count
        );
    }
    if args.batch_size == Some(0) {
        bail!("--batch-size 0: at least one instance per batch");
    }
    if shard.is_some_and(|s| s.count > 1) && plan.continuation.is_some() {
        bail!(
            "--shards with [continuation]: a continuation runs in one process (each chain walks its axis in sequence); drop --shards"
        );
    }
    crate::io::check_output_path(&args.out)?;
    let this = shard.unwrap_or(Shard::SINGLE);
    let precision = args.backend.precision;
    let hash = sweep_hash(&plan.spec, precision);
    let request = Request {
        shard,
        resume: args.resume,
        force: args.force,
        hash: &hash,
    };
    // Every check before anything is created, opened or removed: the directory as it is…
    let action = decide(&args.out, &inspect(&args.out)?, &request)?;
    if matches!(action, Action::Start { .. } | Action::RunShard) {
        check_resources(&plan, &args.out, this, precision)?;
    }
    let mut opened = open(&args.backend.options())?;
    eprintln!(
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
    // …then under the directory's lock, judged again (another run may have come first).
    crate::io::create_output_dir(&args.out)?;
    let guard = match shard {
        None => DirGuard::exclusive(&args.out)?,
        Some(s) => DirGuard::shard(&args.out, s.index, s.count)?,
    };
    let action = decide(&args.out, &inspect(&args.out)?, &request)?;
    match &action {
        Action::Start { replaces } => {
            start_sweep(&guard, &args.out, &plan, 1, precision, replaces.clone())?;
        }
        Action::RunShard => {
            join_sharded_sweep(&guard, &args.out, &plan, this.count, precision)?;
        }
        Action::Continue => {}
        Action::Complete => {
            tidy_single(&guard, &args.out)?;
            eprintln!(
                "{} already holds this sweep, finished: nothing to resume",
                args.out.display()
            );
            return Ok(());
        }
    }
    let outcome = run_shard(
        &guard,
        &plan,
        opened.backend.as_mut(),
        &args.out,
        this,
        RunOptions {
            // A fresh start has nothing to resume; a continued run resumes its batches.
            resume: args.resume || action == Action::Continue,
            force: args.force && action != Action::Continue,
            batch_size: args.batch_size,
            progress: std::io::stderr().is_terminal(),
        },
    )?;
    let (computed, seconds) = match outcome {
        ShardOutcome::AlreadyComplete if shard.is_some() => {
            eprintln!(
                "shard {}/{} is already complete in {} (skipped; --force recomputes it)",
                this.index,
                this.count,
                args.out.display()
            );
            return Ok(());
        }
        // A single run killed after its shard was assembled: commit it now.
        ShardOutcome::AlreadyComplete => (0, 0.0),
        ShardOutcome::Done {
            computed,
            resumed,
            seconds,
        } => {
            if resumed > 0 {
                eprintln!(
                    "resumed: {resumed} instances from the earlier run, {computed} computed now"
                );
            }
            (computed, seconds)
        }
    };
    let rate = inst_steps_per_s(&plan, computed, seconds);
    if shard.is_some() {
        eprintln!(
            "shard {}/{} done in {seconds:.2} s ({rate:.3e} instance-steps/s); `rotorsweep missing {dir}` lists the shards still to run, `rotorsweep merge {dir}` joins them",
            this.index,
            this.count,
            dir = args.out.display()
        );
        return Ok(());
    }
    let timing = (computed > 0).then_some((computed, seconds));
    let manifest = finish_single_run(&guard, &args.out, &plan, timing).with_context(|| {
        format!(
            "the results are computed and kept in {}: free what is wrong and rerun the same command with --resume to write them",
            args.out.display()
        )
    })?;
    drop(guard);
    if plan.spec.outputs.plots {
        draw_plots(&args.out);
    }
    let c = &manifest.status_counts;
    eprintln!(
        "done in {seconds:.2} s ({rate:.3e} instance-steps/s): {} ok, {} diverged, {} non-finite; wrote {}",
        c.ok,
        c.diverged,
        c.nonfinite,
        args.out.display()
    );
    Ok(())
}

/// Refuses a sweep whose files would not fit on the disk of `dir`, naming the estimate:
/// the persisted batches and the shard file (f64 records, held together while the shard
/// is assembled) and the final files.
fn check_resources(
    plan: &Plan,
    dir: &std::path::Path,
    shard: Shard,
    precision: Precision,
) -> Result<()> {
    let integ = &plan.integration;
    // One instance's results are held whole in memory (a batch, the merge).
    let one = crate::sweep::cpu::result_bytes(integ);
    let memory = crate::io::available_memory().unwrap_or(8 << 30);
    if one > memory / 4 {
        bail!(
            "one instance's results (sampled_revs = {}, series samples {}) take {} in memory, {} is available: sample fewer revolutions",
            integ.sampled_revs,
            integ.series_len(),
            human_bytes(one),
            human_bytes(memory)
        );
    }
    let record = crate::results::shard::RecordLayout::new(integ).bytes() as u64;
    let real = match precision {
        Precision::F32 => 4,
        Precision::F64 => 8,
    };
    let arrays = (4 * integ.sampled_revs as u64 + 2 * integ.series_len() as u64) * real;
    let row = 40 * (crate::results::writer::csv_header(plan).split(',').count() as u64);
    let mine = shard.len(plan.count);
    let need = 2 * mine * record
        + if shard.count == 1 {
            plan.count * (arrays + row)
        } else {
            0
        };
    let probe = std::iter::successors(Some(dir), |d| d.parent())
        .find(|d| d.exists())
        .unwrap_or(std::path::Path::new("."));
    if let Some(free) = crate::io::available_disk(probe)
        && need > free
    {
        bail!(
            "this sweep needs about {} of disk in {} ({} instances: {} of batch and shard files{}), {} is free: free space, shard the grid (--shards) or choose another --out",
            human_bytes(need),
            dir.display(),
            mine,
            human_bytes(2 * mine * record),
            if shard.count == 1 {
                format!(", {} of results", human_bytes(plan.count * (arrays + row)))
            } else {
                String::new()
            },
            human_bytes(free)
        );
    }
    Ok(())
}

/// Draws the plots that fit; a failure here loses nothing computed.
pub fn draw_plots(dir: &std::path::Path) {
    let drawn = crate::results::Results::open(dir).and_then(|r| {
        let kinds = crate::plots::fitting_kinds(&r);
        crate::plots::plot_results(&r, &kinds, None, &[])
    });
    match drawn {
        Ok(files) => eprintln!(
            "plots: {} files in {}",
            files.len(),
            dir.join("plots").display()
        ),
        Err(e) => eprintln!(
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
        println!("{}", array_list(&absent));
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
    eprintln!(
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

//! `rotorsweep sweep`: a spec over a grid, on the GPU or the CPU, into a results directory.

use crate::simulate::Precision;
use crate::sweep::open::{BackendChoice, BackendOptions, open};
use crate::sweep::run::run_sweep;
use crate::sweep::spec::Plan;
use anyhow::{Result, bail};
use clap::Args;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Backend flags shared by `sweep` and the benches.
#[derive(Args, Debug, Clone)]
pub struct BackendArgs {
    /// Where to integrate: a GPU adapter when there is one (auto), a GPU (gpu), or the CPU.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendChoice,
    /// Floating-point precision of the integration.
    #[arg(long, value_enum, default_value = "f32")]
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
    /// Output directory (created; must be empty).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub backend: BackendArgs,
}

pub fn run(args: SweepArgs) -> Result<()> {
    let plan = Plan::from_file(&args.spec)?;
    crate::io::check_output_path(&args.out)?;
    if args.out.is_dir() && std::fs::read_dir(&args.out)?.next().is_some() {
        bail!(
            "output directory {} is not empty (results of an earlier run?): choose another --out or remove it",
            args.out.display()
        );
    }
    let mut opened = open(&args.backend.options())?;
    eprintln!(
        "rotorsweep sweep: {} instances ({}), {} steps each; {}",
        plan.count,
        plan.axes
            .iter()
            .map(|a| format!("{} {}", a.name, a.values.len()))
            .collect::<Vec<_>>()
            .join(" × "),
        plan.integration.steps(),
        opened.note
    );
    crate::io::create_output_dir(&args.out)?;
    let manifest = run_sweep(
        &plan,
        opened.backend.as_mut(),
        &args.out,
        std::io::stderr().is_terminal(),
    )?;
    if plan.spec.outputs.plots {
        // Figures are a view of the results: a failure here loses nothing computed.
        let drawn = crate::results::Results::open(&args.out).and_then(|r| {
            let kinds = crate::plots::fitting_kinds(&r);
            crate::plots::plot_results(&r, &kinds, None)
        });
        match drawn {
            Ok(files) => eprintln!(
                "plots: {} files in {}",
                files.len(),
                args.out.join("plots").display()
            ),
            Err(e) => eprintln!(
                "warning: plots not drawn ({e:#}); the results are complete, try `rotorsweep plot`"
            ),
        }
    }
    let c = &manifest.status_counts;
    eprintln!(
        "done in {:.2} s ({:.3e} instance-steps/s): {} ok, {} diverged, {} non-finite; wrote {}",
        manifest.timings.total_s,
        manifest.timings.inst_steps_per_s,
        c.ok,
        c.diverged,
        c.nonfinite,
        args.out.display()
    );
    Ok(())
}

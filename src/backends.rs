//! Choosing and opening a backend (`--backend auto|gpu|cpu`): above both the sweep, which
//! defines the [`Backend`] seam, and the GPU module, which implements it.

use crate::gpu::context::{GpuContext, parse_backends};
use crate::gpu::kernel::GpuBackend;
use crate::sweep::Backend;
use crate::sweep::cpu::CpuBackend;
use crate::vocab::Precision;
use anyhow::{Context, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    /// A GPU adapter when there is one (real GPUs first), otherwise the CPU.
    Auto,
    /// A GPU adapter; an error when none is found.
    Gpu,
    /// The CPU twin of the kernel, on all cores.
    Cpu,
}

impl BackendChoice {
    pub const ALL: [BackendChoice; 3] =
        [BackendChoice::Auto, BackendChoice::Gpu, BackendChoice::Cpu];

    /// `auto`, `gpu` or `cpu`, as `--backend` spells it.
    pub fn name(self) -> &'static str {
        match self {
            BackendChoice::Auto => "auto",
            BackendChoice::Gpu => "gpu",
            BackendChoice::Cpu => "cpu",
        }
    }

    pub fn parse(name: &str) -> Option<BackendChoice> {
        BackendChoice::ALL.into_iter().find(|c| c.name() == name)
    }
}

#[derive(Clone, Debug)]
pub struct BackendOptions {
    pub choice: BackendChoice,
    pub precision: Precision,
    /// `--adapter INDEX|NAME|PCI_BUS_ID`.
    pub adapter: Option<String>,
    /// `--gpu-backend vulkan|gl|…`.
    pub gpu_backend: Option<String>,
    /// CPU worker threads: `--threads`, else `SLURM_CPUS_PER_TASK`, else every core.
    pub threads: Option<usize>,
    /// `--compaction on|off`: GPU dispatches skip finished instances (results unchanged).
    pub compaction: bool,
    /// `--device-carry on|off`: GPU continuations carry states on the device (results
    /// unchanged).
    pub device_carry: bool,
}

/// An opened backend.
pub struct Opened {
    pub backend: Box<dyn Backend>,
    /// What was chosen and why, for the user.
    pub note: String,
}

/// The CPU worker threads: `--threads`, else `SLURM_CPUS_PER_TASK`, else every core; more
/// than the machine runs at once is refused (a thread per core is what the work can use).
fn cpu_threads(explicit: Option<usize>) -> Result<Option<usize>> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (n, source) = match explicit {
        Some(n) => (Some(n), "--threads"),
        None => (
            std::env::var("SLURM_CPUS_PER_TASK")
                .ok()
                .and_then(|v| v.trim().parse().ok()),
            "SLURM_CPUS_PER_TASK",
        ),
    };
    match n {
        Some(0) => anyhow::bail!("{source} 0: at least one thread"),
        Some(n) if n > cores => anyhow::bail!(
            "{source} {n}: this machine runs {cores} threads at once; use at most {cores}"
        ),
        n => Ok(n),
    }
}

fn open_cpu(opts: &BackendOptions, why: &str) -> Result<Opened> {
    let backend = CpuBackend::new(opts.precision, cpu_threads(opts.threads)?)?;
    let threads = backend.info().threads.unwrap_or(1);
    Ok(Opened {
        backend: Box::new(backend),
        note: format!(
            "backend cpu ({threads} thread{}, {}){why}",
            if threads == 1 { "" } else { "s" },
            opts.precision.name()
        ),
    })
}

fn open_gpu(opts: &BackendOptions) -> Result<Opened> {
    let backends = parse_backends(opts.gpu_backend.as_deref())?;
    let ctx = GpuContext::open(backends, opts.adapter.as_deref(), opts.precision)?;
    let a = ctx.adapter.clone();
    let mut backend = GpuBackend::new(ctx, opts.precision)?;
    backend.set_compaction(opts.compaction);
    backend.set_device_carry(opts.device_carry);
    Ok(Opened {
        note: format!(
            "backend {} on adapter [{}] {:?} ({}, driver {} {}), {:?}",
            backend.name(),
            a.index,
            a.name,
            a.device_type,
            a.driver,
            a.driver_info,
            opts.precision
        ),
        backend: Box::new(backend),
    })
}

/// Opens the backend `opts` asks for (its settings checked first, whichever it opens).
pub fn open(opts: &BackendOptions) -> Result<Opened> {
    cpu_threads(opts.threads)?;
    match opts.choice {
        BackendChoice::Cpu => open_cpu(opts, ""),
        BackendChoice::Gpu => open_gpu(opts).context("--backend gpu"),
        BackendChoice::Auto => match open_gpu(opts) {
            Ok(opened) => Ok(opened),
            Err(e) if opts.adapter.is_some() || opts.gpu_backend.is_some() => {
                Err(e).context("--backend auto with an explicit adapter")
            }
            Err(e) => open_cpu(opts, &format!(" (no usable GPU adapter: {e:#})")),
        },
    }
}

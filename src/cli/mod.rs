//! The command line: flags → validated settings → one library call per command.

mod bench;
mod info;
mod modal;
mod model_args;
mod model_file;
mod paper;
mod params;
mod plot;
mod simulate;
mod simulate_ramp;
pub mod sweep;
mod verify;

use crate::backends::{BackendChoice, BackendOptions};
use crate::vocab::Precision;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};

/// `--precision f32|f64` (the shared vocabulary carries no command-line derives).
fn precision_parser() -> impl TypedValueParser<Value = Precision> {
    PossibleValuesParser::new(["f32", "f64"])
        .map(|s| Precision::parse(&s).expect("one of the listed values"))
}

/// `--backend auto|gpu|cpu`.
fn backend_parser() -> impl TypedValueParser<Value = BackendChoice> {
    PossibleValuesParser::new(BackendChoice::ALL.map(BackendChoice::name))
        .map(|s| BackendChoice::parse(&s).expect("one of the listed values"))
}

/// Which backend, adapter and CPU threads run the work (`sweep`, `paper`, `bench`).
#[derive(Args, Debug, Clone)]
pub struct DeviceArgs {
    /// Where to integrate: a GPU adapter when there is one (auto), a GPU (gpu), or the CPU.
    #[arg(long, default_value = "auto", value_parser = backend_parser())]
    pub backend: BackendChoice,
    /// GPU adapter: an index from `rotorsweep info`, a PCI bus id, or part of its name.
    #[arg(long, value_name = "INDEX|NAME")]
    pub adapter: Option<String>,
    /// GPU API: vulkan, gl, metal, dx12 (comma list; default: all, or WGPU_BACKEND).
    #[arg(long, value_name = "API")]
    pub gpu_backend: Option<String>,
    /// CPU backend threads (default: SLURM_CPUS_PER_TASK, else every core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// GPU: dispatch only the instances still running (on), or every instance of a batch
    /// to its end (off). Results are the same byte for byte either way.
    #[arg(long, value_name = "on|off", default_value = "on", value_parser = ["on", "off"])]
    pub compaction: String,
    /// GPU continuations: start each value from the previous one's end where it lies on the
    /// device (on), or from the host's carry of the ends read back (off). Results are the
    /// same byte for byte either way.
    #[arg(long, value_name = "on|off", default_value = "on", value_parser = ["on", "off"])]
    pub device_carry: String,
}

impl DeviceArgs {
    /// The backend options in `precision`.
    pub fn options(&self, precision: Precision) -> BackendOptions {
        BackendOptions {
            choice: self.backend,
            precision,
            adapter: self.adapter.clone(),
            gpu_backend: self.gpu_backend.clone(),
            threads: self.threads,
            compaction: self.compaction == "on",
            device_carry: self.device_carry == "on",
        }
    }
}

/// The device flags and one precision (`sweep`, `paper`).
#[derive(Args, Debug, Clone)]
pub struct BackendArgs {
    /// Floating-point precision of the integration.
    #[arg(long, default_value = "f32", value_parser = precision_parser())]
    pub precision: Precision,
    #[command(flatten)]
    pub device: DeviceArgs,
}

impl BackendArgs {
    pub fn options(&self) -> BackendOptions {
        self.device.options(self.precision)
    }
}

/// Sweeps of the nonlinear dynamics of an aeroengine rotor on ball bearings, flexible
/// supports and a moving stator, with imbalance and rotor-to-stator rub.
#[derive(Parser, Debug)]
#[command(name = "rotorsweep", version, about, long_about = None)]
#[command(subcommand_required = true, arg_required_else_help = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate one run at one speed and write its series and summary.
    #[command(allow_negative_numbers = true)]
    Simulate(simulate::SimulateArgs),
    /// Print the static equilibrium, the linearised modes and the RK4 step limit.
    #[command(allow_negative_numbers = true)]
    Modal(modal::ModalArgs),
    /// Print the full parameter set as TOML (what --params reads back).
    Params(params::ParamsArgs),
    /// Read and check a model file: its nodes, static equilibrium and linearised modes.
    Model(model_file::ModelFileArgs),
    /// Integrate every instance of a grid (speed × kt × kr × …) on a GPU or the CPU.
    Sweep(sweep::SweepArgs),
    /// List the GPU adapters and what --backend auto would choose.
    Info(info::InfoArgs),
    /// Re-run chosen instances of a finished sweep on the CPU reference and compare.
    Verify(verify::VerifyArgs),
    /// Draw figures from a results directory (PNG and SVG in DIR/plots/).
    Plot(plot::PlotArgs),
    /// Rerun the paper's studies (Figs. 3–7) and compare with its claims.
    Paper(paper::PaperArgs),
    /// Print the shards of a sharded sweep that are still missing (comma list).
    Missing(sweep::MissingArgs),
    /// Join the shards of a sharded sweep into instances.csv, the arrays and the manifest.
    Merge(sweep::MergeArgs),
    /// Measure instance-steps per second on a backend (and the time of a whole sweep).
    Bench(bench::BenchArgs),
    /// Write DIR/report.html: one self-contained page of a results or paper directory
    /// (provenance, summary tables, criticals and margins, figures inline).
    Report(ReportArgs),
}

/// `rotorsweep report DIR`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// A results directory of `rotorsweep sweep`, or a `rotorsweep paper` directory.
    pub dir: std::path::PathBuf,
    /// Write the page here instead of DIR/report.html (the figures are then drawn beside it
    /// and removed): a directory that cannot be written to can be reported.
    #[arg(long, value_name = "FILE")]
    pub out: Option<std::path::PathBuf>,
}

/// Parses the command line and runs the command.
pub fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        // A ramp (--ramp-from) is its own run: simulate_ramp, on the same flags.
        Command::Simulate(args) if args.ramp_from.is_some() => simulate_ramp::run(&args),
        Command::Simulate(args) => simulate::run(args),
        Command::Modal(args) => modal::run(args),
        Command::Params(args) => params::run(args),
        Command::Model(args) => model_file::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Info(args) => info::run(args),
        Command::Verify(args) => verify::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Paper(args) => paper::run(args),
        Command::Missing(args) => sweep::missing_command(args),
        Command::Merge(args) => sweep::merge_command(args),
        Command::Bench(args) => bench::run(args),
        Command::Report(args) => {
            if let Some(unfinished) = crate::runner::state::unfinished(&args.dir) {
                return Err(unfinished);
            }
            let path = crate::report::write_report(&args.dir, args.out.as_deref())?;
            crate::show!("wrote {}", path.display());
            Ok(())
        }
    }
}

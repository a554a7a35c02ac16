//! `rotorsweep verify`: re-runs chosen instances of a finished sweep on the CPU reference.

use crate::verify::report::{Selection, verify_directory};
use anyhow::{Context, Result, bail};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct VerifyArgs {
    /// A results directory written by `rotorsweep sweep`.
    pub dir: PathBuf,
    /// Instances to check: the grid corners, then seeded random ones.
    #[arg(long, default_value_t = 8, value_name = "K")]
    pub samples: usize,
    /// Seed of the random choice.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// Only instances of this class (e.g. `chaotic`, `P2`), up to --samples of them.
    #[arg(long, value_name = "CLASS")]
    pub class: Option<String>,
    /// Exactly these instances (grid indices, comma list), e.g. the members of two
    /// coexisting attractors.
    #[arg(long, value_name = "G,G,…", conflicts_with = "class")]
    pub instances: Option<String>,
}

pub fn run(args: VerifyArgs) -> Result<()> {
    if let Some(unfinished) = crate::runner::state::unfinished(&args.dir) {
        return Err(unfinished);
    }
    let selection = match &args.instances {
        Some(list) => Selection::Instances(
            list.split(',')
                .map(|v| {
                    v.trim()
                        .parse()
                        .with_context(|| format!("--instances {v:?}: not a grid index"))
                })
                .collect::<Result<Vec<u64>>>()?,
        ),
        None => Selection::Sample {
            samples: args.samples,
            seed: args.seed,
            class: args.class.clone(),
        },
    };
    let report = verify_directory(&args.dir, &selection, |problems, chosen, results| {
        for p in problems {
            crate::say!("verify: {p}");
        }
        let m = &results.manifest;
        crate::say!(
            "verify: {} of {} instances against RKF45 f64 (rtol 1e-10) and the RK4 f64 twin (sweep ran on {}, {:?})",
            chosen.len(),
            m.instance_count,
            m.backend.name,
            m.precision
        );
    })?;
    let checks = &report.checks;
    let names: Vec<&str> = checks
        .first()
        .map(|c| c.parameters.iter().map(|(n, _)| n.as_str()).collect())
        .unwrap_or_default();
    let named: String = names.iter().map(|n| format!(" {n:>10}")).collect();
    crate::show!(
        "{:>8} {:>10}{named} {:>14} {:>12} {:>12} {:>12} {:>8} {:>8}  verdict",
        "index",
        "speed",
        "regime",
        "p2p x sweep",
        "p2p x ref",
        "p2p x twin",
        "λ sweep",
        "λ twin"
    );
    for c in checks {
        let values: String = c
            .parameters
            .iter()
            .map(|(_, v)| format!(" {v:>10.3e}"))
            .collect();
        crate::show!(
            "{:>8} {:>10.1}{values} {:>14} {:>12.5} {:>12.5} {:>12.5} {:>8.3} {:>8.3}  {} ({})",
            c.index,
            c.speed_rad_s,
            c.regime.name(),
            c.p2p_x_stored,
            c.p2p_x_reference,
            c.p2p_x_twin,
            c.lambda_stored,
            c.lambda_twin,
            if c.agrees { "agrees" } else { "DISAGREES" },
            if c.agrees {
                format!("{} comparisons", c.comparisons.len())
            } else {
                c.reason.clone()
            }
        );
    }
    if !report.passed {
        let bad: Vec<String> = checks
            .iter()
            .filter(|c| !c.agrees)
            .map(|c| format!("instance {}: {}", c.index, c.reason))
            .collect();
        let files = if report.problems.is_empty() {
            String::new()
        } else {
            format!("{}; ", report.problems.join("; "))
        };
        bail!(
            "{files}{} of {} instances disagree with the CPU reference (see {}):\n  {}",
            bad.len(),
            checks.len(),
            report.file.display(),
            bad.join("\n  ")
        );
    }
    crate::show!(
        "all {} instances agree; wrote {}",
        checks.len(),
        report.file.display()
    );
    Ok(())
}

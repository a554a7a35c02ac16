//! `rotorsweep verify`: re-runs chosen instances of a finished sweep on the CPU reference.

use crate::io::write_json_atomic;
use crate::results::Results;
use crate::verify::{TOLERANCES, check_instance, choose_instances};
use anyhow::{Context, Result, bail};
use clap::Args;
use rayon::prelude::*;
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
    if args.samples == 0 {
        bail!("--samples 0: check at least one instance");
    }
    // Structural damage is refused; edits and checksum mismatches are reported with the
    // checks of the instances (and make verify fail).
    let (results, problems) = Results::load(&args.dir)?;
    for p in &problems {
        eprintln!("verify: {p}");
    }
    let m = &results.manifest;
    let pool: Option<Vec<u64>> = match &args.class {
        Some(class) => {
            let c = results.column("class")?;
            let pool: Vec<u64> = (0..results.instances.rows.len())
                .filter(|&k| results.instances.rows[k][c] == *class)
                .map(|k| k as u64)
                .collect();
            if pool.is_empty() {
                bail!(
                    "--class {class}: no instance of that class in {}",
                    args.dir.display()
                );
            }
            Some(pool)
        }
        None => None,
    };
    let chosen = match &args.instances {
        Some(list) => list
            .split(',')
            .map(|v| {
                let g: u64 = v
                    .trim()
                    .parse()
                    .with_context(|| format!("--instances {v:?}: not a grid index"))?;
                if g >= m.instance_count {
                    bail!(
                        "--instances {g}: the grid has {} instances (0..{})",
                        m.instance_count,
                        m.instance_count - 1
                    );
                }
                Ok(g)
            })
            .collect::<Result<Vec<u64>>>()?,
        None => choose_instances(
            &m.grid_shape,
            m.instance_count,
            args.samples,
            args.seed,
            pool.as_deref(),
        ),
    };
    eprintln!(
        "verify: {} of {} instances against RKF45 f64 (rtol 1e-10) and the RK4 f64 twin (sweep ran on {}, {:?})",
        chosen.len(),
        m.instance_count,
        m.backend.name,
        m.precision
    );
    let checks: Vec<_> = chosen
        .par_iter()
        .map(|&g| check_instance(&results, g))
        .collect::<Result<_>>()?;
    println!(
        "{:>8} {:>10} {:>10} {:>10} {:>14} {:>12} {:>12} {:>12} {:>8} {:>8}  verdict",
        "index",
        "speed",
        "kt",
        "kr",
        "regime",
        "p2p x sweep",
        "p2p x ref",
        "p2p x twin",
        "λ sweep",
        "λ twin"
    );
    for c in &checks {
        println!(
            "{:>8} {:>10.1} {:>10.3e} {:>10.3e} {:>14} {:>12.5} {:>12.5} {:>12.5} {:>8.3} {:>8.3}  {} ({})",
            c.index,
            c.speed_rad_s,
            c.kt,
            c.kr,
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
    let passed = checks.iter().all(|c| c.agrees) && problems.is_empty();
    let report = serde_json::json!({
        "program_version": env!("CARGO_PKG_VERSION"),
        "seed": args.seed,
        "samples": args.samples,
        "class": args.class,
        "tolerances": TOLERANCES,
        "passed": passed,
        "problems": problems,
        "checks": checks,
    });
    write_json_atomic(&args.dir.join("verify.json"), &report)?;
    if !passed {
        let bad: Vec<String> = checks
            .iter()
            .filter(|c| !c.agrees)
            .map(|c| format!("instance {}: {}", c.index, c.reason))
            .collect();
        let files = if problems.is_empty() {
            String::new()
        } else {
            format!("{}; ", problems.join("; "))
        };
        bail!(
            "{files}{} of {} instances disagree with the CPU reference (see {}):\n  {}",
            bad.len(),
            checks.len(),
            args.dir.join("verify.json").display(),
            bad.join("\n  ")
        );
    }
    println!(
        "all {} instances agree; wrote {}",
        checks.len(),
        args.dir.join("verify.json").display()
    );
    Ok(())
}

//! `rotorsweep model FILE`: reads and checks a model file (docs/model-file.md) and prints its
//! nodes, elements, static equilibrium, linearised modes and RK4 step limit.

use crate::rotor::guard::{step_limit, unbounded_bearings};
use crate::rotor::statics::{modes, state_matrix, statics};
use crate::rotor::{Rotor, file};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ModelFileArgs {
    /// The model file (TOML).
    pub file: PathBuf,
    /// Apply one of the file's presets first.
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// Set a parameter by its dotted name or an alias (repeatable): --set rub.kr=5e6.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Also print the fewest RK4 steps per revolution that are stable at this speed [rad/s].
    #[arg(long, value_name = "RAD_S")]
    pub speed: Option<f64>,
    /// Print JSON instead of the tables.
    #[arg(long)]
    pub json: bool,
}

/// The model of `args`: the file, its preset, the --set values, in that order.
pub fn build(args: &ModelFileArgs) -> anyhow::Result<Rotor> {
    let mut rotor = file::load(&args.file)?;
    if let Some(p) = &args.preset {
        rotor.apply_preset(p).map_err(anyhow::Error::msg)?;
    }
    for kv in &args.set {
        let Some((k, v)) = kv.split_once('=') else {
            anyhow::bail!("--set {kv:?}: KEY=VALUE");
        };
        let x: f64 = v
            .trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("--set {kv:?}: {v:?} is not a number"))?;
        rotor
            .set(k.trim(), x)
            .map_err(|e| anyhow::anyhow!("--set: {e}"))?;
    }
    Ok(rotor)
}

/// [m] → [µm], a rounding residue shown as 0 rather than −0.000.
fn um(m: f64) -> f64 {
    let x = m * 1e6;
    if x.abs() < 5e-4 { 0.0 } else { x }
}

pub fn run(args: ModelFileArgs) -> anyhow::Result<()> {
    let rotor = build(&args)?;
    let s = statics(&rotor).map_err(anyhow::Error::msg)?;
    let modes = modes(&state_matrix(&rotor, &s.rub_centres, 0.0, &s.q));
    let limit = step_limit(&rotor, &s).map_err(anyhow::Error::msg)?;
    if let Some(w) = args.speed
        && !(w.is_finite() && w > 0.0)
    {
        anyhow::bail!("--speed {w}: must be finite and > 0 [rad/s]");
    }
    let min_steps = args.speed.map(|w| limit.min_steps_per_rev(w));
    let unbounded: Vec<&str> = unbounded_bearings(&rotor, &s)
        .iter()
        .map(|e| e.name.as_str())
        .collect();
    for name in &unbounded {
        crate::say!(
            "warning: ball bearing \"{name}\" is unloaded at rest and has no `guard_deflection`: \
             the RK4 guard leaves out its Hertz stiffness 1.5·Cb·√δ, which a run that loads it \
             meets; state its largest deflection [m] to bound it"
        );
    }
    if args.json {
        let nodes: Vec<_> = rotor
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let c = rotor.coord(i);
                json!({"name": n.name, "mass_kg": n.mass, "x_um": um(s.q[c]), "y_um": um(s.q[c + 1])})
            })
            .collect();
        let report = json!({
            "program_version": env!("CARGO_PKG_VERSION"),
            "model": rotor.name,
            "preset": args.preset,
            "nodes": nodes,
            "rub_centres_um": s.rub_centres.iter().map(|c| [um(c[0]), um(c[1])]).collect::<Vec<_>>(),
            "modes": modes,
            "rk4": {
                "lambda_max_rad_s": limit.lambda_max,
                "max_step_s": limit.max_step,
                "speed_rad_s": args.speed,
                "min_steps_per_rev": min_steps,
                "unbounded_bearings": unbounded,
            },
        });
        crate::show!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    crate::show!(
        "model \"{}\": {} nodes ({} coordinates), {} elements, gravity {}",
        rotor.name,
        rotor.nodes.len(),
        rotor.n_coords(),
        rotor.elements.len(),
        if rotor.gravity { "on" } else { "off" }
    );
    crate::show!();
    crate::show!("  node                 mass [kg]   static x [µm]   static y [µm]");
    for (i, n) in rotor.nodes.iter().enumerate() {
        let c = rotor.coord(i);
        crate::show!(
            "  {:<20} {:>9.3} {:>15.3} {:>15.3}",
            n.name,
            n.mass,
            um(s.q[c]),
            um(s.q[c + 1])
        );
    }
    crate::show!();
    crate::show!("  #   ωn [rad/s]    f [Hz]       ζ");
    for (i, m) in modes.iter().enumerate() {
        crate::show!(
            "{:>3} {:>12.2} {:>9.2} {:>7.4}",
            i + 1,
            m.wn_rad_s,
            m.wn_rad_s / std::f64::consts::TAU,
            m.zeta
        );
    }
    crate::show!();
    crate::show!(
        "  RK4 guard (every element at its stated worst case): |λ|max {:.2} rad/s, \
         largest stable step {:.4e} s",
        limit.lambda_max,
        limit.max_step
    );
    if let (Some(w), Some(n)) = (args.speed, min_steps) {
        crate::show!("  at {w} rad/s: at least {n} steps a revolution");
    }
    Ok(())
}

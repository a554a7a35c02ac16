//! `rotorsweep modal`: static equilibrium, modes and the RK4 step limit.

use super::model_args::ModelArgs;
use crate::model::modal::{DISK_MODE_THRESHOLD, rk4_step_limit};
use crate::model::{Params, modal_analysis, static_equilibrium};
use clap::Args;
use serde_json::json;

#[derive(Args, Debug)]
pub struct ModalArgs {
    /// Support stiffness kt [N/m] (all four ktRH … ktLV).
    #[arg(long, value_name = "N_M")]
    pub kt: Option<f64>,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: ModalArgs) -> anyhow::Result<()> {
    let p: Params = args.model.build(args.kt, None)?;
    let eq = static_equilibrium(&p)?;
    let modal = modal_analysis(&p, &eq)?;
    let guard = rk4_step_limit(&p, &eq)?;
    let st = eq.summary();
    if args.json {
        let report = json!({
            "program_version": env!("CARGO_PKG_VERSION"),
            "preset": args.model.preset,
            "static_equilibrium": st,
            "modes": modal.modes,
            "disk_mode_threshold": DISK_MODE_THRESHOLD,
            "lambda_max_rad_s": modal.lambda_max,
            "rk4_max_step_s": modal.rk4_max_step,
            "rk4_guard": guard,
            "params": p,
        });
        crate::show!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    crate::show!(
        "kt = {:e} N/m, kf = {:e} N/m, preset {}, gravity {}",
        p.kt_rh,
        p.kf_rh,
        args.model.preset,
        if p.gravity { "on" } else { "off" }
    );
    crate::show!(
        "static equilibrium [µm]: disk y {:.3}, stator y {:.3}, disk − stator {:.3}, inner − outer race {:.3} (R) {:.3} (L), rub centre y {:.3}",
        st.disk_y_um,
        st.stator_y_um,
        st.disk_minus_stator_y_um,
        st.race_offset_right_y_um,
        st.race_offset_left_y_um,
        st.rub_centre_y_um
    );
    crate::show!();
    crate::show!("  #   ωn [rad/s]    f [Hz]      ζ   dir  disk share  dominant body");
    for (i, m) in modal.modes.iter().enumerate() {
        let marker = if m.disk_share >= DISK_MODE_THRESHOLD {
            "*"
        } else {
            " "
        };
        crate::show!(
            "{:>3}{marker} {:>11.1} {:>9.2} {:>7.3}   {:?}  {:>10.3}  {}",
            i + 1,
            m.omega_n,
            m.omega_n / std::f64::consts::TAU,
            m.zeta,
            m.direction,
            m.disk_share,
            m.dominant_body
        );
    }
    crate::show!("  (* disk share ≥ {DISK_MODE_THRESHOLD}: modes with disk participation)");
    crate::show!();
    crate::show!(
        "largest |λ| = {:.0} rad/s → RK4 stability step 2.83/|λ| = {:.1} µs",
        modal.lambda_max,
        modal.rk4_max_step * 1e6
    );
    if p.kr > 0.0 {
        crate::show!(
            "with the rub engaged (kr = {:e} N/m, the guard of sweeps and simulate): |λ| = {:.0} rad/s → {:.1} µs",
            p.kr,
            guard.lambda_max,
            guard.max_step * 1e6
        );
    }
    for speed in [300.0, 1000.0, 3000.0] {
        crate::show!(
            "  at {speed:>6.0} rad/s: at least {} steps per revolution",
            guard.min_steps_per_rev(speed)
        );
    }
    Ok(())
}

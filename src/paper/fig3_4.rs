//! Figs. 3/4: the 300 rpm response, with and without gravity (docs/model.md §6.1).

use super::claims::Claim;
use super::studies::{rkf45_label, simulate_into};
use super::{Density, FULL, verdicts};
use crate::analysis::classify::{self, Class};
use crate::analysis::lyapunov;
use crate::instance::InstanceSetup;
use crate::instance::twin::integrate_instance;
use crate::model::Params;
use crate::plots::{Kind, plot_simulation};
use crate::vocab::{Integration, Precision, Status};
use anyhow::Result;
use std::f64::consts::TAU;
use std::path::Path;

/// λ per revolution and the class of the 300 rpm response (docs/model.md §6.2): the RK4 f64
/// twin with its Benettin twin from static equilibrium, N chosen by the stability guard.
fn fig3_class(p: &Params, speed: f64, d: &Density) -> Result<(Class, f64, String)> {
    let eq = crate::model::static_equilibrium(p)?;
    let limit = crate::model::modal::rk4_step_limit(p, &eq)?;
    let n = limit.min_steps_per_rev(speed).max(256).next_power_of_two() as u32;
    let integration = Integration {
        steps_per_rev: n,
        transient_revs: 60,
        sampled_revs: d.sampled,
        series_per_rev: 0,
        lyapunov: true,
        states: false,
        ramp_bins: 0,
        casing: false,
        settle: false,
    };
    let setup = InstanceSetup::new(p, &eq, speed, n);
    let r = integrate_instance::<f64>(&setup, &integration, lyapunov::d0_um(Precision::F64));
    let lambda = r.lyapunov_per_rev();
    let (_, class) = classify::classify(
        r.status != Status::Ok,
        &classify::positions(&r.poincare),
        r.p2p().0,
        Some(lambda).filter(|l| l.is_finite()),
    );
    let label = format!(
        "RK4 f64, {n} steps/rev, 60 + {} revs, λ by Benettin",
        d.sampled
    );
    Ok((class, lambda, label))
}

/// Figs. 3/4: 300 rpm with and without gravity.
pub(super) fn figs_3_4(out: &Path, d: &Density, claims: &mut Vec<Claim>) -> Result<()> {
    let speed = 300.0 * TAU / 60.0;
    let p = Params::default();
    let t_end = 1.0 + 3.0 * d.simulate_s / FULL.simulate_s;
    let run = simulate_into(&p, speed, t_end, 1.0, &out.join("fig3_4_gravity"))?;
    let s = run.steady_summary();
    let dry = Params {
        gravity: false,
        ..p.clone()
    };
    let run0 = simulate_into(&dry, speed, t_end, 1.0, &out.join("fig3_4_no_gravity"))?;
    let s0 = run0.steady_summary();
    for dir in ["fig3_4_gravity", "fig3_4_no_gravity"] {
        plot_simulation(&out.join(dir), &[Kind::Instance])?;
    }
    let rkf45 = format!("{}, 300 rpm, {t_end:.1} s (steady from 1 s)", rkf45_label());
    let f_rot = speed / TAU;
    let vc = p.ball_pass_order() * f_rot;
    let bin = s.spectrum_resolution_hz;
    let top = &s.peaks_x[0];
    let near = |k: f64| move |pk: &crate::analysis::Peak| (pk.freq_hz - k * vc).abs() <= bin;
    let vc_rank = s.peaks_x.iter().position(near(1.0));
    claims.push(Claim {
        id: "fig3-vc".into(),
        figure: "Figs. 3/4".into(),
        paper: "At 300 rpm the disk response is dominated by the ball-passage (VC) frequency, BN = 3.08 times the rotation frequency.".into(),
        measured: format!(
            "strongest x line at {:.2} Hz = {:.3}X (VC = {:.2} Hz, bins {:.2} Hz), {:.3} µm; VC is line {} of the x spectrum; p2p x {:.3} µm, y {:.3} µm",
            top.freq_hz, top.order, vc, bin, top.amp_um,
            vc_rank.map_or("none".to_string(), |r| (r + 1).to_string()),
            s.p2p_x_um, s.p2p_y_um
        ),
        verdict: verdicts::vc_dominates(vc_rank),
        integration: rkf45.clone(),
        values: serde_json::json!({"strongest_hz": top.freq_hz, "vc_hz": vc, "vc_rank": vc_rank, "p2p_x_um": s.p2p_x_um, "p2p_y_um": s.p2p_y_um}),
    });
    let (two, three) = (
        s.peaks_x.iter().any(near(2.0)),
        s.peaks_x.iter().any(near(3.0)),
    );
    claims.push(Claim {
        id: "fig3-harmonics".into(),
        figure: "Figs. 3/4".into(),
        paper: "The spectra show the VC frequency and its multiple harmonics.".into(),
        measured: format!(
            "2·VC {}, 3·VC {} among the x lines; 1X at {:.3} µm",
            if two { "present" } else { "absent" },
            if three { "present" } else { "absent" },
            s.peaks_x
                .iter()
                .find(|pk| (pk.order - 1.0).abs() < 0.05)
                .map_or(0.0, |pk| pk.amp_um)
        ),
        verdict: verdicts::harmonics_present(two as usize + three as usize, 2),
        integration: rkf45.clone(),
        values: serde_json::json!({"peaks_x": s.peaks_x}),
    });
    let clusters = classify::cluster_count(&classify::positions(&run.poincare), s.p2p_x_um);
    let (class, lambda, twin) = fig3_class(&p, speed, d)?;
    claims.push(Claim {
        id: "fig3-periodic".into(),
        figure: "Figs. 3/4".into(),
        paper: "The motions in x and y are periodic.".into(),
        measured: format!(
            "λ = {lambda:+.3}/rev, class {}; the once-per-revolution points form {clusters} clusters at 1 % of p2p (BN is irrational: a regular ball-passage torus looks periodic but is quasi-periodic)",
            class.name()
        ),
        verdict: verdicts::periodic(class),
        integration: format!("{rkf45}; class: {twin}"),
        values: serde_json::json!({"poincare_clusters": clusters, "lambda_per_rev": lambda, "class": class.name()}),
    });
    let vc0 = s0
        .peaks_x
        .iter()
        .filter(|pk| (pk.order - p.ball_pass_order()).abs() < 0.05)
        .map(|pk| pk.amp_um)
        .fold(0.0, f64::max);
    claims.push(Claim {
        id: "fig3-gravity".into(),
        figure: "Figs. 3/4".into(),
        paper: "The VC vibration comes from the bearing stiffness varying as the loaded balls pass (the vertical radial load on the bearing is taken into account).".into(),
        measured: format!(
            "without gravity the bearings are unloaded: {:.3}X strongest, p2p x {:.2} µm, VC line {:.1e} µm against {:.3} µm with gravity",
            s0.peaks_x[0].order, s0.p2p_x_um, vc0, top.amp_um
        ),
        verdict: verdicts::vanishes_without_load(vc0, top.amp_um),
        integration: rkf45,
        values: serde_json::json!({"vc_amp_no_gravity_um": vc0, "vc_amp_gravity_um": top.amp_um}),
    });
    Ok(())
}

//! `rotorsweep paper`: the paper's studies rerun with the model's presets, their figures, and
//! a table of the paper's claims against what this model gives (`claims.md`, `claims.json`).

use crate::analysis::classify::{self, Class};
use crate::analysis::lyapunov;
use crate::analysis::spectrum::order_lines;
use crate::instance::InstanceSetup;
use crate::instance::twin::integrate_instance;
use crate::integrate::rkf45::Rkf45Options;
use crate::io::{write_atomic, write_json_atomic};
use crate::model::Params;
use crate::plots::{Kind, plot_results, plot_simulation};
use crate::results::Results;
use crate::runner::run_sweep;
use crate::simulate::{Method, Run, RunConfig, simulate};
use crate::spec::{Plan, SweepSpec};
use crate::sweep::Backend;
use crate::vocab::Precision;
use crate::vocab::{Integration, Status};
use anyhow::{Context, Result};
use serde::Serialize;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Agreement of a claim with the measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Agrees,
    Partly,
    Disagrees,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Partly => "partly",
            Verdict::Disagrees => "disagrees",
        }
    }
}

/// One claim of the paper and what rotorsweep measured.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    pub id: String,
    pub figure: String,
    /// What the paper says.
    pub paper: String,
    /// What rotorsweep measured, in words with numbers.
    pub measured: String,
    pub verdict: Verdict,
    /// How it was computed: the integrator and its steps (e.g. `RK4 f32, 864 steps/rev`).
    pub integration: String,
    /// The measured numbers.
    pub values: serde_json::Value,
}

/// Grid densities of a run (`--quick` is coarser).
struct Density {
    fig5_speeds: usize,
    fig6_speeds: usize,
    fig7_speeds: usize,
    transient: u32,
    sampled: u32,
    simulate_s: f64,
}

const QUICK: Density = Density {
    fig5_speeds: 48,
    fig6_speeds: 36,
    fig7_speeds: 17,
    transient: 80,
    sampled: 80,
    simulate_s: 0.6,
};
const FULL: Density = Density {
    fig5_speeds: 145,
    fig6_speeds: 113,
    fig7_speeds: 81,
    transient: 100,
    sampled: 150,
    simulate_s: 1.2,
};

/// The plan of `spec` with steps_per_rev raised, where the RK4 stability guard needs it, to
/// the smallest multiple of 32 that passes it (a multiple of the series decimation too).
pub fn stable_plan(mut spec: SweepSpec) -> Result<Plan> {
    let needed = Plan::reopen(spec.clone())?.min_stable_steps_per_rev()?;
    let n = &mut spec.integration.steps_per_rev;
    if needed > *n as u64 {
        let step = if spec.outputs.series {
            spec.outputs.series_samples_per_rev.max(32)
        } else {
            32
        } as u64;
        *n = u32::try_from(needed.div_ceil(step) * step).context("steps per revolution")?;
    }
    Plan::new(spec)
}

/// Runs a sweep given as TOML text into `dir` (planned to pass the stability guard) and
/// reads it back, with a label of the integration it used.
fn sweep(spec: &str, dir: &Path, backend: &mut dyn Backend) -> Result<(Results, String)> {
    let spec: SweepSpec = toml::from_str(spec).context("internal sweep spec")?;
    let plan = stable_plan(spec)?;
    crate::io::create_output_dir(dir)?;
    run_sweep(&plan, backend, dir, false)?;
    let label = format!(
        "RK4 {}, {} steps/rev, {} + {} revs",
        backend.info().precision.name(),
        plan.integration.steps_per_rev,
        plan.integration.transient_revs,
        plan.integration.sampled_revs
    );
    Ok((Results::open(dir)?, label))
}

/// The label of the RKF45 runs of `simulate_into`.
fn rkf45_label() -> String {
    let o = Rkf45Options::default();
    format!("RKF45 f64, rtol {:e}, atol {:e}", o.rtol, o.atol)
}

fn simulate_into(p: &Params, speed: f64, t_end: f64, steady: f64, dir: &Path) -> Result<Run> {
    let run = simulate(
        p,
        &RunConfig {
            speed,
            t_end,
            steady_from: steady,
            method: Method::Rkf45(Rkf45Options::default()),
            samples_per_rev: 128,
        },
    )?;
    crate::io::create_output_dir(dir)?;
    crate::simulate::write_outputs(&run, p, "paper", 0.0, dir)?;
    Ok(run)
}

/// Local maxima of a curve that stand out: at least 25 % of the largest value and 20 % above
/// the lower of the valleys on either side.
pub fn resonance_peaks(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let top = y
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let mut peaks = Vec::new();
    for i in 1..y.len().saturating_sub(1) {
        if !(y[i] > y[i - 1] && y[i] >= y[i + 1] && y[i] >= 0.25 * top) {
            continue;
        }
        let left = y[..i].iter().copied().fold(f64::INFINITY, f64::min);
        let right = y[i + 1..].iter().copied().fold(f64::INFINITY, f64::min);
        let valley = left.max(right);
        if y[i] >= 1.2 * valley {
            peaks.push((x[i], y[i]));
        }
    }
    peaks
}

fn col(r: &Results, name: &str) -> Result<Vec<f64>> {
    let c = r.column(name)?;
    Ok((0..r.instances.rows.len()).map(|k| r.value(k, c)).collect())
}

fn fmt_peaks(p: &[(f64, f64)]) -> String {
    if p.is_empty() {
        return "none".into();
    }
    p.iter()
        .map(|(s, a)| format!("{s:.0} rad/s ({a:.1} µm)"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// λ per revolution and the class of the 300 rpm response (model.md §6.2): the RK4 f64
/// twin with its Benettin twin from static equilibrium, N chosen by the stability guard.
fn fig3_class(p: &Params, speed: f64, d: &Density) -> Result<(Class, f64, String)> {
    let eq = crate::model::static_equilibrium(p)?;
    let limit = crate::model::modal::rk4_step_limit(p, &eq);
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
fn figs_3_4(out: &Path, d: &Density, claims: &mut Vec<Claim>) -> Result<()> {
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

/// Fig. 5: amplitude–speed curves for flexible and rigid supports, kf as printed and 7.5e8.
fn fig_5(
    out: &Path,
    d: &Density,
    backend: &mut dyn Backend,
    claims: &mut Vec<Claim>,
) -> Result<()> {
    let spec = format!(
        r#"
preset = "paper_printed"
[params]
kr = 0.0
[axes]
kf = [7.5e6, 7.5e8]
kt = [5e5, 2.5e6, 2.5e8, 2.5e9]
speed = {{ start = 100.0, stop = 3000.0, num = {} }}
[integration]
steps_per_rev = 512
transient_revs = {}
sampled_revs = {}
[outputs]
plots = false
"#,
        d.fig5_speeds,
        d.transient.min(80),
        (d.sampled / 2).max(30)
    );
    let (r, integration) = sweep(&spec, &out.join("fig5"), backend)?;
    plot_results(&r, &[Kind::Amplitude], None, &[])?;
    let p2p = col(&r, "p2p_x_um")?;
    let n = d.fig5_speeds;
    let speeds = &r.plan.axes[2].values;
    let curve = |kf: usize, kt: usize| -> Vec<f64> {
        let base = (kf * 4 + kt) * n;
        p2p[base..base + n].to_vec()
    };
    for (kf_i, label) in [
        (0usize, "kf 7.5e6 (as printed)"),
        (1, "kf 7.5e8 (paper_fig5)"),
    ] {
        let flexible: Vec<Vec<(f64, f64)>> = (0..2)
            .map(|k| resonance_peaks(speeds, &curve(kf_i, k)))
            .collect();
        let rigid: Vec<Vec<(f64, f64)>> = (2..4)
            .map(|k| resonance_peaks(speeds, &curve(kf_i, k)))
            .collect();
        let two = flexible.iter().filter(|p| p.len() >= 2).count();
        claims.push(Claim {
            id: format!("fig5-flexible-two-peaks-{kf_i}"),
            figure: "Fig. 5a/5b".into(),
            paper: "With the support softer than the shaft (kt = k/50, k/10) two resonance peaks appear: the rigid-body critical and the bending critical.".into(),
            measured: format!(
                "{label}: kt 5e5 peaks {}; kt 2.5e6 peaks {}",
                fmt_peaks(&flexible[0]),
                fmt_peaks(&flexible[1])
            ),
            verdict: verdicts::harmonics_present(two, flexible.len()),
            integration: integration.clone(),
            values: serde_json::json!({"kf": r.plan.axes[0].values[kf_i], "kt_5e5": flexible[0], "kt_2p5e6": flexible[1]}),
        });
        let cr2: Vec<f64> = flexible
            .iter()
            .filter_map(|p| p.last().map(|q| q.0))
            .collect();
        claims.push(Claim {
            id: format!("fig5-cr2-{kf_i}"),
            figure: "Fig. 5a/5b".into(),
            paper: "With flexible supports the bending critical (second critical) is ωcr2 ≈ 2500 rad/s.".into(),
            measured: format!("{label}: highest flexible-support peak at {}", cr2.iter().map(|w| format!("{w:.0}")).collect::<Vec<_>>().join(", ") + " rad/s"),
            verdict: verdicts::near(&cr2, 2500.0, 250.0, 400.0),
            integration: integration.clone(),
            values: serde_json::json!({"omega_cr2": cr2}),
        });
        let single = rigid.iter().all(|p| p.len() == 1);
        let cr1: Vec<f64> = rigid
            .iter()
            .filter_map(|p| p.iter().max_by(|a, b| a.1.total_cmp(&b.1)).map(|q| q.0))
            .collect();
        claims.push(Claim {
            id: format!("fig5-rigid-one-peak-{kf_i}"),
            figure: "Fig. 5c/5d".into(),
            paper: "With the support stiffer than the shaft only one resonance peak appears, the first bending critical ωcr1 ≈ 1000 rad/s.".into(),
            measured: format!(
                "{label}: kt 2.5e8 peaks {}; kt 2.5e9 peaks {}",
                fmt_peaks(&rigid[0]),
                fmt_peaks(&rigid[1])
            ),
            verdict: verdicts::single_peak_near(single, &cr1, 1000.0, 150.0),
            integration: integration.clone(),
            values: serde_json::json!({"kt_2p5e8": rigid[0], "kt_2p5e9": rigid[1]}),
        });
        let max_of = |k: usize| {
            curve(kf_i, k)
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max)
        };
        let (flex, stiff) = (max_of(0).max(max_of(1)), max_of(2).min(max_of(3)));
        claims.push(Claim {
            id: format!("fig5-lower-resonance-{kf_i}"),
            figure: "Fig. 5".into(),
            paper: "The resonance response with a flexible support is much lower than with a rigid one.".into(),
            measured: format!("{label}: largest p2p x {flex:.1} µm (flexible) against {stiff:.1} µm (rigid)"),
            verdict: verdicts::lower(flex, stiff, 0.8),
            integration: integration.clone(),
            values: serde_json::json!({"flexible_max_um": flex, "rigid_max_um": stiff}),
        });
    }
    Ok(())
}

/// The Table 2 conditions of Fig. 6 (kt, kr).
const TABLE_2: [(&str, f64, f64); 6] = [
    ("6a", 2.5e7, 0.0),
    ("6b", 2.5e7, 2.5e7),
    ("6c", 2.5e6, 2.5e7),
    ("6d", 2.5e8, 2.5e7),
    ("6e", 2.5e7, 1.25e8),
    ("6f", 2.5e7, 5e6),
];

/// The top speed of the paper's rotor tester, 7000 rpm (Fig. 10b: below its first critical).
const TESTER_TOP_SPEED: f64 = 7000.0 * TAU / 60.0;

/// Per condition: counts of instances with rub, chaos, strong multiples, strong fractionals.
#[derive(Clone, Debug, Default, Serialize)]
pub struct CascadeStats {
    pub figure: &'static str,
    pub kt: f64,
    pub kr: f64,
    pub instances: usize,
    pub rubbing: usize,
    pub chaotic: usize,
    pub multiples_below: usize,
    pub rubbing_below: usize,
    pub fractional_below: usize,
    pub fractional_above: usize,
    pub rubbing_above: usize,
    /// Speeds (rubbing or not) with 2X or 3X above 2 % of 1X, and with a fractional line
    /// above 5 % of 1X (the rub harmonics, whatever excites them).
    pub multiples_any: usize,
    pub fractional_any: usize,
    /// Below the tester's 7000 rpm: rubbing speeds, and those with 2X/3X or a fractional
    /// line (Fig. 10).
    pub rubbing_tester: usize,
    pub multiples_tester: usize,
    pub fractional_tester: usize,
    pub critical: f64,
}

fn fig_6(
    out: &Path,
    d: &Density,
    backend: &mut dyn Backend,
    claims: &mut Vec<Claim>,
) -> Result<()> {
    let mut stats = Vec::new();
    let mut integration = String::new();
    for (fig, kt, kr) in TABLE_2 {
        let spec = format!(
            r#"
preset = "paper_printed"
[params]
kt = {kt:e}
kr = {kr:e}
[axes]
speed = {{ start = 200.0, stop = 3000.0, num = {} }}
[integration]
steps_per_rev = 256
transient_revs = {}
sampled_revs = {}
[outputs]
series = true
series_samples_per_rev = 32
lyapunov = true
plots = false
"#,
            d.fig6_speeds, d.transient, d.sampled
        );
        let (r, label) = sweep(&spec, &out.join(format!("fig{fig}")), backend)?;
        integration = label;
        plot_results(
            &r,
            &[Kind::Cascade, Kind::Amplitude, Kind::Bifurcation],
            None,
            &[],
        )?;
        let speeds = col(&r, "speed_rad_s")?;
        let p2p = col(&r, "p2p_x_um")?;
        let rub = col(&r, "rub_fraction")?;
        let class_col = r.column("class")?;
        // The resonance of this structure: where the amplitude peaks.
        let critical = speeds
            .iter()
            .zip(&p2p)
            .filter(|(_, a)| a.is_finite())
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or(f64::NAN, |(s, _)| *s);
        let mut s = CascadeStats {
            figure: fig,
            kt,
            kr,
            instances: speeds.len(),
            critical,
            ..CascadeStats::default()
        };
        for k in 0..speeds.len() {
            if r.instances.rows[k][class_col] == "chaotic" {
                s.chaotic += 1;
            }
            let rubbing = rub[k] > 0.0;
            s.rubbing += rubbing as usize;
            let Some(series) = r.series_of(k) else {
                continue;
            };
            let x: Vec<f64> = series.iter().map(|q| q[0]).collect();
            if x.iter().any(|v| !v.is_finite()) {
                continue;
            }
            let lines = order_lines(&x, 32, &[1.0, 2.0, 3.0], 12);
            let one = lines.at_orders[0].max(1e-12);
            let multiples = lines.at_orders[1].max(lines.at_orders[2]) > 0.02 * one;
            // A fractional line: strong, below 1X, away from the integer orders.
            let fractional = lines.strongest.iter().any(|(o, a)| {
                *o > 0.05 && *o < 0.95 && (o - o.round()).abs() > 0.05 && *a > 0.05 * one
            });
            s.multiples_any += multiples as usize;
            s.fractional_any += fractional as usize;
            if !rubbing {
                continue;
            }
            if speeds[k] <= TESTER_TOP_SPEED {
                s.rubbing_tester += 1;
                s.multiples_tester += multiples as usize;
                s.fractional_tester += fractional as usize;
            }
            if speeds[k] < critical {
                s.rubbing_below += 1;
                s.multiples_below += multiples as usize;
                s.fractional_below += fractional as usize;
            } else {
                s.rubbing_above += 1;
                s.fractional_above += fractional as usize;
            }
        }
        stats.push(s);
    }
    let by = |f: &str| stats.iter().find(|s| s.figure == f).expect("every figure");
    let b = by("6b");
    claims.push(Claim {
        id: "fig6-below-critical".into(),
        figure: "Fig. 6b".into(),
        paper: "Below the critical speed rub excites multiple harmonics (1X, 2X, …); fractional components are hard to excite.".into(),
        measured: format!(
            "6b (kt 2.5e7, kr 2.5e7), below the amplitude peak at {:.0} rad/s: {} rubbing speeds, {} with 2X or 3X above 2 % of 1X, {} with a fractional line above 5 % of 1X",
            b.critical, b.rubbing_below, b.multiples_below, b.fractional_below
        ),
        verdict: verdicts::multiples_not_fractional(b.rubbing_below, b.multiples_below, b.fractional_below),
        integration: integration.clone(),
        values: serde_json::to_value(b)?,
    });
    claims.push(Claim {
        id: "fig6-above-critical".into(),
        figure: "Fig. 6b".into(),
        paper: "Above the critical speed rub excites fractional harmonic components.".into(),
        measured: format!(
            "6b above {:.0} rad/s: {} rubbing speeds, {} with a fractional line above 5 % of 1X",
            b.critical, b.rubbing_above, b.fractional_above
        ),
        verdict: verdicts::fractional_above(b.rubbing_above, b.fractional_above),
        integration: integration.clone(),
        values: serde_json::to_value(b)?,
    });
    let (c, d6) = (by("6c"), by("6d"));
    let harm = |s: &CascadeStats| s.multiples_below + s.fractional_below + s.fractional_above;
    claims.push(Claim {
        id: "fig6-flexible-fewer-harmonics".into(),
        figure: "Figs. 6b–6d".into(),
        paper: "With a flexible support the multiple and fractional components caused by rub are much less, and chaos is greatly reduced compared with a rigid support.".into(),
        measured: format!(
            "speeds with strong rub harmonics: 6c (kt 2.5e6) {}, 6b (kt 2.5e7) {}, 6d (kt 2.5e8) {}; chaotic speeds: {}, {}, {}; rubbing speeds: {}, {}, {}",
            harm(c), harm(b), harm(d6), c.chaotic, b.chaotic, d6.chaotic, c.rubbing, b.rubbing, d6.rubbing
        ),
        verdict: verdicts::fewer((harm(c), c.chaotic), (harm(d6), d6.chaotic)),
        integration: integration.clone(),
        values: serde_json::json!({"6b": b, "6c": c, "6d": d6}),
    });
    let (e, f) = (by("6e"), by("6f"));
    claims.push(Claim {
        id: "fig6-kr-chaos".into(),
        figure: "Figs. 6e/6f".into(),
        paper: "A larger rub stiffness (kr 1.25e8) excites more multiple and fractional components and more chaos; a lower one (5e6) much less.".into(),
        measured: format!(
            "chaotic speeds (λ > 0.02/rev): 6f (kr 5e6) {}, 6b (kr 2.5e7) {}, 6e (kr 1.25e8) {}; speeds with strong rub harmonics {}, {}, {}",
            f.chaotic, b.chaotic, e.chaotic, harm(f), harm(b), harm(e)
        ),
        verdict: verdicts::more_with_kr([f.chaotic, b.chaotic, e.chaotic], [harm(f), harm(b), harm(e)]),
        integration: integration.clone(),
        values: serde_json::json!({"6b": b, "6e": e, "6f": f}),
    });
    let a = by("6a");
    claims.push(Claim {
        id: "fig6-no-rub".into(),
        figure: "Fig. 6a".into(),
        paper:
            "Without rub (kr = 0) the cascade shows the imbalance response without rub harmonics."
                .into(),
        measured: format!(
            "6a (kr = 0): {} of {} speeds chaotic; {} with 2X or 3X above 2 % of 1X, {} with a fractional line above 5 % of 1X (from the bearings alone), against {} and {} for 6b (the same kt with kr 2.5e7)",
            a.chaotic, a.instances, a.multiples_any, a.fractional_any, b.multiples_any, b.fractional_any
        ),
        verdict: verdicts::clean_without_rub(
            a.chaotic,
            a.multiples_any + a.fractional_any,
            b.multiples_any + b.fractional_any,
        ),
        integration: integration.clone(),
        values: serde_json::to_value(a)?,
    });
    let rubbed: Vec<&CascadeStats> = stats.iter().filter(|s| s.kr > 0.0).collect();
    let sum = |f: fn(&CascadeStats) -> usize| rubbed.iter().map(|s| f(s)).sum::<usize>();
    let (rubbing, multiples, fractional) = (
        sum(|s| s.rubbing_tester),
        sum(|s| s.multiples_tester),
        sum(|s| s.fractional_tester),
    );
    claims.push(Claim {
        id: "fig10a-rub-multiples".into(),
        figure: "Fig. 10a".into(),
        paper: "Below the first critical speed (the rotor tester reaches 7000 rpm), the simulated and measured cascades show multiple harmonics 2X, 3X, … when rubbing occurs, and no fractional components.".into(),
        measured: format!(
            "Table 2 rub conditions 6b–6f up to {TESTER_TOP_SPEED:.0} rad/s (7000 rpm): {rubbing} rubbing speeds, {multiples} with 2X or 3X above 2 % of 1X, {fractional} with a fractional line above 5 % of 1X ({})",
            rubbed
                .iter()
                .map(|s| format!("{} {}/{}", s.figure, s.multiples_tester, s.rubbing_tester))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        verdict: verdicts::multiples_not_fractional(rubbing, multiples, fractional),
        integration,
        values: serde_json::json!({"rubbing": rubbing, "multiples": multiples, "fractional": fractional, "top_speed_rad_s": TESTER_TOP_SPEED}),
    });
    Ok(())
}

/// Fig. 7: 1500 rad/s, kt 2.5e7, kr 1.25e8, both friction signs, and λ along speed.
fn fig_7(
    out: &Path,
    d: &Density,
    backend: &mut dyn Backend,
    claims: &mut Vec<Claim>,
) -> Result<()> {
    let mut at_1500 = Vec::new();
    let mut integration = String::new();
    for (sign, name) in [(1, "s+1"), (-1, "s-1")] {
        let mut p = Params::preset("fig6e")?;
        p.friction_sign = sign;
        let dir = out.join(format!("fig7_{name}"));
        simulate_into(&p, 1500.0, d.simulate_s, d.simulate_s / 3.0, &dir)?;
        plot_simulation(&dir, &[Kind::Instance])?;
        let spec = format!(
            r#"
preset = "fig6e"
[params]
friction_sign = {sign}
[axes]
kr = [5e7, 7.5e7, 1e8, 1.25e8, 1.5e8]
speed = {{ start = 1300.0, stop = 1700.0, num = {} }}
[integration]
steps_per_rev = 256
transient_revs = 100
sampled_revs = 150
[outputs]
series = true
series_samples_per_rev = 32
lyapunov = true
plots = false
"#,
            d.fig7_speeds
        );
        let (r, label) = sweep(&spec, &out.join(format!("fig7_lyapunov_{name}")), backend)?;
        integration = label;
        plot_results(
            &r,
            &[Kind::Map, Kind::Bifurcation, Kind::Amplitude],
            None,
            &[],
        )?;
        let speeds = col(&r, "speed_rad_s")?;
        let krs = col(&r, "kr")?;
        let lambda = col(&r, "lyapunov_per_rev")?;
        let class_col = r.column("class")?;
        // The kr = 1.25e8 row (Fig. 7's condition); the map shows kr around it.
        let row: Vec<usize> = (0..speeds.len()).filter(|&k| krs[k] == 1.25e8).collect();
        let i1500 = *row
            .iter()
            .min_by(|&&a, &&b| {
                (speeds[a] - 1500.0)
                    .abs()
                    .total_cmp(&(speeds[b] - 1500.0).abs())
            })
            .expect("speeds");
        let chaotic: Vec<f64> = row
            .iter()
            .filter(|&&k| r.instances.rows[k][class_col] == "chaotic")
            .map(|&k| speeds[k])
            .collect();
        at_1500.push((
            sign,
            lambda[i1500],
            r.instances.rows[i1500][class_col].clone(),
            chaotic,
            row.len(),
        ));
    }
    let describe = |(sign, l, class, chaotic, n): &(i32, f64, String, Vec<f64>, usize)| {
        format!(
            "s = {sign:+}: λ(1500) = {l:+.3}/rev ({class}); chaotic at {} of {n} speeds in 1300–1700 rad/s{}",
            chaotic.len(),
            if chaotic.is_empty() {
                String::new()
            } else {
                format!(
                    " ({})",
                    chaotic
                        .iter()
                        .map(|s| format!("{s:.0}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        )
    };
    let plus = &at_1500[0];
    let minus = &at_1500[1];
    claims.push(Claim {
        id: "fig7-chaos-1500".into(),
        figure: "Fig. 7".into(),
        paper: "At 1500 rad/s (kt 2.5e7, kr 1.25e8) the spectrum is continuous and the Poincaré map scattered: the motion is chaotic.".into(),
        measured: format!("{}; {}", describe(plus), describe(minus)),
        verdict: verdicts::chaos_at(
            plus.2 == "chaotic",
            minus.2 == "chaotic" || !minus.3.is_empty() || !plus.3.is_empty(),
        ),
        integration,
        values: serde_json::json!({
            "s_plus": {"lambda_1500": plus.1, "class_1500": plus.2, "chaotic_speeds": plus.3},
            "s_minus": {"lambda_1500": minus.1, "class_1500": minus.2, "chaotic_speeds": minus.3},
        }),
    });
    Ok(())
}

/// Where this model and the paper part ways before any run (model.md §9).
const KNOWN_DIFFERENCES: &str = "\
Known differences between this model and the paper, before any run (model.md §9):

1. The outer-race mass mw and the friction coefficient f are not given in the paper: mw = 2 kg (calibrated to ωcr2 ≈ 2500 rad/s) and f = 0.1 are choices.
2. Friction sign: the printed eq. 3 corresponds to friction along the spin (s = −1, preset `paper_literal_friction`); the default is the physical s = +1.
3. The rub clearance is measured from the static equilibrium: measured from the axis, the rotor would rub at rest (static sag 72–937 µm ≫ δ = 10 µm).
4. With the printed kf = 7.5e6 the stiff-support critical is 1160–1500 rad/s plus a 400 rad/s kf mode, against the paper's single 1000 rad/s peak; kf = 7.5e8 (preset `paper_fig5`) is closer.
5. Rub harmonics are weak below critical at kr = 2.5e7; fractional components are strong only for kr = 1.25e8 or rigid supports.
6. The model has no penetration or wear limit: friction-driven whirl can grow without bound (flagged `diverged`).
";

/// Reruns the paper's studies into `out` on `backend` and writes claims.md / claims.json.
pub fn run(out: &Path, quick: bool, backend: &mut dyn Backend) -> Result<Vec<Claim>> {
    let start = Instant::now();
    let d = if quick { &QUICK } else { &FULL };
    let mut claims = Vec::new();
    figs_3_4(out, d, &mut claims)?;
    fig_5(out, d, backend, &mut claims)?;
    fig_6(out, d, backend, &mut claims)?;
    fig_7(out, d, backend, &mut claims)?;
    let seconds = start.elapsed().as_secs_f64();
    let info = backend.info();
    let json = serde_json::json!({
        "program_version": env!("CARGO_PKG_VERSION"),
        "quick": quick,
        "backend": info,
        "seconds": seconds,
        "claims": claims,
    });
    write_json_atomic(&out.join("claims.json"), &json)?;
    let mut md = format!(
        "# The paper's claims against rotorsweep {}\n\nChen, Li & Wang, J. Eng. Gas Turbines Power 132 (2010) 022501, rerun with the presets of model.md ({} grids, backend {}, {:.1} s). Every verdict is computed from the numbers measured (`rotorsweep::paper::verdicts`); each row says the integrator and steps it used.\n\n{KNOWN_DIFFERENCES}\n| id | figure | the paper says | rotorsweep measured | computed with | verdict |\n|---|---|---|---|---|---|\n",
        env!("CARGO_PKG_VERSION"),
        if quick { "quick" } else { "full" },
        info.name,
        seconds
    );
    for c in &claims {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | **{}** |\n",
            c.id,
            c.figure,
            c.paper,
            c.measured.replace('|', "/"),
            c.integration,
            c.verdict.name()
        ));
    }
    md.push_str("\nFigures: `fig3_4_*/plots/`, `fig5/plots/`, `fig6*/plots/`, `fig7_*/plots/`.\n");
    write_atomic(&out.join("claims.md"), md.as_bytes())?;
    Ok(claims)
}

/// Every figure file written under `out`.
pub fn figures(out: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    if let Ok(entries) = std::fs::read_dir(out) {
        for e in entries.flatten() {
            let plots = e.path().join("plots");
            if let Ok(p) = std::fs::read_dir(&plots) {
                files.extend(p.flatten().map(|f| f.path()));
            }
        }
    }
    files.sort();
    files
}

/// The verdict of each claim, as a function of measured numbers only (unit-tested below to
/// give each of `agrees`, `partly` and `disagrees`).
pub mod verdicts {
    use super::Verdict::{self, Agrees, Disagrees, Partly};
    use crate::analysis::classify::Class;

    /// The VC line is the strongest (rank 0), among the three strongest, or absent/weaker.
    pub fn vc_dominates(vc_rank: Option<usize>) -> Verdict {
        match vc_rank {
            Some(0) => Agrees,
            Some(r) if r < 3 => Partly,
            _ => Disagrees,
        }
    }

    /// `found` of `wanted` expected features are present.
    pub fn harmonics_present(found: usize, wanted: usize) -> Verdict {
        if found >= wanted && wanted > 0 {
            Agrees
        } else if found > 0 {
            Partly
        } else {
            Disagrees
        }
    }

    /// "Periodic": a P-n class agrees; a regular torus (quasi-periodic or marginal, which
    /// looks periodic) partly; chaos or divergence disagrees.
    pub fn periodic(class: Class) -> Verdict {
        match class {
            Class::Periodic(_) => Agrees,
            Class::QuasiPeriodic | Class::NonPeriodic => Partly,
            Class::Chaotic | Class::Diverged => Disagrees,
        }
    }

    /// A line that should vanish without the bearing load: below 1 % of its loaded amplitude
    /// agrees, below 10 % partly.
    pub fn vanishes_without_load(without: f64, with: f64) -> Verdict {
        if without < 0.01 * with {
            Agrees
        } else if without < 0.1 * with {
            Partly
        } else {
            Disagrees
        }
    }

    /// Every value within `tight` of `target` agrees; some within `loose` partly.
    pub fn near(values: &[f64], target: f64, tight: f64, loose: f64) -> Verdict {
        let within = |tol: f64| move |w: &f64| (w - target).abs() <= tol;
        if !values.is_empty() && values.iter().all(within(tight)) {
            Agrees
        } else if values.iter().any(within(loose)) {
            Partly
        } else {
            Disagrees
        }
    }

    /// One peak per curve (`single`) at `target` ± `tol`: both agree, one of the two partly.
    pub fn single_peak_near(single: bool, peaks: &[f64], target: f64, tol: f64) -> Verdict {
        let placed = !peaks.is_empty() && peaks.iter().all(|w| (w - target).abs() <= tol);
        match (single, placed) {
            (true, true) => Agrees,
            (false, false) => Disagrees,
            _ => Partly,
        }
    }

    /// `a` much lower than `b` (below `ratio`·b) agrees; lower at all partly.
    pub fn lower(a: f64, b: f64, ratio: f64) -> Verdict {
        if a < ratio * b {
            Agrees
        } else if a < b {
            Partly
        } else {
            Disagrees
        }
    }

    /// Rubbing speeds that show 2X/3X (at least half of them) but hardly a fractional line
    /// (at most a quarter) agree; some multiples partly; none, or no rubbing, disagrees.
    pub fn multiples_not_fractional(
        rubbing: usize,
        multiples: usize,
        fractional: usize,
    ) -> Verdict {
        if rubbing == 0 || multiples == 0 {
            Disagrees
        } else if multiples * 2 >= rubbing && fractional * 4 <= rubbing {
            Agrees
        } else {
            Partly
        }
    }

    /// Fractional lines at half or more of the rubbing speeds agree; at some partly.
    pub fn fractional_above(rubbing: usize, fractional: usize) -> Verdict {
        if fractional == 0 {
            Disagrees
        } else if fractional * 2 >= rubbing.max(1) {
            Agrees
        } else {
            Partly
        }
    }

    /// (harmonic speeds, chaotic speeds) of the flexible support against the rigid one:
    /// fewer harmonics and no more chaos agree; one of the two partly.
    pub fn fewer(flexible: (usize, usize), rigid: (usize, usize)) -> Verdict {
        let (h, c) = (flexible.0 < rigid.0, flexible.1 <= rigid.1);
        if h && c {
            Agrees
        } else if flexible.0 <= rigid.0 || c {
            Partly
        } else {
            Disagrees
        }
    }

    /// Chaotic and harmonic speed counts at low, middle and high kr: chaos rising with kr
    /// (strictly at the top) and no fewer harmonics at the top agree; the top at least as
    /// chaotic and harmonic as the bottom partly.
    pub fn more_with_kr(chaotic: [usize; 3], harmonic: [usize; 3]) -> Verdict {
        let [lo, mid, hi] = chaotic;
        if hi > mid && mid >= lo && harmonic[2] >= harmonic[0] {
            Agrees
        } else if hi >= lo && harmonic[2] >= harmonic[0] {
            Partly
        } else {
            Disagrees
        }
    }

    /// Without rub: no chaos and at most half as many speeds with 2X/3X or fractional lines
    /// as the same structure with rub agrees (the rub harmonics are what rub adds); no chaos
    /// and fewer partly.
    pub fn clean_without_rub(chaotic: usize, harmonic: usize, harmonic_with_rub: usize) -> Verdict {
        if chaotic == 0 && harmonic * 2 <= harmonic_with_rub {
            Agrees
        } else if chaotic == 0 && harmonic < harmonic_with_rub {
            Partly
        } else {
            Disagrees
        }
    }

    /// Chaos exactly at the claimed point (with the default friction sign) agrees; chaos
    /// nearby or with the other sign partly.
    pub fn chaos_at(at_point: bool, nearby: bool) -> Verdict {
        if at_point {
            Agrees
        } else if nearby {
            Partly
        } else {
            Disagrees
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn every_verdict_takes_each_value() {
            assert_eq!(
                [
                    vc_dominates(Some(0)),
                    vc_dominates(Some(2)),
                    vc_dominates(None)
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(vc_dominates(Some(3)), Disagrees);
            assert_eq!(
                [
                    harmonics_present(2, 2),
                    harmonics_present(1, 2),
                    harmonics_present(0, 2)
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(
                [
                    periodic(Class::Periodic(1)),
                    periodic(Class::QuasiPeriodic),
                    periodic(Class::Chaotic)
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(periodic(Class::Diverged), Disagrees);
            assert_eq!(
                [
                    vanishes_without_load(0.005, 1.0),
                    vanishes_without_load(0.05, 1.0),
                    vanishes_without_load(0.5, 1.0)
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(
                [
                    near(&[2450.0, 2600.0], 2500.0, 250.0, 400.0),
                    near(&[2450.0, 2850.0], 2500.0, 250.0, 400.0),
                    near(&[1800.0], 2500.0, 250.0, 400.0)
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(near(&[], 2500.0, 250.0, 400.0), Disagrees);
            assert_eq!(
                [
                    single_peak_near(true, &[1020.0, 980.0], 1000.0, 150.0),
                    single_peak_near(false, &[1020.0], 1000.0, 150.0),
                    single_peak_near(false, &[1400.0], 1000.0, 150.0)
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(single_peak_near(true, &[1400.0], 1000.0, 150.0), Partly);
            assert_eq!(
                [
                    lower(1.0, 2.0, 0.8),
                    lower(1.9, 2.0, 0.8),
                    lower(2.5, 2.0, 0.8)
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(
                [
                    multiples_not_fractional(10, 6, 1),
                    multiples_not_fractional(10, 2, 1),
                    multiples_not_fractional(10, 0, 0)
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(multiples_not_fractional(10, 8, 5), Partly);
            assert_eq!(multiples_not_fractional(0, 0, 0), Disagrees);
            assert_eq!(
                [
                    fractional_above(10, 6),
                    fractional_above(10, 2),
                    fractional_above(10, 0)
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(
                [
                    fewer((1, 0), (5, 2)),
                    fewer((5, 0), (5, 2)),
                    fewer((6, 3), (5, 2))
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(
                [
                    more_with_kr([0, 1, 4], [1, 2, 3]),
                    more_with_kr([1, 1, 1], [1, 2, 3]),
                    more_with_kr([3, 1, 0], [1, 2, 3])
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(
                [
                    clean_without_rub(0, 3, 20),
                    clean_without_rub(0, 15, 20),
                    clean_without_rub(0, 20, 20)
                ],
                [Agrees, Partly, Disagrees]
            );
            assert_eq!(clean_without_rub(1, 0, 20), Disagrees);
            assert_eq!(
                [
                    chaos_at(true, false),
                    chaos_at(false, true),
                    chaos_at(false, false)
                ],
                [Agrees, Partly, Disagrees]
            );
        }
    }
}

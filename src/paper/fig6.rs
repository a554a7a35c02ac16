//! Fig. 6 (and Fig. 10a): the cascades of the Table 2 conditions — rub harmonics below and
//! above the critical speed, flexible against rigid supports, the rub stiffness, no rub.

use super::claims::Claim;
use super::studies::{col, sweep};
use super::{Density, verdicts};
use crate::analysis::spectrum::order_lines;
use crate::plots::{Kind, plot_results};
use crate::results::Results;
use crate::sweep::Backend;
use anyhow::Result;
use serde::Serialize;
use std::f64::consts::TAU;
use std::path::Path;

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

/// The counts of one condition's cascade (its results `r`): the amplitude peak, the rubbing,
/// chaotic and harmonic speeds below and above it and up to the tester's top speed.
fn cascade_stats(r: &Results, fig: &'static str, kt: f64, kr: f64) -> Result<CascadeStats> {
    let speeds = col(r, "speed_rad_s")?;
    let p2p = col(r, "p2p_x_um")?;
    let rub = col(r, "rub_fraction")?;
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
    Ok(s)
}

pub(super) fn fig_6(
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
        stats.push(cascade_stats(&r, fig, kt, kr)?);
    }
    push_claims(&stats, integration, claims)
}

/// The claims of Figs. 6 and 10a from the conditions' counts.
fn push_claims(stats: &[CascadeStats], integration: String, claims: &mut Vec<Claim>) -> Result<()> {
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

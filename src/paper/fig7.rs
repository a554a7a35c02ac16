//! Fig. 7: 1500 rad/s, kt 2.5e7, kr 1.25e8, both friction signs, and λ along speed.

use super::claims::Claim;
use super::studies::{col, simulate_into, sweep};
use super::verdicts::ChaosSeen;
use super::{Density, verdicts};
use crate::analysis::escape::ESCAPE_FROM_REV;
use crate::model::Params;
use crate::plots::{Kind, plot_results, plot_simulation};
use crate::sweep::Backend;
use anyhow::{Context, Result};
use std::path::Path;

/// The friction signs both Fig. 7 studies run, with their directory suffixes.
const FRICTION_SIGNS: [(i32, &str); 2] = [(1, "s+1"), (-1, "s-1")];

/// Fig. 7: 1500 rad/s, kt 2.5e7, kr 1.25e8, both friction signs, and λ along speed.
pub(super) fn fig_7(
    out: &Path,
    d: &Density,
    backend: &mut dyn Backend,
    claims: &mut Vec<Claim>,
) -> Result<()> {
    let mut at_1500 = Vec::new();
    let mut integration = String::new();
    for (sign, name) in FRICTION_SIGNS {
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

/// A point's row of escapes.csv (analysis::escape).
#[derive(Clone, Copy, Debug)]
struct Escapes {
    at_risk: usize,
    escapes: usize,
    rate: f64,
    lo: f64,
    hi: f64,
}

impl Escapes {
    fn transient(&self) -> bool {
        self.escapes > 0
    }

    /// The point's row of a single-point sweep's escapes.csv; `None` with no start at risk.
    fn read(r: &crate::results::Results) -> Result<Option<Escapes>> {
        let table = r.escapes.as_ref().context("a sweep with starts and λ")?;
        let count = |c: &str| -> Result<usize> {
            table
                .cell(0, c)?
                .parse()
                .with_context(|| format!("escapes.csv {c}"))
        };
        let rate = |c: &str| -> Result<f64> {
            Ok(table.cell(0, c)?.parse::<f64>().unwrap_or(f64::INFINITY))
        };
        let at_risk = count("at_risk")?;
        if at_risk == 0 {
            return Ok(None);
        }
        Ok(Some(Escapes {
            at_risk,
            escapes: count("escapes")?,
            rate: rate("escape_rate_per_rev")?,
            lo: rate("escape_rate_lo")?,
            hi: rate("escape_rate_hi")?,
        }))
    }
}

/// What the starts of Fig. 7's point found for one friction sign.
struct Starts {
    sign: i32,
    /// The attractors (kind, class, p2p x µm, λ, basin fraction), largest basin first.
    attractors: Vec<(String, String, f64, f64, f64)>,
    /// The escapes of the point (escapes.csv), when any start was chaotic after
    /// `ESCAPE_FROM_REV`.
    escape: Option<Escapes>,
    /// The end of the last chaotic window of any start (0: none).
    last_chaotic: u32,
}

/// Fig. 7's point from many random starts: at 1500 rad/s, kt 2.5e7, kr 1.25e8, both friction
/// signs, `d.fig7_starts` starts run for 1000 transient revolutions (docs/model.md §11.1–11.2)
/// — which attractors coexist, with which basins, and whether chaos is among them as an
/// attractor, as transient chaos, or not at all.
pub(super) fn fig_7_starts(
    out: &Path,
    d: &Density,
    backend: &mut dyn Backend,
    claims: &mut Vec<Claim>,
) -> Result<()> {
    let mut found = Vec::new();
    let mut integration = String::new();
    for (sign, name) in FRICTION_SIGNS {
        let spec = format!(
            r#"
preset = "fig6e"
[params]
friction_sign = {sign}
[axes]
speed = [1500.0]
kt = [2.5e7]
kr = [1.25e8]
[initial]
samples = {}
seed = 1
[integration]
steps_per_rev = 256
transient_revs = 1000
sampled_revs = 150
[outputs]
lyapunov = true
plots = false
"#,
            d.fig7_starts
        );
        let (r, label) = sweep(&spec, &out.join(format!("fig7_starts_{name}")), backend)?;
        integration = label;
        plot_results(&r, &[Kind::Basins], None, &[])?;
        let table = r.attractors.as_ref().context("a sweep with starts")?;
        let number = |k: usize, c: &str| -> Result<f64> {
            Ok(table.cell(k, c)?.parse::<f64>().unwrap_or(f64::NAN))
        };
        let mut attractors = Vec::new();
        for k in 0..table.rows.len() {
            let kind = table.cell(k, "kind")?.to_string();
            attractors.push((
                kind,
                table.cell(k, "class")?.to_string(),
                number(k, "p2p_x_um")?,
                number(k, "lyapunov_per_rev")?,
                number(k, "fraction")?,
            ));
        }
        let mut last_chaotic = 0;
        for row in 0..r.instances.rows.len() {
            let until: u32 = r.cell(row, "chaotic_until_rev")?.parse()?;
            last_chaotic = last_chaotic.max(until);
        }
        found.push(Starts {
            sign,
            attractors,
            escape: Escapes::read(&r)?,
            last_chaotic,
        });
    }
    let describe = |s: &Starts| {
        let list = s
            .attractors
            .iter()
            .map(|(kind, class, p2p, l, f)| {
                format!(
                    "{kind} {class} (p2p {p2p:.1} µm, λ {l:+.3}/rev, {:.0} % of the starts)",
                    f * 100.0
                )
            })
            .collect::<Vec<_>>()
            .join(", ");
        let chaos = match &s.escape {
            Some(e) if e.transient() && s.attractors.iter().all(|a| a.0 != "transient") => format!(
                "transient chaos: {} starts chaotic past revolution {ESCAPE_FROM_REV} (the last of them until revolution {}), every one left it",
                e.escapes, s.last_chaotic
            ),
            Some(e) if e.transient() => format!(
                "transient chaos still present: κ = {:.2e}/rev ({:.2e}–{:.2e}), lifetime {:.0} revolutions",
                e.rate,
                e.lo,
                e.hi,
                1.0 / e.rate
            ),
            Some(e) => format!(
                "a chaotic attractor over the run: no escape among {} starts (κ < {:.1e}/rev)",
                e.at_risk, e.hi
            ),
            None => "no chaos past the first 100 revolutions".to_string(),
        };
        format!("s = {:+}: {list}; {chaos}", s.sign)
    };
    let chaos_kind = |s: &Starts| match &s.escape {
        None => ChaosSeen::Absent,
        Some(e) if e.transient() => ChaosSeen::Transient,
        Some(_) => ChaosSeen::Attractor,
    };
    let seen: Vec<ChaosSeen> = found.iter().map(chaos_kind).collect();
    let values: Vec<serde_json::Value> = found
        .iter()
        .map(|s| {
            serde_json::json!({
                "friction_sign": s.sign,
                "attractors": s.attractors.iter().map(|(kind, class, p2p, l, f)| serde_json::json!({
                    "kind": kind, "class": class, "p2p_x_um": p2p, "lyapunov_per_rev": l, "fraction": f,
                })).collect::<Vec<_>>(),
                "escapes": s.escape.map(|e| e.escapes),
                "escape_rate_per_rev": s.escape.map(|e| e.rate),
                "last_chaotic_rev": s.last_chaotic,
            })
        })
        .collect();
    claims.push(Claim {
        id: "fig7-starts-1500".into(),
        figure: "Fig. 7".into(),
        paper: "At 1500 rad/s (kt 2.5e7, kr 1.25e8) the motion is chaotic (one start).".into(),
        measured: format!(
            "{} random starts each, 1000 + 150 revolutions: {}; {}",
            d.fig7_starts,
            describe(&found[0]),
            describe(&found[1])
        ),
        verdict: verdicts::chaos_from_starts(&seen),
        integration,
        values: serde_json::Value::Array(values),
    });
    Ok(())
}

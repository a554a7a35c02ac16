//! Fig. 7: 1500 rad/s, kt 2.5e7, kr 1.25e8, both friction signs, and λ along speed.

use super::claims::Claim;
use super::studies::{col, simulate_into, sweep};
use super::{Density, verdicts};
use crate::model::Params;
use crate::plots::{Kind, plot_results, plot_simulation};
use crate::sweep::Backend;
use anyhow::Result;
use std::path::Path;

/// Fig. 7: 1500 rad/s, kt 2.5e7, kr 1.25e8, both friction signs, and λ along speed.
pub(super) fn fig_7(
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

//! `rotorsweep paper`: the paper's studies rerun with the model's presets, their figures, and
//! a table of the paper's claims against what this model gives (`claims.md`, `claims.json`):
//! the studies ([`fig3_4`], [`fig5`], [`fig6`], [`fig7`], sharing [`studies`]), the claims
//! they make ([`claims`]) and the verdict functions, of measured numbers only
//! ([`verdicts`]).

pub mod claims;
mod fig3_4;
mod fig5;
mod fig6;
mod fig7;
pub mod studies;
pub mod verdicts;

pub use claims::{Claim, Verdict};
pub use fig6::CascadeStats;
pub use studies::{resonance_peaks, stable_plan};

use crate::io::{write_atomic, write_json_atomic};
use crate::sweep::Backend;
use anyhow::Result;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Grid densities of a run (`--quick` is coarser).
pub(crate) struct Density {
    pub fig5_speeds: usize,
    pub fig6_speeds: usize,
    pub fig7_speeds: usize,
    /// Random starts at Fig. 7's point, per friction sign.
    pub fig7_starts: usize,
    pub transient: u32,
    pub sampled: u32,
    pub simulate_s: f64,
}

const QUICK: Density = Density {
    fig5_speeds: 48,
    fig6_speeds: 36,
    fig7_speeds: 17,
    fig7_starts: 64,
    transient: 80,
    sampled: 80,
    simulate_s: 0.6,
};
pub(crate) const FULL: Density = Density {
    fig5_speeds: 145,
    fig6_speeds: 113,
    fig7_speeds: 81,
    fig7_starts: 256,
    transient: 100,
    sampled: 150,
    simulate_s: 1.2,
};

/// Where this model and the paper part ways before any run (docs/model.md §9).
const KNOWN_DIFFERENCES: &str = "\
Known differences between this model and the paper, before any run (docs/model.md §9):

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
    fig3_4::figs_3_4(out, d, &mut claims)?;
    fig5::fig_5(out, d, backend, &mut claims)?;
    fig6::fig_6(out, d, backend, &mut claims)?;
    fig7::fig_7(out, d, backend, &mut claims)?;
    fig7::fig_7_starts(out, d, backend, &mut claims)?;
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
        "# The paper's claims against rotorsweep {}\n\nChen, Li & Wang, J. Eng. Gas Turbines Power 132 (2010) 022501, rerun with the presets of docs/model.md ({} grids, backend {}, {:.1} s). Every verdict is computed from the numbers measured (`rotorsweep::paper::verdicts`); each row says the integrator and steps it used.\n\n{KNOWN_DIFFERENCES}\n| id | figure | the paper says | rotorsweep measured | computed with | verdict |\n|---|---|---|---|---|---|\n",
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

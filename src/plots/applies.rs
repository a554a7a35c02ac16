//! Which figure kinds and options apply to which kind of results directory: the one table
//! `plot` checks before it draws (or creates) anything. A kind that does not apply is
//! refused with the reason and the kinds that do; `--instance` is checked against the
//! instance count, `--speeds` as finite speeds inside the run.

use super::Kind;
use crate::results::Results;
use anyhow::{Result, bail};
use clap::ValueEnum;

/// What a results directory of `rotorsweep sweep` holds, as far as its figures go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Holding {
    /// Constant-speed instances, one start each.
    Sweep,
    /// Constant-speed instances from several starts per parameter point.
    Starts,
    /// A continuation: each value starts from the previous one's state.
    Continuation,
    /// Run-ups or coast-downs: the speed changes within each instance.
    Ramp,
}

impl Holding {
    pub fn of(r: &Results) -> Holding {
        if r.plan.integration.ramp_bins > 0 {
            Holding::Ramp
        } else if r.plan.continuation.is_some() {
            Holding::Continuation
        } else if r.plan.has_starts() {
            Holding::Starts
        } else {
            Holding::Sweep
        }
    }

    fn name(self) -> &'static str {
        match self {
            Holding::Sweep => "a constant-speed sweep",
            Holding::Starts => "a sweep of starts",
            Holding::Continuation => "a continuation",
            Holding::Ramp => "a ramp sweep",
        }
    }
}

/// The `--kind` name of a kind.
pub fn kind_name(kind: Kind) -> String {
    kind.to_possible_value()
        .map_or_else(|| format!("{kind:?}"), |v| v.get_name().to_string())
}

/// Why `kind` does not apply to `r`, or `None` when it does. The table of the README's
/// figure kinds, in one place.
pub fn refusal(kind: Kind, r: &Results) -> Option<String> {
    let holding = Holding::of(r);
    let ramp = holding == Holding::Ramp;
    let series = r.plan.integration.series_per_rev > 0;
    let axes = &r.plan.axes;
    let speed_swept = speed_swept(r);
    let parameter_axes = axes
        .iter()
        .filter(|a| a.values.len() > 1 && a.kind.is_parameter())
        .count();
    let no_series = "it needs the series ([outputs] series = true)";
    let why: Option<&str> = match kind {
        Kind::Amplitude
        | Kind::Cascade
        | Kind::Bifurcation
        | Kind::Map
        | Kind::Instance
        | Kind::Fullspectrum
            if ramp =>
        {
            Some(
                "a ramp's speed changes within each instance: draw it with runup, bode, polar or orbit",
            )
        }
        Kind::Amplitude | Kind::Cascade if !speed_swept => {
            Some("it needs a speed axis with more than one value")
        }
        Kind::Cascade if !series => Some(no_series),
        Kind::Bifurcation if r.plan.continuation.is_none() && parameter_axes == 0 => Some(
            "it needs a swept parameter axis (speed or a parameter with more than one value); the starts of one point are drawn by basins",
        ),
        Kind::Map if parameter_axes < 2 => Some("it needs two swept parameter axes"),
        Kind::Instance | Kind::Fullspectrum if !series => Some(no_series),
        Kind::Basins | Kind::Fractions | Kind::Multistability if holding != Holding::Starts => {
            Some(
                "it needs a sweep of starts ([initial] or initial-offset axes), not a continuation",
            )
        }
        Kind::Fractions if parameter_axes == 0 => Some("it needs a swept parameter axis"),
        Kind::Multistability if parameter_axes < 2 => Some("it needs two swept parameter axes"),
        Kind::Survival if r.survival.is_none() => {
            Some("it needs starts with λ ([initial] and [outputs] lyapunov = true)")
        }
        Kind::Survival if r.survival.as_ref().is_some_and(|t| t.rows.is_empty()) => {
            Some("no start was chaotic after revolution 100: no survival curve to draw")
        }
        Kind::Runup | Kind::Bode | Kind::Polar | Kind::Campbell if !ramp => {
            Some("it needs a ramp sweep ([ramp])")
        }
        Kind::Runup | Kind::Orbit if !series => Some(no_series),
        Kind::Orbit if !ramp && !axes.iter().any(is_speed) => {
            Some("it needs a speed axis or a ramp")
        }
        _ => None,
    };
    why.map(|w| format!("{}: {w}", holding.name()))
}

fn is_speed(a: &crate::plan::Axis) -> bool {
    matches!(a.kind, crate::plan::AxisKind::Speed { .. })
}

/// Whether the sweep has a speed axis of more than one value.
fn speed_swept(r: &Results) -> bool {
    r.plan
        .axes
        .iter()
        .any(|a| is_speed(a) && a.values.len() > 1)
}

/// The kinds `plot` draws when none is named: every one that applies, but the orbits of a
/// constant-speed sweep (asked for by `--speeds`) and a bifurcation diagram along an axis
/// other than speed or a continuation's.
pub fn defaults(r: &Results) -> Vec<Kind> {
    let holding = Holding::of(r);
    let speed_swept = speed_swept(r);
    applying(r)
        .into_iter()
        .filter(|&k| match k {
            Kind::Orbit => holding == Holding::Ramp,
            // Drawn on request (`--kind fullspectrum --instance I`), like the instance view
            // of any other instance.
            Kind::Fullspectrum => false,
            Kind::Bifurcation => speed_swept || holding == Holding::Continuation,
            _ => true,
        })
        .collect()
}

/// Every kind that applies to `r`.
pub fn applying(r: &Results) -> Vec<Kind> {
    Kind::value_variants()
        .iter()
        .copied()
        .filter(|&k| refusal(k, r).is_none())
        .collect()
}

/// `kinds`, `--instance` and `--speeds` against `r`: the first that does not apply, refused.
pub fn check(r: &Results, kinds: &[Kind], instance: Option<usize>, speeds: &[f64]) -> Result<()> {
    for &kind in kinds {
        if let Some(why) = refusal(kind, r) {
            let names: Vec<String> = applying(r).into_iter().map(kind_name).collect();
            bail!(
                "--kind {}: {why}; the kinds for {} are: {}",
                kind_name(kind),
                r.dir.display(),
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            );
        }
    }
    let uses_instance = [
        Kind::Instance,
        Kind::Runup,
        Kind::Orbit,
        Kind::Fullspectrum,
        Kind::Campbell,
    ];
    if let Some(i) = instance {
        if i as u64 >= r.plan.count {
            bail!(
                "--instance {i}: the sweep has {} instances (0..{})",
                r.plan.count,
                r.plan.count - 1
            );
        }
        if !kinds.iter().any(|k| uses_instance.contains(k)) {
            bail!("--instance applies to --kind instance, runup, orbit, fullspectrum and campbell");
        }
    }
    if speeds.is_empty() {
        return Ok(());
    }
    if !kinds.contains(&Kind::Orbit) {
        bail!("--speeds applies to --kind orbit");
    }
    if let Some(w) = speeds.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
        bail!("--speeds {w}: a speed must be a finite number of rad/s above 0");
    }
    // A constant-speed sweep draws the instance nearest each speed: inside its speed axis
    // (a ramp's own span is checked per instance, each ramp having its own).
    if Holding::of(r) != Holding::Ramp
        && let Some(axis) = r.plan.axes.iter().find(|a| is_speed(a))
    {
        let si: Vec<f64> = (0..axis.values.len()).map(|i| axis.si(i)).collect();
        let (lo, hi) = si
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let step = if si.len() > 1 {
            (hi - lo) / (si.len() - 1) as f64
        } else {
            0.0
        };
        if let Some(w) = speeds
            .iter()
            .find(|&&w| w < lo - 0.5 * step || w > hi + 0.5 * step)
        {
            bail!(
                "--speeds {w}: outside the sweep's speeds, {} to {} rad/s",
                super::short(lo),
                super::short(hi)
            );
        }
    }
    Ok(())
}

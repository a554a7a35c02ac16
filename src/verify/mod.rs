//! Cross-checking a finished sweep against the CPU: the adaptive RKF45 f64 reference and the
//! fixed-step RK4 f64 twin, on chosen instances (the `verify` command).
//!
//! Every column of a checked row is checked: the parameters against the grid of the
//! manifest (exactly), the observables against the re-run (with the tolerances of
//! [`TOLERANCES`]), and the derived columns (clusters, class, spectral lines) against what
//! the row's own stored arrays give (exactly).
//!
//! The comparison follows the physics (model.md §8.2, §8.3): a response whose reference λ
//! is negative (periodic or quasi-periodic, stable) is compared point by point — the f32
//! sweep, the f64 twin and the f64 reference follow one trajectory, errors do not grow — and
//! only one with λ ≥ 0 (chaotic or marginal) by invariants.

mod ramp;

use crate::analysis::attractors::Features;
use crate::analysis::classify::{Class, classify, positions, repeats_with_period};
use crate::analysis::lyapunov;
use crate::analysis::observe::{Extremes, RubContact};
use crate::instance::observer::RevolutionObservables;
use crate::instance::reference::reference_with_revolutions;
use crate::instance::twin::integrate_instance;
use crate::instance::{InstanceResult, InstanceSetup};
use crate::results::Results;
use crate::results::columns::derived_columns;
use crate::spec::AxisKind;
use crate::vocab::Precision;
use crate::vocab::{Integration, Status};
use anyhow::{Context, Result};
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use std::f64::consts::TAU;

/// Tolerances of the comparison, in one place (quoted in the README and in verify.json).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Tolerances {
    /// RKF45 relative (and absolute, µm) tolerance of the reference.
    pub reference_rtol: f64,
    /// Stable responses, sweep against the f64 twin (the same RK4 at the same N, differing
    /// only by rounding): difference relative to the response scale, in f32 and in f64.
    /// f32 rounding gives ≈ 1e-6 of p2p on attracting orbits (model.md §8.3).
    pub rounding_f32: f64,
    pub rounding_f64: f64,
    /// Stable responses, f64 twin against the RKF45 reference: RK4's truncation error at the
    /// step h = 2π/(ωN), `truncation_at_10us · (h / 10 µs)²` relative to the response scale:
    /// about three times the upper envelope of model.md §8.2 (order ≈ 2 in h, 2–3e-5 of
    /// p2p at 10 µs). The error is set by h, not by N: the stiff modes have fixed time scales.
    pub truncation_at_10us: f64,
    /// An orbit that decays slowly (|λ| small) accumulates the errors of ≈ 1/|λ|
    /// revolutions: both tolerances grow by max(1, `decay_lambda`/|λ|) (model.md §8.2's
    /// runs decay at ≈ 0.05/rev), at most `max_slow_decay`-fold.
    pub decay_lambda: f64,
    pub max_slow_decay: f64,
    /// A transient that amplifies perturbations (transient chaos before a stable orbit)
    /// amplifies the rounding and truncation errors alike: both tolerances are multiplied
    /// by A, the largest growth of the twin's Benettin perturbation over any stretch of the
    /// run, transient included (A = 1 when every perturbation decays). Where the scaled
    /// tolerance passes `pointwise_limit` the trajectories have separated: the response is
    /// compared by invariants (regime `sensitive`).
    pub pointwise_limit: f64,
    /// Absolute floor [µm] of every position difference (and of the response scale).
    pub abs_um: f64,
    /// Chaotic or sensitive: each invariant agrees within these stated bounds — relative p2p
    /// and r max (extremes of a chaotic trajectory, the noisiest invariants); the Poincaré
    /// mean and spread relative to the response scale; the rub contact fraction
    /// (absolute); the largest rub force (relative) — or, where the response itself
    /// scatters more, within `window_scatter` times the difference between its values over
    /// the two halves of the reference's sampled window (an intermittent response).
    pub window_scatter: f64,
    pub chaotic_p2p_rel: f64,
    pub chaotic_stat_rel: f64,
    pub chaotic_rub_fraction_abs: f64,
    pub chaotic_force_rel: f64,
    /// Lyapunov exponents (sweep against the f64 twin) agree when on the same side of the
    /// chaos threshold 0.02/rev, or within this much of each other (±0.01–0.02/rev
    /// finite-window scatter, model.md §11).
    pub lambda_abs: f64,
    /// Reporting only: Poincaré points repeating within this fraction of p2p with a period
    /// of at most `max_period` revolutions label the regime `P<n>`.
    pub periodic_repeat: f64,
    pub max_period: usize,
}

pub const TOLERANCES: Tolerances = Tolerances {
    reference_rtol: 1e-10,
    rounding_f32: 1e-4,
    rounding_f64: 1e-9,
    truncation_at_10us: 1e-4,
    decay_lambda: 0.05,
    max_slow_decay: 20.0,
    pointwise_limit: 0.01,
    abs_um: 1e-3,
    window_scatter: 2.0,
    chaotic_p2p_rel: 0.10,
    chaotic_stat_rel: 0.05,
    chaotic_rub_fraction_abs: 0.05,
    chaotic_force_rel: 0.25,
    lambda_abs: 0.03,
    periodic_repeat: 0.01,
    max_period: 16,
};

impl Tolerances {
    /// RK4's truncation tolerance relative to the response scale at the step `h` [s].
    pub fn truncation(&self, h: f64) -> f64 {
        self.truncation_at_10us * (h / 10e-6).powi(2)
    }

    /// The factor by which errors accumulate in a response decaying at λ per revolution
    /// (λ < 0) after a transient that amplified perturbations at most `amplification`-fold.
    pub fn accumulation(&self, lambda: f64, amplification: f64) -> f64 {
        let slow = (self.decay_lambda / lambda.abs().max(1e-12)).clamp(1.0, self.max_slow_decay);
        slow * amplification.max(1.0)
    }

    /// The rounding tolerance of a sweep run in `precision`.
    pub fn rounding(&self, precision: Precision) -> f64 {
        match precision {
            Precision::F32 => self.rounding_f32,
            Precision::F64 => self.rounding_f64,
        }
    }
}

/// How the reference response behaves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Regime {
    /// Reference λ < 0 and the Poincaré points repeat with period n: pointwise.
    Periodic(usize),
    /// Reference λ < 0, no short period (a torus): pointwise.
    QuasiPeriodic,
    /// Reference λ < 0, but a transient separated the trajectories beyond what a pointwise
    /// comparison can use: by invariants.
    Sensitive,
    /// Reference λ ≥ 0: by invariants.
    Chaotic,
    /// A ramp whose twin and reference stay together in every bin: bin by bin, pointwise.
    Ramp,
    /// A ramp with n bins where rounding alone separates trajectories: those by invariants,
    /// the others pointwise.
    RampSeparated(usize),
    /// The reference or the sweep diverged or went non-finite.
    Failed,
}

impl Regime {
    pub fn name(self) -> String {
        match self {
            Regime::Periodic(n) => format!("P{n}"),
            Regime::QuasiPeriodic => "quasi-periodic".into(),
            Regime::Sensitive => "sensitive".into(),
            Regime::Chaotic => "chaotic".into(),
            Regime::Ramp => "ramp".into(),
            Regime::RampSeparated(k) => format!("ramp ({k} bins sensitive)"),
            Regime::Failed => "failed".into(),
        }
    }
}

/// One compared quantity.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// The column or array (e.g. `p2p_x_um`, `poincare.npy`).
    pub what: String,
    /// Against what: `twin` (RK4 f64), `reference` (RKF45 f64), `manifest`, `arrays`.
    pub against: &'static str,
    /// The largest difference, in the unit of `bound`.
    pub difference: f64,
    pub bound: f64,
    pub ok: bool,
}

/// The verdict on one instance.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    pub index: u64,
    pub speed_rad_s: f64,
    pub kt: f64,
    pub kr: f64,
    pub regime: Regime,
    pub stored_status: Status,
    pub p2p_x_stored: f64,
    pub p2p_x_reference: f64,
    pub p2p_x_twin: f64,
    /// Largest Lyapunov exponent per revolution: the sweep's (NaN when it did not compute
    /// it) and the f64 twin's (always computed: it decides the regime).
    pub lambda_stored: f64,
    pub lambda_twin: f64,
    /// The largest growth of the twin's perturbation over any stretch of the run (≥ 1).
    pub amplification: f64,
    pub comparisons: Vec<Comparison>,
    pub agrees: bool,
    /// The comparisons that failed, in words (empty when it agrees).
    pub reason: String,
}

/// The shortest period (in revolutions) with which the last half of `points` repeats within
/// `tol` (absolute, µm).
pub fn period(points: &[[f64; 2]], tol: f64, max_period: usize) -> Option<usize> {
    let last_half = &points[points.len() / 2..];
    (1..=max_period).find(|&n| repeats_with_period(last_half, n, tol))
}

fn mean_spread(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// The instances `verify` checks: the grid corners, then seeded random ones, `samples` in all.
/// With `among`, only those indices (e.g. every instance of one class), seeded at random.
pub fn choose_instances(
    shape: &[usize],
    count: u64,
    samples: usize,
    seed: u64,
    among: Option<&[u64]>,
) -> Vec<u64> {
    if let Some(pool) = among {
        let mut pool = pool.to_vec();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        // Partial Fisher–Yates: the first `samples` of a seeded shuffle, in index order.
        let n = samples.min(pool.len());
        for k in 0..n {
            let j = rng.random_range(k..pool.len());
            pool.swap(k, j);
        }
        pool.truncate(n);
        pool.sort();
        return pool;
    }
    let mut chosen: Vec<u64> = Vec::new();
    for mask in 0..(1u64 << shape.len().min(20)) {
        let g = shape.iter().enumerate().fold(0u64, |g, (k, &n)| {
            let i = if mask >> k & 1 == 1 { n - 1 } else { 0 };
            g * n as u64 + i as u64
        });
        if !chosen.contains(&g) {
            chosen.push(g);
        }
    }
    chosen.truncate(samples);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let wanted = samples.min(count as usize);
    while chosen.len() < wanted {
        let g = rng.random_range(0..count);
        if !chosen.contains(&g) {
            chosen.push(g);
        }
    }
    chosen
}

/// The comparisons of one check, collected as they are made.
struct Ledger(Vec<Comparison>);

impl Ledger {
    /// The row's cells of the swept parameters beyond speed, kt and kr, exactly as the
    /// grid of the manifest gives them.
    fn extra_parameters(
        &mut self,
        results: &Results,
        row: usize,
        p: &crate::model::Params,
    ) -> Result<()> {
        for axis in results.plan.extra_param_axes() {
            if let AxisKind::Param(key) = &axis.kind {
                let stored = &results.instances.rows[row][results.column(&axis.name)?];
                self.exact(
                    &axis.name,
                    "manifest",
                    stored,
                    &crate::io::format_number(p.get_f64(key)?),
                );
            }
        }
        Ok(())
    }

    /// When the sweep, the twin or the reference failed: the status comparison (failed
    /// instances agree when every path failed), and true — the check ends there.
    fn failed_paths(&mut self, stored: Status, twin: Status, reference: Status) -> bool {
        let failed = [stored, twin, reference].map(|s| s != Status::Ok);
        if !failed.contains(&true) {
            return false;
        }
        self.push(
            &format!(
                "status (sweep {}, twin {}, reference {})",
                stored.name(),
                twin.name(),
                reference.name()
            ),
            "reference",
            if failed.contains(&false) { 1.0 } else { 0.0 },
            0.0,
        );
        true
    }
    fn push(&mut self, what: &str, against: &'static str, difference: f64, bound: f64) {
        // A NaN difference (a non-finite stored value) never passes.
        let ok = difference <= bound;
        self.0.push(Comparison {
            what: what.into(),
            against,
            difference,
            bound,
            ok,
        });
    }
    /// `stored` equals `expected` exactly (the text of a cell).
    fn exact(&mut self, what: &str, against: &'static str, stored: &str, expected: &str) {
        let ok = stored == expected;
        self.0.push(Comparison {
            what: format!("{what} ({stored:?}, expected {expected:?})"),
            against,
            difference: if ok { 0.0 } else { 1.0 },
            bound: 0.0,
            ok,
        });
    }
}

/// The observables of a row or a re-run, in the units of instances.csv.
struct Observed {
    p2p_x: f64,
    p2p_y: f64,
    r_max: f64,
    rub_fraction: f64,
    force_max: f64,
    /// Poincaré points (x, y µm; vx, vy mm/s).
    points: Vec<[f64; 4]>,
}

impl Observed {
    /// The observables of revolutions `revs` of the sampled window alone.
    fn of_revolutions(
        per_rev: &[RevolutionObservables],
        points: &[[f64; 4]],
        revs: std::ops::Range<usize>,
        steps_per_rev: u32,
        speed: f64,
    ) -> Self {
        let mut e = Extremes::new();
        let mut contact = RubContact::<f64>::new();
        for (x, r) in &per_rev[revs.clone()] {
            e.record(x.x_min, x.y_min, x.r_max);
            e.record(x.x_max, x.y_max, x.r_max);
            contact.steps += r.steps;
            contact.force_max = contact.force_max.max(r.force_max);
        }
        let vel = speed * 1e-3;
        Observed {
            p2p_x: e.x_max - e.x_min,
            p2p_y: e.y_max - e.y_min,
            r_max: e.r_max,
            rub_fraction: contact.steps as f64 / (revs.len() as f64 * steps_per_rev as f64),
            force_max: contact.force_max,
            points: points[revs]
                .iter()
                .map(|q| [q[0], q[1], q[2] * vel, q[3] * vel])
                .collect(),
        }
    }

    fn of(r: &InstanceResult, integ: &Integration, speed: f64) -> Self {
        let (p2p_x, p2p_y) = r.p2p();
        let vel = speed * 1e-3;
        Observed {
            p2p_x,
            p2p_y,
            r_max: r.extremes.r_max,
            rub_fraction: r.contact.steps as f64 / integ.sampled_steps() as f64,
            force_max: r.contact.force_max,
            points: r
                .poincare
                .iter()
                .map(|q| [q[0], q[1], q[2] * vel, q[3] * vel])
                .collect(),
        }
    }
}

/// Checks instance `g` of `results` against the CPU reference and twin, column by column.
pub fn check_instance(results: &Results, g: u64) -> Result<Check> {
    let plan = &results.plan;
    if plan.integration.ramp_bins > 0 {
        return ramp::check_ramp_instance(results, g);
    }
    let integ = plan.integration;
    let (p, speed) = plan.instance(g);
    // From exactly where the sweep started it: its recorded start (all 32 states and the
    // cage phase), or the static equilibrium.
    let setup = InstanceSetup::recorded(plan, g, results.start_of(g as usize))?;
    let t = TOLERANCES;
    let (reference, per_rev) = reference_with_revolutions(&setup, &p, &integ, t.reference_rtol);
    let twin = integrate_instance::<f64>(&setup, &integ, lyapunov::d0_um(Precision::F64));
    // λ over the whole run: the same Benettin twin as the sweep's (renormalised every
    // revolution), its growth recorded from the first revolution on.
    let whole = Integration {
        transient_revs: 0,
        sampled_revs: integ.total_revs(),
        series_per_rev: 0,
        lyapunov: true,
        ..integ
    };
    let growth =
        integrate_instance::<f64>(&setup, &whole, lyapunov::d0_um(Precision::F64)).lyap_growth;
    let window = &growth[growth.len().saturating_sub(integ.sampled_revs as usize)..];
    let lambda_twin = lyapunov::exponent(window);
    let amplification = lyapunov::largest_amplification(&growth);
    let row = g as usize;
    let cell = |name: &str| -> Result<&str> { Ok(&results.instances.rows[row][results.column(name)?]) };
    let number = |name: &str| -> Result<f64> { Ok(results.value(row, results.column(name)?)) };
    let status_text = cell("status")?;
    let stored_status = Status::parse(status_text).with_context(|| {
        format!("instances.csv, index {g}: status {status_text:?} is not ok, nonfinite or diverged")
    })?;
    let mut ledger = Ledger(Vec::new());
    // The row's parameters against the grid of the manifest: exactly (the writer's numbers
    // round-trip).
    ledger.exact("index", "manifest", cell("index")?, &g.to_string());
    let fmt = crate::io::format_number;
    ledger.exact("speed_rad_s", "manifest", cell("speed_rad_s")?, &fmt(speed));
    ledger.exact("kt", "manifest", cell("kt")?, &fmt(p.kt_rh));
    ledger.exact("kr", "manifest", cell("kr")?, &fmt(p.kr));
    ledger.extra_parameters(results, row, &p)?;
    // The derived columns against the row's own arrays and λ.
    let stored_points = results.poincare_of(row);
    let stored_series_x: Vec<f64> = results
        .series_of(row)
        .unwrap_or_default()
        .iter()
        .map(|s| s[0])
        .take_while(|x| !x.is_nan())
        .collect();
    let completed: Vec<[f64; 2]> = positions(&stored_points)
        .into_iter()
        .take_while(|q| !q[0].is_nan())
        .collect();
    let stored = Observed {
        p2p_x: number("p2p_x_um")?,
        p2p_y: number("p2p_y_um")?,
        r_max: number("r_max_um")?,
        rub_fraction: number("rub_fraction")?,
        force_max: number("max_rub_force_n")?,
        points: stored_points,
    };
    let lambda_stored = number("lyapunov_per_rev")?;
    let ok = stored_status == Status::Ok;
    let derived = derived_columns(plan).cells(
        ok,
        &completed,
        stored.p2p_x,
        lambda_stored,
        &stored_series_x,
    );
    let first_derived = results.column("poincare_clusters")?;
    for (k, expected) in derived.iter().enumerate() {
        let name = &results.instances.header[first_derived + k];
        ledger.exact(
            name,
            "arrays",
            &results.instances.rows[row][first_derived + k],
            expected,
        );
    }
    let fail_rev = cell("fail_rev")?;
    ledger.exact(
        "fail_rev",
        "status",
        if fail_rev.is_empty() { "" } else { "set" },
        if ok { "" } else { "set" },
    );
    let twin_obs = Observed::of(&twin, &integ, speed);
    let ref_obs = Observed::of(&reference, &integ, speed);
    let scale = ref_obs.p2p_x.max(ref_obs.p2p_y).max(t.abs_um);
    let mut check = Check {
        index: g,
        speed_rad_s: speed,
        kt: p.kt_rh,
        kr: p.kr,
        regime: Regime::Failed,
        stored_status,
        p2p_x_stored: stored.p2p_x,
        p2p_x_reference: ref_obs.p2p_x,
        p2p_x_twin: twin_obs.p2p_x,
        lambda_stored,
        lambda_twin,
        amplification,
        comparisons: Vec::new(),
        agrees: false,
        reason: String::new(),
    };
    if ledger.failed_paths(stored_status, twin.status, reference.status) {
        return Ok(finish(check, ledger));
    }
    // The velocity of a 1X motion of the position scale [mm/s]: vx = w·ω with w = du/dτ.
    let velocity_scale = scale * speed * 1e-3;
    let accumulation = t.accumulation(lambda_twin, amplification);
    let rounding = t.rounding(results.manifest.precision) * accumulation;
    let truncation = t.truncation(TAU / (speed * integ.steps_per_rev as f64)) * accumulation;
    if lambda_twin < 0.0 && rounding + truncation <= t.pointwise_limit {
        let refpts = positions(&reference.poincare);
        check.regime = match period(&refpts, t.periodic_repeat * scale, t.max_period) {
            Some(n) => Regime::Periodic(n),
            None => Regime::QuasiPeriodic,
        };
        // Point by point: the sweep against the twin at rounding level, the twin against
        // the reference at RK4's truncation level (both scaled by how errors accumulate).
        let n = integ.steps_per_rev as f64;
        for (a, b, against, tol) in [
            (&stored, &twin_obs, "twin", rounding),
            (&twin_obs, &ref_obs, "reference", truncation),
            (&stored, &ref_obs, "reference", rounding + truncation),
        ] {
            let label = |what: &str| {
                if std::ptr::eq(a, &stored) {
                    what.to_string()
                } else {
                    format!("{what} (twin)")
                }
            };
            let pos = |d: f64| d / scale;
            ledger.push(
                &label("p2p_x_um"),
                against,
                pos((a.p2p_x - b.p2p_x).abs()),
                tol,
            );
            ledger.push(
                &label("p2p_y_um"),
                against,
                pos((a.p2p_y - b.p2p_y).abs()),
                tol,
            );
            ledger.push(
                &label("r_max_um"),
                against,
                pos((a.r_max - b.r_max).abs()),
                tol,
            );
            // A distance error ε moves the contact boundary by ≈ ε/p2p of a revolution at
            // each crossing (two per revolution), plus one step of quantisation each.
            ledger.push(
                &label("rub_fraction"),
                against,
                (a.rub_fraction - b.rub_fraction).abs(),
                2.0 * tol + 2.0 / n,
            );
            // The force of the distance tolerance: kr [N/µm] · tol · scale.
            ledger.push(
                &label("max_rub_force_n"),
                against,
                (a.force_max - b.force_max).abs() / (setup.coeffs.kr * scale).max(1e-12),
                tol,
            );
            ledger.push(
                &label("poincare.npy x, y"),
                against,
                pointwise(&a.points, &b.points, 0, scale),
                tol,
            );
            ledger.push(
                &label("poincare.npy vx, vy"),
                against,
                pointwise(&a.points, &b.points, 2, velocity_scale),
                tol,
            );
        }
    } else {
        check.regime = if lambda_twin < 0.0 {
            Regime::Sensitive
        } else {
            Regime::Chaotic
        };
        // The reference's own finite-window scatter: its two half windows.
        let half = per_rev.len() / 2;
        let part = |revs| {
            let n = integ.steps_per_rev;
            Observed::of_revolutions(&per_rev, &reference.poincare, revs, n, speed)
        };
        let (h1, h2) = (part(0..half), part(half..per_rev.len()));
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(t.abs_um);
        let bound = |floor: f64, scatter: f64| floor.max(t.window_scatter * scatter);
        let force_rel = |a: f64, b: f64| (a - b).abs() / a.max(b).max(1e-9);
        let b = &ref_obs;
        let bounds = [
            bound(t.chaotic_p2p_rel, rel(h1.p2p_x, h2.p2p_x)),
            bound(t.chaotic_p2p_rel, rel(h1.p2p_y, h2.p2p_y)),
            bound(t.chaotic_p2p_rel, rel(h1.r_max, h2.r_max)),
            bound(
                t.chaotic_rub_fraction_abs,
                (h1.rub_fraction - h2.rub_fraction).abs(),
            ),
            bound(t.chaotic_force_rel, force_rel(h1.force_max, h2.force_max)),
            bound(
                t.chaotic_stat_rel,
                statistics(&h1.points, &h2.points) / scale,
            ),
        ];
        for (a, label) in [(&stored, ""), (&twin_obs, " (twin)")] {
            let w = |what: &str| format!("{what}{label}");
            ledger.push(
                &w("p2p_x_um"),
                "reference",
                rel(a.p2p_x, b.p2p_x),
                bounds[0],
            );
            ledger.push(
                &w("p2p_y_um"),
                "reference",
                rel(a.p2p_y, b.p2p_y),
                bounds[1],
            );
            ledger.push(
                &w("r_max_um"),
                "reference",
                rel(a.r_max, b.r_max),
                bounds[2],
            );
            ledger.push(
                &w("rub_fraction"),
                "reference",
                (a.rub_fraction - b.rub_fraction).abs(),
                bounds[3],
            );
            ledger.push(
                &w("max_rub_force_n"),
                "reference",
                force_rel(a.force_max, b.force_max),
                bounds[4],
            );
            ledger.push(
                &w("poincare.npy (mean, spread)"),
                "reference",
                statistics(&a.points, &b.points) / scale,
                bounds[5],
            );
        }
    }
    if plan.has_starts() {
        // The grouping: the reference lands on the attractor the sweep put this instance on
        // (the attractor's first member stands for it, as in the grouping itself).
        let attractor = cell("attractor")?;
        let block = plan.point_block() as usize;
        let first = row - row % block;
        let column = results.column("attractor")?;
        let representative = (first..first + block)
            .find(|&k| results.instances.rows[k][column] == attractor)
            .context("the attractor has a member")?;
        let features_of = |k: usize, points: &[[f64; 4]]| -> Result<Features> {
            let class =
                Class::parse(&results.instances.rows[k][results.column("class")?]).unwrap_or(Class::Diverged);
            let value = |name: &str| -> Result<f64> { Ok(results.value(k, results.column(name)?)) };
            Ok(Features::new(
                class,
                value("lyapunov_per_rev")?,
                [value("p2p_x_um")?, value("p2p_y_um")?],
                points,
                speed,
            ))
        };
        let stored_points: Vec<[f64; 4]> = results
            .poincare_of(representative)
            .into_iter()
            .take_while(|q| !q[0].is_nan())
            .collect();
        let theirs = features_of(representative, &stored_points)?;
        let (_, ref_class) = classify(
            reference.status != Status::Ok,
            &positions(&reference.poincare),
            ref_obs.p2p_x,
            Some(lambda_twin).filter(|l| l.is_finite()),
        );
        let ours = Features::new(
            ref_class,
            lambda_twin,
            [ref_obs.p2p_x, ref_obs.p2p_y],
            &ref_obs.points,
            speed,
        );
        ledger.push(
            &format!("attractor {attractor} (its first member, instance {representative})"),
            "reference",
            if ours.same(&theirs) { 0.0 } else { 1.0 },
            0.0,
        );
    }
    if integ.lyapunov {
        let (ls, lt) = (lambda_stored, lambda_twin);
        let chaos = crate::analysis::classify::LAMBDA_CHAOS;
        let same_side = (ls > chaos) == (lt > chaos);
        ledger.push(
            &format!("lyapunov_per_rev ({ls:+.3} sweep, {lt:+.3} twin)"),
            "twin",
            if same_side { 0.0 } else { (ls - lt).abs() },
            t.lambda_abs,
        );
    }
    Ok(finish(check, ledger))
}

fn finish(mut check: Check, ledger: Ledger) -> Check {
    let failed: Vec<String> = ledger
        .0
        .iter()
        .filter(|c| !c.ok)
        .map(|c| {
            format!(
                "{} against the {}: {:.3e} > {:.3e}",
                c.what, c.against, c.difference, c.bound
            )
        })
        .collect();
    check.agrees = failed.is_empty();
    check.reason = failed.join("; ");
    check.comparisons = ledger.0;
    check
}

/// The largest difference of matching Poincaré points in columns `first` and `first + 1`
/// (x, y or vx, vy) relative to `scale` (a missing or NaN point counts as infinite).
fn pointwise(a: &[[f64; 4]], b: &[[f64; 4]], first: usize, scale: f64) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    a.iter().zip(b).fold(0.0, |m: f64, (p, q)| {
        let d = (p[first] - q[first])
            .abs()
            .max((p[first + 1] - q[first + 1]).abs())
            / scale;
        if d.is_nan() { f64::INFINITY } else { m.max(d) }
    })
}

/// The largest difference [µm] of the mean and spread of the Poincaré x and y.
fn statistics(a: &[[f64; 4]], b: &[[f64; 4]]) -> f64 {
    let stat = |pts: &[[f64; 4]], axis: usize| {
        mean_spread(&pts.iter().map(|q| q[axis]).collect::<Vec<_>>())
    };
    let mut dev = 0.0f64;
    for axis in 0..2 {
        let (ma, sa) = stat(a, axis);
        let (mb, sb) = stat(b, axis);
        dev = dev.max((ma - mb).abs()).max((sa - sb).abs());
    }
    if dev.is_nan() { f64::INFINITY } else { dev }
}

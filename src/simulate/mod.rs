//! One run (the `simulate` command): at one speed, integrated on the RKF45 reference or
//! the RK4 twin of `instance` and sampled ([`simulate`]), checked before it runs
//! ([`check`]), summarised over its steady window and written ([`summary`]); a run-up or
//! coast-down in [`ramp`].

pub mod check;
pub mod ramp;
pub mod summary;

pub use summary::{MAX_PEAKS, SteadySummary, write_outputs};

use crate::analysis::observe::{rub_distance, rub_normal_force};
use crate::instance::observer::{Observe, RevolutionEnd, StepView};
use crate::instance::reference::{self, Sampling};
use crate::instance::{InstanceSetup, twin};
use crate::integrate::RK4;
use crate::integrate::rkf45::{Rkf45Options, SolveStats, SolveStatus};
use crate::model::phase::{MAX_REVOLUTIONS, MAX_STEPS_PER_REV};
use crate::model::real::Lanes;
use crate::model::rhs::dof;
use crate::model::{Coeffs, Equilibrium, NQ, NY, Params, static_equilibrium};
use crate::vocab::{Integration, Precision};
use anyhow::bail;
use serde::Serialize;
use std::f64::consts::TAU;

/// The integrator of a single run.
#[derive(Clone, Debug)]
pub enum Method {
    /// Adaptive RKF45 in f64 (the reference).
    Rkf45(Rkf45Options),
    /// Fixed-step RK4 with integer phases.
    Rk4 {
        steps_per_rev: u32,
        precision: Precision,
    },
}

/// What to simulate.
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// Rotor speed ω [rad/s].
    pub speed: f64,
    /// Simulated time [s], from the static equilibrium at t = 0.
    pub t_end: f64,
    /// Start of the steady window the summary analyses [s].
    pub steady_from: f64,
    pub method: Method,
    /// Output samples per revolution (RK4 rounds to a divisor of its steps).
    pub samples_per_rev: u32,
}

/// The default steps per revolution: `max(256, ceil(2π/(ω·10 µs)))` (docs/model.md §8.2),
/// at most [`MAX_STEPS_PER_REV`] (below ≈ 19 rad/s the step is then longer than 10 µs; the
/// stability check still applies).
pub fn default_steps_per_rev(speed: f64) -> u32 {
    const H_TARGET: f64 = 10e-6;
    (TAU / (speed * H_TARGET))
        .ceil()
        .clamp(256.0, MAX_STEPS_PER_REV as f64) as u32
}

/// Disk and stator signals at the output samples (deviations from static, µm).
#[derive(Clone, Debug, Default)]
pub struct Series {
    pub t_s: Vec<f64>,
    pub x_um: Vec<f64>,
    pub y_um: Vec<f64>,
    pub xc_um: Vec<f64>,
    pub yc_um: Vec<f64>,
    /// Radial disk − stator displacement from the rub centre [µm].
    pub r_um: Vec<f64>,
    /// Rub normal force kr(r − δ)⁺ [N].
    pub rub_force_n: Vec<f64>,
}

/// Once-per-revolution Poincaré point of the disk: x, y [µm], ẋ, ẏ [mm/s].
pub type PoincarePoint = [f64; 4];

/// Integrator statistics of a run.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "method", rename_all = "lowercase")]
pub enum IntegratorStats {
    Rkf45 {
        rtol: f64,
        atol: f64,
        accepted: u64,
        rejected: u64,
        rhs_evals: u64,
        min_step_s: f64,
        max_step_s: f64,
    },
    Rk4 {
        precision: Precision,
        steps_per_rev: u32,
        step_s: f64,
        steps: u64,
        rhs_evals: u64,
    },
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct Run {
    pub config: RunConfig,
    pub equilibrium: Equilibrium,
    /// The deviation-form coefficients integrated (the rub clearance and stiffness of the
    /// observables).
    pub coeffs: Coeffs<f64>,
    pub series: Series,
    /// Poincaré points of the revolutions that start inside the steady window.
    pub poincare: Vec<PoincarePoint>,
    pub sample_dt: f64,
    pub status: SolveStatus,
    pub stats: IntegratorStats,
}

/// What a `simulate` run records, called by the integration loops of `instance`: every
/// `every`-th output point (the disk and the stator, the rub distance and force) and, at each
/// completed revolution inside the steady window, the disk's Poincaré point.
struct Recorder<'a> {
    coeffs: &'a Coeffs<f64>,
    speed: f64,
    /// Output points per recorded sample.
    every: u32,
    /// The first revolution of the steady window (fractional).
    steady_rev: f64,
    series: Series,
    poincare: Vec<PoincarePoint>,
    /// The divergence rule's verdict, when it stopped the run.
    failed: Option<crate::vocab::Status>,
}

impl Recorder<'_> {
    fn record(&mut self, tau: f64, y: &[f64; NY]) {
        let c = self.coeffs;
        let r = rub_distance(c, y);
        let s = &mut self.series;
        s.t_s.push(tau / self.speed);
        s.x_um.push(y[dof::XRP]);
        s.y_um.push(y[dof::YRP]);
        s.xc_um.push(y[dof::XC]);
        s.yc_um.push(y[dof::YC]);
        s.r_um.push(r);
        s.rub_force_n.push(rub_normal_force(r, c.delta, c.kr));
    }

    /// The start, before any step: its sample, and its Poincaré point when the steady
    /// window starts there.
    fn start(&mut self, y: &[f64; NY]) {
        self.record(0.0, y);
        if self.steady_rev <= 1e-9 {
            self.poincare.push(poincare_point(y, self.speed));
        }
    }
}

impl<L: Lanes> Observe<L> for Recorder<'_> {
    fn step(&mut self, v: &StepView<L>, _running: &[bool]) {
        if (v.step + 1).is_multiple_of(self.every) {
            let y: [f64; NY] = std::array::from_fn(|j| v.y[j].lane(0).into());
            self.record(v.angle, &y);
        }
    }

    fn end_revolution(&mut self, _lane: usize, rev: u32, y: &[f64], end: RevolutionEnd) {
        match end {
            RevolutionEnd::Failed(status) => self.failed = Some(status),
            _ if (rev + 1) as f64 >= self.steady_rev - 1e-9 => {
                self.poincare.push(poincare_point(y, self.speed));
            }
            _ => {}
        }
    }
}

/// Disk Poincaré point of a scaled state at speed ω (velocity w·L·ω → mm/s).
pub fn poincare_point(y: &[f64], speed: f64) -> PoincarePoint {
    [
        y[dof::XRP],
        y[dof::YRP],
        y[NQ + dof::XRP] * speed * 1e-3,
        y[NQ + dof::YRP] * speed * 1e-3,
    ]
}

/// Whole revolutions of a run of `t_end` seconds at `speed`, refused beyond what the integer
/// phase clock represents exactly ([`MAX_REVOLUTIONS`]).
pub fn revolutions(speed: f64, t_end: f64) -> anyhow::Result<u64> {
    let revs = t_end * speed / TAU;
    if !(revs.is_finite() && revs <= MAX_REVOLUTIONS as f64) {
        bail!(
            "{t_end} s at {speed} rad/s is {revs:.3e} revolutions: the phase clock counts at most {MAX_REVOLUTIONS}"
        );
    }
    Ok(revs.floor() as u64)
}

/// The output samples per revolution a run records: RK4 rounds `samples_per_rev` to a
/// divisor of its steps ([`sample_decimation`]).
pub fn recorded_samples_per_rev(config: &RunConfig) -> u32 {
    match config.method {
        Method::Rkf45(_) => config.samples_per_rev.max(1),
        Method::Rk4 { steps_per_rev, .. } => {
            steps_per_rev / sample_decimation(steps_per_rev, config.samples_per_rev)
        }
    }
}

/// The memory [bytes] a run holds (its series: 7 columns of f64 per sample) and, at most,
/// the disk it writes, estimated before it runs: series.csv (7 columns a sample),
/// spectrum.csv (4 columns a line, at most one line per two samples) and poincare.csv
/// (4 columns a revolution), at most 25 characters a number (`-1.2345678901234567e-100,`).
pub fn footprint(config: &RunConfig) -> (u64, u64) {
    const CHARS: u64 = 25;
    let revs = (config.t_end * config.speed / TAU).max(0.0);
    let samples = revs * recorded_samples_per_rev(config) as f64 + 1.0;
    let samples = samples.min(u64::MAX as f64 / 400.0) as u64;
    let revs = revs.min(u64::MAX as f64 / 400.0) as u64 + 1;
    let disk = (samples * 7 + samples.div_ceil(2) * 4 + revs * 4) * CHARS + 64 * 1024;
    (samples * 7 * 8, disk)
}

/// Integrates one run from the static equilibrium (docs/model.md §4) and samples it, on the
/// RKF45 reference or the RK4 twin of `instance`. Refuses (never panics on) steps per
/// revolution and revolution counts the clock cannot represent.
pub fn simulate(p: &Params, config: &RunConfig) -> anyhow::Result<Run> {
    revolutions(config.speed, config.t_end)?;
    if let Method::Rk4 { steps_per_rev, .. } = config.method
        && !(1..=MAX_STEPS_PER_REV).contains(&steps_per_rev)
    {
        bail!("steps per revolution {steps_per_rev}: must be between 1 and {MAX_STEPS_PER_REV}");
    }
    let eq = static_equilibrium(p)?;
    let rev_s = TAU / config.speed;
    let total_revs = config.t_end / rev_s;
    let steps_per_rev = match config.method {
        Method::Rk4 { steps_per_rev, .. } => steps_per_rev,
        Method::Rkf45(_) => config.samples_per_rev.max(1),
    };
    let setup = InstanceSetup::new(p, &eq, config.speed, steps_per_rev);
    let mut recorder = Recorder {
        coeffs: &setup.coeffs,
        speed: config.speed,
        every: 1,
        steady_rev: config.steady_from / rev_s,
        series: Series::default(),
        poincare: Vec::new(),
        failed: None,
    };
    recorder.start(&setup.initial);
    let (status, stats, sample_dt) = match &config.method {
        Method::Rkf45(options) => {
            let spr = config.samples_per_rev.max(1);
            let sampling = Sampling {
                per_rev: spr,
                count: (total_revs * spr as f64 + 1e-9).floor() as usize,
            };
            let solved = reference::run(&setup, p, 0, sampling, options, &mut recorder);
            (
                solved.status,
                rkf45_stats(options, &solved.stats, config.speed),
                rev_s / spr as f64,
            )
        }
        Method::Rk4 {
            steps_per_rev: n,
            precision,
        } => {
            let n = *n;
            let decimation = sample_decimation(n, config.samples_per_rev);
            recorder.every = decimation;
            let revs = total_revs.floor() as u32; // ≤ MAX_REVOLUTIONS, checked above
            let integration = Integration {
                steps_per_rev: n,
                transient_revs: 0,
                sampled_revs: revs,
                series_per_rev: 0,
                lyapunov: false,
                states: false,
                ramp_bins: 0,
                casing: false,
                settle: false,
            };
            // The last state is not needed: the recorder has what the run reports.
            match precision {
                Precision::F64 => {
                    twin::run::<f64, _>(&[&setup], &integration, 0.0, &mut recorder);
                }
                Precision::F32 => {
                    twin::run::<f32, _>(&[&setup], &integration, 0.0, &mut recorder);
                }
            }
            let status = recorder
                .failed
                .map_or(SolveStatus::Ok, SolveStatus::from_failure);
            let steps = revs as u64 * n as u64;
            let stats = IntegratorStats::Rk4 {
                precision: *precision,
                steps_per_rev: n,
                step_s: rev_s / n as f64,
                steps,
                rhs_evals: steps * RK4.b.len() as u64,
            };
            (status, stats, rev_s * decimation as f64 / n as f64)
        }
    };
    let Recorder {
        series, poincare, ..
    } = recorder;
    Ok(Run {
        config: config.clone(),
        equilibrium: eq,
        coeffs: setup.coeffs,
        series,
        poincare,
        sample_dt,
        status,
        stats,
    })
}

fn rkf45_stats(o: &Rkf45Options, s: &SolveStats, speed: f64) -> IntegratorStats {
    IntegratorStats::Rkf45 {
        rtol: o.rtol,
        atol: o.atol,
        accepted: s.accepted,
        rejected: s.rejected,
        rhs_evals: s.rhs_evals,
        min_step_s: s.min_step / speed,
        max_step_s: s.max_step / speed,
    }
}

/// The largest divisor d of n with n/d ≥ samples_per_rev (at least 1).
pub fn sample_decimation(n: u32, samples_per_rev: u32) -> u32 {
    let limit = (n / samples_per_rev.max(1)).max(1);
    (1..=limit)
        .rev()
        .find(|d| n.is_multiple_of(*d))
        .unwrap_or(1)
}

//! Host mirrors of the WGSL structs in `shaders/common.wgsl`.
//!
//! The per-instance coefficient struct is packed as a flat array of `real` in the order of
//! [`COEFF_FIELDS`]; `tests/` checks that order, each field's offset and the struct size
//! against what naga computes for the WGSL struct, in both precisions.

use crate::analysis::observe::Extremes;
use crate::model::Real;
use crate::model::phase::{PhaseClock, Rotation, RotorTable};
use crate::model::rhs::{Balls, Coeffs};
use bytemuck::{Pod, Zeroable};

/// The fields of WGSL `struct Coeffs`, in order, with their lengths in `real`s.
pub const COEFF_FIELDS: &[(&str, usize)] = &[
    ("inv_mass", 8),
    ("k", 1),
    ("kt", 4),
    ("kf", 4),
    ("kc", 2),
    ("c", 1),
    ("crb", 1),
    ("ct", 4),
    ("cf", 4),
    ("cc", 2),
    ("hertz", 1),
    ("r0", 1),
    ("bearing_offset", 4),
    ("kr", 1),
    ("delta", 1),
    ("friction", 1),
    ("rub_offset", 2),
    ("unbalance", 1),
    ("bias", 16),
    ("ramp", 5),
    ("cage_half_cos", 1),
    ("cage_half_sin", 1),
];

/// Number of `real`s in WGSL `struct Coeffs`.
pub const COEFF_LEN: usize = 66;

/// Reals of one instance's continuation carry (`src/instance/setup.rs` `Carry`): the 16
/// position shifts, then the velocity ratio (WGSL `carry_rule`).
pub const CARRY_REALS: usize = crate::model::rhs::NQ + 1;
const _: () = {
    let mut n = 0;
    let mut i = 0;
    while i < COEFF_FIELDS.len() {
        n += COEFF_FIELDS[i].1;
        i += 1;
    }
    assert!(n == COEFF_LEN);
};

/// A real type the kernels run in.
pub trait GpuReal: Pod + Real + Into<f64> {}
impl GpuReal for f32 {}
impl GpuReal for f64 {}

/// Packs one instance's coefficients (and its cage half-step rotation) in field order.
pub fn pack_coeffs<T: GpuReal>(c: &Coeffs<f64>, half: &Rotation<f64>, out: &mut Vec<T>) {
    let mut push = |xs: &[f64]| out.extend(xs.iter().map(|&x| T::from_f64(x)));
    push(&c.inv_mass);
    push(&[c.k]);
    push(&c.kt);
    push(&c.kf);
    push(&c.kc);
    push(&[c.c, c.crb]);
    push(&c.ct);
    push(&c.cf);
    push(&c.cc);
    push(&[c.hertz, c.r0]);
    push(&c.bearing_offset);
    push(&[c.kr, c.delta, c.friction]);
    push(&c.rub_offset);
    push(&[c.unbalance]);
    push(&c.bias);
    push(&c.ramp);
    push(&[half.cos, half.sin]);
}

/// WGSL `struct Clock`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuClock {
    pub cage0: u32,
    pub rev_high: u32,
    pub rev_low16: u32,
    pub half_high: u32,
    pub half_low16: u32,
    /// The revolutions this instance integrates.
    pub total_revs: u32,
    pub _pad: [u32; 2],
}

impl GpuClock {
    pub fn new(c: &PhaseClock, total_revs: u32) -> Self {
        GpuClock {
            cage0: c.cage0,
            rev_high: c.cage_per_rev.high,
            rev_low16: c.cage_per_rev.low16,
            half_high: c.cage_per_half.high,
            half_low16: c.cage_per_half.low16,
            total_revs,
            _pad: [0; 2],
        }
    }
}

/// WGSL `struct Run` (uniform).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuRun {
    pub step0: u32,
    pub steps: u32,
    pub steps_per_rev: u32,
    pub transient_revs: u32,
    pub sampled_revs: u32,
    pub series_every: u32,
    pub series_per_rev: u32,
    pub count: u32,
    pub bins: u32,
    /// Instances this dispatch runs: the first `active` of the `active` list.
    pub active: u32,
    pub _pad: [u32; 2],
}

/// WGSL `rotor: array<vec2<real>>`: (cos, sin) of the rotor angle at every half step.
pub fn pack_rotor<T: GpuReal>(table: &RotorTable<f64>) -> Vec<T> {
    table
        .cos
        .iter()
        .zip(&table.sin)
        .flat_map(|(&c, &s)| [T::from_f64(c), T::from_f64(s)])
        .collect()
}

/// What a sweep's kernel is built with: each feature a pipeline constant, so that a plain
/// sweep's kernel carries no Lyapunov twin, ramp, casing or settle code (the adapter's
/// compiler removes the branches of a false constant).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelKey {
    pub balls: Balls<f64>,
    pub steps_per_rev: u32,
    pub lyapunov: bool,
    pub ramp: bool,
    pub casing: bool,
    pub settle: bool,
}

impl KernelKey {
    pub fn of(balls: &Balls<f64>, integ: &crate::vocab::Integration) -> KernelKey {
        KernelKey {
            balls: *balls,
            steps_per_rev: integ.steps_per_rev,
            lyapunov: integ.lyapunov,
            ramp: integ.ramp_bins > 0,
            casing: integ.casing,
            settle: integ.settle,
        }
    }
}

/// The pipeline constants of the kernels (names as in `shaders/common.wgsl`): the ball set,
/// the step 2π/N, the rotor half-step rotation, the divergence bound and the features.
pub fn pipeline_constants(
    key: &KernelKey,
    diverge: f64,
    lyapunov_d0: Option<f64>,
) -> [(&'static str, f64); 29] {
    let (balls, steps_per_rev, ramp, settle) =
        (&key.balls, key.steps_per_rev, key.ramp, key.settle);
    use crate::analysis::classify::LAMBDA_CHAOS;
    use crate::analysis::settle::*;
    let half = std::f64::consts::PI / steps_per_rev as f64;
    [
        ("BALL_DIRECTIONS", balls.count as f64),
        ("BALLS_PAIRED", if balls.paired { 1.0 } else { 0.0 }),
        ("BALL_PITCH_COS", balls.pitch_cos),
        ("BALL_PITCH_SIN", balls.pitch_sin),
        ("STEP_H", 2.0 * half),
        ("ROTOR_HALF_COS", half.cos()),
        ("ROTOR_HALF_SIN", half.sin()),
        ("DIVERGE_BOUND", diverge),
        ("NONFINITE_BOUND", diverge * crate::vocab::NONFINITE_FACTOR),
        ("LYAPUNOV", if lyapunov_d0.is_some() { 1.0 } else { 0.0 }),
        ("LYAP_D0", lyapunov_d0.unwrap_or(1.0)),
        ("RAMP", if ramp { 1.0 } else { 0.0 }),
        ("RAMP_HALF_ANGLE", half),
        ("CASING", if key.casing { 1.0 } else { 0.0 }),
        ("SETTLE", if settle { 1.0 } else { 0.0 }),
        ("SETTLE_MIN_REVS", SETTLE_MIN_REVS as f64),
        ("SETTLE_WINDOW", SETTLE_WINDOW as f64),
        ("SETTLE_MAX_PERIOD", SETTLE_MAX_PERIOD as f64),
        ("SETTLE_REPEATS", SETTLE_REPEATS as f64),
        ("SETTLE_RETURN_TOL", SETTLE_RETURN_TOL),
        ("SETTLE_STATS_TOL", SETTLE_STATS_TOL),
        ("SETTLE_SCALE_FLOOR", SETTLE_SCALE_FLOOR_UM),
        ("SETTLE_RESIDUAL_TOL", SETTLE_RESIDUAL_TOL),
        ("SETTLE_ROUNDING", SETTLE_ROUNDING),
        (
            "SETTLE_REGULAR_GROWTH",
            (-LAMBDA_CHAOS * SETTLE_WINDOW as f64).exp(),
        ),
        ("CHAOS_WINDOW", crate::analysis::escape::CHAOS_WINDOW as f64),
        ("SPELL_GAP", crate::analysis::escape::SPELL_GAP as f64),
        (
            "REGULAR_WINDOW_GROWTH",
            crate::analysis::escape::regular_window_growth(),
        ),
        (
            "CHAOS_WINDOW_GROWTH",
            crate::analysis::escape::chaotic_window_growth(),
        ),
    ]
}

/// Reals per instance of the settle test on the device (`shaders/settle.wgsl`: the ring of
/// returns, the revolution's extremes, the window's sums, the previous window).
pub const SETTLE_REALS: usize = 217;
/// Where the revolution's extremes sit among them.
pub const SETTLE_EXTREMES: usize = 192;

/// The real observables of one instance, slot by slot as the kernel keeps them in
/// `obs_real` (rk4.wgsl `OBS_X_MIN` …): the disk extremes, r max, the largest rub force,
/// and the product of the current chaos window's growths (analysis/escape.rs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObsReals {
    pub extremes: Extremes<f64>,
    pub force_max: f64,
}

/// Reals per instance in `obs_real`.
pub const OBS_REALS: usize = 7;

impl ObsReals {
    /// Before any sample (analysis::observe's accumulators empty).
    pub fn start() -> [f64; OBS_REALS] {
        let e = Extremes::<f64>::new();
        [e.x_min, e.x_max, e.y_min, e.y_max, e.r_max, 0.0, 1.0]
    }

    /// One instance's slots.
    pub fn read(slots: &[f64]) -> Self {
        ObsReals {
            extremes: Extremes {
                x_min: slots[0],
                x_max: slots[1],
                y_min: slots[2],
                y_max: slots[3],
                r_max: slots[4],
            },
            force_max: slots[5],
        }
    }
}

/// The u32 observables of one instance, slot by slot as the kernel keeps them in `obs_u32`
/// (rk4.wgsl `OBS_STATUS` …).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObsCodes {
    /// 0 ok, 1 non-finite, 2 diverged (`Status::code`).
    pub status: u32,
    /// Sampled steps in rub contact.
    pub contact: u32,
    /// The revolution and step of a failure (0 when ok).
    pub fail_rev: u32,
    pub fail_step: u32,
    /// Steps the kernel ran (checked by the host: some drivers cut long invocations short).
    pub steps_done: u32,
    /// Ramps: the speed bin the instance is in.
    pub bin: u32,
    /// The revolution its sampled window began at (`transient_revs` unless it settled).
    pub settled: u32,
    /// With λ: the end of its last chaos spell (two chaotic windows in a row), 0 when none
    /// (analysis/escape.rs).
    pub chaotic_until: u32,
}

/// u32s per instance in `obs_u32`: the six codes, the window start, the settle counters,
/// the end of the last chaos spell and of the last chaotic window.
pub const OBS_U32S: usize = 12;
/// Where the window start sits in `obs_u32`.
pub const OBS_SETTLED: usize = 6;

impl ObsCodes {
    /// One instance's slots.
    pub fn read(slots: &[u32]) -> Self {
        ObsCodes {
            status: slots[0],
            contact: slots[1],
            fail_rev: slots[2],
            fail_step: slots[3],
            steps_done: slots[4],
            bin: slots[5],
            settled: slots[6],
            chaotic_until: slots[10],
        }
    }
}

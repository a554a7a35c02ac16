//! What a backend is given (a batch of instances) and what it returns (their observables):
//! the seam between the sweep and its CPU and GPU backends.

use crate::model::Coeffs;
use crate::model::phase::PhaseClock;
use crate::model::rhs::Balls;
use crate::simulate::Precision;
use serde::{Deserialize, Serialize};

/// Integration settings shared by every instance of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Integration {
    /// RK4 steps per revolution N.
    pub steps_per_rev: u32,
    /// Revolutions integrated before observables accumulate.
    pub transient_revs: u32,
    /// Revolutions observed.
    pub sampled_revs: u32,
    /// Decimated disk x/y samples per sampled revolution (0: no series).
    pub series_per_rev: u32,
    /// Largest Lyapunov exponent by a perturbed twin (doubles the cost).
    #[serde(default)]
    pub lyapunov: bool,
}

/// The Lyapunov twin's perturbation of the disk x [µm] in each precision: 1e-8 m in f32
/// (≥ 1e3 ulps at the amplitudes met), 1e-9 m in f64 (model.md §6.2, §8.3).
pub fn lyapunov_d0_um(precision: Precision) -> f64 {
    match precision {
        Precision::F32 => 1e-2,
        Precision::F64 => 1e-3,
    }
}

impl Integration {
    pub fn total_revs(&self) -> u32 {
        self.transient_revs + self.sampled_revs
    }
    /// Steps between series samples (0 when off).
    pub fn series_every(&self) -> u32 {
        self.steps_per_rev
            .checked_div(self.series_per_rev)
            .unwrap_or(0)
    }
    /// Series samples per instance.
    pub fn series_len(&self) -> usize {
        self.sampled_revs as usize * self.series_per_rev as usize
    }
    /// Lyapunov growth factors per instance (one per sampled revolution when computed).
    pub fn growth_len(&self) -> usize {
        if self.lyapunov {
            self.sampled_revs as usize
        } else {
            0
        }
    }
    /// RK4 steps per instance.
    pub fn steps(&self) -> u64 {
        self.total_revs() as u64 * self.steps_per_rev as u64
    }
}

/// One instance, ready to integrate: deviation-form coefficients and its clock.
#[derive(Clone, Debug)]
pub struct InstanceSetup {
    pub speed: f64,
    pub coeffs: Coeffs<f64>,
    pub clock: PhaseClock,
}

impl InstanceSetup {
    /// The instance of `p` at `speed` [rad/s], from its static equilibrium `eq`.
    pub fn new(
        p: &crate::model::Params,
        eq: &crate::model::Equilibrium,
        speed: f64,
        steps_per_rev: u32,
    ) -> Self {
        InstanceSetup {
            speed,
            coeffs: crate::simulate::deviation_coeffs(p, eq, speed),
            clock: PhaseClock::new(p, steps_per_rev),
        }
    }
}

/// Instances a backend integrates together.
#[derive(Clone, Debug)]
pub struct Batch {
    pub instances: Vec<InstanceSetup>,
    pub integration: Integration,
    /// The ball directions (Nb is the same for the whole sweep).
    pub balls: Balls<f64>,
}

/// How an instance ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Ok,
    /// A coordinate became NaN or infinite.
    Nonfinite,
    /// A deviation exceeded 1 mm (model.md §9.6).
    Diverged,
}

impl Status {
    pub fn from_code(code: u32) -> Status {
        match code {
            0 => Status::Ok,
            1 => Status::Nonfinite,
            _ => Status::Diverged,
        }
    }
    pub fn code(self) -> u32 {
        match self {
            Status::Ok => 0,
            Status::Nonfinite => 1,
            Status::Diverged => 2,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Nonfinite => "nonfinite",
            Status::Diverged => "diverged",
        }
    }
    /// The status that [`Status::name`] calls `name`.
    pub fn parse(name: &str) -> Option<Status> {
        [Status::Ok, Status::Nonfinite, Status::Diverged]
            .into_iter()
            .find(|s| s.name() == name)
    }
}

/// Reduced observables of one instance over its sampled revolutions (scaled units: µm
/// and µm/rad, converted from the backend's precision without rounding).
#[derive(Clone, Debug, PartialEq)]
pub struct InstanceResult {
    pub status: Status,
    /// Revolution and step (1..=N) of the failure; 0 when ok.
    pub fail_rev: u32,
    pub fail_step: u32,
    pub x_min: f64,
    pub x_max: f64,
    pub y_min: f64,
    pub y_max: f64,
    /// Largest radial disk − stator distance from the rub centre [µm].
    pub r_max: f64,
    /// Largest rub normal force [N].
    pub force_max: f64,
    /// Steps (of the sampled revolutions) in rub contact.
    pub contact_steps: u64,
    /// Once per revolution (u_x, u_y, w_x, w_y) of the disk.
    pub poincare: Vec<[f64; 4]>,
    /// Decimated (u_x, u_y) of the disk.
    pub series: Vec<[f64; 2]>,
    /// With Lyapunov: the twin's distance / d0 at the end of each sampled revolution.
    pub lyap_growth: Vec<f64>,
}

impl InstanceResult {
    /// A result before any step: status ok, the accumulators at [`OBS_INIT`], room for the
    /// arrays of `integration`.
    pub fn start(integration: &Integration) -> Self {
        let [x_min, x_max, y_min, y_max, r_max, force_max] = OBS_INIT;
        InstanceResult {
            status: Status::Ok,
            fail_rev: 0,
            fail_step: 0,
            x_min,
            x_max,
            y_min,
            y_max,
            r_max,
            force_max,
            contact_steps: 0,
            poincare: Vec::with_capacity(integration.sampled_revs as usize),
            series: Vec::with_capacity(integration.series_len()),
            lyap_growth: Vec::with_capacity(integration.growth_len()),
        }
    }

    /// The largest Lyapunov exponent per revolution, mean of ln(d/d0) (NaN when not
    /// computed or not finite).
    pub fn lyapunov_per_rev(&self) -> f64 {
        if self.status != Status::Ok {
            return f64::NAN;
        }
        crate::analysis::lyapunov::exponent(&self.lyap_growth)
    }
}

/// The start values of the accumulators (min/max) before any sample.
pub const OBS_INIT: [f64; 6] = [
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    0.0,
];

/// What ran a sweep, for manifests and bench lines.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BackendInfo {
    /// `cpu`, `gpu-vulkan`, `gpu-gl`, …
    pub name: String,
    pub precision: Precision,
    /// The adapter (GPU backends).
    pub adapter: Option<crate::gpu::context::AdapterSummary>,
    /// Worker threads (CPU backend).
    pub threads: Option<usize>,
}

/// A backend integrates batches. Results come back in the order of `batch.instances`, and an
/// instance's result never depends on which other instances share its batch.
pub trait Backend {
    fn info(&self) -> BackendInfo;
    /// The largest batch this backend takes for `integration` (device or host memory).
    fn max_batch(&self, integration: &Integration) -> usize;
    /// Integrates every instance of `batch`; `progress(steps)` reports instance-steps done.
    fn run_batch(
        &mut self,
        batch: &Batch,
        progress: &mut dyn FnMut(u64),
    ) -> anyhow::Result<Vec<InstanceResult>>;
}

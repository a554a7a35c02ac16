//! What a backend is given (a batch of instances) and what it returns (their observables):
//! the seam between the sweep and its CPU and GPU backends.

use crate::analysis::observe::{Extremes, RubContact};
use crate::model::Coeffs;
use crate::model::phase::PhaseClock;
use crate::model::ramp::{Ramp, RampCoeffs};
use crate::model::rhs::Balls;
use crate::model::rhs::{NQ, NY, dof};
pub use crate::vocab::{Integration, Precision, Status};
use serde::{Deserialize, Serialize};

/// One instance, ready to integrate: deviation-form coefficients, its clock, and the state
/// it starts from.
#[derive(Clone, Debug)]
pub struct InstanceSetup {
    pub speed: f64,
    pub coeffs: Coeffs<f64>,
    /// The integer clock; its `cage0` is the cage phase at the start.
    pub clock: PhaseClock,
    /// The scaled state at the start (deviation from static, µm and µm/rad): zero from
    /// the static equilibrium.
    pub initial: [f64; NY],
    /// A speed ramp after the transient revolutions (settled at its start speed).
    pub ramp: Option<RampSetup>,
}

/// An instance's ramp: its revolutions and where its speed bins begin.
#[derive(Clone, Debug, PartialEq)]
pub struct RampSetup {
    pub ramp: Ramp,
    /// Whole revolutions of the ramp.
    pub revs: u32,
    /// The ramp revolution at which each speed bin begins, and the end (bins + 1): bin b
    /// holds revolutions `bin_starts[b] .. bin_starts[b + 1]`.
    pub bin_starts: Vec<u32>,
}

pub use crate::analysis::runup::{BIN_VALUES, empty_bin};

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
            coeffs: crate::model::deviation_coeffs(p, eq, speed),
            clock: PhaseClock::new(p, steps_per_rev),
            initial: [0.0; NY],
            ramp: None,
        }
    }

    /// The same instance (set up at the ramp's start speed) under `ramp` after its
    /// transient, its observables order-tracked in bins of speed with these `edges` [rad/s]
    /// (in the ramp's direction).
    pub fn with_ramp(mut self, ramp: Ramp, me: f64, edges: &[f64]) -> Self {
        let r = RampCoeffs::new(&ramp, me);
        self.coeffs.ramp = [r.w0_sq, r.two_alpha, r.inv_rate, r.alpha, r.me];
        let revs = ramp.revolutions() as u32;
        let bin_starts = crate::analysis::runup::bin_starts(&ramp, edges);
        self.ramp = Some(RampSetup {
            ramp,
            revs,
            bin_starts,
        });
        self
    }

    /// The revolutions this instance integrates (its transient, then its ramp or window).
    pub fn total_revs(&self, integration: &Integration) -> u32 {
        match &self.ramp {
            Some(r) => integration.transient_revs + r.revs,
            None => integration.total_revs(),
        }
    }

    /// The same instance started with the disk offset from its static equilibrium by
    /// `offset` = (x, y [µm], vx, vy [mm/s]): w = v/(L ω) in the deviation form.
    pub fn with_offset(mut self, offset: [f64; 4]) -> Self {
        let to_rate = 1e3 / self.speed; // mm/s → µm/s, then per rad at ω
        self.initial[dof::XRP] = offset[0];
        self.initial[dof::YRP] = offset[1];
        self.initial[NQ + dof::XRP] = offset[2] * to_rate;
        self.initial[NQ + dof::YRP] = offset[3] * to_rate;
        self
    }

    /// The same instance started from `state` (scaled, as this instance's deviation form)
    /// with the cage at `cage` (fixed-point turns).
    pub fn with_start(mut self, state: [f64; NY], cage: u32) -> Self {
        self.initial = state;
        self.clock.cage0 = cage;
        self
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

/// Reduced observables of one instance over its sampled revolutions (scaled units: µm
/// and µm/rad, converted from the backend's precision without rounding).
#[derive(Clone, Debug, PartialEq)]
pub struct InstanceResult {
    pub status: Status,
    /// Revolution and step (1..=N) of the failure; 0 when ok.
    pub fail_rev: u32,
    pub fail_step: u32,
    /// Disk x, y extremes and the largest rub distance [µm] (analysis::observe).
    pub extremes: Extremes<f64>,
    /// Steps (of the sampled revolutions) in rub contact and the largest rub force [N].
    pub contact: RubContact<f64>,
    /// Once per revolution (u_x, u_y, w_x, w_y) of the disk.
    pub poincare: Vec<[f64; 4]>,
    /// Decimated (u_x, u_y) of the disk.
    pub series: Vec<[f64; 2]>,
    /// With `Integration::casing`: the stator's scaled acceleration F_c·inv_mass at each
    /// series sample ([`crate::model::rhs::stator_force`]; × L ωr² gives m/s²).
    pub casing: Vec<[f64; 2]>,
    /// With Lyapunov: the twin's distance / d0 at the end of each sampled revolution.
    pub lyap_growth: Vec<f64>,
    /// Ramps: the accumulators of each speed bin ([`BIN_VALUES`] each).
    pub bins: Vec<[f64; BIN_VALUES]>,
    /// With `Integration::states`: the state it started from and the one it ended in
    /// (scaled, f64 of the backend's precision), and the cage phase (fixed-point turns) at
    /// both ends. A failed instance's end is where it stopped.
    pub start: Option<Box<StateRecord>>,
}

/// The start and end of one instance (continuations carry the end to the next value).
#[derive(Clone, Debug, PartialEq)]
pub struct StateRecord {
    pub start: [f64; NY],
    pub start_cage: u32,
    pub end: [f64; NY],
    pub end_cage: u32,
}

impl InstanceResult {
    /// A result before any step: status ok, the accumulators empty, room for the arrays of
    /// `integration`.
    pub fn start(integration: &Integration) -> Self {
        InstanceResult {
            status: Status::Ok,
            fail_rev: 0,
            fail_step: 0,
            extremes: Extremes::new(),
            contact: RubContact::new(),
            poincare: Vec::with_capacity(integration.sampled_revs as usize),
            series: Vec::with_capacity(integration.series_len()),
            casing: Vec::with_capacity(if integration.casing {
                integration.series_len()
            } else {
                0
            }),
            lyap_growth: Vec::with_capacity(integration.growth_len()),
            bins: vec![empty_bin(); integration.ramp_bins as usize],
            start: None,
        }
    }

    /// Disk peak-to-peak in x and y [µm] over the sampled revolutions.
    pub fn p2p(&self) -> (f64, f64) {
        let e = &self.extremes;
        (e.x_max - e.x_min, e.y_max - e.y_min)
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

/// What a GPU adapter is, as reported to users and written to manifests (filled in by the
/// GPU backend; plain data, so that the seam knows nothing of wgpu).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct AdapterSummary {
    /// Position in the list `rotorsweep info` prints (what `--adapter INDEX` means).
    pub index: usize,
    pub name: String,
    /// "vulkan", "gl", "metal", "dx12".
    pub backend: String,
    /// "discrete", "integrated", "virtual", "cpu", "other".
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
    pub pci_bus_id: String,
    pub shader_f64: bool,
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
    pub max_storage_buffers_per_shader_stage: u32,
    pub max_compute_workgroups_per_dimension: u32,
    pub max_compute_invocations_per_workgroup: u32,
}

/// What ran a sweep, for manifests and bench lines.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BackendInfo {
    /// `cpu`, `gpu-vulkan`, `gpu-gl`, …
    pub name: String,
    pub precision: Precision,
    /// The adapter (GPU backends).
    pub adapter: Option<AdapterSummary>,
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

//! What a batch takes on the device: each instance's bytes buffer by buffer, and the largest
//! batch the adapter's limits and the memory budget allow.

use super::layout::{CARRY_REALS, COEFF_LEN, GpuClock, OBS_REALS, OBS_U32S, SETTLE_REALS};
use super::shader::WORKGROUP_SIZE;
use crate::instance::result::BIN_VALUES;
use crate::model::rhs::NY;
use crate::vocab::{Integration, Precision};

/// Device memory a batch may use.
pub const GPU_MEMORY_BUDGET: u64 = 1 << 30;

/// Bytes each instance needs on the device, per buffer, in the run's precision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeviceBytes {
    /// Bytes of one `real`.
    pub real: u64,
    pub coeffs: u64,
    pub clock: u64,
    /// The state (and the Lyapunov twin's).
    pub state: u64,
    pub obs_real: u64,
    pub obs_u32: u64,
    pub poincare: u64,
    pub series: u64,
    pub growth: u64,
    pub bins: u64,
    pub bin_starts: u64,
    /// With `settle`: the settle test (`shaders/settle.wgsl`).
    pub settle: u64,
    /// The index list of active instances.
    pub active: u64,
    /// With states (continuations): the carry rule of each instance's next value.
    pub carry: u64,
}

/// The per-instance sizes of a model's side of the kernel: its state's values, its
/// `Coeffs`' reals and its `Clock`'s bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelShape {
    pub state_len: usize,
    pub coeff_reals: usize,
    pub clock_bytes: usize,
}

/// The hand-written model's (shaders/hand.wgsl).
pub const HAND_SHAPE: ModelShape = ModelShape {
    state_len: NY,
    coeff_reals: COEFF_LEN,
    clock_bytes: std::mem::size_of::<GpuClock>(),
};

impl DeviceBytes {
    /// The hand-written model's bytes.
    pub fn new(precision: Precision, integ: &Integration) -> Self {
        Self::of_model(precision, integ, &HAND_SHAPE)
    }

    /// A model of `shape`'s bytes.
    pub fn of_model(precision: Precision, integ: &Integration, shape: &ModelShape) -> Self {
        let real = match precision {
            Precision::F32 => 4,
            Precision::F64 => 8,
        };
        let twins = if integ.lyapunov { 2 } else { 1 };
        DeviceBytes {
            real,
            coeffs: shape.coeff_reals as u64 * real,
            clock: shape.clock_bytes as u64,
            state: twins * shape.state_len as u64 * real,
            obs_real: OBS_REALS as u64 * real,
            obs_u32: OBS_U32S as u64 * 4,
            poincare: 4 * integ.poincare_len() as u64 * real,
            series: integ.series_values() as u64 * integ.series_len() as u64 * real,
            growth: integ.growth_len() as u64 * real,
            bins: BIN_VALUES as u64 * integ.ramp_bins as u64 * real,
            bin_starts: if integ.ramp_bins > 0 {
                4 * (integ.ramp_bins as u64 + 1)
            } else {
                0
            },
            settle: if integ.settle {
                SETTLE_REALS as u64 * real
            } else {
                0
            },
            active: 4,
            carry: if integ.states {
                CARRY_REALS as u64 * real
            } else {
                0
            },
        }
    }

    /// Every per-instance buffer's bytes.
    pub fn buffers(&self) -> [u64; 13] {
        [
            self.coeffs,
            self.clock,
            self.state,
            self.obs_real,
            self.obs_u32,
            self.poincare,
            self.series,
            self.growth,
            self.bins,
            self.bin_starts,
            self.settle,
            self.active,
            self.carry,
        ]
    }
}

/// The largest batch the device limits allow: every per-instance buffer within the largest
/// storage binding, the whole batch within `memory_budget` bytes, the dispatch within the
/// workgroup-count limit.
pub fn max_batch(
    limits: &wgpu::Limits,
    precision: Precision,
    integ: &Integration,
    memory_budget: u64,
) -> usize {
    max_batch_of(limits, &DeviceBytes::new(precision, integ), memory_budget)
}

/// [`max_batch`] of instances that take `per` each.
pub fn max_batch_of(limits: &wgpu::Limits, per: &DeviceBytes, memory_budget: u64) -> usize {
    let per = per.buffers();
    let binding = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    let by_binding = per
        .iter()
        .filter(|&&b| b > 0)
        .map(|&b| binding / b)
        .min()
        .unwrap_or(u64::MAX);
    let total: u64 = per.iter().sum::<u64>() * 2; // device buffers + readback
    let by_budget = memory_budget / total.max(1);
    let by_dispatch = limits.max_compute_workgroups_per_dimension as u64 * WORKGROUP_SIZE as u64;
    by_binding.min(by_budget).min(by_dispatch).max(1) as usize
}

//! The CPU backend: the fixed-step RK4 twin of the GPU kernel (`instance::twin`) over all
//! cores, with instances packed into SIMD lanes (the packing never changes a result: each
//! lane computes what the instance computes alone).

use super::batch::{Backend, BackendInfo, Batch};
use crate::analysis::lyapunov;
use crate::instance::twin::integrate_lanes;
use crate::instance::{InstanceResult, InstanceSetup};
use crate::model::real::Lanes;
use crate::vocab::{Integration, Precision};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// Runs batches on a rayon pool in f32 or f64.
pub struct CpuBackend {
    pub precision: Precision,
    pool: rayon::ThreadPool,
}

impl CpuBackend {
    /// `threads`: worker count (None: every core).
    pub fn new(precision: Precision, threads: Option<usize>) -> anyhow::Result<Self> {
        let mut builder = rayon::ThreadPoolBuilder::new();
        if let Some(n) = threads {
            builder = builder.num_threads(n);
        }
        Ok(CpuBackend {
            precision,
            pool: builder.build()?,
        })
    }
}

/// Instances per CPU batch at most (a batch's results stay in memory until written)…
const CPU_BATCH: usize = 4096;
/// …and the host memory their results may take [bytes].
const CPU_BATCH_MEMORY: u64 = 1 << 30;

/// Bytes of host memory one instance's results take (arrays in f64).
pub fn result_bytes(integration: &Integration) -> u64 {
    let reals = 4 * integration.poincare_len() as u64
        + (crate::instance::result::BIN_VALUES as u64) * integration.ramp_bins as u64
        + 2 * integration.series_len() as u64 * if integration.casing { 2 } else { 1 }
        + integration.growth_len() as u64;
    8 * reals + std::mem::size_of::<InstanceResult>() as u64
}

impl Backend for CpuBackend {
    fn max_batch(&self, integration: &Integration) -> usize {
        (CPU_BATCH_MEMORY / result_bytes(integration)).clamp(1, CPU_BATCH as u64) as usize
    }

    fn info(&self) -> BackendInfo {
        BackendInfo {
            name: "cpu".into(),
            precision: self.precision,
            adapter: None,
            threads: Some(self.pool.current_num_threads()),
        }
    }

    fn run_batch(
        &mut self,
        batch: &Batch,
        progress: &mut dyn FnMut(u64),
    ) -> anyhow::Result<Vec<InstanceResult>> {
        let done = AtomicU64::new(0);
        let steps = batch.integration.steps();
        let precision = self.precision;
        // One pack of SIMD lanes per task; a lane's results do not depend on its pack.
        let lanes = match precision {
            Precision::F32 => <wide::f32x8 as Lanes>::LANES,
            Precision::F64 => <wide::f64x4 as Lanes>::LANES,
        };
        let d0 = lyapunov::d0_um(precision);
        let results: Vec<Vec<InstanceResult>> = self.pool.install(|| {
            batch
                .instances
                .par_chunks(lanes)
                .map(|pack| {
                    let pack: Vec<&InstanceSetup> = pack.iter().collect();
                    let integ = &batch.integration;
                    let r = match precision {
                        Precision::F32 => integrate_lanes::<wide::f32x8>(&pack, integ, d0),
                        Precision::F64 => integrate_lanes::<wide::f64x4>(&pack, integ, d0),
                    };
                    done.fetch_add(steps * pack.len() as u64, Ordering::Relaxed);
                    r
                })
                .collect()
        });
        progress(done.load(Ordering::Relaxed));
        Ok(results.into_iter().flatten().collect())
    }
}

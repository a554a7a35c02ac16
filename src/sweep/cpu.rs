//! The CPU backend: the fixed-step RK4 twin of the GPU kernel (`shaders/rk4.wgsl`), the
//! same observables, over all cores.

use super::batch::{
    Backend, BackendInfo, Batch, InstanceResult, InstanceSetup, Integration, OBS_INIT, Status,
    lyapunov_d0_um,
};
use crate::analysis::lyapunov::renormalise;
use crate::integrate::Rk4;
use crate::model::Real;
use crate::model::rhs::{DIVERGE_UM, NY, dof};
use crate::simulate::Precision;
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

/// Instances per CPU batch (a batch's results stay in memory until written).
const CPU_BATCH: usize = 4096;

impl Backend for CpuBackend {
    fn max_batch(&self, _integration: &Integration) -> usize {
        CPU_BATCH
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
        let results = self.pool.install(|| {
            batch
                .instances
                .par_iter()
                .map(|setup| {
                    let d0 = lyapunov_d0_um(precision);
                    let r = match precision {
                        Precision::F32 => integrate_instance::<f32>(setup, &batch.integration, d0),
                        Precision::F64 => integrate_instance::<f64>(setup, &batch.integration, d0),
                    };
                    done.fetch_add(steps, Ordering::Relaxed);
                    r
                })
                .collect()
        });
        progress(done.load(Ordering::Relaxed));
        Ok(results)
    }
}

/// None while every deviation is finite and within the bound, else the failure status
/// (shaders/rk4.wgsl `failure`: positions only; NaN or beyond 1e30·bound is non-finite).
fn failure<T: Real + Into<f64>>(y: &[T; NY], bound: f64) -> Option<Status> {
    let mut status = None;
    for v in &y[..NY / 2] {
        let v: f64 = (*v).into();
        if v.is_nan() || v.abs() > bound {
            if v.is_nan() || v.abs() > bound * 1e30 {
                return Some(Status::Nonfinite);
            }
            status = Some(Status::Diverged);
        }
    }
    status
}

/// Integrates one instance from its static equilibrium through the transient and sampled
/// revolutions, accumulating the observables exactly as the kernel does; with Lyapunov on,
/// a twin perturbed by `d0` µm in the disk x follows, renormalised every revolution.
pub fn integrate_instance<T: Real + Into<f64>>(
    setup: &InstanceSetup,
    integration: &Integration,
    d0: f64,
) -> InstanceResult {
    let rk4 = Rk4::new(setup.coeffs.cast::<T>(), setup.clock);
    let c = &rk4.coeffs;
    let n = integration.steps_per_rev;
    let every = integration.series_every();
    let mut y = [T::zero(); NY];
    let d0 = T::from_f64(d0);
    let mut z = y;
    z[dof::XRP] = d0;
    let t = T::from_f64;
    let [
        mut x_min,
        mut x_max,
        mut y_min,
        mut y_max,
        mut r_max,
        mut force_max,
    ] = OBS_INIT.map(t);
    let (delta, kr): (f64, f64) = (c.delta.into(), c.kr.into());
    let mut result = InstanceResult {
        status: Status::Ok,
        fail_rev: 0,
        fail_step: 0,
        x_min: 0.0,
        x_max: 0.0,
        y_min: 0.0,
        y_max: 0.0,
        r_max: 0.0,
        force_max: 0.0,
        contact_steps: 0,
        poincare: Vec::with_capacity(integration.sampled_revs as usize),
        series: Vec::with_capacity(integration.series_len()),
        lyap_growth: Vec::new(),
    };
    for rev in 0..integration.total_revs() {
        let sampling = rev >= integration.transient_revs;
        for step in 0..n {
            rk4.step(rev, step, &mut y);
            if integration.lyapunov {
                rk4.step(rev, step, &mut z);
            }
            if sampling {
                x_min = x_min.min(y[dof::XRP]);
                x_max = x_max.max(y[dof::XRP]);
                y_min = y_min.min(y[dof::YRP]);
                y_max = y_max.max(y[dof::YRP]);
                let gx = y[dof::XRP] - y[dof::XC] + c.rub_offset[0];
                let gy = y[dof::YRP] - y[dof::YC] + c.rub_offset[1];
                let r = (gx * gx + gy * gy).sqrt();
                r_max = r_max.max(r);
                if Into::<f64>::into(r) > delta && kr > 0.0 {
                    result.contact_steps += 1;
                    force_max = force_max.max(c.kr * (r - c.delta));
                }
                if every != 0 && (step + 1) % every == 0 {
                    result.series.push([y[dof::XRP].into(), y[dof::YRP].into()]);
                }
            }
        }
        // Checked once per revolution, as the kernel does.
        if let Some(status) = failure(&y, DIVERGE_UM) {
            result.status = status;
            result.fail_rev = rev;
            result.fail_step = n;
            let completed = rev.saturating_sub(integration.transient_revs) as usize;
            result
                .series
                .truncate(completed * integration.series_per_rev as usize);
            break;
        }
        if sampling {
            let w = NY / 2;
            result.poincare.push([
                y[dof::XRP].into(),
                y[dof::YRP].into(),
                y[w + dof::XRP].into(),
                y[w + dof::YRP].into(),
            ]);
        }
        if integration.lyapunov {
            let growth = renormalise(&y, &mut z, d0);
            if sampling {
                result.lyap_growth.push(growth);
            }
        }
    }
    result.x_min = x_min.into();
    result.x_max = x_max.into();
    result.y_min = y_min.into();
    result.y_max = y_max.into();
    result.r_max = r_max.into();
    result.force_max = force_max.into();
    result
}

//! The CPU backend: the fixed-step RK4 twin of the GPU kernel (`shaders/rk4.wgsl`), the
//! same observables, over all cores, with instances packed into SIMD lanes (the packing
//! never changes a result: each lane computes what the instance computes alone).

use super::batch::{
    Backend, BackendInfo, Batch, InstanceResult, InstanceSetup, Integration, StateRecord, Status,
};
use crate::analysis::lyapunov::{self, renormalise};
use crate::analysis::observe::{Extremes, RubContact, disk, rub_distance};
use crate::analysis::runup::BinAccumulator;
use crate::integrate::Rk4;
use crate::model::phase::{
    HalfSteps, RAD_PER_FIXED, Rotation, RotorTable, sincos_small, split_fixed, stage_phases_from,
};
use crate::model::ramp::{Drive, RampCoeffs};
use crate::model::real::Lanes;
use crate::model::rhs::{NY, dof, stator_force};
use crate::model::{Coeffs, Phase, PhaseClock, Real};
use crate::vocab::{DIVERGE_UM, Precision, failure};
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
        + (crate::sweep::batch::BIN_VALUES as u64) * integration.ramp_bins as u64
        + 2 * integration.series_len() as u64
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

/// Integrates one instance from its start (`setup.initial`, the static equilibrium unless
/// set) through the transient and sampled revolutions, accumulating the observables exactly
/// as the kernel does; with Lyapunov on, a twin perturbed by `d0` µm in the disk x follows,
/// renormalised every revolution.
pub fn integrate_instance<T: Lanes<Scalar = T>>(
    setup: &InstanceSetup,
    integration: &Integration,
    d0: f64,
) -> InstanceResult {
    integrate_lanes::<T>(&[setup], integration, d0).remove(0)
}

/// Most lanes a [`Lanes`] type may have here (`wide::f32x8` has 8).
const MAX_LANES: usize = 8;

/// [`integrate_instance`] for up to `L::LANES` instances at once, one per SIMD lane: each
/// lane computes bit for bit what `integrate_instance::<L::Scalar>` computes for it.
pub fn integrate_lanes<L: Lanes>(
    setups: &[&InstanceSetup],
    integration: &Integration,
    d0: f64,
) -> Vec<InstanceResult> {
    let lanes = setups.len();
    assert!((1..=L::LANES.min(MAX_LANES)).contains(&lanes));
    let coeffs: Vec<_> = setups.iter().map(|s| &s.coeffs).collect();
    let rk4 = Rk4::new(Coeffs::pack::<L>(&coeffs), setups[0].clock);
    let clocks = LaneClocks::<L>::new(setups);
    let n = integration.steps_per_rev;
    let every = integration.series_every();
    let lane_setup = |i: usize| setups[i.min(lanes - 1)];
    let mut y: [L; NY] =
        std::array::from_fn(|j| L::from_scalars(|i| L::Scalar::from_f64(lane_setup(i).initial[j])));
    let start = y;
    let mut z = y;
    z[dof::XRP] += L::from_f64(d0);
    let d0 = L::from_f64(d0);
    let mut observers: Vec<_> = setups
        .iter()
        .map(|s| Observer::<L::Scalar>::new(s, integration))
        .collect();
    // The extremes of every lane at once; the rub contact lane by lane.
    let mut extremes = Extremes::<L>::new();
    let lane_extremes = |e: &Extremes<L>, i: usize| e.map(|v| v.lane(i));
    // Lanes still integrating (a failed or finished lane stops recording; its arithmetic
    // runs on).
    let mut running = vec![true; lanes];
    let w = NY / 2;
    let totals: Vec<u32> = (0..lanes)
        .map(|i| setups[i].total_revs(integration))
        .collect();
    let ramp = integration.ramp_bins > 0;
    let ramp_coeffs = RampCoeffs::from_packed(&rk4.coeffs.ramp);
    let half_angle = L::from_f64(std::f64::consts::PI / n as f64);
    let mut bins: Vec<BinAccumulator<L::Scalar>> = (0..lanes)
        .map(|i| {
            let starts = setups[i]
                .ramp
                .as_ref()
                .map_or(&[][..], |r| &r.bin_starts[..]);
            BinAccumulator::new(starts)
        })
        .collect();
    for rev in 0..totals.iter().copied().max().unwrap_or(0) {
        let sampling = rev >= integration.transient_revs;
        let driven = ramp && sampling;
        for (i, b) in bins.iter_mut().enumerate() {
            if driven && running[i] {
                b.enter(rev - integration.transient_revs);
            }
        }
        for step in 0..n {
            let phases = clocks.stage_phases(rev, step);
            // The half steps since the ramp began (shaders/rk4.wgsl `rk4_step`).
            let drives: Option<[Drive<L>; 3]> = driven.then(|| {
                let half = ((rev - integration.transient_revs) * n + step) * 2;
                std::array::from_fn(|s| {
                    let phi = L::from_f64((half + s as u32) as f64) * half_angle;
                    Drive::at(&ramp_coeffs, phi, phases[s].rotor_cos, phases[s].rotor_sin)
                })
            });
            if let Some(drives) = &drives {
                rk4.advance_ramp(&phases, drives, &mut y);
                // The twin under the same drive (the kernel's `rk4_step` drives both).
                if integration.lyapunov {
                    rk4.advance_ramp(&phases, drives, &mut z);
                }
            } else {
                rk4.advance(&phases, &mut y);
                if integration.lyapunov {
                    rk4.advance(&phases, &mut z);
                }
            }
            if sampling {
                let (x, yd) = disk(&y);
                let r = rub_distance(&rk4.coeffs, &y);
                extremes.record(x, yd, r);
                // The stator's scaled acceleration at a series sample (stator_force; the
                // forces see the velocities at the step end's rate k under a ramp).
                let casing = (integration.casing && every != 0 && (step + 1).is_multiple_of(every))
                    .then(|| {
                        // The step end's drive (its last stage).
                        let rate = drives.as_ref().map_or(L::from_f64(1.0), |d| d[2].k);
                        let (fx, fy) = stator_force(&rk4.coeffs, &y, rate);
                        let inv = rk4.coeffs.inv_mass[7];
                        (fx * inv, fy * inv)
                    });
                for (i, obs) in observers.iter_mut().enumerate() {
                    if running[i] {
                        let a = casing.map(|(ax, ay)| [ax.lane(i), ay.lane(i)]);
                        obs.observe(r.lane(i), || [x.lane(i), yd.lane(i)], a, step);
                        if driven {
                            let (c, s) = (phases[2].rotor_cos.lane(i), phases[2].rotor_sin.lane(i));
                            bins[i].record(
                                x.lane(i),
                                yd.lane(i),
                                r.lane(i),
                                c,
                                s,
                                obs.delta,
                                obs.kr,
                            );
                        }
                    }
                }
            }
        }
        // Checked once per revolution, as the kernel does.
        for (i, obs) in observers.iter_mut().enumerate() {
            if !running[i] {
                continue;
            }
            if let Some(status) = failure(y[..w].iter().map(|v| v.lane(i).into()), DIVERGE_UM) {
                obs.fail(status, rev, lane_extremes(&extremes, i), integration);
                obs.end = Some((y.map(|v| v.lane(i).into()), rev + 1));
                running[i] = false;
            } else if rev + 1 == totals[i] && totals[i] < integration.total_revs() {
                // A shorter ramp than the batch's longest: done, its extremes kept.
                obs.frozen = Some(lane_extremes(&extremes, i));
                obs.end = Some((y.map(|v| v.lane(i).into()), rev + 1));
                running[i] = false;
            } else if sampling && !ramp {
                let disk = [dof::XRP, dof::YRP, w + dof::XRP, w + dof::YRP];
                obs.result.poincare.push(disk.map(|j| y[j].lane(i).into()));
            }
        }
        if integration.lyapunov {
            let growth = renormalise(&y, &mut z, d0);
            for (i, obs) in observers.iter_mut().enumerate() {
                if running[i] && sampling {
                    obs.result.lyap_growth.push(growth.lane(i).into());
                }
            }
        }
        if !running.contains(&true) {
            break;
        }
    }
    let total = integration.total_revs();
    observers
        .into_iter()
        .enumerate()
        .map(|(i, mut obs)| {
            if integration.states {
                let clock = &lane_setup(i).clock;
                let (end, revs) = obs
                    .end
                    .take()
                    .unwrap_or_else(|| (y.map(|v| v.lane(i).into()), total.min(totals[i])));
                obs.result.start = Some(Box::new(StateRecord {
                    start: start.map(|v| v.lane(i).into()),
                    start_cage: clock.cage0,
                    end,
                    end_cage: clock.cage_fixed(revs, 0),
                }));
            }
            obs.result.bins = bins[i].values();
            obs.finish(lane_extremes(&extremes, i))
        })
        .collect()
}

/// The phase clocks of a pack of lanes: each lane's stage phases exactly as [`Rk4::step`]
/// computes them for that instance alone, with the polynomials evaluated across lanes.
struct LaneClocks<L: Lanes> {
    clocks: Vec<PhaseClock>,
    rotor: RotorTable<L>,
    half: HalfSteps<L>,
}

impl<L: Lanes> LaneClocks<L> {
    fn new(setups: &[&InstanceSetup]) -> Self {
        let clocks: Vec<PhaseClock> = (0..L::LANES)
            .map(|i| setups[i.min(setups.len() - 1)].clock)
            .collect();
        let halves: Vec<HalfSteps<L::Scalar>> = clocks.iter().map(|c| c.half_steps()).collect();
        let lanes =
            |f: &dyn Fn(&HalfSteps<L::Scalar>) -> L::Scalar| L::from_scalars(|i| f(&halves[i]));
        LaneClocks {
            rotor: RotorTable::new(clocks[0].steps_per_rev).cast(),
            half: HalfSteps {
                // The rotor turns by π/N in every lane; the cage rate is each lane's own.
                rotor: clocks[0].half_steps().rotor,
                cage: Rotation {
                    cos: lanes(&|h| h.cage.cos),
                    sin: lanes(&|h| h.cage.sin),
                },
            },
            clocks,
        }
    }

    /// PhaseClock::stage_phases, lane by lane.
    #[inline(always)]
    fn stage_phases(&self, rev: u32, step: u32) -> [Phase<L>; 3] {
        let mut split = [(0u32, 0i32); MAX_LANES];
        for (s, clock) in split.iter_mut().zip(&self.clocks) {
            *s = split_fixed(clock.cage_fixed(rev, 2 * step));
        }
        let residual = L::from_scalars(|i| L::Scalar::from_f64(split[i].1 as f64));
        let (c, s) = sincos_small(residual * L::from_f64(RAD_PER_FIXED));
        // sincos_quadrant's (c, s), (−s, c), (−c, −s), (s, −c): a swap, then exact signs.
        let swap = |i: usize| split[i].0 & 1 == 1;
        let sign = |negate: &dyn Fn(u32) -> bool| {
            L::from_scalars(|i| {
                L::Scalar::from_f64(if negate(split[i].0 & 3) { -1.0 } else { 1.0 })
            })
        };
        let c0 = L::choose(s, c, swap) * sign(&|q| q == 1 || q == 2);
        let s0 = L::choose(c, s, swap) * sign(&|q| q >= 2);
        stage_phases_from(&self.rotor, &self.half, step, (c0, s0))
    }
}

/// One instance's observables besides the extremes (those run across lanes), in its own
/// precision `T`, accumulated as the kernel accumulates them.
struct Observer<T> {
    contact: RubContact<T>,
    delta: T,
    kr: T,
    series_every: u32,
    /// The extremes as of the failure, once failed.
    frozen: Option<Extremes<T>>,
    /// The state where it failed, and the revolutions completed then.
    end: Option<([f64; NY], u32)>,
    result: InstanceResult,
}

impl<T: Real + PartialOrd + Into<f64>> Observer<T> {
    fn new(setup: &InstanceSetup, integration: &Integration) -> Self {
        Observer {
            contact: RubContact::new(),
            delta: T::from_f64(setup.coeffs.delta),
            kr: T::from_f64(setup.coeffs.kr),
            series_every: integration.series_every(),
            frozen: None,
            end: None,
            result: InstanceResult::start(integration),
        }
    }

    /// After step `step` of a sampled revolution: rub contact at distance `r` from the rub
    /// centre, the disk position `disk()` for the series, and with it the stator's scaled
    /// acceleration `casing` when the sweep records it.
    #[inline(always)]
    fn observe(&mut self, r: T, disk: impl Fn() -> [T; 2], casing: Option<[T; 2]>, step: u32) {
        self.contact.record(r, self.delta, self.kr);
        let every = self.series_every;
        if every != 0 && (step + 1).is_multiple_of(every) {
            self.result.series.push(disk().map(Into::into));
            if let Some(a) = casing {
                self.result.casing.push(a.map(Into::into));
            }
        }
    }

    /// The instance failed at the end of revolution `rev` with these extremes: keep the
    /// completed revolutions.
    fn fail(&mut self, status: Status, rev: u32, extremes: Extremes<T>, integration: &Integration) {
        self.frozen = Some(extremes);
        self.result.status = status;
        self.result.fail_rev = rev;
        self.result.fail_step = integration.steps_per_rev;
        let completed = rev.saturating_sub(integration.transient_revs) as usize;
        let kept = completed * integration.series_per_rev as usize;
        self.result.series.truncate(kept);
        self.result.casing.truncate(kept);
    }

    fn finish(mut self, extremes: Extremes<T>) -> InstanceResult {
        self.result.extremes = self.frozen.unwrap_or(extremes).map(Into::into);
        self.result.contact = RubContact {
            steps: self.contact.steps,
            force_max: self.contact.force_max.into(),
        };
        self.result
    }
}

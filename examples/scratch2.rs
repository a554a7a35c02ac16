use rotorsweep::model::*;
use rotorsweep::model::rhs::{Balls, rhs};
use rotorsweep::simulate::Precision;
use rotorsweep::sweep::*;
use rotorsweep::gpu::{GpuBackend, GpuContext, context::parse_backends};
fn main() {
    let p = Params::default();
    let eq = static_equilibrium(&p).unwrap();
    let integ = Integration { steps_per_rev: 128, transient_revs: 20, sampled_revs: 30, series_per_rev: 0 };
    let batch = Batch { instances: vec![InstanceSetup::new(&p, &eq, 1000.0, 128)], integration: integ, balls: Balls::new(p.nb) };
    let mut y = [0.0f64; 32]; y[0] = 3.0; y[1] = -2.0; y[16] = 0.5;
    let be = std::env::args().nth(1).unwrap();
    let ctx = GpuContext::open(parse_backends(Some(&be)).unwrap(), None, Precision::F32).unwrap();
    let mut g = GpuBackend::new(ctx, Precision::F32).unwrap();
    let out = g.probe_rhs(&batch, &[y], 3, 17).unwrap();
    let ph: Phase<f64> = batch.instances[0].clock.phase(&rotorsweep::model::phase::RotorTable::new(256), 3, 17);
    let mut dy = [0.0; 32];
    rhs(&batch.instances[0].coeffs, &ph, &y, &mut dy);
    for j in [0usize, 16, 17, 18, 20, 22, 30] { println!("{j}: gpu {:.6e} cpu {:.6e}", out[0][j], dy[j]); }
    let t = std::time::Instant::now(); let r = g.run_batch(&batch, &mut |_| {}).unwrap(); println!("run {:.3}s", t.elapsed().as_secs_f64());
    println!("{:?}", &r[0].poincare);
    println!("{} {} {} {} {} {:?} force {}", r[0].x_min, r[0].x_max, r[0].r_max, r[0].fail_rev, r[0].fail_step, r[0].status, r[0].force_max);
}
#[allow(dead_code)]
fn unused() {}

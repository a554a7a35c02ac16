use rotorsweep::model::*;
use rotorsweep::model::rhs::Balls;
use rotorsweep::simulate::Precision;
use rotorsweep::sweep::*;
use rotorsweep::gpu::{GpuBackend, GpuContext, context::parse_backends};
fn main() {
    let be = std::env::args().nth(1).unwrap();
    let n_inst: usize = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(4096);
    let prec = if std::env::args().nth(3).as_deref() == Some("f64") { Precision::F64 } else { Precision::F32 };
    let p = Params::default();
    let eq = static_equilibrium(&p).unwrap();
    let integ = Integration { steps_per_rev: 256, transient_revs: 20, sampled_revs: 30, series_per_rev: 0 };
    let speeds: Vec<f64> = (0..n_inst).map(|i| 500.0 + 2000.0 * i as f64 / n_inst as f64).collect();
    let batch = Batch { instances: speeds.iter().map(|&s| InstanceSetup::new(&p, &eq, s, 256)).collect(), integration: integ, balls: Balls::new(p.nb) };
    let ctx = GpuContext::open(parse_backends(Some(&be)).unwrap(), None, prec).unwrap();
    let mut g = GpuBackend::new(ctx, prec).unwrap();
    let small = Batch { instances: batch.instances[..1].to_vec(), ..batch.clone() };
    g.run_batch(&small, &mut |_| {}).unwrap();
    let t = std::time::Instant::now();
    let rg = g.run_batch(&batch, &mut |_| {}).unwrap();
    let tg = t.elapsed().as_secs_f64();
    println!("gpu {be} {:?} {:.3}s {:.3e} inst-steps/s p2p0 {}", prec, tg, (n_inst as f64 * integ.steps() as f64) / tg, rg[0].x_max - rg[0].x_min);
}

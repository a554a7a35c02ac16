use rotorsweep::model::*;
use rotorsweep::model::rhs::Balls;
use rotorsweep::simulate::Precision;
use rotorsweep::sweep::*;
use rotorsweep::sweep::cpu::CpuBackend;
use rotorsweep::gpu::{GpuBackend, GpuContext, context::parse_backends};
fn main() {
    let p = Params::default();
    let eq = static_equilibrium(&p).unwrap();
    let integ = Integration { steps_per_rev: 256, transient_revs: 20, sampled_revs: 30, series_per_rev: 0 };
    let n_inst: usize = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(8);
    let speeds: Vec<f64> = (0..n_inst).map(|i| 500.0 + 2000.0 * i as f64 / n_inst as f64).collect();
    let batch = Batch { instances: speeds.iter().map(|&s| InstanceSetup::new(&p, &eq, s, 256)).collect(), integration: integ, balls: Balls::new(p.nb) };
    let t = std::time::Instant::now();
    let mut cpu = CpuBackend::new(Precision::F32, None).unwrap();
    let rc = cpu.run_batch(&batch, &mut |_| {}).unwrap();
    let tc = t.elapsed().as_secs_f64();
    println!("cpu f32 {:.3}s {:.2e} inst-steps/s", tc, (n_inst as f64 * integ.steps() as f64) / tc);
    for be in ["vulkan", "gl"] {
        let ctx = GpuContext::open(parse_backends(Some(be)).unwrap(), None, Precision::F32).unwrap();
        println!("{} {}", ctx.adapter.name, ctx.adapter.backend);
        let mut g = GpuBackend::new(ctx, Precision::F32).unwrap();
        let small = Batch { instances: batch.instances[..1].to_vec(), ..batch.clone() };
        let t = std::time::Instant::now();
        g.run_batch(&small, &mut |_| {}).unwrap();
        println!("warm-up (compile) {:.3}s", t.elapsed().as_secs_f64());
        let t = std::time::Instant::now();
        let rg = g.run_batch(&batch, &mut |_| {}).unwrap();
        let tg = t.elapsed().as_secs_f64();
        println!("gpu {be} {:.3}s {:.2e} inst-steps/s", tg, (n_inst as f64 * integ.steps() as f64) / tg);
        for (i, (a, b)) in rc.iter().zip(&rg).enumerate().take(8) {
            println!("  {i}: cpu p2p {:.6} {:.6} gpu {:.6} {:.6} status {:?} {:?} contact {} {}", a.x_max-a.x_min, a.y_max-a.y_min, b.x_max-b.x_min, b.y_max-b.y_min, a.status, b.status, a.contact_steps, b.contact_steps);
        }
    }
}
#[allow(dead_code)]
fn probe() {}

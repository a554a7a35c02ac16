//! Instance-steps per second of the full model on every backend available, the same
//! instances side by side in one run: `cargo bench --bench throughput`.
//!
//! One line per backend: `throughput backend=<gpu-vulkan|gpu-gl|cpu> precision=<f32|f64>
//! instances=<n> steps=<s> inst_steps_per_s=<x>`. `ROTORSWEEP_BENCH_INSTANCES` sets the
//! instance count (default 4096; a large GPU wants 10^5 or more);
//! `ROTORSWEEP_BENCH_TRANSIENT_REVS` and `ROTORSWEEP_BENCH_SAMPLED_REVS` the revolutions
//! (default 4 + 4, at 256 steps per revolution).

use rotorsweep::gpu::GpuBackend;
use rotorsweep::gpu::context::{GpuContext, parse_backends};
use rotorsweep::model::rhs::Balls;
use rotorsweep::model::{Params, static_equilibrium};
use rotorsweep::simulate::Precision;
use rotorsweep::sweep::cpu::CpuBackend;
use rotorsweep::sweep::{Backend, Batch, InstanceSetup, Integration};
use std::time::Instant;

fn instances(count: usize, steps_per_rev: u32) -> Vec<InstanceSetup> {
    // speed 500–2500 rad/s × kt {2.5e6, 2.5e7} × kr {0, 2.5e7, 1.25e8}: with and without rub.
    let structures: Vec<(f64, f64)> = [2.5e6, 2.5e7]
        .iter()
        .flat_map(|&kt| [0.0, 2.5e7, 1.25e8].map(|kr| (kt, kr)))
        .collect();
    let equilibria: Vec<_> = structures
        .iter()
        .map(|&(kt, kr)| {
            let mut p = Params::default();
            p.set_f64("kt", kt).unwrap();
            p.kr = kr;
            let eq = static_equilibrium(&p).unwrap();
            (p, eq)
        })
        .collect();
    (0..count)
        .map(|i| {
            let (p, eq) = &equilibria[i % equilibria.len()];
            let speed = 500.0
                + 2000.0 * (i / equilibria.len()) as f64 / (count / equilibria.len()).max(1) as f64;
            InstanceSetup::new(p, eq, speed, steps_per_rev)
        })
        .collect()
}

fn measure(name: &str, precision: Precision, backend: &mut dyn Backend, batch: &Batch) {
    // Warm up: pipeline compilation and first-touch allocation are not throughput.
    let warm = Batch {
        instances: batch.instances[..batch.instances.len().min(64)].to_vec(),
        integration: Integration {
            transient_revs: 0,
            sampled_revs: 1,
            ..batch.integration
        },
        ..batch.clone()
    };
    backend.run_batch(&warm, &mut |_| {}).expect("warm-up");
    let start = Instant::now();
    let results = backend.run_batch(batch, &mut |_| {}).expect("bench batch");
    let seconds = start.elapsed().as_secs_f64();
    assert_eq!(results.len(), batch.instances.len());
    let steps = batch.integration.steps();
    let n = batch.instances.len();
    println!(
        "throughput backend={name} precision={} instances={n} steps={steps} inst_steps_per_s={:.4e}",
        match precision {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        },
        (n as u64 * steps) as f64 / seconds
    );
}

/// The value of environment variable `name`, or `default` when unset or unparsable.
fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let count: usize = env_or("ROTORSWEEP_BENCH_INSTANCES", 4096);
    let integration = Integration {
        steps_per_rev: 256,
        transient_revs: env_or("ROTORSWEEP_BENCH_TRANSIENT_REVS", 4),
        sampled_revs: env_or("ROTORSWEEP_BENCH_SAMPLED_REVS", 4),
        series_per_rev: 0,
        lyapunov: false,
    };
    let batch = Batch {
        instances: instances(count, integration.steps_per_rev),
        integration,
        balls: Balls::new(8),
    };
    for api in ["vulkan", "gl", "metal", "dx12"] {
        for precision in [Precision::F32, Precision::F64] {
            let backends = parse_backends(Some(api)).unwrap();
            let Ok(ctx) = GpuContext::open(backends, None, precision) else {
                continue;
            };
            eprintln!(
                "# {api}: {} ({}, {})",
                ctx.adapter.name, ctx.adapter.device_type, ctx.adapter.driver_info
            );
            let mut gpu = GpuBackend::new(ctx, precision).expect("kernels");
            let name = gpu.name();
            measure(&name, precision, &mut gpu, &batch);
        }
    }
    for precision in [Precision::F32, Precision::F64] {
        let mut cpu = CpuBackend::new(precision, None).expect("thread pool");
        eprintln!("# cpu: {} threads", cpu.info().threads.unwrap_or(0));
        measure("cpu", precision, &mut cpu, &batch);
    }
}

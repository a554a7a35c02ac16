//! Instance-steps per second of the full model on every backend available, the same
//! instances side by side in one run: `cargo bench --bench throughput`.
//!
//! One line per backend: `throughput backend=<gpu-vulkan|gpu-gl|cpu> precision=<f32|f64>
//! instances=<n> … inst_steps_per_s=<x>`, measured by `rotorsweep::bench::measure` (the
//! workload of `rotorsweep bench` and `scripts/gpu-bench.sh`). `ROTORSWEEP_BENCH_INSTANCES`
//! sets the instance count (default 4096; a large GPU wants 10^5 or more);
//! `ROTORSWEEP_BENCH_TRANSIENT_REVS` and `ROTORSWEEP_BENCH_SAMPLED_REVS` the revolutions
//! (default 4 + 4, at 256 steps per revolution). On every backend also the same instances of
//! models/chen2010.toml through the model-file path (`backend=cpu-model-chen2010`,
//! `gpu-vulkan-model-chen2010`, …: on the GPU its generated kernel) and the Jeffcott example
//! of docs/model-file.md (`backend=…-model-jeffcott`).

use rotorsweep::bench::{Measurement, ModelWorkload, integration, measure, measure_model_file};
use rotorsweep::gpu::GpuBackend;
use rotorsweep::gpu::context::{GpuContext, parse_backends};
use rotorsweep::sweep::Backend;
use rotorsweep::sweep::cpu::CpuBackend;
use rotorsweep::vocab::Precision;

/// The value of environment variable `name`, or `default` when unset or unparsable.
fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn print(m: &Measurement) {
    rotorsweep::show!(
        "throughput backend={} precision={} instances={} steps={} inst_steps_per_s={:.4e}",
        m.backend,
        m.precision,
        m.instances,
        m.steps_per_instance,
        m.inst_steps_per_s
    );
}

fn main() {
    let count: usize = env_or("ROTORSWEEP_BENCH_INSTANCES", 4096);
    let integ = integration(
        env_or("ROTORSWEEP_BENCH_TRANSIENT_REVS", 4),
        env_or("ROTORSWEEP_BENCH_SAMPLED_REVS", 4),
    );
    // On every backend: the hand-written model, the same instances of the paper's rotor as a
    // model file, and the Jeffcott example (2 coordinates) across its own speeds with and
    // without its rub engaged, side by side.
    let chen = rotorsweep::rotor::file::load("models/chen2010.toml".as_ref()).expect("model");
    let jeffcott_text = std::fs::read_to_string("docs/model-file.md").expect("docs");
    let jeffcott_text = jeffcott_text.split("```toml\n").nth(1).expect("example");
    let jeffcott = rotorsweep::rotor::file::parse(jeffcott_text.split("```").next().unwrap())
        .expect("the Jeffcott example");
    let workloads = [
        ModelWorkload::paper(&chen).expect("chen2010"),
        ModelWorkload::new(
            "jeffcott",
            &jeffcott,
            &[&[("rub.kr", 0.0)], &[("rub.kr", 5.0e6)]],
            (150.0, 600.0),
        )
        .expect("jeffcott"),
    ];
    for api in ["vulkan", "gl", "metal", "dx12"] {
        for precision in [Precision::F32, Precision::F64] {
            let backends = parse_backends(Some(api)).unwrap();
            let Ok(ctx) = GpuContext::open(backends, None, precision) else {
                continue;
            };
            rotorsweep::say!(
                "# {api}: {} ({}, {})",
                ctx.adapter.name,
                ctx.adapter.device_type,
                ctx.adapter.driver_info
            );
            let mut gpu = GpuBackend::new(ctx, precision).expect("kernels");
            print(&measure(&mut gpu, count, integ).expect("bench"));
            for w in &workloads {
                print(&measure_model_file(&mut gpu, w, count, integ).expect("bench"));
            }
        }
    }
    for precision in [Precision::F32, Precision::F64] {
        let mut cpu = CpuBackend::new(precision, None).expect("thread pool");
        rotorsweep::say!("# cpu: {} threads", cpu.info().threads.unwrap_or(0));
        print(&measure(&mut cpu, count, integ).expect("bench"));
        for w in &workloads {
            print(&measure_model_file(&mut cpu, w, count, integ).expect("bench"));
        }
    }
}

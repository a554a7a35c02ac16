//! CPU throughput of the model: right-hand-side evaluations and RK4 steps per second on one
//! core, f32 and f64, and the 4-second 300 rpm RKF45 reference run.
//!
//! `cargo bench --bench cpu`. Prints one line per measurement:
//! `cpu_bench what=<rhs|rk4_step|rkf45_300rpm> precision=<f32|f64> per_s=<x>`, and the RK4
//! steps of a model file's run (`instance::model_file::twin`, one instance) beside the
//! hand-written model's: `cpu_bench what=model_file_rk4_step model=<chen2010|jeffcott>
//! precision=<f32|f64> per_s=<x>`.

use rotorsweep::integrate::Rk4;
use rotorsweep::integrate::rkf45::Rkf45Options;
use rotorsweep::model::deviation_coeffs;
use rotorsweep::model::rhs::rhs;
use rotorsweep::model::{NY, Params, PhaseClock, Real, static_equilibrium};
use rotorsweep::simulate::{Method, RunConfig, simulate};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// Runs `f` repeatedly for about `budget`, returns calls per second (best of 3 rounds).
fn rate(budget: Duration, mut f: impl FnMut() -> u64) -> f64 {
    let mut best = 0.0f64;
    for _ in 0..3 {
        let start = Instant::now();
        let mut work = 0u64;
        while start.elapsed() < budget / 3 {
            work += f();
        }
        best = best.max(work as f64 / start.elapsed().as_secs_f64());
    }
    best
}

fn bench_precision<T: Real>(name: &str) {
    bench_lanes::<T>(name, 1);
}

/// `lanes` instances per value of T (SIMD types hold several).
fn bench_lanes<T: Real>(name: &str, lanes: u64) {
    let p = Params::default();
    let speed = 1000.0;
    let eq = static_equilibrium(&p).expect("equilibrium");
    let coeffs = deviation_coeffs(&p, &eq, speed).cast::<T>();
    let clock = PhaseClock::new(&p, 512);
    let mut y = [T::zero(); NY];
    y[0] = T::from_f64(3.0);
    y[1] = T::from_f64(-2.0);
    let phase = clock.phase::<T>(
        &rotorsweep::model::phase::RotorTable::new(512).cast(),
        3,
        17,
    );
    let mut dy = [T::zero(); NY];
    let rhs_rate = rate(Duration::from_secs(2), || {
        for _ in 0..1000 {
            rhs(&coeffs, &phase, black_box(&y), &mut dy);
            black_box(&dy);
        }
        1000
    });
    rotorsweep::show!(
        "cpu_bench what=rhs precision={name} per_s={:.4e}",
        rhs_rate * lanes as f64
    );
    let rk4 = Rk4::new(coeffs, clock);
    let mut state = y;
    let mut rev = 0u32;
    let step_rate = rate(Duration::from_secs(2), || {
        for step in 0..512 {
            rk4.step(rev, step, &mut state);
        }
        rev += 1;
        black_box(&state);
        512
    });
    rotorsweep::show!(
        "cpu_bench what=rk4_step precision={name} per_s={:.4e}",
        step_rate * lanes as f64
    );
}

/// RK4 instance-steps per second of a model file's run from its statics at 1000 rad/s, one
/// instance per lane.
fn bench_model_file<L: rotorsweep::model::real::Lanes>(model: &str, text: &str, name: &str) {
    let rotor = rotorsweep::rotor::file::parse(text).expect("the model file");
    let pack = vec![(&rotor, 1000.0); L::LANES];
    let (revs, steps) = (50, 512);
    let per_s = rate(Duration::from_secs(2), || {
        let runs = rotorsweep::instance::model_file::twin_lanes::<L>(&pack, revs, steps, 1)
            .expect("a run");
        black_box(&runs);
        u64::from(revs * steps) * L::LANES as u64
    });
    rotorsweep::show!(
        "cpu_bench what=model_file_rk4_step model={model} precision={name} per_s={per_s:.4e}"
    );
}

fn main() {
    let chen = std::fs::read_to_string("models/chen2010.toml").expect("models/chen2010.toml");
    let doc = std::fs::read_to_string("docs/model-file.md").expect("docs/model-file.md");
    let jeffcott = doc
        .split("```toml\n")
        .nth(1)
        .and_then(|b| b.split("```").next());
    let jeffcott = jeffcott.expect("the documented example");
    for (model, text) in [("chen2010", chen.as_str()), ("jeffcott", jeffcott)] {
        bench_model_file::<f64>(model, text, "f64");
        bench_model_file::<f32>(model, text, "f32");
        bench_model_file::<wide::f64x4>(model, text, "f64x4");
        bench_model_file::<wide::f32x8>(model, text, "f32x8");
    }
    bench_precision::<f64>("f64");
    bench_precision::<f32>("f32");
    // One instance per SIMD lane (instance-steps per second).
    bench_lanes::<wide::f64x4>("f64x4", 4);
    bench_lanes::<wide::f32x8>("f32x8", 8);
    let config = RunConfig {
        speed: 300.0 * std::f64::consts::TAU / 60.0,
        t_end: 4.0,
        steady_from: 1.0,
        method: Method::Rkf45(Rkf45Options::default()),
        samples_per_rev: 128,
    };
    let p = Params::default();
    let start = Instant::now();
    let run = simulate(&p, &config).expect("run");
    let seconds = start.elapsed().as_secs_f64();
    rotorsweep::show!(
        "cpu_bench what=rkf45_300rpm precision=f64 seconds={seconds:.3} status={:?}",
        run.status
    );
}

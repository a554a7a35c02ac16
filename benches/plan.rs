//! How long planning a 10⁶-instance grid takes: the spec validated and the RK4 stability
//! guard checked at every structure's slowest speed (one eigen-analysis per structure, on
//! all cores), before anything runs.
//!
//! Also 10⁶ random starts planned and drawn (`[initial] samples = 1000000`).
//!
//! `cargo bench --bench plan`. Prints one line per grid:
//! `plan_bench grid=<name> instances=<n> structures=<k> seconds=<best of 3>`.

use rotorsweep::plan::{Plan, SweepSpec};
use std::time::Instant;

fn bench(name: &str, axes: &str, structures: usize) {
    let text = format!("[axes]\n{axes}\n[integration]\nsteps_per_rev = 256\n");
    let mut best = f64::INFINITY;
    let mut count = 0;
    for _ in 0..3 {
        let spec: SweepSpec = toml::from_str(&text).expect("a valid spec");
        let start = Instant::now();
        let plan = Plan::new(spec).expect("the grid passes the guard");
        best = best.min(start.elapsed().as_secs_f64());
        count = plan.count;
    }
    rotorsweep::show!(
        "plan_bench grid={name} instances={count} structures={structures} seconds={best:.3}"
    );
}

/// Planning 10⁶ random starts at one parameter point and drawing every one of them (each
/// start is drawn where its instance is set up; drawing is O(1) a start).
fn bench_starts() {
    let text = "[axes]\nspeed = [1200.0]\n[initial]\nsamples = 1000000\n[integration]\nsteps_per_rev = 256\n";
    let mut best = f64::INFINITY;
    let mut count = 0;
    let mut sum = 0.0;
    for _ in 0..3 {
        let spec: SweepSpec = toml::from_str(text).expect("a valid spec");
        let start = Instant::now();
        let plan = Plan::new(spec).expect("the grid passes the guard");
        sum = (0..plan.count)
            .map(|g| plan.start_offset(g)[0])
            .sum::<f64>();
        best = best.min(start.elapsed().as_secs_f64());
        count = plan.count;
    }
    rotorsweep::show!(
        "plan_bench grid=random_starts instances={count} structures=1 seconds={best:.3} (mean x0 {:.3} µm)",
        sum / count as f64
    );
}

fn main() {
    bench_starts();
    // One structure: kr changes no static equilibrium (docs/model.md §4).
    bench(
        "speed_x_kr",
        "speed = { start = 500.0, stop = 3000.0, num = 1000 }\nkr = { start = 1e6, stop = 1.25e8, num = 1000 }",
        1,
    );
    // A thousand structures: every kt has its own equilibrium and modes.
    bench(
        "speed_x_kt",
        "speed = { start = 500.0, stop = 3000.0, num = 1000 }\nkt = { start = 2.5e6, stop = 2.5e8, num = 1000, scale = \"log\" }",
        1000,
    );
}

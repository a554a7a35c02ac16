//! Coexisting attractors and hysteresis: initial-condition sweeps, the grouping into
//! attractors, continuation with its carried state, on the CPU and the GPU.

use crate::common::{path_str, rotorsweep, stderr, sweep, tempdir, write_file};
use rotorsweep::instance::InstanceSetup;
use rotorsweep::instance::setup::carry;
use rotorsweep::instance::twin::integrate_instance;
use rotorsweep::results::Results;
use std::collections::HashMap;
use std::fs;
use std::path::Path;

/// Fig. 7's neighbourhood with the printed friction sign: at 1047.6 rad/s and kr 6.77e7 a
/// torus and a chaotic attractor coexist (README, Multistability); at 1500 rad/s one P1.
const SAMPLES: &str = r#"
preset = "paper_literal_friction"
[axes]
speed = [1047.6, 1500.0]
kr = [6.77e7]
kt = [2.5e7]
[initial]
samples = 8
seed = 1
[integration]
steps_per_rev = 256
transient_revs = 100
sampled_revs = 150
[outputs]
lyapunov = true
plots = false
"#;

const CONTINUATION: &str = r#"
preset = "fig6e"
[axes]
speed = { start = 1200.0, stop = 1600.0, num = 5 }
[continuation]
axis = "speed"
direction = "both"
[integration]
steps_per_rev = 256
transient_revs = 40
sampled_revs = 40
[outputs]
plots = false
"#;

fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn random_starts_find_the_coexisting_attractors_and_their_basins() {
    let dir = tempdir();
    let out = sweep(dir.path(), "samples", SAMPLES, &["--backend", "cpu"]);
    let (h, rows) = table(&out.join("instances.csv"));
    assert_eq!(rows.len(), 16);
    for name in ["x0_um", "y0_um", "vx0_mm_s", "vy0_mm_s", "attractor"] {
        col(&h, name);
    }
    // The offsets are the seeded box of [initial]: within ±100 µm, ±200 mm/s.
    for r in &rows {
        let x0: f64 = r[col(&h, "x0_um")].parse().unwrap();
        let vx0: f64 = r[col(&h, "vx0_mm_s")].parse().unwrap();
        assert!(x0.abs() <= 100.0 && vx0.abs() <= 200.0 * 1.0001);
    }
    let (ah, attractors) = table(&out.join("attractors.csv"));
    assert_eq!(
        ah[ah.len() - 9..].join(","),
        "attractor,count,fraction,class,p2p_x_um,p2p_y_um,lyapunov_per_rev,representative,kind"
    );
    // Fractions sum to 1 at every point; counts match the instances' attractor column;
    // every representative is an instance of its point on its attractor.
    let mut sums: HashMap<String, f64> = HashMap::new();
    for a in &attractors {
        *sums.entry(a[0].clone()).or_default() += a[col(&ah, "fraction")].parse::<f64>().unwrap();
        let rep: usize = a[col(&ah, "representative")].parse().unwrap();
        assert_eq!(rows[rep][col(&h, "speed_rad_s")], a[0]);
        assert_eq!(rows[rep][col(&h, "attractor")], a[col(&ah, "attractor")]);
        let count = rows
            .iter()
            .filter(|r| {
                r[col(&h, "speed_rad_s")] == a[0]
                    && r[col(&h, "attractor")] == a[col(&ah, "attractor")]
            })
            .count();
        assert_eq!(count.to_string(), a[col(&ah, "count")]);
    }
    for (point, sum) in &sums {
        assert!(
            (sum - 1.0).abs() < 1e-12,
            "fractions at {point} sum to {sum}"
        );
    }
    let at = |speed: &str| {
        attractors
            .iter()
            .filter(|a| a[0] == speed)
            .collect::<Vec<_>>()
    };
    // Two attractors at 1047.6 rad/s: one regular, one chaotic; one P1 at 1500.
    let low = at("1047.6");
    assert_eq!(low.len(), 2, "{low:?}");
    let classes: Vec<&str> = low.iter().map(|a| a[col(&ah, "class")].as_str()).collect();
    assert!(
        classes.contains(&"chaotic") && classes.iter().any(|c| *c != "chaotic"),
        "{classes:?}"
    );
    assert_eq!(at("1500").len(), 1);
    assert_eq!(at("1500")[0][col(&ah, "class")], "P1");
    // The figures of starts.
    for kind in ["basins", "fractions", "bifurcation"] {
        let o = rotorsweep(&["plot", path_str(&out), "--kind", kind]);
        assert!(o.status.success(), "{kind}: {}", stderr(&o));
    }
    let plots: Vec<String> = fs::read_dir(out.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    for stem in [
        "basins_speed=1047p6.png",
        "fractions.png",
        "bifurcation.png",
    ] {
        assert!(plots.iter().any(|p| p == stem), "{stem} not in {plots:?}");
    }
    // Every start is recorded: the sweep re-run from it on the CPU twin gives the row.
    let results = Results::open(&out).unwrap();
    for g in [0usize, 5, 12] {
        let (state, cage) = results.start_of(g).unwrap();
        let plan = &results.plan;
        let fresh = InstanceSetup::of_plan(plan, g as u64).unwrap();
        assert_eq!(fresh.clock.cage0, cage);
        let again = InstanceSetup { ..fresh }.with_start(state, cage);
        let r = integrate_instance::<f32>(&again, &plan.integration, 1e-2);
        let p2p: f64 = rows[g][col(&h, "p2p_x_um")].parse().unwrap();
        assert_eq!(r.p2p().0, p2p, "instance {g}");
    }
}

#[test]
fn verify_confirms_the_attractors_from_the_recorded_starts() {
    let dir = tempdir();
    let out = sweep(
        dir.path(),
        "samples",
        &SAMPLES.replace("speed = [1047.6, 1500.0]", "speed = [1500.0]"),
        &["--backend", "cpu"],
    );
    let o = rotorsweep(&["verify", path_str(&out), "--samples", "8"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("verify.json")).unwrap()).unwrap();
    for check in report["checks"].as_array().unwrap() {
        let attractor = check["comparisons"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["what"].as_str().unwrap().starts_with("attractor"))
            .expect("the grouping is checked");
        assert_eq!(attractor["ok"], true);
    }
}

#[test]
fn a_continuation_carries_its_state_from_value_to_value() {
    let dir = tempdir();
    let out = sweep(dir.path(), "cont", CONTINUATION, &["--backend", "cpu"]);
    let results = Results::open(&out).unwrap();
    let plan = &results.plan;
    let (h, rows) = table(&out.join("instances.csv"));
    assert!(rows.iter().any(|r| r[col(&h, "branch")] == "up"));
    assert!(rows.iter().any(|r| r[col(&h, "branch")] == "down"));
    let (hh, _) = table(&out.join("hysteresis.csv"));
    assert_eq!(
        hh.join(","),
        "from,to,up_p2p_x_um,down_p2p_x_um,up_class,down_class"
    );
    for chain in plan.chains() {
        // The first value starts from the static equilibrium.
        let (first, _) = results.start_of(chain[0] as usize).unwrap();
        assert!(first.iter().all(|&v| v == 0.0));
        for pair in chain.windows(2) {
            let (prev, next) = (pair[0] as usize, pair[1] as usize);
            // The previous value re-run from its recorded start ends where the next one
            // starts (all 32 states and the cage phase), in the next one's deviation form…
            let (state, cage) = results.start_of(prev).unwrap();
            let s = InstanceSetup::of_plan(plan, prev as u64)
                .unwrap()
                .with_start(state, cage);
            let r = integrate_instance::<f32>(&s, &plan.integration, 1e-2);
            let end = r.start.as_deref().unwrap();
            let (p_prev, speed_prev) = plan.instance(prev as u64);
            let (p_next, speed_next) = plan.instance(next as u64);
            let q_prev = plan.equilibrium(prev as u64, &p_prev).unwrap().q;
            let q_next = plan.equilibrium(next as u64, &p_next).unwrap().q;
            let (carried, carried_cage) = carry(end, (&q_prev, speed_prev), (&q_next, speed_next));
            let (recorded, recorded_cage) = results.start_of(next).unwrap();
            assert_eq!(recorded_cage, carried_cage);
            for j in 0..carried.len() {
                assert_eq!(
                    recorded[j], carried[j] as f32 as f64,
                    "state {j} of instance {next}"
                );
            }
            // …and a fresh run from that carried state is the continuation's value.
            let fresh = InstanceSetup::of_plan(plan, next as u64)
                .unwrap()
                .with_start(carried, carried_cage);
            let again = integrate_instance::<f32>(&fresh, &plan.integration, 1e-2);
            let p2p: f64 = rows[next][col(&h, "p2p_x_um")].parse().unwrap();
            assert_eq!(again.p2p().0, p2p, "instance {next}");
        }
    }
}

#[test]
fn both_branches_agree_on_the_gpu_and_the_cpu() {
    let dir = tempdir();
    let cpu = sweep(dir.path(), "cpu", CONTINUATION, &["--backend", "cpu"]);
    let (h, cpu_rows) = table(&cpu.join("instances.csv"));
    let apis: Vec<String> = std::env::var("ROTORSWEEP_REQUIRE_GPU")
        .map(|v| {
            v.split(',')
                .filter(|s| !s.is_empty())
                .map(String::from)
                .collect()
        })
        .unwrap_or_default();
    assert!(
        !apis.is_empty() || std::env::var("ROTORSWEEP_REQUIRE_GPU").is_err(),
        "GPU APIs required"
    );
    for api in apis {
        let gpu = sweep(
            dir.path(),
            &format!("gpu-{api}"),
            CONTINUATION,
            &["--backend", "gpu", "--gpu-backend", &api],
        );
        let (_, gpu_rows) = table(&gpu.join("instances.csv"));
        for (a, b) in cpu_rows.iter().zip(&gpu_rows) {
            assert_eq!(a[col(&h, "branch")], b[col(&h, "branch")]);
            let (x, y): (f64, f64) = (
                a[col(&h, "p2p_x_um")].parse().unwrap(),
                b[col(&h, "p2p_x_um")].parse().unwrap(),
            );
            // Regular responses of the same chain: f32 rounding apart (rounding differs
            // between adapters, docs/model.md §8.3), far inside the grouping tolerance.
            assert!(
                (x - y).abs() <= 1e-3 * x,
                "{api}, instance {}: {x} against {y}",
                a[0]
            );
        }
        // The same jumps: intervals and classes (the p2p values differ by rounding).
        let jumps = |d: &Path| {
            let (_, rows) = table(&d.join("hysteresis.csv"));
            rows.iter()
                .map(|r| [r[0].clone(), r[1].clone(), r[4].clone(), r[5].clone()])
                .collect::<Vec<_>>()
        };
        assert_eq!(jumps(&cpu), jumps(&gpu), "{api}");
    }
}

#[test]
fn initial_offsets_are_axes_and_bad_ones_are_refused() {
    let dir = tempdir();
    let out = sweep(
        dir.path(),
        "grid",
        "[axes]\nspeed = [1000.0]\nkr = [0.0]\nx0_um = [-20.0, 0.0, 20.0]\nvy0_mm_s = [0.0, 50.0]\n[integration]\ntransient_revs = 30\nsampled_revs = 20\n[outputs]\nplots = false\n",
        &["--backend", "cpu"],
    );
    let (h, rows) = table(&out.join("instances.csv"));
    let x0: Vec<&str> = rows.iter().map(|r| r[col(&h, "x0_um")].as_str()).collect();
    assert_eq!(x0, ["-20", "-20", "0", "0", "20", "20"]);
    // No rub: one attractor whatever the start.
    assert!(rows.iter().all(|r| r[col(&h, "attractor")] == "0"));
    let bad = [
        (
            "[axes]\nx0_um = [1.0]\nspeed = [1000.0]\n",
            "list the offsets last",
        ),
        ("[axes]\nspeed = [1000.0]\nx0_um = [900.0]\n", "within ±500"),
        (
            "[axes]\nspeed = [1000.0]\nx0_um = [1.0]\n[initial]\nsamples = 4\n",
            "not both",
        ),
        (
            "[axes]\nspeed = [1000.0]\n[initial]\nsamples = 0\n",
            "initial.samples",
        ),
        (
            "[axes]\nspeed = [1000.0, 1100.0]\n[continuation]\naxis = \"kr\"\n",
            "continuation.axis",
        ),
        (
            "[axes]\nspeed = [1000.0]\n[continuation]\naxis = \"speed\"\n",
            "at least two values",
        ),
        (
            "[axes]\nspeed = [1000.0, 1100.0]\n[continuation]\naxis = \"speed\"\ndirection = \"sideways\"\n",
            "continuation.direction",
        ),
    ];
    for (k, (spec, needle)) in bad.iter().enumerate() {
        let path = write_file(dir.path(), &format!("bad{k}.toml"), spec);
        let o = rotorsweep(&[
            "sweep",
            &path,
            "--out",
            path_str(&dir.path().join(format!("b{k}"))),
        ]);
        assert!(
            !o.status.success() && stderr(&o).contains(needle),
            "{spec}: {}",
            stderr(&o)
        );
    }
    let path = write_file(dir.path(), "cont.toml", CONTINUATION);
    let o = rotorsweep(&[
        "sweep",
        &path,
        "--out",
        path_str(&dir.path().join("s")),
        "--shards",
        "2",
        "--shard",
        "0/2",
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("drop --shards"),
        "{}",
        stderr(&o)
    );
}

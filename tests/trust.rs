//! Every result right or refused: the RK4 stability guard at the worst end of every axis,
//! no panic on edge inputs, a quiet first run (`verify` catching wrong results: verify.rs).

use crate::common::{
    SMALL, assert_refused, path_str, rotorsweep, stderr, stdout, tempdir, write_file,
};
use rotorsweep::plan::{Plan, SweepSpec};
use std::fs;
use std::path::Path;
use std::process::Command;

fn plan(spec: &str) -> anyhow::Result<Plan> {
    let spec: SweepSpec = toml::from_str(spec).expect("test spec parses");
    Plan::new(spec)
}

fn message(r: anyhow::Result<Plan>) -> String {
    match r {
        Ok(_) => panic!("expected a refusal"),
        Err(e) => format!("{e:#}"),
    }
}

const GUARD: &str = r#"
[params]
kr = 0.0
[axes]
speed = SPEEDS
kt = [2.5e9]
[integration]
steps_per_rev = 512
"#;

#[test]
fn the_guard_checks_the_slowest_speed_of_every_structure() {
    // With N steps per revolution the step 2π/(ωN) is largest at the slowest speed.
    let both = message(plan(&GUARD.replace("SPEEDS", "[100.0, 3000.0]")));
    assert!(
        both.contains("at 100 rad/s, the slowest speed")
            && both.contains("kt = 2.5e9")
            && both.contains("75.41 µs")
            && both.contains("steps_per_rev ≥ 834"),
        "{both}"
    );
    assert!(plan(&GUARD.replace("SPEEDS", "[3000.0]")).is_ok());
    // The suggestion is a value the program accepts, and it passes.
    let fixed = GUARD
        .replace("SPEEDS", "[100.0, 3000.0]")
        .replace("512", "834");
    assert!(plan(&fixed).is_ok());
    assert!(plan(&fixed.replace("834", "833")).is_err());
    // Below what even the largest N can stabilise, the advice is the speed instead.
    let slow = message(plan(&GUARD.replace("SPEEDS", "[1.0]")));
    assert!(
        slow.contains("no steps_per_rev up to the largest, 32767")
            && slow.contains("≥ 2.5429 rad/s"),
        "{slow}"
    );
    assert!(plan(&GUARD.replace("SPEEDS", "[2.5429]").replace("512", "32767")).is_ok());
}

#[test]
fn the_guard_takes_the_rub_engaged_at_the_largest_kr() {
    // kr adds stiffness when the disk touches: the stiffest the rub gets decides.
    let spec = r#"
[axes]
speed = [1500.0]
kr = KR
[integration]
steps_per_rev = 64
"#;
    assert!(plan(&spec.replace("KR", "[0.0, 1.25e8]")).is_ok());
    let stiff = message(plan(&spec.replace("KR", "[0.0, 1.25e8, 5e10]")));
    assert!(stiff.contains("kr = 5e10"), "{stiff}");
}

#[test]
fn a_million_instance_grid_that_would_blow_up_is_refused_before_anything_runs() {
    let dir = tempdir();
    let spec = write_file(
        dir.path(),
        "big.toml",
        r#"
[params]
kr = 2.5e7
[axes]
speed = { start = 500.0, stop = 3000.0, num = 1000 }
kt = { start = 2.5e6, stop = 2.5e8, num = 1000, scale = "log" }
[integration]
steps_per_rev = 32
"#,
    );
    let out = dir.path().join("out");
    let o = rotorsweep(&["sweep", &spec, "--out", path_str(&out), "--backend", "cpu"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("at 500 rad/s") && e.contains("kt = 2.5e8") && e.contains("≥ 59"),
        "{e}"
    );
    assert!(!out.exists(), "nothing ran, nothing was written");
}

#[test]
fn simulate_rk4_at_low_speed_runs_and_matches_the_reference() {
    let dir = tempdir();
    let summary = |method: &str| -> serde_json::Value {
        let out = dir.path().join(method);
        let o = rotorsweep(&[
            "simulate",
            "--rpm",
            "100",
            "--method",
            method,
            "--t-end",
            "2",
            "--steady-from",
            "1",
            "--out",
            path_str(&out),
        ]);
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
    };
    let rk4 = summary("rk4");
    let rkf45 = summary("rkf45");
    // The default steps per revolution stop at the clock's 32767 (h = 18 µs at 10.5 rad/s).
    assert_eq!(rk4["integrator"]["steps_per_rev"], 32767);
    let (a, b) = (
        rk4["p2p_x_um"].as_f64().unwrap(),
        rkf45["p2p_x_um"].as_f64().unwrap(),
    );
    assert!((a - b).abs() < 1e-3 * b, "RK4 {a} against RKF45 {b}");
}

/// Runs the binary with a deadline: a hang fails the test instead of blocking it.
fn run_bounded(args: &[&str]) -> std::process::Output {
    let mut child = crate::common::command()
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed().as_secs() > 120 {
            let _ = child.kill();
            panic!("rotorsweep {args:?} did not finish in 120 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn no_command_panics_on_edge_values() {
    let dir = tempdir();
    let d = dir.path();
    let out = |name: &str| path_str(&d.join(name)).to_string();
    let spec = |name: &str, body: &str| write_file(d, name, body);
    let s_slow = spec(
        "slow.toml",
        "[axes]\nspeed = [1e-6]\n[integration]\nsteps_per_rev = 32767",
    );
    let s_fast = spec(
        "fast.toml",
        "[axes]\nspeed = [1e9]\n[integration]\ntransient_revs = 0\nsampled_revs = 1",
    );
    let s_many = spec(
        "many.toml",
        "[axes]\nspeed = [1000.0]\n[integration]\nsteps_per_rev = 32767\nsampled_revs = 4000000000",
    );
    let s_huge_n = spec(
        "huge_n.toml",
        "[axes]\nspeed = [1000.0]\n[integration]\nsteps_per_rev = 4294967295",
    );
    let s_tiny_n = spec(
        "tiny_n.toml",
        "[axes]\nspeed = [1000.0]\n[integration]\nsteps_per_rev = 1",
    );
    // Each: the arguments and a word the message must contain.
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "simulate", "--rpm", "100", "--method", "rk4", "--t-end", "1",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("a")])
            .collect(),
            "",
        ),
        (
            vec![
                "simulate", "--speed", "1e-6", "--method", "rk4", "--t-end", "1",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("b")])
            .collect(),
            "t-end",
        ),
        (
            vec![
                "simulate",
                "--speed",
                "1e-3",
                "--method",
                "rk4",
                "--t-end",
                "1e4",
                "--steps-per-rev",
                "32767",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("b2")])
            .collect(),
            "stability",
        ),
        (
            // 1e9 rad/s: 256 steps a revolution are 25 ps, far inside the stability limit.
            vec![
                "simulate", "--speed", "1e9", "--method", "rk4", "--t-end", "1e-6",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("c")])
            .collect(),
            "",
        ),
        (
            vec![
                "simulate",
                "--speed",
                "1000",
                "--method",
                "rk4",
                "--steps-per-rev",
                "0",
                "--t-end",
                "0.1",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("d")])
            .collect(),
            "--steps-per-rev 0",
        ),
        (
            vec![
                "simulate",
                "--speed",
                "1000",
                "--method",
                "rk4",
                "--steps-per-rev",
                "40000",
                "--t-end",
                "0.1",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("e")])
            .collect(),
            "32767",
        ),
        (
            vec![
                "simulate",
                "--speed",
                "1000",
                "--method",
                "rk4",
                "--steps-per-rev",
                "4294967295",
                "--t-end",
                "0.1",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("f")])
            .collect(),
            "32767",
        ),
        (
            vec![
                "simulate",
                "--speed",
                "1000",
                "--method",
                "rk4",
                "--steps-per-rev",
                "4294967296",
                "--t-end",
                "0.1",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("g")])
            .collect(),
            "steps-per-rev",
        ),
        (
            vec!["simulate", "--speed", "1000", "--t-end", "0"]
                .into_iter()
                .map(String::from)
                .chain(["--out".into(), out("h")])
                .collect(),
            "--t-end",
        ),
        (
            vec!["simulate", "--speed", "1000", "--t-end", "1e-9"]
                .into_iter()
                .map(String::from)
                .chain(["--out".into(), out("i")])
                .collect(),
            "--t-end",
        ),
        (
            vec![
                "simulate", "--speed", "1000", "--method", "rk4", "--t-end", "1e300",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("j")])
            .collect(),
            "revolutions",
        ),
        (
            vec![
                "simulate", "--speed", "1000", "--method", "rk4", "--t-end", "1e6",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("k")])
            .collect(),
            "memory",
        ),
        (
            vec![
                "simulate",
                "--speed",
                "1000",
                "--t-end",
                "1",
                "--samples-per-rev",
                "100000000",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("l")])
            .collect(),
            "memory",
        ),
        (
            vec![
                "simulate",
                "--speed",
                "1000",
                "--t-end",
                "1",
                "--samples-per-rev",
                "0",
            ]
            .into_iter()
            .map(String::from)
            .chain(["--out".into(), out("m")])
            .collect(),
            "samples-per-rev",
        ),
        (
            vec!["sweep".to_string(), s_slow, "--out".into(), out("n")],
            "steps_per_rev",
        ),
        (
            // Valid: a tiny step at a huge speed.
            vec!["sweep".to_string(), s_fast, "--out".into(), out("o")],
            "",
        ),
        (
            vec!["sweep".to_string(), s_many, "--out".into(), out("p")],
            "steps per instance",
        ),
        (
            vec!["sweep".to_string(), s_huge_n, "--out".into(), out("q")],
            "steps_per_rev",
        ),
        (
            vec!["sweep".to_string(), s_tiny_n, "--out".into(), out("r")],
            "steps_per_rev",
        ),
        (
            vec!["modal", "--kt", "1e-30"]
                .into_iter()
                .map(String::from)
                .collect(),
            "static equilibrium did not converge",
        ),
        (
            vec!["modal", "--kt", "1e300"]
                .into_iter()
                .map(String::from)
                .collect(),
            "static equilibrium did not converge",
        ),
        (
            vec!["bench", "--instances", "0", "--backend", "cpu"]
                .into_iter()
                .map(String::from)
                .collect(),
            "--instances",
        ),
        (
            vec!["bench", "--instances", "1e12", "--backend", "cpu"]
                .into_iter()
                .map(String::from)
                .collect(),
            "--instances",
        ),
    ];
    // An empty needle: the edge value is valid and the command must run; otherwise it must
    // be refused, cleanly, naming the needle.
    for (args, needle) in &cases {
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run_bounded(&argv);
        let e = stderr(&o);
        assert!(o.status.code().is_some(), "{argv:?} was killed: {e}");
        assert!(!e.contains("panicked"), "{argv:?}: {e}");
        if needle.is_empty() {
            assert!(o.status.success(), "{argv:?} must run: {e}");
        } else {
            assert_refused(&o, needle, &format!("{argv:?}"));
        }
    }
}

#[test]
fn a_first_run_without_a_runtime_dir_prints_no_error_line() {
    let dir = tempdir();
    let spec = write_file(dir.path(), "small.toml", SMALL);
    for runtime in [None, Some("relative/dir"), Some("/nonexistent/runtime")] {
        let run = |args: &[&str]| {
            let mut cmd = crate::common::command();
            cmd.args(args);
            match runtime {
                None => cmd.env_remove("XDG_RUNTIME_DIR"),
                Some(v) => cmd.env("XDG_RUNTIME_DIR", v),
            };
            cmd.output().unwrap()
        };
        let o = run(&["info"]);
        assert!(o.status.success());
        assert!(!stderr(&o).contains("error"), "info: {}", stderr(&o));
        let out = dir
            .path()
            .join(format!("out-{}", runtime.unwrap_or("unset").len()));
        let o = run(&["sweep", &spec, "--out", path_str(&out)]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(!stderr(&o).contains("error"), "sweep: {}", stderr(&o));
    }
}

#[test]
fn the_gpu_bench_script_runs_in_its_quick_mode() {
    let dir = tempdir();
    let json = dir.path().join("bench.json");
    let bin = Path::new(env!("CARGO_BIN_EXE_rotorsweep"))
        .parent()
        .unwrap();
    let o = Command::new("scripts/gpu-bench.sh")
        .args(["--quick", "--bin", path_str(bin), "--out", path_str(&json)])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&json).unwrap()).unwrap();
    assert!(report["info"]["adapters"].is_array());
    let rows = report["bench"]["throughput"].as_array().unwrap();
    assert!(rows.len() >= 2, "{rows:?}");
    for r in rows {
        assert!(r["inst_steps_per_s"].as_f64().unwrap() > 0.0);
    }
    assert_eq!(report["bench"]["sweep"]["instances"], 256);
}

/// `rotorsweep bench` on the CPU, f32, with the map `spec` compared two ways (`comparison`),
/// its JSON written to `json`.
fn bench_compare(spec: &str, comparison: &str, json: &Path) -> std::process::Output {
    rotorsweep(&[
        "bench",
        "--instances",
        "8",
        "--precisions",
        "f32",
        "--backend",
        "cpu",
        "--map",
        spec,
        comparison,
        "--json",
        path_str(json),
    ])
}

/// The rows of a results directory's instances.csv, by column name.
fn instance_rows(dir: &Path) -> Vec<std::collections::HashMap<String, String>> {
    crate::common::Csv::read(&dir.join("instances.csv")).records()
}

/// How many instances of two runs of one grid have the same class.
fn classes_same(
    a: &[std::collections::HashMap<String, String>],
    b: &[std::collections::HashMap<String, String>],
) -> usize {
    a.iter()
        .zip(b)
        .filter(|(x, y)| x["class"] == y["class"])
        .count()
}

#[test]
fn bench_compares_a_spec_with_settling_off_and_on() {
    // Three regular responses with λ (literal friction, kt 2.5e7, kr 1.08e7: P1 at 1111
    // and 1000 rad/s, the ball-passage torus at 600), 150 + 40 revolutions at 256 steps.
    let dir = tempdir();
    let spec = write_file(
        dir.path(),
        "settle.toml",
        r#"
preset = "paper_literal_friction"
[params]
kt = 2.5e7
[axes]
speed = [1111.111, 1000.0, 600.0]
kr = [1.076e7]
[integration]
steps_per_rev = 256
transient_revs = 150
sampled_revs = 40
[outputs]
lyapunov = true
plots = false
"#,
    );
    let json = dir.path().join("bench.json");
    let o = bench_compare(&spec, "--settle-compare", &json);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_str(&fs::read_to_string(&json).unwrap()).unwrap();
    let s = &r["sweep"];
    // Off: every instance all its steps, 3 × 190 × 256 (the rate times the time: to
    // rounding).
    let off = s["off"]["inst_steps"].as_f64().unwrap();
    assert!((off - 3.0 * 190.0 * 256.0).abs() < 1.0, "{off}");
    // On: these settle, so fewer — but never before the 50-revolution minimum.
    let auto = s["auto"]["inst_steps"].as_f64().unwrap();
    assert!(
        auto < off - 256.0 && auto >= 3.0 * 90.0 * 256.0 - 1.0,
        "{auto} of {off}"
    );
    // The shares it reports, by a second path: the spec swept with settle off and on, the
    // classes of instances.csv compared cell by cell, and the steps on counted from each
    // instance's window (settled_rev + 40 revolutions of 256 steps).
    let off_dir = crate::common::sweep(
        dir.path(),
        "off",
        &fs::read_to_string(&spec)
            .unwrap()
            .replace("[integration]", "[integration]\nsettle = \"off\""),
        &["--backend", "cpu"],
    );
    let auto_dir = crate::common::sweep(
        dir.path(),
        "auto",
        &fs::read_to_string(&spec).unwrap(),
        &["--backend", "cpu"],
    );
    let (off_rows, auto_rows) = (instance_rows(&off_dir), instance_rows(&auto_dir));
    let same = classes_same(&off_rows, &auto_rows);
    assert_eq!(s["instances"], 3);
    assert_eq!(s["classes_same"], same as u64, "{s}");
    let steps: f64 = auto_rows
        .iter()
        .map(|r| (r["settled_rev"].parse::<f64>().unwrap() + 40.0) * 256.0)
        .sum();
    assert!(steps < 3.0 * 190.0 * 256.0, "none settled: {steps}");
    assert!(
        (auto - steps).abs() < 1e-6 * steps,
        "{auto} against {steps}"
    );
    let said = stdout(&o);
    assert!(
        said.contains(&format!(
            "steps auto/off {:.3}; classes the same {same} of 3 ({:.1} %)",
            steps / (3.0 * 190.0 * 256.0),
            100.0 * same as f64 / 3.0
        )),
        "{said}"
    );
    // Without --map the comparison has nothing to run: refused by the parser.
    let o = rotorsweep(&["bench", "--settle-compare", "--backend", "cpu"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--map"), "{}", stderr(&o));
}

#[test]
fn bench_compares_a_refined_map_with_the_uniform_one() {
    // A 9 × 9 map refined on class from its 3 × 3 coarse grid, settle off so that every
    // computed instance takes exactly its 30 + 20 revolutions of 128 steps.
    let dir = tempdir();
    let body = r#"
preset = "paper_literal_friction"
[axes]
speed = { start = 1000.0, stop = 2000.0, num = 9 }
kr = { start = 5e6, stop = 1.25e8, num = 9, scale = "log" }
kt = [2.5e7]
[integration]
steps_per_rev = 128
transient_revs = 30
sampled_revs = 20
settle = "off"
[outputs]
plots = false
"#;
    let spec = write_file(
        dir.path(),
        "refined.toml",
        format!("{body}[refine]\naxes = [\"speed\", \"kr\"]\nlevels = 2\n"),
    );
    let json = dir.path().join("bench.json");
    let args = |spec: &str| bench_compare(spec, "--refine-compare", &json);
    let o = args(&spec);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_str(&fs::read_to_string(&json).unwrap()).unwrap();
    let s = &r["sweep"];
    let per = 50.0 * 128.0;
    assert_eq!(s["uniform"]["computed"], 81);
    assert!(
        (s["uniform"]["inst_steps"].as_f64().unwrap() - 81.0 * per).abs() < 1.0,
        "{s}"
    );
    // The refined run integrates its computed instances only: at least the coarse 3 × 3.
    let computed = s["refined"]["computed"].as_u64().unwrap();
    assert!((9..81).contains(&computed), "{s}");
    let steps = s["refined"]["inst_steps"].as_f64().unwrap();
    assert!(
        (steps - computed as f64 * per).abs() < 1.0,
        "{steps} for {computed}"
    );
    assert!(stdout(&o).contains(&format!(
        "computed: uniform 81 and refined {computed} of 81"
    )));
    // The shares, by a second path: both maps swept, their classes compared cell by cell,
    // the refined map's computed instances those not filled from another.
    let uniform = crate::common::sweep(dir.path(), "uniform", body, &["--backend", "cpu"]);
    let refined = crate::common::sweep(
        dir.path(),
        "refined",
        &fs::read_to_string(&spec).unwrap(),
        &["--backend", "cpu"],
    );
    let (u, r) = (instance_rows(&uniform), instance_rows(&refined));
    let same = classes_same(&u, &r);
    assert_eq!(s["classes_same"], same as u64, "{s}");
    assert_eq!(
        r.iter().filter(|row| row["filled_from"].is_empty()).count() as u64,
        computed
    );
    assert!(
        stdout(&o).contains(&format!(
            "classes the same {same} of 81 ({:.1} %)",
            100.0 * same as f64 / 81.0
        )),
        "{}",
        stdout(&o)
    );
    // A spec without [refine] has nothing to compare.
    let plain = write_file(dir.path(), "plain.toml", body);
    assert_refused(
        &args(&plain),
        "has no [refine]",
        "--refine-compare without [refine]",
    );
}

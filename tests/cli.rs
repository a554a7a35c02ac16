//! The command line end to end: outputs, and bad input to every command.

use crate::common::{assert_refused, path_str, rotorsweep, stderr, stdout, tempdir};
use std::fs;

#[test]
fn simulate_writes_series_and_summary() {
    let dir = tempdir();
    let out = dir.path().join("run");
    let o = rotorsweep(&[
        "simulate",
        "--rpm",
        "300",
        "--kt",
        "2.5e6",
        "--kr",
        "2.5e7",
        "--t-end",
        "1.2",
        "--steady-from",
        "0.4",
        "--out",
        path_str(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let series = fs::read_to_string(out.join("series.csv")).unwrap();
    assert!(series.starts_with("t_s,x_um,y_um"));
    let rows = series.lines().count() - 1;
    assert_eq!(
        rows,
        6 * 128 + 1,
        "1.2 s at 5 rev/s, 128 samples per revolution"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "p2p_x_um",
        "p2p_y_um",
        "peaks_x",
        "peaks_y",
        "rub_contact_fraction",
        "max_rub_force_n",
        "static_disk_y_um",
        "params",
        "integrator",
        "sample_dt_s",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(summary["status"], "ok");
    assert_eq!(summary["integrator"]["method"], "rkf45");
    assert!(summary["integrator"]["accepted"].as_u64().unwrap() > 100);
    let peak = &summary["peaks_x"][0];
    assert!(peak["freq_hz"].is_number() && peak["order"].is_number() && peak["amp_um"].is_number());
    assert!((summary["static_disk_y_um"].as_f64().unwrap() + 158.23).abs() < 0.01);
    // No temporary files left behind.
    for entry in fs::read_dir(&out).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        assert!(!name.starts_with('.'), "left over {name}");
    }
}

#[test]
fn simulate_rk4_reports_its_step() {
    let dir = tempdir();
    let out = dir.path().join("rk4");
    let o = rotorsweep(&[
        "simulate",
        "--speed",
        "1000",
        "--t-end",
        "0.1",
        "--method",
        "rk4",
        "--steps-per-rev",
        "256",
        "--precision",
        "f32",
        "--out",
        path_str(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let i = &summary["integrator"];
    assert_eq!(i["method"], "rk4");
    assert_eq!(i["steps_per_rev"], 256);
    assert_eq!(i["precision"], "f32");
    // The step and the counts, by hand: h = 2π/(ω N); 0.1 s at 1000 rad/s is 15 whole
    // revolutions (15.9), 15·256 steps of four right-hand sides each.
    let h = std::f64::consts::TAU / (1000.0 * 256.0);
    assert!((i["step_s"].as_f64().unwrap() - h).abs() < 1e-15);
    assert_eq!(i["steps"], 15 * 256);
    assert_eq!(i["rhs_evals"], 4 * 15 * 256);
    // What the run computed: the same p2p as the RKF45 reference within the README's 1e-4 —
    // RK4's truncation at h = 24.5 µs (§8.2: ≈ 4.5e-5 of p2p) and f32 rounding; measured
    // 5.5e-6 — and the series' samples 2π/(ω·128) apart.
    let rkf45 = dir.path().join("rkf45");
    let o = rotorsweep(&[
        "simulate",
        "--speed",
        "1000",
        "--t-end",
        "0.1",
        "--out",
        path_str(&rkf45),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let reference: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(rkf45.join("summary.json")).unwrap()).unwrap();
    let (a, b) = (
        summary["p2p_x_um"].as_f64().unwrap(),
        reference["p2p_x_um"].as_f64().unwrap(),
    );
    assert!(
        b > 1.0 && (a - b).abs() < 1e-4 * b,
        "rk4 {a} against rkf45 {b} µm"
    );
    let dt = summary["sample_dt_s"].as_f64().unwrap();
    assert!(
        (dt - std::f64::consts::TAU / (1000.0 * 128.0)).abs() < 1e-15,
        "{dt}"
    );
}

#[test]
fn params_round_trip_through_a_file() {
    let dir = tempdir();
    let o = rotorsweep(&["params", "--preset", "fig6e"]);
    assert!(o.status.success());
    let file = dir.path().join("p.toml");
    fs::write(&file, stdout(&o)).unwrap();
    let back = rotorsweep(&["params", "--params", path_str(&file)]);
    assert!(back.status.success(), "{}", stderr(&back));
    // Same values (the comment line names the preset used).
    let body = |s: String| s.lines().skip(1).collect::<Vec<_>>().join("\n");
    assert_eq!(body(stdout(&back)), body(stdout(&o)));
    assert!(stdout(&o).contains("kr = 125000000.0"));
}

#[test]
fn modal_prints_the_section_5_row() {
    let o = rotorsweep(&["modal", "--kt", "2.5e6"]);
    assert!(o.status.success());
    let text = stdout(&o);
    // The printed modes: (ωn, ζ, direction, disk share).
    let printed: Vec<(f64, f64, String, f64)> = text
        .lines()
        .filter_map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            let numbered = w.first()?.trim_end_matches('*').parse::<u32>().is_ok();
            (numbered && w.len() >= 7).then(|| {
                let n = |k: usize| w[k].parse::<f64>().unwrap();
                (n(1), n(3), w[4].to_string(), n(5))
            })
        })
        .collect();
    assert_eq!(printed.len(), 16, "{text}");
    // docs/model.md §5's row for kt 2.5e6, read from the document: "wx/wy (ζ; share)" per
    // mode, each number to the digits it is written with (half a unit of the last one);
    // one ζ or share written for both directions stands for the pair (a unit of it).
    let doc = fs::read_to_string("docs/model.md").unwrap();
    let row = doc
        .lines()
        .find(|l| l.starts_with("| 2.5e6 |") && l.contains('·'))
        .expect("§5's kt 2.5e6 row");
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let decimals = |v: &str| v.split('.').nth(1).map_or(0, str::len) as i32;
    let near = |got: f64, written: &str, pair: bool| {
        let unit = 10f64.powi(-decimals(written));
        (got - written.parse::<f64>().unwrap()).abs() <= if pair { unit } else { 0.5 * unit } + 1e-9
    };
    let mut checked = 0;
    for mode in cells[2].split('·') {
        let mode = mode.replace("**", "");
        let (omegas, rest) = mode.trim().split_once(" (").unwrap();
        let (zetas, shares) = rest.trim_end_matches(')').split_once("; ").unwrap();
        let split = |v: &str| v.split('/').map(str::to_string).collect::<Vec<_>>();
        let (omegas, zetas, shares) = (split(omegas), split(zetas), split(shares));
        for (k, dir) in ["X", "Y"].iter().enumerate() {
            let omega = &omegas[k.min(omegas.len() - 1)];
            let m = printed
                .iter()
                .filter(|m| m.2 == *dir)
                .min_by(|a, b| {
                    let w = omega.parse::<f64>().unwrap();
                    (a.0 - w).abs().total_cmp(&(b.0 - w).abs())
                })
                .unwrap();
            assert!(
                near(m.0, omega, false),
                "{dir} ωn {} against §5's {omega}",
                m.0
            );
            let zeta = &zetas[k.min(zetas.len() - 1)];
            assert!(
                near(m.1, zeta, zetas.len() == 1),
                "{dir} ζ {} against §5's {zeta}",
                m.1
            );
            let share = &shares[k.min(shares.len() - 1)];
            assert!(
                near(m.3, share, false),
                "{dir} share {} against §5's {share}",
                m.3
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 6);
    let stiffest = cells[3];
    assert!(
        text.contains(&format!("largest |λ| = {stiffest} rad/s")),
        "§5's |λ| {stiffest}:\n{text}"
    );
    // §4: the static disk y −158.23 µm.
    assert!(text.contains("disk y -158.23"), "{text}");
    let json = rotorsweep(&["modal", "--kt", "2.5e6", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&json)).unwrap();
    assert!((v["lambda_max_rad_s"].as_f64().unwrap() - 7574.0).abs() < 76.0);
    assert_eq!(v["modes"].as_array().unwrap().len(), 16);
}

/// Runs a command that must fail: non-zero exit, the message names `needle`, and the
/// output directory was not created.
fn refused<S: AsRef<str>>(args: &[S], needle: &str) {
    let dir = tempdir();
    let out = dir.path().join("out");
    let mut full: Vec<&str> = args.iter().map(|s| s.as_ref()).collect();
    if full[0] == "simulate" {
        full.extend(["--out", path_str(&out)]);
    }
    let o = rotorsweep(&full);
    assert_refused(&o, needle, &format!("{full:?}"));
    assert!(!out.exists(), "{full:?} left {} behind", out.display());
}

/// `simulate --rpm 300 --t-end 1` plus `extra`.
fn sim(extra: &[&str]) -> Vec<String> {
    ["simulate", "--rpm", "300", "--t-end", "1"]
        .iter()
        .chain(extra)
        .map(|s| s.to_string())
        .collect()
}

#[test]
fn bad_parameters_are_refused_by_every_command() {
    let commands: [Vec<String>; 3] = [sim(&[]), vec!["modal".into()], vec!["params".into()]];
    for cmd in &commands {
        let with = |extra: &[&str]| -> Vec<String> {
            cmd.iter()
                .cloned()
                .chain(extra.iter().map(|s| s.to_string()))
                .collect()
        };
        refused(&with(&["--set", "kt=-1"]), "kt");
        refused(&with(&["--set", "mrp=0"]), "mrp");
        refused(&with(&["--set", "c=-5"]), "`c`");
        refused(&with(&["--set", "delta=-1e-6"]), "delta");
        refused(&with(&["--set", "f=nan"]), "`f`");
        refused(&with(&["--set", "e=inf"]), "`e`");
        refused(&with(&["--set", "Nb=0"]), "Nb");
        refused(&with(&["--set", "friction_sign=2"]), "friction_sign");
        refused(&with(&["--set", "gravity=maybe"]), "gravity");
        refused(&with(&["--set", "rub_reference=sideways"]), "rub_reference");
        refused(&with(&["--set", "ktt=1e6"]), "ktt");
        refused(&with(&["--set", "kt"]), "KEY=VALUE");
        refused(&with(&["--set", "kt=abc"]), "kt");
        refused(&with(&["--preset", "fig9"]), "fig9");
    }
}

#[test]
fn bad_parameter_files_are_refused() {
    let dir = tempdir();
    let cases = [
        ("unknown.toml", "ktX = 1.0\n", "ktX"),
        ("type.toml", "kt = \"stiff\"\n", "kt"),
        ("syntax.toml", "kt = = 3\n", "syntax.toml"),
        ("negative.json", "{\"Cb\": -1.0}", "Cb"),
        ("nb.toml", "Nb = 2.5\n", "Nb"),
    ];
    for (name, text, needle) in cases {
        let file = dir.path().join(name);
        fs::write(&file, text).unwrap();
        for cmd in ["modal", "params"] {
            refused(&[cmd, "--params", path_str(&file)], needle);
        }
        refused(&sim(&["--params", path_str(&file)]), needle);
    }
    refused(
        &["modal", "--params", "/nonexistent/p.toml"],
        "/nonexistent/p.toml",
    );
}

#[test]
fn bad_run_settings_are_refused() {
    refused(&["simulate", "--rpm", "0", "--t-end", "1"], "--rpm");
    refused(&["simulate", "--speed", "-3", "--t-end", "1"], "--speed");
    refused(&["simulate", "--rpm", "300", "--t-end", "0.1"], "--t-end");
    refused(
        &[
            "simulate",
            "--rpm",
            "300",
            "--t-end",
            "1",
            "--steady-from",
            "2",
        ],
        "--steady-from",
    );
    refused(
        &["simulate", "--rpm", "300", "--t-end", "1", "--rtol", "0"],
        "--rtol",
    );
    refused(
        &[
            "simulate",
            "--speed",
            "1000",
            "--t-end",
            "1",
            "--method",
            "rk4",
            "--steps-per-rev",
            "8",
        ],
        "stability limit",
    );
    refused(&["simulate", "--t-end", "1"], "--speed");
    refused(&["modal", "--kt", "-2"], "kt");
}

#[test]
fn a_file_as_output_directory_is_refused_and_kept() {
    let dir = tempdir();
    let file = dir.path().join("taken");
    fs::write(&file, "keep me").unwrap();
    let o = rotorsweep(&[
        "simulate",
        "--rpm",
        "300",
        "--t-end",
        "1",
        "--out",
        path_str(&file),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("not a directory"), "{}", stderr(&o));
    assert_eq!(fs::read_to_string(&file).unwrap(), "keep me");
}

/// The size `human_bytes` wrote ("12 MiB", "340 KiB", "1.5 GiB") in bytes: the upper end of
/// its rounding.
fn bytes_of(text: &str) -> f64 {
    let (n, unit) = text.split_once(' ').unwrap();
    let n: f64 = n.parse().unwrap();
    let unit = match unit {
        "KiB" => 1024.0,
        "MiB" => 1024.0 * 1024.0,
        "GiB" => 1024.0 * 1024.0 * 1024.0,
        u => panic!("unit {u}"),
    };
    (n + 0.5) * unit
}

#[test]
fn simulate_refuses_a_disk_it_would_fill_and_its_estimate_covers_what_it_writes() {
    let dir = tempdir();
    let out = dir.path().join("sim");
    let args = [
        "simulate",
        "--speed",
        "1000",
        "--t-end",
        "2",
        "--out",
        path_str(&out),
    ];
    // 100 KiB free: refused before it runs, naming the estimate, the free space and the flags.
    let o = crate::common::command()
        .args(args)
        .env("ROTORSWEEP_FAULT", "free=102400")
        .output()
        .unwrap();
    assert_refused(&o, "100 KiB is free", "a disk too small");
    let e = stderr(&o);
    assert!(
        e.contains("--t-end") && e.contains("--samples-per-rev"),
        "{e}"
    );
    assert!(!out.exists(), "nothing written");
    let estimate = e
        .split("writes about ")
        .nth(1)
        .and_then(|r| r.split(" into").next())
        .unwrap_or_else(|| panic!("no estimate in {e}"));
    // The run itself: what it writes is within the estimate (the guard's worst case).
    let o = rotorsweep(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let written: u64 = fs::read_dir(&out)
        .unwrap()
        .map(|f| f.unwrap().metadata().unwrap().len())
        .sum();
    assert!(
        written as f64 <= bytes_of(estimate),
        "wrote {written} bytes, estimated {estimate}"
    );
    assert!(
        written > 102400,
        "the case fills the 100 KiB it was refused for: {written}"
    );
}

/// A spec from standard input (`-`) and as JSON (`.json`, what the Python package writes)
/// runs the sweep its TOML runs: the same instances.csv, byte for byte.
#[test]
fn a_spec_is_read_from_toml_json_or_standard_input_alike() {
    use std::io::Write;
    let dir = crate::common::tempdir();
    let toml_text = "[axes]\nspeed = [800.0, 1200.0]\nkr = [0.0, 2.5e7]\nkt = [2.5e7]\n\
                     [integration]\nsteps_per_rev = 64\ntransient_revs = 5\nsampled_revs = 5\n\
                     [outputs]\nplots = false\n";
    let json_text = r#"{"axes": {"speed": [800.0, 1200.0], "kr": [0.0, 2.5e7], "kt": [2.5e7]},
        "integration": {"steps_per_rev": 64, "transient_revs": 5, "sampled_revs": 5},
        "outputs": {"plots": false}}"#;
    let toml = crate::common::write_file(dir.path(), "spec.toml", toml_text);
    let json = crate::common::write_file(dir.path(), "spec.json", json_text);
    let run = |spec: &str, name: &str, stdin: Option<&str>| -> Vec<u8> {
        let out = dir.path().join(name);
        let mut child = crate::common::command()
            .args([
                "sweep",
                spec,
                "--out",
                crate::common::path_str(&out),
                "--backend",
                "cpu",
            ])
            .stdin(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        if let Some(text) = stdin {
            child
                .stdin
                .take()
                .unwrap()
                .write_all(text.as_bytes())
                .unwrap();
        }
        drop(child.stdin.take());
        let o = child.wait_with_output().unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        std::fs::read(out.join("instances.csv")).unwrap()
    };
    let from_toml = run(&toml, "toml", None);
    assert_eq!(run(&json, "json", None), from_toml);
    assert_eq!(run("-", "stdin", Some(toml_text)), from_toml);
    // A JSON spec's unknown key is named as a TOML one is.
    let bad = crate::common::write_file(
        dir.path(),
        "bad.json",
        r#"{"axes": {"speed": [800.0]}, "outptus": {}}"#,
    );
    let o = crate::common::rotorsweep(&[
        "sweep",
        &bad,
        "--out",
        crate::common::path_str(&dir.path().join("bad")),
    ]);
    crate::common::assert_refused(&o, "outptus", "an unknown key in JSON");
}

/// `bench --map` refuses what it cannot compare before it measures anything: a ramp spec
/// with --settle-compare (a ramp has no classes and never settles) printed its throughput,
/// ran the whole ramp twice, then failed on a missing column.
#[test]
fn bench_refuses_a_comparison_it_cannot_make_before_running_anything() {
    for flag in ["--settle-compare", "--refine-compare"] {
        let started = std::time::Instant::now();
        let o = rotorsweep(&[
            "bench",
            "--backend",
            "cpu",
            "--map",
            "examples/runup_up.toml",
            flag,
        ]);
        assert!(!o.status.success(), "{flag}");
        assert!(
            stderr(&o).contains(&format!("{flag}: examples/runup_up.toml is a ramp sweep")),
            "{}",
            stderr(&o)
        );
        assert!(
            !stdout(&o).contains("throughput"),
            "{flag}: it measured first: {}",
            stdout(&o)
        );
        assert!(started.elapsed().as_secs() < 10, "{:?}", started.elapsed());
    }
    let o = rotorsweep(&[
        "bench",
        "--backend",
        "cpu",
        "--map",
        "examples/small.toml",
        "--refine-compare",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("has no [refine]"), "{}", stderr(&o));
    assert!(!stdout(&o).contains("throughput"));
}

/// `rotorsweep model` on the Jeffcott file of docs/model-file.md: one mode per direction at
/// ωn = √(k/m) = √(1e6/10) = 316.228 rad/s with ζ = c/(2√(k m)) = 200/(2·√1e7) = 0.0316228;
/// `--set` changes it as the closed form says, and a bad file or key is refused by name.
#[test]
fn model_checks_a_model_file_and_prints_its_closed_form_modes() {
    let example = crate::common::model_file_example();
    let dir = tempdir();
    let file = dir.path().join("jeffcott.toml");
    fs::write(&file, example).unwrap();
    let modes = |extra: &[&str]| {
        let mut args = vec!["model", path_str(&file), "--json"];
        args.extend(extra);
        let o = rotorsweep(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        v["modes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| (m["wn_rad_s"].as_f64().unwrap(), m["zeta"].as_f64().unwrap()))
            .collect::<Vec<_>>()
    };
    for (extra, k, c) in [
        (&[][..], 1e6, 200.0),
        (
            &["--set", "shaft.k=4e6", "--set", "shaft_damping.c=0"][..],
            4e6,
            0.0,
        ),
    ] {
        let m = modes(extra);
        assert_eq!(m.len(), 2, "{m:?}");
        let (wn, zeta) = ((k / 10.0f64).sqrt(), c / (2.0 * (k * 10.0f64).sqrt()));
        for (w, z) in m {
            assert!(
                (w / wn - 1.0).abs() < 1e-9 && (z - zeta).abs() < 1e-9,
                "{w} {z} vs {wn} {zeta}"
            );
        }
    }
    // The RK4 guard without the rub: |λ| = √(k/m) for an underdamped node (|λ|² = k/m),
    // and at 100 rad/s ⌈2π·316.23/(100·2.83)⌉ = 8 steps a revolution.
    let args = [
        "model",
        path_str(&file),
        "--json",
        "--set",
        "kr=0",
        "--speed",
        "100",
    ];
    let o = rotorsweep(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let lambda = v["rk4"]["lambda_max_rad_s"].as_f64().unwrap();
    assert!((lambda - 1e5f64.sqrt()).abs() < 1e-9 * lambda, "{lambda}");
    assert_eq!(v["rk4"]["min_steps_per_rev"], 8);
    let o = rotorsweep(&["model", path_str(&file), "--speed", "100"]);
    assert!(
        stdout(&o).contains("at 100 rad/s: at least"),
        "{}",
        stdout(&o)
    );
    refused(
        &["model", path_str(&file), "--speed=-1"],
        "--speed -1: must be finite and > 0 [rad/s]",
    );
    let text = fs::read_to_string(&file).unwrap();
    fs::write(&file, text.replace("c = 200.0", "c = -200.0")).unwrap();
    refused(
        &["model", path_str(&file)],
        "element \"shaft_damping\" (damper): `c` = -200: must be finite and ≥ 0",
    );
    fs::write(&file, &text).unwrap();
    refused(
        &["model", path_str(&file), "--set", "rub.kq=1"],
        "`rub.kq`: a rub has no parameter `kq`",
    );
    refused(
        &["model", path_str(&file), "--preset", "dry"],
        "preset \"dry\" is not in model",
    );
}

/// A bearing unloaded at rest (gravity off) with no stated `guard_deflection` is named: the
/// guard has no bound for its Hertz stiffness. Stating one, or the paper's rotor under
/// gravity, says nothing.
#[test]
fn model_names_a_bearing_the_guard_cannot_bound() {
    let dir = tempdir();
    let file = dir.path().join("bearing.toml");
    fs::write(
        &file,
        r#"
name = "one bearing"
gravity = false
[[node]]
name = "m"
mass = 2.0
[[element]]
kind = "ball_bearing"
name = "b"
between = ["m", "ground"]
balls = 8
outer_race_radius = 0.05
inner_race_radius = 0.03
clearance = 1.0e-6
hertz = 1.0e10
"#,
    )
    .unwrap();
    let warning = "warning: ball bearing \"b\" is unloaded at rest and has no `guard_deflection`";
    let o = rotorsweep(&["model", path_str(&file), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(warning), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["rk4"]["unbounded_bearings"], serde_json::json!(["b"]));
    let o = rotorsweep(&["model", path_str(&file), "--set", "b.guard_deflection=1e-6"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    let o = rotorsweep(&["model", "models/chen2010.toml", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["rk4"]["unbounded_bearings"], serde_json::json!([]));
}

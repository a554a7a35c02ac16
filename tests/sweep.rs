//! The sweep command end to end on the GPU and CPU backends, verify, and bad specs.

use crate::common::{SMALL, path_str, rotorsweep, stderr, tempdir, write_file};
use std::fs;
use std::path::Path;

/// The small sweep of tests/common with the series for spectra.
fn small_with_series() -> String {
    format!("{SMALL}[outputs]\nseries = true\nseries_samples_per_rev = 16\n")
}

fn p2p_columns(dir: &Path) -> Vec<(f64, f64)> {
    let t = crate::common::Csv::read(&dir.join("instances.csv"));
    t.numbers("p2p_x_um")
        .into_iter()
        .zip(t.numbers("p2p_y_um"))
        .collect()
}

#[test]
fn gpu_and_cpu_sweeps_agree_and_verify_passes() {
    let dir = tempdir();
    let spec = write_file(dir.path(), "small.toml", small_with_series());
    let cpu = dir.path().join("cpu");
    let o = rotorsweep(&["sweep", &spec, "--out", path_str(&cpu), "--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("backend cpu"));
    let cpu_p2p = p2p_columns(&cpu);
    assert_eq!(cpu_p2p.len(), 8);
    let header = fs::read_to_string(cpu.join("instances.csv")).unwrap();
    assert!(header.starts_with(
        "index,speed_rad_s,kt,kr,status,p2p_x_um,p2p_y_um,r_max_um,rub_fraction,max_rub_force_n"
    ));
    for api in crate::common::gpu_cli_apis() {
        let gpu = dir.path().join(format!("gpu-{api}"));
        let o = rotorsweep(&[
            "sweep",
            &spec,
            "--out",
            path_str(&gpu),
            "--backend",
            "gpu",
            "--gpu-backend",
            &api,
        ]);
        assert!(o.status.success(), "{api}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("backend gpu-{api}")),
            "{}",
            stderr(&o)
        );
        for ((gx, gy), (cx, cy)) in p2p_columns(&gpu).iter().zip(&cpu_p2p) {
            assert!(
                (gx - cx).abs() <= 0.01 * cx,
                "{api}: p2p x {gx} vs cpu {cx}"
            );
            assert!(
                (gy - cy).abs() <= 0.01 * cy,
                "{api}: p2p y {gy} vs cpu {cy}"
            );
            // Much closer than the 1 % the issue asks: f32 on both sides.
            assert!((gx - cx).abs() <= 1e-4 * cx);
        }
        let manifest: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(gpu.join("manifest.json")).unwrap()).unwrap();
        assert_eq!(manifest["instance_count"], 8);
        assert_eq!(manifest["backend"]["name"], format!("gpu-{api}"));
        assert!(manifest["backend"]["adapter"]["name"].is_string());
        assert_eq!(manifest["precision"], "f32");
        assert!(manifest["timings"]["total_s"].as_f64().unwrap() > 0.0);
        assert_eq!(
            manifest["files"]["poincare"]["shape"],
            serde_json::json!([8, 30, 4])
        );
        assert_eq!(
            manifest["files"]["series"]["shape"],
            serde_json::json!([8, 480, 2])
        );
        let v = rotorsweep(&["verify", path_str(&gpu), "--samples", "5", "--seed", "7"]);
        assert!(
            v.status.success(),
            "verify on {api}: {}{}",
            crate::common::stdout(&v),
            stderr(&v)
        );
        let report: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(gpu.join("verify.json")).unwrap()).unwrap();
        assert_eq!(report["passed"], true);
        assert_eq!(report["checks"].as_array().unwrap().len(), 5);
    }
}

#[test]
fn npy_arrays_hold_what_the_run_computed() {
    let dir = tempdir();
    let spec = write_file(dir.path(), "small.toml", small_with_series());
    let out = dir.path().join("out");
    let o = rotorsweep(&["sweep", &spec, "--out", path_str(&out), "--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = fs::read(out.join("poincare.npy")).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    assert_eq!(npy.shape(), &[8, 30, 4]);
    let values: Vec<f32> = npy.into_vec().unwrap();
    assert!(
        values.iter().all(|v| v.is_finite()),
        "a NaN or infinite point"
    );
    // Each instance's points are those of the RK4 f32 twin run here in the test (the CPU
    // backend is that twin), converted to physical units as the README states: x, y [µm]
    // and v = w·L·ω [mm/s].
    let results = rotorsweep::results::Results::open(&out).unwrap();
    let plan = &results.plan;
    for g in [0usize, 3, 7] {
        let setup = rotorsweep::instance::InstanceSetup::of_plan(plan, g as u64).unwrap();
        let r =
            rotorsweep::instance::twin::integrate_instance::<f32>(&setup, &plan.integration, 1e-2);
        let (_, speed) = plan.instance(g as u64);
        for (k, q) in r.poincare.iter().enumerate() {
            let at = |j: usize| values[(g * 30 + k) * 4 + j];
            assert_eq!(at(0), q[0] as f32, "instance {g} revolution {k} x");
            assert_eq!(at(1), q[1] as f32, "instance {g} revolution {k} y");
            let vx = q[2] * 1e-6 * speed * 1e3;
            assert!(
                (at(2) as f64 - vx).abs() <= 1e-6 * vx.abs().max(1.0),
                "instance {g} revolution {k}: vx {} against {vx}",
                at(2)
            );
        }
        // …and the x of the points lies within the instance's p2p band.
        let xs: Vec<f32> = (0..30).map(|k| values[(g * 30 + k) * 4]).collect();
        let spread = xs.iter().cloned().fold(f32::MIN, f32::max)
            - xs.iter().cloned().fold(f32::MAX, f32::min);
        assert!(
            spread as f64 <= p2p_columns(&out)[g].0 + 1e-6,
            "instance {g}"
        );
        assert!(xs.iter().any(|&x| x != 0.0), "instance {g}: all zero");
    }
}

#[test]
fn explicit_gpu_without_an_adapter_is_a_clear_error() {
    let dir = tempdir();
    let spec = write_file(dir.path(), "small.toml", small_with_series());
    let out = dir.path().join("out");
    // No Direct3D 12 adapter exists on Linux.
    let o = rotorsweep(&[
        "sweep",
        &spec,
        "--out",
        path_str(&out),
        "--backend",
        "gpu",
        "--gpu-backend",
        "dx12",
    ]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("--backend gpu") && err.contains("no GPU adapter"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
    // auto falls back to the CPU and says so.
    let o = rotorsweep(&["sweep", &spec, "--out", path_str(&out), "--backend", "auto"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_specs_are_refused_before_anything_runs() {
    let dir = tempdir();
    let cases: &[(&str, &str)] = &[
        (
            "[axes]\nspeed = [1000.0]\n[integration]\nsteps = 3\n",
            "steps",
        ),
        ("[axes]\nspeed = []\n", "axes.speed"),
        (
            "[axes]\nspeed = { start = 100.0, stop = 200.0, num = 0 }\n",
            "axes.speed.num",
        ),
        ("[axes]\nspeed = [1000.0, nan]\n", "axes.speed[1]"),
        ("[axes]\nspeed = [1000.0]\nkt = [-1.0]\n", "kt"),
        ("[axes]\nspeed = [1000.0]\nktt = [1.0]\n", "ktt"),
        ("[axes]\nspeed = [-5.0]\n", "axes.speed"),
        ("[axes]\nkt = [2.5e6]\n", "speed axis"),
        (
            "[axes]\nspeed = [1000.0]\nkt = [2.5e6]\nktRH = [2.5e6]\n",
            "ktRH",
        ),
        ("[params]\nf = -0.1\n[axes]\nspeed = [1000.0]\n", "`f`"),
        ("preset = \"nope\"\n[axes]\nspeed = [1000.0]\n", "nope"),
        (
            "[axes]\nspeed = [500.0]\n[integration]\nsteps_per_rev = 8\n",
            "stability limit",
        ),
        (
            "[axes]\nspeed = [1000.0]\n[integration]\nsampled_revs = 0\n",
            "sampled_revs",
        ),
        (
            "[axes]\nspeed = [1000.0]\nkr = { start = 0.0, stop = 1e8, num = 4, scale = \"log\" }\n",
            "log",
        ),
        (
            "[axes]\nspeed = [1000.0]\n[outputs]\nseries = true\nseries_samples_per_rev = 7\n",
            "series_samples_per_rev",
        ),
    ];
    for (k, (text, needle)) in cases.iter().enumerate() {
        let spec = write_file(dir.path(), &format!("bad{k}.toml"), text);
        let out = dir.path().join(format!("out{k}"));
        let o = rotorsweep(&["sweep", &spec, "--out", path_str(&out), "--backend", "cpu"]);
        let err = stderr(&o);
        assert!(!o.status.success(), "case {k} ran: {text}");
        assert!(
            err.contains(needle),
            "case {k}: {err:?} does not name {needle:?}"
        );
        assert!(!out.exists(), "case {k} left output");
    }
}

#[test]
fn a_non_empty_output_directory_is_refused() {
    let dir = tempdir();
    let spec = write_file(dir.path(), "small.toml", small_with_series());
    let out = dir.path().join("out");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("keep.txt"), "x").unwrap();
    let o = rotorsweep(&["sweep", &spec, "--out", path_str(&out), "--backend", "cpu"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("not empty"), "{}", stderr(&o));
    assert_eq!(fs::read_dir(&out).unwrap().count(), 1);
}

/// The full spectrum's columns: the forward and backward 1X of each instance's orbit equal a
/// Hann-windowed DFT of x + i·y at ±1X computed here from series.npy (the test's own sums,
/// not analysis::spectrum), the whirl is the dominant side's, runup.csv's come from the
/// bins' own sums, and `plot --kind fullspectrum` draws one instance.
#[test]
fn the_full_spectrum_columns_are_the_orbits_forward_and_backward_1x() {
    use crate::common::{Csv, sweep};
    let dir = tempdir();
    let spec = "preset = \"paper_printed\"\n[axes]\nspeed = [600.0, 900.0, 1500.0]\n\
                kt = [2.5e7]\nkr = [0.0, 1.25e8]\n[integration]\nsteps_per_rev = 128\n\
                transient_revs = 200\nsampled_revs = 32\n[outputs]\nseries = true\n\
                series_samples_per_rev = 16\nplots = false\n";
    let out = sweep(dir.path(), "whirl", spec, &["--backend", "cpu"]);
    let rows = Csv::read(&out.join("instances.csv"));
    let results = rotorsweep::results::Results::open(&out).unwrap();
    let (spr, revs) = (16usize, 32usize);
    let n = spr * revs;
    let mut elliptical = 0;
    for k in 0..rows.rows.len() {
        let s = results.series_of(k).unwrap();
        let mean = |j: usize| s.iter().map(|p| p[j]).sum::<f64>() / n as f64;
        let (mx, my) = (mean(0), mean(1));
        let w = |j: usize| 0.5 - 0.5 * (std::f64::consts::TAU * j as f64 / n as f64).cos();
        let gain: f64 = (0..n).map(w).sum();
        // |Σ w z e^{∓iθ_j}| / Σ w with θ_j = 2π·j·bin/n, z = x + iy, at the 1X bin (revs) and
        // its neighbours: the largest within one bin of 1X, as the amplitude columns read.
        let bin = |sign: f64, bin: usize| {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, p) in s.iter().enumerate() {
                let th = sign * std::f64::consts::TAU * (j * bin) as f64 / n as f64;
                let (zr, zi) = ((p[0] - mx) * w(j), (p[1] - my) * w(j));
                re += zr * th.cos() + zi * th.sin();
                im += zi * th.cos() - zr * th.sin();
            }
            re.hypot(im) / gain
        };
        let side = |sign: f64| {
            (revs - 1..=revs + 1)
                .map(|k| bin(sign, k))
                .fold(0.0, f64::max)
        };
        let (fwd, bwd) = (side(1.0), side(-1.0));
        let (f, b) = (rows.numbers("fwd_1x_um")[k], rows.numbers("bwd_1x_um")[k]);
        assert!((f - fwd).abs() <= 1e-9 * fwd, "row {k}: {f} against {fwd}");
        assert!((b - bwd).abs() <= 1e-9 * fwd, "row {k}: {b} against {bwd}");
        if bwd > 0.05 * fwd {
            elliptical += 1;
        }
        // The isotropic-looking orbits of this rotor whirl forward, with the rotation.
        assert_eq!(rows.cell(k, "whirl"), "forward", "row {k}");
    }
    // The bearing's anisotropy makes some orbits elliptical: backward components there.
    assert!(elliptical >= 1, "no instance with a backward 1X");
    let o = rotorsweep(&[
        "plot",
        path_str(&out),
        "--kind",
        "fullspectrum",
        "--instance",
        "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("plots/fullspectrum_3.png").is_file());
}

/// The r.m.s. casing velocity [mm/s] of `casing` [m/s², x and y] sampled every `dt`, the
/// larger direction's, by hand: a DFT of the mean-free samples, each line in 10–1000 Hz
/// divided by 2πf.
fn casing_rms_by_hand(casing: &[[f64; 2]], dt: f64) -> f64 {
    let n = casing.len();
    let rms = |c: usize| {
        let mean = casing.iter().map(|a| a[c]).sum::<f64>() / n as f64;
        let mut square = 0.0;
        for line in 1..n / 2 {
            let f = line as f64 / (n as f64 * dt);
            if !(10.0..=1000.0).contains(&f) {
                continue;
            }
            let (mut re, mut im) = (0.0, 0.0);
            for (j, a) in casing.iter().enumerate() {
                let th = std::f64::consts::TAU * (line * j) as f64 / n as f64;
                re += (a[c] - mean) * th.cos();
                im -= (a[c] - mean) * th.sin();
            }
            let v = 2.0 * re.hypot(im) / n as f64 / (std::f64::consts::TAU * f);
            square += v * v / 2.0;
        }
        1e3 * square.sqrt()
    };
    rms(0).max(rms(1))
}

/// The zones by hand: the shaft's from the larger p2p against 4800/√n, 9000/√n, 13200/√n µm;
/// the casing's from a DFT of casing.npy written here — each line in 10–1000 Hz divided by
/// 2πf, r.m.s. — against ISO 10816-3's group 2 rigid table (1.4, 2.8, 4.5 mm/s); per
/// speed bin of a ramp the same. `verify` names an edited zone.
#[test]
fn the_zones_are_the_standards_boundaries_applied_by_hand() {
    use crate::common::{Csv, edit_cell, sweep};
    let zone = |v: f64, b: [f64; 3]| {
        ["A", "B", "C", "D"][b.iter().filter(|&&x| v >= x).count()].to_string()
    };
    let shaft = |speed: f64, p2p: f64| {
        let n = speed * 60.0 / std::f64::consts::TAU;
        zone(p2p, [4800.0, 9000.0, 13200.0].map(|c| c / n.sqrt()))
    };
    let dir = tempdir();
    let spec = "preset = \"paper_printed\"\n[axes]\nspeed = [800.0, 1200.0, 1800.0]\n\
                kt = [2.5e7]\nkr = [0.0, 1.25e8]\n[integration]\nsteps_per_rev = 128\n\
                transient_revs = 200\nsampled_revs = 32\n[outputs]\nseries = true\n\
                series_samples_per_rev = 32\ncasing_acceleration = true\nplots = false\n\
                [assessment]\nmachine_group = 2\nsupport = \"rigid\"\n";
    let out = sweep(dir.path(), "zones", spec, &["--backend", "cpu"]);
    let rows = Csv::read(&out.join("instances.csv"));
    let results = rotorsweep::results::Results::open(&out).unwrap();
    let mut seen = std::collections::BTreeSet::new();
    let mut seen_casing = std::collections::BTreeSet::new();
    for k in 0..rows.rows.len() {
        let speed = rows.numbers("speed_rad_s")[k];
        let p2p = rows.numbers("p2p_x_um")[k].max(rows.numbers("p2p_y_um")[k]);
        assert_eq!(rows.cell(k, "zone_shaft"), shaft(speed, p2p), "row {k}");
        seen.insert(rows.cell(k, "zone_shaft").to_string());
        let casing = results.casing_of(k).unwrap();
        let dt = std::f64::consts::TAU / (speed * 32.0);
        let v = casing_rms_by_hand(&casing, dt);
        assert_eq!(
            rows.cell(k, "zone_casing"),
            zone(v, [1.4, 2.8, 4.5]),
            "row {k}: {v} mm/s"
        );
        seen_casing.insert(rows.cell(k, "zone_casing").to_string());
    }
    assert!(seen.len() >= 2, "the shaft zones seen: {seen:?}");
    assert!(
        seen_casing.len() >= 2,
        "the casing zones seen: {seen_casing:?}"
    );
    // An edited zone is named by verify.
    edit_cell(&out.join("instances.csv"), 3, "zone_shaft", |_| "D".into());
    let o = rotorsweep(&["verify", path_str(&out), "--instances", "3"]);
    assert!(!o.status.success());
    assert!(
        crate::common::stdout(&o).contains("zone_shaft"),
        "{}",
        crate::common::stdout(&o)
    );
    // A ramp's bins: the casing of bin k is its revolutions, from the first to start at or
    // after the ramp passed the bin's lower edge: (ω_k² − ω_0²)/(2α) of shaft angle.
    let ramp = "preset = \"paper_printed\"\n[ramp]\nfrom = 600.0\nto = 2200.0\nbin_width = 40.0\n\
                [axes]\nramp_rate = [200.0]\nkt = [2.5e7]\nkr = [1.25e8]\n[integration]\n\
                steps_per_rev = 128\ntransient_revs = 50\n[outputs]\nplots = false\n\
                series = true\nseries_samples_per_rev = 32\ncasing_acceleration = true\n\
                [assessment]\noperating_range = [1400.0, 1800.0]\nmachine_group = 2\n\
                support = \"rigid\"\n";
    let out = sweep(dir.path(), "ramp", ramp, &["--backend", "cpu"]);
    let bins = Csv::read(&out.join("runup.csv"));
    let results = rotorsweep::results::Results::open(&out).unwrap();
    let casing = results.casing_of(0).unwrap();
    let start = |k: usize| {
        let w = 600.0 + 40.0 * k as f64;
        let turns = (w * w - 600.0 * 600.0) / (2.0 * 200.0) / std::f64::consts::TAU;
        ((turns - 1e-9).ceil() as usize * 32).min(casing.len())
    };
    let mut zones = std::collections::BTreeSet::new();
    let mut casing_zones = std::collections::BTreeSet::new();
    for k in 0..bins.rows.len() {
        let p2p = bins.numbers("p2p_x_um")[k].max(bins.numbers("p2p_y_um")[k]);
        if p2p.is_nan() {
            continue;
        }
        let speed = bins.numbers("speed_rad_s")[k];
        assert_eq!(bins.cell(k, "zone_shaft"), shaft(speed, p2p), "bin {k}");
        let dt = std::f64::consts::TAU / (speed * 32.0);
        let v = casing_rms_by_hand(&casing[start(k)..start(k + 1)], dt);
        assert_eq!(
            bins.cell(k, "zone_casing"),
            zone(v, [1.4, 2.8, 4.5]),
            "bin {k}: {v} mm/s"
        );
        zones.insert(bins.cell(k, "zone_shaft").to_string());
        casing_zones.insert(bins.cell(k, "zone_casing").to_string());
    }
    assert!(casing_zones.len() >= 2, "{casing_zones:?}");
    // verify checks each bin's zones: an edited one is named.
    edit_cell(&out.join("runup.csv"), 20, "zone_casing", |z| {
        if z == "D" { "A" } else { "D" }.into()
    });
    let o = rotorsweep(&["verify", path_str(&out)]);
    assert!(!o.status.success());
    let text = crate::common::stdout(&o);
    assert!(text.contains("runup.csv bin 20 zone_casing"), "{text}");
    assert!(zones.len() >= 3, "{zones:?}");
}

/// The run's summary line counts the instances that settled early (docs/model.md §6.3) and,
/// with λ off, says why tori never do: a fig6e speed sweep settles none of its six without
/// λ, one with it (at 800 rad/s, after 75 revolutions).
#[test]
fn the_summary_says_how_many_settled_and_that_tori_need_lambda() {
    let dir = tempdir();
    let spec = |extra: &str| {
        format!(
            "preset = \"fig6e\"\n[axes]\nspeed = {{ start = 800.0, stop = 1800.0, num = 6 }}\n\
             [outputs]\nplots = false\n{extra}"
        )
    };
    let run = |name: &str, extra: &str| -> (String, Vec<String>) {
        let spec = write_file(dir.path(), &format!("{name}.toml"), spec(extra));
        let out = dir.path().join(name);
        let o = rotorsweep(&["sweep", &spec, "--out", path_str(&out), "--backend", "cpu"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let settled = crate::common::Csv::read(&out.join("instances.csv"))
            .column("settled_rev")
            .into_iter()
            .map(String::from)
            .collect();
        (stderr(&o), settled)
    };
    let (off, settled) = run("no-lambda", "");
    assert!(
        off.contains(", 0 of 6 settled early (settling needs lyapunov = true for tori);"),
        "{off}"
    );
    assert!(settled.iter().all(|s| s == "100"), "{settled:?}");
    let (on, settled) = run("lambda", "lyapunov = true\n");
    let early = settled.iter().filter(|s| *s != "100").count();
    assert_eq!(early, 1, "{settled:?}");
    assert!(on.contains(", 1 of 6 settled early;"), "{on}");
    assert!(!on.contains("needs lyapunov"), "{on}");
    // With settling off nothing is said of it.
    let (none, _) = run("off", "[integration]\nsettle = \"off\"\n");
    assert!(!none.contains("settled early"), "{none}");
}

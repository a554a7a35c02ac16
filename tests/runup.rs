//! Run-up and coast-down (docs/model.md §10): the shaft angle exact at the end of a long ramp, a
//! slow ramp equal to the steady amplitude curve, the classical ramp-through-resonance
//! shifts, the GPU, the CPU and the RKF45 reference agreeing on the order-tracked 1X, the
//! four figure kinds, and the limits a ramp is refused at.
//!
//! The rotor is the Fig. 6b structure (kt 2.5e7 N/m) without rub unless a test says: its
//! steady 1X peaks at ≈ 1160 rad/s (a constant-speed sweep here finds it).

use crate::common::{assert_refused, path_str, rotorsweep, stderr, sweep, tempdir, write_file};
use rotorsweep::instance::twin::{ramp_drive, ramp_half_steps};
use rotorsweep::model::phase::RotorTable;
use rotorsweep::model::ramp::{Ramp, RampCoeffs};
use std::collections::HashMap;
use std::f64::consts::TAU;
use std::path::Path;

/// A CSV file as rows of named cells.
fn table(path: &Path) -> Vec<HashMap<String, String>> {
    crate::common::Csv::read(path).records()
}

fn num(row: &HashMap<String, String>, key: &str) -> f64 {
    row[key].parse().unwrap_or(f64::NAN)
}

/// The runup.csv rows of instance `g`: (speed, amp 1X).
fn one_x(dir: &Path, g: usize) -> Vec<(f64, f64)> {
    table(&dir.join("runup.csv"))
        .iter()
        .filter(|r| r["index"] == g.to_string())
        .map(|r| (num(r, "speed_rad_s"), num(r, "amp_1x_um")))
        .filter(|b| b.1.is_finite())
        .collect()
}

fn ramp_spec(from: f64, to: f64, rates: &str, kr: f64, extra: &str) -> String {
    format!(
        "preset = \"paper_printed\"\n[ramp]\nfrom = {from:?}\nto = {to:?}\nbin_width = 10.0\n\
         [axes]\nramp_rate = {rates}\nkt = [2.5e7]\nkr = [{kr:?}]\n\
         [integration]\nsteps_per_rev = 128\ntransient_revs = 50\n{extra}"
    )
}

/// The steady 1X amplitude against speed from a constant-speed sweep (amp_1x_um).
fn steady_curve(dir: &Path) -> Vec<(f64, f64)> {
    let spec = "preset = \"paper_printed\"\n[axes]\n\
                speed = { start = 1000.0, stop = 1350.0, num = 36 }\nkt = [2.5e7]\nkr = [0.0]\n\
                [integration]\nsteps_per_rev = 128\ntransient_revs = 300\nsampled_revs = 64\n\
                [outputs]\nseries = true\nseries_samples_per_rev = 32\nplots = false\n";
    let out = sweep(dir, "steady", spec, &["--backend", "cpu"]);
    table(&out.join("instances.csv"))
        .iter()
        .map(|r| (num(r, "speed_rad_s"), num(r, "amp_1x_um")))
        .collect()
}

fn interpolate(curve: &[(f64, f64)], x: f64) -> f64 {
    let k = curve.partition_point(|p| p.0 < x).clamp(1, curve.len() - 1);
    let (a, b) = (curve[k - 1], curve[k]);
    a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
}

fn peak(curve: &[(f64, f64)]) -> (f64, f64) {
    curve
        .iter()
        .copied()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap()
}

#[test]
fn the_angle_at_the_end_of_a_long_ramp_is_the_closed_form() {
    // 100 → 3000 rad/s at 2 rad/s²: ≈ 3.6e5 revolutions, 9.2e7 steps at N = 256.
    let ramp = Ramp {
        from: 100.0,
        to: 3000.0,
        rate: 2.0,
    };
    let n = 256u32;
    let revs = ramp.revolutions() as u32;
    // The twin's drive (the kernel's line for line) at the last stage of the ramp's last
    // step, in f32: the half-step count of the twin's clock, the rotor from its table.
    let half = ramp_half_steps(revs - 1, n, n - 1) + 2;
    assert_eq!(
        half,
        revs * n * 2,
        "the last stage ends the last revolution"
    );
    let table = RotorTable::new(n).cast::<f32>();
    let (cos, sin) = (table.cos[2 * n as usize], table.sin[2 * n as usize]);
    let coeffs = RampCoeffs::new(&ramp, 1.0);
    let c32 = RampCoeffs {
        w0_sq: coeffs.w0_sq as f32,
        two_alpha: coeffs.two_alpha as f32,
        inv_rate: coeffs.inv_rate as f32,
        alpha: coeffs.alpha as f32,
        me: 1.0f32,
    };
    let drive = ramp_drive(&c32, half, n, cos, sin);
    // The closed form: the time at which ω0 t + α t²/2 reaches the ramp's whole revolutions.
    let angle = revs as f64 * TAU;
    let t = (-ramp.from + (ramp.from.powi(2) + 2.0 * ramp.alpha() * angle).sqrt()) / ramp.alpha();
    let omega = ramp.from + ramp.alpha() * t;
    let speed = drive.k as f64 * ramp.from;
    assert!(
        (speed - omega).abs() < 1e-6 * omega,
        "ω {speed} vs the closed form {omega}"
    );
    // The imbalance force: m e (ω² cos φ + α sin φ, ω² sin φ − α cos φ) at φ(t).
    let (fx, fy) = (
        omega * omega * angle.cos() + ramp.alpha() * angle.sin(),
        omega * omega * angle.sin() - ramp.alpha() * angle.cos(),
    );
    let f = fx.hypot(fy);
    assert!(
        (drive.imbalance.0 as f64 - fx).abs() < 2e-6 * f,
        "{:?} vs {fx}",
        drive.imbalance
    );
    assert!(
        (drive.imbalance.1 as f64 - fy).abs() < 2e-6 * f,
        "{:?} vs {fy}",
        drive.imbalance
    );
    // The guard has teeth: time accumulated in f32 step by step misses the end by far more.
    let mut t32 = 0f32;
    let dphi = (TAU / n as f64) as f32;
    for k in 0..(revs * n) {
        let w = ((ramp.from.powi(2) + 2.0 * ramp.alpha() * (k as f64 + 0.5) * dphi as f64).sqrt())
            as f32;
        t32 += dphi / w;
    }
    let naive = ramp.from * t32 as f64 + 0.5 * ramp.alpha() * (t32 as f64).powi(2);
    assert!(
        (naive - angle).abs() > 1e3 * 1e-6 * angle,
        "f32 accumulation: {naive} vs {angle}"
    );
}

#[test]
fn a_steep_ramp_mid_revolution_drives_as_the_closed_form() {
    // 100 → 3000 rad/s at 1e5 rad/s² (about 7 revolutions): at the start α = 10 ω². The
    // second stage (half step 2j + 1) of step j = 85 of the ramp's revolution 1, at N = 256:
    // the shaft 1 + 171/512 revolutions from the ramp's start, nowhere near a whole one,
    // where α is still 6 % of ω² (at a revolution's end of a slow ramp it is 1e-7).
    let ramp = Ramp {
        from: 100.0,
        to: 3000.0,
        rate: 1e5,
    };
    let (n, rev, step) = (256u32, 1u32, 85u32);
    assert!(ramp.revolutions() > rev as u64 + 1, "the ramp is still on");
    let half = ramp_half_steps(rev, n, step) + 1;
    assert_eq!(half, 2 * (256 + 85) + 1, "the twin's clock, by hand");
    let table = RotorTable::new(n);
    let j = (half % (2 * n)) as usize;
    let coeffs = RampCoeffs::new(&ramp, 1.0);
    let drive = ramp_drive(&coeffs, half, n, table.cos[j], table.sin[j]);
    // The closed form: φ = half·π/N, t from φ = ω0 t + α t²/2, ω = ω0 + α t.
    let phi = half as f64 * std::f64::consts::PI / n as f64;
    let alpha = ramp.alpha();
    let t = (-ramp.from + (ramp.from.powi(2) + 2.0 * alpha * phi).sqrt()) / alpha;
    let omega = ramp.from + alpha * t;
    assert!(
        alpha > 0.05 * omega * omega,
        "the α terms matter: α {alpha}, ω² {}",
        omega * omega
    );
    let close = |a: f64, b: f64, scale: f64, what: &str| {
        assert!(
            (a - b).abs() < 1e-12 * scale,
            "{what}: {a} vs the closed form {b}"
        )
    };
    close(drive.k * ramp.from, omega, omega, "ω");
    close(
        drive.drag,
        alpha / (omega * omega),
        alpha / (omega * omega),
        "α/ω²",
    );
    let (fx, fy) = (
        omega * omega * phi.cos() + alpha * phi.sin(),
        omega * omega * phi.sin() - alpha * phi.cos(),
    );
    let f = fx.hypot(fy);
    close(drive.imbalance.0, fx, f, "imbalance x");
    close(drive.imbalance.1, fy, f, "imbalance y");
    // Without the α terms the force would be off by α: 6 % of it here.
    let without = (omega * omega * phi.cos() - fx).hypot(omega * omega * phi.sin() - fy);
    assert!(without > 0.05 * f, "{without} of {f}");
}

#[test]
fn a_slow_ramp_follows_the_steady_amplitude_curve_and_peaks_at_the_critical() {
    let dir = tempdir();
    let steady = steady_curve(dir.path());
    let (critical, steady_peak) = peak(&steady);
    assert!(
        (1100.0..1250.0).contains(&critical),
        "steady critical {critical}"
    );
    // 20 rad/s²: α/ω_c² ≈ 1.5e-5, far below the damping (quasi-static). Each 10 rad/s bin
    // averages its 1X over ≈ 90 revolutions; the steady curve is interpolated between its
    // 10 rad/s points. Tolerance: 3 % of the steady peak per bin (the bin average over a
    // peak of ≈ 100 rad/s half-width and the interpolation, ≈ 1 %, with margin); the peak
    // within one bin width plus one grid step of the steady critical.
    let extra = "[outputs]\nplots = false\n";
    let out = sweep(
        dir.path(),
        "slow",
        &ramp_spec(1000.0, 1350.0, "[20.0]", 0.0, extra),
        &["--backend", "cpu"],
    );
    let bins = one_x(&out, 0);
    assert!(bins.len() > 30, "{} bins", bins.len());
    for &(w, a) in &bins {
        if (1005.0..1345.0).contains(&w) {
            let s = interpolate(&steady, w);
            assert!(
                (a - s).abs() < 0.03 * steady_peak,
                "at {w} rad/s: ramp 1X {a} µm, steady {s} µm"
            );
        }
    }
    let (w_peak, a_peak) = peak(&bins);
    assert!(
        (w_peak - critical).abs() <= 20.0,
        "slow ramp peaks at {w_peak}, steady at {critical}"
    );
    assert!(
        (a_peak - steady_peak).abs() < 0.03 * steady_peak,
        "{a_peak} vs {steady_peak}"
    );
}

#[test]
fn a_fast_run_up_peaks_later_and_lower_and_a_coast_down_earlier() {
    let dir = tempdir();
    let extra = "[outputs]\nplots = false\n";
    // The classical ramp-through-resonance result: passing the critical faster than the
    // response can build up, the peak comes after the critical on the way up, before it on
    // the way down, and lower. α/ω_c² = 7e-3 up, 1.5e-3 down (the bearing's hardening lets a
    // run-up ride the upper branch: it needs the faster ramp to show the drop).
    let up = sweep(
        dir.path(),
        "up",
        &ramp_spec(800.0, 1600.0, "[20.0, 10000.0]", 0.0, extra),
        &["--backend", "cpu"],
    );
    let down = sweep(
        dir.path(),
        "down",
        &ramp_spec(1600.0, 800.0, "[20.0, 2000.0]", 0.0, extra),
        &["--backend", "cpu"],
    );
    let rows = |d: &Path| table(&d.join("instances.csv"));
    let (u, d) = (rows(&up), rows(&down));
    let (slow_up, fast_up) = (&u[0], &u[1]);
    let (slow_down, fast_down) = (&d[0], &d[1]);
    let speed = |r: &HashMap<String, String>| num(r, "peak_speed_rad_s");
    let amp = |r: &HashMap<String, String>| num(r, "peak_amp_1x_um");
    assert!(
        speed(fast_up) > speed(slow_up) + 50.0,
        "up: {} vs {}",
        speed(fast_up),
        speed(slow_up)
    );
    assert!(
        amp(fast_up) < 0.9 * amp(slow_up),
        "up: {} vs {}",
        amp(fast_up),
        amp(slow_up)
    );
    assert!(
        speed(fast_down) < speed(slow_down) - 20.0,
        "down: {} vs {}",
        speed(fast_down),
        speed(slow_down)
    );
    assert!(
        amp(fast_down) < 0.9 * amp(slow_down),
        "down: {} vs {}",
        amp(fast_down),
        amp(slow_down)
    );
    // Without rub the rub columns are empty.
    assert!(
        slow_up["rub_onset_speed_rad_s"].is_empty() && slow_up["rub_end_speed_rad_s"].is_empty()
    );
}

#[test]
fn three_rates_run_on_the_gpu_and_the_cpu_verify_and_draw_the_four_kinds() {
    let dir = tempdir();
    // The Fig. 6b condition (kr 2.5e7: the disk rubs), its critical region.
    let extra =
        "[outputs]\nseries = true\nseries_samples_per_rev = 32\ncasing_acceleration = true\n";
    let spec = ramp_spec(1000.0, 1500.0, "[20.0, 200.0, 2000.0]", 2.5e7, extra);
    let mut runs = vec![(
        "cpu".to_string(),
        sweep(dir.path(), "cpu", &spec, &["--backend", "cpu"]),
    )];
    for api in &crate::common::gpu_cli_apis() {
        let out = sweep(
            dir.path(),
            api,
            &spec,
            &["--backend", "gpu", "--gpu-backend", api],
        );
        runs.push((api.clone(), out));
    }
    let cpu_bins: Vec<Vec<(f64, f64)>> = (0..3).map(|g| one_x(&runs[0].1, g)).collect();
    let casing_of = |d: &Path| {
        rotorsweep::results::Results::open(d)
            .unwrap()
            .casing
            .expect("casing.npy")
    };
    let cpu_casing = casing_of(&runs[0].1);
    let casing_scale = cpu_casing
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for (name, out) in &runs {
        let rows = table(&out.join("instances.csv"));
        assert_eq!(rows.len(), 3);
        let peaks: Vec<f64> = rows.iter().map(|r| num(r, "peak_speed_rad_s")).collect();
        assert!(
            peaks[2] > peaks[0],
            "{name}: the 2000 rad/s² ramp peaks at {}, the 20 at {}",
            peaks[2],
            peaks[0]
        );
        assert!(
            rows.iter().all(|r| !r["rub_onset_speed_rad_s"].is_empty()),
            "{name}: the disk rubs"
        );
        let runup = table(&out.join("runup.csv"));
        assert_eq!(
            runup.len(),
            3 * 50,
            "{name}: 50 bins of 10 rad/s per instance"
        );
        // The four figure kinds, drawn after the sweep.
        for stem in ["bode", "polar", "runup_0", "runup_0_hz", "orbit_0"] {
            let found = std::fs::read_dir(out.join("plots"))
                .unwrap()
                .any(|e| e.unwrap().file_name().to_string_lossy().starts_with(stem));
            assert!(found, "{name}: no {stem} figure");
        }
        // The waterfall in full-spectrum form (forward and backward whirl).
        let o = rotorsweep(&[
            "plot",
            path_str(out),
            "--kind",
            "runup",
            "--instance",
            "0",
            "--full",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        for stem in ["runup_0_full", "runup_0_full_hz"] {
            crate::figures::assert_real_png(&out.join(format!("plots/{stem}.png")));
        }
        // The interference view of one instance.
        let o = rotorsweep(&[
            "plot",
            path_str(out),
            "--kind",
            "campbell",
            "--instance",
            "1",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        crate::figures::assert_real_png(&out.join("plots/campbell_1.png"));
        // f32 on the GPU against f32 on the CPU: the same arithmetic, different rounding;
        // this stable ramp keeps them within 1e-3 of the peak in every bin.
        for (g, cpu) in cpu_bins.iter().enumerate() {
            let bins = one_x(out, g);
            let scale = peak(cpu).1;
            assert_eq!(bins.len(), cpu.len());
            for (a, b) in bins.iter().zip(cpu) {
                assert!(
                    (a.1 - b.1).abs() < 1e-3 * scale,
                    "{name}, instance {g} at {}: {} vs {}",
                    a.0,
                    a.1,
                    b.1
                );
            }
        }
        // The casing acceleration over the ramps, GPU f32 against CPU f32: within 1e-3 of its
        // largest value (the rub reaction included).
        let casing = casing_of(out);
        assert_eq!(casing.len(), cpu_casing.len());
        let worst = casing
            .iter()
            .zip(&cpu_casing)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            worst < 1e-3 * casing_scale,
            "{name}: casing {worst} m/s² of {casing_scale}"
        );
        // The reference re-runs every instance on RKF45 f64 and the RK4 f64 twin.
        let o = rotorsweep(&["verify", path_str(out), "--samples", "3"]);
        assert!(o.status.success(), "{name}: verify: {}", stderr(&o));
    }
}

#[test]
fn verify_catches_a_wrong_bin() {
    let dir = tempdir();
    let spec = ramp_spec(
        1000.0,
        1300.0,
        "[2000.0]",
        0.0,
        "[outputs]\nplots = false\n",
    );
    let out = sweep(dir.path(), "ramp", &spec, &["--backend", "cpu"]);
    // A ramp's instances have no class: --class is refused saying why.
    let o = rotorsweep(&["verify", path_str(&out), "--class", "chaotic"]);
    assert_refused(
        &o,
        "holds a ramp sweep, whose instances have no class",
        "--class",
    );
    let path = out.join("runup.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // Bin 10's 1X raised by 1 % of itself (a few tenths of a µm).
    let mut cells: Vec<String> = lines[11].split(',').map(String::from).collect();
    cells[3] = (cells[3].parse::<f64>().unwrap() * 1.01).to_string();
    lines[11] = cells.join(",");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let o = rotorsweep(&["verify", path_str(&out), "--samples", "1"]);
    let e = stderr(&o);
    assert!(!o.status.success(), "verify passed an edited runup.csv");
    assert!(e.contains("runup.csv bin 10 (1X"), "{e}");
}

#[test]
fn ramps_past_the_limits_are_refused_naming_them() {
    let dir = tempdir();
    let run = |name: &str, spec: &str| {
        let path = write_file(dir.path(), &format!("{name}.toml"), spec);
        let o = rotorsweep(&[
            "sweep",
            &path,
            "--out",
            path_str(&dir.path().join(name)),
            "--backend",
            "cpu",
        ]);
        assert!(!o.status.success(), "{name} ran");
        stderr(&o)
    };
    // The half-step counter: 100 → 3000 rad/s at 0.01 rad/s² is 7e7 revolutions.
    let e = run("long", &ramp_spec(100.0, 3000.0, "[0.01]", 0.0, ""));
    assert!(
        e.contains("more than the 2147483647 a ramp may take"),
        "{e}"
    );
    // The step at the slowest speed of the ramp (here its start) above the stability limit.
    let e = run(
        "slow_start",
        &ramp_spec(20.0, 3000.0, "[2000.0]", 0.0, "")
            .replace("steps_per_rev = 128", "steps_per_rev = 32"),
    );
    assert!(
        e.contains("the slowest speed of the ramp (ramp.from, ramp.to)")
            && e.contains("stability limit"),
        "{e}"
    );
    // A coast-down whose last whole revolution would run past standstill.
    let e = run("past_zero", &ramp_spec(3000.0, 200.0, "[10000.0]", 0.0, ""));
    assert!(
        e.contains("ramp.to = 200") && e.contains("below half of `to`"),
        "{e}"
    );
    // A ramp too fast to be more than a few revolutions: refused naming the rate's key and
    // the fastest rate that works, (1200² − 800²)/(4π · 4) = 15 915.5 rad/s² (by hand).
    let e = run(
        "too_fast",
        &ramp_spec(800.0, 1200.0, "[2000.0, 1e6]", 0.0, ""),
    );
    assert!(
        e.contains("axes.ramp_rate[1] = 1000000")
            && e.contains("fewer than the 4 a ramp needs")
            && e.contains("15915 rad/s²"),
        "{e}"
    );
    let e = run(
        "zero_rate",
        &ramp_spec(800.0, 1200.0, "[2000.0, 0.0]", 0.0, ""),
    );
    assert!(e.contains("axes.ramp_rate[1] = 0: must be"), "{e}");
    // The fastest rate that works runs (just under it, to stay off the rounding).
    let path = write_file(
        dir.path(),
        "just_under.toml",
        ramp_spec(
            800.0,
            1200.0,
            "[15900.0]",
            0.0,
            "[outputs]\nplots = false\n",
        ),
    );
    let o = rotorsweep(&[
        "sweep",
        &path,
        "--out",
        path_str(&dir.path().join("just_under")),
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The faster end of the ramp passes, on the same rule (the guard looks at the slowest).
    let path = write_file(
        dir.path(),
        "fast_end.toml",
        ramp_spec(
            1000.0,
            3000.0,
            "[2000.0]",
            0.0,
            "[outputs]\nplots = false\n",
        )
        .replace("steps_per_rev = 128", "steps_per_rev = 32"),
    );
    let o = rotorsweep(&[
        "sweep",
        &path,
        "--out",
        path_str(&dir.path().join("fast_end")),
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn simulate_runs_a_ramp_on_the_reference_and_the_twin_alike() {
    let dir = tempdir();
    let mut outs = Vec::new();
    for method in ["rkf45", "rk4"] {
        let out = dir.path().join(method);
        let o = rotorsweep(&[
            "simulate",
            "--ramp-from",
            "1000",
            "--ramp-to",
            "1300",
            "--ramp-rate",
            "2000",
            "--kt",
            "2.5e7",
            "--kr",
            "0",
            "--method",
            method,
            "--steps-per-rev",
            "256",
            "--bin-width",
            "10",
            "--out",
            path_str(&out),
        ]);
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        for f in ["runup.csv", "series.csv", "summary.json"] {
            assert!(out.join(f).is_file(), "{method}: no {f}");
        }
        outs.push(out);
    }
    // Every sample's time advances, and its speed is the drive's: the last whole revolution
    // (the 28th: 27.45 revolutions reach 1300) runs past `to` to √(1000² + 2·2000·28·2π) =
    // 1302.3 rad/s, by hand (the labels stopped at 1300 and 0.15 s there before).
    let series = table(&outs[1].join("series.csv"));
    let num = |row: &HashMap<String, String>, k: &str| -> f64 { row[k].parse().unwrap() };
    assert!(
        series
            .windows(2)
            .all(|w| num(&w[1], "t_s") > num(&w[0], "t_s"))
    );
    let end = (1000f64.powi(2) + 2.0 * 2000.0 * 28.0 * TAU).sqrt();
    let last = series.last().unwrap();
    assert!(
        (num(last, "speed_rad_s") - end).abs() < 1e-6 * end,
        "{}",
        num(last, "speed_rad_s")
    );
    assert!((num(last, "t_s") - (end - 1000.0) / 2000.0).abs() < 1e-9);
    let (a, b) = (one_x(&outs[0], 0), one_x(&outs[1], 0));
    let scale = peak(&a).1;
    assert_eq!(a.len(), b.len());
    // RK4 at h ≤ 10 µs... here ≤ 25 µs against RKF45: truncation ≈ 1e-4 of the peak.
    for (x, y) in a.iter().zip(&b) {
        assert!(
            (x.1 - y.1).abs() < 1e-3 * scale,
            "at {}: {} vs {}",
            x.0,
            x.1,
            y.1
        );
    }
    let o = rotorsweep(&["plot", path_str(&outs[0])]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(outs[0].join("plots/bode.png").is_file() && outs[0].join("plots/polar.png").is_file());
    // The kinds of a constant-speed run do not apply to a ramp, and say which do.
    let o = rotorsweep(&["plot", path_str(&outs[0]), "--kind", "orbit"]);
    assert_refused(
        &o,
        "only --kind bode and --kind polar apply",
        "only --kind bode and --kind polar apply",
    );
}

/// The 1X phasor (cos and sin parts) of samples `v` taken at times `t` [s] at speed `w`.
fn one_x_vector(v: &[f64], t: &[f64], w: f64) -> (f64, f64) {
    let (c, s) = v.iter().zip(t).fold((0.0, 0.0), |(c, s), (&x, &tk)| {
        (c + x * (w * tk).cos(), s + x * (w * tk).sin())
    });
    (2.0 / v.len() as f64 * c, 2.0 / v.len() as f64 * s)
}

#[test]
fn the_casing_acceleration_is_the_stator_motion_differentiated_twice() {
    let dir = tempdir();
    // 1200 rad/s, no rub: a steady orbit. The sweep's casing.npy (F_c/m_c, m/s²) against
    // ω² × the 1X of the stator displacement that `simulate` writes (the same RK4 at the
    // same N, f64): within 0.5 % (f32 rounding and the window, ≈ 1e-3 measured).
    let spec = "preset = \"paper_printed\"\n[axes]\nspeed = [1200.0]\nkt = [2.5e7]\nkr = [0.0]\n\
                [integration]\nsteps_per_rev = 256\ntransient_revs = 200\nsampled_revs = 32\n\
                [outputs]\nseries = true\nseries_samples_per_rev = 64\ncasing_acceleration = true\nplots = false\n";
    let out = sweep(dir.path(), "casing", spec, &["--backend", "cpu"]);
    let r = rotorsweep::results::Results::open(&out).unwrap();
    let casing = r.casing.as_ref().expect("casing.npy");
    let w = 1200.0;
    let n = 32 * 64;
    let t_a: Vec<f64> = (0..n)
        .map(|k| (200.0 + (k + 1) as f64 / 64.0) * TAU / w)
        .collect();
    let sim = dir.path().join("sim");
    let t_end = format!("{}", 232.0 * TAU / w);
    let o = rotorsweep(&[
        "simulate",
        "--speed",
        "1200",
        "--kt",
        "2.5e7",
        "--kr",
        "0",
        "--method",
        "rk4",
        "--steps-per-rev",
        "256",
        "--t-end",
        &t_end,
        "--samples-per-rev",
        "64",
        "--out",
        path_str(&sim),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = table(&sim.join("series.csv"));
    let last = &rows[rows.len() - n..];
    let t_c: Vec<f64> = last.iter().map(|r| num(r, "t_s")).collect();
    // For x and y: the acceleration's 1X phasor is −ω² times the displacement's (a
    // harmonic motion differentiated twice), magnitude and sign alike.
    for (column, offset) in [("xc_um", 0), ("yc_um", 1)] {
        let a: Vec<f64> = (0..n).map(|k| casing[2 * k + offset]).collect();
        let xc: Vec<f64> = last.iter().map(|r| num(r, column) * 1e-6).collect();
        let (ac, as_) = one_x_vector(&a, &t_a, w);
        let (xc1, xs1) = one_x_vector(&xc, &t_c, w);
        let size = ac.hypot(as_);
        assert!(size > 0.05, "{column}: casing 1X {size} m/s²");
        let miss = (ac + w * w * xc1).hypot(as_ + w * w * xs1);
        assert!(
            miss < 5e-3 * size,
            "{column}: casing 1X ({ac}, {as_}) m/s², −ω²·xc ({}, {})",
            -w * w * xc1,
            -w * w * xs1
        );
    }

    // A spec asking for it without the series is refused, naming both keys.
    let bad = write_file(dir.path(), "bad.toml", spec.replace("series = true\n", ""));
    let o = rotorsweep(&[
        "sweep",
        &bad,
        "--out",
        path_str(&dir.path().join("bad")),
        "--backend",
        "cpu",
    ]);
    assert_refused(
        &o,
        "casing_acceleration = true needs outputs.series = true",
        "casing_acceleration = true needs outputs.series = true",
    );
}

#[test]
fn a_sharded_ramp_with_casing_merges_to_the_single_run() {
    let dir = tempdir();
    let extra = "[outputs]\nseries = true\nseries_samples_per_rev = 16\ncasing_acceleration = true\nplots = false\n";
    let spec = ramp_spec(1000.0, 1200.0, "[2000.0, 4000.0, 8000.0]", 2.5e7, extra);
    let single = sweep(dir.path(), "single", &spec, &["--backend", "cpu"]);
    let path = write_file(dir.path(), "sharded.toml", &spec);
    let out = dir.path().join("sharded");
    for shard in ["0/2", "1/2"] {
        let o = rotorsweep(&[
            "sweep",
            &path,
            "--out",
            path_str(&out),
            "--backend",
            "cpu",
            "--shard",
            shard,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    if !out.join("manifest.json").exists() {
        let o = rotorsweep(&["merge", path_str(&out)]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for f in ["instances.csv", "runup.csv", "series.npy", "casing.npy"] {
        let (a, b) = (
            std::fs::read(single.join(f)).unwrap(),
            std::fs::read(out.join(f)).unwrap(),
        );
        assert!(
            a == b,
            "{f} differs between the single run and the merged shards"
        );
    }
}

/// API 684's rule, written out here independently of `analysis::criticals`: the required
/// separation margin [%] of a mode with amplification factor `af` below or above the range.
fn api_required_margin(af: f64, below: bool) -> f64 {
    if af < 2.5 {
        0.0
    } else if below {
        (17.0 * (1.0 - 1.0 / (af - 1.5))).min(16.0)
    } else {
        (10.0 + 17.0 * (1.0 - 1.0 / (af - 1.5))).min(26.0)
    }
}

/// The half-power point on one side of the peak at position `p` of `curve` (speed, amp),
/// sorted by speed: linear interpolation where the amplitude first falls below 0.707 of the
/// peak's; `None` when the curve ends first.
fn half_power(curve: &[(f64, f64)], p: usize, up: bool) -> Option<f64> {
    let half = curve[p].1 / 2f64.sqrt();
    let mut j = p;
    loop {
        let k = if up { j + 1 } else { j.checked_sub(1)? };
        let (s1, a1) = *curve.get(k)?;
        let (s0, a0) = curve[j];
        if a1 < half {
            return Some(s0 + (half - a0) / (a1 - a0) * (s1 - s0));
        }
        j = k;
    }
}

#[test]
fn criticals_and_their_margins_are_what_runup_csv_gives_by_hand() {
    let dir = tempdir();
    let spec = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/runup_assessment.toml"
    ))
    .unwrap()
    .replace("steps_per_rev = 256", "steps_per_rev = 128")
    .replace("[assessment]", "[outputs]\nplots = false\n[assessment]");
    let out = sweep(dir.path(), "ramps", &spec, &["--backend", "cpu"]);
    let (lo, hi) = (1400.0, 1800.0);
    let rows = table(&out.join("criticals.csv"));
    let mut complete = 0;
    for row in &rows {
        let g: usize = row["index"].parse().unwrap();
        let mut curve = one_x(&out, g);
        curve.sort_by(|a, b| a.0.total_cmp(&b.0));
        let nc = num(row, "speed_rad_s");
        let p = curve
            .iter()
            .position(|b| b.0 == nc)
            .expect("the peak is a bin");
        assert_eq!(curve[p].1, num(row, "amp_um"), "instance {g}");
        // A peak: no bin of its band is higher.
        let (n1, n2) = (half_power(&curve, p, false), half_power(&curve, p, true));
        for b in &curve {
            if b.0 >= n1.unwrap_or(f64::MIN) && b.0 <= n2.unwrap_or(f64::MAX) {
                assert!(b.1 <= curve[p].1, "{b:?} within the band of {nc}");
            }
        }
        let (Some(n1), Some(n2)) = (n1, n2) else {
            assert!(row["af"].is_empty() && row["passes"].is_empty(), "{row:?}");
            assert_ne!(row["band"], "complete");
            continue;
        };
        complete += 1;
        assert_eq!(row["band"], "complete");
        for (got, want) in [(num(row, "n1_rad_s"), n1), (num(row, "n2_rad_s"), n2)] {
            assert!((got - want).abs() < 1e-9 * want, "{got} against {want}");
        }
        let af = nc / (n2 - n1);
        assert!((num(row, "af") - af).abs() < 1e-9 * af);
        assert!(nc < lo || nc > hi, "these peaks lie outside the range");
        let below = nc < lo;
        let actual = if below {
            100.0 * (lo - nc) / lo
        } else {
            100.0 * (nc - hi) / hi
        };
        let required = api_required_margin(af, below);
        assert!((num(row, "sm_actual_pct") - actual).abs() < 1e-9);
        assert!((num(row, "sm_required_pct") - required).abs() < 1e-9);
        assert_eq!(row["passes"], (actual >= required).to_string(), "{row:?}");
    }
    // Each run-up crosses its critical below the range: without rub near the steady 1160
    // rad/s, far enough (about 17 % against 15 %); with rub, stiffened, at ≈ 1300, too close.
    assert_eq!(complete, 4, "{rows:?}");
    let verdict = |g: usize| {
        rows.iter()
            .find(|r| r["index"] == g.to_string() && r["band"] == "complete")
            .map(|r| (num(r, "speed_rad_s"), r["passes"].clone()))
            .unwrap()
    };
    let (free, rubbing) = (verdict(0), verdict(1));
    assert!(
        (free.0 - 1160.0).abs() < 20.0 && free.1 == "true",
        "{free:?}"
    );
    assert!(rubbing.0 > 1250.0 && rubbing.1 == "false", "{rubbing:?}");
    // A constant-speed amplitude–speed curve gives its critical too (the 1X of the series),
    // the point of largest 1X.
    let steady = "preset = \"paper_printed\"\n[axes]\n\
                speed = { start = 1000.0, stop = 1350.0, num = 36 }\nkt = [2.5e7]\nkr = [0.0]\n\
                [integration]\nsteps_per_rev = 128\ntransient_revs = 300\nsampled_revs = 64\n\
                [outputs]\nseries = true\nseries_samples_per_rev = 32\nplots = false\n\
                [assessment]\noperating_range_rpm = [13369.0, 17189.0]\n";
    let out = sweep(dir.path(), "steady", steady, &["--backend", "cpu"]);
    let curve: Vec<(f64, f64)> = table(&out.join("instances.csv"))
        .iter()
        .map(|r| (num(r, "speed_rad_s"), num(r, "amp_1x_um")))
        .collect();
    let rows = table(&out.join("criticals.csv"));
    assert_eq!(rows.len(), 1, "{rows:?}");
    let (p, top) = curve
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .unwrap();
    assert_eq!(rows[0]["index"], p.to_string());
    assert_eq!(num(&rows[0], "speed_rad_s"), top.0);
    assert_eq!(rows[0]["amplitude"], "1x");
    let (n1, n2) = (
        half_power(&curve, p, false).unwrap(),
        half_power(&curve, p, true).unwrap(),
    );
    assert!((num(&rows[0], "af") - top.0 / (n2 - n1)).abs() < 1e-9 * top.0);
    // 13369 r/min is 1400 rad/s: the margin from the range's low end.
    let actual = 100.0 * (13369.0 * TAU / 60.0 - top.0) / (13369.0 * TAU / 60.0);
    assert!((num(&rows[0], "sm_actual_pct") - actual).abs() < 1e-9);
    // A curve with two resonances (flexible supports, kt 2.5e6, Fig. 5): its peaks are
    // numbered 1 and 2, in increasing speed.
    let two = "preset = \"paper_fig5\"\n[params]\nkr = 0.0\n[axes]\n\
               speed = { start = 150.0, stop = 3000.0, num = 39 }\nkt = [2.5e6]\n\
               [integration]\nsteps_per_rev = 256\ntransient_revs = 80\nsampled_revs = 30\n\
               [outputs]\nplots = false\n";
    let out = sweep(dir.path(), "two", two, &["--backend", "cpu"]);
    let rows = table(&out.join("criticals.csv"));
    let peaks: Vec<(String, f64)> = rows
        .iter()
        .map(|r| (r["peak"].clone(), num(r, "speed_rad_s")))
        .collect();
    assert_eq!(peaks.len(), 2, "{peaks:?}");
    assert_eq!(
        (peaks[0].0.as_str(), peaks[1].0.as_str()),
        ("1", "2"),
        "{peaks:?}"
    );
    assert!(peaks[0].1 < peaks[1].1);
    // Without the series a peak's amplitude is half the disk x peak-to-peak of its
    // instance, as instances.csv holds it.
    let instances = table(&out.join("instances.csv"));
    for r in &rows {
        assert_eq!(r["amplitude"], "half_p2p");
        let at: usize = r["index"].parse().unwrap();
        let p2p = num(&instances[at], "p2p_x_um");
        assert_eq!(num(r, "amp_um"), p2p / 2.0, "peak {}", r["peak"]);
    }
}

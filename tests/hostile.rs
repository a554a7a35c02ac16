//! Malformed and hostile input to every command: each gets a clear message that names the
//! problem, a non-zero exit, no panic and no partial output.

use crate::common::{assert_refused, copy_dir, path_str, rotorsweep, stderr, tempdir, write_file};
use std::fs;
use std::path::{Path, PathBuf};

/// The malformed inputs `hostile_inputs_are_refused_cleanly` feeds, as the README counts them.
pub const HOSTILE_INPUTS: usize = 63;

const GOOD: &str = r#"
[axes]
speed = [900.0, 1300.0]
kr = [0.0, 2.5e7]
[integration]
steps_per_rev = 128
transient_revs = 10
sampled_revs = 10
[outputs]
series = true
series_samples_per_rev = 8
plots = false
"#;

struct Case {
    name: &'static str,
    args: Vec<String>,
    needle: &'static str,
    /// Must not exist afterwards.
    untouched: Option<PathBuf>,
}

/// A spec with `body` in place of its text.
fn spec_case(dir: &Path, name: &'static str, body: &str, needle: &'static str) -> Case {
    let spec = write_file(dir, &format!("{name}.toml"), body.as_bytes());
    let out = dir.join(format!("out-{name}"));
    Case {
        name,
        args: vec![
            "sweep".into(),
            spec,
            "--out".into(),
            path_str(&out).into(),
            "--backend".into(),
            "cpu".into(),
        ],
        needle,
        untouched: Some(out),
    }
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

#[test]
fn hostile_inputs_are_refused_cleanly() {
    let dir = tempdir();
    let d = dir.path();
    // A finished results directory to damage.
    let good_spec = write_file(d, "good.toml", GOOD.as_bytes());
    let good = d.join("good");
    let o = rotorsweep(&[
        "sweep",
        &good_spec,
        "--out",
        path_str(&good),
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let damaged = |name: &str, file: &str, edit: &dyn Fn(Vec<u8>) -> Vec<u8>| -> PathBuf {
        let copy = d.join(name);
        copy_dir(&good, &copy);
        let target = copy.join(file);
        let bytes = fs::read(&target).unwrap();
        fs::write(&target, edit(bytes)).unwrap();
        copy
    };
    let truncated_csv = damaged("trunc-csv", "instances.csv", &|b| b[..b.len() / 2].to_vec());
    let truncated_npy = damaged("trunc-npy", "poincare.npy", &|b| b[..b.len() - 64].to_vec());
    let garbage_manifest = damaged("bad-manifest", "manifest.json", &|_| b"{ not json".to_vec());
    let bad_status = damaged("bad-status", "instances.csv", &|b| {
        String::from_utf8(b)
            .unwrap()
            .replace(",ok,", ",okay,")
            .into_bytes()
    });
    let foreign = d.join("foreign");
    fs::create_dir_all(&foreign).unwrap();
    fs::write(foreign.join("notes.txt"), "hello").unwrap();
    let a_file = PathBuf::from(write_file(d, "a-file", b"keep"));
    let under_file = a_file.join("sub");

    let mut cases = vec![
        spec_case(
            d,
            "toml-syntax",
            "[axes\nspeed = [1.0]",
            "not a valid sweep spec",
        ),
        spec_case(
            d,
            "unknown-top",
            "color = \"red\"\n[axes]\nspeed = [1000.0]",
            "color",
        ),
        spec_case(
            d,
            "unknown-integration",
            "[axes]\nspeed = [1000.0]\n[integration]\nrk_order = 4",
            "rk_order",
        ),
        spec_case(
            d,
            "unknown-output",
            "[axes]\nspeed = [1000.0]\n[outputs]\nmovie = true",
            "movie",
        ),
        spec_case(
            d,
            "wrong-type",
            "[axes]\nspeed = [1000.0]\n[integration]\nsteps_per_rev = \"many\"",
            "steps_per_rev",
        ),
        spec_case(
            d,
            "float-count",
            "[axes]\nspeed = [1000.0]\n[integration]\nsampled_revs = 1.5",
            "sampled_revs",
        ),
        spec_case(
            d,
            "operating-range-reversed",
            "[axes]\nspeed = [1000.0]\n[assessment]\noperating_range = [1800.0, 1400.0]",
            "assessment.operating_range = [1800, 1400]",
        ),
        spec_case(
            d,
            "operating-range-unknown-key",
            "[axes]\nspeed = [1000.0]\n[assessment]\noperating_speed = [1400.0, 1800.0]",
            "operating_speed",
        ),
        // The newer features' values (issue 20): each refused where it enters, naming it.
        spec_case(
            d,
            "start-spread-overflows",
            "[axes]\nspeed = [1000.0]\n[initial]\nsamples = 2\ndisk_mm_s = 1e308",
            "initial.disk_mm_s = 1e308",
        ),
        spec_case(
            d,
            "ramp-without-axes",
            "[ramp]\nfrom = 1000.0\nto = 1100.0\nrate = 2000.0",
            "a ramp sweep needs at least one axis",
        ),
        spec_case(
            d,
            "no-axes",
            "[integration]\nsteps_per_rev = 64",
            "[axes] is empty",
        ),
        spec_case(
            d,
            "ramp-rate-zero",
            "[ramp]\nfrom = 1000.0\nto = 1100.0\n[axes]\nramp_rate = [2000.0, 0.0]",
            "axes.ramp_rate[1] = 0",
        ),
        spec_case(
            d,
            "ramp-too-fast",
            "[ramp]\nfrom = 800.0\nto = 1200.0\nrate = 1e6\n[axes]\nkr = [0.0]",
            "the fastest rate that works",
        ),
        // Found by tests/fuzz.rs: a parameter at f64's edge looped the eigen-analysis forever
        // (f) or panicked in the linearised statics (kfLH); a 2^32-value range aborted
        // allocating 32 GiB.
        spec_case(
            d,
            "eigen-at-the-edge",
            "[params]\nf = 1e308\n[axes]\nspeed = [1000.0]",
            "with f = 1e308",
        ),
        spec_case(
            d,
            "singular-statics",
            "[params]\nkfLH = 1e300\n[axes]\nspeed = [1500.0]",
            "with kfLH = 1e300",
        ),
        spec_case(
            d,
            "axis-of-2-32-values",
            "[axes]\nspeed = [1000.0]\nkt = { start = 1e6, stop = 6.8e7, num = 4294967296 }",
            "axes.kt.num = 4294967296",
        ),
        spec_case(
            d,
            "nan-axis",
            "[axes]\nspeed = [1000.0, nan]",
            "axes.speed[1]",
        ),
        spec_case(
            d,
            "inf-param",
            "[params]\nkt = inf\n[axes]\nspeed = [1000.0]",
            "kt",
        ),
        spec_case(
            d,
            "negative-axis",
            "[axes]\nspeed = [1000.0]\nkf = [-7.5e6]",
            "kf",
        ),
        spec_case(
            d,
            "negative-clearance",
            "[params]\nr0 = -1e-6\n[axes]\nspeed = [1000.0]",
            "r0",
        ),
        spec_case(
            d,
            "empty-axis",
            "[axes]\nspeed = [1000.0]\nkr = []",
            "axes.kr",
        ),
        spec_case(d, "no-axes", "preset = \"paper_printed\"", "axes"),
        spec_case(
            d,
            "huge-grid",
            "[axes]\nspeed = { start = 1.0, stop = 2.0, num = 1000000 }\nkr = { start = 1.0, stop = 2.0, num = 1000000 }",
            "1000000 × 1000000",
        ),
        spec_case(
            d,
            "huge-axis",
            "[axes]\nspeed = { start = 1.0, stop = 2.0, num = 1000000000000 }",
            "axes.speed.num",
        ),
        spec_case(
            d,
            "unstable-step",
            "[axes]\nspeed = [1000.0]\n[integration]\nsteps_per_rev = 12",
            "RK4 stability limit",
        ),
        spec_case(
            d,
            "zero-revs",
            "[axes]\nspeed = [1000.0]\n[integration]\nsampled_revs = 0",
            "sampled_revs",
        ),
        spec_case(
            d,
            "too-many-revs",
            "[axes]\nspeed = [1000.0]\n[integration]\ntransient_revs = 4000000000",
            "transient_revs",
        ),
        spec_case(d, "zero-speed", "[axes]\nspeed_rpm = [0.0]", "speed"),
        spec_case(
            d,
            "bad-scale",
            "[axes]\nspeed = { start = 1e3, stop = 2e3, num = 3, scale = \"cubic\" }",
            "cubic",
        ),
        spec_case(
            d,
            "range-key",
            "[axes]\nspeed = { start = 1e3, stop = 2e3, step = 10 }",
            "axes.speed.step",
        ),
        spec_case(
            d,
            "both-speeds",
            "[axes]\nspeed = [1e3]\nspeed_rpm = [1e4]",
            "speed_rpm",
        ),
        spec_case(d, "int-key-axis", "[axes]\nspeed = [1e3]\nNb = [8.0]", "Nb"),
        spec_case(
            d,
            "binary-spec",
            "\u{0}\u{1}\u{2}\u{ff}",
            "not a valid sweep spec",
        ),
        Case {
            name: "spec-missing",
            args: args(&[
                "sweep",
                "/nonexistent/spec.toml",
                "--out",
                path_str(&d.join("o1")),
            ]),
            needle: "/nonexistent/spec.toml",
            untouched: Some(d.join("o1")),
        },
        Case {
            name: "spec-is-dir",
            args: vec![
                "sweep".into(),
                path_str(d).into(),
                "--out".into(),
                path_str(&d.join("o2")).into(),
            ],
            needle: "cannot read sweep spec",
            untouched: Some(d.join("o2")),
        },
        Case {
            name: "out-is-file",
            args: vec![
                "sweep".into(),
                good_spec.clone(),
                "--out".into(),
                path_str(&a_file).into(),
                "--backend".into(),
                "cpu".into(),
            ],
            needle: "not a directory",
            untouched: None,
        },
        Case {
            name: "out-under-file",
            args: vec![
                "sweep".into(),
                good_spec.clone(),
                "--out".into(),
                path_str(&under_file).into(),
                "--backend".into(),
                "cpu".into(),
            ],
            needle: "not a directory",
            untouched: Some(under_file.clone()),
        },
        Case {
            name: "batch-size-zero",
            args: vec![
                "sweep".into(),
                good_spec.clone(),
                "--out".into(),
                path_str(&d.join("o3")).into(),
                "--batch-size".into(),
                "0".into(),
            ],
            needle: "--batch-size 0",
            untouched: Some(d.join("o3")),
        },
        Case {
            name: "gpu-api-bogus",
            args: args(&["info", "--gpu-backend", "glide"]),
            needle: "glide",
            untouched: None,
        },
        Case {
            name: "simulate-bin-width-zero",
            args: args(&[
                "simulate",
                "--ramp-from",
                "1000",
                "--ramp-to",
                "1100",
                "--ramp-rate",
                "2000",
                "--bin-width",
                "0",
                "--out",
                path_str(&d.join("o6")),
            ]),
            needle: "--bin-width = 0",
            untouched: Some(d.join("o6")),
        },
        Case {
            name: "simulate-nan-time",
            args: args(&[
                "simulate",
                "--rpm",
                "300",
                "--t-end",
                "NaN",
                "--out",
                path_str(&d.join("o4")),
            ]),
            needle: "--t-end",
            untouched: Some(d.join("o4")),
        },
        Case {
            name: "simulate-samples-zero",
            args: args(&[
                "simulate",
                "--rpm",
                "300",
                "--t-end",
                "1",
                "--samples-per-rev",
                "0",
                "--out",
                path_str(&d.join("o5")),
            ]),
            needle: "--samples-per-rev",
            untouched: Some(d.join("o5")),
        },
        Case {
            name: "modal-negative-cb",
            args: args(&["modal", "--set", "Cb=-1"]),
            needle: "Cb",
            untouched: None,
        },
        Case {
            name: "params-bad-preset",
            args: args(&["params", "--preset", "fig8z"]),
            needle: "fig8z",
            untouched: None,
        },
        Case {
            name: "plot-foreign",
            args: vec!["plot".into(), path_str(&foreign).into()],
            needle: "manifest.json",
            untouched: Some(foreign.join("plots")),
        },
        Case {
            name: "plot-truncated-csv",
            args: vec!["plot".into(), path_str(&truncated_csv).into()],
            needle: "truncated",
            untouched: Some(truncated_csv.join("plots")),
        },
        Case {
            name: "verify-truncated-npy",
            args: vec!["verify".into(), path_str(&truncated_npy).into()],
            needle: "poincare.npy",
            untouched: Some(truncated_npy.join("verify.json")),
        },
        Case {
            name: "verify-garbage-manifest",
            args: vec!["verify".into(), path_str(&garbage_manifest).into()],
            needle: "not a rotorsweep manifest",
            untouched: Some(garbage_manifest.join("verify.json")),
        },
        Case {
            name: "verify-bad-status",
            args: vec!["verify".into(), path_str(&bad_status).into()],
            needle: "status \"okay\"",
            untouched: Some(bad_status.join("verify.json")),
        },
        Case {
            name: "verify-zero-samples",
            args: vec![
                "verify".into(),
                path_str(&good).into(),
                "--samples".into(),
                "0".into(),
            ],
            needle: "--samples 0",
            untouched: Some(good.join("verify.json")),
        },
        Case {
            name: "merge-foreign",
            args: vec!["merge".into(), path_str(&foreign).into()],
            needle: "sweep.json",
            untouched: Some(foreign.join("instances.csv")),
        },
        Case {
            name: "missing-foreign",
            args: vec!["missing".into(), path_str(&foreign).into()],
            needle: "not the directory of a sharded",
            untouched: None,
        },
        Case {
            name: "merge-finished-single",
            args: vec!["merge".into(), path_str(&good).into()],
            needle: "sweep.json",
            untouched: None,
        },
        Case {
            name: "paper-out-file",
            args: vec![
                "paper".into(),
                "--quick".into(),
                "--out".into(),
                path_str(&a_file).into(),
            ],
            needle: "not a directory",
            untouched: None,
        },
        Case {
            name: "paper-foreign-dir",
            args: vec![
                "paper".into(),
                "--quick".into(),
                "--out".into(),
                path_str(&foreign).into(),
            ],
            needle: "not empty",
            untouched: Some(foreign.join("claims.md")),
        },
        Case {
            name: "resume-nothing",
            args: vec![
                "sweep".into(),
                good_spec.clone(),
                "--out".into(),
                path_str(&d.join("o6")).into(),
                "--resume".into(),
            ],
            needle: "--resume",
            untouched: Some(d.join("o6")),
        },
    ];
    // Numbers and names of the wrong kind, told in a spec's words, not the deserializer's.
    for (name, body, needle) in [
        (
            "negative-steps",
            "[axes]\nspeed = [800.0]\n[integration]\nsteps_per_rev = -5\n",
            "-5 is not a whole number from 0 to 4294967295",
        ),
        (
            "huge-steps",
            "[axes]\nspeed = [800.0]\n[integration]\nsteps_per_rev = 99999999999999999999\n",
            "99999999999999999999 where a whole number",
        ),
        (
            "fraction-revs",
            "[axes]\nspeed = [800.0]\n[integration]\ntransient_revs = 1.5\n",
            "1.5 where a whole number",
        ),
        (
            "settle-number",
            "[axes]\nspeed = [800.0]\n[integration]\nsettle = 3\n",
            "3 where text in quotes was expected",
        ),
        (
            "settle-table",
            "[axes]\nspeed = [800.0]\n[integration]\nsettle = { auto = {} }\n",
            "a table where text in quotes was expected",
        ),
        (
            "settle-word",
            "[axes]\nspeed = [800.0]\n[integration]\nsettle = \"sometimes\"\n",
            "\"sometimes\" is not one of: auto, off",
        ),
        (
            "refine-on",
            "[axes]\nspeed = [800.0, 900.0, 1000.0]\nkr = [0.0, 1e8, 2e8]\n[refine]\naxes = [\"speed\", \"kr\"]\nlevels = 1\non = { class = {} }\n",
            "a table where text in quotes was expected",
        ),
    ] {
        cases.push(spec_case(d, name, body, needle));
    }
    // The count the README states (tests/docs.rs holds it to the README's sentence).
    assert_eq!(cases.len(), HOSTILE_INPUTS, "cases");
    for case in cases.drain(..) {
        let list: Vec<&str> = case.args.iter().map(String::as_str).collect();
        let o = rotorsweep(&list);
        assert_refused(&o, case.needle, case.name);
        let said = stderr(&o);
        for jargon in [
            "expected u32",
            "as i128",
            "expected f64",
            "wanted string or table",
            "invalid type:",
        ] {
            assert!(
                !said.contains(jargon),
                "{}: {jargon:?} in {said}",
                case.name
            );
        }
        if let Some(p) = case.untouched {
            assert!(!p.exists(), "{}: left {}", case.name, p.display());
        }
    }
    // The damaged and foreign inputs were left as they were.
    assert_eq!(fs::read_to_string(&a_file).unwrap(), "keep");
    assert_eq!(fs::read_dir(&foreign).unwrap().count(), 1);
}

/// `plot` checks its kinds and options against the directory before it draws or creates
/// anything (src/plots/applies.rs): a kind that does not apply is refused with the ones that
/// do, `--instance` against the instance count (it wrapped round before), `--speeds` as
/// finite speeds inside the run (NaN was drawn as "NaN rad/s"), an option no asked kind uses
/// is refused; no `plots/` is left behind.
#[test]
fn plot_refuses_kinds_and_options_that_do_not_apply_and_leaves_nothing() {
    let dir = tempdir();
    let d = dir.path();
    let run = |name: &str, spec: &str| -> PathBuf {
        let path = write_file(d, &format!("{name}.toml"), spec.as_bytes());
        let out = d.join(name);
        let o = rotorsweep(&["sweep", &path, "--out", path_str(&out), "--backend", "cpu"]);
        assert!(o.status.success(), "{}", stderr(&o));
        out
    };
    let steady = run("steady", GOOD);
    let ramp = run(
        "ramp",
        "[ramp]\nfrom = 1000.0\nto = 1100.0\nbin_width = 20.0\n[axes]\nramp_rate = [2000.0]\n\
         [integration]\nsteps_per_rev = 128\ntransient_revs = 4\n\
         [outputs]\nseries = true\nseries_samples_per_rev = 8\nplots = false\n",
    );
    let refused = |out: &Path, extra: &[&str], needle: &str| {
        let mut a = vec!["plot", path_str(out)];
        a.extend_from_slice(extra);
        let o = rotorsweep(&a);
        assert_refused(&o, needle, &format!("plot {extra:?}"));
        assert!(!out.join("plots").exists(), "plot {extra:?} left plots/");
    };
    refused(
        &steady,
        &["--kind", "orbit", "--instance", "999"],
        "--instance 999: the sweep has 4 instances (0..3)",
    );
    refused(
        &steady,
        &["--kind", "amplitude", "--instance", "1"],
        "--instance applies to --kind instance, runup, orbit, fullspectrum and campbell",
    );
    refused(
        &steady,
        &["--kind", "orbit", "--speeds", "NaN"],
        "--speeds NaN",
    );
    refused(&steady, &["--kind", "orbit", "--speeds=-5"], "--speeds -5");
    refused(
        &steady,
        &["--kind", "orbit", "--speeds", "5000"],
        "--speeds 5000: outside the sweep's speeds, 900 to 1300 rad/s",
    );
    refused(
        &steady,
        &["--kind", "map", "--speeds", "1000"],
        "--speeds applies to --kind orbit",
    );
    refused(
        &steady,
        &["--kind", "runup"],
        "--kind runup: a constant-speed sweep: it needs a ramp sweep ([ramp]); the kinds for",
    );
    for kind in ["bifurcation", "instance", "amplitude", "map", "cascade"] {
        refused(
            &ramp,
            &["--kind", kind],
            "a ramp sweep: a ramp's speed changes within each instance",
        );
    }
    refused(
        &ramp,
        &["--kind", "orbit", "--speeds", "NaN"],
        "--speeds NaN",
    );
    refused(
        &ramp,
        &["--kind", "orbit", "--speeds", "1500"],
        "outside the ramp",
    );
    // What applies draws: orbits inside the run, by default and at a chosen speed.
    for (out, extra) in [(&steady, "1000"), (&ramp, "1050")] {
        let o = rotorsweep(&["plot", path_str(out), "--kind", "orbit", "--speeds", extra]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // A simulate directory holds one run: nothing to choose by --instance or --speeds.
    let one = d.join("one");
    let o = rotorsweep(&[
        "simulate",
        "--speed",
        "1000",
        "--t-end",
        "0.05",
        "--method",
        "rk4",
        "--out",
        path_str(&one),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    refused(
        &one,
        &["--kind", "orbit", "--speeds", "1000"],
        "--speeds 1000: ",
    );
    refused(&one, &["--instance", "0"], "--instance 0: ");
    let o = rotorsweep(&["plot", path_str(&ramp)]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["bode.png", "polar.png", "runup_0.png", "orbit_0.png"] {
        assert!(ramp.join("plots").join(f).is_file(), "{f}");
    }
}

/// A closed pipe silences a command but does not kill it (issue: `sweep … 2>&1 | head -c 20`
/// exited 101, "failed printing to stderr", at its next progress line): the sweep finishes
/// and its directory is complete; a command whose stdout is closed ends as it would have.
#[test]
fn a_closed_pipe_stops_the_printing_not_the_work() {
    let dir = tempdir();
    let bin = env!("CARGO_BIN_EXE_rotorsweep");
    // Long enough (about 2 s) for progress lines after the reader has gone.
    let spec = write_file(
        dir.path(),
        "spec.toml",
        "[axes]\nspeed = { start = 600.0, stop = 1400.0, num = 64 }\nkt = [2.5e7]\nkr = [0.0, 2.5e7]\n\
         [integration]\ntransient_revs = 200\nsampled_revs = 100\n[outputs]\nplots = false\n",
    );
    let out = dir.path().join("out");
    let piped = |pipeline: &str| -> String {
        let o = std::process::Command::new("bash")
            .args([
                "-c",
                &format!("{pipeline}; echo \"status ${{PIPESTATUS[0]}}\""),
            ])
            .env("ROTORSWEEP_PROGRESS", "lines")
            .output()
            .unwrap();
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let said = piped(&format!(
        "{bin} sweep {spec} --out {} --backend cpu 2>&1 | head -c 20 >/dev/null; sleep 0",
        out.display()
    ));
    assert!(said.contains("status 0"), "{said}");
    assert!(out.join("manifest.json").is_file(), "the sweep finished");
    let check = rotorsweep(&["plot", path_str(&out), "--kind", "amplitude"]);
    assert!(check.status.success(), "{}", stderr(&check));
    // stdout closed: the verify table cut short, verify.json written, the verdict kept.
    let said = piped(&format!(
        "{bin} verify {} --samples 3 | head -c 10 >/dev/null",
        out.display()
    ));
    assert!(said.contains("status 0"), "{said}");
    assert!(out.join("verify.json").is_file());
    let said = piped(&format!("{bin} params | head -c 5 >/dev/null"));
    assert!(said.contains("status 0"), "{said}");
    // A failure still fails when its message cannot be printed.
    let said = piped(&format!(
        "{bin} plot {} 2>&1 | head -c 0",
        dir.path().display()
    ));
    assert!(said.contains("status 1"), "{said}");
}

//! Shards, merge, missing, kill-and-resume and determinism: all byte-identical to one run.

use crate::common::{
    assert_refused, copy_dir, path_str, rotorsweep, run_sweep, stderr, stdout, tempdir, write_file,
};
use std::fs;
use std::path::Path;

/// 24 instances with rub (some diverge at high kr and speed), series and λ: every field of a
/// record is exercised.
const SPEC: &str = r#"
[params]
f = 0.2
[axes]
speed = [800.0, 1500.0, 2200.0]
kr = [0.0, 2.5e7, 1.25e8, 2e8]
kt = [2.5e6, 2.5e7]
[integration]
steps_per_rev = 128
transient_revs = 20
sampled_revs = 20
[outputs]
series = true
series_samples_per_rev = 8
lyapunov = true
plots = false
"#;

fn spec(dir: &Path) -> String {
    write_file(dir, "spec.toml", SPEC)
}

fn assert_same_outputs(a: &Path, b: &Path) {
    for f in ["instances.csv", "poincare.npy", "series.npy"] {
        let (x, y) = (fs::read(a.join(f)).unwrap(), fs::read(b.join(f)).unwrap());
        assert!(
            x == y,
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn n_shards_merge_byte_identical_to_one_run() {
    let dir = tempdir();
    let spec = spec(dir.path());
    let single = dir.path().join("single");
    let o = run_sweep(
        &[&spec, "--out", path_str(&single), "--backend", "cpu"],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = fs::read_to_string(single.join("instances.csv")).unwrap();
    assert!(
        csv.contains(",diverged,"),
        "the spec makes some instances diverge"
    );
    for n in [1u64, 3, 5] {
        let out = dir.path().join(format!("n{n}"));
        // Shard 0 from the environment, as a Slurm array task; the others explicitly.
        let o = crate::common::command()
            .args([
                "sweep",
                &spec,
                "--out",
                path_str(&out),
                "--shards",
                &n.to_string(),
                "--backend",
                "cpu",
            ])
            .env("SLURM_ARRAY_TASK_ID", "0")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let m = rotorsweep(&["missing", path_str(&out)]);
        let expected: Vec<String> = (1..n).map(|i| i.to_string()).collect();
        assert_eq!(
            stdout(&m).trim(),
            expected.join(","),
            "missing after shard 0 of {n}"
        );
        for i in 1..n {
            let o = run_sweep(
                &[
                    &spec,
                    "--out",
                    path_str(&out),
                    "--shard",
                    &format!("{i}/{n}"),
                    "--backend",
                    "cpu",
                ],
                &[],
            );
            assert!(o.status.success(), "{}", stderr(&o));
        }
        assert_eq!(
            stdout(&rotorsweep(&["missing", path_str(&out)])),
            "",
            "complete: nothing missing"
        );
        let o = rotorsweep(&["merge", path_str(&out)]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_same_outputs(&single, &out);
    }
}

#[test]
fn merge_refuses_missing_and_foreign_shards() {
    let dir = tempdir();
    let spec = spec(dir.path());
    let out = dir.path().join("out");
    for i in 0..2 {
        let o = run_sweep(
            &[
                &spec,
                "--out",
                path_str(&out),
                "--shard",
                &format!("{i}/2"),
                "--backend",
                "cpu",
            ],
            &[],
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let shard1 = out.join("shard-0001-of-0002.bin");
    let saved = fs::read(&shard1).unwrap();
    fs::remove_file(&shard1).unwrap();
    let o = rotorsweep(&["merge", path_str(&out)]);
    assert_refused(&o, "shards 1 of 2 are missing", "shards 1 of 2 are missing");
    assert!(!out.join("instances.csv").exists(), "nothing half-written");
    assert_eq!(
        stdout(&rotorsweep(&["missing", path_str(&out)])).trim(),
        "1"
    );
    // A shard of another sweep (other f) under the right name.
    let other = dir.path().join("other.toml");
    fs::write(&other, SPEC.replace("f = 0.2", "f = 0.15")).unwrap();
    let elsewhere = dir.path().join("elsewhere");
    let o = run_sweep(
        &[
            other.to_str().unwrap(),
            "--out",
            path_str(&elsewhere),
            "--shard",
            "1/2",
            "--backend",
            "cpu",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    fs::copy(elsewhere.join("shard-0001-of-0002.bin"), &shard1).unwrap();
    let o = rotorsweep(&["merge", path_str(&out)]);
    assert_refused(&o, "does not match", "does not match");
    // Running a shard of another spec into this directory is refused too.
    let o = run_sweep(
        &[
            other.to_str().unwrap(),
            "--out",
            path_str(&out),
            "--shard",
            "1/2",
            "--backend",
            "cpu",
        ],
        &[],
    );
    assert_refused(&o, "another sweep", "another sweep");
    // A truncated shard file.
    fs::write(&shard1, &saved[..saved.len() - 100]).unwrap();
    let o = rotorsweep(&["merge", path_str(&out)]);
    assert_refused(&o, "truncated", "truncated");
    fs::write(&shard1, &saved).unwrap();
    let o = rotorsweep(&["merge", path_str(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_complete_shard_is_skipped_unless_forced() {
    let dir = tempdir();
    let spec = spec(dir.path());
    let out = dir.path().join("out");
    let args = [
        spec.as_str(),
        "--out",
        path_str(&out),
        "--shard",
        "0/2",
        "--backend",
        "cpu",
    ];
    assert!(run_sweep(&args, &[]).status.success());
    let before = fs::metadata(out.join("shard-0000-of-0002.bin"))
        .unwrap()
        .modified()
        .unwrap();
    let o = run_sweep(&args, &[]);
    assert!(
        o.status.success() && stderr(&o).contains("already complete"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        fs::metadata(out.join("shard-0000-of-0002.bin"))
            .unwrap()
            .modified()
            .unwrap(),
        before
    );
    let mut forced = args.to_vec();
    forced.push("--force");
    assert!(run_sweep(&forced, &[]).status.success());
}

#[test]
fn a_killed_sweep_resumes_to_identical_output() {
    let dir = tempdir();
    // Longer transients than SPEC: each batch of 2 takes tens of milliseconds, so the kill
    // lands mid-run on any machine.
    let spec = dir.path().join("long.toml");
    fs::write(
        &spec,
        SPEC.replace("transient_revs = 20", "transient_revs = 300"),
    )
    .unwrap();
    let spec = spec.to_str().unwrap().to_string();
    let whole = dir.path().join("whole");
    let o = run_sweep(
        &[
            &spec,
            "--out",
            path_str(&whole),
            "--backend",
            "cpu",
            "--batch-size",
            "2",
            "--threads",
            "1",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("killed");
    let mut child = crate::common::command()
        .args([
            "sweep",
            &spec,
            "--out",
            path_str(&out),
            "--backend",
            "cpu",
            "--batch-size",
            "2",
            "--threads",
            "1",
        ])
        .spawn()
        .unwrap();
    // Wait for a few persisted batches, then SIGKILL.
    let parts = out.join(".partial/shard-0000-of-0001");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    loop {
        let n = crate::common::persisted_parts(&parts);
        if n >= 3 {
            break;
        }
        assert!(std::time::Instant::now() < deadline, "no batches persisted");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!out.join("instances.csv").exists(), "killed before the end");
    // Without --resume the directory is refused, with a hint.
    let o = run_sweep(&[&spec, "--out", path_str(&out), "--backend", "cpu"], &[]);
    assert_refused(&o, "--resume", "--resume");
    let o = run_sweep(
        &[
            &spec,
            "--out",
            path_str(&out),
            "--backend",
            "cpu",
            "--resume",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("resumed:"), "{}", stderr(&o));
    assert_same_outputs(&whole, &out);
    assert!(
        !out.join(".partial").exists() && !out.join("sweep.json").exists(),
        "bookkeeping removed"
    );
}

#[test]
fn the_same_spec_on_the_same_backend_is_byte_identical() {
    let dir = tempdir();
    let spec = spec(dir.path());
    let mut backends = vec![vec!["--backend", "cpu"]];
    let apis = crate::common::gpu_cli_apis();
    for api in &apis {
        backends.push(vec!["--backend", "gpu", "--gpu-backend", api]);
    }
    for (k, b) in backends.iter().enumerate() {
        let (a, c) = (
            dir.path().join(format!("a{k}")),
            dir.path().join(format!("b{k}")),
        );
        for out in [&a, &c] {
            let mut args = vec![spec.as_str(), "--out", path_str(out)];
            args.extend(b.iter().copied());
            let o = run_sweep(&args, &[]);
            assert!(o.status.success(), "{b:?}: {}", stderr(&o));
        }
        assert_same_outputs(&a, &c);
    }
}

#[test]
fn shard_indices_are_checked() {
    let dir = tempdir();
    let spec = spec(dir.path());
    let out = dir.path().join("out");
    for (args, needle) in [
        (vec!["--shard", "4/4"], "not below"),
        (vec!["--shard", "1/0"], "--shards 0"),
        (vec!["--shard", "x/4"], "--shard I"),
        (vec!["--shard", "2"], "expected I/N"),
        (vec!["--shards", "4", "--shard", "1/3"], "disagree"),
        (vec!["--shards", "4"], "which shard"),
    ] {
        let mut full = vec![spec.as_str(), "--out", path_str(&out), "--backend", "cpu"];
        full.extend(args.iter().copied());
        let o = crate::common::command()
            .arg("sweep")
            .args(&full)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("JOB_COMPLETION_INDEX")
            .output()
            .unwrap();
        assert!(!o.status.success(), "{args:?} ran");
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
        assert!(!out.exists(), "{args:?} left output");
    }
    // 1-based indices from a scheduler are caught.
    let o = crate::common::command()
        .args([
            "sweep",
            &spec,
            "--out",
            path_str(&out),
            "--shards",
            "4",
            "--backend",
            "cpu",
        ])
        .env("SLURM_ARRAY_TASK_ID", "4")
        .output()
        .unwrap();
    assert_refused(&o, "1-based", "1-based");
}

/// A backend that fails after `good` batches, as a lost device would.
struct Failing {
    inner: rotorsweep::sweep::cpu::CpuBackend,
    good: usize,
}

impl rotorsweep::sweep::Backend for Failing {
    fn info(&self) -> rotorsweep::sweep::BackendInfo {
        self.inner.info()
    }
    fn max_batch(&self, i: &rotorsweep::vocab::Integration) -> usize {
        self.inner.max_batch(i)
    }
    fn run_batch(
        &mut self,
        batch: &rotorsweep::sweep::Batch,
        progress: &mut dyn FnMut(u64),
    ) -> anyhow::Result<Vec<rotorsweep::instance::InstanceResult>> {
        if self.good == 0 {
            anyhow::bail!("device lost (simulated)");
        }
        self.good -= 1;
        self.inner.run_batch(batch, progress)
    }
}

#[test]
fn a_device_failure_keeps_the_finished_batches_and_says_how_to_resume() {
    use rotorsweep::runner::{
        DirGuard, RunOptions, Shard, finish_single_run, run_shard, start_sweep,
    };
    use rotorsweep::sweep::cpu::CpuBackend;
    use rotorsweep::vocab::Precision;
    let dir = tempdir();
    let spec = spec(dir.path());
    let plan = rotorsweep::plan::Plan::from_file(Path::new(&spec)).unwrap();
    let reference = dir.path().join("reference");
    let o = run_sweep(
        &[&spec, "--out", path_str(&reference), "--backend", "cpu"],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("out");
    fs::create_dir_all(&out).unwrap();
    let guard = DirGuard::exclusive(&out).unwrap();
    start_sweep(&guard, &out, &plan, 1, Precision::F32, Vec::new()).unwrap();
    let options = RunOptions {
        batch_size: Some(5),
        ..RunOptions::default()
    };
    let mut failing = Failing {
        inner: CpuBackend::new(Precision::F32, Some(1)).unwrap(),
        good: 2,
    };
    let err = run_shard(&guard, &plan, &mut failing, &out, Shard::SINGLE, options).unwrap_err();
    let text = format!("{err:#}");
    assert!(
        text.contains("device lost") && text.contains("--resume"),
        "{text}"
    );
    let parts = fs::read_dir(out.join(".partial/shard-0000-of-0001"))
        .unwrap()
        .count();
    assert_eq!(parts, 2, "the two finished batches are kept");
    // The same failure again, to be resumed on each GPU below.
    let again = dir.path().join("again");
    copy_dir(&out, &again);
    // Resume on another backend instance.
    let mut good = CpuBackend::new(Precision::F32, None).unwrap();
    let resumed = RunOptions {
        resume: true,
        ..RunOptions::default()
    };
    run_shard(&guard, &plan, &mut good, &out, Shard::SINGLE, resumed).unwrap();
    finish_single_run(&guard, &out, None).unwrap();
    drop(guard);
    assert_same_outputs(&reference, &out);
    // Resumed on a GPU: the CPU's ten finished rows as the CPU computed them, the rest as
    // that GPU computes them (a whole run on it gives them byte for byte).
    for api in crate::common::gpu_cli_apis() {
        let resumed = dir.path().join(format!("resumed-{api}"));
        copy_dir(&again, &resumed);
        let gpu = ["--backend", "gpu", "--gpu-backend", &api];
        let o = run_sweep(
            &[
                &[spec.as_str(), "--out", path_str(&resumed), "--resume"],
                &gpu[..],
            ]
            .concat(),
            &[],
        );
        assert!(o.status.success(), "{api}: {}", stderr(&o));
        let whole = dir.path().join(format!("whole-{api}"));
        let o = run_sweep(
            &[&[spec.as_str(), "--out", path_str(&whole)], &gpu[..]].concat(),
            &[],
        );
        assert!(o.status.success(), "{api}: {}", stderr(&o));
        let rows = |d: &Path| -> Vec<String> {
            fs::read_to_string(d.join("instances.csv"))
                .unwrap()
                .lines()
                .skip(1)
                .map(String::from)
                .collect()
        };
        let (r, cpu, gpu_rows) = (rows(&resumed), rows(&reference), rows(&whole));
        assert_eq!(r.len(), 24);
        assert_eq!(
            r[..10],
            cpu[..10],
            "{api}: the finished batches are the CPU's"
        );
        assert_eq!(r[10..], gpu_rows[10..], "{api}: the rest is the GPU's");
    }
}

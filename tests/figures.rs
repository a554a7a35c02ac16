//! Every plot kind renders a real image from a small results directory; `paper --quick`
//! runs end to end.

use crate::common::{assert_refused, path_str, rotorsweep, stderr, stdout, tempdir, write_file};
use std::fs;
use std::path::{Path, PathBuf};

const SPEC: &str = r#"
[axes]
speed = [700.0, 1100.0, 1500.0]
kr = { start = 5e6, stop = 1.25e8, num = 3, scale = "log" }
kt = [2.5e7]
[integration]
steps_per_rev = 128
transient_revs = 30
sampled_revs = 40
[outputs]
series = true
series_samples_per_rev = 16
lyapunov = true
plots = false
"#;

/// The PNG decodes to the figure size and is not blank.
pub fn assert_real_png(path: &Path) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), (1500, 900), "{}", path.display());
    let inked = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    let share = inked as f64 / (1500.0 * 900.0);
    assert!(
        share > 0.01,
        "{} is nearly blank ({share:.4} inked)",
        path.display()
    );
    let svg = fs::read_to_string(path.with_extension("svg")).unwrap();
    assert!(
        svg.contains("<svg") && svg.len() > 2000,
        "{} svg",
        path.display()
    );
}

/// Sweeps `spec` on the CPU backend into `dir/out`.
fn cpu_sweep(dir: &Path, spec: &str) -> PathBuf {
    let spec = write_file(dir, "spec.toml", spec);
    let out = dir.join("out");
    let o = rotorsweep(&["sweep", &spec, "--out", path_str(&out), "--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

#[test]
fn every_plot_kind_renders_from_a_results_directory() {
    let dir = tempdir();
    let out = cpu_sweep(dir.path(), SPEC);
    let csv = fs::read_to_string(out.join("instances.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "lyapunov_per_rev",
        "poincare_clusters",
        "class",
        "line1_order",
        "amp_1x_um",
        "amp_bn_um",
    ] {
        assert!(
            header.split(',').any(|h| h == col),
            "instances.csv lacks {col}"
        );
    }
    let o = rotorsweep(&["plot", path_str(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let plots = out.join("plots");
    for stem in ["amplitude", "cascade", "bifurcation", "map", "instance_0"] {
        let found: Vec<_> = fs::read_dir(&plots)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                name.starts_with(stem) && name.ends_with(".png")
            })
            .collect();
        assert!(!found.is_empty(), "no {stem} figure: {}", stdout(&o));
        for png in found {
            assert_real_png(&png);
        }
    }
    // One kind, one instance.
    let o = rotorsweep(&[
        "plot",
        path_str(&out),
        "--kind",
        "instance",
        "--instance",
        "4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_real_png(&plots.join("instance_4.png"));
    let o = rotorsweep(&[
        "plot",
        path_str(&out),
        "--kind",
        "instance",
        "--instance",
        "99",
    ]);
    assert_refused(&o, "--instance 99", "--instance 99");
}

#[test]
fn plots_refuse_what_does_not_fit() {
    let dir = tempdir();
    let out = cpu_sweep(dir.path(), &SPEC.replace("series = true", "series = false"));
    let o = rotorsweep(&["plot", path_str(&out), "--kind", "cascade"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("series"), "{}", stderr(&o));
    let o = rotorsweep(&["plot", path_str(dir.path())]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("manifest.json"), "{}", stderr(&o));
}

#[test]
fn a_simulate_directory_plots_its_instance() {
    let dir = tempdir();
    let out = dir.path().join("run");
    let o = rotorsweep(&[
        "simulate",
        "--rpm",
        "300",
        "--t-end",
        "1.5",
        "--steady-from",
        "0.5",
        "--out",
        path_str(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = rotorsweep(&["plot", path_str(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_real_png(&out.join("plots/instance.png"));
}

#[test]
fn paper_quick_runs_end_to_end() {
    let dir = tempdir();
    let out = dir.path().join("paper");
    let o = rotorsweep(&["paper", "--quick", "--out", path_str(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let claims: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("claims.json")).unwrap()).unwrap();
    let list = claims["claims"].as_array().unwrap();
    assert!(list.len() >= 15, "{} claims", list.len());
    for c in list {
        let v = c["verdict"].as_str().unwrap();
        assert!(["agrees", "partly", "disagrees"].contains(&v));
        assert!(
            !c["paper"].as_str().unwrap().is_empty() && !c["measured"].as_str().unwrap().is_empty()
        );
    }
    // Honest either way: the model parts ways with the paper somewhere (docs/model.md §9).
    assert!(list.iter().any(|c| c["verdict"] != "agrees"));
    assert!(list.iter().any(|c| c["id"] == "fig10a-rub-multiples"));
    for c in list {
        assert!(
            c["integration"].as_str().unwrap().contains("steps/rev")
                || c["integration"].as_str().unwrap().contains("RKF45")
        );
    }
    // Every grid is planned to pass the stability guard: no numerical blow-up (Fig. 5 runs
    // from 100 rad/s with kt up to 2.5e9, which 512 steps per revolution would not hold).
    let fig5 = fs::read_to_string(out.join("fig5/instances.csv")).unwrap();
    assert!(!fig5.contains("nonfinite") && !fig5.contains("diverged"));
    assert!(
        fs::read_to_string(out.join("fig5/manifest.json"))
            .unwrap()
            .contains("\"steps_per_rev\": 864")
    );
    let md = fs::read_to_string(out.join("claims.md")).unwrap();
    assert!(md.contains("| id | figure |") && md.contains("docs/model.md §9"));
    // The five figure kinds.
    let mut names = Vec::new();
    for study in fs::read_dir(&out).unwrap() {
        let plots = study.unwrap().path().join("plots");
        if let Ok(entries) = fs::read_dir(&plots) {
            names.extend(entries.map(|e| e.unwrap().file_name().to_string_lossy().into_owned()));
        }
    }
    for kind in ["amplitude", "cascade", "bifurcation", "map", "instance"] {
        assert!(
            names
                .iter()
                .any(|n| n.starts_with(kind) && n.ends_with(".png")),
            "no {kind} figure in {names:?}"
        );
    }
    // A second run replaces its own earlier output.
    let again = rotorsweep(&[
        "paper",
        "--quick",
        "--out",
        path_str(&out),
        "--backend",
        "cpu",
    ]);
    assert!(again.status.success(), "{}", stderr(&again));
}

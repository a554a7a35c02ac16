//! Refined maps (`[refine]`): the computed cells are the uniform map's, byte for byte; the
//! filled ones copy a computed corner and say so; a killed refinement resumes to the same
//! files; verify checks only computed rows; bad refinements are refused naming the key.

use crate::common::{
    Csv, assert_refused, path_str, rotorsweep, run_sweep, stderr, sweep, tempdir, write_file,
};
use rotorsweep::results::Results;
use std::fs;

/// A 17 × 17 speed × kr chaos map (printed friction sign, kt 2.5e7): P1, P2, tori and chaos.
const UNIFORM: &str = r#"
preset = "paper_literal_friction"
[axes]
speed = { start = 1000.0, stop = 2000.0, num = 17 }
kr = { start = 5e6, stop = 1.25e8, num = 17, scale = "log" }
kt = [2.5e7]
[integration]
steps_per_rev = 256
transient_revs = 60
sampled_revs = 60
[outputs]
lyapunov = true
plots = false
"#;

fn refined(on: &str, levels: u32) -> String {
    UNIFORM.replace(
        "[outputs]",
        &format!(
            "[refine]\naxes = [\"speed\", \"kr\"]\nlevels = {levels}\non = \"{on}\"\n[outputs]"
        ),
    )
}

#[test]
fn a_refined_map_equals_the_uniform_one_at_every_computed_cell() {
    let dir = tempdir();
    let uniform = sweep(dir.path(), "uniform", UNIFORM, &["--backend", "cpu"]);
    let u = Csv::read(&uniform.join("instances.csv"));
    let ur = Results::open(&uniform).unwrap();
    // λ is a field, not a label: a tolerance of 0.02 (the marginal band) refines all of this
    // map; 0.15 separates its chaos from its stable orbits.
    for (on, levels, tolerance) in [("class", 2, ""), ("lyapunov", 3, "\ntolerance = 0.15")] {
        let spec = refined(on, levels).replace(
            &format!("on = \"{on}\""),
            &format!("on = \"{on}\"{tolerance}"),
        );
        let out = sweep(
            dir.path(),
            &format!("{on}{levels}"),
            &spec,
            &["--backend", "cpu"],
        );
        let r = Csv::read(&out.join("instances.csv"));
        let rr = Results::open(&out).unwrap();
        let (refined, from) = (r.col("refined"), r.col("filled_from"));
        let keep: Vec<usize> = (0..r.header.len())
            .filter(|&c| c != refined && c != from)
            .collect();
        assert_eq!(
            keep.iter().map(|&c| &r.header[c]).collect::<Vec<_>>(),
            u.header.iter().collect::<Vec<_>>()
        );
        // What the refinement was on agrees with the uniform map: the class, or λ within
        // the tolerance.
        let (mut computed, mut same) = (0, 0);
        for (g, (a, b)) in u.rows.iter().zip(&r.rows).enumerate() {
            let cells: Vec<&String> = keep.iter().map(|&c| &b[c]).collect();
            match b[refined].as_str() {
                "computed" => {
                    computed += 1;
                    assert_eq!(b[from], "", "row {g}");
                    assert_eq!(
                        cells,
                        a.iter().collect::<Vec<_>>(),
                        "{on}: computed row {g}"
                    );
                    assert_eq!(
                        rr.poincare_of(g),
                        ur.poincare_of(g),
                        "{on}: Poincaré of {g}"
                    );
                }
                "filled" => {
                    // A copy of a computed row, all but its index and parameters.
                    let s: usize = b[from].parse().unwrap();
                    assert_eq!(r.rows[s][refined], "computed", "{on}: {g} filled from {s}");
                    let observed = r.col("status");
                    assert_eq!(b[observed..], r.rows[s][observed..], "{on}: {g} copies {s}");
                    assert_eq!(
                        &b[..observed - 2],
                        &a[..observed - 2],
                        "{on}: {g}'s parameters"
                    );
                    assert_eq!(rr.poincare_of(g), rr.poincare_of(s));
                }
                other => panic!("row {g}: refined = {other:?}"),
            }
            same += usize::from(if on == "class" {
                a[u.col("class")] == b[r.col("class")]
            } else {
                let l = |row: &[String], c: usize| row[c].parse::<f64>().unwrap();
                (l(a, u.col("lyapunov_per_rev")) - l(b, r.col("lyapunov_per_rev"))).abs() <= 0.15
            });
        }
        // The coarse grid (every 4th or 8th value and the last) is always computed, and the
        // map has class boundaries to refine: neither everything nor only the coarse grid.
        let coarse = if levels == 2 { 25 } else { 9 };
        assert!(
            computed > coarse && computed < 289,
            "{on}: {computed} of 289 computed"
        );
        assert!(same * 100 >= 289 * 95, "{on}: {same} of 289 cells agree");
        let summary = fs::read_to_string(out.join("manifest.json")).unwrap();
        assert!(
            summary.contains("\"refine\""),
            "the spec with its [refine] is recorded"
        );
    }
}

#[test]
fn a_killed_refinement_resumes_to_the_same_files() {
    let dir = tempdir();
    let spec = refined("class", 2);
    let whole = sweep(
        dir.path(),
        "whole",
        &spec,
        &["--backend", "cpu", "--threads", "1"],
    );
    let path = write_file(dir.path(), "r.toml", &spec);
    let out = dir.path().join("killed");
    let args = |extra: &[&'static str]| {
        let mut a = vec![
            path.as_str(),
            "--out",
            path_str(&out),
            "--backend",
            "cpu",
            "--threads",
            "1",
            "--batch-size",
            "16",
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |extra: &[&'static str], env: &[(&str, &str)]| {
        let a = args(extra);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        run_sweep(&a, env)
    };
    // Killed when storing the second level: the first stays, the second is recomputed.
    let trace = run(&[], &[("ROTORSWEEP_FAULT", "trace")]);
    let at = stderr(&trace)
        .lines()
        .find(|l| l.contains("rename") && l.contains("level-01.bin"))
        .and_then(|l| l.strip_prefix("fault point "))
        .and_then(|l| l.split(':').next())
        .expect("level 1 is stored")
        .to_string();
    fs::remove_dir_all(&out).unwrap();
    let kill = format!("kill@{at}");
    assert!(!run(&[], &[("ROTORSWEEP_FAULT", &kill)]).status.success());
    let parts = out.join(".partial/shard-0000-of-0001");
    assert!(parts.join("level-00.bin").exists() && !parts.join("level-01.bin").exists());
    let o = run(&["--resume"], &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["instances.csv", "poincare.npy"] {
        assert!(
            fs::read(whole.join(f)).unwrap() == fs::read(out.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn verify_checks_only_computed_rows_of_a_refined_map() {
    let dir = tempdir();
    let out = sweep(dir.path(), "r", &refined("class", 2), &["--backend", "cpu"]);
    let r = Csv::read(&out.join("instances.csv"));
    let o = rotorsweep(&["verify", path_str(&out), "--samples", "6"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("verify.json")).unwrap()).unwrap();
    let checked: Vec<u64> = report["checks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["index"].as_u64().unwrap())
        .collect();
    assert_eq!(checked.len(), 6);
    for g in &checked {
        assert_eq!(
            r.rows[*g as usize][r.col("refined")],
            "computed",
            "{g} checked"
        );
    }
    let filled = (0..r.rows.len())
        .find(|&g| r.rows[g][r.col("refined")] == "filled")
        .expect("a filled row");
    let o = rotorsweep(&["verify", path_str(&out), "--instances", &filled.to_string()]);
    assert_refused(&o, "not computed", "a filled instance");
    assert!(stderr(&o).contains(&r.rows[filled][r.col("filled_from")]));
}

#[test]
fn bad_refinements_are_refused_naming_the_key() {
    let dir = tempdir();
    let cases = [
        (
            refined("class", 2).replace("[\"speed\", \"kr\"]", "[\"speed\"]"),
            "refine.axes",
        ),
        (
            refined("class", 2).replace("[\"speed\", \"kr\"]", "[\"speed\", \"speed\"]"),
            "two different axes",
        ),
        (
            refined("class", 2).replace("\"kr\"]", "\"kq\"]"),
            "\"kq\" is not an axis",
        ),
        (
            refined("class", 2).replace("\"kr\"]", "\"kt\"]"),
            "at least 3",
        ),
        (refined("class", 0), "refine.levels = 0"),
        (refined("class", 11), "refine.levels = 11"),
        (refined("attractors", 2), "attractors need starts"),
        (
            refined("lyapunov", 2).replace("lyapunov = true", "lyapunov = false"),
            "outputs.lyapunov",
        ),
        (
            refined("class", 2).replace("on = \"class\"", "on = \"class\"\ntolerance = 0.1"),
            "only with on = \"lyapunov\"",
        ),
        (
            refined("lyapunov", 2)
                .replace("on = \"lyapunov\"", "on = \"lyapunov\"\ntolerance = -1.0"),
            "refine.tolerance = -1",
        ),
        (
            refined("sideways", 2),
            "\"sideways\" is not one of: class, attractors, lyapunov",
        ),
    ];
    for (k, (spec, needle)) in cases.iter().enumerate() {
        let path = write_file(dir.path(), &format!("bad{k}.toml"), spec);
        let o = rotorsweep(&[
            "sweep",
            &path,
            "--out",
            path_str(&dir.path().join(format!("o{k}"))),
        ]);
        assert_refused(&o, needle, needle);
    }
    let path = write_file(dir.path(), "r.toml", refined("class", 2));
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
    assert_refused(&o, "--shards with [refine]", "a sharded refinement");
}

#[test]
fn an_edited_filled_row_is_reported_by_verify() {
    let dir = tempdir();
    let out = sweep(dir.path(), "r", &refined("class", 2), &["--backend", "cpu"]);
    let path = out.join("instances.csv");
    let text = fs::read_to_string(&path).unwrap();
    let r = Csv::read(&path);
    let filled = (0..r.rows.len())
        .find(|&g| r.rows[g][r.col("refined")] == "filled")
        .expect("a filled row");
    let computed = (1..r.rows.len())
        .find(|&g| r.rows[g][r.col("refined")] == "computed")
        .expect("a computed row");
    let edit = |g: usize, f: &dyn Fn(&mut Vec<String>)| {
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let mut cells: Vec<String> = lines[g + 1].split(',').map(String::from).collect();
        f(&mut cells);
        lines[g + 1] = cells.join(",");
        fs::write(&path, lines.join("\n") + "\n").unwrap();
    };
    let (p2p, what, from) = (r.col("p2p_x_um"), r.col("refined"), r.col("filled_from"));
    type Edit<'a> = &'a dyn Fn(&mut Vec<String>);
    let cases: [(usize, Edit, &str); 3] = [
        (
            filled,
            &|c| c[p2p] = "1.5".into(),
            "cells from status on differ",
        ),
        (
            computed,
            &|c| (c[what], c[from]) = ("filled".into(), "999999".into()),
            "is not an instance",
        ),
        (
            filled,
            &|c| c[from] = filled.to_string(),
            "not a computed row",
        ),
    ];
    for (g, change, needle) in cases {
        edit(g, change);
        let o = rotorsweep(&["verify", path_str(&out), "--samples", "1"]);
        let all = format!("{}{}", crate::common::stdout(&o), stderr(&o));
        assert!(!o.status.success(), "{needle}: verify passed");
        assert!(
            all.contains(&format!("row of instance {g}")) && all.contains(needle),
            "{needle}: {all}"
        );
    }
    fs::write(&path, &text).unwrap();
}

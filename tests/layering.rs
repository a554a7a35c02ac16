//! The layering of src/: each module uses only the modules listed above it in lib.rs's
//! layer list (the README's Layout), so no dependency runs back up.

use std::fs;
use std::path::Path;

/// The layers, lowest first, as lib.rs documents them.
fn layers() -> Vec<String> {
    let lib = fs::read_to_string("src/lib.rs").unwrap();
    let text: String = lib
        .lines()
        .skip_while(|l| !l.contains("Layers,"))
        .take_while(|l| l.starts_with("//!"))
        .collect();
    text.split("[`")
        .skip(1)
        .map(|s| s.split('`').next().unwrap().to_string())
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn no_module_uses_one_above_it() {
    let order = layers();
    assert!(order.len() > 10 && order[0] == "vocab", "{order:?}");
    let rank = |m: &str| order.iter().position(|o| o == m);
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let mut upward = Vec::new();
    for f in files {
        let rel = f.strip_prefix("src").unwrap();
        let top = rel
            .iter()
            .next()
            .unwrap()
            .to_string_lossy()
            .replace(".rs", "");
        let Some(own) = rank(&top) else {
            continue; // lib.rs, main.rs
        };
        let code: String = fs::read_to_string(&f)
            .unwrap()
            .lines()
            .map(|l| l.split("//").next().unwrap())
            .collect::<Vec<_>>()
            .join("\n");
        for (i, _) in code.match_indices("crate::") {
            let used: String = code[i + 7..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if let Some(r) = rank(&used)
                && r > own
            {
                upward.push(format!("{} uses crate::{used}", f.display()));
            }
        }
    }
    upward.sort();
    upward.dedup();
    assert!(
        upward.is_empty(),
        "dependencies that run back up: {upward:#?}"
    );
}

/// The code of every Rust file under `src/` (comments dropped), by path.
fn sources() -> Vec<(std::path::PathBuf, String)> {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    files
        .into_iter()
        .map(|f| {
            let code = fs::read_to_string(&f)
                .unwrap()
                .lines()
                .map(|l| l.split("//").next().unwrap())
                .collect::<Vec<_>>()
                .join("\n");
            (f, code)
        })
        .collect()
}

#[test]
fn every_module_of_src_is_a_listed_layer() {
    let order = layers();
    let mut unlisted: Vec<String> = fs::read_dir("src")
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| p.file_name().unwrap().to_string_lossy().replace(".rs", ""))
        .filter(|m| m != "lib" && m != "main" && !order.contains(m))
        .collect();
    unlisted.sort();
    assert!(
        unlisted.is_empty(),
        "modules of src/ missing from lib.rs's layer list: {unlisted:?}"
    );
}

#[test]
fn instances_run_only_in_the_instance_layer() {
    // One home for running an instance: the integration loops (RK4 steps over revolutions,
    // the RKF45 solve) and the divergence rule they apply at each revolution's end are
    // called from `instance` alone; everything else runs instances through it.
    let homes = [
        ("rkf45::solve(", "src/instance/reference.rs"),
        (".advance(&phases", "src/instance/twin.rs"),
        (".advance_ramp(&phases", "src/instance/twin.rs"),
        ("failure(lane", "src/instance/twin.rs"),
        ("failure(y[..NQ]", "src/instance/reference.rs"),
    ];
    // Where the step is defined (Rk4::step is one step, for benches and tests).
    let definitions = ["src/integrate/rk4.rs"];
    let applies_rule = |code: &str| {
        code.match_indices("failure(").any(|(i, _)| {
            !code[..i]
                .chars()
                .next_back()
                .is_some_and(|c| c.is_alphanumeric() || c == '_')
        })
    };
    let mut strays = Vec::new();
    for (f, code) in sources() {
        let path = f.to_string_lossy().into_owned();
        for (call, home) in homes {
            if code.contains(call) && path != home && !definitions.contains(&path.as_str()) {
                strays.push(format!("{path} calls {call} (its home is {home})"));
            }
        }
        // The divergence rule is defined in vocab and applied only where instances run; the
        // generator writes the kernel's twin of it as WGSL text (as shaders/hand.wgsl holds
        // the hand-written model's).
        let mirrors = ["src/vocab.rs", "src/gpu/model_wgsl/sweep.rs"];
        if applies_rule(&code)
            && !path.starts_with("src/instance/")
            && !mirrors.contains(&path.as_str())
        {
            strays.push(format!("{path} applies the divergence rule itself"));
        }
    }
    for (call, home) in homes {
        let found = sources()
            .into_iter()
            .any(|(f, code)| f.to_string_lossy() == home && code.contains(call));
        assert!(found, "{home} no longer calls {call}: update this test");
    }
    assert!(strays.is_empty(), "{strays:#?}");
}

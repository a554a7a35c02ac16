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

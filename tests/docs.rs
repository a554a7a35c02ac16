//! The documents match the code: every `docs/model.md §n` the code cites exists, nothing
//! refers to a file outside the repository, and the paths ARCHITECTURE.md and the README's
//! layout name exist (and every module of src/ is on the architecture's map).

use std::fs;
use std::path::{Path, PathBuf};

/// Every file under `dir` with one of `extensions` (all files when empty).
fn files(dir: &Path, extensions: &[&str], out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, extensions, out);
        } else if extensions.is_empty()
            || p.extension()
                .is_some_and(|x| extensions.contains(&x.to_string_lossy().as_ref()))
        {
            out.push(p);
        }
    }
}

/// The texts of the repository that cite or name things: code, shaders, tests, scripts,
/// the Python package and the documents.
fn texts() -> Vec<(PathBuf, String)> {
    let mut paths = Vec::new();
    for dir in [
        "src", "shaders", "tests", "benches", "python", "scripts", "examples",
    ] {
        files(
            Path::new(dir),
            &["rs", "wgsl", "py", "sh", "toml", "md"],
            &mut paths,
        );
    }
    paths.extend(["README.md", "ARCHITECTURE.md", "docs/model.md"].map(PathBuf::from));
    paths
        .into_iter()
        .filter_map(|p| fs::read_to_string(&p).ok().map(|t| (p, t)))
        .collect()
}

/// The section numbers docs/model.md has headings for (`## 8.`, `### 8.1`, `## 5b.`).
fn model_sections() -> Vec<String> {
    fs::read_to_string("docs/model.md")
        .unwrap()
        .lines()
        .filter(|l| l.starts_with('#'))
        .filter_map(|l| l.trim_start_matches('#').split_whitespace().next())
        .map(|n| n.trim_end_matches('.').to_string())
        .collect()
}

#[test]
fn every_cited_model_section_exists() {
    let sections = model_sections();
    assert!(sections.contains(&"8.1".to_string()), "{sections:?}");
    let mut missing = Vec::new();
    let mut cited = 0;
    for (path, text) in texts() {
        if path.ends_with("tests/docs.rs") {
            continue;
        }
        for (i, _) in text.match_indices("docs/model.md §") {
            let rest = &text[i + "docs/model.md §".len()..];
            let number: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '.')
                .collect();
            let number = number.trim_end_matches('.').to_string();
            cited += 1;
            if !sections.contains(&number) {
                missing.push(format!("{}: §{number}", path.display()));
            }
        }
    }
    assert!(cited > 50, "only {cited} citations found");
    missing.sort();
    missing.dedup();
    assert!(
        missing.is_empty(),
        "sections cited but not in docs/model.md: {missing:#?}"
    );
}

#[test]
fn nothing_refers_outside_the_repository() {
    let mut outside = Vec::new();
    for (path, text) in texts() {
        if path.ends_with("tests/docs.rs") {
            continue;
        }
        for needle in ["../shared", "shared/model.md", "/work/"] {
            if text.contains(needle) {
                outside.push(format!("{} names {needle}", path.display()));
            }
        }
    }
    assert!(outside.is_empty(), "{outside:#?}");
}

/// The `src/…`, `shaders/…`, `tests/…`, `docs/…`, `scripts/…` paths a document names.
fn named_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for root in [
        "src/",
        "shaders/",
        "scripts/",
        "docs/",
        "benches/",
        "examples/",
    ] {
        for (i, _) in text.match_indices(root) {
            if i > 0 {
                let before = text[..i].chars().next_back().unwrap();
                if before.is_alphanumeric() || before == '/' || before == '_' || before == '.' {
                    continue;
                }
            }
            let path: String = text[i..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || matches!(c, '/' | '_' | '.' | '-'))
                .collect();
            out.push(path.trim_end_matches(['.', '/']).to_string());
        }
    }
    out
}

#[test]
fn the_architecture_and_the_layout_name_real_files() {
    for doc in ["ARCHITECTURE.md", "README.md"] {
        let text = fs::read_to_string(doc).unwrap();
        let mut missing: Vec<String> = named_paths(&text)
            .into_iter()
            .filter(|p| !p.contains('*') && !Path::new(p).exists())
            .collect();
        missing.sort();
        missing.dedup();
        assert!(
            missing.is_empty(),
            "{doc} names paths that do not exist: {missing:?}"
        );
    }
    let architecture = fs::read_to_string("ARCHITECTURE.md").unwrap();
    let mut unmapped = Vec::new();
    for e in fs::read_dir("src").unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().replace(".rs", "");
        if name != "lib" && name != "main" && !architecture.contains(&format!("**`{name}`**")) {
            unmapped.push(name);
        }
    }
    assert!(
        unmapped.is_empty(),
        "modules of src/ ARCHITECTURE.md does not describe: {unmapped:?}"
    );
}

/// The rows of the README table whose header line starts with `header`.
fn table_rows<'a>(readme: &'a str, header: &str) -> Vec<&'a str> {
    let start = readme
        .find(header)
        .unwrap_or_else(|| panic!("no table {header:?}"));
    readme[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .collect()
}

#[test]
fn every_claim_of_the_verified_and_guarantee_tables_names_a_test_that_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = fs::read_to_string(root.join("README.md")).unwrap();
    let mut named = 0;
    for header in [
        "| check | target (docs/model.md) | measured | test |",
        "| fault | what remains | tested in |",
    ] {
        let rows = table_rows(&readme, header);
        assert!(rows.len() >= 10, "{header}: {} rows", rows.len());
        for row in rows {
            let last = row.trim_end_matches('|').rsplit('|').next().unwrap();
            // `path::name`, in backticks, one or more per row.
            let tests: Vec<&str> = last
                .split('`')
                .skip(1)
                .step_by(2)
                .filter(|t| t.contains("::"))
                .collect();
            assert!(!tests.is_empty(), "a row without its test: {row}");
            for t in tests {
                assert_is_a_test(root, t);
                named += 1;
            }
        }
    }
    assert!(named >= 50, "{named} tests named");
}

/// `t` (`path::name`) names a test that exists: a `#[test]` fn of a Rust file (not a
/// helper), or a Python test function.
fn assert_is_a_test(root: &Path, t: &str) {
    let (path, name) = t.split_once("::").unwrap();
    let text = fs::read_to_string(root.join(path)).unwrap_or_else(|e| panic!("{t}: {path}: {e}"));
    let defined = [format!("fn {name}("), format!("def {name}(")]
        .iter()
        .any(|d| text.contains(d.as_str()));
    assert!(defined, "{t}: no test {name} in {path}");
    if path.ends_with(".rs") {
        let at = text.find(&format!("fn {name}(")).unwrap();
        let attr = text[..at].trim_end().rsplit('\n').next().unwrap_or("");
        assert!(attr.trim() == "#[test]", "{t} is not a #[test]");
    }
}

/// Every test the documents name anywhere — `tests/….rs::name`, `src/….rs::name`,
/// `python/….py::name` in backticks, in prose as in tables — exists and is a test.
#[test]
fn every_test_the_documents_name_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut named = 0;
    for doc in [
        "README.md",
        "docs/model.md",
        "docs/testing.md",
        "ARCHITECTURE.md",
    ] {
        let text = fs::read_to_string(root.join(doc)).unwrap();
        for quoted in text.split('`').skip(1).step_by(2) {
            let Some((path, name)) = quoted.split_once("::") else {
                continue;
            };
            let source = (path.starts_with("tests/")
                || path.starts_with("src/")
                || path.starts_with("python/"))
                && (path.ends_with(".rs") || path.ends_with(".py"));
            if source && name.chars().all(|c| c.is_alphanumeric() || c == '_') {
                assert_is_a_test(root, quoted);
                named += 1;
            }
        }
    }
    assert!(named >= 100, "{named} tests named");
}

/// The counts the README states are the counts the tests run.
#[test]
fn the_readme_states_the_counts_the_tests_run() {
    let readme = fs::read_to_string("README.md").unwrap();
    let hostile = format!(
        "`tests/hostile.rs` feeds {} malformed inputs",
        crate::hostile::HOSTILE_INPUTS
    );
    assert!(
        readme.contains(&hostile),
        "the README does not say {hostile:?}"
    );
}

//! Model files generated from their grammar — nodes (names, masses, the ground's name
//! taken, duplicates), elements of every kind and of none (fields of their kind, of another
//! kind, unknown; attachments to known, unknown and the same nodes), aliases (to fields
//! that are there and that are not) — swept by a small spec with a field axis and an
//! observed node, through what `rotorsweep sweep` does: read the model, plan (its guard at
//! the axes' corners) and, where the plan is small, a sweep on the CPU. Every case ends in a
//! refusal that names what it refuses (a node, an element, a key or a value) or in a
//! complete results directory that opens checked; a panic fails the case.
//!
//! `ROTORSWEEP_FUZZ_CASES` sets the number of cases (a fifth of it here; default 2000).

use crate::fuzz::{axis, names_something, number, numbers, small, sweep_small, value, words};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rotorsweep::plan::Plan;
use std::panic::{AssertUnwindSafe, catch_unwind};

const NODES: [&str; 5] = ["disk", "hub", "casing", "ground", "disk"];
const KINDS: [&str; 6] = [
    "spring",
    "damper",
    "rub",
    "imbalance",
    "ball_bearing",
    "gear",
];
/// Every kind's fields, a shorthand, a choice and a key of no kind.
const FIELDS: [&str; 16] = [
    "k",
    "kxx",
    "kxy",
    "c",
    "cyy",
    "me",
    "e",
    "phase_deg",
    "clearance",
    "kr",
    "f",
    "friction_sign",
    "hertz",
    "balls",
    "friction",
    "colour",
];

/// A node of the generated model, its `mass` mostly plausible.
fn node() -> impl Strategy<Value = String> {
    (
        prop::sample::select(NODES.to_vec()),
        numbers(&["10.0", "1.0", "0.5", "32.1", "0.0", "-1.0"]),
    )
        .prop_map(|(name, mass)| format!("[[node]]\nname = \"{name}\"\nmass = {mass}\n"))
}

/// An element: a kind, a name, an attachment and up to three fields.
fn element() -> impl Strategy<Value = String> {
    let ends = prop::sample::select(vec![
        "[\"disk\", \"ground\"]",
        "[\"disk\", \"hub\"]",
        "[\"hub\", \"casing\"]",
        "[\"disk\", \"disk\"]",
        "[\"ground\", \"disk\"]",
        "[\"disk\", \"nowhere\"]",
        "[\"disk\"]",
    ]);
    let field = (
        prop::sample::select(FIELDS.to_vec()),
        prop_oneof![
            6 => numbers(&["1.0e6", "5.0e6", "200.0", "1.0e-4", "0.1", "8.0", "1.0", "-1.0", "0.0"]),
            1 => words(&["sliding", "spin", "static", "geometric"]),
        ],
    );
    (
        prop::sample::select(KINDS.to_vec()),
        prop::sample::select(vec!["shaft", "rub", "e1", "disk", "bearing"]),
        prop::option::of(ends),
        prop::bool::weighted(0.3),
        prop::collection::vec(field, 0..4),
    )
        .prop_map(|(kind, name, ends, by_node, fields)| {
            let mut text = format!("[[element]]\nkind = \"{kind}\"\nname = \"{name}\"\n");
            match (ends, by_node) {
                (_, true) => text.push_str("node = \"disk\"\n"),
                (Some(ends), false) => text.push_str(&format!("between = {ends}\n")),
                (None, false) => {}
            }
            let mut seen = Vec::new();
            for (k, v) in fields {
                if !seen.contains(&k) {
                    seen.push(k);
                    text.push_str(&format!("{k} = {v}\n"));
                }
            }
            text
        })
}

/// A model: the Jeffcott example mostly (so that many cases run), with generated nodes,
/// elements and aliases added, or generated whole.
fn model() -> impl Strategy<Value = String> {
    let jeffcott = crate::common::model_file_example();
    let alias = prop::sample::select(vec![
        "kr = \"rub.kr\"",
        "k = [\"shaft.k\", \"rub.kr\"]",
        "m = \"disk.mass\"",
        "bad = \"nope.k\"",
        "mixed = [\"rub.kr\", \"disk.mass\"]",
        "speed = \"rub.kr\"",
    ]);
    // Half the cases add nothing to the example: their spec is what varies.
    let few = |n: usize| prop_oneof![1 => Just(0usize), 1 => 0..n];
    (
        prop::bool::weighted(0.8),
        few(3).prop_flat_map(|n| prop::collection::vec(node(), n)),
        few(3).prop_flat_map(|n| prop::collection::vec(element(), n)),
        prop::option::weighted(0.3, alias),
        prop::option::of(prop_oneof![value(), Just("\"x\"".to_string())]),
    )
        .prop_map(move |(base, nodes, elements, alias, name)| {
            let mut text = String::new();
            if base {
                // The example's tables first, then the generated ones (its [alias] and
                // [preset] tables end the file, so they are dropped here).
                text.push_str(jeffcott.split("[alias]").next().unwrap());
            } else {
                let name = name.unwrap_or_else(|| "\"generated\"".into());
                text.push_str(&format!("name = {name}\n"));
            }
            for n in nodes {
                text.push_str(&n);
            }
            for e in elements {
                text.push_str(&e);
            }
            if let Some(a) = alias {
                text.push_str(&format!("[alias]\n{a}\n"));
            }
            text
        })
}

/// The spec that sweeps it: two speeds, a field axis and an observed node, small.
fn spec() -> impl Strategy<Value = String> {
    (
        prop_oneof![
            6 => prop::sample::select(vec!["\"rub.kr\"", "\"shaft.k\"", "\"disk.mass\""]),
            1 => prop::sample::select(vec!["kr", "\"rub.colour\"", "\"hub.mass\"", "rub"]),
        ],
        prop_oneof![
            4 => prop::sample::select(vec!["[0.0, 5.0e6]", "[1.0e6]", "[10.0, 20.0]", "[5.0e6]"]).prop_map(String::from),
            1 => axis(&["0.0", "5.0e6", "1.0e6", "10.0", "-1.0", "1e12"]),
        ],
        prop::option::weighted(0.3, prop::sample::select(vec!["disk", "hub", "nowhere"])),
        prop::option::weighted(0.2, number()),
    )
        .prop_map(|(field, values, node, steps)| {
            let mut text = format!(
                "model = \"m.toml\"\n[axes]\nspeed = [200.0, 300.0]\n{field} = {values}\n\
                 [integration]\nsteps_per_rev = {}\ntransient_revs = 2\nsampled_revs = 2\n\
                 [outputs]\nplots = false\nlyapunov = true\n",
                steps.unwrap_or_else(|| "64".into())
            );
            if let Some(node) = node {
                text.push_str(&format!("node = \"{node}\"\n"));
            }
            text
        })
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Reached {
    Refused,
    Planned,
    Ran,
}

/// One case: the files written, planned, and swept when small. An `Err` fails the test.
fn one(model: &str, spec: &str, dir: &std::path::Path) -> Result<Reached, String> {
    std::fs::write(dir.join("m.toml"), model).map_err(|e| e.to_string())?;
    let spec_path = dir.join("spec.toml");
    std::fs::write(&spec_path, spec).map_err(|e| e.to_string())?;
    // What a refusal names must be in the files, not their paths (every message names
    // the spec's path, and the model's).
    let refused = |e: anyhow::Error| -> Result<Reached, String> {
        let message = format!("{e:#}").replace(&dir.display().to_string(), "DIR");
        let spec_words = spec.replace("model = \"m.toml\"", "");
        // Or a table of the model's grammar that is missing or wrong.
        let table = ["[[node]]", "[[element]]", "[alias]", "[preset"]
            .iter()
            .any(|t| message.contains(t));
        if table || names_something(&message, model) || names_something(&message, &spec_words) {
            Ok(Reached::Refused)
        } else {
            Err(format!("refused without naming anything: {message}"))
        }
    };
    let plan = match Plan::from_file(&spec_path) {
        Ok(p) => p,
        Err(e) => return refused(e),
    };
    if !small(&plan) {
        return Ok(Reached::Planned);
    }
    match sweep_small(&plan, &dir.join("out"))? {
        Err(e) => refused(e),
        Ok(()) => Ok(Reached::Ran),
    }
}

#[test]
fn generated_model_files_are_refused_naming_what_is_wrong_or_swept_to_a_complete_directory() {
    let cases = std::env::var("ROTORSWEEP_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .map_or(2000, |n| (n / 5).max(1));
    let dir = crate::common::tempdir();
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    });
    let reached = std::sync::Mutex::new(std::collections::HashMap::<Reached, u32>::new());
    let result = runner.run(&(model(), spec()), |(model, spec)| {
        let outcome = catch_unwind(AssertUnwindSafe(|| one(&model, &spec, dir.path())));
        let _ = std::fs::remove_dir_all(dir.path().join("out"));
        let shown = format!("--- model ---\n{model}--- spec ---\n{spec}");
        match outcome {
            Ok(Ok(r)) => {
                *reached.lock().unwrap().entry(r).or_default() += 1;
                Ok(())
            }
            Ok(Err(why)) => Err(TestCaseError::fail(format!("{why}\n{shown}"))),
            Err(_) => Err(TestCaseError::fail(format!("panicked\n{shown}"))),
        }
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    // Both ends are reached: refusals, and sweeps that ran.
    let reached = reached.into_inner().unwrap();
    eprintln!("model fuzz: {cases} cases, {reached:?}");
    for r in [Reached::Refused, Reached::Ran] {
        let share = reached.get(&r).copied().unwrap_or(0) as f64 / cases as f64;
        assert!(
            share > 0.05,
            "{r:?} in {:.1} % of the cases: {reached:?}",
            100.0 * share
        );
    }
}

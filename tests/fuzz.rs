//! Specs generated from the whole grammar — every table, its keys and unknown ones, every
//! kind of value (numbers in range and at the extremes, NaN, ±∞, huge, zero, negative,
//! strings, booleans, arrays, empty ones, ranges) — through what `rotorsweep sweep` does:
//! parse, plan, and, where the plan is small, a sweep on the CPU backend into a fresh
//! directory. Every case must end in a refusal that names what it refuses (a key, a value
//! or a line of the file) or in a complete results directory that opens checked; a panic
//! fails the case (proptest reports the smallest spec that does it).
//!
//! `ROTORSWEEP_FUZZ_CASES` sets the number of cases (default 10 000, the README's count).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rotorsweep::plan::{Plan, SweepSpec};
use rotorsweep::results::Results;
use rotorsweep::runner::protocol::{SweepRequest, sweep};
use rotorsweep::sweep::cpu::CpuBackend;
use rotorsweep::vocab::Precision;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// A TOML value, written as text.
pub(crate) fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        // Plausible values of every scale the spec takes.
        4 => prop::sample::select(vec![
            "0.0", "1.0", "2.0", "4.0", "8.0", "16.0", "64.0", "100.0", "600.0", "1000.0",
            "1200.0", "1500.0", "2000.0", "2.5e6", "2.5e7", "6.8e7", "1.25e8", "0.5", "0.02",
        ])
        .prop_map(String::from),
        // The extremes.
        2 => prop::sample::select(vec![
            "nan", "inf", "-inf", "-1.0", "-0.0", "1e308", "-1e308", "1e-308", "5e-324",
            "1e300", "1e30", "1e9", "4294967296", "4294967295", "-4294967296", "1e6",
        ])
        .prop_map(String::from),
        // Any integer and any float.
        1 => any::<i64>().prop_map(|v| v.to_string()),
        1 => any::<f64>().prop_map(|v| {
            if v.is_nan() {
                "nan".into()
            } else if v.is_infinite() {
                if v > 0.0 { "inf".into() } else { "-inf".into() }
            } else {
                format!("{v:e}")
            }
        }),
        1 => (0u32..40).prop_map(|v| v.to_string()),
    ]
}

pub(crate) fn value() -> impl Strategy<Value = String> {
    let scalar = prop_oneof![
        6 => number(),
        1 => prop::sample::select(vec![
            "\"\"", "\"up\"", "\"down\"", "\"both\"", "\"auto\"", "\"off\"", "\"class\"",
            "\"attractors\"", "\"lyapunov\"", "\"log\"", "\"linear\"", "\"speed\"", "\"kr\"",
            "\"paper_printed\"", "\"x\"", "true", "false",
        ])
        .prop_map(String::from),
    ];
    prop_oneof![
        5 => scalar.clone(),
        3 => prop::collection::vec(number(), 0..5).prop_map(|v| format!("[{}]", v.join(", "))),
        2 => (number(), number(), prop_oneof![number(), (0u32..12).prop_map(|n| n.to_string())],
              prop::option::of(prop::sample::select(vec!["\"log\"", "\"linear\"", "\"cubic\""])))
            .prop_map(|(a, b, n, scale)| match scale {
                Some(s) => format!("{{ start = {a}, stop = {b}, num = {n}, scale = {s} }}"),
                None => format!("{{ start = {a}, stop = {b}, num = {n} }}"),
            }),
        1 => prop::collection::vec(scalar, 0..3).prop_map(|v| format!("[{}]", v.join(", "))),
    ]
}

/// Strings from `valid` mostly, anything now and then.
pub(crate) fn words(valid: &[&'static str]) -> BoxedStrategy<String> {
    prop_oneof![
        16 => prop::sample::select(valid.to_vec()).prop_map(|w| format!("\"{w}\"")),
        1 => value(),
    ]
    .boxed()
}

/// Numbers mostly plausible for the key (`plausible`), at the extremes now and then, and
/// any value at all rarely.
pub(crate) fn numbers(plausible: &[&'static str]) -> BoxedStrategy<String> {
    prop_oneof![
        12 => prop::sample::select(plausible.to_vec()).prop_map(String::from),
        3 => number(),
        1 => value(),
    ]
    .boxed()
}

fn flags() -> BoxedStrategy<String> {
    prop_oneof![16 => Just("false".to_string()), 4 => Just("true".to_string()), 1 => value()]
        .boxed()
}

/// An axis: a short list or a range of plausible values for `key`, or anything.
pub(crate) fn axis(plausible: &[&'static str]) -> BoxedStrategy<String> {
    let one = prop_oneof![5 => prop::sample::select(plausible.to_vec()).prop_map(String::from), 1 => number()];
    prop_oneof![
        10 => prop::collection::vec(one.clone(), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
        4 => (one.clone(), one, prop_oneof![4 => (1u32..5).prop_map(|n| n.to_string()), 1 => number()])
            .prop_map(|(a, b, n)| format!("{{ start = {a}, stop = {b}, num = {n} }}")),
        1 => value(),
    ]
    .boxed()
}

/// A table's keys, each with its value generator.
type Keyed = Vec<(&'static str, BoxedStrategy<String>)>;

/// The tables of a spec, each key with its own value generator (and a key nobody knows).
fn tables() -> Vec<(&'static str, Keyed)> {
    let revs = || numbers(&["0", "1", "2", "3", "8", "50", "300", "100000"]);
    let speeds = [
        "600.0", "1000.0", "1200.0", "1500.0", "2000.0", "0.0", "-1.0",
    ];
    let stiff = ["0.0", "2.5e6", "2.5e7", "6.8e7", "1.25e8", "-1.0"];
    let offsets = ["0.0", "10.0", "-60.0", "100.0", "500.0", "501.0"];
    let mut params: Vec<(&'static str, BoxedStrategy<String>)> =
        rotorsweep::model::Params::known_keys()
            .into_iter()
            .map(|k| {
                (
                    k,
                    numbers(&["0.0", "1.0", "0.5", "2.5e7", "1e-3", "-1.0", "12"]),
                )
            })
            .collect();
    params.push(("colour", value().boxed()));
    vec![
        (
            "",
            vec![
                ("preset", words(&["paper_printed", "paper_literal_friction", "fig6e", "nope"])),
            ],
        ),
        ("params", params),
        (
            "axes",
            vec![
                ("speed", axis(&speeds)),
                ("speed_rpm", axis(&["6000.0", "12000.0", "0.0"])),
                ("kr", axis(&stiff)),
                ("kt", axis(&stiff)),
                ("x0_um", axis(&offsets)),
                ("vx0_mm_s", axis(&["0.0", "100.0", "1e6", "2e6"])),
                ("ramp_rate", axis(&["100.0", "2000.0", "1e5", "0.0"])),
                ("mu", axis(&["0.1", "0.3", "-1.0"])),
                ("sample", axis(&["1.0"])),
                ("colour", value().boxed()),
            ],
        ),
        (
            "integration",
            vec![
                ("steps_per_rev", numbers(&["16", "32", "64", "128", "0", "1", "100000"])),
                ("transient_revs", revs()),
                ("sampled_revs", revs()),
                ("settle", words(&["auto", "off", "sometimes"])),
            ],
        ),
        (
            "outputs",
            vec![
                ("series", flags()),
                ("series_samples_per_rev", numbers(&["1", "4", "8", "0", "1000"])),
                ("lyapunov", flags()),
                ("plots", flags()),
                ("casing_acceleration", flags()),
            ],
        ),
        (
            "initial",
            vec![
                ("samples", numbers(&["1", "2", "3", "0", "1000001"])),
                ("seed", numbers(&["1", "7", "0", "-1"])),
                ("disk_um", numbers(&offsets)),
                ("disk_mm_s", numbers(&["0.0", "100.0", "1e6", "1e308"])),
            ],
        ),
        (
            "continuation",
            vec![
                ("axis", words(&["speed", "kr", "kt", "x0_um", "nowhere"])),
                ("direction", words(&["up", "down", "both", "sideways"])),
            ],
        ),
        (
            "ramp",
            vec![
                ("from", numbers(&speeds)),
                ("to", numbers(&speeds)),
                ("rate", numbers(&["100.0", "2000.0", "1e5", "1e6", "0.0"])),
                ("bin_width", numbers(&["10.0", "50.0", "1000.0", "0.0"])),
            ],
        ),
        (
            "refine",
            vec![
                (
                    "axes",
                    prop_oneof![
                        4 => prop::sample::select(vec!["[\"speed\", \"kr\"]", "[\"kr\", \"speed\"]", "[\"speed\"]", "[\"speed\", \"speed\"]", "[]"])
                            .prop_map(String::from),
                        1 => value(),
                    ]
                    .boxed(),
                ),
                ("levels", numbers(&["1", "2", "0", "11"])),
                ("on", words(&["class", "attractors", "lyapunov", "colour"])),
                ("tolerance", numbers(&["0.02", "0.0", "-1.0"])),
            ],
        ),
    ]
}

/// A spec: a valid small base (so that many cases get as far as running), each table kept,
/// dropped or filled with generated keys.
fn spec() -> impl Strategy<Value = String> {
    let per_table: Vec<_> = tables()
        .into_iter()
        .map(|(name, keyed)| {
            let entry = prop::sample::select((0..keyed.len()).collect::<Vec<_>>())
                .prop_flat_map(move |k| (Just(k), keyed[k].1.clone()));
            (Just(name), prop::collection::vec(entry, 0..3), 0u8..8)
        })
        .collect();
    let names: Vec<Vec<&'static str>> = tables()
        .into_iter()
        .map(|(_, keyed)| keyed.into_iter().map(|(k, _)| k).collect())
        .collect();
    per_table.prop_map(move |tables| {
        let mut text = String::new();
        for (t, (name, entries, dice)) in tables.into_iter().enumerate() {
            // The base keeps the run small and valid until a generated key replaces it;
            // the optional tables appear in one case of four.
            let base: &[(&str, &str)] = match (name, dice) {
                ("", 0..=6) => &[("preset", "\"paper_printed\"")],
                ("axes", 0..=6) => &[("speed", "[1000.0, 1400.0]")],
                ("integration", 0..=6) => &[
                    ("steps_per_rev", "64"),
                    ("transient_revs", "1"),
                    ("sampled_revs", "1"),
                ],
                ("outputs", 0..=6) => &[("plots", "false")],
                ("initial", 0) => &[("samples", "2")],
                ("continuation", 0) => &[("axis", "\"speed\"")],
                ("ramp", 0) => &[("from", "1000.0"), ("to", "1200.0"), ("rate", "2000.0")],
                ("refine", 0) => &[
                    ("axes", "[\"speed\", \"kr\"]"),
                    ("levels", "1"),
                    ("on", "\"class\""),
                ],
                _ => &[],
            };
            let optional = ["initial", "continuation", "ramp", "refine", "params"].contains(&name);
            if optional && dice >= 2 {
                continue;
            }
            let mut lines: Vec<(String, String)> = base
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect();
            for (k, v) in entries {
                let key = names[t][k];
                match lines.iter_mut().find(|(have, _)| have == key) {
                    Some(line) => line.1 = v,
                    None => lines.push((key.to_string(), v)),
                }
            }
            if !name.is_empty() {
                text.push_str(&format!("[{name}]\n"));
            }
            for (k, v) in lines {
                text.push_str(&format!("{k} = {v}\n"));
            }
        }
        text
    })
}

/// What a refusal must name: one of the spec's keys or values, a table, or the line of the
/// file it stops at.
pub(crate) fn names_something(message: &str, spec: &str) -> bool {
    let words: Vec<&str> = spec
        .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == '.' || c == '-'))
        .filter(|w| !w.is_empty())
        .collect();
    // A long word anywhere; a short key (g, f, e) only as "key = value".
    let named = |w: &&str| {
        if w.len() > 2 {
            message.contains(*w)
        } else {
            message.contains(&format!("{w} = "))
        }
    };
    message.contains("line ")
        || words.iter().any(named)
        || [
            "[axes]",
            "[ramp]",
            "[initial]",
            "[refine]",
            "[continuation]",
            "the grid",
        ]
        .iter()
        .any(|t| message.contains(t))
}

/// The plans small enough to run in a case: a few instances of a few hundred steps.
pub(crate) fn small(plan: &Plan) -> bool {
    let i = &plan.integration;
    plan.count <= 8
        && (i.transient_revs as u64 + i.sampled_revs as u64) * i.steps_per_rev as u64 <= 4096
        && i.series_len() <= 4096
        && plan
            .spec
            .ramp
            .is_none_or(|_| plan.integration.total_revs() <= 64)
}

/// How far a case got.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Reached {
    ParseRefused,
    PlanRefused,
    Planned,
    SweepRefused,
    Ran,
}

/// One case: parse, plan and, for a small plan, a sweep. An `Err` is a test failure.
fn one(text: &str, dir: &std::path::Path) -> Result<Reached, String> {
    let refused = |what: Reached, e: anyhow::Error| -> Result<Reached, String> {
        let message = format!("{e:#}");
        if names_something(&message, text) {
            Ok(what)
        } else {
            Err(format!(
                "{what:?}: refused without naming anything: {message}"
            ))
        }
    };
    let spec: SweepSpec = match rotorsweep::io::parse_toml(text) {
        Ok(s) => s,
        Err(e) => return refused(Reached::ParseRefused, e),
    };
    let plan = match Plan::new(spec) {
        Ok(p) => p,
        Err(e) => return refused(Reached::PlanRefused, e),
    };
    if !small(&plan) {
        return Ok(Reached::Planned);
    }
    match sweep_small(&plan, &dir.join("out"))? {
        Err(e) => refused(Reached::SweepRefused, e),
        Ok(()) => Ok(Reached::Ran),
    }
}

/// Sweeps a small `plan` on one CPU thread into `out`: `Ok(Err(refusal))` when the sweep
/// refuses, `Ok(Ok(()))` when it runs to a results directory that opens checked (removed
/// after), and `Err` when that directory does not open.
pub(crate) fn sweep_small(
    plan: &Plan,
    out: &std::path::Path,
) -> Result<Result<(), anyhow::Error>, String> {
    let request = SweepRequest {
        plan,
        dir: out,
        shard: None,
        resume: false,
        force: false,
        batch_size: None,
        checkpoint_secs: None,
        precision: Precision::F32,
        progress: false,
    };
    let ran = sweep(&request, || {
        Ok(Box::new(CpuBackend::new(Precision::F32, Some(1))?) as Box<_>)
    });
    match ran {
        Err(e) => Ok(Err(e)),
        Ok(_) => {
            let opened = Results::open(out).map_err(|e| format!("the results do not open: {e:#}"));
            std::fs::remove_dir_all(out).map_err(|e| e.to_string())?;
            opened.map(|_| Ok(()))
        }
    }
}

#[test]
fn generated_specs_are_refused_naming_a_key_or_run_to_a_complete_directory() {
    let cases = std::env::var("ROTORSWEEP_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000);
    let dir = crate::common::tempdir();
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    });
    let reached = std::sync::Mutex::new(std::collections::HashMap::<Reached, u32>::new());
    // No hang: a watchdog ends the process, naming the case, if one runs past a minute.
    let current = std::sync::Arc::new(std::sync::Mutex::new((
        std::time::Instant::now(),
        String::new(),
    )));
    let watched = current.clone();
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let finished = done.clone();
    std::thread::spawn(move || {
        // Until the test ends (after it, the other tests of the binary run on).
        while !finished.load(std::sync::atomic::Ordering::Relaxed) {
            std::thread::sleep(std::time::Duration::from_secs(1));
            let (since, text) = watched.lock().unwrap().clone();
            if since.elapsed() > std::time::Duration::from_secs(60) {
                eprintln!("a case ran past a minute (a hang):\n{text}");
                std::process::abort();
            }
        }
    });
    let result = runner.run(&spec(), |text| {
        *current.lock().unwrap() = (std::time::Instant::now(), text.clone());
        let outcome = catch_unwind(AssertUnwindSafe(|| one(&text, dir.path())));
        let _ = std::fs::remove_dir_all(dir.path().join("out"));
        match outcome {
            Ok(Ok(r)) => {
                *reached.lock().unwrap().entry(r).or_default() += 1;
                Ok(())
            }
            Ok(Err(why)) => Err(TestCaseError::fail(format!("{why}\n--- spec ---\n{text}"))),
            Err(_) => Err(TestCaseError::fail(format!(
                "panicked\n--- spec ---\n{text}"
            ))),
        }
    });
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    if let Err(e) = result {
        panic!("{e}");
    }
    // The generator reaches every stage, and runs a share of its cases: a grammar that
    // only ever failed to parse would test nothing past the parser.
    let reached = reached.into_inner().unwrap();
    eprintln!("fuzz: {cases} cases, {reached:?}");
    let share = |r: Reached| reached.get(&r).copied().unwrap_or(0) as f64 / cases as f64;
    for r in [Reached::ParseRefused, Reached::PlanRefused, Reached::Ran] {
        assert!(
            share(r) > 0.02,
            "{r:?} in {:.1} % of the cases: {reached:?}",
            100.0 * share(r)
        );
    }
}

/// A valid small spec with `table` in it (its own valid keys), each key on its own line.
fn base_with(table: &'static str) -> Vec<(&'static str, Vec<(&'static str, &'static str)>)> {
    let mut t: Vec<(&'static str, Vec<(&'static str, &'static str)>)> = vec![
        ("", vec![("preset", "\"paper_printed\"")]),
        ("params", vec![("kt", "2.5e7")]),
        (
            "axes",
            if table == "ramp" {
                vec![("kr", "[0.0]")]
            } else if table == "refine" {
                vec![
                    ("speed", "[1000.0, 1200.0, 1400.0]"),
                    ("kr", "[0.0, 1e7, 2e7]"),
                ]
            } else {
                vec![("speed", "[1000.0, 1400.0]"), ("kr", "[0.0]")]
            },
        ),
        (
            "integration",
            vec![
                ("steps_per_rev", "64"),
                ("transient_revs", "1"),
                ("sampled_revs", "1"),
            ],
        ),
        ("outputs", vec![("plots", "false")]),
    ];
    let extra: Vec<(&'static str, &'static str)> = match table {
        "initial" => vec![("samples", "2"), ("seed", "1")],
        "continuation" => vec![("axis", "\"speed\""), ("direction", "\"up\"")],
        "ramp" => vec![("from", "1000.0"), ("to", "1200.0"), ("rate", "2000.0")],
        "refine" => vec![
            ("axes", "[\"speed\", \"kr\"]"),
            ("levels", "1"),
            ("on", "\"class\""),
        ],
        _ => vec![],
    };
    if !extra.is_empty() {
        t.push((table, extra));
    }
    t
}

/// A spec made by changing one key of a valid one, refused, names that key: by its name
/// (or its dotted path), or by the line it is on.
#[test]
fn a_refusal_of_one_changed_key_names_that_key() {
    let cases = std::env::var("ROTORSWEEP_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .map_or(3000, |n| (n / 3).max(1));
    let keyed: Vec<(&'static str, &'static str, BoxedStrategy<String>)> = tables()
        .into_iter()
        .flat_map(|(t, keys)| keys.into_iter().map(move |(k, s)| (t, k, s)))
        .collect();
    // Each base is valid as it stands: a refusal is the changed key's doing.
    for (table, _, _) in &keyed {
        let mut text = String::new();
        for (name, keys) in base_with(table) {
            if !name.is_empty() {
                text.push_str(&format!("[{name}]\n"));
            }
            for (k, v) in keys {
                text.push_str(&format!("{k} = {v}\n"));
            }
        }
        let planned = rotorsweep::io::parse_toml::<SweepSpec>(&text).and_then(Plan::new);
        assert!(
            planned.is_ok(),
            "the base for [{table}]: {planned:?}\n{text}"
        );
    }
    let picks: Vec<usize> = (0..keyed.len()).collect();
    let strategies: Vec<BoxedStrategy<String>> = keyed.iter().map(|(_, _, s)| s.clone()).collect();
    let case = prop::sample::select(picks).prop_flat_map(move |k| (Just(k), strategies[k].clone()));
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let refused = std::sync::atomic::AtomicU32::new(0);
    let result = runner.run(&case, |(k, value)| {
        let (table, key, _) = keyed[k];
        let mut text = String::new();
        let mut line_of_key = 0;
        let mut line = 0;
        let mut placed = false;
        for (name, mut keys) in base_with(table) {
            if !name.is_empty() {
                text.push_str(&format!("[{name}]\n"));
                line += 1;
            }
            if name == table {
                keys.retain(|(have, _)| *have != key);
            }
            for (have, v) in keys {
                text.push_str(&format!("{have} = {v}\n"));
                line += 1;
            }
            if name == table {
                text.push_str(&format!("{key} = {value}\n"));
                line += 1;
                line_of_key = line;
                placed = true;
            }
        }
        if !placed {
            text.push_str(&format!("[{table}]\n{key} = {value}\n"));
            line_of_key = line + 2;
        }
        let outcome =
            catch_unwind(|| rotorsweep::io::parse_toml::<SweepSpec>(&text).and_then(Plan::new));
        let message = match outcome {
            Err(_) => return Err(TestCaseError::fail(format!("panicked\n{text}"))),
            Ok(Ok(_)) => return Ok(()),
            Ok(Err(e)) => format!("{e:#}"),
        };
        refused.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dotted = format!("{table}.{key}");
        let names_it = message.contains(&dotted)
            || message.contains(&format!("[{table}].{key}"))
            || message.contains(&format!("line {line_of_key},"))
            || message.contains(&format!("{key} = "))
            || message.contains(&format!("`{key}`"))
            || message.contains(&format!("'{key}'"))
            || (key.len() > 2 && message.contains(key));
        prop_assert!(
            names_it,
            "changing {dotted} to {value}: {message}\n--- spec ---\n{text}"
        );
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let refused = refused.into_inner();
    eprintln!("one changed key: {cases} cases, {refused} refused");
    assert!(refused > cases / 10, "only {refused} of {cases} refused");
}

//! Reading a model file (docs/model-file.md): TOML text → a checked [`Rotor`]. Every refusal
//! names the node or element and the key, in the file's words.

use super::element::{Attach, Kind};
use super::{Element, GROUND, Node, Rotor};
use crate::io::format_number;
use std::collections::BTreeMap;
use std::path::Path;
use toml::{Table, Value};

/// The largest model file read [bytes].
pub const MAX_MODEL_BYTES: u64 = 4 << 20;

const TOP_KEYS: [&str; 7] = ["name", "gravity", "g", "node", "element", "alias", "preset"];
const NODE_KEYS: [&str; 2] = ["name", "mass"];
/// Standard gravity [m/s²], the default `g`.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// Reads and checks the model file at `path`.
pub fn load(path: &Path) -> anyhow::Result<Rotor> {
    let text = crate::io::read_text_limited(path, MAX_MODEL_BYTES, "model file")?;
    parse(&text).map_err(|e| anyhow::anyhow!("model file {}: {e}", path.display()))
}

/// Parses and checks a model file's text.
pub fn parse(text: &str) -> Result<Rotor, String> {
    let table: Table = text
        .parse()
        .map_err(|e: toml::de::Error| e.message().to_string())?;
    from_table(&table)
}

/// Checks a model given as a TOML table (a file, or a spec's inline `[model]`).
pub fn from_table(t: &Table) -> Result<Rotor, String> {
    unknown_keys(t, &TOP_KEYS, "a model file")?;
    let name = match t.get("name") {
        None => return Err("`name`: a model file names its rotor (name = \"…\")".into()),
        Some(v) => string(v, "`name`")?,
    };
    let gravity = match t.get("gravity") {
        None => false,
        Some(Value::Boolean(b)) => *b,
        Some(v) => return Err(format!("`gravity` = {v}: true or false")),
    };
    let g = match t.get("g") {
        None => STANDARD_GRAVITY,
        Some(v) => number(v, "`g`")?,
    };
    let mut names: BTreeMap<String, &'static str> = BTreeMap::new();
    let mut claim = |n: &str, what: &'static str| -> Result<(), String> {
        check_name(n, what)?;
        if let Some(other) = names.insert(n.to_string(), what) {
            return Err(format!("{what} \"{n}\": the name of {} already", a_(other)));
        }
        Ok(())
    };
    let mut nodes = Vec::new();
    for (i, n) in array_of_tables(t, "node")?.into_iter().enumerate() {
        let Some(name) = n.get("name") else {
            return Err(format!("node {}: a node has a name", i + 1));
        };
        let name = string(name, &format!("node {}: `name`", i + 1))?;
        claim(&name, "node")?;
        let what = format!("node \"{name}\"");
        unknown_keys(n, &NODE_KEYS, &what)?;
        let Some(mass) = n.get("mass") else {
            return Err(format!(
                "{what}: `mass` [kg] is required (every coordinate needs a mass)"
            ));
        };
        let mass = number(mass, &format!("{what}: `mass`"))?;
        if !(mass.is_finite() && mass > 0.0) {
            return Err(format!(
                "{what}: `mass` = {}: must be finite and > 0 (every coordinate needs a mass)",
                format_number(mass)
            ));
        }
        nodes.push(Node { name, mass });
    }
    if nodes.is_empty() {
        return Err("a model file has at least one [[node]]".into());
    }
    let mut elements = Vec::new();
    for (i, e) in array_of_tables(t, "element")?.into_iter().enumerate() {
        let el = element(e, i, &nodes)?;
        claim(&el.name, "element")?;
        elements.push(el);
    }
    let mut rotor = Rotor {
        name,
        gravity,
        g,
        nodes,
        elements,
        aliases: BTreeMap::new(),
        presets: BTreeMap::new(),
    };
    if let Some(why) = super::element::Rule::NonNegative.refuses(rotor.g) {
        return Err(format!("`g` = {}: {why}", format_number(rotor.g)));
    }
    if let Some(n) = (0..rotor.nodes.len()).find(|&n| !rotor.touches(n)) {
        return Err(format!(
            "node \"{}\": no element touches it (it would float free)",
            rotor.nodes[n].name
        ));
    }
    rotor.aliases = aliases(t, &rotor, &names)?;
    rotor.presets = presets(t, &rotor)?;
    Ok(rotor)
}

fn element(e: &Table, i: usize, nodes: &[Node]) -> Result<Element, String> {
    let name = match e.get("name") {
        None => return Err(format!("element {}: an element has a name", i + 1)),
        Some(v) => string(v, &format!("element {}: `name`", i + 1))?,
    };
    let what = format!("element \"{name}\"");
    let kind = match e.get("kind") {
        None => return Err(format!("{what}: `kind` is required ({})", kinds())),
        Some(v) => {
            let word = string(v, &format!("{what}: `kind`"))?;
            Kind::from_word(&word).ok_or_else(|| {
                format!(
                    "{what}: kind = \"{word}\" is not an element kind ({})",
                    kinds()
                )
            })?
        }
    };
    let what = format!("{what} ({})", kind.word());
    unknown_keys(e, &kind.keys(), &what)?;
    let nodes = attachments(e, kind, nodes, &what)?;
    let mut values: Vec<Option<f64>> = vec![None; kind.fields().len()];
    // The key each value was given by: its field, or a shorthand that sets it.
    let mut given: Vec<Option<&str>> = vec![None; values.len()];
    for (k, v) in e {
        if let Some(i) = kind.field_index(k) {
            values[i] = Some(number(v, &format!("{what}: `{k}`"))?);
            given[i] = Some(kind.fields()[i].name);
        }
    }
    for s in kind.shorthands() {
        let Some(v) = e.get(s.name) else { continue };
        let v = number(v, &format!("{what}: `{}`", s.name))?;
        for f in s.sets {
            let i = kind.field_index(f).expect("a field");
            if values[i].is_some() {
                return Err(format!(
                    "{what}: `{}` and `{f}` together (`{}` sets {})",
                    s.name,
                    s.name,
                    s.sets.join(" and ")
                ));
            }
            values[i] = Some(v);
            given[i] = Some(s.name);
        }
    }
    if !kind.shorthands().is_empty() && values.iter().all(Option::is_none) {
        let s = &kind.shorthands()[0];
        let all: Vec<&str> = kind.fields().iter().map(|f| f.name).collect();
        return Err(format!(
            "{what}: give `{}` (isotropic) or any of {}",
            s.name,
            all.join(", ")
        ));
    }
    let mut out = Vec::with_capacity(values.len());
    for ((f, v), by) in kind.fields().iter().zip(values).zip(given) {
        let v = match (v, f.default) {
            (Some(v), _) => v,
            (None, Some(d)) => d,
            (None, None) => {
                let unit = if f.unit.is_empty() {
                    String::new()
                } else {
                    format!(" [{}]", f.unit)
                };
                return Err(format!(
                    "{what}: `{}`{unit} is required ({})",
                    f.name, f.doc
                ));
            }
        };
        if let Some(why) = f.rule.refuses(v) {
            let v = format_number(v);
            return Err(
                match kind.shorthands().iter().find(|s| Some(s.name) == by) {
                    Some(s) => format!(
                        "{what}: `{}` = {v}: {why} (it sets {})",
                        s.name,
                        s.sets.join(" and ")
                    ),
                    None => format!("{what}: `{}` = {v}: {why}", f.name),
                },
            );
        }
        out.push(v);
    }
    if kind == Kind::Imbalance && out[0] > 0.0 && out[1] > 0.0 {
        return Err(format!("{what}: `me` and `e` together (give one)"));
    }
    let mut choices = Vec::new();
    for c in kind.choices() {
        let word = match e.get(c.name) {
            None => c.words[0].to_string(),
            Some(v) => string(v, &format!("{what}: `{}`", c.name))?,
        };
        let Some(k) = c.words.iter().position(|w| *w == word) else {
            return Err(format!(
                "{what}: `{}` = \"{word}\": one of {}",
                c.name,
                quoted(c.words)
            ));
        };
        choices.push(k);
    }
    Ok(Element {
        name,
        kind,
        nodes,
        values: out,
        choices,
    })
}

fn attachments(
    e: &Table,
    kind: Kind,
    nodes: &[Node],
    what: &str,
) -> Result<Vec<Option<usize>>, String> {
    let find = |n: &str, ground_ok: bool| -> Result<Option<usize>, String> {
        if n == GROUND && ground_ok {
            return Ok(None);
        }
        nodes
            .iter()
            .position(|x| x.name == n)
            .map(Some)
            .ok_or_else(|| {
                let known: Vec<&str> = nodes.iter().map(|x| x.name.as_str()).collect();
                let ground = if ground_ok { ", or \"ground\"" } else { "" };
                format!("{what}: \"{n}\" is not a node ({}{ground})", quoted(&known))
            })
    };
    match kind.attach() {
        Attach::Node => {
            let Some(v) = e.get("node") else {
                return Err(format!("{what}: `node` is required (the node it acts on)"));
            };
            Ok(vec![find(&string(v, &format!("{what}: `node`"))?, false)?])
        }
        Attach::Between => {
            let Some(v) = e.get("between") else {
                return Err(format!(
                    "{what}: `between` is required (two nodes, or a node and \"ground\")"
                ));
            };
            let pair = match v.as_array() {
                Some(a) if a.len() == 2 => a,
                _ => {
                    return Err(format!(
                        "{what}: `between` = {v}: two node names, [\"a\", \"b\"]"
                    ));
                }
            };
            let a = string(&pair[0], &format!("{what}: `between`"))?;
            let b = string(&pair[1], &format!("{what}: `between`"))?;
            if a == b {
                return Err(format!("{what}: `between` joins \"{a}\" to itself"));
            }
            if a == GROUND {
                return Err(format!(
                    "{what}: `between` = [\"ground\", \"{b}\"]: the node first, then the ground"
                ));
            }
            Ok(vec![find(&a, false)?, find(&b, true)?])
        }
    }
}

fn aliases(
    t: &Table,
    rotor: &Rotor,
    names: &BTreeMap<String, &'static str>,
) -> Result<BTreeMap<String, Vec<String>>, String> {
    let mut out = BTreeMap::new();
    let Some(v) = t.get("alias") else {
        return Ok(out);
    };
    let Some(table) = v.as_table() else {
        return Err("`alias`: a table of short names, [alias] kt = \"support.k\"".into());
    };
    for (alias, v) in table {
        let what = format!("alias `{alias}`");
        check_name(alias, "alias")?;
        if alias == "g" {
            return Err(format!("{what}: `g` is the model's gravity already"));
        }
        if let Some(other) = names.get(alias) {
            return Err(format!("{what}: the name of {} already", a_(other)));
        }
        let targets: Vec<String> = match v {
            Value::String(s) => vec![s.clone()],
            Value::Array(a) if !a.is_empty() => a
                .iter()
                .map(|x| string(x, &what))
                .collect::<Result<_, _>>()?,
            _ => return Err(format!("{what} = {v}: a dotted name or a list of them")),
        };
        let mut seen = Vec::new();
        for name in &targets {
            let resolved = rotor
                .resolve_dotted(name)
                .map_err(|e| format!("{what}: {e}"))?;
            for r in resolved {
                if seen.contains(&r) {
                    return Err(format!("{what}: sets {} twice", rotor.dotted(r)));
                }
                seen.push(r);
            }
        }
        out.insert(alias.clone(), targets);
    }
    Ok(out)
}

fn presets(t: &Table, rotor: &Rotor) -> Result<BTreeMap<String, Vec<(String, f64)>>, String> {
    let mut out = BTreeMap::new();
    let Some(v) = t.get("preset") else {
        return Ok(out);
    };
    let Some(table) = v.as_table() else {
        return Err("`preset`: tables of values, [preset.NAME] key = value".into());
    };
    let mut probe = rotor.clone();
    for (name, v) in table {
        let Some(values) = v.as_table() else {
            return Err(format!("preset `{name}`: a table of key = value"));
        };
        let mut set = Vec::new();
        for (k, v) in values {
            let x = number(v, &format!("preset `{name}`: `{k}`"))?;
            probe
                .set(k, x)
                .map_err(|e| format!("preset `{name}`: {e}"))?;
            set.push((k.clone(), x));
        }
        out.insert(name.clone(), set);
    }
    Ok(out)
}

fn array_of_tables<'a>(t: &'a Table, key: &str) -> Result<Vec<&'a Table>, String> {
    match t.get(key) {
        None => Ok(Vec::new()),
        Some(Value::Array(a)) => a
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v.as_table()
                    .ok_or_else(|| format!("{key} {}: a table ([[{key}]])", i + 1))
            })
            .collect(),
        Some(_) => Err(format!("`{key}`: a list of tables, [[{key}]]")),
    }
}

fn unknown_keys(t: &Table, known: &[&str], what: &str) -> Result<(), String> {
    for k in t.keys() {
        if !known.contains(&k.as_str()) {
            return Err(format!(
                "{what}: unknown key `{k}` (known: {})",
                known.join(", ")
            ));
        }
    }
    Ok(())
}

fn check_name(n: &str, what: &str) -> Result<(), String> {
    let mut chars = n.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ok {
        return Err(format!(
            "{what} \"{}\": a name is a letter or _ then letters, digits or _",
            n.escape_debug()
        ));
    }
    if n == GROUND {
        return Err(format!("{what} \"ground\": the name of the fixed frame"));
    }
    Ok(())
}

fn string(v: &Value, what: &str) -> Result<String, String> {
    v.as_str()
        .map(str::to_string)
        .ok_or_else(|| format!("{what} = {v}: a quoted name"))
}

fn number(v: &Value, what: &str) -> Result<f64, String> {
    match v {
        Value::Float(x) => Ok(*x),
        Value::Integer(i) => Ok(*i as f64),
        _ => Err(format!("{what} = {v}: a number")),
    }
}

/// "a node", "an element".
fn a_(what: &str) -> String {
    let an = what.starts_with(['a', 'e', 'i', 'o', 'u']);
    format!("{} {what}", if an { "an" } else { "a" })
}

fn kinds() -> String {
    quoted(&Kind::ALL.map(Kind::word))
}

fn quoted(words: &[&str]) -> String {
    words
        .iter()
        .map(|w| format!("\"{w}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The Jeffcott rotor with rub of docs/model-file.md.
    pub(crate) const JEFFCOTT: &str = r#"
name = "Jeffcott rotor with rub"
gravity = false

[[node]]
name = "disk"
mass = 10.0

[[element]]
kind = "spring"
name = "shaft"
between = ["disk", "ground"]
k = 1.0e6

[[element]]
kind = "damper"
name = "shaft_damping"
between = ["disk", "ground"]
c = 200.0

[[element]]
kind = "imbalance"
name = "unbalance"
node = "disk"
me = 1.0e-4
phase_deg = 0.0

[[element]]
kind = "rub"
name = "rub"
between = ["disk", "ground"]
clearance = 1.0e-4
kr = 5.0e6
f = 0.1
"#;

    #[test]
    fn a_model_file_of_four_mebibytes_is_read_and_a_byte_more_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.toml");
        // The Jeffcott file padded with a comment to exactly the limit, then one byte over.
        let padded = |size: usize| {
            let mut text = format!("{JEFFCOTT}\n#");
            text.push_str(&"x".repeat(size - text.len() - 1));
            text.push('\n');
            assert_eq!(text.len(), size);
            text
        };
        let limit = 4 * 1024 * 1024;
        std::fs::write(&path, padded(limit)).unwrap();
        assert_eq!(load(&path).unwrap().name, "Jeffcott rotor with rub");
        std::fs::write(&path, padded(limit + 1)).unwrap();
        let e = format!("{:#}", load(&path).unwrap_err());
        assert!(e.contains("model file") && e.contains("4 MiB"), "{e}");
    }

    #[test]
    fn the_issues_jeffcott_file_reads_as_written() {
        let r = parse(JEFFCOTT).unwrap();
        assert_eq!(r.name, "Jeffcott rotor with rub");
        assert!(!r.gravity);
        assert_eq!(r.n_coords(), 2);
        let shaft = r.element("shaft").unwrap();
        assert_eq!(shaft.nodes, [Some(0), None]);
        assert_eq!(shaft.values, [1e6, 1e6, 0.0, 0.0]);
        let rub = r.element("rub").unwrap();
        // The defaults: a counter-clockwise spin, friction on it alone (R = 0, v_ε = 1 mm/s),
        // no stated penetration for the guard.
        assert_eq!(rub.values, [1e-4, 5e6, 0.1, 1.0, 0.0, 1e-3, 0.0]);
        assert_eq!(rub.choice("reference"), "static");
        assert_eq!(rub.choice("friction"), "spin");
        assert_eq!(r.element("unbalance").unwrap().value("me"), 1e-4);
    }

    /// The Jeffcott file with `from` replaced by `to` (exactly once).
    fn edited(from: &str, to: &str) -> String {
        assert_eq!(JEFFCOTT.matches(from).count(), 1, "{from}");
        JEFFCOTT.replace(from, to)
    }

    #[test]
    fn a_bad_model_file_is_refused_naming_the_element_and_the_key() {
        let cases = [
            (
                edited("kind = \"spring\"", "kind = \"sprung\""),
                "element \"shaft\": kind = \"sprung\" is not an element kind (\"spring\", \
                 \"damper\", \"ball_bearing\", \"rub\", \"imbalance\")",
            ),
            (
                edited("k = 1.0e6", "kq = 1.0e6"),
                "element \"shaft\" (spring): unknown key `kq` (known: kind, name, between, k, \
                 kxx, kyy, kxy, kyx)",
            ),
            (
                edited("k = 1.0e6", "k = 1.0e6\nkxx = 2.0"),
                "element \"shaft\" (spring): `k` and `kxx` together (`k` sets kxx and kyy)",
            ),
            (
                edited("k = 1.0e6", "k = -1.0"),
                "element \"shaft\" (spring): `k` = -1: must be finite and ≥ 0 (it sets kxx and kyy)",
            ),
            (
                edited("k = 1.0e6", "k = \"stiff\""),
                "element \"shaft\" (spring): `k` = \"stiff\": a number",
            ),
            (
                edited("k = 1.0e6", ""),
                "element \"shaft\" (spring): give `k` (isotropic) or any of kxx, kyy, kxy, kyx",
            ),
            (
                edited(
                    "between = [\"disk\", \"ground\"]\nk",
                    "between = [\"disk\", \"disk\"]\nk",
                ),
                "element \"shaft\" (spring): `between` joins \"disk\" to itself",
            ),
            (
                edited(
                    "between = [\"disk\", \"ground\"]\nk",
                    "between = [\"dsk\", \"ground\"]\nk",
                ),
                "element \"shaft\" (spring): \"dsk\" is not a node (\"disk\")",
            ),
            (
                edited(
                    "between = [\"disk\", \"ground\"]\nk",
                    "between = [\"disk\"]\nk",
                ),
                "element \"shaft\" (spring): `between` = [\"disk\"]: two node names, [\"a\", \"b\"]",
            ),
            (
                edited("node = \"disk\"", "node = \"ground\""),
                "element \"unbalance\" (imbalance): \"ground\" is not a node (\"disk\")",
            ),
            (
                edited("me = 1.0e-4", "me = 1.0e-4\ne = 1e-5"),
                "element \"unbalance\" (imbalance): `me` and `e` together (give one)",
            ),
            (
                edited("mass = 10.0", "mass = 0.0"),
                "node \"disk\": `mass` = 0: must be finite and > 0 (every coordinate needs a mass)",
            ),
            (
                edited("mass = 10.0", ""),
                "node \"disk\": `mass` [kg] is required (every coordinate needs a mass)",
            ),
            (
                edited("clearance = 1.0e-4\n", ""),
                "element \"rub\" (rub): `clearance` [m] is required (radial clearance δ)",
            ),
            (
                edited("f = 0.1", "f = 0.1\nreference = \"axis\""),
                "element \"rub\" (rub): `reference` = \"axis\": one of \"static\", \"geometric\"",
            ),
            (
                edited("name = \"shaft_damping\"", "name = \"shaft\""),
                "element \"shaft\": the name of an element already",
            ),
            (
                edited("name = \"rub\"", "name = \"disk\""),
                "element \"disk\": the name of a node already",
            ),
            (
                edited("gravity = false", "gravity = false\nmass = 3"),
                "a model file: unknown key `mass` (known: name, gravity, g, node, element, alias, \
                 preset)",
            ),
            (
                format!("{JEFFCOTT}\n[[node]]\nname = \"loose\"\nmass = 1.0\n"),
                "node \"loose\": no element touches it (it would float free)",
            ),
            (
                edited("name = \"rub\"", "name = \"2rub\""),
                "element \"2rub\": a name is a letter or _ then letters, digits or _",
            ),
            (
                edited("name = \"rub\"", "name = \"ground\""),
                "element \"ground\": the name of the fixed frame",
            ),
            (
                format!("{JEFFCOTT}\n[alias]\nkr = []\n"),
                "alias `kr` = []: a dotted name or a list of them",
            ),
            (
                format!("{JEFFCOTT}\n[alias]\nkr = \"rub.kq\"\n"),
                "alias `kr`: `rub.kq`: a rub has no parameter `kq` (clearance, kr, f, \
                 friction_sign, contact_radius, slip_velocity, guard_penetration)",
            ),
            (
                format!("{JEFFCOTT}\n[alias]\nrub = \"rub.kr\"\n"),
                "alias `rub`: the name of an element already",
            ),
            (
                format!("{JEFFCOTT}\n[alias]\nk2 = [\"shaft.k\", \"shaft.kyy\"]\n"),
                "alias `k2`: sets shaft.kyy twice",
            ),
            (
                format!("{JEFFCOTT}\n[preset.soft]\n\"shaft.k\" = -5.0\n"),
                "preset `soft`: `shaft.k` = -5: must be finite and ≥ 0 (it sets shaft.kxx)",
            ),
        ];
        for (text, want) in cases {
            assert_eq!(parse(&text).unwrap_err(), want);
        }
    }

    #[test]
    fn a_spring_to_ground_has_the_node_first_and_a_bearing_counts_its_balls() {
        let e = parse(&edited(
            "between = [\"disk\", \"ground\"]\nk",
            "between = [\"ground\", \"disk\"]\nk",
        ))
        .unwrap_err();
        assert!(e.contains("the node first, then the ground"), "{e}");
        let bearing = |balls: &str| {
            format!(
                "{JEFFCOTT}\n[[node]]\nname = \"race\"\nmass = 1.0\n[[element]]\nkind = \
                 \"ball_bearing\"\nname = \"b\"\nbetween = [\"disk\", \"race\"]\nballs = \
                 {balls}\nouter_race_radius = 0.06\ninner_race_radius = 0.04\nclearance = \
                 5e-6\nhertz = 1e10\n[[element]]\nkind = \"spring\"\nname = \"mount\"\nbetween \
                 = [\"race\", \"ground\"]\nk = 1e7\n"
            )
        };
        let r = parse(&bearing("8")).unwrap();
        assert_eq!(r.element("b").unwrap().value("cage_phase_deg"), 0.0);
        let e = parse(&bearing("8.5")).unwrap_err();
        assert_eq!(
            e,
            "element \"b\" (ball_bearing): `balls` = 8.5: must be a whole number from 1 to 64"
        );
        let mut r = r;
        let e = r.set("b.balls", 9.0).unwrap_err();
        assert!(e.contains("a count, set in the model file"), "{e}");
    }
}

//! `rotorsweep report DIR`: one self-contained page per results directory (`DIR/report.html`)
//! — the provenance, the summary tables and the figures that apply, inline (SVG), with no
//! network, no script and no framework, so that it can be mailed or archived as one file.
//!
//! A sweep's page holds the status and class counts, the critical speeds with their margins
//! (criticals.csv), the attractors and the jumps where the sweep has them, and the figures
//! `plot` draws for it by default (the Bode figure with its margins for a ramp sweep). A
//! `paper` directory's page holds its claims table and every figure the studies drew.
//!
//! Every figure, the page's own and a paper directory's, is inlined only through [`svg`]'s
//! allow-list, and the page carries a Content-Security-Policy that forbids scripts and
//! every outside load, so that a directory someone else filled cannot make the page run or
//! fetch anything. Its files are read as regular files only, each within a size limit.

mod svg;

use crate::plots::{fitting_kinds, plot_results_into};
use crate::results::Results;
use crate::results::table::Table;
use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The page's file name inside the directory.
pub const REPORT: &str = crate::results::REPORT_HTML;
/// Rows of a table shown at most (the rest is counted, and lies in the CSV).
pub const MAX_ROWS: usize = 200;
/// The largest claims.json read.
const CLAIMS_LIMIT: u64 = 16 << 20;
/// The largest figure inlined, and the most bytes of figures a page holds.
const FIGURE_LIMIT: u64 = 32 << 20;
const FIGURES_LIMIT: u64 = 256 << 20;
/// Directory levels a paper directory's figures are looked for in.
const MAX_DEPTH: usize = 8;
/// The policy the page declares: nothing runs, nothing loads; its own style only.
const CSP: &str = "default-src 'none'; style-src 'unsafe-inline'; img-src data:; base-uri 'none'; form-action 'none'";

/// Writes the page of a sweep's results directory or a `paper` directory `dir` to `out`
/// (default `dir/report.html`); returns its path. With `out` elsewhere the sweep's figures
/// are drawn into a scratch folder beside it, removed after, so that a directory the user
/// may not write to can be reported.
pub fn write_report(dir: &Path, out: Option<&Path>) -> Result<PathBuf> {
    let path = out.map_or_else(|| dir.join(REPORT), Path::to_path_buf);
    let figures = match out {
        None => dir.join(crate::results::PLOTS),
        Some(file) => {
            let beside = file.parent().filter(|p| !p.as_os_str().is_empty());
            beside
                .unwrap_or(Path::new("."))
                .join(format!(".rotorsweep-report-figures-{}", std::process::id()))
        }
    };
    let page = if dir.join(crate::results::MANIFEST).is_file() {
        let page = sweep_page(dir, &figures);
        if out.is_some() {
            let _ = std::fs::remove_dir_all(&figures);
        }
        page?
    } else if dir.join("claims.json").symlink_metadata().is_ok() {
        paper_page(dir)?
    } else {
        bail!(
            "{}: neither a sweep's results directory (manifest.json) nor a paper directory (claims.json)",
            dir.display()
        );
    };
    crate::io::write_atomic(&path, page.as_bytes())?;
    Ok(path)
}

/// A sweep's page, its figures drawn into `figures`.
fn sweep_page(dir: &Path, figures: &Path) -> Result<String> {
    let r = Results::open(dir)?;
    let m = &r.manifest;
    let mut body = String::new();
    let adapter = m.backend.adapter.as_ref().map_or("—".to_string(), |a| {
        format!(
            "{} ({}, {}, driver {})",
            a.name, a.backend, a.device_type, a.driver
        )
    });
    let spec = toml::to_string_pretty(&m.spec).unwrap_or_default();
    provenance(
        &mut body,
        [
            format!("{} {}", m.program, m.program_version),
            m.backend.name.clone(),
            adapter,
            m.precision.name().to_string(),
        ],
        vec![
            vec!["instances".into(), m.instance_count.to_string()],
            vec!["sweep hash".into(), m.sweep_hash.clone()],
            vec!["run id".into(), m.run_id.clone()],
            vec![
                "integration".into(),
                format!("{:.1} s", m.timings.integrate_s),
            ],
        ],
    );
    let _ = write!(body, "<h3>Spec</h3>\n<pre>{}</pre>\n", escape(&spec));
    section(&mut body, "Status and classes");
    let s = &m.status_counts;
    table(
        &mut body,
        "status",
        &["status", "instances"],
        &[
            vec!["ok".into(), s.ok.to_string()],
            vec!["nonfinite".into(), s.nonfinite.to_string()],
            vec!["diverged".into(), s.diverged.to_string()],
        ],
    );
    if let Some(rows) = counts(&r.instances, "class") {
        table(&mut body, "classes", &["class", "instances"], &rows);
    }
    // The vibration severity zones (analysis::zones): instances per zone, shaft and casing.
    if let (Ok(ks), Ok(kc)) = (
        r.instances.column("zone_shaft"),
        r.instances.column("zone_casing"),
    ) {
        section(
            &mut body,
            "Vibration severity zones (ISO 7919-3, ISO 10816-3 / 20816-3)",
        );
        body.push_str("<p>The standards' evaluation guidelines for classes of industrial machines, not limits for this rotor; an empty zone was not judged.</p>\n");
        let rows: Vec<Vec<String>> = ["A", "B", "C", "D", ""]
            .iter()
            .map(|z| {
                let count = |k: usize| r.instances.rows.iter().filter(|row| row[k] == *z).count();
                vec![
                    if z.is_empty() {
                        "not judged".into()
                    } else {
                        z.to_string()
                    },
                    count(ks).to_string(),
                    count(kc).to_string(),
                ]
            })
            .collect();
        table(&mut body, "zones", &["zone", "shaft", "casing"], &rows);
    }
    if let Some(t) = &r.criticals {
        section(
            &mut body,
            "Critical speeds and separation margins (API 684)",
        );
        let range = r.plan.assessment.and_then(|a| a.operating_range);
        let _ = writeln!(
            body,
            "<p>{}</p>",
            escape(&match range {
                Some((lo, hi)) => format!(
                    "Operating range {lo:.1}–{hi:.1} rad/s ([assessment]). A peak whose half-power band runs past the curve, or that has none, is reported without a verdict."
                ),
                None => "No operating range given ([assessment] operating_range): margins are not assessed.".into(),
            })
        );
        csv_table(&mut body, "criticals", t);
    }
    if let Some(t) = &r.attractors {
        section(&mut body, "Attractors");
        if let Some(rows) = counts(t, "kind") {
            table(&mut body, "attractor kinds", &["kind", "attractors"], &rows);
        }
        csv_table(&mut body, "attractors", t);
    }
    if let Some(t) = &r.escapes {
        section(&mut body, "Escapes from chaos (survival analysis)");
        body.push_str("<p>Per parameter point with starts still chaotic after revolution 100: the escapes decided by until_rev and the exponential rate with its 90 % interval (docs/model.md §11.2); the survival curves are in survival.csv and the survival figure.</p>\n");
        let at_risk = t.column("at_risk")?;
        let rows: Vec<Vec<String>> = t
            .rows
            .iter()
            .filter(|row| row[at_risk] != "0")
            .cloned()
            .collect();
        let header: Vec<&str> = t.header.iter().map(String::as_str).collect();
        if rows.is_empty() {
            body.push_str("<p>No start was chaotic after revolution 100.</p>\n");
        } else {
            table(&mut body, "escapes", &header, &rows);
        }
    }
    if let Some(t) = &r.hysteresis {
        section(&mut body, "Hysteresis: where the branches part");
        csv_table(&mut body, "jumps", t);
    }
    let kinds = fitting_kinds(&r);
    let figures = if kinds.is_empty() {
        Vec::new()
    } else {
        plot_results_into(&r, figures, &kinds, None, &[], false)?
    };
    section(&mut body, "Figures");
    figures_html(&mut body, &figures)?;
    let title = format!("rotorsweep report: {}", dir.display());
    Ok(page(&title, &body))
}

/// A `paper` directory's page: its claims and every figure its studies drew.
fn paper_page(dir: &Path) -> Result<String> {
    let path = dir.join("claims.json");
    let bytes = crate::io::read_regular(&path, CLAIMS_LIMIT, "the claims file")?;
    let json: serde_json::Value = serde_json::from_slice(&bytes)
        .with_context(|| format!("{} is not a claims file", path.display()))?;
    let text = |v: &serde_json::Value| match v {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Null => String::new(),
        other => other.to_string(),
    };
    let mut body = String::new();
    let backend = &json["backend"];
    let adapter = backend["adapter"]["name"]
        .as_str()
        .unwrap_or("—")
        .to_string();
    provenance(
        &mut body,
        [
            format!("rotorsweep {}", text(&json["program_version"])),
            text(&backend["name"]),
            adapter,
            text(&backend["precision"]),
        ],
        vec![
            vec![
                "grids".into(),
                if json["quick"] == true {
                    "quick"
                } else {
                    "full"
                }
                .into(),
            ],
            vec![
                "time".into(),
                format!("{:.1} s", json["seconds"].as_f64().unwrap_or(f64::NAN)),
            ],
        ],
    );
    section(&mut body, "The paper's claims");
    let claims = json["claims"]
        .as_array()
        .context("claims.json: no claims")?;
    let rows: Vec<Vec<String>> = claims
        .iter()
        .map(|c| {
            [
                "id",
                "figure",
                "paper",
                "measured",
                "integration",
                "verdict",
            ]
            .iter()
            .map(|k| text(&c[*k]))
            .collect()
        })
        .collect();
    table(
        &mut body,
        "claims",
        &[
            "id",
            "figure",
            "the paper says",
            "rotorsweep measured",
            "computed with",
            "verdict",
        ],
        &rows,
    );
    let mut figures = Vec::new();
    svgs_under(dir, 0, &mut figures)?;
    figures.sort();
    section(&mut body, "Figures");
    figures_html(&mut body, &figures)?;
    Ok(page(
        &format!("rotorsweep paper report: {}", dir.display()),
        &body,
    ))
}

/// Every .svg file under `dir` (`depth` levels down already), recursively: directories and
/// regular files only, no link followed (a link out of the directory, or a loop), at most
/// [`MAX_DEPTH`] levels.
fn svgs_under(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) -> Result<()> {
    if depth > MAX_DEPTH {
        return Ok(());
    }
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let e = e?;
        let kind = e.file_type()?;
        let p = e.path();
        if kind.is_dir() {
            svgs_under(&p, depth + 1, out)?;
        } else if kind.is_file() && p.extension().is_some_and(|x| x == "svg") {
            out.push(p);
        }
    }
    Ok(())
}

/// Each SVG of `files` (the PNGs beside them are left out) inline, in a figure with its
/// file name as caption.
fn figures_html(body: &mut String, files: &[PathBuf]) -> Result<()> {
    let svgs: Vec<&PathBuf> = files
        .iter()
        .filter(|f| f.extension().is_some_and(|x| x == "svg"))
        .collect();
    if svgs.is_empty() {
        body.push_str("<p>No figure applies to this directory.</p>\n");
    }
    let mut budget = FIGURES_LIMIT;
    for f in svgs {
        let name = f
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned());
        let inlined = crate::io::read_regular(f, FIGURE_LIMIT.min(budget), "the figure")
            .map_err(|e| format!("{e:#}"))
            .and_then(|bytes| {
                budget -= bytes.len() as u64;
                String::from_utf8(bytes).map_err(|_| "it is not UTF-8 text".to_string())
            })
            .and_then(|text| svg::sanitize(&text));
        match inlined {
            Ok(svg) => {
                let _ = write!(
                    body,
                    "<figure>\n{svg}\n<figcaption>{}</figcaption>\n</figure>\n",
                    escape(&name)
                );
            }
            Err(why) => {
                let note = format!(
                    "{} is not shown: {why} (a report page inlines only figures that can neither run nor load anything)",
                    f.display()
                );
                crate::say!("warning: {note}");
                let _ = writeln!(body, "<p class=\"refused\">{}</p>", escape(&note));
            }
        }
    }
    Ok(())
}

fn section(body: &mut String, title: &str) {
    let _ = writeln!(body, "<h2>{}</h2>", escape(title));
}

/// The provenance section every page opens with: the program, backend, adapter and
/// precision (`common`, in that order), then the page's own rows.
fn provenance(body: &mut String, common: [String; 4], own: Vec<Vec<String>>) {
    section(body, "Provenance");
    let mut rows: Vec<Vec<String>> = ["program", "backend", "adapter", "precision"]
        .into_iter()
        .zip(common)
        .map(|(item, value)| vec![item.to_string(), value])
        .collect();
    rows.extend(own);
    table(body, "provenance", &["item", "value"], &rows);
}

/// A table with a caption (what the parser test looks for), a header and `rows`, at most
/// [`MAX_ROWS`] of them shown.
fn table(body: &mut String, caption: &str, header: &[&str], rows: &[Vec<String>]) {
    let _ = write!(
        body,
        "<table>\n<caption>{}</caption>\n<thead><tr>",
        escape(caption)
    );
    for h in header {
        let _ = write!(body, "<th>{}</th>", escape(h));
    }
    body.push_str("</tr></thead>\n<tbody>\n");
    for row in rows.iter().take(MAX_ROWS) {
        body.push_str("<tr>");
        for cell in row {
            let _ = write!(body, "<td>{}</td>", escape(&shown(cell)));
        }
        body.push_str("</tr>\n");
    }
    body.push_str("</tbody>\n</table>\n");
    if rows.len() > MAX_ROWS {
        let _ = writeln!(
            body,
            "<p>{} of {} rows shown; all are in the CSV file.</p>",
            MAX_ROWS,
            rows.len()
        );
    }
}

/// The rows of `t` per value of its column `name`, by value (`None` without the column).
fn counts(t: &Table, name: &str) -> Option<Vec<Vec<String>>> {
    let k = t.column(name).ok()?;
    let mut counts: BTreeMap<&str, u64> = BTreeMap::new();
    for row in &t.rows {
        *counts.entry(row[k].as_str()).or_default() += 1;
    }
    Some(
        counts
            .iter()
            .map(|(c, n)| vec![c.to_string(), n.to_string()])
            .collect(),
    )
}

/// A CSV table of the directory as an HTML table.
fn csv_table(body: &mut String, caption: &str, t: &Table) {
    let header: Vec<&str> = t.header.iter().map(String::as_str).collect();
    table(body, caption, &header, &t.rows);
}

/// The page around `body`.
fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta http-equiv=\"Content-Security-Policy\" content=\"{CSP}\">\n<title>{t}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n<h1>{t}</h1>\n{body}</body>\n</html>\n",
        t = escape(title)
    )
}

const STYLE: &str = "body { font-family: sans-serif; margin: 2em; max-width: 1600px; }
table { border-collapse: collapse; margin: 1em 0; font-size: 90%; display: block;
  overflow-x: auto; max-width: 100%; }
caption { text-align: left; font-weight: bold; padding: 0.3em 0; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: right; }
th { background: #f0f0f0; }
pre { background: #f7f7f7; padding: 1em; overflow-x: auto; }
figure { margin: 1em 0; }
figure svg { width: 100%; height: auto; }
figcaption { color: #555; font-size: 90%; }
";

/// A cell as the page shows it: a number with a fraction or an exponent to 6 significant
/// digits (the CSV file keeps every digit), anything else (integers, names, hashes) as is.
fn shown(cell: &str) -> String {
    let is_real = cell.contains(['.', 'e', 'E']);
    match cell.parse::<f64>() {
        Ok(v) if is_real && v.is_finite() && v != 0.0 => {
            let magnitude = v.abs().log10().floor();
            if (-3.0..6.0).contains(&magnitude) {
                let decimals = (5.0 - magnitude) as usize;
                let fixed = format!("{v:.decimals$}");
                let trimmed = fixed.trim_end_matches('0').trim_end_matches('.');
                trimmed.to_string()
            } else {
                format!("{v:.5e}")
            }
        }
        _ => cell.to_string(),
    }
}

/// `text` with HTML's special characters escaped.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_long_tables_say_what_they_leave_out() {
        assert_eq!(
            escape("a<b & \"c\">'"),
            "a&lt;b &amp; &quot;c&quot;&gt;&#39;"
        );
        let rows: Vec<Vec<String>> = (0..MAX_ROWS + 5).map(|k| vec![k.to_string()]).collect();
        let mut body = String::new();
        table(&mut body, "t", &["k"], &rows);
        assert_eq!(body.matches("<tr>").count(), MAX_ROWS + 1);
        assert!(body.contains(&format!("{MAX_ROWS} of {} rows shown", MAX_ROWS + 5)));
    }

    #[test]
    fn numbers_are_shown_to_six_significant_digits_and_the_rest_as_is() {
        assert_eq!(shown("605.2133386725541"), "605.213");
        assert_eq!(shown("1165.0989947273833"), "1165.1");
        assert_eq!(shown("0.0012345678"), "0.00123457");
        assert_eq!(shown("-43.555780"), "-43.5558");
        assert_eq!(shown("25000000"), "25000000", "an integer as stored");
        assert_eq!(shown("2.5e7"), "2.50000e7");
        assert_eq!(shown("1.234567e-5"), "1.23457e-5");
        assert_eq!(shown("0.0"), "0.0");
        assert_eq!(shown("NaN"), "NaN");
        assert_eq!(shown("904f55e2"), "904f55e2", "a hash");
        assert_eq!(shown("pass"), "pass");
    }
}

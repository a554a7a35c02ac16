//! `rotorsweep report DIR`: a self-contained page per results directory, parsed with a real
//! HTML parser (html5ever, through scraper): every table and figure it should hold is there,
//! and nothing reaches outside the file.

use crate::common::{path_str, rotorsweep, stderr, sweep, tempdir};
use scraper::{Html, Selector};
use std::fs;
use std::path::Path;

/// Runs `report` on `dir` and parses the page: the captions of its tables (each with a
/// header and at least one row) and its inline figures; nothing loaded from elsewhere.
pub fn report_of(dir: &Path) -> (Vec<String>, usize) {
    let o = rotorsweep(&["report", path_str(dir)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = fs::read_to_string(dir.join("report.html")).unwrap();
    let page = Html::parse_document(&text);
    assert!(
        page.errors.is_empty(),
        "{:?}",
        &page.errors[..page.errors.len().min(5)]
    );
    let sel = |s: &str| Selector::parse(s).unwrap();
    let mut captions = Vec::new();
    for table in page.select(&sel("table")) {
        let caption: String = table
            .select(&sel("caption"))
            .next()
            .expect("every table has a caption")
            .text()
            .collect();
        assert!(
            table.select(&sel("thead th")).count() >= 1,
            "{caption}: no header"
        );
        assert!(
            table.select(&sel("tbody tr")).count() >= 1,
            "{caption}: no rows"
        );
        captions.push(caption);
    }
    let figures = page.select(&sel("figure")).count();
    assert_eq!(
        page.select(&sel("figure > svg")).count(),
        figures,
        "every figure inline"
    );
    // Self-contained: no script, no stylesheet, image or frame from elsewhere.
    assert_eq!(page.select(&sel("script")).count(), 0);
    for (tag, attr) in [("link", "href"), ("img", "src"), ("iframe", "src")] {
        for e in page.select(&sel(tag)) {
            let v = e.value().attr(attr).unwrap_or("");
            assert!(
                v.starts_with("data:") || v.starts_with('#'),
                "{tag} {attr}={v}"
            );
        }
    }
    // The SVG namespaces are the only URLs a page may name.
    for url in text.split('"').filter(|s| s.starts_with("http")) {
        assert!(
            url.starts_with("http://www.w3.org/"),
            "a link outside the page: {url}"
        );
    }
    (captions, figures)
}

/// The headless browser the page is rendered in: `ROTORSWEEP_CHROMIUM`, else `chromium` on
/// PATH. CI installs it (scripts/setup-debian.sh) and sets ROTORSWEEP_REQUIRE_CHROMIUM=1:
/// then a missing browser fails the test; elsewhere the rendering is skipped, saying so.
fn chromium() -> Option<String> {
    let name = std::env::var("ROTORSWEEP_CHROMIUM").unwrap_or_else(|_| "chromium".into());
    let found = std::process::Command::new(&name)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    let required = std::env::var("ROTORSWEEP_REQUIRE_CHROMIUM").is_ok_and(|v| v == "1");
    assert!(
        found || !required,
        "ROTORSWEEP_REQUIRE_CHROMIUM=1 but no {name}"
    );
    if !found {
        eprintln!("report rendering skipped: no headless {name}");
    }
    found.then_some(name)
}

/// A screenshot of `page` [1200 × 6000 px: the tables and the first figures], with no
/// network and no GPU.
fn screenshot(browser: &str, page: &Path) -> image::RgbImage {
    let shot = page.with_extension("png");
    let o = std::process::Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--window-size=1200,6000",
            &format!("--screenshot={}", shot.display()),
            &format!("file://{}", page.display()),
        ])
        .output()
        .expect("the browser runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    image::open(&shot).expect("a PNG screenshot").to_rgb8()
}

/// Whether a screenshot shows a page: at least 3 % of the pixels not white, and at least 20
/// distinct colours (text alone is black and its grey anti-aliasing; figures bring colour).
fn shows_a_page(shot: &image::RgbImage) -> (bool, f64, usize) {
    let inked = shot.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    let fraction = inked as f64 / shot.pixels().len() as f64;
    let colours: std::collections::BTreeSet<[u8; 3]> = shot.pixels().map(|p| p.0).collect();
    (
        fraction >= 0.03 && colours.len() >= 20,
        fraction,
        colours.len(),
    )
}

/// The share of a screenshot's pixels in colour (channels 48 or more apart): the figures'
/// lines and marks; text, tables and their borders are black and greys.
fn in_colour(shot: &image::RgbImage) -> f64 {
    let coloured = shot
        .pixels()
        .filter(|p| p.0.iter().max().unwrap() - p.0.iter().min().unwrap() >= 48)
        .count();
    coloured as f64 / shot.pixels().len() as f64
}

/// The page in a real browser: its screenshot is not blank, where an empty page's is, and
/// shows its figures, where the same page with every SVG emptied shows none.
fn renders_in_a_browser(page: &Path) {
    let Some(browser) = chromium() else { return };
    let shot = screenshot(&browser, page);
    let (shows, fraction, colours) = shows_a_page(&shot);
    assert!(shows, "blank: {fraction:.4} inked, {colours} colours");
    let empty = page.with_file_name("empty.html");
    fs::write(&empty, "<!DOCTYPE html><html><body></body></html>").unwrap();
    let (shows, fraction, colours) = shows_a_page(&screenshot(&browser, &empty));
    assert!(
        !shows,
        "an empty page passes: {fraction:.4} inked, {colours} colours"
    );
    // The same page, its tables and text kept, every <svg>…</svg> emptied.
    let text = fs::read_to_string(page).unwrap();
    let mut emptied = String::new();
    let mut rest = text.as_str();
    while let Some(start) = rest.find("<svg") {
        emptied.push_str(&rest[..start]);
        let end = rest[start..].find("</svg>").expect("a closed svg") + start + "</svg>".len();
        emptied.push_str("<svg></svg>");
        rest = &rest[end..];
    }
    emptied.push_str(rest);
    assert!(
        emptied.len() < text.len() / 2,
        "the figures are most of the page"
    );
    let bare = page.with_file_name("no_figures.html");
    fs::write(&bare, emptied).unwrap();
    let (with, without) = (in_colour(&shot), in_colour(&screenshot(&browser, &bare)));
    assert!(
        with > 0.002 && without < 0.0002,
        "in colour: {with:.5} with the figures, {without:.5} without"
    );
}

/// A page's tables by caption: the header and the rows, as cell texts.
type PageTable = (Vec<String>, Vec<Vec<String>>);

fn tables_of(dir: &Path) -> std::collections::BTreeMap<String, PageTable> {
    let page = Html::parse_document(&fs::read_to_string(dir.join("report.html")).unwrap());
    let sel = |s: &str| Selector::parse(s).unwrap();
    let text = |e: scraper::ElementRef| e.text().collect::<String>();
    page.select(&sel("table"))
        .map(|t| {
            let caption = text(t.select(&sel("caption")).next().unwrap());
            let header = t.select(&sel("thead th")).map(text).collect();
            let rows = t
                .select(&sel("tbody tr"))
                .map(|r| r.select(&sel("td")).map(text).collect())
                .collect();
            (caption, (header, rows))
        })
        .collect()
}

/// Whether a page cell shows a file's cell: the same text, or the same number to the six
/// significant digits the page keeps (half a unit of the sixth digit is ≤ 5e-6 of it).
fn shows(page: &str, file: &str) -> bool {
    page == file
        || matches!((page.parse::<f64>(), file.parse::<f64>()),
            (Ok(a), Ok(b)) if (a - b).abs() <= 5e-6 * b.abs() * (1.0 + 1e-9))
}

/// The counts of the rows of `csv` per value of `column`, as the page's (value, count) rows.
fn counted(csv: &crate::common::Csv, column: &str) -> Vec<Vec<String>> {
    let k = csv.header.iter().position(|h| h == column).unwrap();
    let mut counts = std::collections::BTreeMap::<&str, usize>::new();
    for row in &csv.rows {
        *counts.entry(row[k].as_str()).or_default() += 1;
    }
    counts
        .into_iter()
        .map(|(v, n)| vec![v.to_string(), n.to_string()])
        .collect()
}

/// Every table of a sweep's page holds what its files hold: the provenance and status the
/// manifest's, the counts those of instances.csv and attractors.csv counted here, and
/// every cell of a CSV table the file's cell (the first 200 rows).
fn cells_are_the_files(dir: &Path) -> usize {
    let tables = tables_of(dir);
    let manifest: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    let csv = |name: &str| crate::common::Csv::read(&dir.join(name));
    let mut checked = 0;
    for (caption, (header, rows)) in &tables {
        let expected: Vec<Vec<String>> = match caption.as_str() {
            "provenance" => {
                let item = |name: &str| {
                    rows.iter()
                        .find(|r| r[0] == name)
                        .unwrap_or_else(|| panic!("no {name} in the provenance"))[1]
                        .clone()
                };
                assert_eq!(item("instances"), manifest["instance_count"].to_string());
                assert_eq!(item("sweep hash"), manifest["sweep_hash"].as_str().unwrap());
                assert_eq!(item("run id"), manifest["run_id"].as_str().unwrap());
                assert_eq!(
                    item("backend"),
                    manifest["backend"]["name"].as_str().unwrap()
                );
                checked += 4;
                continue;
            }
            "status" => ["ok", "nonfinite", "diverged"]
                .iter()
                .map(|s| vec![s.to_string(), manifest["status_counts"][s].to_string()])
                .collect(),
            "classes" => counted(&csv("instances.csv"), "class"),
            "attractor kinds" => counted(&csv("attractors.csv"), "kind"),
            "zones" => {
                let inst = csv("instances.csv");
                let col = |c: &str| inst.header.iter().position(|h| h == c).unwrap();
                let (ks, kc) = (col("zone_shaft"), col("zone_casing"));
                ["A", "B", "C", "D", ""]
                    .iter()
                    .map(|z| {
                        let n = |k: usize| inst.rows.iter().filter(|r| r[k] == *z).count();
                        let name = if z.is_empty() { "not judged" } else { z };
                        vec![name.to_string(), n(ks).to_string(), n(kc).to_string()]
                    })
                    .collect()
            }
            "criticals" | "attractors" | "jumps" | "escapes" => {
                let file = match caption.as_str() {
                    "jumps" => "hysteresis.csv".to_string(),
                    c => format!("{c}.csv"),
                };
                let t = csv(&file);
                assert_eq!(header, &t.header, "{caption}: the header of {file}");
                let at_risk = t.header.iter().position(|h| h == "at_risk");
                t.rows
                    .into_iter()
                    .filter(|r| caption != "escapes" || r[at_risk.unwrap()] != "0")
                    .take(200)
                    .collect()
            }
            other => panic!("a table the test does not know: {other}"),
        };
        assert_eq!(rows.len(), expected.len(), "{caption}: rows");
        for (r, (got, want)) in rows.iter().zip(&expected).enumerate() {
            assert_eq!(got.len(), want.len(), "{caption} row {r}");
            for (g, w) in got.iter().zip(want) {
                assert!(
                    shows(g, w),
                    "{caption} row {r}: the page shows {g}, the file holds {w}"
                );
                checked += 1;
            }
        }
    }
    checked
}

fn has(captions: &[String], wanted: &[&str]) {
    for w in wanted {
        assert!(
            captions.iter().any(|c| c == w),
            "no table {w:?} in {captions:?}"
        );
    }
}

#[test]
fn a_sweep_a_ramp_sweep_and_a_multistability_sweep_get_their_pages() {
    let dir = tempdir();
    // A constant-speed sweep of 3 speeds: classes and its amplitude–speed criticals.
    let plain = "preset = \"paper_printed\"\n[axes]\nspeed = [1100.0, 1160.0, 1250.0]\n\
                 kt = [2.5e7]\nkr = [0.0]\n[integration]\nsteps_per_rev = 64\n\
                 transient_revs = 50\nsampled_revs = 20\n[outputs]\nplots = false\n\
                 [assessment]\noperating_range = [1000.0, 1300.0]\n";
    let out = sweep(dir.path(), "plain", plain, &["--backend", "cpu"]);
    let (captions, figures) = report_of(&out);
    assert!(cells_are_the_files(&out) > 20);
    has(
        &captions,
        &["provenance", "status", "classes", "zones", "criticals"],
    );
    assert!(figures >= 2, "{figures} figures");
    // A ramp sweep assessed against an operating range: the Bode figure with its margins.
    let ramp = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/runup_assessment.toml"
    ))
    .unwrap()
    .replace("steps_per_rev = 256", "steps_per_rev = 64")
    .replace("[assessment]", "[outputs]\nplots = false\n[assessment]");
    let out = sweep(dir.path(), "ramp", &ramp, &["--backend", "cpu"]);
    let (captions, figures) = report_of(&out);
    assert!(cells_are_the_files(&out) > 20);
    has(&captions, &["provenance", "status", "criticals"]);
    let page = fs::read_to_string(out.join("report.html")).unwrap();
    renders_in_a_browser(&out.join("report.html"));
    assert!(page.contains("Operating range 1400.0–1800.0 rad/s"));
    assert!(page.contains("bode_kr=0.svg"), "the Bode figure");
    assert!(figures >= 4, "{figures} figures");
    // Starts: the attractors and their kinds.
    let starts = "preset = \"paper_printed\"\n[axes]\nspeed = [1000.0, 1500.0]\nkt = [2.5e7]\n\
                  kr = [1.25e8]\n[initial]\nsamples = 4\n[integration]\nsteps_per_rev = 64\n\
                  transient_revs = 50\nsampled_revs = 30\n[outputs]\nlyapunov = true\n\
                  plots = false\n";
    let out = sweep(dir.path(), "starts", starts, &["--backend", "cpu"]);
    let (captions, figures) = report_of(&out);
    assert!(cells_are_the_files(&out) > 20);
    has(
        &captions,
        &[
            "provenance",
            "status",
            "classes",
            "attractor kinds",
            "attractors",
        ],
    );
    assert!(figures >= 1, "{figures} figures");
    // Its escapes: none measurable over 50 + 30 revolutions, and the page says so.
    let page = fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        page.contains("Escapes from chaos")
            && page.contains("No start was chaotic after revolution 100")
    );
    // Not a results directory: refused, naming it.
    let o = rotorsweep(&["report", path_str(dir.path())]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("neither a sweep's results directory"),
        "{}",
        stderr(&o)
    );
}

/// The issue's hostile paper directory: a claims.json and a `fig/evil.svg` holding a script,
/// an `onload` handler, a `foreignObject` with an outside iframe and an outside image. The
/// page holds none of them (its one good figure inline), says which figure it left out and
/// why, and declares a policy that forbids scripts and outside loads.
#[test]
fn a_paper_directorys_hostile_figures_are_not_inlined() {
    let dir = tempdir();
    let paper = dir.path().join("paper");
    fs::create_dir_all(paper.join("fig")).unwrap();
    fs::write(
        paper.join("claims.json"),
        r#"{"program_version": "0.2.0", "backend": {"name": "cpu"}, "quick": true, "seconds": 1.0,
            "claims": [{"id": "c1", "figure": "Fig. 1", "paper": "p", "measured": "m", "integration": "i", "verdict": "agrees"}]}"#,
    )
    .unwrap();
    let evil = r#"<svg xmlns="http://www.w3.org/2000/svg" onload="alert(1)">
<script>alert(2)</script>
<foreignObject width="10" height="10"><iframe xmlns="http://www.w3.org/1999/xhtml" src="https://evil.example/frame"></iframe></foreignObject>
<image href="https://evil.example/pixel.png" width="1" height="1"/>
</svg>"#;
    fs::write(paper.join("fig/evil.svg"), evil).unwrap();
    let good = r##"<svg xmlns="http://www.w3.org/2000/svg" width="20" height="20"><rect x="0" y="0" width="20" height="20" fill="#1f77b4"/></svg>"##;
    fs::write(paper.join("fig/good.svg"), good).unwrap();
    // Each hostile part alone, in a figure otherwise plain: each is refused by itself.
    let parts = [
        (
            "onload",
            r#"<svg xmlns="http://www.w3.org/2000/svg" onload="alert(1)"/>"#,
        ),
        (
            "script",
            r#"<svg xmlns="http://www.w3.org/2000/svg"><script>alert(2)</script></svg>"#,
        ),
        (
            "iframe",
            r#"<svg xmlns="http://www.w3.org/2000/svg"><foreignObject><iframe xmlns="http://www.w3.org/1999/xhtml" src="https://evil.example/f"/></foreignObject></svg>"#,
        ),
        (
            "image",
            r#"<svg xmlns="http://www.w3.org/2000/svg"><image href="https://evil.example/p.png"/></svg>"#,
        ),
        (
            "style-url",
            r#"<svg xmlns="http://www.w3.org/2000/svg"><rect style="fill: url(https://evil.example/p#g)"/></svg>"#,
        ),
        (
            "xlink",
            r#"<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"><use xlink:href="https://evil.example/s.svg#x"/></svg>"#,
        ),
    ];
    for (name, svg) in parts {
        fs::write(paper.join(format!("fig/{name}.svg")), svg).unwrap();
    }
    let o = rotorsweep(&["report", path_str(&paper)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = fs::read_to_string(paper.join("report.html")).unwrap();
    for needle in [
        "<script",
        "alert(",
        "onload=",
        "<foreignObject",
        "<iframe",
        "<image",
        "evil.example",
    ] {
        assert!(!text.contains(needle), "the page holds {needle:?}");
    }
    assert!(
        text.contains(r##"fill="#1f77b4""##),
        "the good figure is inline"
    );
    assert!(text.contains("Content-Security-Policy") && text.contains("default-src 'none'"));
    for name in [
        "evil",
        "onload",
        "script",
        "iframe",
        "image",
        "style-url",
        "xlink",
    ] {
        assert!(
            text.contains(&format!("{name}.svg is not shown")),
            "{name}.svg's refusal is on the page"
        );
        assert!(
            stderr(&o).contains(&format!("{name}.svg is not shown")),
            "{}",
            stderr(&o)
        );
    }
    let page = Html::parse_document(&text);
    let sel = |s: &str| Selector::parse(s).unwrap();
    assert_eq!(page.select(&sel("figure > svg")).count(), 1);
    for e in page.select(&sel("*")) {
        for (attr, value) in e.value().attrs() {
            assert!(!attr.starts_with("on"), "{attr}={value}");
        }
    }
}

/// A paper directory's files are read as regular files within limits: a FIFO named like a
/// figure is skipped (it would block the reader forever), a link is not followed, and a
/// claims.json of 3 GB is refused at once, naming it.
#[test]
fn a_paper_directory_is_read_as_regular_files_within_limits() {
    let dir = tempdir();
    let paper = dir.path().join("paper");
    fs::create_dir_all(paper.join("fig")).unwrap();
    fs::write(
        paper.join("claims.json"),
        r#"{"claims": [{"id": "c1", "verdict": "agrees"}]}"#,
    )
    .unwrap();
    let fifo = paper.join("fig/blocks.svg");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    std::os::unix::fs::symlink("/etc/hostname", paper.join("fig/link.svg")).unwrap();
    std::os::unix::fs::symlink(&paper, paper.join("fig/loop")).unwrap();
    let started = std::time::Instant::now();
    let o = rotorsweep(&["report", path_str(&paper)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(started.elapsed().as_secs() < 20, "the report blocked");
    let text = fs::read_to_string(paper.join("report.html")).unwrap();
    assert!(
        text.contains("No figure applies"),
        "neither the FIFO nor the link is a figure"
    );
    // 3 GB of claims (sparse: nothing is written), refused without reading it.
    let claims = fs::File::create(paper.join("claims.json")).unwrap();
    claims.set_len(3 << 30).unwrap();
    let started = std::time::Instant::now();
    let o = rotorsweep(&["report", path_str(&paper)]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("claims.json is larger than"),
        "{}",
        stderr(&o)
    );
    assert!(started.elapsed().as_secs() < 5, "{:?}", started.elapsed());
    // A FIFO as claims.json: refused, not waited on.
    fs::remove_file(paper.join("claims.json")).unwrap();
    let made = std::process::Command::new("mkfifo")
        .arg(paper.join("claims.json"))
        .status()
        .unwrap();
    assert!(made.success());
    let o = rotorsweep(&["report", path_str(&paper)]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("is not a regular file"),
        "{}",
        stderr(&o)
    );
}

/// `report DIR --out FILE` writes the page elsewhere and leaves DIR as it was — no
/// report.html, no plots/ — so that results one may only read can be reported; its figures
/// are the same as the default page's.
#[test]
fn a_report_can_be_written_outside_the_directory_it_reports() {
    let dir = tempdir();
    let spec = "[axes]\nspeed = { start = 600.0, stop = 1400.0, num = 5 }\nkt = [2.5e7]\nkr = [0.0]\n\
                [integration]\nsteps_per_rev = 64\ntransient_revs = 10\nsampled_revs = 10\n\
                [outputs]\nplots = false\n";
    let out = sweep(dir.path(), "run", spec, &["--backend", "cpu"]);
    let listing = |d: &Path| -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    let before = listing(&out);
    let page = dir.path().join("elsewhere").join("page.html");
    fs::create_dir_all(page.parent().unwrap()).unwrap();
    let o = rotorsweep(&["report", path_str(&out), "--out", path_str(&page)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(listing(&out), before, "the reported directory is untouched");
    assert_eq!(
        listing(page.parent().unwrap()),
        ["page.html"],
        "no scratch left"
    );
    let text = fs::read_to_string(&page).unwrap();
    assert!(text.contains("<figure>") && text.contains("Content-Security-Policy"));
}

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

/// The value of attribute `name` in the text of one SVG element.
fn attr<'a>(element: &'a str, name: &str) -> &'a str {
    let key = format!(" {name}=\"");
    let from = element
        .find(&key)
        .unwrap_or_else(|| panic!("no {name} in {element}"))
        + key.len();
    &element[from..from + element[from..].find('"').unwrap()]
}

/// The data curves of a figure's SVG (plotters draws them 2 px wide): their points.
fn svg_curves(svg: &str) -> Vec<Vec<(f64, f64)>> {
    svg.split("<polyline")
        .skip(1)
        .filter(|e| e.contains("stroke-width=\"2\""))
        .map(|e| {
            attr(e, "points")
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

/// The centres of the SVG's circles (the points of a scatter).
fn svg_points(svg: &str) -> Vec<(f64, f64)> {
    svg.split("<circle")
        .skip(1)
        .map(|e| {
            (
                attr(e, "cx").parse().unwrap(),
                attr(e, "cy").parse().unwrap(),
            )
        })
        .collect()
}

/// The largest residual [px] of the least-squares line through (value, pixel): an image
/// coordinate drawn from the data is affine in it, to the pixel's rounding.
fn affine_residual(pairs: &[(f64, f64)]) -> f64 {
    let n = pairs.len() as f64;
    let (mx, my) = (
        pairs.iter().map(|p| p.0).sum::<f64>() / n,
        pairs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pairs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pairs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let b = sxy / sxx;
    pairs
        .iter()
        .map(|p| (p.1 - my - b * (p.0 - mx)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_figures_draw_the_data() {
    let dir = tempdir();
    let out = cpu_sweep(dir.path(), SPEC);
    let o = rotorsweep(&["plot", path_str(&out), "--kind", "amplitude"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = crate::common::Csv::read(&out.join("instances.csv"));
    let (speed, kr) = (rows.numbers("speed_rad_s"), rows.numbers("kr"));
    let svg = fs::read_to_string(out.join("plots/amplitude.svg")).unwrap();
    // Two panels (x, y) of one curve per kr, in the legend's order, three speeds each.
    let curves = svg_curves(&svg);
    assert_eq!(curves.len(), 6, "{curves:?}");
    let legend: Vec<usize> = ["kr=5e6", "kr=2.5e7", "kr=1.25e8"]
        .iter()
        .map(|l| {
            svg.find(&format!("\n{l}\n"))
                .unwrap_or_else(|| panic!("no legend {l}"))
        })
        .collect();
    assert!(legend.windows(2).all(|w| w[0] < w[1]), "legend order");
    let kr_values = [5e6, 2.5e7, 1.25e8];
    for (panel, column) in [(0, "p2p_x_um"), (1, "p2p_y_um")] {
        let p2p = rows.numbers(column);
        let mut heights = Vec::new();
        let mut across = Vec::new();
        for (k, &value) in kr_values.iter().enumerate() {
            let curve = &curves[3 * panel + k];
            let members: Vec<usize> = (0..rows.rows.len())
                .filter(|&g| (kr[g] / value - 1.0).abs() < 1e-9)
                .collect();
            assert_eq!(curve.len(), members.len(), "{column} kr {value}");
            for (point, &g) in curve.iter().zip(&members) {
                heights.push((p2p[g], point.1));
                across.push((speed[g], point.0));
            }
        }
        // Higher on the page is larger; each pixel where the data puts it.
        assert!(affine_residual(&heights) <= 1.0, "{column}: {heights:?}");
        assert!(affine_residual(&across) <= 1.0, "{column}: {across:?}");
        let (lo, hi) = heights
            .iter()
            .copied()
            .fold((heights[0], heights[0]), |(a, b), p| {
                (if p.0 < a.0 { p } else { a }, if p.0 > b.0 { p } else { b })
            });
        assert!(hi.1 < lo.1, "{column}: the larger p2p is drawn higher");
    }
    // The bifurcation diagram of kr = 5e6: every finite Poincaré x of its instances, at its
    // instance's speed.
    let o = rotorsweep(&["plot", path_str(&out), "--kind", "bifurcation"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = fs::read_to_string(out.join("plots/bifurcation_kr=5e6.svg")).unwrap();
    let points = svg_points(&svg);
    let results = rotorsweep::results::Results::open(&out).unwrap();
    let mut xs = Vec::new();
    let mut speeds = Vec::new();
    for g in (0..rows.rows.len()).filter(|&g| kr[g] == kr[0]) {
        for q in results
            .poincare_of(g)
            .into_iter()
            .filter(|q| q[0].is_finite())
        {
            xs.push(q[0]);
            speeds.push(speed[g]);
        }
    }
    assert_eq!(points.len(), xs.len(), "one dot per Poincaré point");
    let mut sorted_px: Vec<(f64, f64)> = points.clone();
    let mut sorted_data: Vec<(f64, f64)> = speeds.iter().copied().zip(xs.iter().copied()).collect();
    sorted_px.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.total_cmp(&a.1)));
    sorted_data.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let pairs: Vec<(f64, f64)> = sorted_data
        .iter()
        .zip(&sorted_px)
        .map(|(d, p)| (d.1, p.1))
        .collect();
    assert!(
        affine_residual(&pairs) <= 1.0,
        "Poincaré x to pixels: {pairs:?}"
    );
    // The orbit at --speeds 1100: instance 3 (1100 rad/s, kr 5e6), its last 4 revolutions
    // of series (16 samples each), point by point.
    let o = rotorsweep(&[
        "plot",
        path_str(&out),
        "--kind",
        "orbit",
        "--speeds",
        "1100",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = fs::read_to_string(out.join("plots/orbit_kr=5e6.svg")).unwrap();
    assert!(svg.contains("\n1100 rad/s\n") && !svg.contains("\n700 rad/s\n"));
    let orbit = &svg_curves(&svg)[0];
    let g = (0..rows.rows.len())
        .find(|&g| speed[g] == 1100.0 && kr[g] == kr[0])
        .unwrap();
    let series = results.series_of(g).unwrap();
    let last = &series[series.len() - 64..];
    assert_eq!(orbit.len(), 64);
    let xs: Vec<(f64, f64)> = last.iter().zip(orbit).map(|(s, p)| (s[0], p.0)).collect();
    let ys: Vec<(f64, f64)> = last.iter().zip(orbit).map(|(s, p)| (s[1], p.1)).collect();
    assert!(
        affine_residual(&xs) <= 1.0 && affine_residual(&ys) <= 1.0,
        "{xs:?} {ys:?}"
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
    // The cascade in full-spectrum form, and the full spectrum of one instance; --full
    // without a cascade or waterfall is refused.
    let o = rotorsweep(&["plot", path_str(&out), "--kind", "cascade", "--full"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let full: Vec<_> = fs::read_dir(&plots)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            name.starts_with("cascade_full") && name.ends_with(".png")
        })
        .collect();
    assert!(!full.is_empty(), "no full cascade: {}", stdout(&o));
    for png in full {
        assert_real_png(&png);
    }
    let o = rotorsweep(&[
        "plot",
        path_str(&out),
        "--kind",
        "fullspectrum",
        "--instance",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_real_png(&plots.join("fullspectrum_2.png"));
    let o = rotorsweep(&["plot", path_str(&out), "--kind", "amplitude", "--full"]);
    assert_refused(&o, "--full", "--full with amplitude");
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

/// An instance's figure is labelled from its own window: one that settled at revolution 64
/// and one that ran its whole 150-revolution transient (docs/model.md §6.3).
#[test]
fn an_instance_figure_starts_at_its_own_window() {
    let dir = tempdir();
    let spec = r#"
preset = "paper_literal_friction"
[axes]
speed = [600.0, 1000.0, 1111.111]
kt = [2.5e7]
kr = [1.076e7, 5.8085e7]
[integration]
steps_per_rev = 256
transient_revs = 150
sampled_revs = 40
[outputs]
lyapunov = true
series = true
series_samples_per_rev = 16
plots = false
"#;
    let out = cpu_sweep(dir.path(), spec);
    let table = crate::common::Csv::read(&out.join("instances.csv"));
    let starts: Vec<&str> = (0..6).map(|k| table.cell(k, "settled_rev")).collect();
    assert!(
        starts.contains(&"150") && starts.iter().any(|s| *s != "150"),
        "{starts:?}"
    );
    for (k, start) in starts.iter().enumerate() {
        let o = rotorsweep(&[
            "plot",
            path_str(&out),
            "--kind",
            "instance",
            "--instance",
            &k.to_string(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let svg = fs::read_to_string(out.join(format!("plots/instance_{k}.svg"))).unwrap();
        assert!(
            svg.contains(&format!("window from revolution {start}")),
            "instance {k}: its window began at {start}"
        );
    }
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
    // Fig. 5 as the paper's four panels, one per kt.
    assert_real_png(&out.join("fig5/plots/fig5_panels.png"));
    // Its one page: the provenance, the claims table and every figure the studies drew.
    let (captions, figures) = crate::report::report_of(&out);
    assert_eq!(captions, ["provenance", "claims"]);
    let mut svgs = 0;
    let mut stack = vec![out.clone()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "svg") {
                svgs += 1;
            }
        }
    }
    assert!(
        svgs >= 5 && figures == svgs,
        "{figures} figures inline of {svgs}"
    );
    for c in list {
        let v = c["verdict"].as_str().unwrap();
        assert!(["agrees", "partly", "disagrees"].contains(&v));
        assert!(
            !c["paper"].as_str().unwrap().is_empty() && !c["measured"].as_str().unwrap().is_empty()
        );
    }
    // The verdicts the README and docs/model.md §9 explain from the physics, which the quick
    // grids resolve as the full ones do: the 300 rpm VC line and its harmonics, gravity's
    // 1X; "periodic" only partly (λ < 0 but a ball-passage torus); the flexible supports'
    // two peaks and ωcr2; fewer rub harmonics with flexible supports, chaos with larger kr;
    // weak rub harmonics below and above the critical (§9.5), Fig. 10a's multiples at a
    // few speeds only, and Fig. 7's chaos not at exactly 1500 rad/s, nor from many starts
    // there but as a transient.
    let verdict = |id: &str| -> String {
        list.iter()
            .find(|c| c["id"] == id)
            .unwrap_or_else(|| panic!("no claim {id}"))["verdict"]
            .as_str()
            .unwrap()
            .to_string()
    };
    for (id, expected) in [
        ("fig3-vc", "agrees"),
        ("fig3-harmonics", "agrees"),
        ("fig3-gravity", "agrees"),
        ("fig3-periodic", "partly"),
        ("fig5-flexible-two-peaks-0", "agrees"),
        ("fig5-cr2-0", "agrees"),
        ("fig6-flexible-fewer-harmonics", "agrees"),
        ("fig6-kr-chaos", "agrees"),
        ("fig6-below-critical", "partly"),
        ("fig6-above-critical", "partly"),
        ("fig10a-rub-multiples", "partly"),
        ("fig7-chaos-1500", "partly"),
        // 64 starts, 1000 revolutions: chaos only as a transient every start leaves.
        ("fig7-starts-1500", "partly"),
    ] {
        assert_eq!(verdict(id), expected, "claim {id}");
    }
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

/// With more values on the other axes than figures are drawn, the figures are spread over
/// them, the first and the last included, and a note names the ones drawn.
#[test]
fn figures_are_spread_over_an_axis_with_more_values_and_named() {
    let dir = tempdir();
    let spec = "preset = \"paper_printed\"\n[axes]\nspeed = [1000.0, 1200.0]\nkt = [2.5e7]\n\
                kr = { start = 1e7, stop = 1e8, num = 10, scale = \"log\" }\n[integration]\n\
                steps_per_rev = 64\ntransient_revs = 10\nsampled_revs = 8\n[outputs]\n\
                series = true\nseries_samples_per_rev = 16\nplots = false\n";
    let out = cpu_sweep(dir.path(), spec);
    let o = rotorsweep(&["plot", path_str(&out), "--kind", "cascade"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let note = stderr(&o);
    assert!(
        note.contains("note: cascade figures: 8 of 10 drawn"),
        "{note}"
    );
    let pngs: Vec<String> = fs::read_dir(out.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("cascade") && n.ends_with(".png"))
        .collect();
    assert_eq!(pngs.len(), 8, "{pngs:?}");
    // The first and the last kr (1e7, 1e8) are among them.
    assert!(note.contains("kr=1e7") && note.contains("kr=1e8"), "{note}");
}

/// An instance that diverged in its transient (f = 0.3 at Fig. 7's point grows without
/// bound, docs/model.md §9.6): instances.csv names no window for it (its settled_rev
/// empty, not the transient it never finished), verify agrees, its instance figure draws
/// what it ran, and its full spectrum is refused, saying where it diverged — not drawn
/// empty with a forward 1X of 0 µm beside instances.csv's nan.
#[test]
fn a_diverged_instance_names_no_window_and_has_no_full_spectrum() {
    let dir = tempdir();
    let spec = "preset = \"fig6e\"\n[params]\nf = 0.3\n[axes]\nspeed = [1500.0]\nkr = [1.25e8]\n\
                [integration]\ntransient_revs = 50\nsampled_revs = 50\n[outputs]\nseries = true\n\
                plots = false\n";
    let out = cpu_sweep(dir.path(), spec);
    let table = crate::common::Csv::read(&out.join("instances.csv"));
    assert_eq!(table.cell(0, "status"), "diverged");
    let fail: u32 = table.cell(0, "fail_rev").parse().unwrap();
    assert!(fail < 50, "it failed in its transient ({fail})");
    assert_eq!(table.cell(0, "settled_rev"), "", "no window to name");
    let o = rotorsweep(&["verify", path_str(&out)]);
    assert!(
        o.status.success(),
        "{}{}",
        crate::common::stdout(&o),
        stderr(&o)
    );
    let o = rotorsweep(&[
        "plot",
        path_str(&out),
        "--kind",
        "fullspectrum",
        "--instance",
        "0",
    ]);
    assert_refused(
        &o,
        &format!("the instance diverged at revolution {fail}"),
        "a diverged instance's full spectrum",
    );
    assert!(!out.join("plots/fullspectrum_0.svg").exists());
}

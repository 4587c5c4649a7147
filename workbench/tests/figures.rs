//! Figures end to end: `reproduce --quick` draws every figure as SVG that parses as XML and holds
//! plot data (polylines with points, labelled axes); `plot` skips a figure whose data a folder
//! lacks instead of drawing it empty, and writes the same bytes twice; `draw` pictures bundled
//! grasps with their forces, and bad input is one line on stderr.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn graspbench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_graspbench"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("graspbench runs")
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}, stderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Asserts a failed run with one stderr line containing every one of `needles`.
fn fails_with(out: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "expected failure");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "stderr lacks {n:?}: {stderr}");
    }
}

fn scratch(test: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("graspbench-figures-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// What an SVG figure holds.
#[derive(Debug, Default)]
struct Content {
    /// Point counts of every polyline.
    polylines: Vec<usize>,
    polygons: usize,
    circles: usize,
    texts: Vec<String>,
}

fn content(path: &Path) -> Content {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{} is not XML: {e}", path.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let mut c = Content::default();
    for n in doc.descendants().filter(|n| n.is_element()) {
        match n.tag_name().name() {
            "polyline" => {
                let points = n.attribute("points").unwrap_or("");
                let count = points
                    .split_whitespace()
                    .filter(|p| {
                        let mut xy = p.split(',').map(|v| v.parse::<f64>());
                        matches!((xy.next(), xy.next()), (Some(Ok(_)), Some(Ok(_))))
                    })
                    .count();
                c.polylines.push(count);
            }
            "polygon" => c.polygons += 1,
            "circle" => c.circles += 1,
            "text" => c.texts.push(n.text().unwrap_or("").to_string()),
            _ => {}
        }
    }
    c
}

const FIGURES: [&str; 6] = [
    "hierarchy-convergence",
    "hierarchy-query-time",
    "hierarchy-build-cost",
    "ray-shooting-convergence",
    "time-to-accuracy",
    "linearized-cones",
];

#[test]
fn reproduce_quick_draws_every_figure_with_data() {
    let dir = scratch("reproduce");
    let out = graspbench(&["reproduce", "--quick", "--out", dir.to_str().unwrap()]);
    let stdout = ok(&out);
    assert!(!stdout.contains("skipped"), "{stdout}");
    let figures = dir.join("paper-figures");
    let results = dir.join("results/reproduce-quick");
    for name in FIGURES {
        let c = content(&figures.join(format!("{name}.svg")));
        // Data: a series line (axes and grid lines are polylines of two points) or markers
        // (the quick run's ε grid has two points per line).
        let series = c.polylines.iter().filter(|n| **n >= 3).count();
        assert!(
            series >= 1 || c.circles >= 2,
            "{name}: no polyline of three or more points and no markers: {c:?}"
        );
        let texts = c.texts.join(" | ");
        assert!(
            c.texts.iter().any(|t| t.contains('(') && t.contains(')')),
            "{name}: no axis label with a unit: {texts}"
        );
        assert!(texts.contains("Data: reproduce-quick"), "{name}: {texts}");
        let table = std::fs::read_to_string(results.join(format!("figures/{name}.csv"))).unwrap();
        assert!(table.lines().count() > 2, "{name}: {table}");
    }
    // The Pareto figure has every default solver; the build figure the hierarchy's builds.
    let t = content(&figures.join("time-to-accuracy.svg"))
        .texts
        .join(" | ");
    for solver in [
        "SOCP (clarabel)",
        "ray shooting",
        "inner LP",
        "outer LP",
        "hierarchy",
    ] {
        assert!(t.contains(solver), "time-to-accuracy lacks {solver}: {t}");
    }
    let readme = std::fs::read_to_string(figures.join("README.md")).unwrap();
    for name in FIGURES {
        assert!(
            readme.contains(&format!("({name}.svg)")),
            "README lacks {name}"
        );
    }
    assert!(readme.contains("quick run"), "{readme}");
    let claims = std::fs::read_to_string(results.join("claims.csv")).unwrap();
    assert_eq!(claims.lines().count(), 5, "{claims}");
    assert!(!claims.contains("not measured"), "{claims}");
    assert!(results.join("report.md").exists());
    // A second run is refused naming --force and --resume; with --force it replaces the first.
    let again = graspbench(&["reproduce", "--quick", "--out", dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(!again.status.success(), "a second run overwrote the first");
    assert!(
        stderr.contains("--force") && stderr.contains("--resume"),
        "{stderr}"
    );
    ok(&graspbench(&[
        "reproduce",
        "--quick",
        "--out",
        dir.to_str().unwrap(),
        "--force",
    ]));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A sweep of the SOCP and ray shooting only, with traces: the hierarchy and LP figures cannot
/// be drawn from it.
fn small_sweep(dir: &Path) -> PathBuf {
    let config = dir.join("small.toml");
    std::fs::write(
        &config,
        format!(
            r#"name = "small"
magnitudes = ["normal-sum"]
[[datasets]]
path = "{}/datasets/named.json"
limit = {{ directions = 4, tasks = 2, trajectories = 1 }}
[[runs]]
solver = "socp"
[[runs]]
solver = "ray-shooting"
[traces]
queries = 2
"#,
            repo().display()
        ),
    )
    .unwrap();
    let results = dir.join("results");
    ok(&graspbench(&[
        "sweep",
        config.to_str().unwrap(),
        "--out",
        results.to_str().unwrap(),
    ]));
    results
}

#[test]
fn plot_skips_what_the_folder_lacks_and_is_deterministic() {
    let dir = scratch("plot");
    let results = small_sweep(&dir);
    let figs = dir.join("figs");
    let stdout = ok(&graspbench(&[
        "plot",
        results.to_str().unwrap(),
        "--out",
        figs.to_str().unwrap(),
    ]));
    for name in [
        "hierarchy-convergence",
        "hierarchy-query-time",
        "hierarchy-build-cost",
        "linearized-cones",
    ] {
        assert!(stdout.contains(&format!("skipped {name}: ")), "{stdout}");
        assert!(
            !figs.join(format!("{name}.svg")).exists(),
            "{name} drawn empty"
        );
    }
    for name in ["ray-shooting-convergence", "time-to-accuracy"] {
        assert!(stdout.contains(&format!("{name}.svg")), "{stdout}");
    }
    let first = std::fs::read(figs.join("time-to-accuracy.svg")).unwrap();
    ok(&graspbench(&[
        "plot",
        results.to_str().unwrap(),
        "--out",
        figs.to_str().unwrap(),
    ]));
    assert_eq!(
        first,
        std::fs::read(figs.join("time-to-accuracy.svg")).unwrap()
    );

    // Not a results folder, and an output that cannot be created: one line each.
    fails_with(
        &graspbench(&[
            "plot",
            dir.to_str().unwrap(),
            "--out",
            figs.to_str().unwrap(),
        ]),
        &["is not a results folder"],
    );
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    fails_with(
        &graspbench(&[
            "plot",
            results.to_str().unwrap(),
            "--out",
            file.join("sub").to_str().unwrap(),
        ]),
        &["--out: cannot create"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn draw_pictures_bundled_grasps_with_their_forces() {
    let dir = scratch("draw");
    // The pinch of docs/method.md §10: a unit force along z needs σ* = 2 (normal-sum).
    let svg = dir.join("pinch.svg");
    let stdout = ok(&graspbench(&[
        "draw",
        "--grasp",
        "datasets/examples/two-finger.json",
        "--wrench",
        "0,0,1,0,0,0",
        "--solver",
        "ray-shooting",
        "--tolerance",
        "1e-9",
        "--out",
        svg.to_str().unwrap(),
    ]));
    assert!(stdout.contains("status solved"), "{stdout}");
    let c = content(&svg);
    let texts = c.texts.join(" | ");
    assert!(texts.contains("σ = 2.000000"), "{texts}");
    assert!(texts.contains("front (x right, z up)") && texts.contains("top (x right, y up)"));
    // Two cones in each of three views, plus arrow heads.
    assert!(c.polygons >= 6, "{c:?}");
    assert_eq!(c.circles, 6, "two contacts in three views: {c:?}");

    // Without a wrench: the grasp alone.
    let svg = dir.join("hard.svg");
    ok(&graspbench(&[
        "draw",
        "--grasp",
        "datasets/grasps/three-finger-hard.json",
        "--out",
        svg.to_str().unwrap(),
    ]));
    let texts = content(&svg).texts.join(" | ");
    assert!(
        texts.contains("3 contacts") && !texts.contains("σ ="),
        "{texts}"
    );

    // Bad input: one line naming the problem, nothing written.
    let bad = dir.join("bad.svg");
    let b = bad.to_str().unwrap();
    fails_with(
        &graspbench(&["draw", "--grasp", "no/such.json", "--out", b]),
        &["no/such.json"],
    );
    fails_with(
        &graspbench(&[
            "draw",
            "--grasp",
            "datasets/examples/two-finger.json",
            "--wrench",
            "0,0,1",
            "--out",
            b,
        ]),
        &["--wrench", "expected 6"],
    );
    fails_with(
        &graspbench(&[
            "draw",
            "--grasp",
            "datasets/examples/two-finger.json",
            "--out",
            dir.join("missing/dir/x.svg").to_str().unwrap(),
        ]),
        &["--out: cannot write"],
    );
    assert!(!bad.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A text element of an SVG with its estimated box.
#[derive(Debug, Clone)]
struct TextBox {
    text: String,
    x: f64,
    y: f64,
    size: f64,
    anchor: String,
    /// [left, top, right, bottom] in px, estimated from the font size and the character count.
    bbox: [f64; 4],
}

/// A marker drawn in an SVG: its kind, colour and centre.
#[derive(Debug, Clone, PartialEq)]
struct MarkerShape {
    kind: &'static str,
    colour: String,
    at: (f64, f64),
}

fn attr(n: &roxmltree::Node, name: &str) -> f64 {
    n.attribute(name)
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

fn points(n: &roxmltree::Node) -> Vec<(f64, f64)> {
    n.attribute("points")
        .unwrap_or("")
        .split_whitespace()
        .filter_map(|p| {
            let (a, b) = p.split_once(',')?;
            Some((a.parse().ok()?, b.parse().ok()?))
        })
        .collect()
}

/// Every text's box: width 0.55 em a character (DejaVu Sans, what viewers substitute for
/// sans-serif, averages about that), height from the baseline 0.75 em up and 0.2 em down; the
/// baseline from plotters' `dy`; rotated texts turned about their anchor.
fn text_boxes(doc: &roxmltree::Document) -> Vec<TextBox> {
    let mut out = Vec::new();
    for n in doc.descendants().filter(|n| n.has_tag_name("text")) {
        let text = n.text().unwrap_or("").trim().to_string();
        if text.is_empty() {
            continue;
        }
        let (x, y, size) = (attr(&n, "x"), attr(&n, "y"), attr(&n, "font-size"));
        let dy = n.attribute("dy").unwrap_or("0");
        let shift = if let Some(v) = dy.strip_suffix("em") {
            v.parse::<f64>().unwrap_or(0.0) * size
        } else if let Some(v) = dy.strip_suffix("ex") {
            v.parse::<f64>().unwrap_or(0.0) * 0.5 * size
        } else {
            0.0
        };
        let w = 0.55 * size * text.chars().count() as f64;
        let anchor = n.attribute("text-anchor").unwrap_or("start").to_string();
        let (l, r) = match anchor.as_str() {
            "middle" => (-w / 2.0, w / 2.0),
            "end" => (-w, 0.0),
            _ => (0.0, w),
        };
        let (t, b) = (shift - 0.75 * size, shift + 0.2 * size);
        let bbox = if n
            .attribute("transform")
            .is_some_and(|t| t.contains("rotate"))
        {
            // rotate(270) about (x, y): (dx, dy) → (dy, −dx).
            [x + t, y - r, x + b, y - l]
        } else {
            [x + l, y + t, x + r, y + b]
        };
        out.push(TextBox {
            text,
            x,
            y,
            size,
            anchor,
            bbox,
        });
    }
    out
}

/// Every marker: filled circles, rings, small squares, triangles, crosses (two short diagonal
/// strokes); white shapes (the halos under markers) left out.
fn marker_shapes(doc: &roxmltree::Document) -> Vec<MarkerShape> {
    let mut out = Vec::new();
    let colour = |n: &roxmltree::Node, a: &str| n.attribute(a).unwrap_or("none").to_uppercase();
    let mut diagonals: Vec<((f64, f64), String)> = Vec::new();
    for n in doc.descendants().filter(|n| n.is_element()) {
        match n.tag_name().name() {
            "circle" if attr(&n, "r") <= 10.0 => {
                let fill = colour(&n, "fill");
                let (kind, c) = if fill == "NONE" {
                    ("ring", colour(&n, "stroke"))
                } else {
                    ("circle", fill)
                };
                out.push(MarkerShape {
                    kind,
                    colour: c,
                    at: (attr(&n, "cx"), attr(&n, "cy")),
                });
            }
            "rect" if attr(&n, "width") <= 16.0 && attr(&n, "height") <= 16.0 => {
                out.push(MarkerShape {
                    kind: "square",
                    colour: colour(&n, "fill"),
                    at: (
                        attr(&n, "x") + attr(&n, "width") / 2.0,
                        attr(&n, "y") + attr(&n, "height") / 2.0,
                    ),
                });
            }
            "polygon" => {
                let p = points(&n);
                let (xs, ys): (Vec<f64>, Vec<f64>) = p.iter().copied().unzip();
                let span = |v: &[f64]| {
                    v.iter().cloned().fold(f64::MIN, f64::max)
                        - v.iter().cloned().fold(f64::MAX, f64::min)
                };
                if p.len() == 3 && span(&xs) <= 22.0 && span(&ys) <= 22.0 {
                    out.push(MarkerShape {
                        kind: "triangle",
                        colour: colour(&n, "fill"),
                        at: (xs[0], (ys[0] + ys[1]) / 2.0),
                    });
                }
            }
            "polyline" => {
                let p = points(&n);
                if p.len() == 2 {
                    let (dx, dy) = (p[1].0 - p[0].0, p[1].1 - p[0].1);
                    if dx.abs() == dy.abs() && (10.0..=16.0).contains(&dx.abs()) {
                        let mid = ((p[0].0 + p[1].0) / 2.0, (p[0].1 + p[1].1) / 2.0);
                        let c = colour(&n, "stroke");
                        if diagonals.iter().any(|(m, k)| *m == mid && *k == c) {
                            out.push(MarkerShape {
                                kind: "cross",
                                colour: c,
                                at: mid,
                            });
                        } else {
                            diagonals.push((mid, c));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    out.retain(|m| m.colour != "#FFFFFF");
    out
}

/// A tick label's value: `0.25`, `-3`, `2·10⁻⁶`, `10⁻⁸`.
fn tick_value(s: &str) -> Option<f64> {
    let sup = |c: char| "⁰¹²³⁴⁵⁶⁷⁸⁹".chars().position(|d| d == c);
    let exponent = |e: &str| -> Option<i32> {
        let (neg, digits) = match e.strip_prefix('⁻') {
            Some(d) => (true, d),
            None => (false, e),
        };
        let mut v = 0i32;
        for c in digits.chars() {
            v = v * 10 + sup(c)? as i32;
        }
        (!digits.is_empty()).then_some(if neg { -v } else { v })
    };
    if let Some((m, e)) = s.split_once("·10") {
        return Some(m.parse::<f64>().ok()? * 10f64.powi(exponent(e)?));
    }
    if let Some(e) = s.strip_prefix("10")
        && !e.is_empty()
        && e.chars().all(|c| sup(c).is_some() || c == '⁻')
    {
        return Some(10f64.powi(exponent(e)?));
    }
    s.parse().ok()
}

/// Tick labels grouped by axis: x axes are rows of centred labels at one height, y axes columns
/// of right-aligned labels at one x (same font size); a group is split where its values stop
/// increasing (the next panel's axis). Each group: (value, position along the axis) pairs.
fn axes(texts: &[TextBox]) -> Vec<(bool, Vec<(f64, f64)>)> {
    /// Labels keyed by (font size, the position they line up on), as (value, position) pairs.
    type Group = ((i64, i64), Vec<(f64, f64)>);
    let mut out = Vec::new();
    for horizontal in [true, false] {
        let mut groups: Vec<Group> = Vec::new();
        for t in texts {
            let Some(v) = tick_value(&t.text) else {
                continue;
            };
            let (want, key, pos) = if horizontal {
                ("middle", (t.y.round() as i64, (t.size * 100.0) as i64), t.x)
            } else {
                ("end", (t.x.round() as i64, (t.size * 100.0) as i64), -t.y)
            };
            if t.anchor != want {
                continue;
            }
            match groups.iter_mut().find(|(k, _)| *k == key) {
                Some((_, g)) => g.push((v, pos)),
                None => groups.push((key, vec![(v, pos)])),
            }
        }
        for (_, mut g) in groups {
            if !horizontal {
                g.sort_by(|a, b| a.1.total_cmp(&b.1));
                // Columns of one x hold the panels of one grid column, top to bottom.
            }
            let mut current: Vec<(f64, f64)> = Vec::new();
            for (v, p) in g {
                if current.last().is_some_and(|(lv, lp)| v <= *lv || p <= *lp) {
                    out.push((horizontal, std::mem::take(&mut current)));
                }
                current.push((v, p));
            }
            out.push((horizontal, current));
        }
    }
    out.retain(|(_, g)| g.len() >= 2);
    out
}

/// Whether an axis's labels sit at positions linear in their values (`Some(false)`) or in their
/// logarithms (`Some(true)`); `None` when fewer than three labels or neither fits.
fn axis_is_log(g: &[(f64, f64)]) -> Option<bool> {
    if g.len() < 3 {
        return None;
    }
    let fits = |f: &dyn Fn(f64) -> f64| {
        let (v0, p0) = (f(g[0].0), g[0].1);
        let (vn, pn) = (f(g[g.len() - 1].0), g[g.len() - 1].1);
        let slope = (vn - v0) / (pn - p0);
        g.iter()
            .all(|(v, p)| (f(*v) - (v0 + slope * (p - p0))).abs() <= 0.03 * (vn - v0).abs())
    };
    let log_ok = g.iter().all(|(v, _)| *v > 0.0) && fits(&|v: f64| v.log10());
    let lin_ok = fits(&|v| v);
    match (log_ok, lin_ok) {
        (true, false) => Some(true),
        (false, true) => Some(false),
        _ => None,
    }
}

/// The mechanical checks of a figure: round tick labels, no zero printed as rounding noise,
/// legend markers equal to the drawn ones, no overlapping text, one axis type per direction.
/// Returns the axis types found (x, y).
fn check_figure(path: &Path, legend: bool) -> (Vec<bool>, Vec<bool>) {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let texts = text_boxes(&doc);
    // Round tick labels: at most three significant digits, a power's mantissa one decimal.
    for t in &texts {
        if tick_value(&t.text).is_none() {
            continue;
        }
        if let Some((m, _)) = t.text.split_once("·10") {
            assert!(
                m.trim_start_matches('-').len() <= 3,
                "{name}: tick label {:?} is not a round value",
                t.text
            );
        } else {
            let digits: String = t
                .text
                .chars()
                .filter(char::is_ascii_digit)
                .collect::<String>()
                .trim_start_matches('0')
                .trim_end_matches('0')
                .to_string();
            assert!(
                digits.len() <= 3,
                "{name}: tick label {:?} has more than three significant digits",
                t.text
            );
        }
    }
    let groups = axes(&texts);
    // On a linear axis (a log axis spans decades by design).
    for (_, g) in groups.iter().filter(|(_, g)| axis_is_log(g) != Some(true)) {
        let top = g.iter().map(|(v, _)| v.abs()).fold(0.0, f64::max);
        for (v, _) in g {
            assert!(
                *v == 0.0 || v.abs() > 1e-9 * top,
                "{name}: a tick label {v:e} beside labels up to {top}: a zero printed as rounding noise"
            );
        }
    }
    // No two text boxes overlap (by more than a pixel each way).
    for (i, a) in texts.iter().enumerate() {
        for b in &texts[i + 1..] {
            let w = a.bbox[2].min(b.bbox[2]) - a.bbox[0].max(b.bbox[0]);
            let h = a.bbox[3].min(b.bbox[3]) - a.bbox[1].max(b.bbox[1]);
            assert!(
                w <= 1.0 || h <= 1.0,
                "{name}: texts {:?} {:?} and {:?} {:?} overlap",
                a.text,
                a.bbox,
                b.text,
                b.bbox
            );
        }
    }
    if legend {
        // A legend entry: its sample marker 35 px left of its text's start, on its centre line.
        let shapes = marker_shapes(&doc);
        let mut in_legend = vec![false; shapes.len()];
        for t in texts.iter().filter(|t| t.anchor == "start") {
            for (k, m) in shapes.iter().enumerate() {
                if (m.at.0 - (t.x - 35.0)).abs() <= 3.0 && (m.at.1 - t.y).abs() <= 4.0 {
                    in_legend[k] = true;
                }
            }
        }
        let kinds = |legend: bool, colour: &str| -> std::collections::BTreeSet<&str> {
            shapes
                .iter()
                .zip(&in_legend)
                .filter(|(m, l)| **l == legend && m.colour == colour)
                .map(|(m, _)| m.kind)
                .collect()
        };
        for m in shapes.iter().zip(&in_legend).filter(|(_, l)| !**l) {
            let (drawn, shown) = (kinds(false, &m.0.colour), kinds(true, &m.0.colour));
            assert_eq!(
                drawn, shown,
                "{name}: markers of colour {} drawn as {drawn:?}, shown in the legend as {shown:?}",
                m.0.colour
            );
        }
    }
    let types = |horizontal: bool| -> Vec<bool> {
        groups
            .iter()
            .filter(|(h, _)| *h == horizontal)
            .filter_map(|(_, g)| axis_is_log(g))
            .collect()
    };
    (types(true), types(false))
}

#[test]
fn figure_tick_labels_legends_text_and_axes_are_sound() {
    let dir = scratch("mechanics");
    ok(&graspbench(&[
        "reproduce",
        "--quick",
        "--out",
        dir.to_str().unwrap(),
    ]));
    let figures = dir.join("paper-figures");
    for name in FIGURES {
        let (x, y) = check_figure(&figures.join(format!("{name}.svg")), true);
        // The panels of one figure share each axis's type (the build-cost panels plot three
        // quantities, but each still on the same type).
        for (axis, types) in [("x", &x), ("y", &y)] {
            // linearized-cones: a percentage (linear) beside error and time (log) is intended.
            if name == "linearized-cones" && axis == "y" {
                continue;
            }
            assert!(
                types.windows(2).all(|w| w[0] == w[1]),
                "{name}: the panels' {axis} axes mix linear and log: {types:?}"
            );
        }
        // Facet counts and query times span decades: log axes.
        if name == "hierarchy-query-time" || name == "time-to-accuracy" {
            // (Labels of two panels in one row may read as one axis of neither type.)
            assert!(x.iter().all(|l| *l), "{name}: x {x:?}");
        }
    }
    // The README says each claim's measurement once and lists each build once.
    let readme = std::fs::read_to_string(figures.join("README.md")).unwrap();
    let measured: Vec<&str> = readme
        .lines()
        .filter(|l| l.starts_with("**Measured** (") && !l.contains("see figure"))
        .collect();
    let mut unique = measured.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), measured.len(), "{readme}");
    let rows: Vec<&str> = readme
        .lines()
        .filter(|l| l.starts_with("| normal-") || l.starts_with("| weighted-"))
        .collect();
    let mut unique = rows.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), rows.len(), "duplicate build rows: {readme}");
    for section in ["### 4.", "### 6."] {
        let body = readme.split(section).nth(1).unwrap_or("");
        let body = body.split("\n### ").next().unwrap_or("");
        assert!(
            body.contains("**Measured in this figure.**"),
            "{section} has no measurement: {body}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn draw_at_centimetre_scale_labels_round_ticks_and_the_object() {
    let dir = scratch("draw-cm");
    let svg = dir.join("cup.svg");
    let stdout = ok(&graspbench(&[
        "draw",
        "--grasp",
        "datasets/examples/cup-cm.json",
        "--wrench",
        "0,0,9.81,0,0,0",
        "--out",
        svg.to_str().unwrap(),
    ]));
    assert!(stdout.contains("5 contacts"), "{stdout}");
    check_figure(&svg, false);
    let text = std::fs::read_to_string(&svg).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let texts = text_boxes(&doc);
    assert!(
        texts.iter().any(|t| t.text == "0"),
        "no zero tick: {:?}",
        texts.iter().map(|t| &t.text).collect::<Vec<_>>()
    );
    // Contacts never take the resultant's black: every contact dot has a colour of its own.
    let dots: Vec<MarkerShape> = marker_shapes(&doc)
        .into_iter()
        .filter(|m| m.kind == "circle")
        .collect();
    assert_eq!(dots.len(), 15, "five contacts in three views: {dots:?}");
    assert!(dots.iter().all(|d| d.colour != "#000000"), "{dots:?}");
    let colours: std::collections::BTreeSet<&str> =
        dots.iter().map(|d| d.colour.as_str()).collect();
    assert_eq!(colours.len(), 5, "{colours:?}");
    // The cylinder's outline: a polyline of many points in every view (the top view a circle).
    let outlines = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some("#6E6E6E"))
        .count();
    assert_eq!(outlines, 3, "the object drawn in three views");
    // A grasp of seven contacts (the palette has six colours besides black): still no black dot.
    let svg7 = dir.join("seven.svg");
    ok(&graspbench(&[
        "draw",
        "--grasp",
        "datasets/grasps/frictionless-seven.json",
        "--out",
        svg7.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&svg7).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    assert!(
        marker_shapes(&doc)
            .iter()
            .filter(|m| m.kind == "circle")
            .all(|d| d.colour != "#000000")
    );
    check_figure(&svg7, false);
    let _ = std::fs::remove_dir_all(&dir);
}

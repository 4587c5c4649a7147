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

//! `bench` end to end: its raw rows are a sweep's `rows.csv` records, checked against the
//! reference and `verify` they carry; its JSON summary agrees with those rows.

use std::process::Command;

/// The leading columns of a sweep's `rows.csv` (README, "Results folders").
const ROWS_HEAD: &str =
    "task,dataset,grasp,contacts,magnitude,run,solver,mode,query_kind,query,step,status";

/// `graspbench bench ARGS --format json --raw RAW`, which must succeed: its stderr and its JSON
/// summary.
fn bench(args: &[&str], raw: &std::path::Path) -> (String, serde_json::Value) {
    let out = Command::new(env!("CARGO_BIN_EXE_graspbench"))
        .arg("bench")
        .args(args)
        .args(["--format", "json", "--raw", raw.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    (stderr, serde_json::from_slice(&out.stdout).unwrap())
}

#[test]
fn raw_rows_are_sweep_rows_and_agree_with_the_summary() {
    let dir = std::env::temp_dir().join(format!("graspbench-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let raw = dir.join("rows.csv");
    let (_, summary) = bench(
        &[
            "--contacts",
            "4",
            "--grasps",
            "2",
            "--wrenches",
            "5",
            "--solvers",
            "socp,ray-shooting",
        ],
        &raw,
    );

    let text = std::fs::read_to_string(&raw).unwrap();
    assert!(
        text.starts_with(ROWS_HEAD),
        "{}",
        text.lines().next().unwrap()
    );
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let head = reader.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    // 2 grasps × 5 wrenches × 2 solvers, the task being the grasp.
    assert_eq!(rows.len(), 20);
    for solver in ["socp", "ray-shooting"] {
        let mine: Vec<&csv::StringRecord> = rows
            .iter()
            .filter(|r| &r[col("solver")] == solver)
            .collect();
        assert_eq!(mine.len(), 10);
        let solved = mine
            .iter()
            .filter(|r| &r[col("status")] == "solved")
            .count();
        let s = summary["solvers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["solver"] == solver)
            .unwrap();
        assert_eq!(s["cases"], 10);
        assert_eq!(s["statuses"]["solved"].as_u64().unwrap_or(0), solved as u64);
        for r in &mine {
            assert_eq!(&r[col("dataset")], "bench");
            assert_eq!(&r[col("mode")], "cold");
            assert_eq!(&r[col("query_kind")], "directions");
            assert!(["0", "1"].contains(&&r[col("task")]));
            if &r[col("status")] != "solved" {
                continue;
            }
            // The row's σ is within the solvers' default accuracy (relative gap 1e-6 for ray
            // shooting, 1e-8 for the SOCP) of σ*, with a factor 10 of room; its forces balance.
            let num = |c: &str| r[col(c)].parse::<f64>().unwrap();
            let (sigma, star) = (num("sigma"), num("reference"));
            assert!((sigma - star).abs() <= 1e-5 * star, "{sigma} vs σ* {star}");
            assert!((num("rel_error") - (sigma - star).abs() / star).abs() <= 1e-12);
            assert!(num("residual") < 1e-8, "{}", num("residual"));
        }
    }
}

/// The latency tail (p99.9, maximum), the paper-era ray shooting as a column of its own, and a
/// sampled reference: σ* on every third query only, said in the summary, the other rows without it.
#[test]
fn tail_columns_paper_variant_and_sampled_reference() {
    let dir = std::env::temp_dir().join(format!("graspbench-bench-tail-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let raw = dir.join("rows.csv");
    let (stderr, summary) = bench(
        &[
            "--grasps",
            "2",
            "--wrenches",
            "15",
            "--solvers",
            "ray-shooting,ray-shooting-paper",
            "--reference-every",
            "3",
        ],
        &raw,
    );
    // No progress bar when stderr is not a terminal.
    assert!(stderr.is_empty(), "{stderr}");
    assert_eq!(summary["reference"]["every"], 3);
    assert_eq!(summary["reference"]["judged"], 10);

    let text = std::fs::read_to_string(&raw).unwrap();
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let head = reader.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 60);
    for solver in ["ray-shooting", "ray-shooting-paper"] {
        let s = summary["solvers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["solver"] == solver)
            .unwrap_or_else(|| panic!("no {solver} column"));
        let num = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{solver}: {k}"));
        assert!(
            num("median_iterations") <= num("p999_iterations")
                && num("p999_iterations") <= num("most_iterations"),
            "{s}"
        );
        let most = mine_iterations(&rows, &col, solver);
        assert_eq!(num("most_iterations"), most, "{solver}");
        assert!(
            num("median_us") <= num("p99_us")
                && num("p99_us") <= num("p999_us")
                && num("p999_us") <= num("max_us"),
            "{s}"
        );
        let mine: Vec<&csv::StringRecord> = rows
            .iter()
            .filter(|r| &r[col("solver")] == solver)
            .collect();
        // The maximum is the slowest raw row (both are the same elapsed time, in µs).
        let slowest = mine
            .iter()
            .map(|r| r[col("time_us")].parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        assert!(
            (slowest - num("max_us")).abs() <= 1e-3 + 1e-9 * slowest,
            "{slowest} vs {s}"
        );
        let judged = mine
            .iter()
            .filter(|r| &r[col("reference_status")] != "skipped")
            .count();
        assert_eq!(judged, 10, "{solver}");
        for r in &mine {
            if &r[col("reference_status")] == "skipped" {
                assert!(r[col("reference")].is_empty());
                continue;
            }
            // Both variants stop at a certified gap of 1e-6: σ within it of the SOCP's σ*.
            assert_eq!(&r[col("status")], "solved", "{solver}");
            let v = |c: &str| r[col(c)].parse::<f64>().unwrap();
            let (sigma, star) = (v("sigma"), v("reference"));
            assert!(
                (sigma - star).abs() <= 1e-5 * star,
                "{solver}: {sigma} vs σ* {star}"
            );
        }
    }
}

/// The most iterations of `solver`'s raw rows.
fn mine_iterations(rows: &[csv::StringRecord], col: &dyn Fn(&str) -> usize, solver: &str) -> f64 {
    rows.iter()
        .filter(|r| &r[col("solver")] == solver)
        .map(|r| r[col("iterations")].parse::<f64>().unwrap())
        .fold(0.0, f64::max)
}

/// `--order blocked` times the same calls as the default interleaving, in another order: the raw
/// rows are the same answers (σ, status, iterations per solver and query), the calls of a grasp
/// come solver by solver (the first solver rotating from grasp to grasp), and the summary says
/// which order ran. `--repeat` keeps the answers too.
#[test]
fn blocked_order_and_repeats_give_the_same_answers() {
    let dir = std::env::temp_dir().join(format!("graspbench-order-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |order: &str, repeat: &str| {
        let raw = dir.join(format!("{order}-{repeat}.csv"));
        let (_, summary) = bench(
            &[
                "--contacts",
                "3",
                "--grasps",
                "3",
                "--wrenches",
                "4",
                "--solvers",
                "ray-shooting,hierarchy,lp-outer",
                "--epsilon",
                "0.3",
                "--order",
                order,
                "--repeat",
                repeat,
            ],
            &raw,
        );
        assert_eq!(summary["order"], order);
        assert_eq!(summary["repeat"].to_string(), repeat);
        let text = std::fs::read_to_string(&raw).unwrap();
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let head = reader.headers().unwrap().clone();
        let col = |name: &str| head.iter().position(|h| h == name).unwrap();
        reader
            .records()
            .map(|r| {
                let r = r.unwrap();
                [
                    r[col("task")].to_string(),
                    r[col("query")].to_string(),
                    r[col("solver")].to_string(),
                    r[col("status")].to_string(),
                    r[col("sigma")].to_string(),
                    r[col("iterations")].to_string(),
                ]
            })
            .collect::<Vec<_>>()
    };
    let interleaved = run("interleaved", "1");
    let blocked = run("blocked", "1");
    // Repeated calls answer as one call does.
    assert_eq!(run("blocked", "3"), blocked, "--repeat changed an answer");
    assert_eq!(interleaved.len(), 3 * 4 * 3);
    // Interleaved: query by query, every solver on each.
    for (i, row) in interleaved.iter().enumerate() {
        assert_eq!(row[1], ((i / 3) % 4).to_string(), "{row:?}");
    }
    // Blocked: per grasp, three blocks of its four queries, one solver each, the first solver
    // rotating with the grasp.
    let solvers = ["ray-shooting", "hierarchy", "lp-outer"];
    for (i, row) in blocked.iter().enumerate() {
        let (grasp, block, query) = (i / 12, (i % 12) / 4, i % 4);
        assert_eq!(row[0], grasp.to_string(), "{row:?}");
        assert_eq!(row[1], query.to_string(), "{row:?}");
        assert_eq!(row[2], solvers[(grasp + block) % 3], "{row:?}");
    }
    let mut a = interleaved.clone();
    let mut b = blocked.clone();
    a.sort();
    b.sort();
    assert_eq!(a, b, "the order of the calls changed an answer");
    std::fs::remove_dir_all(&dir).ok();
}

/// `--refine` chooses the hierarchy's refinement path: every path solves every query inside the
/// SOCP reference's certified bounds (the reference judges each answer), the paths differ in the
/// work they do (the pivots and a Newton start are counted differently), and the flag given to a
/// run without the hierarchy is a one-line warning, not an error.
#[test]
fn refine_flag_chooses_the_path_and_every_path_is_certified() {
    let dir = std::env::temp_dir().join(format!("graspbench-refine-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |refine: &str| {
        let raw = dir.join(format!("{refine}.csv"));
        let (_, summary) = bench(
            &[
                "--contacts",
                "4",
                "--grasps",
                "2",
                "--wrenches",
                "12",
                "--magnitude",
                "normal-max",
                "--tolerance",
                "1e-6",
                "--solvers",
                "hierarchy",
                "--refine",
                refine,
            ],
            &raw,
        );
        assert_eq!(
            summary["reference"]["disagreements"], 0,
            "{refine}: {summary}"
        );
        assert_eq!(summary["reference"]["failures"], 0, "{refine}: {summary}");
        let h = &summary["solvers"][0];
        assert_eq!(h["solved"], h["cases"], "{refine}: {h}");
        assert_eq!(h["cases"], 24, "{refine}: {h}");
        let text = std::fs::read_to_string(&raw).unwrap();
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let head = reader.headers().unwrap().clone();
        let col = head.iter().position(|h| h == "iterations").unwrap();
        reader
            .records()
            .map(|r| r.unwrap()[col].to_string())
            .collect::<Vec<_>>()
    };
    let pivots = run("pivots");
    let model = run("newton-model");
    let facet = run("newton-facet");
    assert_ne!(pivots, model, "--refine did not change the path");
    assert_ne!(pivots, facet, "--refine did not change the path");

    let out = Command::new(env!("CARGO_BIN_EXE_graspbench"))
        .args([
            "bench",
            "--grasps",
            "1",
            "--wrenches",
            "2",
            "--solvers",
            "socp",
        ])
        .args(["--refine", "pivots", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--refine applies to the hierarchy only, not to socp: ignored"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

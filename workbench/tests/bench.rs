//! `bench` end to end: its raw rows are a sweep's `rows.csv` records, checked against the
//! reference and `verify` they carry; its JSON summary agrees with those rows.

use std::process::Command;

/// The leading columns of a sweep's `rows.csv` (README, "Results folders").
const ROWS_HEAD: &str =
    "task,dataset,grasp,contacts,magnitude,run,solver,mode,query_kind,query,step,status";

#[test]
fn raw_rows_are_sweep_rows_and_agree_with_the_summary() {
    let dir = std::env::temp_dir().join(format!("graspbench-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let raw = dir.join("rows.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_graspbench"))
        .args([
            "bench",
            "--contacts",
            "4",
            "--grasps",
            "2",
            "--wrenches",
            "5",
            "--solvers",
            "socp,ray-shooting",
            "--format",
            "json",
            "--raw",
            raw.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();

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

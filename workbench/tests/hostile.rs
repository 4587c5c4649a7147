//! Hostile sweep configurations and the binary's last line of defence (issue 16): every size a
//! config can give is checked against a stated limit before anything is allocated from it, every
//! error is one line even when it quotes a newline from the input, and a panic is one line with a
//! non-zero exit even with `RUST_BACKTRACE=1`.

use std::path::PathBuf;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn graspbench(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_graspbench"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("graspbench runs")
}

fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("graspbench-hostile-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One line on stderr, a failure exit, no panic, every needle present.
fn one_line_failure(out: &Output, needles: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "expected failure: {stderr}");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "not one line: {stderr}"
    );
    for n in needles {
        assert!(stderr.contains(n), "'{n}' not in: {stderr}");
    }
    stderr
}

const BASE: &str = r#"
name = "hostile"
magnitudes = ["normal-sum"]

[[datasets]]
name = "spheres"
generate = { seed = 3, family = { contacts = [3, 3], count = 1 }, queries = { directions = 2 } }

[[runs]]
solver = "ray-shooting"
"#;

fn sweep(test: &str, config: &str) -> (Output, PathBuf) {
    let dir = scratch(test);
    let path = dir.join("sweep.toml");
    std::fs::write(&path, config).unwrap();
    let out_dir = dir.join("out");
    let start = Instant::now();
    let out = graspbench(
        &[
            "sweep",
            path.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--threads",
            "1",
        ],
        &[],
    );
    // A refused size is refused before any work: no allocation, no hang.
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "{test}: took {:?}",
        start.elapsed()
    );
    (out, out_dir)
}

#[test]
fn every_size_in_a_sweep_config_is_checked_against_its_limit_before_any_work() {
    let cases: Vec<(String, &str)> = vec![
        (
            format!("{BASE}\n[traces]\nqueries = 1\nbudget_steps = 1000000000\n"),
            "traces.budget_steps",
        ),
        (
            format!("{BASE}\n[traces]\nqueries = 1000000000000\n"),
            "traces.queries",
        ),
        (
            BASE.replace("count = 1 }", "count = 1000000000000 }"),
            "count",
        ),
        (
            BASE.replace("count = 1 }", "count = 1, max_draws = 1000000000000 }"),
            "max_draws",
        ),
        (
            BASE.replace("directions = 2", "directions = 1000000000000"),
            "directions",
        ),
        (
            BASE.replace("directions = 2", "tasks = 1000000000000"),
            "tasks",
        ),
        (
            BASE.replace(
                "directions = 2",
                "trajectories = 1, trajectory_length = 1000000000000",
            ),
            "trajectory_length",
        ),
        (
            BASE.replace("directions = 2", "trajectories = 1000000000000"),
            "trajectories",
        ),
    ];
    for (i, (config, field)) in cases.iter().enumerate() {
        let (out, out_dir) = sweep(&format!("size{i}"), config);
        let text = one_line_failure(&out, &[field, "at most"]);
        assert!(
            !out_dir.exists(),
            "{field}: a results folder was left behind ({text})"
        );
    }
}

#[test]
fn a_newline_quoted_from_a_config_stays_on_one_line() {
    let cases = [
        BASE.replace("solver = \"ray-shooting\"", "solver = \"so\\ncp\""),
        BASE.replace(
            "solver = \"ray-shooting\"",
            "solver = \"ray-shooting\"\nsettings = { \"toler\\nance\" = 1 }",
        ),
        BASE.replace("name = \"spheres\"", "name = \"sph\\neres\"\n\"x\\ny\" = 1"),
        BASE.replace(
            "magnitudes = [\"normal-sum\"]",
            "magnitudes = [\"normal\\nsum\"]",
        ),
        BASE.replace(
            "name = \"hostile\"",
            "name = \"hostile\"\nbaseline = \"a\\nb\"",
        ),
    ];
    for (i, config) in cases.iter().enumerate() {
        let (out, _) = sweep(&format!("newline{i}"), config);
        one_line_failure(&out, &[]);
    }
}

#[test]
fn a_panic_is_one_line_and_a_failure_even_with_a_backtrace_requested() {
    let out = graspbench(
        &["solve", "--grasp", "x.json", "--wrench", "0,0,1,0,0,0"],
        &[
            ("RUST_BACKTRACE", "1"),
            ("GRASPBENCH_TEST_PANIC", "line one\nline two"),
        ],
    );
    let stderr = one_line_failure(&out, &["internal error", "line one\\nline two"]);
    assert!(!stderr.contains("stack backtrace"), "{stderr}");
    assert_eq!(out.status.code(), Some(101), "{stderr}");
}

#[test]
fn an_out_of_range_wrench_error_shows_what_was_typed() {
    let dir = scratch("wrench");
    let grasp = dir.join("pinch.json");
    std::fs::write(
        &grasp,
        r#"{"contacts": [{"position": [-1,0,0], "normal": [1,0,0], "mu": 0.5, "mu_spin": 0.02},
                         {"position": [1,0,0], "normal": [-1,0,0], "mu": 0.5, "mu_spin": 0.02}]}"#,
    )
    .unwrap();
    for solver in ["socp", "ray-shooting", "lp-inner", "lp-outer", "hierarchy"] {
        let out = graspbench(
            &[
                "solve",
                "--grasp",
                grasp.to_str().unwrap(),
                "--wrench",
                "0,0,1e-300,0,0,0",
                "--solver",
                solver,
            ],
            &[],
        );
        let text = one_line_failure(&out, &["1e-300", "out of range"]);
        assert!(!text.contains("inf"), "{text}");
    }
}

#[test]
fn a_byte_order_mark_and_the_descent_locator_are_accepted_as_documented() {
    let config = format!(
        "\u{feff}{}",
        BASE.replace(
            "solver = \"ray-shooting\"",
            "solver = \"hierarchy\"\nsettings = { locator = \"descent\" }"
        )
    );
    let (out, out_dir) = sweep("bom", &config);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out_dir.join("rows.csv").exists());
}

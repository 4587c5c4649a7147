//! The command line end to end: closed-form answers, JSON fields, and every kind of bad input
//! giving a non-zero exit and one line on stderr that names the problem.

use std::path::PathBuf;
use std::process::{Command, Output};

mod common;
use common::fails_with;

fn graspbench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_graspbench"))
        .args(args)
        .output()
        .expect("graspbench runs")
}

/// A file with `contents` in a fresh per-test directory.
fn file(test: &str, contents: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("graspbench-cli-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("grasp.json");
    std::fs::write(&path, contents).unwrap();
    path
}

fn example() -> String {
    concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../datasets/examples/two-finger.json"
    )
    .to_string()
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}, stderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

const CLOSED_FORMS: [(&str, &str, f64); 12] = [
    ("0,0,1,0,0,0", "normal-sum", 2.0),
    ("0,0,1,0,0,0", "normal-max", 1.0),
    ("0,0,1,0,0,0", "weighted-sum", 2.236_067_977_499_79),
    ("0,0,1,0,0,0", "weighted-max", 1.118_033_988_749_895),
    ("0,0,0,1,0,0", "normal-sum", 50.0),
    ("0,0,0,1,0,0", "normal-max", 25.0),
    ("0,0,0,1,0,0", "weighted-sum", 55.901_699_437_494_74),
    ("0,0,0,1,0,0", "weighted-max", 27.950_849_718_747_37),
    ("1,0,0,0,0,0", "normal-sum", 1.0),
    ("1,0,0,0,0,0", "normal-max", 1.0),
    ("1,0,0,0,0,0", "weighted-sum", 1.0),
    ("1,0,0,0,0,0", "weighted-max", 1.0),
];

#[test]
fn closed_forms_through_the_cli() {
    let grasp = example();
    for (wrench, magnitude, expected) in CLOSED_FORMS {
        let out = graspbench(&[
            "solve",
            "--grasp",
            &grasp,
            "--wrench",
            wrench,
            "--magnitude",
            magnitude,
            "--tolerance",
            "1e-10",
            "--format",
            "json",
        ]);
        let v = json(&out);
        assert_eq!(v["status"], "solved");
        let sigma = v["sigma"].as_f64().unwrap();
        assert!(
            (sigma - expected).abs() <= 1e-8 * expected,
            "{magnitude} {wrench}: {sigma}"
        );
        for key in ["lower_bound", "upper_bound", "iterations", "time_us"] {
            assert!(v.get(key).is_some(), "missing {key}");
        }
        let contacts = v["contacts"].as_array().unwrap();
        assert_eq!(contacts.len(), 2);
        for c in contacts {
            assert_eq!(c["force"].as_array().unwrap().len(), 3);
            assert!(c["spin"].is_f64() && c["normal_force"].is_f64());
        }
    }
}

#[test]
fn negative_components_parse_as_typed() {
    let grasp = example();
    // Torque −1 about x: the spins change sign, σ stays 50.
    let v = json(&graspbench(&[
        "solve",
        "--grasp",
        &grasp,
        "--wrench",
        "0,0,0,-1,0,0",
        "--format",
        "json",
    ]));
    assert!((v["sigma"].as_f64().unwrap() - 50.0).abs() < 1e-6);
    let spin0 = v["contacts"][0]["spin"].as_f64().unwrap();
    assert!((spin0 - -0.5).abs() < 1e-6, "{spin0}");
    let v = json(&graspbench(&[
        "solve",
        "--grasp",
        &grasp,
        "--wrench=-1,0,0,0,0,0",
        "--format",
        "json",
    ]));
    assert!((v["sigma"].as_f64().unwrap() - 1.0).abs() < 1e-6);
    // Text output works too and shows the table.
    let out = graspbench(&["solve", "--grasp", &grasp, "--wrench", "-1,0,0,0,0,0"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("status solved") && text.contains("normal_force"),
        "{text}"
    );
}

#[test]
fn infeasible_wrench_is_a_status_not_an_error() {
    let hard = file(
        "infeasible",
        r#"{"contacts": [
            {"position": [-1, 0, 0], "normal": [1, 0, 0], "mu": 0.5},
            {"position": [1, 0, 0], "normal": [-1, 0, 0], "mu": 0.5}]}"#,
    );
    let v = json(&graspbench(&[
        "solve",
        "--grasp",
        hard.to_str().unwrap(),
        "--wrench",
        "0,0,0,1,0,0",
        "--format",
        "json",
    ]));
    assert_eq!(v["status"], "infeasible");
    assert!(v["sigma"].is_null());
    let u: Vec<f64> = v["certificate"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(u[3] > 0.0, "uᵀd > 0 for d = e_τx: {u:?}");
}

#[test]
fn bad_grasp_files() {
    let cases: [(&str, &str, &[&str]); 10] = [
        (
            "truncated",
            r#"{"contacts": [{"position": [0,0,0], "normal""#,
            &["malformed grasp JSON", "EOF"],
        ),
        (
            "malformed",
            r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0], "mu": 0.5,}]}"#,
            &["malformed grasp JSON"],
        ),
        (
            "unknown",
            r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0], "mu": 0.5, "friction": 1}]}"#,
            &["unknown field `friction`"],
        ),
        (
            "nan",
            r#"{"contacts": [{"position": [NaN,0,0], "normal": [1,0,0], "mu": 0.5}]}"#,
            &["malformed grasp JSON"],
        ),
        (
            "inf",
            r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0], "mu": 1e999}]}"#,
            &["malformed grasp JSON", "out of range"],
        ),
        (
            "zero-normal",
            r#"{"contacts": [{"position": [0,0,0], "normal": [0,0,0], "mu": 0.5}]}"#,
            &["contacts[0].normal is zero"],
        ),
        (
            "negative-mu",
            r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0], "mu": 0.5}, {"position": [1,0,0], "normal": [-1,0,0], "mu": -0.2}]}"#,
            &["contacts[1].mu is negative"],
        ),
        (
            "spin-without-friction",
            r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0], "mu": 0, "mu_spin": 0.01}]}"#,
            &["contacts[0]", "mu_spin", "mu = 0"],
        ),
        ("no-contacts", r#"{"contacts": []}"#, &["no contacts"]),
        (
            "missing-mu",
            r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0]}]}"#,
            &["missing field `mu`"],
        ),
    ];
    for (name, contents, needles) in cases {
        let path = file(name, contents);
        let out = graspbench(&[
            "solve",
            "--grasp",
            path.to_str().unwrap(),
            "--wrench",
            "0,0,1,0,0,0",
        ]);
        fails_with(&out, needles);
        // The message names the file.
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("grasp.json"),
            "{name}"
        );
    }
    let out = graspbench(&[
        "solve",
        "--grasp",
        "/nonexistent/grasp.json",
        "--wrench",
        "0,0,1,0,0,0",
    ]);
    fails_with(&out, &["cannot read grasp file", "/nonexistent/grasp.json"]);
}

#[test]
fn bad_wrenches_and_flags() {
    let grasp = example();
    let cases: [(&[&str], &[&str]); 8] = [
        (&["--wrench", "1,2,3,4,5"], &["--wrench", "expected 6"]),
        (&["--wrench", "1,2,3,4,5,6,7"], &["--wrench", "expected 6"]),
        (
            &["--wrench", "1,2,x,4,5,6"],
            &["--wrench", "component 3", "not a number"],
        ),
        (
            &["--wrench", "nan,0,0,0,0,0"],
            &["--wrench", "component 1", "not finite"],
        ),
        (
            &["--wrench", "0,0,0,inf,0,0"],
            &["--wrench", "component 4", "not finite"],
        ),
        (
            &["--wrench", "0,0,1,0,0,0", "--magnitude", "normal"],
            &["--magnitude", "unknown magnitude"],
        ),
        (
            &["--wrench", "0,0,1,0,0,0", "--solver", "magic"],
            &["--solver", "unknown solver"],
        ),
        (
            &["--wrench", "0,0,1,0,0,0", "--tolerance", "-1"],
            &["--tolerance", "not a positive number"],
        ),
    ];
    for (extra, needles) in cases {
        let mut args = vec!["solve", "--grasp", grasp.as_str()];
        args.extend_from_slice(extra);
        fails_with(&graspbench(&args), needles);
    }
    fails_with(&graspbench(&["solve", "--grasp", &grasp]), &["--wrench"]);
}

#[test]
fn bench_reports_every_field() {
    let out = graspbench(&[
        "bench",
        "--contacts",
        "3",
        "--grasps",
        "2",
        "--wrenches",
        "5",
        "--solvers",
        "socp",
        "--format",
        "json",
        "--seed",
        "4",
    ]);
    let v = json(&out);
    let solvers = v["solvers"].as_array().unwrap();
    assert_eq!(solvers.len(), 1);
    let s = &solvers[0];
    for key in [
        "solver",
        "median_us",
        "p90_us",
        "p99_us",
        "prepare_median_ms",
        "solved",
        "cases",
        "median_rel_error",
        "max_rel_error",
        "max_residual",
        "max_cone_violation",
        "ratio_to_first",
    ] {
        assert!(s.get(key).is_some(), "missing {key}");
    }
    assert_eq!(s["cases"], 10);
    assert_eq!(s["solved"], 10);
    assert_eq!(s["ratio_to_first"], 1.0);
    assert!(s["median_rel_error"].as_f64().unwrap() < 1e-6);
    assert!(v["rejected_draws"].is_u64());
    fails_with(
        &graspbench(&["bench", "--solvers", "socp,nope"]),
        &["--solvers", "unknown solver"],
    );
    fails_with(
        &graspbench(&["bench", "--mu", "0.8,0.4"]),
        &["--mu", "LO ≤ HI"],
    );
}

// Issue 19 §1–2: what a status promises, and certificates a person can read.

/// Three contacts from a generated sphere grasp with large spin friction (μ_s ≈ 3/4 of the radius).
const LARGE_SPIN: &str = r#"{"name": "large spin", "contacts": [
  {"position": [0.8863, 0.3111, 0.3430], "normal": [-0.8863, -0.3111, -0.3430], "mu": 0.6, "mu_spin": 0.7},
  {"position": [-0.2051, -0.8676, -0.4531], "normal": [0.2051, 0.8676, 0.4531], "mu": 0.65, "mu_spin": 0.6},
  {"position": [-0.5, 0.6, -0.6245], "normal": [0.5, -0.6, 0.6245], "mu": 0.5, "mu_spin": 0.75}
]}"#;

fn solve_json(grasp: &str, wrench: &str, solver: &str, magnitude: &str) -> serde_json::Value {
    json(&graspbench(&[
        "solve",
        "--grasp",
        grasp,
        "--wrench",
        wrench,
        "--solver",
        solver,
        "--magnitude",
        magnitude,
        "--format",
        "json",
    ]))
}

#[test]
fn solved_is_within_the_stated_accuracy_of_the_reference() {
    let grasp = file("status-spin", LARGE_SPIN);
    let grasp = grasp.to_str().unwrap();
    let mut approximate = 0;
    for wrench in ["0,0,1,0,0,0", "0.3,-0.5,0.2,0.1,0.4,-0.2", "1,0,0,0,0.5,0"] {
        for magnitude in ["normal-sum", "normal-max", "weighted-sum"] {
            let reference = solve_json(grasp, wrench, "socp", magnitude);
            assert_eq!(reference["status"], "solved");
            let star = reference["sigma"].as_f64().unwrap();
            for solver in ["lp-inner", "lp-outer", "ray-shooting"] {
                let v = solve_json(grasp, wrench, solver, magnitude);
                let what = format!("{solver} {magnitude} {wrench}: {v}");
                let sigma = v["sigma"].as_f64().unwrap();
                let accuracy = v["accuracy"].as_f64().expect("the accuracy is reported");
                if let Some(lo) = v["lower_bound"].as_f64() {
                    assert!(
                        sigma >= lo * (1.0 - 1e-12),
                        "{what}: σ below its lower bound"
                    );
                }
                match v["status"].as_str().unwrap() {
                    "solved" => assert!((sigma - star).abs() <= (accuracy + 1e-7) * star, "{what}"),
                    "approximate" => {
                        approximate += 1;
                        let up = v["upper_bound"].as_f64().unwrap();
                        assert!(v["lower_bound"].as_f64().unwrap() <= star * (1.0 + 1e-7));
                        assert!(up >= star * (1.0 - 1e-7), "{what}");
                    }
                    "relaxed" => {
                        assert!(v["upper_bound"].is_null(), "{what}");
                        assert!(sigma <= star * (1.0 + 1e-7), "{what}");
                        assert!(
                            v["verification"]["cone_violation"].as_f64().unwrap() > accuracy,
                            "{what}"
                        );
                    }
                    other => panic!("{what}: {other}"),
                }
            }
        }
    }
    assert!(approximate > 0);
    // The text names what the status means.
    let out = graspbench(&[
        "solve",
        "--grasp",
        grasp,
        "--wrench",
        "0,0,1,0,0,0",
        "--solver",
        "lp-inner",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("status approximate") && text.contains("certified in the bounds"),
        "{text}"
    );
}

#[test]
fn infeasible_certificates_are_unit_and_name_the_closest_contact() {
    let pinch = file(
        "status-pinch",
        r#"{"contacts": [
          {"position": [-1, 0, 0], "normal": [1, 0, 0], "mu": 0.5},
          {"position": [1, 0, 0], "normal": [-1, 0, 0], "mu": 0.5}
        ]}"#,
    );
    let pinch = pinch.to_str().unwrap();
    for solver in ["socp", "ray-shooting", "lp-inner", "lp-outer"] {
        let v = solve_json(pinch, "0.2,0.1,0,1,0.3,0", solver, "normal-sum");
        assert_eq!(v["status"], "infeasible", "{solver}: {v}");
        let u: Vec<f64> = v["certificate"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        // Unique here: the pinch cannot twist about its own axis.
        let expected = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        for (a, b) in u.iter().zip(expected) {
            assert!((a - b).abs() <= 1e-6, "{solver}: {u:?}");
        }
        let closest = &v["closest_contact"];
        assert!(closest["contact"].as_u64().unwrap() < 2, "{solver}: {v}");
        assert!(
            closest["reach"].as_f64().unwrap().abs() <= 1e-6,
            "{solver}: {v}"
        );
    }
    let out = graspbench(&["solve", "--grasp", pinch, "--wrench", "0,0,0,1,0,0"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("unit length") && text.contains("closest contact"),
        "{text}"
    );
}

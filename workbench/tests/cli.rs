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

fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("graspbench-cli-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr_of(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// `graspbench … | head`: the reader goes away before (or while) the program writes. Every
/// command ends quietly: nothing on stderr, exit 0 (it finished first) or 141 (the closed-pipe
/// code, `main::CLOSED_PIPE_EXIT`), never the 101 of a panic. Repeated, since the race between
/// the write and the close decides which path a run takes.
#[test]
fn a_closed_stdout_ends_every_command_quietly() {
    use std::process::Stdio;
    let grasp = example();
    let dir = scratch("pipe");
    let hier = dir.join("h.gfh");
    let out = graspbench(&["build", "--grasp", &grasp, "--out", hier.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr_of(&out));
    let data = dir.join("d.json");
    let commands: Vec<Vec<&str>> = vec![
        vec![
            "solve",
            "--grasp",
            &grasp,
            "--wrench",
            "0,0,1,0,0,0",
            "--format",
            "json",
        ],
        vec!["solve", "--grasp", &grasp, "--wrench", "0,0,0,1,0,0"],
        vec!["inspect", hier.to_str().unwrap(), "--format", "json"],
        vec!["generate", "--out", data.to_str().unwrap(), "--count", "1"],
        vec!["--help"],
    ];
    let mut closed = 0;
    for round in 0..12 {
        for args in &commands {
            let mut child = Command::new(env!("CARGO_BIN_EXE_graspbench"))
                .args(args)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            // Close the read end at once, or after a moment, as `head` does.
            let stdout = child.stdout.take().unwrap();
            if round % 2 == 1 {
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            drop(stdout);
            let out = child.wait_with_output().unwrap();
            let code = out.status.code();
            assert!(
                code == Some(0) || code == Some(141),
                "{args:?}: exit {:?}, stderr: {}",
                out.status,
                stderr_of(&out)
            );
            assert_eq!(stderr_of(&out), "", "{args:?}");
            closed += usize::from(code == Some(141));
        }
    }
    // The closed-pipe path itself was taken (a reader that closes at once is the usual case).
    assert!(closed > 0, "no run met the closed pipe");
}

/// `inspect` reads back what `build` reported, and what the grasp file names; a hierarchy met
/// with another magnitude, the same contacts reversed, or another grasp is refused by a message
/// saying which.
#[test]
fn inspect_shows_what_a_hierarchy_was_built_for_and_mismatches_say_what_differs() {
    let dir = scratch("inspect");
    let grasp = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../datasets/examples/four-finger-equator.json"
    );
    let text = std::fs::read_to_string(grasp).unwrap();
    let file: serde_json::Value = serde_json::from_str(&text).unwrap();
    let hier = dir.join("h.gfh");
    let hier = hier.to_str().unwrap();
    let built = json(&graspbench(&[
        "build",
        "--grasp",
        grasp,
        "--magnitude",
        "weighted-sum",
        "--epsilon",
        "0.2",
        "--max-facets",
        "5000",
        "--out",
        hier,
        "--format",
        "json",
    ]));
    let v = json(&graspbench(&["inspect", hier, "--format", "json"]));
    assert_eq!(v["grasp"], file["name"]);
    assert_eq!(v["contacts"], file["contacts"].as_array().unwrap().len());
    assert_eq!(v["magnitude"], "weighted-sum");
    assert_eq!(v["epsilon_target"], 0.2);
    assert_eq!(
        v["format_version"],
        grasp_solvers::hierarchy::store::VERSION
    );
    assert_eq!(
        v["file_bytes"].as_u64().unwrap(),
        std::fs::metadata(hier).unwrap().len()
    );
    for key in [
        "facets",
        "facets_created",
        "vertices",
        "insertions",
        "memory_bytes",
    ] {
        assert_eq!(v[key], built[key], "{key}");
    }
    assert_eq!(v["epsilon_reached"], built["worst_gap"]);
    assert_eq!(v["leaves"], built["facets"]);
    assert_eq!(v["stop"], built["stop"]);
    assert_eq!(v["settings"]["max_facets"], 5000);
    assert_eq!(v["settings"]["epsilon"], 0.2);
    if v["stop"] == "target" {
        assert!(v["epsilon_reached"].as_f64().unwrap() <= 0.2);
    }
    // The text form names the same things.
    let out = graspbench(&["inspect", hier]);
    let shown = String::from_utf8_lossy(&out.stdout);
    for needle in [
        file["name"].as_str().unwrap(),
        "weighted-sum",
        "format version",
        "ε target 0.2",
        "5000 facets",
    ] {
        assert!(shown.contains(needle), "'{needle}' not in {shown}");
    }

    // The same contacts in reverse order, another magnitude, another grasp.
    let mut reversed = file.clone();
    reversed["contacts"].as_array_mut().unwrap().reverse();
    let reversed_path = dir.join("reversed.json");
    std::fs::write(&reversed_path, reversed.to_string()).unwrap();
    let reversed_path = reversed_path.to_str().unwrap();
    let solve = |grasp: &str, magnitude: &str| {
        graspbench(&[
            "solve",
            "--grasp",
            grasp,
            "--solver",
            "hierarchy",
            "--hierarchy",
            hier,
            "--magnitude",
            magnitude,
            "--wrench",
            "0,0,1,0,0,0",
        ])
    };
    assert!(solve(grasp, "weighted-sum").status.success());
    fails_with(
        &solve(grasp, "normal-sum"),
        &["built for this grasp under weighted-sum, not normal-sum"],
    );
    fails_with(
        &solve(reversed_path, "weighted-sum"),
        &["same contacts in another order", "order"],
    );
    fails_with(
        &solve(reversed_path, "normal-max"),
        &["same contacts in another order and under weighted-sum"],
    );
    fails_with(
        &solve(&example(), "weighted-sum"),
        &["another grasp", "4 contacts", "has 2"],
    );
    // inspect --grasp: the same verdicts, after the file's description.
    let out = graspbench(&["inspect", hier, "--grasp", reversed_path]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr_of(&out).contains("another order"),
        "{}",
        stderr_of(&out)
    );
    assert!(
        graspbench(&["inspect", hier, "--grasp", grasp])
            .status
            .success()
    );
    // Not a hierarchy file: one line.
    fails_with(&graspbench(&["inspect", grasp]), &["not a hierarchy file"]);
}

/// A flag the chosen solver does not read is one warning line on stderr; the run goes on.
#[test]
fn flags_that_do_not_apply_are_warned_about() {
    let grasp = example();
    let dir = scratch("warn");
    let hier = dir.join("h.gfh");
    let hier = hier.to_str().unwrap();
    assert!(
        graspbench(&["build", "--grasp", &grasp, "--out", hier])
            .status
            .success()
    );
    let solve = |extra: &[&str]| {
        let mut args = vec!["solve", "--grasp", &grasp, "--wrench", "0,0,1,0,0,0"];
        args.extend_from_slice(extra);
        graspbench(&args)
    };
    let cases: [(&[&str], &[&str]); 5] = [
        (
            &["--solver", "socp", "--epsilon", "0.1"],
            &["--epsilon", "socp"],
        ),
        (
            &["--solver", "ray-shooting", "--generators", "8"],
            &["--generators", "ray-shooting"],
        ),
        (
            &["--solver", "hierarchy", "--generators", "8"],
            &["--generators", "hierarchy"],
        ),
        (
            &[
                "--solver",
                "hierarchy",
                "--hierarchy",
                hier,
                "--epsilon",
                "0.1",
            ],
            &["--epsilon", "--hierarchy FILE"],
        ),
        (
            &["--solver", "lp-inner", "--epsilon", "0.1"],
            &["--epsilon", "lp-inner"],
        ),
    ];
    for (extra, needles) in cases {
        let out = solve(extra);
        assert!(out.status.success(), "{extra:?}: {}", stderr_of(&out));
        let err = stderr_of(&out);
        assert_eq!(err.lines().count(), 1, "{extra:?}: {err}");
        assert!(
            err.starts_with("graspbench: warning:") && err.contains("ignored"),
            "{err}"
        );
        for n in needles {
            assert!(err.contains(n), "'{n}' not in {err}");
        }
    }
    // Flags that apply: silence.
    for extra in [
        &["--solver", "lp-inner", "--generators", "8"][..],
        &["--solver", "hierarchy", "--epsilon", "0.2"],
        &["--solver", "socp", "--tolerance", "1e-9"],
    ] {
        let out = solve(extra);
        assert!(out.status.success());
        assert_eq!(stderr_of(&out), "", "{extra:?}");
    }
    // bench: a flag none of the listed solvers reads.
    let out = graspbench(&[
        "bench",
        "--grasps",
        "1",
        "--wrenches",
        "1",
        "--solvers",
        "socp,ray-shooting",
        "--generators",
        "8",
    ]);
    assert!(out.status.success(), "{}", stderr_of(&out));
    assert!(stderr_of(&out).contains("--generators applies to lp-inner and lp-outer only"));
}

/// `--help` lists every magnitude and solver name (from the library's own lists), and the
/// build's budgets with their defaults (the library's).
#[test]
fn help_lists_values_and_budgets() {
    let help = |args: &[&str]| {
        let out = graspbench(args);
        assert!(out.status.success());
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    for command in ["solve", "bench", "draw"] {
        let text = help(&[command, "--help"]);
        for m in grasp_solvers::Magnitude::ALL {
            assert!(text.contains(m.name()), "{command}: {} missing", m.name());
        }
        for k in grasp_solvers::SolverKind::ALL {
            assert!(text.contains(k.name()), "{command}: {} missing", k.name());
        }
        assert!(text.contains("possible values"), "{command}");
    }
    let text = help(&["build", "--help"]);
    let d = grasp_solvers::HierarchySettings::default();
    for needle in [
        "--max-facets".to_string(),
        "--max-memory-mib".to_string(),
        "--max-seconds".to_string(),
        "--epsilon".to_string(),
        format!("[default: {}]", d.max_facets),
        format!("[default: {}]", d.max_memory_bytes >> 20),
        format!("[default: {}]", d.max_build_seconds),
        format!("{}", grasp_solvers::HierarchySettings::SUM_EPSILON),
        format!("{}", grasp_solvers::HierarchySettings::MAX_EPSILON),
    ] {
        assert!(text.contains(&needle), "'{needle}' not in build --help");
    }
    // A bad name still says what is expected.
    fails_with(
        &graspbench(&["build", "--grasp", "x", "--out", "y", "--magnitude", "max"]),
        &["--magnitude", "unknown magnitude", "weighted-max"],
    );
}

/// Re-running a sweep into a folder that holds one: refused naming --force and --resume; either
/// then works, and --force starts over (the journal holds each task once).
#[test]
fn a_second_sweep_into_the_same_folder_needs_force_or_resume() {
    let dir = scratch("force");
    let config = dir.join("s.toml");
    std::fs::write(
        &config,
        r#"
name = "again"
magnitudes = ["normal-sum"]

[[datasets]]
name = "spheres"
generate = { seed = 3, family = { contacts = [4, 4], count = 2 }, queries = { directions = 2 } }

[[runs]]
solver = "socp"
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let sweep = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
        ];
        args.extend_from_slice(extra);
        graspbench(&args)
    };
    let first = sweep(&[]);
    assert!(first.status.success(), "{}", stderr_of(&first));
    let rows = std::fs::read_to_string(out.join("rows.csv")).unwrap();
    fails_with(
        &sweep(&[]),
        &["already holds a sweep", "--resume", "--force"],
    );
    std::fs::write(out.join("report.md"), "stale").unwrap();
    let forced = sweep(&["--force"]);
    assert!(forced.status.success(), "{}", stderr_of(&forced));
    assert!(
        !out.join("report.md").exists(),
        "--force left the old report"
    );
    let journal = std::fs::read_to_string(out.join("tasks.csv")).unwrap();
    let tasks = journal.lines().count() - 1;
    assert_eq!(tasks, 2, "{journal}");
    // The same rows again (timings aside: compare the row count and the columns' header).
    let again = std::fs::read_to_string(out.join("rows.csv")).unwrap();
    assert_eq!(again.lines().count(), rows.lines().count());
    assert!(sweep(&["--resume"]).status.success());
    fails_with(&sweep(&["--resume", "--force"]), &["--resume", "--force"]);
    fails_with(
        &graspbench(&["reproduce", "--quick", "--force", "--resume"]),
        &["--force", "--resume"],
    );
}

/// `generate`'s spin friction and torque defaults are fractions of the object's size: a 5 cm
/// sphere gets μ_s of at most 5% of its radius (the 1-unit sphere's 0.05), and the torque bound
/// scales alike; given values are kept. A grasp file that is not force closure is reported.
#[test]
fn generate_defaults_scale_with_size_and_non_closure_is_reported() {
    let dir = scratch("generate");
    let make = |name: &str, extra: &[&str]| -> serde_json::Value {
        let path = dir.join(name);
        let mut args = vec!["generate", "--out", path.to_str().unwrap(), "--count", "3"];
        args.extend_from_slice(extra);
        let out = graspbench(&args);
        assert!(out.status.success(), "{}", stderr_of(&out));
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
    };
    let max_mu_spin = |d: &serde_json::Value| {
        d["grasps"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|g| g["grasp"]["contacts"].as_array().unwrap().clone())
            .map(|c| c["mu_spin"].as_f64().unwrap_or(0.0))
            .fold(0.0, f64::max)
    };
    let unit = make("unit.json", &[]);
    let small = make("small.json", &["--size", "0.05"]);
    assert_eq!(
        unit["generator"]["family"]["mu_spin"],
        serde_json::json!([0.01, 0.05])
    );
    assert_eq!(
        small["generator"]["family"]["mu_spin"],
        serde_json::json!([0.0005, 0.0025])
    );
    assert_eq!(unit["generator"]["queries"]["disturbance_torque"], 0.05);
    assert_eq!(small["generator"]["queries"]["disturbance_torque"], 0.0025);
    let (u, s) = (max_mu_spin(&unit), max_mu_spin(&small));
    assert!(u > 0.01 && u <= 0.05, "{u}");
    assert!(s > 0.0005 && s <= 0.05 * 0.05, "{s}");
    // A box's largest half extent is its size.
    let boxed = make("box.json", &["--shape", "box", "--size", "0.1,0.2,0.05"]);
    assert_eq!(
        boxed["generator"]["family"]["mu_spin"],
        serde_json::json!([0.002, 0.01])
    );
    // Given values are kept whatever the size.
    let given = make(
        "given.json",
        &[
            "--size",
            "0.05",
            "--mu-spin",
            "0.001,0.002",
            "--disturbance-torque",
            "0.3",
        ],
    );
    assert_eq!(
        given["generator"]["family"]["mu_spin"],
        serde_json::json!([0.001, 0.002])
    );
    assert_eq!(given["generator"]["queries"]["disturbance_torque"], 0.3);

    // Two hard fingers on a line cannot resist torque about it: not force closure.
    let line = file(
        "generate-line",
        r#"{"contacts": [{"position": [-1, 0, 0], "normal": [1, 0, 0], "mu": 0.5},
                         {"position": [1, 0, 0], "normal": [-1, 0, 0], "mu": 0.5}]}"#,
    );
    let out_path = dir.join("line.json");
    let out = graspbench(&[
        "generate",
        "--out",
        out_path.to_str().unwrap(),
        "--grasp",
        line.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr_of(&out));
    let err = stderr_of(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("warning") && err.contains("not force closure"),
        "{err}"
    );
    // The pinch with soft fingers is force closure: no warning. Its size is 1 (contacts at ±1).
    let out_path = dir.join("pinch.json");
    let out = graspbench(&[
        "generate",
        "--out",
        out_path.to_str().unwrap(),
        "--grasp",
        &example(),
    ]);
    assert!(out.status.success());
    assert_eq!(stderr_of(&out), "");
    let d: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    assert_eq!(d["generator"]["queries"]["disturbance_torque"], 0.05);
}

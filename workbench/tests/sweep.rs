//! Sweeps end to end through the binary: the rows of a results folder do not depend on thread
//! count, interruptions or sharding; configuration mistakes are one-line errors before any work;
//! datasets regenerate bit for bit; reports charge failures.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::contents;

fn graspbench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_graspbench"))
        .args(args)
        .output()
        .expect("graspbench runs")
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Asserts a failure with one line on stderr containing every needle.
fn fails_with(out: &Output, needles: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "expected failure, stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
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

/// A fresh directory for one test.
fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("graspbench-sweep-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A small sweep: two inline families (3 and 4 contacts, sphere and ellipsoid), every registered
/// solver plus a ray-shooting grid, two magnitudes (sum ones: the hierarchy builds in milliseconds
/// for them), every query kind, traces on.
const CONFIG: &str = r#"
name = "test"
magnitudes = ["normal-sum", "weighted-sum"]

[[datasets]]
name = "spheres"
generate = { seed = 3, family = { contacts = [3, 4], count = 2 }, queries = { directions = 3, tasks = 2, trajectories = 1, trajectory_length = 4 } }

[[datasets]]
name = "ellipsoids"
generate = { seed = 4, family = { shape = { ellipsoid = { semi_axes = [1.0, 0.6, 0.4] } }, contacts = [4, 4], count = 1, hard_fraction = 0.3 }, queries = { directions = 2, trajectories = 1, trajectory_length = 3 } }

[[runs]]
solver = "*"

[[runs]]
solver = "ray-shooting"
grid = { tolerance = [1e-2] }

[[runs]]
solver = "ray-shooting"
label = "rs-starved"
settings = { max_iterations = 3 }
queries = ["directions"]

[traces]
queries = 1
budget_steps = 20
"#;

fn write_config(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("sweep.toml");
    std::fs::write(&path, body).unwrap();
    path
}

fn assert_same(a: &Path, b: &Path) {
    let (x, y) = (contents(a), contents(b));
    for ((name, rx), (_, ry)) in x.iter().zip(&y) {
        assert_eq!(
            rx.len(),
            ry.len(),
            "{name}: {} vs {} rows",
            rx.len(),
            ry.len()
        );
        for (i, (p, q)) in rx.iter().zip(ry).enumerate() {
            assert_eq!(p, q, "{name} row {i}");
        }
    }
}

fn status(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("status.json")).unwrap()).unwrap()
}

fn sweep(config: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "sweep",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    graspbench(&args)
}

#[test]
fn results_do_not_depend_on_threads_interruptions_or_shards() {
    let d = scratch("invariance");
    let config = write_config(&d, CONFIG);
    let one = d.join("one-thread");
    let two = d.join("two-threads");
    ok(&sweep(&config, &one, &["--threads", "1"]));
    ok(&sweep(&config, &two, &["--threads", "2"]));
    assert_eq!(status(&one)["complete"], true);
    let rows = contents(&one)[0].1.len();
    // 2 magnitudes × (4 sphere grasps × (3 + 2 + 4) queries + 1 ellipsoid grasp × (2 + 3)
    // queries) × (every registered solver + the ray-shooting grid point), plus rs-starved's
    // directions.
    let full = grasp_solvers::SolverKind::ALL.len() + 1;
    let per_sphere = full * 9 + 3;
    let per_ellipsoid = full * 5 + 2;
    assert_eq!(rows, 2 * (4 * per_sphere + per_ellipsoid));
    assert_same(&one, &two);

    // Stopped abruptly after 3 of 10 tasks (the journal then holds exactly 3), resumed.
    let stopped = d.join("stopped");
    let out = sweep(&config, &stopped, &["--threads", "2", "--stop-after", "3"]);
    assert_eq!(out.status.code(), Some(3));
    assert_eq!(status(&stopped)["complete"], false);
    let journal = std::fs::read_to_string(stopped.join("tasks.csv")).unwrap();
    assert_eq!(journal.lines().count(), 1 + 3);
    // Without --resume the folder is not overwritten.
    fails_with(
        &sweep(&config, &stopped, &[]),
        &["already holds a sweep", "--resume"],
    );
    ok(&sweep(&config, &stopped, &["--threads", "2", "--resume"]));
    assert_eq!(status(&stopped)["complete"], true);
    assert_same(&one, &stopped);
    let provenance: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(stopped.join("provenance.json")).unwrap())
            .unwrap();
    assert_eq!(provenance["sessions"].as_array().unwrap().len(), 2);
    assert_eq!(provenance["sessions"][1]["resumed"], true);

    // Three shards, merged.
    let shards: Vec<PathBuf> = (1..=3).map(|i| d.join(format!("shard{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        ok(&sweep(&config, s, &["--shard", &format!("{}/3", i + 1)]));
    }
    let merged = d.join("merged");
    let mut args = vec!["merge", "--out", merged.to_str().unwrap()];
    args.extend(shards.iter().map(|s| s.to_str().unwrap()));
    ok(&graspbench(&args));
    assert_same(&one, &merged);
    // A missing shard is refused.
    let partial = d.join("partial");
    fails_with(
        &graspbench(&[
            "merge",
            "--out",
            partial.to_str().unwrap(),
            shards[0].to_str().unwrap(),
            shards[2].to_str().unwrap(),
        ]),
        &["missing shards: 2/3"],
    );

    // The report charges rs-starved's iteration limits to its success rate.
    let report = ok(&graspbench(&["report", one.to_str().unwrap()]));
    let line = report
        .lines()
        .find(|l| l.starts_with("| `rs-starved`"))
        .expect("a line for rs-starved");
    assert!(line.contains("iteration-limit:"), "{line}");
    assert!(!line.contains("| 100.0% |"), "{line}");
    // Its success rate is what the raw rows say, failures included.
    let mut rows = csv::Reader::from_path(one.join("rows.csv")).unwrap();
    let header = rows.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (run, status) = (col("run"), col("status"));
    let starved: Vec<String> = rows
        .records()
        .map(|r| r.unwrap())
        .filter(|r| &r[run] == "rs-starved")
        .map(|r| r[status].to_string())
        .collect();
    let solved = starved.iter().filter(|s| *s == "solved").count();
    let mut report_csv = csv::Reader::from_path(one.join("report.csv")).unwrap();
    let rh = report_csv.headers().unwrap().clone();
    let rcol = |name: &str| rh.iter().position(|h| h == name).unwrap();
    let overall = report_csv
        .records()
        .map(|r| r.unwrap())
        .find(|r| &r[rcol("run")] == "rs-starved" && &r[rcol("magnitude")] == "all")
        .expect("an overall line for rs-starved");
    assert_eq!(
        overall[rcol("queries")].parse::<usize>().unwrap(),
        starved.len()
    );
    let rate: f64 = overall[rcol("success_rate")].parse().unwrap();
    assert!(
        (rate - solved as f64 / starved.len() as f64).abs() < 1e-12,
        "{rate}"
    );
    assert!(solved < starved.len());
    assert!(one.join("report.md").exists() && one.join("report.csv").exists());
}

#[test]
fn a_real_kill_loses_only_unfinished_tasks() {
    let d = scratch("kill");
    // Enough tasks that the kill lands mid-sweep.
    let body = CONFIG.replace("count = 2 }", "count = 6 }");
    let config = write_config(&d, &body);
    let whole = d.join("whole");
    ok(&sweep(&config, &whole, &["--threads", "2"]));
    let killed = d.join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_graspbench"))
        .args([
            "sweep",
            config.to_str().unwrap(),
            "--out",
            killed.to_str().unwrap(),
            "--threads",
            "2",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill once some tasks are journaled (or whenever the sweep is over).
    let journal = killed.join("tasks.csv");
    for _ in 0..2000 {
        let lines = std::fs::read_to_string(&journal).map_or(0, |t| t.lines().count());
        if lines >= 4 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let _ = child.kill();
    let _ = child.wait();
    ok(&sweep(&config, &killed, &["--threads", "2", "--resume"]));
    assert_same(&whole, &killed);
}

#[test]
fn malformed_configs_fail_in_one_line_before_any_work() {
    let d = scratch("malformed");
    let out = d.join("out");
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            CONFIG.replace("[traces]", "[traces]\nqueriess = 1"),
            vec!["traces.queriess", "unknown field"],
        ),
        (
            CONFIG.replace("solver = \"*\"", "solver = \"simplex\""),
            vec!["runs[0].solver", "unknown solver 'simplex'"],
        ),
        (
            CONFIG.replace(
                "settings = { max_iterations = 3 }",
                "settings = { max_iteration = 3 }",
            ),
            vec!["runs[2].settings", "unknown field `max_iteration`"],
        ),
        (
            CONFIG.replace("grid = { tolerance = [1e-2] }", "grid = { tolerance = [] }"),
            vec!["runs[1].grid.tolerance", "empty"],
        ),
        (
            CONFIG.replace(
                "grid = { tolerance = [1e-2] }",
                "grid = { tolerance = [-1.0] }",
            ),
            vec!["runs[1]", "tolerance must be positive"],
        ),
        (
            CONFIG.replace("contacts = [3, 4]", "contacts = [4, 3]"),
            vec!["datasets[0].generate.family.contacts"],
        ),
        (
            CONFIG.replace("count = 2 }", "count = 2, mu = [0.9, 0.2] }"),
            vec!["datasets[0].generate.family.mu", "range"],
        ),
        (
            CONFIG.replace(
                "magnitudes = [\"normal-sum\", \"weighted-sum\"]",
                "magnitudes = []",
            ),
            vec!["magnitudes", "empty"],
        ),
    ];
    for (body, needles) in cases {
        let config = write_config(&d, &body);
        fails_with(&sweep(&config, &out, &[]), &needles);
        assert!(
            !out.exists(),
            "a results folder was started for: {needles:?}"
        );
    }
    // An output folder that cannot be created (its parent is a file).
    let config = write_config(&d, CONFIG);
    let file = d.join("a-file");
    std::fs::write(&file, "").unwrap();
    let inside = file.join("results");
    fails_with(
        &sweep(&config, &inside, &[]),
        &["--out", "cannot create results folder"],
    );
    // Bad flags.
    fails_with(&sweep(&config, &out, &["--shard", "4/3"]), &["--shard"]);
    fails_with(&sweep(&config, &out, &["--threads", "0"]), &["--threads"]);
    assert!(!out.exists());
}

#[test]
fn generated_datasets_regenerate_bit_for_bit_and_bad_files_name_the_field() {
    let d = scratch("generate");
    let path = d.join("set.json");
    ok(&graspbench(&[
        "generate",
        "--out",
        path.to_str().unwrap(),
        "--shape",
        "box",
        "--contacts",
        "3,5",
        "--count",
        "2",
        "--directions",
        "4",
        "--tasks",
        "3",
        "--com-offset",
        "0.1",
        "--trajectories",
        "2",
        "--trajectory-length",
        "5",
        "--hard-fraction",
        "0.2",
        "--seed",
        "11",
    ]));
    let again = d.join("again.json");
    ok(&graspbench(&[
        "generate",
        "--regenerate",
        path.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]));
    assert_eq!(
        std::fs::read(&path).unwrap(),
        std::fs::read(&again).unwrap()
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["grasps"].as_array().unwrap().len(), 6);
    assert_eq!(
        v["grasps"][5]["grasp"]["contacts"]
            .as_array()
            .unwrap()
            .len(),
        5
    );

    // A sweep reads it; a damaged copy is a one-line error naming the field.
    let broken = d.join("broken.json");
    std::fs::write(&broken, text.replacen("\"mu\":0", "\"mu\":-0", 1)).unwrap();
    let config = write_config(
        &d,
        &format!(
            "name = \"t\"\n[[datasets]]\npath = \"{}\"\n",
            broken.display()
        ),
    );
    fails_with(
        &sweep(&config, &d.join("out"), &[]),
        &["datasets[0].path", "grasps[0].grasp", "mu"],
    );
    fails_with(
        &graspbench(&[
            "generate",
            "--out",
            d.join("x.json").to_str().unwrap(),
            "--contacts",
            "5,3",
        ]),
        &["--contacts", "family.contacts"],
    );
    fails_with(
        &graspbench(&[
            "generate",
            "--out",
            d.join("x.json").to_str().unwrap(),
            "--shape",
            "ellipsoid",
            "--size",
            "1,0",
        ]),
        &["--size"],
    );
}

/// The repository root, where shipped configs and datasets are run from.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn shipped_datasets_regenerate_bit_for_bit() {
    let d = scratch("shipped-datasets");
    let mut checked = 0;
    for dir in ["datasets", "datasets/generated"] {
        for entry in std::fs::read_dir(root().join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "json") {
                continue;
            }
            let again = d.join(path.file_name().unwrap());
            let out = Command::new(env!("CARGO_BIN_EXE_graspbench"))
                .current_dir(root())
                .args([
                    "generate",
                    "--regenerate",
                    path.to_str().unwrap(),
                    "--out",
                    again.to_str().unwrap(),
                ])
                .output()
                .unwrap();
            ok(&out);
            assert!(
                std::fs::read(&path).unwrap() == std::fs::read(&again).unwrap(),
                "{} does not regenerate bit for bit",
                path.display()
            );
            checked += 1;
        }
    }
    assert!(checked >= 6, "{checked} datasets");
}

#[test]
fn shipped_configs_parse_and_the_quick_one_runs() {
    let d = scratch("shipped-configs");
    for entry in std::fs::read_dir(root().join("sweeps")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        let out = d.join(&name);
        // Every config is checked; only the quick one is run to the end.
        let mut args = vec![
            "sweep",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        if name != "quick" {
            args.extend(["--stop-after", "1", "--threads", "1"]);
        }
        let result = Command::new(env!("CARGO_BIN_EXE_graspbench"))
            .current_dir(root())
            .args(&args)
            .output()
            .unwrap();
        if name == "quick" {
            ok(&result);
            let report = ok(&graspbench(&["report", out.to_str().unwrap()]));
            // Every registered solver answered.
            for solver in grasp_solvers::SolverKind::ALL {
                assert!(report.contains(&format!("| `{solver}` |")), "{solver}");
            }
        } else {
            assert_eq!(
                result.status.code(),
                Some(3),
                "{name}: {}",
                String::from_utf8_lossy(&result.stderr)
            );
        }
    }
}

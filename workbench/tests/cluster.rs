//! Sweeps as a cluster runs them, without a cluster: two writers on one shard folder, a shard
//! killed mid-run and merged, and `sweeps/slurm-array.sh` run by bash under the environment of a
//! Slurm array task (`SLURM_ARRAY_TASK_ID`, a submission of one task).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

mod common;
use common::{contents, fails_with};

const BIN: &str = env!("CARGO_BIN_EXE_graspbench");

/// Six tasks (six 3-contact grasps, one magnitude), two solvers, a few queries: milliseconds per
/// task.
const CONFIG: &str = r#"
name = "cluster"
magnitudes = ["normal-sum"]

[[datasets]]
name = "spheres"
generate = { seed = 5, family = { contacts = [3, 3], count = 6 }, queries = { directions = 2, tasks = 1 } }

[[runs]]
solver = "ray-shooting"

[[runs]]
solver = "socp"
"#;

fn graspbench(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("graspbench runs")
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("graspbench-cluster-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn sweep(config: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sweep", s(config), "--out", s(out), "--threads", "1"];
    args.extend_from_slice(extra);
    graspbench(&args)
}

fn merge(out: &Path, shards: &[PathBuf]) -> Output {
    let mut args = vec!["merge", "--out", s(out)];
    args.extend(shards.iter().map(|p| s(p)));
    graspbench(&args)
}

fn rows_of(dir: &Path) -> usize {
    contents(dir)[0].1.len()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn spawn(args: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Copies a results folder (flat: a store folder has no subfolders).
fn copy(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
}

/// Two writers submitted at once on one shard (an array submitted twice) duplicated rows: now
/// exactly one runs and the other exits with one line, whichever starts first.
#[test]
fn two_writers_on_one_shard_folder_never_mix() {
    let d = scratch("writers");
    let config = d.join("sweep.toml");
    std::fs::write(&config, CONFIG).unwrap();
    let clean = d.join("clean");
    ok(&sweep(&config, &clean, &["--shard", "1/2"]));
    assert_eq!(rows_of(&clean), 3 * 2 * 3);

    // The winner holds its lock until `release` exists, so the loser meets it however slowly
    // either process starts.
    let shard = d.join("shard-1");
    let release = d.join("release");
    let args = [
        "sweep",
        s(&config),
        "--out",
        s(&shard),
        "--threads",
        "1",
        "--shard",
        "1/2",
        "--hold-lock-until",
        s(&release),
    ];
    let mut writers = [spawn(&args), spawn(&args)];
    let loser = loop {
        if let Some(i) = (0..2).find(|&i| writers[i].try_wait().unwrap().is_some()) {
            break i;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    std::fs::write(&release, b"").unwrap();
    let [a, b] = writers;
    let (lost, won) = if loser == 0 { (a, b) } else { (b, a) };
    let lost = lost.wait_with_output().unwrap();
    let won = won.wait_with_output().unwrap();
    fails_with(&lost, &["is being written by pid", "lock file"]);
    ok(&won);
    assert_eq!(contents(&shard), contents(&clean));
    assert!(!shard.join("lock").exists(), "the lock is released");
    let status = json(&shard.join("status.json"));
    assert_eq!(
        (status["done"].as_u64(), status["tasks"].as_u64()),
        (Some(3), Some(3))
    );

    // While a writer holds the shard (a resume of the complete shard, held), merge refuses it.
    let other = d.join("shard-2");
    ok(&sweep(&config, &other, &["--shard", "2/2"]));
    let release = d.join("release-2");
    let held = spawn(&[
        "sweep",
        s(&config),
        "--out",
        s(&shard),
        "--shard",
        "1/2",
        "--resume",
        "--hold-lock-until",
        s(&release),
    ]);
    while !shard.join("lock").exists() {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let merged = d.join("merged");
    fails_with(
        &merge(&merged, &[shard.clone(), other.clone()]),
        &[
            s(&shard),
            "shard 1/2 is being written by pid",
            "merge once it has ended",
        ],
    );
    std::fs::write(&release, b"").unwrap();
    ok(&held.wait_with_output().unwrap());
    ok(&merge(&merged, &[shard, other]));
}

/// A killed shard merged: refused, naming the shard; resumed, then merged, equal to an unsharded
/// run. Inconsistent shards (a duplicated journal line, a flipped digit, another commit) are
/// refused too, and `report` refuses the flipped digit.
#[test]
fn a_killed_shard_is_refused_by_merge_until_resumed() {
    let d = scratch("killed");
    let config = d.join("sweep.toml");
    std::fs::write(&config, CONFIG).unwrap();
    let whole = d.join("whole");
    ok(&sweep(&config, &whole, &[]));
    let shards: Vec<PathBuf> = (1..=2).map(|i| d.join(format!("shard-{i}"))).collect();
    ok(&sweep(&config, &shards[0], &["--shard", "1/2"]));
    // Stopped as a kill would after one of its three tasks (exit 3, its lock left behind).
    let out = sweep(
        &config,
        &shards[1],
        &["--shard", "2/2", "--stop-after", "1"],
    );
    assert_eq!(out.status.code(), Some(3));
    assert!(shards[1].join("lock").exists());
    let status = json(&shards[1].join("status.json"));
    assert_eq!(status["done"], 1, "status.json is current after a kill");

    let merged = d.join("merged");
    fails_with(
        &merge(&merged, &shards),
        &[
            s(&shards[1]),
            "shard 2/2 is incomplete (1 of 3 tasks done)",
            "--resume",
        ],
    );
    assert!(
        !merged.join("plan.json").exists(),
        "a refused merge writes nothing"
    );
    // The lock of the dead writer is stale: the resume takes it over.
    ok(&sweep(&config, &shards[1], &["--shard", "2/2", "--resume"]));
    ok(&merge(&merged, &shards));
    assert_eq!(contents(&merged), contents(&whole));
    ok(&graspbench(&["report", s(&merged)]));

    // A duplicated journal line (as two writers left): refused, naming the shard and the task.
    let twice = d.join("twice");
    copy(&shards[1], &twice);
    let journal = std::fs::read_to_string(twice.join("tasks.csv")).unwrap();
    let line = journal.lines().nth(1).unwrap();
    let task = line.split(',').next().unwrap();
    std::fs::write(twice.join("tasks.csv"), format!("{journal}{line}\n")).unwrap();
    fails_with(
        &merge(&d.join("m-twice"), &[shards[0].clone(), twice.clone()]),
        &[
            "shard 2/2 is inconsistent",
            &format!("task {task} is journaled twice"),
        ],
    );
    fails_with(
        &sweep(&config, &twice, &["--shard", "2/2", "--resume"]),
        &[&format!("task {task} is journaled twice")],
    );

    // A flipped digit in rows.csv: refused by merge and by report.
    let flipped = d.join("flipped");
    copy(&shards[0], &flipped);
    let rows = std::fs::read_to_string(flipped.join("rows.csv")).unwrap();
    let mut lines: Vec<String> = rows.lines().map(String::from).collect();
    let sigma = lines[0].split(',').position(|h| h == "sigma").unwrap();
    let mut fields: Vec<String> = lines[2].split(',').map(String::from).collect();
    let digit = fields[sigma].rfind(|c: char| c.is_ascii_digit()).unwrap();
    let old = fields[sigma].as_bytes()[digit];
    let new = if old == b'9' { '0' } else { (old + 1) as char };
    fields[sigma].replace_range(digit..=digit, &new.to_string());
    lines[2] = fields.join(",");
    std::fs::write(flipped.join("rows.csv"), lines.join("\n") + "\n").unwrap();
    let task = &fields[0];
    let checksum = format!("lines of task {task} do not match their checksum");
    fails_with(
        &merge(&d.join("m-flipped"), &[flipped.clone(), shards[1].clone()]),
        &[s(&flipped), "shard 1/2 is inconsistent", &checksum],
    );
    fails_with(&graspbench(&["report", s(&flipped)]), &[&checksum]);

    // A shard written by another commit.
    let other = d.join("other-commit");
    copy(&shards[1], &other);
    let mut provenance = json(&other.join("provenance.json"));
    provenance["sessions"][0]["git"]["commit"] = "0123456789abcdef0123456789abcdef01234567".into();
    std::fs::write(other.join("provenance.json"), provenance.to_string()).unwrap();
    fails_with(
        &merge(&d.join("m-other"), &[shards[0].clone(), other.clone()]),
        &[
            s(&other),
            "was written by commit 0123456789abcdef",
            "same code",
        ],
    );
}

/// The array script, run by bash as Slurm would run one task of `sbatch --array=I` (a submission
/// of one task: `SLURM_ARRAY_TASK_COUNT=1`), from a directory that is not the repository, with
/// relative paths and the binary given by `GRASPBENCH`.
fn array_task(cwd: &Path, index: &str, args: &[&str]) -> Output {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../sweeps/slurm-array.sh");
    Command::new("bash")
        .arg(script)
        .args(args)
        .current_dir(cwd)
        .env("GRASPBENCH", BIN)
        .env("SLURM_ARRAY_TASK_ID", index)
        .env("SLURM_ARRAY_TASK_COUNT", "1")
        .env("SLURM_ARRAY_TASK_MIN", index)
        .env("SLURM_ARRAY_TASK_MAX", index)
        .env("SLURM_ARRAY_JOB_ID", "4240")
        .env("SLURM_JOB_ID", format!("42{index}"))
        .env("SLURM_CPUS_PER_TASK", "1")
        .env_remove("SLURM_RESTART_COUNT")
        .output()
        .unwrap()
}

/// The script's own refusals are one line too.
fn script_fails_with(out: &Output, needle: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains(needle), "'{needle}' not in: {stderr}");
}

#[test]
fn the_array_script_resumes_the_right_shard_of_n() {
    let d = scratch("script");
    std::fs::write(d.join("sweep.toml"), CONFIG).unwrap();
    let config = d.join("sweep.toml");
    let whole = d.join("whole");
    ok(&sweep(&config, &whole, &[]));
    let results = d.join("results");

    // No shard started and no N: nothing to go by.
    script_fails_with(
        &array_task(&d, "2", &["sweep.toml", "results"]),
        "give N, the number of shards",
    );
    // Shard 2 of 3, killed after one task.
    let out = sweep(
        &config,
        &results.join("shard-2"),
        &["--shard", "2/3", "--stop-after", "1"],
    );
    assert_eq!(out.status.code(), Some(3));
    // `sbatch --array=2`: N comes from the plan already there, not from the submission's size.
    ok(&array_task(&d, "2", &["sweep.toml", "results"]));
    let shard2 = results.join("shard-2");
    assert_eq!(json(&shard2.join("status.json"))["complete"], true);
    let clean = d.join("clean-2");
    ok(&sweep(&config, &clean, &["--shard", "2/3"]));
    assert_eq!(contents(&shard2), contents(&clean));
    let provenance = json(&shard2.join("provenance.json"));
    let last = &provenance["sessions"][1];
    assert_eq!(last["resumed"], true);
    assert_eq!(last["shard"], serde_json::json!([2, 3]));
    assert_eq!(last["slurm"]["job_id"], "422");
    assert_eq!(last["slurm"]["array_job_id"], "4240");
    assert_eq!(last["slurm"]["array_task_id"], "2");
    assert!(provenance["sessions"][0].get("slurm").is_none());
    let log = std::fs::read_to_string(results.join("logs/shard-2-of-3.log")).unwrap();
    assert_eq!(
        log.matches("\n== ").count() + usize::from(log.starts_with("== ")),
        1
    );

    // A wrong N, or an index outside 0..N, is refused before any work.
    script_fails_with(
        &array_task(&d, "1", &["sweep.toml", "results", "4"]),
        "N = 4, but the shards already in",
    );
    script_fails_with(
        &array_task(&d, "4", &["sweep.toml", "results"]),
        "array index 4 is outside 0..3",
    );
    // `--array=0-2`: index 0 is shard 3; index 1 is shard 1. Run again, a complete shard stays
    // as it is, and the log is appended to.
    ok(&array_task(&d, "0", &["sweep.toml", "results", "3"]));
    ok(&array_task(&d, "1", &["sweep.toml", "results"]));
    ok(&array_task(&d, "1", &["sweep.toml", "results"]));
    let log = std::fs::read_to_string(results.join("logs/shard-1-of-3.log")).unwrap();
    assert_eq!(log.lines().filter(|l| l.starts_with("== ")).count(), 2);
    assert_eq!(
        json(&results.join("shard-3/plan.json"))["shard"],
        serde_json::json!([3, 3])
    );
    let merged = d.join("merged");
    let shards: Vec<PathBuf> = (1..=3)
        .map(|i| results.join(format!("shard-{i}")))
        .collect();
    ok(&merge(&merged, &shards));
    assert_eq!(contents(&merged), contents(&whole));
}

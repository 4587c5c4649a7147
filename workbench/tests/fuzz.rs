//! A bounded mutation fuzz of what the binary reads from a user (issue 16): sweep configurations
//! and `--wrench` strings, each mutated and run through `graspbench`. Driven by proptest with a
//! fixed case count, so that it runs in CI in bounded time.
//!
//! Assertions, for every case: the process ends within a generous per-case limit (a hang
//! detector, not a timing test: the process is killed and the case fails past it), no panic, a
//! failure is exactly one line on stderr, and an accepted solve reports a status whose σ, when
//! solved, agrees with `verify`'s recomputation from its own forces.

use std::io::Read;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;

const CASE_LIMIT: Duration = Duration::from_secs(60);

struct Finished {
    success: bool,
    stdout: String,
    stderr: String,
}

/// Runs `graspbench args`, killing it past [`CASE_LIMIT`].
fn run(args: &[&str]) -> Finished {
    let mut child: Child = Command::new(env!("CARGO_BIN_EXE_graspbench"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("graspbench starts");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > CASE_LIMIT {
            let _ = child.kill();
            panic!("graspbench {args:?} still running after {CASE_LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let mut stdout = String::new();
    let mut stderr = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut stdout)
        .unwrap();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    Finished {
        success: status.success(),
        stdout,
        stderr,
    }
}

fn judge(args: &[&str], out: &Finished) {
    assert!(
        !out.stderr.contains("panicked") && !out.stderr.contains("internal error"),
        "{args:?}: {}",
        out.stderr
    );
    if !out.success {
        assert_eq!(
            out.stderr.trim_end().lines().count(),
            1,
            "{args:?}: not one line: {}",
            out.stderr
        );
    }
}

fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("graspbench-fuzz-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const CONFIG: &str = r#"name = "fuzz"
magnitudes = ["normal-sum", "weighted-max"]

[[datasets]]
name = "spheres"
generate = { seed = 3, family = { contacts = [3, 4], count = 1, mu = [0.4, 0.8] }, queries = { directions = 2, tasks = 1, trajectories = 1, trajectory_length = 2 } }

[[runs]]
solver = "ray-shooting"
grid = { tolerance = [1e-3] }

[[runs]]
solver = "socp"

[traces]
queries = 1
budget_steps = 4
"#;

/// Values a mutation writes over a number or string of the config. Valid but large sizes are
/// left out on purpose: they are legitimate long sweeps, not defects.
const VALUES: &[&str] = &[
    "1",
    "2",
    "3",
    "0.5",
    "1e-6",
    "[3, 3]",
    "[0.5, 0.9]",
    "\"ray-shooting\"",
    "\"normal-max\"",
    "\"weighted-sum\"",
    "1",
    "2",
    "0.5",
    "0",
    "-1",
    "1",
    "2",
    "1000000000",
    "1000000000000",
    "18446744073709551615",
    "18446744073709551616",
    "1e400",
    "nan",
    "inf",
    "-0.0",
    "1e-300",
    "\"so\\ncp\"",
    "\"\"",
    "\"*\"",
    "\"hierarchy\"",
    "\"lp-inner\"",
    "[]",
    "{}",
    "true",
    "\"all\"",
    "\"\\u0000\"",
    "[0.0, 0.0]",
    "[1e3, 1e4]",
    "[0.9, 0.1]",
    "\"descent\"",
    "0.5",
];

const FRAGMENTS: &[&str] = &[
    "\n",
    "\\n",
    "\"",
    "=",
    "[",
    "]",
    "{",
    "}",
    ",",
    "\n[[runs]]\nsolver = \"*\"\n",
    "\n[traces]\n",
    "\u{feff}",
    "\n\"a\\nb\" = 1\n",
    "\nsettings = { locator = \"descent\" }\n",
];

#[derive(Debug, Clone)]
enum Edit {
    Value(usize, usize),
    Insert(usize, usize),
    Delete(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        6 => (0usize..64, 0..VALUES.len()).prop_map(|(k, v)| Edit::Value(k, v)),
        1 => (0usize..2000, 0..FRAGMENTS.len()).prop_map(|(at, f)| Edit::Insert(at, f)),
        1 => (0usize..2000, 1usize..12).prop_map(|(at, n)| Edit::Delete(at, n)),
    ]
}

fn boundary(text: &str, at: usize) -> usize {
    let mut at = at % (text.len() + 1);
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

/// The spans of value tokens: numbers, quoted strings and `[..]` lists without nesting.
fn value_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start = i;
        match b[i] {
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' && b[i] != b'\n' {
                    i += 1;
                }
                i = (i + 1).min(b.len());
                spans.push((start, i));
            }
            b'[' if i > 0 && b[i - 1] == b' ' => {
                while i < b.len() && b[i] != b']' && b[i] != b'\n' {
                    i += 1;
                }
                i = (i + 1).min(b.len());
                spans.push((start, i));
            }
            c if c.is_ascii_digit() => {
                while i < b.len() && (b[i].is_ascii_digit() || b"-+.eE".contains(&b[i])) {
                    i += 1;
                }
                spans.push((start, i));
            }
            _ => i += 1,
        }
    }
    spans
}

fn apply(text: &str, e: &Edit) -> String {
    match *e {
        Edit::Value(k, v) => {
            let spans = value_spans(text);
            if spans.is_empty() {
                return text.to_string();
            }
            let (a, b) = spans[k % spans.len()];
            format!("{}{}{}", &text[..a], VALUES[v], &text[b..])
        }
        Edit::Insert(at, f) => {
            let at = boundary(text, at);
            format!("{}{}{}", &text[..at], FRAGMENTS[f], &text[at..])
        }
        Edit::Delete(at, n) => {
            let a = boundary(text, at);
            let b = boundary(text, a + n).max(a);
            format!("{}{}", &text[..a], &text[b..])
        }
    }
}

const COMPONENTS: &[&str] = &[
    "0",
    "1",
    "-1",
    "0.5",
    "1e-300",
    "1e300",
    "1e400",
    "-1e400",
    "nan",
    "inf",
    "-inf",
    "",
    "1e",
    "0x10",
    "١",
    "1,5",
    " 2 ",
    "\n",
    "1e-163",
    "1e155",
    "5e-324",
    "1.7976931348623157e308",
    "+3",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_sweep_configs(edits in prop::collection::vec(edit(), 0..3), case in any::<u32>()) {
        let mut text = CONFIG.to_string();
        for e in &edits {
            text = apply(&text, e);
        }
        let dir = scratch(&format!("config-{case}"));
        let path = dir.join("sweep.toml");
        std::fs::write(&path, &text).unwrap();
        let out_dir = dir.join("out");
        let args = ["sweep", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "--threads", "1"];
        let out = run(&args);
        judge(&args, &out);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Finite components, tiny to huge: most wrenches parse and reach the solvers.
const FINITE: &[&str] = &[
    "0",
    "1",
    "-1",
    "0.5",
    "-0.3",
    "2",
    "1e-300",
    "1e300",
    "1e-163",
    "1e155",
    "-1e155",
    "5e-324",
    "1.7976931348623157e308",
    "+3",
    "1e-200",
    "1e200",
    "-0",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_wrench_strings(
        parts in prop_oneof![
            4 => prop::collection::vec(prop::sample::select(FINITE.to_vec()), 6..7),
            1 => prop::collection::vec(prop::sample::select(COMPONENTS.to_vec()), 5..8),
        ],
        solver in prop::sample::select(vec!["socp", "ray-shooting", "lp-inner", "lp-outer", "hierarchy"]),
        magnitude in prop::sample::select(vec!["normal-sum", "normal-max", "weighted-sum", "weighted-max"]),
    ) {
        let grasp = concat!(env!("CARGO_MANIFEST_DIR"), "/../datasets/examples/four-finger-equator.json");
        let wrench = parts.join(",");
        let args = ["solve", "--grasp", grasp, "--wrench", &wrench, "--solver", solver, "--magnitude", magnitude, "--format", "json"];
        let out = run(&args);
        judge(&args, &out);
        if out.success {
            let v: serde_json::Value = serde_json::from_str(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}: {}", out.stdout));
            let solved = v["status"] == "solved";
            if solved {
                let sigma = v["sigma"].as_f64().expect("σ of a solved answer");
                let recomputed = v["verification"]["sigma"].as_f64().expect("verify's σ");
                prop_assert!(sigma.is_finite());
                if solver != "lp-outer" {
                    prop_assert!((sigma - recomputed).abs() <= 1e-6 * sigma.abs().max(f64::MIN_POSITIVE), "{} vs {}", sigma, recomputed);
                }
            }
        }
    }
}

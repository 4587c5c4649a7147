//! Provenance of a results folder: what made it, where and when, so a row can be trusted and
//! reproduced without asking anyone.
//!
//! `provenance.json` holds the crate versions the binary was built with (from the `Cargo.lock`
//! compiled into it), the compiler, and one *session* per invocation of `sweep` on the folder
//! (a resumed sweep has several): the exact command line, the working directory, the git commit
//! of the source tree and whether its tracked files differed from it, the CPU model and core
//! count, the thread count and shard, the UTC start and end, the tasks and rows it wrote, and its
//! wall time. A merged folder holds every shard's sessions and says which folders it merged.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

/// The lock file this binary was built with.
const CARGO_LOCK: &str = include_str!("../../../Cargo.lock");

/// The git state of a source tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Git {
    /// `git rev-parse HEAD`, or `unknown` outside a repository.
    pub commit: String,
    /// Whether tracked files outside `results/` and the results folder differ from the commit
    /// (`git status --porcelain --untracked-files=no` printed anything); `None` when git could
    /// not tell.
    pub dirty: Option<bool>,
    /// The tracked files that differ (the first 50).
    #[serde(default)]
    pub modified: Vec<String>,
    /// The directory asked.
    pub dir: String,
}

/// The machine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Host {
    /// CPU model (`/proc/cpuinfo`).
    pub cpu: String,
    /// Cores available to this process.
    pub cores: usize,
    /// Host name.
    pub hostname: String,
    /// Operating system and architecture.
    pub os: String,
}

/// One invocation on a results folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Session {
    /// The command line, as typed (arguments joined by spaces).
    pub command: String,
    /// Working directory.
    pub cwd: String,
    /// UTC start, ISO 8601.
    pub started: String,
    /// UTC end (`None` while running or if it was killed).
    pub finished: Option<String>,
    /// Wall time (s).
    pub elapsed_s: Option<f64>,
    /// Worker threads.
    pub threads: usize,
    /// `[I, N]`.
    pub shard: [usize; 2],
    /// Whether this session resumed an interrupted sweep.
    pub resumed: bool,
    /// Tasks finished in this session.
    pub tasks_run: usize,
    /// Rows written in this session.
    pub rows_written: usize,
    /// Git state of the source tree the binary was built from.
    pub git: Git,
    /// The machine.
    pub host: Host,
    /// The Slurm job this session ran in, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slurm: Option<Slurm>,
}

/// The Slurm job of a session (its environment variables), so that a shard's rows lead back to
/// the job, the array task and the node that wrote them, and its log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Slurm {
    /// `SLURM_JOB_ID`: this array task's own job id (kept by a requeue).
    pub job_id: String,
    /// `SLURM_ARRAY_JOB_ID`: the array's job id.
    pub array_job_id: Option<String>,
    /// `SLURM_ARRAY_TASK_ID`.
    pub array_task_id: Option<String>,
    /// `SLURM_RESTART_COUNT`: how many times the job was requeued.
    pub restart_count: Option<String>,
    /// `SLURMD_NODENAME`.
    pub node: Option<String>,
}

/// The Slurm job of this process, if `SLURM_JOB_ID` is set.
pub fn slurm() -> Option<Slurm> {
    let var = |name: &str| std::env::var(name).ok();
    Some(Slurm {
        job_id: var("SLURM_JOB_ID")?,
        array_job_id: var("SLURM_ARRAY_JOB_ID"),
        array_task_id: var("SLURM_ARRAY_TASK_ID"),
        restart_count: var("SLURM_RESTART_COUNT"),
        node: var("SLURMD_NODENAME"),
    })
}

/// The provenance file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// `graspbench-provenance`.
    pub format: String,
    /// graspbench's version.
    pub graspbench: String,
    /// `rustc --version` of the build.
    pub rustc: String,
    /// Every crate of the build's `Cargo.lock`: name → version (several versions joined by
    /// spaces).
    pub crates: BTreeMap<String, String>,
    /// Sessions, oldest first.
    pub sessions: Vec<Session>,
    /// For a merged folder: the shards' folders (their sessions are in `sessions`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged_from: Vec<String>,
    /// For a merged folder: the `graspbench merge` command line and date.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub merge: Option<String>,
}

impl Provenance {
    /// A provenance record with no session yet.
    pub fn new() -> Provenance {
        Provenance {
            format: "graspbench-provenance".into(),
            graspbench: env!("CARGO_PKG_VERSION").into(),
            rustc: env!("GRASPBENCH_RUSTC").into(),
            crates: crate_versions(),
            sessions: Vec::new(),
            merged_from: Vec::new(),
            merge: None,
        }
    }

    /// Reads a folder's provenance.
    pub fn load(path: &Path) -> Result<Provenance, String> {
        let v = crate::store::read_json(path)?;
        serde_json::from_value(v).map_err(|e| format!("{}: {e}", path.display()))
    }
}

impl Default for Provenance {
    fn default() -> Self {
        Provenance::new()
    }
}

/// Crate versions of the build, from its `Cargo.lock`.
pub fn crate_versions() -> BTreeMap<String, String> {
    #[derive(Deserialize)]
    struct Lock {
        #[serde(default)]
        package: Vec<Package>,
    }
    #[derive(Deserialize)]
    struct Package {
        name: String,
        version: String,
    }
    let lock: Lock = toml::from_str(CARGO_LOCK).unwrap_or(Lock {
        package: Vec::new(),
    });
    let mut out: BTreeMap<String, String> = BTreeMap::new();
    for p in lock.package {
        out.entry(p.name)
            .and_modify(|v| {
                v.push(' ');
                v.push_str(&p.version);
            })
            .or_insert(p.version);
    }
    out
}

fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The git state of the source tree this binary was built from (falling back to the working
/// directory when that tree is gone, e.g. a binary copied to a cluster). Changes under the
/// repository's `results/` and inside `results` — the folder being written, which may itself be
/// tracked, as committed results are — do not make the tree dirty.
pub fn git_state(results: &Path) -> Git {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let dir = if source.exists() {
        source
    } else {
        std::env::current_dir().unwrap_or_default()
    };
    let dir = dir.canonicalize().unwrap_or(dir);
    let commit = git(&dir, &["rev-parse", "HEAD"]);
    let results = results
        .canonicalize()
        .unwrap_or_else(|_| results.to_path_buf());
    let args = status_args(&dir, &results);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let status = commit.as_ref().and_then(|_| git(&dir, &args));
    let modified: Vec<String> = status
        .iter()
        .flat_map(|s| s.lines())
        // `XY path`: the output was trimmed, so the first line may have lost a blank `X`.
        .filter_map(|l| {
            l.trim_start()
                .split_once(' ')
                .map(|(_, p)| p.trim_start().to_string())
        })
        .collect();
    Git {
        commit: commit.unwrap_or_else(|| "unknown".into()),
        dirty: status.map(|s| !s.is_empty()),
        modified: modified.into_iter().take(50).collect(),
        dir: dir.display().to_string(),
    }
}

/// `git status` arguments for the tree `dir`, leaving out the repository's `results/` and
/// `paper-figures/` (outputs, never inputs of a run: `reproduce` rewrites both) and the folder
/// being written when it lies inside the tree.
fn status_args(dir: &Path, results: &Path) -> Vec<String> {
    let mut args = vec![
        "status".to_string(),
        "--porcelain".into(),
        "--untracked-files=no".into(),
        "--".into(),
        ".".into(),
        ":(exclude)results".into(),
        ":(exclude)paper-figures".into(),
    ];
    if let Ok(inside) = results.strip_prefix(dir)
        && !inside.as_os_str().is_empty()
        && !inside.starts_with("results")
    {
        args.push(format!(":(exclude){}", inside.display()));
    }
    args
}

/// This machine.
pub fn host() -> Host {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let hostname = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown".into());
    Host {
        cpu,
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        hostname,
        os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
    }
}

/// The current UTC time, ISO 8601 to the second.
pub fn now_utc() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    format_utc(secs)
}

/// Seconds since the Unix epoch as `YYYY-MM-DDTHH:MM:SSZ` (the proleptic Gregorian calendar,
/// by Hinnant's days-to-civil algorithm).
pub fn format_utc(secs: i64) -> String {
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// The command line as typed.
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_match_known_instants() {
        assert_eq!(format_utc(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 (a leap day of a century leap year) 12:34:56.
        assert_eq!(format_utc(951_827_696), "2000-02-29T12:34:56Z");
        assert_eq!(format_utc(4_102_444_799), "2099-12-31T23:59:59Z");
    }

    /// Regenerating a committed results folder deletes tracked files; that alone must not mark
    /// the source tree dirty (it did: a regenerated committed sweep was recorded as made from a
    /// dirty tree).
    #[test]
    fn rewriting_a_tracked_results_folder_is_not_a_dirty_tree() {
        let repo = Path::new("/repo");
        let base = ["--", ".", ":(exclude)results", ":(exclude)paper-figures"];
        let args = status_args(
            repo,
            Path::new("/repo/results/2026-12-13-sweep/every-solver"),
        );
        assert_eq!(args[3..], base);
        // A results folder elsewhere in the tree is left out too; one outside it, or the tree
        // itself, adds nothing.
        let args = status_args(repo, Path::new("/repo/target/sweep"));
        assert_eq!(args[7..], [":(exclude)target/sweep"]);
        assert_eq!(status_args(repo, Path::new("/tmp/out"))[3..], base);
        assert_eq!(status_args(repo, repo)[3..], base);
    }

    #[test]
    fn crate_versions_come_from_the_lock_file() {
        let v = crate_versions();
        assert!(v.contains_key("clarabel"), "{v:?}");
        assert!(v.contains_key("grasp-solvers"));
    }
}

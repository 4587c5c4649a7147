//! The results store: one folder per sweep (or shard), append-only CSV files and a journal,
//! so an interrupted sweep loses nothing it finished and `--resume` continues it.
//!
//! Layout of a results folder (columns in the README, "Results folders"):
//!
//! | file | what |
//! |---|---|
//! | `config.toml` | the sweep configuration, byte for byte |
//! | `plan.json` | the expanded plan: datasets (with fingerprints and grasp ids), runs (label, solver, every setting), magnitudes, traces, the reference, the shard |
//! | `provenance.json` | command lines, git commit and dirtiness, crate versions, CPU, cores, dates, threads — one session per invocation |
//! | `rows.csv` | one row per run and query: status, σ, bounds, σ*, errors, `verify` residual and cone violation, effort, time |
//! | `traces.csv` | convergence traces: one row per step of a traced query |
//! | `prepare.csv` | one row per run, mode and task: preparation time and memory |
//! | `prepare_trace.csv` | preparation traces (a hierarchy's build): one row per step and metric |
//! | `tasks.csv` | the journal: one line per finished task, written after its data, with its line count and checksum in each data file |
//! | `status.json` | tasks planned and done (rewritten after every task); whether the files are complete and sorted |
//! | `lock` | while a sweep writes the folder: the writer ([`crate::lock`]) |
//!
//! Writing: a task's rows are assembled in memory and appended to the data files under one lock,
//! flushed, and only then is the task's journal line appended, then `status.json` rewritten.
//! Resuming: a task is done if and only if its journal line is complete; data lines of tasks not
//! in the journal (a task killed mid-write) and a torn last line are dropped, the journal is
//! checked against the data ([`crate::integrity`]: each task once, counts and checksums), then the
//! remaining tasks run. When every task of
//! the folder is done, each file is sorted by task (stably: within a task, rows keep the fixed
//! order the task wrote them in), so the files are the same whatever the thread count or the
//! interruptions — except for the columns of wall-clock measurements: `time_us` in `rows.csv` and
//! `traces.csv`, `prepare_us` in `prepare.csv`, `elapsed_ms` in `tasks.csv`, and the time metrics
//! of preparation traces.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use super::plan::PlanRecord;
pub use super::rows::{JournalRecord, PrepareRecord, PrepareTraceRecord, Row, TraceRecord};

/// The sweep configuration, byte for byte.
pub const CONFIG: &str = "config.toml";
/// The expanded plan.
pub const PLAN: &str = "plan.json";
/// Provenance.
pub const PROVENANCE: &str = "provenance.json";
/// Query rows.
pub const ROWS: &str = "rows.csv";
/// Trace rows.
pub const TRACES: &str = "traces.csv";
/// Preparation rows.
pub const PREPARE: &str = "prepare.csv";
/// Preparation traces (long format).
pub const PREPARE_TRACE: &str = "prepare_trace.csv";
/// The journal of finished tasks.
pub const JOURNAL: &str = "tasks.csv";
/// Completion state.
pub const STATUS: &str = "status.json";

/// The CSV files of a results folder, the journal last.
pub const FILES: [&str; 5] = [ROWS, TRACES, PREPARE, PREPARE_TRACE, JOURNAL];

/// What one task produced.
#[derive(Debug, Default)]
pub struct TaskOutput {
    /// Task index.
    pub task: usize,
    /// Rows.
    pub rows: Vec<Row>,
    /// Trace rows.
    pub traces: Vec<TraceRecord>,
    /// Preparation rows.
    pub prepares: Vec<PrepareRecord>,
    /// Preparation-trace rows.
    pub prepare_traces: Vec<PrepareTraceRecord>,
    /// Wall time (ms).
    pub elapsed_ms: f64,
}

/// Completion state of a results folder (`status.json`; not a solver's [`grasp_solvers::Status`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunStatus {
    /// `[I, N]`: this folder holds shard I of N (`[1, 1]`: the whole sweep).
    pub shard: [usize; 2],
    /// Tasks of the sweep in this folder.
    pub tasks: usize,
    /// Tasks finished.
    pub done: usize,
    /// Every task finished and the files sorted.
    pub complete: bool,
}

/// CSV bytes of `records` without a header.
fn csv_body<T: Serialize>(records: &[T]) -> Result<Vec<u8>, String> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    for r in records {
        w.serialize(r).map_err(|e| e.to_string())?;
    }
    w.into_inner().map_err(|e| e.to_string())
}

/// The header line of a record type.
fn csv_header<T: Serialize + Default>() -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(T::default()).expect("records serialize");
    let bytes = w.into_inner().expect("in memory");
    let end = bytes
        .iter()
        .position(|b| *b == b'\n')
        .expect("a header line")
        + 1;
    bytes[..end].to_vec()
}

/// Reads every record of a CSV file written by the store.
pub fn read_csv<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<T>, String> {
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    r.deserialize()
        .enumerate()
        .map(|(i, rec)| rec.map_err(|e| format!("{}: record {}: {e}", path.display(), i + 1)))
        .collect()
}

/// Reads a JSON file.
pub fn read_json(path: &Path) -> Result<serde_json::Value, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes `bytes` to `path` through a temporary file and a rename, so a reader (or a kill) sees
/// the old file or the new one, never half of one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn write_json(path: &Path, value: &impl Serialize) -> Result<(), String> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| e.to_string())?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// The data lines of a store file, each with its task, in file order.
pub(crate) type TaskLines = Vec<(usize, Vec<u8>)>;

/// The data lines of a store file with their task, and whether a torn last line was left out
/// (for [`crate::integrity`]).
pub(crate) fn task_lines(path: &Path) -> Result<(TaskLines, bool), String> {
    let file = read_lines(path)?;
    let mut out = Vec::with_capacity(file.lines.len());
    for line in file.lines {
        let task = task_of(&line).ok_or_else(|| {
            format!(
                "{}: a line does not start with a task index",
                path.display()
            )
        })?;
        out.push((task, line));
    }
    Ok((out, file.torn))
}

/// The task index a data line starts with.
fn task_of(line: &[u8]) -> Option<usize> {
    let end = line.iter().position(|b| *b == b',').unwrap_or(line.len());
    std::str::from_utf8(&line[..end]).ok()?.parse().ok()
}

/// A CSV file split into its header and its complete data lines (a torn last line dropped).
struct Lines {
    header: Vec<u8>,
    lines: Vec<Vec<u8>>,
    torn: bool,
}

fn read_lines(path: &Path) -> Result<Lines, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut parts: Vec<&[u8]> = bytes.split_inclusive(|b| *b == b'\n').collect();
    let torn = parts.last().is_some_and(|l| !l.ends_with(b"\n"));
    if torn {
        parts.pop();
    }
    if parts.is_empty() {
        return Err(format!("{} has no header line", path.display()));
    }
    let header = parts.remove(0).to_vec();
    Ok(Lines {
        header,
        lines: parts.into_iter().map(<[u8]>::to_vec).collect(),
        torn,
    })
}

/// Keeps the lines of tasks in `keep` (all of them, when sorting), stably sorted by task when
/// `sort`; rewrites the file if anything changed. Returns lines per task.
fn rewrite(
    path: &Path,
    keep: Option<&BTreeSet<usize>>,
    sort: bool,
) -> Result<BTreeMap<usize, usize>, String> {
    let file = read_lines(path)?;
    let mut changed = file.torn;
    let mut kept: Vec<(usize, Vec<u8>)> = Vec::with_capacity(file.lines.len());
    for line in file.lines {
        let task = task_of(&line).ok_or_else(|| {
            format!(
                "{}: a line does not start with a task index",
                path.display()
            )
        })?;
        if keep.is_none_or(|k| k.contains(&task)) {
            kept.push((task, line));
        } else {
            changed = true;
        }
    }
    if sort && kept.windows(2).any(|w| w[0].0 > w[1].0) {
        kept.sort_by_key(|(t, _)| *t);
        changed = true;
    }
    let mut counts = BTreeMap::new();
    for (t, _) in &kept {
        *counts.entry(*t).or_insert(0) += 1;
    }
    if changed {
        let mut bytes = file.header;
        for (_, line) in kept {
            bytes.extend_from_slice(&line);
        }
        write_atomic(path, &bytes)?;
    }
    Ok(counts)
}

struct Files {
    rows: File,
    traces: File,
    prepare: File,
    prepare_trace: File,
    journal: File,
    /// Journal lines in the file (finished tasks), for `status.json`.
    journaled: usize,
}

/// An open results folder being written by a sweep.
pub struct Store {
    dir: PathBuf,
    files: Mutex<Files>,
    done: BTreeSet<usize>,
    shard: [usize; 2],
    tasks: usize,
}

fn open_append(path: &Path) -> Result<File, String> {
    OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| format!("cannot open {}: {e}", path.display()))
}

impl Store {
    /// Starts a new results folder in `dir` (which must not hold a sweep already) for a plan of
    /// `tasks` tasks in this shard.
    pub fn create(
        dir: &Path,
        plan: &PlanRecord,
        config_text: &str,
        shard: [usize; 2],
        tasks: usize,
    ) -> Result<Store, String> {
        if dir.join(PLAN).exists() {
            return Err(format!(
                "{} already holds a sweep: pass --resume to continue it, --force to start it over \
                 (deleting its results), or choose another --out",
                dir.display()
            ));
        }
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create results folder {}: {e}", dir.display()))?;
        write_atomic(&dir.join(CONFIG), config_text.as_bytes())?;
        let plan = PlanRecord {
            shard: Some(shard),
            ..plan.clone()
        };
        write_atomic(&dir.join(PLAN), plan.to_json_text()?.as_bytes())?;
        for (name, header) in [
            (ROWS, csv_header::<Row>()),
            (TRACES, csv_header::<TraceRecord>()),
            (PREPARE, csv_header::<PrepareRecord>()),
            (PREPARE_TRACE, csv_header::<PrepareTraceRecord>()),
            (JOURNAL, csv_header::<JournalRecord>()),
        ] {
            write_atomic(&dir.join(name), &header)?;
        }
        let store = Store::open(dir, BTreeSet::new(), shard, tasks)?;
        store.write_status(0, false)?;
        Ok(store)
    }

    /// Reopens an interrupted results folder: checks that it was started by the same plan and
    /// shard, drops what unfinished tasks left, and returns the store with its finished tasks.
    pub fn resume(
        dir: &Path,
        plan: &PlanRecord,
        shard: [usize; 2],
        tasks: usize,
    ) -> Result<Store, String> {
        let stored = PlanRecord::load(&dir.join(PLAN))
            .map_err(|e| format!("--resume: {} holds no sweep to resume ({e})", dir.display()))?;
        let expected = PlanRecord {
            shard: Some(shard),
            ..plan.clone()
        };
        if stored.shard != expected.shard {
            let show = |s: Option<[usize; 2]>| {
                s.map_or_else(|| "null".to_string(), |[i, n]| format!("[{i},{n}]"))
            };
            return Err(format!(
                "--resume: {} holds shard {} of the sweep, not {}",
                dir.display(),
                show(stored.shard),
                show(expected.shard)
            ));
        }
        if stored != expected {
            return Err(format!(
                "--resume: the sweep in {} was started from a different configuration or datasets (its plan.json differs); resume it with the same config, or choose another --out",
                dir.display()
            ));
        }
        if !crate::integrity::has_checksums(dir)? {
            return Err(format!(
                "--resume: {} was written by an older graspbench (its journal has no checksums); start the sweep again in another folder",
                dir.display()
            ));
        }
        let journal = dir.join(JOURNAL);
        rewrite(&journal, None, false)?;
        let plan_tasks = stored.tasks;
        let records = crate::integrity::journal(dir, shard, plan_tasks)
            .map_err(|e| format!("--resume: {e}"))?;
        let done: BTreeSet<usize> = records.keys().copied().collect();
        for (name, _) in crate::integrity::DATA {
            rewrite(&dir.join(name), Some(&done), false)?;
        }
        crate::integrity::check_data(dir, &records, true)
            .map_err(|e| format!("--resume: {} is inconsistent: {e}", dir.display()))?;
        let journaled = done.len();
        let store = Store::open(dir, done, shard, tasks)?;
        store.write_status(journaled, false)?;
        Ok(store)
    }

    fn open(
        dir: &Path,
        done: BTreeSet<usize>,
        shard: [usize; 2],
        tasks: usize,
    ) -> Result<Store, String> {
        let journaled = done.len();
        Ok(Store {
            dir: dir.to_path_buf(),
            files: Mutex::new(Files {
                rows: open_append(&dir.join(ROWS))?,
                traces: open_append(&dir.join(TRACES))?,
                prepare: open_append(&dir.join(PREPARE))?,
                prepare_trace: open_append(&dir.join(PREPARE_TRACE))?,
                journal: open_append(&dir.join(JOURNAL))?,
                journaled,
            }),
            done,
            shard,
            tasks,
        })
    }

    /// Whether `task` finished in an earlier session.
    pub fn is_done(&self, task: usize) -> bool {
        self.done.contains(&task)
    }

    /// Tasks finished in earlier sessions.
    pub fn done_count(&self) -> usize {
        self.done.len()
    }

    /// Appends one finished task: its data, flushed, then its journal line. `then` runs while the
    /// lock is still held (the test hook that stops a sweep at a known point).
    pub fn append(&self, out: &TaskOutput, then: impl FnOnce()) -> Result<(), String> {
        let rows = csv_body(&out.rows)?;
        let traces = csv_body(&out.traces)?;
        let prepares = csv_body(&out.prepares)?;
        let prepare_traces = csv_body(&out.prepare_traces)?;
        let journal = csv_body(&[JournalRecord {
            task: out.task,
            rows: out.rows.len(),
            traces: out.traces.len(),
            prepares: out.prepares.len(),
            prepare_traces: out.prepare_traces.len(),
            elapsed_ms: out.elapsed_ms,
            rows_fnv: crate::integrity::checksum(&rows),
            traces_fnv: crate::integrity::checksum(&traces),
            prepares_fnv: crate::integrity::checksum(&prepares),
            prepare_traces_fnv: crate::integrity::checksum(&prepare_traces),
        }])?;
        let mut files = self.files.lock().unwrap_or_else(|e| e.into_inner());
        let fail = |name: &str, e: std::io::Error| {
            format!("cannot append to {}: {e}", self.dir.join(name).display())
        };
        files.rows.write_all(&rows).map_err(|e| fail(ROWS, e))?;
        files
            .traces
            .write_all(&traces)
            .map_err(|e| fail(TRACES, e))?;
        files
            .prepare
            .write_all(&prepares)
            .map_err(|e| fail(PREPARE, e))?;
        files
            .prepare_trace
            .write_all(&prepare_traces)
            .map_err(|e| fail(PREPARE_TRACE, e))?;
        files.rows.flush().map_err(|e| fail(ROWS, e))?;
        files.traces.flush().map_err(|e| fail(TRACES, e))?;
        files.prepare.flush().map_err(|e| fail(PREPARE, e))?;
        files
            .prepare_trace
            .flush()
            .map_err(|e| fail(PREPARE_TRACE, e))?;
        files
            .journal
            .write_all(&journal)
            .map_err(|e| fail(JOURNAL, e))?;
        files.journal.flush().map_err(|e| fail(JOURNAL, e))?;
        // Kept current, so that a folder killed mid-sweep says how far it got.
        files.journaled += 1;
        self.write_status(files.journaled, false)?;
        then();
        Ok(())
    }

    /// Sorts every file by task once every task is done, and records the state.
    pub fn finish(&self, complete: bool) -> Result<(), String> {
        let files = self.files.lock().unwrap_or_else(|e| e.into_inner());
        if complete {
            for name in FILES {
                rewrite(&self.dir.join(name), None, true)?;
            }
        }
        self.write_status(files.journaled, complete)
    }

    fn write_status(&self, done: usize, complete: bool) -> Result<(), String> {
        write_json(
            &self.dir.join(STATUS),
            &RunStatus {
                shard: self.shard,
                tasks: self.tasks,
                done,
                complete,
            },
        )
    }
}

/// Reads a folder's completion state.
pub fn read_status(dir: &Path) -> Result<RunStatus, String> {
    let v = read_json(&dir.join(STATUS))?;
    serde_json::from_value(v).map_err(|e| format!("{}: {e}", dir.join(STATUS).display()))
}

/// Appends raw bytes to a file (merging).
pub fn append_bytes(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let mut f = open_append(path)?;
    f.write_all(bytes)
        .map_err(|e| format!("cannot append to {}: {e}", path.display()))
}

/// The data lines of a store file (without its header), for merging.
pub fn data_lines(path: &Path) -> Result<Vec<u8>, String> {
    let file = read_lines(path)?;
    if file.torn {
        return Err(format!("{} ends with a torn line", path.display()));
    }
    Ok(file.lines.concat())
}

/// Starts an empty store file with its header (merging).
pub fn create_file(dir: &Path, name: &str) -> Result<(), String> {
    let header = match name {
        ROWS => csv_header::<Row>(),
        TRACES => csv_header::<TraceRecord>(),
        PREPARE => csv_header::<PrepareRecord>(),
        PREPARE_TRACE => csv_header::<PrepareTraceRecord>(),
        JOURNAL => csv_header::<JournalRecord>(),
        _ => return Err(format!("{name} is not a store file")),
    };
    write_atomic(&dir.join(name), &header)
}

/// Sorts a store file by task (merging).
pub fn sort_file(path: &Path) -> Result<(), String> {
    rewrite(path, None, true).map(|_| ())
}

/// Writes a folder's state (merging).
pub fn write_status_file(dir: &Path, status: &RunStatus) -> Result<(), String> {
    write_json(&dir.join(STATUS), status)
}

/// Writes a JSON file atomically.
pub fn write_json_file(path: &Path, value: &impl Serialize) -> Result<(), String> {
    write_json(path, value)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("graspbench-store-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn output(task: usize, rows: usize) -> TaskOutput {
        TaskOutput {
            task,
            rows: (0..rows)
                .map(|q| Row {
                    task,
                    query: q,
                    run: "r,with comma".into(),
                    ..Row::default()
                })
                .collect(),
            ..TaskOutput::default()
        }
    }

    #[test]
    fn preparation_traces_keep_numeric_fields_per_step() {
        let head = PrepareTraceRecord {
            run: "h".into(),
            ..PrepareTraceRecord::default()
        };
        let rows = [
            serde_json::json!({"insertions": 1, "worst_gap": 0.5, "stop": "gap"}),
            serde_json::json!({"insertions": 2, "worst_gap": 0.25}),
        ];
        let out = PrepareTraceRecord::from_rows(&head, &rows);
        let got: Vec<(usize, &str, f64)> = out
            .iter()
            .map(|r| (r.step, r.metric.as_str(), r.value))
            .collect();
        assert_eq!(
            got,
            [
                (0, "insertions", 1.0),
                (0, "worst_gap", 0.5),
                (1, "insertions", 2.0),
                (1, "worst_gap", 0.25)
            ]
        );
        assert!(out.iter().all(|r| r.run == "h"));
    }

    #[test]
    fn resume_drops_unjournaled_and_torn_lines() {
        let d = dir("resume");
        let plan = PlanRecord {
            name: "t".into(),
            tasks: 3,
            ..PlanRecord::default()
        };
        let store = Store::create(&d, &plan, "name = 't'", [1, 1], 3).unwrap();
        store.append(&output(2, 2), || {}).unwrap();
        store.append(&output(0, 3), || {}).unwrap();
        drop(store);
        // A task killed after writing its rows but before its journal line, with a torn line.
        let body = csv_body(&output(1, 2).rows).unwrap();
        append_bytes(&d.join(ROWS), &body).unwrap();
        append_bytes(&d.join(ROWS), b"1,dataset,gra").unwrap();
        append_bytes(&d.join(JOURNAL), b"1,2,0").unwrap();
        let store = Store::resume(&d, &plan, [1, 1], 3).unwrap();
        assert!(store.is_done(0) && store.is_done(2) && !store.is_done(1));
        store.append(&output(1, 2), || {}).unwrap();
        store.finish(true).unwrap();
        let rows: Vec<Row> = read_csv(&d.join(ROWS)).unwrap();
        let keys: Vec<(usize, usize)> = rows.iter().map(|r| (r.task, r.query)).collect();
        assert_eq!(
            keys,
            [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (2, 0), (2, 1)]
        );
        assert_eq!(rows[0].run, "r,with comma");
        assert!(read_status(&d).unwrap().complete);
        // A different plan is refused.
        let other = PlanRecord {
            name: "u".into(),
            ..PlanRecord::default()
        };
        let e = Store::resume(&d, &other, [1, 1], 3).err().unwrap();
        assert!(e.contains("different configuration"), "{e}");
        let e = Store::create(&d, &plan, "", [1, 1], 3).err().unwrap();
        assert!(e.contains("already holds a sweep"), "{e}");
    }
}

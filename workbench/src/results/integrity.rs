//! Integrity of a results folder: its journal (`tasks.csv`) checked against its data files, the
//! one check behind `sweep --resume`, `merge` and `report`.
//!
//! Each journal line records, for its task, the number of lines and an FNV-1a 64 checksum of the
//! bytes of those lines in each data file (`rows.csv`, `traces.csv`, `prepare.csv`,
//! `prepare_trace.csv`), computed from the very bytes appended. A task's lines keep their order
//! through the final sort (stable) and a merge (copied verbatim), so the checksum of a task's lines
//! in file order holds in every folder the task's lines reach. A folder is consistent when
//!
//! - every journaled task appears once (a duplicated journal line is a second writer or an
//!   edit), belongs to the folder's shard (index ≡ I−1 mod N) and to the plan (index < tasks);
//! - every journaled task has, in each data file, the number of lines and the checksum its
//!   journal line says (a flipped digit anywhere in a task's lines changes its checksum);
//! - and, where the caller asks (a folder that claims to be complete, a shard being merged), no
//!   data line belongs to an unjournaled task.
//!
//! Journals written before checksums existed (their header lacks the checksum columns) are
//! checked for counts only; `--resume` refuses them, as their new lines would not fit the header.
//! The checksum detects accidents (a torn copy, an edited digit, two writers), not forgery.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::store::{self, JournalRecord};

/// The data files with the journal field holding each one's line count and checksum.
type Field = fn(&JournalRecord) -> (usize, &str);

/// The data files, each with its count and checksum in a journal line.
pub const DATA: [(&str, Field); 4] = [
    (store::ROWS, |r| (r.rows, &r.rows_fnv)),
    (store::TRACES, |r| (r.traces, &r.traces_fnv)),
    (store::PREPARE, |r| (r.prepares, &r.prepares_fnv)),
    (store::PREPARE_TRACE, |r| {
        (r.prepare_traces, &r.prepare_traces_fnv)
    }),
];

/// The checksum of a task's lines in one data file (the bytes of the lines, in file order).
pub fn checksum(lines: &[u8]) -> String {
    crate::config::fingerprint(lines)
}

/// Whether the journal of `dir` has checksum columns (it was written by a graspbench that
/// records them).
pub fn has_checksums(dir: &Path) -> Result<bool, String> {
    let path = dir.join(store::JOURNAL);
    let mut r = csv::Reader::from_path(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let header = r
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(header.iter().any(|h| h == "rows_fnv"))
}

/// Reads the journal of `dir`, shard `[i, n]` of a plan of `plan_tasks` tasks: each task once,
/// in the shard, in the plan. Returns the journal lines by task.
pub fn journal(
    dir: &Path,
    shard: [usize; 2],
    plan_tasks: usize,
) -> Result<BTreeMap<usize, JournalRecord>, String> {
    let path = dir.join(store::JOURNAL);
    let [i, n] = shard;
    let mut out = BTreeMap::new();
    for r in store::read_csv::<JournalRecord>(&path)? {
        let task = r.task;
        if task >= plan_tasks {
            return Err(format!(
                "{}: task {task} is journaled, but the plan has {plan_tasks} tasks",
                path.display()
            ));
        }
        if n == 0 || task % n != i - 1 {
            return Err(format!(
                "{}: task {task} is journaled, but it is not in shard {i}/{n}",
                path.display()
            ));
        }
        if out.insert(task, r).is_some() {
            return Err(format!(
                "{}: task {task} is journaled twice (two writers, or an edited file)",
                path.display()
            ));
        }
    }
    Ok(out)
}

/// Checks every data file of `dir` against the journal lines `records`; with `all_journaled`,
/// a data line of a task without a journal line is an error too.
pub fn check_data(
    dir: &Path,
    records: &BTreeMap<usize, JournalRecord>,
    all_journaled: bool,
) -> Result<(), String> {
    for (name, field) in DATA {
        let path = dir.join(name);
        let (lines, torn) = store::task_lines(&path)?;
        if torn && all_journaled {
            return Err(format!(
                "{} ends with a torn line (an unfinished task in a folder said to be complete)",
                path.display()
            ));
        }
        let mut found: BTreeMap<usize, (usize, Vec<u8>)> = BTreeMap::new();
        for (task, line) in lines {
            if !records.contains_key(&task) {
                if all_journaled {
                    return Err(format!(
                        "{}: task {task} has lines but no journal line in {} (an unfinished task in a folder said to be complete)",
                        path.display(),
                        store::JOURNAL
                    ));
                }
                continue;
            }
            let entry = found.entry(task).or_default();
            entry.0 += 1;
            entry.1.extend_from_slice(&line);
        }
        let empty = (0, Vec::new());
        for (task, r) in records {
            let (count, sum) = field(r);
            let (lines, bytes) = found.get(task).unwrap_or(&empty);
            if *lines != count {
                return Err(format!(
                    "{}: task {task} has {lines} lines, its journal line says {count}",
                    path.display()
                ));
            }
            if !sum.is_empty() && checksum(bytes) != sum {
                return Err(format!(
                    "{}: the lines of task {task} do not match their checksum in {} (the file was altered after it was written)",
                    path.display(),
                    store::JOURNAL
                ));
            }
        }
    }
    Ok(())
}

/// The tasks of shard `[i, n]` of a plan of `tasks` tasks.
pub fn shard_tasks(shard: [usize; 2], tasks: usize) -> BTreeSet<usize> {
    let [i, n] = shard;
    (0..tasks).filter(|t| n > 0 && t % n == i - 1).collect()
}

/// Checks a whole folder, shard `[i, n]` of a plan of `plan_tasks` tasks: its journal, and its
/// data files against it; with `complete`, also that every task of the shard is journaled and
/// every data line belongs to a journaled task. Returns the number of journaled tasks.
pub fn check_folder(
    dir: &Path,
    shard: [usize; 2],
    plan_tasks: usize,
    complete: bool,
) -> Result<usize, String> {
    let records = journal(dir, shard, plan_tasks)?;
    if complete {
        let expected = shard_tasks(shard, plan_tasks);
        if records.len() != expected.len() {
            let missing: Vec<String> = expected
                .iter()
                .filter(|t| !records.contains_key(t))
                .take(5)
                .map(ToString::to_string)
                .collect();
            return Err(format!(
                "{}: {} of {} tasks journaled (missing tasks {}{})",
                dir.display(),
                records.len(),
                expected.len(),
                missing.join(", "),
                if expected.len() - records.len() > missing.len() {
                    ", …"
                } else {
                    ""
                }
            ));
        }
    }
    check_data(dir, &records, complete)?;
    Ok(records.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::plan::PlanRecord;
    use crate::store::{Row, Store, TaskOutput};
    use std::path::PathBuf;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "graspbench-integrity-{}-{name}",
            std::process::id()
        ));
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
                    sigma: Some(0.125 + q as f64),
                    ..Row::default()
                })
                .collect(),
            ..TaskOutput::default()
        }
    }

    /// Shard 1 of 2 of a 6-task plan: tasks 0, 2 and 4, the first two written.
    fn folder(name: &str) -> (PathBuf, PlanRecord) {
        let d = dir(name);
        let plan = PlanRecord {
            name: "t".into(),
            tasks: 6,
            ..PlanRecord::default()
        };
        let store = Store::create(&d, &plan, "", [1, 2], 3).unwrap();
        store.append(&output(2, 2), || {}).unwrap();
        store.append(&output(0, 3), || {}).unwrap();
        drop(store);
        (d, plan)
    }

    #[test]
    fn a_consistent_folder_passes_and_counts_its_tasks() {
        let (d, plan) = folder("consistent");
        assert_eq!(check_folder(&d, [1, 2], 6, false).unwrap(), 2);
        let e = check_folder(&d, [1, 2], 6, true).unwrap_err();
        assert!(
            e.contains("2 of 3 tasks journaled (missing tasks 4)"),
            "{e}"
        );
        // status.json is current after every task, before any finish.
        assert_eq!(store::read_status(&d).unwrap().done, 2);
        let store = Store::resume(&d, &plan, [1, 2], 3).unwrap();
        store.append(&output(4, 1), || {}).unwrap();
        store.finish(true).unwrap();
        assert_eq!(check_folder(&d, [1, 2], 6, true).unwrap(), 3);
    }

    /// A duplicated journal line made `status.json` report more tasks done than planned.
    #[test]
    fn a_duplicated_journal_line_is_refused_on_resume() {
        let (d, plan) = folder("duplicate");
        let journal = std::fs::read_to_string(d.join(store::JOURNAL)).unwrap();
        let last = journal.lines().last().unwrap().to_string();
        store::append_bytes(&d.join(store::JOURNAL), format!("{last}\n").as_bytes()).unwrap();
        let e = Store::resume(&d, &plan, [1, 2], 3).err().unwrap();
        assert!(e.contains("task 0 is journaled twice"), "{e}");
        assert!(!e.contains('\n'));
    }

    /// A flipped digit in rows.csv was accepted silently.
    #[test]
    fn a_flipped_digit_in_the_rows_is_refused_on_resume_and_by_the_check() {
        let (d, plan) = folder("flipped");
        let path = d.join(store::ROWS);
        let text = std::fs::read_to_string(&path).unwrap();
        // σ of query 1 is 1.125: change one digit of it in the first task written, task 2.
        assert!(text.contains(",1.125,"), "{text}");
        std::fs::write(&path, text.replacen(",1.125,", ",1.126,", 1)).unwrap();
        let e = check_folder(&d, [1, 2], 6, false).unwrap_err();
        assert!(e.contains("task 2 do not match their checksum"), "{e}");
        let e = Store::resume(&d, &plan, [1, 2], 3).err().unwrap();
        assert!(e.contains("task 2 do not match their checksum"), "{e}");
    }

    #[test]
    fn a_task_outside_the_shard_or_the_plan_is_refused() {
        let (d, _) = folder("outside");
        let e = check_folder(&d, [2, 2], 6, false).unwrap_err();
        assert!(e.contains("not in shard 2/2"), "{e}");
        let e = check_folder(&d, [1, 2], 1, false).unwrap_err();
        assert!(e.contains("the plan has 1 tasks"), "{e}");
    }
}

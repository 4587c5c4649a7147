//! `graspbench merge --out DIR SHARD_DIR…`: joins the results folders of a sweep's shards
//! (`sweep --shard I/N`, for example the tasks of a Slurm job array) into one folder, as if the
//! sweep had run in one piece.
//!
//! The shards must come from the same plan (same config and datasets: their `plan.json` equal but
//! for the shard) and the same code (one git commit in every session of every shard), be exactly
//! shards 1…N of N, none of them being written (a live lock, [`crate::lock`]), and each complete
//! and consistent by its journal ([`crate::integrity`]: every task of the shard journaled once,
//! every data file's lines counted and checksummed as journaled) — `status.json` is not trusted
//! for it. The first failed check is the error, naming the shard's folder and the problem.
//!
//! Their rows are concatenated and sorted by task — tasks are disjoint across shards — so the
//! merged files equal those of an unsharded run apart from the timing columns. The merged
//! provenance keeps every shard's sessions.

use std::path::Path;

use crate::cli::MergeArgs;
use crate::integrity;
use crate::provenance::{self, Provenance};
use crate::results::plan::PlanRecord;
use crate::store::{self, RunStatus};

pub fn run(a: &MergeArgs) -> Result<(), String> {
    merge(&a.out, &a.shards)?;
    println!("merged {} shards → {}", a.shards.len(), a.out.display());
    Ok(())
}

/// Merges `shards` into `out`.
pub fn merge(out: &Path, shards: &[std::path::PathBuf]) -> Result<(), String> {
    let mut plan: Option<PlanRecord> = None;
    let mut count = None;
    let mut seen = std::collections::BTreeSet::new();
    let mut done = 0;
    let mut code: Option<(String, &Path)> = None;
    for dir in shards {
        let mut p = PlanRecord::load(&dir.join(store::PLAN))
            .map_err(|e| format!("{}: not a results folder ({e})", dir.display()))?;
        let status = store::read_status(dir)?;
        let [i, n] = status.shard;
        if let Some(writer) = crate::lock::live_writer(dir) {
            return Err(format!(
                "{}: shard {i}/{n} is being written by {writer}: merge once it has ended",
                dir.display()
            ));
        }
        // The journal, not status.json, says what is done: every task of the shard journaled
        // once, and every data file as its journal says.
        let plan_tasks = p.tasks;
        let journaled = integrity::journal(dir, [i, n], plan_tasks)
            .map_err(|e| format!("shard {i}/{n} is inconsistent: {e}"))?;
        let expected = integrity::shard_tasks([i, n], plan_tasks);
        if journaled.len() != expected.len() {
            return Err(format!(
                "{}: shard {i}/{n} is incomplete ({} of {} tasks done): finish it with `sweep --resume` first",
                dir.display(),
                journaled.len(),
                expected.len()
            ));
        }
        integrity::check_data(dir, &journaled, true)
            .map_err(|e| format!("shard {i}/{n} is inconsistent: {e}"))?;
        // One code for every shard: the commit of every session that wrote it.
        let provenance = Provenance::load(&dir.join(store::PROVENANCE))?;
        for session in &provenance.sessions {
            let commit = &session.git.commit;
            match &code {
                None => code = Some((commit.clone(), dir)),
                Some((first, from)) if first != commit => {
                    return Err(format!(
                        "{}: shard {i}/{n} was written by commit {commit}, {} by {first}: the shards of one sweep must come from the same code",
                        dir.display(),
                        from.display()
                    ));
                }
                Some(_) => {}
            }
        }
        if *count.get_or_insert(n) != n {
            return Err(format!(
                "{}: shard {i}/{n} belongs to a split into {n} parts, the others to {}",
                dir.display(),
                count.unwrap_or(n)
            ));
        }
        if !seen.insert(i) {
            return Err(format!("{}: shard {i}/{n} is given twice", dir.display()));
        }
        p.shard = None;
        match &plan {
            None => plan = Some(p),
            Some(first) if *first != p => {
                return Err(format!(
                    "{}: its plan differs from {}'s (another config or other datasets)",
                    dir.display(),
                    shards[0].display()
                ));
            }
            Some(_) => {}
        }
        done += journaled.len();
    }
    let (Some(mut plan), Some(n)) = (plan, count) else {
        return Err("give at least one shard folder".into());
    };
    let missing: Vec<String> = (1..=n)
        .filter(|i| !seen.contains(i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(format!("missing shards: {}", missing.join(", ")));
    }
    if out.join(store::PLAN).exists() {
        return Err(format!(
            "--out: {} already holds a sweep; choose another folder",
            out.display()
        ));
    }
    crate::config::check_writable(out).map_err(|e| format!("--out: {e}"))?;
    let config = std::fs::read(shards[0].join(store::CONFIG))
        .map_err(|e| format!("{}: {e}", shards[0].join(store::CONFIG).display()))?;
    store::write_atomic(&out.join(store::CONFIG), &config)?;
    plan.shard = Some([1, 1]);
    store::write_atomic(&out.join(store::PLAN), plan.to_json_text()?.as_bytes())?;
    for name in store::FILES {
        store::create_file(out, name)?;
        for dir in shards {
            store::append_bytes(&out.join(name), &store::data_lines(&dir.join(name))?)?;
        }
        store::sort_file(&out.join(name))?;
    }
    let mut provenance = Provenance::new();
    for dir in shards {
        let p = Provenance::load(&dir.join(store::PROVENANCE))?;
        provenance.sessions.extend(p.sessions);
        provenance.merged_from.push(dir.display().to_string());
    }
    provenance.merge = Some(format!(
        "{} ({})",
        provenance::command_line(),
        provenance::now_utc()
    ));
    store::write_json_file(&out.join(store::PROVENANCE), &provenance)?;
    let tasks = plan.tasks;
    store::write_status_file(
        out,
        &RunStatus {
            shard: [1, 1],
            tasks,
            done,
            complete: done == tasks,
        },
    )
}

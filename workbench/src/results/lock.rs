//! The writer's lock of a results folder: one `sweep` writes a folder at a time, whatever the
//! number of jobs pointed at it (a job array submitted twice, a task resubmitted while the first
//! attempt still runs).
//!
//! The lock is the file `lock` in the folder, created atomically with its content (a file of the
//! writer's own hard-linked to that name, which fails if the name exists: exactly one of two
//! writers starting together gets it, on NFS too) before the writer looks at the folder's plan,
//! and holding who writes: host, pid, the pid's start time, the date, the Slurm job and array task. A second
//! writer finding a live lock exits with one line naming the writer. The writer refreshes the
//! file's modification time every [`REFRESH`] and deletes it when it ends; a lock left by a
//! killed writer is *stale* and taken over when
//!
//! - its host is this host and its pid is gone (or now belongs to a process started at another
//!   time: a reused pid) — decided from `/proc`, where there is one;
//! - it was written by the same Slurm job as the one now starting (`SLURM_JOB_ID` equal): a
//!   requeued job restarts, possibly on another node, after its previous run ended, and Slurm
//!   never runs one job twice at once;
//! - otherwise, when it has not been refreshed for [`STALE_AFTER`] (the clocks of hosts sharing a
//!   file system are assumed to agree within a minute, as NTP keeps them).
//!
//! Taking over renames the stale file to a name of the taker's own and checks that what it moved
//! is the lock it judged stale, so two writers recovering one folder at once do not both win.
//! The lock is advisory: `merge` refuses a folder with a live lock, `report` does not look.

use std::fs::{File, OpenOptions};
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, RecvTimeoutError, Sender};
use std::thread::JoinHandle;
use std::time::{Duration, SystemTime};

use serde::{Deserialize, Serialize};

/// The lock file's name inside a results folder.
pub const LOCK: &str = "lock";

/// How often a writer refreshes its lock's modification time.
pub const REFRESH: Duration = Duration::from_secs(20);

/// A lock not refreshed for this long, on another host and from another job, is stale (six
/// missed refreshes: a writer stopped by the scheduler for less than that keeps its lock).
pub const STALE_AFTER: Duration = Duration::from_secs(120);

/// What a lock file says about its writer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Holder {
    /// Host name.
    pub host: String,
    /// Process id.
    pub pid: u32,
    /// The process's start time in clock ticks since boot (`/proc/PID/stat`, field 22), to tell a
    /// reused pid; `None` where there is no `/proc`.
    pub pid_start: Option<u64>,
    /// UTC date the lock was taken.
    pub since: String,
    /// `SLURM_JOB_ID` of the writer, if it ran under Slurm.
    pub slurm_job_id: Option<String>,
    /// `SLURM_ARRAY_TASK_ID` of the writer.
    pub slurm_array_task_id: Option<String>,
}

impl Holder {
    /// This process.
    pub fn me() -> Holder {
        let pid = std::process::id();
        Holder {
            host: crate::provenance::host().hostname,
            pid,
            pid_start: pid_start(pid),
            since: crate::provenance::now_utc(),
            slurm_job_id: std::env::var("SLURM_JOB_ID").ok(),
            slurm_array_task_id: std::env::var("SLURM_ARRAY_TASK_ID").ok(),
        }
    }

    fn describe(&self) -> String {
        let mut s = format!("pid {} on {} since {}", self.pid, self.host, self.since);
        if let Some(job) = &self.slurm_job_id {
            s.push_str(&format!(" (Slurm job {job}"));
            if let Some(task) = &self.slurm_array_task_id {
                s.push_str(&format!(", array task {task}"));
            }
            s.push(')');
        }
        s
    }
}

/// The start time of process `pid` (clock ticks since boot), from `/proc/PID/stat`.
fn pid_start(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count from its end.
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(19)?.parse().ok()
}

/// Whether the writer `h` is certainly gone (its lock stale); `false` if it may be alive.
fn gone(h: &Holder, me: &Holder, age: Option<Duration>) -> bool {
    if h.host == me.host && Path::new("/proc/self/stat").exists() {
        // Gone, or its pid now belongs to a process started at another time.
        return match pid_start(h.pid) {
            None => true,
            Some(start) => h.pid_start.is_some_and(|s| s != start),
        };
    }
    if h.slurm_job_id.is_some() && h.slurm_job_id == me.slurm_job_id {
        return true;
    }
    age.is_some_and(|a| a > STALE_AFTER)
}

/// The time since `path` was last modified (`None` if unknown or in the future).
fn age(path: &Path) -> Option<Duration> {
    let modified = std::fs::metadata(path).ok()?.modified().ok()?;
    SystemTime::now().duration_since(modified).ok()
}

/// The held lock of one results folder; released (the file deleted) when dropped.
pub struct WriterLock {
    path: PathBuf,
    me: Holder,
    stop: Option<Sender<()>>,
    refresher: Option<JoinHandle<()>>,
}

impl WriterLock {
    /// Takes the lock of `dir` (created if missing), or fails with one line naming the writer
    /// that holds it.
    pub fn acquire(dir: &Path) -> Result<WriterLock, String> {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create results folder {}: {e}", dir.display()))?;
        let path = dir.join(LOCK);
        let me = Holder::me();
        let text = serde_json::to_string(&me).map_err(|e| e.to_string())? + "\n";
        // The lock appears with its content: written to a file of this process's own, then
        // hard-linked to the lock's name, which fails if the name exists (atomic, NFS included).
        let mine = path.with_extension(format!("new-{}", std::process::id()));
        let linked = File::create(&mine)
            .and_then(|mut f| f.write_all(text.as_bytes()).and_then(|()| f.sync_all()))
            .map_err(|e| format!("cannot write {}: {e}", mine.display()))
            .and_then(|()| link(dir, &path, &mine, &me));
        let _ = std::fs::remove_file(&mine);
        Ok(WriterLock::start(path, me, linked?))
    }

    fn start(path: PathBuf, me: Holder, file: File) -> WriterLock {
        let (stop, wake) = mpsc::channel::<()>();
        let refresher = std::thread::Builder::new()
            .name("lock-refresh".into())
            .spawn(move || {
                loop {
                    match wake.recv_timeout(REFRESH) {
                        Err(RecvTimeoutError::Timeout) => {
                            let _ = file.set_modified(SystemTime::now());
                        }
                        _ => return,
                    }
                }
            })
            .ok();
        WriterLock {
            path,
            me,
            stop: Some(stop),
            refresher,
        }
    }
}

/// Links `mine` (the new lock's content) to the lock's name `path` in `dir`, taking over a stale
/// lock; returns the lock file opened for its refreshes.
fn link(dir: &Path, path: &Path, mine: &Path, me: &Holder) -> Result<File, String> {
    // Two rounds: the second follows the removal of a stale lock.
    for _ in 0..2 {
        match std::fs::hard_link(mine, path) {
            Ok(()) => {
                return OpenOptions::new()
                    .write(true)
                    .open(path)
                    .map_err(|e| format!("cannot open {}: {e}", path.display()));
            }
            Err(e) if e.kind() == ErrorKind::AlreadyExists => {}
            Err(e) => return Err(format!("cannot create {}: {e}", path.display())),
        }
        let found = std::fs::read_to_string(path);
        let holder: Option<Holder> = found
            .as_ref()
            .ok()
            .and_then(|t| serde_json::from_str(t).ok());
        let Some(holder) = holder else {
            // Not a lock this graspbench can read (another version's, or damaged): only its
            // age can tell whether a writer still refreshes it.
            if found.is_err() || age(path).is_none_or(|a| a <= STALE_AFTER) {
                return Err(format!(
                    "{} is being written by another graspbench (its lock file {} is unreadable); if no writer runs, delete the lock file",
                    dir.display(),
                    path.display()
                ));
            }
            take_over(path, found.as_deref().unwrap_or(""))?;
            continue;
        };
        if !gone(&holder, me, age(path)) {
            return Err(format!(
                "{} is being written by {} (lock file {}): one writer per results folder; wait for it, or delete the lock file if that writer is gone",
                dir.display(),
                holder.describe(),
                path.display()
            ));
        }
        take_over(path, found.as_deref().unwrap_or(""))?;
    }
    Err(format!(
        "{}: another writer took the lock while a stale one was removed; try again",
        dir.display()
    ))
}

/// Removes the stale lock at `path` whose text was `judged`: renamed to a name of this process's
/// own first, so that of two writers recovering it only one moves it, and put back if what was
/// moved is not what was judged (another writer's fresh lock).
fn take_over(path: &Path, judged: &str) -> Result<(), String> {
    let mine = path.with_extension(format!("stale-{}", std::process::id()));
    match std::fs::rename(path, &mine) {
        Ok(()) => {}
        // Someone else moved it first: try to create ours again.
        Err(e) if e.kind() == ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(format!("cannot remove stale lock {}: {e}", path.display())),
    }
    let moved = std::fs::read_to_string(&mine).unwrap_or_default();
    if moved != judged {
        let _ = std::fs::hard_link(&mine, path);
        let _ = std::fs::remove_file(&mine);
        return Err(format!(
            "{}: another writer took the lock while a stale one was removed",
            path.parent().unwrap_or(path).display()
        ));
    }
    let _ = std::fs::remove_file(&mine);
    Ok(())
}

impl Drop for WriterLock {
    fn drop(&mut self) {
        drop(self.stop.take());
        if let Some(t) = self.refresher.take() {
            let _ = t.join();
        }
        // Delete only a lock that is still ours.
        let ours = std::fs::read_to_string(&self.path)
            .ok()
            .and_then(|t| serde_json::from_str::<Holder>(&t).ok())
            .is_some_and(|h| h == self.me);
        if ours {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// The live writer of `dir`, if a lock file names one that may be running (for `merge`).
pub fn live_writer(dir: &Path) -> Option<String> {
    let path = dir.join(LOCK);
    let text = std::fs::read_to_string(&path).ok()?;
    let me = Holder::me();
    match serde_json::from_str::<Holder>(&text) {
        Ok(h) => (!gone(&h, &me, age(&path))).then(|| h.describe()),
        Err(_) => age(&path)
            .is_none_or(|a| a <= STALE_AFTER)
            .then(|| "a writer (unreadable lock file)".to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("graspbench-lock-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_second_writer_is_refused_and_a_released_lock_is_free() {
        let d = dir("second");
        let lock = WriterLock::acquire(&d).unwrap();
        let e = WriterLock::acquire(&d).err().unwrap();
        assert!(e.contains("is being written by pid"), "{e}");
        assert!(!e.contains('\n'));
        assert!(live_writer(&d).is_some());
        drop(lock);
        assert!(!d.join(LOCK).exists());
        assert!(live_writer(&d).is_none());
        drop(WriterLock::acquire(&d).unwrap());
    }

    #[test]
    fn a_lock_of_a_dead_process_on_this_host_is_taken_over() {
        let d = dir("dead");
        std::fs::create_dir_all(&d).unwrap();
        // A pid that exists no more: a child that has exited and been reaped.
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id();
        child.wait().unwrap();
        let dead = Holder {
            pid,
            pid_start: Some(1),
            ..Holder::me()
        };
        std::fs::write(d.join(LOCK), serde_json::to_string(&dead).unwrap()).unwrap();
        assert!(live_writer(&d).is_none());
        let lock = WriterLock::acquire(&d).unwrap();
        let now: Holder =
            serde_json::from_str(&std::fs::read_to_string(d.join(LOCK)).unwrap()).unwrap();
        assert_eq!(now.pid, std::process::id());
        drop(lock);
    }

    #[test]
    fn a_reused_pid_is_stale_and_another_hosts_lock_is_live_until_it_ages() {
        let me = Holder::me();
        let reused = Holder {
            pid_start: me.pid_start.map(|s| s + 1),
            ..me.clone()
        };
        if me.pid_start.is_some() {
            assert!(gone(&reused, &me, None));
            assert!(!gone(&me, &me, None));
        }
        let remote = Holder {
            host: format!("{}-elsewhere", me.host),
            ..me.clone()
        };
        let me_outside_slurm = Holder {
            slurm_job_id: None,
            ..me.clone()
        };
        let remote = Holder {
            slurm_job_id: None,
            ..remote
        };
        assert!(!gone(
            &remote,
            &me_outside_slurm,
            Some(Duration::from_secs(5))
        ));
        assert!(!gone(&remote, &me_outside_slurm, None));
        assert!(gone(&remote, &me_outside_slurm, Some(STALE_AFTER * 2)));
        // A requeued Slurm job takes over its own earlier lock at once, wherever it ran.
        let job = |id: &str| Holder {
            slurm_job_id: Some(id.into()),
            ..remote.clone()
        };
        let requeued = Holder {
            slurm_job_id: Some("77".into()),
            ..me_outside_slurm.clone()
        };
        assert!(gone(&job("77"), &requeued, Some(Duration::from_secs(1))));
        assert!(!gone(&job("78"), &requeued, Some(Duration::from_secs(1))));
    }
}

//! A results folder: the files a sweep (or a merge) writes, their typed records, and
//! [`Results::load`], the one reader every consumer (`report`, `plot`, `reproduce`) goes through.
//!
//! | module | what |
//! |---|---|
//! | [`plan`] | `plan.json`: [`plan::PlanRecord`], written and read as one type |
//! | [`rows`] | the CSV records (`rows.csv`, `traces.csv`, `prepare.csv`, `prepare_trace.csv`, `tasks.csv`), their leading columns built from one [`rows::TaskKey`] |
//! | [`store`] | writing: append under a lock, the journal, `--resume`, the final sort |
//! | [`provenance`] | `provenance.json`: who ran what, where, from which commit |
//! | [`integrity`] | the journal checked against the data: each task once, line counts and checksums per data file |
//! | [`lock`] | the one-writer lock of a folder being written (host, pid, Slurm job; stale locks taken over) |

pub mod integrity;
pub mod lock;
pub mod plan;
pub mod provenance;
pub mod rows;
pub mod store;

use std::collections::BTreeMap;
use std::path::Path;

use grasp_solvers::{Magnitude, SolverKind};

use plan::{PlanRecord, RunRecord};
use provenance::Provenance;
use rows::{Mode, PrepareRecord, PrepareTraceRecord, QueryKind, Row, TraceRecord};

/// A results folder, read.
#[derive(Debug, Clone)]
pub struct Results {
    /// `plan.json`.
    pub plan: PlanRecord,
    /// Magnitudes in plan order.
    pub magnitudes: Vec<Magnitude>,
    /// Runs in plan order.
    pub runs: Vec<RunRecord>,
    /// `rows.csv`.
    pub rows: Vec<Row>,
    /// `traces.csv` (empty when absent).
    pub traces: Vec<TraceRecord>,
    /// `prepare.csv` (empty when absent).
    pub prepares: Vec<PrepareRecord>,
    /// `prepare_trace.csv` (empty when absent).
    pub prepare_traces: Vec<PrepareTraceRecord>,
    /// Where the data come from, for captions: `every-solver (commit 0891f53a, 2 threads)`.
    pub source: String,
}

/// A file of the store, or nothing if the folder has none.
fn optional<T: for<'de> serde::Deserialize<'de>>(dir: &Path, name: &str) -> Result<Vec<T>, String> {
    let path = dir.join(name);
    if path.exists() {
        store::read_csv(&path)
    } else {
        Ok(Vec::new())
    }
}

/// Reads a folder's plan, with the error every reader gives for a folder without one.
pub fn load_plan(dir: &Path) -> Result<PlanRecord, String> {
    if !dir.join(store::PLAN).exists() {
        return Err(format!(
            "{} is not a results folder (no {})",
            dir.display(),
            store::PLAN
        ));
    }
    PlanRecord::load(&dir.join(store::PLAN))
}

impl Results {
    /// Reads the folder a sweep (or a merge) wrote.
    pub fn load(dir: &Path) -> Result<Results, String> {
        let plan = load_plan(dir)?;
        let name = plan.name.clone();
        let complete = store::read_status(dir).is_ok_and(|s| s.complete);
        let mut source = name.clone();
        if let Ok(p) = Provenance::load(&dir.join(store::PROVENANCE))
            && let Some(s) = p.sessions.first()
        {
            let commit = &s.git.commit[..s.git.commit.len().min(8)];
            let dirty = if s.git.dirty == Some(true) {
                ", modified tree"
            } else {
                ""
            };
            source = format!(
                "{name} (commit {commit}{dirty}, {}, {} thread{})",
                s.host.cpu.trim(),
                s.threads,
                if s.threads == 1 { "" } else { "s" }
            );
        }
        if !complete {
            source += ", incomplete: finished tasks only";
        }
        Ok(Results {
            magnitudes: plan.magnitudes.clone(),
            runs: plan.runs.clone(),
            plan,
            rows: store::read_csv(&dir.join(store::ROWS))?,
            traces: optional(dir, store::TRACES)?,
            prepares: optional(dir, store::PREPARE)?,
            prepare_traces: optional(dir, store::PREPARE_TRACE)?,
            source,
        })
    }

    /// The run labelled `label`.
    pub fn run(&self, label: &str) -> Option<&RunRecord> {
        self.runs.iter().find(|r| r.label == label)
    }

    /// The runs of `solver`, in plan order.
    pub fn runs_of(&self, solver: SolverKind) -> impl Iterator<Item = &RunRecord> + '_ {
        self.runs.iter().filter(move |r| r.solver == solver)
    }

    /// Cold-start answers of `run` to independent queries (directions and task wrenches, not
    /// trajectories), under `magnitude` (`None`: every magnitude).
    pub fn cold_rows<'a>(
        &'a self,
        run: &'a str,
        magnitude: Option<Magnitude>,
    ) -> impl Iterator<Item = &'a Row> + 'a {
        self.rows.iter().filter(move |r| {
            r.run == run
                && r.mode == Mode::Cold
                && r.query_kind != QueryKind::Trajectories
                && magnitude.is_none_or(|m| r.magnitude == m)
        })
    }

    /// Every build trace of `solver`'s runs: one per task, run and mode, steps in order, each
    /// step's metrics by name.
    pub fn build_traces(&self, solver: SolverKind) -> Vec<BuildTrace> {
        let mut by_key: BTreeMap<(usize, String, Mode), BuildTrace> = BTreeMap::new();
        for r in self.prepare_traces.iter().filter(|r| r.solver == solver) {
            let t = by_key
                .entry((r.task, r.run.clone(), r.mode))
                .or_insert_with(|| BuildTrace {
                    task: r.task,
                    magnitude: r.magnitude,
                    run: r.run.clone(),
                    steps: Vec::new(),
                });
            if t.steps.len() <= r.step {
                t.steps.resize_with(r.step + 1, BTreeMap::new);
            }
            t.steps[r.step].insert(r.metric.clone(), r.value);
        }
        by_key.into_values().collect()
    }
}

/// One preparation trace (a hierarchy's build): its steps' metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildTrace {
    /// Task.
    pub task: usize,
    /// Magnitude.
    pub magnitude: Magnitude,
    /// Run label.
    pub run: String,
    /// Metrics per step.
    pub steps: Vec<BTreeMap<String, f64>>,
}

impl BuildTrace {
    /// `(x, y)` of every step that has both metrics.
    pub fn series(&self, x: &str, y: &str) -> Vec<(f64, f64)> {
        self.steps
            .iter()
            .filter_map(|s| Some((*s.get(x)?, *s.get(y)?)))
            .collect()
    }

    /// A metric of the last step.
    pub fn last(&self, metric: &str) -> Option<f64> {
        self.steps.last().and_then(|s| s.get(metric).copied())
    }
}

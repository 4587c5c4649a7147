//! The records of a results folder's CSV files, typed: one struct per file, the closed sets of
//! values (solver, magnitude, mode, query kind, statuses) as enums written as the strings the
//! files have always held, so that every folder written before reads back unchanged.
//!
//! Every record starts with the columns of a [`TaskKey`] (task, dataset, grasp, magnitude, run,
//! solver, mode; some also the grasp's contact count). The csv crate cannot serialize a
//! `#[serde(flatten)]`ed struct, so the key's fields are repeated in each record and one key
//! value builds them all ([`TaskKey::row`], [`TaskKey::trace`], [`TaskKey::prepare`],
//! [`TaskKey::prepare_trace`]).

use std::fmt;
use std::str::FromStr;

use grasp_solvers::{Magnitude, Solution, SolverKind, Status, Verification};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

pub use crate::data::dataset::QueryKind;

/// Values written by name and read back through [`FromStr`] (library enums the workbench cannot
/// give serde impls of their own).
pub trait Named: Copy + FromStr<Err = String> {
    /// The name written in files.
    fn name(self) -> &'static str;
}

impl Named for SolverKind {
    fn name(self) -> &'static str {
        SolverKind::name(self)
    }
}

impl Named for Magnitude {
    fn name(self) -> &'static str {
        Magnitude::name(self)
    }
}

/// `#[serde(with = "by_name")]`: a [`Named`] field as its name.
pub mod by_name {
    use super::{Deserialize, Deserializer, Named, Serializer};

    /// Writes the name.
    pub fn serialize<T: Named, S: Serializer>(value: &T, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(value.name())
    }

    /// Reads a name back.
    pub fn deserialize<'de, T: Named, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

/// How a run answered a query: cold, or warm-started from its previous answer.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// From scratch.
    #[default]
    Cold,
    /// From the previous answer of the same trajectory.
    Warm,
}

impl Mode {
    /// The name written in files.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Cold => "cold",
            Mode::Warm => "warm",
        }
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The status of a row: the solver's own, or why there is none.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum RowStatus {
    /// The solve ran and ended so (written as the library's status name).
    Solver(Status),
    /// The solver returned an error (`error`; the message in the row's note). The default: a
    /// row not yet answered.
    #[default]
    Error,
    /// The run's preparation failed, so it answered nothing (`prepare-failed`).
    PrepareFailed,
}

impl RowStatus {
    /// The name written in files.
    pub fn name(self) -> &'static str {
        match self {
            RowStatus::Solver(s) => s.name(),
            RowStatus::Error => "error",
            RowStatus::PrepareFailed => "prepare-failed",
        }
    }

    /// A success as the report counts it: `solved`, σ within the accuracy of σ*.
    pub fn is_success(self) -> bool {
        matches!(self, RowStatus::Solver(s) if s.is_solved())
    }

    /// An answer with a σ to measure against σ* (solved, approximate, relaxed or reduced
    /// accuracy; see [`Status::has_answer`]).
    pub fn has_answer(self) -> bool {
        matches!(self, RowStatus::Solver(s) if s.has_answer())
    }
}

impl fmt::Display for RowStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RowStatus {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "error" => Ok(RowStatus::Error),
            "prepare-failed" => Ok(RowStatus::PrepareFailed),
            _ => serde_json::from_value(serde_json::Value::String(s.to_string()))
                .map(RowStatus::Solver)
                .map_err(|_| format!("unknown row status '{s}'")),
        }
    }
}

impl Serialize for RowStatus {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for RowStatus {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

/// Whether a run's preparation succeeded.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PrepareStatus {
    /// Prepared.
    #[default]
    Ok,
    /// The preparation returned an error (the message in the record's note).
    Failed,
}

/// The leading columns every record of one run within one task shares.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskKey {
    /// Task index (the sort key).
    pub task: usize,
    /// Dataset name.
    pub dataset: String,
    /// Grasp id.
    pub grasp: String,
    /// Contacts of the grasp.
    pub contacts: usize,
    /// Magnitude.
    pub magnitude: Magnitude,
    /// Run label.
    pub run: String,
    /// The run's solver.
    pub solver: SolverKind,
    /// Cold or warm.
    pub mode: Mode,
}

impl Default for TaskKey {
    /// A placeholder key (tests, and the header line of each file).
    fn default() -> Self {
        TaskKey {
            task: 0,
            dataset: String::new(),
            grasp: String::new(),
            contacts: 0,
            magnitude: Magnitude::ALL[0],
            run: String::new(),
            solver: SolverKind::ALL[0],
            mode: Mode::Cold,
        }
    }
}

impl TaskKey {
    /// A query row of this run, everything after the query's position empty.
    pub fn row(&self, query_kind: QueryKind, query: usize, step: Option<usize>) -> Row {
        Row {
            task: self.task,
            dataset: self.dataset.clone(),
            grasp: self.grasp.clone(),
            contacts: self.contacts,
            magnitude: self.magnitude,
            run: self.run.clone(),
            solver: self.solver,
            mode: self.mode,
            query_kind,
            query,
            step,
            status: RowStatus::default(),
            sigma: None,
            lower_bound: None,
            upper_bound: None,
            gap: None,
            reference: None,
            reference_status: String::new(),
            rel_error: None,
            residual: None,
            cone_violation: None,
            iterations: 0,
            oracle_calls: 0,
            facets_visited: 0,
            located_gap: None,
            time_us: 0.0,
            note: String::new(),
        }
    }

    /// A trace step of this run on one query, everything after the query's position empty.
    pub fn trace(&self, query_kind: QueryKind, query: usize, step: Option<usize>) -> TraceRecord {
        TraceRecord {
            task: self.task,
            dataset: self.dataset.clone(),
            grasp: self.grasp.clone(),
            magnitude: self.magnitude,
            run: self.run.clone(),
            solver: self.solver,
            mode: self.mode,
            query_kind,
            query,
            step,
            source: String::new(),
            k: 0,
            iterations: 0,
            oracle_calls: 0,
            status: None,
            sigma: None,
            lower_bound: None,
            upper_bound: None,
            gap: None,
            reference: None,
            rel_error: None,
            time_us: 0.0,
        }
    }

    /// The preparation record of this run.
    pub fn prepare(&self, status: PrepareStatus) -> PrepareRecord {
        PrepareRecord {
            task: self.task,
            dataset: self.dataset.clone(),
            grasp: self.grasp.clone(),
            contacts: self.contacts,
            magnitude: self.magnitude,
            run: self.run.clone(),
            solver: self.solver,
            mode: self.mode,
            status,
            prepare_us: 0.0,
            memory_bytes: 0,
            peak_bytes: 0,
            note: String::new(),
        }
    }

    /// A preparation-trace record of this run (step 0, no metric yet).
    pub fn prepare_trace(&self) -> PrepareTraceRecord {
        PrepareTraceRecord {
            task: self.task,
            dataset: self.dataset.clone(),
            grasp: self.grasp.clone(),
            magnitude: self.magnitude,
            run: self.run.clone(),
            solver: self.solver,
            mode: self.mode,
            step: 0,
            metric: String::new(),
            value: 0.0,
        }
    }
}

/// One run's answer to one query (`rows.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Task index (the sort key).
    pub task: usize,
    /// Dataset name.
    pub dataset: String,
    /// Grasp id.
    pub grasp: String,
    /// Contacts of the grasp.
    pub contacts: usize,
    /// Magnitude.
    #[serde(with = "by_name")]
    pub magnitude: Magnitude,
    /// Run label.
    pub run: String,
    /// Solver name.
    #[serde(with = "by_name")]
    pub solver: SolverKind,
    /// `cold`, or `warm` (warm-started from the previous answer).
    pub mode: Mode,
    /// `directions`, `tasks` or `trajectories`.
    pub query_kind: QueryKind,
    /// Index of the query in its kind (the trajectory's index for trajectories).
    pub query: usize,
    /// Step along the trajectory (trajectories only).
    pub step: Option<usize>,
    /// Solver status; `error` for a solver error, `prepare-failed` if preparation failed.
    pub status: RowStatus,
    /// σ as the solver reported it.
    pub sigma: Option<f64>,
    /// Certified lower bound.
    pub lower_bound: Option<f64>,
    /// Certified upper bound.
    pub upper_bound: Option<f64>,
    /// Certified relative gap `upper/lower − 1`.
    pub gap: Option<f64>,
    /// σ* from the reference.
    pub reference: Option<f64>,
    /// `ok`, `disagrees` (SOCP outside ray shooting's certified interval) or `failed`.
    pub reference_status: String,
    /// `|σ − σ*| / σ*`.
    pub rel_error: Option<f64>,
    /// Equilibrium residual from `verify` (relative, scaled coordinates).
    pub residual: Option<f64>,
    /// Worst cone violation from `verify` (relative to σ).
    pub cone_violation: Option<f64>,
    /// Iterations.
    pub iterations: usize,
    /// Oracle calls.
    pub oracle_calls: usize,
    /// Facets visited (methods with a precomputed polytope).
    pub facets_visited: usize,
    /// Certified gap of the located facet before refinement.
    pub located_gap: Option<f64>,
    /// Wall time of the solve (µs), on one thread.
    pub time_us: f64,
    /// The error message for `error` and `prepare-failed` rows.
    pub note: String,
}

impl Row {
    /// Records a solve's answer: its status, σ, bounds and effort, the relative error against
    /// σ* (when σ* > 0), and `verify`'s residual and cone violation of its forces (`check`, when
    /// it returned forces). The one place both `sweep` and `bench` fill a row from a solution.
    pub fn record(&mut self, sol: &Solution, sigma_star: Option<f64>, check: Option<Verification>) {
        self.status = RowStatus::Solver(sol.status);
        self.sigma = sol.sigma;
        self.lower_bound = sol.lower_bound;
        self.upper_bound = sol.upper_bound;
        self.gap = sol.relative_gap();
        self.iterations = sol.iterations;
        self.oracle_calls = sol.oracle_calls;
        self.facets_visited = sol.facets_visited;
        self.located_gap = sol.located_gap;
        if let (Some(s), Some(star)) = (sol.sigma, sigma_star)
            && star > 0.0
        {
            self.rel_error = Some((s - star).abs() / star);
        }
        if let Some(v) = check {
            self.residual = Some(v.residual);
            self.cone_violation = Some(v.cone_violation);
        }
    }
}

impl Default for Row {
    fn default() -> Self {
        TaskKey::default().row(QueryKind::Directions, 0, None)
    }
}

/// One step of a convergence trace (`traces.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceRecord {
    /// Task index.
    pub task: usize,
    /// Dataset name.
    pub dataset: String,
    /// Grasp id.
    pub grasp: String,
    /// Magnitude.
    #[serde(with = "by_name")]
    pub magnitude: Magnitude,
    /// Run label.
    pub run: String,
    /// Solver name.
    #[serde(with = "by_name")]
    pub solver: SolverKind,
    /// `cold` or `warm`.
    pub mode: Mode,
    /// Query kind.
    pub query_kind: QueryKind,
    /// Query index.
    pub query: usize,
    /// Trajectory step.
    pub step: Option<usize>,
    /// `native`, `budget` or `facet` (see `trace`).
    pub source: String,
    /// Step number from 1 (the iteration budget for budget traces).
    pub k: usize,
    /// The solver's iteration count at this step.
    pub iterations: usize,
    /// Oracle calls so far.
    pub oracle_calls: usize,
    /// Status of the budget-k solve (empty for native traces).
    pub status: Option<Status>,
    /// σ of the forces held.
    pub sigma: Option<f64>,
    /// Certified lower bound.
    pub lower_bound: Option<f64>,
    /// Certified upper bound.
    pub upper_bound: Option<f64>,
    /// `upper/lower − 1`.
    pub gap: Option<f64>,
    /// σ*.
    pub reference: Option<f64>,
    /// `|σ − σ*| / σ*` of the σ held.
    pub rel_error: Option<f64>,
    /// Native: µs since the solve started; budget: µs of the budget-k solve.
    pub time_us: f64,
}

impl Default for TraceRecord {
    fn default() -> Self {
        TaskKey::default().trace(QueryKind::Directions, 0, None)
    }
}

/// One preparation of one run for one task (`prepare.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrepareRecord {
    /// Task index.
    pub task: usize,
    /// Dataset name.
    pub dataset: String,
    /// Grasp id.
    pub grasp: String,
    /// Contacts.
    pub contacts: usize,
    /// Magnitude.
    #[serde(with = "by_name")]
    pub magnitude: Magnitude,
    /// Run label.
    pub run: String,
    /// Solver name.
    #[serde(with = "by_name")]
    pub solver: SolverKind,
    /// `cold` or `warm`.
    pub mode: Mode,
    /// `ok` or `failed`.
    pub status: PrepareStatus,
    /// Wall time of the preparation (µs).
    pub prepare_us: f64,
    /// Heap bytes the prepared solver holds (allocated minus freed during preparation, on the
    /// preparing thread).
    pub memory_bytes: i64,
    /// Peak heap bytes during preparation.
    pub peak_bytes: u64,
    /// The error message of a failed preparation.
    pub note: String,
}

impl Default for PrepareRecord {
    fn default() -> Self {
        TaskKey::default().prepare(PrepareStatus::Ok)
    }
}

/// One number of one step of a preparation trace (for example the worst gap after the 40th
/// insertion of a hierarchy build): long format, so that any method's trace fits
/// (`prepare_trace.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrepareTraceRecord {
    /// Task index.
    pub task: usize,
    /// Dataset name.
    pub dataset: String,
    /// Grasp id.
    pub grasp: String,
    /// Magnitude.
    #[serde(with = "by_name")]
    pub magnitude: Magnitude,
    /// Run label.
    pub run: String,
    /// Solver name.
    #[serde(with = "by_name")]
    pub solver: SolverKind,
    /// `cold` or `warm`.
    pub mode: Mode,
    /// Step of the preparation, from 0 (the method's own numbering is among the metrics).
    pub step: usize,
    /// The field of the method's trace row.
    pub metric: String,
    /// Its value.
    pub value: f64,
}

impl Default for PrepareTraceRecord {
    fn default() -> Self {
        TaskKey::default().prepare_trace()
    }
}

impl PrepareTraceRecord {
    /// The long-format records of a method's trace rows (JSON objects; their numeric fields
    /// become metrics, other fields are left out).
    pub fn from_rows(
        head: &PrepareTraceRecord,
        rows: &[serde_json::Value],
    ) -> Vec<PrepareTraceRecord> {
        let mut out = Vec::new();
        for (step, row) in rows.iter().enumerate() {
            let Some(fields) = row.as_object() else {
                continue;
            };
            for (metric, value) in fields {
                if let Some(value) = value.as_f64() {
                    out.push(PrepareTraceRecord {
                        step,
                        metric: metric.clone(),
                        value,
                        ..head.clone()
                    });
                }
            }
        }
        out
    }
}

/// The journal line of a finished task (`tasks.csv`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JournalRecord {
    /// Task index.
    pub task: usize,
    /// Rows written.
    pub rows: usize,
    /// Trace rows written.
    pub traces: usize,
    /// Preparation rows written.
    pub prepares: usize,
    /// Preparation-trace rows written.
    pub prepare_traces: usize,
    /// Wall time of the task (ms).
    pub elapsed_ms: f64,
    /// FNV-1a 64 checksum of the task's lines in `rows.csv` ([`crate::integrity`]; empty in
    /// journals written before checksums).
    #[serde(default)]
    pub rows_fnv: String,
    /// Checksum of its lines in `traces.csv`.
    #[serde(default)]
    pub traces_fnv: String,
    /// Checksum of its lines in `prepare.csv`.
    #[serde(default)]
    pub prepares_fnv: String,
    /// Checksum of its lines in `prepare_trace.csv`.
    #[serde(default)]
    pub prepare_traces_fnv: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statuses_read_back_as_written() {
        let all = Status::ALL.map(RowStatus::Solver);
        for s in all
            .into_iter()
            .chain([RowStatus::Error, RowStatus::PrepareFailed])
        {
            assert_eq!(s.name().parse::<RowStatus>(), Ok(s));
        }
        assert_eq!(RowStatus::PrepareFailed.name(), "prepare-failed");
        assert!("solved-ish".parse::<RowStatus>().is_err());
    }

    #[test]
    fn rows_round_trip_through_csv_with_their_names() {
        let key = TaskKey {
            task: 3,
            dataset: "d".into(),
            grasp: "g".into(),
            contacts: 4,
            magnitude: Magnitude::WeightedMax,
            run: "r".into(),
            solver: SolverKind::RayShooting,
            mode: Mode::Warm,
        };
        let mut row = key.row(QueryKind::Trajectories, 1, Some(2));
        row.status = RowStatus::Solver(Status::ReducedAccuracy);
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(&row).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let line = text.lines().nth(1).unwrap();
        assert!(
            line.starts_with(
                "3,d,g,4,weighted-max,r,ray-shooting,warm,trajectories,1,2,reduced-accuracy,"
            ),
            "{line}"
        );
        let back: Row = csv::Reader::from_reader(text.as_bytes())
            .deserialize()
            .next()
            .unwrap()
            .unwrap();
        assert_eq!(back, row);
    }
}

//! Sweep configurations: the TOML file `graspbench sweep` reads (schema in the README, "Sweep
//! configuration"), checked and expanded into a [`Plan`] before any work starts.
//!
//! A sweep is the grid runs × magnitudes × datasets' grasps. A run is one registered solver with
//! one set of settings: `[[runs]]` entries name a solver (or `"*"`, every registered solver), fixed
//! `settings` and a `grid` of setting values whose Cartesian product gives one run per combination.
//! Settings tables go to the solver's own settings struct through the registry
//! ([`SolverChoice::with_settings`]), so a new solver is swept without any change here and a
//! misspelt key is an error naming it. Leaving `runs` out runs every registered solver at its
//! defaults.
//!
//! Every mistake is one line naming the key — an unknown key (`runs[1].settings: unknown field
//! `tolerence``), an unknown solver or magnitude, an empty grid or list, a range out of bounds, a
//! dataset that does not load, an output folder that cannot be written — reported before any
//! solver runs.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use grasp_solvers::{Magnitude, SolverChoice, SolverError, SolverKind};
use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, QueryKind};
use crate::generate::{GeneratorSettings, MAX_COUNT, at_most, generate};
use crate::results::plan::{
    self, DatasetRecord, GraspRecord, PlanRecord, ReferenceRecord, RunRecord,
};
use crate::trace::{TraceSource, has_facet_trace, has_native_trace};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    output: Option<PathBuf>,
    #[serde(default)]
    magnitudes: Option<Vec<String>>,
    #[serde(default)]
    baseline: Option<String>,
    datasets: Vec<RawDataset>,
    #[serde(default)]
    runs: Option<Vec<RawRun>>,
    #[serde(default)]
    traces: Traces,
    #[serde(default = "yes")]
    trajectory_warm_start: bool,
}

fn yes() -> bool {
    true
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDataset {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    path: Option<PathBuf>,
    #[serde(default)]
    generate: Option<GeneratorSettings>,
    #[serde(default)]
    queries: Option<Vec<QueryKind>>,
    #[serde(default)]
    limit: Limit,
}

/// Use only the first so many grasps / queries of a dataset.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limit {
    /// Grasps.
    pub grasps: Option<usize>,
    /// Directions per grasp.
    pub directions: Option<usize>,
    /// Tasks per grasp.
    pub tasks: Option<usize>,
    /// Trajectories per grasp.
    pub trajectories: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRun {
    solver: String,
    #[serde(default)]
    label: Option<String>,
    #[serde(default)]
    settings: toml::Table,
    #[serde(default)]
    grid: toml::Table,
    #[serde(default)]
    queries: Option<Vec<QueryKind>>,
    #[serde(default)]
    trace: TraceSource,
    #[serde(default)]
    trace_preparation: bool,
    #[serde(default)]
    trajectory_warm_start: Option<bool>,
}

/// Largest accepted `traces.budget_steps`: a budget trace prepares the solver once per step.
pub const MAX_BUDGET_STEPS: usize = 100_000;

/// Which queries get a convergence trace.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Traces {
    /// The first this many queries of each kind of every grasp are traced (0: no traces).
    pub queries: usize,
    /// Largest iteration budget of a budget trace.
    pub budget_steps: usize,
    /// The labels of the runs to trace (`None`: every run). A budget trace prepares the solver
    /// once per iteration limit, too costly for a method whose preparation is a build.
    pub runs: Option<Vec<String>>,
}

impl Default for Traces {
    fn default() -> Self {
        Traces {
            queries: 0,
            budget_steps: 50,
            runs: None,
        }
    }
}

/// One dataset of the sweep, loaded, with its limits applied.
#[derive(Debug, Clone)]
pub struct PlannedDataset {
    /// Name in result rows.
    pub name: String,
    /// Where it came from: the file's path, or `inline` for a `generate` table.
    pub source: String,
    /// FNV-1a 64 of the dataset's JSON as loaded (before limits), in hex.
    pub fingerprint: String,
    /// The query kinds the sweep runs on it.
    pub kinds: Vec<QueryKind>,
    /// Limits applied.
    pub limit: Limit,
    /// The data.
    pub dataset: Dataset,
}

/// One run: a solver with one set of settings.
#[derive(Debug, Clone)]
pub struct Run {
    /// Unique label (solver name and the settings given explicitly).
    pub label: String,
    /// The solver.
    pub kind: SolverKind,
    /// The settings given in the config (the rest are the solver's defaults).
    pub overrides: serde_json::Map<String, serde_json::Value>,
    /// The solver with its full settings.
    pub choice: SolverChoice,
    /// For trajectory queries: the same solver warm-starting from its previous answer, when it
    /// can and the config did not set `warm_start` itself.
    pub warm: Option<SolverChoice>,
    /// The query kinds this run answers.
    pub kinds: Vec<QueryKind>,
    /// The convergence trace it records, resolved from the config's request.
    pub trace: TraceSource,
    /// Whether each task also records the preparation trace of a twin instance
    /// (`prepare_trace.csv`; the timed preparation is not the twin).
    pub trace_preparation: bool,
}

/// A checked, expanded sweep.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Sweep name.
    pub name: String,
    /// What it is for.
    pub description: String,
    /// The config file's exact text.
    pub config_text: String,
    /// Default results folder.
    pub output: Option<PathBuf>,
    /// Magnitudes, in order.
    pub magnitudes: Vec<Magnitude>,
    /// Run label the report's time ratios are against.
    pub baseline: Option<String>,
    /// Datasets, in order.
    pub datasets: Vec<PlannedDataset>,
    /// Runs, in order.
    pub runs: Vec<Run>,
    /// Convergence traces.
    pub traces: Traces,
}

/// One unit of work: one grasp of one dataset under one magnitude, every run on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Task {
    /// Position in the plan's task order (the rows' sort key).
    pub index: usize,
    /// Dataset index.
    pub dataset: usize,
    /// Grasp index in the dataset.
    pub grasp: usize,
    /// Magnitude index.
    pub magnitude: usize,
}

impl Plan {
    /// Every task, in order: datasets, then grasps, then magnitudes.
    pub fn tasks(&self) -> Vec<Task> {
        let mut out = Vec::new();
        for (d, ds) in self.datasets.iter().enumerate() {
            for g in 0..ds.dataset.grasps.len() {
                for m in 0..self.magnitudes.len() {
                    out.push(Task {
                        index: out.len(),
                        dataset: d,
                        grasp: g,
                        magnitude: m,
                    });
                }
            }
        }
        out
    }

    /// Result rows a task writes (one per run and query it answers).
    pub fn rows_of(&self, task: &Task) -> usize {
        let ds = &self.datasets[task.dataset];
        let g = &ds.dataset.grasps[task.grasp];
        self.runs
            .iter()
            .map(|r| {
                r.kinds
                    .iter()
                    .filter(|k| ds.kinds.contains(k))
                    .map(|k| g.count(*k))
                    .sum::<usize>()
            })
            .sum()
    }

    /// The plan as recorded in a results folder (`plan.json`): everything a reader needs to
    /// interpret the rows without the config, and what `--resume` and `merge` compare.
    pub fn to_record(&self) -> PlanRecord {
        PlanRecord {
            format: plan::FORMAT.to_string(),
            version: plan::VERSION,
            name: self.name.clone(),
            description: self.description.clone(),
            magnitudes: self.magnitudes.clone(),
            baseline: self.baseline.clone(),
            traces: self.traces.clone(),
            reference: ReferenceRecord {
                solver: "socp".to_string(),
                tolerance: grasp_solvers::SocpSettings::REFERENCE_TOLERANCE,
                cross_check: "ray-shooting certified interval at the same tolerance".to_string(),
            },
            datasets: self
                .datasets
                .iter()
                .map(|d| DatasetRecord {
                    name: d.name.clone(),
                    source: d.source.clone(),
                    fingerprint: d.fingerprint.clone(),
                    kinds: d.kinds.clone(),
                    limit: d.limit,
                    grasps: d
                        .dataset
                        .grasps
                        .iter()
                        .map(|g| GraspRecord {
                            id: g.id.clone(),
                            contacts: g.grasp.len(),
                            directions: g.directions.len(),
                            tasks: g.tasks.len(),
                            trajectories: g.trajectories.iter().map(Vec::len).collect(),
                        })
                        .collect(),
                })
                .collect(),
            runs: self
                .runs
                .iter()
                .map(|r| RunRecord {
                    label: r.label.clone(),
                    solver: r.kind,
                    overrides: r.overrides.clone(),
                    settings: r.choice.settings_json(),
                    warm_settings: r.warm.map(|w| w.settings_json()),
                    kinds: r.kinds.clone(),
                    trace: r.trace,
                    trace_preparation: r.trace_preparation,
                })
                .collect(),
            tasks: self.tasks().len(),
            shard: None,
        }
    }
}

/// A fingerprint of a dataset's bytes: the library's FNV-1a 64 in hex (identity, not security).
pub fn fingerprint(bytes: &[u8]) -> String {
    format!(
        "{:016x}",
        grasp_solvers::oracle::fnv1a_bytes(bytes.iter().copied())
    )
}

/// Reads and checks a sweep configuration file.
pub fn load(path: &Path) -> Result<Plan, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read sweep config {}: {e}", path.display()))?;
    parse(&text).map_err(|e| grasp_solvers::io::one_line(&format!("{}: {e}", path.display())))
}

/// The 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// Parses and checks a configuration.
pub fn parse(text: &str) -> Result<Plan, String> {
    let de = toml::Deserializer::parse(text).map_err(|e| toml_error(text, &e, ""))?;
    let raw: RawConfig = serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        toml_error(text, e.inner(), &path)
    })?;
    check(raw, text)
}

fn toml_error(text: &str, e: &toml::de::Error, path: &str) -> String {
    let message = e.message().trim().replace('\n', " ");
    let line = e
        .span()
        .map(|s| format!("line {}: ", line_of(text, s.start)))
        .unwrap_or_default();
    if path.is_empty() || path == "." {
        format!("{line}{message}")
    } else {
        format!("{line}{path}: {message}")
    }
}

fn check(raw: RawConfig, text: &str) -> Result<Plan, String> {
    if raw.name.trim().is_empty() {
        return Err("name: must not be empty".into());
    }
    let magnitudes = match &raw.magnitudes {
        None => Magnitude::ALL.to_vec(),
        Some(list) if list.is_empty() => return Err("magnitudes: the list is empty".into()),
        Some(list) => {
            let mut out = Vec::new();
            for (i, name) in list.iter().enumerate() {
                if name == "all" {
                    out.extend(Magnitude::ALL);
                    continue;
                }
                let m: Magnitude = name
                    .parse()
                    .map_err(|e: String| format!("magnitudes[{i}]: {e}"))?;
                if out.contains(&m) {
                    return Err(format!("magnitudes[{i}]: '{name}' appears twice"));
                }
                out.push(m);
            }
            out
        }
    };
    if raw.datasets.is_empty() {
        return Err("datasets: the list is empty".into());
    }
    let mut datasets: Vec<PlannedDataset> = Vec::new();
    for (i, d) in raw.datasets.iter().enumerate() {
        let planned = dataset(i, d)?;
        if datasets.iter().any(|o| o.name == planned.name) {
            return Err(format!(
                "datasets[{i}].name: another dataset is also named '{}'",
                planned.name
            ));
        }
        datasets.push(planned);
    }
    let raw_runs = match raw.runs {
        None => vec![RawRun {
            solver: "*".into(),
            label: None,
            settings: toml::Table::new(),
            grid: toml::Table::new(),
            queries: None,
            trace: TraceSource::Auto,
            trace_preparation: false,
            trajectory_warm_start: None,
        }],
        Some(r) if r.is_empty() => return Err("runs: the list is empty".into()),
        Some(r) => r,
    };
    let mut runs: Vec<Run> = Vec::new();
    let mut origin: BTreeMap<String, usize> = BTreeMap::new();
    for (i, r) in raw_runs.iter().enumerate() {
        for run in expand(i, r, raw.trajectory_warm_start)? {
            if let Some(j) = origin.get(&run.label) {
                return Err(format!(
                    "runs[{i}]: run '{}' is also produced by runs[{j}] (give a distinct label or settings)",
                    run.label
                ));
            }
            if let Some(other) = runs
                .iter()
                .find(|o| o.choice == run.choice && o.kinds == run.kinds)
            {
                return Err(format!(
                    "runs[{i}]: run '{}' has the same solver and settings as '{}'",
                    run.label, other.label
                ));
            }
            origin.insert(run.label.clone(), i);
            runs.push(run);
        }
    }
    for (i, d) in datasets.iter().enumerate() {
        if !runs
            .iter()
            .any(|r| r.kinds.iter().any(|k| d.kinds.contains(k)))
        {
            return Err(format!(
                "datasets[{i}].queries: no run answers this dataset's query kinds"
            ));
        }
    }
    if let Some(b) = &raw.baseline
        && !runs.iter().any(|r| &r.label == b)
    {
        let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
        return Err(format!(
            "baseline: no run is labelled '{b}' (runs: {})",
            labels.join(", ")
        ));
    }
    if raw.traces.queries > 0 && raw.traces.budget_steps == 0 {
        return Err("traces.budget_steps: must be at least 1".into());
    }
    at_most("traces.queries", raw.traces.queries, MAX_COUNT)?;
    at_most(
        "traces.budget_steps",
        raw.traces.budget_steps,
        MAX_BUDGET_STEPS,
    )?;
    if let Some(list) = &raw.traces.runs {
        for (i, label) in list.iter().enumerate() {
            if !runs.iter().any(|r| &r.label == label) {
                let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
                return Err(format!(
                    "traces.runs[{i}]: no run is labelled '{label}' (runs: {})",
                    labels.join(", ")
                ));
            }
        }
        for run in &mut runs {
            if !list.contains(&run.label) {
                run.trace = TraceSource::Off;
            }
        }
    }
    Ok(Plan {
        name: raw.name,
        description: raw.description,
        config_text: text.to_string(),
        output: raw.output,
        magnitudes,
        baseline: raw.baseline,
        datasets,
        runs,
        traces: raw.traces,
    })
}

fn dataset(i: usize, d: &RawDataset) -> Result<PlannedDataset, String> {
    let at = |field: &str| format!("datasets[{i}].{field}");
    let (dataset, source, fingerprint) = match (&d.path, &d.generate) {
        (Some(path), None) => {
            let bytes = std::fs::read(path).map_err(|e| {
                format!(
                    "{}: cannot read dataset {}: {e}",
                    at("path"),
                    path.display()
                )
            })?;
            let text = String::from_utf8(bytes)
                .map_err(|_| format!("{}: {} is not UTF-8 text", at("path"), path.display()))?;
            let ds = Dataset::from_json(&text)
                .map_err(|e| format!("{}: dataset {}: {e}", at("path"), path.display()))?;
            (
                ds,
                path.display().to_string(),
                self::fingerprint(text.as_bytes()),
            )
        }
        (None, Some(settings)) => {
            settings
                .validate()
                .map_err(|e| format!("{}.{e}", at("generate")))?;
            let name = d.name.clone().unwrap_or_else(|| format!("inline-{i}"));
            let ds =
                generate(settings, &name, "").map_err(|e| format!("{}: {e}", at("generate")))?;
            let fp = self::fingerprint(ds.to_json().as_bytes());
            (ds, "inline".to_string(), fp)
        }
        (Some(_), Some(_)) => {
            return Err(format!("{}: give path or generate, not both", at("path")));
        }
        (None, None) => {
            return Err(format!(
                "{}: give a dataset path or a generate table",
                at("path")
            ));
        }
    };
    let mut dataset = dataset;
    if let Some(name) = &d.name {
        if name.trim().is_empty() {
            return Err(format!("{}: must not be empty", at("name")));
        }
        dataset.name = name.clone();
    }
    let kinds = match &d.queries {
        None => QueryKind::ALL.to_vec(),
        Some(k) if k.is_empty() => return Err(format!("{}: the list is empty", at("queries"))),
        Some(k) => sorted_kinds(k),
    };
    let limit = d.limit;
    for (name, value) in [
        ("grasps", limit.grasps),
        ("directions", limit.directions),
        ("tasks", limit.tasks),
        ("trajectories", limit.trajectories),
    ] {
        if value == Some(0) {
            return Err(format!(
                "{}: must be at least 1 (leave it out for no limit, or drop the kind from queries)",
                at(&format!("limit.{name}"))
            ));
        }
    }
    if let Some(n) = limit.grasps {
        dataset.grasps.truncate(n);
    }
    for g in &mut dataset.grasps {
        if let Some(n) = limit.directions {
            g.directions.truncate(n);
        }
        if let Some(n) = limit.tasks {
            g.tasks.truncate(n);
        }
        if let Some(n) = limit.trajectories {
            g.trajectories.truncate(n);
        }
    }
    let queries: usize = dataset
        .grasps
        .iter()
        .map(|g| kinds.iter().map(|k| g.count(*k)).sum::<usize>())
        .sum();
    if queries == 0 {
        let kinds: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
        return Err(format!(
            "{}: the dataset '{}' has no queries of the kinds asked for ({})",
            at("queries"),
            dataset.name,
            kinds.join(", ")
        ));
    }
    Ok(PlannedDataset {
        name: dataset.name.clone(),
        source,
        fingerprint,
        kinds,
        limit,
        dataset,
    })
}

fn sorted_kinds(k: &[QueryKind]) -> Vec<QueryKind> {
    let mut v = k.to_vec();
    v.sort();
    v.dedup();
    v
}

/// A setting value as written in a label: integers as they are, floats short (`1e-6`, `0.25`).
fn label_value(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
                format!("{x:e}")
            } else {
                format!("{x}")
            }
        }
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The runs of one `[[runs]]` entry: every registered solver for `"*"`, times every grid point.
fn expand(i: usize, r: &RawRun, trajectory_warm_start: bool) -> Result<Vec<Run>, String> {
    let at = |field: &str| format!("runs[{i}].{field}");
    let kinds: Vec<SolverKind> = if r.solver == "*" {
        SolverKind::ALL.to_vec()
    } else {
        vec![
            r.solver
                .parse()
                .map_err(|e: String| format!("{}: {e}", at("solver")))?,
        ]
    };
    let fixed =
        serde_json::to_value(&r.settings).map_err(|e| format!("{}: {e}", at("settings")))?;
    let fixed = fixed.as_object().cloned().unwrap_or_default();
    // The grid's points, in key order, each key's values in the order written.
    let mut points: Vec<Vec<(String, serde_json::Value)>> = vec![Vec::new()];
    for (key, values) in &r.grid {
        let at_key = at(&format!("grid.{key}"));
        if fixed.contains_key(key) {
            return Err(format!("{at_key}: also set in settings"));
        }
        let toml::Value::Array(values) = values else {
            return Err(format!("{at_key}: must be a list of values"));
        };
        if values.is_empty() {
            return Err(format!("{at_key}: the list is empty"));
        }
        let values: Vec<serde_json::Value> = values
            .iter()
            .map(|v| serde_json::to_value(v).map_err(|e| format!("{at_key}: {e}")))
            .collect::<Result<_, _>>()?;
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut p = p.clone();
                    p.push((key.clone(), v.clone()));
                    p
                })
            })
            .collect();
    }
    let run_kinds = match &r.queries {
        None => QueryKind::ALL.to_vec(),
        Some(k) if k.is_empty() => return Err(format!("{}: the list is empty", at("queries"))),
        Some(k) => sorted_kinds(k),
    };
    if let Some(l) = &r.label
        && (l.trim().is_empty() || l.contains(','))
    {
        return Err(format!(
            "{}: must be non-empty and without commas",
            at("label")
        ));
    }
    let mut out = Vec::new();
    for kind in &kinds {
        for point in &points {
            let mut overrides = fixed.clone();
            for (k, v) in point {
                overrides.insert(k.clone(), v.clone());
            }
            let table = serde_json::Value::Object(overrides.clone());
            let where_ = if r.grid.is_empty() {
                at("settings")
            } else {
                format!("{} / {}", at("settings"), at("grid"))
            };
            let choice = SolverChoice::with_settings(*kind, &table).map_err(|e| match e {
                SolverError::InvalidSettings(m) => format!("{where_}: {m}"),
                other => format!("{where_}: {other}"),
            })?;
            // Label: the given one (or the solver's name) and the settings that vary.
            let shown: Vec<String> = if r.label.is_some() {
                point
                    .iter()
                    .map(|(k, v)| format!("{k}={}", label_value(v)))
                    .collect()
            } else {
                overrides
                    .iter()
                    .map(|(k, v)| format!("{k}={}", label_value(v)))
                    .collect()
            };
            let base = match (&r.label, kinds.len() > 1) {
                (Some(l), true) => format!("{l}:{kind}"),
                (Some(l), false) => l.clone(),
                (None, _) => kind.name().to_string(),
            };
            let label = if shown.is_empty() {
                base
            } else {
                format!("{base}[{}]", shown.join(";"))
            };
            let warm = if r.trajectory_warm_start.unwrap_or(trajectory_warm_start)
                && run_kinds.contains(&QueryKind::Trajectories)
                && !choice.is_warm_started()
            {
                choice.warm_started()
            } else {
                None
            };
            // For "*", asking for a kind of trace means "where the solver has one".
            let every = r.solver == "*";
            let trace = match resolve_trace(r.trace, &choice) {
                Ok(t) => t,
                Err(_) if every => TraceSource::Off,
                Err(e) => return Err(format!("{}: {e}", at("trace"))),
            };
            let trace_preparation = r.trace_preparation && choice.preparation_traced().is_some();
            if r.trace_preparation && !trace_preparation && !every {
                return Err(format!(
                    "{}: {kind} records no preparation trace",
                    at("trace_preparation")
                ));
            }
            out.push(Run {
                label,
                kind: *kind,
                overrides,
                choice,
                warm,
                kinds: run_kinds.clone(),
                trace,
                trace_preparation,
            });
        }
    }
    Ok(out)
}

/// Whether a choice warm-starts from its previous answer.
pub fn is_warm(choice: &SolverChoice) -> bool {
    choice.is_warm_started()
}

/// Whether the solver has an iteration limit a budget trace can vary.
pub fn has_iteration_limit(choice: &SolverChoice) -> bool {
    choice.settings_json().get("max_iterations").is_some()
}

fn resolve_trace(asked: TraceSource, choice: &SolverChoice) -> Result<TraceSource, String> {
    let native = has_native_trace(choice);
    let facet = has_facet_trace(choice);
    let budget = has_iteration_limit(choice);
    match asked {
        // A hierarchy's query traced from the located facet is the trace that says something (a
        // budget trace would rebuild it once per iteration limit); otherwise a budget trace
        // prepares the solver once per limit, but not by default for a method whose preparation
        // is a build (one that records a preparation trace).
        TraceSource::Auto if facet => Ok(TraceSource::Facet),
        TraceSource::Auto if native => Ok(TraceSource::Native),
        TraceSource::Auto if budget && choice.preparation_traced().is_none() => {
            Ok(TraceSource::Budget)
        }
        TraceSource::Auto | TraceSource::Off => Ok(TraceSource::Off),
        TraceSource::Native if native => Ok(TraceSource::Native),
        TraceSource::Native => Err(format!("{} records no per-iteration trace", choice.kind())),
        TraceSource::Facet if facet => Ok(TraceSource::Facet),
        TraceSource::Facet => Err(format!(
            "{} answers from no located facet (only the hierarchy does)",
            choice.kind()
        )),
        TraceSource::Budget if budget => Ok(TraceSource::Budget),
        TraceSource::Budget => Err(format!(
            "{} has no max_iterations setting to vary",
            choice.kind()
        )),
    }
}

/// Checks that `dir` can hold a results folder: creates it and writes a probe file.
pub fn check_writable(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create results folder {}: {e}", dir.display()))?;
    let probe = dir.join(".graspbench-probe");
    std::fs::write(&probe, b"")
        .map_err(|e| format!("cannot write in results folder {}: {e}", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const DATASET: &str = r#"
[[datasets]]
generate = { seed = 1, family = { contacts = [4, 4], count = 1 }, queries = { directions = 2 } }
"#;

    fn err(body: &str) -> String {
        let text = format!("name = \"t\"\n{body}");
        parse(&text).unwrap_err()
    }

    #[test]
    fn fingerprints_are_fnv1a_64() {
        // The published FNV-1a 64 test vectors (Fowler, Noll, Vo).
        assert_eq!(fingerprint(b""), "cbf29ce484222325");
        assert_eq!(fingerprint(b"a"), "af63dc4c8601ec8c");
        assert_eq!(fingerprint(b"foobar"), "85944171f73967e8");
    }

    #[test]
    fn every_registered_solver_by_default() {
        let plan = parse(&format!("name = \"t\"\n{DATASET}")).unwrap();
        let labels: Vec<&str> = plan.runs.iter().map(|r| r.label.as_str()).collect();
        let names: Vec<&str> = SolverKind::ALL.iter().map(|k| k.name()).collect();
        assert_eq!(labels, names);
        assert_eq!(plan.magnitudes.len(), 4);
        assert_eq!(plan.tasks().len(), 4);
    }

    #[test]
    fn grids_expand_in_order_with_labels() {
        let plan = parse(&format!(
            "name = \"t\"\n{DATASET}\n[[runs]]\nsolver = \"ray-shooting\"\ngrid = {{ tolerance = [1e-2, 1e-6], max_iterations = [10, 100] }}\nsettings = {{ newton_gap = 0.0 }}\n"
        ))
        .unwrap();
        let labels: Vec<&str> = plan.runs.iter().map(|r| r.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "ray-shooting[max_iterations=10;newton_gap=0;tolerance=0.01]",
                "ray-shooting[max_iterations=10;newton_gap=0;tolerance=1e-6]",
                "ray-shooting[max_iterations=100;newton_gap=0;tolerance=0.01]",
                "ray-shooting[max_iterations=100;newton_gap=0;tolerance=1e-6]",
            ]
        );
        let SolverChoice::RayShooting(s) = plan.runs[1].choice else {
            panic!()
        };
        assert_eq!(
            (s.tolerance, s.max_iterations, s.newton_gap),
            (1e-6, 10, 0.0)
        );
        // Ray shooting can warm-start: trajectory queries get the warm variant.
        assert!(plan.runs[1].warm.is_some());
        assert_eq!(plan.runs[1].trace, TraceSource::Native);
    }

    #[test]
    fn every_solver_takes_trace_requests_where_it_can() {
        let plan = parse(&format!(
            "name = \"t\"\n{DATASET}\n[[runs]]\nsolver = \"*\"\ntrace = \"native\"\ntrace_preparation = true\n[traces]\nqueries = 1\n"
        ))
        .unwrap();
        for run in &plan.runs {
            let native = run.choice.solve_traced().is_some();
            let expected = if native {
                TraceSource::Native
            } else {
                TraceSource::Off
            };
            assert_eq!(run.trace, expected, "{}", run.label);
            assert_eq!(
                run.trace_preparation,
                run.choice.preparation_traced().is_some()
            );
        }
        // The hierarchy's own trace is its refinement from the located facet; other solvers
        // have none of that kind.
        let plan = parse(&format!(
            "name = \"t\"\n{DATASET}\n[[runs]]\nsolver = \"hierarchy\"\n"
        ))
        .unwrap();
        assert_eq!(plan.runs[0].trace, TraceSource::Facet);
        let e = err(&format!(
            "{DATASET}\n[[runs]]\nsolver = \"socp\"\ntrace = \"facet\"\n"
        ));
        assert!(
            e.contains("runs[0].trace") && e.contains("located facet"),
            "{e}"
        );
        let plan = parse(&format!(
            "name = \"t\"\n{DATASET}\n[traces]\nqueries = 1\nruns = [\"socp\"]\n"
        ))
        .unwrap();
        for run in &plan.runs {
            let traced = run.trace != TraceSource::Off;
            assert_eq!(traced, run.label == "socp", "{}", run.label);
        }
    }

    #[test]
    fn mistakes_are_one_line_errors_naming_the_key() {
        let cases: Vec<(String, &str)> = vec![
            (format!("solvers = 1\n{DATASET}"), "unknown field `solvers`"),
            (
                format!("{DATASET}\n[[runs]]\nsolver = \"simplex\""),
                "runs[0].solver: unknown solver 'simplex'",
            ),
            (
                format!(
                    "{DATASET}\n[[runs]]\nsolver = \"socp\"\nsettings = {{ tolerence = 1e-3 }}"
                ),
                "runs[0].settings: socp settings: unknown field `tolerence`",
            ),
            (
                format!("{DATASET}\n[[runs]]\nsolver = \"socp\"\ngrid = {{ tolerance = [] }}"),
                "runs[0].grid.tolerance: the list is empty",
            ),
            (
                format!(
                    "{DATASET}\n[[runs]]\nsolver = \"ray-shooting\"\nsettings = {{ tolerance = -1.0 }}"
                ),
                "ray-shooting tolerance must be positive",
            ),
            (format!("runs = []\n{DATASET}"), "runs: the list is empty"),
            (
                format!("magnitudes = []\n{DATASET}"),
                "magnitudes: the list is empty",
            ),
            (
                format!("magnitudes = [\"normal-summ\"]\n{DATASET}"),
                "magnitudes[0]",
            ),
            ("datasets = []".into(), "datasets: the list is empty"),
            (
                "[[datasets]]\ngenerate = { seed = 1, family = { contacts = [5, 4] } }".into(),
                "datasets[0].generate.family.contacts",
            ),
            (
                "[[datasets]]\ngenerate = { seed = 1, family = { mu = [0.9, 0.1] } }".into(),
                "datasets[0].generate.family.mu",
            ),
            (
                "[[datasets]]\npath = \"/nonexistent/d.json\"".into(),
                "datasets[0].path: cannot read dataset",
            ),
            (
                format!("baseline = \"nothing\"\n{DATASET}"),
                "baseline: no run is labelled 'nothing'",
            ),
            (
                format!("{DATASET}\n[[runs]]\nsolver = \"socp\"\ntrace = \"native\""),
                "runs[0].trace: socp records no per-iteration trace",
            ),
            (
                format!("{DATASET}\n[[runs]]\nsolver = \"ray-shooting\"\ntrace_preparation = true"),
                "runs[0].trace_preparation: ray-shooting records no preparation trace",
            ),
            (
                format!("{DATASET}\n[traces]\nqueries = 1\nruns = [\"socp\", \"sopc\"]"),
                "traces.runs[1]: no run is labelled 'sopc'",
            ),
            (
                format!("{DATASET}\n[[runs]]\nsolver = \"socp\"\n[[runs]]\nsolver = \"socp\""),
                "runs[1]: run 'socp' is also produced by runs[0]",
            ),
            (
                format!("{DATASET}\n[traces]\nquerys = 2"),
                "traces.querys: unknown field `querys`",
            ),
        ];
        for (body, needle) in cases {
            let e = err(&body);
            assert!(e.contains(needle), "{body}\n→ {e}\n(expected '{needle}')");
            assert!(!e.contains('\n'), "{e}");
        }
        let e = parse("name = \"t\"\n[[datasets]\n").unwrap_err();
        assert!(e.starts_with("line 2:"), "{e}");
    }
}

//! `plan.json`: the expanded plan of a sweep as a results folder records it — everything a reader
//! needs to interpret the rows without the config, and what `sweep --resume` and `merge` compare.
//!
//! Written and read as one type, [`PlanRecord`]. The file holds its keys sorted (as every
//! `plan.json` has since the first), so [`PlanRecord::to_json_text`] goes through a
//! `serde_json::Value`, whose maps are ordered by key, rather than in field order.

use grasp_solvers::{Magnitude, SolverKind};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::rows::{Named, QueryKind, by_name};
use crate::config::{Limit, Traces};
use crate::trace::TraceSource;

/// The `format` of every plan file.
pub const FORMAT: &str = "graspbench-plan";
/// The version this build writes.
pub const VERSION: u32 = 1;

/// The reference every row's σ* comes from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ReferenceRecord {
    /// The solver (`socp`).
    pub solver: String,
    /// Its tolerance.
    pub tolerance: f64,
    /// The check its answer passes.
    pub cross_check: String,
}

/// One grasp of a dataset: its id and how many queries of each kind it has.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GraspRecord {
    /// Grasp id.
    pub id: String,
    /// Contacts.
    pub contacts: usize,
    /// Direction queries.
    pub directions: usize,
    /// Task-wrench queries.
    pub tasks: usize,
    /// Steps of each trajectory.
    pub trajectories: Vec<usize>,
}

/// One dataset of the sweep.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DatasetRecord {
    /// Name in the rows.
    pub name: String,
    /// The file's path, or `inline`.
    pub source: String,
    /// FNV-1a 64 of the dataset's JSON as loaded, in hex.
    pub fingerprint: String,
    /// The query kinds the sweep runs on it.
    pub kinds: Vec<QueryKind>,
    /// Limits applied.
    pub limit: Limit,
    /// Its grasps (after limits).
    pub grasps: Vec<GraspRecord>,
}

/// One run: a solver with its full settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Unique label.
    pub label: String,
    /// The solver.
    #[serde(with = "by_name")]
    pub solver: SolverKind,
    /// The settings the config gave.
    pub overrides: serde_json::Map<String, serde_json::Value>,
    /// Every setting of the solver.
    pub settings: serde_json::Value,
    /// The warm-starting variant's settings for trajectories, if any.
    pub warm_settings: Option<serde_json::Value>,
    /// The query kinds it answers.
    pub kinds: Vec<QueryKind>,
    /// Its convergence trace.
    pub trace: TraceSource,
    /// Whether it records its preparation trace.
    pub trace_preparation: bool,
}

impl RunRecord {
    /// A numeric setting.
    pub fn number(&self, key: &str) -> Option<f64> {
        self.settings.get(key).and_then(serde_json::Value::as_f64)
    }

    /// Whether the config left every setting at the solver's default.
    pub fn is_default(&self) -> bool {
        self.overrides.is_empty()
    }
}

/// A results folder's plan.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// Sweep name.
    pub name: String,
    /// What it is for.
    pub description: String,
    /// Magnitudes, in order.
    #[serde(with = "names")]
    pub magnitudes: Vec<Magnitude>,
    /// Run label the report's time ratios are against.
    pub baseline: Option<String>,
    /// Convergence traces.
    pub traces: Traces,
    /// The reference.
    pub reference: ReferenceRecord,
    /// Datasets, in order.
    pub datasets: Vec<DatasetRecord>,
    /// Runs, in order.
    pub runs: Vec<RunRecord>,
    /// Tasks of the whole sweep.
    pub tasks: usize,
    /// `[I, N]`: the folder holds shard I of N; `None` before a store records it (and when
    /// `merge` compares shards' plans).
    #[serde(default)]
    pub shard: Option<[usize; 2]>,
}

impl PlanRecord {
    /// Reads `plan.json`.
    pub fn load(path: &std::path::Path) -> Result<PlanRecord, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The file's text: pretty JSON with sorted keys and a final newline.
    pub fn to_json_text(&self) -> Result<String, String> {
        let value = serde_json::to_value(self).map_err(|e| e.to_string())?;
        let mut text = serde_json::to_string_pretty(&value).map_err(|e| e.to_string())?;
        text.push('\n');
        Ok(text)
    }
}

/// `#[serde(with = "names")]`: a list of [`Named`] values as their names.
mod names {
    use super::{Deserialize, Deserializer, Named, Serialize, Serializer};

    #[allow(clippy::ptr_arg)] // serde's `with` passes the field itself
    pub fn serialize<T: Named, S: Serializer>(values: &Vec<T>, s: S) -> Result<S::Ok, S::Error> {
        values
            .iter()
            .map(|v| v.name())
            .collect::<Vec<_>>()
            .serialize(s)
    }

    pub fn deserialize<'de, T: Named, D: Deserializer<'de>>(d: D) -> Result<Vec<T>, D::Error> {
        Vec::<String>::deserialize(d)?
            .iter()
            .map(|n| n.parse().map_err(serde::de::Error::custom))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn committed_plans_read_and_write_back_byte_for_byte() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut checked = 0;
        for dir in [
            "results/reproduce",
            "results/2026-12-13-sweep/every-solver",
            "results/2026-12-13-sweep/every-solver-1-thread",
        ] {
            let path = root.join(dir).join("plan.json");
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            let plan = PlanRecord::load(&path).unwrap();
            assert_eq!(plan.format, FORMAT);
            assert_eq!(plan.to_json_text().unwrap(), text, "{}", path.display());
            checked += 1;
        }
        assert!(checked > 0, "no committed plan.json found");
    }
}

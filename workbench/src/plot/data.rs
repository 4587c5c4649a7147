//! A results folder read back for plotting, and the order statistics the figures draw: medians
//! with p10 and p90 (nearest rank, [`crate::stats`]) of a set of samples, and of step-indexed
//! sequences (convergence traces, build traces) aligned on their step.
//!
//! A sequence that ended before step k contributes its last value at k ([`by_step`]): a solve that
//! stopped has that answer for any larger budget, and a build that reached its target is the
//! hierarchy any larger insertion budget gives. Missing values before a sequence's first one
//! (no certified gap yet) count as +∞, so a median is drawn only once half of the samples have a
//! value.

use std::collections::BTreeMap;
use std::path::Path;

use crate::provenance::Provenance;
use crate::stats::quantile;
use crate::store::{self, PrepareRecord, PrepareTraceRecord, Row, TraceRecord};

use super::canvas::Point;

/// One run of the plan: label, solver and its full settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RunInfo {
    /// Unique label.
    pub label: String,
    /// Solver name.
    pub solver: String,
    /// Every setting of the solver (`plan.json` `runs[].settings`).
    pub settings: serde_json::Value,
    /// The settings the config gave.
    pub overrides: serde_json::Map<String, serde_json::Value>,
}

impl RunInfo {
    /// A numeric setting.
    pub fn number(&self, key: &str) -> Option<f64> {
        self.settings.get(key).and_then(serde_json::Value::as_f64)
    }

    /// Whether the config left every setting at the solver's default.
    pub fn is_default(&self) -> bool {
        self.overrides.is_empty()
    }
}

/// A results folder, read.
#[derive(Debug, Clone)]
pub struct Results {
    /// Magnitudes in plan order.
    pub magnitudes: Vec<String>,
    /// Runs in plan order.
    pub runs: Vec<RunInfo>,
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

impl Results {
    /// Reads the folder a sweep (or a merge) wrote.
    pub fn load(dir: &Path) -> Result<Results, String> {
        if !dir.join(store::PLAN).exists() {
            return Err(format!(
                "{} is not a results folder (no {})",
                dir.display(),
                store::PLAN
            ));
        }
        let plan = store::read_json(&dir.join(store::PLAN))?;
        let runs: Vec<RunInfo> = plan["runs"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|r| RunInfo {
                        label: r["label"].as_str().unwrap_or_default().to_string(),
                        solver: r["solver"].as_str().unwrap_or_default().to_string(),
                        settings: r["settings"].clone(),
                        overrides: r["overrides"].as_object().cloned().unwrap_or_default(),
                    })
                    .collect()
            })
            .unwrap_or_default();
        let magnitudes = plan["magnitudes"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|m| m.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default();
        let name = plan["name"].as_str().unwrap_or("sweep").to_string();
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
            magnitudes,
            runs,
            rows: store::read_csv(&dir.join(store::ROWS))?,
            traces: optional(dir, store::TRACES)?,
            prepares: optional(dir, store::PREPARE)?,
            prepare_traces: optional(dir, store::PREPARE_TRACE)?,
            source,
        })
    }

    /// The run labelled `label`.
    pub fn run(&self, label: &str) -> Option<&RunInfo> {
        self.runs.iter().find(|r| r.label == label)
    }

    /// The runs of `solver`, in plan order.
    pub fn runs_of<'a>(&'a self, solver: &'a str) -> impl Iterator<Item = &'a RunInfo> + 'a {
        self.runs.iter().filter(move |r| r.solver == solver)
    }

    /// Cold-start answers of `run` to independent queries (directions and task wrenches, not
    /// trajectories), under `magnitude` (`None`: every magnitude).
    pub fn cold_rows<'a>(
        &'a self,
        run: &'a str,
        magnitude: Option<&'a str>,
    ) -> impl Iterator<Item = &'a Row> + 'a {
        self.rows.iter().filter(move |r| {
            r.run == run
                && r.mode == "cold"
                && r.query_kind != "trajectories"
                && magnitude.is_none_or(|m| r.magnitude == m)
        })
    }

    /// Every build trace of `solver`'s runs: one per task, run and mode, steps in order, each
    /// step's metrics by name.
    pub fn build_traces(&self, solver: &str) -> Vec<BuildTrace> {
        let mut by_key: BTreeMap<(usize, String, String), BuildTrace> = BTreeMap::new();
        for r in self.prepare_traces.iter().filter(|r| r.solver == solver) {
            let t = by_key
                .entry((r.task, r.run.clone(), r.mode.clone()))
                .or_insert_with(|| BuildTrace {
                    task: r.task,
                    magnitude: r.magnitude.clone(),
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
    pub magnitude: String,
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

/// p10, median and p90 of `values` (NaNs left out); `None` when there are none.
pub fn spread(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64, f64)> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return None;
    }
    Some((
        quantile(&mut v, 0.1),
        quantile(&mut v, 0.5),
        quantile(&mut v, 0.9),
    ))
}

/// A point at `x` with the median of `values` and their p10–p90 range.
pub fn point(x: f64, values: impl IntoIterator<Item = f64>) -> Option<Point> {
    let v: Vec<f64> = values.into_iter().filter(|x| !x.is_nan()).collect();
    let n = v.len();
    let (lo, mid, hi) = spread(v)?;
    Some(Point {
        x,
        y: mid,
        y_range: Some((lo, hi)),
        x_range: None,
        n,
    })
}

/// A point at the medians of `xs` and of `ys`, with both p10–p90 ranges.
pub fn point2(xs: &[f64], ys: &[f64]) -> Option<Point> {
    let (xlo, xmid, xhi) = spread(xs.iter().copied())?;
    let mut p = point(xmid, ys.iter().copied())?;
    p.x_range = Some((xlo, xhi));
    Some(p)
}

/// Medians and p10–p90 of step-indexed sequences, at each integer x from `from` to the largest x
/// of any sequence: each sequence `[(x, y)]` (x increasing) contributes at `k` the `y` of its
/// last point with `x ≤ k`, or +∞ before its first point. Points whose median is not finite are
/// left out.
pub fn by_step(sequences: &[Vec<(f64, f64)>], from: usize) -> Vec<Point> {
    let last = sequences
        .iter()
        .filter_map(|s| s.last().map(|p| p.0))
        .fold(f64::NEG_INFINITY, f64::max);
    if !last.is_finite() || last < from as f64 {
        return Vec::new();
    }
    let mut cursor = vec![0usize; sequences.len()];
    let mut out = Vec::new();
    let mut values = Vec::with_capacity(sequences.len());
    for k in from..=last as usize {
        let kf = k as f64;
        values.clear();
        for (s, c) in sequences.iter().zip(cursor.iter_mut()) {
            while *c < s.len() && s[*c].0 <= kf {
                *c += 1;
            }
            values.push(if *c == 0 { f64::INFINITY } else { s[*c - 1].1 });
        }
        if let Some(p) = point(kf, values.iter().copied())
            && p.y.is_finite()
        {
            out.push(p);
        }
    }
    out
}

/// Medians of `(x, y)` along step-indexed sequences `[(k, x, y)]` (k increasing), at each integer
/// k from `from` to the largest: each sequence contributes its last entry with step ≤ k, as in
/// [`by_step`]; one without an entry yet is left out of x and counts +∞ in y. Each point is at
/// the median x and the median y, without ranges; points whose median y is not finite are left
/// out.
pub fn by_step_pairs(sequences: &[Vec<(f64, f64, f64)>], from: usize) -> Vec<Point> {
    let last = sequences
        .iter()
        .filter_map(|s| s.last().map(|p| p.0))
        .fold(f64::NEG_INFINITY, f64::max);
    if !last.is_finite() || last < from as f64 {
        return Vec::new();
    }
    let mut cursor = vec![0usize; sequences.len()];
    let mut out = Vec::new();
    for k in from..=last as usize {
        let kf = k as f64;
        let mut xs = Vec::with_capacity(sequences.len());
        let mut ys = Vec::with_capacity(sequences.len());
        for (s, c) in sequences.iter().zip(cursor.iter_mut()) {
            while *c < s.len() && s[*c].0 <= kf {
                *c += 1;
            }
            if *c == 0 {
                ys.push(f64::INFINITY);
            } else {
                xs.push(s[*c - 1].1);
                ys.push(s[*c - 1].2);
            }
        }
        let (Some((_, x, _)), Some((_, y, _))) = (spread(xs), spread(ys)) else {
            continue;
        };
        if y.is_finite() {
            out.push(Point {
                n: sequences.len(),
                ..Point::at(x, y)
            });
        }
    }
    out
}

/// The rows' values of `f` where present.
pub fn values<'a, T: 'a>(
    items: impl IntoIterator<Item = &'a T>,
    f: impl Fn(&T) -> Option<f64>,
) -> Vec<f64> {
    items.into_iter().filter_map(f).collect()
}

/// Whether a status is a success (as the report counts it).
pub fn success(status: &str) -> bool {
    status == "solved" || status == "reduced-accuracy"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_nearest_rank() {
        let (lo, mid, hi) = spread((1..=10).map(f64::from)).unwrap();
        assert_eq!((lo, mid, hi), (1.0, 5.0, 9.0));
        assert!(spread([f64::NAN]).is_none());
    }

    #[test]
    fn by_step_carries_finished_sequences_forward() {
        // Three traces: one finishes at step 2, one has no value until step 2, one runs to 4.
        let seqs = vec![
            vec![(1.0, 1.0), (2.0, 0.1)],
            vec![(2.0, 0.5), (3.0, 0.05)],
            vec![(1.0, 2.0), (2.0, 1.0), (3.0, 0.5), (4.0, 0.01)],
        ];
        let p = by_step(&seqs, 1);
        // k = 1: values 1, ∞, 2 → median 2, p90 ∞.
        assert_eq!(p[0].x, 1.0);
        assert_eq!(p[0].y, 2.0);
        assert_eq!(p[0].y_range.unwrap().1, f64::INFINITY);
        // k = 4: 0.1 (carried), 0.05 (carried), 0.01.
        let last = p.last().unwrap();
        assert_eq!((last.x, last.y), (4.0, 0.05));
        assert_eq!(last.y_range, Some((0.01, 0.1)));
        assert_eq!(last.n, 3);
    }

    #[test]
    fn by_step_pairs_moves_along_both_medians() {
        // Two solves: (k, time, error).
        let seqs = vec![
            vec![(1.0, 1.0, 0.5), (2.0, 2.0, 0.1)],
            vec![(1.0, 3.0, 0.4), (2.0, 4.0, 0.2), (3.0, 5.0, 0.01)],
        ];
        let p = by_step_pairs(&seqs, 1);
        assert_eq!(p.len(), 3);
        // Nearest-rank median of two values is the smaller.
        assert_eq!((p[0].x, p[0].y), (1.0, 0.4));
        // k = 3: the first solve carried at (2, 0.1).
        assert_eq!((p[2].x, p[2].y), (2.0, 0.01));
    }
}

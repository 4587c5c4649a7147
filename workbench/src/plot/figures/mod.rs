//! The six figures, one function each, from a results folder ([`Results`]): what the seed
//! paper's reader looks for (docs/method.md §7 and §9 say what each quantity is).
//!
//! | file | what |
//! |---|---|
//! | `hierarchy-convergence` | the hierarchy's certified gap (worst and median over the build's probe directions) and the true relative error of its own answer, against build insertions (Algorithm 1), per magnitude |
//! | `hierarchy-query-time` | online query time against the hierarchy's facet count, own answer and refined, with the cold ray-shooting and SOCP medians as reference lines |
//! | `hierarchy-build-cost` | build time, memory and facets against insertions |
//! | `ray-shooting-convergence` | ray shooting's certified gap against its iterations (pivots and Newton steps): cold, warm from a hierarchy facet, warm along a trajectory |
//! | `time-to-accuracy` | relative error against query time for every run (the Pareto view), with the interior-point solvers after k iterations and ray shooting after k steps |
//! | `linearized-cones` | the linearized-cone LPs' error, time and success rate against generators per contact |
//!
//! One figure family per file: [`hierarchy`] (the first three), [`ray_shooting`],
//! [`time_to_accuracy`](mod@time_to_accuracy), [`linearized_cones`](mod@linearized_cones); the
//! helpers they share (run selection by solver and settings, labels, build sizes) are here.
//!
//! Each function returns [`FigureOutcome::Skipped`] with a one-line reason when the folder lacks the
//! data (a run, a trace kind), never an empty figure. Medians are drawn with their p10–p90 range:
//! over queries for query quantities, over grasps for build quantities.

use std::collections::BTreeMap;

use plotters::style::RGBColor;

use super::canvas::{
    Figure, LegendPlace, Marker, Panel, Point, Range, ScaleChoice, Series, Style, colour,
    share_axis_types,
};
use super::data::{by_step, by_step_pairs, point, point2, values};
use crate::results::plan::RunRecord;
use crate::results::rows::{Mode, PrepareStatus, QueryKind, RowStatus};
use crate::results::{BuildTrace, Results};
use grasp_solvers::{Magnitude, SolverKind};

mod hierarchy;
mod linearized_cones;
mod ray_shooting;
mod time_to_accuracy;

pub use hierarchy::{hierarchy_build_cost, hierarchy_convergence, hierarchy_query_time};
pub use linearized_cones::linearized_cones;
pub use ray_shooting::ray_shooting_convergence;
pub use time_to_accuracy::time_to_accuracy;

/// A drawn figure or why it was not drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum FigureOutcome {
    /// The figure.
    Drawn(Figure),
    /// The folder lacks its data: one line saying what is missing.
    Skipped(String),
}

/// A figure function.
pub type FigureFn = fn(&Results) -> FigureOutcome;

/// Every figure: its file stem and its function, in the order of the issue.
pub const ALL: [(&str, FigureFn); 6] = [
    ("hierarchy-convergence", hierarchy_convergence),
    ("hierarchy-query-time", hierarchy_query_time),
    ("hierarchy-build-cost", hierarchy_build_cost),
    ("ray-shooting-convergence", ray_shooting_convergence),
    ("time-to-accuracy", time_to_accuracy),
    ("linearized-cones", linearized_cones),
];

/// Whether a query row counts as answered in the figures (its σ and error are drawn, it counts
/// toward "queries answered"): the one place the figures decide it. Every answer with a σ to
/// measure counts (solved, approximate, relaxed or reduced accuracy); the error axis shows how far
/// each is from σ*.
pub fn answered(status: RowStatus) -> bool {
    status.has_answer()
}

/// What [`answered`] counts, for panel titles and captions.
pub const ANSWERED: &str = "any status with a σ";

/// Relative errors below this are drawn at it (a log axis has no zero).
pub const ERROR_FLOOR: f64 = 1e-16;

/// Panel size of figures with one panel per magnitude (two columns).
const GRID_PANEL: (u32, u32) = (620, 470);

/// A setting value for a label: `1e-6`, `0.25`, `16`.
pub fn short(v: f64) -> String {
    if v > 0.0 {
        let e = v.log10();
        if (e - e.round()).abs() < 1e-9 && !(-1.0..=3.0).contains(&e.round()) {
            return format!("1e{}", e.round() as i64);
        }
    }
    let s = format!("{v}");
    if s.len() > 8 { format!("{v:.3e}") } else { s }
}

/// How a solver is named in legends.
fn solver_name(solver: SolverKind) -> &'static str {
    match solver {
        SolverKind::Socp => "SOCP (clarabel)",
        SolverKind::RayShooting => "ray shooting",
        SolverKind::LpInner => "inner LP",
        SolverKind::LpOuter => "outer LP",
        SolverKind::Hierarchy => "hierarchy",
        SolverKind::RayShootingPaper => "ray shooting (paper's time)",
    }
}

/// The hierarchy's own answer: a tolerance at or above every facet gap a build ends with (the
/// paper's setting; no refinement).
fn is_own_answer(run: &RunRecord) -> bool {
    run.number("tolerance").is_some_and(|t| t >= 1.0)
}

/// The ε of a hierarchy run for a label.
fn epsilon_label(run: &RunRecord) -> String {
    match run.number("epsilon") {
        Some(e) => short(e),
        None => "default".into(),
    }
}

/// What determines a hierarchy's build: its ε and budgets (query settings left out), so that
/// runs that differ only in how they query share their builds' sizes.
fn build_key(run: &RunRecord) -> String {
    let s = &run.settings;
    format!(
        "{}|{}|{}|{}",
        s["epsilon"], s["max_facets"], s["max_memory_bytes"], s["max_build_seconds"]
    )
}

/// Final size of every recorded build: (task, build key) → (insertions, facets).
struct Builds(BTreeMap<(usize, String), (f64, f64)>);

impl Builds {
    fn new(r: &Results, traces: &[BuildTrace]) -> Builds {
        let mut map = BTreeMap::new();
        for t in traces {
            let Some(run) = r.run(&t.run) else { continue };
            if let (Some(ins), Some(facets)) = (t.last("insertions"), t.last("facets")) {
                map.insert((t.task, build_key(run)), (ins, facets));
            }
        }
        Builds(map)
    }

    fn get(&self, task: usize, run: &RunRecord) -> Option<(f64, f64)> {
        self.0.get(&(task, build_key(run))).copied()
    }
}

/// Per task, its longest build trace (the smallest ε passes through the larger ones' states).
fn longest_per_task(traces: &[BuildTrace]) -> Vec<&BuildTrace> {
    let mut best: BTreeMap<usize, &BuildTrace> = BTreeMap::new();
    for t in traces {
        let e = best.entry(t.task).or_insert(t);
        if t.steps.len() > e.steps.len() {
            *e = t;
        }
    }
    best.into_values().collect()
}

/// Magnitudes of the plan that `has` data, in plan order.
fn magnitudes_with(r: &Results, has: impl Fn(Magnitude) -> bool) -> Vec<Magnitude> {
    r.magnitudes.iter().copied().filter(|m| has(*m)).collect()
}

fn grid(panels: usize) -> usize {
    if panels >= 2 { 2 } else { 1 }
}

fn skip(why: &str) -> FigureOutcome {
    FigureOutcome::Skipped(why.to_string())
}

/// The first default-settings run of `solver` at `tolerance` (any tolerance if `None`).
fn reference_run(r: &Results, solver: SolverKind, tolerance: Option<f64>) -> Option<&RunRecord> {
    r.runs_of(solver).find(|run| {
        run.overrides.keys().all(|k| k == "tolerance")
            && tolerance.is_none_or(|t| {
                run.number("tolerance")
                    .is_some_and(|x| (x / t - 1.0).abs() < 1e-9)
            })
    })
}

/// Median query time of a run's cold rows (with their count).
fn median_time(r: &Results, run: &str, magnitude: Option<Magnitude>) -> Option<(f64, usize)> {
    let t: Vec<f64> = r
        .cold_rows(run, magnitude)
        .filter(|row| row.status != RowStatus::PrepareFailed)
        .map(|row| row.time_us)
        .collect();
    let p = point(0.0, t)?;
    Some((p.y, p.n))
}

/// What a figure shows, in numbers read off the figure itself (its medians), for the README of
/// `paper-figures/`: for the figures no claim of the paper measures on its own (ray shooting's
/// convergence, the linearized cones). `None` for the others or when the figure is not drawn.
pub fn measured(name: &str, r: &Results) -> Option<String> {
    let fig = match ALL.iter().find(|(n, _)| *n == name).map(|(_, f)| f(r))? {
        FigureOutcome::Drawn(f) => f,
        FigureOutcome::Skipped(_) => return None,
    };
    let g = |v: f64| super::canvas::plain(v);
    match name {
        "ray-shooting-convergence" => {
            let mut parts = Vec::new();
            for p in &fig.panels {
                let tol = p
                    .series
                    .iter()
                    .find(|s| s.horizontal)
                    .map(|s| s.points[0].y);
                let mut line = Vec::new();
                for s in p.series.iter().filter(|s| !s.horizontal) {
                    let (Some(first), Some(last)) = (s.points.first(), s.points.last()) else {
                        continue;
                    };
                    let reached = tol
                        .and_then(|t| s.points.iter().find(|q| q.y <= t))
                        .map_or("does not reach the requested gap".to_string(), |q| {
                            format!("reaches it after {} iterations", g(q.x))
                        });
                    line.push(format!(
                        "{} starts at {} (iteration {}), {reached}, ends at {} (iteration {})",
                        s.label,
                        g(first.y),
                        g(first.x),
                        g(last.y),
                        g(last.x)
                    ));
                }
                if !line.is_empty() {
                    parts.push(format!("{}: {}", p.title, line.join("; ")));
                }
            }
            let tol = fig
                .panels
                .iter()
                .flat_map(|p| p.series.iter().filter(|s| s.horizontal))
                .map(|s| s.points[0].y)
                .next();
            Some(format!(
                "Median certified gap of the traced solves{} — {}.",
                tol.map_or(String::new(), |t| format!(
                    " against the requested {}",
                    short(t)
                )),
                parts.join(". ")
            ))
        }
        "linearized-cones" => {
            let mut parts = Vec::new();
            let [err, time, ok] = [0, 1, 2].map(|i| fig.panels.get(i));
            for s in err?.series.iter().filter(|s| !s.horizontal) {
                let find = |panel: Option<&Panel>, k: f64| {
                    panel
                        .and_then(|p| p.series.iter().find(|t| t.label == s.label))
                        .and_then(|t| t.points.iter().find(|q| q.x == k))
                        .map(|q| q.y)
                };
                let per_k: Vec<String> = s
                    .points
                    .iter()
                    .map(|q| {
                        format!(
                            "K {}: error {}, {} µs, {} % answered",
                            g(q.x),
                            g(q.y),
                            find(time, q.x).map_or("-".into(), g),
                            find(ok, q.x).map_or("-".into(), |v| format!("{v:.0}"))
                        )
                    })
                    .collect();
                parts.push(format!("{}: {}", s.label, per_k.join("; ")));
            }
            let socp = time?
                .series
                .iter()
                .find(|s| s.horizontal)
                .map(|s| {
                    format!(
                        " The SOCP with exact cones: median {} µs.",
                        g(s.points[0].y)
                    )
                })
                .unwrap_or_default();
            Some(format!(
                "Medians over cold queries of every magnitude (errors over answered queries) — {}.{socp}",
                parts.join(". ")
            ))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_names_powers_of_ten() {
        assert_eq!(short(1e-6), "1e-6");
        assert_eq!(short(0.1), "0.1");
        assert_eq!(short(1e-2), "1e-2");
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(16.0), "16");
        assert_eq!(short(10.0), "10");
        assert_eq!(short(1e4), "1e4");
    }
}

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
//! Each function returns [`Outcome::Skipped`] with a one-line reason when the folder lacks the
//! data (a run, a trace kind), never an empty figure. Medians are drawn with their p10–p90 range:
//! over queries for query quantities, over grasps for build quantities.

use std::collections::BTreeMap;

use plotters::style::RGBColor;

use super::canvas::{
    Figure, LegendPlace, Marker, Panel, Point, Range, ScaleChoice, Series, Style, colour,
};
use super::data::{by_step, by_step_pairs, point, point2, values};
use crate::results::plan::RunRecord;
use crate::results::rows::{Mode, PrepareStatus, QueryKind, RowStatus};
use crate::results::{BuildTrace, Results};
use grasp_solvers::{Magnitude, SolverKind};

/// A drawn figure or why it was not drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The figure.
    Drawn(Figure),
    /// The folder lacks its data: one line saying what is missing.
    Skipped(String),
}

/// A figure function.
pub type FigureFn = fn(&Results) -> Outcome;

/// Every figure: its file stem and its function, in the order of the issue.
pub const ALL: [(&str, FigureFn); 6] = [
    ("hierarchy-convergence", hierarchy_convergence),
    ("hierarchy-query-time", hierarchy_query_time),
    ("hierarchy-build-cost", hierarchy_build_cost),
    ("ray-shooting-convergence", ray_shooting_convergence),
    ("time-to-accuracy", time_to_accuracy),
    ("linearized-cones", linearized_cones),
];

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

fn skip(why: &str) -> Outcome {
    Outcome::Skipped(why.to_string())
}

/// Figure 1: certified gap and true error against build insertions, per magnitude.
pub fn hierarchy_convergence(r: &Results) -> Outcome {
    let traces = r.build_traces(SolverKind::Hierarchy);
    if traces.is_empty() {
        return skip(
            "no hierarchy build traces in prepare_trace.csv (a hierarchy run with trace_preparation = true records them)",
        );
    }
    let builds = Builds::new(r, &traces);
    let longest = longest_per_task(&traces);
    let own: Vec<&RunRecord> = r
        .runs_of(SolverKind::Hierarchy)
        .filter(|h| is_own_answer(h))
        .collect();
    let mags = magnitudes_with(r, |m| longest.iter().any(|t| t.magnitude == m));
    let mut panels = Vec::new();
    let mut grasps = 0;
    for m in &mags {
        let mine: Vec<&&BuildTrace> = longest.iter().filter(|t| &t.magnitude == m).collect();
        grasps = grasps.max(mine.len());
        let worst: Vec<Vec<(f64, f64)>> = mine
            .iter()
            .map(|t| t.series("insertions", "worst_gap"))
            .collect();
        let median: Vec<Vec<(f64, f64)>> = mine
            .iter()
            .map(|t| t.series("insertions", "median_gap"))
            .collect();
        let mut series = vec![
            Series::new(
                "worst certified gap, probe directions",
                Style::line(colour(2)),
                by_step(&worst, 1),
                Range::Band,
            ),
            Series::new(
                "median certified gap, probe directions",
                Style::line(colour(1)),
                by_step(&median, 1),
                Range::Band,
            ),
        ];
        let mut located = Vec::new();
        let mut errors = Vec::new();
        for run in &own {
            let rows: Vec<_> = r
                .cold_rows(&run.label, Some(*m))
                .filter(|row| row.status.is_success())
                .collect();
            let xs: Vec<f64> = rows
                .iter()
                .filter_map(|row| builds.get(row.task, run).map(|b| b.0))
                .collect();
            if xs.len() != rows.len() || rows.is_empty() {
                continue;
            }
            let gaps = values(rows.iter().copied(), |row| row.located_gap);
            let errs = values(rows.iter().copied(), |row| {
                row.rel_error.map(|e| e.max(ERROR_FLOOR))
            });
            located.extend(point2(&xs, &gaps));
            errors.extend(point2(&xs, &errs));
        }
        located.sort_by(|a, b| a.x.total_cmp(&b.x));
        errors.sort_by(|a, b| a.x.total_cmp(&b.x));
        if !located.is_empty() {
            series.push(Series::new(
                "located facet's certified gap, queries",
                Style::points(colour(4), Marker::Square),
                located,
                Range::Bars,
            ));
        }
        if !errors.is_empty() {
            series.push(Series::new(
                "true relative error of the hierarchy's answer, queries",
                Style::points(colour(3), Marker::Circle),
                errors,
                Range::Bars,
            ));
        }
        panels.push(Panel::fitted(
            m.name(),
            ("insertions (build iterations)", ScaleChoice::Auto),
            ("relative gap / error", ScaleChoice::Log),
            series,
        ));
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("the hierarchy build traces hold no insertions with gaps");
    }
    let eps: Vec<String> = own.iter().map(|h| epsilon_label(h)).collect();
    Outcome::Drawn(Figure {
        name: "hierarchy-convergence".into(),
        title: "Polytope hierarchy: certified gap and true error against build iterations".into(),
        columns: grid(panels.len()),
        panels,
        panel_size: GRID_PANEL,
        legend: LegendPlace::Below,
        caption: vec![
            format!(
                "Lines: median over {grasps} grasps per magnitude (band p10–p90) of the build trace's gaps over its fixed probe directions; a build that stopped keeps its last value."
            ),
            if eps.is_empty() {
                "No own-answer hierarchy run (tolerance ≥ 1) in this folder: no query markers."
                    .into()
            } else {
                format!(
                    "Markers: the hierarchy's own answer (no refinement) at ε = {}, median over queries (bars p10–p90; x: insertions over grasps).",
                    eps.join(", ")
                )
            },
            format!("Data: {}.", r.source),
        ],
    })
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

/// Figure 2: online query time against facets, with ray shooting and the SOCP as references.
pub fn hierarchy_query_time(r: &Results) -> Outcome {
    let hierarchy: Vec<&RunRecord> = r.runs_of(SolverKind::Hierarchy).collect();
    if hierarchy.is_empty() {
        return skip("no hierarchy run in this folder");
    }
    let traces = r.build_traces(SolverKind::Hierarchy);
    if traces.is_empty() {
        return skip(
            "no hierarchy build traces in prepare_trace.csv: facet counts unknown (give a hierarchy run trace_preparation = true)",
        );
    }
    let builds = Builds::new(r, &traces);
    // Hierarchy runs grouped by tolerance: each group a line through its ε values.
    let mut groups: BTreeMap<String, (f64, Vec<&RunRecord>)> = BTreeMap::new();
    for h in &hierarchy {
        let t = h.number("tolerance").unwrap_or(f64::NAN);
        groups
            .entry(format!("{:020.12}", -t))
            .or_insert((t, Vec::new()))
            .1
            .push(h);
    }
    // A group that sweeps ε explicitly draws those builds; the default-ε run (ε unset) would
    // repeat one of them under another name.
    for (_, runs) in groups.values_mut() {
        if runs.iter().any(|h| h.number("epsilon").is_some()) {
            runs.retain(|h| h.number("epsilon").is_some());
        }
    }
    let rs_tolerances: Vec<f64> = r
        .runs_of(SolverKind::RayShooting)
        .filter(|run| run.overrides.keys().all(|k| k == "tolerance"))
        .filter_map(|run| run.number("tolerance"))
        .collect();
    let mags = magnitudes_with(r, |m| {
        hierarchy
            .iter()
            .any(|h| r.cold_rows(&h.label, Some(m)).next().is_some())
    });
    let mut panels = Vec::new();
    for m in &mags {
        let mut series = Vec::new();
        for (i, (tol, runs)) in groups.values().enumerate() {
            let mut pts = Vec::new();
            for run in runs {
                let rows: Vec<_> = r.cold_rows(&run.label, Some(*m)).collect();
                let facets: Vec<f64> = rows
                    .iter()
                    .filter_map(|row| builds.get(row.task, run).map(|b| b.1))
                    .collect();
                if facets.len() != rows.len() || rows.is_empty() {
                    continue;
                }
                let times: Vec<f64> = rows.iter().map(|row| row.time_us).collect();
                pts.extend(point2(&facets, &times));
            }
            pts.sort_by(|a, b| a.x.total_cmp(&b.x));
            if pts.is_empty() {
                continue;
            }
            let label = if *tol >= 1.0 {
                "hierarchy, own answer (no refinement)".to_string()
            } else {
                format!("hierarchy, refined to {}", short(*tol))
            };
            let marker = [Marker::Circle, Marker::Triangle, Marker::Square][i % 3];
            series.push(Series::new(
                label,
                Style::line(colour([1, 2, 4][i % 3])).with_marker(marker),
                pts,
                Range::Bars,
            ));
        }
        for (j, t) in rs_tolerances.iter().enumerate() {
            if let Some(run) = reference_run(r, SolverKind::RayShooting, Some(*t))
                && let Some((y, n)) = median_time(r, &run.label, Some(*m))
            {
                series.push(Series::reference(
                    format!("ray shooting, cold, tolerance {} (median)", short(*t)),
                    Style::dashed(colour([3, 6, 5][j % 3])),
                    y,
                    n,
                ));
            }
        }
        if let Some(run) = reference_run(r, SolverKind::Socp, None)
            && let Some((y, n)) = median_time(r, &run.label, Some(*m))
        {
            series.push(Series::reference(
                format!(
                    "SOCP (clarabel), tolerance {} (median)",
                    short(run.number("tolerance").unwrap_or(f64::NAN))
                ),
                Style::dashed(colour(0)),
                y,
                n,
            ));
        }
        let mut panel = Panel::fitted(
            m.name(),
            ("facets of the hierarchy", ScaleChoice::Auto),
            ("query time (µs)", ScaleChoice::Log),
            series,
        );
        // A millisecond is the paper's real-time budget: drawn when it is near the data.
        if panel.y.max > 100.0 {
            let lo = panel.y.min;
            panel.y = panel.y.including(lo, 1500.0);
            panel.series.push(Series::reference(
                "1 ms: the paper's real-time budget",
                Style {
                    width: 1,
                    ..Style::dashed(RGBColor(150, 150, 150))
                },
                1000.0,
                0,
            ));
        }
        panels.push(panel);
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("no hierarchy query with a recorded build size");
    }
    Outcome::Drawn(Figure {
        name: "hierarchy-query-time".into(),
        title: "Online query time against the hierarchy's size".into(),
        columns: grid(panels.len()),
        panels,
        panel_size: GRID_PANEL,
        legend: LegendPlace::Below,
        caption: vec![
            "Markers: median time per query of one hierarchy run (one ε), bars p10–p90 over queries (y) and facet counts over grasps (x); one thread, cold queries (directions and task wrenches).".into(),
            "Dashed: median time of the reference solvers on the same queries in the same sweep (times are comparable within one sweep only).".into(),
            format!("Data: {}.", r.source),
        ],
    })
}

/// Figure 3: build time, memory and facets against insertions.
pub fn hierarchy_build_cost(r: &Results) -> Outcome {
    let traces = r.build_traces(SolverKind::Hierarchy);
    if traces.is_empty() {
        return skip(
            "no hierarchy build traces in prepare_trace.csv (a hierarchy run with trace_preparation = true records them)",
        );
    }
    let longest = longest_per_task(&traces);
    let mags = magnitudes_with(r, |m| longest.iter().any(|t| t.magnitude == m));
    let metrics: [(&str, &str, f64); 3] = [
        ("time_ms", "build time (ms)", 1.0),
        ("memory_bytes", "memory (MiB)", 1.0 / (1024.0 * 1024.0)),
        ("facets", "live facets", 1.0),
    ];
    let mut panels = Vec::new();
    for (metric, label, scale) in metrics {
        let mut series = Vec::new();
        for (i, m) in mags.iter().enumerate() {
            let seqs: Vec<Vec<(f64, f64)>> = longest
                .iter()
                .filter(|t| &t.magnitude == m)
                .map(|t| {
                    t.series("insertions", metric)
                        .into_iter()
                        .map(|(x, y)| (x, y * scale))
                        .collect()
                })
                .collect();
            let pts = by_step(&seqs, 1);
            if !pts.is_empty() {
                series.push(Series::new(
                    m.name(),
                    Style::line(colour(1 + i)),
                    pts,
                    Range::Band,
                ));
            }
        }
        // The timed (untraced) builds of prepare.csv at their final size, for time and memory.
        if metric != "facets" {
            let builds = Builds::new(r, &traces);
            for (i, m) in mags.iter().enumerate() {
                let mut pts = Vec::new();
                for run in r.runs_of(SolverKind::Hierarchy) {
                    let preps: Vec<_> = r
                        .prepares
                        .iter()
                        .filter(|p| {
                            p.run == run.label && &p.magnitude == m && p.status == PrepareStatus::Ok
                        })
                        .collect();
                    let xs: Vec<f64> = preps
                        .iter()
                        .filter_map(|p| builds.get(p.task, run).map(|b| b.0))
                        .collect();
                    if xs.len() != preps.len() || preps.is_empty() {
                        continue;
                    }
                    let ys: Vec<f64> = preps
                        .iter()
                        .map(|p| {
                            if metric == "time_ms" {
                                p.prepare_us / 1e3
                            } else {
                                p.memory_bytes as f64 * scale
                            }
                        })
                        .collect();
                    pts.extend(point2(&xs, &ys));
                }
                pts.sort_by(|a, b| a.x.total_cmp(&b.x));
                if !pts.is_empty() {
                    series.push(Series::new(
                        format!("{m}, timed build (prepare.csv)"),
                        Style::points(colour(1 + i), Marker::Ring),
                        pts,
                        Range::Bars,
                    ));
                }
            }
        }
        panels.push(Panel::fitted(
            label,
            ("insertions (build iterations)", ScaleChoice::Auto),
            (label, ScaleChoice::Auto),
            series,
        ));
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("the hierarchy build traces hold no time, memory or facet counts");
    }
    Outcome::Drawn(Figure {
        name: "hierarchy-build-cost".into(),
        title: "Polytope hierarchy: offline build cost".into(),
        columns: 3,
        panels,
        panel_size: (560, 470),
        legend: LegendPlace::Below,
        caption: vec![
            "Lines: median over grasps (band p10–p90) of the build trace (a traced twin of the timed build: its time includes tracking the probe directions).".into(),
            "Rings: the timed builds of every hierarchy run (prepare.csv: wall time; heap the prepared solver holds) at their final insertion count, bars p10–p90 over grasps.".into(),
            format!("Data: {}.", r.source),
        ],
    })
}

/// Figure 4: ray shooting's certified gap against iterations, cold and warm.
pub fn ray_shooting_convergence(r: &Results) -> Outcome {
    let native: Vec<_> = r
        .traces
        .iter()
        .filter(|t| {
            t.source != "budget" && (t.solver == SolverKind::RayShooting || t.source == "facet")
        })
        .collect();
    if native.is_empty() {
        return skip(
            "no native ray-shooting traces in traces.csv (trace the ray-shooting runs: [traces] queries > 0)",
        );
    }
    // One sequence per traced solve: (task, run, mode, kind, query, step, source, magnitude).
    type Key = (
        usize,
        String,
        Mode,
        QueryKind,
        usize,
        Option<usize>,
        String,
        &'static str,
    );
    let mut solves: BTreeMap<Key, Vec<(f64, f64)>> = BTreeMap::new();
    for t in &native {
        let key = (
            t.task,
            t.run.clone(),
            t.mode,
            t.query_kind,
            t.query,
            t.step,
            t.source.clone(),
            t.magnitude.name(),
        );
        solves
            .entry(key)
            .or_default()
            .push((t.iterations as f64, t.gap.unwrap_or(f64::INFINITY)));
    }
    type Selects = fn(&Key) -> bool;
    let classes: [(&str, Style, Selects); 3] = [
        ("cold start", Style::line(colour(2)), |k| {
            k.6 == "native" && k.2 == Mode::Cold && k.3 != QueryKind::Trajectories
        }),
        (
            "warm from the hierarchy's located facet",
            Style::line(colour(3)),
            |k| k.6 == "facet",
        ),
        // The first traced step of a trajectory has no previous answer: it starts cold.
        (
            "warm from the previous answer along a trajectory",
            Style::line(colour(1)),
            |k| {
                k.6 == "native"
                    && k.2 == Mode::Warm
                    && k.3 == QueryKind::Trajectories
                    && k.5.is_some_and(|s| s > 0)
            },
        ),
    ];
    let mags = magnitudes_with(r, |m| native.iter().any(|t| t.magnitude == m));
    let tolerance =
        reference_run(r, SolverKind::RayShooting, None).and_then(|run| run.number("tolerance"));
    let mut panels = Vec::new();
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for m in &mags {
        let mut series = Vec::new();
        for (label, style, selects) in &classes {
            let seqs: Vec<Vec<(f64, f64)>> = solves
                .iter()
                .filter(|(k, _)| selects(k) && k.7 == m.name())
                .map(|(_, v)| v.clone())
                .collect();
            *counts.entry(label).or_default() += seqs.len();
            let pts = by_step(&seqs, 0);
            if !pts.is_empty() {
                series.push(Series::new(*label, *style, pts, Range::Band));
            }
        }
        if let Some(t) = tolerance
            && !series.is_empty()
        {
            series.push(Series::reference(
                format!("requested gap {}", short(t)),
                Style::dashed(colour(0)),
                t,
                0,
            ));
        }
        panels.push(Panel::fitted(
            m.name(),
            ("iterations (pivots and Newton steps)", ScaleChoice::Linear),
            ("certified gap upper/lower − 1", ScaleChoice::Log),
            series,
        ));
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("the ray-shooting traces hold no certified gaps");
    }
    let counted: Vec<String> = classes
        .iter()
        .map(|(l, _, _)| format!("{l}: {}", counts.get(l).copied().unwrap_or(0)))
        .collect();
    Outcome::Drawn(Figure {
        name: "ray-shooting-convergence".into(),
        title: "Ray shooting: certified gap against iterations".into(),
        columns: grid(panels.len()),
        panels,
        panel_size: GRID_PANEL,
        legend: LegendPlace::Below,
        caption: vec![
            "Median over traced solves (band p10–p90) of the certified gap after k iterations; a solve that stopped keeps its final gap, one without a certified gap yet counts as +∞.".into(),
            "Facet: the engine from the located facet's six vertices with its Newton hand-over on, as the hierarchy refines; trajectory: ray shooting's warm variant at its settings.".into(),
            format!("Traced solves, all magnitudes — {}.", counted.join("; ")),
            format!("Data: {}.", r.source),
        ],
    })
}

/// A family of runs for the Pareto view: one solver (and, for the hierarchy, own answer or
/// refined), its runs differing in the settings the config gave.
fn families(r: &Results) -> Vec<(String, Vec<&RunRecord>)> {
    let mut out: Vec<(String, Vec<&RunRecord>)> = Vec::new();
    for run in &r.runs {
        let family = match run.solver {
            SolverKind::Hierarchy if is_own_answer(run) => "hierarchy, own answer".to_string(),
            SolverKind::Hierarchy => "hierarchy, refined".to_string(),
            s => solver_name(s).to_string(),
        };
        match out.iter_mut().find(|(f, _)| *f == family) {
            Some((_, v)) => v.push(run),
            None => out.push((family, vec![run])),
        }
    }
    for (name, runs) in &mut out {
        // Name the settings that vary within the family: "ray shooting (tolerance 1e-2 … 1e-9)".
        let mut keys: Vec<&str> = runs
            .iter()
            .flat_map(|r| r.overrides.keys().map(String::as_str))
            .collect();
        keys.sort_unstable();
        keys.dedup();
        let mut parts = Vec::new();
        for k in keys {
            if k == "tolerance" && name.starts_with("hierarchy, own") {
                continue;
            }
            let mut vals: Vec<f64> = runs.iter().filter_map(|r| r.number(k)).collect();
            vals.sort_by(f64::total_cmp);
            vals.dedup();
            let what = match k {
                "epsilon" => "ε",
                "generators" => "K",
                other => other,
            };
            if !vals.is_empty() {
                parts.push(format!(
                    "{what} {}",
                    vals.iter()
                        .map(|v| short(*v))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
        }
        if !parts.is_empty() {
            *name = format!("{name} ({})", parts.join("; "));
        }
    }
    out
}

/// Figure 5: relative error against time for every run, and the iterative solvers by iteration.
pub fn time_to_accuracy(r: &Results) -> Outcome {
    if r.rows.iter().all(|row| row.rel_error.is_none()) {
        return skip("no row has a relative error (every reference failed)");
    }
    let fams = families(r);
    let mags = magnitudes_with(r, |m| r.rows.iter().any(|row| row.magnitude == m));
    let markers = [
        Marker::Circle,
        Marker::Square,
        Marker::Triangle,
        Marker::Cross,
        Marker::Ring,
    ];
    let mut clamped = false;
    let mut panels = Vec::new();
    for m in &mags {
        let mut series = Vec::new();
        for (i, (name, runs)) in fams.iter().enumerate() {
            let mut pts = Vec::new();
            for run in runs {
                let rows: Vec<_> = r
                    .cold_rows(&run.label, Some(*m))
                    .filter(|row| row.status.is_success() && row.rel_error.is_some())
                    .collect();
                let times: Vec<f64> = rows.iter().map(|row| row.time_us).collect();
                let errs: Vec<f64> = rows
                    .iter()
                    .map(|row| {
                        let e = row.rel_error.unwrap_or(f64::NAN);
                        clamped |= e < ERROR_FLOOR;
                        e.max(ERROR_FLOOR)
                    })
                    .collect();
                pts.extend(point2(&times, &errs));
            }
            pts.sort_by(|a, b| a.x.total_cmp(&b.x));
            if !pts.is_empty() {
                series.push(Series::new(
                    name.clone(),
                    Style {
                        width: 1,
                        ..Style::line(colour(i)).with_marker(markers[i % markers.len()])
                    },
                    pts,
                    Range::Bars,
                ));
            }
        }
        // After k iterations: budget traces (the time of a solve with iteration limit k) and
        // native traces (time since the start of the solve), per traced solve, then medians.
        type Solve = (usize, String, QueryKind, usize, Option<usize>);
        // (solver, source) → solve → its steps (k, time, error).
        type Steps = BTreeMap<Solve, Vec<(f64, f64, f64)>>;
        let mut k_series: BTreeMap<(String, String), Steps> = BTreeMap::new();
        for t in r
            .traces
            .iter()
            .filter(|t| &t.magnitude == m && t.mode == Mode::Cold)
        {
            let Some(run) = r.run(&t.run) else { continue };
            if t.source == "facet" || !run.is_default() {
                continue;
            }
            let k = if t.source == "budget" {
                t.k
            } else {
                t.iterations
            };
            let e = t.rel_error.map_or(f64::INFINITY, |e| {
                clamped |= e < ERROR_FLOOR;
                e.max(ERROR_FLOOR)
            });
            k_series
                .entry((run.solver.name().to_string(), t.source.clone()))
                .or_default()
                .entry((t.task, t.run.clone(), t.query_kind, t.query, t.step))
                .or_default()
                .push((k as f64, t.time_us, e));
        }
        for (j, ((solver, source), solves)) in k_series.iter().enumerate() {
            let seqs: Vec<Vec<(f64, f64, f64)>> = solves.values().cloned().collect();
            let pts = by_step_pairs(&seqs, 1);
            if pts.len() < 2 {
                continue;
            }
            let what = if source == "budget" {
                "after k interior-point iterations"
            } else {
                "after k iterations (trace)"
            };
            // Keyed by name so that the series keep the order of the names.
            let solver: SolverKind = solver.parse().expect("written from a SolverKind");
            let c = fams
                .iter()
                .position(|(f, _)| f.starts_with(solver_name(solver)))
                .unwrap_or(4 + j);
            series.push(Series::new(
                format!("{}, {what}", solver_name(solver)),
                Style::dashed(colour(c)),
                pts,
                Range::None,
            ));
        }
        panels.push(Panel::fitted(
            m.name(),
            ("time per query (µs)", ScaleChoice::Log),
            ("relative error |σ − σ*|/σ*", ScaleChoice::Log),
            series,
        ));
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("no successful cold query with a relative error");
    }
    let mut caption = vec![
        "Markers: one run each (a solver with one setting), median time and median error over its cold queries (directions and task wrenches), bars p10–p90; failures left out (see the report's success rates).".into(),
        "Dashed: the default runs' convergence traces, medians over traced queries after k iterations (SOCP and LPs: a solve with iteration limit k; ray shooting: time since the start).".into(),
    ];
    if clamped {
        caption.push(format!(
            "Errors below {} are drawn at {} (a log axis has no zero).",
            short(ERROR_FLOOR),
            short(ERROR_FLOOR)
        ));
    }
    caption.push(format!("Data: {}.", r.source));
    Outcome::Drawn(Figure {
        name: "time-to-accuracy".into(),
        title: "Time to accuracy: relative error against query time".into(),
        columns: grid(panels.len()),
        // One panel is tall enough for the legend beside it; a grid puts it below.
        legend: if panels.len() == 1 {
            LegendPlace::Right
        } else {
            LegendPlace::Below
        },
        panels,
        panel_size: GRID_PANEL,
        caption,
    })
}

/// Figure 6: the linearized-cone LPs against their number of generators.
pub fn linearized_cones(r: &Results) -> Outcome {
    let lps: Vec<&RunRecord> = r
        .runs
        .iter()
        .filter(|run| run.solver == SolverKind::LpInner || run.solver == SolverKind::LpOuter)
        .collect();
    let counts: std::collections::BTreeSet<i64> = lps
        .iter()
        .filter_map(|run| run.number("generators").map(|g| g as i64))
        .collect();
    if counts.len() < 2 {
        return skip(
            "fewer than two generator counts among the LP runs (a grid over generators draws this figure)",
        );
    }
    let mut err_series = Vec::new();
    let mut time_series = Vec::new();
    let mut ok_series = Vec::new();
    for (i, solver) in [SolverKind::LpInner, SolverKind::LpOuter]
        .into_iter()
        .enumerate()
    {
        let mut e_pts = Vec::new();
        let mut t_pts = Vec::new();
        let mut s_pts = Vec::new();
        for run in lps.iter().filter(|run| run.solver == solver) {
            let Some(k) = run.number("generators") else {
                continue;
            };
            // Runs that change more than the generators are other experiments.
            if run.overrides.keys().any(|key| key != "generators") {
                continue;
            }
            let rows: Vec<_> = r.cold_rows(&run.label, None).collect();
            if rows.is_empty() {
                continue;
            }
            let errs = values(
                rows.iter().copied().filter(|row| row.status.is_success()),
                |row| row.rel_error.map(|e| e.max(ERROR_FLOOR)),
            );
            e_pts.extend(point(k, errs));
            t_pts.extend(point(k, rows.iter().map(|row| row.time_us)));
            let ok = rows.iter().filter(|row| row.status.is_success()).count();
            s_pts.push(Point {
                n: rows.len(),
                ..Point::at(k, 100.0 * ok as f64 / rows.len() as f64)
            });
        }
        for v in [&mut e_pts, &mut t_pts, &mut s_pts] {
            v.sort_by(|a, b| a.x.total_cmp(&b.x));
        }
        let marker = [Marker::Circle, Marker::Square][i];
        let name = solver_name(solver);
        let style = Style::line(colour(1 + i)).with_marker(marker);
        err_series.push(Series::new(name, style, e_pts, Range::Band));
        time_series.push(Series::new(name, style, t_pts, Range::Band));
        ok_series.push(Series::new(name, style, s_pts, Range::None));
    }
    if let Some(run) = reference_run(r, SolverKind::Socp, None) {
        if let Some((y, n)) = median_time(r, &run.label, None) {
            time_series.push(Series::reference(
                "SOCP (clarabel), exact cones (median)",
                Style::dashed(colour(0)),
                y,
                n,
            ));
        }
        let errs = values(
            r.cold_rows(&run.label, None)
                .filter(|row| row.status.is_success()),
            |row| row.rel_error.map(|e| e.max(ERROR_FLOOR)),
        );
        if let Some(p) = point(0.0, errs) {
            err_series.push(Series::reference(
                "SOCP (clarabel), exact cones (median)",
                Style::dashed(colour(0)),
                p.y,
                p.n,
            ));
        }
    }
    let mut success_panel = Panel::fitted(
        "answered (solved or reduced accuracy)",
        ("generators per contact K", ScaleChoice::Log),
        ("queries answered (%)", ScaleChoice::Linear),
        ok_series,
    );
    success_panel.y = success_panel.y.including(0.0, 100.0);
    success_panel.y.max = success_panel.y.max.min(104.0);
    let mut panels = vec![
        Panel::fitted(
            "relative error",
            ("generators per contact K", ScaleChoice::Log),
            ("relative error |σ − σ*|/σ*", ScaleChoice::Log),
            err_series,
        ),
        Panel::fitted(
            "time per query",
            ("generators per contact K", ScaleChoice::Log),
            ("query time (µs)", ScaleChoice::Log),
            time_series,
        ),
        success_panel,
    ];
    for p in &mut panels {
        p.x = p.x.clone().marked(counts.iter().map(|k| *k as f64));
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("the LP runs have no cold queries");
    }
    let mags = r
        .magnitudes
        .iter()
        .map(|m| m.name())
        .collect::<Vec<_>>()
        .join(", ");
    Outcome::Drawn(Figure {
        name: "linearized-cones".into(),
        title: "Linearized friction cones: error and time against generators".into(),
        columns: 3,
        panels,
        panel_size: (560, 470),
        legend: LegendPlace::Below,
        caption: vec![
            format!(
                "Median over cold queries of every magnitude ({mags}), band p10–p90; errors over answered queries only. Inner LP: K generators inside each cone (σ ≥ σ*); outer LP: K tangent facets (σ ≤ σ*)."
            ),
            format!("Data: {}.", r.source),
        ],
    })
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

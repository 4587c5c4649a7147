//! `graspbench report RESULTS`: per run (a solver with its settings) and query kind, overall and
//! per magnitude — success rate, relative error and certified gap (median, p90, worst), time per
//! query (median, p90, p99), preparation time and memory, iterations, and the median-time ratio
//! against a baseline run measured in the same sweep — printed and written as `report.md` and
//! `report.csv`.
//!
//! Failures are charged, never dropped: the success rate counts every row, and a row succeeds
//! only when its status is `solved` (σ within the accuracy of σ*; see `Status`). Every other
//! status is listed with its count (`approximate`, the linearized LPs' usual answer, and
//! `relaxed` among them; `reduced-accuracy` also counted on its own). Error and gap statistics are
//! over the rows with an answer (`Status::has_answer`: solved, approximate, relaxed, reduced
//! accuracy), so a linearization's error is measured even where it is not a success; time
//! statistics are over every row that ran, failures included, since a failed solve costs its
//! time too. Queries whose reference failed have no error and are counted in the header. Compare
//! times only as ratios within one report.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::cli::ReportArgs;
use crate::provenance::Provenance;
use crate::results::Results;
use crate::results::rows::{PrepareRecord, QueryKind, Row, RowStatus};
use crate::stats::{max, median, quantile};
use crate::store;
use grasp_solvers::{Magnitude, Status};

/// One line of the report.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Line {
    /// `all` or a magnitude.
    pub magnitude: String,
    /// Query kind.
    pub query_kind: String,
    /// Run label.
    pub run: String,
    /// Solver.
    pub solver: String,
    /// `cold` or `warm`.
    pub mode: String,
    /// Rows.
    pub queries: usize,
    /// Rows with status `solved`, over all rows.
    pub success_rate: f64,
    /// Rows with status `reduced-accuracy`.
    pub reduced_accuracy: usize,
    /// Other statuses with their counts (`approximate:40 iteration-limit:3`).
    pub failures: String,
    /// Relative error against σ*: median, p90, worst.
    pub median_rel_error: f64,
    /// p90 relative error.
    pub p90_rel_error: f64,
    /// Worst relative error.
    pub max_rel_error: f64,
    /// Certified gap: median, p90, worst (NaN for methods without both bounds).
    pub median_gap: f64,
    /// p90 gap.
    pub p90_gap: f64,
    /// Worst gap.
    pub max_gap: f64,
    /// Time per query (µs): median, p90, p99.
    pub median_us: f64,
    /// p90 time.
    pub p90_us: f64,
    /// p99 time.
    pub p99_us: f64,
    /// Median time over the baseline's median time in the same group.
    pub ratio_to_baseline: f64,
    /// Median preparation time (ms).
    pub prepare_ms: f64,
    /// Median heap the prepared solver holds (KiB).
    pub memory_kib: f64,
    /// Largest peak heap during preparation (KiB).
    pub peak_kib: f64,
    /// Median iterations.
    pub median_iterations: f64,
}

/// An error-like statistic for the Markdown table: `-` where there was nothing to measure.
fn sci(x: f64) -> String {
    if x.is_nan() {
        "-".into()
    } else {
        crate::table::sci(x)
    }
}

/// A time or size: `-` where there was nothing to measure.
fn fixed(x: f64, digits: usize) -> String {
    if x.is_nan() {
        "-".into()
    } else {
        format!("{x:.digits$}")
    }
}

fn line(
    magnitude: &str,
    query_kind: &str,
    run: &str,
    rows: &[&Row],
    prepares: &[&PrepareRecord],
) -> Line {
    let n = rows.len();
    let ok: Vec<&&Row> = rows.iter().filter(|r| r.status.is_success()).collect();
    let answered: Vec<&&Row> = rows.iter().filter(|r| r.status.has_answer()).collect();
    let mut failures: BTreeMap<&str, usize> = BTreeMap::new();
    for r in rows.iter().filter(|r| !r.status.is_success()) {
        *failures.entry(r.status.name()).or_default() += 1;
    }
    let mut errors: Vec<f64> = answered.iter().filter_map(|r| r.rel_error).collect();
    let mut gaps: Vec<f64> = answered.iter().filter_map(|r| r.gap).collect();
    let mut times: Vec<f64> = rows
        .iter()
        .filter(|r| r.status != RowStatus::PrepareFailed)
        .map(|r| r.time_us)
        .collect();
    let mut iterations: Vec<f64> = rows.iter().map(|r| r.iterations as f64).collect();
    let mut prep_ms: Vec<f64> = prepares.iter().map(|p| p.prepare_us / 1e3).collect();
    let mut memory: Vec<f64> = prepares
        .iter()
        .map(|p| p.memory_bytes as f64 / 1024.0)
        .collect();
    let peaks: Vec<f64> = prepares
        .iter()
        .map(|p| p.peak_bytes as f64 / 1024.0)
        .collect();
    let mut modes: Vec<&str> = rows.iter().map(|r| r.mode.name()).collect();
    modes.sort();
    modes.dedup();
    Line {
        magnitude: magnitude.into(),
        query_kind: query_kind.into(),
        run: run.into(),
        solver: rows
            .first()
            .map(|r| r.solver.name().to_string())
            .unwrap_or_default(),
        mode: modes.join("+"),
        queries: n,
        success_rate: ok.len() as f64 / n.max(1) as f64,
        reduced_accuracy: rows
            .iter()
            .filter(|r| r.status == RowStatus::Solver(Status::ReducedAccuracy))
            .count(),
        failures: failures
            .iter()
            .map(|(s, c)| format!("{s}:{c}"))
            .collect::<Vec<_>>()
            .join(" "),
        median_rel_error: median(&mut errors),
        p90_rel_error: quantile(&mut errors, 0.9),
        max_rel_error: max(&errors),
        median_gap: median(&mut gaps),
        p90_gap: quantile(&mut gaps, 0.9),
        max_gap: max(&gaps),
        median_us: median(&mut times),
        p90_us: quantile(&mut times, 0.9),
        p99_us: quantile(&mut times, 0.99),
        ratio_to_baseline: f64::NAN,
        prepare_ms: median(&mut prep_ms),
        memory_kib: median(&mut memory),
        peak_kib: max(&peaks),
        median_iterations: median(&mut iterations),
    }
}

/// The report of a results folder: its lines and the Markdown text.
pub fn build(dir: &Path, baseline: Option<&str>) -> Result<(Vec<Line>, String), String> {
    let status = store::read_status(dir)?;
    let results = Results::load(dir)?;
    let plan = &results.plan;
    // Rows altered after they were written (an edited digit, a second writer) are no report.
    crate::integrity::check_folder(dir, status.shard, plan.tasks, status.complete)?;
    let rows = &results.rows;
    let prepares = &results.prepares;
    let provenance = Provenance::load(&dir.join(store::PROVENANCE)).ok();
    let runs: Vec<String> = plan.runs.iter().map(|r| r.label.clone()).collect();
    if runs.is_empty() {
        return Err(format!(
            "{}: the plan lists no runs",
            dir.join(store::PLAN).display()
        ));
    }
    let baseline = match baseline {
        Some(b) => b.to_string(),
        None => plan.baseline.clone().unwrap_or_else(|| runs[0].clone()),
    };
    if !runs.contains(&baseline) {
        return Err(format!(
            "--baseline: no run is labelled '{baseline}' (runs: {})",
            runs.join(", ")
        ));
    }
    // `None`: every magnitude (`all` in the report).
    let scopes = std::iter::once(None).chain(plan.magnitudes.iter().copied().map(Some));
    let in_scope = |scope: Option<Magnitude>, m: Magnitude| scope.is_none_or(|s| s == m);

    let mut lines = Vec::new();
    for scope in scopes {
        let scope_name = scope.map_or("all", Magnitude::name);
        for kind in QueryKind::ALL {
            let mut group: Vec<Line> = Vec::new();
            for run in &runs {
                let selected: Vec<&Row> = rows
                    .iter()
                    .filter(|r| {
                        &r.run == run && r.query_kind == kind && in_scope(scope, r.magnitude)
                    })
                    .collect();
                if selected.is_empty() {
                    continue;
                }
                let mode = selected[0].mode;
                let preps: Vec<&PrepareRecord> = prepares
                    .iter()
                    .filter(|p| &p.run == run && p.mode == mode && in_scope(scope, p.magnitude))
                    .collect();
                group.push(line(scope_name, kind.name(), run, &selected, &preps));
            }
            if let Some(base) = group
                .iter()
                .find(|l| l.run == baseline)
                .map(|l| l.median_us)
            {
                for l in &mut group {
                    l.ratio_to_baseline = l.median_us / base;
                }
            }
            lines.extend(group);
        }
    }

    let mut md = String::new();
    let name = &plan.name;
    let _ = writeln!(md, "# Sweep report: {name}\n");
    if let Some(d) = Some(&plan.description).filter(|d| !d.is_empty()) {
        let _ = writeln!(md, "{d}\n");
    }
    if !status.complete {
        let _ = writeln!(
            md,
            "**Incomplete: {} of {} tasks finished** (shard {}/{}); the numbers cover the finished tasks only.\n",
            status.done, status.tasks, status.shard[0], status.shard[1]
        );
    }
    let failed_refs = rows
        .iter()
        .filter(|r| r.reference_status == "failed")
        .count();
    let disagreeing = rows
        .iter()
        .filter(|r| r.reference_status == "disagrees")
        .count();
    let _ = writeln!(
        md,
        "{} rows from {} tasks; reference: SOCP at tolerance {} cross-checked against ray shooting's certified interval — {} rows without σ* (reference failed), {} rows whose σ* lies outside that interval. Baseline for time ratios: `{baseline}`.\n",
        rows.len(),
        status.done,
        // As JSON writes it (`1e-10`), as the report always has.
        serde_json::Value::from(plan.reference.tolerance),
        failed_refs,
        disagreeing
    );
    if let Some(p) = &provenance {
        let commits: Vec<String> = p
            .sessions
            .iter()
            .map(|s| {
                format!(
                    "{}{}",
                    &s.git.commit[..s.git.commit.len().min(12)],
                    if s.git.dirty == Some(true) {
                        " (dirty)"
                    } else {
                        ""
                    }
                )
            })
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        if let Some(s) = p.sessions.first() {
            let _ = writeln!(
                md,
                "Made by graspbench {} ({}) at commit {} on {} ({} cores), {} session(s), first started {}.\n",
                p.graspbench,
                p.rustc,
                commits.join(", "),
                s.host.cpu,
                s.host.cores,
                p.sessions.len(),
                s.started
            );
        }
    }
    let _ = writeln!(
        md,
        "Success: status `solved` (σ within the accuracy of σ*) over all rows; every other status listed with its count. Errors and gaps: over rows with an answer (solved, approximate, relaxed, reduced-accuracy). Times: every row that ran, µs per query on one thread. Preparation: median time and retained heap, largest peak heap.\n"
    );
    let header = "| run | mode | queries | success | failures | err med | err p90 | err max | gap med | gap p90 | gap max | µs med | µs p90 | µs p99 | ratio | prep ms | mem KiB | peak KiB | iter med |\n|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    let mut current = (String::new(), String::new());
    for l in &lines {
        let key = (l.magnitude.clone(), l.query_kind.clone());
        if key != current {
            let scope = if l.magnitude == "all" {
                "all magnitudes".to_string()
            } else {
                l.magnitude.clone()
            };
            let _ = write!(md, "\n## {} — {}\n\n{header}", l.query_kind, scope);
            current = key;
        }
        let _ = writeln!(
            md,
            "| `{}` | {} | {} | {:.1}% | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            l.run,
            l.mode,
            l.queries,
            100.0 * l.success_rate,
            if l.failures.is_empty() {
                "-".into()
            } else {
                l.failures.clone()
            },
            sci(l.median_rel_error),
            sci(l.p90_rel_error),
            sci(l.max_rel_error),
            sci(l.median_gap),
            sci(l.p90_gap),
            sci(l.max_gap),
            fixed(l.median_us, 1),
            fixed(l.p90_us, 1),
            fixed(l.p99_us, 1),
            fixed(l.ratio_to_baseline, 3),
            fixed(l.prepare_ms, 3),
            fixed(l.memory_kib, 1),
            fixed(l.peak_kib, 1),
            l.median_iterations
        );
    }
    Ok((lines, md))
}

pub fn run(a: &ReportArgs) -> Result<(), String> {
    let (lines, md) = build(&a.results, a.baseline.as_deref())?;
    let out = a.out.clone().unwrap_or_else(|| a.results.clone());
    std::fs::create_dir_all(&out)
        .map_err(|e| format!("--out: cannot create {}: {e}", out.display()))?;
    store::write_atomic(&out.join("report.md"), md.as_bytes())?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for l in &lines {
        w.serialize(l).map_err(|e| e.to_string())?;
    }
    let bytes = w.into_inner().map_err(|e| e.to_string())?;
    store::write_atomic(&out.join("report.csv"), &bytes)?;
    print!("{md}");
    Ok(())
}

//! `graspbench reproduce [--quick] [--out DIR]`: every figure and table behind the seed paper's
//! claims from one command — the sweep of `sweeps/reproduce.toml` (`sweeps/reproduce-quick.toml`
//! with `--quick`), its report, the six figures of [`crate::plot`], and the paper's claims set
//! beside what the run measured.
//!
//! Layout under DIR (default: the working directory, which must be the repository root since the
//! configs are read from there; `target/reproduce-quick` with `--quick`, so that a quick run never
//! overwrites the committed figures):
//!
//! | path | what |
//! |---|---|
//! | `results/<sweep>/` | the sweep's results folder, `report.md` / `report.csv`, `claims.md` / `claims.csv`, `figures/<name>.csv` (the numbers each figure draws) |
//! | `paper-figures/<name>.svg` | the figures |
//! | `paper-figures/README.md` | figure by figure: the claim it checks, what this run measured, where they disagree and why |
//!
//! Every number written comes from the results folder, through [`Results`]; the claims'
//! verdicts are computed, not typed (thresholds below). A previous run's folder is replaced, and
//! the six figure files are removed before drawing, so a figure the new run cannot draw does not
//! survive from an old one. Times are medians on one thread of whatever machine ran the sweep:
//! the claims compare them only as ratios within the run.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::bench::BenchSummary;
use crate::cli::{ReproduceArgs, SweepArgs};
use crate::plot::data::point;
use crate::plot::figures::{self, short};
use crate::plot::{self, Written};
use crate::provenance::Provenance;
use crate::results::Results;
use crate::results::plan::{PlanRecord, RunRecord};
use crate::results::rows::{Mode, PrepareStatus, RowStatus};
use crate::store::{self, write_atomic};
use grasp_solvers::{Magnitude, SolverKind};

/// The full run's configuration, relative to the repository root.
pub const FULL_CONFIG: &str = "sweeps/reproduce.toml";
/// The quick run's.
pub const QUICK_CONFIG: &str = "sweeps/reproduce-quick.toml";

/// The paper's real-time budget per query (µs).
const REAL_TIME_US: f64 = 1000.0;

/// Where a reproduce run reads and writes.
#[derive(Debug, Clone)]
pub struct Layout {
    /// The configuration.
    pub config: PathBuf,
    /// The sweep's results folder.
    pub results: PathBuf,
    /// The figures' folder.
    pub figures: PathBuf,
    /// The figures' data tables.
    pub tables: PathBuf,
}

impl Layout {
    fn new(a: &ReproduceArgs, sweep_name: &str) -> Layout {
        let root = a.out.clone().unwrap_or_else(|| {
            PathBuf::from(if a.quick {
                "target/reproduce-quick"
            } else {
                "."
            })
        });
        let results = root.join("results").join(sweep_name);
        Layout {
            config: PathBuf::from(if a.quick { QUICK_CONFIG } else { FULL_CONFIG }),
            tables: results.join("figures"),
            results,
            figures: root.join("paper-figures"),
        }
    }
}

/// A previous run's results folder: an error unless `--force` (the folder is removed, only a
/// results folder of the same sweep) or `--resume` (it is kept for the sweep to continue).
fn clear_previous(dir: &Path, sweep_name: &str, a: &ReproduceArgs) -> Result<(), String> {
    if !dir.exists() {
        return Ok(());
    }
    let plan = dir.join(store::PLAN);
    let same = plan.exists() && PlanRecord::load(&plan).is_ok_and(|p| p.name == sweep_name);
    let empty = std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_none());
    if !same && !empty {
        return Err(format!(
            "--out: {} exists and is not a results folder of '{sweep_name}': move it or choose another --out",
            dir.display()
        ));
    }
    if empty || a.resume {
        return Ok(());
    }
    if !a.force {
        return Err(format!(
            "{} already holds a run of '{sweep_name}': pass --force to replace it, or --resume \
             to continue it",
            dir.display()
        ));
    }
    std::fs::remove_dir_all(dir).map_err(|e| format!("cannot replace {}: {e}", dir.display()))
}

pub fn run(a: &ReproduceArgs) -> Result<(), String> {
    let started = Instant::now();
    let config = PathBuf::from(if a.quick { QUICK_CONFIG } else { FULL_CONFIG });
    if !config.exists() {
        return Err(format!(
            "{} not found: run reproduce from the repository root",
            config.display()
        ));
    }
    let plan = crate::config::load(&config)?;
    let layout = Layout::new(a, &plan.name);
    clear_previous(&layout.results, &plan.name, a)?;
    crate::sweep::run(&SweepArgs {
        config: layout.config.clone(),
        out: Some(layout.results.clone()),
        threads: a.threads,
        resume: a.resume && layout.results.join(store::PLAN).exists(),
        force: false,
        shard: None,
        stop_after: None,
        hold_lock_until: None,
    })?;
    let (lines, md) = crate::report::build(&layout.results, None)?;
    write_atomic(&layout.results.join("report.md"), md.as_bytes())?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for l in &lines {
        w.serialize(l).map_err(|e| e.to_string())?;
    }
    write_atomic(
        &layout.results.join("report.csv"),
        &w.into_inner().map_err(|e| e.to_string())?,
    )?;
    std::fs::create_dir_all(&layout.figures)
        .map_err(|e| format!("--out: cannot create {}: {e}", layout.figures.display()))?;
    for (name, _) in figures::ALL {
        let old = layout.figures.join(format!("{name}.svg"));
        if old.exists() {
            std::fs::remove_file(&old)
                .map_err(|e| format!("cannot replace {}: {e}", old.display()))?;
        }
    }
    let written = plot::plot_folder(&layout.results, &layout.figures, &layout.tables)?;
    let r = Results::load(&layout.results)?;
    let claims = evaluate(&r);
    let bench = match &a.bench {
        Some(dir) if !dir.is_dir() => {
            return Err(format!("--bench: {} is not a folder", dir.display()));
        }
        Some(dir) => hierarchy_bench(dir),
        None => Vec::new(),
    };
    write_atomic(
        &layout.results.join("claims.md"),
        claims_table(&claims).as_bytes(),
    )?;
    write_atomic(&layout.results.join("claims.csv"), &claims_csv(&claims)?)?;
    let readme = readme(&r, &layout, a, &claims, &written, &bench);
    write_atomic(&layout.figures.join("README.md"), readme.as_bytes())?;
    print!("{}", plot::summary(&written));
    println!(
        "wrote {} (report.md, claims.md) and {}; {:.0} s in all",
        layout.results.display(),
        layout.figures.join("README.md").display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// A claim of the paper set against this run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Claim {
    /// Short key.
    pub key: &'static str,
    /// The claim as the paper makes it.
    pub claim: &'static str,
    /// The figures that check it.
    pub figures: &'static str,
    /// What this run measured (one paragraph, numbers from the folder).
    pub measured: String,
    /// `holds`, `partly`, `does not hold here`, or `not measured`.
    pub verdict: String,
}

/// Median and p99 of a run's cold query times under a magnitude.
fn times(r: &Results, run: &RunRecord, magnitude: Magnitude) -> Option<(f64, f64, usize)> {
    let mut t: Vec<f64> = r
        .cold_rows(&run.label, Some(magnitude))
        .filter(|row| row.status != RowStatus::PrepareFailed)
        .map(|row| row.time_us)
        .collect();
    if t.is_empty() {
        return None;
    }
    let n = t.len();
    let med = crate::stats::median(&mut t);
    let p99 = crate::stats::quantile(&mut t, 0.99);
    Some((med, p99, n))
}

/// Median of a row field over a run's successful cold rows under a magnitude.
fn median_of(
    r: &Results,
    run: &RunRecord,
    magnitude: Magnitude,
    f: impl Fn(&store::Row) -> Option<f64>,
) -> Option<f64> {
    let v: Vec<f64> = r
        .cold_rows(&run.label, Some(magnitude))
        .filter(|row| row.status.is_success())
        .filter_map(f)
        .collect();
    point(0.0, v).map(|p| p.y)
}

/// The default ε of the hierarchy's build under a magnitude.
fn default_epsilon(magnitude: Magnitude) -> Option<f64> {
    Some(grasp_solvers::HierarchySettings::default().epsilon_for(magnitude))
}

fn close(a: Option<f64>, b: f64) -> bool {
    a.is_some_and(|a| (a / b - 1.0).abs() < 1e-9)
}

/// The runs each claim compares, for one magnitude.
struct Compared<'a> {
    magnitude: Magnitude,
    /// The hierarchy's own answer at its default ε.
    own: Option<&'a RunRecord>,
    /// The hierarchy at its defaults (refined to its default tolerance).
    refined: Option<&'a RunRecord>,
    /// Cold ray shooting at 1e-2 and at its default tolerance.
    rs_loose: Option<&'a RunRecord>,
    rs_default: Option<&'a RunRecord>,
    /// Ray shooting of the paper's time (`ray-shooting-paper`) at 1e-2 and at its default
    /// tolerance: the baseline the paper's factor of ten was measured against.
    paper_loose: Option<&'a RunRecord>,
    paper_default: Option<&'a RunRecord>,
    socp: Option<&'a RunRecord>,
}

fn compared<'a>(r: &'a Results, magnitude: Magnitude) -> Compared<'a> {
    let eps = default_epsilon(magnitude);
    let default_of = |solver: SolverKind| {
        r.runs
            .iter()
            .find(|run| run.solver == solver && run.is_default())
    };
    Compared {
        magnitude,
        own: r.runs_of(SolverKind::Hierarchy).find(|run| {
            run.number("tolerance").is_some_and(|t| t >= 1.0)
                && eps.is_some_and(|e| close(run.number("epsilon"), e))
        }),
        refined: default_of(SolverKind::Hierarchy),
        rs_loose: r.runs_of(SolverKind::RayShooting).find(|run| {
            close(run.number("tolerance"), 1e-2) && run.overrides.keys().all(|k| k == "tolerance")
        }),
        rs_default: default_of(SolverKind::RayShooting),
        paper_loose: r.runs_of(SolverKind::RayShootingPaper).find(|run| {
            close(run.number("tolerance"), 1e-2) && run.overrides.keys().all(|k| k == "tolerance")
        }),
        paper_default: default_of(SolverKind::RayShootingPaper),
        socp: default_of(SolverKind::Socp),
    }
}

/// `a / b` of two runs' median times, with the text `12.3×`.
fn ratio(r: &Results, m: Magnitude, a: Option<&RunRecord>, b: Option<&RunRecord>) -> Option<f64> {
    Some(times(r, a?, m)?.0 / times(r, b?, m)?.0)
}

fn x(v: f64) -> String {
    if v >= 10.0 {
        format!("{v:.0}×")
    } else {
        format!("{v:.2}×")
    }
}

fn us(v: f64) -> String {
    if v >= 100.0 {
        format!("{v:.0} µs")
    } else if v >= 10.0 {
        format!("{v:.1} µs")
    } else {
        format!("{v:.2} µs")
    }
}

fn sci(v: f64) -> String {
    format!("{v:.1e}")
}

/// The four claims, evaluated on the folder.
pub fn evaluate(r: &Results) -> Vec<Claim> {
    let cmp: Vec<Compared> = r.magnitudes.iter().map(|m| compared(r, *m)).collect();

    // 1. Online computation under 1 ms.
    let mut parts = Vec::new();
    let mut worst_p99: f64 = 0.0;
    let mut measured_any = false;
    for c in &cmp {
        let mut bits = Vec::new();
        for (what, run) in [
            ("own answer", c.own),
            ("refined to its tolerance", c.refined),
        ] {
            if let Some(run) = run
                && let Some((med, p99, _)) = times(r, run, c.magnitude)
            {
                measured_any = true;
                worst_p99 = worst_p99.max(p99);
                bits.push(format!("{what} median {} (p99 {})", us(med), us(p99)));
            }
        }
        if !bits.is_empty() {
            parts.push(format!("{}: {}", c.magnitude, bits.join(", ")));
        }
    }
    let under = Claim {
        key: "real-time",
        claim: "online computation under 1 ms per query",
        figures: "hierarchy-query-time",
        measured: if measured_any {
            format!("Hierarchy at its default ε — {}.", parts.join("; "))
        } else {
            "No hierarchy run at its default ε.".into()
        },
        verdict: if !measured_any {
            "not measured".into()
        } else if worst_p99 < REAL_TIME_US {
            format!("holds (every p99 below 1 ms; worst {})", us(worst_p99))
        } else {
            format!("does not hold here (worst p99 {})", us(worst_p99))
        },
    };

    // 2. and 3. Ratios against ray shooting and the SOCP.
    let mut vs_rs = ratio_claim(
        r,
        &cmp,
        "vs-ray-shooting",
        "an order of magnitude faster than (iterative) ray shooting",
        |c| {
            [
                (c.rs_loose, "ray shooting at 1e-2 / own answer"),
                (
                    c.rs_default,
                    "ray shooting / hierarchy at the same tolerance",
                ),
            ]
        },
        10.0,
    );
    // The same ratios against the baseline the paper measured (no dual smoothing, no polish).
    let paper = ratio_claim(
        r,
        &cmp,
        "vs-ray-shooting",
        "",
        |c| {
            [
                (c.paper_loose, "at 1e-2 / own answer"),
                (c.paper_default, "at the same tolerance"),
            ]
        },
        10.0,
    );
    vs_rs.measured += &format!(" {}", paper_against_project(r, &cmp));
    if paper.verdict != "not measured" {
        vs_rs.verdict += &format!(
            "; against a ray shooting of the paper's time: {}",
            paper.verdict
        );
    }
    let vs_socp = ratio_claim(
        r,
        &cmp,
        "vs-optimization",
        "two orders of magnitude faster than general-purpose optimization",
        |c| {
            [
                (c.socp, "SOCP / own answer"),
                (c.socp, "SOCP / hierarchy refined"),
            ]
        },
        100.0,
    );

    // 4. Accuracy improving with iterations until a desired accuracy is met.
    let mut parts = Vec::new();
    let mut monotone = true;
    let mut measured_any = false;
    // Builds that stopped at a budget above their target ε (the located gap exceeds ε).
    let mut short_of_target = Vec::new();
    for m in &r.magnitudes {
        let mut own: Vec<(f64, f64, f64)> = r
            .runs_of(SolverKind::Hierarchy)
            .filter(|run| run.number("tolerance").is_some_and(|t| t >= 1.0))
            .filter_map(|run| {
                let eps = run.number("epsilon")?;
                let err = median_of(r, run, *m, |row| row.rel_error)?;
                let gap = r
                    .cold_rows(&run.label, Some(*m))
                    .filter_map(|row| row.located_gap)
                    .fold(0.0, f64::max);
                Some((eps, err, gap))
            })
            .collect();
        own.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (eps, _, gap) in &own {
            if *gap > eps * (1.0 + 1e-6) {
                short_of_target.push(format!("{m} at ε {}", short(*eps)));
            }
        }
        if own.len() >= 2 {
            measured_any = true;
            monotone &= own.windows(2).all(|w| w[1].1 <= w[0].1 * 1.05);
            let list: Vec<String> = own
                .iter()
                .map(|(e, err, gap)| {
                    format!(
                        "ε {}: error {} (worst located gap {:.3})",
                        short(*e),
                        sci(*err),
                        gap
                    )
                })
                .collect();
            parts.push(format!("{m}: {}", list.join(", ")));
        }
    }
    let mut rs_part = String::new();
    let rs_tol = r
        .runs
        .iter()
        .find(|run| run.solver == SolverKind::RayShooting && run.is_default())
        .and_then(|run| run.number("tolerance"));
    let cold: Vec<&store::TraceRecord> = r
        .traces
        .iter()
        .filter(|t| {
            t.solver == SolverKind::RayShooting && t.source == "native" && t.mode == Mode::Cold
        })
        .collect();
    let mut reached_all = true;
    if let Some(tol) = rs_tol {
        let mut by_solve: std::collections::BTreeMap<_, (usize, f64)> = Default::default();
        for t in &cold {
            let e = by_solve
                .entry((t.task, t.run.clone(), t.query_kind, t.query))
                .or_insert((0, f64::INFINITY));
            e.0 = e.0.max(t.iterations);
            e.1 = t.gap.unwrap_or(f64::INFINITY);
        }
        if !by_solve.is_empty() {
            measured_any = true;
            let reached = by_solve
                .values()
                .filter(|(_, g)| *g <= tol * (1.0 + 1e-9))
                .count();
            reached_all = reached == by_solve.len();
            let iters = point(0.0, by_solve.values().map(|(k, _)| *k as f64));
            rs_part = format!(
                " Cold ray shooting: {reached} of {} traced solves end with a certified gap ≤ {} (median {} iterations).",
                by_solve.len(),
                short(tol),
                iters.map_or("-".into(), |p| format!("{:.0}", p.y))
            );
        }
    }
    let accuracy = Claim {
        key: "accuracy",
        claim: "accuracy improves with iterations until a desired accuracy is met",
        figures: "hierarchy-convergence, ray-shooting-convergence, time-to-accuracy",
        measured: format!(
            "Hierarchy, own answer (median relative error by build target): {}.{rs_part}",
            if parts.is_empty() {
                "no own-answer runs".to_string()
            } else {
                parts.join("; ")
            }
        ),
        verdict: if !measured_any {
            "not measured".into()
        } else if monotone && reached_all && short_of_target.is_empty() {
            "holds".into()
        } else if monotone && reached_all {
            format!(
                "holds, except that builds stopped at a budget before their target ε ({}): the error stops falling there",
                short_of_target.join(", ")
            )
        } else {
            let mut why = Vec::new();
            if !monotone {
                why.push("the hierarchy's error does not fall with every smaller ε");
            }
            if !reached_all {
                why.push("some ray-shooting solves stop above their tolerance");
            }
            format!("partly: {}", why.join("; "))
        },
    };
    vec![under, vs_rs, vs_socp, accuracy]
}

/// The line "the hierarchy against a ray shooting of the paper's time: X×; against this
/// project's: Y×", per magnitude: ray shooting's median time over the hierarchy's, refined at the
/// same (default) tolerance, and, after a slash, at 1e-2 over the hierarchy's own answer.
fn paper_against_project(r: &Results, cmp: &[Compared]) -> String {
    let pair = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (None, None) => "not measured".to_string(),
        (a, b) => format!("{} / {}", a.map_or("-".into(), x), b.map_or("-".into(), x)),
    };
    let parts: Vec<String> = cmp
        .iter()
        .map(|c| {
            let m = c.magnitude;
            format!(
                "{m}: the hierarchy against a ray shooting of the paper's time: {}; against this project's: {}",
                pair(
                    ratio(r, m, c.paper_default, c.refined),
                    ratio(r, m, c.paper_loose, c.own)
                ),
                pair(
                    ratio(r, m, c.rs_default, c.refined),
                    ratio(r, m, c.rs_loose, c.own)
                ),
            )
        })
        .collect();
    format!(
        "(refined at the default tolerance / own answer against 1e-2) — {}.",
        parts.join("; ")
    )
}

/// A speed claim: the median-time ratios of the baselines `against` names over the hierarchy's
/// own answer and its refined answer, per magnitude; it holds when every ratio reaches `target`.
fn ratio_claim<'a>(
    r: &'a Results,
    cmp: &[Compared<'a>],
    key: &'static str,
    claim: &'static str,
    against: impl Fn(&Compared<'a>) -> [(Option<&'a RunRecord>, &'static str); 2],
    target: f64,
) -> Claim {
    let mut parts = Vec::new();
    let mut all = Vec::new();
    for c in cmp {
        let mut bits = Vec::new();
        for ((base, what), hier) in against(c).into_iter().zip([c.own, c.refined]) {
            if let Some(v) = ratio(r, c.magnitude, base, hier) {
                all.push(v);
                bits.push(format!("{what} {}", x(v)));
            }
        }
        if !bits.is_empty() {
            parts.push(format!("{}: {}", c.magnitude, bits.join(", ")));
        }
    }
    let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = all.iter().copied().fold(0.0, f64::max);
    Claim {
        key,
        claim,
        figures: "hierarchy-query-time, time-to-accuracy",
        measured: if all.is_empty() {
            "Not measured: a run is missing.".into()
        } else {
            format!(
                "Median time ratios (baseline / hierarchy) — {}.",
                parts.join("; ")
            )
        },
        verdict: if all.is_empty() {
            "not measured".into()
        } else if lo >= target {
            format!("holds ({} to {})", x(lo), x(hi))
        } else if hi >= target {
            format!("partly ({} to {})", x(lo), x(hi))
        } else {
            format!(
                "does not hold here: {} to {}, short of {}",
                x(lo),
                x(hi),
                x(target)
            )
        },
    }
}

fn claims_table(claims: &[Claim]) -> String {
    let mut s = String::from(
        "| the paper's claim | figures | measured in this run | verdict |\n|---|---|---|---|\n",
    );
    for c in claims {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            c.claim, c.figures, c.measured, c.verdict
        );
    }
    s
}

fn claims_csv(claims: &[Claim]) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for c in claims {
        w.serialize(c).map_err(|e| e.to_string())?;
    }
    w.into_inner().map_err(|e| e.to_string())
}

/// One `graspbench bench` summary of the dedicated hierarchy benchmark.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchLine {
    /// File name.
    pub file: String,
    /// Magnitude.
    pub magnitude: String,
    /// Tolerance.
    pub tolerance: f64,
    /// Median µs per solver.
    pub medians: Vec<(String, f64)>,
    /// Median facets visited and iterations of the hierarchy.
    pub hierarchy_visited: f64,
    /// Median iterations of the hierarchy and of ray shooting.
    pub iterations: Vec<(String, f64)>,
    /// How the calls were timed (`bench --order`, and `--repeat` when above one).
    pub calls: String,
}

/// The bench summaries (`--format json`) in `dir`, by file name; empty when there are none.
pub fn hierarchy_bench(dir: &Path) -> Vec<BenchLine> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    let mut out = Vec::new();
    for f in files {
        // Other JSON files in the folder are not bench summaries: left out.
        let Ok(summary) = BenchSummary::load(&f) else {
            continue;
        };
        let solvers = &summary.solvers;
        let present = |x: f64| (!x.is_nan()).then_some(x);
        let medians = solvers
            .iter()
            .filter_map(|s| Some((s.solver.clone(), present(s.median_us)?)))
            .collect();
        let iterations = solvers
            .iter()
            .filter_map(|s| Some((s.solver.clone(), present(s.median_iterations)?)))
            .collect();
        let hierarchy_visited = solvers
            .iter()
            .find(|s| s.solver == SolverKind::Hierarchy.name())
            .map_or(f64::NAN, |s| s.median_facets_visited);
        out.push(BenchLine {
            file: f
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            magnitude: summary.magnitude.name().to_string(),
            tolerance: summary.tolerance.unwrap_or(f64::NAN),
            medians,
            hierarchy_visited,
            iterations,
            calls: if summary.repeat > 1 {
                format!("{}, fastest of {}", summary.order.name(), summary.repeat)
            } else {
                summary.order.name().to_string()
            },
        });
    }
    out
}

/// The hierarchy benchmark's lines as a Markdown table of medians and ratios.
fn bench_table(bench: &[BenchLine]) -> String {
    let mut s = String::from(
        "| file | calls | magnitude | tolerance | SOCP µs | ray shooting µs | hierarchy µs | ray shooting / hierarchy | SOCP / hierarchy | hierarchy: facets visited, iterations |\n|---|---|---|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for b in bench {
        let get = |k: &str| b.medians.iter().find(|(s, _)| s == k).map(|(_, v)| *v);
        let it = |k: &str| b.iterations.iter().find(|(s, _)| s == k).map(|(_, v)| *v);
        let (Some(h), Some(rs)) = (get("hierarchy"), get("ray-shooting")) else {
            continue;
        };
        let socp = get("socp");
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {:.2} | {:.2} | {} | {} | {:.0}, {:.0} |",
            b.file,
            b.calls,
            b.magnitude,
            short(b.tolerance),
            socp.map_or("-".into(), |v| format!("{v:.1}")),
            rs,
            h,
            x(rs / h),
            socp.map_or("-".into(), |v| x(v / h)),
            b.hierarchy_visited,
            it("hierarchy").unwrap_or(f64::NAN)
        );
    }
    s
}

/// Medians the "why" paragraphs quote: ray shooting's iterations, the hierarchy's facets visited
/// and refinement iterations, oracle calls.
fn mechanism(r: &Results, c: &Compared) -> Option<String> {
    let m = c.magnitude;
    let rs = c.rs_default?;
    let rs_loose = c.rs_loose;
    let own = c.own?;
    let refined = c.refined?;
    let f = |run: &RunRecord, g: fn(&store::Row) -> Option<f64>| median_of(r, run, m, g);
    let rs_it = f(rs, |row| Some(row.iterations as f64))?;
    let rs_loose_it = rs_loose.and_then(|run| f(run, |row| Some(row.iterations as f64)));
    let visited = f(own, |row| Some(row.facets_visited as f64))?;
    let own_calls = f(own, |row| Some(row.oracle_calls as f64))?;
    let ref_it = f(refined, |row| Some(row.iterations as f64))?;
    let own_t = times(r, own, m)?.0;
    let rs_t = times(r, rs, m)?.0;
    let ref_t = times(r, refined, m)?.0;
    Some(format!(
        "{m}: cold ray shooting needs a median {rs_it:.0} iterations ({}) to 1e-6{}; the hierarchy's own answer visits a median {visited:.0} facets and makes {own_calls:.0} oracle call(s) ({}); refined to 1e-6 it still takes {ref_it:.0} iterations ({}).",
        us(rs_t),
        rs_loose_it.map_or(String::new(), |k| format!(" and {k:.0} to 1e-2")),
        us(own_t),
        us(ref_t),
    ))
}

/// The README of `paper-figures/`.
fn readme(
    r: &Results,
    layout: &Layout,
    args: &ReproduceArgs,
    claims: &[Claim],
    written: &[Written],
    bench: &[BenchLine],
) -> String {
    let quick = args.quick;
    let provenance = Provenance::load(&layout.results.join(store::PROVENANCE)).ok();
    let session = provenance.as_ref().and_then(|p| p.sessions.first());
    let mut s = String::new();
    let mut command = String::from("graspbench reproduce");
    if quick {
        command += " --quick";
    }
    if let Some(dir) = &args.bench {
        let _ = write!(command, " --bench {}", dir.display());
    }
    let _ = writeln!(s, "# paper-figures\n");
    let _ = writeln!(
        s,
        "Generated by `{command}` — do not edit: rerun it (`cargo run --release -p grasp-workbench -- {}`, from the repository root). Every number below is computed from the results folder `{}` ({}), which also holds the sweep's report (`report.md`), these claims as a table (`claims.md`, `claims.csv`) and the numbers each figure draws (`figures/<name>.csv`).\n",
        command.trim_start_matches("graspbench "),
        layout
            .results
            .display()
            .to_string()
            .trim_start_matches("./"),
        r.source
    );
    if let Some(sn) = session {
        let _ = writeln!(
            s,
            "Sweep `{}` started {} and took {:.0} s on {} thread(s); times are medians per query on one thread of that machine, comparable only as ratios within this run.\n",
            layout.config.display(),
            sn.started,
            sn.elapsed_s.unwrap_or(f64::NAN),
            sn.threads
        );
    }
    if quick {
        let _ = writeln!(
            s,
            "**This is the quick run** (a few grasps and queries, for CI): its numbers are a smoke test, not a measurement.\n"
        );
    }
    let _ = writeln!(s, "## The paper's claims against this run\n");
    s += &claims_table(claims);
    s.push('\n');

    let drawn = |name: &str| {
        written
            .iter()
            .any(|w| matches!(w, Written::Figure { name: n, .. } if n == name))
    };
    let skipped: Vec<String> = written
        .iter()
        .filter_map(|w| match w {
            Written::Skipped { name, reason } => Some(format!("`{name}`: {reason}")),
            Written::Figure { .. } => None,
        })
        .collect();
    if !skipped.is_empty() {
        let _ = writeln!(s, "Not drawn from this run: {}.\n", skipped.join("; "));
    }
    let claim = |k: &str| claims.iter().find(|c| c.key == k);
    let cmp: Vec<Compared> = r.magnitudes.iter().map(|m| compared(r, *m)).collect();
    let mechanisms: Vec<String> = cmp.iter().filter_map(|c| mechanism(r, c)).collect();

    let _ = writeln!(s, "## Figure by figure\n");
    let sections: [(&str, &str, &str, Vec<&str>); 6] = [
        (
            "hierarchy-convergence",
            "The hierarchy's certified gap and the true relative error of its own answer against build insertions (the paper's Algorithm 1), per magnitude.",
            "Accuracy improves with iterations until a desired accuracy is met: the worst certified gap falls as support points are inserted, and the answer's error with it.",
            vec!["accuracy"],
        ),
        (
            "hierarchy-query-time",
            "Online query time against the hierarchy's facet count, own answer and refined to 1e-6, with the cold ray-shooting and SOCP medians of the same sweep as dashed lines.",
            "Online computation under 1 ms; an order of magnitude faster than ray shooting; two orders faster than general-purpose optimization.",
            vec!["real-time", "vs-ray-shooting", "vs-optimization"],
        ),
        (
            "hierarchy-build-cost",
            "The offline build's time, memory and live facets against insertions.",
            "The price of the online speed: the paper builds offline; the build is what a controller pays at start-up (or loads from a saved hierarchy).",
            vec![],
        ),
        (
            "ray-shooting-convergence",
            "Ray shooting's certified gap against its iterations (pivots and Newton steps), from a cold start, warm from the hierarchy's located facet, and warm from the previous answer along a trajectory.",
            "Accuracy improves with iterations until a desired accuracy is met (the iterative method the paper compares against, and the hierarchy's refinement).",
            vec![],
        ),
        (
            "time-to-accuracy",
            "Relative error against query time for every solver and setting, with the SOCP and LPs after k interior-point iterations and ray shooting after k iterations.",
            "The speed claims at equal accuracy: which method reaches a given error soonest.",
            vec!["vs-ray-shooting", "vs-optimization", "accuracy"],
        ),
        (
            "linearized-cones",
            "The linearized-cone LPs' error, time and share of queries answered against the number of generators per contact.",
            "The classical alternative the paper's exact cones replace: accuracy bought with generators, paid in time.",
            vec![],
        ),
    ];
    // Each claim's measured paragraph once, under the first figure that checks it.
    let mut quoted: Vec<(&str, usize)> = Vec::new();
    for (i, (name, what, checks, keys)) in sections.iter().enumerate() {
        let _ = writeln!(s, "### {}. `{name}.svg`\n", i + 1);
        if drawn(name) {
            let _ = writeln!(s, "![{name}]({name}.svg)\n");
        } else {
            let _ = writeln!(s, "*Not drawn from this run (see above).*\n");
        }
        let _ = writeln!(s, "{what}\n\n**Claim checked.** {checks}\n");
        for k in keys {
            if let Some(c) = claim(k) {
                if let Some((_, first)) = quoted.iter().find(|(q, _)| q == k) {
                    let _ = writeln!(
                        s,
                        "**Measured** ({}): see figure {first} — **{}**.\n",
                        c.claim, c.verdict
                    );
                } else {
                    quoted.push((k, i + 1));
                    let _ = writeln!(
                        s,
                        "**Measured** ({}): {} — **{}**.\n",
                        c.claim, c.measured, c.verdict
                    );
                }
            }
        }
        if let Some(text) = figures::measured(name, r) {
            let _ = writeln!(s, "**Measured in this figure.** {text}\n");
        }
        if *name == "hierarchy-query-time" {
            s += &disagreement(claims, &mechanisms, bench, args.bench.as_deref());
        }
        if *name == "hierarchy-build-cost" {
            s += &build_summary(r);
        }
    }
    s
}

/// The "where we disagree and why" paragraphs of the speed claims.
fn disagreement(
    claims: &[Claim],
    mechanisms: &[String],
    bench: &[BenchLine],
    bench_dir: Option<&Path>,
) -> String {
    let mut s = String::new();
    let rs = claims.iter().find(|c| c.key == "vs-ray-shooting");
    let socp = claims.iter().find(|c| c.key == "vs-optimization");
    let holds = |c: Option<&Claim>| c.is_some_and(|c| c.verdict.starts_with("holds"));
    if holds(rs) && holds(socp) {
        let _ = writeln!(
            s,
            "**Where we disagree.** Nowhere on these two claims in this run.\n"
        );
        return s;
    }
    let _ = writeln!(s, "**Where we disagree, and why.**\n");
    if !holds(rs) {
        let _ = writeln!(
            s,
            "- *Against ray shooting.* The paper's factor is measured against its own iterative ray shooting; ours is not that baseline. It is a revised simplex with column generation priced by the closed-form support oracle, dual smoothing and a Newton polish of the dual (docs/method.md §5–§6), so a cold solve takes a few tens of iterations of microseconds each. The hierarchy's query cannot be cheaper than locating a facet, one oracle call to certify it, and assembling the forces — and below the located facet's gap it runs the same refinement ray shooting does, from a better start. The medians behind the ratios:"
        );
        for m in mechanisms {
            let _ = writeln!(s, "  - {m}");
        }
        s.push('\n');
    }
    if !holds(socp) {
        let _ = writeln!(
            s,
            "- *Against general-purpose optimization.* The SOCP here is clarabel, an interior-point solver, re-solved cold per wrench on a problem built once per grasp: a strong general-purpose baseline. The ratio is what the table says, measured on the same queries in the same sweep.\n"
        );
    }
    if let Some(bench_dir) = bench_dir.filter(|_| !bench.is_empty()) {
        let _ = writeln!(
            s,
            "The dedicated hierarchy benchmark (`{}/`, `graspbench bench` over 20 grasps × 100 wrenches of 4 contacts, one process; the calls column says how each file timed them: interleaved with the other solvers, blocked per solver, or the fastest of R back-to-back calls) says the same with more queries; its medians and ratios, read from its JSON summaries:\n",
            bench_dir.display()
        );
        s += &bench_table(bench);
        s.push('\n');
    }
    s
}

/// Median final build size per magnitude and ε, from the build traces.
fn build_summary(r: &Results) -> String {
    let traces = r.build_traces(SolverKind::Hierarchy);
    if traces.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "**Measured.** Final builds (medians over grasps, from the build traces):\n\n| magnitude | ε | insertions | facets | memory MiB | build ms (traced twin) | build ms (timed) |\n|---|---:|---:|---:|---:|---:|---:|\n",
    );
    for m in &r.magnitudes {
        // One row per distinct build (runs that differ only in how they query share it), in
        // order of decreasing ε.
        let mut table: Vec<(f64, String, String)> = Vec::new();
        for run in r.runs_of(SolverKind::Hierarchy) {
            let mine: Vec<_> = traces
                .iter()
                .filter(|t| &t.magnitude == m && t.run == run.label)
                .collect();
            if mine.is_empty() {
                continue;
            }
            let med = |k: &str, scale: f64| {
                point(
                    0.0,
                    mine.iter().filter_map(|t| t.last(k).map(|v| v * scale)),
                )
                .map_or("-".into(), |p| format!("{:.1}", p.y))
            };
            let timed = point(
                0.0,
                r.prepares
                    .iter()
                    .filter(|p| {
                        p.run == run.label && &p.magnitude == m && p.status == PrepareStatus::Ok
                    })
                    .map(|p| p.prepare_us / 1e3),
            )
            .map_or("-".into(), |p| format!("{:.1}", p.y));
            let eps = run
                .number("epsilon")
                .or_else(|| default_epsilon(*m))
                .map_or("-".into(), short);
            let eps_value = run
                .number("epsilon")
                .or_else(|| default_epsilon(*m))
                .unwrap_or(f64::NAN);
            let key = format!(
                "{eps}|{}|{}|{}",
                run.settings["max_facets"],
                run.settings["max_memory_bytes"],
                run.settings["max_build_seconds"]
            );
            if table.iter().any(|(_, k, _)| *k == key) {
                continue;
            }
            let row = format!(
                "| {m} | {eps} | {} | {} | {} | {} | {timed} |",
                med("insertions", 1.0).trim_end_matches(".0"),
                med("facets", 1.0).trim_end_matches(".0"),
                med("memory_bytes", 1.0 / (1024.0 * 1024.0)),
                med("time_ms", 1.0),
            );
            table.push((eps_value, key, row));
        }
        table.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (_, _, row) in table {
            let _ = writeln!(s, "{row}");
        }
    }
    s.push('\n');
    s
}

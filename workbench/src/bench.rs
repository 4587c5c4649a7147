//! `graspbench bench`: every named solver on the same seeded grasps and wrenches, in one process
//! on one thread, interleaved, with every answer checked by `verify` and compared with the SOCP
//! reference at tight tolerance.
//!
//! Queries are interleaved by default (each query runs every solver before the next query,
//! starting from a different solver each time), so slow drifts of a shared machine hit all solvers
//! alike — and every solver's caches hold what the others left, a query with cold caches: clarabel
//! in the list evicts the hierarchy's facets between its calls. `--order blocked` runs each solver
//! through all of a grasp's queries in turn (whose solver goes first rotating from grasp to grasp;
//! a grasp's block is a few milliseconds, so drifts still hit all alike), the hot loop of a
//! controller calling one solver; the two orders bracket what an embedding sees. Times
//! are wall-clock around `solve_into` only (each solver answers into its own reused `Solution`, the
//! in-place tier a control loop calls); preparation is timed separately per grasp. The summary
//! reports medians and tail quantiles and each solver's median-time ratio to the first solver of
//! the list — compare solvers by these ratios within one run, never by absolute times across runs.
//!
//! The reference (σ* of the accuracy columns) is solved for all of a grasp's queries before its
//! timed loop, not between timed calls: clarabel's working set evicts the hierarchy's facets from
//! the caches, which made the hierarchy look 1.5–2× slower than in a loop of its own while ray
//! shooting (a few cache lines of state) barely moved — issue 17's "0.7 µs benchmark penalty",
//! measured in `results/2026-12-17-bench/`. What still runs between a solver's timed calls is the
//! other solvers of the list and `verify`: with `socp` in the list, the hierarchy's caches are
//! cold after one query in the list's length. `--reference-every N` solves the reference on every
//! N-th query only (0: never), for runs of 10⁵ queries and more, whose p99.9 and maximum are the
//! latency tail.
//!
//! Trajectory mode (`--trajectory STEP`): each grasp's wrenches are one random walk with that
//! step on the unit sphere of scaled wrench space (`generate::trajectory`), queried in order, and
//! every solver that can warm-start (`SolverChoice::warm_started`) runs twice, cold and
//! warm-starting from its previous answer (`NAME+warm`); the others (clarabel has no warm start)
//! run cold.

use std::fs::File;
use std::io::{BufWriter, IsTerminal};
use std::path::Path;
use std::time::Instant;

use grasp_solvers::random::{GraspSampler, Shape, wrench_directions};
use grasp_solvers::{
    Magnitude, PreparedGrasp, SocpSettings, Solution, SolverChoice, Status, verify,
};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Deserializer, Serialize};

use crate::cli::{BenchArgs, Format, Order, ShapeArg};
use crate::config::is_warm;
use crate::reference::Reference;
use crate::results::rows::{Mode, QueryKind, Row, TaskKey, by_name};
use crate::stats::{max, median, quantile};
use crate::table::{Table, sci};

/// A statistic older summaries do not have.
fn nan() -> f64 {
    f64::NAN
}

/// JSON writes a NaN statistic (nothing to measure) as `null`; it reads back as NaN.
fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Per-solver summary, as printed and as written in JSON.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SolverSummary {
    /// The solver's label (`NAME`, or `NAME+warm` in trajectory mode).
    pub solver: String,
    /// Median query time (µs).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub median_us: f64,
    /// p90 query time (µs).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub p90_us: f64,
    /// p99 query time (µs).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub p99_us: f64,
    /// p99.9 query time (µs): the latency tail (meaningful from about 10,000 queries on).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub p999_us: f64,
    /// Slowest query (µs).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub max_us: f64,
    /// Median preparation time per grasp (ms).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub prepare_median_ms: f64,
    /// Queries `solved` (σ within the accuracy of σ*).
    #[serde(default)]
    pub solved: usize,
    /// Queries.
    pub cases: usize,
    /// Median relative error against σ* over queries with an answer (solved, approximate, relaxed, reduced accuracy).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub median_rel_error: f64,
    /// Worst relative error.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub max_rel_error: f64,
    /// Worst `verify` residual.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub max_residual: f64,
    /// Worst `verify` cone violation.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub max_cone_violation: f64,
    /// Median time over the first solver's median time.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub ratio_to_first: f64,
    /// Median iterations.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub median_iterations: f64,
    /// p99.9 of the iterations: the work's tail, which a shared machine's preemptions (a few ms
    /// each, in the p99.9 of the times on a loaded machine) do not reach.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub p999_iterations: f64,
    /// Most iterations of any query.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub most_iterations: f64,
    /// Median oracle calls.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub median_oracle_calls: f64,
    /// Facets of a precomputed polytope examined per query (the hierarchy's locators).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub median_facets_visited: f64,
    /// Certified gap of the located facet before refinement: median and worst (NaN for methods
    /// without a precomputed polytope).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub median_located_gap: f64,
    /// Worst located gap.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub max_located_gap: f64,
    /// Queries per status.
    #[serde(default)]
    pub statuses: std::collections::BTreeMap<String, usize>,
}

/// The summary of one bench run (`--format json`), read back by `reproduce`. Fields added since
/// the first summaries read back as NaN, zero or empty when a committed file lacks them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BenchSummary {
    /// The command line.
    pub command: String,
    /// graspbench's version.
    pub version: String,
    /// Contacts per grasp.
    pub contacts: usize,
    /// Grasps.
    pub grasps: usize,
    /// Wrenches per grasp.
    pub wrenches: usize,
    /// Magnitude.
    #[serde(with = "by_name")]
    pub magnitude: Magnitude,
    /// Seed of every draw.
    pub seed: u64,
    /// `--tolerance`, if given.
    pub tolerance: Option<f64>,
    /// `--generators`, if given.
    pub generators: Option<usize>,
    /// Trajectory mode: the step of the walk (None: independent uniform directions).
    pub trajectory_step: Option<f64>,
    /// Grasp draws the sampler rejected.
    #[serde(default)]
    pub rejected_draws: usize,
    /// The order of the timed calls (`--order`); summaries before the flag were interleaved.
    #[serde(default = "interleaved")]
    pub order: Order,
    /// Calls per timed query (`--repeat`), the fastest kept; 1 before the flag.
    #[serde(default = "one")]
    pub repeat: usize,
    /// The reference.
    pub reference: ReferenceInfo,
    /// Per solver, in the order given.
    pub solvers: Vec<SolverSummary>,
}

impl BenchSummary {
    /// Reads a summary `bench --format json` wrote.
    pub fn load(path: &Path) -> Result<BenchSummary, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// The reference of a bench run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ReferenceInfo {
    /// The solver (`socp`).
    pub solver: String,
    /// Its tolerance.
    pub tolerance: f64,
    /// Queries whose reference did not solve (their errors are not counted).
    pub failures: usize,
    /// Queries whose SOCP σ fell outside ray shooting's certified interval (see [`Reference`]).
    pub disagreements: usize,
    /// The reference was solved on every `every`-th query (`--reference-every`; 0: never), whose
    /// errors alone fill the accuracy columns. Summaries before the flag solved it on every query.
    #[serde(default = "every_query")]
    pub every: usize,
    /// Queries the reference was solved for.
    #[serde(default)]
    pub judged: usize,
}

/// Summaries written before `--repeat` timed one call a query.
fn one() -> usize {
    1
}

/// Summaries written before `--order` interleaved their calls.
fn interleaved() -> Order {
    Order::Interleaved
}

/// Summaries written before `--reference-every` judged every query.
fn every_query() -> usize {
    1
}

#[derive(Default)]
struct Samples {
    times_us: Vec<f64>,
    prepare_ms: Vec<f64>,
    rel_errors: Vec<f64>,
    residuals: Vec<f64>,
    cone_violations: Vec<f64>,
    iterations: Vec<f64>,
    facets_visited: Vec<f64>,
    located_gaps: Vec<f64>,
    oracle_calls: Vec<f64>,
    solved: usize,
    cases: usize,
    statuses: std::collections::BTreeMap<String, usize>,
}

pub fn run(args: &BenchArgs) -> Result<(), String> {
    if args.solvers.is_empty() {
        return Err("--solvers needs at least one solver".into());
    }
    if args.grasps == 0 || args.wrenches == 0 {
        return Err("--grasps and --wrenches must be positive".into());
    }
    if !(1..=100).contains(&args.repeat) {
        return Err(format!("--repeat must be in 1..=100, got {}", args.repeat));
    }
    if args.repeat > 1 && args.trajectory.is_some() {
        return Err(
            "--repeat cannot be used with --trajectory: a warm start would start from the query it repeats"
                .into(),
        );
    }
    let sampler = GraspSampler {
        shape: match args.shape {
            ShapeArg::Sphere => Shape::Sphere { radius: 1.0 },
            ShapeArg::Box => Shape::Box {
                half_extents: [1.0, 0.6, 0.4],
            },
            ShapeArg::Cylinder => Shape::Cylinder {
                radius: 0.5,
                half_height: 1.0,
            },
            ShapeArg::Ellipsoid => Shape::Ellipsoid {
                semi_axes: [1.0, 0.7, 0.5],
            },
            ShapeArg::PressedFromAbove => Shape::PressedFromAbove { radius: 1.0 },
            ShapeArg::HeldFromBelow => Shape::HeldFromBelow { radius: 1.0 },
            ShapeArg::Planar => Shape::Planar { radius: 1.0 },
        },
        contacts: args.contacts,
        mu: args.mu,
        mu_spin: args.mu_spin,
        hard_fraction: args.hard_fraction,
        ..Default::default()
    };
    let mut choices: Vec<(String, SolverChoice)> = Vec::new();
    for &k in &args.solvers {
        let choice = args.settings.choice(k).map_err(|e| format!("{k}: {e}"))?;
        choices.push((k.name().to_string(), choice));
        if args.trajectory.is_some()
            && let Some(warm) = choice.warm_started()
        {
            choices.push((format!("{k}+warm"), warm));
        }
    }
    let sampled = sampler.sample_many(args.seed, args.grasps)?;
    let rejected_draws = sampled.iter().map(|s| s.rejected).sum();
    // The raw rows are a sweep's `rows.csv` records: task = grasp index, dataset `bench`.
    let mut raw = match &args.raw {
        Some(path) => {
            let file =
                File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
            Some(csv::Writer::from_writer(BufWriter::new(file)))
        }
        None => None,
    };

    let mut samples: Vec<Samples> = choices.iter().map(|_| Samples::default()).collect();
    // Each solver answers into its own reused Solution (the in-place tier a control loop uses),
    // so per-query allocation of the answer is not timed.
    let mut answers: Vec<Solution> = choices
        .iter()
        .map(|_| Solution::with_status(Status::NumericalFailure))
        .collect();
    let mut reference_failures = 0;
    let mut reference_disagreements = 0;
    let mut judged = 0;
    let every = args.reference_every;
    let bar = progress_bar((args.grasps * args.wrenches) as u64);
    let mut wrench_rng = ChaCha8Rng::seed_from_u64(args.seed.wrapping_add(0x9e37_79b9));
    for (g, s) in sampled.iter().enumerate() {
        bar.set_message(format!("preparing grasp {}/{}", g + 1, args.grasps));
        let mut reference = Reference::prepare(&s.grasp, args.magnitude)?;
        let mut prepared: Vec<Box<dyn PreparedGrasp>> = Vec::with_capacity(choices.len());
        for (k, (label, choice)) in choices.iter().enumerate() {
            let start = Instant::now();
            let p = choice
                .prepare(&s.grasp, args.magnitude)
                .map_err(|e| format!("{label}: {e}"))?;
            samples[k]
                .prepare_ms
                .push(start.elapsed().as_secs_f64() * 1e3);
            prepared.push(p);
        }
        let wrenches = match args.trajectory {
            Some(step) => {
                crate::generate::trajectory(&s.grasp, args.wrenches, step, &mut wrench_rng)
            }
            None => wrench_directions(&s.grasp, args.wrenches, &mut wrench_rng),
        };
        // The reference first, for every query of the grasp, outside the timed loop: solved
        // between timed calls, clarabel's working set evicted the hierarchy's from the caches and
        // made it look ~1.5-2x slower than its own loop runs it, while ray shooting, whose state
        // is a few cache lines, hardly changed (results/2026-12-17-bench/).
        bar.set_message(format!("reference, grasp {}/{}", g + 1, args.grasps));
        let mut judgements = Vec::with_capacity(wrenches.len());
        for (j, d) in wrenches.iter().enumerate() {
            judgements.push(if every > 0 && (g * args.wrenches + j) % every == 0 {
                judged += 1;
                let (sigma_star, outcome) = reference.judge(d)?;
                if sigma_star.is_none() {
                    reference_failures += 1;
                }
                (sigma_star, outcome.name())
            } else {
                (None, "skipped")
            });
        }
        bar.set_message(format!("grasp {}/{}", g + 1, args.grasps));
        // (query, solver) in the order the calls are timed.
        let n = choices.len();
        let calls: Vec<(usize, usize)> = match args.order {
            Order::Interleaved => (0..wrenches.len())
                .flat_map(|j| (0..n).map(move |r| (j, (j + r) % n)))
                .collect(),
            Order::Blocked => (0..n)
                .flat_map(|r| (0..wrenches.len()).map(move |j| (j, (g + r) % n)))
                .collect(),
        };
        for (call, &(j, k)) in calls.iter().enumerate() {
            let d = &wrenches[j];
            let (sigma_star, outcome) = judgements[j];
            {
                // The fastest of `repeat` calls (each answer overwrites the last, the same).
                let mut elapsed = std::time::Duration::MAX;
                let mut result = Ok(());
                for _ in 0..args.repeat {
                    let start = Instant::now();
                    result = prepared[k].solve_into(d, &mut answers[k]);
                    elapsed = elapsed.min(start.elapsed());
                    if result.is_err() {
                        break;
                    }
                }
                let elapsed_us = elapsed.as_secs_f64() * 1e6;
                result.map_err(|e| format!("{}: {e}", choices[k].0))?;
                let sol = &answers[k];
                let out = &mut samples[k];
                out.cases += 1;
                out.times_us.push(elapsed_us);
                out.iterations.push(sol.iterations as f64);
                out.facets_visited.push(sol.facets_visited as f64);
                if let Some(g) = sol.located_gap {
                    out.located_gaps.push(g);
                }
                out.oracle_calls.push(sol.oracle_calls as f64);
                *out.statuses
                    .entry(sol.status.name().to_string())
                    .or_default() += 1;
                let mut check = None;
                if sol.status.has_answer() {
                    out.solved += usize::from(sol.status.is_solved());
                    let v = verify(prepared[k].wrench_set(), d, &sol.contacts);
                    out.residuals.push(v.residual);
                    out.cone_violations.push(v.cone_violation);
                    if let (Some(sigma), Some(star)) = (sol.sigma, sigma_star) {
                        out.rel_errors.push((sigma - star).abs() / star);
                    }
                    check = Some(v);
                }
                if let Some(w) = raw.as_mut() {
                    let (label, choice) = &choices[k];
                    let key = TaskKey {
                        task: g,
                        dataset: "bench".to_string(),
                        grasp: g.to_string(),
                        contacts: s.grasp.len(),
                        magnitude: args.magnitude,
                        run: label.clone(),
                        solver: choice.kind(),
                        mode: if is_warm(choice) {
                            Mode::Warm
                        } else {
                            Mode::Cold
                        },
                    };
                    let (kind, query, step) = match args.trajectory {
                        Some(_) => (QueryKind::Trajectories, 0, Some(j)),
                        None => (QueryKind::Directions, j, None),
                    };
                    let mut row = Row {
                        reference: sigma_star,
                        reference_status: outcome.to_string(),
                        // In µs to the nanosecond, as the sweep writes it.
                        time_us: elapsed.as_nanos() as f64 / 1e3,
                        ..key.row(kind, query, step)
                    };
                    let check = check.or_else(|| {
                        (!sol.contacts.is_empty())
                            .then(|| verify(prepared[k].wrench_set(), d, &sol.contacts))
                    });
                    row.record(sol, sigma_star, check);
                    w.serialize(&row).map_err(|e| e.to_string())?;
                }
            }
            if (call + 1) % n == 0 {
                bar.inc(1);
            }
        }
        if let Some(w) = raw.as_mut() {
            w.flush().map_err(|e| e.to_string())?;
        }
        reference_disagreements += reference.disagreements;
    }
    bar.finish_and_clear();

    let mut summaries: Vec<SolverSummary> = choices
        .iter()
        .zip(samples.iter_mut())
        .map(|((label, _), s)| summarize(label, s))
        .collect();
    let first = summaries[0].median_us;
    for s in &mut summaries {
        s.ratio_to_first = s.median_us / first;
    }
    let report = BenchSummary {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        version: env!("CARGO_PKG_VERSION").to_string(),
        contacts: args.contacts,
        grasps: args.grasps,
        wrenches: args.wrenches,
        magnitude: args.magnitude,
        seed: args.seed,
        tolerance: args.settings.tolerance,
        generators: args.settings.generators,
        trajectory_step: args.trajectory,
        rejected_draws,
        order: args.order,
        repeat: args.repeat,
        reference: ReferenceInfo {
            solver: "socp".to_string(),
            tolerance: SocpSettings::REFERENCE_TOLERANCE,
            failures: reference_failures,
            disagreements: reference_disagreements,
            every,
            judged,
        },
        solvers: summaries,
    };
    match args.format {
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
        ),
        Format::Text => print!("{}", text(&report)),
    }
    Ok(())
}

/// The bench's progress bar, as the sweep's: on stderr, hidden when stderr is not a terminal (so
/// redirected runs and tests print nothing extra). Counts queries (each runs every solver).
fn progress_bar(queries: u64) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(queries),
        if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} queries  ETA {eta}  {msg}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}

fn summarize(label: &str, s: &mut Samples) -> SolverSummary {
    SolverSummary {
        solver: label.to_string(),
        median_us: median(&mut s.times_us),
        p90_us: quantile(&mut s.times_us, 0.9),
        p99_us: quantile(&mut s.times_us, 0.99),
        p999_us: quantile(&mut s.times_us, 0.999),
        max_us: max(&s.times_us),
        prepare_median_ms: median(&mut s.prepare_ms),
        solved: s.solved,
        cases: s.cases,
        median_rel_error: median(&mut s.rel_errors),
        max_rel_error: max(&s.rel_errors),
        max_residual: max(&s.residuals),
        max_cone_violation: max(&s.cone_violations),
        ratio_to_first: 1.0,
        median_iterations: median(&mut s.iterations),
        p999_iterations: quantile(&mut s.iterations, 0.999),
        most_iterations: max(&s.iterations),
        median_oracle_calls: median(&mut s.oracle_calls),
        median_facets_visited: median(&mut s.facets_visited),
        median_located_gap: median(&mut s.located_gaps),
        max_located_gap: max(&s.located_gaps),
        statuses: std::mem::take(&mut s.statuses),
    }
}

fn text(r: &BenchSummary) -> String {
    let mut out = format!(
        "{} contacts, {} grasps × {} {}, {}, seed {}, tolerance {}, {} draws rejected, calls {}{}; reference socp @ {:e} {} ({} failures, {} outside ray-shooting's certified bounds)\n",
        r.contacts,
        r.grasps,
        r.wrenches,
        r.trajectory_step
            .map_or("wrenches".to_string(), |s| format!(
                "trajectory steps of {s}"
            )),
        r.magnitude,
        r.seed,
        r.tolerance
            .map_or("default".to_string(), |t| format!("{t:e}")),
        r.rejected_draws,
        r.order.name(),
        if r.repeat > 1 {
            format!(", each time the fastest of {} calls", r.repeat)
        } else {
            String::new()
        },
        r.reference.tolerance,
        match r.reference.every {
            0 => "skipped (no accuracy columns; queries run without it between them)".to_string(),
            1 => format!("on every query ({})", r.reference.judged),
            n => format!(
                "on every {n}th query only ({} of {}; the accuracy columns are theirs)",
                r.reference.judged,
                r.grasps * r.wrenches
            ),
        },
        r.reference.failures,
        r.reference.disagreements
    );
    let mut t = Table::new([
        "solver",
        "median_us",
        "p90_us",
        "p99_us",
        "p99.9_us",
        "max_us",
        "prep_ms",
        "solved",
        "med_rel_err",
        "max_rel_err",
        "max_resid",
        "max_cone",
        "ratio",
        "med_iter",
        "p99.9_iter",
        "max_iter",
        "med_visited",
        "med_loc_gap",
        "max_loc_gap",
    ]);
    for s in &r.solvers {
        t.row([
            s.solver.clone(),
            format!("{:.1}", s.median_us),
            format!("{:.1}", s.p90_us),
            format!("{:.1}", s.p99_us),
            format!("{:.1}", s.p999_us),
            format!("{:.1}", s.max_us),
            format!("{:.3}", s.prepare_median_ms),
            format!("{}/{}", s.solved, s.cases),
            sci(s.median_rel_error),
            sci(s.max_rel_error),
            sci(s.max_residual),
            sci(s.max_cone_violation),
            format!("{:.3}", s.ratio_to_first),
            format!("{}", s.median_iterations),
            format!("{}", s.p999_iterations),
            format!("{}", s.most_iterations),
            format!("{}", s.median_facets_visited),
            sci(s.median_located_gap),
            sci(s.max_located_gap),
        ]);
    }
    out += &t.render();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn committed_summaries_read_back_typed() {
        let results = Path::new(env!("CARGO_MANIFEST_DIR")).join("../results");
        let mut read = 0;
        for run in std::fs::read_dir(&results).unwrap() {
            let Ok(entries) = std::fs::read_dir(run.unwrap().path().join("out")) else {
                continue;
            };
            for f in entries {
                let path = f.unwrap().path();
                if path.extension().is_none_or(|x| x != "json") {
                    continue;
                }
                let text = std::fs::read_to_string(&path).unwrap();
                let raw: serde_json::Value = serde_json::from_str(&text).unwrap();
                if raw.get("solvers").is_none() {
                    continue; // not a bench summary
                }
                let summary = BenchSummary::load(&path).unwrap();
                assert_eq!(
                    summary.solvers.len(),
                    raw["solvers"].as_array().unwrap().len()
                );
                for (typed, raw) in summary
                    .solvers
                    .iter()
                    .zip(raw["solvers"].as_array().unwrap())
                {
                    assert!(typed.cases > 0 && typed.solved <= typed.cases);
                    // null (a statistic with nothing to measure) reads back as NaN.
                    assert_eq!(
                        typed.median_located_gap.is_nan(),
                        raw["median_located_gap"].is_null()
                    );
                    // Summaries from before the tail columns read them back as NaN.
                    for (value, key) in [(typed.p999_us, "p999_us"), (typed.max_us, "max_us")] {
                        assert_eq!(value.is_nan(), raw.get(key).is_none_or(|v| v.is_null()));
                    }
                }
                read += 1;
            }
        }
        assert!(read > 0, "no committed bench summary found");
    }
}

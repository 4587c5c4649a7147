//! `graspbench sweep CONFIG.toml`: a grid of runs × magnitudes × datasets' grasps, spread over
//! threads, every query a row in a resumable results folder ([`crate::store`]).
//!
//! The unit of work is a *task*: one grasp of one dataset under one magnitude. A task prepares
//! the reference (σ*, [`crate::reference`]) and every run once — timed, and with the heap memory
//! the prepared solver holds measured on the preparing thread — then answers the grasp's queries
//! kind by kind: for each query every run in turn, starting from a different run each time (as
//! `bench` does, so slow drifts of a shared machine hit all runs alike), each solve timed on the
//! task's thread and checked by `verify`. Trajectory queries are answered in order on one
//! prepared instance per run, by the run's warm-starting variant where the solver has one (the
//! first step of a trajectory starts from the previous trajectory's last answer). The first
//! `traces.queries` queries of each kind are traced ([`crate::trace`]), and a run asking for its
//! preparation trace gets it from a twin preparation; neither twin is timed.
//!
//! Tasks run on a rayon pool of `--threads` workers taking tasks in order; a task's results do
//! not depend on which worker ran it or when, so the sorted files are identical for any thread
//! count, apart from the timing columns. `--shard I/N` keeps the tasks whose index is I−1
//! modulo N: shards are disjoint, balanced across contact counts, and `graspbench merge` joins
//! them.

use std::io::IsTerminal;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use grasp_solvers::{PreparedGrasp, Solution, SolverChoice, Status, Wrench, verify};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::cli::SweepArgs;
use crate::config::{self, Plan, Run, Task, is_warm};
use crate::dataset::QueryKind;
use crate::provenance::{self, Provenance, Session};
use crate::reference::Reference;
use crate::results::rows::{Mode, PrepareStatus, RowStatus, TaskKey};
use crate::store::{self, PrepareRecord, PrepareTraceRecord, Row, Store, TaskOutput, TraceRecord};
use crate::trace::{BudgetTracer, TraceSource, TraceStep, Tracer, micros};

/// Keeps a string on one line of a CSV file.
fn one_line(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

/// Cold or warm, as written in rows.
fn mode_of(choice: &SolverChoice) -> Mode {
    if is_warm(choice) {
        Mode::Warm
    } else {
        Mode::Cold
    }
}

/// The leading columns of every record of `run` (answering by `choice`) within `task`.
fn key_of(plan: &Plan, task: &Task, run: &Run, choice: &SolverChoice) -> TaskKey {
    let ds = &plan.datasets[task.dataset];
    let g = &ds.dataset.grasps[task.grasp];
    TaskKey {
        task: task.index,
        dataset: one_line(&ds.name),
        grasp: one_line(&g.id),
        contacts: g.grasp.len(),
        magnitude: plan.magnitudes[task.magnitude],
        run: one_line(&run.label),
        solver: run.kind,
        mode: mode_of(choice),
    }
}

/// One prepared instance of one run (its cold or its warm variant) within a task.
struct Slot {
    /// The answer, reused from query to query (the in-place tier: its allocation is not timed).
    answer: Solution,
    choice: SolverChoice,
    prepared: Result<Box<dyn PreparedGrasp + Send>, String>,
    native: Option<Result<Tracer, String>>,
    budget: Option<BudgetTracer>,
    facet: Option<Result<Tracer, String>>,
}

/// The query list of one kind of a grasp: (query index, trajectory step, wrench).
fn queries(
    g: &crate::dataset::DatasetGrasp,
    kind: QueryKind,
) -> Vec<(usize, Option<usize>, Wrench)> {
    match kind {
        QueryKind::Directions => g
            .directions
            .iter()
            .enumerate()
            .map(|(i, w)| (i, None, *w))
            .collect(),
        QueryKind::Tasks => g
            .tasks
            .iter()
            .enumerate()
            .map(|(i, w)| (i, None, *w))
            .collect(),
        QueryKind::Trajectories => g
            .trajectories
            .iter()
            .enumerate()
            .flat_map(|(t, steps)| steps.iter().enumerate().map(move |(s, w)| (t, Some(s), *w)))
            .collect(),
    }
}

/// Runs one task.
pub fn run_task(plan: &Plan, task: &Task) -> Result<TaskOutput, String> {
    let start = Instant::now();
    let ds = &plan.datasets[task.dataset];
    let g = &ds.dataset.grasps[task.grasp];
    let magnitude = plan.magnitudes[task.magnitude];
    let mut reference = Reference::prepare(&g.grasp, magnitude)
        .map_err(|e| format!("reference for {}/{} {magnitude}: {e}", ds.name, g.id))?;
    let mut out = TaskOutput {
        task: task.index,
        ..TaskOutput::default()
    };
    let kinds: Vec<QueryKind> = ds
        .kinds
        .iter()
        .copied()
        .filter(|k| plan.runs.iter().any(|r| r.kinds.contains(k)) && g.count(*k) > 0)
        .collect();
    let tracing = plan.traces.queries > 0;

    // Slots: [cold, warm] per run, prepared only where some query needs them.
    let mut slots: Vec<[Option<Slot>; 2]> = Vec::with_capacity(plan.runs.len());
    for run in &plan.runs {
        let answers = |k: QueryKind| run.kinds.contains(&k) && kinds.contains(&k);
        let needs_cold = answers(QueryKind::Directions)
            || answers(QueryKind::Tasks)
            || (answers(QueryKind::Trajectories) && run.warm.is_none());
        let needs_warm = answers(QueryKind::Trajectories) && run.warm.is_some();
        let mut pair = [None, None];
        for (m, (needed, choice)) in [(needs_cold, Some(run.choice)), (needs_warm, run.warm)]
            .into_iter()
            .enumerate()
        {
            let (true, Some(choice)) = (needed, choice) else {
                continue;
            };
            // The preparation trace is recorded once per task: on the run's first slot.
            let record_preparation = run.trace_preparation && pair.iter().all(Option::is_none);
            pair[m] = Some(prepare_slot(
                plan,
                task,
                run,
                choice,
                tracing,
                record_preparation,
                &mut out,
            )?);
        }
        slots.push(pair);
    }

    let n = plan.runs.len();
    for kind in kinds {
        let list = queries(g, kind);
        for (j, (query, step, d)) in list.iter().enumerate() {
            let (sigma_star, outcome) = reference.judge(d)?;
            let mut rows: Vec<Option<Row>> = vec![None; n];
            for offset in 0..n {
                let r = (j + offset) % n;
                let run = &plan.runs[r];
                if !run.kinds.contains(&kind) {
                    continue;
                }
                let slot =
                    slot_for(&mut slots[r], kind).expect("prepared for every kind it answers");
                let base = Row {
                    reference: sigma_star,
                    reference_status: outcome.name().to_string(),
                    ..key_of(plan, task, run, &slot.choice).row(kind, *query, *step)
                };
                rows[r] = Some(answer(slot, d, base, sigma_star));
            }
            out.rows.extend(rows.into_iter().flatten());
            if j < plan.traces.queries {
                for (r, run) in plan.runs.iter().enumerate() {
                    if !run.kinds.contains(&kind) || run.trace == TraceSource::Off {
                        continue;
                    }
                    let slot = slot_for(&mut slots[r], kind).expect("prepared");
                    let head = TraceRecord {
                        reference: sigma_star,
                        ..key_of(plan, task, run, &slot.choice).trace(kind, *query, *step)
                    };
                    let budget_steps = plan.traces.budget_steps;
                    out.traces
                        .extend(trace(slot, run, d, head, sigma_star, budget_steps)?);
                }
            }
        }
    }
    out.elapsed_ms = micros(start.elapsed()) / 1e3;
    Ok(out)
}

/// The slot answering queries of `kind`: the warm one for trajectories when there is one.
fn slot_for(pair: &mut [Option<Slot>; 2], kind: QueryKind) -> Option<&mut Slot> {
    let [cold, warm] = pair;
    if kind == QueryKind::Trajectories && warm.is_some() {
        warm.as_mut()
    } else {
        cold.as_mut()
    }
}

fn prepare_slot(
    plan: &Plan,
    task: &Task,
    run: &Run,
    choice: SolverChoice,
    tracing: bool,
    record_preparation: bool,
    out: &mut TaskOutput,
) -> Result<Slot, String> {
    let ds = &plan.datasets[task.dataset];
    let g = &ds.dataset.grasps[task.grasp];
    let magnitude = plan.magnitudes[task.magnitude];
    let mut prepared = None;
    let started = Instant::now();
    let memory = allocation_counter::measure(|| {
        prepared = Some(choice.prepare(&g.grasp, magnitude));
    });
    let prepare_us = micros(started.elapsed());
    let prepared = prepared
        .expect("measured closure ran")
        .map_err(|e| one_line(&e.to_string()));
    // The preparation trace comes from a twin with its recording on, so that the timed
    // preparation above is never slowed by it (as the solve traces come from a twin).
    let preparation_trace = if record_preparation && prepared.is_ok() {
        let traced = choice
            .preparation_traced()
            .expect("checked by the config: the method records a preparation trace");
        traced
            .prepare_with_trace(&g.grasp, magnitude)
            .map(|(_, rows)| rows)
            .map_err(|e| format!("preparation trace of {}: {e}", run.label))?
    } else {
        Vec::new()
    };
    let key = key_of(plan, task, run, &choice);
    out.prepare_traces.extend(PrepareTraceRecord::from_rows(
        &key.prepare_trace(),
        &preparation_trace,
    ));
    out.prepares.push(PrepareRecord {
        prepare_us,
        memory_bytes: memory.bytes_current,
        peak_bytes: memory.bytes_max,
        note: prepared.as_ref().err().cloned().unwrap_or_default(),
        ..key.prepare(if prepared.is_ok() {
            PrepareStatus::Ok
        } else {
            PrepareStatus::Failed
        })
    });
    let native = (tracing && run.trace == TraceSource::Native).then(|| {
        Tracer::prepare(&choice, &g.grasp, magnitude)
            .expect("resolved to native only for solvers with a native trace")
            .map_err(|e| e.to_string())
    });
    // Budget traces re-solve cold: meaningless for warm-started trajectory queries.
    let budget = (tracing && run.trace == TraceSource::Budget && !is_warm(&choice))
        .then(|| BudgetTracer::new(choice, &g.grasp, magnitude));
    // Facet traces start from a fresh location, not a trajectory's previous facet: cold only.
    let facet = (tracing && run.trace == TraceSource::Facet && !is_warm(&choice)).then(|| {
        Tracer::prepare(&choice, &g.grasp, magnitude)
            .expect("resolved to facet only for the hierarchy")
            .map_err(|e| e.to_string())
    });
    Ok(Slot {
        answer: Solution::with_status(Status::NumericalFailure),
        choice,
        prepared,
        native,
        budget,
        facet,
    })
}

/// Solves one query with one slot, timed and verified, into a row.
fn answer(slot: &mut Slot, d: &Wrench, mut row: Row, sigma_star: Option<f64>) -> Row {
    let prepared = match &mut slot.prepared {
        Ok(p) => p,
        Err(e) => {
            row.status = RowStatus::PrepareFailed;
            row.note = e.clone();
            return row;
        }
    };
    let sol = &mut slot.answer;
    let start = Instant::now();
    let result = prepared.solve_into(d, sol);
    row.time_us = micros(start.elapsed());
    if let Err(e) = result {
        row.status = RowStatus::Error;
        row.note = one_line(&e.to_string());
        return row;
    }
    let check = (!sol.contacts.is_empty()).then(|| verify(prepared.wrench_set(), d, &sol.contacts));
    row.record(sol, sigma_star, check);
    row
}

/// The trace rows of one query for one slot.
fn trace(
    slot: &mut Slot,
    run: &Run,
    d: &Wrench,
    head: TraceRecord,
    sigma_star: Option<f64>,
    budget_steps: usize,
) -> Result<Vec<TraceRecord>, String> {
    let label = &run.label;
    if let Some(facet) = &mut slot.facet {
        let tracer = facet
            .as_mut()
            .map_err(|e| format!("facet trace of {label}: {e}"))?;
        let steps = tracer
            .solve(d)
            .map_err(|e| format!("facet trace of {label}: {e}"))?;
        return Ok(records(steps, "facet", &head, sigma_star));
    }
    let (source, steps): (&str, Vec<TraceStep>) = match (&mut slot.native, &mut slot.budget) {
        (Some(Ok(tracer)), _) => (
            "native",
            tracer
                .solve(d)
                .map_err(|e| format!("trace of {label}: {e}"))?,
        ),
        (Some(Err(e)), _) => return Err(format!("trace of {label}: {e}")),
        (None, Some(budget)) => (
            "budget",
            budget
                .solve(d, budget_steps)
                .map_err(|e| format!("budget trace of {label}: {e}"))?,
        ),
        (None, None) => return Ok(Vec::new()),
    };
    Ok(records(steps, source, &head, sigma_star))
}

/// Trace steps as store records, with their gap and the true relative error.
fn records(
    steps: Vec<TraceStep>,
    source: &str,
    head: &TraceRecord,
    sigma_star: Option<f64>,
) -> Vec<TraceRecord> {
    let mut rows = Vec::with_capacity(steps.len());
    for s in steps {
        let gap = match (s.lower_bound, s.upper_bound) {
            (Some(lo), Some(up)) if lo > 0.0 => Some(up / lo - 1.0),
            _ => None,
        };
        let rel_error = match (s.sigma, sigma_star) {
            (Some(x), Some(star)) if star > 0.0 => Some((x - star).abs() / star),
            _ => None,
        };
        rows.push(TraceRecord {
            source: source.to_string(),
            k: s.k,
            iterations: s.iterations,
            oracle_calls: s.oracle_calls,
            status: s.status,
            sigma: s.sigma,
            lower_bound: s.lower_bound,
            upper_bound: s.upper_bound,
            gap,
            rel_error,
            time_us: s.time_us,
            ..head.clone()
        });
    }
    rows
}

/// `--force`: deletes what a sweep wrote in `dir` (the store's files, its provenance and status,
/// the report) so that it starts over; other files, and the lock this run holds, stay.
fn clear_sweep(dir: &Path) -> Result<(), String> {
    let names = [store::CONFIG, store::PLAN, store::PROVENANCE, store::STATUS]
        .into_iter()
        .chain(store::FILES)
        .chain(["report.md", "report.csv"]);
    for name in names {
        let path = dir.join(name);
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(format!("--force: cannot delete {}: {e}", path.display())),
        }
    }
    Ok(())
}

pub fn run(args: &SweepArgs) -> Result<(), String> {
    let plan = config::load(&args.config)?;
    let (out_dir, key): (PathBuf, &str) = match (&args.out, &plan.output) {
        (Some(o), _) => (o.clone(), "--out"),
        (None, Some(o)) => (o.clone(), "output"),
        (None, None) => return Err("output: give `output` in the config, or --out".into()),
    };
    let threads = match args.threads {
        Some(0) => return Err("--threads: must be at least 1".into()),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let (shard, shards) = args.shard.unwrap_or((1, 1));
    if args.resume && !out_dir.join(store::PLAN).exists() {
        return Err(format!(
            "--resume: {} holds no sweep to resume",
            out_dir.display()
        ));
    }
    config::check_writable(&out_dir).map_err(|e| format!("{key}: {e}"))?;
    // Taken before the folder is read or written, held to the end of the sweep.
    let _lock = crate::lock::WriterLock::acquire(&out_dir)?;
    if let Some(release) = &args.hold_lock_until {
        while !release.exists() {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    }
    if args.force {
        clear_sweep(&out_dir)?;
    }
    let tasks: Vec<Task> = plan
        .tasks()
        .into_iter()
        .filter(|t| t.index % shards == shard - 1)
        .collect();
    let plan_json = plan.to_record();
    let store = if args.resume {
        Store::resume(&out_dir, &plan_json, [shard, shards], tasks.len())?
    } else {
        Store::create(
            &out_dir,
            &plan_json,
            &plan.config_text,
            [shard, shards],
            tasks.len(),
        )?
    };
    let todo: Vec<Task> = tasks
        .iter()
        .copied()
        .filter(|t| !store.is_done(t.index))
        .collect();

    let provenance_path = out_dir.join(store::PROVENANCE);
    let mut provenance = if args.resume {
        Provenance::load(&provenance_path).unwrap_or_default()
    } else {
        Provenance::new()
    };
    provenance.sessions.push(Session {
        command: provenance::command_line(),
        cwd: std::env::current_dir()
            .map(|p| p.display().to_string())
            .unwrap_or_default(),
        started: provenance::now_utc(),
        finished: None,
        elapsed_s: None,
        threads,
        shard: [shard, shards],
        resumed: args.resume,
        tasks_run: 0,
        rows_written: 0,
        git: provenance::git_state(&out_dir),
        host: provenance::host(),
        slurm: provenance::slurm(),
    });
    store::write_json_file(&provenance_path, &provenance)?;

    let total_rows: usize = todo.iter().map(|t| plan.rows_of(t)).sum();
    let bar = ProgressBar::with_draw_target(
        Some(total_rows as u64),
        if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} rows  {rate} rows/s  ETA {eta}  {msg}",
        )
        .expect("a valid template")
        // indicatif's `{per_sec}` reads "1.2345/s" with no unit: a plain rounded number instead.
        .with_key(
            "rate",
            |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let rate = state.per_sec();
                let _ = if rate < 10.0 {
                    write!(w, "{rate:.1}")
                } else {
                    write!(w, "{rate:.0}")
                };
            },
        )
        .progress_chars("=> "),
    );
    let on = |n: usize| {
        if n == 1 {
            "1 thread".to_string()
        } else {
            format!("{n} threads")
        }
    };
    bar.set_message(format!("{} tasks on {}", todo.len(), on(threads)));

    let started = Instant::now();
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let rows_written = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let failure: Mutex<Option<String>> = Mutex::new(None);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("--threads: {e}"))?;
    pool.scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|_| {
                while !stop.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(task) = todo.get(i) else { break };
                    let result =
                        std::panic::catch_unwind(AssertUnwindSafe(|| run_task(&plan, task)))
                            .unwrap_or_else(|panic| {
                                let msg = panic
                                    .downcast_ref::<String>()
                                    .cloned()
                                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                                    .unwrap_or_else(|| "unknown panic".into());
                                Err(format!("panicked: {msg}"))
                            });
                    let appended = result.and_then(|out| {
                        store.append(&out, || {
                            let n = finished.fetch_add(1, Ordering::SeqCst) + 1;
                            if args.stop_after == Some(n) {
                                // The test hook: leave the folder as a kill after n tasks would.
                                std::process::exit(3);
                            }
                        })?;
                        Ok(out.rows.len())
                    });
                    match appended {
                        Ok(rows) => {
                            rows_written.fetch_add(rows, Ordering::Relaxed);
                            bar.inc(rows as u64);
                        }
                        Err(e) => {
                            let ds = &plan.datasets[task.dataset];
                            let what = format!(
                                "task {} ({} grasp {} {}): {e}",
                                task.index,
                                ds.name,
                                ds.dataset.grasps[task.grasp].id,
                                plan.magnitudes[task.magnitude]
                            );
                            failure
                                .lock()
                                .unwrap_or_else(|p| p.into_inner())
                                .get_or_insert(what);
                            stop.store(true, Ordering::Relaxed);
                        }
                    }
                }
            });
        }
    });
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    let finished = finished.into_inner();
    let complete = store.done_count() + finished == tasks.len();
    store.finish(complete)?;
    let session = provenance.sessions.last_mut().expect("pushed above");
    session.finished = Some(provenance::now_utc());
    session.elapsed_s = Some(elapsed);
    session.tasks_run = finished;
    session.rows_written = rows_written.into_inner();
    let rows = session.rows_written;
    store::write_json_file(&provenance_path, &provenance)?;
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(format!(
            "{e} (finished tasks are kept in {}; fix the cause and pass --resume)",
            out_dir.display()
        ));
    }
    println!(
        "sweep '{}': {finished} tasks, {rows} rows in {elapsed:.1} s on {}{} → {}",
        plan.name,
        on(threads),
        if shards > 1 {
            format!(" (shard {shard}/{shards})")
        } else {
            String::new()
        },
        out_dir.display()
    );
    Ok(())
}

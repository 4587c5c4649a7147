//! Where each solver's time goes, stage by stage, per query, on the judged draw of `graspbench
//! bench` (4 soft contacts, seed 1, 20 grasps × 100 wrench directions, the bench's wrench stream)
//! at one magnitude and tolerance — issue 17's "the measured reason, stage by stage".
//!
//! Every stage is timed as a *cumulative prefix of the real pipeline* through public calls (each
//! prefix in its own pass over a grasp's wrenches, so that each sees the same surroundings):
//!
//! | prefix | code run (from the caller's wrench) |
//! |---|---|
//! | `scale` | `WrenchSet::scale_wrench` |
//! | `seed` | + `Hierarchy::seed_scan` (the seed scan) |
//! | `climb` | + `Hierarchy::locate_unfinished` (seed scan and the greedy climb) |
//! | `locate` | + `Hierarchy::locate` (… and the plateau-aware finish: `V⁻¹d`) |
//! | `certify` | + `Hierarchy::certify` (forces assembled and verified, one oracle call) |
//! | `answer` | `HierarchyPrepared::solve_into` (normalize … refine … seal) |
//! | `traced` | the same with `trace_queries` (one `TraceRow` a step: the refinement's split) |
//! | `rs` / `rs-traced` | `RayShootingPrepared::solve_into`, untraced / with its trace |
//!
//! A stage's cost is its prefix's median less the previous prefix's median. The refinement is
//! split by its path (read from the query's [`QueryCounters`] and its trace): accepted at the
//! facet, Newton first that certifies, Newton first that fails and falls back to the engine, the
//! engine's pivots; a pivot's cost is the median time between two trace rows one iteration apart
//! (less the trace's own cost a row), a Newton step's the least-squares slope of the refinement's
//! time (`answer − certify`, paired per query) over the steps. Ray shooting: its pivots (first
//! trace row = cold basis and first pricing, then per pivot), the polish (the last row's jump in
//! iterations), and the seal (after the last row).
//!
//! * `cold`: the reference SOCP (clarabel at 1e-10) and ray shooting at 1e-10 solved before every
//!   timed call, as `graspbench bench` interleaves them (their working set evicts ours);
//! * `hot`: nothing between; each call made three times back to back, the fastest kept;
//! * `cg-cold-h`, `cg-cold-rs`, `cg-hot-h`, `cg-hot-rs`: the same calls untimed, for callgrind's
//!   inclusive counts and cache simulation: every measured call goes through
//!   `stages::collected` (`--toggle-collect='stages::collected'`, see
//!   results/2026-12-17-stages/cg.sh), each prefix inside its own `#[inline(never)]` `stage_*`;
//!   `-h` runs the hierarchy's passes only and `-rs` ray shooting's (so that `engine::shoot`'s
//!   inclusive cost belongs to one solver); hot: the first two of the three calls uncollected.
//!   With `STAGES_WAIT=file` the example waits for `file` after building (so that cg.sh can
//!   switch callgrind's instrumentation on after the build).
//!
//! Cold, each pass from `climb` on queries its own copy of the grasp's hierarchy, all copies
//! evicted from the caches (a 48 MiB buffer written over) before the grasp's passes: a pass then
//! reads a query's tables for the first time, as the benchmark's single call a query does.
//!
//!     cargo run --release -p grasp-solvers --example stages -- MAGNITUDE TOL MODE [GRASPS] [WRENCHES]
//!
//! Prints the prefix medians, the stage increments and the refinement's split (µs, or
//! per-query means of counts); `STAGES_CSV=path` also writes one row a query (the prefixes' times,
//! the path, the counts and the trace's times).

use std::sync::Arc;
use std::time::Instant;

use grasp_solvers::hierarchy::{Hierarchy, HierarchySettings, QueryCounters, QueryWorkspace};
use grasp_solvers::random::{GraspSampler, wrench_directions};
use grasp_solvers::{
    ForceDistributor, HierarchyPrepared, Magnitude, PreparedGrasp, RayShooting,
    RayShootingSettings, Socp, SocpSettings, Solution, Status, SupportOracle, Wrench,
    hierarchy::Refine, ray_shooting::RayShootingPrepared, solution::TraceRow, verify,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const PREFIXES: [&str; 9] = [
    "scale",
    "seed",
    "climb",
    "locate",
    "certify",
    "answer",
    "traced",
    "rs",
    "rs-traced",
];

fn scaled(h: &Hierarchy, w: &Wrench) -> [f64; 6] {
    h.wrench_set().scale_wrench(w).into()
}

#[inline(never)]
fn stage_scale(h: &Hierarchy, w: &Wrench) -> [f64; 6] {
    scaled(h, w)
}

#[inline(never)]
fn stage_seed(h: &Hierarchy, w: &Wrench) -> u32 {
    h.seed_scan(&scaled(h, w)).0
}

#[inline(never)]
fn stage_climb(h: &Hierarchy, s: &HierarchySettings, w: &Wrench) -> (u32, u32) {
    h.locate_unfinished(&scaled(h, w), s.locator, None)
}

#[inline(never)]
fn stage_locate(h: &Hierarchy, s: &HierarchySettings, w: &Wrench) -> Option<u32> {
    h.locate(&scaled(h, w), s.locator, None).map(|l| l.leaf)
}

#[inline(never)]
fn stage_certify(
    h: &Hierarchy,
    s: &HierarchySettings,
    w: &Wrench,
    qws: &mut QueryWorkspace,
) -> Option<f64> {
    let d = scaled(h, w);
    let loc = h.locate(&d, s.locator, None)?;
    h.certify(&d, &loc, qws).map(|c| c.gap)
}

#[inline(never)]
fn stage_answer(hp: &mut HierarchyPrepared, w: &Wrench, out: &mut Solution) {
    hp.solve_into(w, out).expect("hierarchy");
}

#[inline(never)]
fn stage_traced(hp: &mut HierarchyPrepared, w: &Wrench, out: &mut Solution) {
    hp.solve_into(w, out).expect("hierarchy");
}

#[inline(never)]
fn stage_rs(rs: &mut RayShootingPrepared, w: &Wrench, out: &mut Solution) {
    rs.solve_into(w, out).expect("rs");
}

#[inline(never)]
fn stage_rs_traced(rs: &mut RayShootingPrepared, w: &Wrench, out: &mut Solution) {
    rs.solve_into(w, out).expect("rs");
}

/// A grasp with every solver prepared, and its wrenches.
struct Prepared {
    h: Arc<Hierarchy>,
    /// The hierarchy each prefix `k < 5` queries: in the cold modes a copy of its own per pass
    /// from `climb` on, so that each pass touches its query's tables for the first time, as the
    /// benchmark's one call a query does (see `main`).
    copies: Vec<Arc<Hierarchy>>,
    hp: HierarchyPrepared,
    traced: HierarchyPrepared,
    rs: RayShootingPrepared,
    rs_traced: RayShootingPrepared,
    socp: Box<dyn PreparedGrasp>,
    bounds: RayShootingPrepared,
    wrenches: Vec<Wrench>,
}

/// One call of prefix `k` (every pass's calls go through here, collected or not).
#[inline(never)]
fn call_stage(
    k: usize,
    p: &mut Prepared,
    settings: &HierarchySettings,
    w: &Wrench,
    out: &mut Solution,
    qws: &mut QueryWorkspace,
) {
    match k {
        0 => {
            std::hint::black_box(stage_scale(&p.copies[0], w));
        }
        1 => {
            std::hint::black_box(stage_seed(&p.copies[1], w));
        }
        2 => {
            std::hint::black_box(stage_climb(&p.copies[2], settings, w));
        }
        3 => {
            std::hint::black_box(stage_locate(&p.copies[3], settings, w));
        }
        4 => {
            std::hint::black_box(stage_certify(&p.copies[4], settings, w, qws));
        }
        5 => stage_answer(&mut p.hp, w, out),
        6 => stage_traced(&mut p.traced, w, out),
        7 => stage_rs(&mut p.rs, w, out),
        _ => stage_rs_traced(&mut p.rs_traced, w, out),
    }
}

/// The measured call (callgrind collects inside this function only: `--toggle-collect`).
#[inline(never)]
fn collected(
    k: usize,
    p: &mut Prepared,
    settings: &HierarchySettings,
    w: &Wrench,
    out: &mut Solution,
    qws: &mut QueryWorkspace,
) {
    call_stage(k, p, settings, w, out, qws);
}

fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The mean of the values between the 1st and the 99th percentile (the VM's preemptions, and
/// for a paired difference both its tails, left out).
fn trimmed(v: &[f64]) -> f64 {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let cut = v.len() / 100;
    mean(&v[cut..v.len() - cut])
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Least squares `y ≈ a + b x`: `(a, b)`, over the points whose `y` lies between the 2nd and the
/// 98th percentile (a preempted call is not a slope).
fn fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let mut sorted: Vec<f64> = y.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    if sorted.len() < 3 {
        return (f64::NAN, f64::NAN);
    }
    let cut = sorted.len() / 50;
    let (lo, hi) = (sorted[cut], sorted[sorted.len() - 1 - cut]);
    let (x, y): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .filter(|(_, v)| **v >= lo && **v <= hi)
        .map(|(a, b)| (*a, *b))
        .unzip();
    let (mx, my) = (mean(&x), mean(&y));
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let b = if sxx > 0.0 { sxy / sxx } else { f64::NAN };
    (my - b * mx, b)
}

/// How a hierarchy query was answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Path {
    Accepted,
    NewtonFirst,
    NewtonFailed,
    Engine,
}

/// What one query showed (times in µs; `t[k]` is prefix `PREFIXES[k]`).
#[derive(Debug, Clone)]
struct Query {
    t: [f64; 9],
    climb_steps: f64,
    path: Path,
    iterations: f64,
    /// Of a Newton-first failure: the Newton steps spent before the engine.
    attempt_steps: f64,
    /// Hierarchy trace: time of step 0 (after certify), of the last row, and the rows' count.
    h_row0: f64,
    h_last: f64,
    h_rows: f64,
    /// Times between consecutive engine rows one iteration apart (one pivot each).
    h_pivot_dts: Vec<f64>,
    /// Time from step 0 to the engine's first row (a failed start, the facet's basis loaded).
    h_engine_entry: f64,
    rs_iterations: f64,
    rs_polish_steps: f64,
    rs_first: f64,
    rs_last: f64,
    rs_rows: f64,
    rs_pivot_dts: Vec<f64>,
    /// Time of the polish row less the row before it (the polish's steps and its checks).
    rs_polish: f64,
}

/// A hierarchy query's trace: step 0 (after certify), the engine's rows when it ran.
#[derive(Debug, Clone, Default)]
struct HTrace {
    row0: f64,
    last: f64,
    last_iteration: f64,
    rows: f64,
    pivot_dts: Vec<f64>,
    entry: f64,
}

impl HTrace {
    fn of(rows: &[TraceRow]) -> HTrace {
        let mut t = HTrace {
            row0: rows[0].time_us,
            last: rows[rows.len() - 1].time_us,
            last_iteration: rows[rows.len() - 1].iteration as f64,
            rows: rows.len() as f64,
            pivot_dts: vec![],
            entry: f64::NAN,
        };
        if rows.len() > 1 {
            t.entry = rows[1].time_us - rows[0].time_us;
        }
        for r in rows[1..].windows(2) {
            if r[1].iteration == r[0].iteration + 1 {
                t.pivot_dts.push(r[1].time_us - r[0].time_us);
            }
        }
        t
    }
}

/// A ray-shooting query's trace: a row a pivot, the polish's row jumping by its steps.
#[derive(Debug, Clone, Default)]
struct RsTrace {
    first: f64,
    last: f64,
    rows: f64,
    pivot_dts: Vec<f64>,
    polish_steps: f64,
    polish: f64,
}

impl RsTrace {
    fn of(rows: &[TraceRow]) -> RsTrace {
        let mut t = RsTrace {
            first: rows[0].time_us,
            last: rows[rows.len() - 1].time_us,
            rows: rows.len() as f64,
            polish: f64::NAN,
            ..Default::default()
        };
        for r in rows.windows(2) {
            if r[1].iteration == r[0].iteration + 1 {
                t.pivot_dts.push(r[1].time_us - r[0].time_us);
            } else if r[1].iteration > r[0].iteration + 1 {
                t.polish_steps += (r[1].iteration - r[0].iteration - 1) as f64;
                t.polish = r[1].time_us - r[0].time_us;
            }
        }
        t
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let magnitude: Magnitude = args
        .get(1)
        .map_or("normal-sum", String::as_str)
        .parse()
        .expect("a magnitude name");
    let tolerance: f64 = args
        .get(2)
        .map_or(1e-6, |s| s.parse().expect("a tolerance"));
    let mode = args.get(3).map_or("cold", String::as_str).to_string();
    let n_grasps: usize = args.get(4).map_or(20, |s| s.parse().expect("a count"));
    let n_wrenches: usize = args.get(5).map_or(100, |s| s.parse().expect("a count"));
    let cold = mode.contains("cold");
    let cg = mode.starts_with("cg");
    let run_h = !mode.ends_with("-rs");
    let run_rs = !mode.ends_with("-h");
    let settings = HierarchySettings {
        tolerance,
        ..Default::default()
    };
    let traced_settings = HierarchySettings {
        trace_queries: true,
        ..settings
    };
    let rs_settings = RayShootingSettings {
        tolerance,
        ..Default::default()
    };
    let seed = 1u64;
    let grasps = GraspSampler::default()
        .sample_many(seed, n_grasps)
        .expect("grasps");
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(0x9e37_79b9));
    // Everything built first (the benchmark prepares every grasp before its queries).
    let mut prepared: Vec<Prepared> = grasps
        .iter()
        .map(|s| {
            let h = Arc::new(
                grasp_solvers::hierarchy::build(&s.grasp, magnitude, &settings).expect("build"),
            );
            Prepared {
                copies: vec![],
                hp: HierarchyPrepared::new(h.clone(), settings).expect("prepared"),
                traced: HierarchyPrepared::new(h.clone(), traced_settings).expect("prepared"),
                h,
                rs: RayShooting::new(rs_settings)
                    .prepare(&s.grasp, magnitude)
                    .expect("rs"),
                rs_traced: RayShooting::new(RayShootingSettings {
                    trace: true,
                    ..rs_settings
                })
                .prepare(&s.grasp, magnitude)
                .expect("rs"),
                socp: Box::new(
                    Socp::new(SocpSettings::reference())
                        .prepare(&s.grasp, magnitude)
                        .expect("socp"),
                ),
                bounds: RayShooting::new(RayShootingSettings {
                    tolerance: SocpSettings::REFERENCE_TOLERANCE,
                    ..Default::default()
                })
                .prepare(&s.grasp, magnitude)
                .expect("bounds"),
                wrenches: wrench_directions(&s.grasp, n_wrenches, &mut rng),
            }
        })
        .collect();
    let leaves = median(
        &prepared
            .iter()
            .map(|p| p.h.leaf_count() as f64)
            .collect::<Vec<_>>(),
    );
    if let Ok(flag) = std::env::var("STAGES_WAIT") {
        println!("built");
        while !std::path::Path::new(&flag).exists() {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }
    let reps = if cold { 1 } else { 3 };
    // Whether the refinement starts with Newton (then the engine runs only after a failure).
    let newton_first = settings
        .refine
        .choose(magnitude, tolerance, settings.newton_below)
        != Refine::Pivots;
    let mut queries: Vec<Query> = vec![];
    let mut out = Solution::with_status(Status::Solved);
    let mut counters = QueryCounters::default();
    // Written over before each grasp's passes in the cold modes: three times the L3, so that the
    // grasp's tables start in memory, as after the benchmark's preparation of every grasp.
    let mut evict = vec![0u64; 6 << 20];
    for p in &mut prepared {
        // Cold: each pass from `climb` on queries its own copy of the tables (the benchmark calls
        // the hierarchy once a query, so a query's path is first read by that call; a pass over
        // tables an earlier pass read would find them in the L3, which the SOCP does not evict).
        let copy = |h: &Arc<Hierarchy>| {
            if cold {
                Arc::new(Hierarchy::clone(h))
            } else {
                h.clone()
            }
        };
        p.copies = vec![p.h.clone(), p.h.clone(), copy(&p.h), copy(&p.h), copy(&p.h)];
        p.hp = HierarchyPrepared::new(copy(&p.h), settings).expect("prepared");
        p.traced = HierarchyPrepared::new(copy(&p.h), traced_settings).expect("prepared");
        if cold {
            for (i, x) in evict.iter_mut().enumerate() {
                *x = x.wrapping_add(i as u64);
            }
            std::hint::black_box(&evict);
        }
        let m = p.h.wrench_set().contact_count();
        let mut qws = QueryWorkspace::new(m);
        let wrenches = p.wrenches.clone();
        let n = wrenches.len();
        let mut t = vec![[f64::NAN; 9]; n];
        let mut info = vec![(0.0, Path::Accepted, 0.0); n];
        let mut rs_iters = vec![0.0; n];
        let mut htraces = vec![HTrace::default(); n];
        let mut rstraces = vec![RsTrace::default(); n];
        for (k, name) in PREFIXES.iter().enumerate() {
            let is_rs = name.starts_with("rs");
            if (is_rs && !run_rs) || (!is_rs && !run_h) || (cg && name.ends_with("traced")) {
                continue;
            }
            for (j, w) in wrenches.iter().enumerate() {
                let mut best = f64::INFINITY;
                for rep in 0..reps {
                    if cold {
                        p.socp.solve_into(w, &mut out).expect("socp");
                        p.bounds.solve_into(w, &mut out).expect("bounds");
                    }
                    let before = *p.hp.counters();
                    let clock = Instant::now();
                    if cg && rep + 1 < reps {
                        // Warming calls, outside callgrind's collection.
                        call_stage(k, p, &settings, w, &mut out, &mut qws);
                    } else {
                        collected(k, p, &settings, w, &mut out, &mut qws);
                    }
                    let elapsed = clock.elapsed().as_secs_f64() * 1e6;
                    let fastest = elapsed < best;
                    best = best.min(elapsed);
                    if fastest && k == 6 {
                        htraces[j] = HTrace::of(p.traced.trace());
                    }
                    if fastest && k == 8 {
                        rstraces[j] = RsTrace::of(p.rs_traced.trace());
                    }
                    if k >= 5 {
                        assert!(out.status.is_solved(), "{name}: {:?}", out.status);
                        let set = if k >= 7 {
                            p.rs.wrench_set()
                        } else {
                            p.hp.wrench_set()
                        };
                        let v = verify(set, w, &out.contacts);
                        assert!(
                            v.residual <= 1e-6 && v.cone_violation <= 1e-6,
                            "{name}: {v:?}"
                        );
                    }
                    if k == 5 {
                        let after = *p.hp.counters();
                        let path = if after.newton_failed > before.newton_failed {
                            Path::NewtonFailed
                        } else if after.newton == before.newton && after.pivots == before.pivots {
                            Path::Accepted
                        } else if newton_first && after.newton > before.newton {
                            Path::NewtonFirst
                        } else {
                            Path::Engine
                        };
                        info[j] = (0.0, path, out.iterations as f64);
                    }
                    if k == 7 {
                        rs_iters[j] = out.iterations as f64;
                    }
                }
                t[j][k] = best;
            }
            if k == 5 {
                let c = *p.hp.counters();
                counters.queries += c.queries;
                counters.newton += c.newton;
                counters.pivots += c.pivots;
                counters.newton_failed += c.newton_failed;
                counters.plateau += c.plateau;
                counters.scans += c.scans;
                counters.fallbacks += c.fallbacks;
            }
        }
        // Each query's record (its climb counted untimed).
        for (j, w) in wrenches.iter().enumerate() {
            let (h, r) = (&htraces[j], &rstraces[j]);
            let mut q = Query {
                t: t[j],
                climb_steps: 0.0,
                path: info[j].1,
                iterations: info[j].2,
                attempt_steps: 0.0,
                h_row0: h.row0,
                h_last: h.last,
                h_rows: h.rows,
                h_pivot_dts: h.pivot_dts.clone(),
                h_engine_entry: h.entry,
                rs_iterations: rs_iters[j],
                rs_polish_steps: r.polish_steps,
                rs_first: r.first,
                rs_last: r.last,
                rs_rows: r.rows,
                rs_pivot_dts: r.pivot_dts.clone(),
                rs_polish: r.polish,
            };
            if q.path == Path::NewtonFailed {
                q.attempt_steps = q.iterations - h.last_iteration;
            }
            if q.path == Path::Accepted || q.path == Path::NewtonFirst {
                q.h_pivot_dts.clear();
            }
            if run_h {
                let d = scaled(&p.h, w);
                let (_, _, seeds) = p.h.seed_scan(&d);
                let (_, visited) = p.h.locate_unfinished(&d, settings.locator, None);
                q.climb_steps = (visited - seeds) as f64 / 6.0;
            }
            queries.push(q);
        }
        p.copies.clear();
        p.hp = HierarchyPrepared::new(p.h.clone(), settings).expect("prepared");
        p.traced = HierarchyPrepared::new(p.h.clone(), traced_settings).expect("prepared");
    }
    if cg {
        println!("{} queries", queries.len());
        return;
    }
    if let Ok(path) = std::env::var("STAGES_CSV") {
        let mut csv = String::from(
            "scale,seed,climb,locate,certify,answer,traced,rs,rs_traced,climb_steps,path,iterations,attempt_steps,h_row0,h_next,h_last,rs_iterations,rs_polish_steps,rs_first,rs_last,rs_polish\n",
        );
        for q in &queries {
            for x in q.t {
                csv += &format!("{x:.4},");
            }
            csv += &format!(
                "{},{:?},{},{},{:.4},{:.4},{:.4},{},{},{:.4},{:.4},{:.4}\n",
                q.climb_steps,
                q.path,
                q.iterations,
                q.attempt_steps,
                q.h_row0,
                q.h_engine_entry,
                q.h_last,
                q.rs_iterations,
                q.rs_polish_steps,
                q.rs_first,
                q.rs_last,
                q.rs_polish
            );
        }
        std::fs::write(&path, csv).expect("the CSV written");
    }
    report(
        magnitude, tolerance, &mode, leaves, &queries, &counters, run_h, run_rs,
    );
}

#[allow(clippy::too_many_arguments)]
fn report(
    magnitude: Magnitude,
    tolerance: f64,
    mode: &str,
    leaves: f64,
    queries: &[Query],
    counters: &QueryCounters,
    run_h: bool,
    run_rs: bool,
) {
    let col = |k: usize| queries.iter().map(|q| q.t[k]).collect::<Vec<_>>();
    let med: Vec<f64> = (0..9).map(|k| median(&col(k))).collect();
    println!(
        "{magnitude} {tolerance:e} {mode}: {} queries, leaves median {leaves:.0}",
        queries.len()
    );
    let tm: Vec<f64> = (0..9).map(|k| trimmed(&col(k))).collect();
    println!("prefix           median  trimmed-mean (us)");
    for (k, name) in PREFIXES.iter().enumerate() {
        println!("  {name:<10} {:>8.3} {:>8.3}", med[k], tm[k]);
    }
    if run_h {
        println!("hierarchy stages (difference of prefix medians / of trimmed means, us):");
        let stage = |name: &str, k: usize, extra: String| {
            let (a, b) = if k == 0 {
                (med[0], tm[0])
            } else {
                (med[k] - med[k - 1], tm[k] - tm[k - 1])
            };
            println!("  {name:<10} {a:>8.3} {b:>8.3}{extra}");
        };
        stage("scale", 0, String::new());
        stage("seed scan", 1, String::new());
        stage(
            "climb",
            2,
            format!(
                "   (climb steps mean {:.2})",
                mean(&queries.iter().map(|q| q.climb_steps).collect::<Vec<_>>())
            ),
        );
        stage("finish", 3, String::new());
        stage("certify", 4, String::new());
        stage("rest", 5, "   (answer − certify)".into());
        println!("  answer     {:>8.3} {:>8.3}", med[5], tm[5]);
        let rest = |q: &Query| q.t[5] - q.t[4];
        let n = queries.len() as f64;
        println!("refinement by path (paired answer − certify per query, us):");
        for path in [
            Path::Accepted,
            Path::NewtonFirst,
            Path::NewtonFailed,
            Path::Engine,
        ] {
            let qs: Vec<&Query> = queries.iter().filter(|q| q.path == path).collect();
            if qs.is_empty() {
                continue;
            }
            let r: Vec<f64> = qs.iter().map(|q| rest(q)).collect();
            let it: Vec<f64> = qs.iter().map(|q| q.iterations).collect();
            let (a, b) = fit(&it, &r);
            println!(
                "  {:<13} share {:.3}  rest median {:.3}  trimmed mean {:.3}  iterations median {:.0} mean {:.2}  fit rest = {:.3} + {:.3}·iterations",
                format!("{path:?}"),
                qs.len() as f64 / n,
                median(&r),
                trimmed(&r),
                median(&it),
                mean(&it),
                a,
                b
            );
            let row0: Vec<f64> = qs.iter().map(|q| q.h_row0).collect();
            let entry: Vec<f64> = qs.iter().map(|q| q.h_engine_entry).collect();
            let seal: Vec<f64> = qs.iter().map(|q| q.t[6] - q.h_last).collect();
            let total: Vec<f64> = qs.iter().map(|q| q.t[6]).collect();
            let (ea, eb) = fit(&it, &entry);
            println!(
                "      traced: total median {:.3}; step 0 at {:.3}; step 0 → next row {:.3} (fit {:.3} + {:.3}·iterations); after the last row {:.3}",
                median(&total),
                median(&row0),
                median(&entry),
                ea,
                eb,
                median(&seal)
            );
            if path == Path::NewtonFailed {
                let at: Vec<f64> = qs.iter().map(|q| q.attempt_steps).collect();
                let entry: Vec<f64> = qs.iter().map(|q| q.h_engine_entry).collect();
                println!(
                    "      failed start: Newton steps median {:.0} mean {:.2}; step 0 → first engine row median {:.3} us (traced)",
                    median(&at),
                    mean(&at),
                    median(&entry)
                );
            }
        }
        let dts: Vec<f64> = queries
            .iter()
            .flat_map(|q| q.h_pivot_dts.iter().copied())
            .collect();
        let trace_cost: Vec<f64> = queries
            .iter()
            .map(|q| (q.t[6] - q.t[5]) / q.h_rows.max(1.0))
            .collect();
        let tc = median(&trace_cost);
        println!(
            "  engine pivot (traced row to row, {} pivots): median {:.3} us, less trace cost a row {:.3} → {:.3} us",
            dts.len(),
            median(&dts),
            tc,
            median(&dts) - tc
        );
        let row0: Vec<f64> = queries.iter().map(|q| q.h_row0).collect();
        let seal: Vec<f64> = queries.iter().map(|q| q.t[6] - q.h_last).collect();
        println!(
            "  traced: step 0 (normalize+locate+certify) median {:.3} us; after the last row (seal) median {:.3} us",
            median(&row0),
            median(&seal)
        );
        println!("  {counters:?}");
    }
    if run_rs {
        let it: Vec<f64> = queries.iter().map(|q| q.rs_iterations).collect();
        let ps: Vec<f64> = queries.iter().map(|q| q.rs_polish_steps).collect();
        let dts: Vec<f64> = queries
            .iter()
            .flat_map(|q| q.rs_pivot_dts.iter().copied())
            .collect();
        let tc: Vec<f64> = queries
            .iter()
            .map(|q| (q.t[8] - q.t[7]) / q.rs_rows.max(1.0))
            .collect();
        let tc = median(&tc);
        let pol: Vec<f64> = queries
            .iter()
            .map(|q| q.rs_polish)
            .filter(|x| x.is_finite())
            .collect();
        let first: Vec<f64> = queries.iter().map(|q| q.rs_first).collect();
        let seal: Vec<f64> = queries.iter().map(|q| q.t[8] - q.rs_last).collect();
        let pivots: Vec<f64> = it.iter().zip(&ps).map(|(a, b)| a - b).collect();
        let t: Vec<f64> = col(7);
        let (a, b) = fit(&it, &t);
        println!("ray shooting:");
        println!(
            "  answer median {:.3} us; iterations median {:.0} mean {:.2} (pivots mean {:.2}, polish steps mean {:.2}, polished share {:.3})",
            med[7],
            median(&it),
            mean(&it),
            mean(&pivots),
            mean(&ps),
            pol.len() as f64 / queries.len() as f64
        );
        println!(
            "  first row (cold basis, first pricing) median {:.3} us; pivot (row to row, {} pivots) median {:.3} us, less trace cost a row {:.3} → {:.3} us",
            median(&first),
            dts.len(),
            median(&dts),
            tc,
            median(&dts) - tc
        );
        println!(
            "  polish (its row less the previous) median {:.3} us over {} polished; after the last row (seal) median {:.3} us",
            median(&pol),
            pol.len(),
            median(&seal)
        );
        println!("  fit answer = {a:.3} + {b:.3}·iterations");
    }
}

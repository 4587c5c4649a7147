//! The hierarchy's measurements by ε: build time, memory, facet count, located gap, facets
//! visited and query time per locator; then the trajectory mode and batch queries.
//!
//! `cargo run --release -p grasp-solvers --example hierarchy_sweep [grasps] [wrenches]`
//! (defaults 5 and 400): seeded 4-contact soft grasps (the benchmark's standard draw), wrench
//! directions uniform in scaled coordinates. Query times are medians over single calls of
//! `solve_into` at tolerance 10 (the hierarchy's own answer, no refinement), one thread. Compare
//! rows of one run with each other; absolute times depend on the machine and its load.

use std::sync::Arc;
use std::time::Instant;

use grasp_solvers::hierarchy::{HierarchySettings, Locator, build, solve_batch};
use grasp_solvers::random::{GraspSampler, unit_wrench, wrench_directions};
use grasp_solvers::{HierarchyPrepared, Magnitude, PreparedGrasp, Solution, Status, Wrench};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
}

fn own(epsilon: Option<f64>, locator: Locator) -> HierarchySettings {
    HierarchySettings {
        epsilon,
        locator,
        tolerance: 10.0,
        ..Default::default()
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let n_grasps: usize = args.next().map_or(5, |s| s.parse().expect("grasps"));
    let n_wrenches: usize = args.next().map_or(400, |s| s.parse().expect("wrenches"));
    let grasps = GraspSampler::default()
        .sample_many(1, n_grasps)
        .expect("grasps");
    println!(
        "# By ε: {n_grasps} grasps × {n_wrenches} wrenches, 4 soft contacts; medians over grasps \
         of build time, memory and facets; located gap over all queries; per locator the median \
         facets visited and query time (own answer, no refinement)"
    );
    println!(
        "magnitude    eps   stop(s)          build_ms  memory_MiB  facets   gap_med  gap_max  \
         descent_visited  descent_us  walk_visited  walk_us  scan_visited  scan_us"
    );
    for magnitude in [Magnitude::NormalSum, Magnitude::NormalMax] {
        for epsilon in [0.5, 0.25, 0.1, 0.05] {
            let (mut build_ms, mut memory, mut facets) = (vec![], vec![], vec![]);
            let mut stops = std::collections::BTreeMap::new();
            let mut gaps = vec![];
            let mut visited = [vec![], vec![], vec![]];
            let mut times = [vec![], vec![], vec![]];
            for s in &grasps {
                let h = Arc::new(
                    build(&s.grasp, magnitude, &own(Some(epsilon), Locator::Walk)).expect("build"),
                );
                let r = h.report();
                build_ms.push(r.build_ms);
                memory.push(r.memory_bytes as f64 / (1024.0 * 1024.0));
                facets.push(r.facets as f64);
                *stops
                    .entry(format!("{:?}", r.stop).to_lowercase())
                    .or_insert(0) += 1;
                let mut rng = ChaCha8Rng::seed_from_u64(3);
                let ws = wrench_directions(&s.grasp, n_wrenches, &mut rng);
                for (k, locator) in Locator::ALL.into_iter().enumerate() {
                    let mut p = HierarchyPrepared::new(h.clone(), own(Some(epsilon), locator))
                        .expect("prepared");
                    let mut out = Solution::with_status(Status::Solved);
                    p.solve_into(&ws[0], &mut out).expect("query");
                    for w in &ws {
                        let t = Instant::now();
                        p.solve_into(w, &mut out).expect("query");
                        times[k].push(t.elapsed().as_secs_f64() * 1e6);
                        visited[k].push(out.facets_visited as f64);
                        if k == 1 {
                            gaps.push(out.located_gap.unwrap_or(f64::NAN));
                        }
                    }
                }
            }
            let stops: Vec<String> = stops.iter().map(|(k, v)| format!("{k}:{v}")).collect();
            let gap_max = gaps.iter().copied().fold(0.0, f64::max);
            println!(
                "{:<12} {:<5} {:<16} {:>8.1}  {:>10.1}  {:>7.0}  {:>7.3}  {:>7.3}  {:>15.0}  {:>10.2}  {:>12.0}  {:>7.2}  {:>12.0}  {:>7.2}",
                magnitude.name(),
                epsilon,
                stops.join(","),
                median(&mut build_ms),
                median(&mut memory),
                median(&mut facets),
                median(&mut gaps),
                gap_max,
                median(&mut visited[0]),
                median(&mut times[0]),
                median(&mut visited[1]),
                median(&mut times[1]),
                median(&mut visited[2]),
                median(&mut times[2]),
            );
        }
    }

    println!();
    println!(
        "# Trajectory: a wrench turning by 1° per tick about a random plane (scaled coordinates), \
         1000 ticks per grasp, default ε, own answer; walk from the seeds vs from the previous \
         answer's facet"
    );
    println!("magnitude    start     visited_med  us_med  us_p99");
    for magnitude in [Magnitude::NormalSum, Magnitude::NormalMax] {
        let mut rows = [(vec![], vec![]), (vec![], vec![])];
        for s in &grasps {
            let h = Arc::new(build(&s.grasp, magnitude, &own(None, Locator::Walk)).expect("build"));
            let set = h.wrench_set().clone();
            let frame = *s.grasp.frame();
            let mut rng = ChaCha8Rng::seed_from_u64(4);
            let a = unit_wrench(&mut rng);
            let b0 = unit_wrench(&mut rng);
            let b = (b0 - a * a.dot(&b0)).normalize();
            let path: Vec<Wrench> = (0..1000)
                .map(|k| {
                    let t = (k as f64).to_radians();
                    frame.to_grasp_units(&(a * t.cos() + b * t.sin()))
                })
                .collect();
            let _ = set;
            for (k, warm_start) in [false, true].into_iter().enumerate() {
                let mut p = HierarchyPrepared::new(
                    h.clone(),
                    HierarchySettings {
                        warm_start,
                        ..own(None, Locator::Walk)
                    },
                )
                .expect("prepared");
                let mut out = Solution::with_status(Status::Solved);
                p.solve_into(&path[0], &mut out).expect("query");
                for w in &path[1..] {
                    let t = Instant::now();
                    p.solve_into(w, &mut out).expect("query");
                    rows[k].1.push(t.elapsed().as_secs_f64() * 1e6);
                    rows[k].0.push(out.facets_visited as f64);
                }
            }
        }
        for (k, name) in ["seeds", "previous"].into_iter().enumerate() {
            let (v, t) = &mut rows[k];
            println!(
                "{:<12} {:<9} {:>11.0}  {:>6.2}  {:>6.2}",
                magnitude.name(),
                name,
                median(v),
                median(t),
                quantile(t, 0.99)
            );
        }
    }

    println!();
    let threads = rayon::current_num_threads();
    println!(
        "# Batch: 20000 wrenches for one grasp, default ε; queries per second of a loop of single \
         queries vs solve_batch over {threads} rayon threads, own answer (tolerance 10) and \
         refined (1e-6)"
    );
    println!("magnitude    locator  tolerance  loop_qps   batch_qps  speedup");
    for magnitude in [Magnitude::NormalSum, Magnitude::NormalMax] {
        let s = &grasps[0];
        let h = Arc::new(build(&s.grasp, magnitude, &own(None, Locator::Walk)).expect("build"));
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let ws = wrench_directions(&s.grasp, 20_000, &mut rng);
        for locator in [Locator::Walk, Locator::Scan] {
            for tolerance in [10.0, 1e-6] {
                let settings = HierarchySettings {
                    tolerance,
                    ..own(None, locator)
                };
                let mut p = HierarchyPrepared::new(h.clone(), settings).expect("prepared");
                let mut out = Solution::with_status(Status::Solved);
                let t = Instant::now();
                for w in &ws {
                    p.solve_into(w, &mut out).expect("query");
                }
                let single = ws.len() as f64 / t.elapsed().as_secs_f64();
                let mut answers = vec![Solution::with_status(Status::Solved); ws.len()];
                solve_batch(&h, &settings, &ws, &mut answers).expect("warm-up");
                let t = Instant::now();
                solve_batch(&h, &settings, &ws, &mut answers).expect("batch");
                let batch = ws.len() as f64 / t.elapsed().as_secs_f64();
                println!(
                    "{:<12} {:<8} {:<9}  {:>9.0}  {:>9.0}  {:>6.2}",
                    magnitude.name(),
                    locator.name(),
                    tolerance,
                    single,
                    batch,
                    batch / single
                );
            }
        }
    }
}

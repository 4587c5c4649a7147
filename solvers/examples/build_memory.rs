//! Peak heap of a hierarchy build against its memory budget (issue 16): the budget counts the
//! memory the finished structure retains (`Hierarchy::memory_bytes`); the build's transient
//! peak is higher. Prints budget, retained bytes and the peak over the build, per magnitude, for
//! seeded 4-contact sphere grasps. `cargo run --release -p grasp-solvers --example build_memory`.
//!
//! With `--time`: the wall time of builds stopped by their time budget, against the budget
//! (a measurement, not a test: it depends on the machine).
//!
//! With `--breakdown MAGNITUDE EPS[,EPS…]`: the benchmark's draw (`GraspSampler::default()`, seed
//! 1, 20 grasps of 4 contacts) built at each ε — per grasp the live and created facets, vertices,
//! retained bytes per live facet, the peak heap of the build, its wall time and why it stopped
//! (`RAYON_NUM_THREADS` sets the build's threads).

use grasp_solvers::Magnitude;
use grasp_solvers::hierarchy::{HierarchySettings, build};
use grasp_solvers::random::{GraspSampler, Shape};

fn main() {
    let sampler = GraspSampler {
        shape: Shape::Sphere { radius: 1.0 },
        contacts: 4,
        ..Default::default()
    };
    let grasps = sampler.sample_many(3, 3).expect("grasps");
    let args: Vec<String> = std::env::args().collect();
    if let Some(at) = args.iter().position(|a| a == "--breakdown") {
        let magnitude: Magnitude = args[at + 1].parse().expect("magnitude");
        let grasps = GraspSampler::default().sample_many(1, 20).expect("grasps");
        println!(
            "magnitude,epsilon,grasp,leaves,created,vertices,retained_b,b_per_leaf,peak_mib,build_ms,stop"
        );
        for eps in args[at + 2].split(',') {
            let settings = HierarchySettings {
                epsilon: Some(eps.parse().expect("epsilon")),
                ..Default::default()
            };
            for (i, g) in grasps.iter().enumerate() {
                let mut report = None;
                let info = allocation_counter::measure(|| {
                    let h = build(&g.grasp, magnitude, &settings).expect("builds");
                    report = Some(h.report().clone());
                });
                let r = report.expect("built");
                println!(
                    "{magnitude},{eps},{i},{},{},{},{},{:.0},{:.2},{:.1},{:?}",
                    r.facets,
                    r.facets_created,
                    r.vertices,
                    r.memory_bytes,
                    r.memory_bytes as f64 / r.facets as f64,
                    info.bytes_max as f64 / (1 << 20) as f64,
                    r.build_ms,
                    r.stop
                );
            }
        }
        return;
    }
    if args.iter().any(|a| a == "--time") {
        println!("magnitude,budget_s,elapsed_over_budget,stop");
        for budget in [0.2, 1.0] {
            for magnitude in Magnitude::ALL {
                for g in &grasps {
                    let settings = HierarchySettings {
                        epsilon: Some(1e-9),
                        max_build_seconds: budget,
                        max_memory_bytes: usize::MAX,
                        ..Default::default()
                    };
                    let start = std::time::Instant::now();
                    let h = build(&g.grasp, magnitude, &settings).expect("builds");
                    let ratio = start.elapsed().as_secs_f64() / budget;
                    println!("{magnitude},{budget},{ratio:.3},{:?}", h.report().stop);
                }
            }
        }
        return;
    }
    println!("magnitude,budget_mib,retained_mib,peak_mib,peak_over_budget,peak_over_retained");
    for budget_mib in [4usize, 16, 64] {
        for magnitude in Magnitude::ALL {
            for g in &grasps {
                let settings = HierarchySettings {
                    epsilon: Some(1e-6),
                    max_memory_bytes: budget_mib << 20,
                    max_build_seconds: 120.0,
                    ..Default::default()
                };
                let mut retained = 0;
                let info = allocation_counter::measure(|| {
                    let h = build(&g.grasp, magnitude, &settings).expect("builds");
                    retained = h.memory_bytes();
                });
                let mib = |b: f64| b / (1 << 20) as f64;
                let peak = info.bytes_max as f64;
                println!(
                    "{magnitude},{budget_mib},{:.2},{:.2},{:.2},{:.2}",
                    mib(retained as f64),
                    mib(peak),
                    peak / (budget_mib << 20) as f64,
                    peak / retained as f64
                );
            }
        }
    }
}

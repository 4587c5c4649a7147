//! Peak heap of a hierarchy build against its memory budget (issue 16): the budget counts the
//! memory the finished structure retains (`Hierarchy::memory_bytes`); the build's transient
//! peak is higher. Prints budget, retained bytes and the peak over the build, per magnitude, for
//! seeded 4-contact sphere grasps. `cargo run --release -p grasp-solvers --example build_memory`.
//!
//! With `--time`: the wall time of builds stopped by their time budget, against the budget
//! (a measurement, not a test: it depends on the machine).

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
    if std::env::args().any(|a| a == "--time") {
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

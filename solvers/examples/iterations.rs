//! Median ray-shooting iterations (pivots, plus Newton steps when the polish is on) and oracle
//! calls to certified gaps of 1e-2, 1e-4, 1e-6 and 1e-9, cold start, with and without the Newton
//! polish, on the benchmark's default random grasps (4 soft contacts, 20 grasps × 100 wrenches,
//! seed 1).
//!
//!     cargo run --release -p grasp-solvers --example iterations

use grasp_solvers::random::{GraspSampler, wrench_directions};
use grasp_solvers::{ForceDistributor, Magnitude, PreparedGrasp, RayShooting, RayShootingSettings};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn median(mut v: Vec<usize>) -> usize {
    v.sort_unstable();
    v[v.len() / 2]
}

fn main() {
    let grasps = GraspSampler::default()
        .sample_many(1, 20)
        .expect("force-closure grasps");
    println!("magnitude     polish  gap    median_iterations  median_oracle_calls  solved");
    for magnitude in Magnitude::ALL {
        for newton_gap in [0.0, RayShootingSettings::default().newton_gap] {
            for tolerance in [1e-2, 1e-4, 1e-6, 1e-9] {
                let (mut iterations, mut calls, mut solved) = (vec![], vec![], 0);
                let mut rng = ChaCha8Rng::seed_from_u64(2);
                for s in &grasps {
                    let mut rs = RayShooting::new(RayShootingSettings {
                        tolerance,
                        newton_gap,
                        ..Default::default()
                    })
                    .prepare(&s.grasp, magnitude)
                    .expect("valid settings");
                    for d in wrench_directions(&s.grasp, 100, &mut rng) {
                        let sol = rs.solve(&d).expect("finite wrench");
                        solved += usize::from(sol.status.is_solved());
                        iterations.push(sol.iterations);
                        calls.push(sol.oracle_calls);
                    }
                }
                println!(
                    "{:<13} {:<7} {:<6e} {:<18} {:<20} {}/{}",
                    magnitude.name(),
                    if newton_gap > 0.0 { "on" } else { "off" },
                    tolerance,
                    median(iterations),
                    median(calls),
                    solved,
                    grasps.len() * 100
                );
            }
        }
    }
}

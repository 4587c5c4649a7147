//! Cold ray shooting alone on the benchmark's draw (4 soft contacts, seed 1, 20 grasps × 100
//! wrenches, the wrench directions of `graspbench bench`), for instruction counts: every grasp is
//! prepared first, then the queries run in [`queries`] (one function, so that callgrind can
//! collect it alone: `--toggle-collect='*rs_profile*queries*'`).
//!
//! `cargo run --release -p grasp-solvers --example rs_profile [magnitude] [tolerance] [reps]`
//! (defaults normal-sum, 1e-6, 1). Prints the mean iterations and oracle calls a query, and the
//! median and the smallest time a query over the repetitions (the smallest is the
//! least disturbed by other processes).

use std::time::Instant;

use grasp_solvers::random::{GraspSampler, wrench_directions};
use grasp_solvers::{
    ForceDistributor, Magnitude, PreparedGrasp, RayShooting, RayShootingSettings, Solution, Status,
    Wrench, ray_shooting::RayShootingPrepared,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[inline(never)]
fn queries(
    solvers: &mut [RayShootingPrepared],
    wrenches: &[Vec<Wrench>],
    out: &mut Solution,
    stats: &mut (f64, f64, f64),
) {
    for (rs, ws) in solvers.iter_mut().zip(wrenches) {
        for w in ws {
            rs.solve_into(w, out).expect("rs");
            assert!(out.status.is_solved(), "{:?}", out.status);
            stats.0 += out.iterations as f64;
            stats.1 += out.oracle_calls as f64;
            stats.2 += 1.0;
        }
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let magnitude: Magnitude = args
        .next()
        .map_or(Magnitude::NormalSum, |s| s.parse().expect("magnitude"));
    let tolerance: f64 = args.next().map_or(1e-6, |s| s.parse().expect("tolerance"));
    let reps: usize = args.next().map_or(1, |s| s.parse().expect("reps"));
    let grasps = GraspSampler::default().sample_many(1, 20).expect("grasps");
    let mut wrench_rng = ChaCha8Rng::seed_from_u64(1u64.wrapping_add(0x9e37_79b9));
    let settings = RayShootingSettings {
        tolerance,
        ..Default::default()
    };
    let mut solvers = vec![];
    let mut wrenches = vec![];
    for s in &grasps {
        solvers.push(
            RayShooting::new(settings)
                .prepare(&s.grasp, magnitude)
                .expect("rs"),
        );
        wrenches.push(wrench_directions(&s.grasp, 100, &mut wrench_rng));
    }
    let mut out = Solution::with_status(Status::Solved);
    let mut times = vec![];
    let mut stats = (0.0, 0.0, 0.0);
    for _ in 0..reps {
        let t = Instant::now();
        queries(&mut solvers, &wrenches, &mut out, &mut stats);
        times.push(t.elapsed().as_secs_f64() * 1e6 / 2000.0);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{magnitude} {tolerance:e}: {:.0} queries, iterations {:.3}, oracle calls {:.3} a query, \
         median {:.2} us a query, min {:.2}",
        stats.2,
        stats.0 / stats.2,
        stats.1 / stats.2,
        times[times.len() / 2],
        times[0]
    );
}

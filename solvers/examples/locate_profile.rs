//! The fixed part of a hierarchy query — locate the crossed facet, certify its answer — timed
//! alone, hot and with the caches cold as `graspbench bench` leaves them, on the benchmark's draw
//! (4 soft contacts, seed 1, `GRASPS` grasps × `WRENCHES` wrench directions of `graspbench bench`).
//!
//! * `hot`: locate + certify back to back, nothing between queries;
//! * `cold`: the reference SOCP (clarabel at 1e-10) and ray shooting at 1e-10 solved before each
//!   query, as the benchmark does (their working set evicts the hierarchy's tables);
//! * `cg-hot` / `cg-cold`: the same queries untimed, for callgrind's instruction counts and cache
//!   simulation (`--toggle-collect` on `Hierarchy>::locate` and `Hierarchy>::certify`).
//!
//! Prints the medians of locate, certify and both (µs), and the facets visited.
//!
//!     cargo run --release -p grasp-solvers --example locate_profile -- [normal-sum|normal-max] [hot|cold|cg-hot|cg-cold] [GRASPS] [WRENCHES]

use std::time::Instant;

use grasp_solvers::hierarchy::{HierarchySettings, QueryWorkspace, build};
use grasp_solvers::random::{GraspSampler, wrench_directions};
use grasp_solvers::{
    ForceDistributor, Magnitude, PreparedGrasp, RayShooting, RayShootingSettings, Socp,
    SocpSettings,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let magnitude: Magnitude = args
        .get(1)
        .map_or("normal-sum", String::as_str)
        .parse()
        .expect("a magnitude name");
    let mode = args.get(2).map_or("cold", String::as_str);
    let grasps: usize = args.get(3).map_or(20, |s| s.parse().expect("a count"));
    let wrenches: usize = args.get(4).map_or(100, |s| s.parse().expect("a count"));
    let cold = mode.ends_with("cold");
    let timed = !mode.starts_with("cg");
    let settings = HierarchySettings {
        seeds: std::env::var("SEEDS").map_or(64, |s| s.parse().expect("seeds")),
        ..Default::default()
    };
    let seed = 1u64;
    let sampled = GraspSampler::default()
        .sample_many(seed, grasps)
        .expect("force-closure grasps");
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(0x9e37_79b9));
    let (mut t_locate, mut t_certify, mut t_both, mut visited) = (vec![], vec![], vec![], vec![]);
    let mut leaves = vec![];
    for s in &sampled {
        let h = build(&s.grasp, magnitude, &settings).expect("build");
        leaves.push(h.leaf_count() as f64);
        let mut socp = Socp::new(SocpSettings::reference())
            .prepare(&s.grasp, magnitude)
            .expect("socp");
        let mut bounds = RayShooting::new(RayShootingSettings {
            tolerance: SocpSettings::REFERENCE_TOLERANCE,
            ..Default::default()
        })
        .prepare(&s.grasp, magnitude)
        .expect("ray shooting");
        let mut ws = QueryWorkspace::new(s.grasp.len());
        let ds = wrench_directions(&s.grasp, wrenches, &mut rng);
        let mut reference = |w| {
            if cold {
                socp.solve(w).expect("socp");
                bounds.solve(w).expect("bounds");
            }
        };
        // Two passes: locate and certify timed apart, then together.
        for w in &ds {
            reference(w);
            let d: [f64; 6] = h.wrench_set().scale_wrench(w).into();
            let t = Instant::now();
            let loc = h.locate(&d, settings.locator, None).expect("located");
            let t1 = t.elapsed();
            let t = Instant::now();
            let c = h.certify(&d, &loc, &mut ws);
            let t2 = t.elapsed();
            std::hint::black_box(&c);
            if timed {
                t_locate.push(t1.as_secs_f64() * 1e6);
                t_certify.push(t2.as_secs_f64() * 1e6);
            }
            visited.push(loc.visited as f64);
        }
        if !timed {
            continue;
        }
        for w in &ds {
            reference(w);
            let d: [f64; 6] = h.wrench_set().scale_wrench(w).into();
            let t = Instant::now();
            let loc = h.locate(&d, settings.locator, None).expect("located");
            let c = h.certify(&d, &loc, &mut ws);
            t_both.push(t.elapsed().as_secs_f64() * 1e6);
            std::hint::black_box(&c);
        }
    }
    let mean = visited.iter().sum::<f64>() / visited.len() as f64;
    if timed {
        println!(
            "{magnitude} {mode}: locate {:.3} us, certify {:.3} us, locate+certify {:.3} us (medians), visited median {:.0} mean {mean:.1}, leaves median {:.0}",
            median(&mut t_locate),
            median(&mut t_certify),
            median(&mut t_both),
            median(&mut visited),
            median(&mut leaves)
        );
    } else {
        println!(
            "{magnitude} {mode}: {} queries, visited median {:.0} mean {mean:.1}",
            visited.len(),
            median(&mut visited)
        );
    }
}

//! Where `graspbench bench`'s extra time for the hierarchy comes from (issue 17 §3): the same
//! prepared hierarchy and cold ray shooting, on the same queries as `graspbench bench` draws
//! them (same sampler, seeds and wrench stream), timed under different surroundings of each
//! timed call, in one process:
//!
//! * `hot`: nothing between timed calls;
//! * `socp`: the reference SOCP (clarabel at 1e-10) solved before each timed call;
//! * `judge`: the bench's reference before each query (the SOCP and ray shooting at 1e-10), then
//!   the hierarchy and ray shooting;
//! * `bench`: as `graspbench bench --solvers socp,ray-shooting,hierarchy` runs a query: the
//!   reference, then the three solvers in the rotating order, each answer checked by `verify`;
//! * `bench-noverify`: the same without `verify`;
//! * `dyn` vs `concrete`: the hot loop through `Box<dyn PreparedGrasp>` and through the concrete
//!   `HierarchyPrepared`.
//!
//! Each pass covers every query of a grasp; the passes' order rotates from grasp to grasp. Medians
//! in µs, and the hierarchy / ray-shooting ratio per pass.
//!
//!     cargo run --release -p grasp-solvers --example bench_penalty -- [normal-sum|normal-max] [TOL] [GRASPS] [WRENCHES]

use std::time::Instant;

use grasp_solvers::random::{GraspSampler, wrench_directions};
use grasp_solvers::{
    CommonSettings, ForceDistributor, HierarchyMethod, HierarchySettings, Magnitude, PreparedGrasp,
    RayShooting, RayShootingSettings, Socp, SocpSettings, Solution, SolverChoice, SolverKind,
    Status, Wrench, verify,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const PASSES: [&str; 7] = [
    "hot",
    "concrete",
    "socp",
    "judge",
    "bench",
    "bench-noverify",
    "judge-rs-only",
];

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn timed(p: &mut dyn PreparedGrasp, d: &Wrench, out: &mut Solution) -> f64 {
    let start = Instant::now();
    p.solve_into(d, out).expect("a finite wrench");
    start.elapsed().as_secs_f64() * 1e6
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
    let grasps: usize = args.get(3).map_or(10, |s| s.parse().expect("a count"));
    let wrenches: usize = args.get(4).map_or(200, |s| s.parse().expect("a count"));
    let common = CommonSettings {
        tolerance: Some(tolerance),
        ..Default::default()
    };
    // As `graspbench bench` draws them (seed 1).
    let seed = 1u64;
    let sampled = GraspSampler::default()
        .sample_many(seed, grasps)
        .expect("force-closure grasps");
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(0x9e37_79b9));
    // times[pass][0 = hierarchy, 1 = ray shooting]
    let mut times: Vec<[Vec<f64>; 2]> = PASSES.iter().map(|_| [vec![], vec![]]).collect();
    for (g, s) in sampled.iter().enumerate() {
        let mut socp_ref = Socp::new(SocpSettings::reference())
            .prepare(&s.grasp, magnitude)
            .unwrap();
        let mut rs_ref = RayShooting::new(RayShootingSettings {
            tolerance: SocpSettings::REFERENCE_TOLERANCE,
            ..Default::default()
        })
        .prepare(&s.grasp, magnitude)
        .unwrap();
        let mut socp = SolverChoice::new(SolverKind::Socp, &common)
            .unwrap()
            .prepare(&s.grasp, magnitude)
            .unwrap();
        let mut rs = SolverChoice::new(SolverKind::RayShooting, &common)
            .unwrap()
            .prepare(&s.grasp, magnitude)
            .unwrap();
        let mut h = SolverChoice::new(SolverKind::Hierarchy, &common)
            .unwrap()
            .prepare(&s.grasp, magnitude)
            .unwrap();
        let mut h_concrete = HierarchyMethod::new(HierarchySettings {
            tolerance,
            ..Default::default()
        })
        .prepare(&s.grasp, magnitude)
        .unwrap();
        let ds = wrench_directions(&s.grasp, wrenches, &mut rng);
        let mut outs: Vec<Solution> = (0..4)
            .map(|_| Solution::with_status(Status::NumericalFailure))
            .collect();
        for p in 0..PASSES.len() {
            let pass = (p + g) % PASSES.len();
            for (j, d) in ds.iter().enumerate() {
                match PASSES[pass] {
                    "hot" => {
                        times[pass][0].push(timed(h.as_mut(), d, &mut outs[0]));
                        times[pass][1].push(timed(rs.as_mut(), d, &mut outs[1]));
                    }
                    "concrete" => {
                        let start = Instant::now();
                        h_concrete.solve_into(d, &mut outs[0]).unwrap();
                        times[pass][0].push(start.elapsed().as_secs_f64() * 1e6);
                        let start = Instant::now();
                        rs.solve_into(d, &mut outs[1]).unwrap();
                        times[pass][1].push(start.elapsed().as_secs_f64() * 1e6);
                    }
                    "socp" => {
                        socp_ref.solve(d).unwrap();
                        times[pass][0].push(timed(h.as_mut(), d, &mut outs[0]));
                        socp_ref.solve(d).unwrap();
                        times[pass][1].push(timed(rs.as_mut(), d, &mut outs[1]));
                    }
                    "judge" => {
                        socp_ref.solve(d).unwrap();
                        rs_ref.solve(d).unwrap();
                        times[pass][0].push(timed(h.as_mut(), d, &mut outs[0]));
                        socp_ref.solve(d).unwrap();
                        rs_ref.solve(d).unwrap();
                        times[pass][1].push(timed(rs.as_mut(), d, &mut outs[1]));
                    }
                    "judge-rs-only" => {
                        rs_ref.solve(d).unwrap();
                        times[pass][0].push(timed(h.as_mut(), d, &mut outs[0]));
                        rs_ref.solve(d).unwrap();
                        times[pass][1].push(timed(rs.as_mut(), d, &mut outs[1]));
                    }
                    "bench" | "bench-noverify" => {
                        socp_ref.solve(d).unwrap();
                        rs_ref.solve(d).unwrap();
                        for r in 0..3 {
                            let k = (j + r) % 3;
                            let solver: &mut dyn PreparedGrasp = match k {
                                0 => socp.as_mut(),
                                1 => rs.as_mut(),
                                _ => h.as_mut(),
                            };
                            let t = timed(solver, d, &mut outs[k]);
                            if PASSES[pass] == "bench" && outs[k].status.is_solved() {
                                let v = verify(solver.wrench_set(), d, &outs[k].contacts);
                                std::hint::black_box(v);
                            }
                            match k {
                                1 => times[pass][1].push(t),
                                2 => times[pass][0].push(t),
                                _ => {}
                            }
                        }
                    }
                    _ => unreachable!(),
                }
            }
        }
    }
    println!(
        "{magnitude}, tolerance {tolerance:e}, {grasps} grasps × {wrenches} wrenches (bench's draws, seed 1)"
    );
    println!("pass            hierarchy_us  ray_shooting_us  rs/hierarchy");
    for (p, name) in PASSES.iter().enumerate() {
        let hm = median(&mut times[p][0]);
        let rm = median(&mut times[p][1]);
        println!("{name:<15} {hm:>12.3}  {rm:>15.3}  {:>12.3}", rm / hm);
    }
}

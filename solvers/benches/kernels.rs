//! Kernel benchmarks: the support oracle, ray-shooting pivots and whole solves, and the clarabel
//! SOCP solve, by contact count, on seeded pools of random grasps and wrench directions.
//!
//! `cargo bench -p grasp-solvers --bench kernels` (add `-- --save-baseline NAME` to compare).
//! Per-pivot cost is the slope between the `ray_shooting_pivots/{10,20,40}` benchmarks: a solve
//! stopped after that many simplex pivots (iteration limit, Newton polish off) on the same queries.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use grasp_solvers::random::{GraspSampler, unit_wrench, wrench_directions};
use grasp_solvers::{
    ForceDistributor, Grasp, Magnitude, PreparedGrasp, RayShooting, RayShootingSettings, Socp,
    SocpSettings, SupportOracle, SupportPoint, Wrench, WrenchSet,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const CONTACTS: [usize; 4] = [3, 4, 6, 8];
const MAGNITUDES: [Magnitude; 2] = [Magnitude::NormalSum, Magnitude::NormalMax];

fn pool(contacts: usize) -> (Grasp, Vec<Wrench>) {
    let grasp = GraspSampler {
        contacts,
        ..Default::default()
    }
    .sample_many(contacts as u64, 1)
    .expect("force-closure grasp")
    .remove(0)
    .grasp;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let wrenches = wrench_directions(&grasp, 64, &mut rng);
    (grasp, wrenches)
}

fn oracle(c: &mut Criterion) {
    let mut group = c.benchmark_group("oracle");
    for magnitude in MAGNITUDES {
        for m in CONTACTS {
            let (grasp, _) = pool(m);
            let set = WrenchSet::new(&grasp, magnitude);
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let dirs: Vec<Wrench> = (0..64).map(|_| unit_wrench(&mut rng)).collect();
            let mut out = SupportPoint::new(m);
            group.bench_with_input(BenchmarkId::new(magnitude.name(), m), &m, |b, _| {
                let mut k = 0;
                b.iter(|| {
                    k = (k + 1) % dirs.len();
                    set.support(black_box(&dirs[k]), &mut out);
                    black_box(out.value)
                })
            });
        }
    }
    group.finish();
}

fn ray_shooting_solve(c: &mut Criterion) {
    let mut group = c.benchmark_group("ray_shooting_solve_1e-6");
    for magnitude in MAGNITUDES {
        for m in CONTACTS {
            let (grasp, wrenches) = pool(m);
            let mut rs = RayShooting::default().prepare(&grasp, magnitude).unwrap();
            group.bench_with_input(BenchmarkId::new(magnitude.name(), m), &m, |b, _| {
                let mut k = 0;
                b.iter(|| {
                    k = (k + 1) % wrenches.len();
                    black_box(rs.solve(black_box(&wrenches[k])).unwrap().sigma)
                })
            });
        }
    }
    group.finish();
}

fn ray_shooting_pivots(c: &mut Criterion) {
    let mut group = c.benchmark_group("ray_shooting_pivots");
    let (grasp, wrenches) = pool(4);
    for magnitude in MAGNITUDES {
        for pivots in [10, 20, 40] {
            let mut rs = RayShooting::new(RayShootingSettings {
                tolerance: 1e-14,
                max_iterations: pivots,
                // Pivots only: the Newton polish would finish these solves early.
                newton_gap: 0.0,
                ..Default::default()
            })
            .prepare(&grasp, magnitude)
            .unwrap();
            group.bench_with_input(
                BenchmarkId::new(magnitude.name(), pivots),
                &pivots,
                |b, _| {
                    let mut k = 0;
                    b.iter(|| {
                        k = (k + 1) % wrenches.len();
                        black_box(rs.solve(black_box(&wrenches[k])).unwrap().iterations)
                    })
                },
            );
        }
    }
    group.finish();
}

fn socp_solve(c: &mut Criterion) {
    let mut group = c.benchmark_group("socp_solve_1e-6");
    for magnitude in MAGNITUDES {
        for m in CONTACTS {
            let (grasp, wrenches) = pool(m);
            let mut socp = Socp::new(SocpSettings {
                tolerance: 1e-6,
                ..Default::default()
            })
            .prepare(&grasp, magnitude)
            .unwrap();
            group.bench_with_input(BenchmarkId::new(magnitude.name(), m), &m, |b, _| {
                let mut k = 0;
                b.iter(|| {
                    k = (k + 1) % wrenches.len();
                    black_box(socp.solve(black_box(&wrenches[k])).unwrap().sigma)
                })
            });
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = oracle, ray_shooting_solve, ray_shooting_pivots, socp_solve
}
criterion_main!(benches);

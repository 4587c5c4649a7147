//! The online path allocates nothing: repeated queries through the in-place tier, counted by a
//! global counting allocator.
//!
//! The counting allocator (the `allocation-counter` crate, installed as the global allocator of
//! this test binary) counts per thread, so neither the test harness nor other tests land in a
//! measured region. A region counts every allocation, reallocations included; the first query of
//! each solver is left outside it, since buffers take their size there.

use grasp_solvers::engine::{self, Start, Workspace};
use grasp_solvers::polytope::Polytope;
use grasp_solvers::random::{GraspSampler, wrench_directions};
use grasp_solvers::{
    ForceDistributor, Magnitude, PreparedGrasp, RayShooting, RayShootingSettings, Solution, Status,
    Wrench,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Allocations made on this thread while `f` runs.
fn allocations(f: impl FnOnce()) -> u64 {
    allocation_counter::measure(f).count_total
}

/// Answers `wrenches[0]` outside the measured region (buffers take their size there), then every
/// other wrench inside it; returns how many of those ended with `status`, and the allocations.
fn count_after_the_first(
    solver: &mut impl PreparedGrasp,
    wrenches: &[Wrench],
    status: Status,
) -> (usize, u64) {
    let mut out = Solution::with_status(Status::Solved);
    solver.solve_into(&wrenches[0], &mut out).unwrap();
    let mut matching = 0;
    let count = allocations(|| {
        for w in &wrenches[1..] {
            solver.solve_into(w, &mut out).unwrap();
            matching += usize::from(out.status == status);
        }
    });
    (matching, count)
}

#[test]
fn the_counter_counts() {
    // A zero below could otherwise mean the allocator is not installed.
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 10]))), 1);
}

#[test]
fn repeated_ray_shooting_queries_allocate_nothing() {
    let grasps = GraspSampler::default().sample_many(3, 2).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for s in &grasps {
        let wrenches = wrench_directions(&s.grasp, 50, &mut rng);
        for magnitude in Magnitude::ALL {
            for warm_start in [false, true] {
                for tolerance in [1e-2, 1e-6, 1e-9] {
                    let mut solver = RayShooting::new(RayShootingSettings {
                        warm_start,
                        tolerance,
                        ..Default::default()
                    })
                    .prepare(&s.grasp, magnitude)
                    .unwrap();
                    let (solved, count) =
                        count_after_the_first(&mut solver, &wrenches, Status::Solved);
                    let label = format!("{magnitude} warm={warm_start} tol={tolerance}");
                    assert_eq!(solved, wrenches.len() - 1, "{label}");
                    assert_eq!(count, 0, "{label}: {count} allocations in 49 queries");
                }
            }
        }
    }
}

#[test]
fn repeated_infeasible_queries_allocate_nothing() {
    // Hard fingers on a line cannot twist about it; contacts on one face cannot pull: the
    // certificate paths (phase one, the Newton finish, the projection) run on every query.
    let line = grasp_solvers::Grasp::new(vec![
        grasp_solvers::Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.0).unwrap(),
        grasp_solvers::Contact::new(1, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.0).unwrap(),
    ])
    .unwrap();
    let face = grasp_solvers::Grasp::new(
        (0..4)
            .map(|i| {
                let a = i as f64 * 1.7;
                grasp_solvers::Contact::new(i, [a.cos(), a.sin(), 1.0], [0.0, 0.0, -1.0], 0.5, 0.02)
                    .unwrap()
            })
            .collect(),
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for grasp in [line, face] {
        let wrenches = wrench_directions(&grasp, 40, &mut rng);
        for magnitude in Magnitude::ALL {
            let mut solver = RayShooting::new(RayShootingSettings {
                tolerance: 1e-8,
                ..Default::default()
            })
            .prepare(&grasp, magnitude)
            .unwrap();
            let (infeasible, count) =
                count_after_the_first(&mut solver, &wrenches, Status::Infeasible);
            assert!(
                infeasible >= 10,
                "{magnitude}: only {infeasible} infeasible"
            );
            assert_eq!(count, 0, "{magnitude}: {count} allocations");
        }
    }
}

#[test]
fn repeated_warm_starts_from_a_given_basis_allocate_nothing() {
    let grasp = GraspSampler::default()
        .sample_many(4, 1)
        .unwrap()
        .remove(0)
        .grasp;
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let wrenches = wrench_directions(&grasp, 40, &mut rng);
    for magnitude in Magnitude::ALL {
        let mut solver = RayShooting::default().prepare(&grasp, magnitude).unwrap();
        solver.solve(&wrenches[0]).unwrap();
        let basis = solver.last_basis().unwrap();
        let set = solver.wrench_set().clone();
        let mut ws = Workspace::new(grasp.len());
        let settings = RayShootingSettings::default().engine();
        let d0 = set.scale_wrench(&wrenches[0]);
        engine::shoot(&set, &d0, Start::Basis(&basis), &settings, &mut ws, &mut ()).unwrap();
        let scaled: Vec<Wrench> = wrenches.iter().map(|w| set.scale_wrench(w)).collect();
        let count = allocations(|| {
            for d in &scaled[1..] {
                let report =
                    engine::shoot(&set, d, Start::Basis(&basis), &settings, &mut ws, &mut ())
                        .unwrap();
                assert!(report.upper_bound.is_some());
            }
        });
        assert_eq!(count, 0, "{magnitude}: {count} allocations");
    }
}

#[test]
fn the_engine_on_an_explicit_polytope_allocates_nothing() {
    let points = (0..64)
        .map(|k: u32| Wrench::from_fn(|r, _| if k >> r & 1 == 1 { 1.0 } else { -1.0 }))
        .collect();
    let cube = Polytope::new(points).unwrap();
    let mut ws = Workspace::new(64);
    let settings = RayShootingSettings::default().engine();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let ds: Vec<Wrench> = (0..30)
        .map(|_| grasp_solvers::random::unit_wrench(&mut rng))
        .collect();
    engine::shoot(&cube, &ds[0], Start::Cold, &settings, &mut ws, &mut ()).unwrap();
    let count = allocations(|| {
        for d in &ds[1..] {
            engine::shoot(&cube, d, Start::Cold, &settings, &mut ws, &mut ()).unwrap();
        }
    });
    assert_eq!(count, 0);
}

#[test]
fn repeated_hierarchy_queries_allocate_nothing() {
    use grasp_solvers::{HierarchyMethod, HierarchySettings, Locator};
    let grasps = GraspSampler::default().sample_many(5, 2).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for s in &grasps {
        let wrenches = wrench_directions(&s.grasp, 40, &mut rng);
        for magnitude in Magnitude::ALL {
            for locator in Locator::ALL {
                // 10: the hierarchy's own answer; 1e-2 and 1e-6: refined from the facet.
                for tolerance in [10.0, 1e-2, 1e-6] {
                    for warm_start in [false, true] {
                        let mut solver = HierarchyMethod::new(HierarchySettings {
                            epsilon: Some(0.5),
                            tolerance,
                            locator,
                            warm_start,
                            ..Default::default()
                        })
                        .prepare(&s.grasp, magnitude)
                        .unwrap();
                        let (solved, count) =
                            count_after_the_first(&mut solver, &wrenches, Status::Solved);
                        let label = format!(
                            "{magnitude} {locator} tol={tolerance} warm_start={warm_start}"
                        );
                        assert_eq!(solved, wrenches.len() - 1, "{label}");
                        assert_eq!(count, 0, "{label}: {count} allocations");
                    }
                }
            }
        }
    }
}

#[test]
fn repeated_hierarchy_queries_of_grasps_that_are_not_force_closure_allocate_nothing() {
    // Issue 18: the line of hard fingers has no interior (the engine answers), the box face is a
    // cone hierarchy (certificates from facets through the origin, refinements, cold shots);
    // every path of the query runs here, with no exception for the hierarchy.
    use grasp_solvers::{HierarchyMethod, HierarchySettings, Locator};
    let line = grasp_solvers::Grasp::new(vec![
        grasp_solvers::Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.0).unwrap(),
        grasp_solvers::Contact::new(1, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.0).unwrap(),
    ])
    .unwrap();
    let face = grasp_solvers::Grasp::new(
        (0..4)
            .map(|i| {
                let a = i as f64 * 1.7;
                grasp_solvers::Contact::new(i, [a.cos(), a.sin(), 1.0], [0.0, 0.0, -1.0], 0.5, 0.02)
                    .unwrap()
            })
            .collect(),
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for grasp in [line, face] {
        let wrenches = wrench_directions(&grasp, 40, &mut rng);
        for magnitude in Magnitude::ALL {
            for locator in Locator::ALL {
                for tolerance in [10.0, 1e-6] {
                    let mut solver = HierarchyMethod::new(HierarchySettings {
                        epsilon: Some(0.5),
                        tolerance,
                        locator,
                        ..Default::default()
                    })
                    .prepare(&grasp, magnitude)
                    .unwrap();
                    let (infeasible, count) =
                        count_after_the_first(&mut solver, &wrenches, Status::Infeasible);
                    let label = format!("{magnitude} {locator} tol={tolerance}");
                    assert!(infeasible >= 10, "{label}: only {infeasible} infeasible");
                    assert_eq!(count, 0, "{label}: {count} allocations");
                }
            }
        }
    }
}

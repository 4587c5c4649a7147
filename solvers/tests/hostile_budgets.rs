//! Build budgets (issue 16): a build stopped by its facet budget ends within 1% of it.

use grasp_solvers::Magnitude;
use grasp_solvers::hierarchy::{BuildStop, HierarchySettings, build};
use grasp_solvers::random::{GraspSampler, Shape};
use rand::SeedableRng;

#[test]
fn a_build_stopped_by_its_facet_budget_ends_within_one_percent_of_it() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(16);
    let sampler = GraspSampler {
        shape: Shape::Sphere { radius: 1.0 },
        contacts: 4,
        ..Default::default()
    };
    let grasps: Vec<_> = sampler
        .sample_many(3, 4)
        .unwrap()
        .into_iter()
        .map(|s| s.grasp)
        .collect();
    let _ = &mut rng;
    for (i, grasp) in grasps.iter().enumerate() {
        for magnitude in Magnitude::ALL {
            for max_facets in [500, 2_000, 10_000] {
                let settings = HierarchySettings {
                    epsilon: Some(1e-6),
                    max_facets,
                    max_build_seconds: 60.0,
                    max_memory_bytes: usize::MAX,
                    ..Default::default()
                };
                let h = build(grasp, magnitude, &settings).unwrap();
                let r = h.report();
                assert_eq!(
                    r.stop,
                    BuildStop::Facets,
                    "grasp {i} {magnitude} {max_facets}"
                );
                assert!(
                    r.facets as f64 <= max_facets as f64 * 1.01,
                    "grasp {i} {magnitude}: {} facets for a budget of {max_facets}",
                    r.facets
                );
            }
        }
    }
}

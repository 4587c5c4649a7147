//! Shared fixtures for the integration tests: the closed-form grasp of docs/method.md §10 and seeded
//! random grasp families.
#![allow(dead_code, missing_docs)]

use grasp_solvers::random::{GraspSampler, SampledGrasp, Shape};
use grasp_solvers::{Contact, Grasp, Magnitude, Wrench};

/// Two contacts at (∓1, 0, 0) with normals (±1, 0, 0), μ = 0.5, μ_s = 0.02, scaled by `unit`
/// (positions and μ_s in units of `unit`: 1000 is the same grasp in millimetres).
pub fn pinch(unit: f64) -> Grasp {
    Grasp::new(vec![
        Contact::new(0, [-unit, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.02 * unit).unwrap(),
        Contact::new(1, [unit, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.02 * unit).unwrap(),
    ])
    .unwrap()
}

/// The pinch of [`pinch`] with hard fingers (μ_s = 0): it cannot twist about its own axis.
pub fn hard_pinch(unit: f64) -> Grasp {
    Grasp::new(vec![
        Contact::new(0, [-unit, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.0).unwrap(),
        Contact::new(1, [unit, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.0).unwrap(),
    ])
    .unwrap()
}

/// (wrench in units of `unit`, magnitude, σ*) — docs/method.md §10.
pub fn closed_form_cases(unit: f64) -> Vec<(Wrench, Magnitude, f64)> {
    let force_z = Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let torque_x = Wrench::new(0.0, 0.0, 0.0, unit, 0.0, 0.0);
    let force_x = Wrench::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let s5 = 5f64.sqrt();
    use Magnitude::*;
    vec![
        (force_z, NormalSum, 2.0),
        (force_z, NormalMax, 1.0),
        (force_z, WeightedSum, s5),
        (force_z, WeightedMax, s5 / 2.0),
        (torque_x, NormalSum, 50.0),
        (torque_x, NormalMax, 25.0),
        (torque_x, WeightedSum, 25.0 * s5),
        (torque_x, WeightedMax, 12.5 * s5),
        (force_x, NormalSum, 1.0),
        (force_x, NormalMax, 1.0),
        (force_x, WeightedSum, 1.0),
        (force_x, WeightedMax, 1.0),
    ]
}

/// Named families of random grasps covering soft, hard, mixed and frictionless contacts and the
/// three shapes.
pub fn families() -> Vec<(&'static str, GraspSampler)> {
    let base = GraspSampler::default();
    vec![
        ("soft-sphere", base),
        (
            "hard-box",
            GraspSampler {
                shape: Shape::Box {
                    half_extents: [1.0, 0.6, 0.4],
                },
                hard_fraction: 1.0,
                contacts: 5,
                ..base
            },
        ),
        (
            "mixed-cylinder",
            GraspSampler {
                shape: Shape::Cylinder {
                    radius: 0.5,
                    half_height: 1.0,
                },
                hard_fraction: 0.5,
                normal_noise: 0.2,
                contacts: 4,
                ..base
            },
        ),
        (
            "frictionless-mix-mm",
            GraspSampler {
                shape: Shape::Sphere { radius: 80.0 },
                mu_spin: [0.8, 4.0],
                frictionless_fraction: 0.3,
                hard_fraction: 0.3,
                contacts: 6,
                ..base
            },
        ),
    ]
}

/// `count` grasps of a family, seeded by the family index.
pub fn grasps(sampler: &GraspSampler, seed: u64, count: usize) -> Vec<SampledGrasp> {
    sampler.sample_many(seed, count).expect("family samples")
}

/// Random families that are not force closure (issue 18): an object pressed from above, held from
/// below against gravity, and a planar grasp of hard fingers.
pub fn non_closure_families() -> Vec<(&'static str, GraspSampler)> {
    let base = GraspSampler::default();
    vec![
        (
            "pressed-from-above",
            GraspSampler {
                shape: Shape::PressedFromAbove { radius: 1.0 },
                contacts: 3,
                ..base
            },
        ),
        (
            "held-from-below",
            GraspSampler {
                shape: Shape::HeldFromBelow { radius: 1.0 },
                contacts: 4,
                hard_fraction: 0.5,
                ..base
            },
        ),
        (
            "planar-hard",
            GraspSampler {
                shape: Shape::Planar { radius: 1.0 },
                contacts: 4,
                hard_fraction: 1.0,
                mu: [0.2, 0.5],
                ..base
            },
        ),
    ]
}

/// `count` wrenches (grasp units) the grasp can surely balance: each the mean of three support
/// points of `W` (normal-sum) in seeded random directions, so inside `W` — feasible whether or
/// not the grasp is force closure — and never zero unless `W` is.
pub fn feasible_wrenches<R: rand::Rng + ?Sized>(
    grasp: &Grasp,
    count: usize,
    rng: &mut R,
) -> Vec<Wrench> {
    use grasp_solvers::{SupportOracle, SupportPoint, WrenchSet};
    let set = WrenchSet::new(grasp, Magnitude::NormalSum);
    let mut point = SupportPoint::new(grasp.len());
    (0..count)
        .map(|_| {
            let mut sum = Wrench::zeros();
            for _ in 0..3 {
                set.support(&grasp_solvers::random::unit_wrench(rng), &mut point);
                sum += point.wrench / 3.0;
            }
            grasp.frame().to_grasp_units(&sum)
        })
        .collect()
}

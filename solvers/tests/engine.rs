//! The ray-shooting engine as a seam: on an explicit polytope against hand-computed gauges, from
//! every kind of start, and refusing bases that are not what they claim to be.

use grasp_solvers::engine::{self, EngineSettings, Start, Termination, Workspace};
use grasp_solvers::oracle::SupportOracle;
use grasp_solvers::polytope::Polytope;
use grasp_solvers::random::{GraspSampler, unit_wrench, wrench_directions};
use grasp_solvers::{
    Basis, ForceDistributor, Magnitude, PreparedGrasp, RayShooting, RayShootingSettings,
    SolverError, Status, SupportPoint, Wrench, WrenchSet, verify,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// conv{±e_k}: its gauge is the 1-norm. Point 2k is +e_k, 2k + 1 is −e_k.
fn cross_polytope() -> Polytope {
    Polytope::new(
        (0..12)
            .map(|j| {
                let mut e = Wrench::zeros();
                e[j / 2] = if j % 2 == 0 { 1.0 } else { -1.0 };
                e
            })
            .collect(),
    )
    .unwrap()
}

/// The 64 vertices of [−1, 1]⁶: its gauge is the ∞-norm.
fn cube() -> Polytope {
    Polytope::new(
        (0..64u32)
            .map(|k| Wrench::from_fn(|r, _| if k >> r & 1 == 1 { 1.0 } else { -1.0 }))
            .collect(),
    )
    .unwrap()
}

fn exact(tolerance: f64) -> EngineSettings {
    EngineSettings {
        tolerance,
        ..Default::default()
    }
}

#[test]
fn the_engine_shoots_rays_at_an_explicit_polytope() {
    let d = Wrench::new(1.0, -2.0, 0.5, 0.0, 3.0, -1.0);
    let p = cross_polytope();
    let mut ws = Workspace::new(12);
    let report = engine::shoot(&p, &d, Start::Cold, &exact(1e-12), &mut ws, &mut ()).unwrap();
    assert_eq!(report.termination, Termination::GapReached);
    // By hand: σ* = ‖d‖₁ = 1 + 2 + 0.5 + 3 + 1 = 7.5, with weight |d_k| on sign(d_k) e_k.
    let sigma = report.upper_bound.unwrap();
    assert!((sigma - 7.5).abs() < 1e-12, "{sigma}");
    assert!((report.lower_bound - 7.5).abs() < 1e-12);
    let mut expected = [0.0; 12];
    for (k, x) in d.iter().enumerate() {
        expected[2 * k + usize::from(*x < 0.0)] = x.abs();
    }
    for (j, f) in ws.forces().iter().enumerate() {
        assert!((f[0] - expected[j]).abs() < 1e-12, "point {j}: {f:?}");
        assert_eq!(&f[1..], &[0.0; 3]);
    }

    // The cube: σ* = ‖d‖∞ = 3; the weights are not unique, so check what they must satisfy.
    let c = cube();
    let mut ws = Workspace::new(64);
    let report = engine::shoot(&c, &d, Start::Cold, &exact(1e-12), &mut ws, &mut ()).unwrap();
    assert_eq!(report.termination, Termination::GapReached);
    assert!((report.upper_bound.unwrap() - 3.0).abs() < 1e-12);
    assert!((c.resultant(ws.forces()) - d).norm() < 1e-12);
    assert!(c.cone_violation(ws.forces()) == 0.0);
    assert!((c.sigma(ws.forces()) - 3.0).abs() < 1e-12);
}

#[test]
fn the_engine_certifies_infeasibility_on_a_polytope_that_misses_the_origin() {
    // Points with x₁ ≥ 0 only: no combination reaches −e₁, and u = −e₁ proves it.
    let points = (0..6)
        .map(|k| {
            let mut e = Wrench::zeros();
            e[k] = 1.0;
            e[0] = 0.5;
            e
        })
        .collect();
    let p = Polytope::new(points).unwrap();
    let d = Wrench::new(-1.0, 0.2, 0.0, 0.0, 0.0, 0.0);
    let mut ws = Workspace::new(6);
    let report = engine::shoot(&p, &d, Start::Cold, &exact(1e-9), &mut ws, &mut ()).unwrap();
    let Termination::Infeasible { direction } = report.termination else {
        panic!("{report:?}");
    };
    assert!(direction.dot(&d) > 0.0);
    assert!(p.support_value(&direction) <= 1e-12 * direction.norm());
    assert_eq!(report.upper_bound, None);
}

/// The basis a cold solve (Newton polish off) ends on, and its solver.
fn solved_basis(magnitude: Magnitude) -> (RayShootingPrepared, Basis, Wrench) {
    let grasp = GraspSampler::default()
        .sample_many(5, 1)
        .unwrap()
        .remove(0)
        .grasp;
    let mut rs = RayShooting::new(RayShootingSettings {
        newton_gap: 0.0,
        ..Default::default()
    })
    .prepare(&grasp, magnitude)
    .unwrap();
    let d = grasp
        .frame()
        .to_grasp_units(&unit_wrench(&mut ChaCha8Rng::seed_from_u64(2)));
    assert_eq!(rs.solve(&d).unwrap().status, Status::Solved);
    let basis = rs.last_basis().unwrap();
    (rs, basis, d)
}

use grasp_solvers::ray_shooting::RayShootingPrepared;

#[test]
fn warm_start_from_a_basis_with_scaled_forces_is_refused_not_reported_solved() {
    // The bug: a cold solve's basis with every force multiplied by 3 was accepted by a warm
    // solve, which reported `solved` in 0 iterations with bounds 1.94 / 5.83 and forces whose
    // equilibrium residual was 2.0. A stored hierarchy is a file of bases, so the tampering is
    // done the way a corrupt file would do it: through the serialized form.
    for magnitude in Magnitude::ALL {
        let (mut rs, basis, d) = solved_basis(magnitude);
        let mut json: serde_json::Value = serde_json::to_value(&basis).unwrap();
        for f in json["forces"].as_array_mut().unwrap() {
            for x in f.as_array_mut().unwrap() {
                *x = serde_json::json!(x.as_f64().unwrap() * 3.0);
            }
        }
        let tampered: Basis = serde_json::from_value(json).unwrap();
        let err = rs.solve_warm(&d, &tampered).unwrap_err();
        assert!(
            matches!(&err, SolverError::InvalidWarmStart(m) if m.contains("do not produce its wrench")),
            "{magnitude}: {err}"
        );
        // The untouched basis round-trips and still warm-starts to a verified answer.
        let back: Basis = serde_json::from_str(&serde_json::to_string(&basis).unwrap()).unwrap();
        assert_eq!(back, basis);
        let sol = rs.solve_warm(&d, &back).unwrap();
        assert_eq!(sol.status, Status::Solved);
        assert!(verify(rs.wrench_set(), &d, &sol.contacts).passes(1e-9));
        assert!(sol.relative_gap().unwrap() <= 1e-6);
    }
}

#[test]
fn a_basis_scaled_as_a_whole_is_refused_as_outside_the_set() {
    // Wrenches and forces both ×3: consistent, but no longer points of W (σ = 3).
    let (mut rs, basis, d) = solved_basis(Magnitude::NormalSum);
    let mut json: serde_json::Value = serde_json::to_value(&basis).unwrap();
    for key in ["forces", "columns"] {
        for f in json[key].as_array_mut().unwrap() {
            for x in f.as_array_mut().unwrap() {
                *x = serde_json::json!(x.as_f64().unwrap() * 3.0);
            }
        }
    }
    let scaled: Basis = serde_json::from_value(json).unwrap();
    let err = rs.solve_warm(&d, &scaled).unwrap_err().to_string();
    assert!(err.contains("not a point of the set"), "{err}");
}

#[test]
fn a_basis_from_another_grasp_or_magnitude_is_refused() {
    let (mut rs, basis, d) = solved_basis(Magnitude::NormalSum);
    // Another magnitude of the same grasp.
    let grasp = rs.wrench_set().grasp().clone();
    let mut max = RayShooting::default()
        .prepare(&grasp, Magnitude::NormalMax)
        .unwrap();
    let err = max.solve_warm(&d, &basis).unwrap_err().to_string();
    assert!(err.contains("another grasp or magnitude"), "{err}");
    // Another grasp, same magnitude.
    let other = GraspSampler::default()
        .sample_many(6, 1)
        .unwrap()
        .remove(0)
        .grasp;
    let mut foreign = RayShooting::default()
        .prepare(&other, Magnitude::NormalSum)
        .unwrap();
    let err = foreign.solve_warm(&d, &basis).unwrap_err().to_string();
    assert!(err.contains("another grasp or magnitude"), "{err}");
    // A forged fingerprint does not help: the columns are checked against the oracle.
    let mut json: serde_json::Value = serde_json::to_value(&basis).unwrap();
    json["fingerprint"] = serde_json::json!(foreign.wrench_set().fingerprint());
    let forged: Basis = serde_json::from_value(json).unwrap();
    let err = foreign.solve_warm(&d, &forged).unwrap_err().to_string();
    assert!(err.contains("column"), "{err}");
    // And the grasp's own solver still takes it.
    assert_eq!(rs.solve_warm(&d, &basis).unwrap().status, Status::Solved);
}

#[test]
fn starts_from_support_points_and_checked_bases_reach_the_same_certified_answer() {
    let grasp = GraspSampler::default()
        .sample_many(7, 1)
        .unwrap()
        .remove(0)
        .grasp;
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for magnitude in Magnitude::ALL {
        let set = WrenchSet::new(&grasp, magnitude);
        // Six support points along ±axes of a random frame: a basis whose cone may or may not
        // hold the ray, which the dual phase or a cold fallback must handle.
        let mut points = vec![];
        for _ in 0..6 {
            let mut p = SupportPoint::new(grasp.len());
            set.support(&unit_wrench(&mut rng), &mut p);
            points.push(p);
        }
        let basis = Basis::from_points(&set, &points).unwrap();
        let settings = exact(1e-9);
        for d in wrench_directions(&grasp, 10, &mut rng) {
            let d = set.scale_wrench(&d);
            let mut runs = vec![];
            for start in [Start::Cold, Start::Points(&points), Start::Basis(&basis)] {
                let mut ws = Workspace::new(grasp.len());
                let r = engine::shoot(&set, &d, start, &settings, &mut ws, &mut ()).unwrap();
                assert_eq!(
                    r.termination,
                    Termination::GapReached,
                    "{magnitude} {start:?}"
                );
                let up = r.upper_bound.unwrap();
                assert!(up / r.lower_bound - 1.0 <= 1e-9);
                assert!((set.resultant(ws.forces()) - d).norm() <= 1e-9 * d.norm());
                assert!(set.cone_violation(ws.forces()) <= 1e-12 * up);
                runs.push(up);
            }
            for up in &runs[1..] {
                assert!((up - runs[0]).abs() <= 2e-9 * runs[0], "{runs:?}");
            }
        }
        // Five points, or a point whose forces were altered, are refused.
        let err = Basis::from_points(&set, &points[..5]).unwrap_err();
        assert!(err.to_string().contains("6 points"));
        let mut bad = points.clone();
        bad[2].forces[0][0] += 0.1;
        let mut ws = Workspace::new(grasp.len());
        let d = Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
        let err = engine::shoot(&set, &d, Start::Points(&bad), &settings, &mut ws, &mut ())
            .unwrap_err()
            .to_string();
        assert!(err.contains("point 2"), "{err}");
    }
}

#[test]
fn a_workspace_of_the_wrong_size_is_an_error() {
    let p = cross_polytope();
    let mut ws = Workspace::new(3);
    let err = engine::shoot(
        &p,
        &Wrench::repeat(1.0),
        Start::Cold,
        &exact(1e-6),
        &mut ws,
        &mut (),
    )
    .unwrap_err();
    assert!(err.to_string().contains("sized for 3 contacts"), "{err}");
}

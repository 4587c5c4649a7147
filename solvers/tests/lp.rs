//! The linearized-cone LPs against the independent SOCP reference: the inner LP's forces are
//! feasible and never beat σ*, the outer LP never exceeds it, both converge as generators are
//! added, and their certificates are true bounds.

mod common;

use std::str::FromStr;

use grasp_solvers::random::wrench_directions;
use grasp_solvers::{
    CommonSettings, ForceDistributor, Grasp, LpInner, LpOuter, LpSettings, Magnitude,
    PreparedGrasp, Socp, SocpSettings, SolverChoice, SolverError, SolverKind, Status,
    SupportOracle, Wrench, WrenchSet, verify,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// One query with its reference answer.
#[derive(Clone, Copy)]
struct Case {
    family: &'static str,
    grasp: usize,
    wrench: Wrench,
    magnitude: Magnitude,
    sigma_star: f64,
}

/// Seeded grasps of every family, `wrenches` random wrenches each, all four magnitudes, with the
/// SOCP reference σ*. Returns the grasps and the cases pointing into them.
fn reference_cases(
    families: &[(&'static str, grasp_solvers::random::GraspSampler)],
    grasps_per_family: usize,
    wrenches: usize,
) -> (Vec<Grasp>, Vec<Case>) {
    seeded_reference_cases(40, families, grasps_per_family, wrenches)
}

fn seeded_reference_cases(
    seed: u64,
    families: &[(&'static str, grasp_solvers::random::GraspSampler)],
    grasps_per_family: usize,
    wrenches: usize,
) -> (Vec<Grasp>, Vec<Case>) {
    let mut grasps = vec![];
    let mut cases = vec![];
    for (j, (family, sampler)) in families.iter().enumerate() {
        for sampled in common::grasps(sampler, seed + j as u64, grasps_per_family) {
            let mut rng = ChaCha8Rng::seed_from_u64(10 * seed + j as u64);
            let ds = wrench_directions(&sampled.grasp, wrenches, &mut rng);
            for magnitude in Magnitude::ALL {
                let mut socp = Socp::new(SocpSettings::reference())
                    .prepare(&sampled.grasp, magnitude)
                    .unwrap();
                for d in &ds {
                    let sol = socp.solve(d).unwrap();
                    assert!(
                        sol.status.is_solved(),
                        "{family} {magnitude}: {}",
                        sol.status
                    );
                    cases.push(Case {
                        family,
                        grasp: grasps.len(),
                        wrench: *d,
                        magnitude,
                        sigma_star: sol.sigma.unwrap(),
                    });
                }
            }
            grasps.push(sampled.grasp);
        }
    }
    (grasps, cases)
}

fn settings(generators: usize) -> LpSettings {
    LpSettings {
        generators,
        ..Default::default()
    }
}

/// Runs `solver` over `cases`, preparing each (grasp, magnitude) once, and hands every answer to
/// `check` with its case and prepared grasp.
fn run<D: ForceDistributor>(
    solver: &D,
    grasps: &[Grasp],
    cases: &[Case],
    mut check: impl FnMut(&Case, &grasp_solvers::Solution, &WrenchSet),
) {
    let mut prepared: Option<(usize, Magnitude, D::Prepared)> = None;
    for case in cases {
        let fresh =
            !matches!(&prepared, Some((g, m, _)) if *g == case.grasp && *m == case.magnitude);
        if fresh {
            let p = solver.prepare(&grasps[case.grasp], case.magnitude).unwrap();
            prepared = Some((case.grasp, case.magnitude, p));
        }
        let p = &mut prepared.as_mut().unwrap().2;
        let sol = p.solve(&case.wrench).unwrap();
        check(case, &sol, p.wrench_set());
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn worst(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

#[test]
fn lp_answers_bracket_the_socp_reference_on_random_grasps() {
    let families = common::families();
    let (grasps, cases) = reference_cases(&families, 2, 6);
    // The families must exercise hard fingers and frictionless contacts.
    let contacts = || grasps.iter().flat_map(|g| g.contacts().iter());
    assert!(contacts().any(|c| c.is_hard() && !c.is_frictionless()));
    assert!(contacts().any(|c| c.is_frictionless()));
    assert!(contacts().any(|c| !c.is_hard()));

    let mut inner_worst = (0.0f64, 0.0f64);
    run(
        &LpInner::new(settings(16)),
        &grasps,
        &cases,
        |case, sol, set| {
            let what = format!("{} #{} {}", case.family, case.grasp, case.magnitude);
            // Feasible forces with both bounds certified: solved only within the accuracy.
            assert!(
                matches!(sol.status, Status::Solved | Status::Approximate),
                "{what}: {}",
                sol.status
            );
            let check = verify(set, &case.wrench, &sol.contacts);
            assert!(check.passes(1e-9), "{what}: {check:?}");
            let sigma = sol.sigma.unwrap();
            assert!((check.sigma - sigma).abs() <= 1e-12 * sigma, "{what}");
            assert!(
                sigma >= case.sigma_star * (1.0 - 1e-7),
                "{what}: {sigma} < σ* {}",
                case.sigma_star
            );
            assert_eq!(
                sol.upper_bound,
                Some(sigma),
                "{what}: the upper bound is σ(f)"
            );
            let lo = sol.lower_bound.expect("dual bound");
            assert!(lo <= case.sigma_star * (1.0 + 1e-7), "{what}: {lo} > σ*");
            inner_worst.0 = inner_worst.0.max(check.residual);
            inner_worst.1 = inner_worst.1.max(check.cone_violation);
        },
    );

    let (mut residuals, mut violations) = (vec![], vec![]);
    run(
        &LpOuter::new(settings(16)),
        &grasps,
        &cases,
        |case, sol, set| {
            let what = format!("{} #{} {}", case.family, case.grasp, case.magnitude);
            // A relaxation: σ is its certified lower bound unless its forces are feasible.
            assert!(
                matches!(
                    sol.status,
                    Status::Solved | Status::Approximate | Status::Relaxed
                ),
                "{what}: {}",
                sol.status
            );
            let sigma = sol.sigma.unwrap();
            // The oracle-certified bound from the LP's dual is a true bound.
            let lo = sol.lower_bound.expect("dual bound");
            assert!(lo <= case.sigma_star * (1.0 + 1e-7), "{what}: {lo} > σ*");
            if sol.status == Status::Relaxed {
                // σ is that bound, never beside a larger one.
                assert_eq!(sigma, lo, "{what}");
                assert_eq!(sol.upper_bound, None);
            } else {
                // Forces inside the cones: σ(f) is an upper bound.
                assert!(
                    sigma >= case.sigma_star * (1.0 - 1e-6),
                    "{what}: {sigma} < σ*"
                );
                if sol.status == Status::Approximate {
                    assert_eq!(sol.upper_bound, Some(sigma));
                }
            }
            let check = verify(set, &case.wrench, &sol.contacts);
            assert!(check.residual <= 1e-7, "{what}: {check:?}");
            residuals.push(check.residual);
            violations.push(check.cone_violation);
        },
    );
    eprintln!(
        "{} cases, k = 16. inner: worst residual {:.1e}, cone violation {:.1e}. outer: worst \
         residual {:.1e}; cone violation median {:.1e}, worst {:.1e} (not hidden: the relaxation \
         leaves the cones)",
        cases.len(),
        inner_worst.0,
        inner_worst.1,
        worst(&residuals),
        median(violations.clone()),
        worst(&violations)
    );
    // The relaxation really does leave the cones somewhere; verify must see it.
    assert!(worst(&violations) > 1e-3);
}

/// Relative errors of both LPs at `k` generators, case by case (∞ where the LP gave no answer).
fn errors(grasps: &[Grasp], cases: &[Case], k: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut inner, mut outer) = (vec![], vec![]);
    run(&LpInner::new(settings(k)), grasps, cases, |case, sol, _| {
        inner.push(match (sol.status.has_answer(), sol.sigma) {
            (true, Some(s)) => s / case.sigma_star - 1.0,
            _ => f64::INFINITY,
        });
    });
    run(&LpOuter::new(settings(k)), grasps, cases, |case, sol, _| {
        outer.push(match (sol.status.has_answer(), sol.sigma) {
            // σ is the certified lower bound (`relaxed`) or σ of forces that happen to lie in the
            // cones (`solved`, `approximate`): its distance from σ* either way.
            (true, Some(s)) => (1.0 - s / case.sigma_star).abs(),
            _ => f64::INFINITY,
        });
    });
    (inner, outer)
}

#[test]
fn errors_shrink_from_8_to_64_generators_in_every_case() {
    let families = common::families();
    let (grasps, cases) = reference_cases(&families, 2, 5);
    let (inner8, outer8) = errors(&grasps, &cases, 8);
    let (inner64, outer64) = errors(&grasps, &cases, 64);
    for (j, case) in cases.iter().enumerate() {
        let what = format!(
            "{} #{} {} {:?}",
            case.family, case.grasp, case.magnitude, case.wrench
        );
        // Both errors are ≥ 0 (up to tolerance) by the bracketing; a case exact at both k (only
        // frictionless contacts active, say) has nothing to improve.
        for (side, e8, e64) in [
            ("inner", inner8[j], inner64[j]),
            ("outer", outer8[j], outer64[j]),
        ] {
            assert!(e64 > -1e-7, "{what}: {side} error {e64}");
            // Exact to the LP's tolerance (1e-8) at k = 8 leaves nothing to improve.
            assert!(
                e64 < e8 || e8 <= 1e-7,
                "{what}: {side} error {e64} at k = 64, {e8} at k = 8"
            );
        }
    }
    for (side, e) in [("inner", &inner64), ("outer", &outer64)] {
        let m = median(e.to_vec());
        eprintln!(
            "{side}: median error at k = 64 over {} cases: {m:.2e}",
            e.len()
        );
        assert!(m < 0.01, "{side}: median error {m} at k = 64");
    }
}

#[test]
fn error_table_for_four_contact_grasps() {
    // The numbers the project quotes for the LP baselines: median and worst relative error
    // against σ* for normal-sum and normal-max on 4-contact grasps, by generators per contact.
    let families: Vec<_> = common::families()
        .into_iter()
        .filter(|(_, s)| s.contacts == 4)
        .collect();
    assert_eq!(families.len(), 2);
    for (name, sampler) in families {
        let (grasps, cases) = reference_cases(&[(name, sampler)], 4, 8);
        for magnitude in [Magnitude::NormalSum, Magnitude::NormalMax] {
            let cases: Vec<Case> = cases
                .iter()
                .filter(|c| c.magnitude == magnitude)
                .copied()
                .collect();
            let mut last = (f64::INFINITY, f64::INFINITY);
            for k in [4, 8, 16, 32, 64] {
                let (inner, outer) = errors(&grasps, &cases, k);
                let (mi, mo) = (median(inner.clone()), median(outer.clone()));
                eprintln!(
                    "{name:15} {magnitude:10} k = {k:2}: inner median {mi:.2e} worst {:.2e} | \
                     outer median {mo:.2e} worst {:.2e} ({} cases)",
                    worst(&inner),
                    worst(&outer),
                    cases.len()
                );
                assert!(
                    mi < last.0 && mo < last.1,
                    "{name} {magnitude} k = {k}: no progress"
                );
                last = (mi, mo);
            }
        }
    }
}

#[test]
fn closed_forms_are_bracketed() {
    for unit in [1.0, 1000.0] {
        let grasp = common::pinch(unit);
        for (wrench, magnitude, expected) in common::closed_form_cases(unit) {
            for k in [4, 8, 16, 64] {
                let what = format!("unit {unit}, {magnitude}, {wrench:?}, k = {k}");
                let mut inner = LpInner::new(settings(k))
                    .prepare(&grasp, magnitude)
                    .unwrap();
                let mut outer = LpOuter::new(settings(k))
                    .prepare(&grasp, magnitude)
                    .unwrap();
                let a = inner.solve(&wrench).unwrap();
                let b = outer.solve(&wrench).unwrap();
                assert!(a.status.has_answer(), "{what}: {}", a.status);
                assert!(b.status.has_answer(), "{what}: {}", b.status);
                let (hi, lo) = (a.sigma.unwrap(), b.sigma.unwrap());
                assert!(lo <= expected * (1.0 + 1e-7), "{what}: σ_outer {lo}");
                assert!(hi >= expected * (1.0 - 1e-7), "{what}: σ_inner {hi}");
                assert!(verify(inner.wrench_set(), &wrench, &a.contacts).passes(1e-9));
                for bound in [a.lower_bound.unwrap(), b.lower_bound.unwrap()] {
                    assert!(
                        bound <= expected * (1.0 + 1e-7),
                        "{what}: lower bound {bound}"
                    );
                }
            }
        }
    }
}

#[test]
fn hard_pinch_cannot_twist_in_either_lp() {
    let grasp = common::hard_pinch(1.0);
    let d = Wrench::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
    let t = grasp.frame().matrix();
    for magnitude in Magnitude::ALL {
        let set = WrenchSet::new(&grasp, magnitude);
        let mut inner = LpInner::default().prepare(&grasp, magnitude).unwrap();
        let mut outer = LpOuter::default().prepare(&grasp, magnitude).unwrap();
        for sol in [inner.solve(&d).unwrap(), outer.solve(&d).unwrap()] {
            assert_eq!(sol.status, Status::Infeasible, "{magnitude}");
            assert!(sol.contacts.is_empty() && sol.sigma.is_none());
            let u = Wrench::from(sol.certificate.expect("a Farkas direction"));
            assert!(u.dot(&d) > 0.0);
            let u_scaled = t.transpose().try_inverse().unwrap() * u;
            let h = set.support_value(&u_scaled);
            assert!(h <= 1e-7 * u_scaled.norm(), "{magnitude}: h_W(u) = {h}");
        }
    }
}

#[test]
fn inner_polytope_misses_are_not_called_infeasible() {
    // With k = 4 a soft finger's inner cone is a tetrahedral cone, which cannot balance some
    // wrenches the round cones can: those must not be reported infeasible, and the bound they
    // still certify must hold.
    let families: Vec<_> = common::families().into_iter().take(1).collect();
    // Seed 7 holds a grasp whose k = 4 inner polytope is not force closure.
    let (grasps, cases) = seeded_reference_cases(7, &families, 10, 4);
    let mut misses = 0;
    run(
        &LpInner::new(settings(4)),
        &grasps,
        &cases,
        |case, sol, set| {
            if sol.status.has_answer() {
                assert!(verify(set, &case.wrench, &sol.contacts).passes(1e-9));
                assert!(sol.sigma.unwrap() >= case.sigma_star * (1.0 - 1e-7));
            } else {
                misses += 1;
                assert_eq!(sol.status, Status::NumericalFailure, "{}", case.magnitude);
                assert!(sol.certificate.is_none());
                if let Some(lo) = sol.lower_bound {
                    assert!(lo <= case.sigma_star * (1.0 + 1e-7));
                }
            }
        },
    );
    eprintln!(
        "{misses} of {} wrenches out of the k = 4 inner polytope",
        cases.len()
    );
    assert!(
        misses > 0,
        "the fixture should exercise unreachable wrenches"
    );
}

#[test]
fn zero_wrench_needs_no_force() {
    let grasp = common::pinch(1.0);
    for magnitude in Magnitude::ALL {
        let mut inner = LpInner::default().prepare(&grasp, magnitude).unwrap();
        let mut outer = LpOuter::default().prepare(&grasp, magnitude).unwrap();
        for sol in [
            inner.solve(&Wrench::zeros()).unwrap(),
            outer.solve(&Wrench::zeros()).unwrap(),
        ] {
            assert!(sol.status.is_solved(), "{magnitude}");
            assert!(sol.sigma.unwrap().abs() < 1e-8);
            assert_eq!(sol.lower_bound, Some(0.0));
        }
    }
}

#[test]
fn both_lps_are_registered_with_their_settings() {
    let grasp = common::pinch(1.0);
    for (name, kind) in [
        ("lp-inner", SolverKind::LpInner),
        ("lp-outer", SolverKind::LpOuter),
    ] {
        assert_eq!(SolverKind::from_str(name).unwrap(), kind);
        assert_eq!(kind.name(), name);
        assert!(SolverKind::ALL.contains(&kind));
        let common = CommonSettings {
            tolerance: Some(1e-9),
            generators: Some(32),
            max_iterations: Some(50),
            epsilon: None,
        };
        let choice = SolverChoice::new(kind, &common).unwrap();
        assert_eq!(choice.kind(), kind);
        let expected = LpSettings {
            generators: 32,
            tolerance: 1e-9,
            max_iterations: 50,
        };
        assert!(
            matches!(choice, SolverChoice::LpInner(s) | SolverChoice::LpOuter(s) if s == expected)
        );
        let mut prepared = choice.prepare(&grasp, Magnitude::NormalSum).unwrap();
        let sol = prepared
            .solve(&Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0))
            .unwrap();
        assert!(sol.status.has_answer());
        let err = SolverChoice::new(
            kind,
            &CommonSettings {
                generators: Some(3),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(matches!(err, SolverError::InvalidSettings(_)), "{err}");
    }
}

//! Iterative ray shooting against the SOCP reference: certified bounds that contain σ*, the
//! requested gap, exact feasibility, infeasibility certificates, degenerate grasps, and warm starts.

mod common;

use grasp_solvers::random::{GraspSampler, Shape, unit_wrench, wrench_directions};
use grasp_solvers::{
    Contact, ForceDistributor, Grasp, Magnitude, PreparedGrasp, RayShooting, RayShootingSettings,
    Socp, SocpSettings, Status, SupportOracle, Wrench, WrenchSet, verify,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn ray_shooting(tolerance: f64) -> RayShooting {
    RayShooting::new(RayShootingSettings {
        tolerance,
        ..Default::default()
    })
}

/// Checks one ray-shooting answer against the reference SOCP answer for the same query.
fn check_against_reference(
    label: &str,
    set: &WrenchSet,
    d: &Wrench,
    sol: &grasp_solvers::Solution,
    reference: &grasp_solvers::Solution,
    tolerance: f64,
) {
    assert_eq!(sol.status, Status::Solved, "{label}");
    let v = verify(set, d, &sol.contacts);
    assert!(v.residual <= 1e-9, "{label}: {v:?}");
    assert!(v.cone_violation <= 1e-12, "{label}: {v:?}");
    let (lo, up) = (sol.lower_bound.unwrap(), sol.upper_bound.unwrap());
    let sigma = sol.sigma.unwrap();
    assert!((v.sigma - sigma).abs() <= 1e-12 * sigma, "{label}");
    assert!(
        up / lo - 1.0 <= tolerance,
        "{label}: gap {} > {tolerance}",
        up / lo - 1.0
    );
    // Both sides certified: ray shooting's upper bound is above the SOCP's dual bound, and its
    // lower bound below the SOCP's σ (which is optimal to the reference tolerance). The slack is
    // rounding: both certificates are evaluated in floating point through 6×6 solves.
    let ref_lo = reference.lower_bound.unwrap();
    let ref_sigma = reference.sigma.unwrap();
    assert!(
        up >= ref_lo * (1.0 - 1e-10),
        "{label}: upper {up} < reference lower {ref_lo}"
    );
    assert!(
        lo <= ref_sigma * (1.0 + 1e-8),
        "{label}: lower {lo} > reference σ {ref_sigma}"
    );
    // σ within the requested gap of σ*.
    let err = (sigma - ref_sigma) / ref_sigma;
    assert!(
        err <= tolerance + 1e-8,
        "{label}: σ {sigma} vs σ* {ref_sigma}"
    );
}

#[test]
fn certified_and_within_gap_on_random_grasps() {
    let families = [("soft", 0.0), ("hard", 1.0), ("mixed", 0.5)];
    let mut iterations = vec![];
    for (f, (name, hard)) in families.into_iter().enumerate() {
        for contacts in [3, 4, 6, 8] {
            let sampler = GraspSampler {
                contacts,
                hard_fraction: hard,
                normal_noise: 0.15,
                shape: if f == 1 {
                    Shape::Box {
                        half_extents: [1.0, 0.6, 0.4],
                    }
                } else {
                    Shape::Sphere { radius: 1.0 }
                },
                ..Default::default()
            };
            let grasp = sampler
                .sample_many(10 * f as u64 + contacts as u64, 1)
                .unwrap()
                .remove(0)
                .grasp;
            let mut rng = ChaCha8Rng::seed_from_u64(contacts as u64);
            let wrenches = wrench_directions(&grasp, 4, &mut rng);
            for magnitude in Magnitude::ALL {
                let mut reference = Socp::new(SocpSettings::reference())
                    .prepare(&grasp, magnitude)
                    .unwrap();
                let refs: Vec<_> = wrenches
                    .iter()
                    .map(|d| reference.solve(d).unwrap())
                    .collect();
                for tolerance in [1e-3, 1e-6, 1e-9] {
                    let mut rs = ray_shooting(tolerance).prepare(&grasp, magnitude).unwrap();
                    for (d, r) in wrenches.iter().zip(&refs) {
                        assert!(r.status.is_solved());
                        let sol = rs.solve(d).unwrap();
                        let label = format!("{name} m={contacts} {magnitude} tol={tolerance:e}");
                        check_against_reference(&label, rs.wrench_set(), d, &sol, r, tolerance);
                        if tolerance == 1e-6 {
                            iterations.push(sol.iterations);
                        }
                    }
                }
            }
        }
    }
    iterations.sort();
    eprintln!(
        "median pivots to 1e-6: {}",
        iterations[iterations.len() / 2]
    );
}

#[test]
fn closed_forms_to_1e9() {
    for unit in [1.0, 1000.0] {
        let grasp = common::pinch(unit);
        for (d, magnitude, expected) in common::closed_form_cases(unit) {
            let mut rs = ray_shooting(1e-9).prepare(&grasp, magnitude).unwrap();
            let sol = rs.solve(&d).unwrap();
            assert_eq!(sol.status, Status::Solved);
            let (lo, up) = (sol.lower_bound.unwrap(), sol.upper_bound.unwrap());
            assert!(
                lo <= expected * (1.0 + 1e-12) && up >= expected * (1.0 - 1e-12),
                "{magnitude}: [{lo}, {up}] ∌ {expected}"
            );
            assert!((sol.sigma.unwrap() - expected).abs() <= 1e-9 * expected);
        }
    }
}

#[test]
fn same_answer_in_millimetres() {
    let sampler = GraspSampler::default();
    let grasp = sampler.sample_many(5, 1).unwrap().remove(0).grasp;
    let mm = Grasp::new(
        grasp
            .contacts()
            .iter()
            .enumerate()
            .map(|(i, c)| {
                Contact::new(
                    i,
                    (c.position() * 1000.0).into(),
                    c.normal().into(),
                    c.mu(),
                    c.mu_spin() * 1000.0,
                )
                .unwrap()
            })
            .collect(),
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for magnitude in Magnitude::ALL {
        let mut a = ray_shooting(1e-9).prepare(&grasp, magnitude).unwrap();
        let mut b = ray_shooting(1e-9).prepare(&mm, magnitude).unwrap();
        for _ in 0..5 {
            let d = unit_wrench(&mut rng);
            let mut d_mm = d;
            for k in 3..6 {
                d_mm[k] *= 1000.0;
            }
            let (sa, sb) = (a.solve(&d).unwrap(), b.solve(&d_mm).unwrap());
            // Both certified within 1e-9 of the same σ*; rounding may change the pivot path.
            assert!((sa.sigma.unwrap() - sb.sigma.unwrap()).abs() <= 2e-9 * sa.sigma.unwrap());
        }
    }
}

fn hard_pinch() -> Grasp {
    Grasp::new(vec![
        Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.0).unwrap(),
        Contact::new(1, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.0).unwrap(),
    ])
    .unwrap()
}

#[test]
fn infeasible_wrench_has_a_checked_certificate() {
    let grasp = hard_pinch();
    let t = grasp.frame().matrix();
    let t_inv_t = t.transpose().try_inverse().unwrap();
    for magnitude in Magnitude::ALL {
        let set = WrenchSet::new(&grasp, magnitude);
        let mut rs = ray_shooting(1e-6).prepare(&grasp, magnitude).unwrap();
        for d in [
            Wrench::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0),
            Wrench::new(0.3, -0.2, 0.1, -2.0, 0.0, 0.0),
        ] {
            let sol = rs.solve(&d).unwrap();
            assert_eq!(sol.status, Status::Infeasible, "{magnitude} {d:?}");
            assert!(sol.contacts.is_empty() && sol.sigma.is_none());
            let u = Wrench::from(sol.certificate.unwrap());
            assert!(u.dot(&d) > 0.0);
            let us = t_inv_t * u;
            assert!(
                set.support_value(&us) <= 1e-9 * us.norm(),
                "{magnitude}: h = {}",
                set.support_value(&us)
            );
        }
        // A feasible wrench of the same non-force-closure grasp is still solved.
        let sol = rs
            .solve(&Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0))
            .unwrap();
        assert_eq!(sol.status, Status::Solved);
        let expected = match magnitude {
            Magnitude::NormalSum => 2.0,
            Magnitude::NormalMax => 1.0,
            Magnitude::WeightedSum => 5f64.sqrt(),
            Magnitude::WeightedMax => 5f64.sqrt() / 2.0,
        };
        assert!((sol.sigma.unwrap() - expected).abs() <= 1e-5 * expected);
    }
}

#[test]
fn symmetric_and_frictionless_grasps_do_not_stall() {
    // Four fingers at ±x, ±y and two at ±z of a unit sphere, axis-aligned wrenches: many support
    // points coincide or are co-planar (the degenerate case qhull needs joggling for).
    let axes = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    for (mu, mu_spin) in [(0.5, 0.05), (0.5, 0.0), (0.0, 0.0)] {
        let contacts = axes
            .iter()
            .enumerate()
            .map(|(i, p)| Contact::new(i, *p, [-p[0], -p[1], -p[2]], mu, mu_spin).unwrap())
            .collect();
        let grasp = Grasp::new(contacts).unwrap();
        for magnitude in Magnitude::ALL {
            let mut rs = ray_shooting(1e-9).prepare(&grasp, magnitude).unwrap();
            let mut reference = Socp::new(SocpSettings::reference())
                .prepare(&grasp, magnitude)
                .unwrap();
            for k in 0..12 {
                let mut d = Wrench::zeros();
                d[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
                let r = reference.solve(&d).unwrap();
                let sol = rs.solve(&d).unwrap();
                let label = format!("μ={mu} μs={mu_spin} {magnitude} axis {k}");
                if r.status == Status::Infeasible {
                    // Frictionless or hard contacts cannot twist or shear: both must agree.
                    assert_eq!(sol.status, Status::Infeasible, "{label}");
                    continue;
                }
                check_against_reference(&label, rs.wrench_set(), &d, &sol, &r, 1e-9);
            }
        }
    }
}

#[test]
fn bounds_improve_monotonically_in_the_trace() {
    let grasp = GraspSampler::default()
        .sample_many(11, 1)
        .unwrap()
        .remove(0)
        .grasp;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for magnitude in Magnitude::ALL {
        let mut rs = RayShooting::new(RayShootingSettings {
            tolerance: 1e-9,
            trace: true,
            ..Default::default()
        })
        .prepare(&grasp, magnitude)
        .unwrap();
        for d in wrench_directions(&grasp, 5, &mut rng) {
            let sol = rs.solve(&d).unwrap();
            let trace = rs.trace();
            assert!(trace.len() > 1);
            let mut previous_upper = f64::INFINITY;
            for w in trace.windows(2) {
                assert!(w[1].lower_bound >= w[0].lower_bound);
                assert!(w[1].iteration >= w[0].iteration);
            }
            for row in trace {
                if let Some(up) = row.upper_bound {
                    // Harris' ratio test may trade a rounding-sized increase for stability.
                    assert!(
                        up <= previous_upper * (1.0 + 1e-10),
                        "{magnitude}: σ_up rose"
                    );
                    assert!(up >= row.lower_bound * (1.0 - 1e-12));
                    previous_upper = up;
                }
            }
            let last = trace.last().unwrap();
            assert!(last.gap.unwrap() <= 1e-9);
            // The reported lower bound is the trace's, lowered to σ when rounding lifts it above
            // (the polished forces balance d to a 1e-14 KKT residual).
            assert!(
                (last.lower_bound - sol.lower_bound.unwrap()).abs() <= 1e-13 * last.lower_bound
            );
        }
    }
}

#[test]
fn warm_starts_follow_a_smooth_trajectory_in_few_pivots() {
    for magnitude in Magnitude::ALL {
        let mut pivots = vec![];
        for seed in 0..3u64 {
            let grasp = GraspSampler::default()
                .sample_many(20 + seed, 1)
                .unwrap()
                .remove(0)
                .grasp;
            let mut warm = RayShooting::new(RayShootingSettings {
                warm_start: true,
                ..Default::default()
            })
            .prepare(&grasp, magnitude)
            .unwrap();
            let mut cold = ray_shooting(1e-6).prepare(&grasp, magnitude).unwrap();
            // A smooth random trajectory: the direction turns by 5e-4 rad per query (0.5 rad/s
            // at a 1 kHz control rate) and its size varies by up to ±20%.
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let a = unit_wrench(&mut rng);
            let b = unit_wrench(&mut rng);
            let b = (b - a * a.dot(&b)).normalize();
            for step in 0..200 {
                let t = step as f64 * 5e-4;
                let scaled = a * t.cos() + b * t.sin();
                let d = grasp
                    .frame()
                    .to_grasp_units(&(scaled * (1.0 + 0.2 * (30.0 * t).sin())));
                let sol = warm.solve(&d).unwrap();
                let reference = cold.solve(&d).unwrap();
                assert_eq!(sol.status, Status::Solved, "{magnitude} step {step}");
                let v = verify(warm.wrench_set(), &d, &sol.contacts);
                assert!(v.passes(1e-9), "{v:?}");
                assert!(sol.upper_bound.unwrap() / sol.lower_bound.unwrap() - 1.0 <= 1e-6);
                // Both certified within 1e-6 of σ*, so within ~2e-6 of each other.
                let gap = (sol.sigma.unwrap() - reference.sigma.unwrap()).abs()
                    / reference.sigma.unwrap();
                assert!(gap <= 2.1e-6, "{magnitude} step {step}: {gap}");
                if step > 0 {
                    pivots.push(sol.iterations);
                }
            }
        }
        pivots.sort();
        let median = pivots[pivots.len() / 2];
        let mean = pivots.iter().sum::<usize>() as f64 / pivots.len() as f64;
        eprintln!(
            "{magnitude}: warm-start pivots per query median {median}, mean {mean:.2}, max {}",
            pivots.last().unwrap()
        );
        assert!(
            median <= 2,
            "{magnitude}: median {median} pivots per warm query"
        );
    }
}

#[test]
fn warm_start_from_an_unrelated_basis_still_converges() {
    let grasp = GraspSampler::default()
        .sample_many(31, 1)
        .unwrap()
        .remove(0)
        .grasp;
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for magnitude in Magnitude::ALL {
        let mut rs = ray_shooting(1e-6).prepare(&grasp, magnitude).unwrap();
        let mut reference = Socp::new(SocpSettings::reference())
            .prepare(&grasp, magnitude)
            .unwrap();
        let first = unit_wrench(&mut rng);
        rs.solve(&first).unwrap();
        let basis = rs.last_basis().unwrap().clone();
        for _ in 0..20 {
            // Opposite and random directions: far outside the basis cone.
            let d = unit_wrench(&mut rng);
            for d in [d, -first] {
                let sol = rs.solve_warm(&d, &basis).unwrap();
                let r = reference.solve(&d).unwrap();
                check_against_reference(
                    &format!("{magnitude} warm"),
                    rs.wrench_set(),
                    &d,
                    &sol,
                    &r,
                    1e-6,
                );
            }
        }
    }
}

#[test]
fn iteration_limit_reports_bounds_so_far() {
    let grasp = GraspSampler::default()
        .sample_many(2, 1)
        .unwrap()
        .remove(0)
        .grasp;
    let mut rs = RayShooting::new(RayShootingSettings {
        tolerance: 1e-12,
        max_iterations: 25,
        // Newton would certify 1e-12 well within 25 iterations: test the simplex's own limit.
        newton_gap: 0.0,
        ..Default::default()
    })
    .prepare(&grasp, Magnitude::NormalMax)
    .unwrap();
    let d = grasp
        .frame()
        .to_grasp_units(&unit_wrench(&mut ChaCha8Rng::seed_from_u64(1)));
    let sol = rs.solve(&d).unwrap();
    assert_eq!(sol.status, Status::IterationLimit);
    // Twenty-five pivots replace every artificial column: both bounds exist, bracket σ*, and the
    // forces behind the upper one are feasible.
    let (lo, up) = (sol.lower_bound.unwrap(), sol.upper_bound.unwrap());
    assert!(0.0 < lo && lo <= up, "{lo} {up}");
    assert!(
        up / lo - 1.0 > 1e-12,
        "the limit was reached before the gap closed"
    );
    assert_eq!(sol.sigma, Some(up));
    let v = verify(rs.wrench_set(), &d, &sol.contacts);
    assert!(v.passes(1e-9), "{v:?}");
    let mut reference = Socp::new(SocpSettings::reference())
        .prepare(&grasp, Magnitude::NormalMax)
        .unwrap();
    let star = reference.solve(&d).unwrap().sigma.unwrap();
    assert!(lo <= star * (1.0 + 1e-8) && star <= up * (1.0 + 1e-8));
    assert!(
        RayShooting::new(RayShootingSettings {
            tolerance: -1.0,
            ..Default::default()
        })
        .prepare(&grasp, Magnitude::NormalMax)
        .is_err()
    );
}

#[test]
fn newton_polish_makes_answers_exact_and_cold_solves_shorter() {
    // With the polish, cold solves take fewer iterations than the simplex alone needs for the
    // requested 1e-9, and many end on the KKT point itself (a certified gap at rounding level).
    // Since the polish cancels its leftover residual with the ±axis answers (docs/method.md
    // §6.6), it stops as soon as its forces certify the requested gap, so not all do: 59% under
    // normal-sum and 49% under normal-max on this draw (before the cancellation: more than half).
    let grasps = GraspSampler::default().sample_many(41, 4).unwrap();
    for magnitude in Magnitude::ALL {
        let (mut exact, mut total) = (0, 0);
        let (mut with, mut without) = (vec![], vec![]);
        for s in &grasps {
            let mut polished = ray_shooting(1e-9).prepare(&s.grasp, magnitude).unwrap();
            let mut plain = RayShooting::new(RayShootingSettings {
                tolerance: 1e-9,
                newton_gap: 0.0,
                ..Default::default()
            })
            .prepare(&s.grasp, magnitude)
            .unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            for d in wrench_directions(&s.grasp, 25, &mut rng) {
                let a = polished.solve(&d).unwrap();
                let b = plain.solve(&d).unwrap();
                assert_eq!(a.status, Status::Solved);
                assert_eq!(b.status, Status::Solved);
                let gap = a.upper_bound.unwrap() / a.lower_bound.unwrap() - 1.0;
                exact += usize::from(gap <= 1e-12);
                total += 1;
                with.push(a.iterations);
                without.push(b.iterations);
                // Both certified within 1e-9 of the same σ*.
                let diff = (a.sigma.unwrap() - b.sigma.unwrap()).abs() / b.sigma.unwrap();
                assert!(diff <= 2e-9, "{magnitude}: {diff}");
            }
        }
        with.sort();
        without.sort();
        let (mw, mo) = (with[with.len() / 2], without[without.len() / 2]);
        eprintln!("{magnitude}: {exact}/{total} exact; median iterations {mw} with, {mo} without");
        assert!(
            3 * exact > total,
            "{magnitude}: only {exact}/{total} polished to rounding"
        );
        assert!(
            mw < mo,
            "{magnitude}: {mw} iterations with the polish, {mo} without"
        );
    }
}

/// Grasps that are not force closure, in the shapes that make phase one hard: contacts on one
/// face, planar and collinear contact sets, a tight cluster far from the frame origin, and
/// frictionless contacts.
fn degenerate_grasp(family: &str, rng: &mut ChaCha8Rng) -> Grasp {
    use rand::RngExt;
    let m = rng.random_range(2..7usize);
    let contacts = (0..m)
        .map(|i| {
            let mut r = || rng.random::<f64>() * 2.0 - 1.0;
            let (p, n, mu, mu_spin) = match family {
                "face" => ([r(), r(), 1.0], [0.0, 0.0, -1.0], 0.5, 0.02),
                "planar" => {
                    let a = r() * std::f64::consts::PI;
                    ([a.cos(), a.sin(), 0.0], [-a.cos(), -a.sin(), 0.0], 0.5, 0.0)
                }
                "collinear" => {
                    let side = if i % 2 == 0 { 1.0 } else { -1.0 };
                    ([r(), 0.0, 0.0], [0.0, side, 0.0], 0.5, 0.0)
                }
                _ => {
                    let v = nalgebra::Vector3::new(r(), r(), r()).normalize();
                    if family == "frictionless" {
                        (v.into(), (-v).into(), 0.0, 0.0)
                    } else {
                        // A cluster of radius 1e-3 around (0, 0, 1): hard fingers.
                        (
                            (v * 1e-3 + nalgebra::Vector3::z()).into(),
                            (-v).into(),
                            0.5,
                            0.0,
                        )
                    }
                }
            };
            Contact::new(i, p, n, mu, mu_spin).unwrap()
        })
        .collect();
    Grasp::new(contacts).unwrap()
}

#[test]
fn infeasible_wrenches_of_degenerate_grasps_are_certified_in_few_pivots() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut pivots = vec![];
    let mut by_family = vec![];
    for family in ["face", "planar", "collinear", "cluster", "frictionless"] {
        let (mut certified, mut proven) = (0, 0);
        for _ in 0..8 {
            let grasp = degenerate_grasp(family, &mut rng);
            for magnitude in Magnitude::ALL {
                let set = WrenchSet::new(&grasp, magnitude);
                let mut rs = ray_shooting(1e-8).prepare(&grasp, magnitude).unwrap();
                let mut socp = Socp::new(SocpSettings::default())
                    .prepare(&grasp, magnitude)
                    .unwrap();
                for _ in 0..4 {
                    let d = grasp.frame().to_grasp_units(&unit_wrench(&mut rng));
                    let ds = set.scale_wrench(&d);
                    let sol = rs.solve(&d).unwrap();
                    // The project's one stated scale, after the round trip through grasp units.
                    let checked = |u: [f64; 6]| {
                        let us = grasp.frame().direction_from_grasp_units(&Wrench::from(u));
                        grasp_solvers::DualBound::of(&set, &us, &ds).proves_infeasible()
                    };
                    let label = format!("{family} {magnitude} m={}", grasp.len());
                    if sol.status == Status::Infeasible {
                        let u = sol.certificate.unwrap();
                        let us = grasp.frame().direction_from_grasp_units(&Wrench::from(u));
                        assert!(
                            checked(u),
                            "{label}: bad certificate h = {:e}, ud = {:e}, it {}",
                            set.support_value(&us),
                            us.dot(&ds),
                            sol.iterations
                        );
                        pivots.push(sol.iterations);
                        certified += 1;
                    } else {
                        assert!(sol.status.is_solved(), "{label}: {}", sol.status);
                        assert!(verify(&set, &d, &sol.contacts).passes(1e-9), "{label}");
                    }
                    // Wherever the SOCP found a certificate that survives the oracle's check,
                    // ray shooting must have certified infeasibility too.
                    let reference = socp.solve(&d).unwrap();
                    if reference.status == Status::Infeasible
                        && reference.certificate.is_some_and(checked)
                    {
                        proven += 1;
                        assert_eq!(sol.status, Status::Infeasible, "{label}");
                    }
                }
            }
        }
        by_family.push((family, certified, proven));
    }
    pivots.sort();
    let (median, p99) = (pivots[pivots.len() / 2], pivots[pivots.len() * 99 / 100]);
    eprintln!(
        "certified infeasible (family, ray shooting, SOCP-proven): {by_family:?}; pivots median \
         {median}, p99 {p99}, max {}",
        pivots.last().unwrap()
    );
    assert!(pivots.len() > 300, "{} infeasible queries", pivots.len());
    assert!(p99 <= 100, "p99 {p99} pivots to a certificate");
}

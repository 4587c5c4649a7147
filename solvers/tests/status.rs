//! What a status promises, held against independent references (issue 19 §1–2): `solved` means σ
//! within the accuracy of σ* (the SOCP at its reference tolerance), from every solver;
//! `approximate` brackets σ*; `relaxed` reports a lower bound, never beside a larger one; every
//! infeasibility certificate has unit length, proves what it claims, and — where it is unique —
//! is the same from every solver, with the closest contact checked by brute force.

mod common;

use grasp_solvers::random::{GraspSampler, Shape};
use grasp_solvers::{
    Contact, ForceDistributor, Grasp, LpInner, LpOuter, Magnitude, PreparedGrasp, RayShooting,
    Socp, SocpSettings, Solution, Status, Wrench, contact_reach, normalize_certificate, verify,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn socp_reference(grasp: &Grasp, magnitude: Magnitude, d: &Wrench) -> f64 {
    let sol = Socp::new(SocpSettings::reference())
        .prepare(grasp, magnitude)
        .unwrap()
        .solve(d)
        .unwrap();
    assert_eq!(sol.status, Status::Solved, "reference {magnitude}");
    sol.sigma.unwrap()
}

/// What each status promises, against σ* from the reference SOCP.
fn check_promise(
    what: &str,
    sol: &Solution,
    star: f64,
    set: &grasp_solvers::WrenchSet,
    d: &Wrench,
) {
    let acc = sol.accuracy.expect("every answer states its accuracy");
    let sigma = sol.sigma;
    // Never a σ below its own certified lower bound (beyond the accuracy: the SOCP's
    // interior-point forces may sit that far outside the cones).
    if let (Some(s), Some(lo)) = (sigma, sol.lower_bound) {
        assert!(s >= lo * (1.0 - acc), "{what}: σ {s} < lower bound {lo}");
    }
    if let Some(lo) = sol.lower_bound {
        assert!(lo <= star * (1.0 + 1e-7), "{what}: lower {lo} > σ* {star}");
    }
    match sol.status {
        Status::Solved => {
            let s = sigma.unwrap();
            // The reference's own accuracy is 1e-10 relative; allow that on top.
            assert!(
                (s - star).abs() <= (acc + 1e-9) * star,
                "{what}: solved with σ {s}, σ* {star}, accuracy {acc}"
            );
            assert!(
                verify(set, d, &sol.contacts).passes(acc.max(1e-9)),
                "{what}"
            );
        }
        Status::Approximate => {
            let (lo, up) = (sol.lower_bound.unwrap(), sol.upper_bound.unwrap());
            assert!(up >= star * (1.0 - 1e-7), "{what}: upper {up} < σ* {star}");
            assert!(
                up / lo - 1.0 > acc,
                "{what}: approximate within its accuracy"
            );
            assert!(
                verify(set, d, &sol.contacts).passes(acc.max(1e-9)),
                "{what}"
            );
        }
        Status::Relaxed => {
            assert_eq!(
                sigma, sol.lower_bound,
                "{what}: a relaxation's σ is its lower bound"
            );
            assert_eq!(sol.upper_bound, None, "{what}");
            let v = verify(set, d, &sol.contacts);
            assert!(v.residual <= 1e-6, "{what}: {v:?}");
            assert!(
                v.cone_violation > acc,
                "{what}: relaxed forces inside the cones {v:?}"
            );
        }
        other => panic!("{what}: {other}"),
    }
}

/// The family of issue 19: generated sphere grasps with large spin friction (μ_s up to 3/4 of the
/// radius), on which the default inner LP used to report `solved` at several times σ*.
fn large_spin_family() -> GraspSampler {
    GraspSampler {
        shape: Shape::Sphere { radius: 1.0 },
        mu_spin: [0.5, 0.75],
        contacts: 3,
        ..GraspSampler::default()
    }
}

#[test]
fn lp_inner_on_large_spin_grasps_is_approximate_not_solved() {
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let mut worst = 1.0f64;
    let mut approximate = 0;
    for sampled in common::grasps(&large_spin_family(), 19, 4) {
        for magnitude in Magnitude::ALL {
            let mut inner = LpInner::default()
                .prepare(&sampled.grasp, magnitude)
                .unwrap();
            for _ in 0..6 {
                let d = grasp_solvers::sampling::unit_wrench(&mut rng);
                let star = socp_reference(&sampled.grasp, magnitude, &d);
                let sol = inner.solve(&d).unwrap();
                let what = format!("lp-inner {magnitude} {:?}", d.as_slice());
                check_promise(&what, &sol, star, inner.wrench_set(), &d);
                worst = worst.max(sol.sigma.unwrap() / star);
                approximate += usize::from(sol.status == Status::Approximate);
            }
        }
    }
    eprintln!("lp-inner worst σ/σ* {worst:.3}, {approximate} approximate");
    // The family does what the issue saw: σ far above σ*, which only `approximate` may report.
    assert!(worst > 1.2, "worst σ/σ* {worst}");
    assert!(approximate > 0);
}

#[test]
fn lp_outer_on_three_finger_normal_max_is_relaxed_never_below_its_bound() {
    let sampler = GraspSampler {
        contacts: 3,
        ..GraspSampler::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut relaxed = 0;
    let mut above = 0;
    for sampled in common::grasps(&sampler, 7, 5) {
        let magnitude = Magnitude::NormalMax;
        let mut outer = LpOuter::default()
            .prepare(&sampled.grasp, magnitude)
            .unwrap();
        for _ in 0..8 {
            let d = grasp_solvers::sampling::unit_wrench(&mut rng);
            let star = socp_reference(&sampled.grasp, magnitude, &d);
            let sol = outer.solve(&d).unwrap();
            check_promise("lp-outer normal-max", &sol, star, outer.wrench_set(), &d);
            relaxed += usize::from(sol.status == Status::Relaxed);
            // The LP's own value is below the certified bound whenever the forces leave the
            // cones: what used to be printed as σ beside a larger lower bound.
            above += usize::from(sol.lower_bound.unwrap() > 1e-9);
        }
    }
    assert!(relaxed > 0, "the fixture should leave the cones");
    assert!(above > 0);
}

#[test]
fn solved_means_within_the_accuracy_from_every_solver() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for (family, sampler) in common::families().into_iter().take(3) {
        for sampled in common::grasps(&sampler, 3, 2) {
            for magnitude in Magnitude::ALL {
                let g = &sampled.grasp;
                let mut solvers: Vec<(&str, Box<dyn PreparedGrasp>)> = vec![
                    (
                        "socp",
                        Box::new(Socp::default().prepare(g, magnitude).unwrap()),
                    ),
                    (
                        "lp-inner",
                        Box::new(LpInner::default().prepare(g, magnitude).unwrap()),
                    ),
                    (
                        "lp-outer",
                        Box::new(LpOuter::default().prepare(g, magnitude).unwrap()),
                    ),
                    (
                        "ray-shooting",
                        Box::new(RayShooting::default().prepare(g, magnitude).unwrap()),
                    ),
                ];
                for _ in 0..3 {
                    let d = grasp_solvers::sampling::unit_wrench(&mut rng);
                    let star = socp_reference(g, magnitude, &d);
                    for (name, s) in &mut solvers {
                        let sol = s.solve(&d).unwrap();
                        let what = format!("{family} {name} {magnitude}");
                        check_promise(&what, &sol, star, s.wrench_set(), &d);
                    }
                }
            }
        }
    }
}

/// Fingers pressing down on an object's top at three points (normals −z), soft, μ = 0.5.
fn pressing_from_above() -> Grasp {
    let c = |i, x: f64, y: f64| Contact::new(i, [x, y, 1.0], [0.0, 0.0, -1.0], 0.5, 0.02).unwrap();
    Grasp::new(vec![c(0, 1.0, 0.0), c(1, -0.5, 0.8), c(2, -0.5, -0.8)]).unwrap()
}

fn infeasible_answers(
    grasp: &Grasp,
    magnitude: Magnitude,
    d: &Wrench,
) -> Vec<(&'static str, Solution)> {
    let mut out = vec![];
    let mut solvers: Vec<(&'static str, Box<dyn PreparedGrasp>)> = vec![
        (
            "socp",
            Box::new(Socp::default().prepare(grasp, magnitude).unwrap()),
        ),
        (
            "lp-inner",
            Box::new(LpInner::default().prepare(grasp, magnitude).unwrap()),
        ),
        (
            "lp-outer",
            Box::new(LpOuter::default().prepare(grasp, magnitude).unwrap()),
        ),
        (
            "ray-shooting",
            Box::new(RayShooting::default().prepare(grasp, magnitude).unwrap()),
        ),
    ];
    for (name, s) in &mut solvers {
        let sol = s.solve(d).unwrap();
        assert_eq!(sol.status, Status::Infeasible, "{name} {magnitude}");
        out.push((*name, sol));
    }
    out
}

/// Brute force of a contact's reach: the largest `uᵀw` over sampled forces of its cone with unit
/// normal force (grasp units), on the cone's boundary and inside it.
fn brute_reach(c: &Contact, u: &[f64; 6]) -> f64 {
    let (n, t1, p) = (c.normal(), c.tangent(), c.position());
    let t2 = n.cross(&t1);
    let mut best = f64::NEG_INFINITY;
    let steps = 720;
    for k in 0..steps {
        let a = 2.0 * std::f64::consts::PI * k as f64 / steps as f64;
        for j in 0..=40 {
            // A boundary point of the soft-finger cone at f1 = 1: a share s of the budget to spin,
            // ‖(f_t/μ, spin/μ_s)‖ = 1.
            let s = if c.mu_spin() > 0.0 {
                j as f64 / 20.0 - 1.0
            } else {
                0.0
            };
            let ft = c.mu() * (1.0 - s * s).sqrt();
            let spin = c.mu_spin() * s;
            let f = n + ft * (a.cos() * t1 + a.sin() * t2);
            let tau = p.cross(&f) + spin * n;
            let w = [f.x, f.y, f.z, tau.x, tau.y, tau.z];
            best = best.max(w.iter().zip(u).map(|(x, y)| x * y).sum());
        }
    }
    best
}

fn check_certificate(what: &str, grasp: &Grasp, sol: &Solution, d: &Wrench) -> [f64; 6] {
    let u = sol.certificate.expect("a certificate");
    let norm = u.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() <= 1e-14, "{what}: ‖u‖ = {norm}");
    let pairing: f64 = u.iter().zip(d.iter()).map(|(a, b)| a * b).sum();
    assert!(pairing > 1e-6, "{what}: uᵀd = {pairing}");
    let closest = sol.closest_contact.expect("closest contact");
    // Every contact's reach by brute force: none pushes along u, and the closest is the largest.
    let reaches: Vec<f64> = grasp
        .contacts()
        .iter()
        .map(|c| brute_reach(c, &u))
        .collect();
    let best = reaches.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // On the scale of a unit-normal-force contact wrench, whose torques are about L times its
    // forces.
    let scale = 1.0 + grasp.frame().length;
    assert!(
        best <= 1e-6 * scale,
        "{what}: a contact reaches {best} along u"
    );
    assert!(
        (closest.reach - best).abs() <= 1e-3 * (1.0 + best.abs()),
        "{what}: closest {closest:?}, brute force {reaches:?}"
    );
    assert!(
        reaches[closest.contact] >= best - 1e-3 * (1.0 + best.abs()),
        "{what}"
    );
    u
}

#[test]
fn a_unique_certificate_is_the_same_from_every_solver() {
    // Hard fingers pinching along x cannot twist about x: the only certificate is ±e_τx.
    for unit in [1.0, 1000.0] {
        let grasp = common::hard_pinch(unit);
        let d = Wrench::new(0.3, -0.2, 0.1, 0.5 * unit, 0.2 * unit, 0.0);
        for magnitude in Magnitude::ALL {
            for (name, sol) in infeasible_answers(&grasp, magnitude, &d) {
                let what = format!("{name} {magnitude} unit {unit}");
                let u = check_certificate(&what, &grasp, &sol, &d);
                let expected = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
                // Solvers are accurate in the scaled frame (torques over L), so in grasp units
                // a force component may be off by L times as much as a torque component.
                for (k, (a, b)) in u.iter().zip(&expected).enumerate() {
                    let tol = if k < 3 { 1e-6 * (1.0 + unit) } else { 1e-6 };
                    assert!((a - b).abs() <= tol, "{what}: u = {u:?}");
                }
            }
        }
    }
}

#[test]
fn fingers_pressing_from_above_cannot_pull_up() {
    let grasp = pressing_from_above();
    // The contacts push the object down (−z); lifting it needs a pull.
    for d in [
        Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
        Wrench::new(0.1, 0.0, 1.0, 0.0, 0.1, 0.0),
    ] {
        for magnitude in Magnitude::ALL {
            for (name, sol) in infeasible_answers(&grasp, magnitude, &d) {
                let what = format!("{name} {magnitude} {:?}", d.as_slice());
                // Not unique: each solver's is checked on its own (ray shooting's and the SOCP's
                // differ, both valid).
                check_certificate(&what, &grasp, &sol, &d);
            }
        }
    }
}

#[test]
fn certificates_are_normalised_and_reach_is_its_formula() {
    let u = [3.0, 0.0, -4.0, 0.0, 0.0, 0.0];
    assert_eq!(
        normalize_certificate(u),
        Some([0.6, 0.0, -0.8, 0.0, 0.0, 0.0])
    );
    let tiny = u.map(|x| x * 1e-300);
    let n = normalize_certificate(tiny).unwrap();
    assert!((n[0] - 0.6).abs() < 1e-15 && (n[2] + 0.8).abs() < 1e-15);
    assert_eq!(normalize_certificate([0.0; 6]), None);
    assert_eq!(
        normalize_certificate([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]),
        None
    );
    // The reach formula against brute force, for directions that some contact can push along.
    let grasp = pressing_from_above();
    let set = grasp_solvers::WrenchSet::new(&grasp, Magnitude::NormalSum);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..20 {
        let u: [f64; 6] = grasp_solvers::sampling::unit_wrench(&mut rng).into();
        for (c, r) in grasp.contacts().iter().zip(contact_reach(&set, &u)) {
            let b = brute_reach(c, &u);
            assert!(
                r >= b - 1e-12 && r <= b + 1e-3 * (1.0 + r.abs()),
                "{r} vs {b}"
            );
        }
    }
}

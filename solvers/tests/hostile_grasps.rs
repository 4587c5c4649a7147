//! Valid force-closure grasps the hierarchy must build (issue 16): a contact listed twice, and
//! the stress families' grasps that ray shooting answers.

use grasp_solvers::{
    CommonSettings, Contact, Grasp, Magnitude, PreparedGrasp, SolverChoice, SolverKind, Wrench,
};

fn pinch_with_duplicate() -> Grasp {
    Grasp::new(vec![
        Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.02).unwrap(),
        Contact::new(1, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.02).unwrap(),
        Contact::new(2, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.02).unwrap(),
    ])
    .unwrap()
}

/// Builds the hierarchy and checks an answer against ray shooting's certified interval.
fn builds_and_answers(grasp: &Grasp, magnitude: Magnitude, what: &str) {
    let common = CommonSettings::default();
    let mut h = SolverChoice::new(SolverKind::Hierarchy, &common)
        .unwrap()
        .prepare(grasp, magnitude)
        .unwrap_or_else(|e| panic!("{what} {magnitude}: {e}"));
    let mut rs = SolverChoice::new(SolverKind::RayShooting, &common)
        .unwrap()
        .prepare(grasp, magnitude)
        .unwrap();
    let w = grasp
        .frame()
        .to_grasp_units(&Wrench::new(0.2, -0.1, 1.0, 0.05, 0.1, -0.02));
    let a = h.solve(&w).unwrap();
    let r = rs.solve(&w).unwrap();
    assert!(
        a.status.is_solved() && r.status.is_solved(),
        "{what} {magnitude}: {a:?} {r:?}"
    );
    let (lo, up) = (r.lower_bound.unwrap(), r.upper_bound.unwrap());
    let s = a.sigma.unwrap();
    assert!(
        s >= lo * (1.0 - 1e-9) && s <= up * (1.0 + 1e-5),
        "{what} {magnitude}: {s} vs [{lo}, {up}]"
    );
}

#[test]
fn a_contact_listed_twice_builds_under_every_magnitude() {
    let g = pinch_with_duplicate();
    for m in Magnitude::ALL {
        builds_and_answers(&g, m, "pinch with a duplicate");
    }
}

#[test]
fn ray_shooting_answers_every_axis_wrench_of_a_grasp_with_a_contact_listed_twice() {
    use grasp_solvers::{ForceDistributor, RayShooting, RayShootingSettings};
    let g = pinch_with_duplicate();
    for m in Magnitude::ALL {
        for tolerance in [1e-6, 1e-9] {
            let mut p = RayShooting::new(RayShootingSettings {
                tolerance,
                ..Default::default()
            })
            .prepare(&g, m)
            .unwrap();
            for k in 0..12 {
                let mut e = Wrench::zeros();
                e[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
                let sol = p.solve(&g.frame().to_grasp_units(&e)).unwrap();
                assert!(
                    sol.status.is_solved(),
                    "{m} tolerance {tolerance} axis {k}: {} after {} iterations",
                    sol.status,
                    sol.iterations
                );
            }
        }
    }
}

//! Every SOCP answer on seeded random grasps passes `verify`, and its σ is the σ of its forces.

mod common;

use grasp_solvers::random::wrench_directions;
use grasp_solvers::{
    ForceDistributor, Magnitude, PreparedGrasp, Socp, SocpSettings, Status, verify,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn socp_answers_verify_on_random_grasps() {
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    let mut cases = 0;
    let mut reduced = 0;
    for (seed, (name, sampler)) in common::families().into_iter().enumerate() {
        for sampled in common::grasps(&sampler, seed as u64, 3) {
            let mut rng = ChaCha8Rng::seed_from_u64(100 + seed as u64);
            let wrenches = wrench_directions(&sampled.grasp, 8, &mut rng);
            for magnitude in Magnitude::ALL {
                let mut socp = Socp::new(SocpSettings::reference())
                    .prepare(&sampled.grasp, magnitude)
                    .unwrap();
                for d in &wrenches {
                    let sol = socp.solve(d).unwrap();
                    // clarabel often stops at "almost solved" for weighted-max at 1e-10: those
                    // answers are held to 1e-7, full solutions to 1e-9.
                    let tol = match sol.status {
                        Status::Solved => 1e-9,
                        Status::ReducedAccuracy => {
                            reduced += 1;
                            1e-7
                        }
                        other => panic!("{name} {magnitude} {d:?}: {other}"),
                    };
                    let sigma = sol.sigma.unwrap();
                    let check = verify(socp.wrench_set(), d, &sol.contacts);
                    assert!(check.residual <= tol, "{name} {magnitude}: {check:?}");
                    assert!(check.cone_violation <= tol, "{name} {magnitude}: {check:?}");
                    let sigma_gap = (check.sigma - sigma).abs() / sigma;
                    assert!(
                        sigma_gap <= tol,
                        "{name} {magnitude}: σ {sigma} vs {}",
                        check.sigma
                    );
                    let lo = sol.lower_bound.expect("dual bound");
                    assert!(
                        lo <= check.sigma * (1.0 + tol),
                        "{name} {magnitude}: {lo} > {sigma}"
                    );
                    assert!(
                        lo >= sigma * (1.0 - 1e-7),
                        "{name} {magnitude}: {lo} ≪ {sigma}"
                    );
                    worst.0 = worst.0.max(check.residual);
                    worst.1 = worst.1.max(check.cone_violation);
                    worst.2 = worst.2.max(sigma_gap);
                    cases += 1;
                }
            }
        }
    }
    eprintln!(
        "{cases} cases ({reduced} reduced accuracy); worst residual, cone violation, σ gap: {worst:?}"
    );
    assert!(
        reduced * 5 <= cases,
        "{reduced} of {cases} at reduced accuracy"
    );
}

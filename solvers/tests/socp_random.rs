//! Every SOCP answer on seeded random grasps keeps the promise of its status: `solved` answers
//! pass `verify` and agree with their own certified lower bound to the stated accuracy
//! (`SocpSettings::accuracy`), `reduced-accuracy` ones are usable forces with both numbers
//! reported, and both sit inside the interval ray shooting certifies independently.

mod common;

use grasp_solvers::random::wrench_directions;
use grasp_solvers::{
    ForceDistributor, Magnitude, PreparedGrasp, RayShooting, RayShootingSettings, Socp,
    SocpSettings, Status, verify,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn socp_answers_keep_their_status_promise_on_random_grasps() {
    let settings = SocpSettings::reference();
    let accuracy = settings.accuracy();
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    let mut cases = 0;
    let mut reduced = 0;
    for (seed, (name, sampler)) in common::families().into_iter().enumerate() {
        for sampled in common::grasps(&sampler, seed as u64, 3) {
            let mut rng = ChaCha8Rng::seed_from_u64(100 + seed as u64);
            let wrenches = wrench_directions(&sampled.grasp, 8, &mut rng);
            for magnitude in Magnitude::ALL {
                let mut socp = Socp::new(settings)
                    .prepare(&sampled.grasp, magnitude)
                    .unwrap();
                let mut rs = RayShooting::new(RayShootingSettings {
                    tolerance: 1e-9,
                    ..Default::default()
                })
                .prepare(&sampled.grasp, magnitude)
                .unwrap();
                for d in &wrenches {
                    let what = format!("{name} {magnitude} {:?}", d.as_slice());
                    let sol = socp.solve(d).unwrap();
                    let tol = match sol.status {
                        Status::Solved => accuracy,
                        Status::Approximate => {
                            reduced += 1;
                            accuracy
                        }
                        Status::ReducedAccuracy => {
                            reduced += 1;
                            1e-6
                        }
                        other => panic!("{what}: {other}"),
                    };
                    let sigma = sol.sigma.unwrap();
                    let check = verify(socp.wrench_set(), d, &sol.contacts);
                    assert!(check.residual <= tol, "{what}: {check:?}");
                    assert!(check.cone_violation <= tol, "{what}: {check:?}");
                    // σ is the σ of the forces returned.
                    let sigma_gap = (check.sigma - sigma).abs() / sigma;
                    assert!(sigma_gap <= 1e-12, "{what}: σ {sigma} vs {}", check.sigma);
                    let lo = sol.lower_bound.expect("dual bound");
                    if sol.status != Status::Approximate {
                        assert_eq!(sol.upper_bound, None, "{what}: interior-point forces");
                    }
                    if sol.status == Status::Solved {
                        assert!(
                            (sigma - lo).abs() <= accuracy * sigma.max(lo),
                            "{what}: solved with σ {sigma} and lower bound {lo}"
                        );
                    }
                    // Against ray shooting's independent certified interval: the lower bound is a
                    // bound, and σ is within the stated accuracy of it.
                    let r = rs.solve(d).unwrap();
                    assert_eq!(
                        r.status,
                        Status::Solved,
                        "{what}: ray shooting {}",
                        r.status
                    );
                    let (rs_lo, rs_up) = (r.lower_bound.unwrap(), r.upper_bound.unwrap());
                    assert!(lo <= rs_up * (1.0 + 1e-9), "{what}: {lo} > {rs_up}");
                    assert!(
                        sigma >= rs_lo * (1.0 - tol) && sigma <= rs_up * (1.0 + tol),
                        "{what}: σ {sigma} outside [{rs_lo}, {rs_up}] by more than {tol:.0e}"
                    );
                    worst.0 = worst.0.max(check.residual);
                    worst.1 = worst.1.max(check.cone_violation);
                    worst.2 = worst.2.max((sigma - lo).abs() / sigma.max(lo));
                    cases += 1;
                }
            }
        }
    }
    eprintln!(
        "{cases} cases ({reduced} reduced accuracy); worst residual, cone violation, σ–lower gap: \
         {worst:?}"
    );
    assert!(
        reduced * 20 <= cases,
        "{reduced} of {cases} at reduced accuracy"
    );
}

/// Regression (issue 11): 95 contacts spread over 2e-7 at 0.1 from the frame origin, wrenches in
/// world coordinates (mostly torque about the contacts: σ* ≈ 1e8). clarabel, handed the scaled
/// wrench as it was (norm ≈ 1e8), stopped "solved" with σ 0.3% above σ* and 0.9% above its own
/// certified lower bound. Its statuses now come from its certificates, on the unit wrench.
#[test]
fn socp_solved_far_from_the_origin_is_certified() {
    use grasp_solvers::stress::{self, Family};
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let case = (0..=8)
        .map(|i| stress::draw(Family::Clustered, i, 4, &mut rng))
        .last()
        .unwrap();
    assert_eq!(case.grasp.len(), 95, "the draw that broke: {}", case.label);
    let settings = SocpSettings::default();
    let mut solved = 0;
    for magnitude in Magnitude::ALL {
        let mut socp = Socp::new(settings).prepare(&case.grasp, magnitude).unwrap();
        let mut rs = RayShooting::new(RayShootingSettings {
            tolerance: 1e-8,
            ..Default::default()
        })
        .prepare(&case.grasp, magnitude)
        .unwrap();
        for w in &case.wrenches {
            let (a, b) = (socp.solve(w).unwrap(), rs.solve(w).unwrap());
            let what = format!(
                "{magnitude} {:?}: {} vs {}",
                w.as_slice(),
                a.status,
                b.status
            );
            assert_eq!(b.status, Status::Solved, "{what}");
            if a.status != Status::Solved {
                continue;
            }
            solved += 1;
            let (sigma, lo) = (a.sigma.unwrap(), a.lower_bound.unwrap());
            let acc = settings.accuracy();
            assert!(
                (sigma - lo).abs() <= acc * sigma,
                "{what}: σ {sigma}, lower {lo}"
            );
            let (rs_lo, rs_up) = (b.lower_bound.unwrap(), b.upper_bound.unwrap());
            assert!(
                sigma >= rs_lo * (1.0 - acc) && sigma <= rs_up * (1.0 + acc),
                "{what}: σ {sigma} outside [{rs_lo}, {rs_up}]"
            );
        }
    }
    eprintln!("{solved} of 16 solved");
}

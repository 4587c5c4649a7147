//! Property tests of the closed-form support oracle against brute force, for every magnitude and
//! for soft, hard and frictionless contacts.
//!
//! For random grasps (not necessarily force closure) and random directions u:
//! * the support point's forces are feasible with σ ≤ 1, produce its wrench (recomputed through
//!   the unscaled contact maps and the frame change), and `uᵀs = h_W(u)`;
//! * no sampled feasible unit force beats `h_W(u)`, and the best sample comes close to it
//!   (brute-force maximization over extreme points of each `K_i`, sampled independently of the
//!   oracle's formulas);
//! * `s` lies on the boundary of W: the SOCP finds σ*(s) = 1.

use grasp_solvers::oracle::{SupportOracle, SupportPoint};
use grasp_solvers::random::{GraspSampler, Shape, unit_wrench};
use grasp_solvers::{
    ForceDistributor, Magnitude, PreparedGrasp, Socp, SocpSettings, Status, WrenchSet, verify,
};
use nalgebra::Vector4;
use proptest::prelude::*;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_set(
    seed: u64,
    contacts: usize,
    hard: f64,
    frictionless: f64,
    magnitude: Magnitude,
) -> WrenchSet {
    let sampler = GraspSampler {
        shape: Shape::Box {
            half_extents: [1.0, 0.7, 0.3],
        },
        contacts,
        mu: [0.1, 1.2],
        mu_spin: [0.005, 0.1],
        hard_fraction: hard,
        frictionless_fraction: frictionless,
        normal_noise: 0.4,
        ..Default::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    WrenchSet::new(&sampler.draw(&mut rng).unwrap(), magnitude)
}

/// An extreme point of one contact's unit force set `K_i`, sampled without the oracle:
/// (3a) the cap f1 = 1 of the cone, (3b) the unit sphere inside the circular cone in
/// x = (f1, f2, f3, μ f4/μ_s) coordinates. Scaled spin.
fn sample_unit_force<R: Rng>(rng: &mut R, mu: f64, mu_spin: f64, normal: bool) -> [f64; 4] {
    let dims = match (mu > 0.0, mu_spin > 0.0) {
        (false, _) => 0,
        (true, false) => 2,
        (true, true) => 3,
    };
    let mut y = [0.0; 3];
    let mut norm = 0.0f64;
    while dims > 0 && norm < 1e-9 {
        for k in 0..dims {
            y[k] = rng.random::<f64>() * 2.0 - 1.0;
        }
        norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
    }
    if dims > 0 {
        y.iter_mut().for_each(|v| *v /= norm);
    }
    if normal {
        // On the cone's cap: sqrt((f2²+f3²)/μ² + f4²/μ_s²) = r ≤ 1, mostly on the rim r = 1.
        let r = if rng.random::<f64>() < 0.8 {
            1.0
        } else {
            rng.random::<f64>()
        };
        [1.0, mu * r * y[0], mu * r * y[1], mu_spin * r * y[2]]
    } else {
        // x = (cos α, sin α · y) with tan α ≤ μ: on the unit sphere within the cone.
        let alpha_max = mu.atan();
        let alpha = if rng.random::<f64>() < 0.5 {
            alpha_max
        } else {
            alpha_max * rng.random::<f64>()
        };
        let (s, c) = alpha.sin_cos();
        let f4 = if mu_spin > 0.0 {
            s * y[2] * mu_spin / mu
        } else {
            0.0
        };
        [c, s * y[0], s * y[1], f4]
    }
}

fn check(
    seed: u64,
    contacts: usize,
    hard: f64,
    frictionless: f64,
    magnitude: Magnitude,
    with_socp: bool,
) {
    let set = random_set(seed, contacts, hard, frictionless, magnitude);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let u = unit_wrench(&mut rng);
    let mut s = SupportPoint::new(set.contact_count());
    set.support(&u, &mut s);
    let h = set.support_value(&u);
    assert!((h - s.value).abs() <= 1e-14 * (1.0 + h));

    // Feasible, σ ≤ 1, and it produces its wrench (through the grasp-unit maps and the frame).
    let forces = set.to_contact_forces(&s.forces);
    let grasp_units: Vec<[f64; 4]> = forces.iter().map(|f| f.components()).collect();
    let wrench = set
        .grasp()
        .frame()
        .to_scaled(&set.grasp().resultant(&grasp_units));
    assert!((wrench - s.wrench).norm() <= 1e-12 * (1.0 + s.wrench.norm()));
    assert!(
        (u.dot(&s.wrench) - h).abs() <= 1e-12 * (1.0 + h),
        "uᵀs = {} vs h = {h}",
        u.dot(&s.wrench)
    );
    let v = verify(
        &set,
        &set.grasp().frame().to_grasp_units(&s.wrench),
        &forces,
    );
    assert!(v.cone_violation <= 1e-12, "{v:?}");
    assert!(v.sigma <= 1.0 + 1e-12, "{v:?}");

    // Brute force over sampled extreme points of each K_i (and 0).
    let normal = magnitude.is_normal();
    let mut per_contact = vec![0.0f64; set.contact_count()];
    for (i, c) in set.contacts().iter().enumerate() {
        let cu = c.map.transpose() * u;
        for _ in 0..3000 {
            let f = sample_unit_force(&mut rng, c.mu, c.mu_spin, normal);
            // Independent check that the sample is a unit force of this contact.
            assert!(c.magnitude(&f, normal) <= 1.0 + 1e-12);
            per_contact[i] = per_contact[i].max(cu.dot(&Vector4::from(f)));
        }
    }
    let brute = if magnitude.is_sum() {
        per_contact.iter().cloned().fold(0.0, f64::max)
    } else {
        per_contact.iter().sum()
    };
    let scale: f64 = set
        .contacts()
        .iter()
        .map(|c| (c.map.transpose() * u).norm())
        .sum();
    assert!(
        brute <= h + 1e-12 * scale,
        "a sample beats the oracle: {brute} > {h}"
    );
    assert!(
        brute >= h - 0.03 * scale,
        "oracle {h} far above every sample {brute}"
    );

    // On the boundary: σ*(s) = 1 exactly, whenever h > 0.
    if with_socp && h > 1e-6 {
        let d = set.grasp().frame().to_grasp_units(&s.wrench);
        let mut socp = Socp::new(SocpSettings::reference())
            .prepare(set.grasp(), magnitude)
            .unwrap();
        let sol = socp.solve(&d).unwrap();
        assert!(
            matches!(
                sol.status,
                Status::Solved | Status::Approximate | Status::ReducedAccuracy
            ),
            "{:?}",
            sol.status
        );
        assert!(
            (sol.sigma.unwrap() - 1.0).abs() <= 1e-6,
            "σ*(s) = {:?}",
            sol.sigma
        );
    }
}

fn magnitude() -> impl Strategy<Value = Magnitude> {
    prop::sample::select(Magnitude::ALL.to_vec())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn oracle_soft_contacts(seed in any::<u64>(), m in 1usize..7, mag in magnitude()) {
        check(seed, m, 0.0, 0.0, mag, true);
    }

    #[test]
    fn oracle_hard_contacts(seed in any::<u64>(), m in 1usize..7, mag in magnitude()) {
        check(seed, m, 1.0, 0.0, mag, true);
    }

    #[test]
    fn oracle_frictionless_and_mixed(seed in any::<u64>(), m in 1usize..8, mag in magnitude()) {
        check(seed, m, 0.3, 0.4, mag, true);
    }

    #[test]
    fn oracle_all_frictionless(seed in any::<u64>(), m in 1usize..5, mag in magnitude()) {
        check(seed, m, 0.0, 1.0, mag, false);
    }
}

#[test]
fn degenerate_directions() {
    // Directions orthogonal to every contact map, or exactly along a normal, hit the 0/0 cases.
    for magnitude in Magnitude::ALL {
        let set = random_set(3, 3, 0.3, 0.3, magnitude);
        let mut s = SupportPoint::new(3);
        set.support(&grasp_solvers::Wrench::zeros(), &mut s);
        assert_eq!(s.value, 0.0);
        assert_eq!(s.wrench, grasp_solvers::Wrench::zeros());
    }
    // A pure force along a contact's own normal, through a contact whose frame is axis-aligned:
    // its tangential and spin duals are exactly 0, so ρ = 0 (3a) and b = 0 (3b) exactly.
    let pinch = grasp_solvers::Grasp::new(vec![
        grasp_solvers::Contact::new(0, [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5, 0.02).unwrap(),
        grasp_solvers::Contact::new(1, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.02).unwrap(),
    ])
    .unwrap();
    let along_normal = grasp_solvers::Wrench::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for magnitude in Magnitude::ALL {
        let set = WrenchSet::new(&pinch, magnitude);
        let c = set.contacts()[0].dual_of(&along_normal);
        assert_eq!(
            c,
            nalgebra::Vector4::new(1.0, 0.0, 0.0, 0.0),
            "ρ = 0 exactly"
        );
        let mut s = SupportPoint::new(2);
        set.support(&along_normal, &mut s);
        // Contact 0 pushes along +x with unit magnitude; contact 1 faces away (h = 0).
        assert_eq!(s.value, 1.0, "{magnitude}");
        assert_eq!(s.forces[0], [1.0, 0.0, 0.0, 0.0], "{magnitude}");
        assert_eq!(s.forces[1], [0.0; 4], "{magnitude}");
    }
}

/// The unclipped rim piece (`curvature_form` with `extend`) against its own finite differences:
/// its gradient is the rim maximizer, its value the support function wherever that is positive and
/// on the rim.
fn check_rim_piece(
    c: &grasp_solvers::oracle::ScaledContact,
    x: &nalgebra::Vector4<f64>,
    normal: bool,
) {
    use grasp_solvers::oracle::CurvatureForm;
    let piece = |y: &nalgebra::Vector4<f64>| match c.curvature_form(y, normal, 1e-9, true) {
        CurvatureForm::Smooth { h, f, alpha, z, .. } => Some((h, f, alpha, z)),
        _ => None,
    };
    let Some((h, f, _, _)) = piece(x) else { return };
    let eps = 1e-6 * x.norm();
    for k in 0..4 {
        let mut e = nalgebra::Vector4::zeros();
        e[k] = eps;
        let (Some((hp, _, _, _)), Some((hm, _, _, _))) = (piece(&(x + e)), piece(&(x - e))) else {
            return;
        };
        let grad = (hp - hm) / (2.0 * eps);
        assert!(
            (grad - f[k]).abs() <= 1e-5 * (1.0 + f[k].abs()),
            "rim piece ∂h/∂c{k}: {grad} vs {}",
            f[k]
        );
    }
    // Never above the support function (it is one of the pieces the support maximizes over).
    assert!(h <= c.support(x, normal).0.max(0.0) + 1e-12 * x.norm());
}

/// Finite differences of the support function confirm the closed-form gradient (the maximizer)
/// and Hessian of `ScaledContact::curvature`, in every smooth region.
fn check_curvature(seed: u64, hard: f64, frictionless: f64, magnitude: Magnitude) {
    use grasp_solvers::oracle::Curvature;
    use nalgebra::Vector4;
    let set = random_set(seed, 3, hard, frictionless, magnitude);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xc0ffee);
    let normal = magnitude.is_normal();
    let mut smooth = 0;
    for c in set.contacts() {
        for _ in 0..20 {
            let u = unit_wrench(&mut rng);
            let x = c.dual_of(&u);
            let Curvature::Smooth { h, f, hess } = c.curvature(&x, normal, 1e-6) else {
                check_rim_piece(c, &x, normal);
                continue;
            };
            smooth += 1;
            let eps = 1e-6 * x.norm();
            for k in 0..4 {
                let mut e = Vector4::zeros();
                e[k] = eps;
                let (hp, fp) = c.support(&(x + e), normal);
                let (hm, fm) = c.support(&(x - e), normal);
                let grad = (hp - hm) / (2.0 * eps);
                assert!(
                    (grad - f[k]).abs() <= 1e-5 * (1.0 + f[k].abs()),
                    "∂h/∂c{k}: {grad} vs {}",
                    f[k]
                );
                for j in 0..4 {
                    let fd = (fp[j] - fm[j]) / (2.0 * eps);
                    let scale = 1.0 + hess.amax();
                    assert!(
                        (fd - hess[(j, k)]).abs() <= 1e-4 * scale,
                        "∂²h/∂c{j}∂c{k}: {fd} vs {}",
                        hess[(j, k)]
                    );
                }
            }
            assert!((h - c.support(&x, normal).0).abs() <= 1e-15 * (1.0 + h));
        }
    }
    assert!(smooth > 0 || frictionless == 1.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn curvature_matches_finite_differences(seed in any::<u64>(), mag in magnitude(), hard in 0.0f64..1.0, frictionless in 0.0f64..0.5) {
        check_curvature(seed, hard, frictionless, mag);
    }
}

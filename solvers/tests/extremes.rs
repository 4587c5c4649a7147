//! Extreme but valid input, at both ends of every accepted range, and input just outside them
//! (issue 16).
//!
//! * The oracle against brute-force maximization over sampled unit forces, with μ, μ_s/L and the
//!   grasp's length unit at the ends of `MU_RANGE`, `MU_SPIN_RANGE`, `COORDINATE_LIMIT` /
//!   `MIN_SIZE`, under all four magnitudes.
//! * Every registered method at those extremes and at wrench scales from the smallest subnormal
//!   to near `f64::MAX`: no `solved` with a non-finite σ or bound, every solved answer verified
//!   from its forces, and its σ inside ray shooting's certified interval (the independent
//!   reference) on the method's side (lp-inner from above, lp-outer from below).
//! * Values just outside the ranges rejected with one-line errors naming the field.

use grasp_solvers::model::{COORDINATE_LIMIT, MIN_SIZE, MU_RANGE, MU_SPIN_RANGE};
use grasp_solvers::oracle::{SupportOracle, SupportPoint};
use grasp_solvers::random::unit_wrench;
use grasp_solvers::{
    CommonSettings, Contact, Grasp, Magnitude, PreparedGrasp, SolverChoice, SolverKind, Status,
    Wrench, WrenchSet, verify,
};
use nalgebra::Vector4;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Four fingers on an equator plus one on the pole (force closure for any μ > 0 with spin), with
/// positions in units of `unit`, friction `mu` and torsional friction `mu_spin_ratio · L`.
fn grasp(mu: f64, mu_spin_ratio: f64, unit: f64) -> Grasp {
    let length = build(mu, 0.0, unit).frame().length;
    build(mu, mu_spin_ratio * length, unit)
}

fn build(mu: f64, mu_spin: f64, unit: f64) -> Grasp {
    let points = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    Grasp::new(
        points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let normal = [-p[0] + 0.1, -p[1], -p[2] + 0.05];
                Contact::new(i, p.map(|x| x * unit), normal, mu, mu_spin).unwrap()
            })
            .collect(),
    )
    .unwrap()
}

/// The extremes: (μ, μ_s/L, unit).
fn extremes() -> Vec<(f64, f64, f64)> {
    let (mu_lo, mu_hi) = (*MU_RANGE.start(), *MU_RANGE.end());
    let (sp_lo, sp_hi) = (*MU_SPIN_RANGE.start(), *MU_SPIN_RANGE.end());
    // The unit within the coordinate limit (the grasp spans ±unit) and above the smallest size.
    let (unit_lo, unit_hi) = (MIN_SIZE, COORDINATE_LIMIT);
    vec![
        (mu_lo, 0.02, 1.0),
        (mu_hi, 0.02, 1.0),
        (0.5, sp_lo, 1.0),
        (0.5, sp_hi, 1.0),
        (mu_lo, sp_hi, 1.0),
        (mu_hi, sp_lo, 1.0),
        (0.5, 0.0, 1.0),
        (mu_hi, 0.0, 1.0),
        (0.5, 0.02, unit_lo),
        (0.5, 0.02, unit_hi),
        (mu_hi, sp_hi, unit_hi),
        (mu_lo, sp_lo, unit_lo),
    ]
}

/// An extreme point of `K_i` sampled without the oracle's formulas (as in `tests/oracle.rs`).
fn sample_unit_force<R: Rng>(rng: &mut R, mu: f64, mu_spin: f64, normal: bool) -> [f64; 4] {
    let dims = match (mu > 0.0, mu_spin > 0.0) {
        (false, _) => 0,
        (true, false) => 2,
        (true, true) => 3,
    };
    let mut y = [0.0; 3];
    let mut norm = 0.0f64;
    while dims > 0 && norm < 1e-9 {
        for v in y.iter_mut().take(dims) {
            *v = rng.random::<f64>() * 2.0 - 1.0;
        }
        norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
    }
    if dims > 0 {
        y.iter_mut().for_each(|v| *v /= norm);
    }
    if normal {
        [1.0, mu * y[0], mu * y[1], mu_spin * y[2]]
    } else {
        let alpha = if rng.random::<f64>() < 0.5 {
            mu.atan()
        } else {
            mu.atan() * rng.random::<f64>()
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

#[test]
fn oracle_matches_brute_force_at_the_ends_of_every_accepted_range() {
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    for (mu, ratio, unit) in extremes() {
        let g = grasp(mu, ratio, unit);
        for magnitude in Magnitude::ALL {
            let set = WrenchSet::new(&g, magnitude);
            let normal = magnitude.is_normal();
            for _ in 0..8 {
                let u = unit_wrench(&mut rng);
                let mut s = SupportPoint::new(set.contact_count());
                set.support(&u, &mut s);
                let h = set.support_value(&u);
                let case = format!("μ={mu:e} μs/L={ratio:e} unit={unit:e} {magnitude}: h={h}");
                assert!(h.is_finite() && h >= 0.0, "{case}");
                // The maximizer produces its value and is a unit force of every contact.
                assert!((u.dot(&s.wrench) - h).abs() <= 1e-12 * h.max(1.0), "{case}");
                let v = verify(
                    &set,
                    &g.frame().to_grasp_units(&s.wrench),
                    &set.to_contact_forces(&s.forces),
                );
                assert!(
                    v.cone_violation <= 1e-12 && v.sigma <= 1.0 + 1e-12,
                    "{case} {v:?}"
                );
                // Brute force over sampled extreme points of each K_i.
                let per_contact: Vec<(f64, f64)> = set
                    .contacts()
                    .iter()
                    .map(|c| {
                        let cu = c.map.transpose() * u;
                        let best = (0..4000)
                            .map(|_| {
                                cu.dot(&Vector4::from(sample_unit_force(
                                    &mut rng, c.mu, c.mu_spin, normal,
                                )))
                            })
                            .fold(0.0, f64::max);
                        // The scale of this contact's support value: |c1| + μ‖(c2, c3)‖ + μ_s|c4|.
                        let scale =
                            cu[0].abs() + c.mu * cu[1].hypot(cu[2]) + c.mu_spin * cu[3].abs();
                        (best, scale)
                    })
                    .collect();
                let (brute, scale) = if magnitude.is_sum() {
                    per_contact
                        .iter()
                        .fold((0.0, 0.0), |a: (f64, f64), b| (a.0.max(b.0), a.1.max(b.1)))
                } else {
                    per_contact
                        .iter()
                        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
                };
                assert!(
                    brute <= h + 1e-12 * scale,
                    "{case}: a sample beats the oracle: {brute}"
                );
                assert!(
                    brute >= h - 0.03 * scale,
                    "{case}: oracle far above every sample {brute}"
                );
            }
        }
    }
}

/// Wrench scales across the accepted range (`WRENCH_RANGE`: 1e-280 … 1e280 in scaled
/// coordinates), including those whose squared norm underflows or overflows.
const SCALES: [f64; 7] = [1e-270, 1e-200, 1e-163, 1.0, 1e155, 1e250, 1e270];

#[test]
fn every_method_answers_extreme_grasps_and_wrench_scales_or_says_it_cannot() {
    let mut rng = ChaCha8Rng::seed_from_u64(1616);
    let common = CommonSettings::default();
    for (mu, ratio, unit) in extremes() {
        let g = grasp(mu, ratio, unit);
        for magnitude in Magnitude::ALL {
            let mut methods: Vec<(SolverKind, Box<dyn PreparedGrasp + Send>)> = SolverKind::ALL
                .iter()
                .map(|&k| {
                    let p = SolverChoice::new(k, &common)
                        .unwrap()
                        .prepare(&g, magnitude);
                    let case = format!(
                        "μ={mu:e} μs/L={ratio:e} unit={unit:e} {magnitude} {}",
                        k.name()
                    );
                    (k, p.unwrap_or_else(|e| panic!("{case}: {e}")))
                })
                .collect();
            let direction = unit_wrench(&mut rng);
            // A wrench in grasp units: torques in units of `unit`.
            let base = Wrench::new(
                direction[0],
                direction[1],
                direction[2],
                direction[3] * unit,
                direction[4] * unit,
                direction[5] * unit,
            );
            for scale in SCALES {
                let w = base * scale;
                if w.iter().all(|x| *x == 0.0) || w.iter().any(|x| !x.is_finite()) {
                    continue;
                }
                let case =
                    format!("μ={mu:e} μs/L={ratio:e} unit={unit:e} {magnitude} scale={scale:e}");
                // Ray shooting is the reference: its certified interval.
                let rs = methods
                    .iter_mut()
                    .find(|(k, _)| *k == SolverKind::RayShooting)
                    .unwrap()
                    .1
                    .solve(&w);
                let rs = match rs {
                    Ok(rs) => rs,
                    Err(e) => {
                        // Only a wrench whose forces leave the normal range of f64 in grasp
                        // units (spin moments are L times the scaled ones) may be refused, with
                        // a one-line error, by every method alike.
                        let text = e.to_string();
                        assert!(
                            !text.contains('\n') && text.contains("out of range"),
                            "{case}: {text}"
                        );
                        let reach = [scale, scale * unit, scale / unit];
                        assert!(
                            reach.iter().any(|x| !(1e-250..=1e250).contains(x)),
                            "{case}: {text}"
                        );
                        for (kind, p) in methods.iter_mut() {
                            assert_eq!(p.solve(&w).unwrap_err(), e, "{case} {}", kind.name());
                        }
                        continue;
                    }
                };
                assert_eq!(rs.status, Status::Solved, "{case} ray shooting: {rs:?}");
                let (lo, up) = (rs.lower_bound.unwrap(), rs.upper_bound.unwrap());
                assert!(
                    lo.is_finite() && up.is_finite() && lo > 0.0 && lo <= up,
                    "{case}: [{lo:e}, {up:e}]"
                );
                for (kind, p) in methods.iter_mut() {
                    let s = p.solve(&w).unwrap();
                    let who = format!("{case} {}", kind.name());
                    for x in [s.sigma, s.lower_bound, s.upper_bound]
                        .into_iter()
                        .flatten()
                    {
                        assert!(x.is_finite(), "{who}: non-finite number in {s:?}");
                    }
                    if !s.status.is_solved() {
                        assert!(
                            *kind != SolverKind::Hierarchy,
                            "{who}: the hierarchy must answer what ray shooting answers: {s:?}"
                        );
                        continue;
                    }
                    let v = verify(p.wrench_set(), &w, &s.contacts);
                    let sigma = s.sigma.unwrap();
                    // σ relative to the wrench scale, so that the interval check reads the same.
                    let slack = 1e-6 * up;
                    match kind {
                        SolverKind::LpOuter => assert!(
                            sigma <= up + slack,
                            "{who}: σ {sigma:e} above [{lo:e}, {up:e}]"
                        ),
                        SolverKind::LpInner => {
                            assert!(v.passes(1e-6), "{who}: {v:?}");
                            assert!(
                                sigma >= lo - slack,
                                "{who}: σ {sigma:e} below [{lo:e}, {up:e}]"
                            )
                        }
                        _ => {
                            assert!(v.passes(1e-6), "{who}: {v:?}");
                            assert!(
                                sigma >= lo - slack && sigma <= up + 1e-4 * up,
                                "{who}: σ {sigma:e} outside [{lo:e}, {up:e}]"
                            );
                        }
                    }
                    // What verify recomputes from the forces is the σ reported (lp-outer's forces
                    // are a relaxation's: its σ is the relaxation's).
                    if *kind != SolverKind::LpOuter {
                        assert!(
                            (v.sigma - sigma).abs() <= 1e-6 * sigma,
                            "{who}: {v:?} vs {sigma:e}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn values_just_outside_the_accepted_ranges_are_rejected_naming_the_field() {
    let reject = |mu: f64, mu_spin: f64, unit: f64| -> String {
        let contacts: Result<Vec<Contact>, _> = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]
            .iter()
            .enumerate()
            .map(|(i, p)| Contact::new(i, p.map(|x| x * unit), p.map(|x| -x), mu, mu_spin))
            .collect();
        let e = contacts.and_then(Grasp::new).expect_err("must be rejected");
        let text = e.to_string();
        assert!(!text.contains('\n'), "{text}");
        text
    };
    assert!(reject(1.34e154, 0.0, 1.0).contains(".mu ="));
    assert!(reject(MU_RANGE.end() * 1.01, 0.0, 1.0).contains(".mu ="));
    assert!(reject(MU_RANGE.start() * 0.99, 0.0, 1.0).contains(".mu ="));
    assert!(reject(0.5, MU_SPIN_RANGE.end() * 1.01, 1.0).contains(".mu_spin ="));
    assert!(reject(0.5, MU_SPIN_RANGE.start() * 0.99, 1.0).contains(".mu_spin ="));
    assert!(reject(0.5, 0.0, COORDINATE_LIMIT * 1.01).contains(".position ="));
    assert!(reject(0.5, 0.0, MIN_SIZE * 0.5).contains("size"));
    // Just inside: accepted.
    for (mu, mu_spin, unit) in [
        (*MU_RANGE.end(), 0.0, 1.0),
        (0.5, *MU_SPIN_RANGE.start(), 1.0),
    ] {
        let contacts: Vec<Contact> = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]
            .iter()
            .enumerate()
            .map(|(i, p)| Contact::new(i, p.map(|x| x * unit), p.map(|x| -x), mu, mu_spin).unwrap())
            .collect();
        Grasp::new(contacts).unwrap();
    }
}

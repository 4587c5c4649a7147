//! The polytope hierarchy against independent references: the SOCP optimum at tolerance 1e-10
//! (its bounds contain σ*, its own answer is within its certified gap, refined answers within 1e-6),
//! `verify` on every answer, a brute-force scan of every leaf for every locator, the hull's
//! invariants after every insertion of a build (random and symmetric grasps), grasps that are not
//! force closure (a cone, or no interior) against the SOCP, saved files that are truncated, corrupt, of another version
//! or of another grasp, trajectories and budgets.

mod common;

use std::sync::Arc;

use grasp_solvers::hierarchy::store::{MAGIC, StoreError, VERSION};
use grasp_solvers::hierarchy::{
    BuildStop, HierarchySettings, Locator, QueryWorkspace, build, build_observed,
};
use grasp_solvers::random::{GraspSampler, wrench_directions};
use grasp_solvers::{
    Contact, ForceDistributor, Grasp, Hierarchy, HierarchyMethod, HierarchyPrepared, Magnitude,
    PreparedGrasp, Socp, SocpSettings, Solution, SolverError, Status, Wrench, verify,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Hull invariant tolerance during builds (gauge units): the hull's convexity tolerance plus room
/// for the conditioning of thin facets.
const INVARIANT: f64 = 1e-7;

/// Four soft (or hard) fingers on the equator of the unit sphere, pushing inward.
fn equator(mu_spin: f64) -> Grasp {
    Grasp::new(
        (0..4)
            .map(|i| {
                let a = i as f64 * std::f64::consts::FRAC_PI_2;
                let p = [a.cos(), a.sin(), 0.0];
                Contact::new(i, p, [-p[0], -p[1], 0.0], 0.5, mu_spin).unwrap()
            })
            .collect(),
    )
    .unwrap()
}

/// Labelled grasps: random ones of 3 to 8 contacts (soft, hard, mixed, frictionless mixes) and the
/// symmetric ones.
fn grasps() -> Vec<(String, Grasp)> {
    let mut out = vec![
        ("equator soft".to_string(), equator(0.02)),
        ("equator hard".to_string(), equator(0.0)),
        ("antipodal pinch".to_string(), common::pinch(1.0)),
    ];
    for (name, sampler) in common::families() {
        for (g, s) in common::grasps(&sampler, 31, 1).into_iter().enumerate() {
            out.push((format!("{name} #{g}"), s.grasp));
        }
    }
    for contacts in [3, 8] {
        let s = GraspSampler {
            contacts,
            hard_fraction: 0.5,
            ..Default::default()
        }
        .sample_many(40 + contacts as u64, 1)
        .unwrap()
        .remove(0);
        out.push((format!("mixed {contacts} contacts"), s.grasp));
    }
    out
}

fn settings(epsilon: f64, tolerance: f64) -> HierarchySettings {
    HierarchySettings {
        epsilon: Some(epsilon),
        tolerance,
        ..Default::default()
    }
}

#[test]
fn hull_invariants_hold_after_every_insertion_of_a_build() {
    let mut checked = 0;
    for (label, grasp) in grasps().into_iter().take(5) {
        for magnitude in Magnitude::ALL {
            let mut violation = None;
            let mut insertions = 0;
            let h = build_observed(&grasp, magnitude, &settings(0.6, 1e-6), &mut |hull| {
                insertions += 1;
                if violation.is_none()
                    && let Err(v) = hull.check(INVARIANT)
                {
                    violation = Some(format!("after {} insertions: {v}", hull.insertions().len()));
                }
            })
            .unwrap_or_else(|e| panic!("{label} {magnitude}: {e}"));
            assert_eq!(violation, None, "{label} {magnitude}");
            assert_eq!(insertions, h.report().insertions + 1, "{label} {magnitude}");
            assert_eq!(h.report().refused, 0, "{label} {magnitude}: refusals");
            checked += insertions;
        }
    }
    assert!(checked > 200, "{checked} hulls checked");
}

#[test]
fn every_locator_finds_the_leaf_of_a_brute_force_scan() {
    let mut queries = 0;
    for (label, grasp) in grasps() {
        for magnitude in [Magnitude::NormalSum, Magnitude::NormalMax] {
            let h = build(&grasp, magnitude, &settings(0.4, 1e-6)).unwrap();
            let set = h.wrench_set();
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            for w in wrench_directions(&grasp, 60, &mut rng) {
                let d: [f64; 6] = set.scale_wrench(&w).into();
                let gauge = |leaf: u32| {
                    let u = &h.leaf_normals()[leaf as usize];
                    (0..6).map(|k| u[k] * d[k]).sum::<f64>()
                };
                // Brute force, independently of the library's scan.
                let best = (0..h.leaf_count() as u32)
                    .map(gauge)
                    .fold(f64::NEG_INFINITY, f64::max);
                for locator in Locator::ALL {
                    let loc = h
                        .locate(&d, locator, None)
                        .unwrap_or_else(|| panic!("{label} {magnitude} {locator}: not located"));
                    let g = gauge(loc.leaf);
                    assert!(
                        (g - best).abs() <= 1e-9 * best,
                        "{label} {magnitude} {locator}: uᵀd {g} vs best {best}"
                    );
                    assert!(loc.weights.iter().all(|&x| x >= -1e-12 * g));
                }
                queries += 1;
            }
        }
    }
    assert!(queries >= 1000, "{queries}");
}

/// Every answer passes `verify`, its bounds contain σ*, the hierarchy's own answer (tolerance
/// above every facet gap) is within its located gap, and a refined answer is within 1e-6.
#[test]
fn answers_are_certified_and_contain_the_socp_optimum() {
    let mut own = 0;
    let mut refined = 0;
    for (label, grasp) in grasps() {
        for magnitude in Magnitude::ALL {
            let hierarchy = Arc::new(build(&grasp, magnitude, &settings(0.4, 1e-6)).unwrap());
            let mut lookup =
                HierarchyPrepared::new(hierarchy.clone(), settings(0.4, 10.0)).unwrap();
            let mut fine = HierarchyPrepared::new(hierarchy.clone(), settings(0.4, 1e-6)).unwrap();
            let mut reference = Socp::new(SocpSettings::reference())
                .prepare(&grasp, magnitude)
                .unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(6);
            for w in wrench_directions(&grasp, 12, &mut rng) {
                let what = format!("{label} {magnitude} {:?}", w.as_slice());
                let r = reference.solve(&w).unwrap();
                assert!(r.status.is_solved(), "{what}: reference {}", r.status);
                let star = r.sigma.unwrap();
                for (prepared, tolerance) in [(&mut lookup, None), (&mut fine, Some(1e-6))] {
                    let s = prepared.solve(&w).unwrap();
                    assert_eq!(s.status, Status::Solved, "{what}");
                    let v = verify(prepared.wrench_set(), &w, &s.contacts);
                    assert!(v.passes(1e-9), "{what}: {v:?}");
                    let (lo, up, sigma) = (
                        s.lower_bound.unwrap(),
                        s.upper_bound.unwrap(),
                        s.sigma.unwrap(),
                    );
                    assert!((v.sigma - sigma).abs() <= 1e-9 * sigma, "{what}");
                    assert!(lo <= star * (1.0 + 1e-8), "{what}: lower {lo} > σ* {star}");
                    assert!(up >= star * (1.0 - 1e-8), "{what}: upper {up} < σ* {star}");
                    let err = sigma / star - 1.0;
                    match tolerance {
                        None => {
                            let gap = s.located_gap.unwrap();
                            assert!(err <= gap + 1e-8, "{what}: error {err} > gap {gap}");
                            assert!(s.relative_gap().unwrap() <= gap + 1e-12, "{what}");
                            own += 1;
                        }
                        Some(t) => {
                            assert!(err.abs() <= t + 1e-8, "{what}: error {err:e}");
                            assert!(s.relative_gap().unwrap() <= t, "{what}");
                            refined += 1;
                        }
                    }
                }
            }
        }
    }
    assert!(own >= 400 && refined >= 400, "{own} {refined}");
}

/// Four contacts on one face of a box, pushing into it (not force closure, full-dimensional `W`).
fn box_face() -> Grasp {
    Grasp::new(
        (0..4)
            .map(|i| {
                let a = i as f64 * 1.7;
                Contact::new(i, [a.cos(), a.sin(), 1.0], [0.0, 0.0, -1.0], 0.5, 0.02).unwrap()
            })
            .collect(),
    )
    .unwrap()
}

#[test]
fn grasps_that_are_not_force_closure_are_answered_and_certified() {
    use grasp_solvers::DualBound;
    // A cone hierarchy (the box face, grasps held from below) and a set without interior (hard
    // fingers on one line: the engine), against the SOCP at 1e-10: every feasible wrench answered
    // to the certified tolerance, every infeasible one certified by a direction the oracle
    // re-checks, and a saved file answering the same.
    let held = common::non_closure_families()
        .into_iter()
        .flat_map(|(_, sampler)| common::grasps(&sampler, 41, 2))
        .map(|s| s.grasp);
    let grasps: Vec<Grasp> = [box_face(), common::hard_pinch(1.0)]
        .into_iter()
        .chain(held)
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    let (mut solved, mut infeasible, mut shapes) = (0, 0, std::collections::BTreeSet::new());
    let mut misses = 0;
    for grasp in &grasps {
        let mut wrenches = wrench_directions(grasp, 12, &mut rng);
        wrenches.extend(common::feasible_wrenches(grasp, 12, &mut rng));
        for magnitude in Magnitude::ALL {
            let settings = HierarchySettings {
                epsilon: Some(0.5),
                ..Default::default()
            };
            let h = Arc::new(build(grasp, magnitude, &settings).unwrap());
            // (A planar draw of hard fingers can be force closure: any shape is fine here.)
            shapes.insert(h.shape().name());
            let loaded = Hierarchy::from_bytes(&h.to_bytes(), grasp, magnitude).unwrap();
            assert_eq!(loaded.shape(), h.shape());
            let mut prepared = HierarchyPrepared::new(Arc::clone(&h), settings).unwrap();
            let mut reloaded = HierarchyPrepared::new(Arc::new(loaded), settings).unwrap();
            let mut reference = Socp::new(SocpSettings::reference())
                .prepare(grasp, magnitude)
                .unwrap();
            let set = grasp_solvers::WrenchSet::new(grasp, magnitude);
            for w in &wrenches {
                let what = format!("{magnitude} {:?}", w.as_slice());
                let r = reference.solve(w).unwrap();
                let sol = prepared.solve(w).unwrap();
                assert_eq!(reloaded.solve(w).unwrap().status, sol.status, "{what}");
                match sol.status {
                    Status::Solved => {
                        solved += 1;
                        let (sigma, star) = (sol.sigma.unwrap(), r.sigma.unwrap());
                        // The reference may be `approximate` (its bounds further apart than
                        // 100·1e-10): its σ is still σ* to far better than the 2e-6 asked here.
                        assert!(r.status.has_answer(), "{what}: reference {}", r.status);
                        assert!(
                            (sigma - star).abs() <= 2e-6 * star,
                            "{what}: {sigma} vs {star}"
                        );
                        let v = verify(&set, w, &sol.contacts);
                        assert!(v.passes(1e-8), "{what}: {v:?}");
                        assert!(sol.relative_gap().unwrap() <= 1e-6, "{what}");
                    }
                    Status::Infeasible => {
                        infeasible += 1;
                        assert!(
                            !r.status.is_solved(),
                            "{what}: reference solved {:?}",
                            r.sigma
                        );
                        let u = Wrench::from(sol.certificate.unwrap());
                        let u = grasp.frame().direction_from_grasp_units(&u);
                        let d = set.scale_wrench(w);
                        assert!(DualBound::of(&set, &u, &d).proves_infeasible(), "{what}");
                    }
                    // The engine may end without a claim (as ray shooting does): no forces, no
                    // certificate, and rarely.
                    _ => {
                        misses += 1;
                        assert!(
                            sol.certificate.is_none() && sol.upper_bound.is_none(),
                            "{what}"
                        );
                    }
                }
            }
        }
    }
    assert!(
        solved >= 200 && infeasible >= 100 && misses * 50 <= solved + infeasible,
        "{solved} solved, {infeasible} infeasible, {misses} without a claim"
    );
    assert!(
        shapes.contains("cone") && shapes.contains("engine"),
        "{shapes:?}"
    );
}

#[test]
fn budgets_stop_the_build_and_answers_stay_certified() {
    let grasp = equator(0.02);
    let tight = HierarchySettings {
        epsilon: Some(0.01),
        max_facets: 500,
        ..Default::default()
    };
    let h = build(&grasp, Magnitude::NormalMax, &tight).unwrap();
    assert_eq!(h.report().stop, BuildStop::Facets);
    assert!(h.report().worst_gap > 0.01);
    let memory = HierarchySettings {
        epsilon: Some(0.01),
        max_memory_bytes: 1 << 20,
        ..Default::default()
    };
    let h = build(&grasp, Magnitude::NormalMax, &memory).unwrap();
    assert_eq!(h.report().stop, BuildStop::Memory);
    assert!(h.memory_bytes() <= 2 << 20, "{}", h.memory_bytes());
    let mut p = HierarchyPrepared::new(Arc::new(h), settings(0.01, 1e-6)).unwrap();
    let mut reference = Socp::new(SocpSettings::reference())
        .prepare(&grasp, Magnitude::NormalMax)
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for w in wrench_directions(&grasp, 20, &mut rng) {
        let s = p.solve(&w).unwrap();
        let star = reference.solve(&w).unwrap().sigma.unwrap();
        assert!((s.sigma.unwrap() / star - 1.0).abs() <= 1e-6 + 1e-8);
    }
}

#[test]
fn the_build_trace_records_every_insertion() {
    let s = HierarchySettings {
        epsilon: Some(0.3),
        trace_build: true,
        probes: 64,
        ..Default::default()
    };
    let h = build(&common::pinch(1.0), Magnitude::NormalSum, &s).unwrap();
    let trace = &h.report().trace;
    assert_eq!(
        trace.len(),
        h.report().insertions + h.report().refused + h.report().skipped
    );
    for pair in trace.windows(2) {
        assert!(pair[1].insertions >= pair[0].insertions);
        assert!(pair[1].vertices >= pair[0].vertices);
        assert!(pair[1].time_ms >= pair[0].time_ms);
    }
    for row in trace {
        assert!(row.median_gap <= row.worst_gap);
    }
    // The probes' worst gap ends below ε: every probe ray crosses a leaf, whose gap is ≤ ε.
    assert!(trace.last().unwrap().worst_gap <= 0.3);
}

#[test]
fn settings_out_of_range_are_errors() {
    let grasp = common::pinch(1.0);
    for bad in [
        HierarchySettings {
            epsilon: Some(0.0),
            ..Default::default()
        },
        HierarchySettings {
            tolerance: f64::NAN,
            ..Default::default()
        },
        HierarchySettings {
            max_facets: 10,
            ..Default::default()
        },
        HierarchySettings {
            seeds: 0,
            ..Default::default()
        },
    ] {
        let err = build(&grasp, Magnitude::NormalSum, &bad).unwrap_err();
        assert!(matches!(err, SolverError::InvalidSettings(_)), "{err}");
    }
}

#[test]
fn a_trajectory_starts_from_the_previous_facet_and_gives_the_same_answers() {
    let grasp = equator(0.02);
    let h = Arc::new(build(&grasp, Magnitude::NormalSum, &settings(0.25, 10.0)).unwrap());
    let mut cold = HierarchyPrepared::new(h.clone(), settings(0.25, 10.0)).unwrap();
    let mut along = HierarchyPrepared::new(
        h.clone(),
        HierarchySettings {
            warm_start: true,
            ..settings(0.25, 10.0)
        },
    )
    .unwrap();
    let (mut visited_cold, mut visited_along) = (0, 0);
    for k in 0..200 {
        // A wrench turning by one degree per tick.
        let a = (k as f64).to_radians();
        let w = Wrench::new(a.cos(), a.sin(), 0.3, 0.1 * a.sin(), 0.0, 0.05);
        let c = cold.solve(&w).unwrap();
        let t = along.solve(&w).unwrap();
        assert!(
            (c.upper_bound.unwrap() - t.upper_bound.unwrap()).abs() <= 1e-12 * c.sigma.unwrap()
        );
        visited_cold += c.facets_visited;
        visited_along += t.facets_visited;
    }
    assert!(
        visited_along < visited_cold,
        "{visited_along} vs {visited_cold}"
    );
}

fn saved() -> (Grasp, Vec<u8>, Hierarchy) {
    let grasp = common::pinch(1.0);
    let h = build(&grasp, Magnitude::NormalSum, &settings(0.5, 1e-6)).unwrap();
    (grasp, h.to_bytes(), h)
}

/// Rewrites the trailing CRC after a deliberate edit, so that the edit reaches the later checks.
fn fix_checksum(bytes: &mut [u8]) {
    let n = bytes.len();
    let crc = crc32fast::hash(&bytes[..n - 4]);
    bytes[n - 4..].copy_from_slice(&crc.to_le_bytes());
}

#[test]
fn a_saved_hierarchy_answers_exactly_as_the_built_one() {
    let (grasp, bytes, built) = saved();
    let loaded = Hierarchy::from_bytes(&bytes, &grasp, Magnitude::NormalSum).unwrap();
    assert_eq!(loaded.leaf_count(), built.leaf_count());
    assert_eq!(
        loaded.to_bytes(),
        bytes,
        "saving the loaded hierarchy gives the same file"
    );
    let mut a = HierarchyPrepared::new(Arc::new(built), settings(0.5, 1e-6)).unwrap();
    let mut b = HierarchyPrepared::new(Arc::new(loaded), settings(0.5, 1e-6)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for w in wrench_directions(&grasp, 30, &mut rng) {
        let (x, y) = (a.solve(&w).unwrap(), b.solve(&w).unwrap());
        assert_eq!(x.sigma, y.sigma);
        assert_eq!(x.lower_bound, y.lower_bound);
        assert_eq!(x.located_gap, y.located_gap);
    }
}

#[test]
fn truncated_corrupt_foreign_and_mismatched_files_are_one_line_errors() {
    let (grasp, bytes, _) = saved();
    let load = |b: &[u8]| Hierarchy::from_bytes(b, &grasp, Magnitude::NormalSum);
    // Truncated anywhere: an error, never a panic, never an answer.
    for cut in [0, 3, 8, 20, 27, 28, 100, bytes.len() / 2, bytes.len() - 1] {
        let err = load(&bytes[..cut]).unwrap_err();
        assert!(
            matches!(
                err,
                StoreError::Truncated { .. } | StoreError::NotAHierarchy
            ),
            "cut at {cut}: {err}"
        );
    }
    // One flipped bit anywhere after the magic.
    for at in [9, 16, 30, 200, bytes.len() / 3, bytes.len() - 2] {
        let mut b = bytes.clone();
        b[at] ^= 0x10;
        let err = load(&b).unwrap_err();
        assert!(!err.to_string().contains('\n'));
        assert!(
            matches!(
                err,
                StoreError::Checksum { .. }
                    | StoreError::Version { .. }
                    | StoreError::Truncated { .. }
                    | StoreError::Corrupt(_)
            ),
            "bit at {at}: {err}"
        );
    }
    // Another version of the format (with a valid checksum).
    let mut b = bytes.clone();
    b[8..12].copy_from_slice(&(VERSION + 1).to_le_bytes());
    fix_checksum(&mut b);
    let err = load(&b).unwrap_err();
    assert_eq!(
        err,
        StoreError::Version {
            found: VERSION + 1,
            expected: VERSION
        }
    );
    // Not a hierarchy at all.
    assert_eq!(
        load(b"{\"contacts\": []}").unwrap_err(),
        StoreError::NotAHierarchy
    );
    assert_eq!(&bytes[..8], &MAGIC);
    // Another grasp, or another magnitude: refused by fingerprint.
    let err = Hierarchy::from_bytes(&bytes, &grasp, Magnitude::NormalMax).unwrap_err();
    assert!(matches!(err, StoreError::Mismatch { .. }), "{err}");
    let other = common::pinch(1000.0);
    let err = Hierarchy::from_bytes(&bytes, &other, Magnitude::NormalSum).unwrap_err();
    assert!(err.to_string().contains("another grasp"), "{err}");
    // A consistent checksum over inconsistent tables: caught by the table checks.
    let mut b = bytes.clone();
    let n = b.len();
    // The last leaf's last vertex id (before its gap, its cone flag and the CRC) made out of
    // range.
    b[n - 4 - 4 - 8 - 4..n - 4 - 4 - 8].copy_from_slice(&u32::MAX.to_le_bytes());
    fix_checksum(&mut b);
    let err = load(&b).unwrap_err();
    assert!(matches!(err, StoreError::Corrupt(_)), "{err}");
}

#[test]
fn the_registry_builds_the_hierarchy_with_the_common_settings() {
    let grasp = common::pinch(1.0);
    let choice = grasp_solvers::SolverChoice::new(
        grasp_solvers::SolverKind::Hierarchy,
        &grasp_solvers::CommonSettings {
            tolerance: Some(1e-3),
            epsilon: Some(0.5),
            ..Default::default()
        },
    )
    .unwrap();
    let mut p = choice.prepare(&grasp, Magnitude::NormalSum).unwrap();
    let w = Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let mut out = Solution::with_status(Status::NumericalFailure);
    p.solve_into(&w, &mut out).unwrap();
    assert!((out.sigma.unwrap() - 2.0).abs() <= 2e-3 * 2.0);
    assert!(out.relative_gap().unwrap() <= 1e-3);
    assert!(out.located_gap.is_some());
    // The same method through the static interface.
    let mut q = HierarchyMethod::new(settings(0.5, 1e-3))
        .prepare(&grasp, Magnitude::NormalSum)
        .unwrap();
    assert!(q.solve(&w).unwrap().relative_gap().unwrap() <= 1e-3);
    let _ = QueryWorkspace::new(2);
}

#[test]
fn a_batch_answers_as_single_queries_do() {
    use grasp_solvers::hierarchy::solve_batch;
    let grasp = equator(0.02);
    for magnitude in [Magnitude::NormalSum, Magnitude::NormalMax] {
        let h = Arc::new(build(&grasp, magnitude, &settings(0.4, 1e-6)).unwrap());
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut wrenches = wrench_directions(&grasp, 300, &mut rng);
        wrenches[17] = Wrench::zeros();
        for locator in Locator::ALL {
            for tolerance in [10.0, 1e-6] {
                let s = HierarchySettings {
                    locator,
                    ..settings(0.4, tolerance)
                };
                let mut batch =
                    vec![Solution::with_status(Status::NumericalFailure); wrenches.len()];
                solve_batch(&h, &s, &wrenches, &mut batch).unwrap();
                let mut single = HierarchyPrepared::new(h.clone(), s).unwrap();
                for (w, b) in wrenches.iter().zip(&batch) {
                    let a = single.solve(w).unwrap();
                    assert_eq!(a.status, b.status);
                    let (x, y) = (a.sigma.unwrap(), b.sigma.unwrap());
                    // The hierarchy's own answers are the same; refined ones may take another
                    // path (a refinement keeps its workspace's last certificate), within the
                    // certified tolerance of each other.
                    let slack = if tolerance > 1.0 {
                        1e-12
                    } else {
                        2.0 * tolerance
                    };
                    assert!(
                        (x - y).abs() <= slack * x.max(1.0),
                        "{locator} {tolerance}: {x} {y}"
                    );
                    assert!(verify(h.wrench_set(), w, &b.contacts).passes(1e-9));
                }
            }
        }
        let mut short = vec![Solution::with_status(Status::Solved); 3];
        assert!(solve_batch(&h, &settings(0.4, 1e-6), &wrenches, &mut short).is_err());
    }
}

//! Why the hierarchy's Newton-first refinement fails where it does (issue 17's 1e-6 tail), on the
//! benchmark's draw (4 soft contacts, seed 1, 20 grasps × 100 wrenches, the wrench directions of
//! `graspbench bench`): every query whose located facet's gap is above the tolerance is started
//! the way the refinement starts it (from the facet, or from the per-leaf dual model, as
//! `Refine::choose` picks), polished by `newton::polish` with the refinement's stop, and its
//! outcome counted by kind ([`newton::Ended`]); the start's roles are compared with the roles of
//! the exact answer (the engine at 1e-10, its forces' roles), and two controls isolate the cause:
//! the same start point with the exact roles, and the exact dual point with the start's roles.
//!
//! `cargo run --release -p grasp-solvers --example newton_tail [magnitude] [tolerance]`
//! (defaults normal-sum, 1e-6). `REFINE=...` overrides the path as in `hierarchy_profile`.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Instant;

use grasp_solvers::engine::newton::{self, ContactRole};
use grasp_solvers::engine::{self, EngineSettings, Start, Workspace};
use grasp_solvers::hierarchy::{
    HierarchySettings, QueryWorkspace, Refine, build, first_newton_budget,
};
use grasp_solvers::random::{GraspSampler, wrench_directions};
use grasp_solvers::{
    ForceDistributor, HierarchyPrepared, Magnitude, PreparedGrasp, RayShooting,
    RayShootingSettings, Solution, Status, SupportOracle, Wrench, WrenchSet, verify,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The kind of a role, for comparing roles.
fn kind(r: &ContactRole) -> char {
    match r {
        ContactRole::Idle => '.',
        ContactRole::Active { .. } => 'A',
        ContactRole::AtMaximum => 'F',
        ContactRole::BelowMaximum { .. } => 'P',
    }
}

fn roles_of(set: &WrenchSet, forces: &[[f64; 4]], roles: &mut [ContactRole]) {
    let normal = set.magnitude().is_normal();
    let sigma = set.sigma(forces);
    let carried: Vec<f64> = set
        .contacts()
        .iter()
        .zip(forces)
        .map(|(c, f)| {
            let w = c.magnitude(f, normal);
            if w <= 1e-7 * sigma { 0.0 } else { w }
        })
        .collect();
    ContactRole::guess(set.magnitude(), &carried, sigma, 1e-8, roles);
}

fn main() {
    let mut args = std::env::args().skip(1);
    let magnitude: Magnitude = args
        .next()
        .map_or(Magnitude::NormalSum, |s| s.parse().expect("magnitude"));
    let tolerance: f64 = args.next().map_or(1e-6, |s| s.parse().expect("tolerance"));
    let grasps = GraspSampler::default().sample_many(1, 20).expect("grasps");
    let mut wrench_rng = ChaCha8Rng::seed_from_u64(1u64.wrapping_add(0x9e37_79b9));
    let settings = HierarchySettings {
        tolerance,
        refine: std::env::var("REFINE").map_or(Refine::Auto, |s| s.parse().expect("refine")),
        ..Default::default()
    };
    let path = settings
        .refine
        .choose(magnitude, tolerance, settings.newton_below);
    // The start as main (20c5843) polished it: the engine's steps, no role changes; and with
    // this branch's budget for the magnitude (`first_newton_budget`).
    let steps_limit = EngineSettings::default().newton_steps;
    let (branch_steps, branch_revisions) = first_newton_budget(magnitude, steps_limit);
    let mut outcome: BTreeMap<String, usize> = BTreeMap::new();
    let mut outcome_branch: BTreeMap<String, usize> = BTreeMap::new();
    let mut mismatch: BTreeMap<String, usize> = BTreeMap::new();
    let mut control_roles: BTreeMap<String, usize> = BTreeMap::new();
    let mut control_point: BTreeMap<String, usize> = BTreeMap::new();
    let mut refined = 0;
    let mut last_counters = grasp_solvers::hierarchy::QueryCounters::default();
    let mut from_model = 0;
    let mut total_failed_iters = vec![];
    let mut total_ok_iters = vec![];
    let mut examples: Vec<String> = vec![];
    let (mut t_rs, mut t_h, mut all_iters) = (vec![], vec![], vec![]);
    let mut fallback = vec![];
    let mut kinks: BTreeMap<String, usize> = BTreeMap::new();
    let mut worst: Vec<(usize, f64)> = vec![];
    for (g, s) in grasps.iter().enumerate() {
        let h = Arc::new(build(&s.grasp, magnitude, &settings).expect("build"));
        let set = h.wrench_set();
        let m = set.contact_count();
        let wrenches = wrench_directions(&s.grasp, 100, &mut wrench_rng);
        let mut qws = QueryWorkspace::new(m);
        let mut nws = newton::Workspace::new(m);
        let mut ews = Workspace::new(m);
        let mut roles = vec![ContactRole::Idle; m];
        let mut exact_roles = vec![ContactRole::Idle; m];
        let mut hp = HierarchyPrepared::new(h.clone(), settings).expect("prepared");
        let mut rs = RayShooting::new(RayShootingSettings {
            tolerance,
            ..Default::default()
        })
        .prepare(&s.grasp, magnitude)
        .expect("rs");
        let mut out = Solution::with_status(Status::Solved);
        let exact_settings = EngineSettings {
            tolerance: 1e-10,
            ..Default::default()
        };
        // Hot timing, fastest of three back-to-back calls (the work itself, not the caches).
        for w in &wrenches {
            let mut best = f64::INFINITY;
            for _ in 0..3 {
                let t = Instant::now();
                rs.solve_into(w, &mut out).expect("rs");
                best = best.min(t.elapsed().as_secs_f64() * 1e6);
            }
            t_rs.push(best);
            let mut best = f64::INFINITY;
            for _ in 0..3 {
                let t = Instant::now();
                hp.solve_into(w, &mut out).expect("hierarchy");
                best = best.min(t.elapsed().as_secs_f64() * 1e6);
            }
            t_h.push(best);
            all_iters.push(out.iterations as f64);
            assert!(out.status.is_solved() && out.relative_gap().unwrap() <= tolerance);
            let v = verify(set, w, &out.contacts);
            assert!(v.passes(1e-9), "{v:?}");
        }
        for (q, w) in wrenches.iter().enumerate() {
            hp.solve_into(w, &mut out).expect("hierarchy");
            // The refinement works on the wrench brought to its largest scaled component in
            // [1, 2) by a power of two; the same up to that exact scale.
            let d = set.scale_wrench(w);
            let d = d * 2f64.powi(-(d.amax().log2().floor() as i32));
            let d6: [f64; 6] = d.into();
            let Some(loc) = h.locate(&d6, settings.locator, None) else {
                continue;
            };
            let Some(cert) = h.certify(&d6, &loc, &mut qws) else {
                continue;
            };
            if cert.gap <= tolerance {
                continue;
            }
            refined += 1;
            // The refinement's start.
            let dual = Wrench::from(h.leaf_normals()[loc.leaf as usize]) / cert.support;
            let facet = |roles: &mut [ContactRole]| {
                let normal = set.magnitude().is_normal();
                let carried: Vec<f64> = set
                    .contacts()
                    .iter()
                    .zip(&qws.forces)
                    .map(|(c, f)| c.magnitude(f, normal))
                    .collect();
                ContactRole::guess(magnitude, &carried, cert.upper, cert.gap, roles);
                (dual, cert.upper)
            };
            let (u0, sigma0) = match path {
                Refine::NewtonModel => {
                    let mut u0 = Wrench::zeros();
                    match h.dual_model().start(
                        magnitude.is_sum(),
                        loc.leaf,
                        &loc.weights,
                        &mut u0,
                        &mut roles,
                    ) {
                        Some(sigma) => {
                            from_model += 1;
                            (u0, sigma)
                        }
                        None => facet(&mut roles),
                    }
                }
                _ => facet(&mut roles),
            };
            let run = |u: &Wrench,
                       roles: &[ContactRole],
                       nws: &mut newton::Workspace,
                       (steps, revisions): (usize, usize)| {
                let stop = newton::Stop {
                    axes: h.axis_forces(),
                    revisions,
                    ..newton::Stop::certifying(tolerance, cert.lower, 5e-11)
                };
                let p = newton::polish(set, &d, u, roles, sigma0, steps, &stop, nws);
                match p {
                    None => ("no-roles".to_string(), 0),
                    Some(p) => {
                        let lower = p.lower.max(cert.lower);
                        let ok = p.sigma.is_some_and(|s| s <= lower * (1.0 + tolerance));
                        let name = if ok {
                            "ok".to_string()
                        } else if p.sigma.is_some() {
                            "sigma-above-lower".to_string()
                        } else {
                            format!("{:?}", p.ended)
                        };
                        (name, p.steps)
                    }
                }
            };
            let (branch, _) = run(&u0, &roles, &mut nws, (branch_steps, branch_revisions));
            *outcome_branch.entry(branch).or_default() += 1;
            let (name, _) = run(&u0, &roles, &mut nws, (steps_limit, 0));
            *outcome.entry(name.clone()).or_default() += 1;
            engine::shoot(set, &d, Start::Cold, &exact_settings, &mut ews, &mut ()).expect("exact");
            roles_of(set, ews.forces(), &mut exact_roles);
            // How near the exact optimum is to a kink of an active contact's support function
            // (the widest relative width at which `curvature_form` calls it one).
            {
                let u_star = *ews.best_dual();
                let normal = magnitude.is_normal();
                let mut nearest = f64::INFINITY;
                for (c, r) in set.contacts().iter().zip(&exact_roles) {
                    if matches!(r, ContactRole::Idle) {
                        continue;
                    }
                    let partial = matches!(r, ContactRole::BelowMaximum { .. });
                    let dual = c.dual_of(&u_star);
                    for width in [1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 1e-4, 1e-5, 1e-6] {
                        let form = c.curvature_form(&dual, normal, width, partial);
                        if matches!(form, grasp_solvers::oracle::CurvatureForm::Smooth { .. }) {
                            continue;
                        }
                        nearest = nearest.min(width);
                    }
                }
                let key = if nearest.is_finite() {
                    format!("kink within {nearest:.0e}")
                } else {
                    "no kink within 1e-1".to_string()
                };
                *kinks
                    .entry(format!(
                        "{} {key}",
                        if name == "ok" { "ok" } else { "failed" }
                    ))
                    .or_default() += 1;
                worst.push((out.iterations, nearest));
            }
            if name == "ok" {
                total_ok_iters.push(out.iterations);
                continue;
            }
            total_failed_iters.push(out.iterations);
            // What the fallback costs: the engine from the facet (as the refinement runs it),
            // and from cold.
            {
                let mut cols = nalgebra::Matrix6::zeros();
                let mut inverse = nalgebra::Matrix6::zeros();
                let mut column_forces = vec![[0.0; 4]; 6 * m];
                h.leaf_factored(loc.leaf, &mut cols, &mut column_forces, &mut inverse);
                let refine = EngineSettings {
                    tolerance,
                    newton_warm: true,
                    ..Default::default()
                };
                let t = Instant::now();
                let r = engine::shoot(
                    set,
                    &d,
                    Start::Factored(engine::Factored {
                        points: &cols,
                        forces: &column_forces,
                        inverse: &inverse,
                        dual,
                    }),
                    &refine,
                    &mut ews,
                    &mut (),
                )
                .expect("engine");
                let t_facet = t.elapsed().as_secs_f64() * 1e6;
                let cold = EngineSettings {
                    tolerance,
                    ..Default::default()
                };
                let t = Instant::now();
                let c =
                    engine::shoot(set, &d, Start::Cold, &cold, &mut ews, &mut ()).expect("cold");
                let t_cold = t.elapsed().as_secs_f64() * 1e6;
                fallback.push((
                    r.iterations,
                    r.polished,
                    c.iterations,
                    c.polished,
                    t_facet,
                    t_cold,
                ));
            }
            // The exact answer and its roles.
            engine::shoot(set, &d, Start::Cold, &exact_settings, &mut ews, &mut ()).expect("exact");
            roles_of(set, ews.forces(), &mut exact_roles);
            let start_kinds: String = roles.iter().map(kind).collect();
            let exact_kinds: String = exact_roles.iter().map(kind).collect();
            let key = if start_kinds == exact_kinds {
                "same roles".to_string()
            } else {
                let mut parts = vec![];
                for (a, b) in start_kinds.chars().zip(exact_kinds.chars()) {
                    if a != b {
                        parts.push(format!("{a}->{b}"));
                    }
                }
                parts.join(",")
            };
            let simple = if key == "same roles" {
                "same"
            } else if key.split(',').all(|k| k.starts_with('.')) {
                "missing"
            } else if key.split(',').all(|k| k.ends_with('.')) {
                "extra"
            } else if !key.contains('.') {
                "full/partial"
            } else {
                "mixed"
            };
            *mismatch.entry(format!("{name}: {simple}")).or_default() += 1;
            if examples.len() < 12 {
                examples.push(format!(
                    "grasp {g} query {q}: {name}, start {start_kinds} exact {exact_kinds}, gap {:.2e}, iters {}",
                    cert.gap, out.iterations
                ));
            }
            // Controls: the exact roles (with the exact multipliers) from the same point; the
            // exact dual point with the start's roles.
            let (n1, _) = run(&u0, &exact_roles, &mut nws, (steps_limit, 0));
            *control_roles.entry(n1).or_default() += 1;
            let u_star = *ews.best_dual();
            let (n2, _) = run(&u_star, &roles, &mut nws, (steps_limit, 0));
            *control_point.entry(n2).or_default() += 1;
        }
        last_counters = *hp.counters();
    }
    println!(
        "{magnitude} tol {tolerance:e} path {path}: {refined} refined, {from_model} from the model"
    );
    println!("outcome of the start, {steps_limit} steps and no role changes (main): {outcome:?}");
    println!(
        "outcome of the start, {branch_steps} steps and {branch_revisions} role changes (this branch): {outcome_branch:?}"
    );
    println!("failing starts, roles start->exact per contact: {mismatch:?}");
    println!("nearest kink of an active contact at the exact optimum (exact roles): {kinks:?}");
    worst.sort_by_key(|b| std::cmp::Reverse(b.0));
    println!(
        "the 30 most iterations and the nearest kink there: {:?}",
        worst
            .iter()
            .take(30)
            .map(|(i, k)| format!("{i}@{k:.0e}"))
            .collect::<Vec<_>>()
    );
    println!("control, same point with the exact roles: {control_roles:?}");
    println!("control, exact dual with the start's roles: {control_point:?}");
    let med = |v: &mut Vec<usize>| {
        v.sort();
        if v.is_empty() {
            (0, 0)
        } else {
            (v[v.len() / 2], v[v.len() - 1])
        }
    };
    println!(
        "hierarchy iterations, failed starts (median, max): {:?}; ok starts: {:?}",
        med(&mut total_failed_iters),
        med(&mut total_ok_iters)
    );
    let q = |v: &mut Vec<f64>, p: f64| {
        v.sort_by(f64::total_cmp);
        v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    println!(
        "hot means: RS {:.2} us, H {:.2} us",
        mean(&t_rs),
        mean(&t_h)
    );
    let (h50, h999) = (q(&mut t_h, 0.5), q(&mut t_h, 0.999));
    let r50 = q(&mut t_rs, 0.5);
    println!(
        "hot (fastest of 3): RS median {r50:.2} us; H median {h50:.2} p99 {:.2} p99.9 {h999:.2} max {:.2} us; RS/H {:.2}, H p99.9/median {:.2}",
        q(&mut t_h, 0.99),
        q(&mut t_h, 1.0),
        r50 / h50,
        h999 / h50
    );
    println!(
        "H iterations: median {} p90 {} p99 {} p99.9 {} max {}",
        q(&mut all_iters, 0.5),
        q(&mut all_iters, 0.9),
        q(&mut all_iters, 0.99),
        q(&mut all_iters, 0.999),
        q(&mut all_iters, 1.0)
    );
    println!("counters of the last grasp: {last_counters:?}");
    {
        let n = fallback.len().max(1);
        let mut f: Vec<usize> = fallback.iter().map(|x| x.0).collect();
        let mut c: Vec<usize> = fallback.iter().map(|x| x.2).collect();
        let mut tf: Vec<f64> = fallback.iter().map(|x| x.4).collect();
        let mut tc: Vec<f64> = fallback.iter().map(|x| x.5).collect();
        f.sort();
        c.sort();
        println!(
            "failed starts' fallback: engine from the facet iterations median {} max {} (polished {}), {:.2} us median; cold median {} max {} (polished {}), {:.2} us median",
            f.get(n / 2).unwrap_or(&0),
            f.last().unwrap_or(&0),
            fallback.iter().filter(|x| x.1).count(),
            q(&mut tf, 0.5),
            c.get(n / 2).unwrap_or(&0),
            c.last().unwrap_or(&0),
            fallback.iter().filter(|x| x.3).count(),
            q(&mut tc, 0.5),
        );
    }
    for e in examples {
        println!("  {e}");
    }
}

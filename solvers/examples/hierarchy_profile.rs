//! Where a hierarchy query's time goes, on the benchmark's draw (4 soft contacts, seed 1, 20
//! grasps × 100 wrenches, the wrench directions of `graspbench bench`): per query the median time
//! of cold ray shooting and of the hierarchy (and of its phases: locate, locate + certify), with
//! the reference SOCP solved between queries as in the benchmark (its working set evicts the
//! hierarchy's tables), and how the hierarchy's answers were reached.
//!
//! `cargo run --release -p grasp-solvers --example hierarchy_profile [magnitude] [tolerance]
//! [epsilon] [hot]` (defaults normal-sum, 1e-6, the magnitude's default ε; `hot` skips the SOCP
//! between queries). `NEWTON_BELOW=x` overrides the hierarchy's `newton_below`.

use std::sync::Arc;
use std::time::Instant;

use grasp_solvers::hierarchy::{HierarchySettings, build};
use grasp_solvers::random::{GraspSampler, wrench_directions};
use grasp_solvers::{
    ForceDistributor, HierarchyPrepared, Magnitude, PreparedGrasp, RayShooting,
    RayShootingSettings, Socp, SocpSettings, Solution, Status, verify,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
}

fn main() {
    let mut args = std::env::args().skip(1);
    let magnitude: Magnitude = args
        .next()
        .map_or(Magnitude::NormalSum, |s| s.parse().expect("magnitude"));
    let tolerance: f64 = args.next().map_or(1e-6, |s| s.parse().expect("tolerance"));
    let epsilon: Option<f64> = args
        .next()
        .filter(|s| s != "-")
        .map(|s| s.parse().expect("epsilon"));
    let mode = args.next().unwrap_or_default();
    // `hot`: no SOCP between queries; `only`: the hierarchy alone, hot (for callgrind).
    let hot = mode == "hot" || mode == "only" || mode == "rs-only";
    // `bench`: the references then the hierarchy, query by query, untimed (for callgrind's
    // cache simulation of the benchmark's conditions).
    let only = mode == "only" || mode == "rs-only" || mode == "bench" || mode == "rs-bench";
    let with_reference = mode == "bench" || mode == "rs-bench";
    let rs_only = mode == "rs-only" || mode == "rs-bench";
    let grasps = GraspSampler::default().sample_many(1, 20).expect("grasps");
    let mut wrench_rng = ChaCha8Rng::seed_from_u64(1u64.wrapping_add(0x9e37_79b9));
    let settings = HierarchySettings {
        epsilon,
        tolerance,
        seeds: std::env::var("SEEDS").map_or(64, |s| s.parse().expect("seeds")),
        ..Default::default()
    };
    // `NEWTON_BELOW`: the tolerance below which the refinement polishes (and, for the sum
    // magnitudes, starts with Newton from the facet); how the choice per tolerance is measured.
    // `REFINE`: the refinement's path (auto, pivots, newton-facet, newton-model).
    let settings = HierarchySettings {
        newton_below: std::env::var("NEWTON_BELOW")
            .map_or(settings.newton_below, |s| s.parse().expect("newton_below")),
        refine: std::env::var("REFINE").map_or(settings.refine, |s| s.parse().expect("refine")),
        ..settings
    };
    let mut t_rs = vec![];
    let mut t_h = vec![];
    let mut t_locate = vec![];
    let mut t_certify = vec![];
    let mut t_certify_only = vec![];
    let mut iters = vec![];
    let mut calls = vec![];
    let mut gaps = vec![];
    let mut facets = vec![];
    let mut build_ms = vec![];
    let mut memory = vec![];
    let mut model_ms = vec![];
    let mut model_mib = vec![];
    let mut modelled = vec![];
    let mut counters = grasp_solvers::hierarchy::QueryCounters::default();
    let mut worst_resid: f64 = 0.0;
    let (mut up_err, mut lo_err) = (vec![], vec![]);
    for s in &grasps {
        let h = Arc::new(build(&s.grasp, magnitude, &settings).expect("build"));
        build_ms.push(h.report().build_ms);
        memory.push(h.report().memory_bytes as f64 / (1 << 20) as f64);
        facets.push(h.leaf_count() as f64);
        model_ms.push(h.dual_model().compute_ms());
        model_mib.push(h.dual_model().memory_bytes() as f64 / (1 << 20) as f64);
        modelled.push(h.dual_model().modelled() as f64 / h.leaf_count() as f64);
        let mut rs = RayShooting::new(RayShootingSettings {
            tolerance,
            ..Default::default()
        })
        .prepare(&s.grasp, magnitude)
        .expect("rs");
        let mut socp = Socp::new(SocpSettings::reference())
            .prepare(&s.grasp, magnitude)
            .expect("socp");
        let mut bounds = RayShooting::new(RayShootingSettings {
            tolerance: SocpSettings::REFERENCE_TOLERANCE,
            ..Default::default()
        })
        .prepare(&s.grasp, magnitude)
        .expect("rs");
        let mut exact = RayShooting::new(RayShootingSettings {
            tolerance: 1e-10,
            ..Default::default()
        })
        .prepare(&s.grasp, magnitude)
        .expect("rs");
        let mut out = Solution::with_status(Status::Solved);
        let mut qws = grasp_solvers::hierarchy::QueryWorkspace::new(s.grasp.len());
        let wrenches = wrench_directions(&s.grasp, 100, &mut wrench_rng);
        // What the benchmark runs before every query: the SOCP reference and the certified
        // interval by ray shooting at 1e-10.
        let mut reference = |w| {
            if !hot {
                socp.solve(w).expect("socp");
                bounds.solve(w).expect("bounds");
            }
        };
        let mut hp = HierarchyPrepared::new(h.clone(), settings).expect("prepared");
        if only {
            for w in &wrenches {
                if with_reference {
                    reference(w);
                }
                if rs_only {
                    rs.solve_into(w, &mut out).expect("rs");
                } else {
                    hp.solve_into(w, &mut out).expect("hierarchy");
                }
                iters.push(out.iterations as f64);
            }
            continue;
        }
        // Each pass over the wrenches sees each wrench's path through the tables first.
        for w in &wrenches {
            reference(w);
            let t = Instant::now();
            rs.solve_into(w, &mut out).expect("rs");
            t_rs.push(t.elapsed().as_secs_f64() * 1e6);
        }
        for w in &wrenches {
            reference(w);
            let d: [f64; 6] = h.wrench_set().scale_wrench(w).into();
            let t = Instant::now();
            let loc = h.locate(&d, settings.locator, None);
            t_locate.push(t.elapsed().as_secs_f64() * 1e6);
            let t = Instant::now();
            let c = h.certify(&d, loc.as_ref().expect("located"), &mut qws);
            t_certify_only.push(t.elapsed().as_secs_f64() * 1e6);
            std::hint::black_box(&c);
        }
        for w in &wrenches {
            reference(w);
            let d: [f64; 6] = h.wrench_set().scale_wrench(w).into();
            let t = Instant::now();
            let loc = h.locate(&d, settings.locator, None).expect("located");
            let c = h.certify(&d, &loc, &mut qws);
            t_certify.push(t.elapsed().as_secs_f64() * 1e6);
            std::hint::black_box(&c);
            if let Some(c) = c {
                let star = exact.solve(w).expect("exact").sigma.unwrap();
                up_err.push(c.upper / star - 1.0);
                lo_err.push(star / c.lower - 1.0);
            }
        }
        for w in &wrenches {
            reference(w);
            let t = Instant::now();
            hp.solve_into(w, &mut out).expect("hierarchy");
            t_h.push(t.elapsed().as_secs_f64() * 1e6);
            assert!(out.status.is_solved());
            let v = verify(hp.wrench_set(), w, &out.contacts);
            worst_resid = worst_resid.max(v.residual);
            assert!(out.relative_gap().unwrap() <= tolerance.max(1.0));
            iters.push(out.iterations as f64);
            calls.push(out.oracle_calls as f64);
            gaps.push(out.located_gap.unwrap_or(f64::NAN));
        }
        let c = *hp.counters();
        counters.queries += c.queries;
        counters.newton += c.newton;
        counters.pivots += c.pivots;
        counters.newton_failed += c.newton_failed;
        counters.plateau += c.plateau;
        counters.scans += c.scans;
        counters.fallbacks += c.fallbacks;
    }
    if only {
        println!(
            "mean iterations {:.2}",
            iters.iter().sum::<f64>() / iters.len() as f64
        );
        return;
    }
    println!(
        "build max {:.1} ms, memory max {:.1} MiB",
        build_ms.iter().copied().fold(0.0, f64::max),
        memory.iter().copied().fold(0.0, f64::max)
    );
    println!(
        "{magnitude} tol {tolerance:e} eps {:?}{}: facets {:.0}, build {:.1} ms (median)",
        epsilon,
        if hot { " (hot)" } else { "" },
        median(&mut facets),
        median(&mut build_ms)
    );
    println!(
        "refine {}: dual model {:.1} ms (median, max {:.1}), {:.2} MiB (median), leaves modelled {:.2}",
        settings.refine,
        median(&mut model_ms.clone()),
        model_ms.iter().copied().fold(0.0, f64::max),
        median(&mut model_mib),
        median(&mut modelled)
    );
    println!(
        "ray-shooting  med {:.2} us  p99 {:.2}",
        median(&mut t_rs.clone()),
        quantile(&mut t_rs, 0.99)
    );
    println!(
        "hierarchy     med {:.2} us  p99 {:.2}  iter {:.0} calls {:.0}  loc gap {:.3}  worst resid {:.1e}",
        median(&mut t_h.clone()),
        quantile(&mut t_h, 0.99),
        median(&mut iters),
        median(&mut calls),
        median(&mut gaps),
        worst_resid
    );
    println!(
        "  locate      med {:.2} us, then certify {:.2} us;  locate+certify (second pass) med {:.2} us",
        median(&mut t_locate),
        median(&mut t_certify_only),
        median(&mut t_certify)
    );
    println!("  {counters:?}");
    println!(
        "  iterations p50 {} p90 {} p99 {} mean {:.1}",
        quantile(&mut iters, 0.5),
        quantile(&mut iters, 0.9),
        quantile(&mut iters, 0.99),
        iters.iter().sum::<f64>() / iters.len() as f64
    );
    let q = |v: &mut Vec<f64>| {
        format!(
            "p10 {:.1e} p50 {:.1e} p90 {:.1e} below-1e-2 {:.2}",
            quantile(v, 0.1),
            quantile(v, 0.5),
            quantile(v, 0.9),
            v.iter().filter(|x| **x <= 1e-2).count() as f64 / v.len() as f64
        )
    };
    println!("  facet σ/σ* − 1: {}", q(&mut up_err));
    println!("  σ*/lower − 1:   {}", q(&mut lo_err));
}

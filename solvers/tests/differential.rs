//! Differential test on ill-conditioned grasps: every registered solver answers the same seeded
//! queries of `grasp_solvers::stress` (clustered far from the origin, offset, planar, collinear,
//! one box face, frictionless mixes, millimetres, pressed from above, held from below — force
//! closure or not — × all four magnitudes),
//! and their answers must be mutually consistent through their certificates alone:
//!
//! * every `infeasible` carries a certificate that the exact oracle re-checks
//!   ([`DualBound::proves_infeasible`]);
//! * every certified lower bound is below every certified upper bound;
//! * no `solved` σ lies outside another solver's certified interval beyond the solver's stated
//!   accuracy, and a `solved` answer's forces pass `verify` at that accuracy;
//! * no `infeasible` where another solver returned forces that pass `verify` tightly enough for the
//!   certificate's scale to exclude them (see [`contradicts`]).
//!
//! Solvers are built through `SolverChoice::new` from `SolverKind::ALL`, as the workbench builds
//! them, and declare their promises in [`promise`], an exhaustive `match`: a new method (the
//! hierarchy) joins the test by saying what its `solved` means.
//!
//! And, since ray shooting's infeasibility detection was fixed (issue 11): of the wrenches another
//! solver proves infeasible, ray shooting certifies at least 99.5% itself (its statuses and pivot
//! counts on them are reported per family).

use std::collections::BTreeMap;

use grasp_solvers::stress::{self, Family, StressCase};
use grasp_solvers::{
    CommonSettings, DualBound, HierarchySettings, LpSettings, Magnitude, PreparedGrasp,
    RayShootingSettings, SocpSettings, Solution, SolverChoice, SolverKind, Status, Verification,
    Wrench, WrenchSet, verify,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The seeded set: 9 families × 18 grasps × 4 wrenches × 4 magnitudes = 2,592 queries.
const SEED: u64 = 2026;
const PER_FAMILY: usize = 18;
const WRENCHES: usize = 4;

/// Slack for two certified bounds of one σ* computed in floating point (as in the conformance
/// test): far below every stated accuracy, far above rounding.
const BOUND_ROUNDING: f64 = 1e-9;

/// How a method's `solved` σ relates to σ*.
#[derive(Debug, Clone, Copy)]
enum Sigma {
    /// Optimal to the accuracy: `σ*(1 − a) ≤ σ ≤ σ*(1 + a)`.
    Exact,
    /// Of feasible forces of a restricted problem: `σ ≥ σ*(1 − a)`.
    Inner,
    /// The value of a relaxation: `σ ≤ σ*(1 + a)`.
    Outer,
}

/// What a method promises about a `solved` answer.
#[derive(Debug, Clone, Copy)]
struct Promise {
    settings: CommonSettings,
    /// The stated relative accuracy `a` of a `solved` answer.
    accuracy: f64,
    sigma: Sigma,
    /// Its forces lie in the cones (to the accuracy); otherwise only equilibrium is promised.
    feasible_forces: bool,
}

/// Every method's promise, at its default settings (what a user gets). No wildcard arm.
fn promise(kind: SolverKind) -> Promise {
    let settings = CommonSettings::default();
    match kind {
        // σ(f) within the accuracy of its certified lower bound, forces balanced and in the
        // cones to the accuracy.
        SolverKind::Socp => Promise {
            settings,
            accuracy: SocpSettings::default().accuracy(),
            sigma: Sigma::Exact,
            feasible_forces: true,
        },
        // Both bounds certified within the tolerance; forces feasible up to rounding.
        SolverKind::RayShooting => Promise {
            settings,
            accuracy: RayShootingSettings::default().tolerance,
            sigma: Sigma::Exact,
            feasible_forces: true,
        },
        // The paper-era variant: the same certified stop, at the same default tolerance.
        SolverKind::RayShootingPaper => Promise {
            settings,
            accuracy: RayShootingSettings::paper().tolerance,
            sigma: Sigma::Exact,
            feasible_forces: true,
        },
        // Exact combinations of generators inside the cones, optimal for the inner LP.
        SolverKind::LpInner => Promise {
            settings,
            accuracy: LpSettings::default().accuracy(),
            sigma: Sigma::Inner,
            feasible_forces: true,
        },
        // The relaxation's value, certified below σ*; its forces may leave the cones.
        SolverKind::LpOuter => Promise {
            settings,
            accuracy: LpSettings::default().accuracy(),
            sigma: Sigma::Outer,
            feasible_forces: false,
        },
        // Both bounds certified within the tolerance (refined from the located facet), forces
        // feasible up to rounding; built at ε = 0.5 to keep 500 builds cheap, for every grasp
        // (force closure, a cone, or no interior and the engine).
        SolverKind::Hierarchy => Promise {
            settings: CommonSettings {
                epsilon: Some(0.5),
                ..settings
            },
            accuracy: HierarchySettings::default().tolerance,
            sigma: Sigma::Exact,
            feasible_forces: true,
        },
    }
}

/// One query's answers, with what the test needs to judge them.
struct Query<'a> {
    case: &'a StressCase,
    magnitude: Magnitude,
    wrench: Wrench,
    set: &'a WrenchSet,
    answers: Vec<(SolverKind, Solution, Option<Verification>)>,
}

impl Query<'_> {
    fn what(&self) -> String {
        format!(
            "{} (m = {}) {} {:?}",
            self.case.label,
            self.case.grasp.len(),
            self.magnitude,
            self.wrench.as_slice()
        )
    }

    /// The scaled wrench.
    fn d(&self) -> Wrench {
        self.set.scale_wrench(&self.wrench)
    }

    /// A solver's infeasibility certificate in scaled coordinates, as the oracle checks it.
    fn certificate(&self, sol: &Solution) -> Option<DualBound> {
        let u = Wrench::from(sol.certificate?);
        let u = self.set.grasp().frame().direction_from_grasp_units(&u);
        Some(DualBound::of(self.set, &u, &self.d()))
    }

    /// Whether some solver proves `d` infeasible (a re-checked certificate).
    fn proven_infeasible(&self) -> bool {
        self.answers.iter().any(|(_, s, _)| {
            s.status == Status::Infeasible
                && self.certificate(s).is_some_and(|b| b.proves_infeasible())
        })
    }

    /// Whether some solver returned forces that pass `verify` at `tolerance`.
    fn has_feasible_forces(&self, tolerance: f64) -> bool {
        self.answers
            .iter()
            .any(|(_, _, v)| v.is_some_and(|v| v.passes(tolerance)))
    }
}

/// Whether forces with verification `v` (σ = `v.sigma`) contradict a certificate `cert` that
/// proves `d` infeasible. Adding each contact's cone violation `vσ` to its normal force makes the
/// forces feasible, moves their resultant by at most `√2 m vσ` (a unit normal force is a wrench of
/// norm ≤ √2 in scaled coordinates) and raises σ to at most `σ(1 + m v)`. A feasible resultant has
/// `uᵀw ≤ σ h_W(u)`, and `h_W(u) ≤ ε uᵀd/‖d‖`, `uᵀd = κ ‖u‖‖d‖` for a proof (ε, κ: the proof's
/// gauge and cosine). So `κ‖d‖ ≤ σ(1 + m v) ε κ + √2 m vσ + ρ‖d‖`, which fails — the two answers
/// cannot both be right — when `ρ ≤ κ/4`, `v ≤ 1/m`, `√2 m vσ ≤ κ‖d‖/4` and `σ ≤ ‖d‖/(8ε)`.
fn contradicts(cert: &DualBound, v: &Verification, d: &Wrench, m: usize) -> bool {
    let dn = d.norm();
    let kappa = cert.cosine();
    let mf = m as f64;
    v.residual <= kappa / 4.0
        && v.cone_violation <= 1.0 / mf
        && 2f64.sqrt() * mf * v.cone_violation * v.sigma <= kappa * dn / 4.0
        && v.sigma <= dn / (8.0 * DualBound::INFEASIBILITY_GAUGE)
}

/// Status counts per (solver, family), and ray shooting on proven-infeasible wrenches.
#[derive(Default)]
struct Tally {
    statuses: BTreeMap<(&'static str, Family), BTreeMap<&'static str, usize>>,
    /// Per family: ray shooting's statuses on wrenches another solver proves infeasible (and no
    /// solver has feasible forces for), with its pivot counts.
    ray_shooting_on_infeasible: BTreeMap<Family, (BTreeMap<&'static str, usize>, Vec<usize>)>,
    /// Worst `|σ − lower|/σ` of a solved SOCP answer against its own bound, and similar margins.
    worst_exact_deviation: BTreeMap<&'static str, f64>,
    queries: usize,
}

fn solvers_for(
    grasp: &grasp_solvers::Grasp,
    magnitude: Magnitude,
) -> Vec<(SolverKind, Box<dyn PreparedGrasp + Send>)> {
    SolverKind::ALL
        .iter()
        .map(|&kind| {
            let choice = SolverChoice::new(kind, &promise(kind).settings)
                .unwrap_or_else(|e| panic!("{kind}: {e}"));
            assert_eq!(choice.kind(), kind);
            // Every method takes every grasp, force closure or not (no exception list).
            let prepared = choice
                .prepare(grasp, magnitude)
                .unwrap_or_else(|e| panic!("{kind}: {e}"));
            (kind, prepared)
        })
        .collect()
}

fn ask<'a>(
    case: &'a StressCase,
    magnitude: Magnitude,
    set: &'a WrenchSet,
    solvers: &mut [(SolverKind, Box<dyn PreparedGrasp + Send>)],
    wrench: &Wrench,
) -> Query<'a> {
    let answers = solvers
        .iter_mut()
        .map(|(kind, p)| {
            let sol = p.solve(wrench).unwrap_or_else(|e| panic!("{kind}: {e}"));
            let v = (!sol.contacts.is_empty()).then(|| verify(set, wrench, &sol.contacts));
            (*kind, sol, v)
        })
        .collect();
    Query {
        case,
        magnitude,
        wrench: *wrench,
        set,
        answers,
    }
}

/// Records a failed property instead of stopping, so one run lists every disagreement.
macro_rules! check {
    ($failures:ident, $cond:expr, $($msg:tt)+) => {{
        let holds: bool = $cond;
        if !holds {
            $failures.push(format!($($msg)+));
        }
    }};
}

/// The consistency checks of the module docs on one query.
fn judge(q: &Query, tally: &mut Tally, failures: &mut Vec<String>) {
    let what = q.what();
    let d = q.d();
    let m = q.case.grasp.len();
    for (kind, sol, _) in &q.answers {
        *tally
            .statuses
            .entry((kind.name(), q.case.family))
            .or_default()
            .entry(sol.status.name())
            .or_default() += 1;
    }

    // Certificates of infeasibility, re-checked by the oracle, and not contradicted by anyone's
    // verified forces.
    for (kind, sol, _) in &q.answers {
        if sol.status != Status::Infeasible {
            check!(
                failures,
                sol.certificate.is_none(),
                "{kind} ({}) {what}: a certificate without an infeasible status",
                sol.status
            );
            continue;
        }
        check!(
            failures,
            sol.contacts.is_empty() && sol.sigma.is_none() && sol.upper_bound.is_none(),
            "{kind} {what}: infeasible, yet forces or σ reported"
        );
        let Some(cert) = q.certificate(sol) else {
            failures.push(format!("{kind} {what}: infeasible without a certificate"));
            continue;
        };
        check!(
            failures,
            cert.proves_infeasible(),
            "{kind} {what}: certificate does not prove infeasibility (h_W(u) = {:.3e})",
            cert.support()
        );
        for (other, osol, v) in &q.answers {
            if let Some(v) = v {
                check!(
                    failures,
                    !contradicts(&cert, v, &d, m),
                    "{kind} {what}: infeasible, but {other} ({}) returned forces that pass \
                     verify: {v:?}",
                    osol.status
                );
            }
        }
    }

    // Certified bounds are mutually consistent.
    let lowers: Vec<(SolverKind, f64)> = q
        .answers
        .iter()
        .filter_map(|(k, s, _)| s.lower_bound.map(|b| (*k, b)))
        .collect();
    let uppers: Vec<(SolverKind, f64)> = q
        .answers
        .iter()
        .filter_map(|(k, s, _)| s.upper_bound.map(|b| (*k, b)))
        .collect();
    for (lk, lo) in &lowers {
        for (uk, up) in &uppers {
            check!(
                failures,
                *lo <= up * (1.0 + BOUND_ROUNDING),
                "{what}: lower bound {lo} of {lk} > upper bound {up} of {uk}"
            );
        }
    }

    // Solved answers: inside every other solver's certified interval, forces verified.
    for (kind, sol, v) in &q.answers {
        if sol.status != Status::Solved {
            continue;
        }
        let p = promise(*kind);
        let a = p.accuracy;
        let what = format!("{kind} (solved) {what}");
        let Some(sigma) = sol.sigma else {
            failures.push(format!("{what}: no σ"));
            continue;
        };
        check!(failures, sigma >= 0.0, "{what}: σ = {sigma} < 0");
        let max_lower = lowers
            .iter()
            .filter(|(k, _)| k != kind)
            .map(|(_, b)| *b)
            .fold(0.0, f64::max);
        let min_upper = uppers
            .iter()
            .filter(|(k, _)| k != kind)
            .map(|(_, b)| *b)
            .fold(f64::INFINITY, f64::min);
        let below = matches!(p.sigma, Sigma::Exact | Sigma::Inner);
        let above = matches!(p.sigma, Sigma::Exact | Sigma::Outer);
        if below {
            check!(
                failures,
                sigma >= max_lower * (1.0 - a - BOUND_ROUNDING),
                "{what}: σ {sigma} below another solver's certified lower bound {max_lower}"
            );
        }
        if above {
            check!(
                failures,
                sigma <= min_upper * (1.0 + a + BOUND_ROUNDING),
                "{what}: σ {sigma} above another solver's certified upper bound {min_upper}"
            );
        }
        if matches!(p.sigma, Sigma::Exact) && max_lower > 0.0 {
            let e = tally.worst_exact_deviation.entry(kind.name()).or_default();
            *e = e.max((sigma / max_lower - 1.0).abs());
        }
        match v {
            Some(v) => {
                check!(failures, v.residual <= a, "{what}: {v:?}");
                if p.feasible_forces {
                    check!(failures, v.cone_violation <= a, "{what}: {v:?}");
                }
            }
            None => failures.push(format!("{what}: solved without forces")),
        }
    }

    // Ray shooting on the wrenches another solver proves infeasible.
    if q.proven_infeasible() && !q.has_feasible_forces(1e-8) {
        let (_, rs, _) = q
            .answers
            .iter()
            .find(|(k, _, _)| *k == SolverKind::RayShooting)
            .expect("ray shooting is registered");
        let entry = tally
            .ray_shooting_on_infeasible
            .entry(q.case.family)
            .or_default();
        *entry.0.entry(rs.status.name()).or_default() += 1;
        entry.1.push(rs.iterations);
    }
    tally.queries += 1;
}

fn run_differential() -> (Tally, Vec<String>) {
    let cases = stress::cases(SEED, PER_FAMILY, WRENCHES);
    let mut tally = Tally::default();
    let mut failures = vec![];
    for case in &cases {
        for magnitude in Magnitude::ALL {
            let set = WrenchSet::new(&case.grasp, magnitude);
            let mut solvers = solvers_for(&case.grasp, magnitude);
            for w in &case.wrenches {
                let q = ask(case, magnitude, &set, &mut solvers, w);
                judge(&q, &mut tally, &mut failures);
            }
        }
    }
    (tally, failures)
}

fn quantile(sorted: &[usize], p: f64) -> usize {
    sorted[((sorted.len() as f64 * p).ceil() as usize).clamp(1, sorted.len()) - 1]
}

fn report(tally: &Tally) {
    eprintln!(
        "{} queries × {} solvers",
        tally.queries,
        SolverKind::ALL.len()
    );
    for kind in SolverKind::ALL {
        eprintln!("{kind}:");
        for family in Family::ALL {
            if let Some(s) = tally.statuses.get(&(kind.name(), family)) {
                let line: Vec<String> = s.iter().map(|(st, n)| format!("{st} {n}")).collect();
                eprintln!("  {:17} {}", family.name(), line.join(", "));
            }
        }
    }
    eprintln!(
        "worst |σ/max other lower − 1| of solved exact answers: {:?}",
        tally.worst_exact_deviation
    );
    eprintln!("ray-shooting on wrenches another solver proves infeasible:");
    let mut all = vec![];
    for (family, (statuses, pivots)) in &tally.ray_shooting_on_infeasible {
        let mut p = pivots.clone();
        p.sort_unstable();
        let line: Vec<String> = statuses.iter().map(|(s, n)| format!("{s} {n}")).collect();
        eprintln!(
            "  {:17} {} | pivots median {} p99 {} max {}",
            family.name(),
            line.join(", "),
            quantile(&p, 0.5),
            quantile(&p, 0.99),
            p[p.len() - 1]
        );
        all.extend(p);
    }
    if !all.is_empty() {
        all.sort_unstable();
        eprintln!(
            "  all: pivots median {} p99 {} max {}",
            quantile(&all, 0.5),
            quantile(&all, 0.99),
            all[all.len() - 1]
        );
    }
}

/// The counts of ray shooting's outcomes on proven-infeasible wrenches: (certified, total).
fn ray_shooting_certified(tally: &Tally) -> (usize, usize) {
    tally
        .ray_shooting_on_infeasible
        .values()
        .fold((0, 0), |(c, t), (s, p)| {
            (
                c + s.get(Status::Infeasible.name()).copied().unwrap_or(0),
                t + p.len(),
            )
        })
}

#[test]
fn every_solver_is_consistent_on_ill_conditioned_grasps() {
    let (tally, failures) = run_differential();
    report(&tally);
    assert!(tally.queries >= 2000, "{} queries", tally.queries);
    // The set must exercise what it is for: infeasible wrenches, and every family answered.
    let (_, infeasible) = ray_shooting_certified(&tally);
    assert!(
        infeasible >= 100,
        "only {infeasible} proven-infeasible wrenches"
    );
    assert!(
        failures.is_empty(),
        "{} failed checks:\n{}",
        failures.len(),
        failures.join("\n")
    );
    let (certified, total) = ray_shooting_certified(&tally);
    assert!(
        certified as f64 >= 0.995 * total as f64,
        "ray shooting certified {certified} of {total} proven-infeasible wrenches"
    );
}

#[test]
fn translating_a_grasp_and_its_wrench_changes_no_status_and_no_sigma() {
    // Each family's first draws, moved rigidly by up to 1000× their size in a random direction.
    let cases: Vec<StressCase> = stress::cases(SEED + 1, 5, 3);
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mut failures = vec![];
    let mut compared = 0;
    for case in &cases {
        let direction = Wrench::from_fn(|_, _| rng.random::<f64>() - 0.5);
        let direction = direction.fixed_rows::<3>(0).normalize();
        let times = 10f64.powf(rng.random_range(0.0..3.0));
        let offset: [f64; 3] = (direction * times * case.size).into();
        let moved = stress::translated(&case.grasp, offset);
        for magnitude in Magnitude::ALL {
            let mut here = solvers_for(&case.grasp, magnitude);
            let mut there = solvers_for(&moved, magnitude);
            for w in &case.wrenches {
                let w_moved = stress::translate_wrench(w, offset);
                for ((kind, a), (_, b)) in here.iter_mut().zip(there.iter_mut()) {
                    let (x, y) = (a.solve(w).unwrap(), b.solve(&w_moved).unwrap());
                    let what = format!(
                        "{kind} {} {magnitude} {:?} moved {times:.0}× its size: {} → {}",
                        case.label,
                        w.as_slice(),
                        x.status,
                        y.status
                    );
                    compared += 1;
                    check!(failures, x.status == y.status, "{what}");
                    if let (Status::Solved, Status::Solved, Some(s), Some(t)) =
                        (x.status, y.status, x.sigma, y.sigma)
                    {
                        let acc = promise(*kind).accuracy;
                        check!(
                            failures,
                            (s - t).abs() <= 2.0 * acc * s.max(t),
                            "{what}: σ {s} → {t}"
                        );
                    }
                }
            }
        }
    }
    eprintln!("{compared} answers compared before and after translation");
    assert!(
        failures.is_empty(),
        "{} changes:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn every_solver_answers_the_zero_wrench_with_zero_forces() {
    for case in stress::cases(SEED, 2, 0) {
        for magnitude in Magnitude::ALL {
            for (kind, mut p) in solvers_for(&case.grasp, magnitude) {
                let what = format!("{kind} {} {magnitude}", case.label);
                let sol = p.solve(&Wrench::zeros()).unwrap();
                assert_eq!(sol.status, Status::Solved, "{what}");
                assert_eq!(
                    sol.sigma,
                    Some(0.0),
                    "{what}: σ is exactly 0, never negative"
                );
                assert_eq!(sol.lower_bound, Some(0.0), "{what}");
                assert!(sol.upper_bound.is_none_or(|u| u == 0.0), "{what}");
                assert_eq!(sol.contacts.len(), case.grasp.len(), "{what}");
                assert!(
                    sol.components().iter().flatten().all(|x| *x == 0.0),
                    "{what}: {:?}",
                    sol.components()
                );
            }
        }
    }
}

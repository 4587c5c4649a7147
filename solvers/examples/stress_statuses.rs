//! Status counts of every registered solver on the seeded ill-conditioned grasps of
//! `grasp_solvers::stress`, per family, with what the certificates say about them:
//!
//! * how many `solved` answers sit outside another solver's certified interval, and how many
//!   `infeasible` answers are contradicted by another solver's verified forces;
//! * ray shooting's statuses and pivot counts on the wrenches another solver proves infeasible.
//!
//! Usage: `cargo run --release -p grasp-solvers --example stress_statuses [SEED [PER_FAMILY
//! [WRENCHES [FAMILY [MIN_CONTACTS]]]]]` (defaults 2026, 18, 4, every family, no minimum: the
//! 2,016 queries of the differential test).

use std::collections::BTreeMap;

use grasp_solvers::stress::{self, Family};
use grasp_solvers::{
    CommonSettings, Magnitude, Solution, SolverChoice, SolverKind, Status, SupportOracle, Wrench,
    WrenchSet, verify,
};

/// Residual and cone violation below which forces count as feasible.
const FEASIBLE: f64 = 1e-8;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |i: usize, default: u64| {
        args.get(i)
            .map_or(default, |a| a.parse().expect("numeric argument"))
    };
    let seed = number(0, 2026);
    let per_family = number(1, 18) as usize;
    let wrenches = number(2, 4) as usize;
    let only: Option<&str> = args.get(3).map(String::as_str);
    let min_contacts = number(4, 0) as usize;
    let cases: Vec<_> = stress::cases(seed, per_family, wrenches)
        .into_iter()
        .filter(|c| only.is_none_or(|f| c.family.name() == f) && c.grasp.len() >= min_contacts)
        .collect();

    // (solver, family) → status → count
    let mut counts: BTreeMap<(usize, usize), BTreeMap<&'static str, usize>> = BTreeMap::new();
    let mut wrong_solved = vec![0usize; SolverKind::ALL.len()];
    let mut wrong_infeasible = vec![0usize; SolverKind::ALL.len()];
    let mut worst_solved_gap = vec![0.0f64; SolverKind::ALL.len()];
    // The SOCP's solved answers: |σ − lower| / max(σ, lower), in units of its tolerance.
    let socp_tolerance = grasp_solvers::SocpSettings::default().tolerance;
    let mut socp_disagreement: Vec<f64> = vec![];
    // Ray shooting on the wrenches another solver proves infeasible: family → statuses, pivots.
    let mut rs_on_infeasible: BTreeMap<usize, (BTreeMap<&'static str, usize>, Vec<usize>)> =
        BTreeMap::new();
    let mut queries = 0;
    for case in &cases {
        let fam = Family::ALL.iter().position(|f| *f == case.family).unwrap();
        for magnitude in Magnitude::ALL {
            let set = WrenchSet::new(&case.grasp, magnitude);
            // A method may refuse a grasp at preparation (the hierarchy refuses grasps that are
            // not force closure, with a certificate): its queries are counted as refused.
            let mut solvers: Vec<_> = SolverKind::ALL
                .iter()
                .map(|&k| {
                    match SolverChoice::new(k, &CommonSettings::default())
                        .unwrap()
                        .prepare(&case.grasp, magnitude)
                    {
                        Ok(p) => Some(p),
                        Err(grasp_solvers::SolverError::NotForceClosure { .. }) => None,
                        Err(e) => panic!("{k}: {e}"),
                    }
                })
                .collect();
            for w in &case.wrenches {
                queries += 1;
                let answers: Vec<Solution> = solvers
                    .iter_mut()
                    .map(|p| match p {
                        Some(p) => p.solve(w).unwrap(),
                        None => Solution::with_status(Status::NumericalFailure),
                    })
                    .collect();
                let refused: Vec<bool> = solvers.iter().map(Option::is_none).collect();
                let d = set.scale_wrench(w);
                let feasible: Vec<bool> = answers
                    .iter()
                    .map(|a| {
                        !a.contacts.is_empty() && verify(&set, w, &a.contacts).passes(FEASIBLE)
                    })
                    .collect();
                let proven: Vec<bool> = answers
                    .iter()
                    .map(|a| a.status == Status::Infeasible && proves_infeasible(&set, &d, a))
                    .collect();
                let lowers: Vec<f64> = answers.iter().filter_map(|a| a.lower_bound).collect();
                let uppers: Vec<f64> = answers.iter().filter_map(|a| a.upper_bound).collect();
                let max_lower = lowers.iter().copied().fold(0.0, f64::max);
                let min_upper = uppers.iter().copied().fold(f64::INFINITY, f64::min);
                for (k, a) in answers.iter().enumerate() {
                    let status = if refused[k] {
                        "refused"
                    } else {
                        a.status.name()
                    };
                    *counts
                        .entry((k, fam))
                        .or_default()
                        .entry(status)
                        .or_default() += 1;
                    if refused[k] {
                        continue;
                    }
                    let exact = matches!(
                        SolverKind::ALL[k],
                        SolverKind::Socp | SolverKind::RayShooting
                    );
                    if a.status == Status::Solved && SolverKind::ALL[k] == SolverKind::Socp {
                        if let (Some(s), Some(lo)) = (a.sigma, a.lower_bound) {
                            socp_disagreement.push((s - lo).abs() / s.max(lo) / socp_tolerance);
                        }
                    }
                    if a.status == Status::Solved && exact {
                        let s = a.sigma.unwrap();
                        let gap = (s / max_lower - 1.0).max(1.0 - s / min_upper);
                        worst_solved_gap[k] = worst_solved_gap[k].max(gap);
                        if gap > 1e-6 {
                            wrong_solved[k] += 1;
                        }
                    }
                    let others_feasible = feasible
                        .iter()
                        .enumerate()
                        .any(|(j, f)| *f && j != k && SolverKind::ALL[j] != SolverKind::LpOuter);
                    if a.status == Status::Infeasible && others_feasible {
                        wrong_infeasible[k] += 1;
                    }
                }
                let rs = SolverKind::ALL
                    .iter()
                    .position(|k| *k == SolverKind::RayShooting)
                    .unwrap();
                if proven.iter().enumerate().any(|(j, p)| *p && j != rs)
                    && !feasible.iter().any(|f| *f)
                {
                    let e = rs_on_infeasible.entry(fam).or_default();
                    *e.0.entry(answers[rs].status.name()).or_default() += 1;
                    e.1.push(answers[rs].iterations);
                }
            }
        }
    }

    println!(
        "{} grasps ({per_family} drawn per family{}{}), {queries} queries (seed {seed}), every \
         solver at its default settings",
        cases.len(),
        only.map_or(String::new(), |f| format!(", only {f}")),
        if min_contacts > 0 {
            format!(", at least {min_contacts} contacts")
        } else {
            String::new()
        }
    );
    let statuses = [
        "solved",
        "reduced-accuracy",
        "infeasible",
        "iteration-limit",
        "stalled",
        "numerical-failure",
        "refused",
    ];
    for (k, kind) in SolverKind::ALL.iter().enumerate() {
        println!("\n{kind}: statuses per family");
        print!("{:18}", "family");
        for s in statuses {
            print!(" {s:>17}");
        }
        println!();
        let mut total = BTreeMap::new();
        for (f, family) in Family::ALL.iter().enumerate() {
            print!("{:18}", family.name());
            for s in statuses {
                let n = counts
                    .get(&(k, f))
                    .and_then(|c| c.get(s))
                    .copied()
                    .unwrap_or(0);
                *total.entry(s).or_insert(0) += n;
                print!(" {n:>17}");
            }
            println!();
        }
        print!("{:18}", "all");
        for s in statuses {
            print!(" {:>17}", total[s]);
        }
        println!();
        println!(
            "{kind}: {} `solved` outside the certified interval by > 1e-6 (worst {:.1e}); {} \
             `infeasible` where another solver returned forces passing verify at {FEASIBLE:.0e}",
            wrong_solved[k], worst_solved_gap[k], wrong_infeasible[k]
        );
    }
    socp_disagreement.sort_by(f64::total_cmp);
    if !socp_disagreement.is_empty() {
        let n = socp_disagreement.len();
        let q = |p: f64| socp_disagreement[((n as f64 * p).ceil() as usize).clamp(1, n) - 1];
        println!(
            "\nsocp solved answers ({n}): |σ − lower| / max(σ, lower) in units of the tolerance \
             {socp_tolerance:.0e}: median {:.2}, p99 {:.2}, max {:.2}",
            q(0.5),
            q(0.99),
            q(1.0)
        );
    }
    println!(
        "\nray-shooting on wrenches another solver proves infeasible (no solver has feasible forces):"
    );
    let mut all_pivots = vec![];
    for (f, (st, pivots)) in &rs_on_infeasible {
        let mut p = pivots.clone();
        p.sort_unstable();
        println!(
            "{:18} {:?}  pivots median {} p99 {} max {}",
            Family::ALL[*f].name(),
            st,
            p[p.len() / 2],
            p[(p.len() * 99).div_ceil(100).saturating_sub(1)],
            p[p.len() - 1]
        );
        all_pivots.extend(p);
    }
    all_pivots.sort_unstable();
    if !all_pivots.is_empty() {
        let n = all_pivots.len();
        let certified: usize = rs_on_infeasible
            .values()
            .map(|(st, _)| st.get("infeasible").copied().unwrap_or(0))
            .sum();
        println!(
            "{:18} {certified} of {n} certified infeasible ({:.1}%); pivots median {} p99 {} max {}",
            "all",
            100.0 * certified as f64 / n as f64,
            all_pivots[n / 2],
            all_pivots[(n * 99).div_ceil(100) - 1],
            all_pivots[n - 1]
        );
    }
}

/// A certificate `u` (grasp units) with `h_W(u) ≤ 1e-9 uᵀd/‖d‖` and `uᵀd ≥ 1e-6 ‖u‖‖d‖` in scaled
/// coordinates.
fn proves_infeasible(set: &WrenchSet, d: &Wrench, a: &Solution) -> bool {
    let Some(u) = a.certificate else { return false };
    let u = set
        .grasp()
        .frame()
        .direction_from_grasp_units(&Wrench::from(u));
    let ud = u.dot(d);
    ud >= 1e-6 * u.norm() * d.norm() && set.support_value(&u) <= 1e-9 * ud / d.norm()
}

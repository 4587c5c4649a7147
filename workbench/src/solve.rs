//! `graspbench solve`: minimum-σ forces for one grasp file and one wrench.

use grasp_solvers::registry::SavedPreparationError;
use grasp_solvers::{Grasp, PreparedGrasp, Solution, Status, Verification, verify};
use serde::Serialize;

use crate::cli::{Format, SolveArgs};
use crate::table::{Table, num, sci};

#[derive(Serialize)]
struct Report<'a> {
    grasp: Option<&'a str>,
    magnitude: &'static str,
    solver: &'static str,
    wrench: [f64; 6],
    relative_gap: Option<f64>,
    verification: Verification,
    #[serde(flatten)]
    solution: &'a Solution,
}

pub fn run(args: &SolveArgs) -> Result<(), String> {
    let grasp = Grasp::load(&args.grasp).map_err(|e| e.to_string())?;
    let choice = args
        .settings
        .choice(args.solver)
        .map_err(|e| format!("{}: {e}", args.solver))?;
    let mut prepared: Box<dyn PreparedGrasp> = match &args.hierarchy {
        Some(path) => choice
            .prepare_saved(&grasp, args.magnitude, path)
            .map_err(|e| match e {
                SavedPreparationError::NotSaved(_) => format!(
                    "--hierarchy is a saved hierarchy for --solver hierarchy, not for {}",
                    args.solver
                ),
                SavedPreparationError::Load(e) => format!("{}: {e}", path.display()),
                SavedPreparationError::Solver(e) => e.to_string(),
            })?,
        None => choice
            .prepare(&grasp, args.magnitude)
            .map_err(|e| e.to_string())?,
    };
    let solution = prepared.solve(&args.wrench).map_err(|e| e.to_string())?;
    let verification = verify(prepared.wrench_set(), &args.wrench, &solution.contacts);
    let report = Report {
        grasp: grasp.name.as_deref(),
        magnitude: args.magnitude.name(),
        solver: args.solver.name(),
        wrench: args.wrench.into(),
        relative_gap: solution.relative_gap(),
        verification,
        solution: &solution,
    };
    match args.format {
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
        ),
        Format::Text => print!("{}", text(&grasp, &report)),
    }
    Ok(())
}

fn text(grasp: &Grasp, r: &Report) -> String {
    let s = r.solution;
    let mut out = format!(
        "grasp {} ({} contacts), magnitude {}, solver {}\n",
        r.grasp.unwrap_or("(unnamed)"),
        grasp.len(),
        r.magnitude,
        r.solver
    );
    out += &format!(
        "status {}   σ {}   bounds [{}, {}]   iterations {}   oracle calls {}   time {:.0} µs\n",
        s.status,
        num(s.sigma),
        num(s.lower_bound),
        num(s.upper_bound),
        s.iterations,
        s.oracle_calls,
        s.time_us
    );
    if let Some(a) = s.accuracy {
        out += &match s.status {
            Status::Solved => format!("σ is within {} of σ* (certified)\n", sci(a)),
            Status::Approximate => format!(
                "approximate: σ* is certified in the bounds, {} apart (more than the accuracy {})\n",
                num(s.relative_gap()),
                sci(a)
            ),
            Status::Relaxed => {
                "relaxed: σ is a certified lower bound on σ*; the relaxation's forces \
                 below lie outside the friction cones\n"
                    .to_string()
            }
            _ => String::new(),
        };
    }
    if let Some(u) = s.certificate {
        out += &format!(
            "certificate u = [{}] (unit length, dual to grasp-unit wrenches): no contact force \
             has a positive component along u, but the wrench has (uᵀd = {})\n",
            u.map(|x| format!("{x:.4}")).join(", "),
            num(Some(
                u.iter().zip(&r.wrench).map(|(a, b)| a * b).sum::<f64>()
            ))
        );
    }
    if let Some(c) = s.closest_contact {
        out += &format!(
            "closest contact {}: reach along u {} (largest uᵀw over its forces of unit normal force)\n",
            c.contact,
            sci(c.reach)
        );
    }
    if !s.contacts.is_empty() {
        out += &format!(
            "verify: residual {}   cone violation {}   σ {}\n",
            sci(r.verification.residual),
            sci(r.verification.cone_violation),
            num(Some(r.verification.sigma))
        );
        let mut t = Table::new([
            "contact",
            "normal_force",
            "force_x",
            "force_y",
            "force_z",
            "spin",
        ]);
        for (i, c) in s.contacts.iter().enumerate() {
            t.row([
                i.to_string(),
                format!("{:.6}", c.normal_force),
                format!("{:.6}", c.force[0]),
                format!("{:.6}", c.force[1]),
                format!("{:.6}", c.force[2]),
                format!("{:.6}", c.spin),
            ]);
        }
        out += &t.render();
    }
    out
}

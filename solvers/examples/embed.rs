//! The library used from another crate, as the README's "Using the library" shows it (the code
//! between the README markers is the README's, checked by `tests/embed.rs`, which also runs this
//! program): a grasp, a hierarchy built offline and saved, loaded at a controller's start-up,
//! one wrench solved, a batch solved, and the same wrench by plain ray shooting.
//!
//! `cargo run --release -p grasp-solvers --example embed`. Another crate depends on the library
//! with `grasp-solvers = { path = "…/solvers" }` (or a git dependency) in its Cargo.toml.

// README: begin
use std::sync::Arc;

use grasp_solvers::hierarchy::{build, solve_batch};
use grasp_solvers::{
    Contact, ForceDistributor, Grasp, Hierarchy, HierarchyPrepared, HierarchySettings, Magnitude,
    PreparedGrasp, RayShooting, RayShootingSettings, Solution, Status, Wrench, verify,
};

/// Returns the hierarchy's and ray shooting's answers to the same wrench.
pub fn run(dir: &std::path::Path) -> Result<(Solution, Solution), Box<dyn std::error::Error>> {
    // Four soft fingers on the equator of a unit sphere: id, position, inward normal, μ, μ_s.
    let contacts = (0..4)
        .map(|i| {
            let a = i as f64 * std::f64::consts::FRAC_PI_2;
            let (s, c) = a.sin_cos();
            Contact::new(i, [c, s, 0.0], [-c, -s, 0.0], 0.6, 0.02)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let grasp = Grasp::new(contacts)?; // or Grasp::load(path) for a grasp file
    let magnitude = Magnitude::NormalSum;

    // Offline: build the polytope hierarchy and save it.
    let settings = HierarchySettings::default();
    let hierarchy = build(&grasp, magnitude, &settings)?;
    let path = dir.join("four-finger.gfh");
    hierarchy.save(&path)?;

    // At start-up: load it (refused if built for another grasp or magnitude) and prepare.
    let hierarchy = Arc::new(Hierarchy::load(&path, &grasp, magnitude)?);
    let mut prepared = HierarchyPrepared::new(hierarchy.clone(), settings)?;

    // Online: the resultant wrench the contacts must apply (w_res = −w_ext): hold 1 N up.
    let wrench = Wrench::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let mut answer = Solution::with_status(Status::NumericalFailure);
    prepared.solve_into(&wrench, &mut answer)?; // allocates nothing
    let check = verify(prepared.wrench_set(), &wrench, &answer.contacts);
    println!(
        "hierarchy: {} σ {:?}, residual {:.1e}, cone violation {:.1e}",
        answer.status, answer.sigma, check.residual, check.cone_violation
    );

    // A batch, spread over threads.
    let wrenches: Vec<Wrench> = (0..100)
        .map(|k| Wrench::new(0.0, 0.01 * k as f64, 1.0, 0.0, 0.0, 0.0))
        .collect();
    let mut answers = vec![Solution::with_status(Status::NumericalFailure); wrenches.len()];
    solve_batch(&hierarchy, &settings, &wrenches, &mut answers)?;
    let solved = answers
        .iter()
        .filter(|a| a.status == Status::Solved)
        .count();
    println!("batch: {solved} of {} solved", answers.len());

    // The same wrench by plain ray shooting (no offline step).
    let mut shooter =
        RayShooting::new(RayShootingSettings::default()).prepare(&grasp, magnitude)?;
    let plain = shooter.solve(&wrench)?;
    println!("ray shooting: {} σ {:?}", plain.status, plain.sigma);
    Ok((answer, plain))
}
// README: end

fn main() {
    let dir = std::env::temp_dir().join(format!("grasp-embed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    if let Err(e) = run(&dir) {
        eprintln!("embed: {e}");
        std::process::exit(1);
    }
}

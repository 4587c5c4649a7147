//! `graspbench bench --trajectory`: queries along a random walk, warm-started solvers beside cold
//! ones, every answer still within its tolerance of the reference.

use std::process::Command;

#[test]
fn warm_starts_along_a_trajectory_keep_the_accuracy_and_save_pivots() {
    let out = Command::new(env!("CARGO_BIN_EXE_graspbench"))
        .args([
            "bench",
            "--contacts",
            "4",
            "--grasps",
            "3",
            "--wrenches",
            "40",
            "--solvers",
            "socp,ray-shooting",
            "--tolerance",
            "1e-6",
            "--trajectory",
            "1e-4",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["trajectory_step"], 1e-4);
    let solvers = v["solvers"].as_array().unwrap();
    let names: Vec<&str> = solvers
        .iter()
        .map(|s| s["solver"].as_str().unwrap())
        .collect();
    // Clarabel has no warm start: the SOCP runs cold only.
    assert_eq!(names, ["socp", "ray-shooting", "ray-shooting+warm"]);
    let warm = &solvers[2];
    let cold = &solvers[1];
    assert_eq!(warm["solved"], warm["cases"]);
    // Certified to 1e-6, so within 1e-6 of σ* (the reference resolves ~1e-9).
    assert!(
        warm["max_rel_error"].as_f64().unwrap() <= 1.0e-6 + 1e-9,
        "{warm}"
    );
    // Steps of 1e-4 stay within the previous basis' certified facet most of the time.
    let (w, c) = (
        warm["median_iterations"].as_f64().unwrap(),
        cold["median_iterations"].as_f64().unwrap(),
    );
    assert!(w < c, "warm {w} vs cold {c} median pivots");
}

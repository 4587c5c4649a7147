//! The library-usage example (`examples/embed.rs`) runs, its two methods agree, and the README's
//! "Using the library" code is the example's, character for character.

#[allow(dead_code)]
#[path = "../examples/embed.rs"]
mod embed;

use grasp_solvers::Status;

#[test]
fn the_example_runs_and_its_methods_agree() {
    let dir = std::env::temp_dir().join(format!("grasp-embed-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (hierarchy, plain) = embed::run(&dir).expect("the example runs");
    assert_eq!(hierarchy.status, Status::Solved);
    assert_eq!(plain.status, Status::Solved);
    let (a, b) = (hierarchy.sigma.unwrap(), plain.sigma.unwrap());
    // Both certified to their default relative gap of 1e-6: within 2e-6 of each other.
    assert!((a - b).abs() <= 2e-6 * b, "{a} vs {b}");
    // Four fingers with μ = 0.6 on the equator holding 1 N along z, perpendicular to every
    // normal: only friction lifts, Σ μ f_n ≥ Σ |f_t| ≥ 1, so σ* = Σ f_n = 1/μ (equal shares).
    assert!((b - 1.0 / 0.6).abs() <= 1e-5 * b, "{b}");
}

/// The README's block is the example's code between its markers.
#[test]
fn the_readme_shows_the_example() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let example = std::fs::read_to_string(format!("{root}/solvers/examples/embed.rs")).unwrap();
    let readme = std::fs::read_to_string(format!("{root}/README.md")).unwrap();
    let code = example
        .split("// README: begin\n")
        .nth(1)
        .and_then(|s| s.split("// README: end").next())
        .expect("markers in the example");
    let section = readme
        .split("## Using the library")
        .nth(1)
        .expect("a README section 'Using the library'");
    let block = section
        .split("```rust\n")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .expect("a rust block in the section");
    assert_eq!(
        block, code,
        "README's 'Using the library' differs from solvers/examples/embed.rs"
    );
}

//! Helpers shared by the workbench's integration tests.
#![allow(dead_code)]

use std::path::Path;
use std::process::Output;

/// Every store file of a results folder with the timing columns blanked.
pub fn contents(dir: &Path) -> Vec<(String, Vec<Vec<String>>)> {
    // The journal's checksums cover the timing columns of the task's lines, so they vary too.
    let timing = [
        "time_us",
        "prepare_us",
        "elapsed_ms",
        "rows_fnv",
        "traces_fnv",
        "prepares_fnv",
        "prepare_traces_fnv",
    ];
    [
        "rows.csv",
        "traces.csv",
        "prepare.csv",
        "prepare_trace.csv",
        "tasks.csv",
    ]
    .iter()
    .map(|name| {
        let mut r = csv::Reader::from_path(dir.join(name)).unwrap();
        let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        let rows = r
            .records()
            .map(|rec| {
                rec.unwrap()
                    .iter()
                    .zip(&header)
                    .map(|(v, h)| {
                        if timing.contains(&h.as_str()) {
                            String::new()
                        } else {
                            v.to_string()
                        }
                    })
                    .collect()
            })
            .collect();
        (name.to_string(), rows)
    })
    .collect()
}

/// Asserts a failure with one line on stderr containing every needle.
pub fn fails_with(out: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "expected failure, stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "not one line: {stderr}"
    );
    for n in needles {
        assert!(stderr.contains(n), "'{n}' not in: {stderr}");
    }
}

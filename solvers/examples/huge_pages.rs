//! Build and load time, retained bytes, resident memory and huge pages of the benchmark's
//! hierarchies (results/2026-12-17-pages): the benchmark's draw (`GraspSampler::default()`, seed
//! 1, 20 grasps of 4 contacts) per magnitude — each grasp built, saved to bytes and loaded back,
//! and the twenty loaded hierarchies then held at once. Prints one CSV row per magnitude: the
//! median build and load time (ms), `Hierarchy::memory_bytes` summed over the twenty (MiB), and
//! what holding them added to the process's resident set and to its `AnonHugePages`
//! (/proc/self/smaps_rollup, MiB). Uses the public API only, so the same file runs against an
//! older library (the "before" of run.sh).
//!
//! `cargo run --release -p grasp-solvers --example huge_pages [-- MAGNITUDE…]`

use std::time::Instant;

use grasp_solvers::Magnitude;
use grasp_solvers::hierarchy::{Hierarchy, HierarchySettings, build};
use grasp_solvers::random::GraspSampler;

/// A `kB` field of a /proc file, in MiB (0 when missing: not Linux).
fn proc_mib(file: &str, field: &str) -> f64 {
    let text = std::fs::read_to_string(file).unwrap_or_default();
    text.lines()
        .find_map(|l| l.strip_prefix(field))
        .and_then(|rest| {
            rest.trim()
                .trim_end_matches("kB")
                .trim()
                .parse::<f64>()
                .ok()
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let magnitudes: Vec<Magnitude> = if args.is_empty() {
        vec![Magnitude::NormalSum, Magnitude::NormalMax]
    } else {
        args.iter().map(|a| a.parse().expect("magnitude")).collect()
    };
    let grasps = GraspSampler::default().sample_many(1, 20).expect("grasps");
    let settings = HierarchySettings::default();
    println!(
        "magnitude,leaves_median,build_ms_median,load_ms_median,memory_bytes_mib,rss_added_mib,anon_huge_added_mib"
    );
    for magnitude in magnitudes {
        let (mut build_ms, mut load_ms, mut leaves) = (Vec::new(), Vec::new(), Vec::new());
        let mut files = Vec::new();
        for g in &grasps {
            let t = Instant::now();
            let h = build(&g.grasp, magnitude, &settings).expect("builds");
            build_ms.push(t.elapsed().as_secs_f64() * 1e3);
            leaves.push(h.leaf_count() as f64);
            files.push(h.to_bytes());
        }
        let rss0 = proc_mib("/proc/self/status", "VmRSS:");
        let huge0 = proc_mib("/proc/self/smaps_rollup", "AnonHugePages:");
        let mut held: Vec<Hierarchy> = Vec::new();
        for (g, bytes) in grasps.iter().zip(&files) {
            let t = Instant::now();
            let h = Hierarchy::from_bytes(bytes, &g.grasp, magnitude).expect("loads");
            load_ms.push(t.elapsed().as_secs_f64() * 1e3);
            held.push(h);
        }
        let rss = proc_mib("/proc/self/status", "VmRSS:") - rss0;
        let huge = proc_mib("/proc/self/smaps_rollup", "AnonHugePages:") - huge0;
        let memory: usize = held.iter().map(Hierarchy::memory_bytes).sum();
        println!(
            "{magnitude},{},{:.1},{:.1},{:.1},{:.1},{:.1}",
            median(leaves),
            median(build_ms),
            median(load_ms),
            memory as f64 / (1 << 20) as f64,
            rss,
            huge
        );
    }
}

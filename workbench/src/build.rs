//! `graspbench build`: the polytope hierarchy of one grasp and magnitude, built offline and saved,
//! with a summary of the build and of loading the file back (what a controller's start-up costs).

use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::time::Instant;

use grasp_solvers::hierarchy::{BuildReport, build_observed};
use grasp_solvers::hull::Hull;
use grasp_solvers::{Grasp, Hierarchy, HierarchySettings};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;

use crate::cli::{BuildArgs, Format};

#[derive(Serialize)]
struct Summary<'a> {
    grasp: Option<&'a str>,
    magnitude: &'static str,
    epsilon: f64,
    out: String,
    file_bytes: usize,
    load_ms: f64,
    #[serde(flatten)]
    report: &'a BuildReport,
}

/// The build's progress on stderr when it is a terminal (as `sweep`'s): the share of the budget
/// nearest to stopping the build, in per mille. A build can stop earlier, at its target ε, which
/// no bar can foresee.
fn progress_bar(settings: &HierarchySettings) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(1000),
        if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {percent}% of a budget  {msg}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_message(format!(
        "budgets {} facets, {:.0} MiB, {} s",
        settings.max_facets,
        settings.max_memory_bytes as f64 / (1024.0 * 1024.0),
        settings.max_build_seconds
    ));
    bar
}

/// Per mille of the budget (facets, memory of the hull, time) nearest to stopping the build.
fn budget_used(settings: &HierarchySettings, hull: &Hull, started: Instant) -> u64 {
    let shares = [
        hull.live_count() as f64 / settings.max_facets as f64,
        hull.memory_bytes() as f64 / settings.max_memory_bytes as f64,
        started.elapsed().as_secs_f64() / settings.max_build_seconds,
    ];
    (shares.into_iter().fold(0.0, f64::max).min(1.0) * 1000.0) as u64
}

pub fn run(args: &BuildArgs) -> Result<(), String> {
    let grasp = Grasp::load(&args.grasp).map_err(|e| e.to_string())?;
    let mut settings = HierarchySettings {
        trace_build: args.trace.is_some(),
        ..Default::default()
    };
    settings.epsilon = args.epsilon;
    settings.max_facets = args.max_facets;
    settings.max_memory_bytes = (args.max_memory_mib * 1024.0 * 1024.0) as usize;
    settings.max_build_seconds = args.max_seconds;
    let bar = progress_bar(&settings);
    let started = Instant::now();
    let mut insertions = 0usize;
    let hierarchy = build_observed(&grasp, args.magnitude, &settings, &mut |hull| {
        insertions += 1;
        if insertions % 64 == 1 {
            bar.set_position(budget_used(&settings, hull, started));
            bar.set_message(format!(
                "{} facets, {} points",
                hull.live_count(),
                hull.points().len()
            ));
        }
    });
    bar.finish_and_clear();
    let hierarchy = hierarchy.map_err(|e| e.to_string())?;
    hierarchy.save(&args.out).map_err(|e| e.to_string())?;
    // Read it back as a controller would, timing it; this also proves the file is sound.
    let start = Instant::now();
    let loaded = Hierarchy::load(&args.out, &grasp, args.magnitude)
        .map_err(|e| format!("{}: reading back: {e}", args.out.display()))?;
    let load_ms = start.elapsed().as_secs_f64() * 1e3;
    if loaded.leaf_count() != hierarchy.leaf_count() {
        return Err(format!("{}: read back differently", args.out.display()));
    }
    let file_bytes = std::fs::metadata(&args.out).map_or(0, |m| m.len() as usize);
    let report = hierarchy.report();
    if let Some(path) = &args.trace {
        let file =
            File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        let mut w = BufWriter::new(file);
        let mut write = || -> std::io::Result<()> {
            writeln!(
                w,
                "insertions,vertices,facets,worst_gap,median_gap,time_ms,memory_bytes"
            )?;
            for r in &report.trace {
                writeln!(
                    w,
                    "{},{},{},{},{},{:.3},{}",
                    r.insertions,
                    r.vertices,
                    r.facets,
                    r.worst_gap,
                    r.median_gap,
                    r.time_ms,
                    r.memory_bytes
                )?;
            }
            w.flush()
        };
        write().map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let stripped = BuildReport {
        trace: Vec::new(),
        ..report.clone()
    };
    let summary = Summary {
        grasp: grasp.name.as_deref(),
        magnitude: args.magnitude.name(),
        epsilon: settings.epsilon_for(args.magnitude),
        out: args.out.display().to_string(),
        file_bytes,
        load_ms,
        report: &stripped,
    };
    match args.format {
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?
        ),
        Format::Text => println!(
            "{} under {}, ε {}: stopped at {} after {} insertions; {} vertices, {} facets ({} created), \
             worst certified gap {:.4}, {} refused; build {:.1} ms, {:.1} MiB; wrote {} ({} bytes), \
             loaded back in {:.2} ms",
            summary.grasp.unwrap_or("(unnamed grasp)"),
            summary.magnitude,
            summary.epsilon,
            serde_json::to_value(report.stop)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default(),
            report.insertions,
            report.vertices,
            report.facets,
            report.facets_created,
            report.worst_gap,
            report.refused,
            report.build_ms,
            report.memory_bytes as f64 / (1024.0 * 1024.0),
            summary.out,
            file_bytes,
            load_ms
        ),
    }
    Ok(())
}

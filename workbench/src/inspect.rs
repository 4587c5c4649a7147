//! `graspbench inspect FILE.gfh`: what a saved hierarchy was built for — grasp (name,
//! fingerprints, contact count), magnitude, ε asked and reached, facets, leaves, memory, format
//! version, build settings — read from the file's header and records through
//! [`Hierarchy::inspect`] (the format lives in `grasp_solvers::hierarchy::store` alone). With
//! `--grasp` it also says whether the file serves that grasp under `--magnitude` and, when not,
//! which of grasp, contact order or magnitude differs.

use grasp_solvers::hierarchy::HierarchyInfo;
use grasp_solvers::{Grasp, Hierarchy};
use serde::Serialize;

use crate::cli::{Format, InspectArgs};

#[derive(Serialize)]
struct Summary<'a> {
    file: String,
    format_version: u32,
    file_bytes: usize,
    fingerprint: String,
    grasp: Option<&'a str>,
    contacts: usize,
    grasp_fingerprint: String,
    contact_set_fingerprint: String,
    magnitude: &'static str,
    epsilon_target: f64,
    epsilon_reached: f64,
    stop: serde_json::Value,
    facets: usize,
    leaves: usize,
    facets_created: usize,
    vertices: usize,
    insertions: usize,
    memory_bytes: usize,
    build_ms: f64,
    settings: serde_json::Value,
    /// With `--grasp`: `null` when the file serves it, else why not.
    #[serde(skip_serializing_if = "Option::is_none")]
    check: Option<Check>,
}

#[derive(Serialize)]
struct Check {
    grasp: String,
    magnitude: &'static str,
    matches: bool,
    mismatch: Option<String>,
}

pub fn run(args: &InspectArgs) -> Result<(), String> {
    let info: HierarchyInfo =
        Hierarchy::inspect(&args.file).map_err(|e| with_path(&args.file, &e.to_string()))?;
    let b = &info.built_for;
    let check = match &args.grasp {
        None => None,
        Some(path) => {
            let grasp = Grasp::load(path).map_err(|e| e.to_string())?;
            let magnitude = args.magnitude.unwrap_or(b.magnitude);
            let mismatch = b.mismatch(&grasp, magnitude).map(|m| m.to_string());
            Some(Check {
                grasp: path.display().to_string(),
                magnitude: magnitude.name(),
                matches: mismatch.is_none(),
                mismatch,
            })
        }
    };
    let r = &info.report;
    let summary = Summary {
        file: args.file.display().to_string(),
        format_version: info.version,
        file_bytes: info.file_bytes,
        fingerprint: format!("{:016x}", info.fingerprint),
        grasp: b.grasp.as_deref(),
        contacts: b.contacts,
        grasp_fingerprint: format!("{:016x}", b.grasp_fingerprint),
        contact_set_fingerprint: format!("{:016x}", b.contact_set_fingerprint),
        magnitude: b.magnitude.name(),
        epsilon_target: info.settings.epsilon_for(b.magnitude),
        epsilon_reached: r.worst_gap,
        stop: serde_json::to_value(r.stop).map_err(|e| e.to_string())?,
        facets: r.facets,
        leaves: r.facets,
        facets_created: r.facets_created,
        vertices: r.vertices,
        insertions: r.insertions,
        memory_bytes: r.memory_bytes,
        build_ms: r.build_ms,
        settings: serde_json::to_value(info.settings).map_err(|e| e.to_string())?,
        check,
    };
    match args.format {
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?
        ),
        Format::Text => print!("{}", text(&summary, &info)),
    }
    match &summary.check {
        Some(Check {
            mismatch: Some(m), ..
        }) => Err(format!(
            "{} does not serve {}: {m}",
            args.file.display(),
            args.grasp
                .as_ref()
                .map_or(String::new(), |p| p.display().to_string())
        )),
        _ => Ok(()),
    }
}

fn with_path(path: &std::path::Path, message: &str) -> String {
    if message.starts_with(&path.display().to_string()) {
        message.to_string()
    } else {
        format!("{}: {message}", path.display())
    }
}

fn text(s: &Summary, info: &HierarchyInfo) -> String {
    let settings = &info.settings;
    let mib = |b: usize| b as f64 / (1024.0 * 1024.0);
    let mut out = format!(
        "{}: hierarchy file, format version {}, {} bytes, fingerprint {}\n",
        s.file, s.format_version, s.file_bytes, s.fingerprint
    );
    out += &format!(
        "built for: grasp {} ({} contacts; fingerprint {} in order, {} in any order), magnitude {}\n",
        s.grasp.unwrap_or("(unnamed)"),
        s.contacts,
        s.grasp_fingerprint,
        s.contact_set_fingerprint,
        s.magnitude
    );
    out += &format!(
        "build: ε target {}, reached {:.4} (worst certified facet gap); stopped at {}; {} facets \
         (leaves), {} created, {} vertices, {} insertions; {:.2} MiB; {:.1} ms\n",
        s.epsilon_target,
        s.epsilon_reached,
        s.stop.as_str().unwrap_or("?"),
        s.facets,
        s.facets_created,
        s.vertices,
        s.insertions,
        mib(s.memory_bytes),
        s.build_ms
    );
    out += &format!(
        "settings: budgets {} facets, {:.1} MiB, {} s; {} seeds; queries: locator {}, tolerance {}, \
         max iterations {}\n",
        settings.max_facets,
        mib(settings.max_memory_bytes),
        settings.max_build_seconds,
        settings.seeds,
        settings.locator.name(),
        settings.tolerance,
        settings.max_iterations
    );
    if let Some(c) = &s.check {
        out += &match &c.mismatch {
            None => format!(
                "check: serves {} under {} (solve --solver hierarchy --hierarchy {})\n",
                c.grasp, c.magnitude, s.file
            ),
            Some(m) => format!(
                "check: does not serve {} under {}: {m}\n",
                c.grasp, c.magnitude
            ),
        };
    }
    out
}

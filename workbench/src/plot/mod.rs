//! `graspbench plot RESULTS --out DIR`: the paper's figures as SVG, from a results folder a sweep
//! wrote — never from numbers typed in.
//!
//! [`figures`] has one function per figure (fixed file names, listed there), [`canvas`] draws
//! them with plotters' SVG backend and its built-in text, [`data`] reads the folder and computes
//! medians and p10–p90 ranges. Each figure is written as `DIR/<name>.svg` with the numbers it
//! draws as `<name>.csv` (to `--tables`, default `DIR`): per panel and series, x, the median y,
//! its p10 and p90, the x range where x is measured too, and the sample count. A figure whose
//! data the folder does not hold is skipped with a one-line note, never drawn empty.

pub mod canvas;
pub mod data;
pub mod figures;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::cli::PlotArgs;
use crate::results::Results;
use crate::store::write_atomic;
use canvas::Figure;
use figures::FigureOutcome;

/// What `plot` did with one figure.
#[derive(Debug, Clone, PartialEq)]
pub enum Written {
    /// The SVG and its data table.
    Figure {
        /// File stem.
        name: String,
        /// The SVG.
        svg: PathBuf,
        /// Its data table.
        csv: PathBuf,
    },
    /// Not drawn, and why.
    Skipped {
        /// File stem.
        name: String,
        /// One line.
        reason: String,
    },
}

/// The numbers a figure draws, as CSV.
pub fn figure_csv(fig: &Figure) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let head = [
        "panel", "series", "x", "y", "y_p10", "y_p90", "x_p10", "x_p90", "n",
    ];
    w.write_record(head).map_err(|e| e.to_string())?;
    let num = |v: Option<f64>| {
        v.filter(|x| !x.is_nan())
            .map(|x| format!("{x}"))
            .unwrap_or_default()
    };
    for p in &fig.panels {
        for s in &p.series {
            for pt in &s.points {
                w.write_record([
                    p.title.clone(),
                    s.label.clone(),
                    if s.horizontal {
                        String::new()
                    } else {
                        num(Some(pt.x))
                    },
                    num(Some(pt.y)),
                    num(pt.y_range.map(|r| r.0)),
                    num(pt.y_range.map(|r| r.1)),
                    num(pt.x_range.map(|r| r.0)),
                    num(pt.x_range.map(|r| r.1)),
                    pt.n.to_string(),
                ])
                .map_err(|e| e.to_string())?;
            }
        }
    }
    w.into_inner().map_err(|e| e.to_string())
}

/// Draws every figure of the results folder `results` into `out` (tables into `tables`).
pub fn plot_folder(results: &Path, out: &Path, tables: &Path) -> Result<Vec<Written>, String> {
    let r = Results::load(results)?;
    for (dir, flag) in [(out, "--out"), (tables, "--tables")] {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("{flag}: cannot create {}: {e}", dir.display()))?;
    }
    let mut written = Vec::new();
    for (name, draw) in figures::ALL {
        match draw(&r) {
            FigureOutcome::Drawn(fig) => {
                let svg = out.join(format!("{name}.svg"));
                let csv = tables.join(format!("{name}.csv"));
                write_atomic(&svg, fig.to_svg()?.as_bytes())?;
                write_atomic(&csv, &figure_csv(&fig)?)?;
                written.push(Written::Figure {
                    name: name.to_string(),
                    svg,
                    csv,
                });
            }
            FigureOutcome::Skipped(reason) => written.push(Written::Skipped {
                name: name.to_string(),
                reason,
            }),
        }
    }
    Ok(written)
}

/// One line per figure.
pub fn summary(written: &[Written]) -> String {
    let mut s = String::new();
    for w in written {
        match w {
            Written::Figure { svg, csv, .. } => {
                let _ = writeln!(s, "wrote {} ({})", svg.display(), csv.display());
            }
            Written::Skipped { name, reason } => {
                let _ = writeln!(s, "skipped {name}: {reason}");
            }
        }
    }
    s
}

pub fn run(a: &PlotArgs) -> Result<(), String> {
    let tables = a.tables.clone().unwrap_or_else(|| a.out.clone());
    let written = plot_folder(&a.results, &a.out, &tables)?;
    print!("{}", summary(&written));
    Ok(())
}

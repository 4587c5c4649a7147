//! Figure 5: relative error against query time for every run (the Pareto view).

use super::*;

/// A family of runs for the Pareto view: one solver (and, for the hierarchy, own answer or
/// refined), its runs differing in the settings the config gave.
fn families(r: &Results) -> Vec<(String, Vec<&RunRecord>)> {
    let mut out: Vec<(String, Vec<&RunRecord>)> = Vec::new();
    for run in &r.runs {
        let family = match run.solver {
            SolverKind::Hierarchy if is_own_answer(run) => "hierarchy, own answer".to_string(),
            SolverKind::Hierarchy => "hierarchy, refined".to_string(),
            s => solver_name(s).to_string(),
        };
        match out.iter_mut().find(|(f, _)| *f == family) {
            Some((_, v)) => v.push(run),
            None => out.push((family, vec![run])),
        }
    }
    for (name, runs) in &mut out {
        // Name the settings that vary within the family: "ray shooting (tolerance 1e-2 … 1e-9)".
        let mut keys: Vec<&str> = runs
            .iter()
            .flat_map(|r| r.overrides.keys().map(String::as_str))
            .collect();
        keys.sort_unstable();
        keys.dedup();
        let mut parts = Vec::new();
        for k in keys {
            if k == "tolerance" && name.starts_with("hierarchy, own") {
                continue;
            }
            let mut vals: Vec<f64> = runs.iter().filter_map(|r| r.number(k)).collect();
            vals.sort_by(f64::total_cmp);
            vals.dedup();
            let what = match k {
                "epsilon" => "ε",
                "generators" => "K",
                other => other,
            };
            if !vals.is_empty() {
                parts.push(format!(
                    "{what} {}",
                    vals.iter()
                        .map(|v| short(*v))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
        }
        if !parts.is_empty() {
            *name = format!("{name} ({})", parts.join("; "));
        }
    }
    out
}

/// Figure 5: relative error against time for every run, and the iterative solvers by iteration.
pub fn time_to_accuracy(r: &Results) -> FigureOutcome {
    if r.rows.iter().all(|row| row.rel_error.is_none()) {
        return skip("no row has a relative error (every reference failed)");
    }
    let fams = families(r);
    let mags = magnitudes_with(r, |m| r.rows.iter().any(|row| row.magnitude == m));
    let markers = [
        Marker::Circle,
        Marker::Square,
        Marker::Triangle,
        Marker::Cross,
        Marker::Ring,
    ];
    let mut clamped = false;
    let mut traced = false;
    let mut panels = Vec::new();
    for m in &mags {
        let mut series = Vec::new();
        for (i, (name, runs)) in fams.iter().enumerate() {
            let mut pts = Vec::new();
            for run in runs {
                let rows: Vec<_> = r
                    .cold_rows(&run.label, Some(*m))
                    .filter(|row| answered(row.status) && row.rel_error.is_some())
                    .collect();
                let times: Vec<f64> = rows.iter().map(|row| row.time_us).collect();
                let errs: Vec<f64> = rows
                    .iter()
                    .map(|row| {
                        let e = row.rel_error.unwrap_or(f64::NAN);
                        clamped |= e < ERROR_FLOOR;
                        e.max(ERROR_FLOOR)
                    })
                    .collect();
                pts.extend(point2(&times, &errs));
            }
            pts.sort_by(|a, b| a.x.total_cmp(&b.x));
            if !pts.is_empty() {
                series.push(Series::new(
                    name.clone(),
                    Style {
                        width: 1,
                        ..Style::line(colour(i)).with_marker(markers[i % markers.len()])
                    },
                    pts,
                    Range::Bars,
                ));
            }
        }
        // After k iterations: budget traces (the time of a solve with iteration limit k) and
        // native traces (time since the start of the solve), per traced solve, then medians.
        type Solve = (usize, String, QueryKind, usize, Option<usize>);
        // (solver, source) → solve → its steps (k, time, error).
        type Steps = BTreeMap<Solve, Vec<(f64, f64, f64)>>;
        let mut k_series: BTreeMap<(String, String), Steps> = BTreeMap::new();
        for t in r
            .traces
            .iter()
            .filter(|t| &t.magnitude == m && t.mode == Mode::Cold)
        {
            let Some(run) = r.run(&t.run) else { continue };
            if t.source == "facet" || !run.is_default() {
                continue;
            }
            let k = if t.source == "budget" {
                t.k
            } else {
                t.iterations
            };
            let e = t.rel_error.map_or(f64::INFINITY, |e| {
                clamped |= e < ERROR_FLOOR;
                e.max(ERROR_FLOOR)
            });
            k_series
                .entry((run.solver.name().to_string(), t.source.clone()))
                .or_default()
                .entry((t.task, t.run.clone(), t.query_kind, t.query, t.step))
                .or_default()
                .push((k as f64, t.time_us, e));
        }
        for (j, ((solver, source), solves)) in k_series.iter().enumerate() {
            let seqs: Vec<Vec<(f64, f64, f64)>> = solves.values().cloned().collect();
            let pts = by_step_pairs(&seqs, 1);
            if pts.len() < 2 {
                continue;
            }
            let what = if source == "budget" {
                "after k interior-point iterations"
            } else {
                "after k iterations (trace)"
            };
            // Keyed by name so that the series keep the order of the names.
            let solver: SolverKind = solver.parse().expect("written from a SolverKind");
            let c = fams
                .iter()
                .position(|(f, _)| f.starts_with(solver_name(solver)))
                .unwrap_or(4 + j);
            traced = true;
            series.push(Series::new(
                format!("{}, {what}", solver_name(solver)),
                Style::dashed(colour(c)),
                pts,
                Range::None,
            ));
        }
        panels.push(Panel::fitted(
            m.name(),
            ("time per query (µs)", ScaleChoice::Log),
            ("relative error |σ − σ*|/σ*", ScaleChoice::Log),
            series,
        ));
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("no successful cold query with a relative error");
    }
    share_axis_types(&mut panels);
    let mut caption = vec![
        "Markers: one run each (a solver with one setting), median time and median error over its cold queries (directions and task wrenches), bars p10–p90; failures left out (see the report's success rates).".to_string(),
    ];
    if traced {
        caption.push("Dashed: the default runs' convergence traces, medians over traced queries after k iterations (SOCP and LPs: a solve with iteration limit k; ray shooting: time since the start).".into());
    }
    let close = coinciding(&panels, "ray shooting", "hierarchy, refined");
    if !close.is_empty() {
        caption.push(format!(
            "Ray shooting and the refined hierarchy meet ({}): both end in the same engine's Newton polish, which lands near machine precision whatever the requested tolerance, and the hierarchy's start saves only a few pivots — so their markers overlap.",
            close.join(", ")
        ));
    }
    if clamped {
        caption.push(format!(
            "Errors below {} are drawn at {} (a log axis has no zero).",
            short(ERROR_FLOOR),
            short(ERROR_FLOOR)
        ));
    }
    caption.push(format!("Data: {}.", r.source));
    FigureOutcome::Drawn(Figure {
        name: "time-to-accuracy".into(),
        title: "Time to accuracy: relative error against query time".into(),
        columns: grid(panels.len()),
        // One panel is tall enough for the legend beside it; a grid puts it below.
        legend: if panels.len() == 1 {
            LegendPlace::Right
        } else {
            LegendPlace::Below
        },
        panels,
        panel_size: GRID_PANEL,
        caption,
    })
}

/// Panels where a marker of the family starting with `a` lies within a factor 1.5 in time and 10
/// in error of one of the family starting with `b`: their titles.
fn coinciding(panels: &[Panel], a: &str, b: &str) -> Vec<String> {
    let mut out = Vec::new();
    for p in panels {
        let points = |f: &str| -> Vec<Point> {
            p.series
                .iter()
                .filter(|s| s.label.starts_with(f) && s.style.marker.is_some())
                .flat_map(|s| s.points.iter().copied())
                .collect()
        };
        let (pa, pb) = (points(a), points(b));
        let near = pa.iter().any(|u| {
            pb.iter()
                .any(|v| (u.x / v.x).ln().abs() < 1.5f64.ln() && (u.y / v.y).log10().abs() < 1.0)
        });
        if near {
            out.push(p.title.clone());
        }
    }
    out
}

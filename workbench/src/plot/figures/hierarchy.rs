//! The hierarchy's figures: convergence of the build (figure 1), query time against facets
//! (figure 2) and the build's cost (figure 3).

use super::*;

/// Figure 1: certified gap and true error against build insertions, per magnitude.
pub fn hierarchy_convergence(r: &Results) -> FigureOutcome {
    let traces = r.build_traces(SolverKind::Hierarchy);
    if traces.is_empty() {
        return skip(
            "no hierarchy build traces in prepare_trace.csv (a hierarchy run with trace_preparation = true records them)",
        );
    }
    let builds = Builds::new(r, &traces);
    let longest = longest_per_task(&traces);
    let own: Vec<&RunRecord> = r
        .runs_of(SolverKind::Hierarchy)
        .filter(|h| is_own_answer(h))
        .collect();
    let mags = magnitudes_with(r, |m| longest.iter().any(|t| t.magnitude == m));
    let mut panels = Vec::new();
    let mut grasps = 0;
    let mut markers = false;
    let mut short_of_target: Vec<String> = Vec::new();
    for m in &mags {
        let mine: Vec<&&BuildTrace> = longest.iter().filter(|t| &t.magnitude == m).collect();
        grasps = grasps.max(mine.len());
        let worst: Vec<Vec<(f64, f64)>> = mine
            .iter()
            .map(|t| t.series("insertions", "worst_gap"))
            .collect();
        let median: Vec<Vec<(f64, f64)>> = mine
            .iter()
            .map(|t| t.series("insertions", "median_gap"))
            .collect();
        let mut series = vec![
            Series::new(
                "worst certified gap, probe directions",
                Style::line(colour(2)),
                by_step(&worst, 1),
                Range::Band,
            ),
            Series::new(
                "median certified gap, probe directions",
                Style::line(colour(1)),
                by_step(&median, 1),
                Range::Band,
            ),
        ];
        // Per own-answer run (one ε): its located gaps and errors at its builds' insertions.
        let mut per_eps: Vec<(f64, Point, Point)> = Vec::new();
        for run in &own {
            let rows: Vec<_> = r
                .cold_rows(&run.label, Some(*m))
                .filter(|row| answered(row.status))
                .collect();
            let xs: Vec<f64> = rows
                .iter()
                .filter_map(|row| builds.get(row.task, run).map(|b| b.0))
                .collect();
            if xs.len() != rows.len() || rows.is_empty() {
                continue;
            }
            let gaps = values(rows.iter().copied(), |row| row.located_gap);
            let errs = values(rows.iter().copied(), |row| {
                row.rel_error.map(|e| e.max(ERROR_FLOOR))
            });
            let eps = run.number("epsilon").unwrap_or(f64::NAN);
            // A build that stopped at a budget: some located facet's gap is above its ε.
            let worst = rows
                .iter()
                .filter_map(|row| row.located_gap)
                .fold(0.0, f64::max);
            if eps.is_finite() && worst > eps * (1.0 + 1e-9) {
                short_of_target.push(format!("{m} at ε {}", short(eps)));
            }
            if let (Some(g), Some(e)) = (point2(&xs, &gaps), point2(&xs, &errs)) {
                per_eps.push((eps, g, e));
            }
        }
        per_eps.sort_by(|a, b| a.1.x.total_cmp(&b.1.x).then(b.0.total_cmp(&a.0)));
        // Runs whose builds ended at the same insertion count drew the same hierarchy (the
        // smaller ε's build stopped at a budget): one note names every ε of the marker.
        let mut notes = Vec::new();
        for (i, (_, g, _)) in per_eps.iter().enumerate() {
            let first = i == 0 || per_eps[i - 1].1.x != g.x;
            notes.push(if first {
                let same: Vec<String> = per_eps[i..]
                    .iter()
                    .take_while(|o| o.1.x == g.x)
                    .map(|o| short(o.0))
                    .collect();
                format!("ε {}", same.join(", "))
            } else {
                String::new()
            });
        }
        let located: Vec<Point> = per_eps.iter().map(|o| o.1).collect();
        let errors: Vec<Point> = per_eps.iter().map(|o| o.2).collect();
        if !located.is_empty() {
            series.push(Series::new(
                "located facet's certified gap, queries",
                Style::points(colour(4), Marker::Square),
                located,
                Range::Bars,
            ));
        }
        if !errors.is_empty() {
            markers = true;
            series.push(
                Series::new(
                    "true relative error of the hierarchy's answer, queries",
                    Style::points(colour(3), Marker::Circle),
                    errors,
                    Range::Bars,
                )
                .noted(notes),
            );
        }
        // The target ε of every own-answer build, as faint lines labelled at the right.
        let mut targets: Vec<f64> = per_eps
            .iter()
            .map(|o| o.0)
            .filter(|e| e.is_finite())
            .collect();
        targets.sort_by(f64::total_cmp);
        targets.dedup();
        for eps in targets {
            series.push(
                Series::reference(
                    "target ε of the own-answer builds",
                    Style::dotted(RGBColor(120, 120, 120)).thick(1),
                    eps,
                    0,
                )
                .noted(vec![format!("ε {}", short(eps))]),
            );
        }
        panels.push(Panel::fitted(
            m.name(),
            ("insertions (build iterations)", ScaleChoice::Auto),
            ("relative gap / error", ScaleChoice::Log),
            series,
        ));
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("the hierarchy build traces hold no insertions with gaps");
    }
    share_axis_types(&mut panels);
    let eps: Vec<String> = own.iter().map(|h| epsilon_label(h)).collect();
    let mut caption = vec![format!(
        "Lines: median over {grasps} grasps per magnitude (band p10–p90) of the build trace's gaps over its fixed probe directions; a build that stopped keeps its last value. Dotted: the builds' target ε."
    )];
    if markers {
        caption.push(format!(
            "Markers: the hierarchy's own answer (no refinement) at ε = {}, median over queries (bars p10–p90; x: insertions over grasps), each labelled with its ε.",
            eps.join(", ")
        ));
    } else {
        caption.push(
            "No own-answer hierarchy run (tolerance ≥ 1) with queries in this folder: no query markers.".into(),
        );
    }
    if !short_of_target.is_empty() {
        caption.push(format!(
            "Stopped at a budget before the target ε (a located facet's gap above ε): {}. Such a build is the larger ε's hierarchy, so their markers coincide (one label names both ε) and the lines level off above the target.",
            short_of_target.join(", ")
        ));
    }
    caption.push(format!("Data: {}.", r.source));
    FigureOutcome::Drawn(Figure {
        name: "hierarchy-convergence".into(),
        title: "Polytope hierarchy: certified gap and true error against build iterations".into(),
        columns: grid(panels.len()),
        panels,
        panel_size: GRID_PANEL,
        legend: LegendPlace::Below,
        caption,
    })
}

/// Figure 2: online query time against facets, with ray shooting and the SOCP as references.
pub fn hierarchy_query_time(r: &Results) -> FigureOutcome {
    let hierarchy: Vec<&RunRecord> = r.runs_of(SolverKind::Hierarchy).collect();
    if hierarchy.is_empty() {
        return skip("no hierarchy run in this folder");
    }
    let traces = r.build_traces(SolverKind::Hierarchy);
    if traces.is_empty() {
        return skip(
            "no hierarchy build traces in prepare_trace.csv: facet counts unknown (give a hierarchy run trace_preparation = true)",
        );
    }
    let builds = Builds::new(r, &traces);
    // Hierarchy runs grouped by tolerance: each group a line through its ε values.
    let mut groups: BTreeMap<String, (f64, Vec<&RunRecord>)> = BTreeMap::new();
    for h in &hierarchy {
        let t = h.number("tolerance").unwrap_or(f64::NAN);
        groups
            .entry(format!("{:020.12}", -t))
            .or_insert((t, Vec::new()))
            .1
            .push(h);
    }
    // A group that sweeps ε explicitly draws those builds; the default-ε run (ε unset) would
    // repeat one of them under another name.
    for (_, runs) in groups.values_mut() {
        if runs.iter().any(|h| h.number("epsilon").is_some()) {
            runs.retain(|h| h.number("epsilon").is_some());
        }
    }
    let rs_tolerances: Vec<f64> = r
        .runs_of(SolverKind::RayShooting)
        .filter(|run| run.overrides.keys().all(|k| k == "tolerance"))
        .filter_map(|run| run.number("tolerance"))
        .collect();
    let mags = magnitudes_with(r, |m| {
        hierarchy
            .iter()
            .any(|h| r.cold_rows(&h.label, Some(m)).next().is_some())
    });
    let mut panels = Vec::new();
    for m in &mags {
        let mut series = Vec::new();
        // Ray shooting and the SOCP first: drawn under the hierarchy's lines, one colour and
        // three dash patterns for ray shooting's tolerances (dots the loosest).
        let mut rs: Vec<f64> = rs_tolerances.clone();
        rs.sort_by(|a, b| b.total_cmp(a));
        rs.dedup();
        for (j, t) in rs.iter().enumerate() {
            if let Some(run) = reference_run(r, SolverKind::RayShooting, Some(*t))
                && let Some((y, n)) = median_time(r, &run.label, Some(*m))
            {
                let dash = [Style::dotted, Style::dashed, Style::long_dashed][j % 3];
                series.push(Series::reference(
                    format!("ray shooting, cold, tolerance {} (median)", short(*t)),
                    dash(colour(3)),
                    y,
                    n,
                ));
            }
        }
        if let Some(run) = reference_run(r, SolverKind::Socp, None)
            && let Some((y, n)) = median_time(r, &run.label, Some(*m))
        {
            series.push(Series::reference(
                format!(
                    "SOCP (clarabel), tolerance {} (median)",
                    short(run.number("tolerance").unwrap_or(f64::NAN))
                ),
                Style::dashed(colour(0)),
                y,
                n,
            ));
        }
        for (i, (tol, runs)) in groups.values().enumerate() {
            let mut pts = Vec::new();
            for run in runs {
                let rows: Vec<_> = r.cold_rows(&run.label, Some(*m)).collect();
                let facets: Vec<f64> = rows
                    .iter()
                    .filter_map(|row| builds.get(row.task, run).map(|b| b.1))
                    .collect();
                if facets.len() != rows.len() || rows.is_empty() {
                    continue;
                }
                let times: Vec<f64> = rows.iter().map(|row| row.time_us).collect();
                if let Some(p) = point2(&facets, &times) {
                    pts.push((p, epsilon_label(run)));
                }
            }
            pts.sort_by(|a, b| a.0.x.total_cmp(&b.0.x));
            if pts.is_empty() {
                continue;
            }
            let own = *tol >= 1.0;
            let label = if own {
                "hierarchy, own answer (no refinement)".to_string()
            } else {
                format!("hierarchy, refined to {}", short(*tol))
            };
            let marker = [Marker::Circle, Marker::Triangle, Marker::Square][i % 3];
            // The ε of each build, written under the fastest line's markers.
            let notes = if own {
                pts.iter().map(|p| format!("ε {}", p.1)).collect()
            } else {
                Vec::new()
            };
            series.push(
                Series::new(
                    label,
                    Style::line(colour([1, 2, 4][i % 3]))
                        .thick(4)
                        .with_marker(marker),
                    pts.into_iter().map(|p| p.0).collect(),
                    Range::Bars,
                )
                .noted(notes),
            );
        }
        let mut panel = Panel::fitted(
            m.name(),
            ("facets of the hierarchy", ScaleChoice::Log),
            ("query time (µs)", ScaleChoice::Log),
            series,
        );
        // A millisecond is the paper's real-time budget: drawn when it is near the data.
        if panel.y.max > 100.0 {
            let lo = panel.y.min;
            panel.y = panel.y.including(lo, 1500.0);
            panel.series.push(Series::reference(
                "1 ms: the paper's real-time budget",
                Style {
                    width: 1,
                    ..Style::dashed(RGBColor(150, 150, 150))
                },
                1000.0,
                0,
            ));
        }
        panels.push(panel);
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("no hierarchy query with a recorded build size");
    }
    FigureOutcome::Drawn(Figure {
        name: "hierarchy-query-time".into(),
        title: "Online query time against the hierarchy's size".into(),
        columns: grid(panels.len()),
        panels,
        panel_size: GRID_PANEL,
        legend: LegendPlace::Below,
        caption: vec![
            "Markers: median time per query of one hierarchy run (one ε, written beside the own answer's markers), bars p10–p90 over queries (y) and facet counts over grasps (x); one thread, cold queries (directions and task wrenches).".into(),
            "Dashed and dotted: median time of the reference solvers on the same queries in the same sweep, drawn under the hierarchy's lines (times are comparable within one sweep only).".into(),
            format!("Data: {}.", r.source),
        ],
    })
}

/// Figure 3: build time, memory and facets against insertions.
pub fn hierarchy_build_cost(r: &Results) -> FigureOutcome {
    let traces = r.build_traces(SolverKind::Hierarchy);
    if traces.is_empty() {
        return skip(
            "no hierarchy build traces in prepare_trace.csv (a hierarchy run with trace_preparation = true records them)",
        );
    }
    let longest = longest_per_task(&traces);
    let mags = magnitudes_with(r, |m| longest.iter().any(|t| t.magnitude == m));
    let metrics: [(&str, &str, f64); 3] = [
        ("time_ms", "build time (ms)", 1.0),
        ("memory_bytes", "memory (MiB)", 1.0 / (1024.0 * 1024.0)),
        ("facets", "live facets", 1.0),
    ];
    let mut panels = Vec::new();
    let mut rings = false;
    for (metric, label, scale) in metrics {
        let mut series = Vec::new();
        for (i, m) in mags.iter().enumerate() {
            let seqs: Vec<Vec<(f64, f64)>> = longest
                .iter()
                .filter(|t| &t.magnitude == m)
                .map(|t| {
                    t.series("insertions", metric)
                        .into_iter()
                        .map(|(x, y)| (x, y * scale))
                        .collect()
                })
                .collect();
            let pts = by_step(&seqs, 1);
            if !pts.is_empty() {
                series.push(Series::new(
                    m.name(),
                    magnitude_style(i, *m),
                    pts,
                    Range::Band,
                ));
            }
        }
        // The timed (untraced) builds of prepare.csv at their final size, for time and memory.
        if metric != "facets" {
            let builds = Builds::new(r, &traces);
            for (i, m) in mags.iter().enumerate() {
                let mut pts = Vec::new();
                for run in r.runs_of(SolverKind::Hierarchy) {
                    let preps: Vec<_> = r
                        .prepares
                        .iter()
                        .filter(|p| {
                            p.run == run.label && &p.magnitude == m && p.status == PrepareStatus::Ok
                        })
                        .collect();
                    let xs: Vec<f64> = preps
                        .iter()
                        .filter_map(|p| builds.get(p.task, run).map(|b| b.0))
                        .collect();
                    if xs.len() != preps.len() || preps.is_empty() {
                        continue;
                    }
                    let ys: Vec<f64> = preps
                        .iter()
                        .map(|p| {
                            if metric == "time_ms" {
                                p.prepare_us / 1e3
                            } else {
                                p.memory_bytes as f64 * scale
                            }
                        })
                        .collect();
                    pts.extend(point2(&xs, &ys));
                }
                pts.sort_by(|a, b| a.x.total_cmp(&b.x));
                if !pts.is_empty() {
                    rings = true;
                    series.push(Series::new(
                        format!("{m}, timed build (prepare.csv)"),
                        Style::points(colour(1 + i), Marker::Ring),
                        pts,
                        Range::Bars,
                    ));
                }
            }
        }
        panels.push(Panel::fitted(
            label,
            ("insertions (build iterations)", ScaleChoice::Auto),
            (label, ScaleChoice::Auto),
            series,
        ));
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("the hierarchy build traces hold no time, memory or facet counts");
    }
    share_axis_types(&mut panels);
    let mut caption = vec![
        "Lines: median over grasps (band p10–p90) of the build trace (a traced twin of the timed build: its time includes tracking the probe directions). The weighted magnitudes are dashed over the plain ones: their builds cost nearly the same, so the lines of a pair run on top of each other.".to_string(),
    ];
    if rings {
        caption.push("Rings: the timed builds of every hierarchy run (prepare.csv: wall time; heap the prepared solver holds) at their final insertion count, bars p10–p90 over grasps.".into());
    }
    caption.push(format!("Data: {}.", r.source));
    FigureOutcome::Drawn(Figure {
        name: "hierarchy-build-cost".into(),
        title: "Polytope hierarchy: offline build cost".into(),
        columns: 3,
        panels,
        panel_size: (560, 470),
        legend: LegendPlace::Below,
        caption,
    })
}

/// The line of magnitude number `i` of the plan: the plain magnitudes wide and solid, the
/// weighted ones narrow and dashed, so that a weighted line running on its plain twin shows both.
fn magnitude_style(i: usize, m: Magnitude) -> Style {
    if m.name().starts_with("weighted") {
        Style::dashed(colour(1 + i)).thick(3)
    } else {
        Style::line(colour(1 + i)).thick(6)
    }
}

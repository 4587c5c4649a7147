//! Figure 6: the linearized-cone LPs' error, time and success rate against generators per
//! contact.

use super::*;

/// Figure 6: the linearized-cone LPs against their number of generators.
pub fn linearized_cones(r: &Results) -> FigureOutcome {
    let lps: Vec<&RunRecord> = r
        .runs
        .iter()
        .filter(|run| run.solver == SolverKind::LpInner || run.solver == SolverKind::LpOuter)
        .collect();
    let counts: std::collections::BTreeSet<i64> = lps
        .iter()
        .filter_map(|run| run.number("generators").map(|g| g as i64))
        .collect();
    if counts.len() < 2 {
        return skip(
            "fewer than two generator counts among the LP runs (a grid over generators draws this figure)",
        );
    }
    let mut err_series = Vec::new();
    let mut time_series = Vec::new();
    let mut ok_series = Vec::new();
    let mut socp_error = None;
    for (i, solver) in [SolverKind::LpInner, SolverKind::LpOuter]
        .into_iter()
        .enumerate()
    {
        let mut e_pts = Vec::new();
        let mut t_pts = Vec::new();
        let mut s_pts = Vec::new();
        for run in lps.iter().filter(|run| run.solver == solver) {
            let Some(k) = run.number("generators") else {
                continue;
            };
            // Runs that change more than the generators are other experiments.
            if run.overrides.keys().any(|key| key != "generators") {
                continue;
            }
            let rows: Vec<_> = r.cold_rows(&run.label, None).collect();
            if rows.is_empty() {
                continue;
            }
            let errs = values(
                rows.iter().copied().filter(|row| answered(row.status)),
                |row| row.rel_error.map(|e| e.max(ERROR_FLOOR)),
            );
            e_pts.extend(point(k, errs));
            t_pts.extend(point(k, rows.iter().map(|row| row.time_us)));
            let ok = rows.iter().filter(|row| answered(row.status)).count();
            s_pts.push(Point {
                n: rows.len(),
                ..Point::at(k, 100.0 * ok as f64 / rows.len() as f64)
            });
        }
        for v in [&mut e_pts, &mut t_pts, &mut s_pts] {
            v.sort_by(|a, b| a.x.total_cmp(&b.x));
        }
        let marker = [Marker::Circle, Marker::Square][i];
        let name = solver_name(solver);
        let style = Style::line(colour(1 + i)).with_marker(marker);
        err_series.push(Series::new(name, style, e_pts, Range::Band));
        time_series.push(Series::new(name, style, t_pts, Range::Band));
        ok_series.push(Series::new(name, style, s_pts, Range::None));
    }
    if let Some(run) = reference_run(r, SolverKind::Socp, None) {
        if let Some((y, n)) = median_time(r, &run.label, None) {
            time_series.push(Series::reference(
                "SOCP (clarabel), exact cones (median)",
                Style::dashed(colour(0)),
                y,
                n,
            ));
        }
        let errs = values(
            r.cold_rows(&run.label, None)
                .filter(|row| answered(row.status)),
            |row| row.rel_error.map(|e| e.max(ERROR_FLOOR)),
        );
        socp_error = point(0.0, errs);
    }
    let mut success_panel = Panel::fitted(
        format!("answered ({ANSWERED})"),
        ("generators per contact K", ScaleChoice::Log),
        ("queries answered (%)", ScaleChoice::Linear),
        ok_series,
    );
    success_panel.y = success_panel.y.including(0.0, 100.0);
    success_panel.y.max = success_panel.y.max.min(104.0);
    // The SOCP's error (near its tolerance, decades below the LPs') is drawn only when it lies
    // in the LPs' range; otherwise the caption quotes it, so that it does not squash the LP data.
    let mut error_panel = Panel::fitted(
        "relative error",
        ("generators per contact K", ScaleChoice::Log),
        ("relative error |σ − σ*|/σ*", ScaleChoice::Log),
        err_series,
    );
    let mut socp_note = None;
    if let Some(p) = socp_error {
        if p.y >= error_panel.y.min && p.y <= error_panel.y.max {
            error_panel.series.push(Series::reference(
                "SOCP (clarabel), exact cones (median)",
                Style::dashed(colour(0)),
                p.y,
                p.n,
            ));
        } else {
            socp_note = Some(format!(
                "The SOCP's median relative error, {}, lies below the error panel's range and is not drawn there.",
                super::super::canvas::plain(p.y)
            ));
        }
    }
    let mut panels = vec![
        error_panel,
        Panel::fitted(
            "time per query",
            ("generators per contact K", ScaleChoice::Log),
            ("query time (µs)", ScaleChoice::Log),
            time_series,
        ),
        success_panel,
    ];
    for p in &mut panels {
        p.x = p.x.clone().marked(counts.iter().map(|k| *k as f64));
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("the LP runs have no cold queries");
    }
    let mags = r
        .magnitudes
        .iter()
        .map(|m| m.name())
        .collect::<Vec<_>>()
        .join(", ");
    FigureOutcome::Drawn(Figure {
        name: "linearized-cones".into(),
        title: "Linearized friction cones: error and time against generators".into(),
        columns: 3,
        panels,
        panel_size: (560, 470),
        legend: LegendPlace::Below,
        caption: vec![
            format!(
                "Median over cold queries of every magnitude ({mags}), band p10–p90; errors over answered queries only. Inner LP: K generators inside each cone (σ ≥ σ*); outer LP: K tangent facets (σ ≤ σ*)."
            ),
        ]
        .into_iter()
        .chain(socp_note)
        .chain([format!("Data: {}.", r.source)])
        .collect(),
    })
}

//! Figure 4: ray shooting's certified gap against its iterations, cold and warm.

use super::*;

/// Figure 4: ray shooting's certified gap against iterations, cold and warm.
pub fn ray_shooting_convergence(r: &Results) -> FigureOutcome {
    let native: Vec<_> = r
        .traces
        .iter()
        .filter(|t| {
            t.source != "budget" && (t.solver == SolverKind::RayShooting || t.source == "facet")
        })
        .collect();
    if native.is_empty() {
        return skip(
            "no native ray-shooting traces in traces.csv (trace the ray-shooting runs: [traces] queries > 0)",
        );
    }
    // One sequence per traced solve: (task, run, mode, kind, query, step, source, magnitude).
    type Key = (
        usize,
        String,
        Mode,
        QueryKind,
        usize,
        Option<usize>,
        String,
        &'static str,
    );
    let mut solves: BTreeMap<Key, Vec<(f64, f64)>> = BTreeMap::new();
    for t in &native {
        let key = (
            t.task,
            t.run.clone(),
            t.mode,
            t.query_kind,
            t.query,
            t.step,
            t.source.clone(),
            t.magnitude.name(),
        );
        solves
            .entry(key)
            .or_default()
            .push((t.iterations as f64, t.gap.unwrap_or(f64::INFINITY)));
    }
    type Selects = fn(&Key) -> bool;
    let classes: [(&str, Style, Selects); 3] = [
        ("cold start", Style::line(colour(2)), |k| {
            k.6 == "native" && k.2 == Mode::Cold && k.3 != QueryKind::Trajectories
        }),
        (
            "warm from the hierarchy's located facet",
            Style::line(colour(3)),
            |k| k.6 == "facet",
        ),
        // The first traced step of a trajectory has no previous answer: it starts cold.
        (
            "warm from the previous answer along a trajectory",
            Style::line(colour(1)),
            |k| {
                k.6 == "native"
                    && k.2 == Mode::Warm
                    && k.3 == QueryKind::Trajectories
                    && k.5.is_some_and(|s| s > 0)
            },
        ),
    ];
    let mags = magnitudes_with(r, |m| native.iter().any(|t| t.magnitude == m));
    let tolerance =
        reference_run(r, SolverKind::RayShooting, None).and_then(|run| run.number("tolerance"));
    let mut panels = Vec::new();
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for m in &mags {
        let mut series = Vec::new();
        for (label, style, selects) in &classes {
            let seqs: Vec<Vec<(f64, f64)>> = solves
                .iter()
                .filter(|(k, _)| selects(k) && k.7 == m.name())
                .map(|(_, v)| v.clone())
                .collect();
            *counts.entry(label).or_default() += seqs.len();
            let pts = by_step(&seqs, 0);
            if !pts.is_empty() {
                series.push(Series::new(*label, *style, pts, Range::Band));
            }
        }
        if let Some(t) = tolerance
            && !series.is_empty()
        {
            series.push(Series::reference(
                format!("requested gap {}", short(t)),
                Style::dashed(colour(0)),
                t,
                0,
            ));
        }
        panels.push(Panel::fitted(
            m.name(),
            ("iterations (pivots and Newton steps)", ScaleChoice::Linear),
            ("certified gap upper/lower − 1", ScaleChoice::Log),
            series,
        ));
    }
    if !panels.iter().any(Panel::has_data) {
        return skip("the ray-shooting traces hold no certified gaps");
    }
    share_axis_types(&mut panels);
    // Why the trajectory line ends at the requested gap and the others near machine precision:
    // the settings of the run that answered them.
    let settings = reference_run(r, SolverKind::RayShooting, None);
    let setting = |k: &str| settings.and_then(|run| run.settings.get(k)).cloned();
    let polish_warm = setting("newton_warm").and_then(|v| v.as_bool());
    let newton_gap = settings.and_then(|run| run.number("newton_gap"));
    let trajectories = counts.get(classes[2].0).copied().unwrap_or(0) > 0;
    let mut why = Vec::new();
    if let (true, Some(false), Some(g)) = (trajectories, polish_warm, newton_gap) {
        why.push(format!(
            "Why the trajectory line ends at the requested gap and takes more iterations than a cold start: warm starts skip the Newton polish (newton_warm = false, the default), so they stop as soon as their pivots reach the tolerance, and pivots shrink the gap about linearly. Cold and facet starts hand over to the Newton polish of the dual once the gap is below newton_gap = {}, which converges quadratically to near machine precision in a few steps — the drop to 1e-15.",
            short(g)
        ));
    }
    let counted: Vec<String> = classes
        .iter()
        .map(|(l, _, _)| format!("{l}: {}", counts.get(l).copied().unwrap_or(0)))
        .collect();
    FigureOutcome::Drawn(Figure {
        name: "ray-shooting-convergence".into(),
        title: "Ray shooting: certified gap against iterations".into(),
        columns: grid(panels.len()),
        panels,
        panel_size: GRID_PANEL,
        legend: LegendPlace::Below,
        caption: vec![
            "Median over traced solves (band p10–p90) of the certified gap after k iterations; a solve that stopped keeps its final gap, one without a certified gap yet counts as +∞.".into(),
            "Facet: the engine from the located facet's six vertices with its Newton hand-over on, as the hierarchy refines; trajectory: ray shooting's warm variant at its settings.".into(),
        ]
        .into_iter()
        .chain(why)
        .chain([
            format!("Traced solves, all magnitudes — {}.", counted.join("; ")),
            format!("Data: {}.", r.source),
        ])
        .collect(),
    })
}

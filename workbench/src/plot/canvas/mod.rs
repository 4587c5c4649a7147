//! The drawing layer of the figures: a [`Figure`] of [`Panel`]s, each with two [`Axis`]es and its
//! [`Series`], rendered to SVG by plotters' SVG backend with its built-in text (no font files are
//! read: text is written as SVG `<text>` and laid out with plotters' width estimate).
//!
//! Figures are specified in data units and drawn in one place, so every figure gets the same
//! conventions: axes labelled with their units; a logarithmic axis where the data span more than
//! two decades ([`Axis::fit`]), ticks at powers of ten (with 2 and 5 between them when the span
//! is short); medians drawn as lines or markers with their p10–p90 range as a translucent band or
//! error bars; and the legend in its own strip beside or below the panels, so it never covers
//! data. Text sizes are chosen for the figure printed across a page (about 7 in for a figure
//! 1,100 px wide: ticks near 7 pt).
//!
//! Files: [`figure`] (the data model), [`axis`] (fitting and ticks, no plotters), [`style`]
//! (sizes, palette, line and marker styles), [`render`] (the SVG through plotters).
//!
//! The output is deterministic: the same figure gives the same bytes (plotters rounds every
//! coordinate to whole pixels, and nothing here depends on time or hashing order).

mod axis;
mod figure;
mod render;
mod style;

pub use axis::*;
pub use figure::*;
pub use style::*;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_figure_gives_the_same_bytes() {
        let fig = Figure {
            name: "t".into(),
            title: "t".into(),
            panels: vec![Panel::fitted(
                "p",
                ("x (1)", ScaleChoice::Auto),
                ("y (1)", ScaleChoice::Auto),
                vec![Series::new(
                    "a",
                    Style::line(colour(0)),
                    (1..20)
                        .map(|i| Point {
                            y_range: Some((i as f64 * 0.9, i as f64 * 1.1)),
                            ..Point::at(i as f64, i as f64)
                        })
                        .collect(),
                    Range::Band,
                )],
            )],
            columns: 1,
            panel_size: (500, 400),
            legend: LegendPlace::Below,
            caption: vec!["c".into()],
        };
        let a = fig.to_svg().unwrap();
        assert_eq!(a, fig.to_svg().unwrap());
        assert!(a.contains("<polygon") && a.contains("<polyline"), "{a}");
    }
}

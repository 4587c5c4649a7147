//! What a figure is, in data units: [`Figure`] → [`Panel`] → [`Series`] of [`Point`]s.

use super::*;

/// One point of a series: the median `y` at `x`, with optional ranges (p10–p90) in y and x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// x (the median where x is measured too).
    pub x: f64,
    /// y (the median).
    pub y: f64,
    /// The range of y (p10, p90).
    pub y_range: Option<(f64, f64)>,
    /// The range of x (p10, p90).
    pub x_range: Option<(f64, f64)>,
    /// Samples behind the point.
    pub n: usize,
}

impl Point {
    /// A point without ranges.
    pub fn at(x: f64, y: f64) -> Point {
        Point {
            x,
            y,
            y_range: None,
            x_range: None,
            n: 1,
        }
    }
}

/// How a series shows its ranges.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    /// Not shown.
    None,
    /// A translucent band between the y ranges (for a line over many x).
    Band,
    /// Error bars at each point (for markers).
    Bars,
}

/// One series of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Style.
    pub style: Style,
    /// Points, in drawing order.
    pub points: Vec<Point>,
    /// How ranges are drawn.
    pub range: Range,
    /// A horizontal reference line at `points[0].y` across the panel.
    pub horizontal: bool,
    /// Text written beside each point (same order as `points`; empty: none) — the setting a
    /// point stands for (`ε 0.1`); for a reference line, one text at its right end.
    pub notes: Vec<String>,
}

impl Series {
    /// A series of points.
    pub fn new(label: impl Into<String>, style: Style, points: Vec<Point>, range: Range) -> Series {
        Series {
            label: label.into(),
            style,
            points,
            range,
            horizontal: false,
            notes: Vec::new(),
        }
    }

    /// A horizontal reference line at `y` (its p10–p90 range, if given, as a faint band).
    pub fn reference(label: impl Into<String>, style: Style, y: f64, n: usize) -> Series {
        Series {
            label: label.into(),
            style,
            points: vec![Point {
                n,
                ..Point::at(f64::NAN, y)
            }],
            range: Range::None,
            horizontal: true,
            notes: Vec::new(),
        }
    }

    /// This series with `notes` written beside its points.
    pub fn noted(mut self, notes: Vec<String>) -> Series {
        self.notes = notes;
        self
    }

    /// Every y value the series needs visible (ranges included).
    pub(super) fn y_values(&self) -> Vec<f64> {
        let mut v = Vec::new();
        for p in &self.points {
            v.push(p.y);
            if self.range != Range::None
                && let Some((lo, hi)) = p.y_range
            {
                v.extend([lo, hi]);
            }
        }
        v
    }

    /// Every x value the series needs visible.
    pub(super) fn x_values(&self) -> Vec<f64> {
        if self.horizontal {
            return Vec::new();
        }
        let mut v = Vec::new();
        for p in &self.points {
            v.push(p.x);
            if self.range == Range::Bars
                && let Some((lo, hi)) = p.x_range
            {
                v.extend([lo, hi]);
            }
        }
        v
    }
}

/// One chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Series, drawn in order (bands first).
    pub series: Vec<Series>,
}

impl Panel {
    /// A panel whose axes are fitted to its series.
    pub fn fitted(
        title: impl Into<String>,
        x: (&str, ScaleChoice),
        y: (&str, ScaleChoice),
        series: Vec<Series>,
    ) -> Panel {
        let xs: Vec<f64> = series.iter().flat_map(Series::x_values).collect();
        let ys: Vec<f64> = series.iter().flat_map(Series::y_values).collect();
        Panel {
            title: title.into(),
            x: Axis::fit(x.0, xs, x.1),
            y: Axis::fit(y.0, ys, y.1),
            series,
        }
    }

    /// The panel with its axes refitted as logarithmic (`true`) or linear, keeping their labels.
    pub fn refit(&mut self, x_log: bool, y_log: bool) {
        let choice = |log: bool| {
            if log {
                ScaleChoice::Log
            } else {
                ScaleChoice::Linear
            }
        };
        if self.x.log != x_log {
            let xs: Vec<f64> = self.series.iter().flat_map(Series::x_values).collect();
            self.x = Axis::fit(&self.x.label, xs, choice(x_log));
        }
        if self.y.log != y_log {
            let ys: Vec<f64> = self.series.iter().flat_map(Series::y_values).collect();
            self.y = Axis::fit(&self.y.label, ys, choice(y_log));
        }
    }

    /// Whether the panel has anything to draw.
    pub fn has_data(&self) -> bool {
        self.series.iter().any(|s| {
            s.points.iter().any(|p| {
                self.y.to_draw(p.y).is_some() && (s.horizontal || self.x.to_draw(p.x).is_some())
            })
        })
    }
}

/// Makes the panels of one figure agree on each axis's type: where some panels chose a log axis
/// and others a linear one (a short span in one magnitude, decades in another), every panel gets
/// the log axis when all of their values are positive, the linear one otherwise. Call it before
/// adjusting ranges by hand (it refits).
pub fn share_axis_types(panels: &mut [Panel]) {
    let positive = |p: &Panel, x: bool| {
        p.series.iter().all(|s| {
            let v = if x { s.x_values() } else { s.y_values() };
            v.iter().filter(|v| v.is_finite()).all(|v| *v > 0.0)
        })
    };
    let decide = |x: bool| -> Option<bool> {
        let logs: Vec<bool> = panels
            .iter()
            .map(|p| if x { p.x.log } else { p.y.log })
            .collect();
        if logs.iter().all(|l| *l) || logs.iter().all(|l| !*l) {
            return None;
        }
        Some(panels.iter().all(|p| positive(p, x)))
    };
    let (x, y) = (decide(true), decide(false));
    for p in panels.iter_mut() {
        let (xl, yl) = (x.unwrap_or(p.x.log), y.unwrap_or(p.y.log));
        p.refit(xl, yl);
    }
}

/// Where the legend strip goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegendPlace {
    /// Below the panels, in as many columns as fit.
    Below,
    /// To the right of the panels, one entry a line (for a single tall panel).
    Right,
}

/// A whole figure: a title, panels in a grid, one legend for all panels, caption lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem (`hierarchy-convergence`).
    pub name: String,
    /// Title at the top.
    pub title: String,
    /// Panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Size of one panel (px).
    pub panel_size: (u32, u32),
    /// Legend strip.
    pub legend: LegendPlace,
    /// Lines of small text at the bottom (what is plotted, over what, from where).
    pub caption: Vec<String>,
}

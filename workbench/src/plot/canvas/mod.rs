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
//! The output is deterministic: the same figure gives the same bytes (plotters rounds every
//! coordinate to whole pixels, and nothing here depends on time or hashing order).

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Font family of every text element.
const FONT: &str = "sans-serif";
/// plotters writes `font-size = size / 1.24`: sizes here are in its units.
const TITLE_SIZE: f64 = 31.0;
const PANEL_TITLE_SIZE: f64 = 27.0;
const AXIS_DESC_SIZE: f64 = 26.0;
const TICK_SIZE: f64 = 24.0;
const LEGEND_SIZE: f64 = 24.0;
const CAPTION_SIZE: f64 = 21.0;

/// Colour-blind-safe colours (Okabe and Ito), black first; yellow is left out (too pale on
/// white).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 0, 0),
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

/// The colour of series number `i`.
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A linear or logarithmic axis over `[min, max]` (data units; positive for a log axis).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// What is on the axis, with its unit: `query time (µs)`.
    pub label: String,
    /// Logarithmic (base 10).
    pub log: bool,
    /// Smallest value shown.
    pub min: f64,
    /// Largest value shown.
    pub max: f64,
    /// Labelled ticks at these values (data units) instead of the automatic ones: for an axis
    /// of a few discrete settings (4, 8, 16, 32 generators).
    pub marks: Option<Vec<f64>>,
}

/// How an axis chooses its scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScaleChoice {
    /// Logarithmic when the positive data span more than two decades.
    Auto,
    /// Always linear.
    Linear,
    /// Always logarithmic (non-positive values are left out).
    Log,
}

impl Axis {
    /// An axis holding every finite value of `values` (non-positive ones too on a linear axis),
    /// with a little room at both ends.
    pub fn fit(label: &str, values: impl IntoIterator<Item = f64>, scale: ScaleChoice) -> Axis {
        let values: Vec<f64> = values.into_iter().filter(|v| v.is_finite()).collect();
        let positive: Vec<f64> = values.iter().copied().filter(|v| *v > 0.0).collect();
        let (pmin, pmax) = min_max(&positive);
        let log = match scale {
            ScaleChoice::Log => true,
            ScaleChoice::Linear => false,
            ScaleChoice::Auto => {
                positive.len() == values.len() && !positive.is_empty() && pmax / pmin > 100.0
            }
        };
        if log {
            let (lo, hi) = if positive.is_empty() {
                (1.0, 10.0)
            } else {
                (pmin, pmax)
            };
            // A tenth of a decade of room, and at least a factor 2 of range.
            let (mut a, mut b) = (lo.log10() - 0.06, hi.log10() + 0.06);
            if b - a < 0.3 {
                let mid = 0.5 * (a + b);
                a = mid - 0.15;
                b = mid + 0.15;
            }
            Axis {
                label: label.into(),
                log: true,
                min: 10f64.powf(a),
                max: 10f64.powf(b),
                marks: None,
            }
        } else {
            let (lo, hi) = if values.is_empty() {
                (0.0, 1.0)
            } else {
                min_max(&values)
            };
            // Quantities that start at zero (counts, times) keep zero in view.
            let lo = if lo >= 0.0 && lo <= 0.35 * hi {
                0.0
            } else {
                lo
            };
            let span = if hi > lo { hi - lo } else { hi.abs().max(1.0) };
            Axis {
                label: label.into(),
                log: false,
                min: if lo == 0.0 { 0.0 } else { lo - 0.04 * span },
                max: hi + 0.04 * span,
                marks: None,
            }
        }
    }

    /// This axis with its labelled ticks at `marks` (the ones inside its range).
    pub fn marked(mut self, marks: impl IntoIterator<Item = f64>) -> Axis {
        let mut m: Vec<f64> = marks
            .into_iter()
            .filter(|v| *v >= self.min && *v <= self.max && self.to_draw(*v).is_some())
            .collect();
        m.sort_by(f64::total_cmp);
        m.dedup();
        self.marks = Some(m);
        self
    }

    /// This axis with the range widened to hold `[lo, hi]`.
    pub fn including(mut self, lo: f64, hi: f64) -> Axis {
        self.min = self.min.min(lo);
        self.max = self.max.max(hi);
        self
    }

    /// A data value in drawing coordinates (log10 on a log axis); `None` off a log axis's domain.
    pub fn to_draw(&self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        if self.log {
            (v > 0.0).then(|| v.log10())
        } else {
            Some(v)
        }
    }

    /// The drawing range.
    fn draw_range(&self) -> (f64, f64) {
        if self.log {
            (self.min.log10(), self.max.log10())
        } else {
            (self.min, self.max)
        }
    }

    /// Labelled ticks and light grid lines, in drawing coordinates.
    pub fn ticks(&self) -> (Vec<f64>, Vec<f64>) {
        let (a, b) = self.draw_range();
        if let Some(marks) = &self.marks {
            let bold: Vec<f64> = marks.iter().filter_map(|v| self.to_draw(*v)).collect();
            return (bold, Vec::new());
        }
        if self.log {
            log_ticks(a, b)
        } else {
            let step = nice_step((b - a) / 5.0);
            let mut bold = Vec::new();
            let mut light = Vec::new();
            let first = (a / step).ceil() as i64;
            let last = (b / step).floor() as i64;
            for k in first..=last {
                bold.push(k as f64 * step);
            }
            let half = step / 2.0;
            let first = (a / half).ceil() as i64;
            let last = (b / half).floor() as i64;
            for k in first..=last {
                if k % 2 != 0 {
                    light.push(k as f64 * half);
                }
            }
            (bold, light)
        }
    }

    /// The text of a tick at drawing coordinate `t`.
    pub fn tick_label(&self, t: f64) -> String {
        if self.marks.is_some() {
            return plain(if self.log { 10f64.powf(t) } else { t });
        }
        if self.log {
            let v = 10f64.powf(t);
            let (lo, hi) = (self.min, self.max);
            // Plain numbers where every tick is a readable decimal, powers of ten otherwise.
            if lo >= 1e-3 && hi <= 2e5 {
                plain(v)
            } else {
                let e = t.round();
                if (t - e).abs() < 1e-9 {
                    format!("10{}", superscript(e as i64))
                } else {
                    let mantissa = v / 10f64.powf(t.floor());
                    format!("{:.0}·10{}", mantissa, superscript(t.floor() as i64))
                }
            }
        } else {
            plain(t)
        }
    }
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        })
}

/// 1, 2 or 5 × a power of ten, near `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw > 0.0) || !raw.is_finite() {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let n = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    n * p
}

/// Ticks of a log axis over `[a, b]` (log10 units): powers of ten, every other or third one over
/// long spans; 2 and 5 between them over spans under two decades; 2…9 as light lines.
fn log_ticks(a: f64, b: f64) -> (Vec<f64>, Vec<f64>) {
    let span = b - a;
    let every = if span > 14.0 {
        3
    } else if span > 7.0 {
        2
    } else {
        1
    };
    let mut bold = Vec::new();
    let mut light = Vec::new();
    let first = a.floor() as i64;
    let last = b.ceil() as i64;
    for e in first..=last {
        let t = e as f64;
        if t >= a - 1e-9 && t <= b + 1e-9 {
            if e.rem_euclid(every) == 0 {
                bold.push(t);
            } else {
                light.push(t);
            }
        }
        for m in 2..10 {
            let u = t + (m as f64).log10();
            if u < a || u > b {
                continue;
            }
            if span < 2.0 && (m == 2 || m == 5) {
                bold.push(u);
            } else if every == 1 {
                light.push(u);
            }
        }
    }
    bold.sort_by(f64::total_cmp);
    if bold.len() < 2 {
        // Less than a decade without a 2 or 5 inside: label the ends' neighbours too.
        for m in [1.0f64, 2.0, 3.0, 5.0] {
            let base = a.floor();
            for t in [base + m.log10(), base + 1.0 + m.log10()] {
                if t >= a && t <= b && !bold.iter().any(|x| (x - t).abs() < 1e-9) {
                    bold.push(t);
                }
            }
        }
        bold.sort_by(f64::total_cmp);
    }
    (bold, light)
}

/// A number as a tick label: no trailing zeros, no exponent for everyday magnitudes.
pub fn plain(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-4..1e6).contains(&a) {
        let e = a.log10().floor() as i64;
        let m = v / 10f64.powi(e as i32);
        if (m - m.round()).abs() < 1e-6 {
            return format!("{}·10{}", m.round(), superscript(e));
        }
        return format!("{m:.1}·10{}", superscript(e));
    }
    let digits = if a >= 100.0 {
        0
    } else {
        // Enough decimals for two significant digits.
        (1 - a.log10().floor() as i64).clamp(0, 6) as usize
    };
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// `-6` as `⁻⁶`.
pub fn superscript(e: i64) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if e < 0 {
        s.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c.to_digit(10).expect("a digit") as usize]);
    }
    s
}

/// A marker drawn at each point of a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// A filled circle.
    Circle,
    /// A filled square.
    Square,
    /// A filled triangle.
    Triangle,
    /// A diagonal cross.
    Cross,
    /// An open circle.
    Ring,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// Its colour.
    pub colour: RGBColor,
    /// Dashed line.
    pub dashed: bool,
    /// Line width in px (0: no line).
    pub width: u32,
    /// Marker at each point.
    pub marker: Option<Marker>,
}

impl Style {
    /// A solid line.
    pub fn line(colour: RGBColor) -> Style {
        Style {
            colour,
            dashed: false,
            width: 3,
            marker: None,
        }
    }

    /// A dashed line.
    pub fn dashed(colour: RGBColor) -> Style {
        Style {
            dashed: true,
            width: 2,
            ..Style::line(colour)
        }
    }

    /// Markers only.
    pub fn points(colour: RGBColor, marker: Marker) -> Style {
        Style {
            colour,
            dashed: false,
            width: 0,
            marker: Some(marker),
        }
    }

    /// This style with a marker at each point.
    pub fn with_marker(mut self, marker: Marker) -> Style {
        self.marker = Some(marker);
        self
    }
}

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
        }
    }

    /// Every y value the series needs visible (ranges included).
    fn y_values(&self) -> Vec<f64> {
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
    fn x_values(&self) -> Vec<f64> {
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

    /// Whether the panel has anything to draw.
    pub fn has_data(&self) -> bool {
        self.series.iter().any(|s| {
            s.points.iter().any(|p| {
                self.y.to_draw(p.y).is_some() && (s.horizontal || self.x.to_draw(p.x).is_some())
            })
        })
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

/// One legend entry: a style sample and its text.
#[derive(Debug, Clone, PartialEq)]
struct Entry {
    label: String,
    style: Style,
    band: bool,
}

/// `lines` broken at spaces so that each fits `width` px at plotters size `size`.
fn wrap(lines: &[String], width: u32, size: f64) -> Vec<String> {
    let mut out = Vec::new();
    for line in lines {
        let mut current = String::new();
        for word in line.split(' ') {
            let candidate = if current.is_empty() {
                word.to_string()
            } else {
                format!("{current} {word}")
            };
            if text_width(&candidate, size) > width && !current.is_empty() {
                out.push(std::mem::take(&mut current));
                current = format!("  {word}");
            } else {
                current = candidate;
            }
        }
        out.push(current);
    }
    out
}

/// The estimated width in px of `text` at plotters size `size` (plotters' own estimate, by
/// characters rather than bytes).
fn text_width(text: &str, size: f64) -> u32 {
    // plotters estimates 0.7 em per byte; DejaVu Sans, what viewers here substitute for
    // sans-serif, averages nearer 0.66 em per character on these labels.
    let em = size / 1.24 / 1.24;
    (em * 0.66 * text.chars().count() as f64).ceil() as u32
}

fn font(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// A linear coordinate over drawing units with the ticks [`Axis::ticks`] chose (plotters'
/// own key points would be round numbers of log10 values, not of the data).
#[derive(Debug, Clone)]
struct Ticked {
    lo: f64,
    hi: f64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ticked {
    fn of(axis: &Axis) -> Ticked {
        let (lo, hi) = axis.draw_range();
        let (bold, light) = axis.ticks();
        Ticked {
            lo,
            hi,
            bold,
            light,
        }
    }
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        if self.hi == self.lo {
            return (limit.0 + limit.1) / 2;
        }
        let t = ((v - self.lo) / (self.hi - self.lo)).clamp(-1.0, 2.0);
        limit.0 + (f64::from(limit.1 - limit.0) * t).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<Ticked, Ticked>>;

/// plotters' errors as a message.
fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("drawing failed: {e:?}")
}

impl Figure {
    /// Legend entries: every distinct label, in order of first appearance.
    fn entries(&self) -> Vec<Entry> {
        let mut out: Vec<Entry> = Vec::new();
        for p in &self.panels {
            for s in &p.series {
                if s.label.is_empty() || out.iter().any(|e| e.label == s.label) {
                    continue;
                }
                out.push(Entry {
                    label: s.label.clone(),
                    style: s.style,
                    band: s.range == Range::Band,
                });
            }
        }
        out
    }

    /// The figure as an SVG document.
    pub fn to_svg(&self) -> Result<String, String> {
        let columns = self.columns.max(1);
        let rows = self.panels.len().div_ceil(columns).max(1);
        let (pw, ph) = self.panel_size;
        let grid_w = pw * columns as u32;
        let entries = self.entries();
        let sample = 46;
        let entry_w = |e: &Entry| sample + 12 + text_width(&e.label, LEGEND_SIZE) + 16;
        let line_h = 34;
        let (legend_w, legend_h, legend_cols) = match self.legend {
            LegendPlace::Right => {
                let w = entries.iter().map(entry_w).max().unwrap_or(0) + 10;
                (w, 0, 1)
            }
            LegendPlace::Below => {
                let widest = entries.iter().map(entry_w).max().unwrap_or(1);
                let cols = ((grid_w - 24) / widest).clamp(1, entries.len().max(1) as u32);
                let lines = (entries.len() as u32).div_ceil(cols);
                (0, lines * line_h + 16, cols)
            }
        };
        let title_h = 56;
        let width = grid_w + legend_w;
        let caption = wrap(&self.caption, width - 48, CAPTION_SIZE);
        let caption_h = caption.len() as u32 * 28 + if caption.is_empty() { 0 } else { 16 };
        let height = title_h + ph * rows as u32 + legend_h + caption_h;

        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
            root.fill(&WHITE).map_err(err)?;
            root.draw(&Text::new(
                self.title.clone(),
                (width as i32 / 2, 14),
                font(TITLE_SIZE).pos(Pos::new(HPos::Center, VPos::Top)),
            ))
            .map_err(err)?;
            let body = root.margin(title_h, 0, 0, 0);
            let (grid, rest) = body.split_vertically(ph * rows as u32);
            let (grid, side) = grid.split_horizontally(grid_w);
            let areas = grid.split_evenly((rows, columns));
            for (panel, area) in self.panels.iter().zip(areas.iter()) {
                draw_panel(panel, area)?;
            }
            let (below, caption_area) = rest.split_vertically(legend_h);
            match self.legend {
                LegendPlace::Right => draw_legend(&side, &entries, 1, sample, line_h, 20)?,
                LegendPlace::Below => {
                    draw_legend(&below, &entries, legend_cols, sample, line_h, 8)?
                }
            }
            for (i, line) in caption.iter().enumerate() {
                caption_area
                    .draw(&Text::new(
                        line.clone(),
                        (24, 8 + 28 * i as i32),
                        font(CAPTION_SIZE)
                            .color(&RGBColor(60, 60, 60))
                            .pos(Pos::new(HPos::Left, VPos::Top)),
                    ))
                    .map_err(err)?;
            }
            root.present().map_err(err)?;
        }
        Ok(svg)
    }
}

/// Draws the legend entries in `columns` columns from the top left of `area`.
fn draw_legend(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[Entry],
    columns: u32,
    sample: u32,
    line_h: u32,
    top: i32,
) -> Result<(), String> {
    if entries.is_empty() {
        return Ok(());
    }
    let (w, _) = area.dim_in_pixel();
    let col_w = (w.saturating_sub(24) / columns.max(1)) as i32;
    // Column by column, so that entries of one kind read down a column.
    let lines = (entries.len() as u32).div_ceil(columns.max(1));
    for (i, e) in entries.iter().enumerate() {
        let (c, r) = (i as u32 / lines, i as u32 % lines);
        let x = 24 + c as i32 * col_w;
        let y = top + 14 + (r * line_h) as i32;
        let x1 = x + sample as i32;
        if e.band {
            area.draw(&Rectangle::new(
                [(x, y - 9), (x1, y + 9)],
                e.style.colour.mix(0.18).filled(),
            ))
            .map_err(err)?;
        }
        if e.style.width > 0 {
            let style = e.style.colour.stroke_width(e.style.width);
            if e.style.dashed {
                area.draw(&DashedPathElement::new(vec![(x, y), (x1, y)], 8, 5, style))
                    .map_err(err)?;
            } else {
                area.draw(&PathElement::new(vec![(x, y), (x1, y)], style))
                    .map_err(err)?;
            }
        }
        if let Some(m) = e.style.marker {
            draw_marker(area, m, (x + sample as i32 / 2, y), e.style.colour)?;
        }
        area.draw(&Text::new(
            e.label.clone(),
            (x1 + 12, y),
            font(LEGEND_SIZE).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// One marker in pixel coordinates of `area`.
fn draw_marker(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    marker: Marker,
    (x, y): (i32, i32),
    c: RGBColor,
) -> Result<(), String> {
    match marker {
        Marker::Circle => area.draw(&Circle::new((x, y), 6, c.filled())),
        Marker::Ring => area.draw(&Circle::new((x, y), 6, c.stroke_width(2))),
        Marker::Square => area.draw(&Rectangle::new(
            [(x - 5, y - 5), (x + 5, y + 5)],
            c.filled(),
        )),
        Marker::Triangle => area.draw(&Polygon::new(
            vec![(x, y - 7), (x - 7, y + 5), (x + 7, y + 5)],
            c.filled(),
        )),
        Marker::Cross => {
            area.draw(&PathElement::new(
                vec![(x - 6, y - 6), (x + 6, y + 6)],
                c.stroke_width(3),
            ))
            .map_err(err)?;
            area.draw(&PathElement::new(
                vec![(x - 6, y + 6), (x + 6, y - 6)],
                c.stroke_width(3),
            ))
        }
    }
    .map_err(err)
}

/// A marker at data coordinates of a chart.
fn chart_marker(
    chart: &mut Chart<'_, '_>,
    marker: Marker,
    at: (f64, f64),
    c: RGBColor,
) -> Result<(), String> {
    let area = chart.plotting_area();
    let (x, y) = area.map_coordinate(&at);
    let (dx, dy) = area.get_base_pixel();
    let root = area.strip_coord_spec();
    draw_marker(&root, marker, (x - dx, y - dy), c)
}

fn draw_panel(panel: &Panel, area: &DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String> {
    let (x0, x1) = panel.x.draw_range();
    let (y0, y1) = panel.y.draw_range();
    let (yb, _) = panel.y.ticks();
    let y_label_w = yb
        .iter()
        .map(|t| text_width(&panel.y.tick_label(*t), TICK_SIZE))
        .max()
        .unwrap_or(20);
    let mut chart = ChartBuilder::on(area)
        .caption(panel.title.clone(), font(PANEL_TITLE_SIZE))
        .margin_top(6)
        .margin_left(12)
        .margin_right(26)
        .margin_bottom(6)
        .x_label_area_size(76)
        .y_label_area_size(y_label_w + 48)
        .build_cartesian_2d(Ticked::of(&panel.x), Ticked::of(&panel.y))
        .map_err(err)?;
    let xfmt = |t: &f64| panel.x.tick_label(*t);
    let yfmt = |t: &f64| panel.y.tick_label(*t);
    chart
        .configure_mesh()
        .x_desc(panel.x.label.clone())
        .y_desc(panel.y.label.clone())
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .label_style(font(TICK_SIZE))
        .axis_desc_style(font(AXIS_DESC_SIZE))
        .bold_line_style(RGBColor(200, 200, 200).stroke_width(1))
        .light_line_style(RGBColor(236, 236, 236).stroke_width(1))
        .axis_style(BLACK.stroke_width(1))
        .draw()
        .map_err(err)?;

    let to =
        |p: &Point| -> Option<(f64, f64)> { Some((panel.x.to_draw(p.x)?, panel.y.to_draw(p.y)?)) };
    // Bands first, so that every line and marker lies on top of every band.
    for s in &panel.series {
        if s.range != Range::Band || s.horizontal {
            continue;
        }
        let mut upper = Vec::new();
        let mut lower = Vec::new();
        for p in &s.points {
            let (Some(x), Some((lo, hi))) = (panel.x.to_draw(p.x), p.y_range) else {
                continue;
            };
            let lo = panel.y.to_draw(lo).unwrap_or(y0).clamp(y0, y1);
            let hi = panel.y.to_draw(hi).unwrap_or(y1).clamp(y0, y1);
            upper.push((x, hi));
            lower.push((x, lo));
        }
        if upper.len() >= 2 {
            lower.reverse();
            upper.extend(lower);
            chart
                .draw_series(std::iter::once(Polygon::new(
                    upper,
                    s.style.colour.mix(0.18).filled(),
                )))
                .map_err(err)?;
        }
    }
    for s in &panel.series {
        let colour = s.style.colour;
        if s.horizontal {
            let Some(y) = s.points.first().and_then(|p| panel.y.to_draw(p.y)) else {
                continue;
            };
            let style = colour.stroke_width(s.style.width.max(1));
            let line = vec![(x0, y), (x1, y)];
            if s.style.dashed {
                chart
                    .draw_series(std::iter::once(DashedPathElement::new(line, 10, 6, style)))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(std::iter::once(PathElement::new(line, style)))
                    .map_err(err)?;
            }
            continue;
        }
        if s.range == Range::Bars {
            for p in &s.points {
                let Some((x, y)) = to(p) else { continue };
                let bar = colour.stroke_width(2);
                if let Some((lo, hi)) = p.y_range {
                    let lo = panel.y.to_draw(lo).unwrap_or(y0).clamp(y0, y1);
                    let hi = panel.y.to_draw(hi).unwrap_or(y1).clamp(y0, y1);
                    chart
                        .draw_series(std::iter::once(ErrorBar::new_vertical(
                            x, lo, y, hi, bar, 10,
                        )))
                        .map_err(err)?;
                }
                if let Some((lo, hi)) = p.x_range {
                    let lo = panel.x.to_draw(lo).unwrap_or(x0).clamp(x0, x1);
                    let hi = panel.x.to_draw(hi).unwrap_or(x1).clamp(x0, x1);
                    chart
                        .draw_series(std::iter::once(ErrorBar::new_horizontal(
                            y, lo, x, hi, bar, 10,
                        )))
                        .map_err(err)?;
                }
            }
        }
        let line: Vec<(f64, f64)> = s.points.iter().filter_map(to).collect();
        if s.style.width > 0 && line.len() >= 2 {
            let style = colour.stroke_width(s.style.width);
            if s.style.dashed {
                chart
                    .draw_series(std::iter::once(DashedPathElement::new(
                        line.clone(),
                        10,
                        6,
                        style,
                    )))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(std::iter::once(PathElement::new(line.clone(), style)))
                    .map_err(err)?;
            }
        }
        if let Some(m) = s.style.marker {
            for p in &line {
                chart_marker(&mut chart, m, *p, colour)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_axis_only_where_the_data_span_decades() {
        let a = Axis::fit("t", [1.0, 3.0, 50.0], ScaleChoice::Auto);
        assert!(!a.log, "{a:?}");
        let a = Axis::fit("t", [1.0, 3.0, 500.0], ScaleChoice::Auto);
        assert!(a.log && a.min < 1.0 && a.max > 500.0, "{a:?}");
        // A zero cannot go on a log axis: the scale stays linear.
        let a = Axis::fit("t", [0.0, 1e-6, 1.0], ScaleChoice::Auto);
        assert!(!a.log, "{a:?}");
    }

    #[test]
    fn log_ticks_are_powers_of_ten_labelled_readably() {
        let a = Axis::fit("gap", [1e-9, 1.0], ScaleChoice::Log);
        let (bold, _) = a.ticks();
        let labels: Vec<String> = bold.iter().map(|t| a.tick_label(*t)).collect();
        // Nine decades: every other power is labelled (the others are light grid lines).
        assert_eq!(labels, ["10⁻⁸", "10⁻⁶", "10⁻⁴", "10⁻²", "10⁰"], "{a:?}");
        let a = Axis::fit("µs", [0.5, 400.0], ScaleChoice::Log);
        let (bold, _) = a.ticks();
        let labels: Vec<String> = bold.iter().map(|t| a.tick_label(*t)).collect();
        assert_eq!(labels, ["1", "10", "100"], "{a:?}");
        // Under two decades, 2 and 5 are labelled too.
        let a = Axis::fit("µs", [1.5, 40.0], ScaleChoice::Log);
        let (bold, _) = a.ticks();
        let labels: Vec<String> = bold.iter().map(|t| a.tick_label(*t)).collect();
        assert_eq!(labels, ["2", "5", "10", "20"], "{a:?}");
    }

    #[test]
    fn linear_ticks_are_round_numbers() {
        let a = Axis::fit("k", [0.0, 37.0], ScaleChoice::Auto);
        let (bold, _) = a.ticks();
        let labels: Vec<String> = bold.iter().map(|t| a.tick_label(*t)).collect();
        assert_eq!(labels, ["0", "10", "20", "30"], "{a:?}");
        assert_eq!(plain(0.25), "0.25");
        assert_eq!(plain(1e-7), "1·10⁻⁷");
        assert_eq!(plain(2500.0), "2500");
    }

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

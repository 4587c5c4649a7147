//! Rendering a [`Figure`] to SVG with plotters: layout, legend strip, wrapped captions,
//! panels with their axes, bands, bars and markers.

use super::*;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One legend entry: a style sample and its text.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Entry {
    label: String,
    style: Style,
    band: bool,
}

/// `lines` broken at spaces so that each fits `width` px at plotters size `size`.
pub(super) fn wrap(lines: &[String], width: u32, size: f64) -> Vec<String> {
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
pub(super) fn text_width(text: &str, size: f64) -> u32 {
    // plotters estimates 0.7 em per byte; DejaVu Sans, what viewers here substitute for
    // sans-serif, averages nearer 0.66 em per character on these labels.
    let em = size / 1.24 / 1.24;
    (em * 0.66 * text.chars().count() as f64).ceil() as u32
}

pub(super) fn font(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// A linear coordinate over drawing units with the ticks [`Axis::ticks`] chose (plotters'
/// own key points would be round numbers of log10 values, not of the data).
#[derive(Debug, Clone)]
pub(super) struct Ticked {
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

pub(super) type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<Ticked, Ticked>>;

/// plotters' errors as a message.
pub(super) fn err<E: std::fmt::Debug>(e: E) -> String {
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
pub(super) fn draw_legend(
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
pub(super) fn draw_marker(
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
pub(super) fn chart_marker(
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

pub(super) fn draw_panel(
    panel: &Panel,
    area: &DrawingArea<SVGBackend<'_>, Shift>,
) -> Result<(), String> {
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

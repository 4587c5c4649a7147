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
                let (d, g) = e.style.dash;
                area.draw(&DashedPathElement::new(vec![(x, y), (x1, y)], d, g, style))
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

/// One marker in pixel coordinates of `area`, on a white halo so that a marker drawn over
/// another series' line or marker keeps its shape.
pub(super) fn draw_marker(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    marker: Marker,
    at: (i32, i32),
    c: RGBColor,
) -> Result<(), String> {
    shape(area, marker, at, WHITE, 2)?;
    shape(area, marker, at, c, 0)
}

/// The shape of `marker` at `(x, y)`, grown by `grow` px (the halo).
fn shape(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    marker: Marker,
    (x, y): (i32, i32),
    c: RGBColor,
    grow: i32,
) -> Result<(), String> {
    let g = grow;
    match marker {
        Marker::Circle => area.draw(&Circle::new((x, y), (6 + g) as u32, c.filled())),
        // A ring's halo is a ring too: what lies under an open marker stays visible.
        Marker::Ring if g > 0 => {
            area.draw(&Circle::new((x, y), 6, c.stroke_width(2 + 2 * g as u32)))
        }
        Marker::Ring => area.draw(&Circle::new((x, y), 6, c.stroke_width(2))),
        Marker::Square => area.draw(&Rectangle::new(
            [(x - 6 - g, y - 6 - g), (x + 6 + g, y + 6 + g)],
            c.filled(),
        )),
        Marker::Triangle => area.draw(&Polygon::new(
            vec![
                (x, y - 8 - g),
                (x - 8 - g, y + 6 + g / 2),
                (x + 8 + g, y + 6 + g / 2),
            ],
            c.filled(),
        )),
        Marker::Cross => {
            let w = 3 + 2 * g as u32;
            area.draw(&PathElement::new(
                vec![(x - 6, y - 6), (x + 6, y + 6)],
                c.stroke_width(w),
            ))
            .map_err(err)?;
            area.draw(&PathElement::new(
                vec![(x - 6, y + 6), (x + 6, y - 6)],
                c.stroke_width(w),
            ))
        }
    }
    .map_err(err)
}

/// `text` at data coordinates `at` of a chart, moved by `(dx, dy)` px.
fn chart_text(
    chart: &mut Chart<'_, '_>,
    text: &str,
    at: (f64, f64),
    (dx, dy): (i32, i32),
    c: RGBColor,
    pos: Pos,
) -> Result<(), String> {
    let area = chart.plotting_area();
    let (x, y) = area.map_coordinate(&at);
    let (bx, by) = area.get_base_pixel();
    let root = area.strip_coord_spec();
    root.draw(&Text::new(
        text.to_string(),
        (x - bx + dx, y - by + dy),
        font(NOTE_SIZE).color(&c).pos(pos),
    ))
    .map_err(err)
}

/// A line between two data points (a bar of a range), clipped to the chart.
fn segment(
    chart: &mut Chart<'_, '_>,
    a: (f64, f64),
    b: (f64, f64),
    style: ShapeStyle,
) -> Result<(), String> {
    chart
        .draw_series(std::iter::once(PathElement::new(vec![a, b], style)))
        .map(|_| ())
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
        .margin_top(18)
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
            // A light fill with its edges traced in the series' colour: where bands overlap,
            // each band's extent still reads.
            for edge in [&upper, &lower] {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        edge.clone(),
                        s.style.colour.mix(0.45).stroke_width(1),
                    )))
                    .map_err(err)?;
            }
            lower.reverse();
            upper.extend(lower);
            chart
                .draw_series(std::iter::once(Polygon::new(
                    upper,
                    s.style.colour.mix(0.12).filled(),
                )))
                .map_err(err)?;
        }
    }
    // Reference lines next, under every series, with their note at the right end.
    for s in panel.series.iter().filter(|s| s.horizontal) {
        let Some(y) = s.points.first().and_then(|p| panel.y.to_draw(p.y)) else {
            continue;
        };
        let style = s.style.colour.stroke_width(s.style.width.max(1));
        let line = vec![(x0, y), (x1, y)];
        if s.style.dashed {
            chart
                .draw_series(std::iter::once(DashedPathElement::new(
                    line,
                    s.style.dash.0,
                    s.style.dash.1,
                    style,
                )))
                .map_err(err)?;
        } else {
            chart
                .draw_series(std::iter::once(PathElement::new(line, style)))
                .map_err(err)?;
        }
        if let Some(note) = s.notes.first() {
            chart_text(
                &mut chart,
                note,
                (x1, y),
                (-6, -3),
                s.style.colour,
                Pos::new(HPos::Right, VPos::Bottom),
            )?;
        }
    }
    for s in &panel.series {
        let colour = s.style.colour;
        if s.horizontal {
            continue;
        }
        if s.range == Range::Bars {
            // Bars drawn as plain lines with end caps (plotters' ErrorBar adds a circle at the
            // centre, which would hide the series' own marker).
            let bar = colour.mix(0.8).stroke_width(2);
            let (cap_x, cap_y) = ((x1 - x0) * 0.008, (y1 - y0) * 0.01);
            for p in &s.points {
                let Some((x, y)) = to(p) else { continue };
                if let Some((lo, hi)) = p.y_range {
                    let lo = panel.y.to_draw(lo).unwrap_or(y0).clamp(y0, y1);
                    let hi = panel.y.to_draw(hi).unwrap_or(y1).clamp(y0, y1);
                    segment(&mut chart, (x, lo), (x, hi), bar)?;
                    for e in [lo, hi] {
                        segment(&mut chart, (x - cap_x, e), (x + cap_x, e), bar)?;
                    }
                }
                if let Some((lo, hi)) = p.x_range {
                    let lo = panel.x.to_draw(lo).unwrap_or(x0).clamp(x0, x1);
                    let hi = panel.x.to_draw(hi).unwrap_or(x1).clamp(x0, x1);
                    segment(&mut chart, (lo, y), (hi, y), bar)?;
                    for e in [lo, hi] {
                        segment(&mut chart, (e, y - cap_y), (e, y + cap_y), bar)?;
                    }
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
                        s.style.dash.0,
                        s.style.dash.1,
                        style,
                    )))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(std::iter::once(PathElement::new(line.clone(), style)))
                    .map_err(err)?;
            }
        }
    }
    // Markers over every line, then the points' notes.
    for s in panel.series.iter().filter(|s| !s.horizontal) {
        let Some(m) = s.style.marker else { continue };
        for p in s.points.iter().filter_map(to) {
            chart_marker(&mut chart, m, p, s.style.colour)?;
        }
    }
    // Each note at the first place beside its marker that keeps it inside the plot and off
    // every marker and earlier note (in px).
    let markers: Vec<(i32, i32)> = panel
        .series
        .iter()
        .filter(|s| !s.horizontal && s.style.marker.is_some())
        .flat_map(|s| s.points.iter().filter_map(to))
        .map(|p| chart.plotting_area().map_coordinate(&p))
        .collect();
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let mut placed: Vec<[i32; 4]> = Vec::new();
    for s in panel.series.iter().filter(|s| !s.horizontal) {
        for (p, note) in s.points.iter().zip(&s.notes) {
            let Some(at) = to(p) else { continue };
            if note.is_empty() {
                continue;
            }
            let (mx, my) = chart.plotting_area().map_coordinate(&at);
            let w = text_width(note, NOTE_SIZE) as i32;
            let h = (NOTE_SIZE / 1.24) as i32;
            // (dx, dy) of the box's top-left corner from the marker.
            let candidates = [
                (10, 6),
                (10, -6 - h),
                (-10 - w, 6),
                (-10 - w, -6 - h),
                (-w / 2, 12),
                (-w / 2, -12 - h),
            ];
            let fits = |(dx, dy): (i32, i32)| {
                let b = [mx + dx, my + dy, mx + dx + w, my + dy + h];
                let inside =
                    b[0] >= xr.start && b[2] <= xr.end && b[1] >= yr.start && b[3] <= yr.end;
                let clear_of_markers = markers
                    .iter()
                    .all(|&(x, y)| x + 8 < b[0] || x - 8 > b[2] || y + 8 < b[1] || y - 8 > b[3]);
                let clear_of_notes = placed
                    .iter()
                    .all(|o| o[2] < b[0] || o[0] > b[2] || o[3] < b[1] || o[1] > b[3]);
                inside && clear_of_markers && clear_of_notes
            };
            let (dx, dy) = candidates
                .iter()
                .copied()
                .find(|c| fits(*c))
                .unwrap_or(candidates[0]);
            placed.push([mx + dx, my + dy, mx + dx + w, my + dy + h]);
            chart_text(
                &mut chart,
                note,
                at,
                (dx, dy),
                s.style.colour,
                Pos::new(HPos::Left, VPos::Top),
            )?;
        }
    }
    Ok(())
}

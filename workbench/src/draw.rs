//! `graspbench draw --grasp FILE [--wrench …] --out grasp.svg`: the picture a user checks before
//! trusting a grasp file — three orthographic views (front x–z, side y–z, top x–y) of the
//! contacts, their inward normals and friction cones, and, given a wrench, each contact's force
//! as an arrow from the contact scaled to its magnitude, the required resultant force at the
//! object origin (the point torques are taken about) on the same scale, and the wrench, σ and the
//! status in the caption. Every view has the same scale on both axes.
//!
//! A friction cone `{f : ‖f_t‖ ≤ μ f_n}` (docs/method.md §1.2) is drawn as the projection of the
//! solid cone of unit-length generators `(n + μ(cos θ o + sin θ t))/√(1 + μ²)` around the inward
//! normal `n`, scaled to a fixed fraction of the grasp's size: the convex hull of its apex and
//! rim, with the rim outlined. A force inside its cone shows as an arrow inside the shaded
//! region in every view. A frictionless contact has no cone, only its normal.
//!
//! The forces come from `solve`'s path (any registered solver, default the SOCP) and are checked
//! by `verify` before they are drawn; the residual and cone violation are in the caption.

use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use grasp_solvers::{Grasp, Solution, Verification, verify};

use crate::cli::DrawArgs;
use crate::plot::canvas::{PALETTE, colour, nice_step, plain};
use crate::table::{num, sci};
use grasp_solvers::random::Shape;

/// Side of one view (px).
const VIEW: u32 = 520;
/// Generators drawn per cone.
const CONE_SIDES: usize = 24;

/// The three views: name, and the indices of the horizontal and vertical object axes.
const VIEWS: [(&str, usize, usize); 3] = [
    ("front (x right, z up)", 0, 2),
    ("side (y right, z up)", 1, 2),
    ("top (x right, y up)", 0, 1),
];
const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// What is drawn, in object coordinates.
struct Scene {
    /// Contact positions.
    positions: Vec<Vector3<f64>>,
    /// Normal arrows (tail, head).
    normals: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Cone apex and rim points, per contact (`None`: frictionless).
    cones: Vec<Option<Vec<Vector3<f64>>>>,
    /// Force arrows (tail, head), per contact.
    forces: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// The resultant force the contacts must apply, drawn at the object origin.
    resultant: Option<(Vector3<f64>, Vector3<f64>)>,
    /// The object's surface, when the grasp file names it.
    shape: Option<Shape>,
}

/// The colour of contact `i`: the palette without its black, which the resultant force and the
/// origin use.
fn contact_colour(i: usize) -> RGBColor {
    colour(1 + i % (PALETTE.len() - 1))
}

/// The outline of `shape` in a view with object axes `h` (horizontal) and `v` (vertical): a
/// closed polygon (orthographic projection: a sphere's and an ellipsoid's is the ellipse of the
/// two semi-axes, a box's the rectangle of its half extents, a cylinder along z a rectangle from
/// the front and side and a circle from the top).
fn outline(shape: &Shape, h: usize, v: usize) -> Vec<(f64, f64)> {
    let ellipse = |a: f64, b: f64| -> Vec<(f64, f64)> {
        (0..=72)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 72.0;
                (a * t.cos(), b * t.sin())
            })
            .collect()
    };
    let rect = |a: f64, b: f64| vec![(-a, -b), (a, -b), (a, b), (-a, b), (-a, -b)];
    match *shape {
        // The contact families on a sphere's cap or equator sit on the whole sphere.
        Shape::Sphere { radius }
        | Shape::PressedFromAbove { radius }
        | Shape::HeldFromBelow { radius }
        | Shape::Planar { radius } => ellipse(radius, radius),
        Shape::Ellipsoid { semi_axes: s } => ellipse(s[h], s[v]),
        Shape::Box { half_extents: e } => rect(e[h], e[v]),
        Shape::Cylinder {
            radius,
            half_height,
        } => {
            let extent = |k: usize| if k == 2 { half_height } else { radius };
            if v == 2 || h == 2 {
                rect(extent(h), extent(v))
            } else {
                ellipse(radius, radius)
            }
        }
    }
}

/// The extreme points of `shape` along each axis (for the views' ranges).
fn shape_extent(shape: &Shape) -> Vector3<f64> {
    match *shape {
        Shape::Sphere { radius }
        | Shape::PressedFromAbove { radius }
        | Shape::HeldFromBelow { radius }
        | Shape::Planar { radius } => Vector3::repeat(radius),
        Shape::Ellipsoid { semi_axes: s } | Shape::Box { half_extents: s } => Vector3::from(s),
        Shape::Cylinder {
            radius,
            half_height,
        } => Vector3::new(radius, radius, half_height),
    }
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("drawing failed: {e:?}")
}

fn font(size: f64) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&BLACK)
}

/// The scene of a grasp and, optionally, its forces: cones and normals take 35% of the grasp's
/// radius (largest contact distance from the centroid), the largest force arrow 60%.
fn scene(grasp: &Grasp, forces: Option<(&Solution, Vector3<f64>)>) -> Scene {
    let positions: Vec<Vector3<f64>> = grasp.contacts().iter().map(|c| c.position()).collect();
    // The grasp's size: contacts' distances from their centroid.
    let centroid = positions.iter().sum::<Vector3<f64>>() / positions.len().max(1) as f64;
    let radius = positions
        .iter()
        .map(|p| (p - centroid).norm())
        .fold(0.0, f64::max);
    let radius = if radius > 0.0 { radius } else { 1.0 };
    let cone_len = 0.35 * radius;
    let mut normals = Vec::new();
    let mut cones = Vec::new();
    for c in grasp.contacts() {
        let (p, n) = (c.position(), c.normal());
        normals.push((p, p + n * cone_len * 1.15));
        if c.is_frictionless() {
            cones.push(None);
            continue;
        }
        let scale = cone_len / (1.0 + c.mu() * c.mu()).sqrt();
        let mut pts = vec![p];
        for k in 0..CONE_SIDES {
            let th = std::f64::consts::TAU * k as f64 / CONE_SIDES as f64;
            let g = n + (c.tangent() * th.cos() + c.bitangent() * th.sin()) * c.mu();
            pts.push(p + g * scale);
        }
        cones.push(Some(pts));
    }
    let mut arrows = Vec::new();
    let mut resultant = None;
    if let Some((sol, force)) = forces {
        let vectors: Vec<Vector3<f64>> = sol
            .contacts
            .iter()
            .map(|f| Vector3::from(f.force))
            .collect();
        let largest = vectors
            .iter()
            .map(|v| v.norm())
            .chain(std::iter::once(force.norm()))
            .fold(0.0, f64::max);
        if largest > 0.0 {
            let s = 0.6 * radius / largest;
            arrows = positions
                .iter()
                .zip(&vectors)
                .map(|(p, v)| (*p, p + v * s))
                .collect();
            if force.norm() > 0.0 {
                resultant = Some((Vector3::zeros(), force * s));
            }
        }
    }
    Scene {
        positions,
        normals,
        cones,
        forces: arrows,
        resultant,
        shape: grasp.shape,
    }
}

/// 2-D convex hull (Andrew's monotone chain), counter-clockwise.
fn hull(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut lower: Vec<(f64, f64)> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<(f64, f64)> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// The chart of one view.
fn view_chart<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
    title: &str,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
) -> Result<ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>, String> {
    ChartBuilder::on(area)
        .caption(title, font(23.0))
        .margin(10)
        .margin_right(24)
        .x_label_area_size(52)
        // Room for tick labels of up to six characters ("-0.025") beside the axis title.
        .y_label_area_size(96)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)
}

/// Width over height of a view's plotting area, measured on a scratch drawing (the caption and
/// label areas are laid out by plotters).
fn view_aspect() -> Result<f64, String> {
    let mut scratch = String::new();
    let root = SVGBackend::with_string(&mut scratch, (VIEW, VIEW)).into_drawing_area();
    let chart = view_chart(&root, VIEWS[0].0, ((0.0, 1.0), (0.0, 1.0)))?;
    let (w, h) = chart.plotting_area().dim_in_pixel();
    Ok(f64::from(w) / f64::from(h.max(1)))
}

/// One view of the scene in `area`.
fn draw_view(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    s: &Scene,
    (title, h, v): (&str, usize, usize),
    range: ((f64, f64), (f64, f64)),
) -> Result<(), String> {
    let ((x0, x1), (y0, y1)) = range;
    let mut chart = view_chart(area, title, range)?;
    let xfmt = |t: &f64| tick_label(*t, x1 - x0);
    let yfmt = |t: &f64| tick_label(*t, y1 - y0);
    chart
        .configure_mesh()
        .x_desc(format!("{} (grasp length unit)", AXIS_NAMES[h]))
        .y_desc(format!("{} (grasp length unit)", AXIS_NAMES[v]))
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .x_labels(6)
        .y_labels(6)
        .label_style(font(19.0))
        .axis_desc_style(font(20.0))
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(RGBColor(245, 245, 245))
        .draw()
        .map_err(err)?;
    let p2 = |p: &Vector3<f64>| (p[h], p[v]);
    let c = (0.0, 0.0);
    // The object origin, which torques are taken about, as a small cross.
    let d = (x1 - x0) * 0.015;
    for seg in [
        [(c.0 - d, c.1), (c.0 + d, c.1)],
        [(c.0, c.1 - d), (c.0, c.1 + d)],
    ] {
        chart
            .draw_series(std::iter::once(PathElement::new(
                seg.to_vec(),
                BLACK.stroke_width(2),
            )))
            .map_err(err)?;
    }
    if let Some(shape) = &s.shape {
        let line = outline(shape, h, v);
        chart
            .draw_series(std::iter::once(Polygon::new(
                line.clone(),
                RGBColor(120, 120, 120).mix(0.10).filled(),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                line,
                RGBColor(110, 110, 110).stroke_width(2),
            )))
            .map_err(err)?;
    }
    for (i, cone) in s.cones.iter().enumerate() {
        let Some(pts) = cone else { continue };
        let col = contact_colour(i);
        let outline = hull(pts.iter().map(p2).collect());
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline,
                col.mix(0.16).filled(),
            )))
            .map_err(err)?;
        let mut rim: Vec<(f64, f64)> = pts[1..].iter().map(p2).collect();
        rim.push(rim[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(
                rim,
                col.mix(0.7).stroke_width(1),
            )))
            .map_err(err)?;
    }
    let arrow = |chart: &mut ChartContext<'_, SVGBackend<'_>, _>,
                 (a, b): &(Vector3<f64>, Vector3<f64>),
                 style: ShapeStyle,
                 dashed: bool|
     -> Result<(), String> {
        let (pa, pb) = (p2(a), p2(b));
        let (dx, dy) = (pb.0 - pa.0, pb.1 - pa.1);
        let len = (dx * dx + dy * dy).sqrt();
        if dashed {
            chart
                .draw_series(std::iter::once(DashedPathElement::new(
                    vec![pa, pb],
                    7,
                    5,
                    style,
                )))
                .map_err(err)?;
        } else {
            chart
                .draw_series(std::iter::once(PathElement::new(vec![pa, pb], style)))
                .map_err(err)?;
        }
        // A head only where the arrow is long enough in this view to show a direction.
        if len > (x1 - x0) * 0.02 {
            let head = ((x1 - x0) * 0.025).min(0.45 * len);
            let (ux, uy) = (dx / len, dy / len);
            let left = (
                pb.0 - head * (ux * 0.87 - uy * 0.5),
                pb.1 - head * (uy * 0.87 + ux * 0.5),
            );
            let right = (
                pb.0 - head * (ux * 0.87 + uy * 0.5),
                pb.1 - head * (uy * 0.87 - ux * 0.5),
            );
            chart
                .draw_series(std::iter::once(Polygon::new(
                    vec![pb, left, right],
                    style.color.filled(),
                )))
                .map_err(err)?;
        }
        Ok(())
    };
    for n in &s.normals {
        arrow(&mut chart, n, RGBColor(90, 90, 90).stroke_width(1), true)?;
    }
    if let Some(r) = &s.resultant {
        arrow(&mut chart, r, BLACK.stroke_width(3), false)?;
    }
    for (i, f) in s.forces.iter().enumerate() {
        arrow(&mut chart, f, contact_colour(i).stroke_width(4), false)?;
    }
    for (i, p) in s.positions.iter().enumerate() {
        chart
            .draw_series(std::iter::once(Circle::new(
                p2(p),
                6,
                contact_colour(i).filled(),
            )))
            .map_err(err)?;
    }
    // One label per spot: contacts that project onto the same point share it ("2, 4"). It sits
    // away from the origin, or to the lower right of a contact at the origin.
    let near = (x1 - x0) * 0.02;
    let mut spots: Vec<((f64, f64), Vec<usize>)> = Vec::new();
    for (i, p) in s.positions.iter().enumerate() {
        let q = p2(p);
        match spots
            .iter_mut()
            .find(|(at, _)| (at.0 - q.0).hypot(at.1 - q.1) < near)
        {
            Some((_, ids)) => ids.push(i),
            None => spots.push((q, vec![i])),
        }
    }
    // Label boxes in data units (px scaled by the plotting area): each label tries directions
    // around "away from the origin" and two distances, and takes the first place clear of every
    // contact dot and earlier label.
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    let (sx, sy) = (
        (x1 - x0) / f64::from(pw.max(1)),
        (y1 - y0) / f64::from(ph.max(1)),
    );
    let dots: Vec<(f64, f64)> = s.positions.iter().map(p2).collect();
    let mut taken: Vec<[f64; 4]> = Vec::new();
    for (q, ids) in spots {
        let (ox, oy) = (q.0 - c.0, q.1 - c.1);
        let l = ox.hypot(oy);
        let (ox, oy) = if l < near {
            (0.7, -0.7)
        } else {
            (ox / l, oy / l)
        };
        let text = ids
            .iter()
            .map(|i| (i + 1).to_string())
            .collect::<Vec<_>>()
            .join(", ");
        let (w, hh) = ((11.0 * text.chars().count() as f64 + 4.0) * sx, 20.0 * sy);
        let box_at = |(x, y): (f64, f64)| [x - w / 2.0, y - hh / 2.0, x + w / 2.0, y + hh / 2.0];
        let clear = |b: &[f64; 4]| {
            let dot = 9.0 * sx;
            dots.iter().all(|d| {
                d.0 + dot < b[0] || d.0 - dot > b[2] || d.1 + dot < b[1] || d.1 - dot > b[3]
            }) && taken
                .iter()
                .all(|o| o[2] < b[0] || o[0] > b[2] || o[3] < b[1] || o[1] > b[3])
        };
        let base = 22.0 * sx + w / 2.0;
        let mut choice = None;
        'search: for dist in [1.0, 1.6, 2.4] {
            for turn in [
                0.0f64,
                0.5,
                -0.5,
                1.0,
                -1.0,
                1.6,
                -1.6,
                2.4,
                -2.4,
                std::f64::consts::PI,
            ] {
                let (cs, sn) = (turn.cos(), turn.sin());
                let (dx, dy) = (ox * cs - oy * sn, ox * sn + oy * cs);
                let at = (q.0 + dx * base * dist, q.1 + dy * base * dist * sy / sx);
                let b = box_at(at);
                if b[0] >= x0 && b[2] <= x1 && b[1] >= y0 && b[3] <= y1 && clear(&b) {
                    choice = Some(at);
                    break 'search;
                }
            }
        }
        let at = choice.unwrap_or((q.0 + ox * base, q.1 + oy * base * sy / sx));
        taken.push(box_at(at));
        let col = if ids.len() == 1 {
            contact_colour(ids[0])
        } else {
            RGBColor(40, 40, 40)
        };
        chart
            .draw_series(std::iter::once(Text::new(
                text,
                at,
                font(22.0)
                    .color(&col)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            )))
            .map_err(err)?;
    }
    Ok(())
}

/// A tick label of an axis spanning `span`: the value rounded to a hundredth of the tick step,
/// so that a tick at zero reads `0`, not the `6.9·10⁻¹⁸` of its floating-point sum.
fn tick_label(t: f64, span: f64) -> String {
    let unit = nice_step(span / 6.0) / 100.0;
    let v = if unit > 0.0 && unit.is_finite() {
        (t / unit).round() * unit
    } else {
        t
    };
    plain(if v.abs() < unit * 0.5 { 0.0 } else { v })
}

/// Ranges of the same scale on both axes and in every view (the plotting areas' width over
/// height is `aspect`), holding every point and the origin.
fn ranges(s: &Scene, aspect: f64) -> [((f64, f64), (f64, f64)); 3] {
    let mut pts: Vec<Vector3<f64>> = s.positions.clone();
    pts.push(Vector3::zeros());
    pts.extend(s.normals.iter().map(|n| n.1));
    pts.extend(s.cones.iter().flatten().flatten().copied());
    pts.extend(s.forces.iter().map(|f| f.1));
    pts.extend(s.resultant.iter().map(|f| f.1));
    if let Some(e) = s.shape.as_ref().map(shape_extent) {
        pts.extend([e, -e]);
    }
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in &pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let half = 0.5 * (hi - lo).max() * 1.15 + 1e-9;
    let mid = (lo + hi) * 0.5;
    let (hx, hy) = if aspect >= 1.0 {
        (half * aspect, half)
    } else {
        (half, half / aspect)
    };
    VIEWS.map(|(_, h, v)| ((mid[h] - hx, mid[h] + hx), (mid[v] - hy, mid[v] + hy)))
}

/// The caption lines: the grasp, the wrench, the answer and its check, one line per contact.
fn caption(
    grasp: &Grasp,
    args: &DrawArgs,
    answer: Option<&(Solution, Verification)>,
) -> Vec<String> {
    let name = grasp.name.as_deref().unwrap_or("(unnamed grasp)");
    let mut lines = vec![format!(
        "{name}: {} contacts. Shaded: friction cones (μ) around the inward normals (dashed); + marks the object origin.",
        grasp.len()
    )];
    if let (Some(w), Some((sol, v))) = (args.wrench, answer) {
        let w: Vec<String> = w.iter().map(|x| crate::plot::canvas::plain(*x)).collect();
        lines.push(format!(
            "Wrench w_res = ({}; {}) [force; torque about the object origin], magnitude {}, solver {}.",
            w[..3].join(", "),
            w[3..].join(", "),
            args.magnitude.name(),
            args.solver.name()
        ));
        let bounds = match (sol.lower_bound, sol.upper_bound) {
            (Some(lo), Some(up)) => {
                format!(", certified bounds [{}, {}]", num(Some(lo)), num(Some(up)))
            }
            (Some(lo), None) => format!(", certified lower bound {}", num(Some(lo))),
            (None, Some(up)) => format!(", certified upper bound {}", num(Some(up))),
            (None, None) => String::new(),
        };
        let mut status = format!("Status {}, σ = {}{bounds}", sol.status, num(sol.sigma));
        if let Some(u) = sol.certificate {
            status += &format!(
                "; certificate u = [{}]",
                u.map(|x| format!("{x:.3}")).join(", ")
            );
        }
        if !sol.contacts.is_empty() {
            status += &format!(
                "; verify: residual {}, cone violation {}.",
                sci(v.residual),
                sci(v.cone_violation)
            );
        }
        lines.push(status);
        if !sol.contacts.is_empty() {
            let largest = sol
                .contacts
                .iter()
                .map(|f| Vector3::from(f.force).norm())
                .fold(0.0, f64::max);
            lines.push(format!(
                "Arrows: each contact's force from the contact, length ∝ |f| (longest {}); black: the required resultant force at the origin, same scale.",
                num(Some(largest))
            ));
        }
    }
    for (i, c) in grasp.contacts().iter().enumerate() {
        let kind = if c.is_frictionless() {
            "frictionless".to_string()
        } else if c.is_hard() {
            format!("hard, μ {}", c.mu())
        } else {
            format!("soft, μ {}, μ_s {}", c.mu(), c.mu_spin())
        };
        let mut line = format!("{}: {kind}", i + 1);
        if let Some((sol, _)) = answer
            && let Some(f) = sol.contacts.get(i)
        {
            // Rounded values print without a sign of their rounding error ("-0.0000").
            let fixed = |x: f64| {
                let s = format!("{x:.4}");
                if s == "-0.0000" {
                    "0.0000".to_string()
                } else {
                    s
                }
            };
            let t = f.tangential[0].hypot(f.tangential[1]);
            line += &format!(
                "; normal force {}, tangential {}",
                fixed(f.normal_force),
                fixed(t)
            );
            if !c.is_hard() {
                line += &format!(", spin {}", fixed(f.spin));
            }
        }
        lines.push(line);
    }
    lines
}

/// The SVG of a grasp and, when `answer` is given, its forces.
pub fn render(
    grasp: &Grasp,
    args: &DrawArgs,
    answer: Option<&(Solution, Verification)>,
) -> Result<String, String> {
    let forces = match (answer, args.wrench) {
        (Some((sol, _)), Some(w)) if !sol.contacts.is_empty() => {
            Some((sol, Vector3::new(w[0], w[1], w[2])))
        }
        _ => None,
    };
    let s = scene(grasp, forces);
    let lines = caption(grasp, args, answer);
    let width = VIEW * 3;
    let caption_h = 20 + 26 * lines.len() as u32;
    let height = 56 + VIEW + caption_h;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        root.draw(&Text::new(
            format!("Grasp: {}", grasp.name.as_deref().unwrap_or("(unnamed)")),
            (width as i32 / 2, 14),
            font(27.0).pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(err)?;
        let body = root.margin(56, 0, 0, 0);
        let (views, text) = body.split_vertically(VIEW);
        let areas = views.split_evenly((1, 3));
        let r = ranges(&s, view_aspect()?);
        for ((view, area), range) in VIEWS.iter().zip(areas.iter()).zip(r) {
            draw_view(area, &s, *view, range)?;
        }
        for (i, line) in lines.iter().enumerate() {
            text.draw(&Text::new(
                line.clone(),
                (28, 10 + 26 * i as i32),
                font(19.0).pos(Pos::new(HPos::Left, VPos::Top)),
            ))
            .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

pub fn run(args: &DrawArgs) -> Result<(), String> {
    let grasp = Grasp::load(&args.grasp).map_err(|e| e.to_string())?;
    let answer = match &args.wrench {
        Some(w) => {
            let choice = args
                .settings
                .choice(args.solver)
                .map_err(|e| format!("{}: {e}", args.solver))?;
            let mut prepared = choice
                .prepare(&grasp, args.magnitude)
                .map_err(|e| e.to_string())?;
            let sol = prepared.solve(w).map_err(|e| e.to_string())?;
            let v = verify(prepared.wrench_set(), w, &sol.contacts);
            Some((sol, v))
        }
        None => None,
    };
    let svg = render(&grasp, args, answer.as_ref())?;
    std::fs::write(&args.out, svg)
        .map_err(|e| format!("--out: cannot write {}: {e}", args.out.display()))?;
    match &answer {
        Some((sol, _)) => println!(
            "wrote {}: {} contacts, status {}, σ {}",
            args.out.display(),
            grasp.len(),
            sol.status,
            num(sol.sigma)
        ),
        None => println!("wrote {}: {} contacts", args.out.display(), grasp.len()),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_square_with_an_inner_point() {
        let h = hull(vec![
            (0.0, 0.0),
            (1.0, 0.0),
            (0.5, 0.5),
            (1.0, 1.0),
            (0.0, 1.0),
        ]);
        assert_eq!(h, vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
    }
}

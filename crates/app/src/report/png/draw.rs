//! A picture in the world and its drawing: layers of bodies, points, paths
//! and ticks, each with its style and legend entry ([`Picture`]), drawn in
//! the three axis-aligned views of each region, with the title above and the
//! legend below ([`render`]).

use std::ops::Range;
use std::path::Path;

use nalgebra::{Point3, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;

use anyhow::Result;

use super::palette as colour;
use super::solids::hull;
use super::WIDTH;
use crate::report::{draw_png, out_err};

/// Margin around what a view shows (m).
const MARGIN: f64 = 0.06;

/// How a layer is drawn: its colour, the opacity of its bodies' fill (0: none)
/// and the width of their outline or of its lines (px, 0: none).
#[derive(Clone, Copy, Debug)]
pub(super) struct Style {
    pub(super) colour: RGBColor,
    pub(super) fill: f64,
    pub(super) stroke: u32,
}

impl Style {
    pub(super) const fn new(colour: RGBColor, fill: f64, stroke: u32) -> Self {
        Self {
            colour,
            fill,
            stroke,
        }
    }
}

/// A line segment (tail, tip): a grasp's approach.
pub(super) type Tick = (Point3<f64>, Point3<f64>);

/// One thing to draw, in world coordinates.
pub(super) enum Mark {
    /// A convex body: the hull of its points' projection.
    Solid(Vec<Point3<f64>>),
    /// Points, each a dot of this radius (px).
    Dots(Vec<Point3<f64>>, u32),
    /// A polyline.
    Path(Vec<Point3<f64>>),
    /// Line segments (tail, tip).
    Ticks(Vec<Tick>),
    /// A ring around a point.
    Ring(Point3<f64>),
    /// A name at a point.
    Label(Point3<f64>, String),
}

/// What a legend entry shows of its style.
#[derive(Clone, Copy, Debug)]
pub(super) enum Swatch {
    Body,
    Line,
    Dot,
}

/// Marks drawn in one style, with their legend entry (none: not listed).
pub(super) struct Layer {
    pub(super) style: Style,
    pub(super) marks: Vec<Mark>,
    pub(super) legend: Option<(Swatch, String)>,
    /// Whether the work cell's view is fitted around it (not the cloud: it
    /// holds the floor and the walls the camera saw).
    pub(super) frames: bool,
}

impl Layer {
    pub(super) fn new(
        style: Style,
        marks: Vec<Mark>,
        swatch: Swatch,
        label: impl Into<String>,
    ) -> Self {
        Self {
            style,
            marks,
            legend: Some((swatch, label.into())),
            frames: true,
        }
    }

    pub(super) fn unlisted(style: Style, marks: Vec<Mark>) -> Self {
        Self {
            style,
            marks,
            legend: None,
            frames: true,
        }
    }

    pub(super) fn points(&self) -> impl Iterator<Item = &Point3<f64>> {
        self.marks
            .iter()
            .flat_map(|m| -> Box<dyn Iterator<Item = &Point3<f64>>> {
                match m {
                    Mark::Solid(p) | Mark::Dots(p, _) | Mark::Path(p) => Box::new(p.iter()),
                    Mark::Ticks(t) => Box::new(t.iter().flat_map(|(a, b)| [a, b])),
                    Mark::Ring(p) | Mark::Label(p, _) => Box::new(std::iter::once(p)),
                }
            })
    }
}

/// A box in the world, from its low to its high corner.
pub(super) type Bounds = (Vector3<f64>, Vector3<f64>);

/// The bounds of `points` grown by [`MARGIN`]; `None` without finite points.
pub(super) fn bounds<'a>(points: impl Iterator<Item = &'a Point3<f64>>) -> Option<Bounds> {
    let mut b: Option<Bounds> = None;
    for p in points.filter(|p| p.coords.iter().all(|c| c.is_finite())) {
        b = Some(match b {
            None => (p.coords, p.coords),
            Some((lo, hi)) => (lo.inf(&p.coords), hi.sup(&p.coords)),
        });
    }
    b.map(|(lo, hi)| (lo.add_scalar(-MARGIN), hi.add_scalar(MARGIN)))
}

/// What a picture holds: its title lines (text, colour), its layers in
/// drawing order, and the two regions it is seen at (the whole work cell, and
/// close to the object).
pub(super) struct Picture {
    pub(super) title: Vec<(String, RGBColor)>,
    pub(super) layers: Vec<Layer>,
    pub(super) cell: Bounds,
    pub(super) close: Option<Bounds>,
}

/// An axis-aligned orthographic view: the world axes drawn right and up.
pub(super) struct View {
    name: &'static str,
    axes: (usize, usize),
}

/// Top (x right, y up), front (seen from +x, looking at the robot: y right, z
/// up) and side (seen from −y: x right, z up), right-handed all three.
pub(super) const VIEWS: [View; 3] = [
    View {
        name: "top (from +z)",
        axes: (0, 1),
    },
    View {
        name: "front (from +x)",
        axes: (1, 2),
    },
    View {
        name: "side (from -y)",
        axes: (0, 2),
    },
];

pub(super) const AXIS_NAMES: [&str; 3] = ["x (m)", "y (m)", "z (m)"];

/// Pixel sizes of the layout.
pub(super) const TITLE_LINE: u32 = 26;
pub(super) const PANEL_HEIGHT: u32 = 560;
pub(super) const LEGEND_FONT: u32 = 15;
pub(super) const LEGEND_LINE: u32 = 24;

/// Width of `text` at `size` px in the compiled-in monospace font (its
/// advance is 1233/2048 of an em): the layout is fixed before anything is
/// drawn.
pub(super) fn text_width(text: &str, size: u32) -> u32 {
    (text.chars().count() as f64 * size as f64 * 0.602).ceil() as u32
}

/// The legend's rows: each entry's (x, row) and the number of rows.
pub(super) fn legend_layout(layers: &[Layer]) -> (Vec<(i32, i32)>, u32) {
    let (mut x, mut row) = (16i32, 0i32);
    let mut at = Vec::new();
    for l in layers {
        let Some((_, label)) = &l.legend else {
            at.push((0, -1));
            continue;
        };
        let w = 36 + text_width(label, LEGEND_FONT) as i32 + 22;
        if x > 16 && x + w > WIDTH as i32 - 16 {
            x = 16;
            row += 1;
        }
        at.push((x, row));
        x += w;
    }
    (at, row as u32 + 1)
}

/// Draws `pic` into a PNG at `path`.
pub(super) fn render(path: &Path, pic: &Picture) -> Result<()> {
    let (at, rows) = legend_layout(&pic.layers);
    let head = 14 + TITLE_LINE * pic.title.len() as u32;
    let regions: Vec<(&Bounds, &str)> = std::iter::once((&pic.cell, "work cell"))
        .chain(pic.close.as_ref().map(|c| (c, "close-up")))
        .collect();
    let legend_h = 34 + LEGEND_LINE * rows;
    let height = head + PANEL_HEIGHT * regions.len() as u32 + legend_h;
    draw_png(path, (WIDTH, height), |root| {
        root.fill(&WHITE).map_err(out_err)?;
        let (top, rest) = root.split_vertically(head);
        for (i, (line, c)) in pic.title.iter().enumerate() {
            let size = if i == 0 { 18 } else { 16 };
            top.draw(&Text::new(
                line.as_str(),
                (16, 10 + (TITLE_LINE * i as u32) as i32),
                ("sans-serif", size).into_font().color(c),
            ))
            .map_err(out_err)?;
        }
        let (body, legend) = rest.split_vertically(PANEL_HEIGHT * regions.len() as u32);
        let rows_of_panels = body.split_evenly((regions.len(), 3));
        for (k, panel) in rows_of_panels.iter().enumerate() {
            let (region, what) = regions[k / 3];
            let view = &VIEWS[k % 3];
            draw_view(panel, view, what, region, &pic.layers)?;
        }
        draw_legend(&legend, &pic.layers, &at)?;
        Ok(())
    })
}

/// The x and y ranges that show `region` in a plot of `w` × `h` px with one
/// scale on both axes.
pub(super) fn equal_ranges(
    region: &Bounds,
    (ax, ay): (usize, usize),
    w: u32,
    h: u32,
) -> [Range<f64>; 2] {
    let (lo, hi) = region;
    let span = |a: usize| (hi[a] - lo[a]).max(1e-3);
    let per_px = (span(ax) / w.max(1) as f64).max(span(ay) / h.max(1) as f64);
    let range = |a: usize, px: u32| {
        let c = 0.5 * (lo[a] + hi[a]);
        let half = 0.5 * per_px * px as f64;
        c - half..c + half
    };
    [range(ax, w), range(ay, h)]
}

/// Draws every layer in one view of `region`, with its axes.
pub(super) fn draw_view(
    panel: &DrawingArea<BitMapBackend<'_>, Shift>,
    view: &View,
    what: &str,
    region: &Bounds,
    layers: &[Layer],
) -> Result<()> {
    let (ax, ay) = view.axes;
    let title = format!("{what}, {}", view.name);
    let area = panel
        .titled(&title, ("sans-serif", 17).into_font().color(&colour::TEXT))
        .map_err(out_err)?;
    let build = |xr: Range<f64>, yr: Range<f64>| {
        ChartBuilder::on(&area)
            .margin(10)
            .margin_top(4)
            .x_label_area_size(42)
            .y_label_area_size(62)
            .build_cartesian_2d(xr, yr)
            .map_err(out_err)
    };
    // the plotting area's size is known once a chart is laid out
    let (w, h) = build(0.0..1.0, 0.0..1.0)?.plotting_area().dim_in_pixel();
    let [xr, yr] = equal_ranges(region, view.axes, w, h);
    let clip = [xr.start, xr.end, yr.start, yr.end];
    let mut chart = build(xr, yr)?;
    chart
        .configure_mesh()
        .x_desc(AXIS_NAMES[ax])
        .y_desc(AXIS_NAMES[ay])
        .x_labels(8)
        .y_labels(8)
        .label_style(("sans-serif", 13).into_font().color(&colour::TEXT))
        .axis_desc_style(("sans-serif", 14).into_font().color(&colour::TEXT))
        .x_label_formatter(&|v| format!("{v:.2}"))
        .y_label_formatter(&|v| format!("{v:.2}"))
        .bold_line_style(RGBColor(222, 222, 222))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()
        .map_err(out_err)?;
    let flat = |p: &Point3<f64>| (p[ax], p[ay]);
    let inside =
        |q: &(f64, f64)| q.0 >= clip[0] && q.0 <= clip[1] && q.1 >= clip[2] && q.1 <= clip[3];
    for layer in layers {
        let s = layer.style;
        let line = s.colour.stroke_width(s.stroke.max(1));
        for m in &layer.marks {
            match m {
                Mark::Solid(pts) => {
                    let outline = clip_polygon(hull(pts.iter().map(flat).collect()), &clip);
                    if outline.len() < 3 {
                        continue;
                    }
                    if s.fill > 0.0 {
                        chart
                            .draw_series(std::iter::once(Polygon::new(
                                outline.clone(),
                                s.colour.mix(s.fill).filled(),
                            )))
                            .map_err(out_err)?;
                    }
                    if s.stroke > 0 {
                        let mut closed = outline;
                        closed.push(closed[0]);
                        chart
                            .draw_series(std::iter::once(PathElement::new(closed, line)))
                            .map_err(out_err)?;
                    }
                }
                Mark::Dots(pts, r) => {
                    chart
                        .draw_series(
                            pts.iter()
                                .map(flat)
                                .filter(inside)
                                .map(|q| Circle::new(q, *r, s.colour.mix(s.fill).filled())),
                        )
                        .map_err(out_err)?;
                }
                Mark::Path(pts) => {
                    let flat: Vec<(f64, f64)> = pts.iter().map(flat).collect();
                    for run in clip_polyline(&flat, &clip) {
                        chart
                            .draw_series(std::iter::once(PathElement::new(run, line)))
                            .map_err(out_err)?;
                    }
                }
                Mark::Ticks(ticks) => {
                    let segs = ticks
                        .iter()
                        .flat_map(|(a, b)| clip_polyline(&[flat(a), flat(b)], &clip));
                    chart
                        .draw_series(segs.map(|run| PathElement::new(run, line)))
                        .map_err(out_err)?;
                }
                Mark::Ring(p) => {
                    let q = flat(p);
                    if inside(&q) {
                        chart
                            .draw_series(std::iter::once(Circle::new(
                                q,
                                6,
                                s.colour.stroke_width(2),
                            )))
                            .map_err(out_err)?;
                    }
                }
                Mark::Label(p, text) => {
                    let q = flat(p);
                    if inside(&q) {
                        chart
                            .draw_series(std::iter::once(Text::new(
                                text.clone(),
                                q,
                                ("sans-serif", 14).into_font().color(&s.colour),
                            )))
                            .map_err(out_err)?;
                    }
                }
            }
        }
    }
    Ok(())
}

/// Draws the legend: a swatch of each listed layer's style and its label, at
/// the places [`legend_layout`] gave.
pub(super) fn draw_legend(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    layers: &[Layer],
    at: &[(i32, i32)],
) -> Result<()> {
    area.draw(&Text::new(
        "legend",
        (16, 6),
        ("sans-serif", 15).into_font().color(&colour::FAINT_TEXT),
    ))
    .map_err(out_err)?;
    for (l, &(x, row)) in layers.iter().zip(at) {
        let Some((swatch, label)) = &l.legend else {
            continue;
        };
        let y = 28 + row * LEGEND_LINE as i32;
        let s = l.style;
        match swatch {
            Swatch::Body => {
                let r = [(x, y + 2), (x + 28, y + 16)];
                area.draw(&Rectangle::new(r, s.colour.mix(s.fill.max(0.25)).filled()))
                    .map_err(out_err)?;
                area.draw(&Rectangle::new(r, s.colour.stroke_width(s.stroke.max(1))))
                    .map_err(out_err)?;
            }
            Swatch::Line => {
                area.draw(&PathElement::new(
                    vec![(x, y + 9), (x + 28, y + 9)],
                    s.colour.stroke_width(s.stroke.max(2)),
                ))
                .map_err(out_err)?;
            }
            Swatch::Dot => {
                area.draw(&Circle::new((x + 14, y + 9), 5, s.colour.filled()))
                    .map_err(out_err)?;
            }
        }
        area.draw(&Text::new(
            label.as_str(),
            (x + 36, y),
            ("sans-serif", LEGEND_FONT).into_font().color(&colour::TEXT),
        ))
        .map_err(out_err)?;
    }
    Ok(())
}

/// The part of a convex polygon inside the rectangle `[x0, x1, y0, y1]`
/// (Sutherland–Hodgman): plotters draws outside its plotting area, over the
/// next panel.
pub(super) fn clip_polygon(mut poly: Vec<(f64, f64)>, r: &[f64; 4]) -> Vec<(f64, f64)> {
    // each edge of the rectangle: (axis, bound, keep the side above it)
    for (axis, bound, above) in [
        (0, r[0], true),
        (0, r[1], false),
        (1, r[2], true),
        (1, r[3], false),
    ] {
        let inside = |p: &(f64, f64)| {
            let v = if axis == 0 { p.0 } else { p.1 };
            if above {
                v >= bound
            } else {
                v <= bound
            }
        };
        let cut = |a: (f64, f64), b: (f64, f64)| {
            let (va, vb) = if axis == 0 { (a.0, b.0) } else { (a.1, b.1) };
            let t = (bound - va) / (vb - va);
            (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
        };
        let mut out = Vec::with_capacity(poly.len() + 4);
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            match (inside(&a), inside(&b)) {
                (true, true) => out.push(b),
                (true, false) => out.push(cut(a, b)),
                (false, true) => {
                    out.push(cut(a, b));
                    out.push(b);
                }
                (false, false) => {}
            }
        }
        poly = out;
        if poly.is_empty() {
            break;
        }
    }
    poly
}

/// The runs of a polyline inside the rectangle `[x0, x1, y0, y1]`, each
/// segment cut where it leaves (Liang–Barsky).
pub(super) fn clip_polyline(pts: &[(f64, f64)], r: &[f64; 4]) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut open = false;
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        let mut keep = true;
        for (p, q) in [
            (-dx, a.0 - r[0]),
            (dx, r[1] - a.0),
            (-dy, a.1 - r[2]),
            (dy, r[3] - a.1),
        ] {
            if p == 0.0 {
                keep &= q >= 0.0;
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        keep &= t0 <= t1;
        if !keep {
            open = false;
            continue;
        }
        let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
        if !open || t0 > 0.0 {
            runs.push(vec![at(t0)]);
        }
        if let Some(run) = runs.last_mut() {
            run.push(at(t1));
        }
        open = t1 >= 1.0;
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_polygon_is_cut_to_the_rectangle() {
        let r = [0.0, 1.0, 0.0, 1.0];
        let sq = vec![(-1.0, -1.0), (2.0, -1.0), (2.0, 2.0), (-1.0, 2.0)];
        let c = clip_polygon(sq, &r);
        assert_eq!(c.len(), 4, "{c:?}");
        assert!(c
            .iter()
            .all(|p| p.0 >= 0.0 && p.0 <= 1.0 && p.1 >= 0.0 && p.1 <= 1.0));
        assert!(clip_polygon(vec![(2.0, 2.0), (3.0, 2.0), (3.0, 3.0)], &r).is_empty());
    }

    #[test]
    fn a_polyline_leaving_and_coming_back_is_two_runs() {
        let r = [0.0, 1.0, 0.0, 1.0];
        let runs = clip_polyline(&[(0.5, 0.5), (0.5, 2.0), (0.8, 2.0), (0.8, 0.5)], &r);
        assert_eq!(runs.len(), 2, "{runs:?}");
        assert_eq!(runs[0], vec![(0.5, 0.5), (0.5, 1.0)]);
        assert_eq!(runs[1], vec![(0.8, 1.0), (0.8, 0.5)]);
        let inside = clip_polyline(&[(0.1, 0.1), (0.2, 0.2), (0.3, 0.1)], &r);
        assert_eq!(inside, vec![vec![(0.1, 0.1), (0.2, 0.2), (0.3, 0.1)]]);
    }

    #[test]
    fn equal_ranges_keep_one_scale() {
        let region = (Vector3::new(0.0, 0.0, 0.0), Vector3::new(2.0, 1.0, 1.0));
        let [x, y] = equal_ranges(&region, (0, 1), 400, 400);
        assert!(((x.end - x.start) - (y.end - y.start)).abs() < 1e-12);
        assert!(x.end - x.start >= 2.0 && y.start <= 0.0 && y.end >= 1.0);
        let [x, y] = equal_ranges(&region, (0, 1), 400, 200);
        assert!(((x.end - x.start) / 400.0 - (y.end - y.start) / 200.0).abs() < 1e-12);
    }
}

//! The plan and a failed plan as PNG pictures from three viewpoints.

use std::path::Path;

use nalgebra::{Point3, Vector3};
use plotters::prelude::*;

use anyhow::Result;

use goalgrasp::sq_fit::Superquadric;
use goalgrasp::{Pipeline, Plan};

use super::{draw_png, object_colour, out_err, tool_path, wrap};

/// Draws the plan from three viewpoints (top, side, front): cloud in grey, the
/// superquadric at the start (blue) and goal (green), the top grasps' approach
/// directions (red to yellow by rank), the tool path of reach, transport and
/// retreat (red), the clutter in its objects' colours with their names.
///
/// # Errors
/// If drawing or writing fails.
pub fn write_png(path: &Path, pipeline: &Pipeline, plan: &Plan) -> Result<()> {
    let arm = &pipeline.scene().arms[plan.chosen];
    let mut d = arm.model.data();
    let tool: Vec<Point3<f64>> = plan
        .paths()
        .map(|p| {
            tool_path(
                &arm.model,
                &mut d,
                &p.configurations().cloned().collect::<Vec<_>>(),
            )
        })
        .unwrap_or_default();
    let sq_start = plan.object.superquadric.mesh(16).vertices;
    let sq_goal = Superquadric {
        pose: plan.object.goal,
        ..plan.object.superquadric
    }
    .mesh(16)
    .vertices;
    let grasps: Vec<(Point3<f64>, Point3<f64>)> = plan
        .outcome()
        .grasps
        .grasps
        .iter()
        .take(10)
        .map(|g| {
            let p = plan.object.start * g.object_to_tcp;
            let tip = Point3::from(p.translation.vector);
            (tip, tip - p.rotation * Vector3::z() * 0.06)
        })
        .collect();
    // Region of interest: the object, the goal and the tool path.
    let mut pts: Vec<Point3<f64>> = sq_start
        .iter()
        .chain(&sq_goal)
        .chain(&tool)
        .copied()
        .collect();
    pts.push(Point3::from(plan.object.start.translation.vector));
    let lo = pts
        .iter()
        .fold(Vector3::repeat(f64::INFINITY), |a, p| a.inf(&p.coords))
        - Vector3::repeat(0.1);
    let hi = pts
        .iter()
        .fold(Vector3::repeat(f64::NEG_INFINITY), |a, p| a.sup(&p.coords))
        + Vector3::repeat(0.1);
    draw_png(path, (1200, 420), |root| {
        root.fill(&WHITE).map_err(out_err)?;
        let panels = root.split_evenly((1, 3));
        let views: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];
        for (panel, (ax, ay)) in panels.iter().zip(views) {
            let span = (hi[ax] - lo[ax]).max(hi[ay] - lo[ay]);
            let (cx, cy) = ((hi[ax] + lo[ax]) * 0.5, (hi[ay] + lo[ay]) * 0.5);
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .build_cartesian_2d(
                    cx - span * 0.5..cx + span * 0.5,
                    cy - span * 0.5..cy + span * 0.5,
                )
                .map_err(out_err)?;
            let inside = |p: &Point3<f64>| {
                (p[ax] - cx).abs() < span * 0.5 && (p[ay] - cy).abs() < span * 0.5
            };
            let grey = RGBColor(150, 150, 150);
            chart
                .draw_series(
                    plan.object
                        .cloud
                        .iter()
                        .filter(|p| inside(p))
                        .step_by(3)
                        .map(|p| Circle::new((p[ax], p[ay]), 1, grey.filled())),
                )
                .map_err(out_err)?;
            for (c, &id) in plan.object.clutter.iter().zip(&plan.object.clutter_ids) {
                let col = object_colour(id);
                chart
                    .draw_series(
                        c.iter()
                            .filter(|p| inside(p))
                            .map(|p| Circle::new((p[ax], p[ay]), 2, col.filled())),
                    )
                    .map_err(out_err)?;
                let m = goalgrasp::sq_fit::cloud::centroid(c);
                if inside(&m) {
                    chart
                        .draw_series(std::iter::once(Text::new(
                            goalgrasp::pipeline::object_name(id),
                            (m[ax], m[ay]),
                            ("sans-serif", 13).into_font().color(&BLACK),
                        )))
                        .map_err(out_err)?;
                }
            }
            chart
                .draw_series(
                    sq_start
                        .iter()
                        .map(|p| Circle::new((p[ax], p[ay]), 1, BLUE.filled())),
                )
                .map_err(out_err)?;
            chart
                .draw_series(
                    sq_goal
                        .iter()
                        .map(|p| Circle::new((p[ax], p[ay]), 1, GREEN.filled())),
                )
                .map_err(out_err)?;
            for (rank, (tip, tail)) in grasps.iter().enumerate() {
                let c = RGBColor(255, (rank * 25).min(255) as u8, 0);
                chart
                    .draw_series(LineSeries::new(
                        [(tail[ax], tail[ay]), (tip[ax], tip[ay])],
                        c.stroke_width(2),
                    ))
                    .map_err(out_err)?;
            }
            chart
                .draw_series(LineSeries::new(
                    tool.iter().map(|p| (p[ax], p[ay])),
                    RED.stroke_width(2),
                ))
                .map_err(out_err)?;
        }
        Ok(())
    })
}

/// Draws what a failed plan saw and tried from three viewpoints (top, side,
/// front), under the reason: the cloud grey, every object of the cloud in its
/// colour with its name, the fitted superquadric at the start (blue) and the
/// goal (green) if the fit was made, the best grasps of each arm (orange).
///
/// # Errors
/// If drawing or writing fails.
pub fn write_failure_png(
    path: &Path,
    cloud: &[Point3<f64>],
    f: &goalgrasp::pipeline::PlanFailure,
) -> Result<()> {
    let mut sq_pts: Vec<(Point3<f64>, RGBColor)> = Vec::new();
    let mut grasps: Vec<(Point3<f64>, Point3<f64>)> = Vec::new();
    if let Some(obj) = &f.object {
        for (pose, c) in [(obj.start, BLUE), (obj.goal, GREEN)] {
            let m = Superquadric {
                pose,
                ..obj.superquadric
            }
            .mesh(16);
            sq_pts.extend(m.vertices.into_iter().map(|p| (p, c)));
        }
        for a in &f.arms {
            for g in a.grasps.grasps.iter().take(10) {
                let p = obj.start * g.object_to_tcp;
                let tip = Point3::from(p.translation.vector);
                grasps.push((tip, tip - p.rotation * Vector3::z() * 0.06));
            }
        }
    }
    // (id, points, centroid) of every object of the cloud
    type Seen<'a> = (usize, &'a [Point3<f64>], Point3<f64>);
    let objects: Vec<Seen<'_>> = f
        .survey
        .iter()
        .flat_map(|sv| {
            sv.objects
                .iter()
                .zip(&sv.segmentation.clusters)
                .map(|(o, c)| (o.id, c.as_slice(), o.centroid))
        })
        .collect();
    // Region of interest: the objects and the fit, else the whole cloud.
    let mut roi: Vec<Point3<f64>> = objects.iter().flat_map(|o| o.1.iter().copied()).collect();
    roi.extend(sq_pts.iter().map(|p| p.0));
    if roi.is_empty() {
        roi = cloud.to_vec();
    }
    let (mut lo, mut hi) = roi.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(l, h), p| (l.inf(&p.coords), h.sup(&p.coords)),
    );
    if !lo.x.is_finite() {
        lo = Vector3::repeat(-0.5);
        hi = Vector3::repeat(0.5);
    }
    lo -= Vector3::repeat(0.1);
    hi += Vector3::repeat(0.1);
    let reason = wrap(&format!("no plan: {}", f.error), 150);
    let head = 24 + 20 * reason.len() as u32;
    draw_png(path, (1600, 560 + head), |root| {
        root.fill(&WHITE).map_err(out_err)?;
        let (top, body) = root.split_vertically(head);
        for (i, line) in reason.iter().enumerate() {
            top.draw(&Text::new(
                line.as_str(),
                (12, 8 + 20 * i as i32),
                ("sans-serif", 17).into_font().color(&RED),
            ))
            .map_err(out_err)?;
        }
        let panels = body.split_evenly((1, 3));
        let views: [(usize, usize, &str); 3] = [
            (0, 1, "top (x, y)"),
            (0, 2, "side (x, z)"),
            (1, 2, "front (y, z)"),
        ];
        for (panel, (ax, ay, name)) in panels.iter().zip(views) {
            let span = (hi[ax] - lo[ax]).max(hi[ay] - lo[ay]);
            let (cx, cy) = ((hi[ax] + lo[ax]) * 0.5, (hi[ay] + lo[ay]) * 0.5);
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .caption(name, ("sans-serif", 16))
                .x_label_area_size(24)
                .y_label_area_size(36)
                .build_cartesian_2d(
                    cx - span * 0.5..cx + span * 0.5,
                    cy - span * 0.5..cy + span * 0.5,
                )
                .map_err(out_err)?;
            chart.configure_mesh().draw().map_err(out_err)?;
            let inside = |p: &Point3<f64>| {
                (p[ax] - cx).abs() < span * 0.5 && (p[ay] - cy).abs() < span * 0.5
            };
            let grey = RGBColor(180, 180, 180);
            chart
                .draw_series(
                    cloud
                        .iter()
                        .filter(|p| inside(p))
                        .step_by(3)
                        .map(|p| Circle::new((p[ax], p[ay]), 1, grey.filled())),
                )
                .map_err(out_err)?;
            for (id, pts, c) in &objects {
                let col = object_colour(*id);
                chart
                    .draw_series(
                        pts.iter()
                            .map(|p| Circle::new((p[ax], p[ay]), 1, col.filled())),
                    )
                    .map_err(out_err)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        goalgrasp::pipeline::object_name(*id),
                        (c[ax], c[ay]),
                        ("sans-serif", 14).into_font().color(&BLACK),
                    )))
                    .map_err(out_err)?;
            }
            chart
                .draw_series(
                    sq_pts
                        .iter()
                        .map(|(p, c)| Circle::new((p[ax], p[ay]), 1, c.filled())),
                )
                .map_err(out_err)?;
            for (tip, tail) in &grasps {
                chart
                    .draw_series(LineSeries::new(
                        [(tail[ax], tail[ay]), (tip[ax], tip[ay])],
                        RGBColor(255, 140, 0).stroke_width(2),
                    ))
                    .map_err(out_err)?;
            }
        }
        Ok(())
    })
}

//! What a plan looks like: a Foxglove MCAP of the scene and the motion, and a
//! PNG picture from three viewpoints.

use std::path::Path;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use plotters::prelude::*;

use anyhow::Result;

use goalgrasp::io::{Primitive, SceneEntity, SceneRecorder};
use goalgrasp::kinematics::{Data, Model};
use goalgrasp::sq_fit::Superquadric;
use goalgrasp::{Pipeline, Plan};

/// An output file that cannot be drawn or written, named as the CLI reports it.
fn out_err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("output: {e}")
}

/// Tool-frame positions along a joint path.
fn tool_path(model: &Model, d: &mut Data, path: &[Vec<f64>]) -> Vec<Point3<f64>> {
    path.iter()
        .filter_map(|q| model.fk(d, q).ok())
        .map(|p| Point3::from(p.translation.vector))
        .collect()
}

/// Writes the plan as an MCAP that Foxglove opens: `/cloud` (the input cloud in
/// the world frame), `/scene` (table and obstacles, the superquadric as a
/// triangle list at the start and at the goal, the top grasp frames coloured by
/// rank, the tool path), `/objects` (the clutter, one `object<id>` entity each,
/// named as the rejections and `goalgrasp objects` name it), and the timed motion: `/joint_trajectory` (one ROS 2
/// `trajectory_msgs/msg/JointTrajectory`, CDR, every sample), `/joint_states`
/// (ROS 2 `sensor_msgs/msg/JointState`, CDR, positions and velocities),
/// `/gripper` (the gripper's commanded opening as a one-joint JointState, m)
/// and `/tf` (a transform per link), all at the trajectory's samples, 100 per
/// second, stamped from 0 at the motion's start.
///
/// # Errors
/// If the file cannot be written.
pub fn write_mcap(path: &Path, pipeline: &Pipeline, plan: &Plan) -> Result<()> {
    let mut rec = SceneRecorder::create(path).map_err(out_err)?;
    rec.point_cloud("/cloud", 0, "world", &plan.object.cloud)
        .map_err(out_err)?;
    let arm = &pipeline.scene().arms[plan.chosen];
    let mesh = plan.object.superquadric.mesh(24);
    let local = |pose: &Isometry3<f64>| Superquadric {
        pose: *pose,
        ..plan.object.superquadric
    };
    let goal_mesh = local(&plan.object.goal).mesh(24);
    let mut prims = vec![
        Primitive::Mesh {
            pose: Isometry3::identity(),
            vertices: mesh.vertices,
            triangles: mesh.triangles,
            color: [0.2, 0.5, 1.0, 0.8],
        },
        Primitive::Mesh {
            pose: Isometry3::identity(),
            vertices: goal_mesh.vertices,
            triangles: goal_mesh.triangles,
            color: [0.2, 1.0, 0.4, 0.4],
        },
    ];
    for o in plan
        .object
        .table
        .iter()
        .chain(&pipeline.scene().spec.obstacles)
    {
        let ob = o.obstacle();
        prims.push(Primitive::Cube {
            pose: ob.pose,
            size: Vector3::new(o.size[0], o.size[1], o.size[2]),
            color: [0.6, 0.45, 0.3, 0.9],
        });
    }
    let grasps = &plan.outcome().grasps.grasps;
    let n = grasps.len().clamp(1, 10);
    for (rank, g) in grasps.iter().take(10).enumerate() {
        let t = rank as f64 / n as f64;
        let pose = plan.object.start * g.object_to_tcp;
        // approach (z) arrow: arrows run along x, so turn x onto z
        let turn = UnitQuaternion::from_euler_angles(0.0, -std::f64::consts::FRAC_PI_2, 0.0);
        prims.push(Primitive::Arrow {
            pose: pose * Translation3::new(0.0, 0.0, -0.08) * turn,
            length: 0.08,
            diameter: 0.006,
            color: [1.0 - t, t, 0.0, 1.0],
        });
        if rank == 0 {
            prims.push(Primitive::Axes { pose, length: 0.05 });
        }
    }
    let mut d = arm.model.data();
    if let Some(p) = plan.paths() {
        let all: Vec<Vec<f64>> = p.configurations().cloned().collect();
        prims.push(Primitive::LineStrip {
            pose: Isometry3::identity(),
            points: tool_path(&arm.model, &mut d, &all),
            thickness: 0.004,
            color: [1.0, 0.2, 0.2, 1.0],
        });
    }
    rec.scene(
        "/scene",
        0,
        &[SceneEntity {
            id: "plan".into(),
            frame_id: "world".into(),
            primitives: prims,
        }],
    )
    .map_err(out_err)?;
    // the clutter, named as the rejections name it
    let clutter = object_entities(
        plan.object
            .clutter
            .iter()
            .zip(&plan.object.clutter_ids)
            .map(|(c, &id)| (id, c.as_slice(), false)),
    );
    rec.scene("/objects", 0, &clutter).map_err(out_err)?;
    if let Some(p) = plan.paths() {
        let m = &p.trajectory;
        let s = m.samples();
        let ns = |t: f64| (t * 1e9).round() as u64;
        rec.ros2_joint_trajectory(
            "/joint_trajectory",
            0,
            "world",
            &m.joint_names,
            &s.t,
            &s.q,
            &s.qd,
            &s.qdd,
        )
        .map_err(out_err)?;
        let gripper = [format!("{}_opening", pipeline.scene().hand.name)];
        for k in 0..s.t.len() {
            let t = ns(s.t[k]);
            let row = k * s.dof..(k + 1) * s.dof;
            rec.ros2_joint_state(
                "/joint_states",
                t,
                &m.joint_names,
                &s.q[row.clone()],
                &s.qd[row.clone()],
                &[],
            )
            .map_err(out_err)?;
            rec.ros2_joint_state("/gripper", t, &gripper, &[s.gripper[k]], &[], &[])
                .map_err(out_err)?;
            if let Ok(links) = arm.model.link_poses(&mut d, &s.q[row]) {
                for (name, pose) in links {
                    rec.frame_transform("/tf", t, "world", &name, &pose)
                        .map_err(out_err)?;
                }
            }
        }
    }
    // into_inner flushes the buffer and reports what drop would swallow.
    rec.finish()
        .map_err(out_err)?
        .into_inner()
        .map_err(|e| out_err(e.error()))?;
    Ok(())
}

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

/// The font every picture's text is drawn in (DejaVu Sans Mono, compiled in:
/// a machine without fonts draws the same picture), registered once as
/// `sans-serif`.
fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../../assets/fonts/DejaVuSansMono.ttf");
        // a font that does not parse is a build defect: tests draw text
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// Draws a `size` (width, height) picture with `draw` and writes it to `path` as
/// PNG, whatever the path's extension (plotters' own file backend picks the
/// format by extension and fails on names without one).
///
/// # Errors
/// If drawing, encoding or writing fails.
pub fn draw_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<()>,
) -> Result<()> {
    use image::ImageEncoder as _;
    register_font();
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root)?;
        root.present().map_err(out_err)?;
    }
    let file = std::fs::File::create(path).map_err(out_err)?;
    let mut w = std::io::BufWriter::new(file);
    image::codecs::png::PngEncoder::new(&mut w)
        .write_image(&rgb, size.0, size.1, image::ColorType::Rgb8)
        .map_err(out_err)?;
    std::io::Write::flush(&mut w).map_err(out_err)?;
    Ok(())
}

/// Colour of object `id` of a cloud (a qualitative palette, repeating): the
/// same in every picture and recording.
pub fn object_colour(id: usize) -> RGBColor {
    const P: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let (r, g, b) = P[id % P.len()];
    RGBColor(r, g, b)
}

/// The labelled objects of a survey as MCAP entities: one `object<id>` entity
/// each (its points' box and its name), so a recording names clutter as the
/// rejections and `goalgrasp objects` do.
fn object_entities<'a>(
    objects: impl Iterator<Item = (usize, &'a [Point3<f64>], bool)>,
) -> Vec<SceneEntity> {
    objects
        .map(|(id, pts, beyond)| {
            let (lo, hi) = pts.iter().fold(
                (
                    Vector3::repeat(f64::INFINITY),
                    Vector3::repeat(f64::NEG_INFINITY),
                ),
                |(l, h), p| (l.inf(&p.coords), h.sup(&p.coords)),
            );
            let c = object_colour(id);
            let rgba = [c.0 as f64 / 255.0, c.1 as f64 / 255.0, c.2 as f64 / 255.0];
            let centre = Isometry3::translation(
                (lo.x + hi.x) * 0.5,
                (lo.y + hi.y) * 0.5,
                (lo.z + hi.z) * 0.5,
            );
            let name = goalgrasp::pipeline::object_name(id);
            SceneEntity {
                id: name.clone(),
                frame_id: "world".into(),
                primitives: vec![
                    Primitive::Cube {
                        pose: centre,
                        size: hi - lo,
                        color: [rgba[0], rgba[1], rgba[2], 0.25],
                    },
                    Primitive::Text {
                        pose: Isometry3::translation(
                            (lo.x + hi.x) * 0.5,
                            (lo.y + hi.y) * 0.5,
                            hi.z + 0.03,
                        ),
                        text: if beyond {
                            format!("{name} (beyond range)")
                        } else {
                            name
                        },
                        font_size: 14.0,
                        color: [rgba[0], rgba[1], rgba[2], 1.0],
                    },
                ],
            }
        })
        .collect()
}

/// Writes what a failed plan saw and tried as an MCAP: `/cloud` (world frame),
/// `/scene` (table, obstacles, the fitted superquadric at the start and the
/// goal if the fit was made, the grasps tried, a `failure` entity whose text
/// is the reason), `/objects` (every object of the cloud, `object<id>`).
///
/// # Errors
/// If the file cannot be written.
pub fn write_failure_mcap(
    path: &Path,
    pipeline: &Pipeline,
    cloud: &[Point3<f64>],
    f: &goalgrasp::pipeline::PlanFailure,
) -> Result<()> {
    let mut rec = SceneRecorder::create(path).map_err(out_err)?;
    rec.point_cloud("/cloud", 0, "world", cloud)
        .map_err(out_err)?;
    let spec = &pipeline.scene().spec;
    let table = f
        .object
        .as_ref()
        .map_or(spec.table.as_ref(), |o| o.table.as_ref());
    let mut prims = Vec::new();
    for o in table.iter().copied().chain(&spec.obstacles) {
        prims.push(Primitive::Cube {
            pose: o.obstacle().pose,
            size: Vector3::new(o.size[0], o.size[1], o.size[2]),
            color: [0.6, 0.45, 0.3, 0.9],
        });
    }
    let mut at = Point3::new(0.0, 0.0, table.map_or(1.0, |t| t.top() + 0.4));
    if let Some(obj) = &f.object {
        for (pose, color) in [
            (obj.start, [0.2, 0.5, 1.0, 0.8]),
            (obj.goal, [0.2, 1.0, 0.4, 0.4]),
        ] {
            let m = Superquadric {
                pose,
                ..obj.superquadric
            }
            .mesh(24);
            prims.push(Primitive::Mesh {
                pose: Isometry3::identity(),
                vertices: m.vertices,
                triangles: m.triangles,
                color,
            });
        }
        at = Point3::from(obj.start.translation.vector) + Vector3::z() * 0.25;
        let turn = UnitQuaternion::from_euler_angles(0.0, -std::f64::consts::FRAC_PI_2, 0.0);
        for a in &f.arms {
            for g in a.grasps.grasps.iter().take(10) {
                let pose = obj.start * g.object_to_tcp;
                prims.push(Primitive::Arrow {
                    pose: pose * Translation3::new(0.0, 0.0, -0.08) * turn,
                    length: 0.08,
                    diameter: 0.006,
                    color: [1.0, 0.3, 0.0, 1.0],
                });
            }
        }
    }
    let mut entities = vec![
        SceneEntity {
            id: "plan".into(),
            frame_id: "world".into(),
            primitives: prims,
        },
        SceneEntity {
            id: "failure".into(),
            frame_id: "world".into(),
            primitives: vec![Primitive::Text {
                pose: Isometry3::from_parts(at.coords.into(), UnitQuaternion::identity()),
                text: format!("no plan: {}", f.error),
                font_size: 16.0,
                color: [0.8, 0.0, 0.0, 1.0],
            }],
        },
    ];
    rec.scene("/scene", 0, &entities).map_err(out_err)?;
    if let Some(sv) = &f.survey {
        entities = object_entities(
            sv.objects
                .iter()
                .zip(&sv.segmentation.clusters)
                .map(|(o, c)| (o.id, c.as_slice(), o.flags.beyond_range)),
        );
        rec.scene("/objects", 0, &entities).map_err(out_err)?;
    }
    rec.finish()
        .map_err(out_err)?
        .into_inner()
        .map_err(|e| out_err(e.error()))?;
    Ok(())
}

/// Lines of at most `width` characters, broken at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let last = lines.last_mut().expect("one line at least");
        if !last.is_empty() && last.len() + 1 + word.len() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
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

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
/// rank, the tool path), and the timed motion: `/joint_trajectory` (one ROS 2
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
    for o in pipeline
        .scene()
        .spec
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
/// retreat (red).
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

//! The plan and a failed plan as Foxglove MCAP recordings.

use std::path::Path;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use anyhow::Result;

use goalgrasp::io::{Primitive, SceneEntity, SceneRecorder};
use goalgrasp::sq_fit::Superquadric;
use goalgrasp::{Pipeline, Plan};

use super::{object_colour, out_err, tool_path};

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

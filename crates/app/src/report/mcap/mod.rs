//! The plan and a failed plan as Foxglove MCAP recordings: the scene, the
//! cloud, the robot ([`robot`]: URDF and frames), every evaluated grasp
//! candidate ([`candidates`]) and the timed motion; [`crate::foxglove`] writes
//! the layout that shows them.

mod candidates;
mod robot;

use std::path::Path;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use anyhow::Result;

use goalgrasp::io::{Primitive, SceneEntity, SceneRecorder};
use goalgrasp::pipeline::ArmOutcome;
use goalgrasp::sequence::SequencePlan;
use goalgrasp::sq_fit::Superquadric;
use goalgrasp::{Pipeline, Plan};

use super::{hand_tcp, object_colour, out_err};
use crate::foxglove::Recording;
use robot::{Posture, WORLD};

/// The log time of the recording's start (ns): what is at the motion's start
/// is stamped here, the rest `t` later. Not 0: Foxglove's URDF layer puts
/// each joint's zero-position transform at time 0 when it loads the URDF,
/// replacing whatever `/tf` had at 0, so a recording starting at 0 would
/// open on the robot at its zero position instead of at home.
pub(super) const START_NS: u64 = 1;

/// The log time of `t` s into the motion.
fn stamp(t: f64) -> u64 {
    START_NS + (t * 1e9).round() as u64
}

/// Writes the plan as an MCAP that Foxglove opens, and returns what it holds
/// (for its layout, [`crate::foxglove::write_layout`]): `/cloud` (the input
/// cloud in the world frame), `/scene` (table and obstacles, the superquadric
/// as a triangle list at the start and at the goal, the top grasp frames
/// coloured by rank, the tool path), `/objects` (the clutter, one
/// `object<id>` entity each, named as the rejections and `goalgrasp objects`
/// name it), `/candidates/<arm>/kept` and `/candidates/<arm>/rejected` for
/// every arm (every evaluated candidate at the object's start: the kept ones
/// coloured by m_g at the goal, the rejected ones by the first check they
/// failed, each with a legend), the robot (`/robot_description`: its URDF as a
/// ROS 2 `std_msgs/msg/String` at the start; `/tf_static` and `/tf`:
/// `foxglove.FrameTransforms` named as its links, every arm and finger, at
/// every sample), and the timed motion: `/joint_trajectory` (one ROS 2
/// `trajectory_msgs/msg/JointTrajectory`, CDR, every sample), `/joint_states`
/// (ROS 2 `sensor_msgs/msg/JointState`, CDR, positions and velocities),
/// `/gripper` (the gripper's commanded opening as a one-joint JointState, m),
/// all at the trajectory's samples, 100 per second, stamped from the motion's
/// start at [`START_NS`] (1 ns).
///
/// # Errors
/// If the file cannot be written, or the scene's URDF cannot be read again.
pub fn write_mcap(path: &Path, pipeline: &Pipeline, plan: &Plan) -> Result<Recording> {
    let mut rec = SceneRecorder::create(path).map_err(out_err)?;
    rec.point_cloud("/cloud", START_NS, WORLD, &plan.object.cloud)
        .map_err(out_err)?;
    let scene = pipeline.scene();
    let links = robot::write_description(&mut rec, scene, plan.chosen, START_NS)?;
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
    if let Some(p) = plan.paths() {
        let all: Vec<&[f64]> = p.configurations().map(Vec::as_slice).collect();
        prims.push(Primitive::LineStrip {
            pose: Isometry3::identity(),
            points: hand_tcp(pipeline, plan.chosen, &all),
            thickness: 0.004,
            color: [1.0, 0.2, 0.2, 1.0],
        });
    }
    rec.scene(
        "/scene",
        START_NS,
        &[SceneEntity {
            id: "plan".into(),
            frame_id: WORLD.into(),
            primitives: prims,
            metadata: Vec::new(),
        }],
    )
    .map_err(out_err)?;
    let hidden = write_candidates(&mut rec, &plan.arms, &plan.object.start, Some(plan.chosen))?;
    // the clutter, named as the rejections name it
    let clutter = object_entities(
        plan.object
            .clutter
            .iter()
            .zip(&plan.object.clutter_ids)
            .map(|(c, &id)| (id, c.as_slice(), false)),
    );
    rec.scene("/objects", START_NS, &clutter).map_err(out_err)?;
    if let Some(p) = plan.paths() {
        let m = &p.trajectory;
        let s = m.samples();
        rec.ros2_joint_trajectory(
            "/joint_trajectory",
            START_NS,
            WORLD,
            &m.joint_names,
            &s.t,
            &s.q,
            &s.qd,
            &s.qdd,
        )
        .map_err(out_err)?;
        let gripper = [format!("{}_opening", scene.hand.name)];
        let mut posture = Posture::home(scene);
        for k in 0..s.t.len() {
            let t = stamp(s.t[k]);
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
            posture.set_arm(plan.chosen, &m.joint_names, &s.q[row], s.gripper[k]);
            robot::write_posture(&mut rec, &scene.robot, t, &posture)?;
        }
    } else {
        robot::write_posture(&mut rec, &scene.robot, START_NS, &Posture::home(scene))?;
    }
    let joint_names = plan
        .paths()
        .map_or_else(Vec::new, |p| p.trajectory.joint_names.clone());
    finish(rec, hidden, joint_names, links, &plan.object.start)
}

/// Where a timed motion is at `t` (s): its joints and gripper, linear
/// between samples, held before its start and after its end.
fn motion_at(s: &goalgrasp::motion::timing::Samples, t: f64) -> (Vec<f64>, f64) {
    let n = s.t.len();
    if n == 0 {
        return (Vec::new(), 0.0);
    }
    let k = s.t.partition_point(|&x| x <= t);
    if k == 0 || k >= n {
        let i = k.min(n - 1);
        return (s.q[i * s.dof..(i + 1) * s.dof].to_vec(), s.gripper[i]);
    }
    let (a, b) = (k - 1, k);
    let span = s.t[b] - s.t[a];
    let f = if span > 0.0 { (t - s.t[a]) / span } else { 1.0 };
    let q = (0..s.dof)
        .map(|j| s.q[a * s.dof + j] + f * (s.q[b * s.dof + j] - s.q[a * s.dof + j]))
        .collect();
    (q, s.gripper[a] + f * (s.gripper[b] - s.gripper[a]))
}

/// How often a recording of several arms (a handover, a sequence) samples
/// them all on its one clock (Hz).
const RECORDING_RATE: f64 = 100.0;

/// Writes a handover as an MCAP, as [`write_mcap`] writes a plan: `/cloud`,
/// `/scene` (table, obstacles, the object at the start, the handover pose and
/// the goal, both hands' TCP paths: the giver's red, the taker's orange),
/// `/objects`, the robot (`/robot_description`, `/tf_static`, and `/tf` with
/// both arms moving, sampled at 100 Hz on the handover's one clock),
/// `/joint_trajectory/<arm>` per arm (its own samples), `/joint_states` (both
/// arms' joints) and `/gripper/<arm>` at the same 100 Hz.
///
/// # Errors
/// If the file cannot be written, or the scene's URDF cannot be read again.
pub fn write_handover_mcap(
    path: &Path,
    pipeline: &Pipeline,
    h: &goalgrasp::HandoverPlanned,
) -> Result<Recording> {
    let mut rec = SceneRecorder::create(path).map_err(out_err)?;
    rec.point_cloud("/cloud", START_NS, WORLD, &h.object.cloud)
        .map_err(out_err)?;
    let scene = pipeline.scene();
    let ho = &h.handover;
    let links = robot::write_description(&mut rec, scene, ho.giver, START_NS)?;
    let at = |pose: &Isometry3<f64>| {
        Superquadric {
            pose: *pose,
            ..h.object.superquadric
        }
        .mesh(24)
    };
    let mut prims = Vec::new();
    for (pose, color) in [
        (h.object.start, [0.2, 0.5, 1.0, 0.8]),
        (ho.pose, [1.0, 0.55, 0.0, 0.5]),
        (h.object.goal, [0.2, 1.0, 0.4, 0.4]),
    ] {
        let m = at(&pose);
        prims.push(Primitive::Mesh {
            pose: Isometry3::identity(),
            vertices: m.vertices,
            triangles: m.triangles,
            color,
        });
    }
    for o in h.object.table.iter().chain(&scene.spec.obstacles) {
        let ob = o.obstacle();
        prims.push(Primitive::Cube {
            pose: ob.pose,
            size: Vector3::new(o.size[0], o.size[1], o.size[2]),
            color: [0.6, 0.45, 0.3, 0.9],
        });
    }
    let samples: Vec<_> = ho.motions.iter().map(|m| m.motion.samples()).collect();
    for (m, s) in ho.motions.iter().zip(&samples) {
        let qs: Vec<&[f64]> = s.q.chunks(s.dof.max(1)).collect();
        prims.push(Primitive::LineStrip {
            pose: Isometry3::identity(),
            points: hand_tcp(pipeline, m.arm, &qs),
            thickness: 0.004,
            color: if m.arm == ho.giver {
                [1.0, 0.2, 0.2, 1.0]
            } else {
                [1.0, 0.55, 0.0, 1.0]
            },
        });
    }
    rec.scene(
        "/scene",
        START_NS,
        &[SceneEntity {
            id: "handover".into(),
            frame_id: WORLD.into(),
            primitives: prims,
            metadata: vec![
                ("giver".into(), scene.arms[ho.giver].name.clone()),
                ("taker".into(), scene.arms[ho.taker].name.clone()),
            ],
        }],
    )
    .map_err(out_err)?;
    let clutter = object_entities(
        h.object
            .clutter
            .iter()
            .zip(&h.object.clutter_ids)
            .map(|(c, &id)| (id, c.as_slice(), false)),
    );
    rec.scene("/objects", START_NS, &clutter).map_err(out_err)?;
    for (m, s) in ho.motions.iter().zip(&samples) {
        rec.ros2_joint_trajectory(
            &format!("/joint_trajectory/{}", scene.arms[m.arm].name),
            START_NS,
            WORLD,
            &m.motion.joint_names,
            &s.t,
            &s.q,
            &s.qd,
            &s.qdd,
        )
        .map_err(out_err)?;
    }
    let names: Vec<String> = ho
        .motions
        .iter()
        .flat_map(|m| m.motion.joint_names.iter().cloned())
        .collect();
    let steps = (ho.duration() * RECORDING_RATE).ceil() as usize;
    let mut posture = Posture::home(scene);
    for k in 0..=steps {
        let t = (k as f64 / RECORDING_RATE).min(ho.duration());
        let stamp_ns = stamp(t);
        let mut q_all = Vec::with_capacity(names.len());
        for (m, s) in ho.motions.iter().zip(&samples) {
            let (q, opening) = motion_at(s, t);
            posture.set_arm(m.arm, &m.motion.joint_names, &q, opening);
            rec.ros2_joint_state(
                &format!("/gripper/{}", scene.arms[m.arm].name),
                stamp_ns,
                &[format!("{}_opening", scene.hand.name)],
                &[opening],
                &[],
                &[],
            )
            .map_err(out_err)?;
            q_all.extend(q);
        }
        rec.ros2_joint_state("/joint_states", stamp_ns, &names, &q_all, &[], &[])
            .map_err(out_err)?;
        robot::write_posture(&mut rec, &scene.robot, stamp_ns, &posture)?;
    }
    finish(rec, Vec::new(), names, links, &ho.pose)
}

/// Object `id`'s colour ([`object_colour`]) as a recording's RGBA, at `alpha`.
fn object_rgba(id: usize, alpha: f64) -> [f64; 4] {
    let c = object_colour(id);
    [
        f64::from(c.0) / 255.0,
        f64::from(c.1) / 255.0,
        f64::from(c.2) / 255.0,
        alpha,
    ]
}

/// The axis-aligned box of `points`: its centre and its size.
fn points_box(points: &[Point3<f64>]) -> (Point3<f64>, Vector3<f64>) {
    let (lo, hi) = points.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(l, h), p| (l.inf(&p.coords), h.sup(&p.coords)),
    );
    (Point3::from((lo + hi) * 0.5), hi - lo)
}

/// Object `id` (`sq`'s shape) at its goal `pose`: a faint ghost in its colour.
fn goal_ghost(sq: &Superquadric, pose: Isometry3<f64>, id: usize) -> Primitive {
    let m = Superquadric { pose, ..*sq }.mesh(24);
    Primitive::Mesh {
        pose: Isometry3::identity(),
        vertices: m.vertices,
        triangles: m.triangles,
        color: object_rgba(id, 0.25),
    }
}

/// Every object of a sequence where it stands once the tasks of `placed`
/// (indices in `[[tasks]]`) are done, one `object<id>` entity each: a moved
/// or movable object as its fitted superquadric (at its goal once placed), an
/// object whose fit was refused as the box of its hull.
fn sequence_objects(
    objects: &[goalgrasp::sequence::SequenceObject],
    goals: &[Isometry3<f64>],
    placed: &[usize],
) -> Vec<SceneEntity> {
    objects
        .iter()
        .map(|o| {
            let name = goalgrasp::pipeline::object_name(o.id);
            let at_goal = o.task.filter(|t| placed.contains(t));
            let (mut prims, top, label) = match o.superquadric {
                Some(sq) => {
                    let pose = at_goal.map_or(sq.pose, |t| goals[t]);
                    let m = Superquadric { pose, ..sq }.mesh(24);
                    let top = m
                        .vertices
                        .iter()
                        .map(|p| p.z)
                        .fold(f64::NEG_INFINITY, f64::max);
                    let c = pose.translation.vector;
                    (
                        vec![Primitive::Mesh {
                            pose: Isometry3::identity(),
                            vertices: m.vertices,
                            triangles: m.triangles,
                            color: object_rgba(o.id, 0.8),
                        }],
                        top,
                        Point3::new(c.x, c.y, 0.0),
                    )
                }
                None => {
                    let (centre, size) = points_box(&o.hull);
                    (
                        vec![Primitive::Cube {
                            pose: Isometry3::translation(centre.x, centre.y, centre.z),
                            size,
                            color: object_rgba(o.id, 0.25),
                        }],
                        centre.z + 0.5 * size.z,
                        centre,
                    )
                }
            };
            let text = match (o.task, at_goal) {
                (Some(t), Some(_)) => format!("{name} (tasks[{t}], placed)"),
                (Some(t), None) => format!("{name} (tasks[{t}])"),
                (None, _) => name.clone(),
            };
            prims.push(Primitive::Text {
                pose: Isometry3::translation(label.x, label.y, top + 0.03),
                text,
                font_size: 14.0,
                color: object_rgba(o.id, 1.0),
            });
            SceneEntity {
                id: name,
                frame_id: WORLD.into(),
                primitives: prims,
                metadata: vec![("object".into(), o.id.to_string())],
            }
        })
        .collect()
}

/// Writes a sequence of tasks as an MCAP, as [`write_mcap`] writes one plan:
/// `/cloud`, `/scene` (table, obstacles, every task's goal pose as a ghost of
/// its object, each step's TCP path in its object's colour), `/objects`
/// (every object where it stands, written again at each step's start: the
/// objects already placed at their goals), the robot (`/robot_description`,
/// `/tf_static`, and `/tf` at 100 Hz on the sequence's one clock: the steps
/// one after the other, each arm at home while another moves),
/// `/joint_trajectory/<arm>` (one message per step of that arm, stamped at
/// the step's start), `/joint_states` (every arm's joints) and
/// `/gripper/<arm>` at the same 100 Hz.
///
/// # Errors
/// If the file cannot be written, or the scene's URDF cannot be read again.
pub fn write_sequence_mcap(
    path: &Path,
    pipeline: &Pipeline,
    s: &SequencePlan,
) -> Result<Recording> {
    let scene = pipeline.scene();
    let Some(first) = s.steps.first() else {
        anyhow::bail!("output: a sequence without steps has nothing to record");
    };
    let mut rec = SceneRecorder::create(path).map_err(out_err)?;
    rec.point_cloud("/cloud", START_NS, WORLD, &first.plan.object.cloud)
        .map_err(out_err)?;
    let links = robot::write_description(&mut rec, scene, first.plan.chosen, START_NS)?;
    // each task's goal, from the step that placed it
    let mut goals = vec![Isometry3::identity(); s.task_objects.len()];
    for st in &s.steps {
        goals[st.task] = st.plan.object.goal;
    }
    let mut prims = Vec::new();
    for o in first.plan.object.table.iter().chain(&scene.spec.obstacles) {
        let ob = o.obstacle();
        prims.push(Primitive::Cube {
            pose: ob.pose,
            size: Vector3::new(o.size[0], o.size[1], o.size[2]),
            color: [0.6, 0.45, 0.3, 0.9],
        });
    }
    for st in &s.steps {
        let o = &st.plan.object;
        prims.push(goal_ghost(&o.superquadric, o.goal, o.id));
        if let Some(p) = st.plan.paths() {
            let smp = p.trajectory.samples();
            let qs: Vec<&[f64]> = smp.q.chunks(smp.dof.max(1)).collect();
            prims.push(Primitive::LineStrip {
                pose: Isometry3::identity(),
                points: hand_tcp(pipeline, st.plan.chosen, &qs),
                thickness: 0.004,
                color: object_rgba(o.id, 1.0),
            });
        }
    }
    rec.scene(
        "/scene",
        START_NS,
        &[SceneEntity {
            id: "sequence".into(),
            frame_id: WORLD.into(),
            primitives: prims,
            metadata: vec![("order".into(), format!("{:?}", s.order))],
        }],
    )
    .map_err(out_err)?;
    let starts = s.step_starts();
    let samples: Vec<_> = s
        .steps
        .iter()
        .map(|st| st.plan.paths().map(|p| p.trajectory.samples()))
        .collect();
    for (k, st) in s.steps.iter().enumerate() {
        let placed: Vec<usize> = s.steps[..k].iter().map(|p| p.task).collect();
        rec.scene(
            "/objects",
            stamp(starts[k]),
            &sequence_objects(&s.objects, &goals, &placed),
        )
        .map_err(out_err)?;
        if let (Some(p), Some(smp)) = (st.plan.paths(), &samples[k]) {
            rec.ros2_joint_trajectory(
                &format!("/joint_trajectory/{}", scene.arms[st.plan.chosen].name),
                stamp(starts[k]),
                WORLD,
                &p.trajectory.joint_names,
                &smp.t,
                &smp.q,
                &smp.qd,
                &smp.qdd,
            )
            .map_err(out_err)?;
        }
    }
    let duration = s.duration();
    let all: Vec<Vec<String>> = scene
        .arms
        .iter()
        .map(|a| {
            a.model
                .joint_names()
                .iter()
                .map(|n| n.to_string())
                .collect()
        })
        .collect();
    let names: Vec<String> = all.iter().flatten().cloned().collect();
    let opening = format!("{}_opening", scene.hand.name);
    // every arm where it stands and how far its hand is open: at home, open
    // as its first step starts, until it moves
    let mut q_now: Vec<Vec<f64>> = scene.arms.iter().map(|a| a.home.clone()).collect();
    let mut open_now: Vec<f64> = (0..scene.arms.len())
        .map(|i| {
            s.steps
                .iter()
                .zip(&samples)
                .find(|(st, _)| st.plan.chosen == i)
                .and_then(|(_, smp)| smp.as_ref())
                .and_then(|smp| smp.gripper.first().copied())
                .unwrap_or(scene.hand.max_aperture)
        })
        .collect();
    let gripper_topics: Vec<String> = scene
        .arms
        .iter()
        .map(|a| format!("/gripper/{}", a.name))
        .collect();
    let mut q_all: Vec<f64> = Vec::with_capacity(names.len());
    let ticks = (duration * RECORDING_RATE).ceil() as usize;
    let mut posture = Posture::home(scene);
    let mut step = 0;
    for k in 0..=ticks {
        let t = (k as f64 / RECORDING_RATE).min(duration);
        while step + 1 < starts.len() && t >= starts[step + 1] {
            // the step before ended where its samples end: at home
            if let Some(smp) = &samples[step] {
                let arm = s.steps[step].plan.chosen;
                (q_now[arm], open_now[arm]) = motion_at(smp, f64::INFINITY);
            }
            step += 1;
        }
        if let Some(smp) = &samples[step] {
            let arm = s.steps[step].plan.chosen;
            (q_now[arm], open_now[arm]) = motion_at(smp, t - starts[step]);
        }
        let stamp_ns = stamp(t);
        for (i, topic) in gripper_topics.iter().enumerate() {
            posture.set_arm(i, &all[i], &q_now[i], open_now[i]);
            rec.ros2_joint_state(
                topic,
                stamp_ns,
                std::slice::from_ref(&opening),
                &[open_now[i]],
                &[],
                &[],
            )
            .map_err(out_err)?;
        }
        q_all.clear();
        q_all.extend(q_now.iter().flatten());
        rec.ros2_joint_state("/joint_states", stamp_ns, &names, &q_all, &[], &[])
            .map_err(out_err)?;
        robot::write_posture(&mut rec, &scene.robot, stamp_ns, &posture)?;
    }
    finish(rec, Vec::new(), names, links, &first.plan.object.start)
}

/// Writes what a sequence that did not plan saw, as [`write_sequence_mcap`]
/// writes one that did: `/cloud`, `/scene` (table, obstacles, every task's
/// goal as a ghost of its object, and a `failure` entity whose text is
/// `reason`), `/objects` (every object at its start) and the robot at home,
/// everything at [`START_NS`].
///
/// # Errors
/// If the file cannot be written, or the scene's URDF cannot be read again.
pub fn write_sequence_failure_mcap(
    path: &Path,
    pipeline: &Pipeline,
    seen: &goalgrasp::sequence::SequenceSeen,
    reason: &str,
) -> Result<Recording> {
    let scene = pipeline.scene();
    let mut rec = SceneRecorder::create(path).map_err(out_err)?;
    rec.point_cloud("/cloud", START_NS, WORLD, &seen.cloud)
        .map_err(out_err)?;
    let links = robot::write_description(&mut rec, scene, 0, START_NS)?;
    robot::write_posture(&mut rec, &scene.robot, START_NS, &Posture::home(scene))?;
    let mut prims = Vec::new();
    for o in seen.table.iter().chain(&scene.spec.obstacles) {
        prims.push(Primitive::Cube {
            pose: o.obstacle().pose,
            size: Vector3::new(o.size[0], o.size[1], o.size[2]),
            color: [0.6, 0.45, 0.3, 0.9],
        });
    }
    for (t, goal) in seen.goals.iter().enumerate() {
        let id = seen.task_objects[t];
        let Some(sq) = seen
            .objects
            .iter()
            .find(|o| o.id == id)
            .and_then(|o| o.superquadric)
        else {
            continue;
        };
        prims.push(goal_ghost(&sq, *goal, id));
    }
    let top = seen.table.as_ref().map_or(1.0, |t| t.top() + 0.4);
    let at = Isometry3::translation(0.5, 0.0, top);
    rec.scene(
        "/scene",
        START_NS,
        &[
            SceneEntity {
                id: "sequence".into(),
                frame_id: WORLD.into(),
                primitives: prims,
                metadata: Vec::new(),
            },
            failure_entity(at, reason),
        ],
    )
    .map_err(out_err)?;
    rec.scene(
        "/objects",
        START_NS,
        &sequence_objects(&seen.objects, &seen.goals, &[]),
    )
    .map_err(out_err)?;
    finish(rec, Vec::new(), Vec::new(), links, &at)
}

/// The `failure` entity of a plan that did not plan: `no plan: <reason>` in
/// red at `at`, the reason also as its `error` metadata.
fn failure_entity(at: Isometry3<f64>, reason: &str) -> SceneEntity {
    SceneEntity {
        id: "failure".into(),
        frame_id: WORLD.into(),
        metadata: vec![("error".into(), reason.to_string())],
        primitives: vec![Primitive::Text {
            pose: at,
            text: format!("no plan: {reason}"),
            font_size: 16.0,
            color: [0.8, 0.0, 0.0, 1.0],
        }],
    }
}

/// Closes the recording and says what it holds.
fn finish(
    rec: SceneRecorder<std::io::BufWriter<std::fs::File>>,
    hidden: Vec<String>,
    joint_names: Vec<String>,
    links: Vec<String>,
    focus: &Isometry3<f64>,
) -> Result<Recording> {
    let topics = rec.topics();
    // into_inner flushes the buffer and reports what drop would swallow.
    rec.finish()
        .map_err(out_err)?
        .into_inner()
        .map_err(|e| out_err(e.error()))?;
    let f = focus.translation.vector;
    Ok(Recording {
        topics,
        hidden,
        joint_names,
        links,
        focus: [f.x, f.y, f.z],
    })
}

/// Writes every arm's evaluated candidates, at the object's start pose
/// `object`, on `/candidates/<arm>/kept` and `/candidates/<arm>/rejected`;
/// returns the topics of the arms other than `shown` (all but the first arm's
/// if `None`), which a layout hides at first.
fn write_candidates<W: std::io::Write + std::io::Seek>(
    rec: &mut SceneRecorder<W>,
    arms: &[ArmOutcome],
    object: &Isometry3<f64>,
    shown: Option<usize>,
) -> Result<Vec<String>> {
    let mut hidden = Vec::new();
    for (i, a) in arms.iter().enumerate() {
        for (what, entities) in [
            ("kept", candidates::kept(&a.grasps, object)),
            ("rejected", candidates::rejected(&a.grasps, object)),
        ] {
            if entities.is_empty() {
                continue;
            }
            let topic = format!("/candidates/{}/{what}", a.arm);
            rec.scene(&topic, START_NS, &entities).map_err(out_err)?;
            if i != shown.unwrap_or(0) {
                hidden.push(topic);
            }
        }
    }
    Ok(hidden)
}

/// The labelled objects of a survey as MCAP entities: one `object<id>` entity
/// each (its points' box and its name), so a recording names clutter as the
/// rejections and `goalgrasp objects` do.
fn object_entities<'a>(
    objects: impl Iterator<Item = (usize, &'a [Point3<f64>], bool)>,
) -> Vec<SceneEntity> {
    objects
        .map(|(id, pts, beyond)| {
            let (mid, size) = points_box(pts);
            let rgba = object_rgba(id, 1.0);
            let centre = Isometry3::translation(mid.x, mid.y, mid.z);
            let name = goalgrasp::pipeline::object_name(id);
            SceneEntity {
                id: name.clone(),
                frame_id: WORLD.into(),
                primitives: vec![
                    Primitive::Cube {
                        pose: centre,
                        size,
                        color: object_rgba(id, 0.25),
                    },
                    Primitive::Text {
                        pose: Isometry3::translation(mid.x, mid.y, mid.z + 0.5 * size.z + 0.03),
                        text: if beyond {
                            format!("{name} (beyond range)")
                        } else {
                            name
                        },
                        font_size: 14.0,
                        color: rgba,
                    },
                ],
                metadata: vec![("object".into(), id.to_string())],
            }
        })
        .collect()
}

/// Writes what a failed plan saw and tried as an MCAP, and returns what it
/// holds: `/cloud` (world frame), `/scene` (table, obstacles, the fitted
/// superquadric at the start and the goal if the fit was made, the grasps
/// tried, a `failure` entity whose text is the reason), `/objects` (every
/// object of the cloud, `object<id>`), every arm's candidates by rejection
/// reason (and the kept ones by m_g) as [`write_mcap`] writes them if the
/// grasps were evaluated, and the robot at home (`/robot_description`,
/// `/tf_static`, one `/tf`), everything at [`START_NS`].
///
/// # Errors
/// If the file cannot be written, or the scene's URDF cannot be read again.
pub fn write_failure_mcap(
    path: &Path,
    pipeline: &Pipeline,
    cloud: &[Point3<f64>],
    f: &goalgrasp::pipeline::PlanFailure,
) -> Result<Recording> {
    let mut rec = SceneRecorder::create(path).map_err(out_err)?;
    rec.point_cloud("/cloud", START_NS, WORLD, cloud)
        .map_err(out_err)?;
    let scene = pipeline.scene();
    let links = robot::write_description(&mut rec, scene, 0, START_NS)?;
    robot::write_posture(&mut rec, &scene.robot, START_NS, &Posture::home(scene))?;
    let spec = &scene.spec;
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
            frame_id: WORLD.into(),
            primitives: prims,
            metadata: Vec::new(),
        },
        failure_entity(
            Isometry3::from_parts(at.coords.into(), UnitQuaternion::identity()),
            &f.error.to_string(),
        ),
    ];
    rec.scene("/scene", START_NS, &entities).map_err(out_err)?;
    if let Some(sv) = &f.survey {
        entities = object_entities(
            sv.objects
                .iter()
                .zip(&sv.segmentation.clusters)
                .map(|(o, c)| (o.id, c.as_slice(), o.flags.beyond_range)),
        );
        rec.scene("/objects", START_NS, &entities)
            .map_err(out_err)?;
    }
    let (hidden, focus) = match &f.object {
        Some(obj) => (
            write_candidates(&mut rec, &f.arms, &obj.start, None)?,
            obj.start,
        ),
        None => (
            Vec::new(),
            Isometry3::from_parts(at.coords.into(), UnitQuaternion::identity()),
        ),
    };
    finish(rec, hidden, Vec::new(), links, &focus)
}

//! End to end: the demo scene and its bundled recording, a YCB box rendered by
//! the virtual camera, the CLI's kept-stable `plan --json`, and bad input.
use std::path::PathBuf;
use std::process::Command;

use goalgrasp::birrt::check_path;
use goalgrasp::grasp_gen::moves::TaskWorlds;
use goalgrasp::io::{read_cloud_bytes, CloudFormat, ReadOptions};
use goalgrasp::kinematics::Geometry;
use goalgrasp::sq_fit::camera::{Scene as View, TableTop, VirtualCamera};
use goalgrasp::sq_fit::{Plane, Superquadric, TriMesh};
use goalgrasp::{Pipeline, Plan, Scene};
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

/// A path in the repository. These tests belong to goalgrasp-app (crates/app),
/// whose manifest is two levels below the repository's root.
fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn demo() -> (Pipeline, Vec<Point3<f64>>) {
    let scene = Scene::from_toml_str(
        goalgrasp::assets::DEMO_SCENE_TOML,
        std::path::Path::new("."),
    )
    .unwrap();
    let cloud = read_cloud_bytes(
        goalgrasp::assets::DEMO_MCAP,
        CloudFormat::Mcap,
        &ReadOptions::default(),
    )
    .unwrap();
    (Pipeline::new(scene).unwrap(), cloud.points)
}

/// Every edge of every phase is collision-free at a 4x finer resolution than the
/// planner's, against the object as a 48 x 48 hull (finer than the planner's
/// shapes, with no clearance), with the fingers open on the reach and the
/// retreat and closed on the object while carrying it.
fn recheck(p: &Pipeline, plan: &Plan) {
    let k = plan.chosen;
    let world = p.world_with_clutter(k, plan).unwrap();
    let arm = &p.scene().arms[k];
    let paths = plan.paths().unwrap();
    let space = goalgrasp::birrt::Space::from_model(&arm.model).unwrap();
    let fine = goalgrasp::birrt::PlannerOptions::default().resolution / 4.0;
    assert_eq!(paths.reach.first().unwrap(), &arm.home);
    // one motion: the transport starts where the reach ends, with the tool at the
    // grasp; the retreat starts where the transport ends
    assert_eq!(paths.reach.last(), paths.transport.first());
    assert_eq!(paths.transport.last(), paths.retreat.first());
    let (_, g) = plan.grasp().unwrap();
    let mut d = arm.model.data();
    let at_grasp = arm.model.fk(&mut d, paths.reach.last().unwrap()).unwrap();
    assert!((at_grasp.translation.vector - g.tool_start.translation.vector).norm() < 1e-4);
    assert!(at_grasp.rotation.angle_to(&g.tool_start.rotation) < 1e-3);
    let local = Superquadric {
        pose: Isometry3::identity(),
        ..plan.object.superquadric
    };
    let hull = Geometry::Convex {
        points: local.hull_points(48),
    };
    let task = p.scene().task(arm, (hull.clone(), hull.clone()), 0);
    let mut tw =
        TaskWorlds::new(&world, &world, &task, &plan.object.start, &plan.object.goal).unwrap();
    tw.set_grasp(&(g.tool_start.inverse() * plan.object.start), g.width)
        .unwrap();
    assert!((tw.opening() - paths.opening).abs() < 1e-12);
    // reach: nothing touches the table, the obstacles, the clutter or the object,
    // but on the last of the approach, where the hand (not its fingers) may
    let n = paths.reach.len();
    check_path(
        &space,
        tw.reach(),
        &paths.reach[..n - paths.approach_len],
        fine,
    )
    .unwrap();
    check_path(&space, tw.approach(), &paths.reach, fine).unwrap();
    // transport: the object rides in the closed hand; it may touch what it rests
    // on only at the ends
    let mut carry = tw.carry().clone();
    carry.allow("object", "table");
    check_path(&space, &carry, &paths.transport, fine).unwrap();
    let m = paths.transport.len();
    check_path(&space, tw.carry(), &paths.transport[2..m - 2], fine).unwrap();
    // retreat: the open hand backs off the object left at the goal
    let (release, retreat) = tw.release();
    check_path(&space, retreat, &paths.retreat, fine).unwrap();
    check_path(
        &space,
        release,
        &paths.retreat[paths.retreat.len() - 1..],
        fine,
    )
    .unwrap();
    // the transport ends with the object at its goal
    let tool_to_object = (plan.object.start.inverse() * g.tool_start).inverse();
    let end = arm
        .model
        .fk(&mut d, paths.transport.last().unwrap())
        .unwrap();
    let object_end = end * tool_to_object;
    assert!((object_end.translation.vector - plan.object.goal.translation.vector).norm() < 1e-4);
    // the approach, the lift, the lowering and the retreat are straight lines of
    // the tool as the arm moves them (joint-linear between the waypoints)
    let line = |path: &[Vec<f64>]| {
        let mut d = arm.model.data();
        let mut q = path[0].clone();
        let mut ps: Vec<Vector3<f64>> = Vec::new();
        for w in path.windows(2) {
            for k in 0..10 {
                goalgrasp::birrt::interpolate(&w[0], &w[1], k as f64 / 10.0, &mut q);
                ps.push(arm.model.fk(&mut d, &q).unwrap().translation.vector);
            }
        }
        ps.push(
            arm.model
                .fk(&mut d, path.last().unwrap())
                .unwrap()
                .translation
                .vector,
        );
        let (a, b) = (ps[0], *ps.last().unwrap());
        let u = (b - a).normalize();
        ps.iter()
            .map(|p| ((p - a) - u * (p - a).dot(&u)).norm())
            .fold(0.0, f64::max)
    };
    assert!(line(&paths.reach[n - paths.approach_len..]) < 2e-3);
    assert!(line(&paths.transport[..paths.lift_len]) < 2e-3);
    assert!(line(&paths.transport[m - paths.lowering_len..]) < 2e-3);
    assert!(line(&paths.retreat) < 2e-3);
    recheck_timed(p, plan, &tw, &hull);
}

/// The timed motion, as a controller would drive it: one trajectory through the
/// phases in order, continuous, at rest between them, samples at most 10 ms
/// apart within the limits; every sample collision-free in its phase's world
/// (the carried object kept 1 cm off everything on the transport), the straight
/// moves within 2 mm of their lines and never past their ends; and tool paths
/// no longer than twice the straight distance plus the straight moves.
fn recheck_timed(p: &Pipeline, plan: &Plan, tw: &TaskWorlds, hull: &Geometry) {
    use goalgrasp::motion::Phase;
    let arm = &p.scene().arms[plan.chosen];
    let model = &arm.model;
    let paths = plan.paths().unwrap();
    let m = &paths.trajectory;
    let kinds: Vec<Phase> = m.phases.iter().map(|ph| ph.phase).collect();
    assert_eq!(kinds, Phase::ALL);
    let acc = goalgrasp::motion::timing::DEFAULT_MAX_ACCELERATION;
    let mut d = model.data();
    let mut carry = tw.carry().clone();
    carry.allow("object", "table");
    let mut clear = tw.carry().clone();
    let touch: Vec<&str> = arm.touch_links.iter().map(String::as_str).collect();
    let grasp = plan.grasp().unwrap().1;
    // the option's 1 cm, or 0 where the plan says it could not be kept
    let kept = paths.carry_clearance;
    assert!(
        (kept - 0.01).abs() < 1e-12 || kept == 0.0,
        "carry clearance {kept}"
    );
    if kept > 0.0 {
        // the planner's shape contains the surface; 0.5 mm less around a finer hull of it
        clear
            .attach(
                "clearance",
                &match hull {
                    Geometry::Convex { points } => Geometry::RoundConvex {
                        points: points.clone(),
                        radius: kept - 0.0005,
                    },
                    _ => unreachable!(),
                },
                &(grasp.tool_start.inverse() * plan.object.start),
                &touch,
            )
            .unwrap();
    }
    let mut prev: Option<(f64, Vec<f64>)> = None;
    for ph in &m.phases {
        let tr = &ph.trajectory;
        let n = tr.len();
        if let Some((t, q)) = &prev {
            assert!((ph.start - t).abs() < 1e-12, "{}", ph.phase);
            assert_eq!(
                tr.q_row(0),
                q.as_slice(),
                "{} starts where the last ended",
                ph.phase
            );
        }
        assert!(tr
            .qd_row(0)
            .iter()
            .chain(tr.qd_row(n - 1))
            .all(|v| *v == 0.0));
        for k in 0..n {
            if k > 0 {
                assert!(tr.t[k] - tr.t[k - 1] <= 0.01 + 1e-12);
            }
            for (j, joint) in model.joints.iter().enumerate() {
                assert!(
                    tr.qd_row(k)[j].abs() <= joint.velocity * 1.01,
                    "{} velocity",
                    ph.phase
                );
                assert!(
                    tr.qdd_row(k)[j].abs() <= acc * 1.01,
                    "{} acceleration",
                    ph.phase
                );
            }
            let q = tr.q_row(k);
            assert!(model.within_limits(q, 1e-9));
            let world = match ph.phase {
                Phase::Reach => tw.reach(),
                Phase::Approach | Phase::Close => tw.approach(),
                Phase::Lift | Phase::Lower => &carry,
                Phase::Transport => &clear,
                Phase::Open | Phase::Retreat => tw.release().1,
                other => panic!("a pick-and-place has no {other} phase"),
            };
            if let Some(c) = world.check(&mut world.data(), q) {
                panic!("{} sample {k} of {n}: {c}", ph.phase);
            }
        }
        if ph.phase.is_straight() {
            let e = ph.stats.line_error.unwrap();
            assert!(e <= 2e-3, "{}: {e} m off the line", ph.phase);
            // never past the end: the lowering stops at the goal's height
            let end = model
                .fk(&mut d, tr.q_row(n - 1))
                .unwrap()
                .translation
                .vector;
            let start = model.fk(&mut d, tr.q_row(0)).unwrap().translation.vector;
            let u = (end - start).normalize();
            for k in 0..n {
                let x = model.fk(&mut d, tr.q_row(k)).unwrap().translation.vector;
                assert!(
                    (x - end).dot(&u) <= 5e-4 + 1e-9,
                    "{} passes its end",
                    ph.phase
                );
            }
        }
        prev = Some((ph.end(), tr.q_row(n - 1).to_vec()));
    }
    let tool =
        |q: &[f64], d: &mut goalgrasp::kinematics::Data| model.fk(d, q).unwrap().translation.vector;
    let stat = |k: Phase| m.phase(k).unwrap().stats;
    let (home, at_grasp, at_goal) = (
        tool(&arm.home, &mut d),
        tool(paths.reach.last().unwrap(), &mut d),
        tool(paths.transport.last().unwrap(), &mut d),
    );
    let o = &p.scene().spec.options;
    let reach = stat(Phase::Reach).tcp_path + stat(Phase::Approach).tcp_path;
    assert!(
        reach <= 2.0 * (at_grasp - home).norm() + o.pregrasp + 1e-3,
        "reach tool path {reach} m for {} m; joint path {} rad, straight {} rad",
        (at_grasp - home).norm(),
        stat(Phase::Reach).joint_path,
        stat(Phase::Reach).joint_straight
    );
    let carry_len =
        stat(Phase::Lift).tcp_path + stat(Phase::Transport).tcp_path + stat(Phase::Lower).tcp_path;
    assert!(
        carry_len <= 2.0 * (at_goal - at_grasp).norm() + 2.0 * o.lift + 1e-3,
        "transport tool path {carry_len} m for {} m; joint path {} rad, straight {} rad",
        (at_goal - at_grasp).norm(),
        stat(Phase::Transport).joint_path,
        stat(Phase::Transport).joint_straight
    );
}

#[test]
fn demo_plans_and_paths_recheck_collision_free() {
    let (p, cloud) = demo();
    let plan = p.plan(&cloud).unwrap();
    // the fit matches what the recording was made from (a 6 x 9 x 16 cm box)
    let truth = p.scene().spec.object.start.clone().unwrap().isometry();
    assert!(
        (plan.object.start.translation.vector - truth.translation.vector).norm() < 0.015,
        "{:?}",
        plan.object.start.translation
    );
    let mut s: Vec<f64> = plan.object.superquadric.scale.iter().copied().collect();
    s.sort_by(f64::total_cmp);
    for (got, want) in s.iter().zip([0.03, 0.045, 0.08]) {
        assert!((got - want).abs() < 0.012, "scale {s:?}");
    }
    assert!(
        !plan.object.clutter.is_empty(),
        "the can beside the box is clutter"
    );
    let (_, g) = plan.grasp().unwrap();
    assert!(g.solutions_goal > 0 && g.solutions_start > 0);
    assert!(
        (plan.paths().unwrap().carry_clearance - 0.01).abs() < 1e-12,
        "the demo's box is carried 1 cm off everything"
    );
    // the first grasp each arm ranks plans (lift and lowering are checked before
    // the reach, so a grasp configuration that cannot lift is no goal); the kept
    // arm's first grasp is kept, its motion straight enough
    for a in &plan.arms {
        assert!(a.failures.is_empty(), "arm {}: {:?}", a.arm, a.failures);
    }
    assert_eq!(plan.outcome().success.as_ref().map(|s| s.0), Some(0));
    assert!(plan.paths().unwrap().detour() <= goalgrasp::motion::MAX_DETOUR);
    // the box is on the right of the table: the right arm, whose shoulder is
    // nearer, plans straight with an m_g at the goal within the margin of the
    // best the left arm keeps, so it is kept whatever the left arm would plan
    // and the left arm's search is given up (reported, not timing-dependent)
    assert_eq!(plan.outcome().arm, "right");
    let (l, r) = (&plan.arms[0], &plan.arms[1]);
    assert!(r.shoulder_distance < l.shoulder_distance);
    let best_left = l
        .grasps
        .grasps
        .iter()
        .map(|g| g.m_g_goal)
        .fold(0.0, f64::max);
    let mr = r.grasp().unwrap().m_g_goal;
    assert!(mr >= (1.0 - goalgrasp::pipeline::ARM_MG_MARGIN) * best_left);
    assert_eq!(l.outranked_by, Some(1));
    assert!(l.success.is_none() && l.failures.is_empty() && l.detours.is_empty());
    assert!(
        l.grasps.len() > 10,
        "the left arm's grasps are still ranked"
    );
    assert_eq!(r.outranked_by, None);
    // MgGoal: the chosen arm's grasps are in decreasing m_g at the goal
    let gs = &plan.outcome().grasps.grasps;
    assert!(gs.windows(2).all(|w| w[0].m_g_goal >= w[1].m_g_goal));
    recheck(&p, &plan);
    // same seed, same plan
    let again = p.plan(&cloud).unwrap();
    assert_eq!(
        again.paths().unwrap().transport,
        plan.paths().unwrap().transport
    );
}

#[test]
fn ycb_cracker_box_rendered_by_the_virtual_camera_plans_with_the_nearer_arm_unless_it_swings_round()
{
    let (p, _) = demo();
    let scene = p.scene();
    let table = scene.spec.table.clone().unwrap();
    let top = table.top();
    // the real YCB mesh (metres, z up, resting on z = 0), turned on its side is too
    // wide for the hand; standing it is 16 x 6 cm in plan: place it standing, on
    // the right of the table and on its left
    let mesh = TriMesh::load_stl(repo("../shared/data/meshes/ycb/003_cracker_box.stl")).unwrap();
    let (lo, hi) = mesh.bounds().unwrap();
    let centre = Vector3::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, lo.z);
    for (y, side) in [(-0.3, "right"), (0.3, "left")] {
        let place = Isometry3::from_parts(
            Translation3::new(0.55, y, top),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3),
        ) * Translation3::from(-centre);
        let mut view = View::new();
        view.add_mesh(mesh.transformed(&place)).add_table(TableTop {
            plane: Plane {
                normal: Unit::new_normalize(Vector3::z()),
                offset: top,
            },
            center: Point3::new(table.center[0], table.center[1], top),
            half_extent: 0.4,
        });
        let cam_pose = scene.camera_pose();
        let cam = VirtualCamera::kinect(cam_pose);
        let inv = cam_pose.inverse();
        let cloud: Vec<Point3<f64>> = cam.render(&view, 3).iter().map(|q| inv * q).collect();
        let plan = p.plan(&cloud).expect("the cracker box plans");
        let mut s: Vec<f64> = plan.object.superquadric.scale.iter().copied().collect();
        s.sort_by(f64::total_cmp);
        // YCB cracker box: about 6 x 16 x 21 cm
        assert!(
            (s[0] - 0.03).abs() < 0.015 && (s[2] - 0.105).abs() < 0.02,
            "scale {s:?}"
        );
        let arms: Vec<_> = plan
            .arms
            .iter()
            .map(|a| {
                (
                    &a.arm,
                    a.grasp().map(|g| g.m_g_goal),
                    a.shoulder_distance,
                    a.success.as_ref().map(|s| (s.0, s.1.detour())),
                    &a.detours,
                )
            })
            .collect();
        // the nearer arm, unless every grasp it tried swings it round (on the left
        // of the table every goal IK solution of the left arm lies on another
        // branch, 5 rad from the lift's end: its tool would go 3 m for 0.4 m)
        let nearer = plan.arms.iter().find(|a| a.arm == side).unwrap();
        let straight = |a: &goalgrasp::pipeline::ArmOutcome| {
            a.success.as_ref().unwrap().1.detour() <= goalgrasp::motion::MAX_DETOUR
        };
        let want = if straight(nearer) {
            side
        } else {
            plan.arms
                .iter()
                .find(|a| a.arm != side)
                .unwrap()
                .arm
                .as_str()
        };
        assert_eq!(plan.outcome().arm, want, "object at y = {y}: {arms:?}");
        assert!(straight(plan.outcome()), "{arms:?}");
        recheck(&p, &plan);
    }
}

fn cli(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gg-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn cli_plan_json_has_the_kept_stable_fields_and_writes_mcap_and_png() {
    let d = tmpdir("plan");
    let (mcap, png) = (d.join("p.mcap"), d.join("p.png"));
    let scene = repo("assets/scenes/demo.toml");
    let cloud = repo("assets/scenes/demo.mcap");
    let (code, out, err) = cli(&[
        "plan",
        "--scene",
        scene.to_str().unwrap(),
        "--cloud",
        cloud.to_str().unwrap(),
        "--strategy",
        "mg-goal",
        "--seed",
        "1",
        "--mcap",
        mcap.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "scale",
        "epsilon",
        "pose",
        "residual",
        "points_used",
        "time_ms",
    ] {
        assert!(!v["superquadric"][key].is_null(), "superquadric.{key}");
    }
    assert!(v["candidates"].as_u64().unwrap() >= 300);
    for key in [
        "aperture",
        "too_wide",
        "too_narrow",
        "no_contact",
        "slip",
        "palm",
        "hand_collision_goal",
        "hand_collision_start",
        "no_ik_goal",
        "no_ik_start",
    ] {
        assert!(v["rejected"][key].is_u64(), "rejected.{key}");
    }
    assert!(v["grasp"]["rank"].is_u64());
    assert_eq!(v["grasp"]["pose"].as_array().unwrap().len(), 4);
    assert!(
        v["grasp"]["mg_goal"].as_f64().unwrap() > 0.0
            && v["grasp"]["mg_start"].as_f64().unwrap() > 0.0
    );
    assert!(["left", "right"].contains(&v["arm"].as_str().unwrap()));
    assert_eq!(v["reach"][0].as_array().unwrap().len(), 7);
    assert!(v["transport"].as_array().unwrap().len() >= 2);
    for key in ["fit", "grasps", "planning", "total"] {
        assert!(v["timings_ms"][key].as_f64().unwrap() >= 0.0);
    }
    // the MCAP reads back with the schemas Foxglove needs
    let bytes = std::fs::read(&mcap).unwrap();
    let mut counts = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        *counts
            .entry((m.channel.topic.clone(), schema))
            .or_insert(0usize) += 1;
    }
    assert_eq!(
        counts[&("/cloud".to_string(), "foxglove.PointCloud".to_string())],
        1
    );
    assert_eq!(
        counts[&("/scene".to_string(), "foxglove.SceneUpdate".to_string())],
        1
    );
    // the timed motion: per phase `t`, `q`, `qd`, `qdd` rows, in order, at most
    // 10 ms apart, each phase starting where the last ended
    let tj = &v["trajectory"];
    let names = tj["joint_names"].as_array().unwrap().len();
    assert_eq!(names, 7);
    let phases = tj["phases"].as_array().unwrap();
    let order: Vec<&str> = phases
        .iter()
        .map(|p| p["phase"].as_str().unwrap())
        .collect();
    assert_eq!(
        order,
        [
            "reach",
            "approach",
            "close",
            "lift",
            "transport",
            "lower",
            "open",
            "retreat"
        ]
    );
    let mut samples = 0;
    let mut last_t = 0.0;
    for p in phases {
        let t: Vec<f64> = p["t"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!((t[0] - last_t).abs() < 1e-9);
        assert!(t
            .windows(2)
            .all(|w| w[1] > w[0] - 1e-12 && w[1] - w[0] <= 0.01 + 1e-9));
        for key in ["q", "qd", "qdd"] {
            let rows = p[key].as_array().unwrap();
            assert_eq!(rows.len(), t.len());
            assert!(rows.iter().all(|r| r.as_array().unwrap().len() == names));
        }
        assert_eq!(p["gripper_m"].as_array().unwrap().len(), t.len());
        samples += t.len();
        last_t = *t.last().unwrap();
    }
    assert!((last_t - v["duration_s"].as_f64().unwrap()).abs() < 1e-9);
    let stats = v["phases"].as_array().unwrap();
    assert_eq!(stats.len(), 8);
    for s in stats {
        for key in [
            "joint_path_rad",
            "joint_straight_rad",
            "tcp_path_m",
            "tcp_straight_m",
        ] {
            assert!(s[key].as_f64().unwrap() >= 0.0, "{key}");
        }
    }
    // 100 Hz joint states: every sample once (a phase's first is the last one's end)
    let topic =
        |name: &str, schema: &str| counts.get(&(name.to_string(), schema.to_string())).copied();
    let states = samples - (phases.len() - 1);
    assert_eq!(
        topic("/joint_states", "sensor_msgs/msg/JointState"),
        Some(states)
    );
    assert_eq!(
        topic("/gripper", "sensor_msgs/msg/JointState"),
        Some(states)
    );
    assert_eq!(
        topic("/joint_trajectory", "trajectory_msgs/msg/JointTrajectory"),
        Some(1)
    );
    // ROS 2 messages: CDR with their ros2msg definitions
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    for c in summary.channels.values() {
        if c.topic == "/joint_trajectory" || c.topic == "/joint_states" {
            assert_eq!(c.message_encoding, "cdr");
            let s = c.schema.as_ref().unwrap();
            assert_eq!(s.encoding, "ros2msg");
            assert!(std::str::from_utf8(&s.data)
                .unwrap()
                .contains("std_msgs/Header header"));
        }
    }
    assert!(counts
        .keys()
        .any(|(t, s)| t == "/tf" && s == "foxglove.FrameTransforms"));
    // the PNG exists and is not blank
    let img = std::fs::read(&png).unwrap();
    assert!(img.starts_with(b"\x89PNG"));
    assert!(img.len() > 20_000, "png only {} bytes", img.len());
}

#[test]
fn cli_demo_writes_json_mcap_png() {
    let d = tmpdir("demo");
    let (code, out, err) = cli(&["demo", "--out", d.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("chosen: arm"), "{out}");
    for f in ["plan.json", "plan.mcap", "plan.png"] {
        assert!(d.join(f).metadata().unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn bad_input_end_to_end_is_a_clear_error_and_a_failed_plan_says_why() {
    let d = tmpdir("bad");
    let scene = repo("assets/scenes/demo.toml");
    let cloud = repo("assets/scenes/demo.mcap");
    // not a cloud
    let junk = d.join("junk.pcd");
    std::fs::write(&junk, b"this is not a point cloud").unwrap();
    let mcap_out = d.join("never.mcap");
    let (code, out, _) = cli(&[
        "plan",
        "--scene",
        scene.to_str().unwrap(),
        "--cloud",
        junk.to_str().unwrap(),
        "--mcap",
        mcap_out.to_str().unwrap(),
        "--json",
    ]);
    assert_ne!(code, 0);
    assert!(serde_json::from_str::<serde_json::Value>(out.trim()).unwrap()["error"].is_string());
    assert!(!mcap_out.exists());
    // an MCAP with no cloud topic
    let empty_mcap = d.join("nocloud.mcap");
    {
        let mut rec = goalgrasp::io::SceneRecorder::create(&empty_mcap).unwrap();
        rec.frame_transform("/tf", 0, "world", "camera", &Isometry3::identity())
            .unwrap();
        rec.finish().unwrap();
    }
    let (code, out, _) = cli(&[
        "plan",
        "--scene",
        scene.to_str().unwrap(),
        "--cloud",
        empty_mcap.to_str().unwrap(),
        "--json",
    ]);
    assert_ne!(code, 0);
    assert!(out.contains("error"), "{out}");
    // a scene with an unknown key
    let text = std::fs::read_to_string(&scene)
        .unwrap()
        .replace("[options]", "[options]\nbogus_key = 3");
    let bad_scene = d.join("bad.toml");
    std::fs::write(&bad_scene, text).unwrap();
    let (code, out, _) = cli(&[
        "plan",
        "--scene",
        bad_scene.to_str().unwrap(),
        "--cloud",
        cloud.to_str().unwrap(),
        "--json",
    ]);
    assert_ne!(code, 0);
    assert!(out.contains("bogus_key"), "{out}");
    // a goal no arm can reach
    let text = std::fs::read_to_string(&scene).unwrap().replace(
        "goal = { xy = [0.6, -0.1], yaw = 0.6 }",
        "goal = { xy = [3.0, 0.0], yaw = 0.0 }",
    );
    let far = d.join("far.toml");
    std::fs::write(&far, text).unwrap();
    let png_out = d.join("failed.png");
    let (code, out, err) = cli(&[
        "plan",
        "--scene",
        far.to_str().unwrap(),
        "--cloud",
        cloud.to_str().unwrap(),
        "--png",
        png_out.to_str().unwrap(),
        "--json",
    ]);
    assert_ne!(code, 0);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(
        v["error"].as_str().unwrap().contains("no IK at goal"),
        "{v}"
    );
    assert!(err.starts_with("error: "));
    // a plan that fails still draws what it saw and tried, whole
    let png = std::fs::read(&png_out).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn cli_grasps_lists_each_arms_ranked_grasps_consistently_with_plan() {
    let scene = repo("assets/scenes/demo.toml");
    let cloud = repo("assets/scenes/demo.mcap");
    let (s, c) = (scene.to_str().unwrap(), cloud.to_str().unwrap());
    for (strategy, key) in [("mg-goal", "mg_goal"), ("mg-start", "mg_start")] {
        let (code, out, err) = cli(&[
            "grasps",
            "--scene",
            s,
            "--cloud",
            c,
            "--strategy",
            strategy,
            "--top",
            "0",
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert!(!v["superquadric"]["scale"].is_null());
        let arms = v["arms"].as_array().unwrap();
        assert_eq!(arms.len(), 2);
        for a in arms {
            let g = a["grasps"].as_array().unwrap();
            assert_eq!(g.len() as u64, a["kept"].as_u64().unwrap());
            assert!(!g.is_empty(), "{a}");
            // ranked by the strategy's m_g, best first
            let m: Vec<f64> = g.iter().map(|x| x[key].as_f64().unwrap()).collect();
            assert!(m.windows(2).all(|w| w[0] >= w[1]), "{strategy}: {m:?}");
            // every candidate is kept or rejected for exactly one reason
            let r = &a["rejected"];
            let arm_reasons = goalgrasp::grasp_gen::Reason::ALL
                .into_iter()
                .filter(|k| !k.is_aperture())
                .map(|k| k.key());
            let rejected: u64 = std::iter::once("aperture")
                .chain(arm_reasons)
                .map(|k| r[k].as_u64().unwrap())
                .sum();
            assert_eq!(rejected + g.len() as u64, a["candidates"].as_u64().unwrap());
        }
    }
    // the grasp `plan` executes is the one `grasps` lists at that arm and rank
    let (code, out, err) = cli(&["plan", "--scene", s, "--cloud", c, "--json"]);
    assert_eq!(code, 0, "{err}");
    let p: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (_, out, _) = cli(&["grasps", "--scene", s, "--cloud", c, "--top", "0", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let arm = v["arms"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["arm"] == p["arm"])
        .unwrap();
    let rank = p["grasp"]["rank"].as_u64().unwrap() as usize;
    assert_eq!(arm["grasps"][rank]["pose"], p["grasp"]["pose"]);
    assert_eq!(arm["grasps"][rank]["mg_goal"], p["grasp"]["mg_goal"]);
    // bad input: a clear error, as JSON
    let (code, out, _) = cli(&["grasps", "--scene", s, "--cloud", s, "--json"]);
    assert_ne!(code, 0);
    let e: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(!e["error"].as_str().unwrap().is_empty());
}

#[test]
fn real_kinect_milk_carton_scan_plans_and_paths_recheck_collision_free() {
    // the PCL milk-carton scan as recorded in MCAP (ROS 2 PointCloud2), in the
    // workcell of tests/fixtures/milk_scene.toml
    let scene = Scene::from_file(repo("tests/fixtures/milk_scene.toml")).unwrap();
    let cloud = goalgrasp::io::read_cloud(
        &repo("../shared/data/clouds/mcap/milk_pointcloud2.mcap"),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(cloud.points.len(), 13_704);
    let p = Pipeline::new(scene).unwrap();
    let plan = p.plan(&cloud.points).expect("the milk carton plans");
    // the carton stands on the right of the table: the right arm takes it, at
    // its first grasp, and carries it 1 cm off everything (with the SDH's own
    // palm and reach; at the demo's home its open fingers stood in the carton)
    assert_eq!(p.scene().arms[plan.chosen].name, "right");
    assert_eq!(plan.grasp().unwrap().0, 0, "the first grasp");
    assert!((plan.paths().unwrap().carry_clearance - 0.01).abs() < 1e-12);
    let sq = plan.object.superquadric;
    // a box, standing: its longest axis is vertical, its bottom on the table
    assert!(sq.epsilon[0] < 0.5 && sq.epsilon[1] < 0.5, "{sq:?}");
    let long = sq.scale.imax();
    let axis = sq.pose.rotation * Vector3::ith(long, 1.0);
    assert!(axis.z.abs() > 0.98, "long axis {axis:?}");
    let top = p.scene().spec.table.clone().unwrap().top();
    let bottom = sq.pose.translation.z - sq.scale[long];
    assert!(
        (bottom - top).abs() < 0.02,
        "bottom {bottom} vs table {top}"
    );
    recheck(&p, &plan);
}

/// The holding check runs on the grasps the planner tries (issue 19): with
/// the demo box at 1.5 kg, the top grasps of both arms cannot hold it with the
/// default margin of 1.5; the plan passes them over, each failure says so, and
/// the grasp it keeps is the one `grasps` (which checks every kept grasp)
/// ranks first among those that hold: the same grasp, a few SOCPs instead of
/// one per kept grasp.
#[test]
fn a_heavy_box_is_planned_with_the_first_grasp_that_holds_it() {
    let text =
        goalgrasp::assets::DEMO_SCENE_TOML.replacen("[options]\n", "[options]\nmass = 1.5\n", 1);
    let scene = Scene::from_toml_str(&text, std::path::Path::new(".")).unwrap();
    let min = scene.spec.options.min_holding_margin;
    let (_, cloud) = demo();
    let p = Pipeline::new(scene).unwrap();
    let plan = p.plan(&cloud).unwrap();
    let (rank, g) = plan.grasp().unwrap();
    let held = g.holding.expect("the kept grasp's holding");
    assert!(held.margin >= min, "{held:?}");
    let arm = &plan.arms[plan.chosen];
    assert!(rank > 0, "the top grasp of {} held: {held:?}", arm.arm);
    for f in arm.failures.iter().filter(|f| f.rank < rank) {
        let e = f.error.to_string();
        if e.starts_with("cannot hold") {
            let m = arm.grasps.grasps[f.rank].holding.expect("checked").margin;
            assert!(m < min, "rank {}: {e}", f.rank);
        }
    }
    assert!(
        arm.failures
            .iter()
            .any(|f| f.error.to_string().starts_with("cannot hold")),
        "{:?}",
        arm.failures
    );
    // Checked eagerly, the listing keeps only the grasps that hold; the plan's
    // is the first of them that plans.
    let listed = p.grasps_with(&cloud, &p.default_options()).unwrap();
    let (_, set) = &listed.arms[plan.chosen];
    assert!(set.rejected.cannot_hold > 0);
    assert!(set
        .grasps
        .iter()
        .all(|l| l.holding.is_some_and(|h| h.margin >= min)));
    // Before the kept grasp, the ones that held but did not plan or went round.
    let held_before = arm
        .failures
        .iter()
        .filter(|f| f.rank < rank && !f.error.to_string().starts_with("cannot hold"))
        .count()
        + arm.detours.iter().filter(|(r, _)| *r < rank).count();
    let listed_g = &set.grasps[held_before];
    assert_eq!(
        listed_g.index, g.index,
        "listed {} vs planned {}",
        listed_g.index, g.index
    );
    assert!((listed_g.holding.unwrap().margin - held.margin).abs() < 1e-6);
}

/// The acceleration of the object's centre at each inner sample of a timed
/// phase, from the FK of the samples alone (second differences in time): an
/// estimate independent of the Jacobians the check uses.
fn centre_accelerations(
    model: &goalgrasp::kinematics::Model,
    tr: &goalgrasp::trajectory::Trajectory,
    com_in_tcp: &Point3<f64>,
) -> Vec<f64> {
    let mut kd = model.data();
    let c: Vec<Point3<f64>> = (0..tr.len())
        .map(|k| model.fk(&mut kd, tr.q_row(k)).unwrap() * com_in_tcp)
        .collect();
    (1..tr.len().saturating_sub(1))
        .map(|k| {
            let (hm, hp) = (tr.t[k] - tr.t[k - 1], tr.t[k + 1] - tr.t[k]);
            (((c[k + 1] - c[k]) / hp - (c[k] - c[k - 1]) / hm) * (2.0 / (hm + hp))).norm()
        })
        .collect()
}

/// Issue 19: the holding is checked against the timed motion's own loads, not
/// only the 0.3 g envelope the grasps are ranked with. With the joints allowed
/// 20 rad/s² (the demo's are 3) the 1.5 kg box would be swung at over 1 g: the
/// kept grasp holds the envelope but not that, so the lift, the transport and
/// the lowering are timed again slower until it holds, and nothing else is.
#[test]
fn a_motion_that_would_shake_the_object_loose_is_slowed_until_the_grasp_holds() {
    use goalgrasp::motion::{carry, Phase};
    let text = goalgrasp::assets::DEMO_SCENE_TOML.replacen(
        "[options]\n",
        "[options]\nmass = 1.5\nmax_acceleration = 20.0\n",
        1,
    );
    let scene = Scene::from_toml_str(&text, std::path::Path::new(".")).unwrap();
    let min = scene.spec.options.min_holding_margin;
    let (_, cloud) = demo();
    let p = Pipeline::new(scene).unwrap();
    let plan = p.plan(&cloud).unwrap();
    let (_, g) = plan.grasp().unwrap();
    let paths = plan.paths().unwrap();
    let held = paths.holding.expect("the motion's holding");
    println!("{held:?}, envelope {:?}", g.holding);
    assert!(held.margin >= min, "{held:?}");
    assert!(
        held.slowed_by > 1.05 && held.slowed_by <= carry::MAX_SLOWDOWN,
        "{held:?}"
    );
    // each phase timed again at the scene's own limits: the carrying ones take
    // slowed_by times as long, the others the same
    let worlds = p.scene().arm_worlds().unwrap();
    let world = &worlds[plan.chosen];
    let model = world.model().as_ref();
    let spec = p.scene().spec.options.timing_spec();
    let com = g.object_to_tcp.inverse_transform_point(&Point3::origin());
    let tr = &paths.trajectory;
    let mut fast_peak = 0.0_f64;
    for ph in &tr.phases {
        if ph.phase.is_gripper() || ph.trajectory.len() < 2 {
            continue;
        }
        let path: Vec<Vec<f64>> = ph
            .trajectory
            .waypoint_times
            .iter()
            .map(|&t| ph.trajectory.state_at(t).q)
            .collect();
        let full = goalgrasp::motion::timing::time_path(world, &path, &spec, 0.005).unwrap();
        let ratio = ph.trajectory.duration() / full.duration();
        let want = if carry::CARRIED.contains(&ph.phase) {
            fast_peak = centre_accelerations(model, &full, &com)
                .into_iter()
                .fold(fast_peak, f64::max);
            held.slowed_by
        } else {
            1.0
        };
        assert!(
            (ratio - want).abs() <= 0.03 * want,
            "{}: {ratio} times the full pace's duration, want {want}",
            ph.phase
        );
    }
    // the object's centre really accelerates less, by slowed_by², and as the
    // check says (FK differences of the samples, not the check's Jacobians)
    let slow_peak = [Phase::Lift, Phase::Transport, Phase::Lower]
        .iter()
        .flat_map(|&k| centre_accelerations(model, &tr.phase(k).unwrap().trajectory, &com))
        .fold(0.0_f64, f64::max);
    println!(
        "peak: full pace {fast_peak} m/s², slowed {slow_peak}, check {}",
        held.peak_acceleration
    );
    assert!(
        fast_peak > 0.3 * goalgrasp::grasp_gen::hold::GRAVITY,
        "{fast_peak}"
    );
    let k2 = held.slowed_by * held.slowed_by;
    assert!(
        (slow_peak * k2 / fast_peak - 1.0).abs() <= 0.1,
        "{slow_peak} vs {fast_peak}/{k2}"
    );
    assert!(
        (held.peak_acceleration / slow_peak - 1.0).abs() <= 0.15,
        "{held:?} vs {slow_peak}"
    );
}

//! Handing the object over between the demo robot's arms (issue 22): a YCB
//! soup can rendered by the virtual camera at the far right of a wide table
//! with its goal at the far left — no arm does both ends, both arms do it by
//! a handover — through the library, the CLI (JSON, MCAP, PNG) and the
//! study; the re-check finds what is wrong in a spoilt plan; a handover no
//! pose allows says which arm reaches which end.
use std::path::PathBuf;
use std::process::Command;

use goalgrasp::handover::study::{HandoverStudy, HandoverStudyOptions};
use goalgrasp::handover::{plan_handover, recheck, HandoverOptions, HandoverProblem};
use goalgrasp::io::write_npy;
use goalgrasp::motion::{object_shapes, Phase, MIN_CLEARANCE};
use goalgrasp::sq_fit::camera::{Scene as View, TableTop, VirtualCamera};
use goalgrasp::sq_fit::{Plane, TriMesh};
use goalgrasp::study::household_objects;
use goalgrasp::{Error, Pipeline, Planned, Scene, Validation};
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// The demo scene on a 2 m wide table, the camera backed off to see all of
/// it, the goal at the far left; `arms` replaced by the named ones' entries.
fn wide_scene(arms: &[&str], extra: &str) -> String {
    let demo = goalgrasp::assets::DEMO_SCENE_TOML
        .replace("size = [0.8, 1.2, 0.05]", "size = [0.8, 2.0, 0.05]")
        .replace(
            "pose = { xyz = [1.5, 0.0, 1.45], rpy = [-2.2184, 0.0, 1.6839] }",
            "pose = { xyz = [2.1, 0.0, 1.75], rpy = [-2.2184, 0.0, 1.6839] }",
        )
        .replace(
            "goal = { xy = [0.6, -0.1], yaw = 0.6 }",
            "goal = { xy = [0.6, 0.75], yaw = 0.0 }",
        );
    assert!(demo.contains("2.0, 0.05") && demo.contains("0.6, 0.75"));
    // drop the arms not asked for: each entry runs from its header to the next blank line
    let mut out = String::new();
    for block in demo.split("\n\n") {
        let named = |n: &str| block.contains(&format!("name = \"{n}\""));
        if block.contains("[[robot.arms]]") && !arms.iter().any(|a| named(a)) {
            continue;
        }
        out.push_str(block);
        out.push_str("\n\n");
    }
    out.truncate(out.trim_end().len());
    out.push('\n');
    out.push_str(extra);
    out
}

/// The YCB soup can standing at (0.6, -0.75) on the wide table, seen by the
/// scene's camera (its cloud in the camera frame, as the scene says).
fn can_cloud(scene: &Scene) -> Vec<Point3<f64>> {
    let table = scene.spec.table.clone().unwrap();
    let top = table.top();
    let mesh =
        TriMesh::load_stl(repo("../shared/data/meshes/ycb/005_tomato_soup_can.stl")).unwrap();
    let (lo, hi) = mesh.bounds().unwrap();
    let centre = Vector3::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, lo.z);
    let place = Isometry3::from_parts(
        Translation3::new(0.6, -0.75, top),
        UnitQuaternion::identity(),
    ) * Translation3::from(-centre);
    let mut view = View::new();
    view.add_mesh(mesh.transformed(&place)).add_table(TableTop {
        plane: Plane {
            normal: Unit::new_normalize(Vector3::z()),
            offset: top,
        },
        center: Point3::new(table.center[0], table.center[1], top),
        half_extent: 1.0,
    });
    let cam_pose = scene.camera_pose();
    let cam = VirtualCamera::kinect(cam_pose);
    let inv = cam_pose.inverse();
    cam.render(&view, 5).iter().map(|q| inv * q).collect()
}

fn scene(arms: &[&str], extra: &str) -> Scene {
    Scene::from_toml_str(&wide_scene(arms, extra), std::path::Path::new(".")).unwrap()
}

#[test]
fn a_can_at_the_far_right_goes_to_the_far_left_only_by_a_handover() {
    let both = scene(&["left", "right"], "");
    let cloud = can_cloud(&both);
    // one arm alone: no plan, and no handover with one arm
    for arm in ["left", "right"] {
        let one = Pipeline::new(scene(&[arm], "")).unwrap();
        let po = one.default_options();
        let e = match one.plan_any(&cloud, &po) {
            Err(f) => f.error,
            Ok(_) => panic!("the {arm} arm alone planned"),
        };
        assert!(
            matches!(e, Error::Planning(goalgrasp::PlanningError::NoGrasp { .. })),
            "{arm}: {e}"
        );
    }
    // both arms, handovers off: no plan
    let never = Pipeline::new(scene(&["left", "right"], "handover = \"never\"\n"));
    let never = never.unwrap();
    assert!(never.plan_any(&cloud, &never.default_options()).is_err());
    // both arms: the right arm picks, the left one places
    let p = Pipeline::new(both).unwrap();
    let po = p.default_options();
    let h = match p.plan_any(&cloud, &po) {
        Ok(Planned::Handover(h)) => h,
        Ok(Planned::Arm(plan)) => panic!("one arm planned: {}", plan.outcome().arm),
        Err(f) => panic!("{}", f.error),
    };
    let scene = p.scene();
    let ho = &h.handover;
    assert_eq!(scene.arms[ho.giver].name, "right");
    assert_eq!(scene.arms[ho.taker].name, "left");
    assert_eq!(h.arms.len(), 2, "both single-arm attempts are reported");
    assert!(h.arms.iter().all(|a| a.success.is_none()));
    // the fitted can: ~6.7 cm wide, ~10 cm tall, where it was put
    let sq = &h.object.superquadric;
    assert!(
        (sq.pose.translation.y + 0.75).abs() < 0.02,
        "{:?}",
        sq.pose.translation
    );
    // the handover pose is between the arms, above the table
    let hp = ho.pose.translation;
    let top = scene.spec.table.as_ref().unwrap().top();
    assert!(hp.y.abs() < 0.3 && hp.z > top + 0.1, "handover at {hp:?}");
    // what the arms really do, by FK of their timed samples
    let tcp = |k: usize, q: &[f64]| {
        let arm = &scene.arms[k];
        let mut d = arm.model.data();
        arm.model.fk(&mut d, q).unwrap() * scene.hand.tcp_in_tool(&arm.model).unwrap()
    };
    let end_of = |m: &goalgrasp::motion::TimedMotion, ph: Phase| {
        let p = m.phase(ph).unwrap();
        p.trajectory.q_row(p.trajectory.len() - 1).to_vec()
    };
    let (mg, mt) = (&ho.motions[0].motion, &ho.motions[1].motion);
    assert_eq!((ho.motions[0].arm, ho.motions[1].arm), (ho.giver, ho.taker));
    let near = |a: &Isometry3<f64>, b: &Isometry3<f64>| {
        (a.translation.vector - b.translation.vector).norm() < 1e-3
            && a.rotation.angle_to(&b.rotation) < 1e-2
    };
    // the giver grasps the can where it stands, the taker where the giver holds it
    let g_grasp = h.object.start * ho.give.1.object_to_tcp;
    assert!(near(&tcp(ho.giver, &end_of(mg, Phase::Approach)), &g_grasp));
    let g_hand = ho.pose * ho.give.1.object_to_tcp;
    assert!(near(&tcp(ho.giver, &end_of(mg, Phase::Lower)), &g_hand));
    let t_hand = ho.pose * ho.take.1.object_to_tcp;
    assert!(near(&tcp(ho.taker, &end_of(mt, Phase::Approach)), &t_hand));
    let t_goal = h.object.goal * ho.take.1.object_to_tcp;
    assert!(near(&tcp(ho.taker, &end_of(mt, Phase::Lower)), &t_goal));
    // the giver goes home, both start at home, the two never move at once
    let back = end_of(mg, Phase::Return);
    let home = &scene.arms[ho.giver].home;
    assert!(
        back.iter().zip(home).all(|(a, b)| (a - b).abs() < 1e-9),
        "{back:?}"
    );
    for m in &ho.motions {
        assert_eq!(
            m.motion.phases[0].trajectory.q_row(0),
            &scene.arms[m.arm].home[..]
        );
    }
    let moving = |m: &goalgrasp::motion::TimedMotion| -> Vec<(f64, f64)> {
        m.phases
            .iter()
            .filter(|p| p.phase != Phase::Wait && p.trajectory.duration() > 0.0)
            .map(|p| (p.start, p.end()))
            .collect()
    };
    for a in moving(mg) {
        for b in moving(mt) {
            assert!(
                a.1.min(b.1) <= a.0.max(b.0) + 1e-9,
                "{a:?} and {b:?} overlap"
            );
        }
    }
    // the taker closes before the giver opens, and the giver is gone before it lifts
    let start_of = |m: &goalgrasp::motion::TimedMotion, ph: Phase| m.phase(ph).unwrap().start;
    assert!(start_of(mt, Phase::Close) < start_of(mg, Phase::Open));
    assert!(mg.phase(Phase::Return).unwrap().end() <= start_of(mt, Phase::Lift) + 1e-9);
    assert!((mg.duration() - mt.duration()).abs() < 1e-9);
    // same seed, same handover
    let again = match p.plan_any(&cloud, &po) {
        Ok(Planned::Handover(h)) => h,
        _ => panic!("the second run did not hand over"),
    };
    assert_eq!(
        again.handover.taker_motion.transport,
        ho.taker_motion.transport
    );
}

#[test]
fn plan_prints_writes_and_draws_a_handover() {
    let dir = std::env::temp_dir().join(format!("gg-handover-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = wide_scene(&["left", "right"], "");
    let scene_path = dir.join("wide.toml");
    std::fs::write(&scene_path, &text).unwrap();
    let s = Scene::from_toml_str(&text, std::path::Path::new(".")).unwrap();
    let cloud = dir.join("can.npy");
    write_npy(&cloud, &can_cloud(&s)).unwrap();
    let (mcap, png) = (dir.join("h.mcap"), dir.join("h.png"));
    let out = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(["plan", "--scene"])
        .arg(&scene_path)
        .arg("--cloud")
        .arg(&cloud)
        .arg("--mcap")
        .arg(&mcap)
        .arg("--png")
        .arg(&png)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["handover"], true);
    assert_eq!(v["giver"], "right");
    assert_eq!(v["taker"], "left");
    let arms = v["arms"].as_array().unwrap();
    assert_eq!(arms.len(), 2);
    for a in arms {
        let tr = &a["trajectory"];
        assert_eq!(tr["joint_names"].as_array().unwrap().len(), 7);
        let phases: Vec<&str> = a["phases"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["phase"].as_str().unwrap())
            .collect();
        assert!(phases.contains(&"wait"), "{phases:?}");
        let duration = a["duration_s"].as_f64().unwrap();
        assert!((duration - v["duration_s"].as_f64().unwrap()).abs() < 1e-9);
    }
    assert_eq!(arms[0]["role"], "giver");
    assert!(arms[0]["phases"]
        .as_array()
        .unwrap()
        .iter()
        .any(|p| p["phase"] == "return"));
    assert_eq!(v["single_arm"].as_array().unwrap().len(), 2);
    assert!(v["give"]["mg_handover"].as_f64().unwrap() > 0.0);
    assert!(v["take"]["mg_goal"].as_f64().unwrap() > 0.0);
    // the recording has both arms' trajectories, the picture is a PNG
    let rec = std::fs::read(&mcap).unwrap();
    assert!(rec.starts_with(b"\x89MCAP"));
    for topic in [
        "/joint_trajectory/left",
        "/joint_trajectory/right",
        "/gripper/left",
        "/tf",
    ] {
        assert!(
            rec.windows(topic.len()).any(|w| w == topic.as_bytes()),
            "{topic}"
        );
    }
    let pic = std::fs::read(&png).unwrap();
    assert!(pic.starts_with(b"\x89PNG"));
    assert!(dir.join("h.foxglove-layout.json").exists());
    // the text form names both arms
    let txt = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(["plan", "--scene"])
        .arg(&scene_path)
        .arg("--cloud")
        .arg(&cloud)
        .output()
        .unwrap();
    let txt = String::from_utf8_lossy(&txt.stdout);
    assert!(
        txt.contains("handover: no single arm plans; `right` picks"),
        "{txt}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A known box on the study's 2 m table, its grasps, tasks and worlds.
struct BoxFixture {
    study: HandoverStudy,
    candidates: Vec<goalgrasp::grasp_gen::Candidate>,
    sq: goalgrasp::sq_fit::Superquadric,
    tasks: Vec<goalgrasp::grasp_gen::moves::Task>,
    worlds: Vec<goalgrasp::kinematics::CollisionWorld>,
}

impl BoxFixture {
    fn new() -> Self {
        let objects = household_objects()
            .into_iter()
            .filter(|o| o.name == "box")
            .collect();
        let study = HandoverStudy::demo(HandoverStudyOptions {
            objects,
            ..HandoverStudyOptions::default()
        })
        .unwrap();
        let sq = study.options().objects[0].superquadric().unwrap();
        let s = study.scene();
        let candidates =
            goalgrasp::grasp_gen::generate(&s.hand, &sq, &s.spec.options.generate_options())
                .unwrap();
        let shapes = object_shapes(&sq, MIN_CLEARANCE).unwrap();
        let tasks = s
            .arms
            .iter()
            .map(|a| s.task(a, shapes.clone(), 0))
            .collect();
        let worlds = s.arm_worlds().unwrap();
        Self {
            study,
            candidates,
            sq,
            tasks,
            worlds,
        }
    }

    /// From the far right (0.6, −0.75) to `goal`.
    fn problem(&self, goal: [f64; 2]) -> HandoverProblem<'_> {
        HandoverProblem {
            scene: self.study.scene(),
            worlds: &self.worlds,
            tasks: &self.tasks,
            candidates: &self.candidates,
            object: &self.sq,
            start: self.study.resting(0, [0.6, -0.75]),
            goal: self.study.resting(0, goal),
            seed: 0,
            validation: Validation::Full,
        }
    }
}

#[test]
fn the_recheck_finds_arms_that_move_at_once_and_hands_closing_into_the_object() {
    let f = BoxFixture::new();
    let p = f.problem([0.6, 0.75]);
    let sq = f.sq;
    let plan = plan_handover(&p, &HandoverOptions::default()).unwrap();
    let fine = goalgrasp::birrt::PlannerOptions::default().resolution / 4.0;
    recheck(&p, &plan, fine, 48).unwrap();
    // the taker starts 1 s early: it reaches while the giver still carries
    let mut early = plan.clone();
    for ph in &mut early.motions[1].motion.phases {
        ph.start = (ph.start - 1.0).max(0.0);
    }
    let e = recheck(&p, &early, fine, 48).unwrap_err();
    assert!(e.contains("both arms move at once"), "{e}");
    // an object 1.4 times the size the plan was made for: the hands close into it
    let bigger = goalgrasp::sq_fit::Superquadric {
        scale: sq.scale * 1.4,
        ..sq
    };
    let grown = HandoverProblem {
        object: &bigger,
        ..p
    };
    let e = recheck(&grown, &plan, fine, 48).unwrap_err();
    assert!(e.contains(" vs "), "{e}");
}

#[test]
fn a_goal_no_arm_reaches_says_which_arm_reaches_which_end() {
    let f = BoxFixture::new();
    // 2 m to the left: beyond both arms
    let p = f.problem([0.6, 2.0]);
    let e = plan_handover(&p, &HandoverOptions::default()).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("left reaches 0 of") && text.contains("0 at the goal"),
        "{text}"
    );
    assert!(
        text.contains("no arm reaches the start while another reaches the goal"),
        "{text}"
    );
}

#[test]
fn the_study_cli_prints_its_kept_stable_json() {
    let out = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args([
            "experiment",
            "handover",
            "--object",
            "box",
            "--grid",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let keys = |o: &serde_json::Value| -> Vec<String> {
        let mut k: Vec<String> = o.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(keys(&v), ["all", "box"]);
    for o in [&v["all"], &v["box"]] {
        assert_eq!(
            keys(o),
            [
                "first_success",
                "handover_planned",
                "one_arm_feasible",
                "pairs",
                "plan_time_ms"
            ]
        );
        assert_eq!(o["pairs"], 1);
        assert_eq!(o["one_arm_feasible"], 0);
        assert_eq!(o["handover_planned"], 1);
        assert!(o["plan_time_ms"].as_f64().unwrap() > 0.0);
    }
    let bad = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(["experiment", "handover", "--grid", "9"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--grid 9 is out of range"));
}

//! Several objects in one plan (issue 22): three objects on the demo robot's
//! table, the order of their tasks chosen, placed objects as obstacles, and
//! bad tasks refused before any planning.
use goalgrasp::sequence::{arrangements, Arrangement, OrderChoice, SequenceError, SequencePlan};
use goalgrasp::{Error, Pipeline, Scene};
use nalgebra::Point3;

fn demo_scene() -> Scene {
    Scene::from_toml_str(
        goalgrasp::assets::DEMO_SCENE_TOML,
        std::path::Path::new("."),
    )
    .unwrap()
}

fn arrangement(name: &str) -> Arrangement {
    arrangements().into_iter().find(|a| a.name == name).unwrap()
}

/// The arrangement planned on the demo robot, its scene edited by `edit`.
fn plan_edited(
    a: &Arrangement,
    edit: impl Fn(&mut Scene),
) -> (Pipeline, Result<SequencePlan, Error>) {
    let mut scene = a.scene(&demo_scene());
    edit(&mut scene);
    let cloud = a.cloud(&scene, 7);
    let p = Pipeline::new(scene).unwrap();
    let po = p.default_options();
    let r = p.plan_sequence(&cloud, &po);
    (p, r)
}

fn centroid(points: &[Point3<f64>]) -> Point3<f64> {
    Point3::from(
        points
            .iter()
            .map(|p| p.coords)
            .sum::<nalgebra::Vector3<f64>>()
            / points.len() as f64,
    )
}

#[test]
fn a_written_order_that_places_an_object_on_a_later_one_is_reordered_and_plans() {
    for name in ["goal-on-later-object", "chain"] {
        let a = arrangement(name);
        let (_, r) = plan_edited(&a, |_| {});
        let s = r.unwrap_or_else(|e| panic!("{name}: {e}"));
        // the written order fails at its first task: its goal is on an object
        // still to be moved, which the report names
        let f = s.written.failure.as_ref().expect("the written order fails");
        assert_eq!((f.task, f.step), (0, 0), "{name}: {f}");
        assert_eq!(f.blocked_by, vec![s.task_objects[1]], "{name}: {f}");
        assert_ne!(s.order, vec![0, 1, 2], "{name}");
        assert_ne!(s.choice, OrderChoice::Written);
        assert!(
            s.reason().contains("the written order fails"),
            "{}",
            s.reason()
        );
        // the order kept moves the object on the first goal before placing there
        let pos = |t: usize| s.order.iter().position(|&x| x == t).unwrap();
        assert!(pos(1) < pos(0), "{name}: {:?}", s.order);
        if name == "chain" {
            assert_eq!(s.order, vec![2, 1, 0]);
        }
        assert_eq!(s.steps.len(), 3);
        for st in &s.steps {
            let plan = &st.plan;
            assert_eq!(plan.object.id, s.task_objects[st.task]);
            assert!(plan.paths().is_some());
            // every arm starts from home
            let arm = &plan.outcome().arm;
            let home = &a
                .scene(&demo_scene())
                .arms
                .iter()
                .find(|x| &x.name == arm)
                .unwrap()
                .home
                .clone();
            assert_eq!(plan.paths().unwrap().reach.first().unwrap(), home);
        }
    }
}

#[test]
fn a_first_placement_the_hand_cannot_make_beside_a_later_object_is_put_after_it() {
    // the box's goal is 1 cm beside the can: no goal overlaps an object, so
    // only planning finds that the hand placing the box would hit the can
    let (_, r) = plan_edited(&arrangement("goal-beside-later-object"), |_| {});
    let s = r.unwrap();
    let can = s.task_objects[2];
    let f = s.written.failure.as_ref().expect("the written order fails");
    assert_eq!((f.task, f.step), (0, 0), "{f}");
    assert!(f.placed.is_empty(), "{f}");
    assert_eq!(f.blocked_by, vec![can], "{f}");
    assert!(f.reason.contains(&format!("hand hit object{can}")), "{f}");
    let pos = |t: usize| s.order.iter().position(|&x| x == t).unwrap();
    assert!(
        pos(2) < pos(0),
        "the can moves before the box is placed beside it: {:?}",
        s.order
    );
    assert_eq!(s.steps.len(), 3);
    // the box is planned with the can gone from beside its goal
    let boxed = s.steps.iter().find(|st| st.task == 0).unwrap();
    let can_at = boxed
        .plan
        .object
        .clutter
        .iter()
        .zip(&boxed.plan.object.clutter_ids)
        .find(|(_, id)| **id == can)
        .unwrap()
        .0;
    let goal = s
        .steps
        .iter()
        .find(|st| st.task == 2)
        .unwrap()
        .plan
        .object
        .goal;
    assert!((centroid(can_at).coords - goal.translation.vector).norm() < 0.01);
}

#[test]
fn placed_objects_are_obstacles_at_their_goals_and_the_later_plans_keep_off_them() {
    let a = arrangement("chain");
    let (p, r) = plan_edited(&a, |_| {});
    let s = r.unwrap();
    let mut placed: Vec<usize> = Vec::new();
    for st in &s.steps {
        let plan = &st.plan;
        // the world of this step: the other objects where they stand now,
        // fitted superquadric hulls (not the seen points: those lie on the
        // camera's side only)
        assert_eq!(
            plan.object.clutter_ids.len(),
            2,
            "{:?}",
            plan.object.clutter_ids
        );
        for (hull, id) in plan.object.clutter.iter().zip(&plan.object.clutter_ids) {
            let c = centroid(hull);
            let t = s.task_objects.iter().position(|x| x == id).unwrap();
            let want = if placed.contains(&t) {
                s.steps
                    .iter()
                    .find(|x| x.task == t)
                    .unwrap()
                    .plan
                    .object
                    .goal
            } else {
                s.objects
                    .iter()
                    .find(|o| o.id == *id)
                    .unwrap()
                    .superquadric
                    .unwrap()
                    .pose
            };
            let d = (c.coords - want.translation.vector).norm();
            assert!(
                d < 0.01,
                "object {id} at step of task {}: hull centre {d} m off",
                st.task
            );
            assert!(
                hull.len() > 50,
                "a superquadric's hull, not a few seen points"
            );
        }
        // no configuration of the reach or the retreat touches them
        let k = plan.chosen;
        let w = p.world_with_clutter(k, plan).unwrap();
        let mut d = w.data();
        let paths = plan.paths().unwrap();
        for q in paths
            .reach
            .iter()
            .chain(&paths.retreat)
            .chain(&paths.return_path)
        {
            assert!(
                w.is_free(&mut d, q),
                "task {}: {:?}",
                st.task,
                w.check(&mut d, q)
            );
        }
        // the arm goes back home after its retreat, where the next task starts
        let home = &p.scene().arms[k].home;
        assert_eq!(paths.return_path.first(), paths.retreat.last());
        assert_eq!(paths.return_path.last(), Some(home));
        let last = paths.trajectory.phases.last().unwrap();
        assert_eq!(last.phase, goalgrasp::motion::Phase::Return);
        let end = last.trajectory.q_row(last.trajectory.len() - 1);
        for (a, b) in end.iter().zip(home) {
            assert!(
                (a - b).abs() < 1e-9,
                "the timed motion ends at home: {end:?}"
            );
        }
        placed.push(st.task);
    }
    // the last task's goal is where the first moved object stood: that object
    // is gone from there, and stands at its own goal
    let last = &s.steps[2].plan;
    assert_eq!(s.steps[2].task, 0);
    assert!(last.object.clutter_ids.contains(&s.task_objects[1]));
}

#[test]
fn goals_on_each_others_objects_are_refused_before_planning() {
    let (_, r) = plan_edited(&arrangement("swap"), |_| {});
    let e = r.unwrap_err();
    assert!(
        matches!(e, Error::Sequence(SequenceError::Deadlock(_))),
        "{e}"
    );
    let m = e.to_string();
    assert!(
        m.contains("no order frees the goals") && m.contains("tasks[0]") && m.contains("tasks[1]"),
        "{m}"
    );
}

#[test]
fn bad_tasks_are_clear_errors_before_any_planning() {
    let a = arrangement("independent");
    // two tasks for one object
    let (_, r) = plan_edited(&a, |s| s.spec.tasks[2].near = s.spec.tasks[0].near);
    let e = r.unwrap_err();
    assert!(
        matches!(
            e,
            Error::Sequence(SequenceError::SameObject {
                first: 0,
                second: 2,
                ..
            })
        ),
        "{e}"
    );
    assert!(e.to_string().contains("both move object"), "{e}");
    // an unknown id: the error says which ids there are
    let (_, r) = plan_edited(&a, |s| {
        s.spec.tasks[1].near = None;
        s.spec.tasks[1].id = Some(9);
    });
    let e = r.unwrap_err();
    let m = e.to_string();
    assert!(
        matches!(e, Error::Sequence(SequenceError::Choice { task: 1, .. })),
        "{m}"
    );
    assert!(
        m.contains("tasks[1]") && m.contains("object 9") && m.contains("ids 0..3"),
        "{m}"
    );
    // a scene built in code whose task names its object twice
    let (_, r) = plan_edited(&a, |s| s.spec.tasks[0].size_rank = Some(0));
    let e = r.unwrap_err();
    assert!(
        matches!(e, Error::Sequence(SequenceError::NoChoice { task: 0 })),
        "{e}"
    );
    // a size rank beyond the objects
    let (_, r) = plan_edited(&a, |s| {
        s.spec.tasks[1].near = None;
        s.spec.tasks[1].size_rank = Some(3);
    });
    let e = r.unwrap_err();
    assert!(
        matches!(
            e,
            Error::Sequence(SequenceError::NoSuchRank {
                rank: 3,
                count: 3,
                ..
            })
        ),
        "{e}"
    );
    // a goal inside another task's goal
    let (_, r) = plan_edited(&a, |s| s.spec.tasks[2].goal = s.spec.tasks[0].goal.clone());
    let e = r.unwrap_err();
    assert!(
        matches!(
            e,
            Error::Sequence(SequenceError::GoalsOverlap {
                task: 2,
                other: 0,
                ..
            })
        ),
        "{e}"
    );
    assert!(e.to_string().contains("inside the goal of tasks[0]"), "{e}");
    // a goal on an object no task moves
    let (_, r) = plan_edited(&a, |s| {
        let stays = s.spec.tasks.remove(2);
        let c = stays.near.unwrap();
        s.spec.tasks[1].goal.xy = [c[0], c[1]];
    });
    let e = r.unwrap_err();
    assert!(
        matches!(
            e,
            Error::Sequence(SequenceError::GoalBlocked { task: 1, .. })
        ),
        "{e}"
    );
    assert!(e.to_string().contains("which no task moves"), "{e}");
    // a goal off the table's top, inside it
    let (_, r) = plan_edited(&a, |s| s.spec.tasks[0].goal.z = Some(0.7));
    let e = r.unwrap_err();
    assert!(
        matches!(
            e,
            Error::Sequence(SequenceError::GoalBlocked { task: 0, .. })
        ),
        "{e}"
    );
}

#[test]
fn tasks_are_typed_and_checked_on_load() {
    let base = goalgrasp::assets::DEMO_SCENE_TOML;
    // [[tasks]] without [object]: the scene loads, [object] stands for the first task
    let (head, _) = base.split_once("[object]").unwrap();
    let (_, options) = base.split_once("[options]").unwrap();
    let text = format!(
        "{head}[options]{options}\n[[tasks]]\nid = 1\ngoal = {{ xy = [0.6, 0.1] }}\n\n[[tasks]]\nsize_rank = 0\ngoal = {{ xy = [0.6, -0.1], yaw = 0.5 }}\n"
    );
    let s = Scene::from_toml_str(&text, std::path::Path::new(".")).unwrap();
    assert_eq!(s.spec.tasks.len(), 2);
    assert_eq!(s.spec.object.id, Some(1));
    assert_eq!(s.spec.object.goal.xy, [0.6, 0.1]);
    assert_eq!(
        s.spec.tasks[1].choice(),
        Some(goalgrasp::scene::TaskObject::SizeRank(0))
    );
    // a task naming its object twice, or not at all
    let both = text.replace("id = 1\n", "id = 1\nnear = [0.5, 0.0, 0.8]\n");
    let e = Scene::from_toml_str(&both, std::path::Path::new(".")).unwrap_err();
    assert!(
        e.to_string().contains("tasks[0]")
            && e.to_string().contains("exactly one of id, near, size_rank"),
        "{e}"
    );
    let none = text.replace("size_rank = 0\n", "");
    let e = Scene::from_toml_str(&none, std::path::Path::new(".")).unwrap_err();
    assert!(e.to_string().contains("tasks[1]"), "{e}");
    let nan = text.replace("xy = [0.6, -0.1]", "xy = [nan, -0.1]");
    let e = Scene::from_toml_str(&nan, std::path::Path::new(".")).unwrap_err();
    assert!(e.to_string().contains("tasks[1].goal.xy.x"), "{e}");
    let unknown = text.replace("size_rank = 0\n", "size_rank = 0\nobject = 2\n");
    let e = Scene::from_toml_str(&unknown, std::path::Path::new(".")).unwrap_err();
    assert!(e.to_string().contains("object"), "{e}");
    // a scene without tasks has none, and plan_sequence says so
    let plain = demo_scene();
    assert!(plain.spec.tasks.is_empty());
    let p = Pipeline::new(plain).unwrap();
    let e = p.plan_sequence(&[], &p.default_options()).unwrap_err();
    assert!(matches!(e, Error::Sequence(SequenceError::NoTasks)), "{e}");
}

#[test]
fn the_same_seed_gives_the_same_sequence() {
    let a = arrangement("goal-on-later-object");
    let runs: Vec<SequencePlan> = (0..2).map(|_| plan_edited(&a, |_| {}).1.unwrap()).collect();
    assert_eq!(runs[0].order, runs[1].order);
    assert_eq!(runs[0].written, runs[1].written);
    for (x, y) in runs[0].steps.iter().zip(&runs[1].steps) {
        assert_eq!(x.plan.outcome().arm, y.plan.outcome().arm);
        assert_eq!(x.plan.grasp().map(|g| g.0), y.plan.grasp().map(|g| g.0));
        let (px, py) = (x.plan.paths().unwrap(), y.plan.paths().unwrap());
        assert_eq!(px.reach, py.reach);
        assert_eq!(px.transport, py.transport);
        assert_eq!(x.feasible_after, y.feasible_after);
    }
}

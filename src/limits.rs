//! The accepted range of every scene option, in one place, checked when a
//! scene loads ([`Scene::from_toml_str`](crate::Scene::from_toml_str) calls
//! [`check_scene`] once everything it names is read), so no work starts on a
//! value that would allocate without bound, never plan, or be silently ignored.
//!
//! The ranges follow from the physics and from what the work costs:
//!
//! | key | accepted | why |
//! |---|---|---|
//! | `options.grasp_spacing` | finite, ≥ [`MIN_GRASP_SPACING`] (5 mm) | candidates grow as 1/spacing²: 1 mm made 184,554 of them (56 s, past the 30 s any input may take), 1e-9 m asked for 6 GB; 5 mm gives about 25 times fewer, and is finer than a gripper needs its fingers placed |
//! | `options.ik_solutions` | 1 ..= [`MAX_IK_SOLUTIONS`] (1000) | memory and time per grasp are linear in it (the paper uses ~100); 10⁹ allocated 24 GB |
//! | `options.max_grasps_tried` | 1 ..= [`MAX_GRASPS_TRIED`] | 0 tried nothing and said "no grasp could be planned" |
//! | `options.planner_iterations` | 1 ..= [`MAX_PLANNER_ITERATIONS`] (100,000) | the search's budget per phase: about 70 µs an iteration on this machine's 2 cores, so 100,000 is about 7 s for a search that cannot succeed |
//! | `options.max_grasps_tried` × `options.planner_iterations` | ≤ [`MAX_PLANNING_ITERATIONS`] (150,000) | every grasp tried may search its reach and its transport to the end: 2 × 150,000 iterations an arm (the arms are planned side by side) is about 21 s, within the 30 s any input may take; the defaults (20 × 3000) use 60,000 |
//! | the object's grasp candidates × (`options.ik_solutions` + [`IK_DRAWS_BEFORE_SOLUTIONS`]) | ≤ [`MAX_IK_WORK`] (2,000,000 draws, about 4 s) per arm, checked once the candidates are known ([`check_ik_work`]) | each candidate samples up to `ik_solutions` IK solutions at both ends: the demo box at 5 mm spacing (7,470 candidates) with 1000 solutions took 16 s, with 150 3.8 s, and a larger object more |
//! | `options.tilt_deg` | finite, 0 ..= 90 | a tilt beyond 90° turns the approach away from the object |
//! | `options.pregrasp` | finite, ≥ [`min_pregrasp`] of the hand (0.021 m for the Franka hand, 0.035 m for the Schunk SDH), ≤ [`MAX_MOVE`] | a shorter retreat starts the open fingers around the object: such grasps never plan |
//! | `options.lift` | finite, 0 ..= [`MAX_MOVE`] | a negative lift pushes the object into the table |
//! | `options.margin` | finite, 0 ..= [`MAX_MOVE`] | a distance |
//! | `options.max_detour` | ≥ 1, or `inf` | a ratio of tool path to straight distance; `inf` turns the search for a straighter plan off |
//! | `options.mu`, `options.density`, `options.mass` | finite, > 0 | the holding check's friction and load ([`grasp_gen::hold`]) |
//! | `options.torsional_friction`, `options.min_holding_margin` | finite, ≥ 0 | a length (torque per newton) and a factor; a margin > 0 needs the hand's `max_grip_force` |
//! | `options.seen_tolerance` | finite, 0 ..= [`MAX_SEEN_TOLERANCE`] (2 cm) | a depth noise; beyond the fingers' opening clearance (1 cm a side) no seen point could ever count |
//! | `options.max_range` | > 0 (may be `inf`) | a distance from the camera |
//! | `object.id` with `object.near` | not both | two choices of the object |
//! | `object.goal.z`, `object.near`, `table.yaw`, `obstacles[i].yaw` | finite | NaN was ignored (`near`) or failed late in kinematics |
//! | `robot.arms[i].touch_links`, `finger_links`, `hand_links` | links of the robot | an unknown name was accepted and matched nothing |
//! | `robot.srdf` | well-formed SRDF naming only links of the robot | another robot's SRDF loaded and then blamed a self-collision of the home pose |
//!
//! The timing options (`max_acceleration`, `velocity_scale`, …) are checked by
//! [`crate::motion`]'s own limits, the hand by [`grasp_gen::Hand`].

use std::collections::HashSet;

use crate::error::SceneError;
use crate::scene::Scene;

/// Largest `options.seen_tolerance` accepted (m).
pub const MAX_SEEN_TOLERANCE: f64 = 0.02;
/// Finest grasp spacing accepted (m).
pub const MIN_GRASP_SPACING: f64 = 0.005;
/// Most IK solutions per grasp accepted for m_g.
pub const MAX_IK_SOLUTIONS: usize = 1000;
/// Most grasps tried in rank order.
pub const MAX_GRASPS_TRIED: usize = 100_000;
/// Most IK-BiRRT iterations per phase (scene `planner_iterations`, `motion
/// --max-iterations`, Python's `max_iterations`): at about 70 µs an iteration
/// (a Panda among boxes, release build, 2 cores), a search that cannot
/// succeed ends within about 7 s.
pub const MAX_PLANNER_ITERATIONS: usize = 100_000;
/// Most of `max_grasps_tried × planner_iterations`: each grasp tried may run
/// its reach and its transport searches to the end, so this bounds a plan
/// that fails for every grasp to about 2 × 150,000 iterations an arm (about
/// 21 s), within the 30 s any input may take.
pub const MAX_PLANNING_ITERATIONS: usize = 150_000;
/// Most IK draws the grasps of one arm may make: the object's grasp
/// candidates × (`ik_solutions` + [`IK_DRAWS_BEFORE_SOLUTIONS`]), since each
/// candidate samples up to `ik_solutions` solutions at its start and its goal
/// after a fixed number of draws that every candidate makes. Measured on the
/// demo box at 5 mm spacing (7,470 candidates, release build, 2 cores under
/// load): 150 solutions 3.8 s, 400 6.4 s, 1000 16.3 s, about 2 µs a draw; so
/// 2,000,000 draws are about 4 s.
pub const MAX_IK_WORK: usize = 2_000_000;
/// The draws every grasp candidate makes whatever `ik_solutions` asks (the
/// intercept of the measurements of [`MAX_IK_WORK`]).
pub const IK_DRAWS_BEFORE_SOLUTIONS: usize = 100;
/// Longest pre-grasp retreat, lift or margin accepted (m): beyond any arm's reach.
pub const MAX_MOVE: f64 = 2.0;

/// A scene value outside its accepted range, or naming what does not exist.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LimitError {
    /// A value outside its range.
    #[error("{key} = {value} is out of range: accepted {accepted}")]
    OutOfRange {
        /// The key as the scene file spells it (`options.grasp_spacing`).
        key: String,
        /// The value given.
        value: String,
        /// The accepted range, and why where it is not obvious.
        accepted: String,
    },
    /// More IK work than [`MAX_IK_WORK`]: the object's candidates at this
    /// spacing, times the IK solutions asked of each.
    #[error("the object gives {candidates} grasp candidates at options.grasp_spacing = {spacing} m; with options.ik_solutions = {ik_solutions} that is {work} IK draws per arm (candidates × (ik_solutions + {IK_DRAWS_BEFORE_SOLUTIONS})), more than the limit of {limit} (about 4 s): raise grasp_spacing or lower ik_solutions")]
    TooMuchIkWork {
        /// Grasp candidates generated on the object.
        candidates: usize,
        /// The scene's `options.grasp_spacing` (m).
        spacing: f64,
        /// The scene's `options.ik_solutions`.
        ik_solutions: usize,
        /// candidates × (ik_solutions + [`IK_DRAWS_BEFORE_SOLUTIONS`]).
        work: usize,
        /// [`MAX_IK_WORK`].
        limit: usize,
    },
    /// A link name the robot does not have.
    #[error("{key} names link `{link}`, which the robot `{robot}` does not have")]
    UnknownLink {
        /// Where the name is (`robot.srdf`, `robot.arms[left].touch_links`).
        key: String,
        /// The first unknown name.
        link: String,
        /// The URDF's robot name.
        robot: String,
    },
}

/// The shortest pre-grasp retreat a hand accepts (m): how far its fingers'
/// contact band (`finger.depth` back from the fingertip) reaches behind the
/// TCP, i.e. the depth less what the fingertips reach beyond the TCP
/// (`finger.length − palm.offset`). 0.021 m for the Franka hand (no plan was
/// found below 0.03 m in issue 20's trials), 0.035 m for the Schunk SDH (which
/// plans at the default 0.06 m).
pub fn min_pregrasp(hand: &grasp_gen::Hand) -> f64 {
    (hand.finger.depth - (hand.finger.length - hand.palm.offset)).max(0.0)
}

fn out_of_range(
    key: &str,
    value: impl std::fmt::Display,
    accepted: impl Into<String>,
) -> LimitError {
    LimitError::OutOfRange {
        key: key.to_string(),
        value: value.to_string(),
        accepted: accepted.into(),
    }
}

fn finite(key: &str, v: f64) -> Result<(), LimitError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(out_of_range(key, v, "a finite number"))
    }
}

fn within(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), LimitError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(out_of_range(key, v, format!("{lo} ..= {hi}{unit}")))
    }
}

fn positive(key: &str, v: f64, unit: &str) -> Result<(), LimitError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(out_of_range(key, v, format!("> 0{unit}")))
    }
}

fn non_negative(key: &str, v: f64, unit: &str) -> Result<(), LimitError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(out_of_range(key, v, format!(">= 0{unit}")))
    }
}

fn count(key: &str, v: usize, hi: usize) -> Result<(), LimitError> {
    if (1..=hi).contains(&v) {
        Ok(())
    } else {
        Err(out_of_range(key, v, format!("1 ..= {hi}")))
    }
}

/// Checks every option of a loaded scene against its range (see the module
/// documentation); the first violation is the error.
///
/// # Errors
/// [`SceneError::Limit`] with [`LimitError::OutOfRange`] naming the key, the
/// value and the accepted range, or [`LimitError::UnknownLink`] for a link
/// name the robot lacks; [`SceneError::Robot`] for SRDF text that is not a
/// well-formed SRDF.
pub fn check_scene(scene: &Scene) -> Result<(), SceneError> {
    check_options(scene).map_err(SceneError::Limit)?;
    // The holding check needs the hand's grip-force limit.
    if scene.spec.options.min_holding_margin > 0.0 {
        grasp_gen::hold::grip_limit(&scene.hand).map_err(SceneError::Hand)?;
    }
    if let Some(srdf) = &scene.srdf {
        check_srdf(&scene.robot, srdf)?;
    }
    Ok(())
}

fn check_options(scene: &Scene) -> Result<(), LimitError> {
    let spec = &scene.spec;
    check_tasks(&spec.tasks)?;
    let o = &spec.options;
    if !(o.grasp_spacing.is_finite() && o.grasp_spacing >= MIN_GRASP_SPACING) {
        return Err(out_of_range(
            "options.grasp_spacing",
            o.grasp_spacing,
            format!(">= {MIN_GRASP_SPACING} m (candidates grow as 1/spacing²: 1 mm made 184,554)"),
        ));
    }
    count("options.ik_solutions", o.ik_solutions, MAX_IK_SOLUTIONS)?;
    count(
        "options.max_grasps_tried",
        o.max_grasps_tried,
        MAX_GRASPS_TRIED,
    )?;
    count(
        "options.planner_iterations",
        o.planner_iterations,
        MAX_PLANNER_ITERATIONS,
    )?;
    let searched = o.max_grasps_tried.saturating_mul(o.planner_iterations);
    if searched > MAX_PLANNING_ITERATIONS {
        return Err(out_of_range(
            "options.max_grasps_tried × options.planner_iterations",
            format!("{} × {} = {searched}", o.max_grasps_tried, o.planner_iterations),
            format!("<= {MAX_PLANNING_ITERATIONS} (every grasp tried may search its reach and transport to the end: about 70 µs an iteration)"),
        ));
    }
    within("options.tilt_deg", o.tilt_deg, 0.0, 90.0, " deg")?;
    within("options.lift", o.lift, 0.0, MAX_MOVE, " m")?;
    within("options.margin", o.margin, 0.0, MAX_MOVE, " m")?;
    if o.max_detour.is_nan() || o.max_detour < 1.0 {
        return Err(out_of_range(
            "options.max_detour",
            o.max_detour,
            ">= 1 (a multiple of the straight tool distance), or inf to keep the first grasp that plans",
        ));
    }
    positive("options.mu", o.mu, " (finite)")?;
    non_negative("options.torsional_friction", o.torsional_friction, " m")?;
    positive("options.density", o.density, " kg/m³ (finite)")?;
    if let Some(m) = o.mass {
        positive("options.mass", m, " kg (finite)")?;
    }
    non_negative(
        "options.min_holding_margin",
        o.min_holding_margin,
        " (finite)",
    )?;
    within(
        "options.seen_tolerance",
        o.seen_tolerance,
        0.0,
        MAX_SEEN_TOLERANCE,
        " m",
    )?;
    let min = min_pregrasp(&scene.hand);
    if !(o.pregrasp.is_finite() && o.pregrasp >= min - 1e-12 && o.pregrasp <= MAX_MOVE) {
        let f = &scene.hand.finger;
        return Err(out_of_range(
            "options.pregrasp",
            o.pregrasp,
            format!(
                "{min:.3} ..= {MAX_MOVE} m: the hand `{}`'s contact band reaches {min:.3} m behind its TCP (finger depth {} m less the {:.3} m its fingertips reach beyond it); a shorter retreat starts the open fingers around the object",
                scene.hand.name,
                f.depth,
                f.length - scene.hand.palm.offset
            ),
        ));
    }
    if let Some(z) = spec.object.goal.z {
        finite("object.goal.z", z)?;
    }
    if let Some(near) = spec.object.near {
        for (c, v) in ["x", "y", "z"].iter().zip(near) {
            finite(&format!("object.near.{c}"), v)?;
        }
    }
    if let Some(r) = o.max_range {
        if r.is_nan() || r <= 0.0 {
            return Err(out_of_range("options.max_range", r, "> 0 m (may be inf)"));
        }
    }
    if let (Some(id), Some(_)) = (spec.object.id, spec.object.near) {
        return Err(out_of_range(
            "object.id",
            id,
            "not together with object.near (one choice of the object)",
        ));
    }
    if let Some(t) = &spec.table {
        finite("table.yaw", t.yaw)?;
    }
    for (i, b) in spec.obstacles.iter().enumerate() {
        finite(&format!("obstacles[{i}].yaw"), b.yaw)?;
    }
    let links: HashSet<&str> = scene.robot.links.iter().map(|l| l.name.as_str()).collect();
    let unknown = |key: String, names: &[String]| -> Result<(), LimitError> {
        match names.iter().find(|n| !links.contains(n.as_str())) {
            Some(n) => Err(LimitError::UnknownLink {
                key,
                link: n.clone(),
                robot: scene.robot.name.clone(),
            }),
            None => Ok(()),
        }
    };
    for a in &spec.robot.arms {
        if let Some(t) = &a.touch_links {
            unknown(format!("robot.arms[{}].touch_links", a.name), t)?;
        }
        if let Some(f) = &a.finger_links {
            unknown(format!("robot.arms[{}].finger_links", a.name), f)?;
        }
        if let Some(h) = &a.hand_links {
            unknown(format!("robot.arms[{}].hand_links", a.name), h)?;
        }
    }
    Ok(())
}

/// The most `[[tasks]]` a scene may name: the order of the tasks is searched
/// among their permutations ([`crate::sequence`]), 8! = 40,320 of them.
pub const MAX_TASKS: usize = 8;

/// Each `[[tasks]]` entry names its object once (one of `id`, `near`,
/// `size_rank`) with finite numbers, and there are at most [`MAX_TASKS`].
fn check_tasks(tasks: &[crate::scene::TaskSpec]) -> Result<(), LimitError> {
    if tasks.len() > MAX_TASKS {
        return Err(out_of_range(
            "tasks",
            format!("{} entries", tasks.len()),
            format!("at most {MAX_TASKS} (their orders are searched)"),
        ));
    }
    for (i, t) in tasks.iter().enumerate() {
        let given = [t.id.is_some(), t.near.is_some(), t.size_rank.is_some()];
        if given.iter().filter(|g| **g).count() != 1 {
            return Err(out_of_range(
                &format!("tasks[{i}]"),
                format!(
                    "{} of id, near, size_rank",
                    given.iter().filter(|g| **g).count()
                ),
                "exactly one of id, near, size_rank (which object the task moves)",
            ));
        }
        if let Some(near) = t.near {
            for (c, v) in ["x", "y", "z"].iter().zip(near) {
                finite(&format!("tasks[{i}].near.{c}"), v)?;
            }
        }
        for (c, v) in ["x", "y"].iter().zip(t.goal.xy) {
            finite(&format!("tasks[{i}].goal.xy.{c}"), v)?;
        }
        if let Some(z) = t.goal.z {
            finite(&format!("tasks[{i}].goal.z"), z)?;
        }
        finite(&format!("tasks[{i}].goal.yaw"), t.goal.yaw)?;
    }
    Ok(())
}

/// Checks the IK work the grasps of one arm would ask for, once the object's
/// candidates are known: `candidates × (ik_solutions +`
/// [`IK_DRAWS_BEFORE_SOLUTIONS`]`)` ≤ [`MAX_IK_WORK`].
///
/// # Errors
/// [`LimitError::TooMuchIkWork`] naming the counts, the two options and the
/// limit.
pub fn check_ik_work(
    candidates: usize,
    spacing: f64,
    ik_solutions: usize,
) -> Result<(), LimitError> {
    let work = candidates.saturating_mul(ik_solutions.saturating_add(IK_DRAWS_BEFORE_SOLUTIONS));
    if work > MAX_IK_WORK {
        return Err(LimitError::TooMuchIkWork {
            candidates,
            spacing,
            ik_solutions,
            work,
            limit: MAX_IK_WORK,
        });
    }
    Ok(())
}

/// Checks an SRDF against the robot: well-formed, and every link its
/// `disable_collisions` entries name is one of the robot's.
fn check_srdf(robot: &kinematics::RobotDescription, srdf: &str) -> Result<(), SceneError> {
    let pairs = kinematics::parse_disabled_collisions(srdf).map_err(SceneError::Robot)?;
    let links: HashSet<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    for p in &pairs {
        for l in [&p.link1, &p.link2] {
            if !links.contains(l.as_str()) {
                return Err(SceneError::Limit(LimitError::UnknownLink {
                    key: "robot.srdf".into(),
                    link: l.clone(),
                    robot: robot.name.clone(),
                }));
            }
        }
    }
    Ok(())
}

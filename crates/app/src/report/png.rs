//! The plan and a failed plan as PNG pictures: a title line, the work cell
//! and a close-up of the object each from above, the front and the side
//! (orthographic, equal aspect, axes in metres), and a legend.
//!
//! A picture is built in the world first (`draw::Picture`: layers of bodies,
//! points, paths and ticks, each with its style and legend entry), then drawn
//! in every view (`draw::render`); the plan and the failure differ only in
//! what they put in it, the bodies' points come from [`solids`].

mod draw;
mod solids;

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{Isometry3, Point3, Vector3};
use plotters::prelude::*;

use anyhow::Result;

use goalgrasp::grasp_gen::Reason;
use goalgrasp::kinematics::{Data, Model};
use goalgrasp::motion::{MotionError, Phase, TimedMotion};
use goalgrasp::pipeline::{object_name, ArmOutcome, PlanFailure};
use goalgrasp::scene::BoxSpec;
use goalgrasp::sq_fit::Superquadric;
use goalgrasp::{Pipeline, Plan};

use super::{hand_tcp, object_colour, wrap};
use draw::{bounds, render, Layer, Mark, Picture, Style, Swatch, Tick};
use solids::{box_points, geometry_points, link_points, Links};

/// The picture's width (px): three views side by side, each wide enough for
/// a robot's links and a 5 cm object to read.
pub const WIDTH: u32 = 1600;

/// Characters per line of the title before it wraps (at its largest font,
/// 18 px, 1387 px).
const TITLE_CHARS: usize = 128;

/// The most title lines a failure's reason takes in a picture.
const FAILURE_LINES: usize = 8;

/// Points of the superquadric's mesh per direction: a smooth outline.
const SQ_MESH: usize = 24;

/// How long a grasp's approach tick is (m): the hand's approach direction,
/// ending at its TCP.
const TICK: f64 = 0.05;

/// The colours the legend names (the clutter's are [`object_colour`]'s):
/// public so that a test can look for them in a picture.
pub mod palette {
    use plotters::style::RGBColor;
    /// The cloud's points.
    pub const CLOUD: RGBColor = RGBColor(185, 185, 185);
    /// The table and the obstacles.
    pub const TABLE: RGBColor = RGBColor(150, 110, 60);
    /// The fitted object at the start.
    pub const START: RGBColor = RGBColor(20, 90, 200);
    /// The fitted object at the goal.
    pub const GOAL: RGBColor = RGBColor(20, 150, 60);
    /// The robot at home.
    pub const HOME: RGBColor = RGBColor(110, 110, 110);
    /// The chosen arm at the grasp.
    pub const AT_GRASP: RGBColor = RGBColor(140, 70, 190);
    /// The chosen arm at the goal.
    pub const AT_GOAL: RGBColor = RGBColor(0, 140, 150);
    /// The hand closed at the grasp.
    pub const HAND: RGBColor = RGBColor(30, 30, 30);
    /// The path of the hand's TCP.
    pub const PATH: RGBColor = RGBColor(220, 20, 40);
    /// Text.
    pub const TEXT: RGBColor = RGBColor(20, 20, 20);
    /// Secondary text.
    pub const FAINT_TEXT: RGBColor = RGBColor(80, 80, 80);
    /// The reason a plan failed.
    pub const FAILURE: RGBColor = RGBColor(190, 0, 0);
}
use palette as colour;

/// The table and the obstacles.
fn boxes_layer<'a>(boxes: impl Iterator<Item = &'a BoxSpec>) -> Layer {
    let marks: Vec<Mark> = boxes
        .flat_map(|b| {
            let o = b.obstacle();
            let half = Vector3::new(b.size[0], b.size[1], b.size[2]) * 0.5;
            [
                Mark::Solid(box_points(&o.pose, &half)),
                Mark::Label(
                    Point3::from(o.pose.translation.vector)
                        + Vector3::new(-half.x, -half.y, half.z) * 0.9,
                    b.name.clone(),
                ),
            ]
        })
        .collect();
    Layer::new(
        Style::new(colour::TABLE, 0.12, 1),
        marks,
        Swatch::Body,
        "table, obstacles (scene boxes)",
    )
}

/// The cloud, every third point (enough to see the table and the objects,
/// light enough to see through).
fn cloud_layer(cloud: &[Point3<f64>]) -> Layer {
    Layer {
        frames: false,
        ..Layer::new(
            Style::new(colour::CLOUD, 0.5, 0),
            vec![Mark::Dots(cloud.iter().step_by(3).copied().collect(), 1)],
            Swatch::Dot,
            "cloud",
        )
    }
}

/// An object of the cloud that is not the one grasped: its points (or hull)
/// in its colour, with its name.
fn clutter_layer(id: usize, points: &[Point3<f64>], solid: bool) -> Layer {
    let c = object_colour(id);
    let centre = goalgrasp::sq_fit::cloud::centroid(points);
    let top = points.iter().map(|p| p.z).fold(centre.z, f64::max);
    let body = if solid {
        Mark::Solid(points.to_vec())
    } else {
        Mark::Dots(points.to_vec(), 1)
    };
    // a hull lightly filled, points opaque (they are one pixel each)
    let fill = if solid { 0.35 } else { 1.0 };
    Layer::new(
        Style::new(c, fill, 1),
        vec![
            body,
            Mark::Label(Point3::new(centre.x, centre.y, top), object_name(id)),
        ],
        if solid { Swatch::Body } else { Swatch::Dot },
        object_name(id),
    )
}

/// The object's fitted superquadric at its start and at its goal.
fn object_layers(sq: &Superquadric, start: Isometry3<f64>, goal: Isometry3<f64>) -> [Layer; 2] {
    let at = |pose: Isometry3<f64>, style: Style, end: &str| {
        let pts = Superquadric { pose, ..*sq }.mesh(SQ_MESH).vertices;
        let top = pts.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
        let c = pose.translation.vector;
        Layer::new(
            style,
            vec![
                Mark::Solid(pts),
                Mark::Label(
                    Point3::new(c.x + 0.02, c.y + 0.02, top + 0.02),
                    end.to_string(),
                ),
            ],
            Swatch::Body,
            format!("object at the {end}"),
        )
    };
    [
        at(start, Style::new(colour::START, 0.45, 2), "start"),
        at(goal, Style::new(colour::GOAL, 0.35, 2), "goal"),
    ]
}

/// The arm's links at `q`, one body each.
fn arm_marks(model: &Model, d: &mut Data, q: &[f64], which: Links) -> Vec<Mark> {
    link_points(model, d, q, which)
        .into_iter()
        .map(Mark::Solid)
        .collect()
}

/// The robot: its fixed links (the body and the other arms at their home)
/// once, the chosen arm at each `(q, style, label)`. Outlines with a light
/// fill, so that the object and the path stay visible through it.
fn robot_layers(model: &Model, poses: &[(&[f64], Style, String)]) -> Vec<Layer> {
    let mut d = model.data();
    let mut out = Vec::new();
    if let Some((q, _, _)) = poses.first() {
        out.push(Layer::unlisted(
            Style::new(colour::HOME, 0.08, 1),
            arm_marks(model, &mut d, q, Links::Fixed),
        ));
    }
    for (q, style, label) in poses {
        out.push(Layer::new(
            *style,
            arm_marks(model, &mut d, q, Links::Moving),
            Swatch::Body,
            label.clone(),
        ));
    }
    out
}

/// A grasp's approach tick at the TCP pose `tcp` (world): from [`TICK`] behind
/// the TCP along its approach axis (z) to the TCP.
fn tick(tcp: &Isometry3<f64>) -> Tick {
    let tip = Point3::from(tcp.translation.vector);
    (tip - tcp.rotation * Vector3::z() * TICK, tip)
}

/// The path of the hand's TCP over the plan's whole timed motion (its
/// trajectory's samples), in runs: the hand empty (thin, with rings where it
/// grasps and where it lets go) and carrying the object (thick).
fn tcp_layers(pipeline: &Pipeline, plan: &Plan) -> [Layer; 2] {
    let (mut empty, held) = plan
        .paths()
        .map(|p| tcp_runs(pipeline, plan.chosen, &p.trajectory))
        .unwrap_or_default();
    if let Some(p) = plan.paths() {
        let ends: Vec<&[f64]> = p
            .reach
            .last()
            .iter()
            .chain(&p.transport.last())
            .map(|q| q.as_slice())
            .collect();
        empty.extend(
            hand_tcp(pipeline, plan.chosen, &ends)
                .into_iter()
                .map(Mark::Ring),
        );
    }
    [
        Layer::new(
            Style::new(colour::PATH, 1.0, 2),
            empty,
            Swatch::Line,
            "hand TCP, hand empty: reach, approach, retreat (rings: grasp, goal)",
        ),
        Layer::new(
            Style::new(colour::PATH, 1.0, 4),
            held,
            Swatch::Line,
            "hand TCP carrying the object: lift, transport, lower",
        ),
    ]
}

/// The path of arm `arm`'s TCP over `motion`'s samples in runs: the hand
/// empty and the hand carrying the object (lift, transport, lower).
fn tcp_runs(pipeline: &Pipeline, arm: usize, motion: &TimedMotion) -> (Vec<Mark>, Vec<Mark>) {
    let s = motion.samples();
    let qs: Vec<&[f64]> = s.q.chunks(s.dof.max(1)).collect();
    let tcp = hand_tcp(pipeline, arm, &qs);
    let carrying: Vec<bool> = if tcp.len() == s.phase.len() {
        s.phase
            .iter()
            .map(|&i| {
                motion.phases.get(i).is_some_and(|ph| {
                    matches!(ph.phase, Phase::Lift | Phase::Transport | Phase::Lower)
                })
            })
            .collect()
    } else {
        vec![false; tcp.len()]
    };
    let (mut empty, mut held) = (Vec::new(), Vec::new());
    let mut k = 0;
    while k < tcp.len() {
        let mut end = k;
        while end + 1 < tcp.len() && carrying[end + 1] == carrying[k] {
            end += 1;
        }
        // each run ends where the next begins
        let run = tcp[k..(end + 2).min(tcp.len())].to_vec();
        if carrying[k] { &mut held } else { &mut empty }.push(Mark::Path(run));
        k = end + 1;
    }
    (empty, held)
}

/// The hand closed at `width` with its TCP at `tcp` (world): its palm and fingers.
fn hand_layer(
    hand: &goalgrasp::grasp_gen::Hand,
    tcp: &Isometry3<f64>,
    width: f64,
    label: String,
) -> Layer {
    let parts: Vec<Mark> = hand
        .geometry(width)
        .iter()
        .map(|(pose, geom)| Mark::Solid(geometry_points(geom, &(tcp * pose))))
        .collect();
    Layer::new(
        Style::new(colour::HAND, 0.22, 1),
        parts,
        Swatch::Body,
        label,
    )
}

/// The taker's path colour in a handover picture (the giver's is [`colour::PATH`]).
const TAKER_PATH: RGBColor = RGBColor(240, 140, 0);

/// Draws a handover as [`write_png`] draws a plan: the robot at home, the
/// giver at its grasp and at the handover, the taker at the handover and at
/// the goal, the object at the start, the handover pose and the goal, both
/// hands closed on it at the handover, and both TCP paths (the giver's red,
/// the taker's orange; thick while carrying).
///
/// # Errors
/// If drawing or writing fails.
pub fn write_handover_png(
    path: &Path,
    pipeline: &Pipeline,
    h: &goalgrasp::HandoverPlanned,
) -> Result<()> {
    let scene = pipeline.scene();
    let ho = &h.handover;
    let hand = &scene.hand;
    let o = &h.object;
    let (giver, taker) = (&scene.arms[ho.giver], &scene.arms[ho.taker]);
    let mut layers = vec![boxes_layer(o.table.iter().chain(&scene.spec.obstacles))];
    layers.push(cloud_layer(&o.cloud));
    for (c, &id) in o.clutter.iter().zip(&o.clutter_ids) {
        layers.push(clutter_layer(id, c, true));
    }
    let (gn, tn) = (&giver.name, &taker.name);
    let mut poses: Vec<(&[f64], Style, String)> = vec![(
        &giver.home,
        Style::new(colour::HOME, 0.08, 1),
        "robot at home".to_string(),
    )];
    let gm = &ho.giver_motion;
    if let Some(q) = gm.reach.last() {
        poses.push((
            q,
            Style::new(colour::AT_GRASP, 0.06, 1),
            format!("giver `{gn}` at its grasp"),
        ));
    }
    if let Some(q) = gm.transport.last() {
        poses.push((
            q,
            Style::new(colour::AT_GRASP, 0.12, 1),
            format!("giver `{gn}` at the handover"),
        ));
    }
    layers.extend(robot_layers(&giver.model, &poses));
    let tm = &ho.taker_motion;
    let mut taker_poses: Vec<(&[f64], Style, String)> = Vec::new();
    if let Some(q) = tm.reach.last() {
        taker_poses.push((
            q,
            Style::new(colour::AT_GOAL, 0.12, 1),
            format!("taker `{tn}` at the handover"),
        ));
    }
    if let Some(q) = tm.transport.last() {
        taker_poses.push((
            q,
            Style::new(colour::AT_GOAL, 0.06, 1),
            format!("taker `{tn}` at the goal"),
        ));
    }
    // the taker's chain: its moving links only (the body is drawn with the giver's)
    let mut d = taker.model.data();
    for (q, style, label) in &taker_poses {
        layers.push(Layer::new(
            *style,
            arm_marks(&taker.model, &mut d, q, Links::Moving),
            Swatch::Body,
            label.clone(),
        ));
    }
    let sq = &o.superquadric;
    layers.extend(object_layers(sq, o.start, o.goal));
    let pts = Superquadric {
        pose: ho.pose,
        ..*sq
    }
    .mesh(SQ_MESH)
    .vertices;
    layers.push(Layer::new(
        Style::new(TAKER_PATH, 0.35, 2),
        vec![Mark::Solid(pts)],
        Swatch::Body,
        "object at the handover",
    ));
    let mut close: Vec<Point3<f64>> = Vec::new();
    for l in &layers[layers.len() - 3..] {
        close.extend(l.points().copied());
    }
    for (g, who) in [(&ho.give.1, "giver"), (&ho.take.1, "taker")] {
        let tcp = ho.pose * g.object_to_tcp;
        let layer = hand_layer(
            hand,
            &tcp,
            g.width,
            format!(
                "{who}'s hand closed at the handover ({:.1} cm)",
                g.width * 100.0
            ),
        );
        close.extend(layer.points().copied());
        layers.push(layer);
    }
    for (m, colour_of) in ho.motions.iter().map(|m| {
        (
            m,
            if m.arm == ho.giver {
                colour::PATH
            } else {
                TAKER_PATH
            },
        )
    }) {
        let who = if m.arm == ho.giver {
            format!("giver `{gn}`")
        } else {
            format!("taker `{tn}`")
        };
        let (empty, held) = tcp_runs(pipeline, m.arm, &m.motion);
        layers.push(Layer::new(
            Style::new(colour_of, 1.0, 2),
            empty,
            Swatch::Line,
            format!("{who}'s TCP, hand empty"),
        ));
        layers.push(Layer::new(
            Style::new(colour_of, 1.0, 4),
            held,
            Swatch::Line,
            format!("{who}'s TCP carrying the object"),
        ));
    }
    let cell = bounds(layers.iter().filter(|l| l.frames).flat_map(Layer::points))
        .unwrap_or((Vector3::repeat(-1.0), Vector3::repeat(1.0)));
    let t = h.timings;
    let hp = ho.pose.translation;
    let title = vec![
        (
            format!(
                "handover: `{gn}` picks (grasp rank {}, m_g {:.4} at the handover), `{tn}` takes it at ({:.2}, {:.2}, {:.2}) and places it (rank {}, m_g {:.4} at the goal)",
                ho.give.0, ho.give.1.m_g_goal, hp.x, hp.y, hp.z, ho.take.0, ho.take.1.m_g_goal
            ),
            colour::TEXT,
        ),
        (
            format!(
                "motion {:.2} s, the arms in turn; planning took {:.2} s (fit {:.2} s, grasps {:.2} s, single arms and handover {:.2} s)",
                ho.duration(),
                t.total.as_secs_f64(),
                t.fit.as_secs_f64(),
                t.grasps.as_secs_f64(),
                t.planning.as_secs_f64()
            ),
            colour::TEXT,
        ),
        (
            fit_line(sq, o.fit.residual, o.fit.points_used, &hand.name),
            colour::FAINT_TEXT,
        ),
    ];
    render(
        path,
        &Picture {
            title,
            layers,
            cell,
            close: bounds(close.iter()),
        },
    )
}

/// Draws the plan: the title line (the arm, the grasp's rank and m_g, the
/// motion's and the planning's times, the fit), then the work cell and a
/// close-up of the object, each seen from the top, the front and the side on
/// one scale with axes in metres, and a legend. The views hold the cloud
/// (grey), the table and obstacles, the clutter in its objects' colours with
/// their names, the robot's collision shapes (its body and the other arms at
/// their home, the chosen arm at home, at the grasp and at the goal: outlined,
/// lightly filled), the fitted superquadric at the start (blue) and the goal
/// (green), the hand closed at the grasp (its palm and fingers), and the path
/// of the hand's TCP over the whole timed motion (red: thin with the hand
/// empty, thick carrying the object; rings at the grasp and the goal).
/// [`WIDTH`] px wide.
///
/// # Errors
/// If drawing or writing fails.
pub fn write_png(path: &Path, pipeline: &Pipeline, plan: &Plan) -> Result<()> {
    let scene = pipeline.scene();
    let arm = &scene.arms[plan.chosen];
    let hand = &scene.hand;
    let o = &plan.object;
    let mut layers = vec![boxes_layer(o.table.iter().chain(&scene.spec.obstacles))];
    layers.push(cloud_layer(&o.cloud));
    for (c, &id) in o.clutter.iter().zip(&o.clutter_ids) {
        layers.push(clutter_layer(id, c, true));
    }
    let grasp = plan.grasp();
    let paths = plan.paths();
    let name = &arm.name;
    let mut poses: Vec<(&[f64], Style, String)> = vec![(
        &arm.home,
        Style::new(colour::HOME, 0.08, 1),
        format!("robot at home (arm `{name}` and the others)"),
    )];
    if let Some(p) = paths {
        if let Some(q) = p.reach.last() {
            poses.push((
                q,
                Style::new(colour::AT_GRASP, 0.06, 1),
                format!("arm `{name}` at the grasp"),
            ));
        }
        if let Some(q) = p.transport.last() {
            poses.push((
                q,
                Style::new(colour::AT_GOAL, 0.06, 1),
                format!("arm `{name}` at the goal"),
            ));
        }
    }
    layers.extend(robot_layers(&arm.model, &poses));
    let sq = &o.superquadric;
    layers.extend(object_layers(sq, o.start, o.goal));
    let mut close: Vec<Point3<f64>> = Vec::new();
    for l in &layers[layers.len() - 2..] {
        close.extend(l.points().copied());
    }
    if let Some((_, g)) = grasp {
        let tcp = o.start * g.object_to_tcp;
        let hand_layer = hand_layer(
            hand,
            &tcp,
            g.width,
            format!(
                "hand `{}` closed at the grasp ({:.1} cm)",
                hand.name,
                g.width * 100.0
            ),
        );
        close.extend(hand_layer.points().copied());
        layers.push(hand_layer);
    }
    layers.extend(tcp_layers(pipeline, plan));
    let cell = bounds(layers.iter().filter(|l| l.frames).flat_map(Layer::points))
        .unwrap_or((Vector3::repeat(-1.0), Vector3::repeat(1.0)));
    let t = plan.timings;
    let outcome = plan.outcome();
    let mut title = vec![];
    if let Some((rank, g)) = grasp {
        title.push((
            format!(
                "plan: arm `{name}`, grasp rank {rank} of {} kept ({} candidates), m_g at the goal {:.4} (start {:.4})",
                outcome.grasps.len(),
                outcome.grasps.candidates,
                g.m_g_goal,
                g.m_g_start
            ),
            colour::TEXT,
        ));
    }
    if let Some(p) = paths {
        title.push((
            format!(
                "motion {:.2} s ({} phases, {} path steps); planning took {:.2} s (fit {:.2} s, grasps {:.2} s, search {:.2} s)",
                p.trajectory.duration(),
                p.trajectory.phases.len(),
                p.steps,
                t.total.as_secs_f64(),
                t.fit.as_secs_f64(),
                t.grasps.as_secs_f64(),
                t.planning.as_secs_f64()
            ),
            colour::TEXT,
        ));
    }
    title.push((
        fit_line(sq, o.fit.residual, o.fit.points_used, &hand.name),
        colour::FAINT_TEXT,
    ));
    render(
        path,
        &Picture {
            title,
            layers,
            cell,
            close: bounds(close.iter()),
        },
    )
}

/// A task's object (`sq`'s shape) at its start, solid, and at its goal,
/// faint, in object `id`'s colour, labelled with its name and listed as
/// `what` in the legend.
fn task_object_layers(
    sq: &Superquadric,
    id: usize,
    start: Isometry3<f64>,
    goal: Isometry3<f64>,
    what: &str,
) -> [Layer; 2] {
    let name = object_name(id);
    [(start, 0.45, "start"), (goal, 0.2, "goal")].map(|(pose, alpha, end)| {
        let pts = Superquadric { pose, ..*sq }.mesh(SQ_MESH).vertices;
        let top = pts.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
        let at = pose.translation.vector;
        Layer::new(
            Style::new(object_colour(id), alpha, 2),
            vec![
                Mark::Solid(pts),
                Mark::Label(
                    Point3::new(at.x + 0.02, at.y + 0.02, top + 0.02),
                    format!("{name} {end}"),
                ),
            ],
            Swatch::Body,
            format!("{what} at the {end}"),
        )
    })
}

/// Draws a sequence of tasks as [`write_png`] draws one plan: the robot at
/// home and each step's arm at its grasp, every object (the moved ones at
/// their start, solid, and at their goal, faint, in their colours and named
/// with their task), the objects left standing, and each step's TCP path in
/// its object's colour (thin with the hand empty, thick carrying).
///
/// # Errors
/// If drawing or writing fails, or the sequence has no step.
pub fn write_sequence_png(
    path: &Path,
    pipeline: &Pipeline,
    s: &goalgrasp::sequence::SequencePlan,
) -> Result<()> {
    let scene = pipeline.scene();
    let Some(first) = s.steps.first() else {
        anyhow::bail!("output: a sequence without steps has nothing to draw");
    };
    let o = &first.plan.object;
    let mut layers = vec![boxes_layer(o.table.iter().chain(&scene.spec.obstacles))];
    layers.push(cloud_layer(&o.cloud));
    for st in s.objects.iter().filter(|x| x.task.is_none()) {
        layers.push(clutter_layer(st.id, &st.hull, true));
    }
    let arm0 = &scene.arms[first.plan.chosen];
    layers.extend(robot_layers(
        &arm0.model,
        &[(
            &arm0.home,
            Style::new(colour::HOME, 0.08, 1),
            "robot at home".to_string(),
        )],
    ));
    for (k, st) in s.steps.iter().enumerate() {
        let arm = &scene.arms[st.plan.chosen];
        if let Some(q) = st.plan.paths().and_then(|p| p.reach.last()) {
            let mut d = arm.model.data();
            layers.push(Layer::new(
                Style::new(colour::AT_GRASP, 0.05, 1),
                arm_marks(&arm.model, &mut d, q, Links::Moving),
                Swatch::Body,
                format!("step {}: arm `{}` at its grasp", k + 1, arm.name),
            ));
        }
    }
    let mut close: Vec<Point3<f64>> = Vec::new();
    for (k, st) in s.steps.iter().enumerate() {
        let ob = &st.plan.object;
        let c = object_colour(ob.id);
        let name = object_name(ob.id);
        let what = format!("{name} (tasks[{}], step {})", st.task, k + 1);
        for layer in task_object_layers(&ob.superquadric, ob.id, ob.start, ob.goal, &what) {
            close.extend(layer.points().copied());
            layers.push(layer);
        }
        if let Some(p) = st.plan.paths() {
            let (empty, held) = tcp_runs(pipeline, st.plan.chosen, &p.trajectory);
            layers.push(Layer::new(
                Style::new(c, 1.0, 2),
                empty,
                Swatch::Line,
                format!("step {}: TCP, hand empty", k + 1),
            ));
            layers.push(Layer::new(
                Style::new(c, 1.0, 4),
                held,
                Swatch::Line,
                format!("step {}: TCP carrying {name}", k + 1),
            ));
        }
    }
    let cell = bounds(layers.iter().filter(|l| l.frames).flat_map(Layer::points))
        .unwrap_or((Vector3::repeat(-1.0), Vector3::repeat(1.0)));
    let t = s.timings;
    let motion: f64 = s
        .steps
        .iter()
        .filter_map(|st| st.plan.paths())
        .map(|p| p.trajectory.duration())
        .sum();
    let mut title = vec![
        (
            format!(
                "sequence: tasks in the order {:?} ({}), {} steps, each from home back to home",
                s.order,
                s.choice.name(),
                s.steps.len()
            ),
            colour::TEXT,
        ),
        (
            format!(
                "motion {motion:.2} s, the steps in turn; planning took {:.2} s (fits {:.2} s, first grasps and order {:.2} s, steps {:.2} s)",
                t.total.as_secs_f64(),
                t.fit.as_secs_f64(),
                t.ordering.as_secs_f64(),
                t.planning.as_secs_f64()
            ),
            colour::TEXT,
        ),
    ];
    for (k, st) in s.steps.iter().enumerate() {
        if let Some((rank, g)) = st.plan.grasp() {
            title.push((
                format!(
                    "step {}: tasks[{}] moves {} with arm `{}`, grasp rank {rank}, m_g at the goal {:.4}",
                    k + 1,
                    st.task,
                    object_name(st.plan.object.id),
                    scene.arms[st.plan.chosen].name,
                    g.m_g_goal
                ),
                colour::FAINT_TEXT,
            ));
        }
    }
    render(
        path,
        &Picture {
            title,
            layers,
            cell,
            close: bounds(close.iter()),
        },
    )
}

/// Draws what a sequence that did not plan saw: the cloud, the table and
/// obstacles, the robot at home, every object (the tasks' at their start,
/// solid, and at their goal, faint, in their colours), and `reason` in the
/// title.
///
/// # Errors
/// If drawing or writing fails.
pub fn write_sequence_failure_png(
    path: &Path,
    pipeline: &Pipeline,
    seen: &goalgrasp::sequence::SequenceSeen,
    reason: &str,
) -> Result<()> {
    let scene = pipeline.scene();
    let mut layers = vec![boxes_layer(seen.table.iter().chain(&scene.spec.obstacles))];
    layers.push(cloud_layer(&seen.cloud));
    if let Some(arm) = scene.arms.first() {
        layers.extend(robot_layers(
            &arm.model,
            &[(
                &arm.home,
                Style::new(colour::HOME, 0.08, 1),
                "robot at home".to_string(),
            )],
        ));
    }
    let mut close: Vec<Point3<f64>> = Vec::new();
    for o in &seen.objects {
        let (Some(t), Some(sq)) = (o.task, o.superquadric) else {
            layers.push(clutter_layer(o.id, &o.hull, true));
            continue;
        };
        let what = format!("{} (tasks[{t}])", object_name(o.id));
        for layer in task_object_layers(&sq, o.id, sq.pose, seen.goals[t], &what) {
            close.extend(layer.points().copied());
            layers.push(layer);
        }
    }
    let cell = bounds(layers.iter().filter(|l| l.frames).flat_map(Layer::points))
        .unwrap_or((Vector3::repeat(-1.0), Vector3::repeat(1.0)));
    let mut title = vec![(
        format!(
            "sequence: no plan for the {} tasks",
            seen.task_objects.len()
        ),
        colour::FAILURE,
    )];
    // every order's failure can run long: the first lines, the rest is the error's
    let lines = wrap(reason, TITLE_CHARS);
    let shown = lines.len().min(FAILURE_LINES);
    title.extend(lines[..shown].iter().map(|l| (l.clone(), colour::FAILURE)));
    if lines.len() > shown {
        title.push((
            format!("… {} more lines: see the error", lines.len() - shown),
            colour::FAINT_TEXT,
        ));
    }
    render(
        path,
        &Picture {
            title,
            layers,
            cell,
            close: bounds(close.iter()),
        },
    )
}

/// The fitted object and the hand in words.
fn fit_line(sq: &Superquadric, residual: f64, points: usize, hand: &str) -> String {
    format!(
        "object: superquadric semi-axes {:.3} x {:.3} x {:.3} m, epsilon {:.2}, {:.2}, residual {:.1} mm over {points} points; hand `{hand}`",
        sq.scale.x,
        sq.scale.y,
        sq.scale.z,
        sq.epsilon[0],
        sq.epsilon[1],
        residual * 1e3,
    )
}

/// What became of a candidate, as far as the arm that got furthest with it
/// went: rejected by a check (in the order the checks run), kept and tried by
/// the planner, or kept and not tried.
#[derive(Clone, Copy, Debug)]
enum Fate<'a> {
    Rejected(Reason),
    Failed(&'a MotionError),
    Untried,
}

impl Fate<'_> {
    /// Order of how far a candidate got.
    fn depth(&self) -> usize {
        match self {
            Fate::Rejected(r) => Reason::ALL.iter().position(|x| x == r).unwrap_or(0),
            Fate::Untried => Reason::ALL.len(),
            Fate::Failed(_) => Reason::ALL.len() + 1,
        }
    }

    /// Whether it failed at the goal (drawn there) rather than at the start.
    fn at_goal(&self) -> bool {
        match self {
            Fate::Rejected(r) => matches!(
                r,
                Reason::HandCollisionGoal
                    | Reason::NoIkGoal
                    | Reason::NoLoweringGoal
                    | Reason::NoRetreatGoal
            ),
            Fate::Failed(e) => matches!(
                e,
                MotionError::Transport(_)
                    | MotionError::Moves(goalgrasp::grasp_gen::moves::MoveError::NoLowering { .. })
                    | MotionError::Moves(goalgrasp::grasp_gen::moves::MoveError::NoRetreat { .. })
            ),
            Fate::Untried => false,
        }
    }

    /// The name the legend gives it (the reason's or the failure's key).
    fn key(&self) -> &'static str {
        match self {
            Fate::Rejected(r) => r.key(),
            Fate::Failed(e) => e.key(),
            Fate::Untried => "kept, not tried",
        }
    }

    /// Its colour: the hand's own checks warm, the arm's at the goal blue to
    /// violet, at the start green, the moves and the planner's dark.
    fn colour(&self) -> RGBColor {
        match self {
            Fate::Rejected(r) => super::reason_colour(*r),
            Fate::Failed(e) => match e {
                MotionError::Reach(_) => RGBColor(200, 0, 0),
                MotionError::Transport(_) => RGBColor(130, 0, 0),
                MotionError::Timing(_) => RGBColor(90, 90, 0),
                _ => RGBColor(60, 60, 60),
            },
            Fate::Untried => RGBColor(0, 110, 0),
        }
    }
}

/// Every candidate the arms saw, by index: its TCP in the object frame and its
/// fate with the arm that got furthest.
fn fates<'a>(arms: &'a [ArmOutcome]) -> BTreeMap<usize, (Isometry3<f64>, Fate<'a>)> {
    let mut out: BTreeMap<usize, (Isometry3<f64>, Fate<'a>)> = BTreeMap::new();
    let mut put = |index: usize, pose: Isometry3<f64>, fate: Fate<'a>| {
        let e = out.entry(index).or_insert((pose, fate));
        if fate.depth() > e.1.depth() {
            e.1 = fate;
        }
    };
    for a in arms {
        for r in &a.grasps.rejects {
            put(r.index, r.object_to_tcp, Fate::Rejected(r.reason));
        }
        for (rank, g) in a.grasps.grasps.iter().enumerate() {
            let fate = a
                .failures
                .iter()
                .find(|f| f.rank == rank)
                .map_or(Fate::Untried, |f| Fate::Failed(&f.error));
            put(g.index, g.object_to_tcp, fate);
        }
    }
    out
}

/// Draws what a failed plan saw and tried, under the reason: the work cell and
/// a close-up of what the cloud holds, seen from the top, the front and the
/// side on one scale with axes in metres, and a legend. The views hold the
/// cloud (grey), every object of the cloud in its colour with its name, the
/// table and obstacles, the robot's collision shapes at home, the fitted
/// superquadric at the start (blue) and the goal (green) if the fit was made,
/// and every grasp candidate as its approach tick coloured by its fate with
/// the arm that got furthest: the first check it failed ([`Reason`]'s keys;
/// those of the goal drawn at the goal), the planner's failure
/// ([`MotionError::key`]), or kept and not tried. [`WIDTH`] px wide.
///
/// # Errors
/// If drawing or writing fails.
pub fn write_failure_png(
    path: &Path,
    pipeline: &Pipeline,
    cloud: &[Point3<f64>],
    f: &PlanFailure,
) -> Result<()> {
    let scene = pipeline.scene();
    let table = f
        .object
        .as_ref()
        .and_then(|o| o.table.as_ref())
        .or(scene.spec.table.as_ref());
    let mut layers = vec![boxes_layer(table.into_iter().chain(&scene.spec.obstacles))];
    layers.push(cloud_layer(cloud));
    // (id, points) of every object of the cloud
    let objects: Vec<(usize, &[Point3<f64>])> = f
        .survey
        .iter()
        .flat_map(|sv| {
            sv.objects
                .iter()
                .zip(&sv.segmentation.clusters)
                .map(|(o, c)| (o.id, c.as_slice()))
        })
        .collect();
    for (id, pts) in &objects {
        layers.push(clutter_layer(*id, pts, false));
    }
    if let Some(arm) = scene.arms.first() {
        let home = Style::new(colour::HOME, 0.08, 1);
        let mut robot = robot_layers(
            &arm.model,
            &[(&arm.home, home, "robot at home".to_string())],
        );
        // a failed plan moves no arm: all of it is at home, in one entry
        for l in &mut robot {
            l.legend = None;
        }
        if let Some(first) = robot.first_mut() {
            first.legend = Some((Swatch::Body, "robot at home (every arm)".to_string()));
        }
        layers.extend(robot);
    }
    let mut close: Vec<Point3<f64>> = objects
        .iter()
        .flat_map(|(_, p)| p.iter().copied())
        .collect();
    let mut title: Vec<(String, RGBColor)> = wrap(&format!("no plan: {}", f.error), TITLE_CHARS)
        .into_iter()
        .map(|l| (l, colour::FAILURE))
        .collect();
    if let Some(o) = &f.object {
        let sq = &o.superquadric;
        layers.extend(object_layers(sq, o.start, o.goal));
        for l in &layers[layers.len() - 2..] {
            close.extend(l.points().copied());
        }
        let fates = fates(&f.arms);
        // one layer per fate, the commonest first so the rare ones show on top
        let mut groups: BTreeMap<(usize, &'static str), (Fate<'_>, Vec<Tick>)> = BTreeMap::new();
        for (pose, fate) in fates.values() {
            let object = if fate.at_goal() { o.goal } else { o.start };
            groups
                .entry((fate.depth(), fate.key()))
                .or_insert((*fate, Vec::new()))
                .1
                .push(tick(&(object * pose)));
        }
        let mut groups: Vec<_> = groups.into_values().collect();
        groups.sort_by_key(|(_, t)| std::cmp::Reverse(t.len()));
        for (fate, ticks) in groups {
            let place = if fate.at_goal() {
                "at the goal"
            } else {
                "at the start"
            };
            let label = format!("{} {} ({place})", fate.key(), ticks.len());
            close.extend(ticks.iter().flat_map(|(a, b)| [*a, *b]));
            layers.push(Layer::new(
                Style::new(fate.colour(), 1.0, 1),
                vec![Mark::Ticks(ticks)],
                Swatch::Line,
                label,
            ));
        }
        let what = if f.arms.is_empty() {
            "no grasp candidates were evaluated: the plan failed before".to_string()
        } else {
            format!(
                "candidates: each grasp's approach tick, coloured by the first check it failed with the arm that got furthest ({} arms)",
                f.arms.len()
            )
        };
        title.push((what, colour::TEXT));
        title.push((
            fit_line(sq, o.fit.residual, o.fit.points_used, &scene.hand.name),
            colour::FAINT_TEXT,
        ));
    } else {
        title.push((
            "no object was fitted: the cloud's objects by id, the robot at home".to_string(),
            colour::TEXT,
        ));
    }
    let cell = bounds(layers.iter().filter(|l| l.frames).flat_map(Layer::points))
        .or_else(|| bounds(cloud.iter()))
        .unwrap_or((Vector3::repeat(-1.0), Vector3::repeat(1.0)));
    render(
        path,
        &Picture {
            title,
            layers,
            cell,
            close: bounds(close.iter()),
        },
    )
}

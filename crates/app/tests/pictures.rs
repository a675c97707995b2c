//! The pictures a plan and a failed plan draw (issue 21): the real CLI on the
//! demo scene and recording, the PNGs decoded and looked at — their width, the
//! robot's, the object's and the path's colours, the title's and the legend's
//! text, and that a failure's picture is another picture — and the tool path
//! of the three-finger hand, whose TCP is not the chain's tool frame.

use std::path::{Path, PathBuf};
use std::process::Command;

use goalgrasp_app::report::{hand_tcp, object_colour, palette, PNG_WIDTH};
use image::RgbImage;
use plotters::style::RGBColor;

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("pictures-{tag}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `goalgrasp plan` on `scene` and the demo recording with `--png out`;
/// its exit status and stderr.
fn plan_png(scene: &Path, out: &Path) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(["plan", "--scene"])
        .arg(scene)
        .arg("--cloud")
        .arg(repo("assets/scenes/demo.mcap"))
        .arg("--png")
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The demo scene with `edit` applied, written into `dir`.
fn demo_with(dir: &Path, name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let text = std::fs::read_to_string(repo("assets/scenes/demo.toml")).unwrap();
    let edited = edit(&text);
    assert_ne!(edited, text, "the edit changed nothing");
    let p = dir.join(name);
    std::fs::write(&p, edited).unwrap();
    p
}

fn decode(path: &Path) -> RgbImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8()
}

/// Pixels of exactly colour `c` (outlines, lines and the cores of glyphs are
/// drawn opaque).
fn count(img: &RgbImage, c: RGBColor) -> usize {
    img.pixels().filter(|p| p.0 == [c.0, c.1, c.2]).count()
}

/// Dark pixels (text) in rows `rows`.
fn dark_in(img: &RgbImage, rows: std::ops::Range<u32>) -> usize {
    rows.flat_map(|y| (0..img.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&v| v < 100))
        .count()
}

/// Share of the pixels of the two pictures' common part that differ.
fn differing_share(a: &RgbImage, b: &RgbImage) -> f64 {
    let (w, h) = (a.width().min(b.width()), a.height().min(b.height()));
    let n = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| a.get_pixel(x, y) != b.get_pixel(x, y))
        .count();
    n as f64 / (w as f64 * h as f64)
}

#[test]
fn the_plan_and_a_failed_plan_draw_the_robot_the_object_the_path_and_say_what_they_show() {
    let d = tmpdir("plan");
    let ok = d.join("plan.png");
    let (success, err) = plan_png(&repo("assets/scenes/demo.toml"), &ok);
    assert!(success, "{err}");
    let plan = decode(&ok);
    assert_eq!(plan.width(), PNG_WIDTH);
    // two rows of three views (work cell, close-up) under the title, over the legend
    assert!(plan.height() > 2 * 500, "{}", plan.height());
    // the robot at home, the chosen arm at the grasp and at the goal, the hand,
    // the object at both ends and the TCP path are all in it
    for (what, c, least) in [
        ("robot at home", palette::HOME, 2000),
        ("arm at the grasp", palette::AT_GRASP, 1000),
        ("arm at the goal", palette::AT_GOAL, 1000),
        ("hand at the grasp", palette::HAND, 200),
        ("object at the start", palette::START, 500),
        ("object at the goal", palette::GOAL, 500),
        ("tool path", palette::PATH, 500),
        ("table", palette::TABLE, 500),
        ("the clutter object1", object_colour(1), 100),
    ] {
        let n = count(&plan, c);
        assert!(
            n >= least,
            "{what}: {n} pixels of {c:?}, expected {least} at least"
        );
    }
    // the title (three lines) and the legend are text
    assert!(
        dark_in(&plan, 0..90) > 3000,
        "title: {}",
        dark_in(&plan, 0..90)
    );
    let h = plan.height();
    // the legend's last rows, under the panels' axes, and its swatch of the object
    let legend = dark_in(&plan, h - 70..h);
    assert!(legend > 1500, "legend: {legend}");
    let start = [palette::START.0, palette::START.1, palette::START.2];
    let swatch = (h - 110..h)
        .flat_map(|y| (0..plan.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| plan.get_pixel(x, y).0 == start)
        .count();
    assert!(swatch >= 60, "the legend's object swatch: {swatch} pixels");
    // nothing but the failure's reason is red text
    assert_eq!(count(&plan, palette::FAILURE), 0);

    // a goal no arm can reach: the robot at home only, every candidate rejected
    let far = demo_with(&d, "far.toml", |t| {
        t.replace(
            "goal = { xy = [0.6, -0.1], yaw = 0.6 }",
            "goal = { xy = [3.0, 0.0], yaw = 0.0 }",
        )
    });
    let failed = d.join("far.png");
    let (success, err) = plan_png(&far, &failed);
    assert!(
        !success && err.contains("no grasp could be planned"),
        "{err}"
    );
    let fail = decode(&failed);
    assert_eq!(fail.width(), PNG_WIDTH);
    assert!(
        count(&fail, palette::FAILURE) > 500,
        "the reason is not drawn"
    );
    assert!(count(&fail, palette::HOME) > 2000, "the robot is not drawn");
    assert!(count(&fail, palette::START) > 300 && count(&fail, palette::GOAL) > 300);
    // no arm moved, and no path
    for c in [palette::AT_GRASP, palette::AT_GOAL, palette::PATH] {
        assert_eq!(count(&fail, c), 0, "{c:?} in a failed plan's picture");
    }
    // the candidates' ticks: colours that are in no success picture's palette
    let known = [
        palette::CLOUD,
        palette::TABLE,
        palette::START,
        palette::GOAL,
        palette::HOME,
        palette::FAILURE,
        palette::TEXT,
        palette::FAINT_TEXT,
        object_colour(0),
        object_colour(1),
    ];
    let mut others = std::collections::BTreeMap::<[u8; 3], usize>::new();
    for p in fail.pixels() {
        *others.entry(p.0).or_default() += 1;
    }
    let tick_colours = others
        .iter()
        .filter(|(c, n)| {
            **n > 300
                && c.iter().any(|&v| v < 120)
                && !known.iter().any(|k| [k.0, k.1, k.2] == **c)
                && !(c[0] == c[1] && c[1] == c[2])
        })
        .count();
    assert!(tick_colours >= 3, "{tick_colours} reasons' colours drawn");
    assert!(
        differing_share(&plan, &fail) > 0.2,
        "the failure's picture is nearly the plan's: {:.3}",
        differing_share(&plan, &fail)
    );

    // an object the cloud does not hold: the cloud's objects and the robot
    let none = demo_with(&d, "id7.toml", |t| {
        t.replace("[object]\n", "[object]\nid = 7\n")
    });
    let missing = d.join("id7.png");
    let (success, err) = plan_png(&none, &missing);
    assert!(!success && err.contains("there is no object 7"), "{err}");
    let id7 = decode(&missing);
    assert_eq!(id7.width(), PNG_WIDTH);
    let reason = count(&id7, palette::FAILURE);
    assert!(reason > 100, "{reason} pixels of the reason");
    assert!(count(&id7, palette::HOME) > 2000);
    for id in [0, 1] {
        assert!(count(&id7, object_colour(id)) > 200, "object{id} not drawn");
    }
    assert!(differing_share(&fail, &id7) > 0.1);
}

#[test]
fn the_three_finger_hands_tool_path_ends_at_the_grasp_not_at_the_flange() {
    let text = std::fs::read_to_string(repo("assets/scenes/demo.toml"))
        .unwrap()
        .replace("embedded:franka_hand", "embedded:schunk_sdh");
    let scene = goalgrasp::Scene::from_toml_str(&text, &repo("assets/scenes")).unwrap();
    let pipeline = goalgrasp::Pipeline::new(scene).unwrap();
    let cloud = goalgrasp::io::read_cloud(
        &repo("assets/scenes/demo.mcap"),
        &goalgrasp::io::ReadOptions::default(),
    )
    .unwrap();
    let plan = pipeline.plan(&cloud.points).unwrap();
    let (_, g) = plan.grasp().unwrap();
    let p = plan.paths().unwrap();
    let at_grasp = p.reach.last().unwrap();
    let tcp = hand_tcp(&pipeline, plan.chosen, &[at_grasp.as_slice()]);
    let grasp = (plan.object.start * g.object_to_tcp).translation.vector;
    let miss = (tcp[0].coords - grasp).norm();
    assert!(miss < 0.003, "the path's grasp is {miss} m from the grasp");
    // and the chain's tool frame (the flange here) is not
    let arm = &pipeline.scene().arms[plan.chosen];
    let flange = arm.model.fk(&mut arm.model.data(), at_grasp).unwrap();
    let off = (flange.translation.vector - grasp).norm();
    assert!(off > 0.05, "the flange is {off} m from the grasp");
}

//! Options checked up front (issue 20): every scene option that sizes the
//! work or must be physical is refused on load, naming the key, its value and
//! the accepted range (`goalgrasp::limits`); the study's flags the same; SRDFs
//! and link names are checked against the robot; mimic joints in a chain and
//! transposed NPY clouds are refused.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use goalgrasp::Scene;

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("options-{tag}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn demo() -> String {
    std::fs::read_to_string(repo("assets/scenes/demo.toml")).unwrap()
}

fn run(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let _ = child.stdin.take().unwrap().write_all(stdin.as_bytes());
    child.wait_with_output().unwrap()
}

/// Exit 1, one `error:` line holding every needle, the same as JSON if asked.
fn assert_error(o: &Output, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    for n in needles {
        assert!(lines[0].contains(n), "`{n}` not in {err}");
    }
    lines[0].to_string()
}

fn with_option(text: &str, line: &str) -> String {
    text.replace("[options]\n", &format!("[options]\n{line}\n"))
}

/// `goalgrasp CMD --scene S --cloud demo.mcap --json` with the scene `text`
/// written to `dir`.
fn run_on_demo(cmd: &str, dir: &Path, text: &str) -> Output {
    let f = dir.join("scene.toml");
    std::fs::write(&f, text).unwrap();
    let cloud = repo("assets/scenes/demo.mcap");
    run(
        &[
            cmd,
            "--scene",
            f.to_str().unwrap(),
            "--cloud",
            cloud.to_str().unwrap(),
            "--json",
        ],
        "",
    )
}

#[test]
fn scene_options_out_of_range_are_refused_on_load_naming_key_value_and_range() {
    let base = demo();
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            with_option(&base, "grasp_spacing = 1e-9"),
            vec!["options.grasp_spacing = 0.000000001 is out of range: accepted >= 0.005 m"],
        ),
        (
            with_option(&base, "grasp_spacing = nan"),
            vec!["options.grasp_spacing = NaN", ">= 0.005 m"],
        ),
        (
            with_option(&base, "ik_solutions = 1000000000"),
            vec!["options.ik_solutions = 1000000000 is out of range: accepted 1 ..= 1000"],
        ),
        (
            with_option(&base, "ik_solutions = 9223372036854775807"),
            vec!["options.ik_solutions = 9223372036854775807", "1 ..= 1000"],
        ),
        (
            with_option(&base, "max_grasps_tried = 0"),
            vec!["options.max_grasps_tried = 0 is out of range: accepted 1 ..= 100000"],
        ),
        (
            with_option(&base, "lift = -0.05"),
            vec!["options.lift = -0.05 is out of range: accepted 0 ..= 2 m"],
        ),
        (
            with_option(&base, "pregrasp = -0.06"),
            vec!["options.pregrasp = -0.06", "0.021 ..= 2 m"],
        ),
        (
            with_option(&base, "pregrasp = 0.02"),
            vec![
                "options.pregrasp = 0.02 is out of range: accepted 0.021 ..= 2 m",
                "the hand `franka_hand`'s contact band reaches 0.021 m behind its TCP (finger depth 0.03 m less the 0.009 m its fingertips reach beyond it)",
            ],
        ),
        (
            with_option(&base, "max_detour = 0.5"),
            vec!["options.max_detour = 0.5 is out of range: accepted >= 1"],
        ),
        (
            with_option(&base, "max_detour = nan"),
            vec!["options.max_detour = NaN is out of range"],
        ),
        (
            with_option(&base, "planner_iterations = 200000"),
            vec!["options.planner_iterations = 200000 is out of range: accepted 1 ..= 100000"],
        ),
        (
            with_option(&base, "max_grasps_tried = 100\nplanner_iterations = 3000"),
            vec!["options.max_grasps_tried × options.planner_iterations = 100 × 3000 = 300000 is out of range: accepted <= 150000"],
        ),
        (
            with_option(&base, "tilt_deg = 400"),
            vec!["options.tilt_deg = 400", "0 ..= 90 deg"],
        ),
        (
            base.replace("goal = { xy = [0.6, -0.1], yaw = 0.6 }", "goal = { xy = [0.6, -0.1], z = nan, yaw = 0.6 }"),
            vec!["object.goal.z = NaN is out of range: accepted a finite number"],
        ),
        (
            base.replace("[object]\n", "[object]\nnear = [nan, 0.0, 0.8]\n"),
            vec!["object.near.x = NaN"],
        ),
        (
            base.replace("size = [0.8, 1.2, 0.05]", "size = [0.8, 1.2, 0.05]\nyaw = nan"),
            vec!["table.yaw = NaN"],
        ),
        (
            base.replace(
                "tip = \"left_panda_hand_tcp\"",
                "tip = \"left_panda_hand_tcp\"\ntouch_links = [\"left_panda_hand\", \"left_gripper_of_another_robot\"]",
            ),
            vec!["robot.arms[left].touch_links names link `left_gripper_of_another_robot`, which the robot `bimanual_panda` does not have"],
        ),
        (
            base.replace(
                "tip = \"left_panda_hand_tcp\"",
                "tip = \"left_panda_hand_tcp\"\nfinger_links = [\"finger\"]",
            ),
            vec!["robot.arms[left].finger_links names link `finger`"],
        ),
    ];
    let d = tmpdir("scene");
    for (k, (text, needles)) in cases.iter().enumerate() {
        assert_ne!(*text, base, "case {k}: the replacement did not apply");
        let e = Scene::from_toml_str(text, Path::new("."))
            .expect_err(&format!("case {k}"))
            .to_string();
        for n in needles {
            assert!(e.contains(n), "case {k}: `{n}` not in: {e}");
        }
        // One through the CLI: up front, exit 1, JSON too.
        if k == 0 {
            let o = run_on_demo("plan", &d, text);
            assert_error(&o, needles);
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            assert!(v["error"].as_str().unwrap().contains(needles[0]), "{v}");
        }
    }
    // The bounds themselves are accepted.
    let edge = with_option(
        &with_option(&base, "grasp_spacing = 0.005\nik_solutions = 1000"),
        "pregrasp = 0.021\nmax_grasps_tried = 1\nlift = 0.0",
    );
    Scene::from_toml_str(&edge, Path::new(".")).unwrap();
    let edge = with_option(&base, "max_grasps_tried = 1\nplanner_iterations = 100000");
    Scene::from_toml_str(&edge, Path::new(".")).unwrap();
}

/// The IK work of a grasp set is known once the candidates are: the demo box
/// at the finest spacing with the most IK solutions each (7,470 × 1100 draws,
/// 16 s in a release build) is refused before any IK, naming both options.
#[test]
fn ik_work_beyond_its_limit_is_refused_before_any_ik() {
    let d = tmpdir("ik-work");
    let finest = with_option(&demo(), "grasp_spacing = 0.005\nik_solutions = 1000");
    for cmd in ["grasps", "plan"] {
        assert_error(
            &run_on_demo(cmd, &d, &finest),
            &[
                "grasp candidates at options.grasp_spacing = 0.005 m; with options.ik_solutions = 1000 that is",
                "IK draws per arm (candidates × (ik_solutions + 100)), more than the limit of 2000000 (about 4 s): raise grasp_spacing or lower ik_solutions",
            ],
        );
    }
    // Within the limit (the default spacing, 1000 solutions) it runs.
    let o = run_on_demo("grasps", &d, &with_option(&demo(), "ik_solutions = 1000"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A grasp spacing far above the object is no error: the few grasps it gives
/// are evaluated as any others. The fuzzer's `grasp_spacing = 9.2e17`
/// (`fuzz/regressions/scene_options/grasp-spacing-9e17.toml`) once sampled the
/// surface in a million steps of zero and ran out of memory.
#[test]
fn a_grasp_spacing_far_above_the_object_gives_its_few_candidates() {
    let d = tmpdir("huge-spacing");
    let found = std::fs::read_to_string(repo(
        "fuzz/regressions/scene_options/grasp-spacing-9e17.toml",
    ))
    .unwrap();
    for option in [found.as_str(), "grasp_spacing = 1e300"] {
        let o = run_on_demo("grasps", &d, &with_option(&demo(), option));
        assert!(
            o.status.success(),
            "{option}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let n = v["candidates"].as_u64().unwrap();
        assert!((1..=40).contains(&n), "{option}: {n} candidates");
    }
}

/// The shortest pre-grasp retreat accepted (the Franka hand's contact band,
/// 0.021 m behind its TCP) still plans on the demo: the bound is where
/// planning stops being possible, not a guess above it.
#[test]
fn the_shortest_accepted_pregrasp_plans_on_the_demo() {
    let d = tmpdir("pregrasp");
    let o = run_on_demo("plan", &d, &with_option(&demo(), "pregrasp = 0.021"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["arm"].is_string(), "{v}");
}

#[test]
fn srdfs_are_checked_against_the_robot() {
    let d = tmpdir("srdf");
    let base = demo();
    let not_xml = d.join("not_xml.srdf");
    std::fs::write(&not_xml, "this is not XML <<<").unwrap();
    let other = d.join("other.srdf");
    std::fs::write(
        &other,
        r#"<robot name="ur5"><disable_collisions link1="base_link" link2="shoulder_link" reason="Adjacent"/></robot>"#,
    )
    .unwrap();
    let cases: [(&Path, &[&str]); 2] = [
        (&not_xml, &["robot: malformed SRDF"]),
        (
            &other,
            &["robot.srdf names link `base_link`, which the robot `bimanual_panda` does not have"],
        ),
    ];
    for (srdf, needles) in cases {
        let text = base.replace(
            "srdf = \"embedded:bimanual\"",
            &format!("srdf = {:?}", srdf.to_str().unwrap()),
        );
        let e = Scene::from_toml_str(&text, Path::new("."))
            .unwrap_err()
            .to_string();
        for n in needles {
            assert!(e.contains(n), "`{n}` not in: {e}");
        }
    }
}

#[test]
fn mimic_joints_in_a_chain_are_refused_and_transposed_npy_too() {
    let d = tmpdir("mimic");
    let urdf = d.join("mimic.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="m">
  <link name="base"/><link name="l1"/><link name="l2"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="j1" multiplier="1"/></joint>
</robot>"#,
    )
    .unwrap();
    let u = urdf.to_str().unwrap();
    let o = run(
        &["fk", "--urdf", u, "--base", "base", "--tip", "l2", "--json"],
        "[[0, 0]]",
    );
    assert_error(
        &o,
        &["joint `j2` mimics joint `j1`: coupled (mimic) joints are not supported inside a chain"],
    );
    // A chain that stops before the mimic joint is fine.
    let o = run(
        &["fk", "--urdf", u, "--base", "base", "--tip", "l1", "--json"],
        "[[0.5]]",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // (3, N) is a transposed cloud; (3, 3) stays 3 points.
    let mut header = "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 100), }".to_string();
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    npy.extend_from_slice(&(header.len() as u16).to_le_bytes());
    npy.extend_from_slice(header.as_bytes());
    npy.extend(std::iter::repeat_n(0u8, 8 * 300));
    let f = d.join("transposed.npy");
    std::fs::write(&f, &npy).unwrap();
    let o = run(&["fit", f.to_str().unwrap()], "");
    assert_error(
        &o,
        &["shape [3, 100] looks transposed: a cloud is (N, 3), one row per point"],
    );
}

#[test]
fn study_flags_that_size_the_work_are_bounded() {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let workers = (4 * cpus + 1).to_string();
    let cases: [(&[&str], String); 4] = [
        (
            &["--workers", &workers],
            format!(
                "--workers {workers} is out of range: accepted 1 ..= {} (4 × the {cpus} logical CPUs)",
                4 * cpus
            ),
        ),
        (
            &["--runs", "18446744073709551615"],
            "--runs 18446744073709551615 is out of range: accepted 1 ..= 1000".to_string(),
        ),
        (
            &["--runs", "0"],
            "--runs 0 is out of range".to_string(),
        ),
        (
            &["--max-grasps", "0"],
            "--max-grasps 0 is out of range: accepted 1 ..= 100000".to_string(),
        ),
    ];
    for (flags, want) in cases {
        let mut args = vec!["experiment", "paper", "--no-files", "--json"];
        args.extend_from_slice(flags);
        let o = run(&args, "");
        assert_error(&o, &[&want]);
    }
}

/// `motion`'s search budget has the scene's bound
/// (`goalgrasp::limits::MAX_PLANNER_ITERATIONS`), checked before stdin is read.
#[test]
fn motion_search_budget_is_bounded() {
    let urdf = repo("assets/robots/panda_arm.urdf");
    let o = run(
        &[
            "motion",
            "--urdf",
            urdf.to_str().unwrap(),
            "--base",
            "panda_link0",
            "--tip",
            "panda_link8",
            "--max-iterations",
            "200000",
            "--json",
        ],
        "",
    );
    assert_error(&o, &["--max-iterations must be in [1, 100000], got 200000"]);
}

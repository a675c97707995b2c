//! The kept-stable CLI forms `goalgrasp urdf`, `fk --json`, `ik --json`, run as a user would.
use std::io::Write;
use std::process::{Command, Stdio};

fn run(args: &[&str], stdin: &str) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // a command that fails on its arguments exits without reading stdin: the pipe
    // may then be closed before the write, which is not the test's concern
    if let Err(e) = child.stdin.take().unwrap().write_all(stdin.as_bytes()) {
        assert_eq!(e.kind(), std::io::ErrorKind::BrokenPipe, "{e}");
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

// These tests belong to goalgrasp-app (crates/app): the repository is two levels up.
const PANDA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/robots/example-robot-data/robots/panda_description/urdf/panda.urdf"
);
const ERD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/robots/example-robot-data"
);

#[test]
fn urdf_prints_tree_and_chains() {
    let (code, out, err) = run(&["urdf", PANDA, "--package-root", ERD], "");
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("root Link: panda_link0"));
    assert!(
        out.contains("panda_link0 -> panda_hand_tcp: 7 movable joints"),
        "{out}"
    );
    assert!(!out.contains("warning"), "meshes should resolve: {out}");
}

#[test]
fn urdf_names_the_bad_element() {
    let dir = std::env::temp_dir().join(format!("gg-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.urdf");
    std::fs::write(&f, r#"<robot name="r"><link name="a"/><joint name="j" type="revolute"><parent link="a"/><child link="ghost"/><axis xyz="0 0 1"/></joint></robot>"#).unwrap();
    let (code, _, err) = run(&["urdf", f.to_str().unwrap()], "");
    assert_ne!(code, 0);
    assert!(err.contains("ghost") && err.contains("`j`"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

#[test]
fn fk_json_matches_the_known_ready_pose() {
    let (code, out, err) = run(
        &[
            "fk",
            "--urdf",
            PANDA,
            "--base",
            "panda_link0",
            "--tip",
            "panda_hand_tcp",
            "--package-root",
            ERD,
            "--json",
        ],
        "[[0,-0.785,0,-2.356,0,1.571,0.785],[0,0,0,-1.5,0,1.5,0]]",
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 2);
    let w = v[0]["manipulability"].as_f64().unwrap();
    assert!((w - 0.080165).abs() < 5e-6);
    assert_eq!(v[0]["pose"].as_array().unwrap().len(), 4);
    assert_eq!(v[0]["jacobian"].as_array().unwrap().len(), 6);
    assert_eq!(v[0]["jacobian"][0].as_array().unwrap().len(), 7);
}

#[test]
fn ik_json_round_trips_through_fk() {
    let fk_args = [
        "fk",
        "--urdf",
        PANDA,
        "--base",
        "panda_link0",
        "--tip",
        "panda_hand_tcp",
        "--package-root",
        ERD,
        "--json",
    ];
    let (_, out, _) = run(&fk_args, "[[0.3,-0.5,0.2,-2.0,0.1,1.8,0.5]]");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let pose = v[0]["pose"].to_string();
    let far = "[[1,0,0,5],[0,1,0,0],[0,0,1,0],[0,0,0,1]]";
    let (code, out, err) = run(
        &[
            "ik",
            "--urdf",
            PANDA,
            "--base",
            "panda_link0",
            "--tip",
            "panda_hand_tcp",
            "--package-root",
            ERD,
            "--seed",
            "3",
            "--json",
        ],
        &format!("[{pose},{far}]"),
    );
    assert_eq!(code, 0, "{err}");
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    let q = r[0]["q"].to_string();
    assert!(r[1]["q"].is_null());
    assert!(r[0]["iterations"].as_u64().is_some());
    let (_, out, _) = run(&fk_args, &format!("[{q}]"));
    let back: serde_json::Value = serde_json::from_str(&out).unwrap();
    for i in 0..3 {
        let a = back[0]["pose"][i][3].as_f64().unwrap();
        let b = v[0]["pose"][i][3].as_f64().unwrap();
        assert!((a - b).abs() < 1e-5);
    }
}

#[test]
fn bad_input_gives_one_line_json_error() {
    let args = [
        "fk",
        "--urdf",
        PANDA,
        "--base",
        "panda_link0",
        "--tip",
        "panda_hand_tcp",
        "--package-root",
        ERD,
        "--json",
    ];
    for stdin in ["not json", "[[1,2,3]]", "[[0,0,0,null,0,0,0]]"] {
        let (code, out, err) = run(&args, stdin);
        assert_ne!(code, 0, "{stdin}");
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        assert!(v["error"].as_str().is_some(), "{out}");
        assert!(err.starts_with("error: "));
    }
    let (code, out, _) = run(
        &[
            "ik",
            "--urdf",
            PANDA,
            "--base",
            "panda_link0",
            "--tip",
            "nope",
            "--json",
        ],
        "[]",
    );
    assert_ne!(code, 0);
    assert!(out.contains("nope"));
    let bad_pose = "[[[1,0.2,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]]";
    let (code, out, _) = run(
        &[
            "ik",
            "--urdf",
            PANDA,
            "--base",
            "panda_link0",
            "--tip",
            "panda_hand_tcp",
            "--json",
        ],
        bad_pose,
    );
    assert_ne!(code, 0);
    assert!(
        out.contains("pose 0") && out.contains("orthonormal"),
        "{out}"
    );
}

/// `goalgrasp motion`: on the real example-robot-data Panda (hand links in the
/// chain's collision model) among a wall, paths round it and their timing;
/// a request whose goal is inside the wall is an error naming it.
#[test]
fn motion_json_plans_and_times_round_a_wall_and_names_a_blocked_goal() {
    let start = [-0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785];
    let mut goal = start;
    goal[0] = 0.9;
    let stdin = format!(
        "{{\"start\": {start:?}, \"goal\": {goal:?}}}\n{{\"start\": {start:?}, \"goal\": {:?}}}\n",
        [0.0, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785]
    );
    let args = [
        "motion",
        "--urdf",
        PANDA,
        "--package-root",
        ERD,
        "--base",
        "panda_link0",
        "--tip",
        "panda_hand_tcp",
        "--box",
        "wall,0.45,0,0.5,0.05,0.05,0.3",
        "--seed",
        "2",
        "--json",
    ];
    let (code, out, err) = run(&args, &stdin);
    assert_eq!(code, 1, "one request fails: {}", &err[..err.len().min(500)]);
    assert!(err.contains("1 of 2 requests failed"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let items = v.as_array().unwrap();
    assert_eq!(items.len(), 2);
    let ok = &items[0];
    let path: Vec<Vec<f64>> = serde_json::from_value(ok["path"].clone()).unwrap();
    assert_eq!(path[0], start.to_vec());
    assert_eq!(path.last().unwrap(), &goal.to_vec());
    assert!(path.len() > 2, "round the wall, not straight through it");
    let tr = &ok["trajectory"];
    let t: Vec<f64> = serde_json::from_value(tr["t"].clone()).unwrap();
    assert!(t
        .windows(2)
        .all(|w| w[1] > w[0] && w[1] - w[0] <= 0.01 + 1e-9));
    assert!((t.last().unwrap() - ok["duration_s"].as_f64().unwrap()).abs() < 1e-12);
    let qd: Vec<Vec<f64>> = serde_json::from_value(tr["qd"].clone()).unwrap();
    assert_eq!(qd.len(), t.len());
    assert!(qd.iter().flatten().all(|v| v.abs() <= 2.61 * 1.01));
    assert!(items[1]["path"].is_null());
    let e = items[1]["error"].as_str().unwrap();
    assert!(
        e.contains("goal configuration") && e.contains("wall"),
        "{e}"
    );
    // the same seed, the same path
    let (_, again, _) = run(&args, &stdin);
    let again: serde_json::Value = serde_json::from_str(&again).unwrap();
    assert_eq!(again[0]["path"], ok["path"]);
    assert_eq!(again[0]["trajectory"], ok["trajectory"]);
}

#[test]
fn motion_refuses_bad_boxes_and_limits() {
    let base = [
        "motion",
        "--urdf",
        PANDA,
        "--package-root",
        ERD,
        "--base",
        "panda_link0",
        "--tip",
        "panda_hand_tcp",
        "--json",
    ];
    let req = "{\"start\": [0,0,0,-1.5,0,1.5,0], \"goal\": [0.1,0,0,-1.5,0,1.5,0]}";
    for (extra, says) in [
        (
            vec!["--box", "b,0.5,0,0.5,-0.1,0.1,0.1"],
            "half sizes must be > 0",
        ),
        (vec!["--box", "b,0.5,0,0.5"], "7 comma-separated fields"),
        (vec!["--velocity-scale", "0"], "velocity_scale"),
        (vec!["--acceleration-scale", "2"], "acceleration_scale"),
        (vec!["--max-acceleration", "-1"], "max_acceleration"),
        (
            vec!["--max-acceleration", "1,2"],
            "max_acceleration has 2 values",
        ),
    ] {
        let args: Vec<&str> = base.iter().copied().chain(extra.iter().copied()).collect();
        let (code, out, err) = run(&args, req);
        assert_ne!(code, 0, "{extra:?}");
        assert!(
            err.contains(says) || out.contains(says),
            "{extra:?}: {}",
            &err[..err.len().min(300)]
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    let (code, _, err) = run(&base, "not json");
    assert_eq!(code, 1);
    assert!(err.contains("stdin is not JSON"), "{err}");
    // a goal through a joint limit
    let (code, out, _) = run(
        &base,
        "{\"start\": [0,0,0,-1.5,0,1.5,0], \"goal\": [0,0,0,0.5,0,1.5,0]}",
    );
    assert_eq!(code, 1);
    assert!(out.contains("outside the joint limits"), "{out}");
}

/// `embedded:NAME` is taken wherever a URDF or SRDF is, as in scene files
/// (issue 21); an unknown name lists the ones there are.
#[test]
fn embedded_robots_are_taken_by_every_command() {
    let (code, out, err) = run(&["urdf", "embedded:bimanual"], "");
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("torso -> left_panda_hand_tcp: 7 movable joints"),
        "{out}"
    );
    let chain = [
        "--urdf",
        "embedded:panda_arm",
        "--base",
        "panda_link0",
        "--tip",
        "panda_link8",
    ];
    let fk: Vec<&str> = ["fk"].into_iter().chain(chain).collect();
    let (code, out, err) = run(&fk, "[[0, 0, 0, -1.5, 0, 1.5, 0.8]]");
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v[0]["manipulability"].as_f64().unwrap() > 0.0, "{v}");
    let motion: Vec<&str> = ["motion"]
        .into_iter()
        .chain(chain)
        .chain(["--srdf", "embedded:panda_arm", "--json"])
        .collect();
    let (code, out, err) = run(
        &motion,
        r#"{"start": [0, 0, 0, -1.5, 0, 1.5, 0.8], "goal": [0.5, 0, 0, -1.5, 0, 1.5, 0.8]}"#,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v[0]["path"].is_array(), "{v}");
    let (code, _, err) = run(
        &["fk", "--urdf", "embedded:ur5", "--base", "a", "--tip", "b"],
        "[]",
    );
    assert_eq!(code, 1);
    assert!(
        err.contains("embedded:ur5: no embedded URDF of that name (have: panda_arm, bimanual)"),
        "{err}"
    );
}

/// Vector options take negative numbers without `=` (issue 21: `--camera
/// -0.5,1.0,0.8` was "unexpected argument '-0' found"). The demo cloud is in
/// its camera's frame, so `--camera -0.0,0,0` is its camera: the same fit as
/// without the flag.
#[test]
fn negative_vectors_are_taken_as_values() {
    let cloud = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/scenes/demo.mcap");
    let (code, out, err) = run(&["fit", cloud, "--camera", "-0.0,0,0", "--json"], "");
    assert_eq!(code, 0, "{err}");
    let (code, plain, err) = run(&["fit", cloud, "--json"], "");
    assert_eq!(code, 0, "{err}");
    let scale = |s: &str| serde_json::from_str::<serde_json::Value>(s).unwrap()["scale"].clone();
    assert_eq!(scale(&out), scale(&plain));
    let (_, _, err) = run(&["fit", cloud, "--camera", "-0.5,1.0", "--json"], "");
    assert!(err.contains("is not three finite numbers X,Y,Z"), "{err}");
}

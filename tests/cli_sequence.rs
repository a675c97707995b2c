//! `goalgrasp plan` on a scene with `[[tasks]]` and `goalgrasp experiment
//! sequence` (issue 22): the order chosen, each task's plan, the written
//! order's failure, and the single-object output of a scene without tasks.
use std::path::PathBuf;
use std::process::Command;

use goalgrasp::sequence::arrangements;
use serde_json::Value;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn json_of(args: &[&str]) -> Value {
    let (code, out, err) = run(args);
    assert_eq!(code, 0, "{args:?}: {err}{out}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("goalgrasp-cli-seq-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The `goal-on-later-object` arrangement written as a scene file (the demo
/// scene and its `[[tasks]]`) and a PLY cloud in the camera frame.
fn files(dir: &std::path::Path) -> (String, String) {
    let a = arrangements()
        .into_iter()
        .find(|a| a.name == "goal-on-later-object")
        .unwrap();
    let base = goalgrasp::Scene::from_toml_str(
        goalgrasp::assets::DEMO_SCENE_TOML,
        std::path::Path::new("."),
    )
    .unwrap();
    let scene = a.scene(&base);
    let mut text = goalgrasp::assets::DEMO_SCENE_TOML.to_string();
    for t in &scene.spec.tasks {
        let n = t.near.unwrap();
        text.push_str(&format!(
            "\n[[tasks]]\nnear = [{}, {}, {}]\ngoal = {{ xy = [{}, {}], yaw = {} }}\n",
            n[0], n[1], n[2], t.goal.xy[0], t.goal.xy[1], t.goal.yaw
        ));
    }
    let scene_path = dir.join("three.toml");
    std::fs::write(&scene_path, text).unwrap();
    let cloud_path = dir.join("three.ply");
    goalgrasp::io::write_ply(&cloud_path, &a.cloud(&scene, 7)).unwrap();
    (
        scene_path.display().to_string(),
        cloud_path.display().to_string(),
    )
}

/// A ROS 2 `sensor_msgs/msg/JointState` in little-endian CDR: its names and
/// positions.
fn joint_state(msg: &[u8]) -> (Vec<String>, Vec<f64>) {
    let b = &msg[4..]; // the encapsulation header; alignment counts from here
    let mut at = 0usize;
    let u32_at = |at: &mut usize| {
        *at = at.div_ceil(4) * 4;
        let v = u32::from_le_bytes(b[*at..*at + 4].try_into().unwrap());
        *at += 4;
        v as usize
    };
    u32_at(&mut at); // stamp: seconds
    u32_at(&mut at); // nanoseconds
    let n = u32_at(&mut at); // frame_id
    at += n;
    let names: Vec<String> = (0..u32_at(&mut at))
        .map(|_| {
            let n = u32_at(&mut at);
            let s = String::from_utf8(b[at..at + n - 1].to_vec()).unwrap();
            at += n;
            s
        })
        .collect();
    let count = u32_at(&mut at);
    let positions = (0..count)
        .map(|_| {
            at = at.div_ceil(8) * 8;
            let v = f64::from_le_bytes(b[at..at + 8].try_into().unwrap());
            at += 8;
            v
        })
        .collect();
    (names, positions)
}

/// The recording of a planned sequence against its `plan --json` steps: one
/// `/joint_trajectory/<arm>` message per step of that arm at the step's
/// start, `/joint_states` at 100 Hz over the steps' summed durations, and in
/// each of them every arm but the step's own at its home.
fn check_sequence_recording(bytes: &[u8], steps: &[Value]) {
    let mut starts = Vec::new();
    let mut t = 0.0;
    for s in steps {
        // the JSON's clock: each step starts where the one before ends
        assert!(
            (s["start_s"].as_f64().unwrap() - t).abs() < 1e-9,
            "{}",
            s["start_s"]
        );
        starts.push(t);
        t += s["plan"]["trajectory"]["duration_s"].as_f64().unwrap();
    }
    let total = t;
    let arm_of = |s: &Value| s["arm"].as_str().unwrap().to_string();
    // every arm's home: its first step's first configuration
    let mut home: std::collections::HashMap<String, Vec<f64>> = Default::default();
    for s in steps {
        let q: Vec<f64> = s["plan"]["reach"][0]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        home.entry(arm_of(s)).or_insert(q);
    }
    let mut trajectories: std::collections::HashMap<String, Vec<u64>> = Default::default();
    let mut states = 0usize;
    let mut moved = vec![0.0f64; steps.len()];
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.as_str();
        if let Some(arm) = topic.strip_prefix("/joint_trajectory/") {
            trajectories
                .entry(arm.to_string())
                .or_default()
                .push(m.log_time);
        }
        if topic != "/joint_states" {
            continue;
        }
        states += 1;
        let t = (m.log_time - 1) as f64 * 1e-9;
        // the step under way (at a boundary both arms are at home)
        let k = starts.iter().rposition(|&s| s <= t + 1e-9).unwrap();
        let (names, q) = joint_state(&m.data);
        for (arm, h) in &home {
            let mine: Vec<f64> = names
                .iter()
                .zip(&q)
                .filter(|(n, _)| n.starts_with(&format!("{arm}_")))
                .map(|(_, v)| *v)
                .collect();
            assert_eq!(mine.len(), h.len(), "{arm}'s joints in {names:?}");
            let off = mine
                .iter()
                .zip(h)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if *arm == arm_of(&steps[k]) {
                moved[k] = moved[k].max(off);
            } else {
                assert!(
                    off < 1e-9,
                    "arm `{arm}` {off} rad from home at {t:.2} s, in step {k}"
                );
            }
        }
    }
    assert_eq!(
        states,
        (total * 100.0).ceil() as usize + 1,
        "{total} s at 100 Hz"
    );
    for (k, m) in moved.iter().enumerate() {
        assert!(*m > 0.3, "step {k}'s arm moved only {m} rad");
    }
    for (k, s) in steps.iter().enumerate() {
        let stamp = 1 + (starts[k] * 1e9).round() as u64;
        assert!(
            trajectories[&arm_of(s)].contains(&stamp),
            "step {k}'s trajectory at {stamp} ns: {trajectories:?}"
        );
    }
    assert_eq!(
        trajectories.values().map(Vec::len).sum::<usize>(),
        steps.len()
    );
}

#[test]
fn plan_on_a_scene_with_tasks_prints_the_sequence_in_the_chosen_order() {
    let dir = scratch("plan");
    let (scene, cloud) = files(&dir);
    let v = json_of(&["plan", "--scene", &scene, "--cloud", &cloud, "--json"]);
    let order: Vec<u64> = v["order"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    assert_eq!(order.len(), 3);
    let pos = |t: u64| order.iter().position(|&x| x == t).unwrap();
    assert!(
        pos(1) < pos(0),
        "the can moves before the box is placed where it stood: {order:?}"
    );
    assert_eq!(v["written"]["planned"], false, "{}", v["written"]);
    assert_eq!(v["written"]["failure"]["task"], 0);
    assert!(
        v["reason"]
            .as_str()
            .unwrap()
            .contains("written order fails"),
        "{}",
        v["reason"]
    );
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 3);
    for (s, &t) in steps.iter().zip(&order) {
        assert_eq!(s["task"], t);
        assert!(
            s["arm"].is_string() && s["grasp_rank"].is_u64() && s["mg_goal"].is_f64(),
            "{s}"
        );
        // the single plan's JSON, timed trajectory included
        let traj = &s["plan"]["trajectory"];
        assert!(traj["duration_s"].as_f64().unwrap() > 0.0);
        // each step ends back at home, where the next one starts
        let phases = s["plan"]["phases"].as_array().unwrap();
        assert_eq!(phases.last().unwrap()["phase"], "return", "{phases:?}");
        let back = s["plan"]["return_path"].as_array().unwrap();
        assert_eq!(
            back.first(),
            s["plan"]["retreat"].as_array().unwrap().last()
        );
        assert_eq!(back.last(), s["plan"]["reach"].as_array().unwrap().first());
        assert_eq!(s["plan"]["object"]["id"], s["object"]);
        assert_eq!(s["obstacles"].as_array().unwrap().len(), 2);
    }
    assert_eq!(v["objects"].as_array().unwrap().len(), 3);
    // the text form names the order and every task
    let (code, out, err) = run(&["plan", "--scene", &scene, "--cloud", &cloud]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("order: [") && out.matches("tasks[").count() >= 3,
        "{out}"
    );
    // the recording and the picture: the steps one after the other on one
    // clock, each arm at home while another moves
    let (mcap_path, png) = (dir.join("seq.mcap"), dir.join("seq.png"));
    let (code, _, err) = run(&[
        "plan",
        "--scene",
        &scene,
        "--cloud",
        &cloud,
        "--mcap",
        mcap_path.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let img = std::fs::read(&png).unwrap();
    assert!(img.starts_with(b"\x89PNG") && img.len() > 20_000);
    assert!(dir.join("seq.foxglove-layout.json").exists());
    check_sequence_recording(&std::fs::read(&mcap_path).unwrap(), steps);
    // no order plans (tasks[0]'s goal is out of every arm's reach): the error
    // says why, and the picture and recording show what was seen and fitted
    let text = std::fs::read_to_string(&scene).unwrap();
    let first = text.find("[[tasks]]").unwrap();
    let goal = first + text[first..].find("goal = { xy = [").unwrap() + "goal = { xy = [".len();
    let end = goal + text[goal..].find(']').unwrap();
    let far = dir.join("far.toml");
    std::fs::write(&far, format!("{}1.6, 0.0{}", &text[..goal], &text[end..])).unwrap();
    let (fail_mcap, fail_png) = (dir.join("fail.mcap"), dir.join("fail.png"));
    let (code, out, err) = run(&[
        "plan",
        "--scene",
        far.to_str().unwrap(),
        "--cloud",
        &cloud,
        "--mcap",
        fail_mcap.to_str().unwrap(),
        "--png",
        fail_png.to_str().unwrap(),
    ]);
    assert_ne!(code, 0, "{out}");
    assert!(
        err.contains("no order of the 3 tasks plans") && err.contains("no IK at goal"),
        "{err}"
    );
    let img = std::fs::read(&fail_png).unwrap();
    assert!(img.starts_with(b"\x89PNG") && img.len() > 20_000);
    let rec = std::fs::read(&fail_mcap).unwrap();
    let mut seen = std::collections::BTreeSet::new();
    let mut failure_text = false;
    for m in mcap::MessageStream::new(&rec).unwrap() {
        let m = m.unwrap();
        seen.insert(m.channel.topic.clone());
        if m.channel.topic == "/scene" {
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            failure_text |= v["entities"].as_array().unwrap().iter().any(|e| {
                e["id"] == "failure"
                    && e["texts"][0]["text"]
                        .as_str()
                        .unwrap()
                        .starts_with("no plan: tasks: no order")
            });
        }
    }
    assert!(failure_text, "no failure entity in /scene");
    for t in ["/cloud", "/scene", "/objects", "/tf", "/robot_description"] {
        assert!(seen.contains(t), "{t} missing: {seen:?}");
    }
    assert!(dir.join("fail.foxglove-layout.json").exists());
    // bad tasks: an unknown id is one error line naming the ids there are
    let text = std::fs::read_to_string(&scene).unwrap();
    let bad = dir.join("bad.toml");
    let first = text.find("[[tasks]]\nnear").unwrap();
    let end = first + text[first..].find("\ngoal").unwrap();
    std::fs::write(
        &bad,
        format!("{}[[tasks]]\nid = 7{}", &text[..first], &text[end..]),
    )
    .unwrap();
    let (code, out, err) = run(&["plan", "--scene", bad.to_str().unwrap(), "--cloud", &cloud]);
    assert_ne!(code, 0, "{out}");
    assert!(
        err.contains("tasks[0]") && err.contains("no object 7"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn experiment_sequence_counts_plans_of_the_chosen_and_the_written_order() {
    let v = json_of(&["experiment", "sequence", "--json"]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(v["trials"].as_u64(), Some(rows.len() as u64));
    let row = |name: &str| rows.iter().find(|r| r["arrangement"] == name).unwrap();
    assert_eq!(row("independent")["chosen_planned"], true);
    assert_eq!(row("independent")["written_planned"], true);
    for name in ["goal-on-later-object", "goal-beside-later-object", "chain"] {
        assert_eq!(row(name)["chosen_planned"], true, "{}", row(name));
        assert_eq!(row(name)["written_planned"], false, "{}", row(name));
    }
    assert_eq!(row("swap")["chosen_planned"], false);
    assert!(row("swap")["error"]
        .as_str()
        .unwrap()
        .contains("no order frees the goals"));
    assert!(v["chosen_order_planned"].as_u64() > v["written_order_planned"].as_u64());
}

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
    // pictures of a sequence are refused, clearly, not silently skipped
    let png = dir.join("seq.png");
    let (code, _, err) = run(&[
        "plan",
        "--scene",
        &scene,
        "--cloud",
        &cloud,
        "--png",
        png.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("[[tasks]]"), "{err}");
    assert!(!png.exists());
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

//! Real scenes from the command line: `goalgrasp objects`, choosing the object
//! (`fit --object/--near`, a scene's `[object] id/near`), the quality gate, the
//! ids clutter is named by, and what a failed plan still writes.
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");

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

fn demo_scene() -> String {
    format!("{ROOT}/assets/scenes/demo.toml")
}
fn demo_cloud() -> String {
    format!("{ROOT}/assets/scenes/demo.mcap")
}
fn mug_scan() -> String {
    format!("{DATA}/clouds/pcd/table_scene_mug_stereo_textured.pcd")
}

/// A scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("goalgrasp-objects-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The demo scene with `edit` applied, written into `dir` (the robot and hand
/// are embedded, so the copy loads anywhere).
fn demo_with(dir: &Path, edit: impl Fn(&str) -> String) -> String {
    let text = std::fs::read_to_string(demo_scene()).unwrap();
    let p = dir.join("scene.toml");
    std::fs::write(&p, edit(&text)).unwrap();
    p.display().to_string()
}

#[test]
fn objects_lists_what_the_plan_names() {
    let s = json_of(&["objects", &demo_cloud(), "--scene", &demo_scene(), "--json"]);
    let objs = s["objects"].as_array().unwrap();
    assert_eq!(s["frame"], "world");
    assert_eq!(objs.len(), 2, "{s}");
    for (i, o) in objs.iter().enumerate() {
        assert_eq!(o["id"], i);
        assert_eq!(o["name"], format!("object{i}"));
        assert!(o["superquadric"].is_object(), "{o}");
        assert_eq!(o["flags"]["cut_by_image_border"], false);
        assert_eq!(o["flags"]["outside_table"], false);
        // both frames: the recording is in the camera frame
        let c = o["centroid"].as_array().unwrap();
        let w = o["centroid_world"].as_array().unwrap();
        assert!(c != w);
        // on the demo's table, 0.75 m high
        assert!(w[2].as_f64().unwrap() > 0.76, "{o}");
    }
    assert!(objs[0]["points"].as_u64() >= objs[1]["points"].as_u64());
    let t = &s["table"];
    assert!(t["normal"][2].as_f64().unwrap() > 0.999, "{t}");
    assert!((t["offset"].as_f64().unwrap() - 0.75).abs() < 0.005, "{t}");

    // the plan takes object 0 (the largest) and names the other clutter object1
    let g = json_of(&[
        "grasps",
        "--scene",
        &demo_scene(),
        "--cloud",
        &demo_cloud(),
        "--top",
        "1",
        "--json",
    ]);
    assert_eq!(g["object"]["id"], 0);
    assert_eq!(g["object"]["clutter_ids"], serde_json::json!([1]));
    assert_eq!(g["object"]["warnings"], serde_json::json!([]));

    // `[object] id = 1` takes the can beside the box: its fit is the one
    // `objects` lists for object1, and the box is now the clutter object0
    let dir = scratch("id");
    let scene = demo_with(&dir, |t| t.replace("[object]\n", "[object]\nid = 1\n"));
    let g = json_of(&[
        "grasps",
        "--scene",
        &scene,
        "--cloud",
        &demo_cloud(),
        "--top",
        "1",
        "--json",
    ]);
    assert_eq!(g["object"]["id"], 1);
    assert_eq!(g["object"]["clutter_ids"], serde_json::json!([0]));
    // what the text's "hand hit table 79" says, the JSON says too
    let hits = &g["arms"][0]["rejected_detail"]["obstacles_hit"];
    assert!(hits["table"].as_u64().unwrap() > 0, "{hits}");
    let fitted: Vec<f64> = serde_json::from_value(g["superquadric"]["scale"].clone()).unwrap();
    let listed: Vec<f64> =
        serde_json::from_value(objs[1]["superquadric"]["scale"].clone()).unwrap();
    for (a, b) in fitted.iter().zip(&listed) {
        assert!((a - b).abs() < 1e-9, "{fitted:?} vs {listed:?}");
    }
    // `near` a point beside the can takes it too, and says how near it is
    let c = &objs[1]["centroid_world"];
    let scene = demo_with(&dir, |t| {
        t.replace(
            "[object]\n",
            &format!(
                "[object]\nnear = [{}, {}, {}]\n",
                c[0].as_f64().unwrap() + 0.03,
                c[1],
                c[2]
            ),
        )
    });
    let g = json_of(&[
        "grasps",
        "--scene",
        &scene,
        "--cloud",
        &demo_cloud(),
        "--top",
        "1",
        "--json",
    ]);
    assert_eq!(g["object"]["id"], 1);
    let d = g["object"]["near_distance_m"].as_f64().unwrap();
    assert!((d - 0.03).abs() < 1e-6, "{d}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_choices_say_what_there_is() {
    let dir = scratch("bad");
    let scene = demo_with(&dir, |t| t.replace("[object]\n", "[object]\nid = 7\n"));
    let (code, _, err) = run(&["grasps", "--scene", &scene, "--cloud", &demo_cloud()]);
    assert_ne!(code, 0);
    assert!(
        err.contains("there is no object 7") && err.contains("holds 2"),
        "{err}"
    );
    let scene = demo_with(&dir, |t| {
        t.replace("[object]\n", "[object]\nnear = [0.0, 1.0, 0.8]\n")
    });
    let (code, _, err) = run(&["grasps", "--scene", &scene, "--cloud", &demo_cloud()]);
    assert_ne!(code, 0);
    assert!(
        err.contains("no object near") && err.contains("the nearest, object"),
        "{err}"
    );
    let scene = demo_with(&dir, |t| {
        t.replace("[object]\n", "[object]\nid = 1\nnear = [0.6, -0.2, 0.8]\n")
    });
    let (code, _, err) = run(&["grasps", "--scene", &scene, "--cloud", &demo_cloud()]);
    assert_ne!(code, 0);
    assert!(
        err.contains("object.id") && err.contains("object.near"),
        "{err}"
    );
    // the scene's table 10 cm lower than the one in the cloud
    let scene = demo_with(&dir, |t| {
        t.replace("center = [0.7, 0.0, 0.725]", "center = [0.7, 0.0, 0.625]")
    });
    let (code, _, err) = run(&["grasps", "--scene", &scene, "--cloud", &demo_cloud()]);
    assert_ne!(code, 0);
    assert!(err.contains("is not in the cloud"), "{err}");
    // fit: an id that is not there, a point far from everything
    let (code, _, err) = run(&["fit", &demo_cloud(), "--object", "5"]);
    assert_ne!(code, 0);
    assert!(err.contains("there is no object 5"), "{err}");
    let (code, _, err) = run(&["fit", &demo_cloud(), "--near", "3,3,3"]);
    assert_ne!(code, 0);
    assert!(
        err.contains("no object near [3.000, 3.000, 3.000]"),
        "{err}"
    );
    let (code, _, err) = run(&["fit", &demo_cloud(), "--object", "0", "--near", "0,0,1"]);
    assert_eq!(code, 2, "{err}");
    // a cloud with no object on the table: the mug scan's table alone
    let scan = goalgrasp::io::read_cloud(Path::new(&mug_scan()), &Default::default()).unwrap();
    let copts = goalgrasp::sq_fit::cloud::CloudOptions {
        max_distance: 1.5,
        ..Default::default()
    };
    let seg = goalgrasp::sq_fit::cloud::segment(&scan.points, nalgebra::Point3::origin(), &copts)
        .unwrap();
    let table = seg.table.unwrap();
    let near_table: Vec<_> = scan
        .points
        .iter()
        .filter(|p| p.coords.norm() < 1.5 && table.signed_distance(p) < 0.008)
        .copied()
        .collect();
    let bare = dir.join("bare.pcd");
    goalgrasp::io::write_pcd(&bare, &near_table, Default::default()).unwrap();
    let (code, _, err) = run(&["objects", bare.to_str().unwrap(), "--max-range", "1.5"]);
    println!("{err}");
    assert_ne!(code, 0);
    assert!(
        err.contains("only a plane") || err.contains("no object"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_fit_of_the_background_is_refused_unless_allowed() {
    // PCL's mug scan: without a range limit the floor 2 m away is the largest
    // plane, and what stands on it is not one object
    let (code, _, err) = run(&["fit", &mug_scan()]);
    assert_ne!(code, 0);
    assert!(
        err.contains("is not one whole object") && err.contains("residual"),
        "{err}"
    );
    let f = json_of(&["fit", &mug_scan(), "--allow-partial", "--json"]);
    let refusals = f["refusals"].as_array().unwrap();
    assert!(refusals.iter().any(|r| r["measure"] == "residual"), "{f}");
    // within 1.5 m the table is found and the mug is fitted without a word
    let f = json_of(&["fit", &mug_scan(), "--max-range", "1.5", "--json"]);
    assert_eq!(f["object"], 0);
    assert_eq!(f["refusals"], serde_json::json!([]));
    assert!(f["residual"].as_f64().unwrap() < 0.01, "{f}");
    // the objects command lists the floor's objects with their refusals, and
    // within range only the mug
    let o = json_of(&["objects", &mug_scan(), "--json"]);
    assert!(
        !o["objects"][0]["refusals"].as_array().unwrap().is_empty(),
        "{o}"
    );
    assert_eq!(o["organized"], serde_json::json!([640, 480]));
    let o = json_of(&["objects", &mug_scan(), "--max-range", "1.5", "--json"]);
    assert_eq!(o["objects"].as_array().unwrap().len(), 1, "{o}");
    assert_eq!(o["objects"][0]["border_share"], 0.0);
}

#[test]
fn a_failed_plan_still_writes_what_it_saw() {
    let dir = scratch("failed");
    let scene = demo_with(&dir, |t| t.replace("[object]\n", "[object]\nid = 7\n"));
    let png = dir.join("plan.png");
    let mcap = dir.join("plan.mcap");
    let (code, _, err) = run(&[
        "plan",
        "--scene",
        &scene,
        "--cloud",
        &demo_cloud(),
        "--png",
        png.to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("there is no object 7"), "{err}");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // the recording holds the cloud, the objects by name and the reason
    let data = std::fs::read(&mcap).unwrap();
    let mut topics = std::collections::BTreeSet::new();
    let mut texts = String::new();
    for m in mcap::MessageStream::new(&data).unwrap() {
        let m = m.unwrap();
        topics.insert(m.channel.topic.clone());
        texts.push_str(&String::from_utf8_lossy(&m.data));
    }
    assert!(
        topics.contains("/cloud") && topics.contains("/objects"),
        "{topics:?}"
    );
    assert!(
        texts.contains("no plan: ") && texts.contains("object1"),
        "texts"
    );
    // `objects --png` draws them
    let opng = dir.join("objects.png");
    let (code, _, err) = run(&[
        "objects",
        &demo_cloud(),
        "--scene",
        &demo_scene(),
        "--png",
        opng.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(&std::fs::read(&opng).unwrap()[..4], b"\x89PNG");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_table_can_be_taken_from_the_cloud() {
    let dir = scratch("auto");
    let fixed = "[table]\nname = \"table\"\ncenter = [0.7, 0.0, 0.725]\nsize = [0.8, 1.2, 0.05]\n";
    let scene = demo_with(&dir, |t| {
        assert!(t.contains(fixed), "the demo's table section");
        t.replace(fixed, "[table]\nauto = true\n")
    });
    let p = json_of(&[
        "plan",
        "--scene",
        &scene,
        "--cloud",
        &demo_cloud(),
        "--json",
    ]);
    let t = &p["object"]["table"];
    println!("{t}");
    // the recorded table's top is 0.75 m; its footprint is the part in view
    assert!((t["top"].as_f64().unwrap() - 0.75).abs() < 0.003, "{t}");
    let size: Vec<f64> = serde_json::from_value(t["size"].clone()).unwrap();
    assert!(size[0] > 0.3 && size[1] > 0.3 && size[2] == 0.05, "{t}");
    assert!(
        p["grasp"].is_object(),
        "a plan on the table taken from the cloud"
    );
    // the same plan as on the scene's own table: the same object, fit and arm
    let q = json_of(&[
        "plan",
        "--scene",
        &demo_scene(),
        "--cloud",
        &demo_cloud(),
        "--json",
    ]);
    assert_eq!(p["superquadric"]["scale"], q["superquadric"]["scale"]);
    assert_eq!(p["arm"], q["arm"]);
    // auto with a size, or auto = false, is an error that says what to do
    let scene = demo_with(&dir, |t| {
        t.replace(fixed, "[table]\nauto = true\nsize = [1.0, 1.0, 0.05]\n")
    });
    let (code, _, err) = run(&["grasps", "--scene", &scene, "--cloud", &demo_cloud()]);
    assert_ne!(code, 0);
    assert!(err.contains("`size` cannot be given with it"), "{err}");
    let scene = demo_with(&dir, |t| t.replace(fixed, "[table]\nauto = false\n"));
    let (code, _, err) = run(&["grasps", "--scene", &scene, "--cloud", &demo_cloud()]);
    assert_ne!(code, 0);
    assert!(err.contains("set it to true"), "{err}");
    // a cloud without a table: the demo object's points alone (world frame)
    let g = json_of(&["objects", &demo_cloud(), "--scene", &demo_scene(), "--json"]);
    let top = g["table"]["offset"].as_f64().unwrap();
    let cloud = goalgrasp::io::read_cloud(Path::new(&demo_cloud()), &Default::default()).unwrap();
    let scene_obj = goalgrasp::Scene::from_file(Path::new(&demo_scene())).unwrap();
    let cam = scene_obj.camera_pose();
    let above: Vec<_> = cloud
        .points
        .iter()
        .map(|p| cam * p)
        .filter(|p| p.z > top + 0.01)
        .map(|p| cam.inverse() * p)
        .collect();
    let bare = dir.join("above.pcd");
    goalgrasp::io::write_pcd(&bare, &above, Default::default()).unwrap();
    let scene = demo_with(&dir, |t| t.replace(fixed, "[table]\nauto = true\n"));
    let (code, _, err) = run(&[
        "grasps",
        "--scene",
        &scene,
        "--cloud",
        bare.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("is to be taken from the cloud"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A cloud segmented elsewhere (PCL's milk scan, no table in it) in a scene
/// with a table: fitted without resting on it, and said so.
#[test]
fn a_cloud_without_its_table_is_fitted_with_a_warning() {
    let scene = format!("{ROOT}/tests/fixtures/milk_scene.toml");
    let cloud = format!("{DATA}/clouds/mcap/milk_pointcloud2.mcap");
    let g = json_of(&[
        "grasps", "--scene", &scene, "--cloud", &cloud, "--top", "1", "--json",
    ]);
    let w = g["object"]["warnings"].as_array().unwrap();
    assert!(w.iter().any(|c| c["measure"] == "no_table_seen"), "{w:?}");
}

//! `goalgrasp sim` (issue 19): the CLI replays the demo's plan through the
//! Python package `goalgrasp.sim` (MuJoCo) and reports its errors as the other
//! commands do. The replay tests run only where that package is importable:
//! with `GOALGRASP_PYTHON` set (scripts/test_python.sh sets it to the venv it
//! installed the wheel in) they must run; without it they skip, saying so,
//! when `python3` lacks the package. The missing-interpreter test always runs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("sim-{tag}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn goalgrasp(args: &[&str], python: Option<&str>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_goalgrasp"));
    cmd.args(args);
    if let Some(p) = python {
        cmd.env("GOALGRASP_PYTHON", p);
    }
    cmd.output().unwrap()
}

/// The interpreter to replay with, or None (test skipped) when the package is
/// not importable and no interpreter was named.
fn python() -> Option<String> {
    let named = std::env::var("GOALGRASP_PYTHON")
        .ok()
        .filter(|p| !p.is_empty());
    let py = named.clone().unwrap_or_else(|| "python3".into());
    let ok = Command::new(&py)
        .args(["-c", "import goalgrasp.sim, mujoco"])
        .output()
        .is_ok_and(|o| o.status.success());
    match (ok, named) {
        (true, _) => Some(py),
        (false, Some(p)) => panic!("GOALGRASP_PYTHON={p} cannot import goalgrasp.sim and mujoco"),
        (false, None) => {
            eprintln!("skipped: python3 cannot import goalgrasp.sim and mujoco (pip install 'goalgrasp[sim]')");
            None
        }
    }
}

fn demo_plan(tag: &str) -> PathBuf {
    let d = tmpdir(tag);
    let o = goalgrasp(&["demo", "--out", d.to_str().unwrap()], None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    d.join("plan.json")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn the_demo_plan_replays_and_places_the_object() {
    let Some(py) = python() else { return };
    let plan = demo_plan("demo");
    let scene = repo("assets/scenes/demo.toml");
    let o = goalgrasp(
        &["sim", s(&plan), "--scene", s(&scene), "--json"],
        Some(&py),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["placed"], true, "{v}");
    assert_eq!(v["lifted"], true, "{v}");
    assert_eq!(v["object_source"], "superquadric");
    assert!(v["position_error"].as_f64().unwrap() <= 0.02, "{v}");

    // A given mesh that is not watertight: the banana with its first triangle gone.
    let stl = std::fs::read(repo("../shared/data/meshes/ycb/011_banana.stl")).unwrap();
    let n = u32::from_le_bytes(stl[80..84].try_into().unwrap());
    let mut holed = stl[..80].to_vec();
    holed.extend_from_slice(&(n - 1).to_le_bytes());
    holed.extend_from_slice(&stl[84 + 50..]);
    let mesh = plan.with_file_name("holed.stl");
    std::fs::write(&mesh, holed).unwrap();
    let o = goalgrasp(
        &[
            "sim",
            s(&plan),
            "--scene",
            s(&scene),
            "--mesh",
            s(&mesh),
            "--json",
        ],
        Some(&py),
    );
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let e = v["error"].as_str().unwrap();
    assert!(e.contains("not watertight"), "{e}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: ") && err.contains("not watertight"),
        "{err}"
    );

    // A file that is not a plan JSON.
    let other = repo("assets/robots/panda_arm.urdf");
    let o = goalgrasp(&["sim", s(&other), "--scene", s(&scene)], Some(&py));
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("not JSON"), "{err}");
}

#[test]
fn a_missing_interpreter_says_how_to_install() {
    let plan = repo("assets/scenes/demo.toml");
    let o = goalgrasp(
        &["sim", s(&plan), "--scene", s(&plan), "--json"],
        Some("/nonexistent/python3"),
    );
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("pip install 'goalgrasp[sim]'"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["error"].as_str().unwrap().contains("GOALGRASP_PYTHON"));
}

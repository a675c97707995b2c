//! No recursion on user-controlled depth (issue 20): deeply nested URDF XML is
//! an error, not a stack overflow, in `goalgrasp urdf` and through a scene; a
//! 30,000-link chain prints its tree, in text linear in its length. The URDFs
//! are generated into a temporary directory.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("deep-{tag}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the binary to the end; fails the test past 30 s.
fn run(args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_goalgrasp"));
    cmd.args(args).stdin(Stdio::null());
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(cmd.output().unwrap());
    });
    rx.recv_timeout(Duration::from_secs(30))
        .unwrap_or_else(|_| panic!("{args:?} still running after 30 s"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A robot whose first link holds `depth` nested unknown elements.
fn nested_urdf(depth: usize) -> String {
    format!(
        r#"<robot name="deep"><link name="base">{}{}</link><link name="tip"/>
<joint name="j" type="revolute"><parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
        "<a>".repeat(depth),
        "</a>".repeat(depth)
    )
}

/// A serial chain of `n` links `l0 … l{n-1}` joined by revolute joints.
fn chain_urdf(n: usize) -> String {
    let mut s = String::from("<robot name=\"chain\">\n");
    for i in 0..n {
        s.push_str(&format!("<link name=\"l{i}\"/>\n"));
    }
    for i in 1..n {
        s.push_str(&format!(
            "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.01\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n",
            i - 1
        ));
    }
    s.push_str("</robot>\n");
    s
}

fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let f = d.join(name);
    std::fs::write(&f, text).unwrap();
    f
}

#[test]
fn deeply_nested_urdf_is_an_error_not_a_stack_overflow() {
    let d = tmpdir("nested");
    let text = nested_urdf(20_000);
    assert!(text.len() < 200_000);
    let f = write(&d, "nested.urdf", &text);
    let o = run(&["urdf", f.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("malformed URDF: elements nested more than 100 deep (line 1, `<a>`)"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");

    // Through a scene, with --json: the error as JSON too, exit 1.
    let scene = std::fs::read_to_string(repo("assets/scenes/demo.toml")).unwrap();
    let from = "urdf = \"embedded:bimanual\"";
    assert!(scene.contains(from));
    let scene = write(
        &d,
        "scene.toml",
        &scene.replace(from, &format!("urdf = {:?}", f.to_str().unwrap())),
    );
    let cloud = repo("assets/scenes/demo.mcap");
    let o = run(&[
        "plan",
        "--scene",
        scene.to_str().unwrap(),
        "--cloud",
        cloud.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains("elements nested more than 100 deep"),
        "{v}"
    );

    // At the limit it still parses (the unknown elements are ignored).
    let ok = write(&d, "ok.urdf", &nested_urdf(98));
    let o = run(&["urdf", ok.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Markup in comments, CDATA and attribute values does not count as nesting.
    let tricky = nested_urdf(0).replace(
        "<link name=\"tip\"/>",
        &format!(
            "<!-- {} --><link name=\"tip\"><visual name=\"{}\"><geometry><box size=\"1 1 1\"/></geometry></visual></link>",
            "<a>".repeat(500),
            "&lt;b&gt;".repeat(10)
        ),
    );
    let t = write(&d, "tricky.urdf", &tricky);
    let o = run(&["urdf", t.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_thirty_thousand_link_chain_prints_in_linear_text() {
    let d = tmpdir("chain");
    let n = 30_000;
    let f = write(&d, "chain.urdf", &chain_urdf(n));
    let o = run(&["urdf", f.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    let last = format!(
        "child({}):  l{}  via revolute joint `j{}`",
        n - 1,
        n - 1,
        n - 1
    );
    assert!(
        out.contains(&last),
        "{}",
        &out[out.len().saturating_sub(500)..]
    );
    assert!(out.contains(&format!("l0 -> l{}: {} movable joints", n - 1, n - 1)));
    // Indentation stops at 16 levels: about 130 bytes a line, not 4 × depth more.
    assert!(out.len() < n * 150, "{} bytes", out.len());
    let deep = out.lines().find(|l| l.contains("child(20000):")).unwrap();
    assert_eq!(deep.len() - deep.trim_start().len(), 4 * 16);
    // The first levels are indented as before.
    assert!(out.contains("\n        child(2):  l2  via revolute joint `j2`"));
}

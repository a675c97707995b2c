//! Messages (issue 20): error lines are cut and their control characters
//! escaped; `ik` takes slightly non-orthonormal rotations and answers the good
//! poses of a batch with a bad one.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("messages-{tag}"));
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

#[test]
fn error_lines_are_cut_and_control_characters_escaped() {
    let d = tmpdir("messages");
    // A TOML error on a 300 kB line quoted whole before.
    let long = format!("{}\nx = [{}]", demo(), "[".repeat(300_000));
    let f = d.join("long.toml");
    std::fs::write(&f, long).unwrap();
    let cloud = repo("assets/scenes/demo.mcap");
    let o = run(
        &[
            "plan",
            "--scene",
            f.to_str().unwrap(),
            "--cloud",
            cloud.to_str().unwrap(),
        ],
        "",
    );
    let line = assert_error(&o, &["characters left out"]);
    assert!(
        line.chars().count() < 1100,
        "{} chars",
        line.chars().count()
    );
    // ESC and CR in a name reach the message escaped, on one line (the
    // unknown tip link is shown as given, not Debug-quoted).
    let text = demo().replace(
        "tip = \"left_panda_hand_tcp\"",
        "tip = \"left\\u001b[31m\\rtcp\"",
    );
    let f = d.join("esc.toml");
    std::fs::write(&f, text).unwrap();
    let o = run(
        &[
            "plan",
            "--scene",
            f.to_str().unwrap(),
            "--cloud",
            cloud.to_str().unwrap(),
            "--json",
        ],
        "",
    );
    let line = assert_error(&o, &["left\\u{1b}[31m\\rtcp"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains('\x1b') && !err.contains('\r'), "{err:?}");
    assert!(line.contains("arm `left`"), "{line}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains("left\\u{1b}[31m\\rtcp"),
        "{v}"
    );
}

#[test]
fn ik_takes_rounded_rotations_and_answers_the_good_poses_of_a_bad_batch() {
    let urdf = repo("assets/robots/panda_arm.urdf");
    let chain = [
        "--urdf",
        urdf.to_str().unwrap(),
        "--base",
        "panda_link0",
        "--tip",
        "panda_hand_tcp",
        "--json",
    ];
    // A reachable pose from fk (away from the wrist singularity), its entries
    // rounded to 5 decimals: |RᵀR − I| between 1e-6 (what kinematics takes)
    // and 1e-4.
    let mut fk = vec!["fk"];
    fk.extend_from_slice(&chain);
    let o = run(&fk, "[[0.3, -0.5, 0.2, -2.0, 0.4, 1.8, 0.6]]");
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let pose: Vec<Vec<f64>> = (0..4)
        .map(|r| {
            (0..4)
                .map(|c| (v[0]["pose"][r][c].as_f64().unwrap() * 1e5).round() / 1e5)
                .collect()
        })
        .collect();
    let r = nalgebra::Matrix3::from_fn(|i, j| pose[i][j]);
    let off = (r.transpose() * r - nalgebra::Matrix3::identity())
        .abs()
        .max();
    assert!(off > 1e-6 && off < 1e-4, "{off}");
    let rounded = serde_json::to_string(&pose).unwrap();
    let bad = "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]]";
    let skewed = "[[1,0.01,0,0.3],[0,1,0,0],[0,0,1,0.5],[0,0,0,1]]";
    let mut ik = vec!["ik"];
    ik.extend_from_slice(&chain);
    // The rounded pose alone is solved.
    let o = run(&ik, &format!("[{rounded}]"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v[0]["q"].is_array(), "{v}");
    // With bad poses beside it: every entry answered, the command fails
    // naming the first bad one (as `motion` does with failed requests).
    let o = run(&ik, &format!("[{rounded}, {bad}, {skewed}, {rounded}]"));
    let line = assert_error(&o, &["2 of 4 poses invalid; pose 1: invalid pose"]);
    assert!(line.contains("last row"), "{line}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = v.as_array().unwrap();
    assert_eq!(r.len(), 4);
    assert!(r[0]["q"].is_array(), "{}", r[0]);
    // Answered, whatever the seed gives: no error.
    assert!(r[3].get("error").is_none(), "{}", r[3]);
    assert!(r[1]["q"].is_null());
    assert!(
        r[1]["error"]
            .as_str()
            .unwrap()
            .starts_with("pose 1: invalid pose"),
        "{}",
        r[1]
    );
    // 1e-2 off orthonormal is no rounding: refused, named.
    assert!(
        r[2]["error"].as_str().unwrap().contains("not orthonormal"),
        "{}",
        r[2]
    );
}

/// A reader who closes the pipe early (`goalgrasp fk ... | head -c 100`) ends the
/// command quietly: no panic message, no backtrace (Rust's println! panicked on
/// the broken pipe), exit code 141 as a shell reports a tool SIGPIPE ended.
#[test]
fn a_closed_stdout_ends_the_command_without_a_panic() {
    use std::io::Read as _;
    let q = format!(
        "[{}]",
        vec!["[0.1,0.2,0.3,-1.5,0.1,1.8,0.4]"; 20_000].join(",")
    );
    let urdf = repo("assets/robots/panda_arm.urdf");
    let mut child = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(["fk", "--urdf", urdf.to_str().unwrap()])
        .args(["--base", "panda_link0", "--tip", "panda_hand_tcp", "--json"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let feed = std::thread::spawn(move || {
        let _ = stdin.write_all(q.as_bytes());
    });
    let mut first = [0u8; 100];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap();
    // the stdout handle is dropped here: the rest of the answer has no reader
    let out = child.wait_with_output().unwrap();
    feed.join().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        first.starts_with(b"[{"),
        "{:?}",
        String::from_utf8_lossy(&first)
    );
    assert!(err.is_empty(), "{err}");
    assert_eq!(out.status.code(), Some(141), "{:?}", out.status);
}

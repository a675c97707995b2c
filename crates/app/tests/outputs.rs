//! Atomic outputs (issue 20): every file `plan` and `demo` write is staged
//! under a unique name and renamed into place only when the whole command has
//! succeeded; inputs, FIFOs and missing directories are refused before any
//! work. These run the `goalgrasp` binary, several at once where the issue
//! found corrupt files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("outputs-{tag}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn scene() -> PathBuf {
    repo("assets/scenes/demo.toml")
}

fn cloud() -> PathBuf {
    repo("assets/scenes/demo.mcap")
}

fn spawn(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Runs to the end, killing it (and failing) past `limit`.
fn run_within(args: &[&str], limit: Duration) -> Output {
    let mut child = spawn(args);
    let t = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t.elapsed() > limit {
            child.kill().unwrap();
            let _ = child.wait();
            panic!("{args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 1 with one `error:` line that contains every needle.
fn assert_refused(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    for n in needles {
        assert!(lines[0].contains(n), "`{n}` not in {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// The MCAP is complete: its summary (written last) reads and its messages parse.
fn assert_complete_mcap(path: &Path) -> usize {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .expect("a summary");
    assert!(summary.stats.is_some());
    let mut n = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        m.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        n += 1;
    }
    assert!(n > 100, "{n} messages");
    n
}

/// A complete PNG: the signature, and the IEND chunk at the very end.
fn assert_complete_png(path: &Path) {
    let b = std::fs::read(path).unwrap();
    assert!(
        b.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{}: not a PNG",
        path.display()
    );
    assert!(b.len() > 10_000, "{}: {} bytes", path.display(), b.len());
    assert_eq!(&b[b.len() - 8..b.len() - 4], b"IEND", "{}", path.display());
}

/// The pictures are the same plan's: the same size and the same pixels below
/// the title, whose second line holds the planning's wall-clock times.
fn assert_same_picture_but_timings(a: &[u8], b: &[u8]) {
    let a = image::load_from_memory(a).expect("a PNG").to_rgb8();
    let b = image::load_from_memory(b).expect("a PNG").to_rgb8();
    assert_eq!(
        a.dimensions(),
        b.dimensions(),
        "PNG size differs from a single run's"
    );
    let differ: Vec<u32> = a
        .enumerate_pixels()
        .filter(|(x, y, p)| b.get_pixel(*x, *y) != *p)
        .map(|(_, y, _)| y)
        .collect();
    assert!(
        differ.iter().all(|&y| y < 100),
        "PNG differs from a single run's in {} pixels, down to row {:?}",
        differ.len(),
        differ.iter().max()
    );
}

/// No staged file is left beside the outputs.
fn assert_no_temporaries(dir: &Path) {
    let left: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn concurrent_plans_on_the_same_outputs_each_leave_a_complete_file() {
    let d = tmpdir("concurrent");
    let (mcap, png) = (d.join("same.mcap"), d.join("same.png"));
    let (scene, cloud) = (scene(), cloud());
    let args = [
        "plan",
        "--scene",
        s(&scene),
        "--cloud",
        s(&cloud),
        "--mcap",
        s(&mcap),
        "--png",
        s(&png),
    ];
    // A single run's files, the reference every concurrent run must match.
    let one = run_within(&args, Duration::from_secs(120));
    assert!(one.status.success(), "{}", stderr(&one));
    let (ref_mcap, ref_png) = (std::fs::read(&mcap).unwrap(), std::fs::read(&png).unwrap());
    let children: Vec<_> = (0..4).map(|_| spawn(&args)).collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_complete_mcap(&mcap);
    assert_complete_png(&png);
    // The plan is deterministic: whichever run renamed last, its file is the single run's.
    assert!(
        std::fs::read(&mcap).unwrap() == ref_mcap,
        "MCAP differs from a single run's"
    );
    assert_same_picture_but_timings(&std::fs::read(&png).unwrap(), &ref_png);
    assert_no_temporaries(&d);
}

#[test]
fn concurrent_demos_into_one_directory_each_leave_complete_files() {
    let d = tmpdir("demo");
    let out = d.join("out");
    let children: Vec<_> = (0..3).map(|_| spawn(&["demo", "--out", s(&out)])).collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_complete_mcap(&out.join("plan.mcap"));
    assert_complete_png(&out.join("plan.png"));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("plan.json")).unwrap()).unwrap();
    assert!(json["grasp"].is_object());
    assert_no_temporaries(&out);
}

#[test]
fn a_failing_plan_overwrites_nothing_and_leaves_nothing() {
    let d = tmpdir("keep");
    let keep = d.join("keep.mcap");
    std::fs::write(&keep, b"precious").unwrap();
    let nodir = d.join("nodir/p.png");
    let o = run_within(
        &[
            "plan",
            "--scene",
            s(&scene()),
            "--cloud",
            s(&cloud()),
            "--mcap",
            s(&keep),
            "--png",
            s(&nodir),
            "--json",
        ],
        Duration::from_secs(60),
    );
    assert_refused(&o, &["p.png", "nodir", "does not exist"]);
    let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(out["error"].as_str().unwrap().contains("does not exist"));
    assert_eq!(std::fs::read(&keep).unwrap(), b"precious");
    assert!(!d.join("nodir").exists());
    assert_no_temporaries(&d);

    // A plan that fails after its outputs were checked (an empty cloud) leaves them as they were.
    let empty = d.join("empty.npy");
    goalgrasp::io::write_npy(&empty, &[]).unwrap();
    let png = d.join("p.png");
    let o = run_within(
        &[
            "plan",
            "--scene",
            s(&scene()),
            "--cloud",
            s(&empty),
            "--mcap",
            s(&keep),
            "--png",
            s(&png),
        ],
        Duration::from_secs(60),
    );
    assert_refused(&o, &["empty point cloud"]);
    assert_eq!(std::fs::read(&keep).unwrap(), b"precious");
    assert!(!png.exists());
    assert_no_temporaries(&d);
}

#[test]
fn an_output_that_is_an_input_is_refused() {
    let d = tmpdir("input");
    let input = d.join("in.mcap");
    std::fs::copy(cloud(), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let link = d.join("link.mcap");
    std::fs::hard_link(&input, &link).unwrap();
    let scene_copy = d.join("scene.toml");
    std::fs::copy(scene(), &scene_copy).unwrap();
    let cases: [(&str, PathBuf, &str); 4] = [
        ("--mcap", input.clone(), "--cloud"),
        ("--mcap", d.join(".").join("in.mcap"), "--cloud"),
        ("--png", link.clone(), "--cloud"),
        ("--png", scene_copy.clone(), "--scene"),
    ];
    for (flag, out, what) in &cases {
        let o = run_within(
            &[
                "plan",
                "--scene",
                s(&scene_copy),
                "--cloud",
                s(&input),
                flag,
                s(out),
            ],
            Duration::from_secs(60),
        );
        assert_refused(&o, &["is also an input", what]);
    }
    assert_eq!(std::fs::read(&input).unwrap(), before);
    // The same file twice as outputs.
    let o = run_within(
        &[
            "plan",
            "--scene",
            s(&scene()),
            "--cloud",
            s(&cloud()),
            "--mcap",
            s(&d.join("x.out")),
            "--png",
            s(&d.join("./x.out")),
        ],
        Duration::from_secs(60),
    );
    assert_refused(&o, &["same output file"]);
    assert!(!d.join("x.out").exists());
}

#[test]
fn a_fifo_or_a_directory_as_output_is_refused_without_blocking() {
    let d = tmpdir("fifo");
    let fifo = d.join("out.mcap");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    // Opening the FIFO for writing would block until a reader comes: 30 s means it did.
    let o = run_within(
        &[
            "plan",
            "--scene",
            s(&scene()),
            "--cloud",
            s(&cloud()),
            "--mcap",
            s(&fifo),
        ],
        Duration::from_secs(30),
    );
    assert_refused(&o, &["out.mcap", "FIFO", "not a regular file"]);
    let o = run_within(&["demo", "--out", s(&d)], Duration::from_secs(30));
    // demo's directory exists and holds no FIFO: it writes; a FIFO plan.mcap is refused.
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_file(d.join("plan.mcap")).unwrap();
    assert!(Command::new("mkfifo")
        .arg(d.join("plan.mcap"))
        .status()
        .unwrap()
        .success());
    let json_before = std::fs::read(d.join("plan.json")).unwrap();
    let o = run_within(&["demo", "--out", s(&d)], Duration::from_secs(30));
    assert_refused(&o, &["plan.mcap", "FIFO"]);
    assert_eq!(std::fs::read(d.join("plan.json")).unwrap(), json_before);
    let o = run_within(
        &[
            "plan",
            "--scene",
            s(&scene()),
            "--cloud",
            s(&cloud()),
            "--png",
            s(&d),
        ],
        Duration::from_secs(30),
    );
    assert_refused(&o, &["output"]);
    assert_no_temporaries(&d);
}

#[test]
fn png_is_png_whatever_the_name() {
    let d = tmpdir("png");
    for name in ["picture.gif", "noextension", "x.jpg"] {
        let p = d.join(name);
        let o = run_within(
            &[
                "plan",
                "--scene",
                s(&scene()),
                "--cloud",
                s(&cloud()),
                "--png",
                s(&p),
            ],
            Duration::from_secs(120),
        );
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert_complete_png(&p);
    }
    assert_no_temporaries(&d);
}

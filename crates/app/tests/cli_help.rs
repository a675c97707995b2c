//! One CLI (issue 21): every command's `--help` ends with an example, and the
//! example runs as printed; negative numbers reach every option; a flag given
//! twice, a vector of the wrong length and a bad number name their flag; the
//! study's progress bar stays off a non-terminal stderr.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_goalgrasp")
}

fn run(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(repo(""))
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

/// The commands `goalgrasp --help` lists (all but `help`).
fn commands() -> Vec<String> {
    let o = run(&["--help"]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let list: Vec<String> = text
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect();
    assert!(list.len() >= 11, "{text}");
    list
}

/// The example lines at the end of a help text.
fn examples(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Example"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .map(|l| l.trim().to_string())
        .collect()
}

fn has_goalgrasp_sim() -> bool {
    Command::new(std::env::var("GOALGRASP_PYTHON").unwrap_or_else(|_| "python3".into()))
        .args(["-c", "import goalgrasp.sim as s; s._mujoco()"])
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn every_command_ends_its_help_with_an_example_that_runs() {
    let work = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli-help-examples");
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    // the examples read a checkout's assets/
    #[cfg(unix)]
    std::os::unix::fs::symlink(repo("assets"), work.join("assets")).unwrap();
    #[cfg(not(unix))]
    return;
    let bin_dir = Path::new(bin()).parent().unwrap().to_path_buf();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let sim = has_goalgrasp_sim();
    let mut ran = 0;
    for cmd in commands() {
        let mut args = vec![cmd.as_str()];
        if cmd == "experiment" {
            args.push("paper");
        }
        args.push("--help");
        let o = run(&args);
        assert!(o.status.success(), "{args:?}");
        let help = String::from_utf8_lossy(&o.stdout).into_owned();
        let lines = examples(&help);
        assert!(
            !lines.is_empty(),
            "`{}` has no example:\n{help}",
            args.join(" ")
        );
        for line in lines {
            assert!(line.starts_with("goalgrasp ") || line.contains("| goalgrasp "));
            if line.starts_with("goalgrasp sim") && !sim {
                continue;
            }
            let o = Command::new("sh")
                .args(["-c", &line])
                .current_dir(&work)
                .env("PATH", &path)
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(o.status.success(), "`{line}` failed: {err}");
            if line.ends_with("--json") {
                let out = String::from_utf8_lossy(&o.stdout);
                serde_json::from_str::<serde_json::Value>(&out)
                    .unwrap_or_else(|e| panic!("`{line}` printed no JSON ({e}): {out}"));
            }
            ran += 1;
        }
    }
    assert!(ran >= 11, "{ran} examples ran");
    // the files the examples say they write
    for f in [
        "plan.png",
        "plan.mcap",
        "objects.png",
        "plan.json",
        "out/plan.png",
    ] {
        assert!(work.join(f).is_file(), "{f}");
    }
}

/// Exit 1 or 2 (clap's usage errors), with every needle on stderr.
fn assert_refused(args: &[&str], needles: &[&str]) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "{args:?}: {:?} {err}",
        o.status
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in {err}");
    }
}

#[test]
fn a_flag_given_twice_names_the_flag() {
    let scene = "assets/scenes/demo.toml";
    let cloud = "assets/scenes/demo.mcap";
    for (args, flag) in [
        (
            vec!["plan", "--scene", scene, "--scene", scene, "--cloud", cloud],
            "--scene",
        ),
        (
            vec![
                "plan", "--scene", scene, "--cloud", cloud, "--seed", "1", "--seed", "2",
            ],
            "--seed",
        ),
        (
            vec![
                "grasps", "--scene", scene, "--cloud", cloud, "--top", "1", "--top", "2",
            ],
            "--top",
        ),
        (
            vec!["fit", cloud, "--camera", "0,0,0", "--camera", "1,1,1"],
            "--camera",
        ),
        (
            vec!["fit", cloud, "--max-range", "1", "--max-range", "2"],
            "--max-range",
        ),
        (
            vec![
                "fk",
                "--urdf",
                "embedded:panda_arm",
                "--urdf",
                "embedded:panda_arm",
                "--base",
                "panda_link0",
                "--tip",
                "panda_hand_tcp",
            ],
            "--urdf",
        ),
        (
            vec![
                "experiment",
                "paper",
                "--runs",
                "1",
                "--runs",
                "2",
                "--no-files",
            ],
            "--runs",
        ),
    ] {
        assert_refused(&args, &[flag, "cannot be used multiple times"]);
    }
}

#[test]
fn vectors_and_numbers_name_their_flag_and_what_it_expected() {
    let cloud = "assets/scenes/demo.mcap";
    let chain = [
        "motion",
        "--urdf",
        "embedded:panda_arm",
        "--base",
        "panda_link0",
        "--tip",
        "panda_hand_tcp",
    ];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        chain.iter().copied().chain(extra.iter().copied()).collect()
    };
    for (args, needles) in [
        (
            vec!["fit", cloud, "--camera", "1,2"],
            vec!["--camera", "three finite numbers X,Y,Z"],
        ),
        (
            vec!["fit", cloud, "--near", "-0.1,0.2"],
            vec!["--near", "three finite numbers X,Y,Z"],
        ),
        (
            vec!["objects", cloud, "--camera", "-1,2,3,4"],
            vec!["--camera", "three finite numbers X,Y,Z"],
        ),
        (
            with(&["--box", "a,1,2"]),
            vec!["--box", "NAME,CX,CY,CZ,HX,HY,HZ", "got 3"],
        ),
        (
            with(&["--max-acceleration", "1,2"]),
            vec![
                "--max-acceleration",
                "2 values",
                "7 joints",
                "one per joint",
            ],
        ),
        // negative numbers are taken as values, then meet their own range check
        (
            vec!["fit", cloud, "--max-range", "-1", "--json"],
            vec!["--max-range -1", "must be > 0"],
        ),
        (
            with(&["--velocity-scale", "-0.5"]),
            vec!["--velocity-scale", "velocity_scale"],
        ),
        (
            with(&["--max-acceleration", "-1"]),
            vec!["--max-acceleration", "max_acceleration"],
        ),
        (
            vec![
                "sim",
                "plan.json",
                "--scene",
                "assets/scenes/demo.toml",
                "--mass",
                "-1",
            ],
            vec!["--mass -1", "must be finite and > 0"],
        ),
        (
            vec!["experiment", "paper", "--runs", "-1", "--no-files"],
            vec!["'-1'", "--runs"],
        ),
    ] {
        assert_refused(&args, &needles);
    }
}

#[test]
fn the_progress_bar_stays_off_a_stderr_that_is_not_a_terminal() {
    // stderr is a pipe here: --progress asks for the bar, the pipe gets none
    let o = run(&[
        "experiment",
        "paper",
        "--runs",
        "1",
        "--scenario",
        "0",
        "--no-files",
        "--json",
        "--progress",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("scenarios"), "a bar on a pipe: {err}");
    assert!(err.trim().is_empty(), "{err}");
    serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap();
    assert_refused(
        &["experiment", "paper", "--progress", "--no-progress"],
        &["--progress", "cannot be used with"],
    );
}

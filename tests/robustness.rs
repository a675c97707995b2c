//! Robustness: every bad input of the catalogue in `docs/robustness.md`, through
//! the public API and the `goalgrasp` binary. Each must end in a clear error (one
//! that names the problem) and a non-zero exit, never a panic, a hang or an
//! unbounded allocation. Also: a bounded random-mutation pass over the real seed
//! files (a cheap stand-in that runs in CI; `scripts/fuzz.sh` does the
//! coverage-guided fuzzing), and a property test of IK-BiRRT on the embedded Panda
//! among random boxes (birrt's `Validity` for `CollisionWorld`).
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};

use goalgrasp::birrt::{check_path, plan, Goal, PlannerOptions, Space};
use goalgrasp::grasp_gen::Hand;
use goalgrasp::io::{read_cloud_bytes, write_npy, CloudFormat, ReadOptions};
use goalgrasp::kinematics::{
    CollisionOptions, CollisionWorld, Geometry, Model, Obstacle, PackageRoots, RobotDescription,
};
use goalgrasp::Scene;
use nalgebra::{Isometry3, Point3, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A path in the repository. These tests belong to goalgrasp-app (crates/app),
/// whose manifest is two levels below the repository's root.
fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn shared(rel: &str) -> PathBuf {
    repo("../shared/data").join(rel)
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("robustness-{tag}"));
    std::fs::create_dir_all(&d).unwrap();
    d
}

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn cli(args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(args)
        .output()
        .unwrap();
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// A clean failure: exit code 1, no panic, `error: ` on stderr naming the problem
/// (every needle, case-insensitively), and with `--json` the same as `{"error": …}`.
fn assert_clean_failure(r: &Run, what: &str, needles: &[&str]) -> String {
    assert_eq!(
        r.code, 1,
        "{what}: exit code {}\nstdout: {}\nstderr: {}",
        r.code, r.stdout, r.stderr
    );
    for bad in ["panicked", "internal error", "RUST_BACKTRACE"] {
        assert!(
            !r.stderr.contains(bad),
            "{what}: {bad} in stderr: {}",
            r.stderr
        );
    }
    let line = r
        .stderr
        .lines()
        .find(|l| l.starts_with("error: "))
        .unwrap_or_else(|| panic!("{what}: no `error: ` line in stderr: {}", r.stderr));
    let msg = line.to_lowercase();
    for n in needles {
        assert!(
            msg.contains(&n.to_lowercase()),
            "{what}: `{n}` not in the error: {line}"
        );
    }
    if let Some(first) = r.stdout.lines().next() {
        let v: serde_json::Value = serde_json::from_str(first)
            .unwrap_or_else(|e| panic!("{what}: stdout is not JSON ({e}): {}", r.stdout));
        assert_eq!(
            v["error"].as_str().map(|s| s.to_lowercase()),
            Some(msg.trim_start_matches("error: ").to_string()),
            "{what}"
        );
    }
    eprintln!("{what}: {line}");
    line.to_string()
}

fn npy_file(dir: &Path, name: &str, pts: &[Point3<f64>]) -> PathBuf {
    let p = dir.join(name);
    write_npy(&p, pts).unwrap();
    p
}

fn fit_json(path: &Path) -> Run {
    cli(&["fit", path.to_str().unwrap(), "--json"])
}

// ---------------------------------------------------------------- degenerate clouds

#[test]
fn fit_cli_rejects_degenerate_clouds_by_name() {
    let d = tmpdir("degenerate");
    let p = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
    type Case<'a> = (&'a str, Vec<Point3<f64>>, &'a [&'a str]);
    let cases: Vec<Case> = vec![
        ("empty", vec![], &["no points"]),
        ("one_point", vec![p(0.1, 0.2, 0.5)], &["no object cluster"]),
        (
            "all_nan",
            vec![p(f64::NAN, 0.0, 0.5); 100],
            &["all 100 points are non-finite"],
        ),
        (
            "all_inf",
            vec![p(f64::INFINITY, f64::NEG_INFINITY, 0.5); 100],
            &["all 100 points are non-finite"],
        ),
        (
            "duplicates",
            vec![p(0.1, 0.2, 0.5); 1000],
            &["no object cluster"],
        ),
        (
            "collinear",
            (0..1000).map(|i| p(i as f64 * 1e-3, 0.0, 0.5)).collect(),
            &["degenerate", "rank 1", "collinear"],
        ),
        (
            "coplanar",
            (0..900)
                .map(|i| p((i % 30) as f64 * 3e-3, (i / 30) as f64 * 3e-3, 0.5))
                .collect(),
            &["degenerate", "rank 2", "coplanar"],
        ),
    ];
    for (name, pts, needles) in cases {
        let f = npy_file(&d, &format!("{name}.npy"), &pts);
        assert_clean_failure(&fit_json(&f), name, needles);
    }
}

/// NaN and infinite points mixed into a good cloud are dropped and counted.
#[test]
fn fit_cli_drops_non_finite_points_and_says_how_many() {
    let d = tmpdir("mixed");
    let sq = goalgrasp::sq_fit::Superquadric::new(
        Isometry3::translation(0.0, 0.0, 0.6),
        Vector3::new(0.03, 0.04, 0.05),
        [0.5, 1.0],
    )
    .unwrap();
    let mut pts: Vec<_> = sq.sample(0.004).iter().map(|s| s.point).collect();
    let good = pts.len();
    pts.extend([Point3::new(f64::NAN, 0.0, 0.0); 300]);
    pts.extend([Point3::new(0.0, f64::INFINITY, 0.0); 200]);
    let r = fit_json(&npy_file(&d, "mixed.npy", &pts));
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(r.stdout.trim()).unwrap();
    assert_eq!(v["dropped_nonfinite"], 500);
    assert!(v["object_points"].as_u64().unwrap() as usize <= good);
}

/// A cloud of only a table (a noisy plane, nothing on it) is rejected up front,
/// wherever the camera is, and with `--no-table` too (then the one cluster is flat).
#[test]
fn fit_cli_rejects_a_table_only_cloud() {
    let d = tmpdir("table");
    let mut rng = StdRng::seed_from_u64(1);
    let pts: Vec<_> = (0..5000)
        .map(|_| {
            Point3::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                0.7 + rng.random_range(-0.002..0.002),
            )
        })
        .collect();
    let f = npy_file(&d, "table.npy", &pts);
    let only = ["the cloud holds only a plane (the table): no object stands on it"];
    assert_clean_failure(&fit_json(&f), "table only", &only);
    let path = f.to_str().unwrap();
    for cam in ["0,0,1.5", "1.5,0.2,0.9", "0,0,0"] {
        let r = cli(&["fit", path, "--camera", cam, "--json"]);
        assert_clean_failure(&r, &format!("table only, camera {cam}"), &only);
    }
    let r = cli(&["fit", path, "--no-table", "--json"]);
    assert_clean_failure(
        &r,
        "table only, --no-table",
        &["the object cluster is flat", "a table with nothing on it"],
    );
}

/// The demo recording with everything above the table top removed, and other
/// degenerate clouds, through `goalgrasp plan` on the demo scene.
#[test]
fn plan_cli_on_degenerate_clouds_is_a_clear_error() {
    let d = tmpdir("plan-clouds");
    let scene = Scene::from_toml_str(goalgrasp::assets::DEMO_SCENE_TOML, Path::new(".")).unwrap();
    let cam = scene.camera_pose();
    let all = read_cloud_bytes(
        goalgrasp::assets::DEMO_MCAP,
        CloudFormat::Mcap,
        &ReadOptions::default(),
    )
    .unwrap()
    .finite_points();
    let top = 0.725 + 0.025;
    let table: Vec<_> = all
        .iter()
        .filter(|p| (cam * *p).z < top + 0.005)
        .copied()
        .collect();
    assert!(
        table.len() > 1000 && table.len() < all.len(),
        "{}",
        table.len()
    );
    let scene_path = repo("assets/scenes/demo.toml");
    let plan = |name: &str, pts: &[Point3<f64>]| {
        let f = npy_file(&d, name, pts);
        cli(&[
            "plan",
            "--scene",
            scene_path.to_str().unwrap(),
            "--cloud",
            f.to_str().unwrap(),
            "--json",
        ])
    };
    assert_clean_failure(
        &plan("table_only.npy", &table),
        "table only",
        &["fit: the cloud holds only a plane (the table): no object stands on it"],
    );
    assert_clean_failure(
        &plan("empty.npy", &[]),
        "empty",
        &["fit:", "empty point cloud"],
    );
    assert_clean_failure(
        &plan("nan.npy", &[Point3::new(f64::NAN, 0.0, 0.0); 50]),
        "all NaN",
        &["fit:", "all 50 points are non-finite"],
    );
    let line = assert_clean_failure(&plan("one.npy", &all[..1]), "one point", &["fit:"]);
    eprintln!("{line}");
}

// ---------------------------------------------------------------- files

/// Truncated and corrupt files of each format, through the CLI.
#[test]
fn fit_cli_rejects_truncated_and_corrupt_files_of_each_format() {
    let d = tmpdir("files");
    let seeds = [
        ("ply", repo("tests/fixtures/clouds/faces_first_be.ply")),
        ("pcd", shared("clouds/pcd/milk_color.pcd")),
        ("npy", repo("tests/fixtures/clouds/grid_f8.npy")),
        ("mcap", shared("clouds/mcap/milk_pointcloud2.mcap")),
    ];
    for (ext, src) in seeds {
        let bytes = std::fs::read(&src).unwrap();
        // truncated: the first 60 % of the file
        let cut = d.join(format!("truncated.{ext}"));
        std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
        let line = assert_clean_failure(&fit_json(&cut), &format!("truncated {ext}"), &[]);
        assert!(
            line.contains(&ext.to_uppercase()) && line.contains("truncated"),
            "truncated {ext}: {line}"
        );
        // corrupt: the magic / first header keyword overwritten
        let mut bad = bytes.clone();
        let at = match ext {
            "pcd" => bad.windows(7).position(|w| w == b"VERSION").unwrap(),
            _ => 0,
        };
        bad[at..at + 4].copy_from_slice(b"\0\xff\0\xff");
        let corrupt = d.join(format!("corrupt.{ext}"));
        std::fs::write(&corrupt, &bad).unwrap();
        let line = assert_clean_failure(&fit_json(&corrupt), &format!("corrupt {ext}"), &[]);
        assert!(line.contains(&ext.to_uppercase()), "corrupt {ext}: {line}");
    }
    // neither extension nor content says what it is
    let junk = d.join("junk.bin");
    std::fs::write(&junk, b"hello").unwrap();
    assert_clean_failure(&fit_json(&junk), "junk", &["unknown point-cloud format"]);
    let missing = d.join("does_not_exist.ply");
    assert_clean_failure(
        &fit_json(&missing),
        "missing",
        &["cannot access", "no such file"],
    );
}

/// Found by the `cloud_mcap` fuzz target (2026-12-12), minimized to 50 bytes:
/// an attachment record shorter than its header plus CRC. mcap 0.26's
/// `parse_record` slices `body[header_len..body.len() - 4]` unchecked
/// (`read.rs:176`) and panicked in every build profile. Fixed in
/// crates/io/src/mcap_in.rs by parsing only the records the reader uses (schema,
/// channel, message).
#[test]
fn mcap_short_attachment_record_is_skipped_not_a_panic() {
    let b = std::fs::read(repo(
        "fuzz/regressions/cloud_mcap/short-attachment-record.mcap",
    ))
    .unwrap();
    let e = read_cloud_bytes(&b, CloudFormat::Mcap, &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("MCAP"), "{e}");
    let d = tmpdir("mcap-attachment");
    let f = d.join("short-attachment.mcap");
    std::fs::write(&f, &b).unwrap();
    assert_clean_failure(&fit_json(&f), "short attachment", &["malformed MCAP data"]);
}

/// Found by the `cloud_mcap` fuzz target (2026-12-12, 26 s in), minimized to
/// 73 bytes: an uncompressed chunk whose inner record is longer than the chunk.
/// mcap 0.26's `LinearReader` subtracts the record's length from the chunk's
/// remaining bytes unchecked (`sans_io/linear_reader.rs:745`): with overflow
/// checks (debug and test builds, the fuzz build) it panicked, release builds
/// wrapped and then reported a bogus record length. Fixed in crates/io/src/mcap_in.rs
/// (`check_uncompressed_chunks`): the records of every uncompressed chunk are
/// walked before the data reaches mcap. This test runs with overflow checks
/// (the test profile).
#[test]
fn mcap_uncompressed_chunk_with_an_overlong_record_is_an_error() {
    let b = std::fs::read(repo(
        "fuzz/regressions/cloud_mcap/uncompressed-chunk-overlong-record.mcap",
    ))
    .unwrap();
    let e = read_cloud_bytes(&b, CloudFormat::Mcap, &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("MCAP"), "{e}");
    assert!(e.to_string().contains("left in the chunk"), "{e}");
    let d = tmpdir("mcap-overlong");
    let f = d.join("overlong.mcap");
    std::fs::write(&f, &b).unwrap();
    assert_clean_failure(
        &fit_json(&f),
        "overlong chunk record",
        &["malformed MCAP data", "uncompressed chunk at byte 8"],
    );
    // an inner record whose header does not fit in the chunk: the same
    let mut short = b[..8].to_vec();
    let mut chunk = Vec::new();
    chunk.extend([0u8; 24]); // start, end, uncompressed size
    chunk.extend([0u8; 4]); // crc
    chunk.extend(0u32.to_le_bytes()); // compression ""
    chunk.extend(5u64.to_le_bytes()); // 5 bytes of records
    chunk.extend([0x05, 1, 0, 0, 0]);
    short.push(0x06);
    short.extend((chunk.len() as u64).to_le_bytes());
    short.extend(&chunk);
    let e = read_cloud_bytes(&short, CloudFormat::Mcap, &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("too few for a record header"), "{e}");
}

/// `cli` with a deadline: a command that blocks (a FIFO opened for reading) or
/// reads forever (`/dev/zero`) is killed and fails the test.
fn cli_within(args: &[&str], limit: Duration) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t.elapsed() > limit {
            child.kill().unwrap();
            let _ = child.wait();
            panic!("{args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Device files, FIFOs and directories given as a cloud, a scene, a URDF or a
/// hand are refused before they are opened: `/dev/zero` is not read until memory
/// runs out, a FIFO does not block the CLI waiting for a writer.
#[test]
fn device_files_and_fifos_are_refused_not_read() {
    let d = tmpdir("devices");
    let fifo = d.join("cloud.ply");
    let _ = std::fs::remove_file(&fifo);
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let fifo = fifo.to_str().unwrap().to_string();
    let dir = d.to_str().unwrap().to_string();
    let limit = Duration::from_secs(20);
    let cases: Vec<(&str, &str, &str)> = vec![
        (
            "/dev/zero",
            "a character device, not a regular file",
            "zero",
        ),
        (&fifo, "a FIFO (named pipe), not a regular file", "fifo"),
        (&dir, "a directory, not a regular file", "dir"),
    ];
    for (path, says, tag) in &cases {
        let r = cli_within(&["fit", path, "--json"], limit);
        assert_clean_failure(&r, &format!("fit {tag}"), &["cannot access", says]);
        let r = cli_within(
            &["plan", "--scene", path, "--cloud", &demo_cloud(), "--json"],
            limit,
        );
        assert_clean_failure(
            &r,
            &format!("plan --scene {tag}"),
            &["scene: cannot read", says],
        );
        let r = cli_within(
            &[
                "plan",
                "--scene",
                repo("assets/scenes/demo.toml").to_str().unwrap(),
                "--cloud",
                path,
                "--json",
            ],
            limit,
        );
        assert_clean_failure(&r, &format!("plan --cloud {tag}"), &["cannot access", says]);
        let r = cli_within(&["urdf", path], limit);
        assert_clean_failure(&r, &format!("urdf {tag}"), &["cannot read", says]);
        // named inside a scene: the robot's URDF, the hand
        for key in [
            "urdf = \"embedded:bimanual\"",
            "hand = \"embedded:franka_hand\"",
        ] {
            let (k, _) = key.split_once(" = ").unwrap();
            let text = demo_scene_text().replace(key, &format!("{k} = \"{path}\""));
            assert_ne!(text, demo_scene_text());
            let f = d.join(format!("{tag}_{k}.toml"));
            std::fs::write(&f, text).unwrap();
            let r = cli_within(
                &[
                    "plan",
                    "--scene",
                    f.to_str().unwrap(),
                    "--cloud",
                    &demo_cloud(),
                    "--json",
                ],
                limit,
            );
            assert_clean_failure(
                &r,
                &format!("scene {k} {tag}"),
                &["scene: cannot read", says],
            );
        }
    }
    // the library: an I/O error of kind InvalidInput
    let e = goalgrasp::io::read_cloud(Path::new("/dev/zero"), &ReadOptions::default()).unwrap_err();
    match e {
        goalgrasp::io::IoError::Io { source, .. } => {
            assert_eq!(source.kind(), std::io::ErrorKind::InvalidInput)
        }
        other => panic!("{other:?}"),
    }
    let e = Scene::from_file("/dev/zero").unwrap_err().to_string();
    assert!(e.contains("a character device"), "{e}");
    let e = RobotDescription::from_urdf_file(&fifo, &PackageRoots::default()).unwrap_err();
    assert!(format!("{e:#}").contains("cannot read"), "{e}");
}

/// Headers announcing 10¹² points (PLY, PCD, NPY through the CLI; MCAP in
/// `io::mcap_in` unit tests) are refused from the header, before anything is
/// allocated for the points (24 TB), under the default limit of 5·10⁷.
#[test]
fn trillion_point_headers_are_refused_before_allocating() {
    let d = tmpdir("trillion");
    let ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty double x\nproperty double y\nproperty double z\nend_header\n\0\0\0\0".to_vec();
    let pcd = b"VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000000\nHEIGHT 1000000\nPOINTS 1000000000000\nDATA binary\n\0\0\0\0".to_vec();
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    let mut h =
        "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000, 3), }".to_string();
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    npy.extend((h.len() as u16).to_le_bytes());
    npy.extend(h.as_bytes());
    for (ext, bytes) in [("ply", ply), ("pcd", pcd), ("npy", npy)] {
        let f = d.join(format!("trillion.{ext}"));
        std::fs::write(&f, &bytes).unwrap();
        let t = Instant::now();
        let r = cli_within(
            &["fit", f.to_str().unwrap(), "--json"],
            Duration::from_secs(20),
        );
        assert_clean_failure(
            &r,
            &format!("trillion {ext}"),
            &[
                &format!("{} data claims 1000000000000 points", ext.to_uppercase()),
                "more than the limit of 50000000",
            ],
        );
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "{ext}: {:?}",
            t.elapsed()
        );
    }
}

/// A header claiming more points than the limit is refused before allocating.
#[test]
fn huge_claims_are_refused_with_the_numbers() {
    let opts = ReadOptions {
        max_points: 1_000_000,
        ..ReadOptions::default()
    };
    let ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    let e = read_cloud_bytes(ply, CloudFormat::Ply, &opts).unwrap_err();
    assert!(e.to_string().contains("4000000000"), "{e}");
    let pcd = b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 100000\nHEIGHT 100000\nPOINTS 10000000000\nDATA binary\n";
    let e = read_cloud_bytes(pcd, CloudFormat::Pcd, &opts).unwrap_err();
    assert!(e.to_string().contains("limit"), "{e}");
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    let mut h =
        "{'descr': '<f8', 'fortran_order': False, 'shape': (9999999999999, 3), }".to_string();
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    npy.extend((h.len() as u16).to_le_bytes());
    npy.extend(h.as_bytes());
    let e = read_cloud_bytes(&npy, CloudFormat::Npy, &opts).unwrap_err();
    assert!(e.to_string().contains("9999999999999"), "{e}");
}

// ---------------------------------------------------------------- URDF

const TWO_LINK: &str = r#"<robot name="r">
  <link name="base"/><link name="l1"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="fixed"><parent link="l1"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
</robot>"#;

#[test]
fn urdf_cli_names_the_bad_element() {
    let d = tmpdir("urdf");
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "zero_axis",
            TWO_LINK.replace("xyz=\"0 0 1\"", "xyz=\"0 0 0\""),
            &["invalid joint `j1`", "axis", "zero"],
        ),
        (
            "loop_to_root",
            TWO_LINK.replace(
                "</robot>",
                r#"<joint name="j3" type="fixed"><parent link="tip"/><child link="base"/></joint></robot>"#,
            ),
            &["invalid urdf tree", "loop"],
        ),
        (
            "two_parents",
            TWO_LINK.replace(
                "</robot>",
                r#"<joint name="j3" type="fixed"><parent link="base"/><child link="tip"/></joint></robot>"#,
            ),
            &["invalid urdf tree", "tip"],
        ),
        (
            "missing_link",
            TWO_LINK.replace("<child link=\"tip\"/>", "<child link=\"ghost\"/>"),
            &["ghost", "does not exist"],
        ),
        (
            "nan_limit",
            TWO_LINK.replace("lower=\"-3\"", "lower=\"nan\""),
            &["invalid joint `j1`", "limits"],
        ),
        (
            "inf_origin",
            TWO_LINK.replace("xyz=\"0.5 0 0\"", "xyz=\"inf 0 0\""),
            &["invalid joint `j2`", "non-finite"],
        ),
        (
            "truncated",
            TWO_LINK[..TWO_LINK.len() / 2].to_string(),
            &["malformed urdf"],
        ),
    ];
    for (name, text, needles) in cases {
        let f = d.join(format!("{name}.urdf"));
        std::fs::write(&f, text).unwrap();
        assert_clean_failure(&cli(&["urdf", f.to_str().unwrap()]), name, needles);
    }
    let missing = d.join("nope.urdf");
    assert_clean_failure(
        &cli(&["urdf", missing.to_str().unwrap()]),
        "missing file",
        &["cannot read", "nope.urdf"],
    );
}

/// A missing collision mesh: the tree and kinematics load (with a warning naming
/// the mesh), but a collision world cannot be built from that link.
#[test]
fn missing_mesh_warns_in_the_cli_and_fails_the_collision_world_by_name() {
    let text = TWO_LINK.replace(
        r#"<link name="l1"/>"#,
        r#"<link name="l1"><collision><geometry><mesh filename="package://nope/meshes/l1.stl"/></geometry></collision></link>"#,
    );
    let d = tmpdir("mesh");
    let f = d.join("mesh.urdf");
    std::fs::write(&f, &text).unwrap();
    let r = cli(&["urdf", f.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let all = format!("{}{}", r.stdout, r.stderr);
    assert!(
        all.contains(
            "warning: link `l1` collision mesh package://nope/meshes/l1.stl: file not found"
        ),
        "{all}"
    );
    let robot = RobotDescription::from_urdf_str(&text, &PackageRoots::default()).unwrap();
    let model = robot.chain("base", "tip").unwrap();
    let e = CollisionWorld::new(Arc::new(model), &CollisionOptions::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "collision mesh of link `l1` (package://nope/meshes/l1.stl): file not found (check --package-root)"
    );
    // The real Panda without its package root: every mesh is missing.
    let text = std::fs::read_to_string(shared(
        "robots/example-robot-data/robots/panda_description/urdf/panda.urdf",
    ))
    .unwrap();
    let robot = RobotDescription::from_urdf_str(&text, &PackageRoots::default()).unwrap();
    let model = robot.chain("panda_link0", "panda_hand_tcp").unwrap();
    let e = CollisionWorld::new(Arc::new(model), &CollisionOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("collision mesh of link `panda_link0`") && msg.contains(".stl"),
        "{msg}"
    );
}

// ---------------------------------------------------------------- scenes and hands

fn demo_scene_text() -> String {
    std::fs::read_to_string(repo("assets/scenes/demo.toml")).unwrap()
}

fn demo_cloud() -> String {
    repo("assets/scenes/demo.mcap").display().to_string()
}

fn plan_json(scene: &Path) -> Run {
    cli(&[
        "plan",
        "--scene",
        scene.to_str().unwrap(),
        "--cloud",
        &demo_cloud(),
        "--json",
    ])
}

#[test]
fn scene_errors_name_the_problem() {
    let base = demo_scene_text();
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "unknown key",
            base.replace("[options]", "[options]\nbogus_key = 3"),
            &["bogus_key"],
        ),
        (
            "nan goal",
            base.replace("xy = [0.6, -0.1]", "xy = [nan, -0.1]"),
            &["finite"],
        ),
        (
            "no such embedded robot",
            base.replace("urdf = \"embedded:bimanual\"", "urdf = \"embedded:nope\""),
            &["no embedded file `nope`"],
        ),
        (
            "missing urdf file",
            base.replace("urdf = \"embedded:bimanual\"", "urdf = \"no_such.urdf\""),
            &["cannot read", "no_such.urdf"],
        ),
        (
            "unknown tip link",
            base.replace("tip = \"left_panda_hand_tcp\"", "tip = \"left_nothing\""),
            &["arm `left`", "left_nothing"],
        ),
        (
            "home of the wrong length",
            base.replace(
                "home = [-0.9065, -1.4471, -0.8835, -2.4599, 0.5975, 1.6931, 0.0462]",
                "home = [0.0, 0.0]",
            ),
            &["arm `left` home", "2 values"],
        ),
        (
            "home outside limits",
            base.replace(
                "home = [-0.9065, -1.4471, -0.8835, -2.4599, 0.5975, 1.6931, 0.0462]",
                "home = [9.0, -1.4471, -0.8835, -2.4599, 0.5975, 1.6931, 0.0462]",
            ),
            &["arm `left` home", "limits"],
        ),
        (
            "negative box size",
            base.replace("size = [0.8, 1.2, 0.05]", "size = [0.8, -1.2, 0.05]"),
            &["box `table`", "positive sizes"],
        ),
        (
            "bad cloud frame",
            base.replace("cloud_frame = \"camera\"", "cloud_frame = \"sensor\""),
            &["cloud_frame", "sensor"],
        ),
    ];
    let d = tmpdir("scenes");
    for (name, text, needles) in cases {
        assert_ne!(text, base, "{name}: the replacement did not apply");
        let e = Scene::from_toml_str(&text, Path::new("."))
            .unwrap_err()
            .to_string();
        for n in needles {
            assert!(e.contains(n), "{name}: `{n}` not in: {e}");
        }
        let f = d.join(format!("{}.toml", name.replace(' ', "_")));
        std::fs::write(&f, &text).unwrap();
        assert_clean_failure(&plan_json(&f), name, needles);
    }
}

/// Adds an obstacle box to the demo scene.
fn with_obstacle(text: &str, name: &str, center: [f64; 3], size: [f64; 3]) -> String {
    text.replace(
        "[camera]",
        &format!(
            "[[obstacles]]\nname = \"{name}\"\ncenter = {center:?}\nsize = {size:?}\n\n[camera]"
        ),
    )
}

#[test]
fn plan_cli_goal_in_collision_or_out_of_reach_is_a_clear_error() {
    let d = tmpdir("goals");
    // A box standing where the object must go.
    let blocked = with_obstacle(
        &demo_scene_text(),
        "blocker",
        [0.6, -0.1, 0.85],
        [0.3, 0.3, 0.2],
    );
    let f = d.join("blocked.toml");
    std::fs::write(&f, blocked).unwrap();
    let t = Instant::now();
    let line = assert_clean_failure(&plan_json(&f), "goal in collision", &["planning"]);
    assert!(line.contains("blocker") || line.contains("goal"), "{line}");
    assert!(t.elapsed() < Duration::from_secs(120));
    // ... and it is said up front, naming the obstacle, before any grasp is made
    assert!(
        line.contains("the object at its goal") && line.contains("inside obstacle `blocker`"),
        "{line}"
    );
    assert!(!line.contains("candidates"), "{line}");
    // A goal 3 m away.
    let far = demo_scene_text().replace(
        "goal = { xy = [0.6, -0.1], yaw = 0.6 }",
        "goal = { xy = [3.0, 0.0], yaw = 0.0 }",
    );
    let f = d.join("far.toml");
    std::fs::write(&f, far).unwrap();
    assert_clean_failure(&plan_json(&f), "goal out of reach", &["no IK at goal"]);
    // The home configuration inside an obstacle.
    let home_hit = with_obstacle(
        &demo_scene_text(),
        "pillar",
        [0.0, 0.0, 1.0],
        [2.0, 2.0, 2.0],
    );
    let f = d.join("home_hit.toml");
    std::fs::write(&f, home_hit).unwrap();
    assert_clean_failure(&plan_json(&f), "home in collision", &["home", "collision"]);
}

/// The goal inside an obstacle or inside the table is refused before grasp
/// generation, naming what it hits; the picture and the recording asked for
/// are still written, whole, to show it (what was seen and fitted, the reason). A goal beside the
/// obstacle, or resting on the table, still plans.
#[test]
fn plan_cli_refuses_a_goal_inside_an_obstacle_or_the_table_up_front() {
    let d = tmpdir("goal-inside");
    let plan_files = |scene: &str, tag: &str| {
        let f = d.join(format!("{tag}.toml"));
        std::fs::write(&f, scene).unwrap();
        let (mcap, png) = (d.join(format!("{tag}.mcap")), d.join(format!("{tag}.png")));
        let _ = std::fs::remove_file(&mcap);
        let _ = std::fs::remove_file(&png);
        let r = cli(&[
            "plan",
            "--scene",
            f.to_str().unwrap(),
            "--cloud",
            &demo_cloud(),
            "--mcap",
            mcap.to_str().unwrap(),
            "--png",
            png.to_str().unwrap(),
            "--json",
        ]);
        (r, mcap.exists() && png.exists())
    };
    let goal = "goal = { xy = [0.6, -0.1], yaw = 0.6 }";
    // a thin post through the goal (a small obstacle: only the object hits it)
    let post = with_obstacle(
        &demo_scene_text(),
        "post",
        [0.6, -0.1, 0.9],
        [0.02, 0.02, 0.3],
    );
    let (r, written) = plan_files(&post, "post");
    assert_clean_failure(
        &r,
        "goal inside a post",
        &[
            "planning: the object at its goal (0.600, -0.100,",
            "inside obstacle `post`",
        ],
    );
    assert!(written, "a failed plan's picture and recording");
    // the goal sunk into the table
    let sunk = demo_scene_text().replace(goal, "goal = { xy = [0.6, -0.1], z = 0.7, yaw = 0.6 }");
    assert_ne!(sunk, demo_scene_text());
    let (r, written) = plan_files(&sunk, "sunk");
    assert_clean_failure(
        &r,
        "goal inside the table",
        &["the object at its goal", "inside the table `table`"],
    );
    assert!(written, "a failed plan's picture and recording");
    // the post 20 cm away from the goal: no complaint about the goal
    let beside = with_obstacle(
        &demo_scene_text(),
        "post",
        [0.6, 0.15, 0.9],
        [0.02, 0.02, 0.3],
    );
    let (r, written) = plan_files(&beside, "beside");
    assert!(!r.stderr.contains("at its goal"), "{}", r.stderr);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(written);
}

#[test]
fn hand_errors_name_the_value() {
    let base = std::fs::read_to_string(repo("assets/hands/franka_hand.toml")).unwrap();
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "apertures reversed",
            base.replace("min_aperture = 0.0", "min_aperture = 0.1"),
            "min_aperture 0.1 exceeds max_aperture 0.08",
        ),
        (
            "zero aperture",
            base.replace("max_aperture = 0.08", "max_aperture = 0.0"),
            "max_aperture must be positive",
        ),
        (
            "four fingers",
            base.replace("fingers = 2", "fingers = 4"),
            "fingers must be 2 or 3, got 4",
        ),
        (
            "nan finger",
            base.replace("width = 0.022", "width = nan"),
            "finger.width must be positive and finite",
        ),
        (
            "depth beyond length",
            base.replace("depth = 0.03", "depth = 0.3"),
            "finger.depth 0.3 exceeds finger.length",
        ),
        (
            "unknown key",
            base.replace("fingers = 2", "fingers = 2\nthumbs = 1"),
            "thumbs",
        ),
        ("empty", String::new(), "missing field"),
    ];
    for (name, text, needle) in cases {
        assert_ne!(text, base, "{name}");
        let e = Hand::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains(needle), "{name}: `{needle}` not in: {e}");
    }
}

/// A hand whose fingers open only 1 cm cannot take the ~6 cm demo box: every
/// grasp is rejected for width and the plan fails saying so.
#[test]
fn plan_cli_with_a_hand_that_cannot_open_wide_enough_is_a_clear_error() {
    let d = tmpdir("narrow");
    let hand = std::fs::read_to_string(repo("assets/hands/franka_hand.toml"))
        .unwrap()
        .replace("max_aperture = 0.08", "max_aperture = 0.01");
    std::fs::write(d.join("narrow_hand.toml"), hand).unwrap();
    let scene = demo_scene_text().replace(
        "hand = \"embedded:franka_hand\"",
        "hand = \"narrow_hand.toml\"",
    );
    let f = d.join("narrow.toml");
    std::fs::write(&f, scene).unwrap();
    let line = assert_clean_failure(&plan_json(&f), "narrow hand", &[]);
    assert!(
        line.contains("width") || line.contains("aperture") || line.contains("no grasp"),
        "{line}"
    );
}

// ---------------------------------------------------------------- bounded mutation

/// One random mutation of `seed`: bit flips, interesting bytes, chunk copies,
/// inserts, deletes, truncation (libFuzzer's cheapest mutators, without coverage).
fn mutate(rng: &mut StdRng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..rng.random_range(1..=4) {
        if b.is_empty() {
            b.push(rng.random());
            continue;
        }
        let i = rng.random_range(0..b.len());
        match rng.random_range(0..7) {
            0 => b[i] ^= 1 << rng.random_range(0..8),
            1 => {
                b[i] = [0, 0xff, 0x7f, 0x80, b'0', b'9', b' ', b'\n', b'-'][rng.random_range(0..9)]
            }
            2 => {
                let n = rng.random_range(1..=8).min(b.len() - i);
                let v: u64 =
                    [0, u64::MAX, u32::MAX as u64, 1 << 31, 1 << 63][rng.random_range(0..5)];
                b[i..i + n].copy_from_slice(&v.to_le_bytes()[..n]);
            }
            3 => {
                let j = rng.random_range(0..b.len());
                let n = rng.random_range(1..=64).min(b.len() - i).min(b.len() - j);
                b.copy_within(j..j + n, i);
            }
            4 => {
                let n = rng.random_range(1..=16);
                let ins: Vec<u8> = (0..n).map(|_| rng.random()).collect();
                b.splice(i..i, ins);
            }
            5 => {
                let n = rng.random_range(1..=64).min(b.len() - i);
                b.drain(i..i + n);
            }
            _ => b.truncate(i),
        }
    }
    b
}

/// Applies `f` to `n` mutations of each seed; each call must return (no panic)
/// within a few seconds.
fn mutation_pass(seeds: &[Vec<u8>], n: usize, seed: u64, f: impl Fn(&[u8])) {
    let mut rng = StdRng::seed_from_u64(seed);
    for s in seeds {
        for _ in 0..n {
            let m = mutate(&mut rng, s);
            let t = Instant::now();
            f(&m);
            assert!(
                t.elapsed() < Duration::from_secs(5),
                "{} bytes took {:?}",
                m.len(),
                t.elapsed()
            );
        }
    }
}

fn read_all(paths: &[PathBuf]) -> Vec<Vec<u8>> {
    paths.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

#[test]
fn mutated_real_cloud_files_never_panic() {
    let opts = ReadOptions {
        max_points: 1_000_000,
        ..ReadOptions::default()
    };
    let fx = |n: &str| repo("tests/fixtures/clouds").join(n);
    let sets = [
        (
            CloudFormat::Ply,
            vec![fx("faces_first_be.ply"), fx("mesh_ascii.ply")],
            600,
        ),
        (
            CloudFormat::Pcd,
            vec![fx("organized_v06.pcd"), shared("clouds/pcd/milk_color.pcd")],
            300,
        ),
        (
            CloudFormat::Npy,
            vec![
                fx("grid_f8.npy"),
                fx("grid_be_f4_fortran_v2.npy"),
                fx("grid_le_f4_v3.npy"),
            ],
            600,
        ),
        (
            CloudFormat::Mcap,
            vec![
                fx("json_cloud.mcap"),
                fx("ros2_organized.mcap"),
                shared("clouds/mcap/milk_foxglove.mcap"),
            ],
            200,
        ),
    ];
    for (k, (format, paths, n)) in sets.into_iter().enumerate() {
        mutation_pass(&read_all(&paths), n, k as u64, |b| {
            if let Ok(c) = read_cloud_bytes(b, format, &opts) {
                assert!(c.len() <= opts.max_points);
            }
        });
    }
}

#[test]
fn mutated_urdf_scene_and_hand_files_never_panic() {
    let urdfs = read_all(&[
        repo("assets/robots/panda_arm.urdf"),
        shared("robots/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"),
    ]);
    mutation_pass(&urdfs, 150, 10, |b| {
        let text = String::from_utf8_lossy(b);
        if let Ok(r) = RobotDescription::from_urdf_str(&text, &PackageRoots::default()) {
            if let Some((base, tip, _)) = r.movable_chains().first() {
                if let Ok(m) = r.chain(base, tip) {
                    let mut d = m.data();
                    let _ = m.jacobian(&mut d, &m.mid_configuration());
                }
            }
        }
    });
    let scenes = read_all(&[repo("assets/scenes/demo.toml")]);
    mutation_pass(&scenes, 150, 11, |b| {
        let text = String::from_utf8_lossy(b);
        if !text.contains("/dev") {
            let _ = Scene::from_toml_str(&text, Path::new("."));
        }
    });
    let hands = read_all(&[
        repo("assets/hands/franka_hand.toml"),
        repo("assets/hands/schunk_sdh.toml"),
    ]);
    mutation_pass(&hands, 500, 12, |b| {
        let _ = Hand::from_toml_str(&String::from_utf8_lossy(b));
    });
}

// ---------------------------------------------------------------- bounded resources

/// Writes the 10⁷-point cloud of the memory measurement in docs/robustness.md:
/// `cargo test --test robustness -- --ignored write_ten_million_point_npy`, then
/// `/usr/bin/time -v target/release/goalgrasp fit target/big.npy --json`.
#[test]
#[ignore = "writes a 240 MB file for a manual measurement"]
fn write_ten_million_point_npy() {
    let path =
        std::env::var_os("GOALGRASP_BIG_NPY").map_or_else(|| repo("target/big.npy"), PathBuf::from);
    let sq = goalgrasp::sq_fit::Superquadric::new(
        Isometry3::translation(0.0, 0.0, 0.7),
        Vector3::new(0.04, 0.03, 0.06),
        [0.6, 1.0],
    )
    .unwrap();
    let surface: Vec<_> = sq.sample(0.002).iter().map(|s| s.point).collect();
    let mut rng = StdRng::seed_from_u64(7);
    // a table under the object and the object's seen side, ~1 mm noise
    let pts: Vec<Point3<f64>> = (0..10_000_000)
        .map(|i| {
            let n = Vector3::new(
                rng.random_range(-1e-3..1e-3),
                rng.random_range(-1e-3..1e-3),
                rng.random_range(-1e-3..1e-3),
            );
            if i % 2 == 0 {
                surface[i / 2 % surface.len()] + n
            } else {
                Point3::new(
                    rng.random_range(-0.4..0.4),
                    rng.random_range(-0.4..0.4),
                    0.76 + n.z,
                )
            }
        })
        .collect();
    write_npy(&path, &pts).unwrap();
    eprintln!("wrote {}", path.display());
}

// ---------------------------------------------------------------- planning property

fn panda_world(boxes: &[(Vector3<f64>, Vector3<f64>)]) -> CollisionWorld {
    let robot = RobotDescription::from_urdf_str(
        goalgrasp::assets::PANDA_ARM_URDF,
        &PackageRoots::default(),
    )
    .unwrap();
    let model = robot.chain("panda_link0", "panda_hand_tcp").unwrap();
    let mut w = CollisionWorld::new(
        Arc::new(model),
        &CollisionOptions {
            srdf: Some(goalgrasp::assets::PANDA_ARM_SRDF.to_string()),
            ..CollisionOptions::default()
        },
    )
    .unwrap();
    for (k, (c, s)) in boxes.iter().enumerate() {
        w.add_obstacle(Obstacle {
            name: format!("box{k}"),
            pose: Isometry3::translation(c.x, c.y, c.z),
            geometry: Geometry::Box {
                half_extents: s * 0.5,
            },
        })
        .unwrap();
    }
    w
}

/// A collision-free random configuration (None after 200 tries).
fn free_configuration(
    m: &Model,
    w: &CollisionWorld,
    space: &Space,
    rng: &mut StdRng,
) -> Option<Vec<f64>> {
    let mut d = w.data();
    let mut q = vec![0.0; m.dof()];
    for _ in 0..200 {
        space.sample_uniform(rng, &mut q);
        if w.is_free(&mut d, &q) {
            return Some(q);
        }
    }
    None
}

fn boxes() -> impl Strategy<Value = Vec<(Vector3<f64>, Vector3<f64>)>> {
    prop::collection::vec(
        (
            prop::array::uniform3(-0.7f64..0.7),
            prop::array::uniform3(0.05f64..0.3),
        )
            .prop_map(|(c, s)| {
                (
                    Vector3::new(c[0], c[1], (c[2] + 0.7).max(0.0)),
                    Vector3::from(s),
                )
            })
            // keep the base column clear, or no configuration is free
            .prop_filter("box on the base", |(c, s)| {
                c.xy().norm() - s.xy().norm() > 0.12
            }),
        1..=4,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, rng_seed: RngSeed::Fixed(3), failure_persistence: None, ..ProptestConfig::default() })]

    /// Every path IK-BiRRT returns on the Panda among random boxes starts and
    /// ends where asked, stays within the joint limits and is collision-free when
    /// re-checked at a 4x finer resolution than the planner's.
    #[test]
    fn panda_paths_among_random_boxes_are_valid(boxes in boxes(), seed in 0u64..10_000) {
        let world = panda_world(&boxes);
        let model = world.model().clone();
        let space = Space::from_model(&model).unwrap();
        let mut rng = StdRng::seed_from_u64(seed);
        let Some(start) = free_configuration(&model, &world, &space, &mut rng) else {
            return Err(TestCaseError::reject("no free start"));
        };
        let Some(goal) = free_configuration(&model, &world, &space, &mut rng) else {
            return Err(TestCaseError::reject("no free goal"));
        };
        let opts = PlannerOptions { seed, max_iterations: 4000, ..PlannerOptions::default() };
        let validity = &world;
        let t = Instant::now();
        match plan(&space, validity, &start, Goal::Configuration(goal.clone()), &opts) {
            Ok(p) => {
                prop_assert_eq!(p.path.first(), Some(&start));
                prop_assert_eq!(p.path.last(), Some(&goal));
                for q in &p.path {
                    prop_assert!(model.within_limits(q, 1e-12), "outside limits: {:?}", q);
                }
                let fine = opts.resolution / 4.0;
                prop_assert!(check_path(&space, validity, &p.path, fine).is_ok(),
                    "path fails at resolution {fine}: {:?}", check_path(&space, validity, &p.path, fine));
                prop_assert!(check_path(&space, validity, &p.waypoints, fine).is_ok());
            }
            // Failing is allowed (a goal may be walled off); it must be an error, in budget.
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
        prop_assert!(t.elapsed() < Duration::from_secs(60), "took {:?}", t.elapsed());
    }
}

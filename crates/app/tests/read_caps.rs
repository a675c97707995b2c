//! Caps on every read (issue 20): stdin, meshes, PCD `binary_compressed`, and
//! `fk`'s memory on big batches. Memory is held to its bound by running the
//! binary under an address-space limit (`ulimit -v`): a reader that allocates
//! beyond it fails, so the test does too; the old code needed several times
//! these limits on the same inputs (numbers in `docs/robustness.md`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use goalgrasp::io::{
    read_cloud_bytes, CloudFormat, ReadOptions, MCAP_MAX_RECORD_BYTES, PCD_MAX_DECOMPRESSED_BYTES,
};

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("read-caps-{tag}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the binary with `args`, stdin from `stdin`, stdout discarded, under an
/// address-space limit of `limit_kb` (none if 0), killed past 30 s.
fn run_limited(args: &[&str], stdin: Stdio, limit_kb: u64) -> Output {
    let mut cmd = if limit_kb > 0 {
        let mut c = Command::new("sh");
        c.arg("-c")
            .arg(format!("ulimit -v {limit_kb} && exec \"$0\" \"$@\""))
            .arg(env!("CARGO_BIN_EXE_goalgrasp"));
        c
    } else {
        Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
    };
    let mut child = cmd
        .args(args)
        .stdin(stdin)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t.elapsed() > Duration::from_secs(30) {
            child.kill().unwrap();
            let _ = child.wait();
            panic!("{args:?} still running after 30 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_error(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    for n in needles {
        assert!(lines[0].contains(n), "`{n}` not in {err}");
    }
}

fn panda() -> String {
    repo("assets/robots/panda_arm.urdf").display().to_string()
}

fn chain_args<'a>(cmd: &'a str, urdf: &'a str) -> Vec<&'a str> {
    vec![
        cmd,
        "--urdf",
        urdf,
        "--base",
        "panda_link0",
        "--tip",
        "panda_hand_tcp",
        "--json",
    ]
}

#[test]
fn stdin_is_read_no_further_than_its_cap() {
    let urdf = panda();
    for cmd in ["fk", "ik", "motion"] {
        let zero = std::fs::File::open("/dev/zero").unwrap();
        // 64 MiB of stdin and the binary fit in 400 MB; reading /dev/zero to the end does not.
        let o = run_limited(&chain_args(cmd, &urdf), Stdio::from(zero), 400_000);
        assert_error(&o, &["stdin holds more than 67108864 bytes (64 MiB)"]);
    }
}

#[test]
fn fk_of_a_big_batch_stays_within_a_small_multiple_of_its_input() {
    let d = tmpdir("fk");
    let n = 50_000;
    let mut text = String::from("[");
    for i in 0..n {
        let q: Vec<String> = (0..7)
            .map(|k| format!("{:.6}", ((i * 7 + k) as f64 * 0.618_034).sin()))
            .collect();
        if i > 0 {
            text.push(',');
        }
        text.push('[');
        text.push_str(&q.join(","));
        text.push(']');
    }
    text.push(']');
    let input = d.join("q.json");
    std::fs::write(&input, &text).unwrap();
    // 12 × the input + 40 MB of address space (binary, stack, allocator):
    // held as one JSON value, the answers needed 163 MB of RSS for these 3.7 MB.
    let limit_kb = 12 * text.len() as u64 / 1000 + 40_000;
    let urdf = panda();
    let o = run_limited(
        &chain_args("fk", &urdf),
        Stdio::from(std::fs::File::open(&input).unwrap()),
        limit_kb,
    );
    assert!(o.status.success(), "under {limit_kb} kB: {}", stderr(&o));
    // And every answer is there: the output is streamed, not cut.
    let out = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(chain_args("fk", &urdf))
        .stdin(Stdio::from(std::fs::File::open(&input).unwrap()))
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), n);
    assert!(v[n - 1]["manipulability"].as_f64().unwrap() >= 0.0);
    // A bad vector anywhere fails before any answer is printed.
    let bad = text.replacen("[", "[[1,2],", 1);
    std::fs::write(&input, bad).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
        .args(chain_args("fk", &urdf))
        .stdin(Stdio::from(std::fs::File::open(&input).unwrap()))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        v["error"].as_str().unwrap().starts_with("joint vector 0"),
        "{v}"
    );
}

const ONE_MESH: &str = r#"<robot name="r">
  <link name="base"/><link name="l1"><collision><geometry><mesh filename="MESH"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"#;

fn urdf_with_mesh(d: &Path, mesh: &Path) -> PathBuf {
    let f = d.join(format!(
        "{}.urdf",
        mesh.file_stem().unwrap().to_string_lossy()
    ));
    std::fs::write(&f, ONE_MESH.replace("MESH", mesh.to_str().unwrap())).unwrap();
    f
}

#[test]
fn meshes_are_capped_by_file_size_and_triangle_count() {
    let d = tmpdir("mesh");
    // 5 GB, sparse: no disk used. It was read whole (8 GB allocated) looking for a first line.
    let huge = d.join("huge.stl");
    std::fs::File::create(&huge)
        .unwrap()
        .set_len(5 << 30)
        .unwrap();
    // 84 bytes claiming 4·10⁹ triangles.
    let mut claim = vec![0u8; 80];
    claim.extend_from_slice(&4_000_000_000u32.to_le_bytes());
    let lying = d.join("lying.stl");
    std::fs::write(&lying, &claim).unwrap();
    // A real binary STL of 3 million triangles would be 150 MB; its header alone
    // with the right size is refused just the same: 2,000,001 triangles, sparse.
    let mut many = vec![0u8; 80];
    many.extend_from_slice(&2_000_001u32.to_le_bytes());
    let over = d.join("over.stl");
    std::fs::write(&over, &many).unwrap();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&over)
        .unwrap()
        .set_len(84 + 50 * 2_000_001)
        .unwrap();
    let cases: [(&Path, &str); 3] = [
        (
            &huge,
            "the file has 5368709120 bytes, more than the limit of 134217728 for a mesh",
        ),
        (
            &lying,
            "STL file claims 4000000000 triangles, more than the limit of 2000000",
        ),
        (
            &over,
            "STL file claims 2000001 triangles, more than the limit of 2000000",
        ),
    ];
    for (mesh, want) in cases {
        let urdf = urdf_with_mesh(&d, mesh);
        // 300 MB of address space: the 100 MB file under the cap is not even read.
        let o = run_limited(&["urdf", urdf.to_str().unwrap()], Stdio::null(), 300_000);
        assert!(o.status.success(), "{}", stderr(&o));
        let out = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
            .args(["urdf", urdf.to_str().unwrap()])
            .output()
            .unwrap();
        let all = String::from_utf8_lossy(&out.stdout);
        assert!(
            all.contains("warning: link `l1` collision mesh") && all.contains(want),
            "{mesh:?}: {all}"
        );
    }
    // A real mesh under the caps still loads.
    let box_stl = d.join("box.stl");
    let tri = |a: [f32; 3], b: [f32; 3], c: [f32; 3]| {
        let mut t = vec![0u8; 12];
        for v in [a, b, c] {
            for x in v {
                t.extend_from_slice(&x.to_le_bytes());
            }
        }
        t.extend_from_slice(&[0, 0]);
        t
    };
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&2u32.to_le_bytes());
    stl.extend(tri([0.0; 3], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]));
    stl.extend(tri([0.0; 3], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]));
    std::fs::write(&box_stl, &stl).unwrap();
    let v = goalgrasp::kinematics::read_stl_vertices(&box_stl, &nalgebra::Vector3::repeat(1.0))
        .unwrap();
    assert_eq!(v.len(), 4);
}

/// A `binary_compressed` PCD whose LZF data is valid and really inflates to
/// `n × point_size` bytes: a one-byte literal, then back references of 264 bytes.
fn compressed_pcd(n: usize, pad: usize) -> Vec<u8> {
    let point_size = 12 + pad;
    let total = n * point_size;
    let mut lzf = vec![0u8, 0u8];
    let mut left = total - 1;
    while left > 0 {
        let len = left.min(264);
        if len >= 9 {
            // ctrl: length 7 + an extra length byte, distance 1.
            lzf.extend_from_slice(&[0xe0, (len - 9) as u8, 0]);
        } else if len >= 3 {
            lzf.extend_from_slice(&[((len - 2) << 5) as u8, 0]);
        } else {
            // A literal of `len` zero bytes.
            lzf.push((len - 1) as u8);
            lzf.extend(std::iter::repeat_n(0u8, len));
        }
        left -= len;
    }
    let mut f = format!(
        "VERSION 0.7\nFIELDS x y z pad\nSIZE 4 4 4 1\nTYPE F F F U\nCOUNT 1 1 1 {pad}\nWIDTH {n}\nHEIGHT 1\nPOINTS {n}\nDATA binary_compressed\n"
    )
    .into_bytes();
    f.extend_from_slice(&(lzf.len() as u32).to_le_bytes());
    f.extend_from_slice(&(total as u32).to_le_bytes());
    f.extend_from_slice(&lzf);
    f
}

#[test]
fn pcd_decompressed_size_is_checked_against_its_cap_before_inflating() {
    // 600,000 points of 912 bytes: 547 MB once inflated, from 6 MB of LZF.
    let bytes = compressed_pcd(600_000, 900);
    assert!(bytes.len() < 7 << 20);
    let t = Instant::now();
    let e = read_cloud_bytes(&bytes, CloudFormat::Pcd, &ReadOptions::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "PCD binary_compressed data once decompressed of 547200000 bytes is more than the limit of {PCD_MAX_DECOMPRESSED_BYTES} bytes"
        )
    );
    // Refused from the header: inflating 547 MB takes seconds, this milliseconds.
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    // The same encoding under the cap is read (the test's LZF is real).
    let small = compressed_pcd(1000, 4);
    let c = read_cloud_bytes(&small, CloudFormat::Pcd, &ReadOptions::default()).unwrap();
    assert_eq!(c.len(), 1000);
    // Through the CLI under 300 MB of address space: an error, not an abort.
    let d = tmpdir("pcd");
    let f = d.join("big.pcd");
    std::fs::write(&f, &bytes).unwrap();
    let o = run_limited(&["fit", f.to_str().unwrap()], Stdio::null(), 300_000);
    assert_error(&o, &["more than the limit of 536870912 bytes"]);
    let _ = std::fs::remove_file(&f);
}

/// An MCAP whose one zstd chunk declares `uncompressed` bytes, holding
/// `compressed` bytes of (invalid) data: the reader must refuse it from the
/// chunk's header.
fn mcap_with_chunk(uncompressed: u64, compressed: usize) -> Vec<u8> {
    fn string(b: &mut Vec<u8>, s: &str) {
        b.extend_from_slice(&(s.len() as u32).to_le_bytes());
        b.extend_from_slice(s.as_bytes());
    }
    fn record(out: &mut Vec<u8>, op: u8, body: &[u8]) {
        out.push(op);
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(body);
    }
    let mut f = b"\x89MCAP0\r\n".to_vec();
    let mut header = Vec::new();
    string(&mut header, "");
    string(&mut header, "read_caps");
    record(&mut f, 0x01, &header);
    let mut chunk = Vec::new();
    chunk.extend_from_slice(&0u64.to_le_bytes()); // message start time
    chunk.extend_from_slice(&0u64.to_le_bytes()); // message end time
    chunk.extend_from_slice(&uncompressed.to_le_bytes());
    chunk.extend_from_slice(&0u32.to_le_bytes()); // crc: none
    string(&mut chunk, "zstd");
    chunk.extend_from_slice(&(compressed as u64).to_le_bytes());
    chunk.extend(std::iter::repeat_n(0u8, compressed));
    record(&mut f, 0x06, &chunk);
    f
}

#[test]
fn mcap_chunks_are_capped_before_inflating() {
    // 1 MiB of file made the reader's own limit 1 GiB; the cap is 512 MiB.
    let bytes = mcap_with_chunk(600 << 20, 1 << 20);
    let e = read_cloud_bytes(&bytes, CloudFormat::Mcap, &ReadOptions::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "MCAP chunk (compressed or decompressed) of {} bytes is more than the limit of {MCAP_MAX_RECORD_BYTES} bytes",
            600u64 << 20
        )
    );
    // A small file's limit is smaller still: 64 MiB.
    let e = read_cloud_bytes(
        &mcap_with_chunk(100 << 20, 100),
        CloudFormat::Mcap,
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .ends_with("more than the limit of 67108864 bytes"),
        "{e}"
    );
}

/// Points on a 10 cm box's faces, 1 m in front of the camera (optical frame):
/// a cloud `fit` reads and fits whole.
fn box_cloud(n: usize) -> Vec<nalgebra::Point3<f64>> {
    (0..n)
        .map(|i| {
            let u = (i as f64 * 0.618_034).fract() * 0.1 - 0.05;
            let v = (i as f64 * 0.414_214).fract() * 0.1 - 0.05;
            let p = match i % 3 {
                0 => [u, v, -0.05],
                1 => [u, -0.05, v],
                _ => [-0.05, u, v],
            };
            nalgebra::Point3::new(p[0], p[1], p[2] + 1.0)
        })
        .collect()
}

/// Every cloud reader holds a file of a million points within a small
/// multiple of what it holds ("Bounded resources" in docs/robustness.md): the
/// file's bytes and the points (24 B each) at once, and for an MCAP (a zstd
/// chunk of a JSON `foxglove.PointCloud`) also the inflated chunk and the
/// message's base64 data, with 40 MB of address space for the binary, its
/// threads and the fit. Measured floors: 60 MB (PLY, PCD, NPY of 24 MB),
/// 120 MB (the 14 MB MCAP).
#[test]
fn cloud_readers_stay_within_a_small_multiple_of_the_file() {
    use goalgrasp::io::{PcdEncoding, PlyEncoding};
    let d = tmpdir("readers");
    let n = 1_000_000;
    let points = box_cloud(n);
    let mut files: Vec<(PathBuf, Vec<u8>)> = vec![
        (
            d.join("cloud.ply"),
            goalgrasp::io::write_ply_to_bytes(&points, PlyEncoding::BinaryLittleEndian),
        ),
        (
            d.join("cloud.pcd"),
            goalgrasp::io::write_pcd_to_bytes(&points, PcdEncoding::Binary),
        ),
        (
            d.join("cloud.npy"),
            goalgrasp::io::write_npy_to_bytes(&points),
        ),
    ];
    let mut rec = goalgrasp::io::SceneRecorder::new(std::io::Cursor::new(Vec::new())).unwrap();
    rec.point_cloud("/points", 0, "camera", &points).unwrap();
    files.push((d.join("cloud.mcap"), rec.finish().unwrap().into_inner()));
    for (path, bytes) in &files {
        std::fs::write(path, bytes).unwrap();
        let held = if path.extension().is_some_and(|e| e == "mcap") {
            2 * bytes.len() + 4 * 24 * n
        } else {
            2 * bytes.len() + 24 * n
        };
        let limit_kb = held as u64 / 1000 + 40_000;
        let o = run_limited(
            &["fit", path.to_str().unwrap(), "--no-table", "--json"],
            Stdio::null(),
            limit_kb,
        );
        assert!(
            o.status.success(),
            "{} ({} bytes) under {limit_kb} kB: {}",
            path.display(),
            bytes.len(),
            stderr(&o)
        );
        // Every point was read (the limited run's stdout is discarded).
        let out = Command::new(env!("CARGO_BIN_EXE_goalgrasp"))
            .args(["fit", path.to_str().unwrap(), "--no-table", "--json"])
            .output()
            .unwrap();
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["points_read"].as_u64(), Some(n as u64), "{v}");
    }
}

//! Bad input: empty and truncated files of every format (the real ones cut at
//! many lengths), huge claimed sizes, corrupted bytes. Every case must end in
//! an error, never a panic or a giant allocation.

use goalgrasp::io::{
    read_cloud, read_cloud_bytes, write_npy_to_bytes, write_pcd_to_bytes, write_ply_to_bytes,
    CloudFormat, IoError, PcdEncoding, PlyEncoding, PointCloud, ReadOptions,
};
use nalgebra::Point3;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/clouds");
const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/clouds");

fn real(name: &str) -> Vec<u8> {
    std::fs::read(format!("{DATA}/{name}")).unwrap()
}

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(format!("{FIXTURES}/{name}")).unwrap()
}

fn read(bytes: &[u8], f: CloudFormat) -> Result<PointCloud, IoError> {
    read_cloud_bytes(bytes, f, &ReadOptions::default())
}

/// Cut lengths: every one of the first 600 bytes, then about 150 spread over the rest.
fn cuts(len: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..len.min(600)).collect();
    let step = (len / 150).max(1);
    v.extend((600..len).step_by(step));
    v.extend([len.saturating_sub(2), len.saturating_sub(1)]);
    v.retain(|&c| c < len);
    v
}

fn assert_all_cuts_fail(bytes: &[u8], f: CloudFormat, what: &str) {
    assert_cuts_below_fail(bytes, bytes.len(), f, what);
}

/// Cuts shorter than `end` (the end of the meaningful data) must fail.
fn assert_cuts_below_fail(bytes: &[u8], end: usize, f: CloudFormat, what: &str) {
    assert!(read(bytes, f).is_ok(), "{what}: the whole file must read");
    for cut in cuts(end) {
        match read(&bytes[..cut], f) {
            Err(_) => {}
            Ok(c) => panic!(
                "{what} cut at {cut} of {}: read {} points",
                bytes.len(),
                c.len()
            ),
        }
    }
}

#[test]
fn empty_input_is_an_error_for_every_format() {
    for f in [
        CloudFormat::Ply,
        CloudFormat::Pcd,
        CloudFormat::Npy,
        CloudFormat::Mcap,
    ] {
        assert!(
            matches!(read(b"", f), Err(IoError::Malformed { format, .. }) if format == f),
            "{f}"
        );
    }
    let path = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("io_bad_empty.pcd");
    std::fs::write(&path, b"").unwrap();
    assert!(read_cloud(&path, &ReadOptions::default()).is_err());
    let path = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("io_bad_empty");
    std::fs::write(&path, b"").unwrap();
    assert!(matches!(
        read_cloud(&path, &ReadOptions::default()),
        Err(IoError::UnknownFormat { .. })
    ));
}

/// PCL pads its binary_compressed files with zeros after the compressed data
/// (4 KiB here): cuts in the padding lose nothing; every earlier cut must fail.
#[test]
fn truncated_real_pcd_files() {
    for name in [
        "pcd/milk_color.pcd",
        "pcd/table_scene_mug_stereo_textured.pcd",
    ] {
        let b = real(name);
        let tag = b"DATA binary_compressed\n";
        let start = b.windows(tag.len()).position(|w| w == tag).unwrap() + tag.len();
        let csize = u32::from_le_bytes(b[start..start + 4].try_into().unwrap()) as usize;
        let end = start + 8 + csize;
        assert!(end < b.len() && b[end..].iter().all(|&x| x == 0), "{name}");
        assert_cuts_below_fail(&b, end, CloudFormat::Pcd, name);
        let _ = read(&b[..end], CloudFormat::Pcd).unwrap();
    }
}

#[test]
fn truncated_real_mcap_files() {
    for name in [
        "mcap/milk_pointcloud2.mcap",
        "mcap/milk_foxglove.mcap",
        "mcap/table_mug_pointcloud2.mcap",
    ] {
        assert_all_cuts_fail(&real(name), CloudFormat::Mcap, name);
    }
    for name in ["json_cloud.mcap", "ros2_organized.mcap"] {
        assert_all_cuts_fail(&fixture(name), CloudFormat::Mcap, name);
    }
}

#[test]
fn truncated_binary_ply_and_npy() {
    let pts: Vec<Point3<f64>> = (0..40)
        .map(|i| Point3::new(i as f64, -(i as f64), 0.5))
        .collect();
    for enc in [
        PlyEncoding::BinaryLittleEndian,
        PlyEncoding::BinaryBigEndian,
    ] {
        let b = write_ply_to_bytes(&pts, enc);
        assert_all_cuts_fail(&b, CloudFormat::Ply, "binary ply");
    }
    assert_all_cuts_fail(
        &fixture("faces_first_be.ply"),
        CloudFormat::Ply,
        "faces_first_be.ply",
    );
    assert_all_cuts_fail(&write_npy_to_bytes(&pts), CloudFormat::Npy, "npy");
    for name in [
        "grid_be_f4_fortran_v2.npy",
        "grid_le_f4_v3.npy",
        "grid_f8.npy",
    ] {
        assert_all_cuts_fail(&fixture(name), CloudFormat::Npy, name);
    }
    for enc in [PcdEncoding::Binary, PcdEncoding::BinaryCompressed] {
        assert_all_cuts_fail(&write_pcd_to_bytes(&pts, enc), CloudFormat::Pcd, "pcd");
    }
}

/// Text formats: a cut inside the last number leaves a valid, shorter number,
/// which no reader can tell; every cut before the last value's start must fail.
#[test]
fn truncated_ascii_ply_and_pcd() {
    let pts: Vec<Point3<f64>> = (0..30)
        .map(|i| Point3::new(i as f64 * 0.25, 1.5, -2.0))
        .collect();
    let cases = [
        (
            write_ply_to_bytes(&pts, PlyEncoding::Ascii),
            CloudFormat::Ply,
        ),
        (
            write_pcd_to_bytes(&pts, PcdEncoding::Ascii),
            CloudFormat::Pcd,
        ),
        (fixture("mesh_ascii.ply"), CloudFormat::Ply),
        (fixture("organized_v06.pcd"), CloudFormat::Pcd),
    ];
    for (bytes, f) in cases {
        assert!(read(&bytes, f).is_ok());
        let text = std::str::from_utf8(&bytes).unwrap().trim_end();
        let last_start = text.rfind(char::is_whitespace).unwrap() + 1;
        for cut in 0..last_start {
            // A cut in the whitespace before the last value is a cut before it too.
            assert!(read(&bytes[..cut], f).is_err(), "{f} cut at {cut}");
        }
        for cut in last_start..bytes.len() {
            let _ = read(&bytes[..cut], f);
        }
    }
}

#[test]
fn huge_claims_are_refused_before_allocating() {
    let pcd = b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n\
WIDTH 1000000000000\nHEIGHT 1\nPOINTS 1000000000000\nDATA binary\n\0\0\0\0";
    match read(pcd, CloudFormat::Pcd) {
        Err(IoError::TooLarge { claimed, max, .. }) => {
            assert_eq!(claimed, 1_000_000_000_000);
            assert_eq!(max, 50_000_000);
        }
        other => panic!("expected TooLarge, got {other:?}"),
    }
    let pcd = b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4294967295\n\
HEIGHT 4294967295\nDATA ascii\n1 2 3\n";
    assert!(matches!(
        read(pcd, CloudFormat::Pcd),
        Err(IoError::TooLarge { .. })
    ));
    let ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n\
property float x\nproperty float y\nproperty float z\nend_header\n";
    assert!(matches!(
        read(ply, CloudFormat::Ply),
        Err(IoError::TooLarge { .. })
    ));
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    let h = "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000, 3), }\n";
    npy.extend_from_slice(&(h.len() as u16).to_le_bytes());
    npy.extend_from_slice(h.as_bytes());
    assert!(matches!(
        read(&npy, CloudFormat::Npy),
        Err(IoError::TooLarge { .. })
    ));
    // Under the limit but far more than the bytes present: a truncation error.
    let pcd = b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 40000000\n\
HEIGHT 1\nPOINTS 40000000\nDATA binary_compressed\n\x04\0\0\0\x00\x38\x9c\x1c\x02abc";
    // (480,000,000 bytes announced, 4 present.)
    assert!(matches!(
        read(pcd, CloudFormat::Pcd),
        Err(IoError::Malformed { .. })
    ));
    let ply = b"ply\nformat ascii 1.0\nelement vertex 40000000\n\
property float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
    assert!(matches!(
        read(ply, CloudFormat::Ply),
        Err(IoError::Malformed { .. })
    ));
    // A lower limit applies to every format.
    let small = ReadOptions {
        max_points: 10,
        ..ReadOptions::default()
    };
    let pts = vec![Point3::origin(); 11];
    for (b, f) in [
        (write_npy_to_bytes(&pts), CloudFormat::Npy),
        (
            write_ply_to_bytes(&pts, PlyEncoding::Ascii),
            CloudFormat::Ply,
        ),
        (
            write_pcd_to_bytes(&pts, PcdEncoding::Binary),
            CloudFormat::Pcd,
        ),
        (fixture("ros2_organized.mcap"), CloudFormat::Mcap),
    ] {
        let ok = read_cloud_bytes(
            &b,
            f,
            &ReadOptions {
                max_points: 11,
                ..small.clone()
            },
        );
        assert!(ok.is_ok() || f == CloudFormat::Mcap, "{f}");
        assert!(
            matches!(
                read_cloud_bytes(
                    &b,
                    f,
                    &ReadOptions {
                        max_points: 5,
                        ..small.clone()
                    }
                ),
                Err(IoError::TooLarge { .. })
            ),
            "{f}"
        );
    }
}

#[test]
fn header_errors_name_the_problem() {
    let no_x = b"VERSION 0.7\nFIELDS a y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n";
    assert!(matches!(
        read(no_x, CloudFormat::Pcd),
        Err(IoError::MissingField { field, .. }) if field == "x"
    ));
    let int_x = b"VERSION 0.7\nFIELDS x y z\nSIZE 2 4 4\nTYPE I F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n";
    assert!(matches!(
        read(int_x, CloudFormat::Pcd),
        Err(IoError::Unsupported { .. })
    ));
    let mismatch = b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n";
    assert!(matches!(
        read(mismatch, CloudFormat::Pcd),
        Err(IoError::Malformed { .. })
    ));
    let no_z = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n";
    assert!(matches!(
        read(no_z, CloudFormat::Ply),
        Err(IoError::MissingField { field, .. }) if field == "z"
    ));
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    let h = "{'descr': '<i8', 'fortran_order': False, 'shape': (1, 3), }\n";
    npy.extend_from_slice(&(h.len() as u16).to_le_bytes());
    npy.extend_from_slice(h.as_bytes());
    npy.extend_from_slice(&[0; 24]);
    assert!(matches!(
        read(&npy, CloudFormat::Npy),
        Err(IoError::Unsupported { .. })
    ));
    // a bogus LZF stream inside a well-formed binary_compressed header
    let mut pcd = b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA binary_compressed\n".to_vec();
    pcd.extend_from_slice(&3u32.to_le_bytes());
    pcd.extend_from_slice(&12u32.to_le_bytes());
    pcd.extend_from_slice(&[0x20, 0x05, 0x00]);
    assert!(matches!(
        read(&pcd, CloudFormat::Pcd),
        Err(IoError::Malformed { .. })
    ));
}

/// Deterministic byte corruption of the real files: any result but a panic.
#[test]
fn corrupted_bytes_never_panic() {
    let files = [
        ("pcd/milk_color.pcd", CloudFormat::Pcd),
        ("mcap/milk_pointcloud2.mcap", CloudFormat::Mcap),
        ("mcap/milk_foxglove.mcap", CloudFormat::Mcap),
    ];
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    for (name, f) in files {
        let orig = real(name);
        for _ in 0..150 {
            let mut b = orig.clone();
            for _ in 0..1 + next() % 4 {
                // Mostly near the start, where headers and record lengths are.
                let at = if next() % 2 == 0 {
                    (next() % 400) as usize
                } else {
                    (next() % b.len() as u64) as usize
                };
                b[at] = next() as u8;
            }
            let _ = read(&b, f);
        }
    }
    for name in [
        "json_cloud.mcap",
        "ros2_organized.mcap",
        "faces_first_be.ply",
        "grid_be_f4_fortran_v2.npy",
    ] {
        let orig = fixture(name);
        let f = CloudFormat::from_extension(name.rsplit('.').next().unwrap()).unwrap();
        for _ in 0..300 {
            let mut b = orig.clone();
            let at = (next() % b.len() as u64) as usize;
            b[at] = next() as u8;
            let _ = read(&b, f);
        }
    }
}

/// Found by the `cloud_pcd` fuzz target: an ascii PCD whose COUNT gives three
/// billion values per point was an allocation of 48 GB (an abort) before the
/// first line was read.
#[test]
fn an_ascii_count_the_data_cannot_hold_is_refused_before_allocating() {
    let bytes = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fuzz/regressions/cloud_pcd/ascii-count-of-three-billion.pcd"
    ))
    .unwrap();
    let e = read(&bytes, CloudFormat::Pcd).unwrap_err().to_string();
    assert!(
        e.contains("values per point, more than its") && e.contains("bytes hold"),
        "{e}"
    );
}

//! Write then read back: PLY, PCD and NPY writers, format dispatch, and a
//! hand-encoded protobuf `foxglove.PointCloud` with a pose in an MCAP made with
//! the `mcap` crate.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::PathBuf;

use goalgrasp::io::{
    read_cloud, read_cloud_bytes, write_npy, write_npy_to_bytes, write_pcd, write_pcd_to_bytes,
    write_ply, write_ply_to_bytes, write_ply_with, CloudFormat, PcdEncoding, PlyEncoding,
    ReadOptions,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// Points with awkward values: non-finite, signed zero, subnormal, huge, and a
/// long pseudo-random tail.
fn awkward() -> Vec<Point3<f64>> {
    let mut v = vec![
        Point3::new(0.1, -0.2, 0.3),
        Point3::new(f64::NAN, f64::INFINITY, f64::NEG_INFINITY),
        Point3::new(-0.0, 5e-324, 1.7976931348623157e308),
        Point3::new(1.0 / 3.0, -2.0 / 7.0, std::f64::consts::PI),
    ];
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    for _ in 0..2000 {
        let mut c = [0.0; 3];
        for x in &mut c {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            *x = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        }
        // Rounded to a grid so that the compressor finds repeats.
        v.push(Point3::new((c[0] * 64.0).round() / 64.0, c[1], 0.75));
    }
    v
}

/// Bit-for-bit equality (NaN equals NaN, -0 differs from 0).
fn assert_bits(got: &[Point3<f64>], want: &[Point3<f64>], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        for k in 0..3 {
            let same = g[k].to_bits() == w[k].to_bits() || (g[k].is_nan() && w[k].is_nan());
            assert!(same, "{what}: point {i} coord {k}: {} vs {}", g[k], w[k]);
        }
    }
}

fn tmp(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("io_roundtrip_{name}"))
}

#[test]
fn ply_all_encodings() {
    let pts = awkward();
    for (enc, kind) in [
        (PlyEncoding::Ascii, "ascii"),
        (PlyEncoding::BinaryLittleEndian, "binary_little_endian"),
        (PlyEncoding::BinaryBigEndian, "binary_big_endian"),
    ] {
        let bytes = write_ply_to_bytes(&pts, enc);
        let c = read_cloud_bytes(&bytes, CloudFormat::Ply, &ReadOptions::default()).unwrap();
        assert_eq!(c.source, format!("ply {kind}"));
        assert_eq!((c.width, c.height), (pts.len() as u32, 1));
        assert_bits(&c.points, &pts, kind);
        let path = tmp(&format!("{kind}.ply"));
        write_ply_with(&path, &pts, enc).unwrap();
        assert_bits(
            &read_cloud(&path, &ReadOptions::default()).unwrap().points,
            &pts,
            kind,
        );
    }
    let path = tmp("default.ply");
    write_ply(&path, &pts).unwrap();
    let c = read_cloud(&path, &ReadOptions::default()).unwrap();
    assert_eq!(c.source, "ply binary_little_endian");
}

#[test]
fn pcd_all_encodings() {
    let pts = awkward();
    for (enc, kind) in [
        (PcdEncoding::Ascii, "ascii"),
        (PcdEncoding::Binary, "binary"),
        (PcdEncoding::BinaryCompressed, "binary_compressed"),
    ] {
        let bytes = write_pcd_to_bytes(&pts, enc);
        let c = read_cloud_bytes(&bytes, CloudFormat::Pcd, &ReadOptions::default()).unwrap();
        assert_eq!(c.source, format!("pcd {kind}"));
        assert_eq!(c.viewpoint, Some(Isometry3::identity()));
        assert_bits(&c.points, &pts, kind);
        let path = tmp(&format!("{kind}.pcd"));
        write_pcd(&path, &pts, enc).unwrap();
        assert_bits(
            &read_cloud(&path, &ReadOptions::default()).unwrap().points,
            &pts,
            kind,
        );
    }
    // The compressor does compress (the raw data is 24 bytes a point).
    let comp = write_pcd_to_bytes(&pts, PcdEncoding::BinaryCompressed);
    assert!(comp.len() < 24 * pts.len() * 9 / 10, "{} bytes", comp.len());
}

#[test]
fn npy_round_trip_and_empty() {
    let pts = awkward();
    let c = read_cloud_bytes(
        &write_npy_to_bytes(&pts),
        CloudFormat::Npy,
        &ReadOptions::default(),
    )
    .unwrap();
    assert_bits(&c.points, &pts, "npy");
    let path = tmp("cloud.npy");
    write_npy(&path, &pts).unwrap();
    assert_bits(
        &read_cloud(&path, &ReadOptions::default()).unwrap().points,
        &pts,
        "npy file",
    );
    // The data starts on a 64-byte boundary, as numpy writes it.
    let b = write_npy_to_bytes(&pts);
    assert_eq!((b.len() - 24 * pts.len()) % 64, 0);
    // Empty clouds round-trip through every writer.
    for (bytes, f) in [
        (write_npy_to_bytes(&[]), CloudFormat::Npy),
        (
            write_ply_to_bytes(&[], PlyEncoding::Ascii),
            CloudFormat::Ply,
        ),
        (
            write_pcd_to_bytes(&[], PcdEncoding::BinaryCompressed),
            CloudFormat::Pcd,
        ),
    ] {
        let c = read_cloud_bytes(&bytes, f, &ReadOptions::default()).unwrap();
        assert!(c.is_empty(), "{f}");
    }
}

#[test]
fn format_from_magic_bytes_when_extension_says_nothing() {
    let pts = awkward();
    for (bytes, name, src) in [
        (write_npy_to_bytes(&pts), "a", "npy"),
        (write_ply_to_bytes(&pts, PlyEncoding::Ascii), "b.dat", "ply"),
        (
            write_pcd_to_bytes(&pts, PcdEncoding::Binary),
            "c.xyz",
            "pcd",
        ),
    ] {
        let path = tmp(name);
        std::fs::write(&path, &bytes).unwrap();
        let c = read_cloud(&path, &ReadOptions::default()).unwrap();
        assert!(c.source.starts_with(src), "{name}: {}", c.source);
        assert_bits(&c.points, &pts, name);
    }
    let path = tmp("junk.bin");
    std::fs::write(&path, b"hello, not a cloud").unwrap();
    assert!(matches!(
        read_cloud(&path, &ReadOptions::default()),
        Err(goalgrasp::io::IoError::UnknownFormat { .. })
    ));
    assert!(matches!(
        read_cloud(&tmp("does_not_exist.ply"), &ReadOptions::default()),
        Err(goalgrasp::io::IoError::Io { .. })
    ));
}

// ---------------------------------------------------------------- protobuf

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn key(out: &mut Vec<u8>, field: u32, wire: u8) {
    varint(out, (u64::from(field) << 3) | u64::from(wire));
}

fn bytes_field(out: &mut Vec<u8>, field: u32, b: &[u8]) {
    key(out, field, 2);
    varint(out, b.len() as u64);
    out.extend_from_slice(b);
}

fn double_field(out: &mut Vec<u8>, field: u32, v: f64) {
    key(out, field, 1);
    out.extend_from_slice(&v.to_le_bytes());
}

/// A `foxglove.PointCloud` with float64 x, y, z after a uint8 field, stride 32.
fn foxglove_pointcloud(pts: &[Point3<f64>], pose: &Isometry3<f64>) -> Vec<u8> {
    let mut m = Vec::new();
    let mut ts = Vec::new();
    key(&mut ts, 1, 0);
    varint(&mut ts, 1_700_000_123);
    key(&mut ts, 2, 0);
    varint(&mut ts, 42);
    bytes_field(&mut m, 1, &ts);
    bytes_field(&mut m, 2, b"base_link");
    let mut p = Vec::new();
    let mut pos = Vec::new();
    for (i, c) in pose.translation.vector.iter().enumerate() {
        double_field(&mut pos, i as u32 + 1, *c);
    }
    let q = pose.rotation.quaternion();
    let mut o = Vec::new();
    for (i, c) in [q.i, q.j, q.k, q.w].iter().enumerate() {
        double_field(&mut o, i as u32 + 1, *c);
    }
    bytes_field(&mut p, 1, &pos);
    bytes_field(&mut p, 2, &o);
    bytes_field(&mut m, 3, &p);
    key(&mut m, 4, 5);
    m.extend_from_slice(&32u32.to_le_bytes());
    for (name, offset, ty) in [
        ("intensity", 0u32, 1u64),
        ("x", 8, 8),
        ("y", 16, 8),
        ("z", 24, 8),
    ] {
        let mut f = Vec::new();
        bytes_field(&mut f, 1, name.as_bytes());
        key(&mut f, 2, 5);
        f.extend_from_slice(&offset.to_le_bytes());
        key(&mut f, 3, 0);
        varint(&mut f, ty);
        bytes_field(&mut m, 5, &f);
    }
    let mut data = Vec::new();
    for (i, pt) in pts.iter().enumerate() {
        data.push(i as u8);
        data.extend_from_slice(&[0; 7]);
        for c in pt.coords.iter() {
            data.extend_from_slice(&c.to_le_bytes());
        }
    }
    bytes_field(&mut m, 6, &data);
    // An unknown field is skipped.
    key(&mut m, 99, 0);
    varint(&mut m, 7);
    m
}

#[test]
fn foxglove_protobuf_pose_is_applied() {
    let pts: Vec<Point3<f64>> = awkward().into_iter().skip(4).take(50).collect();
    let pose = Isometry3::from_parts(
        Translation3::new(0.5, -1.0, 2.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
    );
    // Chunked (zstd, the default), chunked lz4, and plain records without chunks.
    let options = [
        mcap::WriteOptions::new(),
        mcap::WriteOptions::new().compression(Some(mcap::Compression::Lz4)),
        mcap::WriteOptions::new().use_chunks(false),
    ];
    for opts in options {
        let mut w = opts.create(Cursor::new(Vec::new())).unwrap();
        let sid = w
            .add_schema("foxglove.PointCloud", "protobuf", b"(descriptor omitted)")
            .unwrap();
        let other = w.add_schema("foxglove.Log", "protobuf", b"").unwrap();
        let log = w
            .add_channel(other, "/log", "protobuf", &BTreeMap::new())
            .unwrap();
        let cid = w
            .add_channel(sid, "/points", "protobuf", &BTreeMap::new())
            .unwrap();
        let header = |channel_id, sequence| mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: 5,
            publish_time: 5,
        };
        w.write_to_known_channel(&header(log, 0), b"").unwrap();
        w.write_to_known_channel(&header(cid, 0), &foxglove_pointcloud(&pts, &pose))
            .unwrap();
        w.finish().unwrap();
        let bytes = w.into_inner().into_inner();

        let c = read_cloud_bytes(&bytes, CloudFormat::Mcap, &ReadOptions::default()).unwrap();
        assert_eq!(c.source, "mcap /points foxglove.PointCloud #0");
        assert_eq!(c.frame_id.as_deref(), Some("base_link"));
        assert_eq!(c.stamp_ns, Some(1_700_000_123_000_000_042));
        assert_eq!(c.len(), pts.len());
        for (got, p) in c.points.iter().zip(&pts) {
            // 90 degrees about z: (x, y, z) -> (-y, x, z), then the translation.
            let want = Point3::new(-p.y + 0.5, p.x - 1.0, p.z + 2.0);
            assert!((got - want).norm() < 1e-12, "{got} vs {want}");
        }
    }
}

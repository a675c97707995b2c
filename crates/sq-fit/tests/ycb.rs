//! Real meshes: YCB objects rendered by the virtual camera from 8 viewpoints on a
//! table, recovered, and compared with the full mesh (Chamfer distance).

mod common;

use nalgebra::{Point3, Vector3};
use sq_fit::camera::ring_view;
use sq_fit::{chamfer_distance, recover, RecoverOptions, TriMesh};

fn run(name: &str) -> Vec<f64> {
    let mesh = TriMesh::load_stl(common::data(&format!("meshes/ycb/{name}.stl"))).unwrap();
    let truth = mesh.surface_points(0.002);
    let mut out = Vec::new();
    for k in 0..8 {
        let (scene, cam) = ring_view(&mesh, k, 8, 40f64.to_radians(), 0.8).unwrap();
        let cloud = cam.render(&scene, k as u64);
        let r = recover(&cloud, cam.position(), &RecoverOptions::default()).unwrap();
        let fitted: Vec<_> = r
            .fit
            .superquadric
            .sample(0.002)
            .iter()
            .map(|s| s.point)
            .collect();
        let cd = chamfer_distance(&fitted, &truth);
        println!(
            "{name} view {k}: chamfer {:.2} mm, scale {:.3?}, eps {:.2?}, inliers {:.2}, mirrored {}",
            cd * 1e3,
            r.fit.superquadric.scale.as_slice(),
            r.fit.superquadric.epsilon,
            r.fit.stats.inlier_share,
            r.symmetry_plane.is_some()
        );
        out.push(cd);
    }
    let mut s = out.clone();
    s.sort_by(f64::total_cmp);
    println!(
        "{name}: median chamfer {:.2} mm, worst {:.2} mm",
        s[3] * 1e3,
        s[7] * 1e3
    );
    out
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

/// Report of all five objects. The three that are superquadric-like (box, can,
/// bottle) hold to a few mm in every view: the hidden depth of the box seen from
/// above its front, which its points alone leave free (it came out 2-3x too deep in
/// four of the eight views), is bounded by the silhouette term of the fit. The mug
/// (handle, opening) and the banana (bent) are not superquadrics: their median
/// view is held to 1 cm, and the banana's worst view is printed, not asserted.
#[test]
fn ycb_objects_from_eight_views() {
    for (name, worst_bound) in [
        ("003_cracker_box", Some(0.008)),
        ("005_tomato_soup_can", Some(0.008)),
        ("006_mustard_bottle", Some(0.008)),
        ("025_mug", Some(0.012)),
        ("011_banana", None),
    ] {
        let v = run(name);
        let m = median(&v);
        assert!(m < 0.01, "{name}: median Chamfer {m}");
        if let Some(b) = worst_bound {
            let worst = v.iter().copied().fold(0.0, f64::max);
            assert!(worst < b, "{name}: worst view's Chamfer {worst}");
        }
    }
}

/// The mesh's oriented bounding box, upright (the YCB meshes stand on z): the
/// turn about z of least footprint, in 0.1° steps. Its axes and half extents.
fn upright_box(mesh: &TriMesh) -> ([Vector3<f64>; 3], Vector3<f64>) {
    let mut best = (f64::MAX, 0.0, Vector3::zeros());
    for k in 0..900 {
        let a = (k as f64 * 0.1).to_radians();
        let (c, s) = (a.cos(), a.sin());
        let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
        for v in &mesh.vertices {
            let l = Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z);
            lo = lo.inf(&l);
            hi = hi.sup(&l);
        }
        let half = (hi - lo) * 0.5;
        if half.x * half.y < best.0 {
            best = (half.x * half.y, a, half);
        }
    }
    let (c, s) = (best.1.cos(), best.1.sin());
    (
        [
            Vector3::new(c, s, 0.0),
            Vector3::new(-s, c, 0.0),
            Vector3::z(),
        ],
        best.2,
    )
}

/// Issue 18: fitted on the complete noise-free surface (4,000 points over the
/// whole mesh, as `fit --no-mirror --no-table` sees it), the box and the can
/// fill their meshes' boxes: every semi-axis within 2 mm of the box's. A robust
/// fit alone settles on the majority of the points: the can's lids are recessed
/// 5–6 mm below its rims, the box's faces bulge (it came out 9 and 6 mm short).
#[test]
fn whole_surfaces_fill_their_boxes() {
    for name in ["003_cracker_box", "005_tomato_soup_can"] {
        let mesh = TriMesh::load_stl(common::data(&format!("meshes/ycb/{name}.stl"))).unwrap();
        let points = mesh.sample_surface(4000, 18);
        let opts = RecoverOptions {
            mirror: false,
            use_table: false,
            ..RecoverOptions::default()
        };
        let sq = recover(&points, Point3::origin(), &opts)
            .unwrap()
            .fit
            .superquadric;
        let (axes, half) = upright_box(&mesh);
        println!(
            "{name}: fitted {:.4?} eps {:.2?}, box {:.4?}",
            sq.scale.as_slice(),
            sq.epsilon,
            half.as_slice()
        );
        // the fitted axis along the box's z (the can's axis, the box's height)
        let axis = |j: usize| sq.pose.rotation * Vector3::ith(j, 1.0);
        let along = |a: &Vector3<f64>| {
            (0..3)
                .map(|j| (j, a.dot(&axis(j)).abs()))
                .max_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap()
        };
        let (jz, cos) = along(&axes[2]);
        let deg = cos.min(1.0).acos().to_degrees();
        assert!(
            deg < 3.0,
            "{name}: the box's z is {deg}° off the fit's axis"
        );
        // across it: a round footprint (the can's) leaves the turn free, so the
        // two sizes are compared in order, and a long one by direction too
        let mut across: Vec<usize> = (0..3).filter(|&j| j != jz).collect();
        if (half.x - half.y).abs() > 0.005 {
            let (jx, cos) = along(&axes[0]);
            let deg = cos.min(1.0).acos().to_degrees();
            assert!(
                deg < 3.0 && jx != jz,
                "{name}: the box's x is {deg}° off the fit's"
            );
            across = vec![jx, 3 - jx - jz];
        } else if (sq.scale[across[0]] - sq.scale[across[1]]) * (half.x - half.y) < 0.0 {
            across.swap(0, 1);
        }
        for (k, j) in [(0, across[0]), (1, across[1]), (2, jz)] {
            let d = sq.scale[j] - half[k];
            assert!(
                d.abs() <= 0.002,
                "{name}: semi-axis {k} fitted {} vs the box's {} ({:+.1} mm)",
                sq.scale[j],
                half[k],
                d * 1e3
            );
        }
    }
}

//! Real meshes: YCB objects rendered by the virtual camera from 8 viewpoints on a
//! table, recovered, and compared with the full mesh (Chamfer distance).

mod common;

use nalgebra::{Point3, Vector3};
use sq_fit::camera::{look_at, Scene, TableTop, VirtualCamera};
use sq_fit::{chamfer_distance, recover, Plane, RecoverOptions, TriMesh};

fn run(name: &str) -> Vec<f64> {
    let mesh = TriMesh::load_stl(common::data(&format!("meshes/ycb/{name}.stl"))).unwrap();
    let (lo, hi) = mesh.bounds().unwrap();
    let center = Point3::from((lo.coords + hi.coords) * 0.5);
    let truth = mesh.surface_points(0.002);
    let table = Plane {
        normal: Vector3::z_axis(),
        offset: lo.z,
    };
    let mut out = Vec::new();
    for k in 0..8 {
        let az = k as f64 * std::f64::consts::FRAC_PI_4 + 0.2;
        let el = 40f64.to_radians();
        let eye = center + Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()) * 0.8;
        let cam = VirtualCamera::kinect(look_at(eye, center, Vector3::z()).unwrap());
        let mut scene = Scene::new();
        scene.add_mesh(mesh.clone()).add_table(TableTop {
            plane: table,
            center: Point3::new(center.x, center.y, lo.z),
            half_extent: 0.25,
        });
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

//! Debug one YCB view: `cargo run --release -p goalgrasp-sq-fit --example ycb_view -- MESH.stl VIEW`
use nalgebra::{Isometry3, Point3, Vector3};
use sq_fit::camera::{look_at, Scene, TableTop, VirtualCamera};
use sq_fit::symmetry::ViewCheck;
use sq_fit::{chamfer_distance, recover, Plane, RecoverOptions, Superquadric, TriMesh};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mesh = TriMesh::load_stl(&args[1]).unwrap();
    let k: usize = args[2].parse().unwrap();
    let (lo, hi) = mesh.bounds().unwrap();
    let center = Point3::from((lo.coords + hi.coords) * 0.5);
    let truth = mesh.surface_points(0.002);
    let table = Plane {
        normal: Vector3::z_axis(),
        offset: lo.z,
    };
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
    let mut opts = RecoverOptions::default();
    if let Some(w) = args.get(3) {
        opts.fit.hidden_weight = w.parse().unwrap();
    }
    let r = recover(&cloud, cam.position(), &opts).unwrap();
    let (mut plo, mut phi) = (Vector3::repeat(9.0), Vector3::repeat(-9.0));
    for p in &r.object_points {
        plo = plo.inf(&p.coords);
        phi = phi.sup(&p.coords);
    }
    println!("mesh half {:.3?}", ((hi - lo) * 0.5).as_slice());
    println!("observed extent {:.3?}", (phi - plo).as_slice());
    let sq = r.fit.superquadric;
    println!(
        "fit scale {:.3?} eps {:.2?} t {:.3?} rot {:.2?} mirrored {}",
        sq.scale.as_slice(),
        sq.epsilon,
        sq.pose.translation.vector.as_slice(),
        sq.pose.rotation.euler_angles(),
        r.symmetry_plane.is_some()
    );
    let vc = ViewCheck::new(&r.object_points, cam.position(), &opts.symmetry);
    let tau2: f64 = 0.004f64.powi(2);
    let rank = |s: &Superquadric| {
        let t = r
            .object_points
            .iter()
            .map(|p| s.radial_distance(p).powi(2).min(tau2))
            .sum::<f64>()
            / r.object_points.len() as f64;
        (t / tau2, vc.violation(s))
    };
    let tb = Superquadric::new(
        Isometry3::translation(center.x, center.y, center.z),
        (hi - lo) * 0.5,
        [0.1, 0.1],
    )
    .unwrap();
    let chamfer = |s: &Superquadric| {
        let f: Vec<_> = s.sample(0.002).iter().map(|x| x.point).collect();
        chamfer_distance(&f, &truth) * 1e3
    };
    println!("fit  rank {:.4?} chamfer {:.2}", rank(&sq), chamfer(&sq));
    println!("true rank {:.4?} chamfer {:.2}", rank(&tb), chamfer(&tb));
    println!("stats {:?}", r.fit.stats);
}

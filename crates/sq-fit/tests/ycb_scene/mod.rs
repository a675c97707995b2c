//! A cluttered table for tests and benches: ten YCB objects (two of each
//! shared mesh), seen by a virtual Kinect as one organized 640 × 480 cloud.
#![allow(dead_code)]

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use sq_fit::camera::{look_at, Scene, TableTop, VirtualCamera};
use sq_fit::objects::ImageSize;
use sq_fit::{Plane, TriMesh};

/// The meshes, by file stem.
pub const MESHES: [&str; 5] = [
    "003_cracker_box",
    "005_tomato_soup_can",
    "006_mustard_bottle",
    "011_banana",
    "025_mug",
];

/// One placed object: its mesh's name and its mesh in the world.
pub struct Placed {
    /// The mesh's file stem.
    pub name: &'static str,
    /// The mesh where it stands.
    pub mesh: TriMesh,
}

/// The rendered table.
pub struct TableScene {
    /// The objects, in the order placed.
    pub objects: Vec<Placed>,
    /// The organized cloud (world frame, NaN where nothing was hit).
    pub points: Vec<Point3<f64>>,
    /// Its image size.
    pub image: ImageSize,
    /// The camera's position.
    pub camera: Point3<f64>,
}

/// Ten objects on a table (z = 0) in two rows, 18 cm apart, each turned by a
/// seeded yaw; the camera 0.9 m in front of the table and 0.75 m above it.
pub fn ten_objects(data: &dyn Fn(&str) -> String, seed: u64) -> TableScene {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut scene = Scene::new();
    let mut objects = Vec::new();
    for row in 0..2 {
        for (k, name) in MESHES.iter().enumerate() {
            let mesh = TriMesh::load_stl(data(&format!("meshes/ycb/{name}.stl"))).unwrap();
            let (lo, hi) = mesh.bounds().unwrap();
            // centred over its place, resting on z = 0
            let c = Vector3::new((lo.x + hi.x) * 0.5, (lo.y + hi.y) * 0.5, lo.z);
            let place = Vector3::new(-0.36 + 0.18 * k as f64, -0.12 + 0.24 * row as f64, 0.0);
            let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let iso = Isometry3::from_parts(
                Translation3::from(place),
                UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
            ) * Translation3::from(-c);
            let m = mesh.transformed(&iso);
            scene.add_mesh(m.clone());
            objects.push(Placed { name, mesh: m });
        }
    }
    scene.add_table(TableTop {
        plane: Plane {
            normal: Vector3::z_axis(),
            offset: 0.0,
        },
        center: Point3::origin(),
        half_extent: 0.6,
    });
    let eye = Point3::new(0.0, -0.9, 0.75);
    let cam =
        VirtualCamera::kinect(look_at(eye, Point3::new(0.0, 0.0, 0.05), Vector3::z()).unwrap());
    let points = cam.render_organized(&scene, seed);
    TableScene {
        objects,
        points,
        image: ImageSize {
            width: cam.width as usize,
            height: cam.height as usize,
        },
        camera: cam.position(),
    }
}

//! Writes `assets/scenes/demo.mcap`: the demo scene seen by the virtual depth
//! camera (Kinect-like noise), as a `foxglove.PointCloud` in the camera frame.
//!
//! `cargo run --release --example make_demo_recording` (deterministic: seeded).
use goalgrasp::io::SceneRecorder;
use goalgrasp::sq_fit::camera::{Scene as View, TableTop, VirtualCamera};
use goalgrasp::sq_fit::{Plane, Superquadric};
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = goalgrasp::Scene::from_file(root.join("assets/scenes/demo.toml"))?;
    let start = scene
        .spec
        .object
        .start
        .clone()
        .ok_or("demo scene needs object.start")?
        .isometry();
    let table = scene.spec.table.clone().ok_or("demo scene needs a table")?;
    let top = table.top();
    let object = Superquadric::new(start, Vector3::new(0.03, 0.045, 0.08), [0.1, 0.1])?;
    // clutter: a can standing beside the object
    let can = Superquadric::new(
        Isometry3::from_parts(
            Translation3::new(0.78, -0.25, top + 0.06),
            UnitQuaternion::identity(),
        ),
        Vector3::new(0.035, 0.035, 0.06),
        [0.1, 1.0],
    )?;
    let mut view = View::new();
    view.add_superquadric(object)
        .add_superquadric(can)
        .add_table(TableTop {
            plane: Plane {
                normal: Unit::new_normalize(Vector3::z()),
                offset: top,
            },
            center: Point3::new(table.center[0], table.center[1], top),
            half_extent: 0.4,
        });
    let pose = scene.camera_pose();
    let mut cam = VirtualCamera::kinect(pose);
    cam.width = 320;
    cam.height = 240;
    cam.fx = 262.5;
    cam.fy = 262.5;
    cam.cx = 159.5;
    cam.cy = 119.5;
    let world = cam.render(&view, 7);
    let inv = pose.inverse();
    let in_camera: Vec<Point3<f64>> = world.iter().map(|p| inv * p).collect();
    let out = root.join("assets/scenes/demo.mcap");
    let mut rec = SceneRecorder::create(&out)?;
    rec.point_cloud("/camera/points", 0, "camera", &in_camera)?;
    rec.frame_transform("/tf", 0, "world", "camera", &pose)?;
    rec.finish()?;
    println!("{} points -> {}", in_camera.len(), out.display());
    Ok(())
}

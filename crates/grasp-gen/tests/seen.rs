//! The open fingers against a real surface: YCB meshes
//! (`../shared/data/meshes/ycb`) seen by the virtual Kinect, fitted, their
//! candidates screened against the seen points ([`grasp_gen::seen`]) and every
//! refusal checked against the mesh itself.

use grasp_gen::seen::{screen, SeenOptions, SeenSurface};
use grasp_gen::{generate, CloseFailure, Hand};
use kinematics::Geometry;
use nalgebra::Isometry3;
use parry3d_f64::glamx::DQuat;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::intersection_test;
use parry3d_f64::shape::{Cuboid, TriMesh as ParryMesh};
use sq_fit::camera::ring_view;
use sq_fit::TriMesh;
use sq_fit::{recover, RecoverOptions, Superquadric};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");

struct Screened {
    closing: usize,
    refused: Vec<(Isometry3<f64>, f64)>,
    mesh: ParryMesh,
}

/// The mesh `name` on a table seen by the virtual Kinect from view `k` of 8
/// (around it, 40° up, 0.8 m away), fitted as the pipeline fits (the table,
/// the mirror), its candidates generated on the fit and screened against the
/// seen points: the refused ones' grasps and widths, and the whole mesh in
/// the fit's frame.
fn screened(name: &str, k: usize, hand: &Hand, opts: &SeenOptions) -> Screened {
    let mesh = TriMesh::load_stl(format!("{DATA}/meshes/ycb/{name}.stl")).unwrap();
    let (scene, cam) = ring_view(&mesh, k, 8, 40f64.to_radians(), 0.8).unwrap();
    let cloud = cam.render(&scene, k as u64);
    let r = recover(&cloud, cam.position(), &RecoverOptions::default()).unwrap();
    let sq = r.fit.superquadric;
    let local = Superquadric::new(Isometry3::identity(), sq.scale, sq.epsilon).unwrap();
    let mut candidates = generate(hand, &local, &Default::default()).unwrap();
    let widths: Vec<Option<f64>> = candidates.iter().map(|c| c.width()).collect();
    let closing = widths.iter().filter(|w| w.is_some()).count();
    let seen = SeenSurface::from_frame(&r.object_points, &sq.pose);
    let n = screen(&mut candidates, hand, &seen, opts);
    let refused: Vec<(Isometry3<f64>, f64)> = candidates
        .iter()
        .zip(&widths)
        .filter(|(c, _)| matches!(c.closure, Err(CloseFailure::SeenSurface { .. })))
        .map(|(c, w)| (c.object_to_tcp, w.unwrap()))
        .collect();
    assert_eq!(n, refused.len());
    let inv = sq.pose.inverse();
    let vertices: Vec<Vector> = mesh
        .vertices
        .iter()
        .map(|p| {
            let q = inv * p;
            Vector::new(q.x, q.y, q.z)
        })
        .collect();
    let mesh = ParryMesh::new(vertices, mesh.triangles.clone()).unwrap();
    Screened {
        closing,
        refused,
        mesh,
    }
}

/// parry's pose of an isometry.
fn pose(iso: &Isometry3<f64>) -> Pose {
    let (t, q) = (iso.translation.vector, iso.rotation.quaternion());
    Pose::from_parts(
        Vector::new(t.x, t.y, t.z),
        DQuat::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// Whether the real surface touches a finger's swept box of the grasp `tcp`
/// open for `width` (parry, in double precision). The box is not shrunk by the
/// tolerance: a seen point is the surface plus the sensor's noise, so a
/// surface that grazes the finger can put a few points deeper than it.
fn crosses(hand: &Hand, s: &Screened, tcp: &Isometry3<f64>, width: f64, o: &SeenOptions) -> bool {
    hand.finger_geometry(hand.opening_for(width, o.finger_clearance))
        .iter()
        .any(|(place, g)| {
            let Geometry::Box { half_extents: h } = g else {
                return false;
            };
            // swept back along the approach
            let half = Vector::new(h.x, h.y, h.z + 0.5 * o.approach);
            let centre = place * Isometry3::translation(0.0, 0.0, -0.5 * o.approach);
            intersection_test(
                &pose(&(tcp * centre)),
                &Cuboid::new(half),
                &Pose::IDENTITY,
                &s.mesh,
            )
            .unwrap()
            .intersecting
        })
}

/// A banana is no superquadric: the straight fit of some views leaves its
/// curve, and the fingers opened for the fit would come down on it. A can is
/// one, well fitted from every view: nothing is refused. Every refusal is
/// real: parry finds the mesh itself in the refused finger's swept box.
#[test]
fn the_fingers_are_refused_where_the_real_surface_is_and_only_there() {
    let hand = Hand::franka();
    let opts = SeenOptions::default();
    let mut totals = Vec::new();
    for name in ["011_banana", "005_tomato_soup_can", "003_cracker_box"] {
        let (mut closing, mut refused, mut views_refused) = (0, 0, 0);
        for k in 0..8 {
            let s = screened(name, k, &hand, &opts);
            for (tcp, width) in &s.refused {
                assert!(
                    crosses(&hand, &s, tcp, *width, &opts),
                    "{name} view {k}: a refusal parry does not confirm"
                );
            }
            println!(
                "{name} view {k}: {} closing candidates, {} refused",
                s.closing,
                s.refused.len()
            );
            closing += s.closing;
            refused += s.refused.len();
            views_refused += usize::from(!s.refused.is_empty());
        }
        totals.push((closing, refused, views_refused));
    }
    let [banana, can, boxed] = totals[..] else {
        unreachable!()
    };
    println!(
        "(closing, refused, views with a refusal): banana {banana:?}, can {can:?}, box {boxed:?}"
    );
    assert!(banana.2 >= 1 && banana.1 > 0, "banana: {banana:?}");
    assert!(can.0 > 0 && can.1 == 0, "can: {can:?}");
    // the box is refused only where its fit of that view misses the box (every
    // refusal above is confirmed), and never in most views
    assert!(boxed.0 > 0 && boxed.2 <= 3, "box: {boxed:?}");
    // off: nothing refused
    let off = SeenOptions {
        min_points: 0,
        ..opts
    };
    assert!(screened("011_banana", 0, &hand, &off).refused.is_empty());
}

//! The survey of a real organized Kinect-class scan (PCL's mug on a table):
//! ids, the range limit, the border cut and the quality gate.

mod common;

use nalgebra::Point3;
use sq_fit::cloud::Selector;
use sq_fit::objects::{survey, Concern, ImageSize, SurveyOptions};
use sq_fit::{recover, Error, RecoverOptions};

fn mug() -> (Vec<Point3<f64>>, ImageSize) {
    let pcd = common::read_pcd(&common::data(
        "clouds/pcd/table_scene_mug_stereo_textured.pcd",
    ))
    .unwrap();
    let im = ImageSize {
        width: pcd.width,
        height: pcd.height,
    };
    (pcd.points, im)
}

/// The columns `0..keep` of an organized cloud.
fn crop(points: &[Point3<f64>], im: ImageSize, keep: usize) -> (Vec<Point3<f64>>, ImageSize) {
    let out = (0..im.height)
        .flat_map(|r| points[r * im.width..r * im.width + keep].iter().copied())
        .collect();
    (
        out,
        ImageSize {
            width: keep,
            height: im.height,
        },
    )
}

fn options(im: ImageSize, max_range: f64) -> RecoverOptions {
    RecoverOptions {
        image: Some(im),
        max_range,
        ..RecoverOptions::default()
    }
}

#[test]
fn the_floor_is_no_table_within_range_and_far_objects_are_flagged() {
    let (pts, im) = mug();
    // without a range the floor 2 m away wins RANSAC, and what is fitted is
    // the background: the gate refuses it, naming the measures
    let e = recover(&pts, Point3::origin(), &options(im, f64::INFINITY)).unwrap_err();
    match &e {
        Error::NotWholeObject { id: 0, reasons } => {
            assert!(reasons.contains("residual"), "{reasons}")
        }
        other => panic!("{other:?}"),
    }
    // with the range, the table 0.8 m away is found and the mug is object 0
    let r = recover(&pts, Point3::origin(), &options(im, 1.5)).unwrap();
    println!("{:?} {:?}", r.fit.superquadric, r.quality);
    assert_eq!(r.object_id, 0);
    let table = r.table.unwrap();
    assert!(table.signed_distance(&Point3::origin()) < 1.0);
    let o = &r.objects[0];
    assert!(!o.flags.beyond_range && !o.flags.cut_by_image_border);
    assert_eq!(o.border_share, Some(0.0));
    assert!(
        (0.07..0.13).contains(&o.size.z),
        "the mug's height {}",
        o.size.z
    );
    assert!(r.quality.refusals.is_empty());
    // an object beyond the range is flagged, not dropped, keeps its id, and
    // is chosen by nothing but by name, which says why not
    let near = survey(
        &pts,
        Point3::origin(),
        &SurveyOptions {
            max_range: 0.75,
            image: Some(im),
            ..SurveyOptions::default()
        },
    )
    .unwrap();
    let flags: Vec<_> = near
        .objects
        .iter()
        .map(|o| (o.id, o.points, o.distance, o.flags))
        .collect();
    println!("{flags:?}");
    assert!(near.segmentation.table.is_some());
    let m = &near.objects[0];
    assert!(m.flags.beyond_range && (m.distance - 0.762).abs() < 0.01);
    assert_eq!(
        near.choose(Selector::Largest).unwrap_err(),
        Error::NoCluster
    );
    assert!(matches!(
        near.choose(Selector::Id(0)).unwrap_err(),
        Error::BeyondRange { id: 0, .. }
    ));
}

#[test]
fn a_mug_cut_by_the_image_border_is_refused() {
    let (pts, im) = mug();
    let whole = recover(&pts, Point3::origin(), &options(im, 1.5)).unwrap();
    // the mug's centre in the image (the PCL scan's intrinsics are not in the
    // file; the column of its points' median x/z is enough to cut through it)
    let mut cols: Vec<usize> = pts
        .iter()
        .enumerate()
        .filter(|(_, p)| {
            p.x.is_finite()
                && whole
                    .object_points
                    .iter()
                    .any(|q| (*q - **p).norm() < 0.003)
        })
        .map(|(i, _)| i % im.width)
        .collect();
    cols.sort_unstable();
    let mid = cols[cols.len() / 2];
    println!(
        "mug columns {}..{}, cut at {mid}",
        cols[0],
        cols[cols.len() - 1]
    );
    let (cut, cim) = crop(&pts, im, mid);
    let e = recover(&cut, Point3::origin(), &options(cim, 1.5)).unwrap_err();
    println!("{e}");
    match &e {
        Error::NotWholeObject { reasons, .. } => {
            assert!(reasons.contains("image border"), "{reasons}")
        }
        other => panic!("{other:?}"),
    }
    // allow_partial goes on, and keeps the refusal in the verdict
    let r = recover(
        &cut,
        Point3::origin(),
        &RecoverOptions {
            allow_partial: true,
            ..options(cim, 1.5)
        },
    )
    .unwrap();
    assert!(r.objects[r.object_id].flags.cut_by_image_border);
    assert!(r
        .quality
        .refusals
        .iter()
        .any(|c| matches!(c, Concern::BorderCut { .. })));
    // unorganized, the same points are not known to be cut
    let r = recover(
        &cut,
        Point3::origin(),
        &RecoverOptions {
            image: None,
            ..options(cim, 1.5)
        },
    )
    .unwrap();
    assert_eq!(r.objects[r.object_id].border_share, None);
}

#[test]
fn choices_by_id_and_point_say_what_there_is() {
    let (pts, im) = mug();
    let o = options(im, 1.5);
    let e = recover(
        &pts,
        Point3::origin(),
        &RecoverOptions {
            select: Selector::Id(3),
            ..o.clone()
        },
    )
    .unwrap_err();
    assert_eq!(e, Error::NoSuchObject { id: 3, count: 1 });
    assert!(e.to_string().contains("ids 0..1"), "{e}");
    let whole = recover(&pts, Point3::origin(), &o).unwrap();
    let c = whole.objects[0].centroid;
    let r = recover(
        &pts,
        Point3::origin(),
        &RecoverOptions {
            select: Selector::NearestTo(c + nalgebra::Vector3::new(0.02, 0.0, 0.0)),
            ..o.clone()
        },
    )
    .unwrap();
    assert_eq!(r.object_id, 0);
    assert!((r.near_distance.unwrap() - 0.02).abs() < 1e-9);
    let e = recover(
        &pts,
        Point3::origin(),
        &RecoverOptions {
            select: Selector::NearestTo(c + nalgebra::Vector3::new(0.5, 0.0, 0.0)),
            ..o
        },
    )
    .unwrap_err();
    println!("{e}");
    assert!(
        matches!(e, Error::NothingNear { nearest: 0, distance, .. } if (distance - 0.5).abs() < 1e-9),
        "{e:?}"
    );
}

mod ycb_scene;

/// Ten YCB objects on a table, one organized Kinect view: every object is
/// found once, with its own id, and its measured size is the mesh's.
#[test]
fn ten_objects_on_a_table_are_each_found_and_measured() {
    let s = ycb_scene::ten_objects(&common::data, 3);
    let o = RecoverOptions {
        image: Some(s.image),
        ..RecoverOptions::default()
    };
    let sv = survey(&s.points, s.camera, &o.survey_options()).unwrap();
    let t = sv.segmentation.table.unwrap();
    assert!(t.normal.z > 0.999 && t.offset.abs() < 0.003, "{t:?}");
    println!(
        "{:?}",
        sv.objects
            .iter()
            .map(|o| (o.id, o.points, o.size, o.flags))
            .collect::<Vec<_>>()
    );
    assert_eq!(sv.objects.len(), 10, "one object per mesh");
    for placed in &s.objects {
        let (lo, hi) = placed.mesh.bounds().unwrap();
        let centre = Point3::from((lo.coords + hi.coords) * 0.5);
        // the object nearest the mesh's centre is it, and no other object is
        let near: Vec<_> = sv
            .objects
            .iter()
            .filter(|o| (o.centroid.xy() - centre.xy()).norm() < 0.06)
            .collect();
        assert_eq!(near.len(), 1, "{}: {near:?}", placed.name);
        let o = near[0];
        assert!(!o.flags.cut_by_image_border && !o.flags.outside_table && !o.flags.beyond_range);
        // seen from one side: its height is the mesh's within a centimetre
        assert!(
            (o.size.z - (hi.z - lo.z)).abs() < 0.012,
            "{}: height {} vs {}",
            placed.name,
            o.size.z,
            hi.z - lo.z
        );
    }
    // every object fits and none is refused (the bananas, no superquadric,
    // draw warnings)
    let fits = sq_fit::fit_objects(&sv, s.camera, &o);
    for (obj, f) in sv.objects.iter().zip(&fits) {
        let (f, q) = f.as_ref().unwrap();
        println!("object{} {:?} {q:?}", obj.id, f.fit.superquadric.scale);
        assert!(q.refusals.is_empty(), "object{}: {q:?}", obj.id);
    }
}

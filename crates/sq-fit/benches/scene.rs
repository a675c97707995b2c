//! Real scenes, whole: `fit` of one object and `objects` (every object found
//! and fitted) on PCL's 640 × 480 mug scan (307,200 points, organized) and on
//! a rendered table of ten YCB objects (640 × 480):
//! `cargo bench -p goalgrasp-sq-fit --bench scene`. Budgets (issue 18): a fit
//! ≤ 120 ms, `objects` ≤ 250 ms for ten objects.
#![allow(missing_docs)] // criterion's macros generate undocumented items
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Point3;
use sq_fit::objects::{survey, ImageSize};
use sq_fit::{fit_objects, recover, RecoverOptions};

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "../tests/ycb_scene/mod.rs"]
mod ycb_scene;

fn bench(c: &mut Criterion) {
    let pcd = common::read_pcd(&common::data(
        "clouds/pcd/table_scene_mug_stereo_textured.pcd",
    ))
    .unwrap();
    let mug = RecoverOptions {
        image: Some(ImageSize {
            width: pcd.width,
            height: pcd.height,
        }),
        max_range: 1.5,
        ..RecoverOptions::default()
    };
    let o = Point3::origin();
    c.bench_function("fit_mug_scan_640x480", |b| {
        b.iter(|| recover(&pcd.points, o, &mug).unwrap())
    });
    c.bench_function("objects_mug_scan_640x480", |b| {
        b.iter(|| {
            let sv = survey(&pcd.points, o, &mug.survey_options()).unwrap();
            fit_objects(&sv, o, &mug)
        })
    });
    let t = Instant::now();
    let s = ycb_scene::ten_objects(&common::data, 3);
    eprintln!(
        "rendered the ten objects in {:.1} s",
        t.elapsed().as_secs_f64()
    );
    let ten = RecoverOptions {
        image: Some(s.image),
        ..RecoverOptions::default()
    };
    c.bench_function("fit_ten_ycb_640x480", |b| {
        b.iter(|| recover(&s.points, s.camera, &ten).unwrap())
    });
    c.bench_function("objects_ten_ycb_640x480", |b| {
        b.iter(|| {
            let sv = survey(&s.points, s.camera, &ten.survey_options()).unwrap();
            assert_eq!(sv.objects.len(), 10);
            fit_objects(&sv, s.camera, &ten)
        })
    });
}

criterion_group! { name = benches; config = Criterion::default().sample_size(20); targets = bench }
criterion_main!(benches);

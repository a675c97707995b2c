//! `goalgrasp objects CLOUD`: the table and every object on it, with the ids
//! `fit --object`, a scene's `[object] id` and the clutter names (`object3`) use.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Result};
use clap::Args;
use nalgebra::{Isometry3, Point3};
use serde_json::{json, Value};

use goalgrasp::sq_fit::objects::{Quality, Survey};
use goalgrasp::sq_fit::{fit_objects, Plane, RecoverOptions, Superquadric};
use goalgrasp::{Pipeline, Scene};

use crate::cli::fit::{cloud_options, concerns_json, image_of, parse_xyz, FitSetup};
use crate::cli::plan::{read_input_cloud, rows};

#[derive(Args, Debug)]
pub struct ObjectsArgs {
    /// The cloud: PLY, PCD, NPY or MCAP.
    pub cloud: PathBuf,
    /// Camera position in the cloud's frame (default: the file's viewpoint, else
    /// the origin); not with --scene, whose camera pose is used.
    #[arg(long, value_parser = parse_xyz, allow_hyphen_values = true, conflicts_with = "scene")]
    pub camera: Option<[f64; 3]>,
    /// A scene file: the cloud is in its cloud frame, segmented as `plan` does
    /// it (its options, `max_range`), and centroids are given in the world too.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub fit: FitSetup,
    /// MCAP topic (default: the first point-cloud topic).
    #[arg(long)]
    pub topic: Option<String>,
    /// Draw the objects coloured by id over the table, with their fitted shapes,
    /// seen from above the table (PNG whatever the name).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// One object's fit, or why there is none.
struct ObjectFitResult {
    fit: std::result::Result<(Superquadric, goalgrasp::sq_fit::fit::FitStats), String>,
    quality: Quality,
}

pub fn objects(a: &ObjectsArgs) -> Result<()> {
    let t0 = Instant::now();
    let mut outputs = crate::output::Outputs::new();
    outputs.input("CLOUD", &a.cloud);
    if let Some(s) = &a.scene {
        outputs.input("--scene", s);
    }
    if let Some(png) = &a.png {
        outputs.check(png)?;
    }
    let cloud = read_input_cloud(&a.cloud, a.topic.clone())?;
    if cloud.is_empty() {
        bail!("{}: the cloud has no points", a.cloud.display());
    }
    let image = image_of(&cloud);
    // The survey runs in the frame the plan works in: the world with a scene.
    let (sv, camera, opts, to_cloud): (
        Survey,
        Point3<f64>,
        RecoverOptions,
        Option<Isometry3<f64>>,
    ) = match &a.scene {
        Some(path) => {
            let scene = Scene::from_file(path)?;
            let frame = scene.spec.camera.cloud_frame;
            let cam = scene.camera_pose();
            let pipeline = Pipeline::new(scene)?;
            let s = pipeline.survey(&cloud.points, image)?;
            let back = match frame {
                goalgrasp::scene::CloudFrame::Camera => cam.inverse(),
                goalgrasp::scene::CloudFrame::World => Isometry3::identity(),
            };
            (s.survey, s.camera, s.options, Some(back))
        }
        None => {
            let camera = match (a.camera, cloud.viewpoint) {
                (Some(c), _) => Point3::new(c[0], c[1], c[2]),
                (None, Some(v)) => Point3::from(v.translation.vector),
                (None, None) => Point3::origin(),
            };
            let opts = cloud_options(&a.fit, image);
            let sv =
                goalgrasp::sq_fit::objects::survey(&cloud.points, camera, &opts.survey_options())?;
            (sv, camera, opts, None)
        }
    };
    let table = sv.segmentation.table.filter(|_| opts.use_table);
    let fits: Vec<ObjectFitResult> = fit_objects(&sv, camera, &opts)
        .into_iter()
        .map(|r| match r {
            Ok((f, quality)) => ObjectFitResult {
                fit: Ok((f.fit.superquadric, f.fit.stats)),
                quality,
            },
            Err(e) => ObjectFitResult {
                fit: Err(e.to_string()),
                quality: Quality::default(),
            },
        })
        .collect();
    let elapsed = t0.elapsed();
    if let Some(png) = &a.png {
        let staged = outputs.stage(png)?;
        draw_objects(&staged, &sv, &fits, table.as_ref())?;
        outputs.commit()?;
    }
    let frame = if a.scene.is_some() { "world" } else { "cloud" };
    let objects: Vec<Value> = sv
        .objects
        .iter()
        .zip(&fits)
        .map(|(o, f)| {
            let c = o.centroid;
            let in_cloud = to_cloud.map(|t| t * c).unwrap_or(c);
            let (sq, stats) = match &f.fit {
                Ok((sq, st)) => (
                    json!({"scale": [sq.scale.x, sq.scale.y, sq.scale.z], "epsilon": sq.epsilon, "pose": rows(&sq.pose)}),
                    json!({"residual": st.residual, "inlier_share": st.inlier_share, "points_used": st.points_used}),
                ),
                Err(e) => (Value::Null, json!({"fit_error": e})),
            };
            let mut v = json!({
                "id": o.id,
                "name": goalgrasp::pipeline::object_name(o.id),
                "points": o.points,
                "centroid": [in_cloud.x, in_cloud.y, in_cloud.z],
                "centroid_world": to_cloud.map(|_| [c.x, c.y, c.z]),
                "size": [o.size.x, o.size.y, o.size.z],
                "distance_m": o.distance,
                "border_share": o.border_share,
                "flags": {
                    "cut_by_image_border": o.flags.cut_by_image_border,
                    "outside_table": o.flags.outside_table,
                    "beyond_range": o.flags.beyond_range,
                    "few_points": o.flags.few_points,
                },
                "superquadric": sq,
                "refusals": concerns_json(&f.quality.refusals),
                "warnings": concerns_json(&f.quality.warnings),
            });
            if let (Value::Object(m), Value::Object(s)) = (&mut v, stats) {
                m.extend(s);
            }
            v
        })
        .collect();
    if a.json {
        let t = table.map(|p| plane_json(&p));
        println!(
            "{}",
            json!({
                "frame": frame,
                "table": t,
                "table_points": sv.segmentation.table_inliers,
                "objects": objects,
                "max_range": if sv.max_range.is_finite() { json!(sv.max_range) } else { Value::Null },
                "points_read": cloud.points.len(),
                "dropped_nonfinite": sv.segmentation.dropped_nonfinite,
                "organized": image.map(|i| [i.width, i.height]),
                "source": cloud.source,
                "time_ms": elapsed.as_secs_f64() * 1e3,
            })
        );
        return Ok(());
    }
    match table {
        Some(p) => println!(
            "table: normal [{:+.3}, {:+.3}, {:+.3}], offset {:.4} m ({} points), {frame} frame",
            p.normal.x, p.normal.y, p.normal.z, p.offset, sv.segmentation.table_inliers
        ),
        None => println!("no table ({frame} frame)"),
    }
    println!(
        "{} object(s) ({:.1} ms):",
        sv.objects.len(),
        elapsed.as_secs_f64() * 1e3
    );
    for (o, f) in sv.objects.iter().zip(&fits) {
        let flags: Vec<&str> = [
            (o.flags.cut_by_image_border, "cut_by_image_border"),
            (o.flags.outside_table, "outside_table"),
            (o.flags.beyond_range, "beyond_range"),
            (o.flags.few_points, "few_points"),
        ]
        .into_iter()
        .filter_map(|(on, n)| on.then_some(n))
        .collect();
        let fit = match &f.fit {
            Ok((sq, st)) => format!(
                "superquadric [{:.3}, {:.3}, {:.3}] m, residual {:.1} mm, inliers {:.2}",
                sq.scale.x,
                sq.scale.y,
                sq.scale.z,
                st.residual * 1e3,
                st.inlier_share
            ),
            Err(e) => format!("no fit: {e}"),
        };
        println!(
            "  object{:<3} {:>6} points  centre [{:+.3}, {:+.3}, {:+.3}]  size [{:.3}, {:.3}, {:.3}] m  {:.2} m away  {fit}{}{}",
            o.id,
            o.points,
            o.centroid.x,
            o.centroid.y,
            o.centroid.z,
            o.size.x,
            o.size.y,
            o.size.z,
            o.distance,
            if flags.is_empty() { String::new() } else { format!("  [{}]", flags.join(", ")) },
            if f.quality.refusals.is_empty() {
                String::new()
            } else {
                format!("  refused: {}", f.quality.refusals.iter().map(ToString::to_string).collect::<Vec<_>>().join("; "))
            }
        );
    }
    Ok(())
}

fn plane_json(p: &Plane) -> Value {
    json!({"normal": [p.normal.x, p.normal.y, p.normal.z], "offset": p.offset})
}

/// The objects seen from above the table (or along the first two principal
/// axes of the cloud without one): the table's points grey, each object's
/// points in its colour with its id, its fitted superquadric's outline dark.
fn draw_objects(
    path: &std::path::Path,
    sv: &Survey,
    fits: &[ObjectFitResult],
    table: Option<&Plane>,
) -> Result<()> {
    use plotters::prelude::*;
    // in-plane axes: the table's, or any two orthogonal to z without one
    let n = table.map_or(nalgebra::Vector3::z(), |t| t.normal.into_inner());
    let seed = if n.x.abs() < 0.9 {
        nalgebra::Vector3::x()
    } else {
        nalgebra::Vector3::y()
    };
    let u = n.cross(&seed).normalize();
    let v = n.cross(&u);
    let flat = |p: &Point3<f64>| (p.coords.dot(&u), p.coords.dot(&v));
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for p in sv.segmentation.clusters.iter().flatten() {
        let (x, y) = flat(p);
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    if !lo.0.is_finite() {
        bail!("nothing to draw");
    }
    let span = (hi.0 - lo.0).max(hi.1 - lo.1) * 1.2 + 0.05;
    let c = ((hi.0 + lo.0) * 0.5, (hi.1 + lo.1) * 0.5);
    crate::report::draw_png(path, (1000, 1000), |root| {
        let e = |e: plotters::drawing::DrawingAreaErrorKind<_>| anyhow::anyhow!("{e}");
        root.fill(&WHITE).map_err(e)?;
        let mut chart = ChartBuilder::on(root)
            .margin(10)
            .caption(
                "objects seen from above the table (ids as `goalgrasp objects`)",
                ("sans-serif", 20),
            )
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(
                c.0 - span * 0.5..c.0 + span * 0.5,
                c.1 - span * 0.5..c.1 + span * 0.5,
            )
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("u (m)")
            .y_desc("v (m)")
            .draw()
            .map_err(e)?;
        let grey = RGBColor(200, 200, 200);
        chart
            .draw_series(
                sv.segmentation
                    .table_points
                    .iter()
                    .step_by(2)
                    .map(|p| Circle::new(flat(p), 1, grey.filled())),
            )
            .map_err(e)?;
        for (o, pts) in sv.objects.iter().zip(&sv.segmentation.clusters) {
            let col = crate::report::object_colour(o.id);
            chart
                .draw_series(pts.iter().map(|p| Circle::new(flat(p), 2, col.filled())))
                .map_err(e)?;
        }
        for (o, f) in sv.objects.iter().zip(fits) {
            if let Ok((sq, _)) = &f.fit {
                chart
                    .draw_series(
                        sq.mesh(16)
                            .vertices
                            .iter()
                            .map(|p| Circle::new(flat(p), 1, BLACK.mix(0.5).filled())),
                    )
                    .map_err(e)?;
            }
            let label = format!(
                "object{}{}",
                o.id,
                if o.flags.beyond_range {
                    " (beyond range)"
                } else {
                    ""
                }
            );
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    flat(&o.centroid),
                    ("sans-serif", 18).into_font().color(&BLACK),
                )))
                .map_err(e)?;
        }
        Ok(())
    })
}

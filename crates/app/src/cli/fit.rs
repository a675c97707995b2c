//! `goalgrasp fit CLOUD`: one superquadric from one depth view.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Result};
use clap::Args;
use nalgebra::Point3;
use serde_json::json;

use goalgrasp::io::PointCloud;
use goalgrasp::sq_fit::cloud::Selector;
use goalgrasp::sq_fit::objects::{Concern, ImageSize};
use goalgrasp::sq_fit::{recover, RecoverOptions};

/// How `fit` and `objects` segment and fit a cloud.
#[derive(Args, Debug)]
pub struct FitSetup {
    /// Do not mirror the view about a symmetry plane.
    #[arg(long)]
    pub no_mirror: bool,
    /// Do not look for a table (cluster the whole cloud, fit unconstrained).
    #[arg(long)]
    pub no_table: bool,
    /// Objects whose centre is farther than this from the camera (m) are not
    /// chosen by default (listed by `objects` as beyond_range).
    #[arg(long)]
    pub max_range: Option<f64>,
    /// Go on with a fit that is not one whole object (a residual, inlier share
    /// or border cut past the quality gate) instead of refusing it.
    #[arg(long)]
    pub allow_partial: bool,
}

/// The recovery options of `setup` for a cloud of `image` size.
pub fn cloud_options(setup: &FitSetup, image: Option<ImageSize>) -> RecoverOptions {
    RecoverOptions {
        mirror: !setup.no_mirror,
        use_table: !setup.no_table,
        max_range: setup.max_range.unwrap_or(f64::INFINITY),
        allow_partial: setup.allow_partial,
        image,
        ..RecoverOptions::default()
    }
}

/// The image size of an organized cloud (more than one row, width × height points).
pub fn image_of(cloud: &PointCloud) -> Option<ImageSize> {
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    (h > 1 && w.checked_mul(h) == Some(cloud.points.len())).then_some(ImageSize {
        width: w,
        height: h,
    })
}

/// The JSON form of quality concerns.
pub fn concerns_json(q: &[Concern]) -> Vec<serde_json::Value> {
    q.iter()
        .map(|c| json!({"measure": c.name(), "message": c.to_string()}))
        .collect()
}

#[derive(Args, Debug)]
pub struct FitArgs {
    /// The cloud: PLY, PCD, NPY or MCAP, in any frame.
    pub cloud: PathBuf,
    /// Camera position in the cloud's frame (default: the file's viewpoint, else the origin,
    /// which is right for clouds in the camera's optical frame).
    #[arg(long, value_parser = parse_xyz, allow_hyphen_values = true)]
    pub camera: Option<[f64; 3]>,
    #[command(flatten)]
    pub setup: FitSetup,
    /// Fit the object with this id (as `goalgrasp objects` lists them; default: the largest).
    #[arg(long, conflicts_with = "near")]
    pub object: Option<usize>,
    /// Fit the object whose centre is nearest this point (cloud frame, m).
    #[arg(long, value_parser = parse_xyz, allow_hyphen_values = true)]
    pub near: Option<[f64; 3]>,
    /// MCAP topic (default: the first point-cloud topic).
    #[arg(long)]
    pub topic: Option<String>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Parses `X,Y,Z`.
pub fn parse_xyz(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("`{s}`: {e}"))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([*x, *y, *z]),
        _ => Err(format!("`{s}` is not three finite numbers X,Y,Z")),
    }
}

pub fn fit(a: &FitArgs) -> Result<()> {
    let t0 = Instant::now();
    let cloud = crate::cli::plan::read_input_cloud(&a.cloud, a.topic.clone())?;
    if cloud.is_empty() {
        bail!("{}: the cloud has no points", a.cloud.display());
    }
    let camera = match (a.camera, cloud.viewpoint) {
        (Some(c), _) => Point3::new(c[0], c[1], c[2]),
        (None, Some(v)) => Point3::from(v.translation.vector),
        (None, None) => Point3::origin(),
    };
    if let Some(r) = a.setup.max_range {
        if r.is_nan() || r <= 0.0 {
            bail!("--max-range {r}: must be > 0 m");
        }
    }
    let mut opts = cloud_options(&a.setup, image_of(&cloud));
    opts.select = Selector::of(a.object, a.near);
    let r = recover(&cloud.points, camera, &opts)?;
    let sq = &r.fit.superquadric;
    let pose = goalgrasp::kinematics::Frame::from_isometry(&sq.pose).to_rows();
    let out = json!({
        "scale": [sq.scale.x, sq.scale.y, sq.scale.z],
        "epsilon": sq.epsilon,
        "pose": pose,
        "residual": r.fit.stats.residual,
        "inlier_share": r.fit.stats.inlier_share,
        "iterations": r.fit.stats.iterations,
        "starts": r.fit.stats.starts,
        "points_used": r.fit.stats.points_used,
        "points_read": cloud.points.len(),
        "object_points": r.object_points.len(),
        "dropped_nonfinite": r.dropped_nonfinite,
        "table": r.table.map(|p| json!({"normal": [p.normal.x, p.normal.y, p.normal.z], "offset": p.offset})),
        "mirrored": r.symmetry_plane.is_some(),
        "clusters": 1 + r.other_clusters.len(),
        "object": r.object_id,
        "near_distance": r.near_distance,
        "objects_found": r.objects.len(),
        "warnings": concerns_json(&r.quality.warnings),
        "refusals": concerns_json(&r.quality.refusals),
        "source": cloud.source,
        "time_ms": t0.elapsed().as_secs_f64() * 1e3,
        "fit_ms": r.timings.total.as_secs_f64() * 1e3,
        "timings_ms": {
            "preprocess": r.timings.preprocess.as_secs_f64() * 1e3,
            "symmetry": r.timings.symmetry.as_secs_f64() * 1e3,
            "fit": r.timings.fit.as_secs_f64() * 1e3,
            "total": r.timings.total.as_secs_f64() * 1e3,
        },
    });
    if a.json {
        println!("{out}");
    } else {
        println!(
            "superquadric: scale [{:.4}, {:.4}, {:.4}] m, epsilon [{:.3}, {:.3}], centre [{:.4}, {:.4}, {:.4}]",
            sq.scale.x, sq.scale.y, sq.scale.z, sq.epsilon[0], sq.epsilon[1], sq.pose.translation.x, sq.pose.translation.y, sq.pose.translation.z
        );
        println!(
            "residual {:.2} mm over {} points ({} object points, {} non-finite dropped), {:.1} ms",
            r.fit.stats.residual * 1e3,
            r.fit.stats.points_used,
            r.object_points.len(),
            r.dropped_nonfinite,
            t0.elapsed().as_secs_f64() * 1e3
        );
        println!(
            "object {} of {}{}",
            r.object_id,
            r.objects.len(),
            r.near_distance.map_or(String::new(), |d| format!(
                ", its centre {d:.3} m from --near"
            ))
        );
        for c in r.quality.warnings.iter().chain(&r.quality.refusals) {
            println!("warning: {c}");
        }
    }
    Ok(())
}

//! The robot's bodies: each chain link's URDF collision shapes, placed on the
//! chain frame that carries the link.

use super::geometry::{build, Body, Built, Geometry};
use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::model::{ChainLink, Model};
use crate::urdf::Shape;

/// The body of link `li` for a shape at `origin` in the link's frame, as
/// [`build`] made it.
fn link_body(link: &ChainLink, li: usize, origin: &Frame, built: Built) -> Body {
    let (corr, prim, parry, radius) = built;
    Body {
        name: link.name.clone(),
        frame: link.frame,
        offset: link.offset.mul(origin).mul(&corr),
        prim,
        parry,
        radius,
        link: li,
        corr,
    }
}

pub(super) fn robot_bodies(model: &Model) -> Result<Vec<Body>> {
    let mut out = Vec::new();
    for (li, link) in model.links.iter().enumerate() {
        let cols = &link.collisions;
        let mut used = vec![false; cols.len()];
        // Fuse "cylinder + two spheres of the same radius at its ends" into a capsule.
        for (ci, c) in cols.iter().enumerate() {
            if let Shape::Cylinder { radius, length } = c.shape {
                let axis = c.origin.r.column(2).into_owned();
                let ends = [
                    c.origin.p + axis * (length * 0.5),
                    c.origin.p - axis * (length * 0.5),
                ];
                let mut found = [None, None];
                for (k, end) in ends.iter().enumerate() {
                    found[k] = cols.iter().enumerate().position(|(si, s)| {
                        !used[si] && si != ci && matches!(s.shape, Shape::Sphere { radius: r } if (r - radius).abs() < 1e-9) && (s.origin.p - end).norm() < 1e-6
                    });
                }
                if let [Some(a), Some(b)] = found {
                    if a != b {
                        used[ci] = true;
                        used[a] = true;
                        used[b] = true;
                        let g = Geometry::Capsule {
                            radius,
                            half_length: length * 0.5,
                        };
                        out.push(link_body(link, li, &c.origin, build(&g, &link.name)?));
                    }
                }
            }
        }
        for (ci, c) in cols.iter().enumerate() {
            if used[ci] {
                continue;
            }
            let g = match &c.shape {
                Shape::Box { half_extents } => Geometry::Box {
                    half_extents: *half_extents,
                },
                Shape::Cylinder { radius, length } => Geometry::Cylinder {
                    radius: *radius,
                    half_length: length * 0.5,
                },
                Shape::Capsule { radius, length } => Geometry::Capsule {
                    radius: *radius,
                    half_length: length * 0.5,
                },
                Shape::Sphere { radius } => Geometry::Sphere { radius: *radius },
                Shape::Mesh {
                    filename,
                    path,
                    vertices,
                    load_error,
                    ..
                } => match vertices {
                    Some(v) => Geometry::Convex {
                        points: v.as_ref().clone(),
                    },
                    None => {
                        return Err(Error::Mesh {
                            link: link.name.clone(),
                            path: path
                                .as_ref()
                                .map_or(filename.clone(), |p| p.display().to_string()),
                            reason: load_error.clone().unwrap_or_else(|| "not loaded".into()),
                        })
                    }
                },
            };
            let built = build(&g, &link.name).map_err(|e| match e {
                Error::InvalidArgument(m) => Error::Mesh {
                    link: link.name.clone(),
                    path: String::new(),
                    reason: m,
                },
                e => e,
            })?;
            out.push(link_body(link, li, &c.origin, built));
        }
    }
    Ok(out)
}

//! Every evaluated grasp candidate of an arm as scene entities: the kept ones
//! coloured by their m_g at the goal on a colour scale, the rejected ones
//! coloured by the first check they failed ([`Reason`], named by
//! [`Reason::key`]), each with a legend.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use goalgrasp::grasp_gen::{GraspSet, Reason};
use goalgrasp::io::{Primitive, Rgba, SceneEntity};

use super::robot::WORLD;

/// Length of a candidate's arrow (m): it ends at the TCP, along the approach.
const ARROW: f64 = 0.04;

/// The colour of a rejection reason as the picture draws it
/// ([`crate::report::reason_colour`]).
pub fn reason_colour(reason: Reason) -> Rgba {
    let c = crate::report::reason_colour(reason);
    [
        f64::from(c.0) / 255.0,
        f64::from(c.1) / 255.0,
        f64::from(c.2) / 255.0,
        1.0,
    ]
}

/// A colour scale from dark blue (`t = 0`) through green to yellow (`t = 1`),
/// after matplotlib's viridis: light for the better grasps, and readable for
/// colour-blind eyes.
pub fn scale_colour(t: f64) -> Rgba {
    const V: [[f64; 3]; 5] = [
        [0.267, 0.005, 0.329],
        [0.231, 0.322, 0.545],
        [0.129, 0.569, 0.549],
        [0.369, 0.788, 0.384],
        [0.993, 0.906, 0.144],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (V.len() - 1) as f64;
    let i = (x.floor() as usize).min(V.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| V[i][k] + f * (V[i + 1][k] - V[i][k]);
    [c(0), c(1), c(2), 1.0]
}

/// An arrow along the approach (the TCP's z) ending at the TCP `tcp`.
fn approach_arrow(tcp: &Isometry3<f64>, color: Rgba) -> Primitive {
    // arrows run along x: turn x onto z
    let turn = UnitQuaternion::from_euler_angles(0.0, -std::f64::consts::FRAC_PI_2, 0.0);
    Primitive::Arrow {
        pose: tcp * Translation3::new(0.0, 0.0, -ARROW) * turn,
        length: ARROW,
        diameter: 0.002,
        color,
    }
}

fn text(at: Vector3<f64>, text: String, color: Rgba) -> Primitive {
    Primitive::Text {
        pose: Isometry3::translation(at.x, at.y, at.z),
        text,
        font_size: 13.0,
        color,
    }
}

/// The kept grasps of `set` drawn at the object's start pose `object`: one
/// arrow each, coloured by m_g at the goal from the lowest (dark) to the
/// highest (yellow) of the set, an entity `kept` (metadata: the count and the
/// range) and a `legend` entity with the scale and its ends. Empty if none was kept.
pub fn kept(set: &GraspSet, object: &Isometry3<f64>) -> Vec<SceneEntity> {
    if set.grasps.is_empty() {
        return Vec::new();
    }
    let (lo, hi) = set
        .grasps
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(l, h), g| {
            (l.min(g.m_g_goal), h.max(g.m_g_goal))
        });
    let t = |m: f64| if hi > lo { (m - lo) / (hi - lo) } else { 1.0 };
    let arrows = set
        .grasps
        .iter()
        .map(|g| approach_arrow(&(object * g.object_to_tcp), scale_colour(t(g.m_g_goal))))
        .collect();
    // the scale: ten swatches in a row above the object, its ends written beside it
    let at = object.translation.vector + Vector3::new(0.0, -0.12, 0.22);
    let mut legend: Vec<Primitive> = (0..10)
        .map(|k| Primitive::Cube {
            pose: Isometry3::translation(at.x, at.y + 0.012 * k as f64, at.z),
            size: Vector3::new(0.01, 0.012, 0.01),
            color: scale_colour(k as f64 / 9.0),
        })
        .collect();
    legend.push(text(
        at + Vector3::new(0.0, 0.06, 0.035),
        format!("kept: {} grasps, m_g at the goal", set.grasps.len()),
        [1.0, 1.0, 1.0, 1.0],
    ));
    legend.push(text(
        at + Vector3::new(0.0, -0.02, -0.02),
        format!("{lo:.4}"),
        scale_colour(0.0),
    ));
    legend.push(text(
        at + Vector3::new(0.0, 0.14, -0.02),
        format!("{hi:.4}"),
        scale_colour(1.0),
    ));
    vec![
        SceneEntity {
            id: "kept".into(),
            frame_id: WORLD.into(),
            primitives: arrows,
            metadata: vec![
                ("kept".into(), set.grasps.len().to_string()),
                ("m_g_goal_min".into(), format!("{lo:.6}")),
                ("m_g_goal_max".into(), format!("{hi:.6}")),
            ],
        },
        SceneEntity {
            id: "legend".into(),
            frame_id: WORLD.into(),
            primitives: legend,
            metadata: Vec::new(),
        },
    ]
}

/// The rejected candidates of `set` drawn at the object's start pose
/// `object`: an entity `rejected/<reason>` per reason that rejected any (its
/// arrows in [`reason_colour`], metadata: the reason and the count) and a
/// `legend` entity naming each reason with its count in its colour. Empty if
/// none was rejected.
pub fn rejected(set: &GraspSet, object: &Isometry3<f64>) -> Vec<SceneEntity> {
    let mut entities = Vec::new();
    let mut legend = Vec::new();
    let at = object.translation.vector + Vector3::new(0.0, 0.12, 0.22);
    for reason in Reason::ALL {
        let arrows: Vec<Primitive> = set
            .rejects
            .iter()
            .filter(|c| c.reason == reason)
            .map(|c| approach_arrow(&(object * c.object_to_tcp), reason_colour(reason)))
            .collect();
        if arrows.is_empty() {
            continue;
        }
        legend.push(text(
            at + Vector3::new(0.0, 0.0, 0.03 * legend.len() as f64),
            format!("{}: {}", reason.key(), arrows.len()),
            reason_colour(reason),
        ));
        entities.push(SceneEntity {
            id: format!("rejected/{}", reason.key()),
            frame_id: WORLD.into(),
            metadata: vec![
                ("reason".into(), reason.key().into()),
                ("candidates".into(), arrows.len().to_string()),
            ],
            primitives: arrows,
        });
    }
    if !legend.is_empty() {
        legend.push(text(
            at + Vector3::new(0.0, 0.0, 0.03 * legend.len() as f64),
            format!(
                "rejected: {} of {} candidates",
                set.rejects.len(),
                set.candidates
            ),
            [1.0, 1.0, 1.0, 1.0],
        ));
        entities.push(SceneEntity {
            id: "legend".into(),
            frame_id: WORLD.into(),
            primitives: legend,
            metadata: Vec::new(),
        });
    }
    entities
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_reason_has_its_own_colour_and_the_scale_runs_dark_to_light() {
        for (i, a) in Reason::ALL.iter().enumerate() {
            for b in &Reason::ALL[i + 1..] {
                assert_ne!(reason_colour(*a), reason_colour(*b), "{a:?} {b:?}");
            }
        }
        let lum = |c: Rgba| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        let mut last = -1.0;
        for k in 0..=20 {
            let l = lum(scale_colour(k as f64 / 20.0));
            assert!(l > last, "not brighter at {k}");
            last = l;
        }
        assert_eq!(scale_colour(f64::NAN), scale_colour(0.0));
    }
}

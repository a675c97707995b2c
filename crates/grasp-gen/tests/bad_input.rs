//! Bad input gives clear errors: degenerate superquadrics, NaN poses, hand
//! files with missing, unknown or out-of-range fields.
mod common;
use common::*;

use grasp_gen::{evaluate, generate, Context, Error, EvalOptions, GenerateOptions, Hand};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

const FRANKA: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../assets/hands/franka_hand.toml"
));

#[test]
fn degenerate_superquadrics_are_refused() {
    let hand = Hand::franka();
    let mut sq = cracker();
    sq.scale = Vector3::new(0.0, 0.03, 0.1);
    let e = generate(&hand, &sq, &GenerateOptions::default()).unwrap_err();
    assert!(matches!(e, Error::InvalidShape(_)), "{e}");
    assert!(e.to_string().contains("scale"), "{e}");
    let mut sq = cracker();
    sq.epsilon = [f64::NAN, 1.0];
    assert!(matches!(
        generate(&hand, &sq, &GenerateOptions::default()),
        Err(Error::InvalidShape(_))
    ));
    let mut sq = cracker();
    sq.pose.translation.vector.x = f64::NAN;
    let w = world(&[]);
    let ctx = Context {
        start: &w,
        goal: &w,
        object_start: resting(0.5, 0.0, 0.105),
        object_goal: resting(0.5, 0.0, 0.105),
    };
    assert!(matches!(
        evaluate(&[], &hand, &sq, &ctx, &EvalOptions::default()),
        Err(Error::InvalidShape(_))
    ));
}

#[test]
fn nan_poses_and_bad_options_are_refused() {
    let hand = Hand::franka();
    let sq = cracker();
    let w = world(&[]);
    let good = resting(0.5, 0.0, 0.105);
    let nan = Isometry3::from_parts(
        Translation3::new(f64::NAN, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
    let c = generate(&hand, &sq, &GenerateOptions::default()).unwrap();
    for (start, goal, name) in [(nan, good, "object_start"), (good, nan, "object_goal")] {
        let ctx = Context {
            start: &w,
            goal: &w,
            object_start: start,
            object_goal: goal,
        };
        let e = evaluate(&c, &hand, &sq, &ctx, &EvalOptions::default()).unwrap_err();
        assert!(
            matches!(e, Error::InvalidPose { name: n, .. } if n == name),
            "{e}"
        );
        assert!(e.to_string().contains("NaN"), "{e}");
    }
    let mut bad = c[0].clone();
    bad.object_to_tcp.translation.vector.z = f64::INFINITY;
    let ctx = Context {
        start: &w,
        goal: &w,
        object_start: good,
        object_goal: good,
    };
    assert!(matches!(
        evaluate(&[bad], &hand, &sq, &ctx, &EvalOptions::default()),
        Err(Error::InvalidPose { .. })
    ));
    let mut opts = EvalOptions::default();
    opts.sampler.solutions = 0;
    assert!(matches!(
        evaluate(&c, &hand, &sq, &ctx, &opts),
        Err(Error::InvalidArgument { .. })
    ));
    for g in [
        GenerateOptions {
            spacing: 0.0,
            ..Default::default()
        },
        GenerateOptions {
            spacing: f64::NAN,
            ..Default::default()
        },
        GenerateOptions {
            depth: -0.01,
            ..Default::default()
        },
        GenerateOptions {
            tilt: f64::INFINITY,
            ..Default::default()
        },
    ] {
        assert!(matches!(
            generate(&hand, &sq, &g),
            Err(Error::InvalidArgument { .. })
        ));
    }
}

#[test]
fn hand_files_with_missing_unknown_or_bad_fields_are_refused() {
    // every top-level and nested field is required (except finger.spacing)
    for field in [
        "name",
        "tip_link",
        "fingers",
        "max_aperture",
        "offset",
        "thickness",
    ] {
        let text: String = FRANKA
            .lines()
            .filter(|l| !l.trim_start().starts_with(&format!("{field} =")))
            .collect::<Vec<_>>()
            .join("\n");
        let e = Hand::from_toml_str(&text).unwrap_err();
        assert!(matches!(e, Error::MalformedHand(_)), "{field}: {e}");
        assert!(e.to_string().contains(field), "{field}: {e}");
    }
    let text = FRANKA.replace("[palm]", "[palm]\ncolour = \"grey\"");
    let e = Hand::from_toml_str(&text).unwrap_err();
    assert!(e.to_string().contains("colour"), "{e}");
    for (from, to, what) in [
        ("width = 0.022", "width = -0.022", "finger.width"),
        ("length = 0.054", "length = 0.0", "finger.length"),
        (
            "max_aperture = 0.08",
            "max_aperture = -0.08",
            "max_aperture",
        ),
        ("min_aperture = 0.0", "min_aperture = 0.1", "min_aperture"),
        ("fingers = 2", "fingers = 4", "fingers"),
        (
            "size = [0.21, 0.066, 0.0584]",
            "size = [0.21, -1.0, 0.0584]",
            "palm.size",
        ),
        ("depth = 0.03", "depth = 0.1", "finger.depth"),
        ("offset = 0.045", "offset = nan", "palm.offset"),
        ("xyz = [0.0, 0.0, 0.0]", "xyz = [0.0, inf, 0.0]", "tcp"),
    ] {
        assert!(FRANKA.contains(from), "{from}");
        let e = Hand::from_toml_str(&FRANKA.replace(from, to)).unwrap_err();
        assert!(matches!(e, Error::InvalidHand { .. }), "{what}: {e}");
        assert!(e.to_string().contains(what), "{what}: {e}");
    }
    assert!(matches!(
        Hand::from_toml_str("name = "),
        Err(Error::MalformedHand(_))
    ));
    let e = Hand::from_file("/nonexistent/hand.toml").unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e}");
    // the bundled files load from disk too
    let h = Hand::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/hands/schunk_sdh.toml"
    ))
    .unwrap();
    assert_eq!(h, Hand::schunk_sdh());
}

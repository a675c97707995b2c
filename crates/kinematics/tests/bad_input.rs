//! Bad input gets a clear error, never a panic.
mod common;
use common::*;
use kinematics::{
    frame::isometry_from_rows, Error, IkOptions, Model, PackageRoots, RobotDescription,
};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

const TWO_LINK: &str = r#"<robot name="r">
  <link name="base"/><link name="l1"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="fixed"><parent link="l1"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
</robot>"#;

#[test]
fn malformed_xml_is_an_error() {
    let e = Model::from_urdf_str("<robot name='x'><link name='a'>", "a", "a").unwrap_err();
    assert!(matches!(e, Error::MalformedUrdf(_)), "{e}");
    let e = Model::from_urdf_str("not xml at all", "a", "b").unwrap_err();
    assert!(matches!(e, Error::MalformedUrdf(_)), "{e}");
}

/// Found by the CI fuzz smoke: RustyXML (under urdf-rs) panics on an attribute whose
/// namespace prefix it cannot bind; it is an error here, not a panic.
#[test]
fn unbound_namespace_prefix_is_an_error_not_a_panic() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fuzz/regressions/urdf/unbound-namespace-prefix.urdf"
    ))
    .unwrap();
    let e = Model::from_urdf_str(&text, "panda_link0", "panda_link8").unwrap_err();
    assert!(e.to_string().contains("the XML parser failed"), "{e}");
}

#[test]
fn unknown_links_and_non_chains_are_named() {
    let e = Model::from_urdf_str(TWO_LINK, "base", "nope").unwrap_err();
    assert!(e.to_string().contains("nope"), "{e}");
    let e = Model::from_urdf_str(TWO_LINK, "tip", "base").unwrap_err();
    assert!(matches!(e, Error::NotAChain { .. }), "{e}");
    let e = Model::from_urdf_str(TWO_LINK, "l1", "tip").unwrap_err();
    assert!(matches!(e, Error::NoMovableJoint { .. }), "{e}");
}

#[test]
fn zero_axis_loop_and_missing_link_are_rejected() {
    let zero = TWO_LINK.replace("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>");
    let e = Model::from_urdf_str(&zero, "base", "tip").unwrap_err();
    assert!(
        matches!(e, Error::InvalidJoint { ref joint, .. } if joint == "j1"),
        "{e}"
    );
    let looped = TWO_LINK.replace(
        "</robot>",
        r#"<joint name="j3" type="fixed"><parent link="tip"/><child link="base"/></joint></robot>"#,
    );
    let e = Model::from_urdf_str(&looped, "base", "tip").unwrap_err();
    assert!(matches!(e, Error::InvalidTree(_)), "{e}");
    let missing = TWO_LINK.replace("<child link=\"tip\"/>", "<child link=\"ghost\"/>");
    let e = Model::from_urdf_str(&missing, "base", "tip").unwrap_err();
    assert!(e.to_string().contains("ghost"), "{e}");
    let bad_limits = TWO_LINK.replace("lower=\"-3\" upper=\"3\"", "lower=\"3\" upper=\"-3\"");
    assert!(matches!(
        Model::from_urdf_str(&bad_limits, "base", "tip").unwrap_err(),
        Error::InvalidJoint { .. }
    ));
}

#[test]
fn missing_collision_mesh_still_loads_and_is_recorded() {
    let text = std::fs::read_to_string(shared(
        "robots/example-robot-data/robots/panda_description/urdf/panda.urdf",
    ))
    .unwrap();
    // No package roots: every mesh is missing, yet kinematics loads.
    let d = RobotDescription::from_urdf_str(&text, &PackageRoots::default()).unwrap();
    let m = d.chain("panda_link0", "panda_hand_tcp").unwrap();
    assert_eq!(m.dof(), 7);
    let has_error = d.links.iter().flat_map(|l| &l.collisions).any(|c| {
        matches!(
            &c.shape,
            kinematics::Shape::Mesh {
                load_error: Some(_),
                ..
            }
        )
    });
    assert!(has_error);
}

#[test]
fn bad_joint_vectors_are_errors() {
    let m = panda();
    let mut d = m.data();
    assert!(matches!(
        m.fk(&mut d, &[0.0; 6]).unwrap_err(),
        Error::WrongDof {
            expected: 7,
            got: 6
        }
    ));
    let mut q = [0.0; 7];
    q[3] = f64::NAN;
    assert!(matches!(
        m.fk(&mut d, &q).unwrap_err(),
        Error::NonFiniteJoints { index: 3 }
    ));
    q[3] = f64::INFINITY;
    assert!(m.jacobian(&mut d, &q).is_err());
    assert!(m.manipulability(&mut d, &q).is_err());
}

#[test]
fn bad_target_poses_are_errors() {
    let m = panda();
    let mut d = m.data();
    let nan = Isometry3::from_parts(
        Translation3::new(f64::NAN, 0.0, 0.5),
        UnitQuaternion::identity(),
    );
    assert!(matches!(
        m.ik(&mut d, &nan, None, &IkOptions::default()).unwrap_err(),
        Error::InvalidPose(_)
    ));
    let skew = Isometry3::from_parts(
        Translation3::new(0.3, 0.0, 0.5),
        UnitQuaternion::new_unchecked(Quaternion::new(2.0, 0.0, 0.0, 0.0)),
    );
    assert!(matches!(
        m.ik(&mut d, &skew, None, &IkOptions::default())
            .unwrap_err(),
        Error::InvalidPose(_)
    ));
    let rows = [
        [1.0, 0.1, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    assert!(isometry_from_rows(&rows)
        .unwrap_err()
        .to_string()
        .contains("orthonormal"));
    let reflect = [
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    assert!(isometry_from_rows(&reflect).is_err());
}

#[test]
fn unreachable_pose_fails_within_budget() {
    let m = panda();
    let mut d = m.data();
    let far = Isometry3::translation(3.0, 0.0, 0.5);
    let opts = IkOptions {
        max_iterations: 500,
        ..IkOptions::default()
    };
    match m.ik(&mut d, &far, None, &opts).unwrap_err() {
        Error::IkNotReached {
            iterations,
            position_error,
            ..
        } => {
            assert!(iterations <= 500);
            assert!(position_error > 1.0);
        }
        e => panic!("{e}"),
    }
}

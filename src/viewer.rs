//! The scene's robot as a viewer draws it on the machine that planned: the
//! URDF text with its mesh URIs resolved as the scene resolved them
//! ([`urdf_for_viewer`]), for a recording's `/robot_description`.

use crate::error::SceneError;
use crate::kinematics::{absolute_mesh_uris, AbsoluteUrdf, PackageRoots};
use crate::scene::Scene;
use crate::Error;

/// Where the scene's `package://` URIs and relative mesh paths resolve: its
/// `[robot] package_roots` (each relative to the scene's folder, `DIR` or
/// `NAME=DIR`) and, for relative paths, the scene's folder — the lookup
/// [`Scene::from_toml_str`] loads the robot with.
pub fn package_roots(scene: &Scene) -> PackageRoots {
    crate::scene::package_roots(&scene.spec.robot.package_roots, &scene.base_dir)
}

/// The scene's URDF text (as the scene loaded it) with every mesh URI that
/// resolves made an absolute `file://` URI ([`absolute_mesh_uris`]), so that
/// a viewer on this machine draws the meshes; the rest of the text is as
/// written. The embedded robots have no meshes (primitives only): their text
/// comes back unchanged.
///
/// # Errors
/// [`SceneError::Robot`] if its text is not XML.
pub fn urdf_for_viewer(scene: &Scene) -> Result<AbsoluteUrdf, Error> {
    absolute_mesh_uris(&scene.urdf, &package_roots(scene)).map_err(|e| SceneError::Robot(e).into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Shape;

    #[test]
    fn a_user_urdf_with_package_meshes_resolves_them_as_the_scene_did() {
        let d = std::env::temp_dir().join(format!("goalgrasp-viewer-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("share/my_robot/meshes")).unwrap();
        // the embedded arm with a mesh (an ASCII STL tetrahedron) on its first link
        let stl = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0 0.1 0\nvertex 0 0 0.1\nendloop\nendfacet\nendsolid t\n";
        std::fs::write(d.join("share/my_robot/meshes/link0.stl"), stl).unwrap();
        let urdf = crate::assets::PANDA_ARM_URDF.replacen(
            "<collision>",
            "<visual><geometry><mesh filename=\"package://my_robot/meshes/link0.stl\"/></geometry></visual>\n    <collision><geometry><mesh filename=\"package://my_robot/meshes/link0.stl\"/></geometry></collision>\n    <collision>",
            1,
        );
        std::fs::write(d.join("robot.urdf"), &urdf).unwrap();
        let scene_text = crate::assets::DEMO_SCENE_TOML
            .replace(
                "urdf = \"embedded:bimanual\"",
                "urdf = \"robot.urdf\"\npackage_roots = [\"share\"]",
            )
            .replace(
                "srdf = \"embedded:bimanual\"",
                "srdf = \"embedded:panda_arm\"",
            );
        // one arm, the panda's chain
        let cut = scene_text.find("[[robot.arms]]").unwrap();
        let end = scene_text.find("[table]").unwrap();
        let scene_text = format!(
            "{}[[robot.arms]]\nname = \"arm\"\nbase = \"panda_link0\"\ntip = \"panda_hand_tcp\"\nhome = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]\n\n{}",
            &scene_text[..cut],
            &scene_text[end..]
        );
        std::fs::write(d.join("scene.toml"), &scene_text).unwrap();
        let scene = Scene::from_file(d.join("scene.toml")).unwrap();
        // where the scene found the collision mesh
        let found = scene
            .robot
            .links
            .iter()
            .flat_map(|l| &l.collisions)
            .find_map(|c| match &c.shape {
                Shape::Mesh { path, .. } => path.clone(),
                _ => None,
            })
            .expect("the scene resolved the mesh");
        let v = urdf_for_viewer(&scene).unwrap();
        let uri = format!(
            "file://{}",
            std::fs::canonicalize(&found).unwrap().display()
        );
        assert_eq!(v.text.matches(&uri).count(), 2, "{uri} in the text");
        assert!(v.unresolved.is_empty());
        assert!(!v.text.contains("package://"));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn the_embedded_robot_comes_back_as_it_is() {
        let scene = Scene::from_toml_str(crate::assets::DEMO_SCENE_TOML, std::path::Path::new("."))
            .unwrap();
        let v = urdf_for_viewer(&scene).unwrap();
        assert_eq!(v.text, crate::assets::BIMANUAL_URDF);
    }
}

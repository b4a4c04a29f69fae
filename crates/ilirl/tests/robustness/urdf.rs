//! Damaged URDFs: each mutation of `urdf/panda_spoon.urdf` that used to panic inside rapier or
//! parry, or was accepted and simulated nonsense, gets a clear error naming the element, the
//! field and the value from both the kinematics loader and the scene constructor.

use std::panic::{AssertUnwindSafe, catch_unwind};

use ilirl_robot::{self as robot, KinematicsError, SerialChain};
use ilirl_sim::{Scene, SceneParams, SimError};

use crate::common::tempdir;

fn mutated(from: &str, to: &str) -> String {
    let text = robot::PANDA_SPOON_URDF;
    assert_eq!(
        text.matches(from).count(),
        1,
        "test setup: {from:?} not unique"
    );
    text.replacen(from, to, 1)
}

/// The kinematics loader's and the scene's errors for `text`, neither panicking.
fn both_errors(text: &str) -> (KinematicsError, SimError) {
    let chain = catch_unwind(|| robot::panda_chain_from_str(text))
        .unwrap_or_else(|_| panic!("the kinematics loader panicked"));
    let scene = catch_unwind(AssertUnwindSafe(|| {
        Scene::from_urdf_str(text, &SceneParams::default())
    }))
    .unwrap_or_else(|_| panic!("the scene constructor panicked"));
    match (chain, scene) {
        (Err(k), Err(s)) => (k, s),
        (k, s) => panic!(
            "expected two errors, got chain {:?} and scene {:?}",
            k.err(),
            s.err()
        ),
    }
}

const LINK3_INERTIAL: &str = r#"<origin xyz="0.05152 0.01696 -0.02971" rpy="0 0 0"/>
      <mass value="2.2513"/>
      <inertia ixx="0.0122495191" ixy="0" ixz="0" iyy="0.0122495191" iyz="0" izz="0.00377043809"/>"#;

#[test]
fn the_repo_urdf_passes_validation() {
    robot::panda_chain().unwrap();
    Scene::new(&SceneParams::default()).unwrap();
    SerialChain::from_file(
        std::path::Path::new(robot::PANDA_SPOON_URDF_PATH),
        robot::BASE_LINK,
        robot::BOWL_FRAME,
        &robot::PANDA_JOINTS,
    )
    .unwrap();
}

#[test]
fn bad_numbers_get_errors_naming_link_field_and_value() {
    let link3 = LINK3_INERTIAL;
    let cases: Vec<(String, &str)> = vec![
        // NaN mass, NaN inertial origin, NaN inertia: not finite.
        (
            mutated(link3, &link3.replace(r#"value="2.2513""#, r#"value="NaN""#)),
            r#"<link name="panda_link3"> <inertial> mass value="NaN" is not finite"#,
        ),
        (
            mutated(link3, &link3.replace("0.01696", "NaN")),
            r#"<link name="panda_link3"> <inertial> origin xyz[1]="NaN" is not finite"#,
        ),
        (
            mutated(
                link3,
                &link3.replace(r#"izz="0.00377043809""#, r#"izz="nan""#),
            ),
            r#"inertia izz="NaN" is not finite"#,
        ),
        // Negative mass, negative inertia, inertia breaking the triangle inequality.
        (
            mutated(
                link3,
                &link3.replace(r#"value="2.2513""#, r#"value="-2.2513""#),
            ),
            r#"<link name="panda_link3"> <mass value="-2.2513">: the mass must be > 0"#,
        ),
        (
            mutated(
                link3,
                &link3.replace(r#"ixx="0.0122495191""#, r#"ixx="-0.0122495191""#),
            ),
            "the diagonal moments must be >= 0",
        ),
        (
            mutated(
                link3,
                &link3.replace(r#"izz="0.00377043809""#, r#"izz="0.05""#),
            ),
            "triangle inequality",
        ),
        // Collision shapes: NaN origin, negative cylinder radius, NaN sphere radius.
        (
            mutated(
                r#"<origin xyz="0 0 -0.26" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>"#,
                r#"<origin xyz="0 0 NaN" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>"#,
            ),
            r#"<link name="panda_link5"> <collision name="link5_forearm_cyl"> origin xyz[2]="NaN" is not finite"#,
        ),
        (
            mutated(
                r#"<collision name="tool_plate">
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0315" length="0.01"/></geometry>"#,
                r#"<collision name="tool_plate">
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="-0.0315" length="0.01"/></geometry>"#,
            ),
            r#"<link name="panda_link8"> <collision name="tool_plate"> <cylinder radius="-0.0315">: must be finite, > 0 and at most 100"#,
        ),
        (
            mutated(
                r#"<collision name="link7_end_a">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>"#,
                r#"<collision name="link7_end_a">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="NaN"/></geometry>"#,
            ),
            r#"<collision name="link7_end_a"> <sphere radius="NaN">"#,
        ),
    ];
    for (text, needle) in cases {
        let (k, s) = both_errors(&text);
        for e in [k.to_string(), s.to_string()] {
            assert!(e.contains(needle), "expected {needle:?} in {e:?}");
        }
    }
}

#[test]
fn a_kinematic_loop_is_refused() {
    // The root becomes the spoon's child: every link has one parent, and the chain from the
    // root to the tip still exists, but there is no root and the joints form a loop.
    let looped = mutated(
        "</robot>",
        r#"<joint name="loop" type="fixed"><parent link="spoon"/><child link="panda_link0"/>
        <origin xyz="0 0 0" rpy="0 0 0"/></joint></robot>"#,
    );
    let (k, s) = both_errors(&looped);
    assert!(
        matches!(&k, KinematicsError::Cycle { links } if links.len() > 2),
        "{k}"
    );
    assert!(s.to_string().contains("the joints form a loop"), "{s}");
    // A second parent for a link in the middle of the arm.
    let two_parents = mutated(
        "</robot>",
        r#"<joint name="extra" type="fixed"><parent link="panda_link7"/><child link="panda_link3"/>
        <origin xyz="0 0 0" rpy="0 0 0"/></joint></robot>"#,
    );
    let (k, _) = both_errors(&two_parents);
    assert!(
        matches!(&k, KinematicsError::TwoParents { link, .. } if link == "panda_link3"),
        "{k}"
    );
    // A second root.
    let two_roots = mutated("</robot>", r#"<link name="stray"/></robot>"#);
    let (k, _) = both_errors(&two_roots);
    assert!(
        matches!(&k, KinematicsError::Roots { roots } if roots.len() == 2),
        "{k}"
    );
}

#[test]
fn missing_mesh_files_and_collision_meshes_are_refused() {
    let dir = tempdir().unwrap();
    let with_mesh = mutated(
        r#"<collision name="tool_plate">
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0315" length="0.01"/></geometry>"#,
        r#"<collision name="tool_plate">
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/plate.stl"/></geometry>"#,
    );
    let path = dir.path().join("robot.urdf");
    std::fs::write(&path, &with_mesh).unwrap();
    let load = || {
        SerialChain::from_file(
            &path,
            robot::BASE_LINK,
            robot::BOWL_FRAME,
            &robot::PANDA_JOINTS,
        )
    };
    let e = load().unwrap_err().to_string();
    assert!(
        e.contains("robot.urdf")
            && e.contains(r#"<mesh filename="meshes/plate.stl">: no such file"#),
        "{e}"
    );
    // With the file next to the URDF the kinematics load; the simulator still refuses it.
    std::fs::create_dir_all(dir.path().join("meshes")).unwrap();
    std::fs::write(
        dir.path().join("meshes/plate.stl"),
        b"solid plate\nendsolid plate\n",
    )
    .unwrap();
    load().unwrap();
    let e = Scene::from_urdf_file(&path, &SceneParams::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("cannot load collision meshes"), "{e}");
    let e = Scene::from_urdf_str(&with_mesh, &SceneParams::default())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains(r#"<link name="panda_link8"> <collision name="tool_plate">"#),
        "{e}"
    );
    // package:// URIs are not resolved.
    std::fs::write(
        &path,
        with_mesh.replace("meshes/plate.stl", "package://panda/plate.stl"),
    )
    .unwrap();
    let e = load().unwrap_err().to_string();
    assert!(e.contains("package:// URIs are not resolved"), "{e}");
}
